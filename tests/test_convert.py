"""The converter: each construct of the language in the unified-planning problem, each refused
construct as a positioned error, and the reverse map back to the user's chronicles."""

from __future__ import annotations

import itertools
from fractions import Fraction
from pathlib import Path
from typing import get_args

import pytest
import unified_planning.model as upm
from typer.testing import CliRunner
from unified_planning.environment import Environment
from unified_planning.model.htn import HierarchicalProblem

from tests.conftest import FIXTURES, corpus
from toolchain import pipeline
from toolchain.anml.parser import parse_files, parse_text
from toolchain.chronicles.operators import OPERATORS, OpName, Value
from toolchain.cli import app
from toolchain.convert import Conversion, convert
from toolchain.convert.actions import Actions
from toolchain.convert.expressions import UP_OPERATORS
from toolchain.diagnostics import Diagnostic, HanmlError

HEADER = """
type Location;
type Vehicle;
type UAV < Vehicle;
fluent Location loc(Vehicle v);
instance Location L1, L2, L3;
instance UAV u;
"""


def conv(text: str) -> Conversion:
    return convert(parse_text(text, "test.anml"))


def refusals(text: str) -> list[Diagnostic]:
    with pytest.raises(HanmlError) as info:
        conv(text)
    return info.value.diagnostics


def conditions(action: upm.DurativeAction) -> dict[str, list[str]]:
    return {str(i): sorted(str(c) for c in cs) for i, cs in action.conditions.items()}


def effects(action: upm.DurativeAction) -> dict[str, list[str]]:
    return {str(t): sorted(str(e) for e in es) for t, es in action.effects.items()}


# ------------------------------------------------------------------- types, fluents


def test_types_keep_the_hierarchy_with_no_root() -> None:
    problem = conv(
        "type Vehicle; type Robot < Vehicle; type UAV < Robot; type L;\n"
        "instance UAV u; instance L x;"
    ).problem
    types = {t.name: t for t in problem.user_types}
    assert types["UAV"].father == types["Robot"]
    assert types["Robot"].father == types["Vehicle"]
    assert types["Vehicle"].father is None
    assert types["L"].father is None
    assert "object" not in types


def test_the_root_type_object_exists_only_when_used() -> None:
    problem = conv(
        "type L; constant boolean linked(object a, object b);\ninstance L x; linked(x, x) := true;"
    ).problem
    types = {t.name: t for t in problem.user_types}
    assert types["object"].father is None
    assert types["L"].father == types["object"]


def test_fluents_and_constants_with_defaults() -> None:
    c = conv(
        HEADER + "fluent boolean ready(Vehicle v);\n"
        "fluent integer[0, 100] battery(Vehicle v) := 100;\n"
        "constant integer dur(Location a, Location b) := 7;\n"
        "constant boolean path(Location a, Location b);\n"
    )
    problem = c.problem
    names = {f.name: f for f in problem.fluents}
    assert str(names["battery"].type) == "integer[0, 100]"
    defaults = {f.name: str(v) for f, v in problem.fluents_defaults.items()}
    assert defaults == {"ready": "false", "battery": "100", "dur": "7", "path": "false"}
    assert "loc" not in defaults  # an object fluent without default stays undefined
    # constants are static fluents: nothing writes them
    assert {f.name for f in problem.get_static_fluents()} >= {"dur", "path"}


def test_constant_values_wildcards_and_specificity() -> None:
    c = conv(
        HEADER + "constant integer dist(Location a, Location b);\n"
        "constant boolean reachable(Location a, Location b);\n"
        "dist(L1, L2) := 4;\n"
        "dist(L1, *) := 0;\n"  # less specific: does not override dist(L1, L2)
        "reachable(*) := false;\n"  # a trailing wildcard covers every remaining parameter
        "reachable(L1, L2) := true;\n"
        "[start] dist(L3, L3) := 9;\n"  # a [start] effect of the problem on a constant
    )
    values = {str(k): str(v) for k, v in c.problem.explicit_initial_values.items()}
    assert values["dist(L1, L2)"] == "4"
    assert values["dist(L1, L3)"] == "0"
    assert values["dist(L3, L3)"] == "9"
    assert values["reachable(L1, L2)"] == "true"
    assert values["reachable(L2, L1)"] == "false"
    assert sum(k.startswith("reachable(") for k in values) == 9


