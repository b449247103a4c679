"""Minimality: which actions of a valid plan, with the part of the decomposition that holds
them, can be removed while the plan stays valid with no greater makespan; and the greedy
removal of all of them (docs/plan.md, "No wasted step").

A removal keeps every other action at its time. In a decomposition, the part that holds
an action is a recursion step: a node refining ``T(args)`` whose subtree holds a deeper node
for the same ``T(args)`` (``freedom(r) -> freedom_step(r)``: one free step, then
``freedom(r)`` again). Removing the step puts the deeper node in its place and drops every
action in between. In a plan without a decomposition, each action alone is a candidate.
Each candidate is judged by :func:`toolchain.validate.check_plan`, nothing else.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from fractions import Fraction

from toolchain.chronicles.model import Model
from toolchain.plan import DecompositionNode, Plan, TimedAction
from toolchain.validate.checker import check_plan

__all__ = ["Removal", "candidates", "minimize", "removable"]


@dataclass(frozen=True)
class Removal:
    """A plan with some actions removed: ``node`` (a decomposition id, or None in a flat
    plan) is replaced by its descendant ``kept``."""

    actions: tuple[TimedAction, ...]
    plan: Plan
    node: str | None = None
    kept: str | None = None

    def describe(self, minutes_per_unit: Fraction = Fraction(1)) -> str:
        from toolchain.present import clock

        steps = ", ".join(
            f"{a.call} at {clock(a.start * minutes_per_unit)}"
            for a in sorted(self.actions, key=lambda a: (a.start, a.id))
        )
        where = f" (the step {self.node} of the decomposition)" if self.node else ""
        return steps + where


def _graft(node: DecompositionNode, ident: str, label: str) -> DecompositionNode:
    """``node``'s subtree moved to the place ``ident`` (its ids re-rooted there)."""

    def move(n: DecompositionNode) -> DecompositionNode:
        new_id = ident + n.id[len(node.id) :]
        return replace(n, id=new_id, children=tuple(move(c) for c in n.children))

    return replace(move(node), label=label)


def _actions_under(node: DecompositionNode) -> set[str]:
    return {n.action for n in node.walk() if n.action is not None}


def _replace(
    roots: Sequence[DecompositionNode], target: DecompositionNode, new: DecompositionNode
) -> tuple[DecompositionNode, ...]:
    def swap(n: DecompositionNode) -> DecompositionNode:
        if n is target:
            return new
        if not target.id.startswith(n.id + "/"):
            return n
        return replace(n, children=tuple(swap(c) for c in n.children))

    return tuple(swap(r) for r in roots)


def candidates(plan: Plan) -> Iterator[Removal]:
    """Every removal to try, the largest first (most actions removed)."""
    found: list[Removal] = []
    if not plan.decomposition:
        for action in plan.actions:
            kept = tuple(a for a in plan.actions if a is not action)
            found.append(Removal((action,), Plan(kept)))
    for root in plan.decomposition:
        for node in root.walk():
            if node.action is not None:
                continue
            for deeper in node.walk():
                if deeper is node or deeper.action is not None:
                    continue
                if (deeper.task, deeper.arguments) != (node.task, node.arguments):
                    continue
                gone = _actions_under(node) - _actions_under(deeper)
                if not gone:
                    continue
                decomposition = _replace(
                    plan.decomposition, node, _graft(deeper, node.id, node.label)
                )
                removed = tuple(a for a in plan.actions if a.id in gone)
                kept = tuple(a for a in plan.actions if a.id not in gone)
                found.append(Removal(removed, Plan(kept, decomposition), node.id, deeper.id))
    found.sort(key=lambda r: -len(r.actions))
    yield from found


def _keeps(model: Model, removal: Removal, makespan: Fraction, mpu: Fraction) -> bool:
    if removal.plan.makespan > makespan:
        return False
    return check_plan(model, removal.plan, minutes_per_unit=mpu).valid


def removable(
    model: Model, plan: Plan, *, minutes_per_unit: Fraction = Fraction(1), first: bool = False
) -> list[Removal]:
    """The removals that leave a valid plan with no greater makespan (empty: ``plan`` is
    minimal). ``plan`` itself is assumed valid; ``first`` stops at the first one found."""
    out: list[Removal] = []
    for removal in candidates(plan):
        if _keeps(model, removal, plan.makespan, minutes_per_unit):
            out.append(removal)
            if first:
                break
    return out


def minimize(
    model: Model, plan: Plan, *, minutes_per_unit: Fraction = Fraction(1)
) -> tuple[Plan, tuple[Removal, ...]]:
    """A minimal plan reached from ``plan`` (valid) by removals, and the removals made in
    order; each round removes the largest removable part."""
    done: list[Removal] = []
    makespan = plan.makespan
    while True:
        step = next(
            (r for r in candidates(plan) if _keeps(model, r, makespan, minutes_per_unit)), None
        )
        if step is None:
            return plan, tuple(done)
        done.append(step)
        plan = step.plan
