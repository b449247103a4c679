"""Lexicographic objectives (docs/mission.md, "Objective"): the mission's `minimize` list and
its errors, the criteria's values (toolchain/objective.py), the counters in the models, the
converter's metric and deadline, and the further solve with the real Aries."""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tests.conftest import ROOT
from tests.test_minimal import STEP1_LINES
from tests.test_mission import MINI, errors, position
from tests.test_plan import makespan_only
from toolchain import pipeline
from toolchain.cli import app
from toolchain.convert import Objective, convert
from toolchain.document import read_plan, read_text
from toolchain.mission import load_mission, parse_mission
from toolchain.objective import Distances, criteria_error
from toolchain.pipeline.planning import planning_model, rendered
from toolchain.plan import Plan
from toolchain.validate import check_plan
from toolchain.validate.minimal import removable

STEPS = ROOT / "problems" / "cohoma"
runner = CliRunner()


SHIPPED = 'minimize = ["makespan", "robot_distance"]'


def step1_with(tmp_path: Path, minimize: str | None) -> Path:
    """Step 1 as shipped (its objective: the makespan, then the robot distance), with
    another ``minimize`` line (None: none, the makespan alone)."""
    text = (STEPS / "step1.toml").read_text(encoding="utf-8")
    assert text.count(SHIPPED) == 1
    path = tmp_path / "step1.toml"
    path.write_text(text.replace(SHIPPED, minimize or ""), encoding="utf-8")
    return path


def with_minimize(line: str) -> str:
    return MINI.replace('[objective]\nH = "L4"\n', f'[objective]\nH = "L4"\nminimize = {line}\n')


def test_the_makespan_alone_by_default(tmp_path: Path) -> None:
    assert parse_mission(MINI).minimize == ("makespan",)
    assert load_mission(step1_with(tmp_path, None)).minimize == ("makespan",)
    assert load_mission(STEPS / "step1.toml").minimize == ("makespan", "robot_distance")
    mission = parse_mission(with_minimize('["makespan", "robot_distance"]'))
    assert mission.minimize == ("makespan", "robot_distance")
    assert mission.goal("H") == "L4"


@pytest.mark.parametrize(
    ("line", "needle", "message"),
    [
        (
            '["makespan", "robot_distanse"]',
            '"robot_distanse"',
            "unknown criterion 'robot_distanse' (did you mean 'robot_distance'? known: "
            "makespan, robot_distance, human_distance, actions, energy)",
        ),
        ('["makespan", "actions", "actions"]', None, "'actions' is listed twice"),
        (
            '["robot_distance", "makespan"]',
            '"robot_distance"',
            "the makespan comes first: each further criterion is minimized with the makespan "
            "held at its optimum",
        ),
        (
            '["makespan", "energy"]',
            '"energy"',
            "'energy' is the robots' total battery use: the mission has no [batteries] "
            'section (docs/mission.md, "Batteries")',
        ),
        ("[]", "[]", "expected a non-empty array of criteria, got an array"),
        (
            '"makespan"',
            '"makespan"',
            "expected a non-empty array of criteria, got string 'makespan'",
        ),
    ],
)
def test_bad_criteria_are_positioned_errors(
    tmp_path: Path, line: str, needle: str | None, message: str
) -> None:
    text = with_minimize(line)
    (error,) = errors(tmp_path, text)
    assert error.message == message
    assert error.key_path.startswith("objective.minimize")
    if needle is not None:
        assert (error.line, error.column) == position(text, needle)


def test_an_unknown_criterion_exits_1(tmp_path: Path) -> None:
    path = tmp_path / "mission.toml"
    path.write_text(with_minimize('["makespan", "fuel"]'), encoding="utf-8")
    result = runner.invoke(app, ["plan", str(path)])
    assert result.exit_code == 1
    assert "mission.toml:" in result.output and "unknown criterion 'fuel'" in result.output
    assert "Traceback" not in result.output


def test_distances_need_whole_lengths(tmp_path: Path) -> None:
    text = with_minimize('["makespan", "robot_distance"]').replace(
        "length = 2 }", "length = 2.5 }", 1
    )
    assert text != with_minimize('["makespan", "robot_distance"]')
    (error,) = errors(tmp_path, text)
    assert error.message == (
        "robot_distance counts whole length units, but the edge L1–L2 is 2.5 long (choose a "
        "smaller length unit)"
    )
    assert error.key_path == "edges[0].length"