def test_objects_keep_their_names_and_types() -> None:
    problem = conv(HEADER).problem
    objects = {o.name: o.type.name for o in problem.all_objects}
    assert objects == {"L1": "Location", "L2": "Location", "L3": "Location", "u": "UAV"}


# -------------------------------------------------------------------------- actions


def action_of(text: str, name: str) -> upm.DurativeAction:
    return conv(HEADER + text).problem.action(name)


@pytest.mark.parametrize(
    ("statement", "expected"),
    [
        ("duration := 5;", "[5, 5]"),
        ("duration :in [2, 7];", "[2, 7]"),
        ("duration > 2 and duration < 7;", "(2, 7)"),
        ("duration >= 2; duration < 7;", "[2, 7)"),
        ("end - start >= 3 and end - start <= 4;", "[3, 4]"),
    ],
)
def test_action_durations(statement: str, expected: str) -> None:
    action = action_of(f"action a() {{ {statement} }};", "a")
    assert str(action.duration) == expected


def test_an_action_without_a_duration() -> None:
    """Duration 0 in a temporal model; in a non-temporal one (no action has a duration,
    docs/model.md) an instantaneous action, and the metric is the plan's length."""
    temporal = conv(HEADER + "action a() { };\naction b() { duration := 2; };")
    assert str(temporal.problem.action("a").duration) == "[0, 0]"
    assert not temporal.instantaneous
    flat = conv(HEADER + "action a(UAV v, Location t) { [start] loc(v) != t; [end] loc(v) := t; };")
    assert flat.instantaneous
    action = flat.problem.action("a")
    assert isinstance(action, upm.InstantaneousAction)
    assert [str(p) for p in action.preconditions] == ["(not (loc(v) == t))"]
    assert [str(e) for e in action.effects] == ["loc(v) := t"]
    assert [type(m).__name__ for m in flat.problem.quality_metrics] == [
        "MinimizeSequentialPlanLength"
    ]


def test_action_duration_from_a_constant() -> None:
    action = action_of(
        "constant integer dur(Location f, Location t);\n"
        "action fly(UAV a, Location f, Location t) { duration := dur(f, t); };",
        "fly",
    )
    assert str(action.duration) == "[dur(f, t), dur(f, t)]"


def test_action_conditions_over_intervals() -> None:
    action = action_of(
        "fluent boolean x; fluent boolean y; fluent boolean z; fluent boolean w;\n"
        "action a(Location f, Location t) {\n"
        "  duration := 10;\n"
        "  f != t;\n"
        "  [start] x; [end] y; [all] z; (all) w; [start + 2, end - 1] x; (start, end] y;\n"
        "};",
        "a",
    )
    got = conditions(action)
    assert got["[start]"] == ["(not (f == t))", "x"]
    assert got["[end]"] == ["y"]
    assert got["[start, end]"] == ["z"]
    assert got["(start, end)"] == ["w"]
    assert got["[start + 2, end - 1]"] == ["x"]
    assert got["(start, end]"] == ["y"]


def test_action_effects_assign_increase_decrease() -> None:
    action = action_of(
        "fluent integer fuel(Vehicle v); fluent boolean done;\n"
        "action refuel(UAV a) {\n"
        "  duration := 3;\n"
        "  [start] fuel(a) :-= 1;\n"
        "  [end] fuel(a) :+= 10;\n"
        "  [start + 1] done := true;\n"
        "};",
        "refuel",
    )
    kinds = {str(t): [(str(e.fluent), e.kind.name) for e in es] for t, es in action.effects.items()}
    assert kinds["start"] == [("fuel(a)", "DECREASE")]
    assert kinds["end"] == [("fuel(a)", "INCREASE")]
    assert kinds["start + 1"] == [("done", "ASSIGN")]


