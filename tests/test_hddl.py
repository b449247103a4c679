"""The HDDL reader and writer: the mapping to chronicles, the tolerances, diagnostics,
the IPC 2020 and HDDL 2.1 corpora (parse, check, round trip), and CoHoMa to HDDL 2.1."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest

from tests.conftest import FIXTURES, ROOT, corpora_dir, corpus
from toolchain.chronicles.check import check
from toolchain.chronicles.model import (
    END,
    START,
    BoolType,
    Chronicle,
    Condition,
    Constraint,
    Effect,
    Interval,
    Lit,
    Model,
    ObjectType,
    Op,
    Param,
    Quant,
    RealType,
    Ref,
    Subtask,
    TypeDecl,
)
from toolchain.diagnostics import HanmlError, render_all
from toolchain.hddl.parser import local_names, model_names, parse_files, parse_text
from toolchain.hddl.writer import write_domain, write_problem

HDDL = FIXTURES / "hddl"
AT_START = Interval(START, START)
AT_END = Interval(END, END)


def before(a: str, b: str) -> Constraint:
    return Constraint(Op("<", (Ref("end", (Ref(a),)), Ref("start", (Ref(b),)))))


def v(name: str) -> Ref:
    return Ref(name)


def fixture(*names: str) -> Model:
    return parse_files([HDDL / n for n in names])


def round_trip(model: Model, tmp_path: Path) -> Model:
    """Write the domain and the problem to two files and read them back together."""
    domain, problem = tmp_path / "domain.hddl", tmp_path / "problem.hddl"
    domain.write_text(write_domain(model), encoding="utf-8")
    problem.write_text(write_problem(model), encoding="utf-8")
    return parse_files([domain, problem])


def errors(text: str, name: str = "x.hddl") -> str:
    with pytest.raises(HanmlError) as caught:
        parse_text(text, name)
    return render_all(caught.value.diagnostics, {name: text})


# ------------------------------------------------------------------- the mapping

SMALL = """\
(define (domain small)
  (:requirements :typing :hierarchy :negative-preconditions :method-preconditions)
  (:types truck - vehicle place)
  (:predicates (at ?v - vehicle ?p - place) (road ?a ?b - place))
  (:task go :parameters (?v - vehicle ?p - place))
  (:action move
    :parameters (?v - vehicle ?a ?b - place)
    :precondition (and (at ?v ?a) (road ?a ?b) (not (= ?a ?b)))
    :effect (and (not (at ?v ?a)) (at ?v ?b)))
  (:method go-on
    :parameters (?v - vehicle ?a ?b - place)
    :task (go ?v ?b)
    :precondition (at ?v ?a)
    :ordered-subtasks (and (move ?v ?a ?b) (go ?v ?b))
    :constraints (not (= ?a ?b))))
(define (problem small-1)
  (:domain small)
  (:objects t1 - truck p1 p2 - place)
  (:htn :parameters () :ordered-subtasks (and (go t1 p2)))
  (:init (at t1 p1) (road p1 p2))
  (:goal (at t1 p2)))