def test_criteria_checks_are_one_function() -> None:
    assert criteria_error(("makespan", "human_distance", "actions")) is None
    assert criteria_error(("makespan", "energy"), batteries=True) is None


def test_values_come_from_the_mission() -> None:
    """Step 1's plan with the UAV flying to L8 and exploring back: 4 + 4 + 4 by air, 4 + 4 by
    ground: 20 (2000 m); humans walk 8; 7 actions; the makespan in time units."""
    mission = load_mission(STEPS / "step1.toml")
    plan = read_text(STEP1_LINES).plan
    for complete in (False, True):  # every move here is one edge
        lengths = Distances(mission, complete)
        assert lengths.value("robot_distance", plan) == 20
        assert lengths.value("human_distance", plan) == 8
        assert lengths.value("actions", plan) == 7
        assert lengths.value("makespan", plan) == Fraction(283, 10)


def test_a_move_of_the_complete_graph_counts_its_fastest_path() -> None:
    mission = load_mission(STEPS / "step3.toml")
    plan = read_text("0: fly(uav1, L2, L8) [7]\n").plan  # L2-L7-L8: 3 + 4
    assert Distances(mission, complete=True).value("robot_distance", plan) == 7


def test_the_models_count_only_what_the_mission_minimizes(tmp_path: Path) -> None:
    path = STEPS / "step1.toml"
    mission = load_mission(path)
    for model in ("natural", "optimized", "route"):
        counted = rendered(mission, path, model, counted=["robot_distance"])[2]
        names = {f.name for f in counted.domain.fluents}
        assert "robot_distance" in names and "human_distance" not in names
        uncounted, _, _ = planning_model([path], model)  # the makespan's solve
        assert "robot_distance" not in {f.name for f in uncounted.domain.fluents}
        plan = read_text(STEP1_LINES).plan
        if model == "optimized":  # the counters change nothing that is checked
            assert check_plan(counted, plan).valid


def test_the_converter_minimizes_a_final_value_before_a_deadline(tmp_path: Path) -> None:
    path = STEPS / "step1.toml"
    model = rendered(load_mission(path), path, "optimized", counted=["robot_distance"])[2]
    conversion = convert(model, objective=Objective("robot_distance", 29))
    (metric,) = conversion.problem.quality_metrics
    assert metric.is_minimize_expression_on_final_state()
    assert "robot_distance" in str(metric.expression)
    network = conversion.hierarchical_problem.task_network
    assert len(network.constraints) >= len(network.subtasks)
    assert all("29" in str(c) for c in network.constraints[-len(network.subtasks) :])
    length = convert(model, objective=Objective(None, 29, (("robot_distance", 16),)))
    assert length.problem.quality_metrics[0].is_minimize_sequential_plan_length()
    assert any("robot_distance" in str(g) for g in length.problem.goals)


@pytest.mark.aries
def test_step1_with_the_robot_distance_second_on_the_optimized_model() -> None:
    """The second solve holds the makespan (28:00) and finds the plan with no detour: each
    robot explores L1–L5–L8, 16 in all (1600 m), proven within the depth."""
    path = STEPS / "step1.toml"
    job = pipeline.plan([path], model="optimized", timeout=240)
    assert job.operator.makespan == 28
    makespan, distance = job.criteria
    assert makespan.criterion == "makespan" and makespan.value == 28 and makespan.proven
    assert distance.criterion == "robot_distance" and distance.proven
    assert distance.value == 16 and distance.first is not None and distance.first >= 16
    assert job.validation is not None and job.validation.valid
    data = json.loads(pipeline.plan_text(job, "json"))
    assert [c["criterion"] for c in data["criteria"]] == ["makespan", "robot_distance"]
    assert data["criteria"][1]["value"] == 1600 and data["criteria"][1]["unit"] == "m"
    assert data["criteria"][1]["proven"] is True
    assert (
        "\nrobot distance 1600 m (proven minimal within depth 6, the makespan held at 28:00"
        in pipeline.plan_text(job)
    )


