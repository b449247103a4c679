"""The route model's verdicts, with the real Aries, on missions whose optimum is known: the
reference steps (the paper's 28 / 37 / 45 min) and tiny missions that the brute force of
tests/route_oracle.py solves. ``optimal`` only with a certificate; ``optimal among K
routes`` when routes were left out; ``best found, lower bound L`` when no proof came."""

from __future__ import annotations

import json
import os
import stat
from fractions import Fraction
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tests.conftest import ROOT
from tests.route_oracle import optimum
from tests.test_routes import BOTH_AT, MISSIONS, tiny, tiny_scatter
from toolchain import pipeline
from toolchain.cli import app
from toolchain.diagnostics import HanmlError
from toolchain.pipeline.routing import plan_route, rendered_route
from toolchain.routes.choose import choose
from toolchain.routes.plan import plan_of
from toolchain.validate import check_plan

STEPS = ROOT / "problems" / "cohoma"
runner = CliRunner()

# two routes A–B–D–C and A–E–C below the first plan's makespan: the UAV and the UGV start at E
TWO_WAYS = tiny(
    '{ between = ["B", "E"], length = 2 }, { between = ["B", "D"], length = 1 }, '
    '{ between = ["C", "D"], length = 3 }, { between = ["A", "B"], length = 1 }, '
    '{ between = ["C", "E"], length = 2 }, { between = ["A", "E"], length = 3 }',
    BOTH_AT.format("E", "E"),
    'H = "C"',
    ground_done=True,
    pace=1,
)


@pytest.mark.aries
@pytest.mark.parametrize(("step", "minutes"), [("step1", 28), ("step2", 37), ("step3", 45)])
def test_reference_steps_are_certified_optimal(step: str, minutes: int) -> None:
    job = pipeline.plan([STEPS / f"{step}.toml"], model="route", mode="optimal", timeout=60)
    assert job.operator.makespan == minutes
    assert job.validation is not None and job.validation.valid
    info = job.operator.info
    assert info["verdict"] == "optimal" and info["optimality"] == "optimal"
    assert info["certificate"]
    assert info["lower_bound"] == minutes


@pytest.mark.aries
def test_aries_proves_what_the_bounds_do_not() -> None:
    """The UAV must come back in "middle": the bounds leave the way back out, Aries proves
    (the route scheduler left out: it would prove it first)."""
    mission = MISSIONS["middle"]
    run = plan_route(mission, "middle", mode="optimal", timeout=60, scheduler=False)
    assert choose(mission).lower_bound < run.plan.makespan == optimum(mission)
    assert run.validation.valid
    assert run.verdict.kind == "optimal" and run.verdict.words() == "optimal"
    assert "Aries proved" in run.verdict.certificate


@pytest.mark.aries
def test_routes_left_out_make_it_optimal_among_the_routes_kept() -> None:
    everything = plan_route(TWO_WAYS, "two ways", mode="optimal", timeout=60)
    assert everything.verdict.words() == "optimal"
    assert everything.verdict.routes == 2
    capped = plan_route(TWO_WAYS, "two ways", mode="optimal", timeout=60, cap=1, scheduler=False)
    assert capped.verdict.kind == "optimal among routes"
    assert capped.verdict.words() == "optimal among 1 route"
    assert capped.plan.makespan == everything.plan.makespan == optimum(TWO_WAYS)
    assert capped.verdict.lower_bound < capped.plan.makespan
    # the route scheduler also schedules the route the model left out, alone: a proof
    scheduled = plan_route(TWO_WAYS, "two ways", mode="optimal", timeout=60, cap=1)
    assert scheduled.verdict.words() == "optimal", scheduled.verdict
    assert scheduled.searched is not None and scheduled.searched.beyond == 1
    assert "1 route the model left out" in scheduled.verdict.certificate
    assert scheduled.plan.makespan == optimum(TWO_WAYS)


