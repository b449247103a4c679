"""The route model's routes, bounds and first plans, without Aries: bounds never above the
optimum (a brute force written apart says what it is), first plans the validator accepts,
"no plan exists" only when it is true."""

from __future__ import annotations

import re
from fractions import Fraction
from typing import Any

import pytest

from bench.arena import arena
from bench.scatter import scatter
from tests.route_oracle import optimum
from toolchain.diagnostics import HanmlError
from toolchain.mission import Mission, parse_mission
from toolchain.pipeline.routing import rendered_route
from toolchain.render.route import render_route
from toolchain.routes.bounds import Bounds
from toolchain.routes.candidates import candidates
from toolchain.routes.choose import Choice, choose
from toolchain.routes.plan import plan_of
from toolchain.routes.problem import RouteProblem
from toolchain.validate import check_plan

KINDS = """
[[kinds]]
name = "Humans"
move = "walk"
pace = {pace}

[[kinds]]
name = "UAV"
move = "fly"
speed = 1
explores = ["air"]
{uav}

[[kinds]]
name = "UGV"
move = "roll"
speed = 1
explores = ["ground"]

[[obstacle_types]]
name = "Trap"
secured_by = ["UAV", "UGV"]
secure_duration = 5

[[obstacle_types]]
name = "Jammer"
secured_by = ["UAV"]
secure_duration = 3
on_site = false
"""


def tiny(
    edges: str,
    vehicles: str,
    goal: str,
    *,
    obstacles: str = "",
    ground_done: bool = False,
    pace: int = 3,
    uav: str = "",
) -> Mission:
    """A mission on locations A…E (lengths in units of 100 m, minutes); ``ground_done``:
    every edge explored by ground already."""
    pairs = re.findall(r'between = (\["\w+", "\w+"\])', edges)
    explored = f"ground = [{', '.join(pairs)}]" if ground_done else ""
    text = f"""
name = "tiny"
units = {{ length = "100 m", time = "1 min" }}
locations = [
    {{ name = "A" }}, {{ name = "B" }}, {{ name = "C" }}, {{ name = "D" }}, {{ name = "E" }}
]
edges = [{edges}]
vehicles = [{vehicles}]
obstacles = [{obstacles}]
{KINDS.format(pace=pace, uav=uav)}
[explored]
{explored}

[objective]
{goal}
"""
    return parse_mission(text, "<tiny>")


LINE = '{ between = ["A", "B"], length = 2 }, { between = ["B", "C"], length = 2 }'
BOTH_AT = '{{ name = "H", kind = "Humans", at = "A" }}, {{ name = "uav1", kind = "UAV", at = "{0}" }}, {{ name = "ugv1", kind = "UGV", at = "{1}" }}'  # noqa: E501

MISSIONS = {
    # both robots with the humans: they explore each edge just ahead of them
    "line": tiny(LINE, BOTH_AT.format("A", "A"), 'H = "C"'),
    # one UAV in the middle, humans as fast as robots: it explores one side, comes back
    "middle": tiny(LINE, BOTH_AT.format("B", "B"), 'H = "C"', ground_done=True, pace=1),
    # a trap on the way, and a jammer made safe from a distance
    "obstacles": tiny(
        LINE + ', { between = ["C", "D"], length = 1 }',
        BOTH_AT.format("A", "C"),
        'H = "D"',
        obstacles='{ name = "t", type = "Trap", at = "B" }, '
        '{ name = "j", type = "Jammer", at = "D" }',
    ),
    # two ways round, the short one through a trap
    "diamond": tiny(
        '{ between = ["A", "B"], length = 1 }, { between = ["B", "D"], length = 1 }, '
        '{ between = ["A", "C"], length = 2 }, { between = ["C", "D"], length = 2 }',
        BOTH_AT.format("A", "D"),
        'H = "D"',
        obstacles='{ name = "t", type = "Trap", at = "B" }',
        ground_done=True,
    ),
    # two groups that share the first edge
    "two groups": tiny(
        LINE + ', { between = ["B", "D"], length = 1 }',
        '{ name = "H", kind = "Humans", at = "A" }, { name = "G", kind = "Humans", at = "A" }, '
        '{ name = "uav1", kind = "UAV", at = "A" }, { name = "ugv1", kind = "UGV", at = "B" }',
        'H = "C"\nG = "D"',
    ),
}