def test_transition_effect_is_locked() -> None:
    c = conv(
        HEADER + "action fly(UAV a, Location f, Location t) {\n"
        "  duration := 10;\n"
        "  [start] loc(a) == f;\n"
        "  [start, end] loc(a) := t;\n"
        "};\n"
        "fluent boolean seen(Location l);\n"
        "action look(UAV a, Location l) {\n"
        "  duration := 1;\n"
        "  [all] loc(a) == l;\n"
        "  [end] seen(l) := true;\n"
        "};\n"
    )
    lock = c.problem.fluent("in_transition_loc")
    assert lock.type.is_bool_type() and [p.name for p in lock.signature] == ["v"]
    assert c.reverse.fluents["in_transition_loc"] is None
    fly = c.problem.action("fly")
    assert effects(fly) == {
        "start": ["in_transition_loc(a) := true"],
        "end": ["in_transition_loc(a) := false", "loc(a) := t"],
    }
    assert "(not in_transition_loc(a))" in conditions(fly)["[start]"]
    # a reader of loc may not read it while it is in transition
    look = c.problem.action("look")
    assert conditions(look)["[start, end]"] == ["(loc(a) == l)", "(not in_transition_loc(a))"]


def test_quantified_conditions_and_forall_effects_are_expanded() -> None:
    action = action_of(
        "fluent boolean visited(Location l);\n"
        "action reset(UAV a) {\n"
        "  duration := 1;\n"
        "  [start] forall (Location l) { visited(l); };\n"
        "  [start] exists (Location l) { not visited(l); };\n"
        "  [end] forall (Location l) { visited(l) := false; };\n"
        "};",
        "reset",
    )
    start = conditions(action)["[start]"]
    assert "(visited(L1) and visited(L2) and visited(L3))" in start
    assert "((not visited(L1)) or (not visited(L2)) or (not visited(L3)))" in start
    assert effects(action)["end"] == [f"visited(L{i}) := false" for i in (1, 2, 3)]


def test_operators_aries_cannot_read_are_rewritten() -> None:
    action = action_of(
        "fluent boolean x; fluent boolean y;\n"
        "action a() { duration := 1; [start] x implies y; [end] x xor y; [all] x == y; };",
        "a",
    )
    got = conditions(action)
    assert got["[start]"] == ["((not x) or y)"]
    assert got["[end]"] == ["((x and (not y)) or ((not x) and y))"]
    assert got["[start, end]"] == ["((x and y) or ((not x) and (not y)))"]


def test_every_operator_means_in_unified_planning_what_the_operator_table_says() -> None:
    """The converter's builders against the table the checker and the validator use, on
    every combination of small operands, evaluated by UP's own simplifier."""
    env = Environment()
    em = env.expression_manager
    assert set(UP_OPERATORS) == set(OPERATORS) == set(get_args(OpName))
    booleans: list[bool] = [False, True]
    numbers = [Fraction(-2), Fraction(0), Fraction(1, 2), Fraction(3)]
    for name, operator in OPERATORS.items():
        values: list[Value] = [*booleans] if operator.operands == "boolean" else [*numbers]
        if operator.operands == "any":
            values = [*booleans, *numbers]
        for operands in itertools.product(values, repeat=operator.arity):
            if name == "/" and operands[1] == 0:
                continue
            if operator.operands == "any" and isinstance(operands[0], bool) != isinstance(
                operands[1], bool
            ):
                continue  # the checker refuses comparing a boolean with a number
            nodes = [em.Bool(v) if isinstance(v, bool) else em.Real(v) for v in operands]
            node = env.simplifier.simplify(UP_OPERATORS[name](em, *nodes))
            expected = operator.apply(*operands)
            got = node.bool_constant_value() if node.is_bool_constant() else node.constant_value()
            assert got == expected, (name, operands)


