"""Whether a model needs time at all: instantaneous actions and precedences only (HDDL 1).

An *instantaneous* action is what HDDL's ``:action`` reads as: no duration constraint (no
constraint mentions time), its conditions at ``[start]``, its effects at ``[end]`` (their
``when`` conditions at ``[start]``, or over parameters only), no timepoints, no subtasks. A
model is *non-temporal* when every action is instantaneous, and every method and the initial
chronicle only say what an HDDL 1 file can: conditions at ``[start]`` (method
preconditions), no effects but the initial values (``[start] f := v``, unconditional), goals
at ``[end]``, no named timepoints, and constraints that are either timeless (over
parameters) or precedences ``end(a) < start(b)`` between two of its subtasks. Such a model
is an ordinary classical (hierarchical) problem: the converter makes it a UP problem with
instantaneous actions (docs/model.md, "Non-temporal models"), and the HDDL writer writes its
actions as ``:action``.
"""

from __future__ import annotations

from toolchain.chronicles.model import (
    END,
    START,
    Chronicle,
    Constraint,
    Effect,
    Expr,
    Interval,
    Model,
    Op,
    Ref,
)
from toolchain.chronicles.scope import Context, SymbolTable
from toolchain.chronicles.walk import mentions_fluent, mentions_time

__all__ = ["AT_END", "AT_START", "instantaneous", "non_temporal"]

AT_START = Interval(START, START)
AT_END = Interval(END, END)


def instantaneous(action: Chronicle, table: SymbolTable) -> bool:
    """Whether an action chronicle is an HDDL ``:action`` (the module's docstring)."""
    if action.timepoints or action.subtasks:
        return False
    context = table.context(action)
    if any(mentions_time(c.expr, context) for c in action.constraints):
        return False
    if any(c.interval != AT_START for c in action.conditions):
        return False
    return all(
        e.interval == AT_END
        and all(w.interval == AT_START or _timeless(w.expr, context, e) for w in e.when)
        for e in action.effects
    )


def _timeless(expr: Expr, context: Context, effect: Effect) -> bool:
    """A ``when`` condition over parameters and constants (the HDDL reader's "the add
    wins" guard, at the delete's ``[end]``): the same at every instant."""
    inner = context.bind(effect.forall) if effect.forall else context
    return not mentions_fluent(expr, inner)


def _precedence(constraint: Constraint, labels: set[str]) -> bool:
    """``end(a) < start(b)`` between two subtasks."""
    expr = constraint.expr
    if not (isinstance(expr, Op) and expr.op == "<"):
        return False
    left, right = expr.args
    return (
        isinstance(left, Ref)
        and isinstance(right, Ref)
        and left.name == "end"
        and right.name == "start"
        and len(left.args) == len(right.args) == 1
        and all(
            isinstance(a, Ref) and not a.args and a.name in labels
            for a in (*left.args, *right.args)
        )
    )


def _network(chronicle: Chronicle, table: SymbolTable) -> bool:
    """A method's or the initial chronicle's: what an HDDL 1 network says."""
    if chronicle.timepoints:
        return False
    context = table.context(chronicle)
    labels = {s.label for s in chronicle.subtasks if s.label}
    for constraint in chronicle.constraints:
        if mentions_time(constraint.expr, context) and not _precedence(constraint, labels):
            return False
    initial = chronicle.kind == "initial"
    wanted = AT_END if initial else AT_START
    if any(c.interval != wanted for c in chronicle.conditions):
        return False
    if not initial:
        return not chronicle.effects
    return all(e.interval == AT_START and not e.when and e.op == ":=" for e in chronicle.effects)


def non_temporal(model: Model, table: SymbolTable) -> bool:
    """Whether ``model`` is an ordinary classical (hierarchical) problem (the module's
    docstring); ``table`` is the model's symbol table."""
    domain = model.domain
    return (
        all(instantaneous(a, table) for a in domain.actions)
        and all(_network(m, table) for m in domain.methods)
        and _network(model.problem.init, table)
    )
