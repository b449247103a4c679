"""Checking a plan against the chronicle model, independently of the planner that made it.

:func:`check_plan` reads the model (``toolchain.chronicles``) and the plan (``toolchain.plan``)
and nothing else: no unified-planning problem, no converter encoding, no planner output
beyond the timed actions and their decomposition. It checks

1. every action: it exists, its arguments are objects of the right types, its duration and
   untimed constraints hold (with the problem's constant values:
   :mod:`~toolchain.validate.actions`);
2. every condition of every action over its whole interval, on state timelines built from
   the initial state and every effect (:mod:`~toolchain.validate.effects`,
   :mod:`~toolchain.validate.semantics`), and that no other action changes what a
   condition reads at the very instant it is read (:mod:`~toolchain.validate.conditions`);
3. effect conflicts: no two changes of one state variable overlap or touch;
4. the decomposition: each task refined by a method of that task with consistent
   arguments, each method's subtasks present, its constraints and conditions satisfiable
   by some times for the tasks (:mod:`toolchain.validate.schedule`), every action in it
   exactly once, the initial chronicle's subtasks as its roots
   (:mod:`~toolchain.validate.hierarchy`);
5. the initial chronicle's constraints and conditions (goals at its end, at the end of the
   plan);
6. batteries: no robot's ``charge`` below its ``reserve`` (:mod:`~toolchain.validate.battery`).

The rooms share one :class:`~toolchain.validate.context.PlanCheck`; this module runs them
in that order and ranks the violations by time.

Every violation is a sentence with the names and times (``mm:ss``) an operator knows.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

from toolchain.chronicles.model import Model
from toolchain.plan import Plan
from toolchain.validate.actions import Actions
from toolchain.validate.battery import Batteries
from toolchain.validate.conditions import Conditions
from toolchain.validate.context import PlanCheck, Violation, ViolationKind
from toolchain.validate.effects import Effects
from toolchain.validate.hierarchy import Hierarchy

__all__ = ["Report", "Violation", "ViolationKind", "check_plan", "validate"]


@dataclass(frozen=True)
class Report:
    """The validator's verdict: the violations (none: valid), and what was not checked."""

    violations: tuple[Violation, ...]
    notes: tuple[str, ...]
    actions: int
    makespan: Fraction
    hierarchy_checked: bool
    charges: dict[str, tuple[tuple[Fraction, Fraction, str], ...]] = field(default_factory=dict)
    """Each robot's battery level after each change (time, level, the action's id or
    ``initial``), from time 0."""

    @property
    def valid(self) -> bool:
        return not self.violations


def validate(
    model: Model, plan: Plan, *, minutes_per_unit: Fraction = Fraction(1)
) -> list[Violation]:
    """Every violation of ``plan`` against ``model`` (empty: the plan is valid)."""
    return list(check_plan(model, plan, minutes_per_unit=minutes_per_unit).violations)


def check_plan(model: Model, plan: Plan, *, minutes_per_unit: Fraction = Fraction(1)) -> Report:
    """The full verdict: violations, notes on what was not checked, the plan's size."""
    check = PlanCheck(model, plan, minutes_per_unit)
    actions, effects = Actions(check), Effects(check)
    conditions, hierarchy = Conditions(check), Hierarchy(check)
    for problem in check.world.problems:
        check.cannot(problem)
    seen: set[str] = set()
    for action in plan.actions:
        if action.id in seen:
            check.violation("document", f"two actions have the id '{action.id}'")
        seen.add(action.id)
        check.by_id.setdefault(action.id, action)
        instance = actions.resolve(action)
        if instance is not None:
            check.instances[action.id] = instance
    for instance in check.instances.values():
        actions.constraints(instance)
    effects.run()
    effects.conflicts()
    Batteries(check).run()
    for instance in check.instances.values():
        for condition in instance.chronicle.conditions:
            conditions.condition(instance, condition)
    hierarchy.run()
    order = {id(v): i for i, v in enumerate(check.violations)}
    ranked = sorted(
        check.violations,
        key=lambda v: (v.time is None, v.time if v.time is not None else 0, order[id(v)]),
    )
    return Report(
        tuple(ranked),
        tuple(check.notes),
        len(plan.actions),
        plan.makespan,
        check.hierarchy_checked,
        check.charges,
    )
