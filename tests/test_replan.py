"""Replanning: operator events applied to a mission (`hanml replan`), the state after a plan
has run until minute T (`hanml advance`, on a real Aries plan), the reference steps
reproduced both ways, and every bad input as a clear error with exit code 1."""

from __future__ import annotations

import json
from collections.abc import Callable
from fractions import Fraction
from pathlib import Path

import pytest
from typer.testing import CliRunner, Result

from tests.conftest import FIXTURES, ROOT
from toolchain import pipeline, present
from toolchain.cli import app
from toolchain.mission import Mission, load_mission, parse_mission, to_toml
from toolchain.mission.advance import Activity, AdvanceError, advance
from toolchain.mission.events import (
    Detected,
    EventsError,
    Explored,
    apply_events,
    load_events,
    next_name,
    parse_events,
)

STEPS = ROOT / "problems" / "cohoma"
MINUTE4 = FIXTURES / "events" / "step1-minute4.toml"
runner = CliRunner()
WriteFile = Callable[[str, str], Path]

STEP1_HEAD = 'mission = "cohoma-step1"\n'


def invoke(*args: str | Path) -> Result:
    result = runner.invoke(app, [str(a) for a in args])
    assert "Traceback" not in result.output
    return result


def replan_fails(events: Path, out: Path, mission: Path = STEPS / "step1.toml") -> str:
    """Run `hanml replan` expecting exit 1 and no file written; the output."""
    result = invoke("replan", mission, events, "-o", out)
    assert result.exit_code == 1, result.output
    assert not out.exists()
    return result.output


def event(kind: str, **keys: str | list[str]) -> str:
    lines = ["[[event]]", f'kind = "{kind}"']
    lines += [f"{k} = {json.dumps(v)}" for k, v in keys.items()]
    return "\n".join(lines) + "\n\n"


# ---------------------------------------------------------------- the reference steps


@pytest.mark.parametrize("step", [2, 3])
def test_replan_reproduces_the_reference_steps(step: int, tmp_path: Path) -> None:
    before, events = STEPS / f"step{step - 1}.toml", STEPS / f"events{step}.toml"
    out = tmp_path / f"step{step}.toml"
    result = invoke("replan", before, events, "-o", out)
    assert result.exit_code == 0, result.output
    assert f"wrote {out} (cohoma-step{step})" in result.output
    assert load_mission(out) == load_mission(STEPS / f"step{step}.toml")
    assert out.read_text(encoding="utf-8").startswith(f"# cohoma-step{step}: made by")


def test_events_api_and_what_changed() -> None:
    events = load_events(STEPS / "events2.toml")
    assert events.follows == "cohoma-step1" and events.name is None
    assert [type(e) for e in events.events[:2]] == [Explored, Explored]
    assert events.events[-1] == Detected("o1", "Trap", "L5", note=events.events[-1].note)
    applied = apply_events(load_mission(STEPS / "step1.toml"), events)
    assert applied.mission == load_mission(STEPS / "step2.toml")
    assert applied.changes == (
        "L1–L5 explored by air",
        "L1–L5 explored by ground",
        "uav1 at L5 (was L1)",
        "ugv1 at L5 (was L1)",
        "Trap o1 detected at L5",
    )
    assert applied.notes == ()


def test_next_names() -> None:
    assert next_name("cohoma-step1") == "cohoma-step2"
    assert next_name("run09") == "run10" and next_name("run009") == "run010"
    assert next_name("flood") == "flood-2"


def test_name_from_the_option_or_the_events_file(tmp_path: Path, write_file: WriteFile) -> None:
    events = write_file("e.toml", 'name = "after-dawn"\n\n' + event("lost", vehicle="ugv1"))
    result = invoke("replan", STEPS / "step1.toml", events, "-o", tmp_path / "a.toml")
    assert result.exit_code == 0, result.output
    assert load_mission(tmp_path / "a.toml").name == "after-dawn"
    result = invoke(
        "replan", STEPS / "step1.toml", events, "-o", tmp_path / "b.toml", "--name", "x"
    )
    assert result.exit_code == 0, result.output
    assert load_mission(tmp_path / "b.toml").name == "x"