def test_conditional_effects_are_split_into_variants() -> None:
    c = conv(
        "fluent boolean x := false; fluent boolean y := true;\n"
        "action a() { duration := 6; when [start] y { [end] x := true; }; };\n"
        "[end] x;"
    )
    names = sorted(a.name for a in c.problem.actions)
    assert names == ["a_v0", "a_v1"]
    v0, v1 = c.problem.action("a_v0"), c.problem.action("a_v1")
    assert conditions(v0) == {"[start]": ["(not y)"]} and effects(v0) == {}
    assert conditions(v1) == {"[start]": ["y"]} and effects(v1) == {"end": ["x := true"]}
    assert {c.reverse.actions[n].name for n in names} == {"a"}
    assert all(c.reverse.actions[n].role == "variant" for n in names)


def test_a_guard_on_a_locked_fluent_is_locked_in_every_variant() -> None:
    c = conv(
        HEADER + "fluent boolean x;\n"
        "action fly(UAV a, Location t) { duration := 2; [start, end] loc(a) := t; };\n"
        "action a(UAV v) { duration := 1; when [start] loc(v) == L1 { [end] x := true; }; };\n"
    )
    for name in ("a_v0", "a_v1"):
        assert "(not in_transition_loc(v))" in conditions(c.problem.action(name))["[start]"]


def test_variants_of_a_subtask_action_are_wrapped_in_a_task() -> None:
    c = conv(
        HEADER + "fluent boolean lit; fluent boolean photo;\n"
        "action shoot(UAV a) { duration := 1; when [start] lit { [end] photo := true; }; };\n"
        "task survey(UAV a);\n"
        "method m(UAV a) refines survey(a) { s1 : shoot(a); };\n"
        "g : survey(u);\n"
    )
    problem = c.problem
    assert isinstance(problem, HierarchicalProblem)
    assert problem.get_task("shoot").name == "shoot"
    wrappers = [m for m in problem.methods if m.achieved_task.task.name == "shoot"]
    assert len(wrappers) == 2
    assert all(c.reverse.methods[m.name].hidden for m in wrappers)
    m = problem.method("m")
    assert m.subtasks[0].task.name == "shoot"


# ----------------------------------------------------------------- tasks and methods

GOTO = (
    HEADER
    + """
constant boolean path(Location f, Location t);
action fly(UAV a, Location f, Location t) {
  duration := 10;
  [start] loc(a) == f;
  [all] path(f, t);
  [start, end] loc(a) := t;
};
task goto(Vehicle v, Location t);
method goto_noop(Vehicle v, Location t) refines goto(v, t) {
  [all] loc(v) == t;
};
method goto_step(UAV a, Location f, Location i, Location t) refines goto(a, t) {
  variable Location extra;
  [start] loc(a) == f;
  [start] loc(a) != t;
  [all] path(f, i);
  s1 : fly(a, f, i);
  s2 : goto(a, t);
  end(s1) + 5 <= start(s2);
  end(s1) < start(s2);
};
"""
)


def test_tasks_and_methods() -> None:
    c = conv(GOTO + "g1 : goto(u, L3);")
    problem = c.problem
    assert isinstance(problem, HierarchicalProblem)
    goto = problem.get_task("goto")
    assert [(p.name, p.type.name) for p in goto.parameters] == [("v", "Vehicle"), ("t", "Location")]
    step = problem.method("goto_step")
    assert [p.name for p in step.parameters] == ["a", "f", "i", "t", "extra"]
    assert [p.name for p in step.achieved_task.parameters] == ["a", "t"]
    assert sorted(str(p) for p in step.preconditions) == sorted(
        [
            "(loc(a) == f)",
            "(not in_transition_loc(a))",
            "(not (loc(a) == t))",
            "path(f, i)",  # [all] over a constant: the same at every instant
        ]
    )
    assert [str(s) for s in step.subtasks] == ["s1: fly(a, f, i)", "s2: goto(a, t)"]
    assert sorted(str(k) for k in step.constraints) == [
        "(end(s1) + 5 <= start(s2))",
        "(end(s1) < start(s2))",
    ]


def test_a_delay_may_be_a_quotient_of_numbers() -> None:
    method = conv(
        "task t(); action x() { duration := 1; };\n"
        "method m() refines t() {\n  s1 : x(); s2 : x();\n  end(s1) + 5 / 2 <= start(s2);\n};\n"
        "g : t();"
    ).problem.method("m")
    assert [str(k) for k in method.constraints] == ["(end(s1) + 5/2 <= start(s2))"]


