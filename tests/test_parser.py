"""The ANML parser: every construct's mapping to chronicles, and syntax diagnostics."""

from __future__ import annotations

from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import pytest

from tests.conftest import ROOT, corpus
from toolchain.anml.parser import parse_files, parse_text
from toolchain.chronicles.model import (
    END,
    START,
    Assignment,
    Condition,
    Constraint,
    Effect,
    Interval,
    Lit,
    ObjectDecl,
    ObjectType,
    Op,
    Param,
    Quant,
    Ref,
    Subtask,
    TypeDecl,
    Wildcard,
)
from toolchain.diagnostics import HanmlError, render_all

SKETCH = """\
type Vehicle; type Robot < Vehicle; type UAV < Robot; type Location;
fluent Location loc(Vehicle v);
constant boolean path(Location f, Location t);
constant integer dur(Vehicle v, Location f, Location t);

action fly(UAV a, Location f, Location t) {
  duration := dur(a, f, t);
  f != t;
  [start] loc(a) == f;
  [all] path(f, t);
  [start, end] loc(a) := t;      // transition
};
task goto(Vehicle v, Location t);
method goto_uav(UAV a, Location f, Location i, Location t) refines goto(a, t) {
  [start] loc(a) == f;
  s1 : fly(a, f, i);
  s2 : goto(a, t);
  end(s1) + 2 <= start(s2);
};
instance Location L1, L2;
instance UAV uav1;
path(L1, L2) := true;
[start] loc(uav1) := L1;
[end] loc(uav1) == L2;
g1 : goto(uav1, L2);
"""


def a(name: str) -> Ref:
    return Ref(name)


def test_sketch_maps_to_chronicles() -> None:
    m = parse_text(SKETCH, "sketch.anml")
    d, p = m.domain, m.problem
    assert d.types == (
        TypeDecl("Vehicle"),
        TypeDecl("Robot", "Vehicle"),
        TypeDecl("UAV", "Robot"),
        TypeDecl("Location"),
    )
    fly = d.actions[0]
    assert fly.kind == "action" and fly.name == "fly"
    assert fly.params[0] == Param("a", ObjectType("UAV"))
    assert fly.constraints == (
        Constraint(Op("==", (a("duration"), Ref("dur", (a("a"), a("f"), a("t")))))),
        Constraint(Op("!=", (a("f"), a("t")))),
    )
    assert fly.conditions == (
        Condition(Interval(START, START), Op("==", (Ref("loc", (a("a"),)), a("f")))),
        Condition(Interval(START, END), Ref("path", (a("f"), a("t")))),
    )
    assert fly.effects == (Effect(Interval(START, END), Ref("loc", (a("a"),)), ":=", a("t")),)
    method = d.methods[0]
    assert method.task == Ref("goto", (a("a"), a("t")))
    assert method.subtasks == (
        Subtask("s1", "fly", (a("a"), a("f"), a("i"))),
        Subtask("s2", "goto", (a("a"), a("t"))),
    )
    delay = Op("+", (Ref("end", (a("s1"),)), Lit(2)))
    assert method.constraints == (Constraint(Op("<=", (delay, Ref("start", (a("s2"),))))),)
    # one file declaring actions is a domain: its instances are the domain's objects
    assert d.objects == (
        ObjectDecl("L1", "Location"),
        ObjectDecl("L2", "Location"),
        ObjectDecl("uav1", "UAV"),
    )
    assert p.objects == ()
    assert p.values == (Assignment(Ref("path", (a("L1"), a("L2"))), Lit(True)),)
    assert p.init.effects == (
        Effect(Interval(START, START), Ref("loc", (a("uav1"),)), ":=", a("L1")),
    )
    assert p.init.conditions == (
        Condition(Interval(END, END), Op("==", (Ref("loc", (a("uav1"),)), a("L2")))),
    )
    assert p.init.subtasks == (Subtask("g1", "goto", (a("uav1"), a("L2"))),)