"""


def test_types_predicates_tasks() -> None:
    model = parse_text(SMALL)
    domain = model.domain
    assert domain.types == (
        TypeDecl("truck", "vehicle"),
        TypeDecl("place"),
        TypeDecl("vehicle"),  # only ever named as a parent: declared under object
    )
    at = domain.fluents[0]
    assert (at.name, at.type, at.default) == ("at", BoolType(), Lit(False))
    assert at.params == (Param("v", ObjectType("vehicle")), Param("p", ObjectType("place")))
    assert domain.fluents[1].params[1] == Param("b", ObjectType("place"))
    assert domain.tasks[0].name == "go"


def test_instantaneous_action_conditions_at_start_effects_at_end() -> None:
    move = parse_text(SMALL).domain.actions[0]
    assert move.constraints == ()  # no duration constraint: the duration is free
    assert move.conditions == (
        Condition(AT_START, Ref("at", (v("v"), v("a")))),
        Condition(AT_START, Ref("road", (v("a"), v("b")))),
        Condition(AT_START, Op("not", (Op("==", (v("a"), v("b"))),))),
    )
    # the delete is guarded: where a = b the add wins (docs/hddl.md, "Delete and add")
    guard = Condition(AT_END, Op("!=", (v("a"), v("b"))))
    assert move.effects == (
        Effect(AT_END, Ref("at", (v("v"), v("a"))), ":=", Lit(False), when=(guard,)),
        Effect(AT_END, Ref("at", (v("v"), v("b"))), ":=", Lit(True)),
    )


def test_method_labels_orderings_constraints() -> None:
    method = parse_text(SMALL).domain.methods[0]
    assert method.name == "go_on"  # '-' is '_' in the model: ANML names have no '-'
    assert method.task == Ref("go", (v("v"), v("b")))
    assert method.conditions == (Condition(AT_START, Ref("at", (v("v"), v("a")))),)
    assert method.subtasks == (
        Subtask("task0", "move", (v("v"), v("a"), v("b"))),
        Subtask("task1", "go", (v("v"), v("b"))),
    )
    assert method.constraints == (
        before("task0", "task1"),
        Constraint(Op("not", (Op("==", (v("a"), v("b"))),))),
    )


def test_problem_is_the_initial_chronicle() -> None:
    model = parse_text(SMALL)
    init = model.problem.init
    assert [o.name for o in model.problem.objects] == ["t1", "p1", "p2"]
    assert init.subtasks == (Subtask("task0", "go", (v("t1"), v("p2"))),)
    assert init.effects == (
        Effect(AT_START, Ref("at", (v("t1"), v("p1"))), ":=", Lit(True)),
        Effect(AT_START, Ref("road", (v("p1"), v("p2"))), ":=", Lit(True)),
    )
    assert init.conditions == (Condition(AT_END, Ref("at", (v("t1"), v("p2")))),)
    assert check(model) == []


def test_temporal_hddl21() -> None:
    model = fixture("temporal.hddl", "temporal_problem.hddl")
    assert check(model) == []
    domain = model.domain
    assert [f.type for f in domain.fluents] == [BoolType(), BoolType(), RealType(), RealType()]
    move, wait = domain.actions
    distance = Ref("distance", (v("a"), v("b")))
    assert move.constraints == (
        Constraint(Op("==", (Ref("duration"), Op("/", (distance, Lit(2)))))),
    )
    assert move.conditions[1] == Condition(
        Interval(START, END, left_open=True, right_open=True),  # over all: ]start, end[
        Ref("open", (v("b"),)),
    )
    assert move.effects[2] == Effect(AT_END, Ref("battery", (v("r"),)), ":-=", distance)
    assert wait.effects == (Effect(AT_END, Ref("battery", (v("r"),)), ":+=", Lit(Fraction("1.5"))),)
    method = domain.methods[0]
    assert method.constraints == (
        Constraint(Op("<=", (Ref("duration"), Lit(100)))),
        before("t0", "t1"),
        Constraint(
            Op(
                "<=",
                (
                    Op("+", (Ref("end", (v("t1"),)), Lit(2))),
                    Ref("start", (v("t2"),)),
                ),
            )
        ),
        before("t0", "t2"),
        Constraint(Op("not", (Op("==", (v("a"), v("b"))),))),
    )
    assert method.conditions[1].interval == Interval(START, END, True, True)
    init = model.problem.init
    assert init.variables == (Param("p", ObjectType("place")),)
    assert init.effects[-2:] == (
        Effect(Interval(Lit(10), Lit(10)), Ref("open", (v("shop"),)), ":=", Lit(True)),
        Effect(
            Interval(Lit(Fraction("50.5")), Lit(Fraction("50.5"))),
            Ref("open", (v("shop"),)),
            ":=",
            Lit(False),
        ),
    )


def test_quantifiers_conditional_effects_case_and_variables() -> None:
    model = fixture("names.hddl")
    assert check(model) == []
    domain = model.domain
    # one symbol per name whatever its case, spelled as first seen
    assert [t.name for t in domain.types] == ["Truck", "Car", "Place", "Vehicle"]
    assert [f.name for f in domain.fluents] == ["At", "Free", "handempty"]
    drive = domain.actions[0]
    # `?truck` would hide the constant `truck`, `?start` the timepoint: renamed;
    # `(either truck vehicle)` is just `vehicle`
    assert drive.params == (
        Param("truck_var", ObjectType("Vehicle")),
        Param("start_var", ObjectType("Place")),
        Param("TO", ObjectType("Place")),
    )
    conditions = [c.expr for c in drive.conditions]
    assert conditions[1] == Op("not", (Ref("At", (v("truck"), v("TO"))),))
    assert conditions[2] == Op("or", (Ref("Free", (v("TO"),)), Ref("handempty")))
    assert conditions[3] == Op(
        "implies",
        (
            Ref("Free", (v("start_var"),)),
            Quant("exists", (Param("x", ObjectType("Place")),), (Ref("Free", (v("x"),)),)),
        ),
    )
    last = drive.effects[-1]
    assert last.forall == (Param("x", ObjectType("Place")),)
    assert last.when == (Condition(AT_START, Ref("Free", (v("x"),))),)
    assert domain.methods[0].task == Ref("Go", (v("v"), v("p")))


def test_either_must_be_exact_on_variables() -> None:
    text = """(define (domain d)
  (:types a b - object)
  (:predicates (p ?x - (either a b)))
  (:action go :parameters (?x - (either a b)) :precondition (p ?x)))