def test_a_method_without_subtasks_takes_its_conditions_as_preconditions() -> None:
    noop = conv(GOTO + "g1 : goto(u, L3);").problem.method("goto_noop")
    # Aries makes a method without subtasks instantaneous: [all] is its start
    assert sorted(str(p) for p in noop.preconditions) == [
        "(loc(v) == t)",
        "(not in_transition_loc(v))",
    ]
    assert noop.subtasks == []


def test_a_method_condition_over_its_interval_becomes_a_check_action() -> None:
    c = conv(
        GOTO + "fluent boolean safe;\n"
        "task mission(UAV a, Location t);\n"
        "method mission_m(UAV a, Location t) refines mission(a, t) {\n"
        "  [all] safe;\n"
        "  (start, end(s1)] loc(a) != L2;\n"
        "  s1 : goto(a, t);\n"
        "};\n"
        "g1 : mission(u, L3);"
    )
    problem = c.problem
    method = problem.method("mission_m")
    checks = [s for s in method.subtasks if s.identifier.startswith("check")]
    assert len(checks) == 2
    by_action = {s.task.name: s for s in checks}
    all_check = problem.action("mission_m_check")
    assert str(all_check.duration) == "[0, 1000000]"
    assert conditions(all_check) == {"[start, end]": ["safe"]}
    span_check = problem.action("mission_m_check_2")
    assert conditions(span_check) == {
        "(start, end]": ["(not (loc(a) == L2))", "(not in_transition_loc(a))"]
    }
    ident = by_action["mission_m_check"].identifier
    ident2 = by_action["mission_m_check_2"].identifier
    assert sorted(str(k) for k in method.constraints) == sorted(
        [
            f"(start({ident}) == start)",
            f"(end({ident}) == end)",
            f"(start({ident2}) == start)",
            f"(end({ident2}) == end(s1))",
        ]
    )
    assert c.reverse.actions["mission_m_check"].hidden


def test_method_effects_and_named_timepoints() -> None:
    c = conv(
        GOTO + "fluent boolean logged(Vehicle v); fluent boolean lit;\n"
        "task mission(UAV a, Location t);\n"
        "method mission_m(UAV a, Location t) refines mission(a, t) {\n"
        "  timepoint mid;\n"
        "  [mid] lit;\n"
        "  [end] logged(a) := true;\n"
        "  s1 : goto(a, t);\n"
        "  end(s1) <= mid;\n"
        "};\n"
        "g1 : mission(u, L3);"
    )
    problem = c.problem
    method = problem.method("mission_m")
    marker = next(s for s in method.subtasks if s.identifier == "mid")
    assert str(marker.task.duration) == "[0, 0]"
    assert c.reverse.actions[marker.task.name].role == "marker"
    effect_checks = [
        s
        for s in method.subtasks
        if s.task.name.startswith("mission_m_check") and effects(problem.action(s.task.name))
    ]
    assert len(effect_checks) == 1
    assert effects(problem.action(effect_checks[0].task.name)) == {"start": ["logged(a) := true"]}
    constraints = {str(k) for k in method.constraints}
    assert "(end(s1) <= start(mid))" in constraints
    assert f"(start({effect_checks[0].identifier}) == end)" in constraints


def test_a_computed_argument_becomes_a_bound_parameter() -> None:
    c = conv(
        GOTO + "constant Location home(Vehicle v);\n"
        "task go_home(UAV a);\n"
        "method go_home_m(UAV a) refines go_home(a) { s1 : goto(a, home(a)); };\n"
        "home(u) := L1;\n"
        "g1 : go_home(u);"
    )
    method = c.problem.method("go_home_m")
    assert [p.name for p in method.parameters] == ["a", "arg1"]
    assert [str(p) for p in method.preconditions] == ["(arg1 == home(a))"]
    assert str(method.subtasks[0]) == "s1: goto(a, arg1)"


