"""`hanml plan` on the reference missions, with the real Aries, and an independent check of
every plan against the mission (not against the planner's model)."""

from __future__ import annotations

import json
import stat
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from tests.conftest import ROOT
from toolchain import pipeline
from toolchain.cli import app
from toolchain.mission import Mission, load_mission
from toolchain.plan import Plan
from toolchain.simplify import OperatorPlan
from toolchain.solve import EXIT_CRASH, EXIT_TIMEOUT, EXIT_UNSOLVABLE
from toolchain.validate.minimal import removable

STEPS = ROOT / "problems" / "cohoma"
runner = CliRunner()


def check_against_mission(mission: Mission, plan: Plan) -> None:
    """Humans walk only edges explored by air and by ground and not blocked by an unsecured
    obstacle; every action lasts what the mission says; vehicles move along edges they may
    use (robots: or along a shortest path, in the complete graph), one thing at a time,
    from where they are."""
    explored = {"air": set(mission.explored_air), "ground": set(mission.explored_ground)}
    done: dict[str, list[tuple[Fraction, object]]] = {"air": [], "ground": []}
    secured_at: dict[str, Fraction] = {}
    blocking = {o.at: o.name for o in mission.unsecured_obstacles}
    where = {v.name: v.at for v in mission.vehicles}
    busy_until = {v.name: Fraction(0) for v in mission.vehicles}
    real_edges = {frozenset(e.ends) for e in mission.edges}
    for a in plan.sorted():
        who = a.arguments[0]
        kind = mission.kind_of(who)
        assert a.start >= busy_until[who], f"{a} overlaps the previous action of {who}"
        busy_until[who] = a.end
        if a.name in ("walk", "fly", "roll", "explore_air", "explore_ground"):
            _, f, t = a.arguments
            assert where[who] == f, f"{a}: {who} is at {where[who]}, not {f}"
            if a.name in ("fly", "roll") and frozenset((f, t)) not in real_edges:
                # the optimized model's complete graph: a shortest path the robot may take
                shortest = mission.complete_graph(kind).get((f, t))
                assert shortest == a.duration, f"{a}: no {kind.name} path of that length"
                where[who] = t
                continue
            edge = mission.edge(f, t)  # a real edge, or KeyError
            assert mission.can_use(kind, edge), f"{a}: {kind.name} may not use {edge}"
            minutes = (
                mission.explore_duration(kind, edge)
                if a.name.startswith("explore")
                else mission.duration(kind, edge)
            )
            assert a.duration == minutes, f"{a} lasts {a.duration}, the mission says {minutes}"
            if a.name.startswith("explore"):
                done[a.name.removeprefix("explore_")].append((a.end, edge))
            if a.name == "walk":
                for mode in ("air", "ground"):
                    ok = edge in explored[mode] or any(
                        e == edge and end <= a.start for end, e in done[mode]
                    )
                    assert ok, f"{a} starts at {a.start} on {edge} not explored by {mode}"
                for end in (f, t):
                    if end in blocking:
                        name = blocking[end]
                        assert secured_at.get(name, a.start + 1) <= a.start, (
                            f"{a} walks next to unsecured obstacle {name} at {end}"
                        )
            where[who] = t
        else:
            assert a.name.startswith("secure_"), a
            _, obstacle, at = a.arguments
            (o,) = [o for o in mission.obstacles if o.name == obstacle]
            otype = mission.obstacle_type(o.type)
            assert o.at == at and kind.name in otype.secured_by
            assert a.duration == otype.secure_duration
            if otype.on_site:
                assert where[who] == at, f"{a}: {who} is at {where[who]}"
            # two robots may secure it at once: it is secure from the first end on
            secured_at[obstacle] = min(a.end, secured_at.get(obstacle, a.end))
    for goal in mission.objective:
        assert where[goal.vehicle] == goal.at


def humans_route(operator: OperatorPlan) -> list[str]:
    route: list[str] = []
    for step in operator.timelines["H"]:
        if step.kind == "move":
            route += list(step.route[1:]) if route else list(step.route)
    return route


def makespan_only(mission_file: Path, tmp_path: Path) -> Path:
    """A copy of a reference mission without its further criteria (the makespan alone)."""
    text = mission_file.read_text(encoding="utf-8")
    lines = [line for line in text.splitlines() if not line.startswith("minimize =")]
    assert len(lines) == len(text.splitlines()) - 1, "the reference missions minimize more"
    path = tmp_path / mission_file.name
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


NATURAL_DEPTH = 6  # step 1 needs six levels in both models