"""
    assert errors(text) == (
        "x.hddl:4:33: error: an 'either' type on a variable has no chronicle form: a "
        "variable has one type\n"
        "   4 |   (:action go :parameters (?x - (either a b)) :precondition (p ?x)))\n"
        "     |                                 ^^^^^^^^^^^^\n"
        "  hint: use a common parent type, or one action or method per type"
    )
    signature_only = text.replace("(:action go :parameters (?x - (either a b))", "(:action go")
    model = parse_text(signature_only.replace(":precondition (p ?x)", ""))
    assert model.domain.fluents[0].params == (Param("x", ObjectType("object")),)


# ------------------------------------------------------------------ tolerances


def test_type_predicate_task_action_clashes(tmp_path: Path) -> None:
    model = fixture("clash_domain.hddl", "clash_problem.hddl")
    assert check(model) == []
    domain = model.domain
    assert [t.name for t in domain.types] == ["shot", "cocktail"]
    assert [f.name for f in domain.fluents] == ["shot_fluent", "Clean", "full"]
    assert [t.name for t in domain.tasks] == ["fill", "serve"]
    assert [a.name for a in domain.actions] == ["fill_action"]
    assert [m.name for m in domain.methods] == ["serve_method", "fill_method"]
    assert [o.name for o in model.objects] == ["clean", "s1", "full_obj", "c1"]
    assert domain.methods[0].subtasks[0].task == "fill"  # a subtask names the task first
    text = write_domain(model)
    assert "(shot ?s - shot)" in text and "(:action fill\n" in text
    assert "(:method serve\n" in text
    assert "s1 full - shot" in write_problem(model)
    assert round_trip(model, tmp_path) == model


def test_model_names_and_local_names() -> None:
    names = model_names(
        {
            "type": ["shot", "integer"],
            "sv": ["shot", "end", "shot_fluent"],
            "task": ["go"],
            "action": ["go"],
            "method": ["go"],
            "object": ["shot", "start", "a"],
        }
    )
    assert names == {
        "type": ["shot", "integer_type"],
        "sv": ["shot_fluent", "end_fluent", "shot_fluent_fluent"],
        "task": ["go"],
        "action": ["go_action"],
        "method": ["go_method"],
        "object": ["shot", "start_obj", "a"],
    }
    assert local_names(["x", "x", "and", "a"], ["a"]) == ["x", "x_var", "and_var", "a_var"]


def test_sections_in_any_order(tmp_path: Path) -> None:
    model = fixture("out_of_order_domain.hddl", "out_of_order_problem.hddl")
    assert check(model) == []
    method = model.domain.methods[0]
    assert [s.label for s in method.subtasks] == ["t2", "t1"]
    assert method.constraints == (before("t1", "t2"),)
    assert model.problem.init.conditions[0].expr == Ref("at", (v("p1"), v("c")))
    assert round_trip(model, tmp_path) == model


def test_htn_after_init_is_the_same_problem() -> None:
    domain = (HDDL / "out_of_order_domain.hddl").read_text(encoding="utf-8")
    htn = "(:htn :subtasks (deliver p1 c))"
    init = "(:init (at p1 a) (road a b) (road b c))"
    head = "(define (problem p) (:domain Out-Of-Order) (:objects a b c - place p1 - package)"
    first = parse_text(domain + f"{head} {htn} {init})")
    second = parse_text(domain + f"{head} {init} {htn})")
    assert first == second
    assert check(second) == []


def test_duplicate_type_with_the_same_parent() -> None:
    model = fixture("duplicate_type.hddl")
    assert check(model) == []
    assert model.domain.types == (
        TypeDecl("truck", "vehicle"),
        TypeDecl("train", "vehicle"),
        TypeDecl("vehicle", "thing"),
        TypeDecl("place", "location"),
        TypeDecl("thing"),
        TypeDecl("location"),
    )


def test_multiple_inheritance_is_an_error() -> None:
    text = "(define (domain d)\n  (:types a - b\n          a - c))\n"
    assert errors(text) == (
        "x.hddl:3:15: error: type 'a' has two parents, 'b' (at x.hddl:2:15) and 'c', neither "
        "below the other: the chronicle model has single inheritance\n"
        "   3 |           a - c))\n"
        "     |               ^\n"
        "  hint: give the type one parent, or make one parent a subtype of the other"
    )


# ------------------------------------------------------------- IPC files as they are


def test_ipc_files_as_they_are(capsys: pytest.CaptureFixture[str]) -> None:
    """What pandaPIparser accepts: each accepted with a positioned warning (docs/hddl.md,
    "Tolerances"), and a problem file named .pddl."""
    from toolchain import pipeline

    files = [HDDL / "ipc_as_they_are_domain.hddl", HDDL / "ipc_as_they_are_problem.pddl"]
    model = pipeline.load(files)
    said = capsys.readouterr().err
    warnings = [
        (w.span.file.rsplit("/", 1)[-1], w.span.line, w.span.column)
        for w in model.warnings
        if w.span
    ]
    assert warnings == [
        ("ipc_as_they_are_domain.hddl", 12, 17),  # big-truck - vehicle: redundant
        ("ipc_as_they_are_domain.hddl", 19, 23),  # (drive ?v ?p): the cast
        ("ipc_as_they_are_problem.pddl", 3, 13),  # depot, the domain's constant again
    ]
    assert all(w.severity == "warning" for w in model.warnings)
    assert said.count("warning:") == 3 and "ipc_as_they_are_domain.hddl:19:23" in said
    assert [(t.name, t.parent) for t in model.domain.types if t.name == "big_truck"] == [
        ("big_truck", "truck")
    ]
    (method,) = model.domain.methods
    assert method.params[0].type == ObjectType("truck")  # narrowed: only trucks drive
    assert [o.name for o in model.problem.objects] == ["t1", "home"]
    assert [o.name for o in model.domain.objects] == ["depot"]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (  # a parent below the other one: the nearer one is kept
            "(define (domain d) (:types a - c a - b b - c))",
            None,
        ),
        (
            "(define (domain d) (:types a b c) (:task t :parameters (?x - b))\n"
            "  (:method m :parameters (?x - a) :task (t ?x) :subtasks ()))",
            "x.hddl:2:45: error: '?x' (a a) is passed to 't' as a b: no object is both",
        ),
        (
            "(define (domain d) (:types a b) (:constants k - a))\n"
            "(define (problem p) (:domain d) (:objects k - b))",
            "x.hddl:2:43: error: the object 'k' is declared as a b, but it is the domain's "
            "constant 'k' at x.hddl:1:45, a a",
        ),
    ],
    ids=["nearer-parent", "cast-between-unrelated-types", "constant-with-another-type"],
)
def test_ipc_tolerances_where_the_meaning_is_not_clear(text: str, message: str | None) -> None:
    if message is None:
        model = parse_text(text, "x.hddl")
        first = model.domain.types[0]
        assert (first.name, first.parent) == ("a", "b")
        assert [w.span.column for w in model.warnings if w.span] == [38]  # the "- b"
        return
    assert errors(text).startswith(message)


# ------------------------------------------------------------------- diagnostics


def test_syntax_error_is_positioned() -> None:
    text = (HDDL / "syntax_error.hddl").read_text(encoding="utf-8")
    assert errors(text, "syntax_error.hddl") == (
        "syntax_error.hddl:9:18: error: unexpected 'x'; expected ')', '-', a variable\n"
        "   9 |     :parameters (x)\n"
        "     |                  ^\n"
        "  hint: variables start with '?': '?x'"
    )


def test_unsupported_construct_says_so() -> None:
    text = (HDDL / "unsupported.hddl").read_text(encoding="utf-8")
    assert errors(text, "unsupported.hddl") == (
        "unsupported.hddl:5:4: error: PDDL3 trajectory constraints (':constraints' in a "
        "domain) have no chronicle form\n"
        "   5 |   (:constraints (sometime (done)))\n"
        "     |    ^^^^^^^^^^^^\n"
        "  hint: state them as conditions of the goal or of the methods instead"
    )


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("(define (domain d)\n  (:predicates (p))\n", "x.hddl:1:1: error: '(' is never closed"),
        (
            "(define (domain d) (:predicates (p)))\n)\n",
            "x.hddl:2:1: error: unexpected ')': nothing is open here",
        ),
        (
            "(define (domain d) (:action a :cost 3))",
            "x.hddl:1:31: error: unknown key ':cost' in action 'a'",
        ),
        (
            "(define (domain d) (:functions (f)) (:action a :effect (scale-up (f) 2)))",
            "x.hddl:1:57: error: 'scale-up' has no chronicle form",
        ),
        (
            "(define (problem p) (:init) (:metric minimize (total-cost)))",
            "x.hddl:1:30: error: a plan metric (':metric') has no chronicle form",
        ),
        (
            "(define (domain d) (:predicates (p)) (:durative-action a :duration (= ?duration 1)"
            " :effect (over all (p))))",
            "x.hddl:1:93: error: an effect happens 'at start' or 'at end', not 'over all'",
        ),
        (
            "(define (domain d) (:predicates (p)) (:durative-action a :duration (= ?duration 1)"
            " :condition (p)))",
            "x.hddl:1:96: error: unexpected 'p'; expected ')', 'and', 'at start', 'at end' or "
            "'over all', 'forall'",
        ),
    ],
    ids=["unclosed", "extra-paren", "unknown-key", "scale-up", "metric", "over-all", "untimed"],
)
def test_diagnostics(text: str, message: str) -> None:
    assert errors(text).splitlines()[0] == message


# -------------------------------------------------------------------- the writer


def test_writer_round_trips_the_fixtures(tmp_path: Path) -> None:
    for names in (
        ("temporal.hddl", "temporal_problem.hddl"),
        ("names.hddl",),
        ("duplicate_type.hddl",),
        ("clash_domain.hddl", "clash_problem.hddl"),
    ):
        model = fixture(*names)
        assert round_trip(model, tmp_path) == model, names


def test_writer_hddl1_and_hddl21() -> None:
    flat = write_domain(parse_text(SMALL), "small")
    assert "(:action move" in flat and ":durative" not in flat
    assert ":ordered-subtasks (and\n      (move ?v ?a ?b)\n      (go ?v ?b)\n    )" in flat
    temporal = write_domain(fixture("temporal.hddl"))
    assert "(:durative-action move" in temporal and "(:durative-method visit-via" in temporal
    assert "(over all (open ?b))" in temporal
    assert "(<= (+ (end t1) 2) (start t2))" in temporal


OBJECT_FUNCTIONS = """\
(define (domain objects)
  (:requirements :typing :object-fluents :durative-actions :hierarchy)
  (:types robot place)
  (:functions (where ?r - robot) - place)
  (:task go :parameters (?r - robot ?p - place))
  (:durative-action move :parameters (?r - robot ?p - place) :duration (= ?duration 2)
    :condition (at start (not (= (where ?r) ?p)))
    :effect (at end (assign (where ?r) ?p)))
  (:method go :parameters (?r - robot ?p - place) :task (go ?r ?p) :subtasks (move ?r ?p)))
