"""Task networks: the methods and the initial chronicle as UP methods and the initial task network.

Subtasks, their orderings and a method's ``[start]`` conditions map directly; what UP
cannot attach to a method (conditions over an interval, effects) becomes *check* actions,
extra subtasks pinned to the interval by constraints (lowered by
:mod:`~toolchain.convert.actions`), and named timepoints zero-duration *marker* subtasks
(docs/model.md). The initial chronicle also gives the initial values, the timed effects
and the goals; without tasks it is a flat problem's goals and constraints.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import unified_planning.model as upm
from unified_planning.model import FNode
from unified_planning.model.htn import Method
from unified_planning.model.htn.task import Subtask as UPSubtask
from unified_planning.model.timing import Timepoint, TimepointKind, Timing

from toolchain.chronicles.model import (
    Chronicle,
    Condition,
    Constraint,
    Effect,
    Expr,
    Interval,
    Ref,
    Subtask,
)
from toolchain.chronicles.scope import Context, Unenumerable
from toolchain.chronicles.timing import END_ANCHOR, ORIGIN, START_ANCHOR, TimePoint
from toolchain.chronicles.walk import mentions_time
from toolchain.convert.actions import Actions, ActionSpec
from toolchain.convert.expressions import Subst
from toolchain.convert.lowering import Lowering, Room
from toolchain.convert.names import Names
from toolchain.convert.refused import Refused, span_of
from toolchain.convert.reverse import ActionOrigin, MethodOrigin
from toolchain.diagnostics import Span

AUX_MAX_DURATION = 1_000_000
"""Upper bound of the duration of a check action spanning a method interval (UP needs one)."""


class Networks(Room):
    """Lowers the methods and the initial chronicle."""

    def __init__(self, state: Lowering, actions: Actions) -> None:
        super().__init__(state)
        self.actions = actions

    def methods(self) -> None:
        seen: set[str] = set()
        for chron in self.model.domain.methods:
            if chron.name in seen:
                continue
            seen.add(chron.name)
            self.state.guard(chron.span, self._method, chron)

    def _method(self, chron: Chronicle) -> None:
        problem = self.state.hierarchical_problem
        context = self.table.context(chron)
        if chron.task is None or chron.task.name not in self.tasks:
            name = chron.task.name if chron.task else "?"
            raise Refused(
                (chron.task.span if chron.task else None) or chron.span,
                f"method '{chron.name}' refines the unknown task '{name}'",
            )
        params, subst = self.state.params_subst((*chron.params, *chron.variables))
        method = Method(self.state.up("method", chron.name), params, self.env)
        network = _Network(self, chron, context, method, initial=False)
        network.bind_parameters(subst)
        # the achieved task: its arguments must be parameters of the method
        task = self.tasks[chron.task.name]
        task_args: list[upm.Parameter] = []
        for arg, task_param in zip(chron.task.args, task.parameters, strict=False):
            if isinstance(arg, Ref) and not arg.args and arg.name in subst:
                task_args.append(method.parameter(arg.name))
                continue
            fresh = network.fresh_parameter(task_param.type)
            value = self.exprs.value(arg, context, subst)
            network.equal(fresh, value, span_of(arg) or chron.task.span)
            task_args.append(fresh)
        if len(chron.task.args) != len(task.parameters):
            raise Refused(
                chron.task.span,
                f"'{chron.task.name}' takes {len(task.parameters)} argument(s), got "
                f"{len(chron.task.args)}",
            )
        network.build()
        method.set_task(task, *task_args)
        problem.add_method(method)
        self.reverse.methods[method.name] = MethodOrigin(
            method.name, chron, "method", len(chron.params)
        )

    def initial(self) -> None:
        init = self.model.problem.init
        context = self.table.context(init)
        for effect in init.effects:
            self.state.guard(effect.span, self._initial_effect, effect, context)
        self.reverse.initial_labels = tuple(s.label for s in init.subtasks if s.label)
        if self.hierarchical:
            network = _Network(self, init, context, None, initial=True)
            self.state.guard(init.span, network.build)
        else:
            self.state.guard(init.span, self._flat_initial, init, context)

    def _initial_effect(self, effect: Effect, context: Context) -> None:
        """``[start] f := v`` is an initial value; ``[t] f := v`` a timed initial effect."""
        start, end = self.state.interval_points(effect.interval, context)
        at_origin = start == end and start in (TimePoint(ORIGIN), TimePoint(START_ANCHOR))
        if not at_origin:
            if start.anchor in (ORIGIN, START_ANCHOR) and end.anchor in (ORIGIN, START_ANCHOR):
                self._timed_effect(effect, context)
                return
            if start.anchor == END_ANCHOR or end.anchor == END_ANCHOR:
                raise Refused(
                    effect.interval.span or effect.span,
                    "an effect at the end of the problem",
                    "unified-planning has no timed effect at the end; use an absolute time",
                )
            return  # relative to a subtask or a named timepoint: a check of the task network
        if effect.when:
            raise Refused(effect.span, "a conditional effect at the start of the problem")
        if effect.op != ":=":
            raise Refused(effect.span, f"an initial value given with '{effect.op}'")
        sv = self.state.state_var(effect.target)
        try:
            groundings = self.exprs.groundings(effect.forall, {})
        except Unenumerable:
            raise Refused(
                effect.span, "a forall effect over a type without a finite set of values"
            ) from None
        inner = context.bind(effect.forall) if effect.forall else context
        fluent = self.fluents[sv.name]
        for grounded in groundings:
            args = [self.exprs.value(a, inner, grounded) for a in effect.target.args]
            args = [self.env.simplifier.simplify(a) for a in args]
            value = self.env.simplifier.simplify(self.exprs.value(effect.value, inner, grounded))
            if not all(a.is_constant() or a.is_object_exp() for a in (*args, value)):
                raise Refused(
                    effect.span, "an initial value must be given with literals and objects"
                )
            self.problem.set_initial_value(self.em.FluentExp(fluent, args), value)

    def _timed_effect(self, effect: Effect, context: Context) -> None:
        sv = self.state.state_var(effect.target)
        if self.table.is_constant(sv.name):
            raise Refused(
                effect.target.span or effect.span,
                f"the constant '{sv.name}' changes after the start",
                "only fluents change over time; declare it 'fluent'",
            )

        def timing(point: TimePoint, span: Span | None) -> Timing:
            return Timing(point.delay, Timepoint(TimepointKind.GLOBAL_START))

        spec = ActionSpec("initial", self.model.problem.init, "check", 0, [], effect.span)
        self.actions.effect_into(spec, effect, context, {}, timing)
        for group in spec.groups:
            condition: FNode = self.em.TRUE()
            if group.when:
                times = {t for t, _ in group.when}
                if len(times) != 1 or {e.timing for e in group.effects} != times:
                    raise Refused(
                        effect.span,
                        "a conditional timed effect whose condition is not at the time of its "
                        "effect",
                    )
                condition = self.em.And(*[c for _, c in group.when])
            for eff in group.effects:
                if eff.kind == "assign":
                    self.problem.add_timed_effect(eff.timing, eff.fluent, eff.value, condition)
                elif eff.kind == "increase":
                    self.problem.add_increase_effect(eff.timing, eff.fluent, eff.value, condition)
                else:
                    self.problem.add_decrease_effect(eff.timing, eff.fluent, eff.value, condition)
            for when, guard in group.guards:
                self.problem.add_timed_goal(when, guard)

    def goal(self, condition: Condition, context: Context, markers: dict[str, str]) -> bool:
        """A condition of the initial chronicle at absolute times / its end: a (timed) goal.
        False when it is relative to a subtask (the task network checks it)."""
        start, end = self.state.interval_points(condition.interval, context)
        global_anchors = (ORIGIN, START_ANCHOR, END_ANCHOR)
        if start.anchor not in global_anchors or end.anchor not in global_anchors:
            return False
        for point in (start, end):
            if point.anchor == END_ANCHOR and point.delay != 0:
                raise Refused(
                    condition.interval.span or condition.span,
                    "a goal at 'end - k': unified-planning cannot place a goal before the end",
                )
        node = self.exprs.value(condition.expr, context, {})
        nodes = [node, *self.state.locks_for(node)]

        def timing(point: TimePoint, span: Span | None) -> Timing:
            return network_timing(point, span, markers, initial=True)

        if start == end == TimePoint(END_ANCHOR):
            for n in nodes:
                self.problem.add_goal(n)
            return True
        when = self.state.time_of(condition.interval, start, end, timing, condition.span)
        for n in nodes:
            self.problem.add_timed_goal(when, n)
        return True

    def _flat_initial(self, init: Chronicle, context: Context) -> None:
        for tp in init.timepoints:
            raise Refused(tp.span, f"the timepoint '{tp.name}' in a problem without tasks")
        for var in init.variables:
            raise Refused(var.span, f"the variable '{var.name}' in a problem without tasks")
        for condition in init.conditions:
            self.state.guard(condition.span, self._flat_goal, condition, context)
        for constraint in init.constraints:
            self.state.guard(
                constraint.span,
                self._flat_constraint,
                constraint,
                context,
            )

    def _flat_goal(self, condition: Condition, context: Context) -> None:
        if not self.goal(condition, context, {}):
            raise Refused(condition.span, "a goal relative to a subtask in a problem without tasks")

    def _flat_constraint(self, constraint: Constraint, context: Context) -> None:
        if mentions_time(constraint.expr, context):
            raise Refused(
                constraint.span,
                "a temporal constraint in a problem without tasks",
                "state deadlines as timed goals, e.g. '[start, 50] ...' or '[50] ...'",
            )
        node = self.exprs.value(constraint.expr, context, {})
        if self.exprs.reads_dynamic(node, self.static):
            raise Refused(
                constraint.span, "an untimed constraint reads a fluent (when should it hold?)"
            )
        self.problem.add_timed_goal(Timing(0, Timepoint(TimepointKind.GLOBAL_START)), node)


def network_timing(
    point: TimePoint, span: Span | None, markers: dict[str, str], initial: bool
) -> Timing:
    """A timepoint of a method (``start`` is the method's) or of the initial chronicle."""
    anchor = point.anchor
    if anchor == ORIGIN or (initial and anchor == START_ANCHOR):
        return Timing(point.delay, Timepoint(TimepointKind.GLOBAL_START))
    if initial and anchor == END_ANCHOR:
        return Timing(point.delay, Timepoint(TimepointKind.GLOBAL_END))
    if anchor == START_ANCHOR:
        return Timing(point.delay, Timepoint(TimepointKind.START))
    if anchor == END_ANCHOR:
        return Timing(point.delay, Timepoint(TimepointKind.END))
    if anchor.kind == "sub_start":
        return Timing(point.delay, Timepoint(TimepointKind.START, container=anchor.label))
    if anchor.kind == "sub_end":
        return Timing(point.delay, Timepoint(TimepointKind.END, container=anchor.label))
    ident = markers.get(str(anchor.label))
    if ident is None:
        raise Refused(span, f"unknown timepoint '{anchor.label}'")
    return Timing(point.delay, Timepoint(TimepointKind.START, container=ident))


class _Network(Room):
    """The task network of a method or of the initial chronicle.

    Subtasks, constraints and method preconditions map directly; conditions and effects UP
    cannot attach to a method (anything but a ``[start]`` condition) become *check* actions:
    extra subtasks whose start and end are pinned to the interval by constraints, carrying
    the conditions over their own ``[start, end]`` (docs/model.md). Named timepoints become
    zero-duration *marker* subtasks.
    """

    def __init__(
        self,
        owner: Networks,
        chron: Chronicle,
        context: Context,
        method: Method | None,
        *,
        initial: bool,
    ) -> None:
        super().__init__(owner.state)
        self.owner = owner
        self.actions = owner.actions
        self.chron = chron
        self.context = context
        self.method = method
        self.initial = initial
        self.subst: dict[str, FNode] = {}
        self.idents = Names()
        for sub in chron.subtasks:
            if sub.label:
                self.idents.reserve(sub.label)
        self.markers: dict[str, str] = {}
        self._extra = 0

    @property
    def network(self) -> Any:
        if self.method is not None:
            return self.method
        return self.state.hierarchical_problem.task_network

    def bind_parameters(self, subst: Subst) -> None:
        self.subst.update(subst)

    def fresh_parameter(self, up_type: upm.Type) -> upm.Parameter:
        """A new method parameter (bound by a constraint): a computed task/subtask argument."""
        assert self.method is not None
        self._extra += 1
        used = {p.name for p in self.method.parameters}
        name, index = f"arg{self._extra}", self._extra
        while name in used:
            index += 1
            name = f"arg{index}"
        param = upm.Parameter(name, up_type, self.env)
        self.method._parameters[name] = param  # UP has no add_parameter on methods
        self.subst[name] = self.em.ParameterExp(param)
        self.state.encoded(
            self.chron.name, f"a computed argument is the parameter '{name}', bound by a constraint"
        )
        return param

    def equal(self, param: upm.Parameter, value: FNode, span: Span | None) -> None:
        """``param == value``: a constraint, or a precondition when ``value`` reads a constant."""
        node = self.em.Equals(self.em.ParameterExp(param), value)
        self._static_requirement(node, span)

    def _static_requirement(self, node: FNode, span: Span | None) -> None:
        """A requirement over parameters and constants only (the same at every instant)."""
        reads = self.exprs.fluent_reads(node)
        if any(r.fluent().name not in self.static for r in reads):
            raise Refused(
                span,
                "a value computed from a fluent here has no time",
                "bind a variable with a timed condition, e.g. 'variable Location l; "
                "[start] loc(o) == l;' and use 'l'",
            )
        if self.method is not None and self.state.instantaneous:
            self.method.add_precondition(node)  # UP writes no constraint of a method
        elif not reads:
            self.network.add_constraint(node)
        elif self.method is not None:
            self.method.add_precondition(node)
        elif self.state.instantaneous:
            self.problem.add_goal(node)  # static: the same at the end
        else:
            problem = self.problem
            problem.add_timed_goal(Timing(0, Timepoint(TimepointKind.GLOBAL_START)), node)

    def timing(self, point: TimePoint, span: Span | None) -> Timing:
        return network_timing(point, span, self.markers, self.initial)

    # -- build -----------------------------------------------------------------

    def build(self) -> None:
        chron = self.chron
        if self.initial:
            for var in chron.variables:
                up_type = self.exprs.up_type(var.type, var.span)
                variable = self.network.add_variable(var.name, up_type)
                self.subst[var.name] = self.em.ParameterExp(variable)
        for tp in chron.timepoints:
            ident = self.idents.fresh(tp.name)
            self.markers[tp.name] = ident
            marker = self.state.marker_action()
            self.reverse.actions.setdefault(
                marker.name, ActionOrigin(marker.name, chron, "marker", 0, None)
            )
            self.network.add_subtask(UPSubtask(marker, ident=ident, _env=self.env))
            self.state.encoded(
                chron.name, f"the timepoint '{tp.name}' is a zero-duration marker subtask"
            )
        subtasks = self._subtasks()
        for constraint in chron.constraints:
            self.state.guard(constraint.span, self._constraint, constraint)
        self._conditions_and_effects(subtasks)

    def _subtasks(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for index, sub in enumerate(self.chron.subtasks):
            label = sub.label or self.idents.fresh(f"t{index + 1}")
            if label in out:
                raise Refused(sub.span, f"two subtasks are labelled '{label}'")

            def make(s: Subtask = sub, label: str = label) -> None:
                target = self.state.callable_of(s.label, s.task, s.span)
                if len(s.args) != target.arity:
                    raise Refused(
                        s.span,
                        f"'{s.task}' takes {target.arity} argument(s), got {len(s.args)}",
                    )
                args = [self._argument(a, s) for a in s.args]
                args += [self._free_argument(t) for t in target.extra]
                out[label] = self.network.add_subtask(
                    UPSubtask(target.target, *args, ident=label, _env=self.env)
                )

            self.state.guard(sub.span, make)
        return out

    def _free_argument(self, up_type: upm.Type) -> FNode:
        """An argument the model does not give (a spare atom's): the planner chooses it."""
        if self.method is not None:
            return self.em.ParameterExp(self.fresh_parameter(up_type))
        taken = {v.name for v in self.network.variables}
        index = 1
        while f"spare{index}" in taken:
            index += 1
        return self.em.ParameterExp(self.network.add_variable(f"spare{index}", up_type))

    def _argument(self, arg: Expr, sub: Subtask) -> FNode:
        node = self.exprs.value(arg, self.context, self.subst)
        if not self.exprs.fluent_reads(node):
            return node
        if self.initial:
            raise Refused(
                span_of(arg) or sub.span,
                "a subtask argument of the problem that reads a state variable",
                "give the value directly",
            )
        fresh = self.fresh_parameter(node.type)
        self.equal(fresh, node, span_of(arg) or sub.span)
        return self.em.ParameterExp(fresh)

    def _constraint(self, constraint: Constraint) -> None:
        expr = constraint.expr
        if mentions_time(expr, self.context):
            node = self.exprs.value(expr, self.context, self.subst, time=self.timing)
            self.network.add_constraint(node)
            return
        node = self.exprs.value(expr, self.context, self.subst)
        self._static_requirement(node, constraint.span)

    # -- conditions and effects -----------------------------------------------------

    def _conditions_and_effects(self, subtasks: dict[str, Any]) -> None:
        chron, context = self.chron, self.context
        instantaneous = (
            self.method is not None
            and not chron.subtasks
            and not chron.timepoints
            and not chron.effects
            and all(self._at_bounds(c) for c in chron.conditions)
        )
        checks: dict[tuple[TimePoint, TimePoint], list[Condition | Effect]] = {}
        for condition in chron.conditions:

            def place(c: Condition = condition) -> None:
                if self.initial and self.owner.goal(c, context, self.markers):
                    return
                start, end = self.state.interval_points(c.interval, context)
                node = self.exprs.value(c.expr, context, self.subst)
                static = not self.exprs.reads_dynamic(node, self.static)
                at_start = start == end == TimePoint(START_ANCHOR)
                if self.method is not None and (at_start or static or instantaneous):
                    for n in [node, *self.state.locks_for(node)]:
                        self.method.add_precondition(n)
                    return
                checks.setdefault((start, end), []).append(c)

            self.state.guard(condition.span, place)
        for effect in chron.effects:

            def place_effect(e: Effect = effect) -> None:
                start, end = self.state.interval_points(e.interval, context)
                if self.initial:
                    global_anchors = (ORIGIN, START_ANCHOR, END_ANCHOR)
                    if start.anchor in global_anchors and end.anchor in global_anchors:
                        return  # an initial value or a timed effect (done before)
                checks.setdefault((start, end), []).append(e)

            self.state.guard(effect.span, place_effect)
        for (start, end), items in checks.items():
            self.state.guard(items[0].span, self._check, start, end, items)

    def _at_bounds(self, condition: Condition) -> bool:
        try:
            start, end = self.state.interval_points(condition.interval, self.context)
        except Refused:
            return False
        return {start, end} <= {TimePoint(START_ANCHOR), TimePoint(END_ANCHOR)}

    def _check(self, start: TimePoint, end: TimePoint, items: list[Condition | Effect]) -> None:
        """One check action spanning [start, end], pinned there by constraints."""
        if self.method is not None:
            params = list(self.method.parameters)
        else:
            params = [upm.Parameter(v.name, v.type, self.env) for v in self.network.variables]
        subst = {p.name: self.em.ParameterExp(p) for p in params}
        point = start == end
        name = self.names.fresh(f"{self.chron.name}_check")
        spec = ActionSpec(name, self.chron, "check", len(params), params, items[0].span)
        same_anchor = start.anchor == end.anchor and end.delay >= start.delay
        if point or same_anchor:
            spec.duration = ("fixed", self.state.number(end.delay - start.delay), None)
        else:
            spec.duration = ("closed", self.em.Int(0), self.em.Int(AUX_MAX_DURATION))
        local_start = TimePoint(START_ANCHOR)
        local_end = TimePoint(START_ANCHOR) if point else TimePoint(END_ANCHOR)

        local = self.actions.action_timing
        for item in items:
            rebased = _rebase(item, local_start, local_end)
            if isinstance(item, Condition):
                assert isinstance(rebased, Condition)
                node = self.exprs.value(item.expr, self.context, subst)
                when = self.state.time_of(
                    rebased.interval, local_start, local_end, local, item.span
                )
                spec.conditions.append((when, node))
                for lock in self.state.locks_for(node):
                    spec.conditions.append((when, lock))
            else:
                assert isinstance(rebased, Effect)
                self.actions.effect_into(spec, rebased, self.context, subst, local)
        callable_ = self.actions.emit(spec)
        ident = self.idents.fresh("check")
        args = [self.em.ParameterExp(p) for p in params]
        sub = self.network.add_subtask(
            UPSubtask(callable_.target, *args, ident=ident, _env=self.env)
        )
        span = items[0].span
        self.network.add_constraint(self.em.Equals(Timing(0, sub.start), self.timing(start, span)))
        if not (point or same_anchor):
            self.network.add_constraint(self.em.Equals(Timing(0, sub.end), self.timing(end, span)))
        self.state.encoded(
            self.chron.name,
            f"{len(items)} condition(s)/effect(s) over [{start}, {end}] checked by the action "
            f"'{name}'",
        )


def _rebase(item: Condition | Effect, start: TimePoint, end: TimePoint) -> Condition | Effect:
    """The item with its interval replaced by the check action's own [start, end]."""
    s_expr: Expr = Ref("start")
    e_expr: Expr = Ref("end") if end.anchor == END_ANCHOR else Ref("start")
    interval = Interval(
        s_expr, e_expr, item.interval.left_open, item.interval.right_open, item.interval.span
    )
    if isinstance(item, Effect):
        when = tuple(
            replace(c, interval=_rebase_when(c.interval, item.interval, interval))
            for c in item.when
        )
        return replace(item, interval=interval, when=when)
    return replace(item, interval=interval)


def _rebase_when(when: Interval, original: Interval, rebased: Interval) -> Interval:
    """A ``when`` interval of a method effect: only the effect's own bounds can be rebased."""
    if when.start == original.start and when.end == original.start:
        return Interval(rebased.start, rebased.start, span=when.span)
    if when.start == original.end and when.end == original.end:
        return Interval(rebased.end, rebased.end, span=when.span)
    if when.start == original.start and when.end == original.end:
        return Interval(rebased.start, rebased.end, when.left_open, when.right_open, when.span)
    raise Refused(
        when.span,
        "a 'when' condition of a method effect must be at the effect's own start or end",
    )
