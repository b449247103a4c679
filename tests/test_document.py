"""The plan document (toolchain.document): the writer and the reader are inverses, and the one
reader's rules hold for every command that reads plans (advance, validate, show)."""

from __future__ import annotations

import json
from fractions import Fraction as F
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from tests.conftest import FIXTURES, ROOT
from toolchain import pipeline
from toolchain.cli import app
from toolchain.diagnostics import HanmlError, render_all
from toolchain.document import (
    SCHEMA_VERSION,
    json_text,
    read_data,
    read_json,
    read_json_file,
    read_plan,
)
from toolchain.plan import DecompositionNode, Plan, TimedAction
from toolchain.simplify import simplify

STEP1 = ROOT / "problems" / "cohoma" / "step1.toml"
VALIDATE = FIXTURES / "validate"
runner = CliRunner()


def act(i: int, name: str, args: str, start: str, end: str) -> TimedAction:
    begin = F(start)
    return TimedAction(f"a{i}", begin, F(end) - begin, name, tuple(args.split()))


PLAN = Plan(
    (
        act(1, "explore_air", "uav1 L1 L5", "0", "4"),
        act(2, "explore_ground", "ugv1 L1 L5", "0", "4"),
        act(3, "walk", "H L1 L5", "4.1", "16.1"),
        act(4, "fly", "uav1 L5 L8", "4.1", "8.1"),
        act(5, "explore_ground", "ugv1 L5 L8", "4.1", "8.1"),
        act(6, "explore_air", "uav1 L8 L5", "8.2", "12.2"),
        act(7, "walk", "H L5 L8", "16.2", "28.2"),
    ),
    (
        DecompositionNode(
            "g1",
            "g1",
            "goto",
            ("H", "L8"),
            "goto_step",
            ("H", "L8"),
            (DecompositionNode("g1/s1", "s1", "walk", ("H", "L1", "L5"), action="a3"),),
        ),
    ),
)


def document(**info: Any) -> dict[str, Any]:
    operator = simplify(PLAN, vehicles=["H", "uav1", "ugv1"], info=info)
    return json.loads(json_text(operator, PLAN))


def problems(text: str, need: str = "plan") -> str:
    with pytest.raises(HanmlError) as caught:
        read_json(text, "p.json", need)  # type: ignore[arg-type]
    return render_all(caught.value.diagnostics)


# ------------------------------------------------------------------- writer and reader


def test_the_reader_inverts_the_writer() -> None:
    data = document(status="optimal", optimality="optimal within depth 6", model="optimized")
    read = read_json(json.dumps(data, indent=2), "p.json")
    # exact times (4.1 is 41/10), ids and the decomposition; the writer sorts the actions
    assert read.plan == Plan(PLAN.sorted(), PLAN.decomposition)
    assert (read.minutes_per_unit, read.model, read.problems, read.notes) == (
        F(1),
        "optimized",
        (),
        (),
    )
    view = read_json(json.dumps(data), "p.json", "view")
    operator = simplify(PLAN, vehicles=["H", "uav1", "ugv1"])
    assert [t.vehicle for t in view.timelines] == list(operator.timelines)
    for timeline in view.timelines:
        steps = operator.timelines[timeline.vehicle]
        assert [(s.start, s.end, s.kind, s.text, s.route) for s in timeline.steps] == [
            (s.start, s.end, s.kind, s.text, s.route) for s in steps
        ]
    assert (view.makespan, view.status, view.optimality) == (
        F(28),
        "optimal",
        "optimal within depth 6",
    )
    assert data["schema"] == SCHEMA_VERSION


def test_the_committed_fixture_reads_back_to_its_own_text() -> None:
    path = VALIDATE / "hierarchy_plan.json"
    read = read_json_file(path)
    again = json.loads(path.read_text(encoding="utf-8"))
    from toolchain.document import plan_to_json

    assert plan_to_json(read.plan) == again["plan"]


def test_without_a_plan_part_the_actions_behind_the_steps_are_the_plan() -> None:
    data = document()
    del data["plan"]
    read = read_json(json.dumps(data))  # ids are renumbered: compare calls and times
    assert sorted((a.call, a.start, a.end) for a in read.plan.actions) == sorted(
        (a.call, a.start, a.end) for a in PLAN.actions
    )
    assert read.notes and read.plan.decomposition == ()