def test_secure_lose_and_objective_events() -> None:
    text = (
        event("detected", obstacle="o9", type="Trap", at="L6")
        + event("secured", obstacle="o9", by="ugv1")
        + event("secured", obstacle="o1")  # step 2's trap
        + event("lost", vehicle="uav1")
        + event("objective", vehicle="H", at="L7")
        + event("explored", between=["L5", "L1"], mode="ground")
    )
    applied = apply_events(load_mission(STEPS / "step2.toml"), parse_events(text, "e.toml"))
    m = applied.mission
    assert m.name == "cohoma-step3"
    assert [(o.name, o.at, o.secured) for o in m.obstacles] == [
        ("o1", "L5", True),
        ("o9", "L6", True),
    ]
    assert [v.name for v in m.vehicles] == ["H", "ugv1"]
    assert m.goal("H") == "L7"
    assert applied.changes == (
        "Trap o9 detected at L6",
        "Trap o9 at L6 secured",
        "Trap o1 at L5 secured",
        "uav1 lost: removed from the mission",
        "objective: H to L7 (was L8)",
    )
    assert applied.notes == ("L1–L5 was already explored by ground",)
    assert parse_mission(to_toml(m)) == m


# ---------------------------------------------------------------- advancing a real plan


@pytest.fixture(scope="module")
def step1_plan(tmp_path_factory: pytest.TempPathFactory, step1_optimal: pipeline.PlanJob) -> Path:
    """A real, optimal Aries plan of step 1 (makespan 28), as `hanml plan --json` prints it
    (tests/conftest.py's solve, shared with tests/test_validate.py)."""
    job = step1_optimal
    assert job.result.status == "optimal"
    path = tmp_path_factory.mktemp("plan") / "step1.plan.json"
    path.write_text(present.json_text(job.operator, job.plan), encoding="utf-8")
    return path


def advanced(step1_plan: Path, until: str, out: Path, *extra: str) -> Mission:
    result = invoke(
        "advance", STEPS / "step1.toml", step1_plan, "--until", until, "-o", out, *extra
    )
    assert result.exit_code == 0, result.output
    return load_mission(out)


def places(mission: Mission) -> dict[str, str]:
    return {v.name: v.at for v in mission.vehicles}


def edges(pairs: list[tuple[str, str]], mission: Mission) -> tuple[object, ...]:
    return tuple(mission.edge(p) for p in pairs)


@pytest.mark.aries
def test_advance_at_the_start_is_the_mission(step1_plan: Path, tmp_path: Path) -> None:
    assert advanced(step1_plan, "0", tmp_path / "m0.toml") == load_mission(STEPS / "step1.toml")


@pytest.mark.aries
def test_a_robot_in_the_middle_of_an_exploration_stays_at_its_origin(
    step1_plan: Path, tmp_path: Path
) -> None:
    result = invoke(
        "advance", STEPS / "step1.toml", step1_plan, "--until", "2", "-o", tmp_path / "m2.toml"
    )
    assert result.exit_code == 0, result.output
    assert "uav1 is in the middle of explore_air(uav1, L1, L5)" in result.output
    m = load_mission(tmp_path / "m2.toml")
    assert places(m) == {"H": "L1", "uav1": "L1", "ugv1": "L1"}
    assert m.explored_air == m.explored_ground == ()


@pytest.mark.aries
def test_advance_to_minute_4_then_the_trap_gives_step2(step1_plan: Path, tmp_path: Path) -> None:
    m = advanced(step1_plan, "4", tmp_path / "m4.toml")
    assert m.name == "cohoma-step1"  # the same mission, later; replan names the next one
    assert places(m) == {"H": "L1", "uav1": "L5", "ugv1": "L5"}
    assert m.explored_air == m.explored_ground == edges([("L1", "L5")], m)
    result = invoke("replan", tmp_path / "m4.toml", MINUTE4, "-o", tmp_path / "step2.toml")
    assert result.exit_code == 0, result.output
    assert load_mission(tmp_path / "step2.toml") == load_mission(STEPS / "step2.toml")