@pytest.mark.parametrize(
    ("step", "depth", "makespan", "route"),
    [
        ("step1", 6, 28, ["L1", "L5", "L8"]),
        # step 2 is the step-3 route without the trap: steps 1 and 3 are the default run's
        pytest.param("step2", 7, 37, ["L1", "L2", "L7", "L8"], marks=pytest.mark.slow),
        ("step3", 7, 45, ["L1", "L2", "L7", "L8"]),
    ],
)
@pytest.mark.aries
def test_reference_steps_give_the_papers_plans(
    step: str, depth: int, makespan: int, route: list[str], tmp_path: Path
) -> None:
    """The paper's optimized model, the makespan alone (the shipped second criterion on it
    is tests/test_objective.py's, slow for steps 2 and 3)."""
    mission_file = makespan_only(STEPS / f"{step}.toml", tmp_path)
    job = pipeline.plan(
        [mission_file], model="optimized", mode="optimal", max_depth=depth, timeout=120
    )
    assert job.result.status == "optimal" and job.result.depth == depth
    assert abs(job.operator.makespan - makespan) <= 1
    assert humans_route(job.operator) == route
    mission = load_mission(mission_file)
    check_against_mission(mission, job.plan)
    secures = [a for a in job.plan.actions if a.name.startswith("secure_")]
    first_walk = min(a.start for a in job.plan.actions if a.name == "walk")
    # no wasted step (docs/plan.md): nothing removable, each obstacle secured and each
    # edge explored (per mode) at most once
    assert job.model is not None
    assert removable(job.model, job.plan) == [], [r.describe() for r in job.removed]
    assert len({s.arguments[1] for s in secures}) == len(secures), secures
    explorations = [
        (a.name, frozenset(a.arguments[1:]))
        for a in job.plan.actions
        if a.name.startswith("explore_")
    ]
    assert len(set(explorations)) == len(explorations), explorations
    assert job.criteria == ()  # the makespan alone: no further criterion reported
    if step == "step3":  # the trap at L2 is secured before the humans set off via L2, L7
        assert [s.arguments[1:] for s in secures] == [("o2", "L2")]
        assert secures[0].end <= first_walk
    else:  # no securing is needed
        assert secures == []


@pytest.mark.aries
def test_natural_model_plans_step1() -> None:
    """The one natural solve of the default run (its optimum is slow: the next test). A first
    plan is valid and the humans reach L8. Not necessarily to stay: the natural model's
    objective is the task goto(H, L8), and a first plan was seen walking them back to L5
    afterwards (the optimized model asks [end] loc(H) == L8), so no check_against_mission."""
    job = pipeline.plan([STEPS / "step1.toml"], model="natural", mode="first", timeout=60)
    assert job.result.status in ("solved", "optimal")
    assert job.validation is not None and job.validation.valid
    assert job.validation.hierarchy_checked
    route = humans_route(job.operator)
    assert route[0] == "L1" and "L8" in route, route


@pytest.mark.slow  # 30-60 s: proving optimality in the natural model
@pytest.mark.aries
def test_natural_model_gives_the_same_makespan_on_step1() -> None:
    job = pipeline.plan(
        [STEPS / "step1.toml"],
        model="natural",
        mode="optimal",
        max_depth=NATURAL_DEPTH,
        timeout=300,
    )
    assert job.result.status == "optimal"
    assert abs(job.operator.makespan - 28) <= 1
    assert humans_route(job.operator) == ["L1", "L5", "L8"]
    check_against_mission(load_mission(STEPS / "step1.toml"), job.plan)


@pytest.mark.aries
def test_first_mode_plans_are_valid_whatever_their_makespan() -> None:
    job = pipeline.plan([STEPS / "step2.toml"], model="optimized", mode="first", timeout=60)
    assert job.result.status in ("solved", "optimal")
    check_against_mission(load_mission(STEPS / "step2.toml"), job.plan)