def _explorations(plan: Plan) -> list[tuple[str, frozenset[str]]]:
    return [
        (a.name, frozenset(a.arguments[1:])) for a in plan.actions if a.name.startswith("explore_")
    ]


@pytest.mark.parametrize(("step", "makespan"), [("step1", 28), ("step2", 37), ("step3", 45)])
@pytest.mark.aries
def test_reference_steps_on_the_route_model(step: str, makespan: int, tmp_path: Path) -> None:
    """The reference steps as shipped (the makespan, then the robot distance): the makespans
    of the paper, both criteria proven, nothing removable, and no more robot travel than the
    makespan's plan alone (planned apart, from the same mission without its second
    criterion)."""
    path = STEPS / f"{step}.toml"
    job = pipeline.plan([path], model="route")
    assert job.operator.makespan == makespan
    span, distance = job.criteria
    assert (span.criterion, span.value, span.proven) == ("makespan", makespan, True)
    assert distance.criterion == "robot_distance" and distance.proven, distance
    assert "proven minimal" in distance.optimality
    assert f"the makespan held at {makespan}:00" in distance.optimality
    assert job.model is not None and job.validation is not None and job.validation.valid
    assert removable(job.model, job.plan) == []
    alone = pipeline.plan([makespan_only(path, tmp_path)], model="route")
    assert alone.criteria == () and alone.operator.makespan == makespan
    lengths = Distances(load_mission(path), complete=True)
    assert distance.value == lengths.value("robot_distance", job.plan)
    assert distance.value <= lengths.value("robot_distance", alone.plan)
    explorations = _explorations(job.plan)
    assert len(set(explorations)) == len(explorations), explorations  # once per edge and mode
    if step == "step3":  # the trap at L2 only; nothing secured at L5
        secures = [a.arguments[1:] for a in job.plan.actions if a.name.startswith("secure_")]
        assert secures == [("o2", "L2")]


@pytest.mark.aries
def test_the_criteria_in_json_text_and_show(tmp_path: Path) -> None:
    path = STEPS / "step1.toml"
    job = pipeline.plan([path], model="route")
    text = pipeline.plan_text(job)
    assert "\nmakespan 28:00 (optimal)\n" in text
    shown = "robot distance 1600 m (proven minimal by the route floors, the makespan held at 28:00)"
    assert f"\n{shown}\n" in text
    data = json.loads(pipeline.plan_text(job, "json"))
    assert [(c["criterion"], c["value"], c["unit"], c["proven"]) for c in data["criteria"]] == [
        ("makespan", 28, "min", True),
        ("robot_distance", 1600, "m", True),
    ]
    plan_json = tmp_path / "plan.json"
    plan_json.write_text(pipeline.plan_text(job, "json"), encoding="utf-8")
    out = tmp_path / "report.html"
    result = runner.invoke(app, ["show", str(path), str(plan_json), "-o", str(out)])
    assert result.exit_code == 0, result.output
    page = out.read_text(encoding="utf-8")
    assert shown in page


SLOWER_IS_SHORTER = """\
name = "detour"
units = { length = "100 m" }
locations = [{ name = "L1" }, { name = "L2" }, { name = "L3" }, { name = "L4" }]
edges = [
  { between = ["L1", "L2"], length = 1 },
  { between = ["L2", "L3"], length = 1 },
  { between = ["L3", "L4"], length = 1 },
  { between = ["L1", "L4"], length = 4, kinds = ["UAV"] },
]
vehicles = [
  { name = "H", kind = "Humans", at = "L1" },
  { name = "uav1", kind = "UAV", at = "L4" },
]

[[kinds]]
name = "Humans"
move = "walk"
pace = 1

[[kinds]]
name = "UAV"
move = "fly"
speed = 4
explores = ["air", "ground"]

[objective]
H = "L3"
minimize = ["makespan", "robot_distance"]
"""


