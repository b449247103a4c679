"""The route scheduler (toolchain.routes.exact, toolchain.routes.search): its optimum is the
brute force's (tests/route_oracle.py, written apart) on tiny missions, and every schedule's
on fixed routes; its lower bound holds when its budget cuts it; its proofs need no Aries."""

from __future__ import annotations

import itertools
import stat
from fractions import Fraction
from pathlib import Path

import pytest

from bench.scatter import scatter
from tests.route_oracle import optimum
from tests.test_route_verdicts import SCATTER_GAPS, TWINS, TWO_WAYS
from tests.test_routes import MISSIONS, SCATTER_TINY, tiny_scatter
from toolchain.mission import Mission
from toolchain.pipeline.routing import plan_route
from toolchain.routes.choose import choose
from toolchain.routes.exact import Budget, Scheduler, ticks
from toolchain.routes.finish import finished
from toolchain.routes.problem import Explore, Need, RouteProblem
from toolchain.routes.schedule import Schedule, timed

CASES = (
    [(name, MISSIONS[name]) for name in MISSIONS]
    + [("twins", TWINS), ("two ways", TWO_WAYS)]
    + [(f"scatter {p}/{s}", tiny_scatter(p, s)) for p, s in sorted({*SCATTER_TINY, *SCATTER_GAPS})]
)


