"""Action lowering: a chronicle of an action (or a check action) to one UP durative action,
or one per conditional variant.

An :class:`ActionSpec` collects the duration, conditions and effects of one action, then
:meth:`Actions.emit` makes the UP action(s): effects under ``when`` guards split it into
variants (docs/model.md, "Conditional effects: variants"), wrapped in a task of the
action's name in a hierarchical problem. Transition effects ``[s, e] f := v`` set and
release the lock of ``f``; every read of a locked fluent also requires its lock free.
The task networks lower their check actions here too.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import unified_planning.model as upm
from unified_planning.model import FNode
from unified_planning.model.htn import Method, Task
from unified_planning.model.htn.task import Subtask as UPSubtask
from unified_planning.model.timing import Timepoint, TimepointKind, Timing

from toolchain.chronicles.model import Chronicle, Condition, Effect, Expr, Op, Ref
from toolchain.chronicles.operators import OPERATORS
from toolchain.chronicles.scope import Context, Unenumerable
from toolchain.chronicles.timing import (
    END_ANCHOR,
    ORIGIN,
    START_ANCHOR,
    TimeError,
    TimePoint,
    difference,
)
from toolchain.chronicles.walk import mentions_time
from toolchain.convert.expressions import Subst, negation
from toolchain.convert.lowering import Room, Target, TimeSpec, TimingOf
from toolchain.convert.refused import Refused, span_of
from toolchain.convert.reverse import ActionOrigin, ActionRole, MethodOrigin
from toolchain.diagnostics import Span

MAX_CONDITIONAL_GROUPS = 5
"""An action with more distinct ``when`` guards than this is refused (2^n variants)."""

EffectKind = Literal["assign", "increase", "decrease"]


@dataclass
class Eff:
    timing: Timing
    kind: EffectKind
    fluent: FNode
    value: FNode


@dataclass
class Group:
    """Effects that happen together, under the same ``when`` guard (empty: always).

    ``guards`` are conditions needed only when the effects happen (transition locks).
    """

    when: tuple[tuple[TimeSpec, FNode], ...]
    effects: list[Eff] = field(default_factory=list)
    guards: list[tuple[TimeSpec, FNode]] = field(default_factory=list)
    span: Span | None = None


@dataclass
class ActionSpec:
    """A durative action before it becomes one UP action (or one per conditional variant)."""

    base: str
    chronicle: Chronicle
    role: ActionRole
    arity: int
    params: list[upm.Parameter]
    span: Span | None
    duration: tuple[str, Any, Any] = ("fixed", 0, 0)
    conditions: list[tuple[TimeSpec, FNode]] = field(default_factory=list)
    groups: list[Group] = field(default_factory=list)
    label: str | None = None
    extra: list[upm.Type] = field(default_factory=list)
    """The types of the trailing parameters the converter added (spare atoms)."""

    def group(self, when: tuple[tuple[TimeSpec, FNode], ...], span: Span | None) -> Group:
        for existing in self.groups:
            if existing.when == when:
                return existing
        created = Group(when, span=span)
        self.groups.append(created)
        return created


class Actions(Room):
    """Lowers the domain's actions, and the check actions the task networks ask for."""

    def run(self) -> None:
        seen: set[str] = set()
        for chron in self.model.domain.actions:
            if chron.name in seen:
                continue
            seen.add(chron.name)
            self.state.guard(chron.span, self._action, chron)

    def _action(self, chron: Chronicle) -> None:
        context = self.table.context(chron)
        for tp in chron.timepoints:
            raise Refused(
                tp.span,
                f"the timepoint '{tp.name}' in action '{chron.name}': UP actions only have a "
                "start and an end",
                "use 'start + k' / 'end - k', or move the timepoint into a method",
            )
        for sub in chron.subtasks:
            raise Refused(
                sub.span,
                f"the subtask '{sub.label}' in action '{chron.name}': an action has no subtasks",
                "make it a method refining a task",
            )
        params, subst = self.state.params_subst((*chron.params, *chron.variables))
        spec = ActionSpec(
            self.state.up("action", chron.name),
            chron,
            "action",
            len(chron.params),
            params,
            chron.span,
        )
        timing = self.action_timing
        self._duration(spec, chron, context, subst)
        for condition in chron.conditions:
            self._condition_into(spec, condition, context, subst, timing)
        for effect in chron.effects:
            self.effect_into(spec, effect, context, subst, timing)
        self.emit(spec, user_name=chron.name)

    def action_timing(self, point: TimePoint, span: Span | None) -> Timing:
        if point.anchor == START_ANCHOR:
            return Timing(point.delay, Timepoint(TimepointKind.START))
        if point.anchor == END_ANCHOR:
            return Timing(point.delay, Timepoint(TimepointKind.END))
        if point.anchor == ORIGIN:
            raise Refused(
                span,
                "an absolute time in an action: action timepoints are relative to its start or end",
                "write 'start + 10' for ten time units after the action starts",
            )
        raise Refused(span, f"an action has no timepoint '{point.anchor}'")

    def _duration(self, spec: ActionSpec, chron: Chronicle, context: Context, subst: Subst) -> None:
        lower: list[tuple[FNode, bool, Span | None]] = []
        upper: list[tuple[FNode, bool, Span | None]] = []
        start = Timing(0, Timepoint(TimepointKind.START))
        for constraint in chron.constraints:
            for part in _conjuncts(constraint.expr):
                span = span_of(part) or constraint.span
                bound = self._duration_bound(part, context, subst)
                if bound is not None:
                    kind, value = bound
                    if kind in ("==", ">=", ">"):
                        lower.append((value, kind == ">", span))
                    if kind in ("==", "<=", "<"):
                        upper.append((value, kind == "<", span))
                    continue
                if mentions_time(part, context):
                    raise Refused(
                        span,
                        f"a temporal constraint in action '{chron.name}' other than a bound on "
                        "its duration",
                        "actions accept 'duration := e' or 'duration :in [a, b]'",
                    )
                node = self.exprs.value(part, context, subst)
                if self.exprs.reads_dynamic(node, self.static):
                    raise Refused(
                        span,
                        "an untimed constraint reads a fluent (when should it hold?)",
                        "give it a time, e.g. '[start] ...;'",
                    )
                # over parameters and constants only: the same at every instant
                spec.conditions.append((start, node))
        if not lower and not upper:
            spec.duration = ("fixed", self.em.Int(0), self.em.Int(0))
            return
        if len(lower) != 1 or len(upper) != 1:
            where = (lower or upper)[-1][2]
            raise Refused(
                where or chron.span,
                f"the duration of action '{chron.name}' needs exactly one lower and one upper "
                "bound",
                "write 'duration := e;' or 'duration :in [a, b];'",
            )
        (lo, lo_open, _), (hi, hi_open, _) = lower[0], upper[0]
        if lo is hi and not lo_open and not hi_open:
            spec.duration = ("fixed", lo, hi)
        else:
            kind = {
                (False, False): "closed",
                (True, True): "open",
                (True, False): "left_open",
                (False, True): "right_open",
            }[(lo_open, hi_open)]
            spec.duration = (kind, lo, hi)
        for node in (lo, hi):
            for lock in self.state.locks_for(node):
                spec.conditions.append((start, lock))

    def _duration_bound(
        self, expr: Expr, context: Context, subst: Subst
    ) -> tuple[str, FNode] | None:
        """``duration op e`` (either side) → (op as seen from duration, e)."""
        if not isinstance(expr, Op) or expr.op not in ("==", "<", "<=", ">", ">="):
            return None
        left, right = expr.args
        op: str = expr.op
        mirror = str(OPERATORS[expr.op].mirror)
        if _is_duration(right, context) and not _is_duration(left, context):
            left, right, op, mirror = right, left, mirror, op
        if not _is_duration(left, context):
            # e.g. 'end - start >= 5': a linear form over start/end only
            try:
                diff = difference(expr, context)
            except TimeError:
                return None
            if diff.terms == {END_ANCHOR: 1, START_ANCHOR: -1}:
                return op, self.state.number(-diff.constant)
            if diff.terms == {END_ANCHOR: -1, START_ANCHOR: 1}:
                return mirror, self.state.number(diff.constant)
            return None
        if mentions_time(right, context):
            return None
        return op, self.exprs.value(right, context, subst)

    def _condition_into(
        self,
        spec: ActionSpec,
        condition: Condition,
        context: Context,
        subst: Subst,
        timing: TimingOf,
    ) -> None:
        start, end = self.state.interval_points(condition.interval, context)
        when = self.state.time_of(condition.interval, start, end, timing, condition.span)
        node = self.exprs.value(condition.expr, context, subst)
        spec.conditions.append((when, node))
        for lock in self.state.locks_for(node):
            spec.conditions.append((when, lock))

    def effect_into(
        self,
        spec: ActionSpec,
        effect: Effect,
        context: Context,
        subst: Subst,
        timing: TimingOf,
    ) -> None:
        sv = self.table.state_var(effect.target.name)
        if sv is not None and self.table.is_constant(sv.name):
            raise Refused(
                effect.target.span or effect.span,
                f"an effect on the constant '{sv.name}'",
                "constants get their value in the problem, e.g. 'path(L1, L2) := true;'",
            )
        inner = context.bind(effect.forall) if effect.forall else context
        try:
            groundings = self.exprs.groundings(effect.forall, subst)
        except Unenumerable:
            raise Refused(
                effect.span,
                "a forall effect over a type without a finite, small set of values",
            ) from None
        for grounded in groundings:
            self._grounded_effect_into(spec, effect, inner, grounded, timing)

    def _grounded_effect_into(
        self,
        spec: ActionSpec,
        effect: Effect,
        context: Context,
        subst: Subst,
        timing: TimingOf,
    ) -> None:
        span = effect.span
        start, end = self.state.interval_points(effect.interval, context)
        if effect.interval.left_open or effect.interval.right_open:
            raise Refused(
                effect.interval.span or span,
                "an open bound on an effect interval",
                "an effect '[s, e] f := v' already leaves f undefined in ]s, e[; use closed bounds",
            )
        target = self.exprs.value(effect.target, context, subst)
        if not target.is_fluent_exp():
            raise Refused(effect.target.span or span, "the target of an effect must be a fluent")
        value = self.exprs.value(effect.value, context, subst)
        when: list[tuple[TimeSpec, FNode]] = []
        guards: list[tuple[TimeSpec, FNode]] = []
        for cond in effect.when:
            cs, ce = self.state.interval_points(cond.interval, context)
            cond_time = self.state.time_of(cond.interval, cs, ce, timing, cond.span)
            node = self.exprs.value(cond.expr, context, subst)
            when.append((cond_time, node))
            # the guard is read in every variant (held or negated): its locks always apply
            spec.conditions.extend((cond_time, lock) for lock in self.state.locks_for(node))
        spare = self.state.spare_positions.get(effect.target.name)
        if (
            when
            and spare is not None
            and spec.role == "action"
            and not any(self.exprs.reads_dynamic(n, self.static) for _, n in when)
        ):
            target, requirement = self._spare(spec, target, spare, [n for _, n in when])
            spec.conditions.append((when[0][0], requirement))
            when = []
            self.state.encoded(
                spec.chronicle.name,
                f"its effect on {effect.target.name} under a guard on its parameters writes a "
                "spare atom where the guard does not hold",
            )
        first = effect.when[0] if effect.when and when else None
        where = (first.interval.span or first.span) if first is not None else None
        group = spec.group(tuple(when), where or span)
        kind: EffectKind = {":=": "assign", ":+=": "increase", ":-=": "decrease"}[effect.op]  # type: ignore[assignment]
        t_start = timing(start, effect.interval.span or span)
        lock = self.state.lock_of_target(target)
        # reads in the target's arguments and in the value happen when the value is written
        t_end = t_start if start == end else timing(end, effect.interval.span or span)
        for read_lock in self.state.locks_for(value) + [
            lk for a in target.args for lk in self.state.locks_for(a)
        ]:
            guards.append((t_end, read_lock))
        if start == end:
            if lock is not None:
                guards.append((t_start, self.em.Not(lock)))
            group.effects.append(Eff(t_start, kind, target, value))
        else:
            assert lock is not None  # created by the transition phase
            guards.append((t_start, self.em.Not(lock)))
            group.effects.append(Eff(t_start, "assign", lock, self.em.TRUE()))
            group.effects.append(Eff(t_end, kind, target, value))
            group.effects.append(Eff(t_end, "assign", lock, self.em.FALSE()))
        group.guards.extend(guards)

    def _spare(
        self, spec: ActionSpec, target: FNode, position: int, guards: list[FNode]
    ) -> tuple[FNode, FNode]:
        """``f(.., x, ..) := v when g`` (``g`` over parameters and constants) as an effect
        that always happens, on ``f(.., d, ..)``, with ``d`` a new parameter required to be
        ``x`` where ``g`` holds and a spare object otherwise: the spare atom is read by
        nothing (no parameter of the model ranges over the spare objects), so the effect is
        exactly the conditional one — without variants, and without a task to choose
        them (docs/model.md, "Guards on parameters")."""
        up_type = target.fluent().signature[position].type
        type_name = next(n for n, t in self.state.spare_types.items() if t == up_type)
        taken = {p.name for p in spec.params}
        index = 1
        while f"spare{index}" in taken:
            index += 1
        param = upm.Parameter(f"spare{index}", up_type, self.env)
        spec.params.append(param)
        spec.extra.append(up_type)
        spare = self.state.spare_object(type_name)
        guard = self.em.And(*guards)
        real = target.arg(position)
        choice = self.em.ParameterExp(param)
        requirement = self.em.Or(
            self.em.And(guard, self.em.Equals(choice, real)),
            self.em.And(negation(self.em, guard), self.em.Equals(choice, self.em.ObjectExp(spare))),
        )
        args = list(target.args)
        args[position] = choice
        return self.em.FluentExp(target.fluent(), args), requirement

    def emit(self, spec: ActionSpec, user_name: str | None = None) -> Target:
        """Create the UP action(s) of a spec; conditional effects are split into variants
        (wrapped in a task of the action's name when the problem is hierarchical)."""
        conditional = [g for g in spec.groups if g.when]
        always = [g for g in spec.groups if not g.when]
        if not conditional:
            action = self._make_action(spec.base, spec, always, [])
            self._record_action(action, spec, "action" if spec.role == "action" else spec.role)
            result = Target(action, len(spec.params) - len(spec.extra), tuple(spec.extra))
        else:
            if len(conditional) > MAX_CONDITIONAL_GROUPS:
                raise Refused(
                    spec.span,
                    f"'{spec.chronicle.name}' has {len(conditional)} different 'when' guards: "
                    f"more than {MAX_CONDITIONAL_GROUPS} would need too many variants",
                )
            negations = [self._negated_guard(g) for g in conditional]
            variants = []
            for mask in range(2 ** len(conditional)):
                active = [g for i, g in enumerate(conditional) if mask >> i & 1]
                extra = [negations[i] for i in range(len(conditional)) if not mask >> i & 1]
                name = self.names.fresh(f"{spec.base}_v{mask}")
                action = self._make_action(name, spec, always + active, extra)
                self._record_action(action, spec, "variant" if spec.role == "action" else spec.role)
                variants.append(action)
            self.state.encoded(
                spec.chronicle.name, f"conditional effects split into {len(variants)} variants"
            )
            if self.hierarchical:
                result = self._wrap_variants(spec, variants)
                self.state.encoded(
                    spec.chronicle.name,
                    f"its variants are the methods of the task '{result.target.name}'",
                )
            else:
                result = Target(variants[0], len(spec.params) - len(spec.extra), tuple(spec.extra))
        if user_name is not None:
            self.callables.setdefault(user_name, result)
        return result

    def _negated_guard(self, group: Group) -> tuple[TimeSpec, FNode]:
        times = {t for t, _ in group.when}
        if len(times) != 1 or isinstance(next(iter(times)), upm.TimeInterval):
            raise Refused(
                group.span,
                "a conditional effect whose 'when' condition spans an interval (or several "
                "instants) cannot be split into variants",
                "guard it with a condition at one instant, e.g. 'when [start] c { ... }'",
            )
        (when,) = times
        return when, negation(self.em, self.em.And(*[c for _, c in group.when]))

    def _make_action(
        self,
        name: str,
        spec: ActionSpec,
        groups: Sequence[Group],
        extra: Sequence[tuple[TimeSpec, FNode]],
    ) -> upm.Action:
        params = OrderedDict((p.name, p.type) for p in spec.params)
        if self.state.instantaneous:
            return self._make_instantaneous(name, params, spec, groups, extra)
        action = upm.DurativeAction(name, params, self.env)
        kind, lo, hi = spec.duration
        if kind == "fixed":
            action.set_fixed_duration(lo)
        elif kind == "closed":
            action.set_closed_duration_interval(lo, hi)
        elif kind == "open":
            action.set_open_duration_interval(lo, hi)
        elif kind == "left_open":
            action.set_left_open_duration_interval(lo, hi)
        else:
            action.set_right_open_duration_interval(lo, hi)
        conditions = list(spec.conditions) + list(extra)
        for group in groups:
            conditions.extend(group.when)
            conditions.extend(group.guards)
        for when, node in conditions:
            if node == self.em.TRUE():
                continue
            action.add_condition(when, node)
        for group in groups:
            for eff in group.effects:
                if eff.kind == "assign":
                    action.add_effect(eff.timing, eff.fluent, eff.value)
                elif eff.kind == "increase":
                    action.add_increase_effect(eff.timing, eff.fluent, eff.value)
                else:
                    action.add_decrease_effect(eff.timing, eff.fluent, eff.value)
        self.problem.add_action(action)
        return action

    def _make_instantaneous(
        self,
        name: str,
        params: OrderedDict[str, upm.Type],
        spec: ActionSpec,
        groups: Sequence[Group],
        extra: Sequence[tuple[TimeSpec, FNode]],
    ) -> upm.InstantaneousAction:
        """The action of a non-temporal model (:mod:`toolchain.chronicles.temporal`): its
        conditions (all at its start) are preconditions, its effects (all at its end) are
        effects."""
        action = upm.InstantaneousAction(name, params, self.env)
        conditions = [*spec.conditions, *extra]
        for group in groups:
            conditions.extend(group.when)
            conditions.extend(group.guards)
        for _, node in conditions:
            if node != self.em.TRUE():
                action.add_precondition(node)
        for group in groups:
            for eff in group.effects:
                if eff.kind == "assign":
                    action.add_effect(eff.fluent, eff.value)
                elif eff.kind == "increase":
                    action.add_increase_effect(eff.fluent, eff.value)
                else:
                    action.add_decrease_effect(eff.fluent, eff.value)
        self.problem.add_action(action)
        return action

    def _record_action(self, action: upm.Action, spec: ActionSpec, role: ActionRole) -> None:
        self.reverse.actions[action.name] = ActionOrigin(
            action.name, spec.chronicle, role, spec.arity, spec.label
        )

    def _wrap_variants(self, spec: ActionSpec, variants: Sequence[upm.Action]) -> Target:
        """A task named after the action, with one method per variant (start/end aligned)."""
        task = Task(spec.base, list(spec.params), self.env)  # the base name is reserved
        self.state.hierarchical_problem.add_task(task)
        self.reverse.tasks[task.name] = spec.chronicle.name
        for variant in variants:
            method = Method(self.names.fresh(f"{variant.name}_m"), list(spec.params), self.env)
            method.set_task(task, *method.parameters)
            sub = method.add_subtask(
                UPSubtask(variant, *method.parameters, ident="variant", _env=self.env)
            )
            if not self.state.instantaneous:  # one instantaneous subtask: nothing to align
                method.add_constraint(
                    self.em.Equals(Timing(0, Timepoint(TimepointKind.START)), Timing(0, sub.start))
                )
                method.add_constraint(
                    self.em.Equals(Timing(0, Timepoint(TimepointKind.END)), Timing(0, sub.end))
                )
            self.problem.add_method(method)
            self.reverse.methods[method.name] = MethodOrigin(
                method.name, spec.chronicle, "wrapper", spec.arity
            )
        return Target(task, len(spec.params) - len(spec.extra), tuple(spec.extra))


def _conjuncts(expr: Expr) -> list[Expr]:
    if isinstance(expr, Op) and expr.op == "and":
        return [*_conjuncts(expr.args[0]), *_conjuncts(expr.args[1])]
    return [expr]


def _is_duration(expr: Expr, context: Context) -> bool:
    if not isinstance(expr, Ref) or expr.args:
        return False
    symbol = context.resolve(expr)
    return symbol is not None and symbol.kind == "duration"
