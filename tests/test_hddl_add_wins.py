"""An action that deletes and adds the same atom: in PDDL and HDDL the add wins.

The HDDL reader guards each delete an add may hit with "the add does not hit it"
(``toolchain/hddl/add_wins.py``); the HDDL writer takes the guard off again, and writes a
chronicle conflict (an ANML action whose delete and add meet) as a precondition that they
do not. The converter splits a guarded action into variants, the validator evaluates the
guard: Barman-like and Woodworking-like minimal domains, which were wrongly "no plan
exists", solve, and their plans validate.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tests.conftest import FIXTURES
from toolchain.anml.parser import parse_text as parse_anml
from toolchain.chronicles.check import check
from toolchain.chronicles.model import Condition, Effect, Interval, Lit, Op, Quant, Ref
from toolchain.cli import app
from toolchain.diagnostics import HanmlError
from toolchain.hddl.parser import parse_files, parse_text
from toolchain.hddl.writer import write_domain, write_problem
from toolchain.plan import DecompositionNode, Plan, TimedAction
from toolchain.validate import validate

HDDL = FIXTURES / "hddl"
END = Interval(Ref("end"), Ref("end"))
START = Interval(Ref("start"), Ref("start"))
runner = CliRunner()


def v(name: str) -> Ref:
    return Ref(name)


def action(text: str) -> str:
    """A one-action domain around ``text`` (the action's parameters and effect)."""
    return (
        "(define (domain d) (:requirements :typing :hierarchy)\n"
        "  (:types t) (:constants c1 c2 - t)\n"
        "  (:predicates (p ?a - t) (q ?a - t ?b - t) (r))\n"
        f"  (:action a {text}))\n"
    )


def effects(text: str) -> tuple[Effect, ...]:
    model = parse_text(action(text))
    assert check(model) == []
    return model.domain.actions[0].effects


# ----------------------------------------------------------------------- reading


def test_a_delete_an_add_may_hit_is_guarded() -> None:
    delete, add = effects(":parameters (?x - t ?y - t) :effect (and (not (q ?x ?x)) (q ?x ?y))")
    assert delete == Effect(
        END,
        Ref("q", (v("x"), v("x"))),
        ":=",
        Lit(False),
        when=(Condition(END, Op("!=", (v("x"), v("y")))),),
    )
    assert add == Effect(END, Ref("q", (v("x"), v("y"))), ":=", Lit(True))


def test_guards_are_simplified() -> None:
    # a position equal as written drops out; "x != y" makes "not (x == y and ...)" redundant
    found = effects(
        ":parameters (?x - t ?y - t ?z - t)"
        " :effect (and (not (q ?x ?z)) (q ?y ?z) (q ?y ?x) (p ?x))"
    )
    assert found[0].when == (Condition(END, Op("!=", (v("x"), v("y")))),)
    # two different constants never meet; a constant and a variable may
    found = effects(":parameters (?x - t) :effect (and (not (p c1)) (p c2) (p ?x))")
    assert found[0].when == (Condition(END, Op("!=", (v("x"), v("c1")))),)
    # two positions that must both be equal: one negated conjunction, in parameter order
    found = effects(":parameters (?x - t ?y - t ?z - t) :effect (and (not (q ?x ?y)) (q ?z ?x))")
    guard = Op("not", (Op("and", (Op("==", (v("x"), v("y"))), Op("==", (v("x"), v("z"))))),))
    assert found[0].when == (Condition(END, guard),)
    # (x, y) against (y, x) is one equality
    found = effects(":parameters (?x - t ?y - t) :effect (and (not (q ?x ?y)) (q ?y ?x))")
    assert found[0].when == (Condition(END, Op("!=", (v("x"), v("y")))),)


def test_a_delete_an_add_always_hits_never_happens() -> None:
    found = effects(":parameters (?x - t) :effect (and (not (p ?x)) (p ?x) (r))")
    assert [e.value for e in found] == [Lit(True), Lit(True)]


def test_the_time_and_the_add_s_conditions_matter() -> None:
    # durative: a delete at start and an add at end do not meet
    model = parse_text(
        "(define (domain d) (:requirements :typing :durative-actions :hierarchy)\n"
        "  (:types t) (:predicates (p ?a - t) (r))\n"
        "  (:durative-action a :parameters (?x - t ?y - t) :duration (= ?duration 2)\n"
        "    :effect (and (at start (not (p ?x))) (at end (p ?x))\n"
        "                 (at end (not (p ?y))))))\n"
    )
    first, _, third = model.domain.actions[0].effects
    assert first.when == ()
    assert third.when == (Condition(END, Op("!=", (v("x"), v("y")))),)
    # a conditional add: the delete happens unless the add's condition holds too
    found = effects(":parameters (?x - t ?y - t) :effect (and (not (p ?x)) (when (r) (p ?y)))")
    hit = Op("and", (Op("==", (v("x"), v("y"))), Ref("r")))
    assert found[0].when == (Condition(START, Op("not", (hit,))),)
    # a quantified add: unless one of its atoms is this one
    found = effects(
        ":parameters (?x - t) :effect (and (not (p ?x)) (forall (?z - t) (when (r) (p ?z))))"
    )
    (guard,) = found[0].when
    assert isinstance(guard.expr, Op) and isinstance(guard.expr.args[0], Quant)


def test_the_forall_variables_of_a_delete_and_an_add_are_not_the_same() -> None:
    """``?z`` of one ``forall`` is not ``?z`` of another: the add's is renamed apart, so
    the delete of ``p(z)`` is kept unless some ``z_1`` with ``q(z_1, z_1)`` is ``z``."""
    (delete, _) = effects(
        ":parameters () :effect (and (forall (?z - t) (not (p ?z)))"
        " (forall (?z - t) (when (q ?z ?z) (p ?z))))"
    )
    (guard,) = delete.when
    assert isinstance(guard.expr, Op) and guard.expr.op == "not"
    (exists,) = guard.expr.args
    assert isinstance(exists, Quant) and [p.name for p in exists.params] == ["z_1"]
    (body,) = exists.body
    assert body == Op("and", (Op("==", (v("z"), v("z_1"))), Ref("q", (v("z_1"), v("z_1")))))


# ----------------------------------------------------------------------- writing


def test_the_writer_says_it_the_hddl_way() -> None:
    model = parse_files([HDDL / "add_wins_barman.hddl"])
    text = write_domain(model)
    assert "(not (contains ?s ?a))\n      (contains ?s ?b)" in text and "when" not in text
    again = parse_text(text + write_problem(model))
    assert again == model


def test_a_chronicle_conflict_becomes_a_precondition_in_hddl() -> None:
    """From ANML, a delete and an add that meet are a conflict: the action cannot run
    with those arguments. HDDL would read "the add wins", so the writer requires that they
    do not meet (and a guard written in ANML is HDDL's own semantics: it goes)."""
    model = parse_anml(
        "type T;\nfluent boolean p(T a);\n"
        "action clash(T x, T y) {\n    [end] p(x) := false;\n    [end] p(y) := true;\n};\n"
        "action guarded(T x, T y) {\n"
        "    when [end] x != y {\n        [end] p(x) := false;\n    };\n"
        "    [end] p(y) := true;\n};\n"
    )
    text = write_domain(model)
    clash = text[text.index("(:action clash") : text.index("(:action guarded")]
    guarded = text[text.index("(:action guarded") :]
    assert "(not (= ?x ?y))" in clash
    assert "(= ?x ?y)" not in guarded and "when" not in guarded
    read = parse_text(text)
    assert read.domain.actions[1] == model.domain.actions[1]


# -------------------------------------------------------------- validating, solving


def _plan(*calls: str) -> Plan:
    actions = []
    for index, call in enumerate(calls):
        name, *args = call.split()
        actions.append(TimedAction(f"a{index}", Fraction(index), Fraction(0), name, tuple(args)))
    return Plan(tuple(actions))


def _tree(
    task: str, args: tuple[str, ...], method: str, margs: tuple[str, ...], plan: Plan
) -> tuple[DecompositionNode, ...]:
    children = tuple(
        DecompositionNode(f"task0/task{i}", f"task{i}", a.name, a.arguments, action=a.id)
        for i, a in enumerate(plan.actions)
    )
    return (DecompositionNode("task0", "task0", task, args, method, margs, children),)


def test_the_validator_lets_the_add_win() -> None:
    model = parse_files([HDDL / "add_wins_barman.hddl"])
    plan = _plan("pour shaker1 level1 level1", "hand_over shaker1 level1")
    plan = Plan(
        plan.actions, _tree("serve", ("shaker1",), "m_serve", ("shaker1", "level1", "level1"), plan)
    )
    assert validate(model, plan) == []


def test_in_the_chronicle_model_the_same_plan_is_a_conflict() -> None:
    """The same domain in ANML without the guard: its two effects meet (a conflict)."""
    model = parse_anml(
        "type Level;\ntype Shaker;\nfluent boolean filled(Shaker s, Level l);\n"
        "constant boolean next(Level a, Level b);\n"
        "action pour(Shaker s, Level a, Level b) {\n"
        "    [start] filled(s, a);\n    next(a, b);\n"
        "    [end] filled(s, a) := false;\n    [end] filled(s, b) := true;\n};\n"
        "instance Level level1;\ninstance Shaker shaker1;\nnext(level1, level1) := true;\n"
        "[start] filled(shaker1, level1) := true;\n"
    )
    kinds = {v.kind for v in validate(model, _plan("pour shaker1 level1 level1"))}
    assert kinds == {"conflict"}


@pytest.mark.aries
@pytest.mark.parametrize(
    ("name", "step"),
    [
        ("add_wins_barman.hddl", "pour(shaker1, level1, level1)"),
        ("add_wins_woodworking.hddl", "plane(p0, untreated, untreated, smooth)"),
    ],
)
def test_barman_and_woodworking_like_solve_and_validate(name: str, step: str) -> None:
    """Both were "no plan exists" when the delete and the add were a conflict."""
    result = runner.invoke(app, ["plan", str(HDDL / name), "--mode", "first"])
    assert result.exit_code == 0, result.output
    assert "validated: the plan is valid" in result.output
    assert step in result.output  # the step where the add wins


def test_a_mixed_time_guard_is_refused_with_its_position(tmp_path: Path) -> None:
    text = (
        "(define (domain d) (:requirements :typing :durative-actions :hierarchy)\n"
        "  (:types t) (:predicates (p ?a - t) (r))\n"
        "  (:durative-action a :parameters (?x - t ?y - t) :duration (= ?duration 2)\n"
        "    :effect (and (at end (not (p ?x)))\n"
        "                 (when (and (at start (r)) (at end (r))) (at end (p ?y))))))\n"
    )
    with pytest.raises(HanmlError) as error:
        parse_text(text, "d.hddl")
    (diagnostic,) = error.value.diagnostics
    assert diagnostic.span is not None and (diagnostic.span.line, diagnostic.span.column) == (4, 26)
    assert "'the add wins' has no chronicle form" in diagnostic.message