@pytest.mark.aries
def test_a_fastest_move_that_is_not_shortest_is_no_proof(tmp_path: Path) -> None:
    """The UAV flies L1–L4 in 1 (4 long) but L1–L2–L3–L4 in 3 (3 long): the complete graph's
    move is the fastest, a slower way is shorter, so the least distance over the model's
    moves is not called proven."""
    path = tmp_path / "detour.toml"
    path.write_text(SLOWER_IS_SHORTER, encoding="utf-8")
    mission = load_mission(path)
    assert mission.complete_distances("UAV")[("L1", "L4")] == 4
    assert not mission.fastest_is_shortest("UAV")
    assert mission.fastest_is_shortest("Humans")
    assert not Distances(mission, complete=True).exact()
    assert Distances(mission, complete=False).exact()  # natural: moves are edges
    job = pipeline.plan([path], model="route")
    _, distance = job.criteria
    assert not distance.proven
    assert "not proven: the model moves robots the fastest way" in distance.optimality


def test_of_the_fastest_ways_the_shortest(tmp_path: Path) -> None:
    """Two ways of the same duration: the move counts the shorter."""
    text = SLOWER_IS_SHORTER.replace('length = 4, kinds = ["UAV"]', 'length = 12, kinds = ["UAV"]')
    path = tmp_path / "tie.toml"
    path.write_text(text, encoding="utf-8")
    mission = load_mission(path)  # L1–L4: 3 either way (12 / 4, or 1 + 1 + 1)
    assert mission.complete_graph("UAV")[("L1", "L4")] == 3
    assert mission.complete_distances("UAV")[("L1", "L4")] == 3
    assert mission.fastest_is_shortest("UAV")


@pytest.mark.parametrize(("step", "makespan"), [("step2", 37), ("step3", 45)])
@pytest.mark.slow
@pytest.mark.aries
def test_steps_2_and_3_on_the_optimized_model(step: str, makespan: int) -> None:
    """The paper's optimized model as shipped: the second solve may not finish within its
    limit (step 2 was not improved in 30 s under load); whatever it gives, the makespan
    stays, the distance is no greater than the makespan's plan's, and the plan validates."""
    path = STEPS / f"{step}.toml"
    job = pipeline.plan([path], model="optimized", mode="optimal", timeout=240)
    assert job.operator.makespan == makespan
    span, distance = job.criteria
    assert span.value == makespan and span.proven
    assert distance.first is not None and distance.value <= distance.first
    assert job.validation is not None and job.validation.valid
    assert job.model is not None and removable(job.model, job.plan) == []


