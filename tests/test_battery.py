"""Batteries end to end: the mission's ``[batteries]`` (and its positioned errors), battery
events, the models' integer charges and recharges, the reference battery mission solved by
the real Aries, the validator naming the robot and the minute, the report's charge lines.

The battery reference mission (problems/cohoma/battery.toml), reasoned by hand
------------------------------------------------------------------------------
H walks L1 → L2 → L3 (the only way; 12 minutes per edge, 24 in all), and every edge it
walks must be explored by air (only uav1 can) and by ground (ugv1, no battery). uav1 has
100 Wh, a reserve of 20 Wh, and uses 12 Wh a minute flying or exploring; exploring an edge
takes 4 minutes (48 Wh). It recharges to full in 10 minutes at L4, 1 minute off L2.

* **Without batteries: 28.** H cannot start L1–L2 before it is explored (≥ 4), then walks
  24 minutes: ≥ 28; uav1 exploring L1–L2 (0–4) then L2–L3 (4–8) reaches it.
* **With batteries: 32.** Both explorations cost 96 Wh > 80 Wh spendable, so a recharge
  comes before the second one ends. Before the first one, it cannot help: uav1 starts
  full. So after the first exploration (≥ 4) uav1 flies to L4 (≥ 1 minute: from L2; from
  L1 5), recharges (10), flies to an end of the second edge (≥ 1: L4–L2), explores it (4):
  the second exploration ends ≥ 4 + 1 + 10 + 1 + 4 = 20. If it is L2–L3, H walks it after
  20: ≥ 32; if it is L1–L2, H walks both after 20: ≥ 44. The plan explore L1–L2 (0–4, 52
  Wh left), fly to L4 (40), recharge (05–15, 100), fly to L2 (88), explore L2–L3 (16–20,
  40), H walking L2–L3 20–32, reaches 32 and never goes below 40 Wh. So every 28 plan is
  impossible with batteries, and every plan recharges.
"""

from __future__ import annotations

import json
import re
from dataclasses import replace
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from tests.conftest import ROOT
from toolchain import pipeline
from toolchain.cli import app
from toolchain.mission import MissionError, load_mission, parse_mission, to_toml
from toolchain.mission.events import apply_events, parse_events
from toolchain.pipeline.planning import plan_text
from toolchain.render.cohoma import render_model

MISSION = ROOT / "problems" / "cohoma" / "battery.toml"
runner = CliRunner()

WITHOUT_BATTERIES = 28
WITH_BATTERIES = 32


def _text(tail: str = "") -> str:
    """The battery mission with its [batteries] section replaced by ``tail``."""
    text = MISSION.read_text(encoding="utf-8")
    return text[: text.index("[batteries]")] + tail


BATTERIES = """[batteries]
unit = "Wh"
charging = ["L4"]
recharge_duration = 10

[batteries.UAV]
capacity = 100
reserve = 20
move = 12
explore = 12
"""


# ------------------------------------------------------------------------ the mission


def test_the_mission_reads_each_robots_battery() -> None:
    mission = load_mission(MISSION)
    assert mission.batteries is not None
    assert mission.batteries.charging == ("L4",) and mission.batteries.unit == "Wh"
    uav = mission.battery("uav1")
    assert uav is not None and (uav.capacity, uav.reserve, uav.initial) == (100, 20, 100)
    assert uav.recharge_duration == 10
    assert mission.battery("ugv1") is None  # no table for UGV or ugv1: no battery
    assert mission.explore_use("uav1", ("L1", "L2")) == 48
    assert mission.move_use("uav1", Fraction(1), 1) == 12
    assert parse_mission(to_toml(mission)) == mission