def test_spans_are_kept_but_ignored_by_equality() -> None:
    m1 = parse_text(SKETCH, "one.anml")
    m2 = parse_text("\n\n" + SKETCH.replace("  ", "        "), "two.anml")
    assert m1 == m2
    cond = m1.domain.actions[0].conditions[0]
    assert cond.span is not None and (cond.span.file, cond.span.line) == ("one.anml", 9)
    loc = cond.expr.args[0]  # type: ignore[union-attr]
    assert loc.span is not None and (loc.span.line, loc.span.column) == (9, 11)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("[all] x;", Interval(START, END)),
        ("(all) x;", Interval(START, END, True, True)),
        ("[start + 10] x;", Interval(Op("+", (START, Lit(10))), Op("+", (START, Lit(10))))),
        ("(start, end] x;", Interval(START, END, True, False)),
        ("[start, end) x;", Interval(START, END, False, True)),
        ("[10, 20] x;", Interval(Lit(10), Lit(20))),
    ],
)
def test_intervals(text: str, expected: Interval) -> None:
    assert parse_text(text).problem.init.conditions[0].interval == expected


def test_expressions_precedence_and_literals() -> None:
    cond = parse_text("[start] not a and b or c == -1 + 2 * 3.5;").problem.init.conditions[0]
    left = Op("and", (Op("not", (a("a"),)), a("b")))
    right = Op("==", (a("c"), Op("+", (Lit(-1), Op("*", (Lit(2), Lit(Fraction("3.5"))))))))
    assert cond.expr == Op("or", (left, right))
    neg = parse_text("[start] x == -y;").problem.init.conditions[0].expr
    assert neg == Op("==", (a("x"), Op("neg", (a("y"),))))


def test_blocks_when_forall_goal_and_values() -> None:
    m = parse_text(
        """
        [start] { x := 1; y; };
        when [start] c { [end] z :+= 2; };
        [end] forall (T v, U w) { f(v, w) := false; };
        goal [end] { g; };
        goal { [end] h; };
        [end] exists (T v) { q(v); };
        d(a, *) := 0;
        """
    )
    init = m.problem.init
    assert [e.target.name for e in init.effects] == ["x", "z", "f"]
    assert init.effects[1].when == (Condition(Interval(START, START), a("c")),)
    assert init.effects[1].op == ":+="
    assert init.effects[2].forall == (Param("v", ObjectType("T")), Param("w", ObjectType("U")))
    assert [c.expr for c in init.conditions][:3] == [a("y"), a("g"), a("h")]
    assert init.conditions[3].expr == Quant(
        "exists", (Param("v", ObjectType("T")),), (Ref("q", (a("v"),)),)
    )
    assert m.problem.values == (Assignment(Ref("d", (a("a"), Wildcard())), Lit(0)),)


def test_duration_forms_and_timepoints() -> None:
    m = parse_text(
        "action x() { duration :in [2, 5]; timepoint mid; variable Location l; [mid] p(l); };"
    )
    act = m.domain.actions[0]
    dur = a("duration")
    assert act.constraints == (
        Constraint(Op("and", (Op(">=", (dur, Lit(2))), Op("<=", (dur, Lit(5)))))),
    )
    assert [t.name for t in act.timepoints] == ["mid"]
    assert act.variables == (Param("l", ObjectType("Location")),)


def test_keywords_are_names_where_a_name_is_expected() -> None:
    m = parse_text(
        "type type; fluent boolean goal(type from); action action(type end) { [start] goal(end); };"
    )
    assert m.domain.types == (TypeDecl("type"),)
    assert m.domain.fluents[0].name == "goal"
    assert m.domain.actions[0].params == (Param("end", ObjectType("type")),)


def test_untyped_params_take_the_previous_type() -> None:
    m = parse_text("task t(Location f, to);")
    assert m.domain.tasks[0].params[1] == Param("to", ObjectType("Location"))


def test_type_chains_merge_with_declarations() -> None:
    m = parse_text("type A; type B; type C < B < A;")
    assert m.domain.types == (TypeDecl("A"), TypeDecl("B", "A"), TypeDecl("C", "B"))