@pytest.mark.aries
def test_cli_text_json_and_raw(monkeypatch: pytest.MonkeyPatch) -> None:
    """One real solve through the CLI, printed as text; the same job printed as JSON and
    raw, as ``--json`` and ``--raw`` print it (the options' wiring to ``plan_output`` is
    tests/test_cli_wiring.py's): one solve, not three."""
    jobs: list[pipeline.PlanJob] = []
    solve = pipeline.plan

    def plan(*args: Any, **kwargs: Any) -> pipeline.PlanJob:
        jobs.append(solve(*args, **kwargs))
        return jobs[-1]

    monkeypatch.setattr(pipeline, "plan", plan)
    args = ["plan", str(STEPS / "step1.toml"), "-m", "optimized", "--mode", "optimal"]
    args += ["--max-depth", "6", "--quiet"]
    text = runner.invoke(app, args)
    assert text.exit_code == 0, text.output
    (job,) = jobs
    lines = text.output.splitlines()
    assert lines[0] == "Plan for cohoma-step1, optimized model"
    # several plans are optimal (the robots may explore L1–L5 from either end): the humans
    # leave at 04:00 and arrive at 28:00 via L5, in one step or two
    (first,) = [line for line in lines if line.startswith("H  ")]
    assert first.startswith("H     04:00–") and ("H → L8 via L5" in first or "H → L5" in first)
    assert "makespan 28:00 (optimal within depth 6)" in lines
    data = json.loads(pipeline.plan_output(job, "json").out)
    assert data["makespan"] == 28 and data["status"] == "optimal"
    assert [v["name"] for v in data["vehicles"]] == ["H", "uav1", "ugv1"]
    walks = data["vehicles"][0]["steps"]
    assert {w["kind"] for w in walks} == {"move"} and walks[-1]["end"] == 28
    route = [walks[0]["route"][0]] + [loc for w in walks for loc in w["route"][1:]]
    assert route == ["L1", "L5", "L8"]
    names = {a["name"] for a in data["plan"]["actions"]}
    assert {"walk", "explore_air", "explore_ground"} <= names
    assert names <= {"walk", "explore_air", "explore_ground", "fly", "roll"}
    assert data["plan"]["decomposition"], "the raw plan keeps its decomposition"
    raw = pipeline.plan_output(job, "raw").out
    assert raw.startswith("actions:\n") and "decomposition:" in raw and "freedom" in raw


@pytest.mark.aries
def test_the_depth_bound_comes_from_the_mission() -> None:
    from toolchain.render.cohoma import depth_bound

    bounds = [depth_bound(load_mission(STEPS / f"{s}.toml")) for s in ("step1", "step2", "step3")]
    assert bounds == [6, 7, 7]
    job = pipeline.plan([STEPS / "step1.toml"], model="optimized", timeout=60)  # anytime, bound
    assert job.result.mode == "anytime" and job.result.depth == 6
    assert job.result.status == "optimal" and abs(job.operator.makespan - 28) <= 1


@pytest.mark.aries
def test_planning_files_directly() -> None:
    files = [ROOT / "domains/cohoma/optimized.anml", STEPS / "step1.optimized.anml"]
    job = pipeline.plan(files, mode="optimal", max_depth=6, timeout=60)
    assert abs(job.operator.makespan - 28) <= 1


@pytest.mark.aries
def test_unsolvable_within_the_bound_has_its_exit_code() -> None:
    result = runner.invoke(
        app,
        ["plan", str(STEPS / "step2.toml"), "-m", "optimized", "--mode", "optimal",
         "--max-depth", "3", "-q"],
    )  # fmt: skip
    assert result.exit_code == EXIT_UNSOLVABLE
    assert "no plan exists within depth 3" in result.output
    assert "--max-depth" in result.output


@pytest.mark.aries
def test_timeout_without_a_plan_has_its_exit_code() -> None:
    result = runner.invoke(
        app,
        ["plan", str(STEPS / "step3.toml"), "--model", "natural", "--mode", "optimal",
         "--max-depth", "9", "--timeout", "1", "-q"],
    )  # fmt: skip
    assert result.exit_code == EXIT_TIMEOUT, result.output
    assert "no plan found within the time limit" in result.output


def test_an_aries_crash_has_its_exit_code(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    fake = tmp_path / "aries"
    fake.write_text(
        "#!/bin/sh\necho \"thread 'main' panicked at src/solver.rs:1:1:\"\necho boom\nexit 101\n"
    )
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("HANML_ARIES_EXECUTABLE", str(fake))
    args = ["plan", str(STEPS / "step1.toml"), "-m", "optimized", "--timeout", "5", "-q"]
    result = runner.invoke(app, args)
    assert result.exit_code == EXIT_CRASH
    assert "Aries crashed: thread 'main' panicked at src/solver.rs:1:1:" in result.output
    assert "Traceback" not in result.output


def test_bad_arguments_are_clear_errors() -> None:
    result = runner.invoke(app, ["plan", str(STEPS / "step1.toml"), "--model", "fancy"])
    assert result.exit_code == 1 and "unknown model 'fancy'" in result.output
    result = runner.invoke(app, ["plan", str(STEPS / "step1.toml"), "--mode", "fast"])
    assert (
        result.exit_code == 1 and "--mode 'fast': choose first, optimal or anytime" in result.output
    )
