"""Checking a plan against the chronicle model, independently of the planner that made it.

:func:`check_plan` reads the model (``toolchain.chronicles``) and the plan (``toolchain.plan``)
and nothing else: no unified-planning problem, no converter encoding, no planner output
beyond the timed actions and their decomposition. It checks

1. every action: it exists, its arguments are objects of the right types, its duration and
   untimed constraints hold (with the problem's constant values);
2. every condition of every action over its whole interval, on state timelines built from
   the initial state and every effect (:mod:`toolchain.validate.semantics`), and that no
   other action changes what a condition reads at the very instant it is read;
3. effect conflicts: no two changes of one state variable overlap or touch;
4. the decomposition: each task refined by a method of that task with consistent
   arguments, each method's subtasks present, its constraints and conditions satisfiable
   by some times for the tasks (:mod:`toolchain.validate.schedule`), every action in it
   exactly once, the initial chronicle's subtasks as its roots;
5. the initial chronicle's constraints and conditions (goals at its end, at the end of the
   plan).

Every violation is a sentence with the names and times (``mm:ss``) an operator knows.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Literal, TypeAlias

from toolchain.chronicles.model import Chronicle, Condition, Expr, Model, Op, Param, Ref
from toolchain.chronicles.operators import OPERATORS, OpName, same
from toolchain.chronicles.printer import print_expr, print_interval
from toolchain.chronicles.scope import Context
from toolchain.chronicles.timing import (
    ORIGIN,
    Anchor,
    Linear,
    TimeError,
    difference,
    timepoint,
)
from toolchain.chronicles.walk import mentions_fluent, mentions_time
from toolchain.plan import DecompositionNode, Plan, TimedAction
from toolchain.present import clock
from toolchain.validate.schedule import Failure, Scheduler, windows_of
from toolchain.validate.semantics import (
    EvalError,
    Evaluator,
    GroundEffect,
    Instant,
    NeedsTime,
    ReadPattern,
    SVKey,
    Timelines,
    Value,
    World,
    at,
    is_initial,
    show_key,
    show_value,
    text_of,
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


@dataclass(frozen=True)
class Report:
    """The validator's verdict: the violations (none: valid), and what was not checked."""

    violations: tuple[Violation, ...]
    notes: tuple[str, ...]
    actions: int
    makespan: Fraction
    hierarchy_checked: bool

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
    return _Checker(model, plan, minutes_per_unit).run()


# ------------------------------------------------------------------------------ helpers


@dataclass
class _Instance:
    """A resolved action of the plan: its chronicle and the values of its names."""

    action: TimedAction
    chronicle: Chronicle
    context: Context
    env: dict[str, Value]

    @property
    def id(self) -> str:
        return self.action.id


class _Unscheduled(Exception):
    """A timepoint with no time here (a subtask's, without a decomposition)."""


@dataclass
class _Source:
    """Where effects come from: an action of the plan, or the initial chronicle."""

    chronicle: Chronicle
    context: Context
    env: dict[str, Value]
    owner: str
    by: str
    action: TimedAction | None = None


# -------------------------------------------------------------------------------- checker