def test_the_route_scheduler_says_which_routes_it_did_not_search(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The scheduler may look at no route past the model's (its cap set to 0 here): its proof
    is then over the routes the model holds, and the verdict says so."""
    import toolchain.routes.search

    monkeypatch.setattr(toolchain.routes.search, "ROUTE_CAP", 0)
    run = plan_route(TWO_WAYS, "two ways", mode="first", cap=1)
    assert run.verdict.kind == "best found"  # no search in --mode first
    run = plan_route(TWO_WAYS, "two ways", mode="optimal", timeout=60, cap=1)
    assert run.result is None  # the scheduler's search ended on its own: Aries did not run
    assert run.verdict.kind == "optimal among routes", run.verdict
    assert run.verdict.words() == "optimal among 1 route"
    assert run.verdict.certificate.endswith(
        "the 1 route the model holds; routes past those were not searched"
    )
    assert run.plan.makespan == optimum(TWO_WAYS)


def test_the_first_plan_alone_is_best_found_with_its_lower_bound() -> None:
    mission = MISSIONS["middle"]
    run = plan_route(mission, "middle", mode="first")
    lower = choose(mission).lower_bound
    assert run.result is None and run.verdict.kind == "best found"
    assert run.verdict.lower_bound == lower <= optimum(mission) <= run.plan.makespan
    assert run.verdict.words() == "best found, lower bound 06:00"  # 6.2 min, rounded down
    assert "--mode first" in run.verdict.certificate


def test_a_crashing_aries_leaves_the_first_plan_best_found(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fake = tmp_path / "aries"
    fake.write_text("#!/bin/sh\necho \"thread 'main' panicked at src/solver.rs:1:1:\"\nexit 101\n")
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("HANML_ARIES_EXECUTABLE", str(fake))
    mission = MISSIONS["middle"]
    run = plan_route(mission, "middle", mode="optimal", timeout=20, scheduler=False)
    assert run.verdict.kind == "best found" and run.validation.valid
    assert run.plan.makespan == choose(mission).schedule.makespan
    assert run.verdict.words().startswith("best found, lower bound ")
    assert "crashed" in run.verdict.certificate


def test_an_aries_that_refuses_the_problem_leaves_the_plan_best_found(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Aries 0.5 refuses a problem over its 4 MB gRPC limit (seen on a 64-place arena): the
    plan in hand stands, validated, and the verdict says what Aries said (fault injected)."""
    import toolchain.solve

    def refuse(*args: object, **kwargs: object) -> None:
        raise HanmlError(
            "Aries failed: decoded message length too large",
            exit_code=toolchain.solve.EXIT_ENGINE_ERROR,
        )

    monkeypatch.setattr(toolchain.solve, "solve", refuse)
    mission = MISSIONS["middle"]
    run = plan_route(mission, "middle", mode="optimal", timeout=20, scheduler=False)
    assert run.verdict.kind == "best found" and run.validation.valid
    assert run.plan.makespan == choose(mission).schedule.makespan
    assert run.verdict.certificate == (
        "Aries could not search: Aries failed: decoded message length too large"
    )


def test_the_verdict_is_in_the_text_and_the_json(tmp_path: Path) -> None:
    mission = tmp_path / "middle.toml"
    from toolchain.mission import to_toml

    mission.write_text(to_toml(MISSIONS["middle"]))
    text = runner.invoke(app, ["plan", str(mission), "--model", "route", "--mode", "first"])
    assert text.exit_code == 0, text.output
    assert "(best found, lower bound 06:00)" in text.output
    assert "why: the first plan only" in text.output
    out = runner.invoke(app, ["plan", str(mission), "-m", "route", "--mode", "first", "--json"])
    document = json.loads(out.stdout)
    assert document["verdict"] == "best found"
    assert document["optimality"] == "best found, lower bound 06:00"
    assert document["lower_bound"] == 6 and document["validated"] is True
    assert Fraction(document["makespan"]) >= 6


def test_what_the_route_model_does_not_plan_is_refused() -> None:
    robots_only = tiny(
        '{ between = ["A", "B"], length = 2 }', BOTH_AT.format("A", "A"), 'uav1 = "B"'
    )
    with pytest.raises(HanmlError) as caught:
        choose(robots_only)
    assert caught.value.exit_code == 1
    assert "the objective names no human group; use --model optimized" in str(caught.value)


def test_a_depth_bound_is_refused_by_the_route_model_not_ignored() -> None:
    """The route model's depth is constant: ``--max-depth`` would bound nothing, so the
    command says so (exit 1) rather than plan as if it had (the paper's models take it:
    tests/test_plan.py)."""
    for args in (["-m", "route"], []):  # asked for, and the default
        out = runner.invoke(app, ["plan", str(STEPS / "step1.toml"), *args, "--max-depth", "4"])
        assert out.exit_code == 1, out.output
        assert "--max-depth bounds the decomposition of the paper's models" in out.output


LINE_AB_BC = '{ between = ["A", "B"], length = 2 }, { between = ["B", "C"], length = 2 }'
# robots with a place in the objective: uav1 must end far away at D (its way there bounds
# the makespan, Aries proves the rest); ugv1 back at A and uav1 at D, with humans as fast
# as the robots; uav1 back at A, which the humans' bound already covers
PARKED = {
    "uav1 to D": tiny(
        LINE_AB_BC + ', { between = ["A", "D"], length = 20 }',
        BOTH_AT.format("A", "A"),
        'H = "C"\nuav1 = "D"',
        ground_done=True,
    ),
    "both parked": tiny(
        LINE_AB_BC + ', { between = ["C", "D"], length = 3 }',
        BOTH_AT.format("A", "C"),
        'H = "C"\nugv1 = "D"\nuav1 = "A"',
        pace=1,
    ),
    "uav1 back": tiny(LINE_AB_BC, BOTH_AT.format("A", "A"), 'H = "C"\nuav1 = "A"'),
}
TWO_TRAPS = '{ name = "t", type = "Trap", at = "B" }, { name = "u", type = "Trap", at = "B" }'
# several unsecured obstacles at B: two traps, or a trap and a jammer; every one secured
# before the humans walk through, a robot securing one at a time
CROWDED = {
    "two traps": tiny(
        LINE_AB_BC,
        BOTH_AT.format("A", "C"),
        'H = "C"',
        obstacles=TWO_TRAPS,
    ),
    "trap and jammer, one UAV": tiny(
        LINE_AB_BC,
        '{ name = "H", kind = "Humans", at = "A" }, { name = "uav1", kind = "UAV", at = "C" }',
        'H = "C"',
        ground_done=True,
        obstacles='{ name = "t", type = "Trap", at = "B" }, '
        '{ name = "j", type = "Jammer", at = "B" }',
    ),
}


@pytest.mark.aries
@pytest.mark.parametrize("name", [*PARKED, *CROWDED])
def test_robots_of_the_objective_and_crowded_places_plan_at_the_optimum(name: str) -> None:
    mission = {**PARKED, **CROWDED}[name]
    run = plan_route(mission, name, mode="optimal", timeout=60)
    assert run.validation.valid
    assert run.plan.makespan == optimum(mission)  # the brute force, written apart
    assert run.verdict.kind == "optimal"
    for robot, place in ((g.vehicle, g.at) for g in mission.objective if g.vehicle != "H"):
        moves = [a for a in run.plan.actions if robot in a.arguments[:1]]
        last = max(moves, key=lambda a: a.start + a.duration)
        assert last.arguments[-1] == place or last.name.startswith("secure_"), last
    secured = {a.arguments[1] for a in run.plan.actions if a.name.startswith("secure_")}
    assert secured == {o.name for o in mission.unsecured_obstacles}


@pytest.mark.aries
def test_one_robot_secures_one_obstacle_at_a_time() -> None:
    """Alone at B with two traps, the UAV secures them one after the other: the route model
    holds its position while it secures (several obstacles at one place)."""
    mission = tiny(
        LINE_AB_BC,
        '{ name = "H", kind = "Humans", at = "A" }, { name = "uav1", kind = "UAV", at = "B" }',
        'H = "C"',
        ground_done=True,
        obstacles=TWO_TRAPS,
    )
    run = plan_route(mission, "alone", mode="optimal", timeout=60)
    assert run.validation.valid and run.plan.makespan == optimum(mission)
    first, second = sorted(
        (a for a in run.plan.actions if a.name == "secure_Trap"), key=lambda a: a.start
    )
    assert first.start + first.duration < second.start


# two identical UAVs at D, on the line A–B–E–D–C (the symmetry breaking restricts the first
# air need to uav1); the bounds do not reach the optimum, Aries proves it
TWINS = tiny(
    '{ between = ["D", "E"], length = 3 }, { between = ["C", "D"], length = 3 }, '
    '{ between = ["B", "E"], length = 1 }, { between = ["A", "B"], length = 1 }',
    '{ name = "H", kind = "Humans", at = "A" }, { name = "uav1", kind = "UAV", at = "D" }, '
    '{ name = "uav2", kind = "UAV", at = "D" }, { name = "ugv1", kind = "UGV", at = "B" }',
    'H = "C"',
    ground_done=True,
    pace=1,
)


def test_symmetry_breaking_keeps_the_first_plan_valid_and_restricts_the_twins() -> None:
    from toolchain.render.route import route_problem_context

    with_it, without = choose(TWINS), choose(TWINS, symmetry=False)
    facts = {str(f) for f in route_problem_context(with_it.selection)["explore"]}
    every = {str(f) for f in route_problem_context(without.selection, False)["explore"]}
    assert facts < every  # uav2 may not meet the first air need
    assert any("uav2" in f for f in facts)
    first = sorted(n for n in every - facts)
    assert all("uav2" in f for f in first), first
    for choice in (with_it, without):
        _, _, model = rendered_route(TWINS, "twins", choice)
        report = check_plan(model, plan_of(choice.selection, choice.schedule))
        assert report.valid, [v.message for v in report.violations]


@pytest.mark.aries
def test_symmetry_breaking_keeps_the_optimum() -> None:
    best = optimum(TWINS)
    assert choose(TWINS).lower_bound < best
    for symmetry in (True, False):
        run = plan_route(
            TWINS, "twins", mode="optimal", timeout=60, symmetry=symmetry, scheduler=False
        )
        assert run.plan.makespan == best and run.validation.valid
        assert run.verdict.kind == "optimal", (symmetry, run.verdict)
        assert "Aries proved" in run.verdict.certificate


# bench/scatter.py's small arenas whose bounds fall short of the brute force's optimum
SCATTER_GAPS = [(5, 1), (5, 11), (6, 0), (6, 2), (6, 10)]


@pytest.mark.aries
@pytest.mark.parametrize(("places", "seed"), SCATTER_GAPS)
def test_scatter_verdicts_are_true(places: int, seed: int) -> None:
    mission = tiny_scatter(places, seed)
    best = optimum(mission)
    assert choose(mission).lower_bound < best  # Aries has to search
    run = plan_route(mission, "scatter", mode="optimal", timeout=60, scheduler=False)
    assert run.validation.valid
    assert run.verdict.lower_bound <= best <= run.plan.makespan
    if run.verdict.kind != "best found":  # a proof must be right
        assert run.plan.makespan == best, run.verdict
    if run.result is not None and run.result.final_crash:  # Aries 0.5 crashed, retries spent
        assert run.verdict.kind == "best found", run.verdict  # so nothing is called proven
        return
    assert run.verdict.kind == "optimal", run.verdict  # measured: Aries proves each


@pytest.mark.aries
@pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs a pseudo-terminal")
def test_the_progress_line_on_a_terminal_shows_the_best_makespan_and_the_lower_bound(
    tmp_path: Path,
) -> None:
    """``hanml plan`` on a pseudo-terminal: the live line (stderr) names the first plan's
    makespan and the bound while Aries searches ("middle": the bound is below the plan)."""
    import subprocess
    import sys

    from toolchain.mission import to_toml

    mission = tmp_path / "middle.toml"
    mission.write_text(to_toml(MISSIONS["middle"]))
    leader, follower = os.openpty()
    process = subprocess.Popen(
        [sys.executable, "-m", "toolchain.cli", "plan", str(mission), "-m", "route"],
        stdin=follower,
        stdout=subprocess.DEVNULL,
        stderr=follower,
        cwd=ROOT,
        env={**os.environ, "COLUMNS": "200", "TERM": "xterm"},
    )
    os.close(follower)
    seen = b""
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:  # the terminal closed: the process ended
            break
        if not chunk:
            break
        seen += chunk
    os.close(leader)
    assert process.wait(timeout=120) == 0
    text = seen.decode(errors="replace")
    assert "best makespan 8.3, lower bound 6.2" in text, text[-2000:]
