"""Tests of the independent plan validator (toolchain/validate).

* the semantics on small fixtures (tests/fixtures/validate): durations with wildcard values,
  the epsilon convention, transitions, conflicts, interference, open intervals, conditional
  and timed effects, goals, the decomposition and its schedule;
* plan files and `hanml validate`;
* operator edits of real Aries plans of the reference mission, `hanml plan`'s verdict;
* cross-checks with unified-planning's and Aries's own validators, and a property test
  that mutates a real plan.

Aries's own validator (aries-val) on steps 2 and 3 is marked ``slow`` (``make test-slow``).
"""

from __future__ import annotations

import copy
import json
import warnings
from collections.abc import Callable, Iterator
from dataclasses import replace
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from tests.conftest import FIXTURES, ROOT, examples
from toolchain import pipeline, present
from toolchain.anml.parser import parse_files, parse_sources
from toolchain.chronicles.model import Model
from toolchain.cli import app
from toolchain.convert import Conversion, convert
from toolchain.diagnostics import HanmlError
from toolchain.document import read_json, read_plan, read_text
from toolchain.plan import DecompositionNode, Plan, TimedAction
from toolchain.validate import EXIT_INVALID_PLAN, Violation, check_plan, validate

HERE = FIXTURES / "validate"
STEPS = ROOT / "problems" / "cohoma"
runner = CliRunner()


def act(ident: str, call: str, start: str | int, duration: str | int) -> TimedAction:
    """``act("a1", "go r1 A B", 0, 3)``."""
    name, *args = call.split()
    return TimedAction(ident, Fraction(str(start)), Fraction(str(duration)), name, tuple(args))


def plan_of(*actions: TimedAction) -> Plan:
    return Plan(tuple(actions))


def text_of(violations: list[Violation]) -> str:
    return "\n".join(v.message for v in violations)


def kinds(violations: list[Violation]) -> set[str]:
    return {v.kind for v in violations}


@pytest.fixture(scope="module")
def basics() -> Model:
    return parse_files([HERE / "basics.anml", HERE / "basics_problem.anml"])


def with_problem(extra: str) -> Model:
    """basics.anml with its problem and extra problem statements."""
    problem = (HERE / "basics_problem.anml").read_text(encoding="utf-8") + extra
    return parse_sources(
        [("basics.anml", (HERE / "basics.anml").read_text(encoding="utf-8")), ("p", problem)]
    )


SEEN_B = act("g", "look r2 B", 0, 1)
"""r2 starts at B: looking there reaches the goal [end] seen(B)."""


# ------------------------------------------------------------------------ semantics


def test_a_valid_plan_has_no_violation(basics: Model) -> None:
    plan = plan_of(act("a1", "go r1 A B", 0, 3), act("a2", "look r1 B", "3.5", 2))
    report = check_plan(basics, plan)
    assert report.valid and report.violations == ()
    assert report.actions == 2 and report.makespan == Fraction(11, 2)
    assert not report.notes  # a flat model: nothing left unchecked


def test_durations_use_the_most_specific_value(basics: Model) -> None:
    # dist(*, *, *) := 5; dist(r2, *) := 4; dist(r1, A, B) := 3
    wrong = validate(basics, plan_of(SEEN_B, act("a1", "go r1 A B", 0, 5)))
    assert kinds(wrong) == {"duration"}
    assert text_of(wrong) == (
        "go(r1, A, B) at 00:00–05:00 lasts 05:00, but its duration must be "
        "dist(r1, A, B) = 3 (03:00)"
    )
    # the trailing wildcard covers every remaining parameter, and beats (*, *, *)
    assert validate(basics, plan_of(SEEN_B, act("a", "go r2 B C", 2, 4))) == []
    assert "= 4 (04:00)" in text_of(validate(basics, plan_of(SEEN_B, act("a", "go r2 B C", 2, 5))))
    bounds = validate(basics, plan_of(act("g", "look r2 B", 0, 4)))
    assert text_of(bounds) == (
        "look(r2, B) at 00:00–04:00 lasts 04:00, but its duration must satisfy "
        "duration >= 1 and duration <= 3"
    )


def test_an_effect_is_visible_strictly_after_its_time(basics: Model) -> None:
    """go(r1, A, B) over 0–3 leaves at(r1) undetermined in ]0, 3]: a look at exactly 3 does
    not see B; any positive delay is enough (no planner epsilon)."""
    at_three = validate(basics, plan_of(act("a1", "go r1 A B", 0, 3), act("a2", "look r1 B", 3, 1)))
    assert kinds(at_three) == {"condition"}
    assert text_of(at_three) == (
        "look(r1, B) at 03:00–04:00 needs at(r1) == B from 03:00 to 04:00, but at(r1) is "
        "changing at 03:00: go(r1, A, B) changes it over 00:00–03:00"
    )
    just_after = plan_of(act("a1", "go r1 A B", 0, 3), act("a2", "look r1 B", "3.001", 1))
    assert validate(basics, just_after) == []


def test_open_and_closed_bounds(basics: Model) -> None:
    on = act("s", "switch_on", 0, 1)
    # (start, end] lit: shoot at exactly 1 reads the light just after 1, when it is on
    assert validate(basics, plan_of(SEEN_B, on, act("x", "shoot r2 B", "1", 1))) == []
    early = validate(basics, plan_of(SEEN_B, on, act("x", "shoot r2 B", "0.5", 1)))
    assert text_of(early) == (
        "shoot(r2, B) at 00:30–01:30 needs lit from 00:30 to 01:30, but it only holds after "
        "01:00 (switch_on() ends at 01:00)"
    )