def test_files_read_together(tmp_path: Path) -> None:
    dom, prob = tmp_path / "d.anml", tmp_path / "p.anml"
    dom.write_text(SKETCH.split("instance")[0])
    prob.write_text("instance" + SKETCH.split("instance", 1)[1])
    together = parse_files([dom, prob])
    single = parse_text(SKETCH)
    assert together.domain == replace(single.domain, objects=())
    assert together.problem == replace(single.problem, objects=single.domain.objects)
    assert together.problem.objects[0].span.file == str(prob)  # type: ignore[union-attr]


def test_every_up_corpus_file_parses() -> None:
    files = sorted(corpus("up-anml").glob("*.anml"))
    assert len(files) == 16
    for path in files:
        parse_files([path])


def errors(text: str, name: str = "x.anml") -> str:
    with pytest.raises(HanmlError) as info:
        parse_text(text, name)
    return render_all(info.value.diagnostics, {name: text})


def test_missing_semicolon_points_at_the_end_of_the_line() -> None:
    assert errors("type Location\ntype Robot;\n") == (
        "x.anml:1:14: error: expected ';' after this, found 'type' on the next line\n"
        "   1 | type Location\n"
        "     |              ^\n"
        "  hint: end every statement and declaration with ';'"
    )


def test_unclosed_brace_points_at_the_brace() -> None:
    assert errors("action a() {\n  [start] x := true;\n") == (
        "x.anml:1:12: error: '{' is never closed\n"
        "   1 | action a() {\n"
        "     |            ^\n"
        "  hint: add '};' where the block ends"
    )


def test_a_declaration_inside_an_unclosed_block_names_the_brace() -> None:
    """As rustc: the '{' left open, with its position, not the next declaration's token."""
    text = (
        "type Location;\n"
        "action go(Location l) {\n"
        "    [start] at(l);\n"
        "\n"
        "action stay(Location l) {\n"
        "    [all] at(l);\n"
        "};\n"
    )
    assert errors(text) == (
        "x.anml:2:23: error: this '{' is never closed: the 'action' at x.anml:5:1 is still "
        "inside it\n"
        "   2 | action go(Location l) {\n"
        "     |                       ^\n"
        "  hint: close the block with '};' before line 5"
    )
    # a statement indented inside the block is an ordinary syntax error
    assert "never closed" not in errors("action a() {\n    [start] x := := 2;\n};\n")


def test_single_equals_gets_a_hint() -> None:
    assert errors("action a() {\n  [start] x = true;\n};\n") == (
        "x.anml:2:13: error: unexpected '='\n"
        "   2 |   [start] x = true;\n"
        "     |             ^\n"
        "  hint: write '==' to compare, or ':=' to assign a value"
    )


def test_syntax_errors_name_tokens_in_words() -> None:
    text = errors("action a( {\n};\n")
    assert "x.anml:1:11: error: unexpected '{'; expected ')', a name" in text
    assert "RPAR" not in text and "NAME" not in text


def test_semantic_shape_errors_are_collected() -> None:
    with pytest.raises(HanmlError) as info:
        parse_text("action a() { x := 1; y :+= 2; };\ntype T; type T;\n", "y.anml")
    messages = [d.message for d in info.value.diagnostics]
    assert messages == [
        "an effect needs a time",
        "an effect needs a time",
        "duplicate declaration of type 'T' (first declared at y.anml:2:6)",
    ]


def test_a_goal_cannot_assign() -> None:
    assert errors("goal [end] x := 1;\n") == (
        "x.anml:1:1: error: a goal cannot assign a value\n"
        "   1 | goal [end] x := 1;\n"
        "     | ^^^^^^^^^^^^^^^^^\n"
        "  hint: a goal is a condition, e.g. 'goal [end] loc(H) == L8;'"
    )
    assert parse_text("goal [end] x;").problem.init.conditions[0].expr == Ref("x")


# ------------------------------------------------ simple facts read beside lark (facts.py)