@pytest.mark.parametrize("name", MISSIONS)
def test_bounds_are_below_the_optimum_and_first_plans_above(name: str) -> None:
    mission = MISSIONS[name]
    best = optimum(mission)
    choice = choose(mission)
    assert choice.lower_bound <= best <= choice.schedule.makespan
    _, _, model = rendered_route(mission, name, choice)
    report = check_plan(model, plan_of(choice.selection, choice.schedule))
    assert report.valid, [v.message for v in report.violations]
    assert choice.schedule.makespan == plan_of(choice.selection, choice.schedule).makespan


def test_the_line_is_proven_optimal_by_its_bound() -> None:
    """By hand: A–B must be explored by air and by ground before the humans start (2 min),
    they walk 6 + 6 min, one tick after the explorations and one between the walks; the robots
    explore B–C while the humans walk A–B."""
    choice = choose(MISSIONS["line"])
    assert choice.schedule.makespan == Fraction(142, 10) == choice.lower_bound
    assert optimum(MISSIONS["line"]) == Fraction(142, 10)


def test_the_middle_robot_is_slower_than_its_bound() -> None:
    """The UAV explores B→A (0–2), flies back A→B (2.1–4.1), explores B→C (4.2–6.2); the
    humans walk A→B at 2.1–4.1 and B→C at 6.3–8.3. The bounds leave out the way back."""
    choice = choose(MISSIONS["middle"])
    assert optimum(MISSIONS["middle"]) == Fraction(83, 10) == choice.schedule.makespan
    assert choice.lower_bound < Fraction(83, 10)


@pytest.mark.parametrize(
    ("spec", "seeds"),
    [
        (dict(width=3, height=3, uavs=1, ugvs=1, traps=1, jammers=1), range(6)),
        (dict(width=4, height=4, uavs=2, ugvs=2, traps=2, explore_pace=Fraction(4)), range(4)),
        (dict(width=5, height=4, uavs=3, ugvs=6, traps=3, jammers=1, spread=True), range(3)),
    ],
)
def test_first_plans_of_generated_arenas_are_valid(spec: dict, seeds: range) -> None:
    for seed in seeds:
        mission = arena(seed=seed, **spec)
        choice = choose(mission)
        _, _, model = rendered_route(mission, "arena", choice)
        plan = plan_of(choice.selection, choice.schedule)
        report = check_plan(model, plan, minutes_per_unit=mission.units.time)
        assert report.valid, (seed, [v.message for v in report.violations[:3]])
        assert choice.lower_bound <= plan.makespan