@pytest.fixture
def no_aries(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """An Aries that crashes at once: a run that needed it cannot say ``optimal``."""
    fake = tmp_path / "aries"
    fake.write_text("#!/bin/sh\necho \"thread 'main' panicked at src/main.rs:1:1:\"\nexit 101\n")
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("HANML_ARIES_EXECUTABLE", str(fake))


@pytest.mark.usefixtures("no_aries")
@pytest.mark.parametrize(("name", "mission"), CASES, ids=[c[0] for c in CASES])
def test_the_scheduler_proves_the_brute_force_optimum(name: str, mission: Mission) -> None:
    best = optimum(mission)
    run = plan_route(mission, name, mode="optimal", timeout=60)
    assert run.validation.valid
    assert run.result is None  # Aries did not run
    assert run.verdict.kind == "optimal", run.verdict
    assert run.plan.makespan == best


def _brute_force(problem: RouteProblem, routes: tuple, remote: list) -> Fraction:  # type: ignore[type-arg]
    """The least makespan of every schedule on ``routes``: each need to each able robot,
    from either end, in every order per robot (timed as the heuristic times them)."""
    needs = list(
        dict.fromkeys(n for r in routes for h in r.hops for n in h.needs if problem.occupies(n))
    )
    robots = list(problem.robots)

    def ways(need: Need) -> list[tuple[int, str, str]]:
        out = []
        for i, robot in enumerate(robots):
            if robot in problem.able(need):
                if isinstance(need, Explore):
                    a, b = need.edge.ends
                    out += [(i, a, b), (i, b, a)]
                else:
                    out.append((i, need.obstacle.at, need.obstacle.at))
        return out

    best: Fraction | None = None
    for choice in itertools.product(*(ways(n) for n in needs)):
        mine: list[list[tuple[Need, str, str]]] = [[] for _ in robots]
        for need, (i, a, b) in zip(needs, choice, strict=True):
            mine[i].append((need, a, b))
        for orders in itertools.product(*(itertools.permutations(m) for m in mine)):
            schedule: Schedule = finished(problem, timed(problem, routes, orders, remote))
            if best is None or schedule.makespan < best:
                best = schedule.makespan
    assert best is not None
    return best


FIXED = [
    dict(places=5, uavs=2, ugvs=2, traps=1, groups=1),
    dict(places=5, uavs=2, ugvs=2, traps=2, groups=2),
    dict(places=6, uavs=1, ugvs=3, traps=2, groups=1),
    dict(places=6, uavs=3, ugvs=1, traps=1, groups=2),
]


@pytest.mark.parametrize("spec", FIXED, ids=[str(i) for i in range(len(FIXED))])
def test_on_fixed_routes_the_scheduler_finds_the_best_schedule(spec: dict) -> None:  # type: ignore[type-arg]
    """Several robots of a kind (twins among them when they start together), traps either
    kind secures, two groups sharing needs: the branch and bound against every schedule."""
    checked = 0
    for seed in range(12):
        mission = scatter(explored=0.6, seed=seed, **spec)
        choice = choose(mission)
        problem = choice.problem
        for combo in itertools.islice(
            itertools.product(*(c.routes[:2] for c in choice.selection.groups)), 3
        ):
            needs = {n for r in combo for h in r.hops for n in h.needs if problem.occupies(n)}
            if not 2 <= len(needs) <= 5:
                continue
            remote = [j for j in choice.schedule.jobs if not problem.occupies(j.need)]
            truth = _brute_force(problem, combo, remote)
            found = Scheduler(problem).best(combo, 10**9, Budget(10**7))
            assert found.settled and found.sequences is not None
            schedule = finished(problem, timed(problem, combo, found.sequences, remote))
            assert schedule.makespan == truth == Fraction(found.value, 10), (seed, combo)
            checked += 1
    assert checked >= 3  # the specs give enough small cases


def test_a_cut_search_keeps_a_true_lower_bound() -> None:
    """However small the budget, the bound it gives is at most the optimum, and the schedule
    it gives at least that."""
    mission = scatter(24, uavs=2, ugvs=3, traps=3, groups=1, seed=1)
    choice = choose(mission)
    routes = choice.schedule.routes
    whole = Scheduler(choice.problem).best(routes, 10**9, Budget(10**7))
    assert whole.settled
    for nodes in (1, 3, 10, 30, 100, 300, 1000):
        cut = Scheduler(choice.problem).best(routes, 10**9, Budget(nodes))
        assert cut.lower <= whole.value <= cut.value, nodes


@pytest.mark.usefixtures("no_aries")
def test_a_challenge_size_arena_is_proven_optimal_without_aries() -> None:
    """36 places, 3 UAVs and 6 UGVs, 4 traps (bench/scatter.py, seed 3): the local search's
    first plan is beaten, and the search over every route that could end sooner proves it."""
    mission = scatter(36, uavs=3, ugvs=6, traps=4, seed=3)
    run = plan_route(mission, "scatter 36", mode="optimal", timeout=60)
    assert run.validation.valid and run.result is None
    assert run.verdict.kind == "optimal", run.verdict
    assert run.verdict.lower_bound == run.plan.makespan
    assert "route scheduler" in run.verdict.certificate
    assert ticks(run.plan.makespan) <= ticks(run.choice.schedule.makespan)
    assert run.searched is not None and run.searched.complete


@pytest.mark.parametrize("seed", [0, 7])
def test_a_route_the_first_plan_does_not_take_may_need_a_securing_from_afar(seed: int) -> None:
    """Two groups, jammers: the route search times routes whose jammer the first plan never
    made safe (it is done at once, by the first robot able to), and the plan validates."""
    mission = scatter(16, uavs=2, ugvs=2, traps=2, jammers=2, groups=2, seed=seed)
    choice = choose(mission)
    problem = choice.problem
    first = {j.need for j in choice.schedule.jobs if not problem.occupies(j.need)}
    every = {
        n
        for _, _, r in choice.selection.routes()
        for h in r.hops
        for n in h.needs
        if not problem.occupies(n)
    }
    assert first < every  # some route needs a jammer the first plan leaves alone
    run = plan_route(mission, "jammers", mode="optimal", timeout=30)
    assert run.validation.valid and run.verdict.kind == "optimal", run.verdict


def test_a_cut_route_search_keeps_a_true_lower_bound() -> None:
    """The route search over two groups' routes, its budget cut short: its bound is at
    most the brute force's optimum, and it claims no proof."""
    from toolchain.routes.search import search

    mission = MISSIONS["two groups"]
    choice = choose(mission)
    best = ticks(optimum(mission))
    whole = search(
        choice.selection, choice.schedule, Budget(10**7), lambda s: finished(choice.problem, s)
    )
    assert whole.complete and whole.lower == best
    for nodes in (1, 2, 5, 20, 100):
        cut = search(
            choice.selection, choice.schedule, Budget(nodes), lambda s: finished(choice.problem, s)
        )
        assert cut.lower <= best, nodes
        assert cut.lower == best or not cut.complete, nodes


def test_the_route_search_ends_when_its_plan_reaches_a_known_bound() -> None:
    """A schedule at a bound proved already (the route bounds) is optimal: the search ends
    there, with no more combinations scheduled than it took to find it."""
    from toolchain.routes.search import search

    mission = MISSIONS["two groups"]
    choice = choose(mission)
    best = ticks(optimum(mission))
    unknown = search(
        choice.selection, choice.schedule, Budget(10**7), lambda s: finished(choice.problem, s)
    )
    known = search(
        choice.selection,
        choice.schedule,
        Budget(10**7),
        lambda s: finished(choice.problem, s),
        known=best,
    )
    assert known.complete and known.lower == unknown.lower == best
    assert known.combinations <= unknown.combinations


@pytest.mark.usefixtures("no_aries")
def test_no_proof_where_exploring_is_faster_than_moving() -> None:
    """A UAV that explores faster than it flies may travel by exploring, which the route
    model's moves do not do: the scheduler's search proves nothing then, and says why."""
    from tests.test_routes import BOTH_AT, LINE, tiny

    mission = tiny(LINE, BOTH_AT.format("B", "B"), 'H = "C"', pace=1, uav="explore_speed = 2")
    run = plan_route(mission, "fast explorer", mode="optimal", timeout=30)
    assert not run.choice.problem.moves_only
    assert run.validation.valid
    assert run.verdict.kind == "best found", run.verdict
    assert (
        run.verdict.certificate == "robots that explore faster than they move may take other ways"
    )
    assert run.verdict.lower_bound <= run.plan.makespan