def _spans(x: object, out: list[tuple[str, object]]) -> list[tuple[str, object]]:
    """Every dataclass in ``x`` with its span (spans are left out of equality)."""
    import dataclasses

    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        out.append((type(x).__name__, getattr(x, "span", None)))
        for f in dataclasses.fields(x):
            _spans(getattr(x, f.name), out)
    elif isinstance(x, list | tuple):
        for y in x:
            _spans(y, out)
    return out


def _both_ways(text: str, monkeypatch: pytest.MonkeyPatch) -> tuple[object, object]:
    """What parse_items gives with the fast path for facts, and with lark alone."""
    from toolchain.anml import parser

    def read() -> object:
        try:
            items, found = parser.parse_items(text, "f.anml")
        except HanmlError as error:
            return ("error", [(str(d), d.hint) for d in error.diagnostics])
        return ("items", items, _spans(items, []), [(str(d), d.hint) for d in found])

    fast = read()
    with monkeypatch.context() as patch:
        patch.setattr(parser, "split_facts", lambda text, clean, name: (text, []))
        slow = read()
    return fast, slow


TRICKY_FACTS = """\
type Location; type Robot;
instance Location L1, L2; instance Robot r;
constant boolean path(Robot r, Location f, Location t);
constant integer dur(Location f, Location t);
constant float speed(Robot r);
constant Location home(Robot r);
path(r, L1, L2) := true;
  dur( L1 ,L2 ) := 12;\t
speed(r) := 1.5;
home(r) := L1;
dur(L2, L1) := -3;
dur(L1, L1) := 0; // a comment after it
dur(L2, L2) :=
  4;
path(r, L2, L1) := false; path(r, L1, L1) := false;
action go(Robot r) { duration := 3; home(r) := L2; };
/* home(r) := L2; */
"""


@pytest.mark.parametrize(
    "text",
    [
        TRICKY_FACTS,
        TRICKY_FACTS.replace("dur(L2, L2) :=\n  4;", "dur(L2, L2) :=\n  4"),  # a syntax error
        TRICKY_FACTS.replace("home(r) := L1;", "home(r) := L1"),  # the next line continues it
        TRICKY_FACTS + "type(r) := L1;\n",  # a keyword where a fact's name goes
        TRICKY_FACTS + "home(r) := not;\n",
        TRICKY_FACTS.replace("action go", "action go(Robot r) {\nhome(r) := L2;\n};\naction g"),
        "constant integer c(Location l);\nc(L1) := 3;\n}\nc(L2) := 4;\n",  # an extra '}'
    ],
)
def test_simple_facts_read_as_lark_reads_them(text: str, monkeypatch: pytest.MonkeyPatch) -> None:
    fast, slow = _both_ways(text, monkeypatch)
    assert fast == slow


def test_simple_facts_are_read_beside_lark() -> None:
    from toolchain.anml.facts import split_facts
    from toolchain.anml.parser import _skip_comments

    rest, facts = split_facts(TRICKY_FACTS, _skip_comments(TRICKY_FACTS), "f.anml")
    assert len(rest) == len(TRICKY_FACTS) and rest.count("\n") == TRICKY_FACTS.count("\n")
    lines = [TRICKY_FACTS[offset:].split("\n")[0].strip() for offset, _ in facts]
    assert lines == [
        "path(r, L1, L2) := true;",
        "dur( L1 ,L2 ) := 12;",
        "speed(r) := 1.5;",
        "home(r) := L1;",
        "dur(L1, L1) := 0; // a comment after it",
    ]  # not a negative number, a fact over two lines, two on a line, or one inside an action


def test_every_corpus_file_reads_the_same_with_the_fast_path(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    files = sorted(corpus("up-anml").rglob("*.anml")) + sorted(corpus("fape-hier").rglob("*.anml"))
    files += sorted((ROOT / "problems").rglob("*.anml")) + sorted(
        (ROOT / "domains").rglob("*.anml")
    )
    assert len(files) > 50
    for path in files:
        text = path.read_text(encoding="utf-8", errors="replace")
        fast, slow = _both_ways(text, monkeypatch)
        assert fast == slow, path