def test_every_route_left_out_has_a_bound_at_or_above_the_limit() -> None:
    mission = arena(width=4, height=4, uavs=1, ugvs=1, traps=2, seed=3, explore_pace=Fraction(4))
    problem = RouteProblem(mission)
    bounds = Bounds(problem)
    (group,) = problem.groups
    everything = candidates(bounds, group, None, cap=10_000)
    assert everything.closed
    limit = everything.routes[len(everything.routes) // 3].bound
    below = candidates(bounds, group, limit)
    assert below.closed and all(r.bound < limit for r in below.routes)
    kept = {r.hops for r in below.routes}
    assert all(r.bound >= limit for r in everything.routes if r.hops not in kept)
    assert [r.bound for r in everything.routes] == sorted(r.bound for r in everything.routes)


def test_no_plan_exists_when_no_robot_can_explore_by_ground() -> None:
    cliff = '{ between = ["A", "B"], length = 2, kinds = ["Humans", "UAV"] }'
    mission = tiny(cliff, BOTH_AT.format("A", "A"), 'H = "B"')
    with pytest.raises(HanmlError) as caught:
        choose(mission)
    assert caught.value.exit_code == 4
    assert "no plan exists" in str(caught.value) and "explore A–B (ground)" in str(caught.value)


def test_routes_not_found_within_the_limits_are_no_proof(monkeypatch: pytest.MonkeyPatch) -> None:
    """A search that stopped at its limits with no route (fault injected: an empty, open
    candidate list) says so with exit 5, never "no plan exists" (exit 4)."""
    import toolchain.routes.choose as choosing
    from toolchain.routes.candidates import Candidates

    edge = '{ between = ["A", "B"], length = 2 }'
    mission = tiny(edge, BOTH_AT.format("A", "A"), 'H = "B"')

    def nothing(bounds: Bounds, group: object, *args: object, **kwargs: object) -> Candidates:
        return Candidates(group, (), False, None)  # type: ignore[arg-type]

    monkeypatch.setattr(choosing, "candidates", nothing)
    with pytest.raises(HanmlError) as caught:
        choose(mission)
    assert caught.value.exit_code == 5
    assert "no proof" in str(caught.value) and "no plan exists" not in str(caught.value)


# bench/scatter.py's arenas (random points, Gabriel edges, robots as slow as the humans or
# slower), small enough for the brute force; the bounds fall short of the optimum on some
SCATTER_TINY = [(5, s) for s in (1, 2, 3, 4, 6, 8, 9, 10, 11)] + [(6, s) for s in (0, 1, 2, 10)]


def tiny_scatter(places: int, seed: int) -> Mission:
    return scatter(places, uavs=1, ugvs=1, traps=1, groups=1, explored=0.5, seed=seed)


@pytest.mark.parametrize(("places", "seed"), SCATTER_TINY)
def test_scatter_bounds_are_below_the_optimum_and_first_plans_above(places: int, seed: int) -> None:
    mission = tiny_scatter(places, seed)
    best = optimum(mission)
    choice = choose(mission)
    assert choice.lower_bound <= best <= choice.schedule.makespan
    _, _, model = rendered_route(mission, "scatter", choice)
    plan = plan_of(choice.selection, choice.schedule)
    report = check_plan(model, plan, minutes_per_unit=mission.units.time)
    assert report.valid, [v.message for v in report.violations]


CHALLENGE = dict(places=36, uavs=3, ugvs=6, traps=4)
"""The challenge's fleet (3 UAVs, 6 UGVs) on a 36-place scatter arena."""
_CHOICES: dict[tuple[Any, ...], tuple[Mission, Choice]] = {}


def scatter_choice(seed: int, **spec: Any) -> tuple[Mission, Choice]:
    """A scatter arena and its first choice, made once for the tests that read both."""
    key = (seed, *sorted(spec.items()))
    if key not in _CHOICES:
        mission = scatter(seed=seed, **spec)
        _CHOICES[key] = mission, choose(mission)
    return _CHOICES[key]


@pytest.mark.parametrize(
    ("spec", "seeds"),
    [
        (dict(places=12, uavs=1, ugvs=2, traps=2), range(4)),
        (dict(places=24, uavs=2, ugvs=3, traps=3, groups=2), range(3)),
        # the challenge's fleet: one arena in the default run, the second one slow
        (CHALLENGE, range(1)),
        pytest.param(CHALLENGE, range(1, 2), marks=pytest.mark.slow),
    ],
)
def test_first_plans_of_scatter_arenas_are_valid(spec: dict, seeds: range) -> None:
    for seed in seeds:
        mission, choice = scatter_choice(seed, **spec)
        _, _, model = rendered_route(mission, "scatter", choice)
        plan = plan_of(choice.selection, choice.schedule)
        report = check_plan(model, plan, minutes_per_unit=mission.units.time)
        assert report.valid, (seed, [v.message for v in report.violations[:3]])
        assert choice.lower_bound <= plan.makespan


def test_the_first_plan_and_its_routes_do_not_depend_on_the_clock(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The local search is bounded by work: the same mission gives the same schedule and the
    same rendered model, however slow the machine (here: a clock that races ahead). The
    first choice is the one the arena test above made (the same arena, the same code)."""
    import time

    mission, first = scatter_choice(0, **CHALLENGE)
    ticks = iter(range(0, 10**9, 1000))
    monkeypatch.setattr(time, "monotonic", lambda: float(next(ticks)))
    second = choose(mission)
    assert first.schedule == second.schedule
    assert first.selection.groups == second.selection.groups
    # the same text (rendered only: its parse and check are the arena test's)
    assert render_route(mission, "m", first) == render_route(mission, "m", second)


def test_the_iterated_local_search_keeps_or_improves_the_greedy_schedule() -> None:
    from toolchain.routes.heuristic import first_schedules
    from toolchain.routes.improve import improve

    mission = scatter(36, seed=3)
    bounds = Bounds(RouteProblem(mission))
    quick = [candidates(bounds, g, None, 24, tight=False) for g in bounds.problem.groups]
    greedy = first_schedules(bounds, quick)[0]
    descent = improve(bounds, greedy, 20_000, kicks=False)
    kicked = improve(bounds, greedy, 20_000)
    assert kicked.makespan <= descent.makespan <= greedy.makespan
    assert kicked.makespan < greedy.makespan  # measured: 139.6, 138.6 by descent, 127.8