# ------------------------------------------------------------------ initial chronicle


def test_initial_chronicle_values_timed_effects_goals_and_network() -> None:
    c = conv(
        GOTO + "fluent boolean open; fluent boolean x;\n"
        "[start] loc(u) := L1;\n"
        "[start] open := false;\n"
        "[10] open := true;\n"
        "[start + 20] open := false;\n"
        "[start + 10, start + 15] not x;\n"
        "[all] not x;\n"
        "[end] loc(u) == L3;\n"
        "g1 : goto(u, L3);\n"
        "g2 : goto(u, L2);\n"
        "end(g2) < start(g1);\n"
        "end(g1) <= 100;\n"
        "[end(g1)] open;\n"
    )
    problem = c.problem
    assert isinstance(problem, HierarchicalProblem)
    values = {str(k): str(v) for k, v in problem.explicit_initial_values.items()}
    assert values == {"loc(u)": "L1", "open": "false"}
    timed = {str(t): [str(e) for e in es] for t, es in problem.timed_effects.items()}
    assert timed == {"start + 10": ["open := true"], "start + 20": ["open := false"]}
    assert sorted(str(g) for g in problem.goals) == ["(loc(u) == L3)", "(not in_transition_loc(u))"]
    timed_goals = {str(i): [str(g) for g in gs] for i, gs in problem.timed_goals.items()}
    assert timed_goals["[start + 10, start + 15]"] == ["(not x)"]
    assert timed_goals["[start, end]"] == ["(not x)"]
    network = problem.task_network
    idents = [s.identifier for s in network.subtasks]
    assert idents[:2] == ["g1", "g2"] and idents[2].startswith("check")
    constraints = {str(k) for k in network.constraints}
    assert "(end(g2) < start(g1))" in constraints
    assert "(end(g1) - 100 <= start)" in constraints  # a deadline against the origin
    assert f"(start({idents[2]}) == end(g1))" in constraints


def test_the_metric_is_makespan() -> None:
    problem = conv(GOTO + "g1 : goto(u, L3);").problem
    assert [m.__class__.__name__ for m in problem.quality_metrics] == ["MinimizeMakespan"]


def test_a_model_without_tasks_is_a_flat_problem() -> None:
    c = conv(HEADER + "action a() { duration := 1; }; [end] loc(u) == L1;")
    assert not c.hierarchical
    assert not isinstance(c.problem, HierarchicalProblem)
    assert [str(g) for g in c.problem.goals] == ["(loc(u) == L1)"]


def test_reverse_map() -> None:
    model = parse_text(GOTO + "g1 : goto(u, L3);", "test.anml")
    c = convert(model)
    fly = c.reverse.action("fly")
    assert fly is not None and fly.chronicle is model.domain.action("fly") and not fly.hidden
    assert fly.arity == 3
    step = c.reverse.method("goto_step")
    assert step is not None and step.chronicle.name == "goto_step" and step.arity == 4
    assert c.reverse.tasks["goto"] == "goto"
    assert c.reverse.object("u") == "u"
    assert set(c.reverse.user_actions()) == {"fly"}


def test_user_names_win_over_converter_names() -> None:
    c = conv(
        HEADER + "fluent boolean in_transition_loc;\n"  # the name the lock would take
        "action fly(UAV a, Location t) { duration := 2; [start, end] loc(a) := t; };\n"
    )
    assert c.problem.fluent("in_transition_loc").arity == 0
    assert c.problem.fluent("in_transition_loc_2").arity == 1


# ------------------------------------------------------------------------ refusals


def _at(diagnostics: list[Diagnostic], fragment: str) -> Diagnostic:
    found = [d for d in diagnostics if fragment in d.message]
    assert found, [d.message for d in diagnostics]
    return found[0]