def test_a_state_variable_is_undetermined_during_a_move(basics: Model) -> None:
    plan = plan_of(SEEN_B, act("a", "go r2 B C", "1.5", 4), act("b", "look r2 B", 2, 1))
    violations = validate(basics, plan)
    assert text_of(violations) == (
        "look(r2, B) at 02:00–03:00 needs at(r2) == B from 02:00 to 03:00, but at(r2) is "
        "changing at 02:00: go(r2, B, C) changes it over 01:30–05:30"
    )


def test_overlapping_or_touching_changes_conflict(basics: Model) -> None:
    touching = validate(
        basics, plan_of(SEEN_B, act("a", "go r1 A B", 0, 3), act("b", "go r1 B A", 3, 5))
    )
    assert "conflict" in kinds(touching)
    assert (
        "go(r1, A, B) (00:00–03:00) and go(r1, B, A) (03:00–08:00) both change at(r1) at "
        "03:00, one right as the other ends: its value would be undetermined" in text_of(touching)
    )
    overlapping = validate(
        basics, plan_of(SEEN_B, act("a", "go r1 A B", 0, 3), act("b", "go r1 B A", 2, 5))
    )
    assert "both change at(r1) over 02:00–03:00" in text_of(overlapping)
    # the humans' view: two looks at once are fine (they only read), the same place twice too
    assert validate(basics, plan_of(SEEN_B, act("c", "look r2 B", 0, 2))) == []


def test_a_change_at_the_instant_a_condition_is_read_interferes(basics: Model) -> None:
    """The change is not inside the condition's interval (the value checks pass) but at its
    very end: the order of the two events is not determined."""
    plan = plan_of(
        act("a", "go r1 A B", 0, 3),
        act("b", "look r1 B", "3.5", 2),
        act("c", "go r1 B A", "5.5", 5),
    )
    violations = validate(basics, plan)
    assert kinds(violations) == {"interference"}
    assert text_of(violations) == (
        "look(r1, B) at 03:30–05:30 needs at(r1) == B from 03:30 to 05:30, and go(r1, B, A) "
        "changes at(r1) at 05:30–10:30, the very instant it is read: the order of the two is "
        "not determined (separate them in time)"
    )
    later = replace(plan, actions=(*plan.actions[:2], act("c", "go r1 B A", "5.6", 5)))
    assert validate(basics, later) == []


def test_conditional_effects_are_decided_at_their_guard() -> None:
    model = with_problem("[end] photos == 1;\n")
    base = (SEEN_B, act("s", "switch_on", 0, 1))
    # seen(B) holds from just after 1: the guard [start] seen(B) of a shoot at 1.5 holds
    assert validate(model, plan_of(*base, act("x", "shoot r2 B", "1.5", 1))) == []
    # at exactly 1 it does not (the look's effect is not visible yet): no photo
    missed = validate(model, plan_of(*base, act("x", "shoot r2 B", 1, 1)))
    assert kinds(missed) == {"goal"}
    assert "the problem needs [end] photos == 1" in text_of(missed)


def test_timed_initial_effects() -> None:
    model = with_problem("[10] lit := true;\n")
    assert validate(model, plan_of(SEEN_B, act("x", "shoot r2 B", 10, 1))) == []
    early = validate(model, plan_of(SEEN_B, act("x", "shoot r2 B", 9, 1)))
    assert "only holds after 10:00 (the problem sets lit at 10:00)" in text_of(early)


def test_goals_hold_at_the_end(basics: Model) -> None:
    violations = validate(basics, plan_of(act("a", "go r1 A B", 0, 3)))
    assert kinds(violations) == {"goal"}
    assert text_of(violations).startswith("the problem needs [end] seen(B)")
    assert "never holds" in text_of(violations)


def test_unknown_names_types_and_arities(basics: Model) -> None:
    cases = {
        act("a", "goo r1 A B", 0, 3): "goo(r1, A, B) at 00:00–03:00: the domain has no action "
        "'goo' (did you mean go?)",
        act("a", "go r1 A", 0, 3): "go(r1, A) at 00:00–03:00: go takes 3 argument(s), the plan "
        "gives 2",
        act("a", "go r1 A Q", 0, 3): "go(r1, A, Q) at 00:00–03:00: there is no object 'Q'",
        act("a", "go A A B", 0, 3): "go(A, A, B) at 00:00–03:00: A is a Place, but r must be a "
        "Robot",
    }
    for action, message in cases.items():
        found = validate(basics, plan_of(SEEN_B, action))
        assert kinds(found) == {"action"} and text_of(found) == message


# ------------------------------------------------------------------------ hierarchy


@pytest.fixture(scope="module")
def hierarchy() -> Model:
    return parse_files([HERE / "hierarchy.anml", HERE / "hierarchy_problem.anml"])


@pytest.fixture(scope="module")
def served() -> Plan:
    """A valid plan of hierarchy.anml, with its decomposition."""
    return read_plan(HERE / "hierarchy_plan.json").plan


def retime(plan: Plan, ident: str, start: str) -> Plan:
    return replace(
        plan,
        actions=tuple(
            replace(a, start=Fraction(start)) if a.id == ident else a for a in plan.actions
        ),
    )