(define (problem p) (:domain objects) (:objects r - robot a b - place)
  (:htn :subtasks (go r b)) (:init (= (where r) a)))
"""


def test_object_functions() -> None:
    model = parse_text(OBJECT_FUNCTIONS)
    assert check(model) == []
    assert model.domain.fluents[0].type == ObjectType("place")
    move = model.domain.actions[0]
    assert move.effects == (Effect(AT_END, Ref("where", (v("r"),)), ":=", v("p")),)
    assert model.problem.init.effects == (Effect(AT_START, Ref("where", (v("r"),)), ":=", v("a")),)
    domain = write_domain(model, object_fluents="functions")
    problem = write_problem(model, object_fluents="functions")
    assert "(where ?r - robot) - place" in domain and ":object-fluents" in domain
    assert parse_text(domain + problem) == model
    # as predicates (the default): the value is the last argument
    domain = write_domain(model)
    assert "(where ?r - robot ?value - place)" in domain
    assert "(at end (where ?r ?p))" in domain
    assert "(forall (?x1 - place) (at end (not (where ?r ?x1))))" in domain
    assert "(where r a)" in write_problem(model)
    assert check(parse_text(domain + write_problem(model))) == []


def test_writer_names_what_hddl_cannot_say() -> None:
    from toolchain.anml.parser import parse_text as anml

    model = anml(
        "type L; fluent boolean p(L l);\naction a(L l) { duration := 10; [start + 5] p(l); };\n"
    )
    with pytest.raises(ValueError, match=r"a condition over '\[start \+ 5\]' has no HDDL 2.1"):
        write_domain(model)
    clash = anml("type L; type l; fluent boolean p(L x);\n")
    with pytest.raises(ValueError, match="differ only by case"):
        write_domain(clash)


def test_requirements_are_read_off_the_written_form() -> None:
    """What the text uses, it requires: ``xor`` is written with ``or`` and ``not``, an
    ``exists`` with two conditions is a disjunction, a duration ``=`` is an equality."""
    from toolchain.anml.parser import parse_text as anml
    from toolchain.hddl.form import DomainForm, Method, Network, requirements

    model = anml(
        "type L; fluent boolean p(L l); fluent boolean q;\n"
        "action a(L l) { [start] p(l) xor q; };\n"
        "action b() { duration := 3; [start] exists (L l) { p(l); q; }; };\n"
    )
    text = write_domain(model)
    assert "(or (and (p ?l) (not (q))) (and (not (p ?l)) (q)))" in text
    assert "(exists (?l - L) (or (p ?l) (q)))" in text
    head = text.splitlines()[1]
    assert head == (
        "  (:requirements :disjunctive-preconditions :durative-actions :equality "
        ":existential-preconditions :hierarchy :negative-preconditions :typing)"
    )
    ordered = Network(((None, ("t",)), (None, ("t",))), True)
    method = Method("m", (), False, (), ((">", "?a", "1"),), task=("t",), network=ordered)
    form = DomainForm("d", (), (), (), (), (("t", ()),), (), (method,))
    assert requirements(form) == [
        ":hierarchy",
        ":method-preconditions",
        ":numeric-fluents",
        ":typing",
    ]


# --------------------------------------------------------------------- corpora


def _ipc_names() -> list[str]:
    root = corpora_dir() / "ipc2020-hddl"
    return sorted(d.name for d in root.iterdir() if d.is_dir()) if root.is_dir() else ["-"]


def _pairs() -> list[tuple[str, str, str]]:
    """(corpus, domain, problem) for every domain of both corpora."""
    out = [("ipc2020-hddl", f"{n}/domain.hddl", f"{n}/instance.1.pb.hddl") for n in _ipc_names()]
    out += [
        ("hddl21", "Transport/domain.hddl", "Transport/problem-1.hddl"),
        ("hddl21", "Satellite/domain.hddl", "Satellite/problem.hddl"),
    ]
    return out


@pytest.mark.parametrize(
    ("name", "domain", "problem"), _pairs(), ids=[p[1].split("/")[0] for p in _pairs()]
)
def test_corpus(name: str, domain: str, problem: str, tmp_path: Path) -> None:
    root = corpus(name)
    parse_text((root / domain).read_text(encoding="utf-8"), domain)  # the domain alone
    model = parse_files([root / domain, root / problem])
    assert check(model) == []
    assert model.domain.actions and model.domain.methods and model.problem.init.subtasks
    again = round_trip(model, tmp_path)
    assert again == model
    assert write_domain(again) == write_domain(model)  # the written form is canonical
    assert write_problem(again) == write_problem(model)


def test_corpus_is_complete() -> None:
    root = corpus("ipc2020-hddl")
    assert len([d for d in root.iterdir() if d.is_dir()]) == 28
    assert len(list(root.glob("*/*.hddl"))) + len(list(corpus("hddl21").glob("*/*.hddl"))) == 60


def test_corpus_through_anml(tmp_path: Path) -> None:
    """HDDL → ANML → chronicles: the same model (so HDDL → ANML → HDDL is the identity)."""
    from toolchain.anml import writer as anml_writer
    from toolchain.anml.parser import parse_files as anml_files

    root = corpus("hddl21")
    model = parse_files([root / "Satellite/domain.hddl", root / "Satellite/problem.hddl"])
    domain, problem = tmp_path / "d.anml", tmp_path / "p.anml"
    domain.write_text(anml_writer.write_domain(model.domain), encoding="utf-8")
    problem.write_text(anml_writer.write_problem(model.problem), encoding="utf-8")
    assert anml_files([domain, problem]) == model


# ----------------------------------------------------------------------- CoHoMa


@pytest.mark.parametrize("variant", ["natural", "optimized"])
def test_cohoma_to_hddl21(variant: str) -> None:
    from toolchain.anml.parser import parse_files as anml_files

    original = anml_files(
        [ROOT / f"domains/cohoma/{variant}.anml", ROOT / f"problems/cohoma/step1.{variant}.anml"]
    )
    domain, problem = write_domain(original, f"cohoma-{variant}"), write_problem(original)
    model = parse_text(domain + problem, "cohoma.hddl")
    assert check(model) == []
    for kind in ("actions", "methods", "tasks"):
        names = [c.name for c in getattr(model.domain, kind)]
        assert names == [c.name for c in getattr(original.domain, kind)]
    assert [o.name for o in model.problem.objects] == [o.name for o in original.problem.objects]
    assert [s.label for s in model.problem.init.subtasks] == [
        s.label for s in original.problem.init.subtasks
    ]
    # the encodings: object fluents as predicates, transitions, constants as facts
    assert "(:durative-action fly" in domain
    assert "(loc ?v - Vehicle ?value - Location)" in domain
    assert "(at start (not (loc ?a ?f)))\n      (at end (loc ?a ?t))" in domain
    assert "(dur ?v - Vehicle ?f - Location ?t - Location) - number" in domain
    assert "(= (dur H L1 L5) 12)" in problem and "(path H L1 L5)" in problem
    assert "(clear L13)" in problem  # a default true, grounded
    assert "(loc H L1)" in problem
    # one more trip changes nothing: the HDDL form is a fixed point
    assert parse_text(write_domain(model) + write_problem(model)) == model
    fly = next(a for a in model.domain.actions if a.name == "fly")
    assert Condition(AT_START, Ref("loc", (v("a"), v("f")))) in fly.conditions


def test_chronicle_kinds() -> None:
    model = parse_text(SMALL)
    kinds = {c.kind for c in (*model.domain.actions, *model.domain.methods)}
    assert kinds == {"action", "method"}
    assert isinstance(model.problem.init, Chronicle) and model.problem.init.kind == "initial"


def test_the_problem_variables_take_their_values_from_the_root_tasks() -> None:
    """``:htn :parameters`` (Woodworking's): the validator reads their values off the
    arguments of the root tasks; a task that passes another value is not the one asked."""
    from fractions import Fraction

    from toolchain.plan import DecompositionNode, Plan, TimedAction
    from toolchain.validate import validate

    model = parse_text(
        "(define (domain d) (:requirements :typing :hierarchy)\n"
        "  (:types place) (:predicates (at ?p - place) (seen ?p - place))\n"
        "  (:task look :parameters (?p - place))\n"
        "  (:method m :parameters (?p - place) :task (look ?p) :subtasks (see ?p))\n"
        "  (:action see :parameters (?p - place) :precondition (at ?p) :effect (seen ?p)))\n"
        "(define (problem p) (:domain d) (:objects a b - place)\n"
        "  (:htn :parameters (?x - place) :subtasks (and (t1 (look ?x)) (t2 (look ?x))))\n"
        "  (:init (at a) (at b)))\n"
    )

    def plan(first: str, second: str) -> Plan:
        actions = (
            TimedAction("a1", Fraction(0), Fraction(0), "see", (first,)),
            TimedAction("a2", Fraction(1), Fraction(0), "see", (second,)),
        )
        roots = tuple(
            DecompositionNode(
                label,
                label,
                "look",
                (place,),
                "m",
                (place,),
                (DecompositionNode(f"{label}/task0", "task0", "see", (place,), action=ident),),
            )
            for label, place, ident in (("t1", first, "a1"), ("t2", second, "a2"))
        )
        return Plan(actions, roots)

    assert validate(model, plan("a", "a")) == []
    (violation,) = validate(model, plan("a", "b"))
    assert "t2 is look(b), but the problem asks for t2: look(a)" in violation.message