@pytest.mark.aries
def test_a_further_solve_that_crashes_leaves_the_plan_in_hand(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Aries crashing in the second solve (fault injected each time) is retried, then the
    makespan's plan stands and the criterion says so; the first solve is the real one."""
    import toolchain.solve as solving
    from toolchain.diagnostics import HanmlError
    from toolchain.pipeline import objectives

    calls = []

    def crash(*args: object, **kwargs: object) -> None:
        calls.append(1)
        raise HanmlError("Aries crashed: injected", exit_code=solving.EXIT_CRASH)

    monkeypatch.setattr(solving, "solve", crash)
    job = pipeline.plan([STEPS / "step2.toml"], model="route")  # floors do not settle it
    assert len(calls) == objectives.CRASH_TRIES
    assert job.operator.makespan == 37 and job.validation is not None and job.validation.valid
    _, distance = job.criteria
    assert not distance.proven
    assert distance.optimality == "not improved: Aries crashed: injected; optimality not proven"


def two_uavs(tmp_path: Path) -> Path:
    """Step 1 with a second UAV at L1: either UAV can explore by air."""
    text = (STEPS / "step1.toml").read_text(encoding="utf-8")
    uav1 = '{ name = "uav1", kind = "UAV", at = "L1" },'
    assert text.count(uav1) == 1
    path = tmp_path / "two.toml"
    path.write_text(text.replace(uav1, uav1 + '\n  { name = "uav2", kind = "UAV", at = "L1" },'))
    return path


def _jobs(plan: Plan) -> set[tuple[str, str]]:
    return {(a.name, a.arguments[0]) for a in plan.actions if a.name.startswith("explore_")}


@pytest.mark.aries
def test_replanning_keeps_the_robots_jobs(tmp_path: Path) -> None:
    """The previous plan gave the air explorations to uav2; planned afresh, they go to uav1
    (identical robots are taken in rank order); with the previous plan, uav2 keeps them:
    no change, proven, and the makespan stays."""
    path = two_uavs(tmp_path)
    fresh = pipeline.plan([path])
    assert ("explore_air", "uav1") in _jobs(fresh.plan)
    swapped = (
        pipeline.plan_text(fresh, "json")
        .replace("uav1", "uavX")
        .replace("uav2", "uav1")
        .replace("uavX", "uav2")
    )
    previous_json = tmp_path / "previous.json"
    previous_json.write_text(swapped, encoding="utf-8")
    previous = read_plan(previous_json).plan
    kept = pipeline.plan([path], previous=previous)
    assert kept.operator.makespan == fresh.operator.makespan == 28
    span, changes, distance = kept.criteria
    assert span.criterion == "makespan" and span.proven
    assert changes.criterion == "changes" and changes.value == 0 and changes.proven
    assert changes.first == 2  # the makespan's plan gave both air explorations to uav1
    assert distance.proven and distance.value == 16
    assert _jobs(kept.plan) == {("explore_air", "uav2"), ("explore_ground", "ugv1")}
    assert kept.validation is not None and kept.validation.valid
    assert "\nchanges from the previous plan 0 (proven minimal: none" in pipeline.plan_text(kept)


@pytest.mark.aries
def test_replan_previous_on_the_cli(tmp_path: Path) -> None:
    """Step 2 from step 1's plan: its route (via L2, L7) needs six new jobs whatever is
    kept, and says so."""
    plan_json = tmp_path / "step1.json"
    made = runner.invoke(app, ["plan", str(STEPS / "step1.toml"), "--json"])
    assert made.exit_code == 0, made.output
    plan_json.write_text(made.stdout, encoding="utf-8")
    args = ["replan", str(STEPS / "step1.toml"), str(STEPS / "events2.toml")]
    alone = runner.invoke(
        app, [*args, "-o", str(tmp_path / "a.toml"), "--previous", str(plan_json)]
    )
    assert (
        alone.exit_code == 1
        and "--previous gives the plan to keep: it needs --plan" in alone.output
    )
    result = runner.invoke(
        app, [*args, "-o", str(tmp_path / "b.toml"), "--plan", "--previous", str(plan_json)]
    )
    assert result.exit_code == 0, result.output
    assert "makespan 37:00 (optimal)" in result.output
    assert "\nchanges from the previous plan 6 (proven minimal, the makespan held at 37:00" in (
        result.output
    )


def test_changes_come_from_a_previous_plan_not_the_mission(tmp_path: Path) -> None:
    text = with_minimize('["makespan", "changes"]')
    (error,) = errors(tmp_path, text)
    assert error.message.startswith("'changes' counts the changes from a previous plan")
    assert (error.line, error.column) == position(text, '"changes"')


@pytest.mark.parametrize(
    ("step", "least", "settled"),
    [("step1", 1600, True), ("step2", 2800, False), ("step3", 1400, True)],
)
def test_route_floors_against_aries(step: str, least: int, settled: bool) -> None:
    """The route floors never exceed the least robot distance Aries proves on the widened
    route model (1600 / 2800 / 1400 m, its proofs on the reference steps); where the
    makespan's plan meets them (steps 1 and 3), the distance is proven with no solve."""
    from toolchain.pipeline.routing import plan_route, settled_by_floors, widened
    from toolchain.routes.floors import floors

    mission = load_mission(STEPS / f"{step}.toml")
    run = plan_route(mission, step, mode="first")
    selection = widened(run.choice).selection
    least_of = floors(selection)
    assert least_of is not None and selection.closed
    assert least_of["robot_distance"] * mission.units.length <= least
    solved = settled_by_floors(mission, run.plan, selection)
    assert (solved is not None) == settled
    if solved is not None:
        (distance,) = solved
        assert distance.proven and distance.first * mission.units.length == least


def test_no_floor_for_an_open_route_set() -> None:
    """A route set left open (routes not searched may keep the makespan) gives no floor."""
    import dataclasses

    from toolchain.pipeline.routing import plan_route, widened
    from toolchain.routes.floors import floors

    mission = load_mission(STEPS / "step1.toml")
    selection = widened(plan_route(mission, "step1", mode="first").choice).selection
    opened = tuple(dataclasses.replace(c, closed=False) for c in selection.groups)
    assert floors(dataclasses.replace(selection, groups=opened)) is None