# ----------------------------------------------------------------- the settled rules


@pytest.mark.parametrize("need", ["plan", "view"])
def test_an_end_before_its_start_is_an_error_for_every_reader(need: str) -> None:
    data = document()
    if need == "plan":
        data["plan"]["actions"][0]["end"] = -1
        assert "p.json:1:" in problems(json.dumps(data), need)
        assert "plan.actions[0]: expected numbers 'start' ≤ 'end'" in problems(json.dumps(data))
    else:
        data["vehicles"][0]["steps"][0]["end"] = 1
        assert "vehicles[0].steps[0].end: a step must end after it starts (4 to 1)" in problems(
            json.dumps(data), need
        )


def test_validate_refuses_an_action_that_ends_before_it_starts(tmp_path: Path) -> None:
    """The validator's reader used to accept it (and the validator judged it); now the
    document is refused, positioned, as `advance` and `show` refuse it."""
    data = json.loads((VALIDATE / "hierarchy_plan.json").read_text(encoding="utf-8"))
    data["plan"]["actions"][1]["end"] = 1
    plan = tmp_path / "p.json"
    plan.write_text(json.dumps(data, indent=2), encoding="utf-8")
    files = [str(VALIDATE / "hierarchy.anml"), str(VALIDATE / "hierarchy_problem.anml")]
    result = runner.invoke(app, ["validate", *files, str(plan)])
    assert result.exit_code == 1
    assert result.stdout == ""
    assert f"{plan}:17:7: error: plan.actions[1]: expected numbers 'start' ≤ 'end'" in result.stderr


def test_times_are_json_numbers() -> None:
    data = document()
    data["plan"]["actions"][0]["start"] = "0"
    assert 'plan.actions[0].start: expected a number, got "0"' in problems(json.dumps(data))
    data["plan"]["actions"][0]["start"] = None
    assert "plan.actions[0].start: expected a number, got null" in problems(json.dumps(data))
    assert "expected a number, got NaN" in problems(
        '{"plan": {"actions": [], "decomposition": []}, "makespan": NaN}'
    )


def test_a_missing_unit_is_the_missions_and_a_stated_one_must_match(tmp_path: Path) -> None:
    data = document()
    del data["unit_minutes"]
    read = read_json(json.dumps(data))
    assert read.minutes_per_unit is None
    assert read.time_unit(F(1, 2)) == F(1, 2) and read.time_unit(None) == 1
    data["unit_minutes"] = 2
    text = json.dumps(data, indent=2)
    stated = read_json(text, "p.json")
    assert stated.time_unit(F(2)) == 2 and stated.time_unit(None) == 2
    with pytest.raises(HanmlError) as caught:
        stated.time_unit(F(1))
    (diagnostic,) = caught.value.diagnostics
    line = text.splitlines().index('  "unit_minutes": 2') + 1
    assert diagnostic.span is not None and (diagnostic.span.line, diagnostic.span.column) == (
        line,
        19,
    )
    assert diagnostic.message == (
        "unit_minutes: the plan's time unit is 2 min, the mission's 1 min: "
        "not a plan of this mission"
    )


def test_show_refuses_a_plan_in_another_time_unit(tmp_path: Path) -> None:
    data = document()
    data["unit_minutes"] = 2
    plan = tmp_path / "p.json"
    plan.write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(HanmlError, match="the plan's time unit is 2 min, the mission's 1 min"):
        pipeline.show(STEP1, plan, tmp_path / "r.svg")
    assert not (tmp_path / "r.svg").exists()


def test_advance_reads_a_missing_unit_as_the_missions(tmp_path: Path) -> None:
    """One meaning everywhere: before, `advance` read a missing unit_minutes as 1 (and
    refused a mission in 30 s units) while `validate` read it as the mission's."""
    mission = tmp_path / "half.toml"
    text = STEP1.read_text(encoding="utf-8").replace('time = "1 min"', 'time = "30 s"')
    mission.write_text(text, encoding="utf-8")
    data = {
        "plan": {"actions": [{"name": "fly", "args": ["uav1", "L1", "L5"], "start": 0, "end": 8}]}
    }
    plan = tmp_path / "p.json"
    plan.write_text(json.dumps(data), encoding="utf-8")
    job = pipeline.advance(mission, plan, 4, tmp_path / "next.toml")
    assert job.mission.vehicle("uav1").at == "L5"  # 8 units of 30 s: arrived at minute 4
    data["unit_minutes"] = 1
    plan.write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(HanmlError, match="the plan's time unit is 1 min, the mission's 1/2 min"):
        pipeline.advance(mission, plan, 4, tmp_path / "other.toml")