def edit_nodes(plan: Plan, change: Callable[[DecompositionNode], DecompositionNode | None]) -> Plan:
    """The plan with every decomposition node passed through ``change`` (None: removed)."""

    def walk(node: DecompositionNode) -> DecompositionNode | None:
        kept = tuple(c for c in (walk(child) for child in node.children) if c is not None)
        return change(replace(node, children=kept))

    roots = tuple(r for r in (walk(root) for root in plan.decomposition) if r is not None)
    return replace(plan, decomposition=roots)


def test_a_valid_decomposition(hierarchy: Model, served: Plan) -> None:
    report = check_plan(hierarchy, served)
    assert report.valid and report.hierarchy_checked and not report.notes


def test_a_method_delay_is_checked(hierarchy: Model, served: Plan) -> None:
    # serve_it: end(s2) + 2 <= start(s3); work(r1, B) ends at 5.1, so the rest may not start
    # before 7.1
    violations = validate(hierarchy, retime(served, "a3", "6.5"))
    assert kinds(violations) == {"decomposition"}
    assert text_of(violations) == (
        "the start of rest(r1) is at 06:30, but must be at 07:06 or later: serve_it(r1, B) "
        "requires end(s2) + 2 <= start(s3) (from the end of work(r1, B), at 05:06)"
    )
    assert validate(hierarchy, retime(served, "a3", "7.1")) == []


def test_the_problem_orders_its_tasks(hierarchy: Model, served: Plan) -> None:
    # end(g1) < start(g2): g1 ends with its rest at 8.1; g2 starts with its move
    violations = validate(hierarchy, retime(served, "a4", "8.1"))
    assert "the problem requires end(g1) < start(g2)" in text_of(violations)
    assert "just after 08:06 or later" in text_of(violations)
    assert validate(hierarchy, retime(served, "a4", "8.11")) == []


def test_every_subtask_is_refined(hierarchy: Model, served: Plan) -> None:
    missing = validate(hierarchy, edit_nodes(served, lambda n: None if n.id == "g1/s3" else n))
    assert sorted(text_of(missing).splitlines()) == [
        "rest(r1) at 07:06–08:06 is not in the decomposition: no task of the problem asks for it",
        "serve_it(r1, B) needs its subtask s3: rest(r1), but the decomposition has no g1/s3",
    ]
    no_root = validate(hierarchy, edit_nodes(served, lambda n: None if n.id == "g2" else n))
    assert (
        "the problem needs its subtask g2: serve(r1, A), but the decomposition has no g2"
        in text_of(no_root)
    )
    assert text_of(no_root).count("is not in the decomposition") == 3


def test_methods_and_their_arguments(hierarchy: Model, served: Plan) -> None:
    def method(ident: str, **changes: Any) -> Plan:
        return edit_nodes(served, lambda n: replace(n, **changes) if n.id == ident else n)

    assert text_of(validate(hierarchy, method("g1", method="serve_that"))) == (
        "serve(r1, B) [g1]: there is no method 'serve_that' (did you mean serve_it?)"
    )
    assert text_of(validate(hierarchy, method("g1", method="reach_go"))) == (
        "serve(r1, B) [g1]: the method reach_go refines reach, not serve"
    )
    wrong = validate(hierarchy, method("g1/s1", method_arguments=("r1", "B", "B")))
    assert text_of(wrong) == (
        "g1/s1/s1 is go(r1, A, B), but reach_go(r1, B, B) asks for s1: go(r1, B, B)"
    )
    assert "refines reach(r1, A), not reach(r1, B)" in text_of(
        validate(hierarchy, method("g1/s1", method_arguments=("r1", "A", "A")))
    )
    twice = edit_nodes(served, lambda n: replace(n, action="a1") if n.id == "g2/s1/s1" else n)
    assert "appears 2 times in the decomposition" in text_of(validate(hierarchy, twice))
    ghost = edit_nodes(served, lambda n: replace(n, action="a9") if n.id == "g1/s3" else n)
    assert "g1/s3 is the action a9, which is not in the plan" in text_of(validate(hierarchy, ghost))


def test_a_method_condition_must_hold_at_some_time(hierarchy: Model, served: Plan) -> None:
    """reach_here(r1, B) says r1 is at B already: it never is before the work, which has to
    wait for it, and the work's own condition fails."""

    def here(node: DecompositionNode) -> DecompositionNode | None:
        if node.id == "g1/s1":
            return replace(node, method="reach_here", method_arguments=("r1", "B"), children=())
        return node

    plan = edit_nodes(served, here)
    plan = replace(plan, actions=tuple(a for a in plan.actions if a.id != "a1"))
    violations = validate(hierarchy, plan)
    assert "reach_here(r1, B) needs [all] at(r1) == B" in text_of(violations)
    assert "work(r1, B) at 02:06–05:06 needs at(r1) == B" in text_of(violations)


def test_without_a_decomposition_the_hierarchy_is_not_checked(
    hierarchy: Model, served: Plan
) -> None:
    report = check_plan(hierarchy, replace(served, decomposition=()))
    assert report.valid and not report.hierarchy_checked
    assert report.notes == (
        "the plan has no decomposition: the hierarchy was not checked (the actions, their "
        "conditions and effects, and the goals were)",
    )
    # the goal is still checked
    short = replace(served, actions=served.actions[:3], decomposition=())
    assert "the problem needs [end] done(A)" in text_of(validate(hierarchy, short))


