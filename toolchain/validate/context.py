"""The shared context of one plan check: the world, the timelines, the verdict so far, messages.

Every room of the validator (:mod:`~toolchain.validate.actions`,
:mod:`~toolchain.validate.effects`, :mod:`~toolchain.validate.conditions`,
:mod:`~toolchain.validate.hierarchy`) reads and writes one :class:`PlanCheck`: the model's
:class:`~toolchain.validate.semantics.World` (what does not depend on the plan), the
plan's state timelines, the plan's actions resolved against the model, and the
violations and notes found so far. It also says times as an operator reads them
(``mm:ss``, *just after*) and evaluates what more than one room needs (interval bounds,
local variables the plan does not give).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Literal, TypeAlias

from toolchain.chronicles.model import Chronicle, Condition, Expr, Model, Param
from toolchain.chronicles.printer import print_expr
from toolchain.chronicles.scope import Context
from toolchain.plan import Plan, TimedAction
from toolchain.present import clock
from toolchain.validate.semantics import (
    EvalError,
    Evaluator,
    GroundEffect,
    Instant,
    Timelines,
    Value,
    World,
    show_value,
)

ViolationKind: TypeAlias = Literal[
    "action",  # unknown action, bad arguments, bad times
    "duration",  # a duration constraint
    "constraint",  # an untimed constraint of an action or method
    "condition",  # a condition of an action does not hold
    "interference",  # another action changes what a condition reads, at that instant
    "conflict",  # two effects on one state variable overlap
    "decomposition",  # the task/method tree
    "goal",  # the initial chronicle's conditions
    "battery",  # a robot's charge below its reserve (validate/battery.py)
    "document",  # the plan document itself (ids, operator view)
    "unsupported",  # something the validator cannot check (never silently passed)
]

MAX_LOCAL_CHOICES = 256
"""Local variables missing from the plan are enumerated up to this many combinations."""


@dataclass(frozen=True)
class Violation:
    """One reason why the plan is invalid, in plain words."""

    kind: ViolationKind
    message: str
    time: Fraction | None = None
    actions: tuple[str, ...] = ()

    def __str__(self) -> str:
        return self.message


@dataclass
class Instance:
    """A resolved action of the plan: its chronicle and the values of its names."""

    action: TimedAction
    chronicle: Chronicle
    context: Context
    env: dict[str, Value]

    @property
    def id(self) -> str:
        return self.action.id


@dataclass
class Source:
    """Where effects come from: an action of the plan, or the initial chronicle."""

    chronicle: Chronicle
    context: Context
    env: dict[str, Value]
    owner: str
    by: str
    action: TimedAction | None = None


class PlanCheck:
    """One plan checked against one model (see :func:`toolchain.validate.check_plan`)."""

    def __init__(self, model: Model, plan: Plan, minutes_per_unit: Fraction) -> None:
        self.model = model
        self.plan = plan
        self.mpu = minutes_per_unit
        self.world = World(model)
        self.table = self.world.table
        self.timelines = Timelines(self.world)
        self.evaluator = Evaluator(self.world, self.timelines)
        self.violations: list[Violation] = []
        self.notes: list[str] = []
        self.instances: dict[str, Instance] = {}
        self.by_id: dict[str, TimedAction] = {}
        self.unsupported: set[str] = set()
        self.hierarchy_checked = False
        self.charges: dict[str, tuple[tuple[Fraction, Fraction, str], ...]] = {}
        """Each robot's battery level after each change (time, level, the action's id or
        ``initial``), from time 0 (validate/battery.py)."""

    # -- output ----------------------------------------------------------------------

    def clock(self, value: Fraction) -> str:
        return clock(value * self.mpu)

    def when(self, instant: Instant) -> str:
        text = self.clock(instant.value)
        if instant.eps > 0:
            return f"just after {text}"
        if instant.eps < 0:
            return f"just before {text}"
        return text

    def span(self, action: TimedAction) -> str:
        return f"{self.clock(action.start)}–{self.clock(action.end)}"

    def who(self, action: TimedAction) -> str:
        return f"{action.call} at {self.span(action)}"

    def effect_times(self, effect: GroundEffect) -> str:
        if effect.transition:
            return f"{self.clock(effect.start)}–{self.clock(effect.end)}"
        return self.clock(effect.end)

    def violation(
        self,
        kind: ViolationKind,
        message: str,
        time: Fraction | None = None,
        actions: Sequence[str] = (),
    ) -> None:
        self.violations.append(Violation(kind, message, time, tuple(actions)))

    def cannot(self, what: str, time: Fraction | None = None) -> None:
        """Something the validator cannot check: a violation (never a silent pass)."""
        if what not in self.unsupported:
            self.unsupported.add(what)
            self.violation("unsupported", f"the validator cannot check {what}", time)

    # -- evaluation more than one room needs ---------------------------------------------

    def time(self, expr: Expr, context: Context, env: Mapping[str, Value]) -> Fraction:
        value = self.evaluator.eval(expr, context, env, None)
        if isinstance(value, bool) or not isinstance(value, Fraction):
            raise EvalError(f"{print_expr(expr)} is not a time")
        return value

    def bounds(
        self, condition: Condition, context: Context, env: Mapping[str, Value]
    ) -> tuple[Instant, Instant]:
        interval = condition.interval
        lo = self.time(interval.start, context, env)
        hi = self.time(interval.end, context, env)
        return Instant(lo, 1 if interval.left_open else 0), Instant(
            hi, -1 if interval.right_open else 0
        )

    def holds(
        self, expr: Expr, context: Context, env: Mapping[str, Value], when: Instant
    ) -> tuple[bool, EvalError | None]:
        try:
            return self.evaluator.holds(expr, context, env, when), None
        except EvalError as error:
            return False, error

    def locals(
        self,
        chronicle: Chronicle,
        variables: Sequence[Param],
        env: Mapping[str, Value],
        context: Context,
        who: str,
    ) -> dict[str, Value] | None:
        """Values for local variables the plan does not give: the combinations that satisfy
        the untimed constraints; with several, the first (said in a note)."""
        fits = []
        try:
            combinations = list(self.world.groundings(variables, env))
        except EvalError as error:
            self.cannot(f"the local variables of {chronicle.name}: {error.message}")
            return dict(env)
        for index, grounded in enumerate(combinations):
            if index >= MAX_LOCAL_CHOICES:
                break
            try:
                if all(
                    self.evaluator.holds(c.expr, context, grounded, None)
                    for c in chronicle.constraints
                ):
                    fits.append(grounded)
            except EvalError:
                fits.append(grounded)  # a constraint reading the state: decided later
        if not fits:
            return None
        if len(fits) > 1:
            chosen = ", ".join(f"{v.name} = {show_value(fits[0][v.name])}" for v in variables)
            self.notes.append(
                f"{who}: its local variables are not in the plan; checked with {chosen}, "
                f"one of {len(fits)} choices"
            )
        return {v.name: fits[0][v.name] for v in variables}


class Room:
    """A part of the validator, over one :class:`PlanCheck`: it holds the check's world,
    timelines and evaluator under the same names, and says things with its helpers."""

    def __init__(self, check: PlanCheck) -> None:
        self.check = check
        self.model, self.plan = check.model, check.plan
        self.world, self.table = check.world, check.table
        self.timelines, self.evaluator = check.timelines, check.evaluator
        self.clock: Callable[[Fraction], str] = check.clock
        self.when: Callable[[Instant], str] = check.when
        self.who: Callable[[TimedAction], str] = check.who
        self.effect_times: Callable[[GroundEffect], str] = check.effect_times
        self.violation = check.violation
        self.cannot = check.cannot
