"""The semantic checker and name resolution: one test per kind of diagnostic, exact output."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import FIXTURES, corpus
from toolchain.anml.parser import parse_files, parse_text
from toolchain.chronicles.check import check, ensure_valid
from toolchain.chronicles.model import (
    BOOL,
    Domain,
    IntType,
    Lit,
    Model,
    ObjectType,
    Op,
    Quant,
    RealType,
    Ref,
    TypeDecl,
)
from toolchain.chronicles.scope import TIME, SymbolTable, type_of
from toolchain.diagnostics import HanmlError, Span, render_all

FILE = "domains/x.anml"

HEADER = """\
type Vehicle;
type Humans < Vehicle;
type Robot < Vehicle;
type UAV < Robot;
type UGV < Robot;
type Location;
fluent Location loc(Vehicle v);
fluent integer[0, 10] fuel(Robot r);
fluent boolean busy;
constant boolean path(Location f, Location t);
constant integer dur(Vehicle v, Location f, Location t);
task goto(Vehicle v, Location l);
action fly(UAV a, Location f, Location t) {
  duration := dur(a, f, t);
  [start] loc(a) == f;
  [all] path(f, t);
  [start, end] loc(a) := t;
};
"""
HEADER_LINES = HEADER.count("\n")


def diagnose(text: str, *, header: bool = True) -> str:
    """The rendered diagnostics of ``text`` (after the shared header when ``header``)."""
    source = HEADER + text if header else text
    return render_all(check(parse_text(source, FILE)), {FILE: source})


def line(n: int) -> int:
    """Line ``n`` of a test snippet, counted in the whole file."""
    return HEADER_LINES + n


def test_header_is_clean() -> None:
    assert diagnose("") == ""


# ------------------------------------------------------------------- unknown names


def test_unknown_fluent_as_in_the_issue() -> None:
    filler = "".join(f"// line {n}\n" for n in range(HEADER_LINES + 1, 41))
    text = (
        filler + "action a(UAV a, Location f) {\n  [start] lco(a) == f;\n};\n"
    )  # the condition is line 42 of the file
    assert diagnose(text) == (
        "domains/x.anml:42:11: error: unknown fluent 'lco' (did you mean 'loc'?)\n"
        "   42 |   [start] lco(a) == f;\n"
        "      |           ^^^"
    )


def test_unknown_bare_name_suggests_visible_names() -> None:
    text = "action a(Location target) {\n  [start] loc(uav1) == targt;\n};\ninstance UAV uav1;\n"
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:24: error: unknown name 'targt' (did you mean 'target'?)\n"
        f"   {n} |   [start] loc(uav1) == targt;\n"
        f"      |                        ^^^^^"
    )


def test_unknown_type_in_a_signature() -> None:
    text = "fluent boolean visited(Locaton l);\n"
    n = line(1)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:24: error: unknown type 'Locaton' (did you mean 'Location'?)\n"
        f"   {n} | fluent boolean visited(Locaton l);\n"
        f"      |                        ^^^^^^^"
    )


def test_unknown_task_in_a_subtask() -> None:
    text = "method m(Vehicle v, Location l) refines goto(v, l) {\n  s1 : gotoo(v, l);\n};\n"
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:8: error: unknown task 'gotoo' (did you mean 'goto'?)\n"
        f"   {n} |   s1 : gotoo(v, l);\n"
        f"      |        ^^^^^"
    )


def test_unknown_task_refined_by_a_method() -> None:
    text = "method m(Vehicle v, Location l) refines gotoo(v, l) {\n};\n"
    n = line(1)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:41: error: unknown task 'gotoo' (did you mean 'goto'?)\n"
        f"   {n} | method m(Vehicle v, Location l) refines gotoo(v, l) {{\n"
        f"      |                                         ^^^^^"
    )


def test_method_refining_an_action() -> None:
    text = "method m(UAV a, Location f, Location t) refines fly(a, f, t) {\n};\n"
    n = line(1)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:49: error: 'fly' is an action: a method refines a task\n"
        f"   {n} | method m(UAV a, Location f, Location t) refines fly(a, f, t) {{\n"
        f"      |                                                 ^^^\n"
        f"  hint: declare 'task fly(...);'"
    )


def test_unknown_subtask_label() -> None:
    text = (
        "method m(UAV a, Location f, Location l) refines goto(a, l) {\n"
        "  s1 : fly(a, f, l);\n"
        "  s2 : goto(a, l);\n"
        "  end(s3) < start(s2);\n"
        "};\n"
    )
    n = line(4)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:7: error: unknown subtask label 's3'\n"
        f"   {n} |   end(s3) < start(s2);\n"
        f"      |       ^^"
    )


def test_unknown_subtask_label_suggests_labels() -> None:
    text = (
        "method m(UAV a, Location l) refines goto(a, l) {\n"
        "  go : goto(a, l);\n  end(goo) < end;\n};\n"
    )
    n = line(3)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:7: error: unknown subtask label 'goo' (did you mean 'go'?)\n"
        f"   {n} |   end(goo) < end;\n"
        f"      |       ^^^"
    )


# ---------------------------------------------------------------- arity and types


def test_arity_of_a_fluent() -> None:
    text = "action a(UAV u, Location f) {\n  [start] loc(u, f) == f;\n};\n"
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:11: error: 'loc' takes 1 argument, got 2\n"
        f"   {n} |   [start] loc(u, f) == f;\n"
        f"      |           ^^^"
    )


def test_argument_type_of_an_object() -> None:
    text = "instance UGV ugv1;\ninstance Location L1;\ng1 : fly(ugv1, L1, L1);\n"
    n = line(3)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:10: error: argument 1 of 'fly' must be a UAV, got 'ugv1' of type UGV\n"
        f"   {n} | g1 : fly(ugv1, L1, L1);\n"
        f"      |          ^^^^"
    )


def test_supertype_parameter_where_a_subtype_is_needed() -> None:
    text = (
        "action a(Vehicle v) {\n  [start] fuel(v) > 0;\n};\n"
        "action b(UAV u) {\n  [start] fuel(u) > 0;\n};\n"
    )
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:16: error: argument 1 of 'fuel' must be a Robot, "
        f"got 'v' of type Vehicle\n"
        f"   {n} |   [start] fuel(v) > 0;\n"
        f"      |                ^"
    )


def test_literal_out_of_an_integer_range() -> None:
    text = "action a(UAV u) {\n  [end] fuel(u) := 11;\n};\n"
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:20: error: value of 'fuel' must be integer[0, 10], "
        f"got '11' of type integer\n"
        f"   {n} |   [end] fuel(u) := 11;\n"
        f"      |                    ^^"
    )


def test_effect_value_type() -> None:
    text = "action a(UAV u, Robot r) {\n  [end] loc(u) := r;\n};\n"
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:19: error: value of 'loc' must be a Location, got 'r' of type Robot\n"
        f"   {n} |   [end] loc(u) := r;\n"
        f"      |                   ^"
    )


def test_comparison_types() -> None:
    text = "action a(UAV u, Robot r) {\n  [start] loc(u) == r;\n  [start] loc(u) < 3;\n};\n"
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:11: error: cannot compare 'loc(u)' of type Location with "
        f"'r' of type Robot using '=='\n"
        f"   {n} |   [start] loc(u) == r;\n"
        f"      |           ^^^^^^^^^^^\n"
        f"domains/x.anml:{n + 1}:11: error: cannot compare 'loc(u)' of type Location with "
        f"'3' of type integer using '<'\n"
        f"   {n + 1} |   [start] loc(u) < 3;\n"
        f"      |           ^^^^^^^^^^\n"
        f"  hint: '<' compares numbers"
    )


def test_related_object_types_compare_and_numbers_mix() -> None:
    text = (
        "action a(UAV u, Vehicle v, Robot r) {\n"
        "  u != v;\n  r == u;\n  duration >= 2.5 and duration < dur(u, loc(u), loc(v)) + 1;\n"
        "  [start] fuel(r) * 2 > 3.5;\n};\n"
    )
    assert diagnose(text) == ""


def test_boolean_and_arithmetic_operands() -> None:
    text = "action a(UAV u) {\n  [start] busy and fuel(u);\n  [start] (busy + 1) > 0;\n};\n"
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:20: error: operand of 'and' must be boolean, "
        f"got 'fuel(u)' of type integer[0, 10]\n"
        f"   {n} |   [start] busy and fuel(u);\n"
        f"      |                    ^^^^^^^\n"
        f"domains/x.anml:{n + 1}:12: error: operand of '+' must be a number, "
        f"got 'busy' of type boolean\n"
        f"   {n + 1} |   [start] (busy + 1) > 0;\n"
        f"      |            ^^^^"
    )


def test_condition_must_be_boolean() -> None:
    text = "action a(UAV u) {\n  [start] loc(u);\n};\n"
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:11: error: condition must be boolean, got 'loc(u)' of type Location\n"
        f"   {n} |   [start] loc(u);\n"
        f"      |           ^^^^^^"
    )


def test_constraint_must_be_boolean() -> None:
    text = "action a(UAV u, Location f, Location t) {\n  dur(u, f, t) + 1;\n};\n"
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:3: error: constraint must be boolean, "
        f"got 'dur(u, f, t) + 1' of type integer\n"
        f"   {n} |   dur(u, f, t) + 1;\n"
        f"      |   ^^^^^^^^^^^^^^^^"
    )


def test_interval_bound_must_be_a_timepoint() -> None:
    text = "action a(UAV u) {\n  [loc(u)] busy;\n};\n"
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:4: error: an interval bound must be a timepoint, "
        f"got 'loc(u)' of type Location\n"
        f"   {n} |   [loc(u)] busy;\n"
        f"      |    ^^^^^^"
    )


def test_increase_needs_a_number() -> None:
    text = "action a() {\n  [end] busy :+= 1;\n};\n"
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:9: error: ':+=' needs a numeric fluent, but 'busy' is boolean\n"
        f"   {n} |   [end] busy :+= 1;\n"
        f"      |         ^^^^"
    )


def test_default_value_type() -> None:
    text = "fluent integer level := true;\n"
    n = line(1)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:25: error: default of 'level' must be integer, "
        f"got 'true' of type boolean\n"
        f"   {n} | fluent integer level := true;\n"
        f"      |                         ^^^^"
    )


def test_applied_parameter() -> None:
    text = "instance Location L1;\n[start] L1(2) == L1;\n"
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:9: error: 'L1' is an object and takes no arguments\n"
        f"   {n} | [start] L1(2) == L1;\n"
        f"      |         ^^"
    )


# -------------------------------------------------------------------- constants


def test_effect_on_a_constant_in_an_action() -> None:
    text = "action a(Location f, Location t) {\n  [end] path(f, t) := true;\n};\n"
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:9: error: cannot change constant 'path': constants are static\n"
        f"   {n} |   [end] path(f, t) := true;\n"
        f"      |         ^^^^\n"
        f"  hint: give its value in the problem: 'path(f, t) := ...;'"
    )


def test_constant_values_in_the_initial_chronicle() -> None:
    text = (
        "instance Location L1, L2;\n"
        "path(L1, L2) := true;\n"
        "[start] path(L2, L1) := true;\n"
        "[end] path(L1, L1) := false;\n"
    )
    n = line(4)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:7: error: cannot change constant 'path': constants are static\n"
        f"   {n} | [end] path(L1, L1) := false;\n"
        f"      |       ^^^^\n"
        f"  hint: give its value in the problem: 'path(L1, L1) := ...;'"
    )


# ------------------------------------------------------------------- wildcards


def test_wildcards_in_value_assignments() -> None:
    text = (
        "instance UAV u;\ninstance Location L1;\n"
        "dur(u, *) := 3;\ndur(*, L1, *) := 4;\npath(*) := false;\n"
    )
    assert diagnose(text) == ""


def test_wildcard_elsewhere() -> None:
    text = "instance Location L1;\n[end] path(L1, *);\nbusy := *;\n"
    n = line(2)
    hint = "  hint: e.g. 'distance(a, *) := 0;' gives every 'distance(a, x)' the value 0"
    assert diagnose(text) == (
        f"domains/x.anml:{n}:16: error: wildcard '*' is only allowed in the arguments of a "
        f"value assignment\n"
        f"   {n} | [end] path(L1, *);\n"
        f"      |                ^\n"
        f"{hint}\n"
        f"domains/x.anml:{n + 1}:9: error: wildcard '*' is only allowed in the arguments of a "
        f"value assignment\n"
        f"   {n + 1} | busy := *;\n"
        f"      |         ^\n"
        f"{hint}"
    )


# ------------------------------------------------------------------ duplicates


def test_duplicate_in_the_shared_namespace() -> None:
    text = "fluent boolean goto;\n"
    n = line(1)
    first = HEADER.splitlines().index("task goto(Vehicle v, Location l);") + 1
    assert diagnose(text) == (
        f"domains/x.anml:{n}:16: error: duplicate declaration of 'goto' "
        f"(first declared at domains/x.anml:{first}:6)\n"
        f"   {n} | fluent boolean goto;\n"
        f"      |                ^^^^"
    )


def test_duplicate_objects_and_object_named_like_a_fluent() -> None:
    text = "instance Location L1, L2, L1;\ninstance UAV busy;\n"
    n = line(1)
    busy = HEADER.splitlines().index("fluent boolean busy;") + 1
    assert diagnose(text) == (
        f"domains/x.anml:{n}:27: error: duplicate declaration of 'L1' "
        f"(first declared at domains/x.anml:{n}:19)\n"
        f"   {n} | instance Location L1, L2, L1;\n"
        f"      |                           ^^\n"
        f"domains/x.anml:{n + 1}:14: error: duplicate declaration of 'busy' "
        f"(first declared at domains/x.anml:{busy}:16)\n"
        f"   {n + 1} | instance UAV busy;\n"
        f"      |              ^^^^"
    )


def test_duplicate_parameters() -> None:
    text = "action a(UAV u, Location f, Location f) {\n  variable Robot u;\n};\n"
    n = line(1)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:38: error: duplicate parameter 'f' in action 'a' "
        f"(first declared at domains/x.anml:{n}:26)\n"
        f"   {n} | action a(UAV u, Location f, Location f) {{\n"
        f"      |                                      ^\n"
        f"domains/x.anml:{n + 1}:18: error: duplicate parameter 'u' in action 'a' "
        f"(first declared at domains/x.anml:{n}:14)\n"
        f"   {n + 1} |   variable Robot u;\n"
        f"      |                  ^"
    )


def test_duplicate_subtask_labels() -> None:
    text = "instance UAV u;\ninstance Location L1;\ns1 : goto(u, L1);\ns1 : goto(u, L1);\n"
    n = line(4)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:1: error: duplicate subtask label 's1' "
        f"(first declared at domains/x.anml:{n - 1}:1)\n"
        f"   {n} | s1 : goto(u, L1);\n"
        f"      | ^^"
    )


def _types_model(*decls: tuple[str, str | None, int]) -> Model:
    spans = [Span(FILE, ln, 6, ln, 6 + len(name)) for name, _, ln in decls]
    types = tuple(TypeDecl(n, p, s) for (n, p, _), s in zip(decls, spans, strict=True))
    return Model(Domain(types=types))


def test_duplicate_type_and_type_redeclared_with_another_parent() -> None:
    # the ANML reader already refuses these; another front end (HDDL) may not
    source = "type A;\ntype A;\ntype B;\ntype B < A;\n"
    model = _types_model(("A", None, 1), ("A", None, 2), ("B", None, 3), ("B", "A", 4))
    assert render_all(check(model), {FILE: source}) == (
        "domains/x.anml:2:6: error: duplicate declaration of 'A' "
        "(first declared at domains/x.anml:1:6)\n"
        "   2 | type A;\n"
        "     |      ^\n"
        "domains/x.anml:4:6: error: type 'B' redeclared with parent 'A' "
        "(first declared with parent 'object' at domains/x.anml:3:6)\n"
        "   4 | type B < A;\n"
        "     |      ^\n"
        "  hint: a type has a single parent"
    )


# -------------------------------------------------------------- type hierarchy


def test_unknown_parent_type() -> None:
    text = "type Trap < Obstacel;\ntype Obstacle;\n"
    n = line(1)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:6: error: unknown type 'Obstacel' (did you mean 'Obstacle'?)\n"
        f"   {n} | type Trap < Obstacel;\n"
        f"      |      ^^^^\n"
        f"  hint: declare it: 'type Obstacel;'"
    )


def test_type_cycle() -> None:
    source = "type A;\ntype B;\ntype C;\n"
    model = _types_model(("A", "B", 1), ("B", "C", 2), ("C", "A", 3))
    assert render_all(check(model), {FILE: source}) == (
        "domains/x.anml:1:6: error: cycle in the type hierarchy: A < B < C < A\n"
        "   1 | type A;\n"
        "     |      ^\n"
        "  hint: every type must descend from 'object'"
    )


def test_type_cycle_from_the_parser() -> None:
    text = "type P;\ntype Q;\ntype X < P < Q < P;\n"
    assert "cycle in the type hierarchy: P < Q < P" in diagnose(text, header=False)


# ------------------------------------------------------------ methods and subtasks


def test_method_arguments_against_its_task() -> None:
    text = (
        "task explore(Robot r, Location f);\n"
        "method ok(UAV a, Location f) refines explore(a, f) {\n};\n"
        "method bad(Vehicle v, Location f) refines explore(v, f, f) {\n};\n"
    )
    n = line(4)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:43: error: 'explore' takes 2 arguments, got 3\n"
        f"   {n} | method bad(Vehicle v, Location f) refines explore(v, f, f) {{\n"
        f"      |                                           ^^^^^^^\n"
        f"domains/x.anml:{n}:51: error: argument 1 of 'explore' must be a Robot, "
        f"got 'v' of type Vehicle\n"
        f"   {n} | method bad(Vehicle v, Location f) refines explore(v, f, f) {{\n"
        f"      |                                                   ^"
    )


def test_action_as_subtask_with_wrong_arity() -> None:
    text = "method m(UAV a, Location l) refines goto(a, l) {\n  s1 : fly(a, l);\n};\n"
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:8: error: 'fly' takes 3 arguments, got 2\n"
        f"   {n} |   s1 : fly(a, l);\n"
        f"      |        ^^^"
    )


def test_method_with_an_effect() -> None:
    text = "method m(Vehicle v, Location l) refines goto(v, l) {\n  [end] loc(v) := l;\n};\n"
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:3: error: method 'm' has an effect: methods have no effects\n"
        f"   {n} |   [end] loc(v) := l;\n"
        f"      |   ^^^^^^^^^^^^^^^^^\n"
        f"  hint: effects belong to actions: add an action with this effect as a subtask"
    )


def test_action_with_a_subtask() -> None:
    text = "action a(UAV u, Location l) {\n  s1 : goto(u, l);\n};\n"
    n = line(2)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:8: error: action 'a' has a subtask: actions have no subtasks\n"
        f"   {n} |   s1 : goto(u, l);\n"
        f"      |        ^^^^\n"
        f"  hint: decompose with a method instead"
    )


# ------------------------------------------------------------ collection, order


def test_every_problem_is_collected_and_sorted() -> None:
    text = (
        "action a(UAV u, Location f) {\n"
        "  [end] loc(u) := 5;\n"
        "  [start] lco(u) == f;\n"
        "  [start] fuel(u, f) > 0;\n"
        "};\n"
    )
    diagnostics = check(parse_text(HEADER + text, FILE))
    assert [(d.span.line if d.span else 0, d.message) for d in diagnostics] == [
        (line(2), "value of 'loc' must be a Location, got '5' of type integer"),
        (line(3), "unknown fluent 'lco' (did you mean 'loc'?)"),
        (line(4), "'fuel' takes 1 argument, got 2"),
    ]
    with pytest.raises(HanmlError) as error:
        ensure_valid(parse_text(HEADER + text, FILE))
    assert len(error.value.diagnostics) == 3


def test_declaration_order_does_not_matter() -> None:
    text = (
        "action a(Thing t) {\n  [start] seen(t);\n  [end] seen(t) := false;\n};\n"
        "fluent boolean seen(Thing t);\ntype Thing;\n"
    )
    assert diagnose(text, header=False) == ""


# ------------------------------------------------------------------ corpora, fixtures


UP_ANML = [
    "basic", "basic_conditional", "connected_locations", "constants",
    "constants_no_variable_duration", "durative_goals", "forall", "hierarchical_blocks_world",
    "hydrone", "majsp", "match", "match_int_id", "match_test_parser", "safe_road",
    "simple_mais", "tils",
]  # fmt: skip


@pytest.mark.parametrize("name", UP_ANML)
def test_up_corpus_checks_clean(name: str) -> None:
    path = corpus("up-anml") / f"{name}.anml"
    assert render_all(check(parse_files([path]))) == ""


def test_cohoma_natural_domain_checks_clean() -> None:
    assert render_all(check(parse_files([FIXTURES / "cohoma_natural.anml"]))) == ""


def test_cohoma_natural_problem_checks_clean() -> None:
    paths: list[Path] = [FIXTURES / "cohoma_natural.anml", FIXTURES / "cohoma_natural_problem.anml"]
    model = parse_files(paths)
    assert render_all(check(model)) == ""
    assert len(model.problem.init.subtasks) == 4


@pytest.mark.parametrize("path", sorted((FIXTURES / "errors").glob("*.anml")), ids=lambda p: p.stem)
def test_error_fixtures(path: Path) -> None:
    """Each fixture in tests/fixtures/errors/ states its diagnostics in '// expect:' lines."""
    text = path.read_text(encoding="utf-8")
    expected = [
        ln.split("// expect:", 1)[1].strip() for ln in text.splitlines() if "// expect:" in ln
    ]
    diagnostics = check(parse_files([path]))
    assert [d.message for d in diagnostics] == expected


# ------------------------------------------------------------------------- scope


SCOPE = HEADER + (
    "instance UAV uav1;\ninstance UGV ugv1;\ninstance Humans h;\ninstance Location L1, L2;\n"
    "method m(UAV a, Location f, Location l) refines goto(a, l) {\n"
    "  variable Location mid_l;\n  timepoint mid;\n"
    "  s1 : fly(a, f, l);\n"
    "};\n"
)


@pytest.fixture
def table() -> SymbolTable:
    return SymbolTable(parse_text(SCOPE, FILE))


def test_type_hierarchy(table: SymbolTable) -> None:
    assert table.ancestors("UAV") == ["Robot", "Vehicle", "object"]
    assert table.is_subtype("UAV", "Vehicle")
    assert table.is_subtype("UAV", "object")
    assert not table.is_subtype("Vehicle", "UAV")
    assert not table.is_subtype("UAV", "UGV")
    assert table.subtypes("Robot") == ["Robot", "UAV", "UGV"]
    assert [o.name for o in table.objects_of("Robot")] == ["uav1", "ugv1"]
    assert [o.name for o in table.objects_of("Vehicle")] == ["uav1", "ugv1", "h"]
    assert table.is_constant("path") and not table.is_constant("loc")


def test_resolve_in_a_chronicle(table: SymbolTable) -> None:
    method = table.methods["m"]
    ctx = table.context(method)
    kinds = {
        name: (s.kind if (s := ctx.resolve(ref)) else None)
        for name, ref in {
            "a": Ref("a"),
            "mid_l": Ref("mid_l"),
            "mid": Ref("mid"),
            "start": Ref("start"),
            "end(s1)": Ref("end", (Ref("s1"),)),
            "end(s9)": Ref("end", (Ref("s9"),)),
            "duration": Ref("duration"),
            "uav1": Ref("uav1"),
            "loc(a)": Ref("loc", (Ref("a"),)),
            "path": Ref("path", (Ref("f"), Ref("l"))),
            "nope": Ref("nope"),
        }.items()
    }
    assert kinds == {
        "a": "param",
        "mid_l": "variable",
        "mid": "timepoint",
        "start": "timepoint",
        "end(s1)": "timepoint",
        "end(s9)": None,
        "duration": "duration",
        "uav1": "object",
        "loc(a)": "fluent",
        "path": "constant",
        "nope": None,
    }
    symbol = ctx.resolve(Ref("end", (Ref("s1"),)))
    assert symbol is not None and symbol.decl == method.subtasks[0]
    inner = ctx.bind([method.params[1].__class__("a", ObjectType("Location"))])
    quantified = inner.resolve(Ref("a"))
    assert quantified is not None and quantified.kind == "quantified"
    assert quantified.type == ObjectType("Location")
    assert table.context().resolve(Ref("start")) is None  # no chronicle: no start


def test_type_of(table: SymbolTable) -> None:
    ctx = table.context(table.methods["m"])
    loc_a = Ref("loc", (Ref("a"),))
    assert type_of(loc_a, ctx) == ObjectType("Location")
    assert type_of(Ref("a"), ctx) == ObjectType("UAV")
    assert type_of(Lit(3), ctx) == IntType(3, 3)
    assert type_of(Op("+", (Lit(1), Lit(2))), ctx) == IntType(3, 3)
    assert type_of(Op("/", (Lit(1), Lit(2))), ctx) == RealType()
    assert type_of(Op("-", (Ref("end"), Ref("start"))), ctx) == RealType()
    assert type_of(Ref("start"), ctx) == TIME
    assert type_of(Op("==", (loc_a, Ref("f"))), ctx) == BOOL
    assert type_of(Quant("forall", (), ()), ctx) == BOOL
    assert type_of(Ref("nope"), ctx) is None
    assert table.assignable(IntType(3, 3), IntType(0, 10))
    assert not table.assignable(IntType(11, 11), IntType(0, 10))
    assert table.assignable(IntType(), RealType())
    assert not table.assignable(RealType(), IntType())
    assert table.assignable(ObjectType("UAV"), ObjectType("Vehicle"))
    assert not table.assignable(ObjectType("Vehicle"), ObjectType("UAV"))


def test_no_cascade_from_an_unknown_type() -> None:
    text = (
        "fluent boolean seen(Location l);\n"
        "action a() {\n  [end] forall (Locaton x) { seen(x) := true; };\n};\n"
    )
    n = line(3)
    assert diagnose(text) == (
        f"domains/x.anml:{n}:17: error: unknown type 'Locaton' (did you mean 'Location'?)\n"
        f"   {n} |   [end] forall (Locaton x) {{ seen(x) := true; }};\n"
        f"      |                 ^^^^^^^"
    )
