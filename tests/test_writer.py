"""The ANML writer: the parser's inverse, in canonical layout.

``parse(write(m)) == m`` and ``write(parse(write(m))) == write(m)`` over the UP corpus,
the project's own ANML files and generated models; exact output for the layout.
"""

from __future__ import annotations

import tempfile
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import given, settings

from tests.conftest import ROOT, corpora_dir, corpus, examples
from tests.strategies import GRAMMAR_WORDS, models, models_with_keyword_names, names_in
from toolchain.anml.parser import parse_files, parse_text
from toolchain.anml.writer import write, write_domain, write_expr, write_interval, write_problem
from toolchain.chronicles.check import check
from toolchain.chronicles.model import (
    END,
    START,
    Assignment,
    BoolType,
    Chronicle,
    Condition,
    Constraint,
    Domain,
    Effect,
    Expr,
    Interval,
    IntType,
    Lit,
    Model,
    ObjectDecl,
    ObjectType,
    Op,
    Param,
    Problem,
    Quant,
    RealType,
    Ref,
    StateVar,
    Subtask,
    TaskDecl,
    TimepointDecl,
    TypeDecl,
    Wildcard,
)
from toolchain.diagnostics import NotExpressible


def _layout_ok(text: str) -> None:
    """The canonical layout's invariants, whatever the model."""
    if not text:
        return
    assert text.endswith("\n") and not text.endswith("\n\n"), "ends with one newline"
    assert "\n\n\n" not in text, "at most one blank line"
    assert "\t" not in text
    for line in text.split("\n"):
        assert line == line.rstrip(), f"trailing space in {line!r}"
        indent = len(line) - len(line.lstrip(" "))
        assert indent % 4 == 0, f"indentation of {line!r}"


def assert_round_trip(model: Model) -> str:
    text = write(model)
    _layout_ok(text)
    back = parse_text(text, "<written>")
    assert back == model, text
    assert write(back) == text
    return text


ERROR_FIXTURES = {
    "tests/fixtures/errors/hierarchy.anml",
    "tests/fixtures/errors/three_errors.anml",
}
"""The project's ANML files with mistakes on purpose. Their mistakes are the checker's: they
parse and round-trip like every other file, and the checker must still find mistakes in
them. No project file may fail to parse: a parse error fails the test."""


def assert_file_round_trips(path: Path) -> None:
    """``path`` parses (a parse error fails the test) and round-trips."""
    model = parse_text(path.read_text(encoding="utf-8"), str(path))
    assert_round_trip(model)
    if str(path.relative_to(ROOT)) in ERROR_FIXTURES:
        assert check(model), f"{path} is listed as an error fixture but checks clean"


# ------------------------------------------------------------------- the corpus


def _up_files() -> list[Path]:
    folder = corpora_dir() / "up-anml"
    return sorted(folder.glob("*.anml")) if folder.is_dir() else []


@pytest.mark.parametrize("path", _up_files() or [None], ids=lambda p: p.name if p else "missing")
def test_up_corpus_round_trips(path: Path | None) -> None:
    folder = corpus("up-anml")  # skips here, fails on CI, when it is missing
    assert path is not None and path.parent == folder
    model = parse_text(path.read_text(encoding="utf-8"), str(path))
    assert_round_trip(model)


def test_up_corpus_is_all_there() -> None:
    assert len(sorted(corpus("up-anml").glob("*.anml"))) == 16


def _project_files() -> list[Path]:
    found: set[Path] = set()
    for folder in ("tests/fixtures", "domains", "problems"):
        found.update((ROOT / folder).glob("**/*.anml"))
    return sorted(found)