def test_a_robots_table_overrides_its_kinds_and_rates_may_be_per_length() -> None:
    text = _text(
        BATTERIES
        + '\n[batteries.uav1]\ninitial = 70\nmove_per_length = "1/2"\nrecharge_duration = 7\n'
    )
    mission = parse_mission(text)
    b = mission.battery("uav1")
    assert b is not None and b.initial == 70 and b.capacity == 100
    assert b.move_per_length == Fraction(1, 2) and b.recharge_duration == 7
    assert mission.move_use("uav1", Fraction(3), 3) == 2  # ceil(3 / 2): whole units, up
    assert mission.explore_use("uav1", ("L1", "L2")) == 48  # its kind's per-minute rate
    assert parse_mission(to_toml(mission)) == mission


@pytest.mark.parametrize(
    ("edit", "line", "message"),
    [
        (("capacity = 100", "capacity = -5"), "capacity = -5", "capacity must not be negative"),
        (
            ("reserve = 20", "reserve = 120"),
            "reserve = 120",
            "uav1's reserve 120 is above its capacity 100",
        ),
        (
            ("reserve = 20", "reserve = 20\ninitial = 130"),
            "initial = 130",
            "uav1's initial charge 130 is out of range: from 0 to its capacity 100",
        ),
        (
            ('charging = ["L4"]', 'charging = ["L9"]'),
            'charging = ["L9"]',
            "unknown location 'L9' (known: L1…L4)",
        ),
        (("move = 12", "mvoe = 12"), "mvoe = 12", "unknown key 'mvoe' (expected: capacity,"),
        (("capacity = 100", "capacity = 99.5"), "capacity = 99.5", "whole number"),
        (("[batteries.UAV]", "[batteries.Humans]"), "[batteries.Humans]", "not a robot kind"),
        (("[batteries.UAV]", "[batteries.UAW]"), "[batteries.UAW]", "unknown key 'UAW'"),
        (
            ("recharge_duration = 10\n", ""),
            "[batteries.UAV]",
            "missing key 'recharge_duration'",
        ),
    ],
)
def test_bad_battery_input_is_a_positioned_error_and_exit_1(
    tmp_path: Path, edit: tuple[str, str], line: str, message: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(_text(BATTERIES.replace(*edit, 1)), encoding="utf-8")
    with pytest.raises(MissionError) as caught:
        load_mission(path)
    assert any(message in e.message for e in caught.value.errors), str(caught.value)
    result = runner.invoke(app, ["render", str(path), "-o", str(tmp_path / "out")])
    assert result.exit_code == 1, result.output
    number = path.read_text(encoding="utf-8").splitlines().index(line) + 1
    out = result.output
    assert re.search(rf"bad\.toml:{number}:\d+: error: .*{re.escape(message)}", out), out
    assert f"{number:>5} | {line}" in out and "^" in out, out  # the line and a caret
    assert "Traceback" not in out


def test_a_battery_event_sets_the_measured_level_and_a_bad_one_is_positioned() -> None:
    mission = load_mission(MISSION)
    events = parse_events('[[event]]\nkind = "battery"\nvehicle = "uav1"\nlevel = 55\n')
    applied = apply_events(mission, events)
    b = applied.mission.battery("uav1")
    assert b is not None and b.initial == 55
    assert "uav1's battery at 55 (was 100)" in applied.changes
    for bad, message in (
        ('vehicle = "uav1"\nlevel = 101', "level 101 is out of range: from 0 to its capacity 100"),
        ('vehicle = "ugv1"\nlevel = 5', "ugv1 has no battery in the mission"),
        ('vehicle = "uav1"\nlevel = "full"', "expected a whole number of battery units"),
    ):
        text = f'[[event]]\nkind = "battery"\n{bad}\n'
        with pytest.raises(MissionError) as caught:
            apply_events(mission, parse_events(text, "ev.toml"))
        assert message in str(caught.value) and "ev.toml:" in str(caught.value)


def test_a_lost_robot_takes_its_battery_with_it() -> None:
    mission = load_mission(MISSION)
    applied = apply_events(mission, parse_events('[[event]]\nkind = "lost"\nvehicle = "uav1"\n'))
    assert applied.mission.batteries is not None and applied.mission.batteries.robots == ()
    assert parse_mission(to_toml(applied.mission)) == applied.mission


# ------------------------------------------------------------------------ the models


def test_the_models_render_charges_as_integers_with_a_recharge() -> None:
    mission = load_mission(MISSION)
    for model in ("natural", "optimized"):
        domain, problem = render_model(mission, model, "battery.toml")
        assert "fluent integer charge(Robot r);" in domain
        assert "[start] charge(r) >= reserve(r) + explore_use(r, f, t);" in domain
        assert "[start] charge(r) :-= explore_use(r, f, t);" in domain
        assert "action recharge(Robot r, Location l)" in domain
        assert "explore_use(uav1, L1, L2) := 48;" in problem
        assert "[start] charge(uav1) := 100;" in problem and "charger(L4) := true;" in problem
        assert "capacity(ugv1) := 0;" in problem  # no battery: nothing to use or recharge
    # a mission without batteries renders as before (the committed step renderings check
    # every byte; here: nothing of batteries at all)
    step1 = load_mission(ROOT / "problems" / "cohoma" / "step1.toml")
    assert "charge" not in "".join(render_model(step1, "optimized", "step1.toml"))


def test_the_route_model_refuses_batteries_with_a_pointer(tmp_path: Path) -> None:
    result = runner.invoke(app, ["plan", str(MISSION), "--model", "route", "-q"])
    assert result.exit_code == 1
    assert "robots have batteries (uav1), which it does not plan yet" in result.output
    assert "use --model optimized" in result.output


# ------------------------------------------------------------------------ solving


def _levels(mission_path: Path, plan: Any) -> list[tuple[Fraction, int]]:
    """uav1's charge after each of its actions, computed here from the mission's numbers
    (not from the model or the validator): uses at the start, a recharge fills at its end."""
    mission = load_mission(mission_path)
    b = mission.battery("uav1")
    assert b is not None
    events: list[tuple[Fraction, int, str]] = []
    for a in plan.actions:
        if a.arguments[0] != "uav1":
            continue
        if a.name == "recharge":
            events.append((a.end, 0, "full"))
        elif a.name == "explore_air":
            events.append((a.start, mission.explore_use("uav1", a.arguments[1:]), "use"))
        elif a.name == "fly":
            minutes = mission.complete_graph("UAV")[tuple(a.arguments[1:])]
            events.append((a.start, b.move * minutes, "use"))
    level, out = b.initial, []
    for time, use, what in sorted(events, key=lambda e: e[0]):
        level = b.capacity if what == "full" else level - use
        out.append((time, level))
    return out


@pytest.fixture(scope="module")
def solved() -> Any:
    return pipeline.plan([MISSION], mode="optimal", timeout=120)  # route falls back: optimized


@pytest.mark.aries
def test_the_battery_mission_plans_with_a_recharge_and_validates(solved: Any) -> None:
    job = solved
    assert job.result.status == "optimal", job.result
    assert "which it does not plan yet" in str(job.operator.info["note"])
    assert abs(job.operator.makespan - WITH_BATTERIES) <= 1
    assert job.validation is not None and job.validation.valid
    recharges = [a for a in job.plan.actions if a.name == "recharge"]
    assert [a.arguments for a in recharges] == [("uav1", "L4")]
    levels = _levels(MISSION, job.plan)
    assert min(level for _, level in levels) >= 20, levels
    steps = [s.text for s in job.operator.timelines["uav1"]]
    assert "uav1 recharges at L4" in steps


LEAST_ENERGY = 120
"""The least battery use of a 32:00 plan, by hand: the UAV explores L1–L2 and L2–L3 by air,
4 min each at 12 Wh a minute (96 Wh); that is more than its 80 Wh above the reserve, so it
recharges once, and the charger L4 is a minute's flight off L2, the route's only place
near it: out and back, 24 Wh. The UGV has no battery. 96 + 24 = 120 Wh."""


@pytest.mark.aries
def test_the_energy_criterion_minimizes_the_total_battery_use(tmp_path: Path) -> None:
    text = MISSION.read_text(encoding="utf-8")
    assert text.count('[objective]\nH = "L3"') == 1
    path = tmp_path / "energy.toml"
    path.write_text(
        text.replace(
            '[objective]\nH = "L3"', '[objective]\nH = "L3"\nminimize = ["makespan", "energy"]'
        )
    )
    job = pipeline.plan([path], mode="optimal", timeout=120)
    assert abs(job.operator.makespan - WITH_BATTERIES) <= 1
    assert job.validation is not None and job.validation.valid
    _, energy = job.criteria
    assert energy.criterion == "energy" and energy.value == LEAST_ENERGY, energy
    assert energy.proven
    assert "at most one recharge between two steps of a robot" in energy.optimality
    assert f"\nenergy {LEAST_ENERGY} Wh (proven minimal" in plan_text(job)
    data = json.loads(plan_text(job, "json"))
    assert data["criteria"][1]["unit"] == "Wh" and data["criteria"][1]["value"] == LEAST_ENERGY


def test_energy_needs_batteries() -> None:
    text = (ROOT / "problems" / "cohoma" / "step1.toml").read_text(encoding="utf-8")
    bad = text.replace(
        'minimize = ["makespan", "robot_distance"]', 'minimize = ["makespan", "energy"]'
    )
    assert bad != text
    with pytest.raises(MissionError) as caught:
        parse_mission(bad, "step1.toml")
    assert "no [batteries] section" in str(caught.value)


@pytest.mark.aries
def test_without_batteries_the_same_mission_takes_28(tmp_path: Path) -> None:
    mission = replace(load_mission(MISSION), batteries=None)
    path = tmp_path / "no-batteries.toml"
    path.write_text(to_toml(mission), encoding="utf-8")
    job = pipeline.plan([path], model="optimized", mode="optimal", timeout=120)
    assert job.result.status == "optimal"
    assert abs(job.operator.makespan - WITHOUT_BATTERIES) <= 1
    route = pipeline.plan([path], mode="optimal", timeout=120)  # the default, route
    assert route.operator.info["verdict"] == "optimal"
    assert abs(route.operator.makespan - WITHOUT_BATTERIES) <= 1
    assert not any(a.name == "recharge" for a in job.plan.actions)
    # that plan, with the batteries, runs uav1 below its reserve
    assert min(level for _, level in _levels(MISSION, job.plan)) < 20


def _document(job: Any, tmp_path: Path) -> Path:
    path = tmp_path / "plan.json"
    path.write_text(plan_text(job, "json"), encoding="utf-8")
    return path


def _drained(document: Path, tmp_path: Path) -> Path:
    """The operator deletes the recharge (and its node) from the plan: uav1 explores L2–L3
    on what is left."""
    data = json.loads(document.read_text(encoding="utf-8"))
    plan = data["plan"]
    (recharge,) = [a for a in plan["actions"] if a["name"] == "recharge"]
    plan["actions"].remove(recharge)

    def strip(node: dict[str, Any]) -> dict[str, Any]:
        if "subtasks" in node:
            node["subtasks"] = [
                strip(n) for n in node["subtasks"] if n.get("action") != recharge["id"]
            ]
        return node

    plan["decomposition"] = [strip(n) for n in plan["decomposition"]]
    for timeline in data["vehicles"]:  # and from the operator's timelines
        timeline["steps"] = [s for s in timeline["steps"] if s["kind"] != "recharge"]
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


@pytest.mark.aries
def test_validate_rejects_an_edit_that_drains_the_battery(solved: Any, tmp_path: Path) -> None:
    document = _document(solved, tmp_path)
    ok = runner.invoke(app, ["validate", str(MISSION), str(document)])
    assert ok.exit_code == 0, ok.output
    edited = _drained(document, tmp_path)
    result = runner.invoke(app, ["validate", str(MISSION), str(edited)])
    assert result.exit_code == 1, result.output
    # 100 - 48 (L1-L2) - 12 (to L4) - 12 (back to L2) = 28, then L2-L3 takes 48 more
    (line,) = [s for s in result.output.splitlines() if "battery falls" in s]
    match = re.search(
        r"uav1's battery falls to (-?\d+) at (\d\d:\d\d) .*below its reserve 20", line
    )
    assert match, line
    assert match.group(1) == "-20"
    explore = next(
        a
        for a in solved.plan.actions
        if a.name == "explore_air" and set(a.arguments[1:]) == {"L2", "L3"}
    )
    minutes = int(explore.start)
    assert match.group(2).startswith(f"{minutes:02d}:"), (line, explore)


@pytest.mark.aries
def test_show_draws_each_robots_charge(solved: Any, tmp_path: Path) -> None:
    document = _document(solved, tmp_path)
    out = tmp_path / "report.svg"
    result = runner.invoke(app, ["show", str(MISSION), str(document), "-o", str(out)])
    assert result.exit_code == 0, result.output
    svg = out.read_text(encoding="utf-8")
    (chart,) = re.findall(r'<g class="battery"[^>]*>', svg)
    assert 'data-robot="uav1"' in chart and 'data-reserve="20"' in chart
    levels = re.search(r'data-levels="([^"]*)"', chart)
    assert levels is not None
    values = [float(p.split(":")[1]) for p in levels.group(1).split()]
    assert values[0] == 100 and 100 in values[1:] and min(values) == 40  # the recharge
    assert 'class="charge"' in svg and 'class="reserve"' in svg
    assert 'data-robot="ugv1"' not in svg  # no battery, no chart
    assert "bar recharge" in svg
    # the drained edit draws the fall below the reserve
    edited = _drained(document, tmp_path)
    out2 = tmp_path / "drained.html"
    result = runner.invoke(app, ["show", str(MISSION), str(edited), "-o", str(out2)])
    assert result.exit_code == 0, result.output
    assert 'data-lowest="-20"' in out2.read_text(encoding="utf-8")


@pytest.mark.aries
def test_advance_carries_the_levels_the_plan_leaves(solved: Any, tmp_path: Path) -> None:
    document = _document(solved, tmp_path)
    recharge = next(a for a in solved.plan.actions if a.name == "recharge")
    after = int(recharge.end) + 0  # the recharge has ended by then (cleaned times)
    out = tmp_path / "later.toml"
    result = runner.invoke(
        app, ["advance", str(MISSION), str(document), "--until", str(after), "-o", str(out)]
    )
    assert result.exit_code == 0, result.output
    b = load_mission(out).battery("uav1")
    assert b is not None and b.initial in (100, 88)  # full; or the flight back has started
    out0 = tmp_path / "start.toml"
    runner.invoke(app, ["advance", str(MISSION), str(document), "--until", "0", "-o", str(out0)])
    assert load_mission(out0).battery("uav1") == load_mission(MISSION).battery("uav1")


# ------------------------------------------------------------------------ HDDL 2.1


def test_batteries_go_to_hddl21_numeric_fluents_and_back(tmp_path: Path) -> None:
    """ANML → HDDL 2.1 (numeric fluents, decrease, assign, comparisons) → ANML: the same
    model as the HDDL read, and the HDDL form a fixed point."""
    from toolchain.anml.parser import parse_files as anml_files
    from toolchain.hddl.parser import parse_files as hddl_files
    from toolchain.hddl.parser import parse_text
    from toolchain.hddl.writer import write_domain, write_problem

    anml = [ROOT / "domains/cohoma/optimized.battery.anml", MISSION.with_suffix(".optimized.anml")]
    hddl = tmp_path / "hddl"
    pipeline.convert_files(anml, "hddl", hddl)
    domain = (hddl / "domain.hddl").read_text(encoding="utf-8")
    problem = (hddl / "problem.hddl").read_text(encoding="utf-8")
    assert ":numeric-fluents" in domain
    assert "(charge ?r - Robot) - number" in domain
    assert "(at start (>= (charge ?a) (+ (reserve ?a) (move_use ?a ?f ?t))))" in domain
    assert "(at start (decrease (charge ?a) (move_use ?a ?f ?t)))" in domain
    assert "(:durative-action recharge" in domain
    assert "(at end (assign (charge ?r) (capacity ?r)))" in domain
    assert "(= (charge uav1) 100)" in problem and "(= (reserve uav1) 20)" in problem
    assert "(= (explore_use uav1 L1 L2) 48)" in problem and "(charger L4)" in problem
    model = hddl_files([hddl / "domain.hddl", hddl / "problem.hddl"])
    assert parse_text(write_domain(model) + write_problem(model)) == model  # a fixed point
    back = tmp_path / "anml"
    pipeline.convert_files([hddl / "domain.hddl", hddl / "problem.hddl"], "anml", back)
    text = (back / "domain.anml").read_text(encoding="utf-8")
    assert "charge(r) :-= explore_use(r, f, t);" in text
    assert anml_files([back / "domain.anml", back / "problem.anml"]) == model
    again = tmp_path / "again"
    pipeline.convert_files([back / "domain.anml", back / "problem.anml"], "hddl", again)
    assert hddl_files([again / "domain.hddl", again / "problem.hddl"]) == model


@pytest.mark.aries
def test_the_battery_missions_hddl_plans_with_a_recharge(tmp_path: Path) -> None:
    anml = [ROOT / "domains/cohoma/optimized.battery.anml", MISSION.with_suffix(".optimized.anml")]
    pipeline.convert_files(anml, "hddl", tmp_path)
    files = [tmp_path / "domain.hddl", tmp_path / "problem.hddl"]
    job = pipeline.plan(files, mode="optimal", max_depth=6, timeout=120)
    assert job.result.status == "optimal" and WITH_BATTERIES <= job.result.makespan < 33
    assert job.validation is not None and job.validation.valid
    assert [a.arguments for a in job.plan.actions if a.name == "recharge"] == [("uav1", "L4")]
    # the validator reads the battery from HDDL's functions too (a reserve nothing changes)
    levels = [level for _, level, _ in job.validation.charges["uav1"]]
    assert levels[0] == 100 and min(levels) == 40 and 100 in levels[1:]


def test_replan_carries_a_measured_level_into_the_next_mission(tmp_path: Path) -> None:
    events = ROOT / "problems" / "cohoma" / "events-battery.toml"
    out = tmp_path / "next.toml"
    result = runner.invoke(app, ["replan", str(MISSION), str(events), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "uav1's battery at 45 (was 100)" in result.output
    nxt = load_mission(out)
    b = nxt.battery("uav1")
    assert b is not None and b.initial == 45 and b.reserve == 20
    assert nxt.vehicle("uav1").at == "L2" and nxt.is_explored(("L1", "L2"), "air")


def test_a_per_length_use_counts_the_length_each_model_moves() -> None:
    """Optimized: a move of the complete graph travels, of the fastest ways, a shortest one
    (as the distance criteria count it); natural: one edge."""
    mission = parse_mission(_text(BATTERIES.replace("move = 12", 'move_per_length = "5/2"')))
    optimized = render_model(mission, "optimized", "b.toml")[1]
    assert "move_use(uav1, L1, L3) := 20;" in optimized  # 8 length units (L1–L2–L3) × 5/2
    assert "move_use(uav1, L1, L4) := 13;" in optimized  # ceil(5 × 5/2)
    natural = render_model(mission, "natural", "b.toml")[1]
    assert "move_use(uav1, L1, L2) := 10;" in natural and "move_use(uav1, L1, L3)" not in natural