class _Checker:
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
        self.instances: dict[str, _Instance] = {}
        self.by_id: dict[str, TimedAction] = {}
        self.unsupported: set[str] = set()
        self.hierarchy_checked = False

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

    # -- the run ------------------------------------------------------------------------

    def run(self) -> Report:
        for problem in self.world.problems:
            self.cannot(problem)
        seen: set[str] = set()
        for action in self.plan.actions:
            if action.id in seen:
                self.violation("document", f"two actions have the id '{action.id}'")
            seen.add(action.id)
            self.by_id.setdefault(action.id, action)
            instance = self._resolve(action)
            if instance is not None:
                self.instances[action.id] = instance
        for instance in self.instances.values():
            self._constraints(instance)
        self._effects()
        self._conflicts()
        for instance in self.instances.values():
            for condition in instance.chronicle.conditions:
                self._condition(instance, condition)
        self._hierarchy()
        order = {id(v): i for i, v in enumerate(self.violations)}
        ranked = sorted(
            self.violations,
            key=lambda v: (v.time is None, v.time if v.time is not None else 0, order[id(v)]),
        )
        return Report(
            tuple(ranked),
            tuple(self.notes),
            len(self.plan.actions),
            self.plan.makespan,
            self.hierarchy_checked,
        )

    # -- actions -------------------------------------------------------------------------

    def _resolve(self, action: TimedAction) -> _Instance | None:
        who = self.who(action)
        chronicle = self.table.actions.get(action.name)
        if chronicle is None:
            close = difflib.get_close_matches(action.name, list(self.table.actions), n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            self.violation(
                "action",
                f"{who}: the domain has no action '{action.name}'{hint}",
                action.start,
                [action.id],
            )
            return None
        if action.start < 0:
            self.violation(
                "action", f"{who} starts before the plan's start", action.start, [action.id]
            )
        if action.duration < 0:
            self.violation("action", f"{who} ends before it starts", action.start, [action.id])
        params = chronicle.params
        variables = chronicle.variables
        given = len(action.arguments)
        if given not in (len(params), len(params) + len(variables)):
            self.violation(
                "action",
                f"{who}: {action.name} takes {len(params)} argument(s), the plan gives {given}",
                action.start,
                [action.id],
            )
            return None
        env: dict[str, Value] = {}
        ok = True
        for param, text in zip((*params, *variables), action.arguments, strict=False):
            value = self._argument(text, param, who, action)
            if value is None:
                ok = False
            else:
                env[param.name] = value
        if not ok:
            return None
        env.update(start=action.start, end=action.end, duration=action.duration)
        context = self.table.context(chronicle)
        instance = _Instance(action, chronicle, context, env)
        if given == len(params) and variables:
            chosen = self._locals(chronicle, variables, env, context, who)
            if chosen is None:
                self.violation(
                    "constraint",
                    f"{who}: no value of its local variables "
                    f"({', '.join(v.name for v in variables)}) satisfies its constraints",
                    action.start,
                    [action.id],
                )
                return None
            env.update(chosen)
        return instance

    def _argument(self, text: str, param: Param, who: str, action: TimedAction) -> Value | None:
        value = self.world.parse_value(text, param.type)
        if value is not None:
            return value
        if text in self.table.objects:
            actual = self.table.objects[text].type
            message = f"{who}: {text} is a {actual}, but {param.name} must be a {param.type}"
        elif str(param.type) in ("boolean", "integer") or not self.table.has_type(str(param.type)):
            message = f"{who}: {text} is not a value of {param.name} ({param.type})"
        else:
            close = difflib.get_close_matches(text, list(self.table.objects), n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            message = f"{who}: there is no object '{text}'{hint}"
        self.violation("action", message, action.start, [action.id])
        return None

    def _locals(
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

    def _constraints(self, instance: _Instance) -> None:
        action = instance.action
        who = self.who(action)
        for constraint in instance.chronicle.constraints:
            expr = constraint.expr
            text = text_of(expr, instance.context, instance.env)
            try:
                holds = self.evaluator.holds(expr, instance.context, instance.env, None)
            except EvalError as error:
                self.cannot(f"the constraint {text} of {who}: {error.message}", action.start)
                continue
            if holds:
                continue
            if mentions_time(expr, instance.context):
                lasts = f"{who} lasts {self.clock(action.duration)}"
                required = self._duration_value(expr, instance)
                if required is not None:
                    message = f"{lasts}, but its duration must be {required}"
                else:
                    message = f"{lasts}, but its duration must satisfy {text}"
                self.violation("duration", message, action.start, [action.id])
            else:
                self.violation(
                    "constraint", f"{who} breaks its constraint {text}", action.start, [action.id]
                )

    def _duration_value(self, expr: Expr, instance: _Instance) -> str | None:
        """For ``duration == e``: ``e = value (mm:ss)``."""
        if not (isinstance(expr, Op) and expr.op == "=="):
            return None
        left, right = expr.args
        if right == Ref("duration"):
            left, right = right, left
        if left != Ref("duration"):
            return None
        try:
            value = self.evaluator.eval(right, instance.context, instance.env, None)
        except EvalError:
            return None
        if not isinstance(value, Fraction):
            return None
        text = text_of(right, instance.context, instance.env)
        shown = f"{text} = {show_value(value)}" if text != show_value(value) else text
        return f"{shown} ({self.clock(value)})"

    # -- effects ----------------------------------------------------------------------------

    def _effects(self) -> None:
        """Every effect into the timelines: first those whose target and value are static,
        then the others (and the conditional ones) in time order, against the state."""
        init = self.model.problem.init
        sources = [
            _Source(i.chronicle, i.context, i.env, i.id, i.action.call, i.action)
            for i in self.instances.values()
        ]
        sources.append(
            _Source(
                init, self.table.context(init), {"start": Fraction(0)}, "initial", "the problem"
            )
        )
        for method in self.table.methods.values():
            if method.effects:
                self.cannot(f"the effects of the method {method.name}")
        deferred: list[tuple[Fraction, int, _Source, int]] = []
        for source in sources:
            for index, effect in enumerate(source.chronicle.effects):
                if source.owner == "initial" and is_initial(effect):
                    continue  # part of the initial state
                if self.table.is_constant(effect.target.name):
                    self.cannot(f"an effect of {source.by} on the constant {effect.target.name}")
                    continue
                try:
                    start = self._time(effect.interval.start, source.context, source.env)
                    if effect.when:
                        guard = min(
                            self._time(c.interval.start, source.context, source.env)
                            for c in effect.when
                        )
                        deferred.append((guard, len(deferred), source, index))
                        continue
                except EvalError as error:
                    self.cannot(f"an effect of {source.by}: {error.message}")
                    continue
                if not self._add_effect(source, index, static=True):
                    deferred.append((start, len(deferred), source, index))
        for _, _, source, index in sorted(deferred, key=lambda d: (d[0], d[1])):
            effect = source.chronicle.effects[index]
            if effect.when and not self._guard(effect.when, source):
                continue
            self._add_effect(source, index, static=False)

    def _guard(self, guards: Sequence[Condition], source: _Source) -> bool:
        context, env, action = source.context, source.env, source.action
        for guard in guards:
            try:
                lo, hi = self._bounds(guard, context, env)
            except EvalError as error:
                self.cannot(f"a 'when' guard of {source.by}: {error.message}")
                return False
            if lo != hi:
                self.cannot(f"a 'when' guard over an interval in {source.by}")
                return False
            try:
                if not self.evaluator.holds(guard.expr, context, env, lo):
                    return False
            except EvalError as error:
                text = text_of(guard.expr, context, env)
                self.violation(
                    "condition",
                    f"{source.by}: whether its 'when' guard {text} holds at {self.when(lo)} is "
                    f"not determined: {error.message}",
                    lo.value,
                    [action.id] if action is not None else [],
                )
                return False
        return True

    def _add_effect(self, source: _Source, index: int, *, static: bool) -> bool:
        """Ground one effect (over its forall) into the timelines; False when ``static``
        and it reads the state (it is added later, in time order)."""
        effect = source.chronicle.effects[index]
        context, env, action = source.context, source.env, source.action
        try:
            start = self._time(effect.interval.start, context, env)
            end = self._time(effect.interval.end, context, env)
            groundings = list(self.world.groundings(effect.forall, env))
        except EvalError as error:
            self.cannot(f"an effect of {source.by}: {error.message}")
            return True
        if self.table.state_var(effect.target.name) is None:
            self.cannot(f"an effect on the unknown state variable {effect.target.name}")
            return True
        inner = context.bind(effect.forall)
        when = None if static else at(start)
        ground: list[GroundEffect] = []
        for grounded in groundings:
            try:
                args = tuple(
                    self.evaluator.eval(a, inner, grounded, when) for a in effect.target.args
                )
                value = self.evaluator.eval(effect.value, inner, grounded, when)
            except NeedsTime:
                return False
            except EvalError as error:
                self.violation(
                    "condition",
                    f"{source.by}: its effect on {effect.target.name} at {self.clock(start)} "
                    f"cannot be made: {error.message}",
                    start,
                    [action.id] if action is not None else [],
                )
                continue
            key = (effect.target.name, args)
            ground.append(
                GroundEffect(key, start, end, effect.op, value, source.owner, source.by, action)
            )
        for item in ground:
            self.timelines.add(item)
        return True

    def _conflicts(self) -> None:
        for key, effects in self.timelines.effects.items():
            ordered = sorted(effects, key=lambda e: (e.start, e.end))
            latest: GroundEffect | None = None
            for effect in ordered:
                if latest is not None and effect.start <= latest.end:
                    commutative = (
                        effect.op != ":="
                        and latest.op != ":="
                        and not (effect.transition or latest.transition)
                    )
                    if not commutative:
                        self._conflict(key, latest, effect)
                if latest is None or effect.end > latest.end:
                    latest = effect

    def _conflict(self, key: SVKey, first: GroundEffect, second: GroundEffect) -> None:
        both = (
            f"{first.by} ({self.effect_times(first)}) and {second.by} ({self.effect_times(second)})"
        )
        if first.end == second.start and not (first.transition and second.transition):
            when = f"both at {self.clock(first.end)}"
        elif first.end == second.start:
            when = f"at {self.clock(first.end)}, one right as the other ends"
        else:
            when = f"over {self.clock(second.start)}–{self.clock(min(first.end, second.end))}"
        ids = [a.id for a in (first.action, second.action) if a is not None]
        self.violation(
            "conflict",
            f"{both} both change {show_key(key)} {when}: its value would be undetermined "
            "(separate them in time)",
            second.start,
            ids,
        )

    # -- conditions of actions ------------------------------------------------------------

    def _time(self, expr: Expr, context: Context, env: Mapping[str, Value]) -> Fraction:
        value = self.evaluator.eval(expr, context, env, None)
        if isinstance(value, bool) or not isinstance(value, Fraction):
            raise EvalError(f"{print_expr(expr)} is not a time")
        return value

    def _bounds(
        self, condition: Condition, context: Context, env: Mapping[str, Value]
    ) -> tuple[Instant, Instant]:
        interval = condition.interval
        lo = self._time(interval.start, context, env)
        hi = self._time(interval.end, context, env)
        return Instant(lo, 1 if interval.left_open else 0), Instant(
            hi, -1 if interval.right_open else 0
        )

    def _holds(
        self, expr: Expr, context: Context, env: Mapping[str, Value], when: Instant
    ) -> tuple[bool, EvalError | None]:
        try:
            return self.evaluator.holds(expr, context, env, when), None
        except EvalError as error:
            return False, error

    def _condition(self, instance: _Instance, condition: Condition) -> None:
        action = instance.action
        context, env = instance.context, instance.env
        text = text_of(condition.expr, context, env)
        try:
            lo, hi = self._bounds(condition, context, env)
        except EvalError as error:
            self.cannot(f"the condition {text} of {self.who(action)}: {error.message}")
            return
        if lo > hi:
            return  # an empty interval
        where = (
            f"at {self.clock(lo.value)}"
            if lo.value == hi.value
            else (f"from {self.clock(lo.value)} to {self.clock(hi.value)}")
        )
        needs = f"{self.who(action)} needs {text} {where}"
        try:
            patterns = self.evaluator.reads(condition.expr, context, env)
        except EvalError as error:
            self.cannot(f"the condition {text} of {self.who(action)}: {error.message}")
            return
        if not patterns:  # only constants: a fact of the problem
            ok, problem = self._holds(condition.expr, context, env, lo)
            if not ok:
                why = f": {problem.message}" if problem is not None else " in the problem"
                self.violation("condition", f"{needs}, but it is false{why}", lo.value, [action.id])
            return
        points = self._samples(patterns, lo, hi)
        for index, point in enumerate(points):
            ok, problem = self._holds(condition.expr, context, env, point)
            if ok:
                continue
            if problem is not None and not isinstance(problem, NeedsTime):
                effect = problem.effect
                if effect is not None:
                    message = (
                        f"{needs}, but {show_key(effect.key)} is changing at "
                        f"{self.when(point)}: {effect.by} changes it over "
                        f"{self.effect_times(effect)}"
                    )
                else:
                    message = f"{needs}, but at {self.when(point)} {problem.message}"
            elif index == 0:
                message = f"{needs}, but " + self._first_true(condition, instance, patterns, point)
            else:
                cause = self._cause(patterns, point)
                why = f" ({self._cause_text(cause, point.value)})" if cause is not None else ""
                message = f"{needs}, but it stops holding at {self.clock(point.value)}{why}"
            self.violation("condition", message, point.value, [action.id])
            return
        self._interference(instance, condition, patterns, lo, hi, needs)

    def _samples(self, patterns: set[ReadPattern], lo: Instant, hi: Instant) -> list[Instant]:
        """Instants that cover every state of the read state variables in ``[lo, hi]``."""
        points = {lo, hi}
        for mark in self.timelines.breakpoints(patterns):
            for point in (Instant(mark, 0), Instant(mark, 1)):
                if lo <= point <= hi:
                    points.add(point)
        return sorted(points)

    def _cause(self, patterns: set[ReadPattern], point: Instant) -> GroundEffect | None:
        """The effect (on a read state variable) that changes the state at ``point``."""
        for pattern in patterns:
            for key in self.timelines.keys(pattern):
                for effect in self.timelines.of(key):
                    if effect.end == point.value or (
                        effect.transition and effect.start == point.value
                    ):
                        return effect
        return None

    def _cause_text(self, effect: GroundEffect, time: Fraction) -> str:
        """``explore_ground(ugv1, L1, L2) ends at 10:00``, said of what changes the state."""
        action = effect.action
        when = self.clock(time)
        if action is None:
            return f"the problem sets {show_key(effect.key)} at {when}"
        if time == action.end:
            return f"{effect.by} ends at {when}"
        if time == action.start:
            return f"{effect.by} starts at {when}"
        return f"{effect.by} changes {show_key(effect.key)} at {when}"

    def _first_true(
        self,
        condition: Condition,
        instance: _Instance,
        patterns: set[ReadPattern],
        point: Instant,
    ) -> str:
        """Why a condition fails from its start: when it starts to hold, or that it never
        does."""
        context, env = instance.context, instance.env
        for mark in self.timelines.breakpoints(patterns):
            for probe in (Instant(mark, 0), Instant(mark, 1)):
                if probe <= point:
                    continue
                ok, _ = self._holds(condition.expr, context, env, probe)
                if ok:
                    cause = self._cause(patterns, probe)
                    why = f" ({self._cause_text(cause, cause.end)})" if cause else ""
                    return f"it only holds after {self.clock(probe.value)}{why}"
        earlier = None
        for pattern in patterns:
            for key in self.timelines.keys(pattern):
                for effect in self.timelines.of(key):
                    if at(effect.end) < point and (earlier is None or effect.end > earlier.end):
                        earlier = effect
        if earlier is not None:
            return (
                f"it does not hold then ({earlier.by} changed "
                f"{show_key(earlier.key)} at {self.clock(earlier.end)}), nor later"
            )
        return "it does not hold (not in the initial state, and no action makes it hold)"

    def _interference(
        self,
        instance: _Instance,
        condition: Condition,
        patterns: set[ReadPattern],
        lo: Instant,
        hi: Instant,
        needs: str,
    ) -> None:
        """Another action changing a read state variable at an instant of the condition:
        the order of simultaneous events is not determined (the changes strictly inside
        the interval were caught by the samples)."""
        for pattern in patterns:
            for key in self.timelines.keys(pattern):
                for effect in self.timelines.of(key):
                    if effect.action is None or effect.owner == instance.id:
                        continue
                    if not (at(effect.start) <= hi and lo <= at(effect.end)):
                        continue
                    if not self._changes(effect):
                        continue
                    self.violation(
                        "interference",
                        f"{needs}, and {effect.by} changes {show_key(key)} at "
                        f"{self.effect_times(effect)}, the very instant it is read: the order "
                        "of the two is not determined (separate them in time)",
                        max(lo.value, effect.start),
                        [instance.id, effect.action.id],
                    )
                    return

    def _changes(self, effect: GroundEffect) -> bool:
        if effect.transition:
            return True
        if effect.op != ":=":
            return effect.value != 0
        try:
            before = self.timelines.value(effect.key, at(effect.start))
        except EvalError:
            return True
        return not same(before, effect.value)

    # -- hierarchy, goals ------------------------------------------------------------------

    def _hierarchy(self) -> None:
        domain = self.model.domain
        init = self.model.problem.init
        hierarchical = bool(domain.tasks or domain.methods or init.subtasks)
        self.sched = Scheduler()
        self.origin = self.sched.var("the start of the plan", fixed=at(0))
        self.horizon = self.sched.var("the end of the plan")
        self.action_vars: dict[str, tuple[int, int]] = {}
        for action in self.plan.actions:
            if action.id in self.action_vars:
                continue
            s = self.sched.var(f"the start of {action.call}", fixed=at(action.start))
            e = self.sched.var(f"the end of {action.call}", fixed=at(action.end))
            self.action_vars[action.id] = (s, e)
            self.sched.edge(e, self.horizon)
        self.used: dict[str, int] = {}
        self.post: list[tuple[Linear[int], OpName, str]] = []
        roots: Sequence[DecompositionNode] | None = None
        if self.plan.decomposition:
            if hierarchical:
                roots = self.plan.decomposition
                self.hierarchy_checked = True
            else:
                self.notes.append("the model has no tasks: the plan's decomposition was ignored")
        elif hierarchical:
            self.notes.append(
                "the plan has no decomposition: the hierarchy was not checked (the actions, "
                "their conditions and effects, and the goals were)"
            )
        init_context = self.table.context(init)
        self._chronicle(init, init_context, {}, self.origin, self.horizon, roots, "the problem", "")
        if roots is not None:
            for action in self.plan.actions:
                count = self.used.get(action.id, 0)
                if count == 0:
                    self.violation(
                        "decomposition",
                        f"{self.who(action)} is not in the decomposition: no task of the problem "
                        "asks for it",
                        action.start,
                        [action.id],
                    )
                elif count > 1:
                    self.violation(
                        "decomposition",
                        f"{self.who(action)} appears {count} times in the decomposition",
                        action.start,
                        [action.id],
                    )
        failures = self.sched.solve()
        for failure in failures:
            self._schedule_failure(failure)
        if failures:
            return
        for form, op, reason in self.post:
            if not _compare(self._value(form), op):
                self.violation("decomposition", f"{reason} does not hold")

    def _value(self, linear: Linear[int]) -> tuple[Fraction, Fraction]:
        total, eps = linear.constant, Fraction(0)
        for var, coef in linear.terms.items():
            instant = self.sched.value(var)
            total += coef * instant.value
            eps += coef * instant.eps
        return total, eps

    def _schedule_failure(self, failure: Failure) -> None:
        """No times for the tasks satisfy the decomposition (or the goals): say which
        timepoint is blocked and the rules that pushed it, latest first."""
        reasons = list(failure.reasons)
        time: Fraction | None = failure.value.value if failure.value is not None else None
        if failure.needed is not None:
            assert failure.value is not None
            message = (
                f"{failure.var} is at {self.when(failure.value)}, but must be at "
                f"{self.when(failure.needed)} or later"
            )
        else:
            first = reasons.pop(0) if reasons else "a condition"
            since = self.when(failure.value) if failure.value is not None else "the start"
            message = f"{first} ({failure.var}), but that never holds at {since} or later"
        if reasons:
            message += ": " + "; ".join(reasons[:4])
        if failure.source_fixed and failure.source is not None:
            assert failure.source_value is not None
            message += f" (from {failure.source}, at {self.when(failure.source_value)})"
        goal = all(r.startswith("the problem ") for r in failure.reasons) and failure.reasons
        self.violation("goal" if goal else "decomposition", message, time)

    def _chronicle(
        self,
        chronicle: Chronicle,
        context: Context,
        env: dict[str, Value],
        start: int,
        end: int,
        children: Sequence[DecompositionNode] | None,
        call: str,
        path: str,
    ) -> None:
        """The rules of one method (or of the initial chronicle) refining a task whose
        timepoints are ``start`` and ``end``, with its subtasks ``children`` (None: not
        checked)."""
        points: dict[str, int] = {"start": start, "end": end}
        for declared in chronicle.timepoints:
            var = self.sched.var(f"the timepoint {declared.name} of {call}")
            self.sched.edge(start, var)
            self.sched.edge(var, end)
            points[declared.name] = var
        if children is not None:
            points.update(self._subtasks(chronicle, context, env, start, end, children, call, path))
        kind: ViolationKind = "goal" if chronicle.kind == "initial" else "decomposition"
        for constraint in chronicle.constraints:
            self._method_constraint(constraint.expr, context, env, points, call, kind)
        for condition in chronicle.conditions:
            self._method_condition(condition, context, env, points, call, kind)

    def _subtasks(
        self,
        chronicle: Chronicle,
        context: Context,
        env: dict[str, Value],
        start: int,
        end: int,
        children: Sequence[DecompositionNode],
        call: str,
        path: str,
    ) -> dict[str, int]:
        points: dict[str, int] = {}
        where = f"{path}/" if path else ""
        by_label: dict[str, DecompositionNode] = {}
        for node in children:
            if node.label in by_label:
                self.violation("decomposition", f"{call}: two subtasks are labelled {node.label}")
            by_label.setdefault(node.label, node)
        labels = [s.label or f"t{i + 1}" for i, s in enumerate(chronicle.subtasks)]
        for node in children:
            if node.label not in labels:
                self.violation(
                    "decomposition",
                    f"{call} has no subtask {node.label} ({node.task}"
                    f"({', '.join(node.arguments)}) at {node.id})",
                )
                self._mark_used(node)
        for label, subtask in zip(labels, chronicle.subtasks, strict=True):
            try:
                expected = tuple(
                    show_value(self.world.static(a, context, env)) for a in subtask.args
                )
            except EvalError as error:
                self.cannot(f"the subtask {label} of {call}: {error.message}")
                continue
            wanted = f"{subtask.task}({', '.join(expected)})"
            found = by_label.get(label)
            if found is None:
                self.violation(
                    "decomposition",
                    f"{call} needs its subtask {label}: {wanted}, but the decomposition has no "
                    f"{where}{label}",
                )
                continue
            node = found
            if node.task != subtask.task or node.arguments != expected:
                self._mark_used(node)
                self.violation(
                    "decomposition",
                    f"{node.id} is {node.task}({', '.join(node.arguments)}), but {call} asks for "
                    f"{label}: {wanted}",
                )
                continue
            pair = self._node(node)
            if pair is None:
                self._mark_used(node)
                continue
            s, e = pair
            self.sched.edge(start, s)
            self.sched.edge(e, end)
            points[f"start({label})"] = s
            points[f"end({label})"] = e
        return points

    def _mark_used(self, node: DecompositionNode) -> None:
        for item in node.walk():
            if item.action is not None:
                self.used[item.action] = self.used.get(item.action, 0) + 1

    def _node(self, node: DecompositionNode) -> tuple[int, int] | None:
        """The timepoints of one node of the decomposition, and its method's rules."""
        label = f"{node.task}({', '.join(node.arguments)}) [{node.id}]"
        if node.action is not None:
            action = self.by_id.get(node.action)
            if action is None:
                self.violation(
                    "decomposition",
                    f"{node.id} is the action {node.action}, which is not in the plan",
                )
                return None
            if action.name != node.task or action.arguments != node.arguments:
                self.violation(
                    "decomposition",
                    f"{node.id} is {node.task}({', '.join(node.arguments)}), but the plan's "
                    f"action {action.id} is {self.who(action)}",
                    action.start,
                    [action.id],
                )
                return None
            self.used[action.id] = self.used.get(action.id, 0) + 1
            return self.action_vars[action.id]
        if node.method is None:
            self.violation("decomposition", f"{label}: the task is not refined by a method")
            return None
        method = self.table.methods.get(node.method)
        if method is None:
            close = difflib.get_close_matches(node.method, list(self.table.methods), n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            self.violation("decomposition", f"{label}: there is no method '{node.method}'{hint}")
            return None
        call = f"{method.name}({', '.join(node.method_arguments)})"
        if method.task is None or method.task.name != node.task:
            refines = method.task.name if method.task is not None else "no task"
            self.violation(
                "decomposition",
                f"{label}: the method {method.name} refines {refines}, not {node.task}",
            )
            return None
        params, variables = method.params, method.variables
        given = len(node.method_arguments)
        if given not in (len(params), len(params) + len(variables)):
            self.violation(
                "decomposition",
                f"{label}: {method.name} takes {len(params)} argument(s), the decomposition gives "
                f"{given}",
            )
            return None
        env: dict[str, Value] = {}
        for param, text in zip((*params, *variables), node.method_arguments, strict=False):
            value = self.world.parse_value(text, param.type)
            if value is None:
                self.violation(
                    "decomposition",
                    f"{label}: {call} is not a method instance: {text} is not a {param.type} "
                    f"({param.name})",
                )
                return None
            env[param.name] = value
        context = self.table.context(method)
        if given == len(params) and variables:
            chosen = self._locals(method, variables, env, context, call)
            if chosen is None:
                self.violation(
                    "decomposition",
                    f"{label}: no value of the local variables of {call} satisfies its constraints",
                )
                return None
            env.update(chosen)
        try:
            task_args = tuple(
                show_value(self.world.static(a, context, env)) for a in method.task.args
            )
        except EvalError as error:
            self.cannot(f"the task of {call}: {error.message}")
            return None
        if task_args != node.arguments:
            self.violation(
                "decomposition",
                f"{label}: {call} refines {node.task}({', '.join(task_args)}), not "
                f"{node.task}({', '.join(node.arguments)})",
            )
            return None
        s = self.sched.var(f"the start of {node.task}({', '.join(node.arguments)}) [{node.id}]")
        e = self.sched.var(f"the end of {node.task}({', '.join(node.arguments)}) [{node.id}]")
        self.sched.edge(s, e)
        self._chronicle(method, context, env, s, e, node.children, call, node.id)
        return s, e

    # -- method constraints and conditions ---------------------------------------------------

    def _number(self, expr: Expr, context: Context, env: Mapping[str, Value]) -> Fraction:
        """A delay without time (``dur(a, f, t)``), evaluated in the problem."""
        value = self.world.static(expr, context, env)
        if isinstance(value, bool) or not isinstance(value, Fraction):
            raise TimeError(None, f"{show_value(value)} is not a number")
        return value

    def _method_constraint(
        self,
        expr: Expr,
        context: Context,
        env: Mapping[str, Value],
        points: Mapping[str, int],
        call: str,
        kind: ViolationKind,
    ) -> None:
        if isinstance(expr, Op) and expr.op == "and":
            for part in expr.args:
                self._method_constraint(part, context, env, points, call, kind)
            return
        text = text_of(expr, context, env)
        reason = f"{call} requires {text}"
        if not mentions_time(expr, context):
            try:
                if not self.evaluator.holds(expr, context, env, None):
                    self.violation(kind, f"{call} breaks its constraint {text}")
            except EvalError as error:
                self.cannot(f"the constraint {text} of {call}: {error.message}")
            return
        if not (isinstance(expr, Op) and expr.op in ("<", "<=", ">", ">=", "==", "!=")):
            self.cannot(f"the temporal constraint {text} of {call}")
            return
        try:
            diff = difference(expr, context, lambda e: self._number(e, context, env))
            scheduled = diff.renamed(lambda anchor: _point(anchor, points))  # diff op 0
        except _Unscheduled:
            return  # a subtask without times: no decomposition, or its violation is reported
        except (EvalError, TimeError):
            self.cannot(f"the temporal constraint {text} of {call}")
            return
        self._difference(scheduled, expr.op, reason)

    def _difference(self, diff: Linear[int], op: OpName, reason: str) -> None:
        """``diff op 0`` as edges when it relates two timepoints (or one and the origin)."""
        terms = dict(diff.terms)
        if len(terms) == 1:
            terms[self.origin] = terms.get(self.origin, Fraction(0)) - sum(terms.values())
            terms = {v: c for v, c in terms.items() if c != 0}
        if op == "!=" or len(terms) != 2 or sorted(terms.values()) != [-1, 1]:
            if not terms:
                if not _compare((diff.constant, Fraction(0)), op):
                    self.violation("decomposition", f"{reason} does not hold")
                return
            self.post.append((diff, op, reason))
            return
        x = next(v for v, c in terms.items() if c == 1)
        y = next(v for v, c in terms.items() if c == -1)
        c = diff.constant  # x - y + c op 0
        if op in ("<", "<=", "=="):  # y ≥ x + c (strictly for <)
            self.sched.edge(x, y, c, 1 if op == "<" else 0, reason)
        if op in (">", ">=", "=="):  # x ≥ y - c (strictly for >)
            self.sched.edge(y, x, -c, 1 if op == ">" else 0, reason)

    def _method_condition(
        self,
        condition: Condition,
        context: Context,
        env: Mapping[str, Value],
        points: Mapping[str, int],
        call: str,
        kind: ViolationKind,
    ) -> None:
        text = text_of(condition.expr, context, env)
        interval = print_interval(condition.interval)
        reason = f"{call} needs {interval} {text}"
        if not mentions_fluent(condition.expr, context):
            try:
                if not self.evaluator.holds(condition.expr, context, env, None):
                    self.violation(kind, f"{reason}, but it is false")
            except EvalError as error:
                self.cannot(f"the condition {text} of {call}: {error.message}")
            return
        try:
            lo_var, lo_delay = self._anchor(condition.interval.start, context, env, points)
            hi_var, hi_delay = self._anchor(condition.interval.end, context, env, points)
        except _Unscheduled:
            return  # a subtask without times: no decomposition, or its violation is reported
        except EvalError as error:
            self.cannot(f"the condition {text} of {call}: {error.message}")
            return
        except TimeError:
            self.cannot(f"the condition {text} of {call}: its interval")
            return
        lo = (lo_var, lo_delay, 1 if condition.interval.left_open else 0)
        hi = (hi_var, hi_delay, -1 if condition.interval.right_open else 0)
        try:
            patterns = self.evaluator.reads(condition.expr, context, env)
        except EvalError as error:
            self.cannot(f"the condition {text} of {call}: {error.message}")
            return
        marks = self.timelines.breakpoints(patterns)

        def holds(when: Instant) -> bool:
            return self._holds(condition.expr, context, env, when)[0]

        windows = windows_of(marks, holds)
        if lo == hi:
            self.sched.window(lo[0], windows, reason, lo[1], lo[2])
        else:
            self.sched.span(lo, hi, windows, reason)

    def _anchor(
        self, expr: Expr, context: Context, env: Mapping[str, Value], points: Mapping[str, int]
    ) -> tuple[int, Fraction]:
        """An interval bound as one timepoint plus a delay (a number: from the origin)."""
        point = timepoint(expr, context, lambda e: self._number(e, context, env))
        if point.anchor == ORIGIN:
            return self.origin, point.delay
        return _point(point.anchor, points), point.delay


def _point(anchor: Anchor, points: Mapping[str, int]) -> int:
    """The scheduler's variable for a timepoint of a chronicle (by its name there)."""
    if str(anchor) not in points:
        raise _Unscheduled(str(anchor))
    return points[str(anchor)]


def _compare(value: tuple[Fraction, Fraction], op: OpName) -> bool:
    """``value op 0`` for ``value = v + eps·δ`` (δ infinitesimal)."""
    sign = (value[0] > 0) - (value[0] < 0) if value[0] != 0 else (value[1] > 0) - (value[1] < 0)
    return bool(OPERATORS[op].apply(Fraction(sign), Fraction(0)))