# ------------------------------------------------------------------------ plan files


def test_the_text_format(tmp_path: Path) -> None:
    document = read_plan(HERE / "basics_plan.txt")
    assert document.format == "text"
    assert [str(a) for a in document.plan.actions] == [
        "0: go(r1, A, B) [3]",
        "3.5: look(r1, B) [2]",
    ]
    assert read_text("1/2: (switch_on)\n").plan.actions[0] == act("a1", "switch_on", "0.5", 0)
    bad = tmp_path / "bad.txt"
    bad.write_text("0: go(r1, A, B) [3]\n\n3.5 look(r1, B) [2]\n", encoding="utf-8")
    with pytest.raises(HanmlError) as error:
        read_plan(bad)
    (diagnostic,) = error.value.diagnostics
    assert diagnostic.span is not None and (diagnostic.span.line, diagnostic.span.column) == (3, 1)
    result = runner.invoke(
        app, ["validate", str(HERE / "basics.anml"), str(HERE / "basics_problem.anml"), str(bad)]
    )
    assert result.exit_code == 1
    assert f"{bad}:3:1: error: expected 'START: name(args) [DURATION]'" in result.output
    assert "3.5 look(r1, B) [2]" in result.output and "^^^" in result.output


def test_ipc_names_match_ignoring_case(tmp_path: Path) -> None:
    lower = tmp_path / "lower.txt"
    lower.write_text("0.0: (go r1 a b) [3.0]\n3.5: (look r1 b) [2.0]\n", encoding="utf-8")
    files = [str(HERE / "basics.anml"), str(HERE / "basics_problem.anml")]
    result = runner.invoke(app, ["validate", *files, str(lower)])
    assert result.exit_code == 0, result.output
    assert "note: names matched ignoring case: a as A, b as B" in result.output
    assert result.output.endswith("valid: 2 actions, makespan 05:30, minimal\n")


def test_the_json_document_and_its_operator_view() -> None:
    data = json.loads((HERE / "hierarchy_plan.json").read_text(encoding="utf-8"))
    assert read_json(json.dumps(data)).plan == read_json(json.dumps(data["plan"])).plan
    # an operator edited what they see (a step of the timelines), not the plan: rejected
    step = {"actions": [{"name": "rest", "args": ["r1"], "start": 9, "end": 10}]}
    data["vehicles"] = [{"name": "r1", "steps": [step]}]
    document = read_json(json.dumps(data))
    (problem,) = document.problems
    assert problem.startswith(
        "the operator timelines ('vehicles') do not show the plan's actions ('plan.actions'): "
        "shown but not planned: rest(r1) 9–10, planned but not shown: go(r1, A, B) 0–2"
    )
    only_view = read_json(json.dumps({"vehicles": data["vehicles"]}))
    assert [a.call for a in only_view.plan.actions] == ["rest(r1)"] and only_view.notes
    for text, message in [
        ("[]", "expected a JSON object"),
        ('{"plan": {"actions": [{"name": "go"}]}}', "plan.actions[0]: missing key 'args'"),
        ('{"plan": {"actions": [], "decomposition": [{"id": 3}]}}', "decomposition[0].id"),
        ('{"schema": 1}', "no 'plan' (nor 'vehicles')"),
    ]:
        with pytest.raises(HanmlError) as error:
            read_json(text, "p.json")
        assert message in str(error.value)


def test_hanml_validate_on_planning_files(tmp_path: Path) -> None:
    files = [str(HERE / "hierarchy.anml"), str(HERE / "hierarchy_problem.anml")]
    good = runner.invoke(app, ["validate", *files, str(HERE / "hierarchy_plan.json")])
    assert good.exit_code == 0 and good.output == "valid: 6 actions, makespan 16:18, minimal\n"
    data = json.loads((HERE / "hierarchy_plan.json").read_text(encoding="utf-8"))
    data["plan"]["actions"][2]["start"], data["plan"]["actions"][2]["end"] = 6.5, 7.5
    edited = tmp_path / "edited.json"
    edited.write_text(json.dumps(data), encoding="utf-8")
    bad = runner.invoke(app, ["validate", *files, str(edited)])
    assert bad.exit_code == 1
    assert bad.output.startswith("invalid: 1 violation\n  - the start of rest(r1) is at 06:30")
    usage = runner.invoke(app, ["validate", str(edited)])
    assert usage.exit_code == 1 and "validate takes MISSION.toml PLAN" in usage.output


# ----------------------------------------------------------- real plans of the mission


@pytest.fixture(scope="module")
def step1(step1_optimal: pipeline.PlanJob) -> pipeline.PlanJob:
    return step1_optimal  # tests/conftest.py's, solved once for the session


@pytest.fixture(scope="module")
def step1_document(step1: pipeline.PlanJob) -> dict[str, Any]:
    return json.loads(present.json_text(step1.operator, step1.plan))


def nodes(part: dict[str, Any]) -> Iterator[dict[str, Any]]:
    stack = list(part["decomposition"])
    while stack:
        node = stack.pop()
        yield node
        stack.extend(node.get("subtasks", []))