@pytest.mark.aries
def test_advance_later_and_past_the_end(step1_plan: Path, tmp_path: Path) -> None:
    m = advanced(step1_plan, "16", tmp_path / "m16.toml")
    assert m.vehicle("H").at == "L5"  # walked L1–L5 from 04:00 to 16:00
    both = edges([("L1", "L5"), ("L5", "L8")], m)
    assert m.explored_air == m.explored_ground == both
    result = invoke(
        "advance", STEPS / "step1.toml", step1_plan, "--until", "99.5", "-o", tmp_path / "end.toml"
    )
    assert result.exit_code == 0, result.output
    assert "minute 99.5 is past the plan's end (minute 28)" in result.output
    end = load_mission(tmp_path / "end.toml")
    assert end.vehicle("H").at == "L8"
    assert set(both) <= set(end.explored_air) and set(both) <= set(end.explored_ground)


@pytest.mark.aries
def test_advance_reads_the_operator_steps_without_the_raw_plan(
    step1_plan: Path, tmp_path: Path
) -> None:
    data = json.loads(step1_plan.read_text(encoding="utf-8"))
    del data["plan"]
    steps_only = tmp_path / "steps.json"
    steps_only.write_text(json.dumps(data), encoding="utf-8")
    a = advanced(step1_plan, "16", tmp_path / "a.toml")
    b = advanced(steps_only, "16", tmp_path / "b.toml")
    assert a == b


def test_advance_api_and_its_rules() -> None:
    step1 = load_mission(STEPS / "step1.toml")
    plan = [
        Activity("fly", ("uav1", "L1", "L12"), Fraction(0), Fraction(10), "a1"),  # a shortcut
        Activity("explore_ground", ("ugv1", "L1", "L2"), Fraction(0), Fraction(3), "a2"),
        Activity("roll", ("ugv1", "L2", "L1"), Fraction(3), Fraction(6), "a3"),
    ]
    at5 = advance(step1, plan, Fraction(5))
    assert places(at5.mission) == {"H": "L1", "uav1": "L1", "ugv1": "L2"}
    assert [a.ref for a in at5.done] == ["a2"] and [a.ref for a in at5.running] == ["a1", "a3"]
    assert at5.plan_end == 10
    at10 = advance(step1, plan, Fraction(10), name="later")
    assert places(at10.mission) == {"H": "L1", "uav1": "L12", "ugv1": "L1"}
    assert at10.mission.name == "later"
    with pytest.raises(AdvanceError) as error:
        advance(
            step1,
            [
                Activity("walk", ("uav1", "L1", "L5"), Fraction(0), Fraction(4), "b1"),
                Activity("explore_air", ("ugv1", "L1", "L5"), Fraction(0), Fraction(4), "b2"),
                Activity("fly", ("uav1", "L5", "L8"), Fraction(5), Fraction(9), "b3"),
                Activity("secure_Trap", ("uav1", "o1", "L5"), Fraction(9), Fraction(24), "b4"),
                Activity("dance", ("H", "L1", "L1"), Fraction(0), Fraction(1), "b5"),
            ],
            Fraction(1),
        )
    text = str(error.value)
    assert "b1: walk(uav1, L1, L5): uav1 is a UAV, which does not walk" in text
    assert "b2: explore_air(ugv1, L1, L5): ugv1 (UGV) does not explore by air" in text
    assert "b3: fly(uav1, L5, L8) starts from L5, but uav1 is at L1 then" in text
    assert "b4: secure_Trap(uav1, o1, L5): unknown obstacle 'o1'" in text
    assert "b5: unknown action 'dance'" in text


# ---------------------------------------------------------------- replan --plan