def test_advance_refuses_a_document_that_contradicts_itself(tmp_path: Path) -> None:
    data = document()
    data["vehicles"][1]["steps"][0]["actions"][0]["args"] = ["uav1", "L1", "L2"]
    plan = tmp_path / "p.json"
    plan.write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(HanmlError) as caught:
        pipeline.advance(STEP1, plan, 4, tmp_path / "next.toml")
    assert "do not show the plan's actions ('plan.actions'): shown but not planned: " in str(
        caught.value
    )
    assert not (tmp_path / "next.toml").exists()


def test_advance_positions_what_does_not_fit_the_mission(tmp_path: Path) -> None:
    data = document()
    (index,) = [i for i, a in enumerate(data["plan"]["actions"]) if a["id"] == "a4"]
    data["plan"]["actions"][index]["args"] = ["uav1", "L2", "L8"]
    del data["vehicles"]  # else the document contradicts itself
    text = json.dumps(data, indent=2)
    plan = tmp_path / "p.json"
    plan.write_text(text, encoding="utf-8")
    result = runner.invoke(
        app, ["advance", str(STEP1), str(plan), "--until", "9", "-o", str(tmp_path / "n.toml")]
    )
    assert result.exit_code == 1
    line = text.splitlines().index('        "id": "a4",')  # the line of its "{"
    assert f"{plan}:{line}:" in result.stderr
    expected = f"plan.actions[{index}]: fly(uav1, L2, L8) starts from L2, but uav1 is at L5 then"
    assert expected in result.stderr


def test_the_schema_ids_and_shapes() -> None:
    assert "schema: unsupported plan schema 2 (expected 1)" in problems(
        '{"schema": 2, "plan": {"actions": []}}'
    )
    data = document()
    data["plan"]["actions"][1]["id"] = "a1"
    assert "plan.actions[1].id: action id 'a1' is also plan.actions[0].id" in problems(
        json.dumps(data)
    )
    assert "vehicles: expected an array of timelines" in problems('{"vehicles": {}}', "view")
    assert "the document: missing key 'vehicles'" in problems('{"plan": {"actions": []}}', "view")
    for depth in range(980, 1010, 3):  # whichever recursion gives up first: json's or ours
        assert "nested too deeply" in problems('{"a": ' * depth + "1" + "}" * depth) or (
            "not a plan document" in problems('{"a": ' * depth + "1" + "}" * depth)
        )
    assert "nested too deeply" in problems("[" * 100_000 + "]" * 100_000)


def test_at_most_ten_problems_are_shown() -> None:
    actions = [{"name": "x", "args": [], "start": 2, "end": 1} for _ in range(14)]
    with pytest.raises(HanmlError) as caught:
        read_json(json.dumps({"plan": {"actions": actions}}, indent=1), "p.json")
    errors = caught.value.diagnostics
    assert len(errors) == 10 and errors[-1].hint == "… and 4 more problems in p.json"


def test_a_decoded_document_has_unpositioned_problems() -> None:
    with pytest.raises(HanmlError) as caught:
        read_data({"plan": {"actions": [{"name": "go"}]}}, "p.json")
    assert caught.value.diagnostics[0].span is None
    assert caught.value.diagnostics[0].message == "p.json: plan.actions[0]: missing key 'args'"


def test_plan_lines_and_json_share_one_entry(tmp_path: Path) -> None:
    lines = tmp_path / "p.txt"
    lines.write_text("0: go(r1, A, B) [3]\n", encoding="utf-8")
    assert read_plan(lines).format == "text"
    assert read_plan(VALIDATE / "hierarchy_plan.json").format == "json"
    with pytest.raises(HanmlError, match="cannot read") as caught:
        read_plan(tmp_path / "none.json")
    assert "START: name(args) [D]" in (caught.value.diagnostics[0].hint or "")