def edited(document: dict[str, Any], change: Callable[[dict[str, Any]], None]) -> dict[str, Any]:
    """A copy of the document whose plan part was edited; its operator view is dropped (the
    validator reads the plan part, docs/validate.md)."""
    out = copy.deepcopy(document)
    out.pop("vehicles")
    change(out["plan"])
    return out


def hanml_validate(tmp_path: Path, mission: Path, document: dict[str, Any]) -> Any:
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(document), encoding="utf-8")
    return runner.invoke(app, ["validate", str(mission), str(path)])


@pytest.mark.aries
def test_hanml_plan_validates_every_plan(step1: pipeline.PlanJob, tmp_path: Path) -> None:
    assert step1.validation is not None and step1.validation.valid
    assert step1.validation.hierarchy_checked and step1.violations == ()
    result = hanml_validate(
        tmp_path, STEPS / "step1.toml", json.loads(present.json_text(step1.operator, step1.plan))
    )
    assert result.exit_code == 0, result.output
    count = len(step1.plan.actions)
    assert result.output.startswith(f"valid: {count} actions, makespan 28:")


@pytest.mark.aries
def test_the_cli_prints_the_verdict_last(
    step1: pipeline.PlanJob, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``hanml plan`` on the module's real solve of step 1 (the same options; the CLI's job
    handed back, not solved a second time)."""
    asked: list[dict[str, Any]] = []

    def plan(inputs: list[Path], **options: Any) -> pipeline.PlanJob:
        asked.append(options)
        assert inputs == [STEPS / "step1.toml"]
        return step1

    monkeypatch.setattr(pipeline, "plan", plan)
    args = ["plan", str(STEPS / "step1.toml"), "-m", "optimized", "--mode", "optimal"]
    args += ["--max-depth", "6", "-q"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    (options,) = asked
    assert (options["model"], options["mode"], options["max_depth"]) == ("optimized", "optimal", 6)
    assert result.output.endswith("\nvalidated: the plan is valid\n")


@pytest.mark.aries
def test_an_invalid_planner_plan_is_a_loud_error(monkeypatch: pytest.MonkeyPatch) -> None:
    """Fault injection: the real Aries solves, then the plan loses the exploration the humans
    need before it reaches the validator (a planner or encoding bug)."""
    import toolchain.solve as solving

    real = solving.solve

    def broken(*args: Any, **kwargs: Any) -> solving.SolveResult:
        result = real(*args, **kwargs)
        assert result.plan is not None
        kept = tuple(a for a in result.plan.actions if a.name != "explore_ground")
        result.plan = replace(result.plan, actions=kept)
        return result

    monkeypatch.setattr(solving, "solve", broken)
    jobs: list[pipeline.PlanJob] = []
    planning = pipeline.plan

    def plan(*args: Any, **kwargs: Any) -> pipeline.PlanJob:
        jobs.append(planning(*args, **kwargs))
        return jobs[-1]

    monkeypatch.setattr(pipeline, "plan", plan)
    args = ["plan", str(STEPS / "step1.toml"), "-m", "optimized", "--mode", "optimal"]
    args += ["--max-depth", "6", "-q"]
    result = runner.invoke(app, args)
    assert result.exit_code == EXIT_INVALID_PLAN == 8
    assert "error: the planner's plan is invalid" in result.output
    assert "needs explored_ground(" in result.output
    assert "Plan for" not in result.output  # nobody gets to see it as a plan
    (job,) = jobs  # --raw prints the same job so (its wiring: tests/test_cli_wiring.py)
    raw = pipeline.plan_output(job, "raw")
    assert raw.code == 8 and raw.out.startswith("actions:\n")


@pytest.mark.aries
def test_edit_a_ugv_given_an_air_exploration(
    step1_document: dict[str, Any], tmp_path: Path
) -> None:
    def give_to_ugv(part: dict[str, Any]) -> None:
        air = next(a for a in part["actions"] if a["name"] == "explore_air")
        air["args"][0] = "ugv1"
        for node in nodes(part):
            if node.get("action") == air["id"]:
                node["args"][0] = "ugv1"

    result = hanml_validate(tmp_path, STEPS / "step1.toml", edited(step1_document, give_to_ugv))
    assert result.exit_code == 1
    assert "needs can_explore_air(ugv1, " in result.output
    assert "but it is false in the problem" in result.output


@pytest.mark.aries
def test_edit_a_walk_moved_before_its_exploration(
    step1_document: dict[str, Any], tmp_path: Path
) -> None:
    actions = step1_document["plan"]["actions"]
    walk = min((a for a in actions if a["name"] == "walk"), key=lambda a: a["start"])
    edge = {walk["args"][1], walk["args"][2]}
    explored = min(
        a["end"] for a in actions if a["name"].startswith("explore") and set(a["args"][1:]) == edge
    )

    def earlier(part: dict[str, Any]) -> None:
        for action in part["actions"]:
            if action["id"] == walk["id"]:
                action["start"] = max(0, explored - 2)
                action["end"] = action["start"] + walk["end"] - walk["start"]

    result = hanml_validate(tmp_path, STEPS / "step1.toml", edited(step1_document, earlier))
    assert result.exit_code == 1
    start = present.clock(Fraction(str(max(0, explored - 2))))
    assert f"walk({', '.join(walk['args'])}) at {start}–" in result.output
    # the exploration marks its edge by a transition (the exploration lock): the edge is
    # not explored yet, it is being explored
    assert "is changing at" in result.output and "changes it over" in result.output


@pytest.mark.aries
def test_edit_an_exploration_deleted(step1_document: dict[str, Any], tmp_path: Path) -> None:
    actions = step1_document["plan"]["actions"]
    walk = min((a for a in actions if a["name"] == "walk"), key=lambda a: a["start"])
    edge = {walk["args"][1], walk["args"][2]}
    ground = next(
        a for a in actions if a["name"] == "explore_ground" and set(a["args"][1:]) == edge
    )

    def delete(part: dict[str, Any]) -> None:
        part["actions"] = [a for a in part["actions"] if a["id"] != ground["id"]]
        for node in nodes(part):
            node["subtasks"] = [
                c for c in node.get("subtasks", []) if c.get("action") != ground["id"]
            ]

    result = hanml_validate(tmp_path, STEPS / "step1.toml", edited(step1_document, delete))
    assert result.exit_code == 1
    f, t = walk["args"][1], walk["args"][2]
    assert f"needs explored_ground({f}, {t})" in result.output
    assert "does not hold" in result.output
    assert "the decomposition has no" in result.output  # its explore_once lost its action


@pytest.mark.aries
def test_edit_only_the_operator_view_is_rejected(
    step1_document: dict[str, Any], tmp_path: Path
) -> None:
    document = copy.deepcopy(step1_document)
    step = document["vehicles"][0]["steps"][0]
    step["actions"][0]["start"] += 1
    result = hanml_validate(tmp_path, STEPS / "step1.toml", document)
    assert result.exit_code == 1
    assert "the operator timelines ('vehicles') do not show the plan's actions" in result.output


@pytest.fixture(scope="module")
def two_uavs() -> pipeline.PlanJob:
    return pipeline.plan([HERE / "step1_two_uavs.toml"], mode="optimal")


@pytest.mark.aries
def test_edit_explorations_given_to_the_other_uav(
    two_uavs: pipeline.PlanJob, tmp_path: Path
) -> None:
    """uav1 and uav2 swap their work (both start at L1 and fly alike): the actions and the
    decomposition are edited consistently, and the plan stays valid."""
    document = json.loads(present.json_text(two_uavs.operator, two_uavs.plan))
    swap = {"uav1": "uav2", "uav2": "uav1"}
    mission = HERE / "step1_two_uavs.toml"

    def reassign(part: dict[str, Any]) -> None:
        for action in part["actions"]:
            action["args"] = [swap.get(x, x) for x in action["args"]]
        for node in nodes(part):
            node["args"] = [swap.get(x, x) for x in node["args"]]
            node["method_args"] = [swap.get(x, x) for x in node.get("method_args", [])]
            root, _, rest = node["id"].partition("/")
            root = {"free_uav1": "free_uav2", "free_uav2": "free_uav1"}.get(root, root)
            node["id"] = f"{root}/{rest}" if rest else root

    uavs = {a["args"][0] for a in document["plan"]["actions"] if a["args"][0].startswith("uav")}
    assert uavs, "the UAVs explore"
    result = hanml_validate(tmp_path, mission, edited(document, reassign))
    assert result.exit_code == 0, result.output

    # swapping the actions but not the decomposition is caught
    def actions_only(part: dict[str, Any]) -> None:
        for action in part["actions"]:
            action["args"] = [swap.get(x, x) for x in action["args"]]

    half = hanml_validate(tmp_path, mission, edited(document, actions_only))
    assert half.exit_code == 1 and "but the plan's action" in half.output


# ------------------------------------------------------------------- cross-checks


def up_plan(conversion: Conversion, plan: Plan) -> Any:
    """Our plan as a unified-planning time-triggered plan of the converted problem."""
    from unified_planning.plans import ActionInstance, TimeTriggeredPlan

    problem = conversion.problem
    actions = {
        origin.name: problem.action(name)
        for name, origin in conversion.reverse.actions.items()
        if origin.role == "action"
    }
    objects = {user: problem.object(name) for name, user in conversion.reverse.objects.items()}
    return TimeTriggeredPlan(
        [
            (
                a.start,
                ActionInstance(actions[a.name], [objects[x] for x in a.arguments]),
                a.duration,
            )
            for a in plan.actions
        ]
    )


def up_verdict(conversion: Conversion, plan: Any, validator: str) -> tuple[str, list[str]]:
    from toolchain.aries_process import AriesProcesses  # no aries-PORT.* log left behind

    env = conversion.problem.environment
    with warnings.catch_warnings(), AriesProcesses(None):
        warnings.simplefilter("ignore")
        with env.factory.PlanValidator(name=validator) as engine:
            result = engine.validate(conversion.problem, plan)
    return result.status.name, [str(m.message) for m in result.log_messages or []]


@pytest.fixture(scope="module")
def step1_conversion(step1: pipeline.PlanJob) -> Conversion:
    assert step1.model is not None
    return convert(step1.model)


@pytest.mark.aries
def test_step1_agrees_with_up(step1: pipeline.PlanJob, step1_conversion: Conversion) -> None:
    assert step1.result.up_plan is not None  # the UP plan behind the plan is kept
    rebuilt = up_plan(step1_conversion, step1.plan)
    assert up_verdict(step1_conversion, rebuilt, "up_time_triggered_validator")[0] == "VALID"
    # aries-val cannot read this problem at all: a fluent with a default over a type
    # without objects (step 1 knows no obstacle), docs/validate.md
    assert up_verdict(step1_conversion, rebuilt, "aries-val") == (
        "INVALID",
        ["No objects of type Obstacle"],
    )


def cross_check(mission: Path, depth: int, *, aries_val: bool) -> None:
    """Solve (with the conversion at hand, for the UP plan), then every validator. aries-val
    takes about 14 s per call on these plans (measured on step 2), so only the slow tests
    run it."""
    from toolchain.solve import solve

    model, _, _ = pipeline.planning_model([mission])
    conversion = convert(model)
    result = solve(conversion, mode="optimal", max_depth=depth, timeout=60)
    assert result.plan is not None and result.up_plan is not None
    assert check_plan(model, result.plan).valid
    actions = result.up_plan.action_plan
    assert up_verdict(conversion, actions, "up_time_triggered_validator")[0] == "VALID"
    rebuilt = up_plan(conversion, result.plan)
    assert up_verdict(conversion, rebuilt, "up_time_triggered_validator")[0] == "VALID"
    if not aries_val:
        return
    assert up_verdict(conversion, actions, "aries-val")[0] == "VALID"
    # aries-val rejects the valid hierarchical plan (docs/validate.md: it reads a method's
    # [start] preconditions after its first subtask's start effects)
    assert up_verdict(conversion, result.up_plan, "aries-val") == (
        "INVALID",
        ["The constraints between the tasks are not verified"],
    )


@pytest.mark.aries
def test_step2_agrees_with_up() -> None:
    cross_check(STEPS / "step2.toml", 7, aries_val=False)


IPC_CROSS_CHECK = (
    "2020-po-Satellite",
    "2020-po-Transport",
    "2020-to-Factories-simple",
    "2020-to-Robot",
    "2020-to-Rover-GTOHP",
)


@pytest.mark.aries
@pytest.mark.parametrize("domain", IPC_CROSS_CHECK)
def test_ipc_plans_agree_with_aries_val(domain: str) -> None:
    """On IPC 2020 instances, our validator and aries-val agree that Aries's action plans
    are valid (aries-val's verdicts on decompositions are wrong: docs/validate.md)."""
    from tests.conftest import corpus
    from toolchain.solve import solve

    root = corpus("ipc2020-hddl") / domain
    model = pipeline.load([root / "domain.hddl", sorted(root.glob("*.pb.hddl"))[0]])
    conversion = convert(model)
    result = solve(conversion, mode="first", timeout=30)
    assert result.plan is not None and result.up_plan is not None
    assert check_plan(model, result.plan).valid
    actions = getattr(result.up_plan, "action_plan", result.up_plan)
    assert up_verdict(conversion, actions, "aries-val") == ("VALID", [])


@pytest.mark.slow  # aries-val: ~14 s per call
@pytest.mark.aries
@pytest.mark.parametrize("step", ["step2", "step3"])
def test_steps_agree_with_up_and_aries_val_on_the_actions(step: str) -> None:
    cross_check(STEPS / f"{step}.toml", 7, aries_val=True)


ARIES_VAL_CASES = """
fluent boolean there := false;
action move() { duration := 2; [start, end] there := true; };
action wait() { duration := 1; };
task top();
task go();
task nothing();
task wrap();
method m_go() refines go() { [start] not there; s1 : move(); };
method m_nothing() refines nothing() { };
method m_wrap() refines wrap() { s1 : nothing(); };
"""


@pytest.mark.parametrize(
    "top",
    [
        "method m_top() refines top() { s1 : go(); };",
        "method m_top() refines top() { s1 : wait(); s2 : wrap(); end(s1) < start(s2); };",
    ],
    ids=["start-condition-then-transition", "only-instantaneous-subtasks"],
)
@pytest.mark.aries
def test_aries_val_rejects_valid_hierarchical_plans(top: str) -> None:
    """The two causes behind aries-val's "constraints between the tasks are not verified" on
    every CoHoMa plan (docs/validate.md), each in a minimal problem that Aries solves: the
    plans are valid (ours, UP's validator on the actions, aries-val on the actions)."""
    from toolchain.solve import solve

    model = parse_sources([("cases", ARIES_VAL_CASES + top + "\ng : top();\n")])
    conversion = convert(model)
    result = solve(conversion, mode="first", timeout=20)
    assert result.plan is not None and result.up_plan is not None
    assert validate(model, result.plan) == []
    actions = result.up_plan.action_plan
    assert up_verdict(conversion, actions, "up_time_triggered_validator")[0] == "VALID"
    assert up_verdict(conversion, actions, "aries-val")[0] == "VALID"
    assert up_verdict(conversion, result.up_plan, "aries-val") == (
        "INVALID",
        ["The constraints between the tasks are not verified"],
    )


VEHICLES = ["H", "uav1", "ugv1"]
LOCATIONS = [f"L{i}" for i in range(1, 14)]
SHIFTS = [Fraction(x) for x in ("-8", "-4", "-1", "-0.1", "0.05", "0.1", "1", "4", "12")]


def mutate(plan: Plan, kind: str, index: int, choice: Any) -> Plan:
    """One edit of an action of ``plan`` (its decomposition leaf follows the action)."""
    action = plan.actions[index % len(plan.actions)]
    if kind == "drop":
        return replace(plan, actions=tuple(a for a in plan.actions if a.id != action.id))
    if kind == "shift":
        changed = replace(action, start=max(Fraction(0), action.start + choice))
    elif kind == "vehicle":
        changed = replace(action, arguments=(choice, *action.arguments[1:]))
    else:  # an argument after the vehicle
        position = 1 + (index // len(plan.actions)) % (len(action.arguments) - 1)
        arguments = list(action.arguments)
        arguments[position] = choice
        changed = replace(action, arguments=tuple(arguments))
    actions = tuple(changed if a.id == action.id else a for a in plan.actions)
    leaf = {"arguments": changed.arguments}
    return edit_nodes(
        replace(plan, actions=actions),
        lambda n: replace(n, **leaf) if n.action == action.id else n,
    )


@st.composite
def mutations(draw: st.DrawFn) -> tuple[str, int, Any]:
    kind = draw(st.sampled_from(["vehicle", "shift", "drop", "argument"]))
    index = draw(st.integers(0, 99))
    choice = {
        "vehicle": st.sampled_from(VEHICLES),
        "shift": st.sampled_from(SHIFTS),
        "drop": st.none(),
        "argument": st.sampled_from(LOCATIONS),
    }[kind]
    return kind, index, draw(choice)


@pytest.mark.aries
@settings(max_examples=examples(25))
@given(edit=mutations())
def test_mutated_plans_are_rejected_unless_still_valid(
    step1: pipeline.PlanJob, step1_conversion: Conversion, edit: tuple[str, int, Any]
) -> None:
    """A mutated real plan: if our validator still accepts it, UP's own validator must accept
    its actions; on the actions alone (no hierarchy), the two must agree either way."""
    assert step1.model is not None
    mutated = mutate(step1.plan, *edit)
    ours = check_plan(step1.model, mutated)
    flat = check_plan(step1.model, replace(mutated, decomposition=()))
    from unified_planning.exceptions import UPTypeError, UPUsageError

    try:
        theirs = up_verdict(
            step1_conversion, up_plan(step1_conversion, mutated), "up_time_triggered_validator"
        )
        up_valid = theirs[0] == "VALID"
    except UPTypeError:  # UP refuses the action instance itself (e.g. a walk by a UAV)
        up_valid = False
    except UPUsageError as err:  # its validator has no duration for a move off the edges
        assert "does not have a value for the value" in str(err), err
        up_valid = False
    if ours.valid:
        assert up_valid, f"{edit}: we accept, UP rejects"
    assert flat.valid == up_valid, f"{edit}: ours {list(flat.violations)}, UP valid={up_valid}"


def _naive_value(effects: list[Any], initial: Any, key: Any, when: Any) -> Any:
    """The timelines' value as first written: every effect scanned (the reference)."""
    from toolchain.validate.semantics import EvalError, at

    value = initial
    for effect in sorted(effects, key=lambda e: (e.end, e.start)):
        if effect.transition and at(effect.start) < when <= at(effect.end):
            raise EvalError("changing", effect)
        if at(effect.end) < when:
            if effect.op == ":=":
                value = effect.value
            elif not isinstance(value, Fraction) or not isinstance(effect.value, Fraction):
                raise EvalError("no number", effect)
            else:
                value = value + effect.value if effect.op == ":+=" else value - effect.value
    if value is None:
        raise EvalError("no value")
    return value


@pytest.mark.parametrize("seed", range(40))
def test_the_indexed_timelines_give_the_values_of_a_full_scan(seed: int) -> None:
    """Timelines answer by bisection (semantics._Index): the same values, the same
    undetermined instants and the same effects touching an interval as a scan of all."""
    import random

    from toolchain.validate.semantics import EvalError, GroundEffect, Instant, Timelines

    rng = random.Random(seed)
    key = ("x", ())
    initial = rng.choice([None, Fraction(0), Fraction(3), "A"])

    class World:
        def initial(self, k: Any) -> Any:
            return initial

    timelines = Timelines(World())  # type: ignore[arg-type]
    effects = []
    for i in range(rng.randrange(0, 12)):
        start = Fraction(rng.randrange(0, 20), rng.choice([1, 2]))
        end = start + Fraction(rng.choice([0, 0, 1, 3]))
        op = rng.choice([":=", ":=", ":+=", ":-="])
        value = rng.choice(["A", "B"]) if op == ":=" and rng.random() < 0.3 else Fraction(i)
        effect = GroundEffect(key, start, end, op, value, f"a{i}", f"a{i}")  # type: ignore[arg-type]
        effects.append(effect)
        timelines.add(effect)

    def outcome(job: Any) -> Any:
        try:
            return ("value", job())
        except EvalError as error:
            return ("error", error.effect)

    for _ in range(60):
        when = Instant(Fraction(rng.randrange(-2, 50), 2), rng.choice([-1, 0, 1]))
        assert outcome(lambda w=when: timelines.value(key, w)) == outcome(
            lambda w=when: _naive_value(effects, initial, key, w)
        )
        lo, hi = sorted([when, Instant(Fraction(rng.randrange(-2, 50), 2), 0)])
        touching = [
            e for e in timelines.of(key) if Instant(e.start, 0) <= hi and lo <= Instant(e.end, 0)
        ]
        assert timelines.touching(key, lo, hi) == touching
        assert timelines.breakpoints_within([("x", ())], lo.value, hi.value) == [
            t for t in timelines.breakpoints([("x", ())]) if lo.value <= t <= hi.value
        ]