@pytest.mark.aries
def test_replan_then_plan(tmp_path: Path) -> None:
    out = tmp_path / "step2.toml"
    result = invoke(
        "replan", STEPS / "step1.toml", STEPS / "events2.toml", "-o", out,
        "--plan", "--mode", "first", "--timeout", "30", "-q",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "Plan for cohoma-step2, route model" in result.output  # the default
    assert "makespan 37:00 (optimal)" in result.output and out.exists()


# ---------------------------------------------------------------- bad events


def test_unknown_names_are_positioned(tmp_path: Path, write_file: WriteFile) -> None:
    events = write_file(
        "e.toml",
        STEP1_HEAD
        + "\n"
        + event("reported", vehicle="uav9", at="L5")
        + event("reported", vehicle="uav1", at="L14")
        + event("detected", obstacle="o1", type="Mine", at="L5"),
    )
    output = replan_fails(events, tmp_path / "out.toml")
    lines = output.splitlines()
    assert lines[:3] == [
        f"{events}:5:11: error: event[0].vehicle: unknown vehicle 'uav9' (known: H, uav1, ugv1)",
        '   5 | vehicle = "uav9"',
        "     |           ^",
    ]
    assert f"{events}:11:6: error: event[1].at: unknown location 'L14' (known: L1…L13)" in lines
    assert (
        f"{events}:16:8: error: event[2].type: unknown obstacle type 'Mine' (known: Trap)" in lines
    )


def test_contradictions(tmp_path: Path, write_file: WriteFile) -> None:
    events = write_file(
        "e.toml",
        STEP1_HEAD
        + "\n"
        + event("secured", obstacle="o1")  # line 3
        + event("detected", obstacle="o1", type="Trap", at="L5")  # line 7
        + event("detected", obstacle="o1", type="Trap", at="L2")  # line 13
        + event("secured", obstacle="o7")  # line 19
        + event("detected", obstacle="L5", type="Trap", at="L5")  # line 23
        + event("secured", obstacle="o1", by="H")  # line 29
        + event("lost", vehicle="ugv1")  # line 34
        + event("reported", vehicle="ugv1", at="L2")  # line 38
        + event("explored", between=["L1", "L2"], mode="ground")  # line 43
        + event("explored", between=["L1", "L8"], mode="air")  # line 48
        + event("explored", between=["L12", "L13"], mode="air", by="uav1")  # line 53
        + event("explored", between=["L1", "L2"], mode="ground", by="uav1")  # line 59
        + event("lost", vehicle="H"),  # line 65
    )
    output = replan_fails(events, tmp_path / "out.toml")
    errors = [line.split(": error: ", 1)[1] for line in output.splitlines() if ": error: " in line]
    assert errors == [
        "event[0].obstacle: obstacle 'o1' is secured before it is detected (event[1], line 7);"
        " put the detection first",
        "event[2].obstacle: obstacle 'o1' is detected twice (first at event[1], line 7)",
        "event[3].obstacle: obstacle 'o7' was never detected (known: o1);"
        " add a 'detected' event before this one",
        "event[4].obstacle: name 'L5' is already used by a location: choose a new name",
        "event[5].by: 'H' is not a robot (Humans)",
        "event[7].vehicle: vehicle 'ugv1' was lost (event[6], line 34)",
        "event[8].mode: no robot of the mission explores by ground",
        "event[9].between: no edge between 'L1' and 'L8'",
        "event[11].mode: uav1 (UAV) does not explore by ground (it explores by air)",
        "event[12].vehicle: only robots can be lost: 'H' is a human group (Humans)",
    ]
    assert f"{events}:3:1: error: event[0].obstacle" not in output  # values, not headers
    assert f"{events}:5:12: error: event[0].obstacle" in output


def test_more_contradictions(tmp_path: Path, write_file: WriteFile) -> None:
    events = write_file(
        "e.toml",
        STEP1_HEAD
        + "\n"
        + event("explored", between=["L12", "L13"], mode="ground")
        + event("secured", obstacle="o1")
        + event("secured", obstacle="o1"),
    )
    output = replan_fails(events, tmp_path / "out.toml", mission=STEPS / "step2.toml")
    assert "mission: these events follow mission 'cohoma-step1', not 'cohoma-step2'" in output
    assert (
        "event[0].between: edge L12–L13 cannot be explored by ground: UGV may not use it"
        " (allowed: UAV)" in output
    )
    assert "event[2].obstacle: obstacle 'o1' is already secured (event[1], line 8)" in output
    secured = tmp_path / "secured.toml"
    text = (STEPS / "step2.toml").read_text(encoding="utf-8")
    secured.write_text(text.replace("secured = false", "secured = true"), encoding="utf-8")
    again = write_file("f.toml", event("secured", obstacle="o1"))
    output = replan_fails(again, tmp_path / "out.toml", mission=secured)
    assert "event[0].obstacle: obstacle 'o1' is already secured (in the mission)" in output


def test_an_objective_that_can_no_longer_be_reached(tmp_path: Path, write_file: WriteFile) -> None:
    text = (STEPS / "step1.toml").read_text(encoding="utf-8")
    for edge in ('["L4", "L13"], length = 2', '["L13", "L9"], length = 3'):
        text = text.replace(f"{edge} }}", f'{edge}, kinds = ["UAV"] }}')
    mission = tmp_path / "m.toml"
    mission.write_text(text, encoding="utf-8")
    events = write_file("e.toml", event("objective", vehicle="H", at="L13"))
    output = replan_fails(events, tmp_path / "out.toml", mission=mission)
    assert "the next mission would be invalid: objective.H: 'L13' can never be reached" in output


def test_shape_errors(tmp_path: Path, write_file: WriteFile) -> None:
    events = write_file(
        "e.toml",
        'mision = "x"\n\n'
        + event("found", vehicle="uav1")
        + event("explored", between=["L1", "L1"], mode=["air", "sea"])
        + event("detected", obstacle="2x", type="Trap")
        + '[[event]]\nvehicle = "uav1"\ncolour = "red"\n\n'
        + event("reported", vehicle="uav1", at="L2", colour="red"),
    )
    output = replan_fails(events, tmp_path / "out.toml")
    for expected in [
        f"{events}:1:10: error: mision: unknown key 'mision' (expected: mission, name, event)",
        f"{events}:4:8: error: event[0].kind: unknown event kind 'found' (known: reported,"
        " explored, detected, secured, lost, objective, battery)",
        f"{events}:9:11: error: event[1].between: self-loop: both ends are 'L1'",
        f"{events}:10:16: error: event[1].mode[1]: unknown exploration mode 'sea'"
        " (known: air, ground)",
        f"{events}:12:1: error: event[2]: missing key 'at' (a 'detected' event needs it)",
        f"{events}:14:12: error: event[2].obstacle: invalid name '2x'",
        f"{events}:17:1: error: event[3]: missing key 'kind' (one of: reported, explored,",
        f"{events}:25:10: error: event[4].colour: unknown key 'colour'"
        ' (expected for kind = "reported": kind, vehicle, at, note)',
    ]:
        assert expected in output, expected


def test_malformed_toml_is_positioned(tmp_path: Path, write_file: WriteFile) -> None:
    events = write_file("e.toml", '[[event]]\nkind = "reported"\nvehicle = uav1\n')
    output = replan_fails(events, tmp_path / "out.toml")
    assert output.startswith(f"{events}:3:11: error: invalid TOML: Invalid value")
    with pytest.raises(EventsError):
        parse_events("[[event]\n")


def test_a_missing_events_file(tmp_path: Path) -> None:
    output = replan_fails(tmp_path / "nope.toml", tmp_path / "out.toml")
    assert "cannot read events" in output


# ---------------------------------------------------------------- outputs


def test_never_overwrites_an_input(tmp_path: Path) -> None:
    mission, events = tmp_path / "m.toml", tmp_path / "e.toml"
    mission.write_bytes((STEPS / "step1.toml").read_bytes())
    events.write_bytes((STEPS / "events2.toml").read_bytes())
    before = (mission.read_bytes(), events.read_bytes())
    for out in (mission, events, tmp_path / "." / "m.toml"):
        for force in ([], ["--force"]):
            result = invoke("replan", mission, events, "-o", out, *force)
            assert result.exit_code == 1, result.output
            assert "inputs are never overwritten, even with --force" in result.output
    assert (mission.read_bytes(), events.read_bytes()) == before
    plan = tmp_path / "plan.json"
    plan.write_text("{}", encoding="utf-8")
    for out in (mission, plan):
        result = invoke("advance", mission, plan, "--until", "1", "-o", out, "--force")
        assert result.exit_code == 1 and "not overwritten" in result.output
    assert plan.read_text(encoding="utf-8") == "{}"


def test_an_existing_output_needs_force(tmp_path: Path) -> None:
    out = tmp_path / "next.toml"
    out.write_text("# mine\n", encoding="utf-8")
    args = ("replan", STEPS / "step1.toml", STEPS / "events2.toml", "-o", out)
    result = invoke(*args)
    assert result.exit_code == 1 and f"{out} exists; not overwritten" in result.output
    assert out.read_text(encoding="utf-8") == "# mine\n"
    assert invoke(*args, "--force").exit_code == 0
    assert load_mission(out) == load_mission(STEPS / "step2.toml")
    result = invoke("replan", STEPS / "step1.toml", STEPS / "events2.toml", "-o", tmp_path)
    assert result.exit_code == 1 and "is a directory" in result.output


# ---------------------------------------------------------------- bad plans and times


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ('{"plan": {"actions": [}', ":1:23: error: invalid JSON: Expecting value"),
        ("[1, 2]", "expected a JSON object"),
        ('{"schema": 1}', "no 'plan' (nor 'vehicles'): not a plan document"),
        ('{"plan": {"actions": 3}}', "plan: expected an object with an array 'actions'"),
        ('{"plan": {"actions": [{"name": "fly"}]}}', "plan.actions[0]: missing key 'args'"),
        (
            '{"plan": {"actions": [{"name": "fly", "args": ["uav1", 2], "start": 0, "end": 1}]}}',
            "plan.actions[0].args: expected an array of strings",
        ),
        (
            '{"plan": {"actions": [{"name": "fly", "args": [], "start": 3, "end": 1}]}}',
            "plan.actions[0]: expected numbers 'start' ≤ 'end'",
        ),
        ('{"unit_minutes": 0, "plan": {"actions": []}}', "unit_minutes: expected a positive"),
        ('{"unit_minutes": 2, "plan": {"actions": []}}', "the plan's time unit is 2 min"),
        (
            '{"plan": {"actions": [{"name": "fly", "args": ["uav1", "L1", "L5"],'
            ' "start": 0, "end": 4}, {"name": "fly", "args": ["uav1", "L2", "L6"],'
            ' "start": 4, "end": 6}]}}',
            "plan.actions[1]: fly(uav1, L2, L6) starts from L2, but uav1 is at L5 then",
        ),
    ],
)
def test_bad_plan_files(text: str, expected: str, tmp_path: Path) -> None:
    plan, out = tmp_path / "plan.json", tmp_path / "out.toml"
    plan.write_text(text, encoding="utf-8")
    result = invoke("advance", STEPS / "step1.toml", plan, "--until", "5", "-o", out)
    assert result.exit_code == 1, result.output
    assert expected in result.output
    assert not out.exists()


@pytest.mark.aries
def test_bad_times_and_a_plan_of_another_mission(step1_plan: Path, tmp_path: Path) -> None:
    out = tmp_path / "out.toml"
    result = invoke("advance", STEPS / "step1.toml", step1_plan, "--until", "-1", "-o", out)
    assert result.exit_code == 1 and "--until must be a minute ≥ 0, got -1" in result.output
    result = invoke("advance", STEPS / "step1.toml", step1_plan, "--until", "soon", "-o", out)
    assert result.exit_code == 2  # typer's usage error
    result = invoke("advance", STEPS / "step2.toml", step1_plan, "--until", "4", "-o", out)
    assert result.exit_code == 1
    assert "starts from L1, but uav1 is at L5 then: not a plan of this mission" in result.output
    assert not out.exists()