@pytest.mark.parametrize(
    ("text", "fragment", "line", "column"),
    [
        ("action a() {\n  timepoint mid;\n};", "the timepoint 'mid' in action 'a'", 2, 13),
        (
            "task t(); action a() {\n  s : t();\n};",
            "the subtask 's' in action 'a'",
            2,
            3,
        ),
        (
            "action a() {\n  duration := 5;\n  start < 5;\n};",
            "a temporal constraint in action",
            3,
            3,
        ),
        (
            "action a() {\n  duration >= 2;\n};",
            "needs exactly one lower and one upper bound",
            2,
            3,
        ),
        ("fluent boolean x;\naction a() {\n  [10] x;\n};", "an absolute time in an action", 3, 3),
        (
            "fluent boolean x;\naction a() {\n  duration := 2;\n  (start, end] x := true;\n};",
            "an open bound on an effect interval",
            4,
            3,
        ),
        (
            "constant boolean c;\naction a() {\n  [end] c := true;\n};",
            "an effect on the constant 'c'",
            3,
            9,
        ),
        (
            "fluent boolean x; fluent boolean y;\naction a() {\n  duration := 2;\n"
            "  when [all] x { [end] y := true; };\n};",
            "'when' condition spans an interval",
            4,
            8,
        ),
        (
            "action a(UAV v, Location t) {\n  loc(v) != t;\n};",
            "an untimed constraint reads a fluent",
            2,
            3,
        ),
        ("fluent boolean x;\n[end - 2] x;", "a goal at 'end - k'", 2, 1),
        ("fluent boolean x;\n[end] x := true;", "an effect at the end of the problem", 2, 1),
        (
            "constant boolean c;\n[10] c := true;",
            "the constant 'c' changes after the start",
            2,
            6,
        ),
        (
            "fluent Location home(Vehicle v); task go(Location l); task t(UAV a);\n"
            "method m(UAV a) refines t(a) {\n  s : go(home(a));\n};\ng : t(u);",
            "a value computed from a fluent here has no time",
            3,
            10,
        ),
        (
            "task t(); action x() { duration := 1; };\n"
            "method m() refines t() {\n  s1 : x(); s2 : x();\n  2 * end(s1) <= start(s2);\n};\n"
            "g : t();",
            "a temporal constraint must compare two timepoints",
            4,
            3,
        ),
        (
            "constant integer d; task t(); action x() { duration := 1; };\n"
            "method m() refines t() {\n  s1 : x(); s2 : x();\n  end(s1) + d <= start(s2);\n};\n"
            "g : t();",
            "only numbers may be added to a timepoint",
            4,
            13,
        ),
        (
            "action a() {\n  duration := 1;\n};\nend <= 50;",
            "a temporal constraint in a problem",
            4,
            1,
        ),
    ],
)
def test_refused_constructs_are_positioned(
    text: str, fragment: str, line: int, column: int
) -> None:
    diagnostic = _at(refusals(HEADER + text), fragment)
    assert diagnostic.span is not None
    header_lines = HEADER.count("\n")
    assert (diagnostic.span.line - header_lines, diagnostic.span.column) == (line, column)
    assert diagnostic.span.file == "test.anml"


def test_every_refusal_is_reported_at_once() -> None:
    diagnostics = refusals(
        HEADER + "fluent boolean x;\naction a() {\n  [10] x;\n};\naction b() {\n  [20] x;\n};"
    )
    assert len([d for d in diagnostics if "absolute time" in d.message]) == 2


def test_too_many_conditional_guards_are_refused() -> None:
    guards = "".join(f"  when [start] g{i} {{ [end] e{i} := true; }};\n" for i in range(6))
    decls = "".join(f"fluent boolean g{i}; fluent boolean e{i};\n" for i in range(6))
    diagnostic = _at(
        refusals(HEADER + decls + "action a() {\n  duration := 1;\n" + guards + "};"),
        "different 'when' guards",
    )
    assert diagnostic.span is not None


# ------------------------------------------------------------------------- corpora


def test_the_cohoma_fixture_converts() -> None:
    c = convert(
        parse_files([FIXTURES / "cohoma_natural.anml", FIXTURES / "cohoma_natural_problem.anml"])
    )
    assert c.hierarchical
    assert {a.name for a in c.problem.actions} >= {"walk", "fly", "roll", "secure_trap"}
    assert len(c.problem.task_network.subtasks) == 4