@pytest.mark.parametrize("path", _project_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_project_files_round_trip(path: Path) -> None:
    assert_file_round_trips(path)


def test_the_project_files_are_found_and_the_error_fixtures_exist() -> None:
    found = {str(p.relative_to(ROOT)) for p in _project_files()}
    assert found >= ERROR_FIXTURES
    assert {"domains/cohoma/natural.anml", "domains/cohoma/optimized.anml"} <= found


# --------------------------------------------------------------------- property


@settings(max_examples=examples(200))
@given(models())
def test_generated_models_round_trip(model: Model) -> None:
    assert_round_trip(model)


@settings(max_examples=examples(100))
@given(models(split=True))
def test_domain_and_problem_files_read_together(model: Model) -> None:
    domain, problem = write_domain(model.domain), write_problem(model.problem)
    _layout_ok(domain)
    _layout_ok(problem)
    with tempfile.TemporaryDirectory() as tmp:
        paths = [Path(tmp) / "domain.anml", Path(tmp) / "problem.anml"]
        paths[0].write_text(domain, encoding="utf-8")
        paths[1].write_text(problem, encoding="utf-8")
        assert parse_files(paths) == model


@settings(max_examples=examples(100))
@given(models_with_keyword_names())
def test_keywords_as_names_round_trip_or_are_refused(model: Model) -> None:
    """Names that are keywords elsewhere: written so they read back, or refused."""
    try:
        write(model)
    except NotExpressible as refusal:  # a refusal (no other error) names the keyword
        keywords = names_in(model) & set(GRAMMAR_WORDS)
        assert any(repr(word) in str(refusal) for word in keywords), (keywords, refusal)
        return
    assert_round_trip(model)


# ------------------------------------------------------------- exact layout

PAPER = """\
type Vehicle; type Robot < Vehicle; type UAV < Robot; type Location;
fluent Location loc(Vehicle v);
constant boolean path(Location f, Location t);
constant integer dur(Vehicle v, Location f, Location t);

action fly(UAV a, Location f, Location t) {
  duration := dur(a, f, t);
  f != t;
  [start] loc(a) == f;
  [all] path(f, t);
  [start, end] loc(a) := t;      // transition: undefined in ]start,end[, t at end
};
task goto(Vehicle v, Location t);
method goto_noop(Vehicle v, Location t) refines goto(v, t) {
  [all] loc(v) == t;
};
method goto_uav(UAV a, Location f, Location i, Location t) refines goto(a, t) {
  [start] loc(a) == f;
  [start] loc(a) != t;
  s1 : fly(a, f, i);
  s2 : goto(a, t);
  end(s1) < start(s2);
};
instance Location L1, L2;
instance UAV uav1;
path(L1, L2) := true;
[start] loc(uav1) := L1;
[end] loc(uav1) == L2;
g1 : goto(uav1, L2);
"""

PAPER_CANONICAL = """\
type Vehicle;
type Robot < Vehicle;
type UAV < Robot;
type Location;

instance Location L1, L2;
instance UAV uav1;

constant boolean path(Location f, Location t);
constant integer dur(Vehicle v, Location f, Location t);

fluent Location loc(Vehicle v);

task goto(Vehicle v, Location t);

action fly(UAV a, Location f, Location t) {
    duration := dur(a, f, t);
    f != t;
    [start] loc(a) == f;
    [all] path(f, t);
    [all] loc(a) := t;
};

method goto_noop(Vehicle v, Location t) refines goto(v, t) {
    [all] loc(v) == t;
};

method goto_uav(UAV a, Location f, Location i, Location t) refines goto(a, t) {
    [start] loc(a) == f;
    [start] loc(a) != t;
    s1 : fly(a, f, i);
    s2 : goto(a, t);
    end(s1) < start(s2);
};

path(L1, L2) := true;

[end] loc(uav1) == L2;

[start] loc(uav1) := L1;

g1 : goto(uav1, L2);
"""


def test_paper_example_canonical() -> None:
    model = parse_text(PAPER)
    assert write(model) == PAPER_CANONICAL
    assert_round_trip(model)


def test_domain_and_problem_apart() -> None:
    domain = Domain(
        types=(TypeDecl("Location"),),
        fluents=(StateVar("at", (), ObjectType("Location")),),
        tasks=(TaskDecl("go", (Param("t", ObjectType("Location")),)),),
    )
    problem = Problem(
        objects=(
            ObjectDecl("a", "Location"),
            ObjectDecl("b", "Location"),
            ObjectDecl("r", "Robot"),
            ObjectDecl("c", "Location"),
        ),
        values=(Assignment(Ref("dist", (Ref("a"), Wildcard())), Lit(0)),),
        init=Chronicle(
            "initial",
            "initial",
            conditions=(Condition(Interval(END, END), Op("==", (Ref("at"), Ref("b")))),),
            effects=(Effect(Interval(START, START), Ref("at"), ":=", Ref("a")),),
            subtasks=(Subtask("g1", "go", (Ref("b"),)), Subtask("g2", "go", (Ref("c"),))),
            constraints=(
                Constraint(Op("<", (Ref("end", (Ref("g1"),)), Ref("start", (Ref("g2"),))))),
            ),
        ),
    )
    assert write_domain(domain) == (
        "type Location;\n\nfluent Location at;\n\ntask go(Location t);\n"
    )
    assert write_problem(problem) == (
        "instance Location a, b;\n"
        "instance Robot r;\n"
        "instance Location c;\n"
        "\n"
        "dist(a, *) := 0;\n"
        "\n"
        "[end] at == b;\n"
        "\n"
        "[start] at := a;\n"
        "\n"
        "g1 : go(b);\n"
        "g2 : go(c);\n"
        "\n"
        "end(g1) < start(g2);\n"
    )
    assert write(Model(domain, problem)) == write_domain(domain) + "\n" + write_problem(problem)


def test_empty_model_is_empty_text() -> None:
    assert write(Model()) == ""
    assert parse_text("") == Model()


def test_declarations() -> None:
    domain = Domain(
        types=(TypeDecl("A"), TypeDecl("B", "A")),
        constants=(
            StateVar("speed", (), RealType(), Lit(Fraction(5))),
            StateVar("cap", (Param("x", ObjectType("A")),), IntType(0, None)),
        ),
        fluents=(
            StateVar("x", (), BoolType(), Lit(False)),
            StateVar("level", (Param("b", ObjectType("B")),), IntType(None, 10), Lit(-1)),
            StateVar("ratio", (), RealType(Fraction(-1, 2), Fraction(25, 4))),
        ),
        tasks=(TaskDecl("idle", ()),),
        actions=(Chronicle("action", "noop"),),
        methods=(Chronicle("method", "m", task=Ref("idle")),),
    )
    assert write_domain(domain) == (
        "type A;\n"
        "type B < A;\n"
        "\n"
        "constant float speed := 5.0;\n"
        "constant integer[0, infinity] cap(A x);\n"
        "\n"
        "fluent boolean x := false;\n"
        "fluent integer[-infinity, 10] level(B b) := -1;\n"
        "fluent float[-0.5, 6.25] ratio;\n"
        "\n"
        "task idle();\n"
        "\n"
        "action noop() {};\n"
        "\n"
        "method m() refines idle() {};\n"
    )
    assert_round_trip(Model(domain))


def test_chronicle_order_and_statements() -> None:
    d = Ref("duration")
    action = Chronicle(
        "action",
        "a",
        (Param("r", ObjectType("R")), Param("n", IntType(1, 3))),
        subtasks=(Subtask("s", "t", ()),),
        effects=(Effect(Interval(START, END), Ref("busy", (Ref("r"),)), ":+=", Lit(1)),),
        conditions=(Condition(Interval(START, END, True, True), Ref("ok")),),
        constraints=(
            Constraint(Op("==", (d, Lit(5)))),
            Constraint(Op("and", (Op(">=", (d, Lit(2))), Op("<=", (d, Ref("n")))))),
            Constraint(Op("!=", (Ref("r"), Ref("q")))),
        ),
        timepoints=(TimepointDecl("mid"), TimepointDecl("late")),
        variables=(
            Param("x", ObjectType("R")),
            Param("y", ObjectType("R")),
            Param("z", BoolType()),
        ),
    )
    text = write(Model(Domain(actions=(action,))))
    assert text == (
        "action a(R r, integer[1, 3] n) {\n"
        "    variable R x, y;\n"
        "    variable boolean z;\n"
        "    timepoint mid, late;\n"
        "    duration := 5;\n"
        "    duration :in [2, n];\n"
        "    r != q;\n"
        "    (all) ok;\n"
        "    [all] busy(r) :+= 1;\n"
        "    s : t();\n"
        "};\n"
    )
    assert_round_trip(Model(Domain(actions=(action,))))
    method = Chronicle(
        "method",
        "m",
        task=Ref("t"),
        constraints=action.constraints[:1],
        subtasks=action.subtasks,
        conditions=action.conditions,
    )
    assert write(Model(Domain(methods=(method,)))) == (
        "method m() refines t() {\n    (all) ok;\n    s : t();\n    duration := 5;\n};\n"
    )


def test_duration_at_top_level_is_a_constraint_not_a_value() -> None:
    init = Chronicle(
        "initial", "initial", constraints=(Constraint(Op("==", (Ref("duration"), Lit(3)))),)
    )
    model = Model(problem=Problem(init=init))
    assert write(model) == "duration == 3;\n"
    assert_round_trip(model)


def test_conditional_and_quantified_effects() -> None:
    y, z = Condition(Interval(END, END), Ref("y")), Condition(Interval(START, START), Ref("z"))
    location = (Param("l", ObjectType("Location")),)
    effects = (
        Effect(Interval(END, END), Ref("x"), ":=", Lit(True), when=(y,)),
        Effect(Interval(END, END), Ref("w"), ":-=", Lit(2), when=(y, z)),
        Effect(Interval(END, END), Ref("v", (Ref("l"),)), ":=", Lit(False), location, (y, z)),
        Effect(Interval(START, START), Ref("seen", (Ref("l"),)), ":=", Lit(False), location),
        Effect(Interval(START, START), Ref("done", (Ref("l"),)), ":=", Lit(False), location),
        Effect(Interval(START, START), Ref("x"), ":=", Lit(False)),
    )
    model = Model(Domain(actions=(Chronicle("action", "a", effects=effects),)))
    assert write(model) == (
        "action a() {\n"
        "    when [end] y {\n"
        "        [end] x := true;\n"
        "        when [start] z {\n"
        "            [end] w :-= 2;\n"
        "            [end] forall (Location l) {\n"
        "                v(l) := false;\n"
        "            };\n"
        "        };\n"
        "    };\n"
        "    [start] forall (Location l) {\n"
        "        seen(l) := false;\n"
        "        done(l) := false;\n"
        "    };\n"
        "    [start] x := false;\n"
        "};\n"
    )
    assert_round_trip(model)


def test_quantified_conditions() -> None:
    inner = Quant("forall", (Param("m", ObjectType("L")),), (Ref("p", (Ref("m"),)),))
    body = (Ref("v", (Ref("l"),)), inner, Op("not", (Ref("q"),)))
    quant = Quant("exists", (Param("l", ObjectType("L")), Param("b", BoolType())), body)
    init = Chronicle(
        "initial",
        "initial",
        conditions=(
            Condition(Interval(END, END), quant),
            Condition(Interval(END, END), Op("or", (inner, Ref("r")))),
            Condition(Interval(END, END), Quant("forall", (), ())),
        ),
    )
    model = Model(problem=Problem(init=init))
    assert write(model) == (
        "[end] exists (L l, boolean b) {\n"
        "    v(l);\n"
        "    forall (L m) {\n"
        "        p(m);\n"
        "    };\n"
        "    not q;\n"
        "};\n"
        "[end] forall (L m) { p(m); } or r;\n"
        "[end] forall () {};\n"
    )
    assert_round_trip(model)


def test_unlabelled_subtasks_get_fresh_labels() -> None:
    method = Chronicle(
        "method",
        "m",
        task=Ref("t"),
        subtasks=(Subtask(None, "a", ()), Subtask("t1", "b", ()), Subtask(None, "c", ())),
    )
    assert write(Model(Domain(methods=(method,)))) == (
        "method m() refines t() {\n    t2 : a();\n    t1 : b();\n    t3 : c();\n};\n"
    )


# ------------------------------------------------------------------ expressions


def a(name: str = "a") -> Ref:
    return Ref(name)


def op(name: str, *args: Expr) -> Op:
    return Op(name, args)  # type: ignore[arg-type]


b, c = Ref("b"), Ref("c")

EXPRESSIONS: list[tuple[Expr, str]] = [
    # left-associative: a right operand of the same level needs parentheses
    (op("and", op("and", a(), b), c), "a and b and c"),
    (op("and", a(), op("and", b, c)), "a and (b and c)"),
    (op("-", op("-", a(), b), c), "a - b - c"),
    (op("-", a(), op("-", b, c)), "a - (b - c)"),
    (op("/", a(), op("*", b, c)), "a / (b * c)"),
    (op("*", op("+", a(), b), c), "(a + b) * c"),
    (op("+", a(), op("*", b, c)), "a + b * c"),
    # implies is right-associative
    (op("implies", a(), op("implies", b, c)), "a implies b implies c"),
    (op("implies", op("implies", a(), b), c), "(a implies b) implies c"),
    # precedence: implies < or < xor < and < not < comparison < + < * < unary
    (op("or", op("and", a(), b), c), "a and b or c"),
    (op("and", op("or", a(), b), c), "(a or b) and c"),
    (op("xor", op("or", a(), b), c), "(a or b) xor c"),
    (op("or", op("xor", a(), b), c), "a xor b or c"),
    (op("not", op("and", a(), b)), "not (a and b)"),
    (op("and", a(), op("not", b)), "a and not b"),
    (op("not", op("==", a(), b)), "not a == b"),
    (op("==", op("not", a()), b), "(not a) == b"),
    (op("not", op("not", a())), "not not a"),
    # comparisons are non-associative
    (op("==", op("<", a(), b), c), "(a < b) == c"),
    (op("<=", a(), op(">", b, c)), "a <= (b > c)"),
    (
        op("<=", op("+", Ref("end", (Ref("s1"),)), Lit(5)), Ref("start", (Ref("s2"),))),
        "end(s1) + 5 <= start(s2)",
    ),
    # unary minus, and numbers
    (op("neg", a()), "-a"),
    (op("neg", Lit(1)), "-(1)"),
    (Lit(-1), "-1"),
    (op("neg", Lit(-1)), "-(-1)"),
    (op("neg", op("neg", a())), "-(-a)"),
    (op("neg", op("+", a(), b)), "-(a + b)"),
    (op("-", a(), Lit(-1)), "a - -1"),
    (op("*", Lit(-2), a()), "-2 * a"),
    (op("neg", Lit(Fraction(1, 4))), "-(0.25)"),
    (Lit(Fraction(5)), "5.0"),
    (Lit(Fraction(1, 4)), "0.25"),
    (Lit(Fraction(-3, 8)), "-0.375"),
    (Lit(Fraction(1, 10)), "0.1"),
    (Lit(Fraction(0)), "0.0"),
    (Lit(True), "true"),
    (Lit(False), "false"),
    (Lit(0), "0"),
    # references, wildcard, quantifiers
    (Ref("loc", (Ref("a"), Wildcard())), "loc(a, *)"),
    (Ref("x", ()), "x"),
    (Ref("f", (op("+", a(), b),)), "f(a + b)"),
    (Quant("forall", (Param("x", ObjectType("T")),), (a(), b)), "forall (T x) { a; b; }"),
    (op("and", Quant("exists", (), ()), a()), "exists () {} and a"),
    # `not` may name something only right after an arithmetic or comparison operator
    (op("==", a(), Ref("not")), "a == not"),
]


def _constraint_model(expr: Expr) -> Model:
    init = Chronicle("initial", "initial", constraints=(Constraint(op("==", Ref("z"), expr)),))
    return Model(problem=Problem(init=init))


@pytest.mark.parametrize(("expr", "text"), EXPRESSIONS, ids=[t for _, t in EXPRESSIONS])
def test_expression(expr: Expr, text: str) -> None:
    assert write_expr(expr) == text
    assert_round_trip(_constraint_model(expr))


@pytest.mark.parametrize(
    ("expr", "text"),
    [
        (Lit(Fraction(1, 3)), "1.0 / 3.0"),
        (Lit(Fraction(-1, 3)), "-1.0 / 3.0"),
        (op("*", a(), Lit(Fraction(2, 3))), "a * (2.0 / 3.0)"),
    ],
)
def test_real_without_finite_decimal(expr: Expr, text: str) -> None:
    """No ANML literal has this value: it is written as a division of the same value."""
    assert write_expr(expr) == text
    assert write(parse_text(write(_constraint_model(expr)))) == write(_constraint_model(expr))


def test_real_without_decimal_reads_back_as_a_division() -> None:
    back = parse_text(f"x == {write_expr(Lit(Fraction(1, 3)))};")
    (constraint,) = back.problem.init.constraints
    assert constraint.expr == op("==", Ref("x"), op("/", Lit(Fraction(1)), Lit(Fraction(3))))


INTERVALS: list[tuple[Interval, str]] = [
    (Interval(START, END), "[all]"),
    (Interval(START, END, True, True), "(all)"),
    (Interval(START, END, True, False), "(start, end]"),
    (Interval(START, END, False, True), "[start, end)"),
    (Interval(START, START), "[start]"),
    (Interval(END, END, True, True), "(end, end)"),
    (Interval(Lit(10), Lit(10)), "[10]"),
    (Interval(op("+", START, Lit(10)), END), "[start + 10, end]"),
    (
        Interval(Ref("end", (Ref("s1"),)), Ref("start", (Ref("s2"),)), True, False),
        "(end(s1), start(s2)]",
    ),
    (Interval(Ref("all"), Ref("all")), "[(all)]"),
    (Interval(op("+", Ref("all"), Lit(1)), END), "[(all + 1), end]"),
    (Interval(START, Ref("all")), "[start, all]"),
]


@pytest.mark.parametrize(("interval", "text"), INTERVALS, ids=[t for _, t in INTERVALS])
def test_interval(interval: Interval, text: str) -> None:
    assert write_interval(interval) == text
    init = Chronicle("initial", "initial", conditions=(Condition(interval, Ref("x")),))
    assert_round_trip(Model(problem=Problem(init=init)))


# ------------------------------------------------------------- keywords as names


def test_names_that_are_keywords_elsewhere() -> None:
    text = """\
type type;
fluent type when(type from) := false;
constant boolean goal;
constant integer and;
action action(type start, type end) {
    [start] when(start) := true;
    (goal == true);
};
instance type timepoint;
(goal := true);
and := 3;
(goal == true);
[start] when(timepoint) := false;
"""
    model = parse_text(text)
    assert assert_round_trip(model) == (
        "type type;\n"
        "\n"
        "instance type timepoint;\n"
        "\n"
        "constant boolean goal;\n"
        "constant integer and;\n"
        "\n"
        "fluent type when(type from) := false;\n"
        "\n"
        "action action(type start, type end) {\n"
        "    (goal == true);\n"
        "    [start] when(start) := true;\n"
        "};\n"
        "\n"
        "(goal := true);\n"
        "and := 3;\n"
        "\n"
        "[start] when(timepoint) := false;\n"
        "\n"
        "(goal == true);\n"
    )


@pytest.mark.parametrize(
    ("model", "message"),
    [
        (Model(problem=Problem(values=(Assignment(Ref("forall"), Lit(1)),))), "forall"),
        (Model(problem=Problem(values=(Assignment(Ref("true"), Lit(1)),))), "true"),
        (Model(problem=Problem(values=(Assignment(Ref("x"), Ref("not")),))), "not"),
        (Model(problem=Problem(objects=(ObjectDecl("and", "T"),))), "and"),
        (Model(problem=Problem(objects=(ObjectDecl("a", "boolean"),))), "boolean"),
        (Model(Domain(fluents=(StateVar("f", (), ObjectType("integer")),))), "integer"),
        (
            Model(
                problem=Problem(
                    init=Chronicle("initial", "initial", subtasks=(Subtask("when", "t", ()),))
                )
            ),
            "when",
        ),
        (Model(Domain(fluents=(StateVar("f", (), RealType(Fraction(1, 3))),))), "1/3"),
    ],
)
def test_unwritable_models_are_refused(model: Model, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        write(model)