def test_every_up_anml_corpus_file_converts() -> None:
    folder: Path = corpus("up-anml")
    files = sorted(folder.glob("*.anml"))
    assert files
    for path in files:
        c = convert(parse_files([path]))
        assert c.problem.actions, path.name


def test_fractions_stay_exact() -> None:
    action = action_of("action a() { duration := 2.5; };", "a")
    assert action.duration.lower.constant_value() == Fraction(5, 2)


def test_every_encoding_applied_is_listed_with_its_owner() -> None:
    c = conv(
        """
type Location;
type Vehicle;
fluent Location loc(Vehicle v);
fluent boolean lit;
fluent boolean photo(Location l);
constant Location home(Vehicle v);
instance Location L1, L2;
instance Vehicle u;
action move(Vehicle v, Location t) { duration := 5; [start, end] loc(v) := t; };
action shoot(Vehicle v, Location l) {
  duration := 1;
  [start] loc(v) == l;
  when [start] lit { [end] photo(l) := true; };
};
task visit(Vehicle v, Location t);
method visit_m(Vehicle v, Location t) refines visit(v, t) {
  timepoint mid;
  s1 : move(v, home(v));
  s2 : shoot(v, t);
  [all] lit;
  end(s1) <= mid;
  mid <= start(s2);
};
home(u) := L2;
[start] loc(u) := L1;
g : visit(u, L2);
"""
    )
    assert c.encodings == [
        "'loc': its transition effects are locked by the fluent 'in_transition_loc'",
        "'shoot': conditional effects split into 2 variants",
        "'shoot': its variants are the methods of the task 'shoot'",
        "'visit_m': the timepoint 'mid' is a zero-duration marker subtask",
        "'visit_m': a computed argument is the parameter 'arg1', bound by a constraint",
        "'visit_m': 1 condition(s)/effect(s) over [start, end] checked by the action "
        "'visit_m_check'",
    ]


# ----------------------------------------------------------- bugs are not refusals

TINY = """
type Location;
fluent boolean at(Location l);
instance Location L1, L2;
action go(Location f, Location t) { duration := 2; [start] at(f); [end] at(t) := true; };
[start] at(L1) := true;
[end] at(L2);
"""


def _injected_bug(*args: object) -> None:
    raise KeyError("injected")


def test_a_bug_in_the_converter_propagates_as_itself(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A KeyError inside the converter is not a refusal of the user's model."""
    monkeypatch.setattr(Actions, "_duration", _injected_bug)
    with pytest.raises(KeyError, match="injected"):
        conv(TINY)
    path = tmp_path / "tiny.anml"
    path.write_text(TINY, encoding="utf-8")
    with pytest.raises(KeyError, match="injected"):
        pipeline.plan([path], mode="first", timeout=30)


def test_a_bug_in_the_converter_is_an_internal_error_for_the_cli(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(Actions, "_duration", _injected_bug)
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    monkeypatch.delenv("HANML_DEBUG", raising=False)
    path = tmp_path / "tiny.anml"
    path.write_text(TINY, encoding="utf-8")
    result = CliRunner().invoke(app, ["plan", str(path), "--mode", "first"])
    assert result.exit_code == 3, result.output
    (log,) = (tmp_path / "state" / "hanml").glob("hanml-internal-*.log")
    assert result.stderr.startswith("internal error: KeyError: 'injected'")
    assert str(log) in result.stderr
    assert "cannot express" not in result.output
    assert f"{path}:" not in result.output  # no diagnostic points into the user's file
    assert "in _injected_bug" in log.read_text(encoding="utf-8")


def test_a_refusal_is_a_positioned_message_for_the_cli(tmp_path: Path) -> None:
    path = tmp_path / "tiny.anml"
    path.write_text(TINY.replace("[end] at(t) := true;", "[end] at(t) := true; timepoint m;"))
    result = CliRunner().invoke(app, ["plan", str(path), "--mode", "first"])
    assert result.exit_code == 1, result.output
    assert f"{path}:5:" in result.output
    assert "the timepoint 'm' in action 'go'" in result.output
