"""The decomposition against the model: each task refined by a method of that task, its
subtasks present, its orderings and conditions satisfiable by some times for the tasks
(:mod:`~toolchain.validate.schedule`), every action in it exactly once; and the initial
chronicle's constraints and goals."""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from fractions import Fraction

from toolchain.chronicles.model import Chronicle, Condition, Expr, Op, Ref
from toolchain.chronicles.operators import OPERATORS, OpName
from toolchain.chronicles.printer import print_interval
from toolchain.chronicles.scope import Context
from toolchain.chronicles.timing import ORIGIN, Anchor, Linear, TimeError, difference, timepoint
from toolchain.chronicles.walk import mentions_fluent, mentions_time
from toolchain.plan import DecompositionNode
from toolchain.validate.context import PlanCheck, Room, ViolationKind
from toolchain.validate.schedule import Failure, Scheduler, windows_of
from toolchain.validate.semantics import EvalError, Instant, Value, at, show_value, text_of


class _Unscheduled(Exception):
    """A timepoint with no time here (a subtask's, without a decomposition)."""


class Hierarchy(Room):
    """The task/method tree of the plan, with times for its tasks from a :class:`Scheduler`."""

    def __init__(self, check: PlanCheck) -> None:
        super().__init__(check)
        self.sched = Scheduler()
        self.origin = self.sched.var("the start of the plan", fixed=at(0))
        self.horizon = self.sched.var("the end of the plan")
        self.action_vars: dict[str, tuple[int, int]] = {}
        self.used: dict[str, int] = {}
        self.post: list[tuple[Linear[int], OpName, str]] = []

    def run(self) -> None:
        domain = self.model.domain
        init = self.model.problem.init
        hierarchical = bool(domain.tasks or domain.methods or init.subtasks)
        for action in self.plan.actions:
            if action.id in self.action_vars:
                continue
            s = self.sched.var(f"the start of {action.call}", fixed=at(action.start))
            e = self.sched.var(f"the end of {action.call}", fixed=at(action.end))
            self.action_vars[action.id] = (s, e)
            self.sched.edge(e, self.horizon)
        roots: Sequence[DecompositionNode] | None = None
        if self.plan.decomposition:
            if hierarchical:
                roots = self.plan.decomposition
                self.check.hierarchy_checked = True
            else:
                self.check.notes.append(
                    "the model has no tasks: the plan's decomposition was ignored"
                )
        elif hierarchical:
            self.check.notes.append(
                "the plan has no decomposition: the hierarchy was not checked (the actions, "
                "their conditions and effects, and the goals were)"
            )
        init_context = self.table.context(init)
        env = self._initial_variables(init, init_context, roots)
        if env is not None:
            self._chronicle(
                init, init_context, env, self.origin, self.horizon, roots, "the problem", ""
            )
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
            if not _compare(self.sched.evaluate(form), op):
                self.violation("decomposition", f"{reason} does not hold")

    def _initial_variables(
        self, init: Chronicle, context: Context, roots: Sequence[DecompositionNode] | None
    ) -> dict[str, Value] | None:
        """The values of the initial chronicle's variables (HDDL's ``:htn :parameters``):
        read off the arguments of the first root task that passes each, the others chosen
        as for a method's local variables. None: no value fits (said as a violation)."""
        if not init.variables:
            return {}
        declared = {v.name: v for v in init.variables}
        env: dict[str, Value] = {}
        by_label = {node.label: node for node in roots or ()}
        for subtask in init.subtasks:
            node = by_label.get(subtask.label or "")
            if node is None or len(node.arguments) != len(subtask.args):
                continue  # the decomposition check says what is missing
            for arg, text in zip(subtask.args, node.arguments, strict=True):
                if not isinstance(arg, Ref) or arg.args or arg.name not in declared:
                    continue
                value = self.world.parse_value(text, declared[arg.name].type)
                if value is None:
                    continue  # the subtask check says it is not the value asked for
                # the first task that passes it gives its value: one that passes another
                # is then not the task the problem asks for (the subtask check says so)
                env.setdefault(arg.name, value)
        missing = [v for v in init.variables if v.name not in env]
        if missing:
            chosen = self.check.locals(init, missing, env, context, "the problem")
            if chosen is None:
                self.violation(
                    "decomposition",
                    "no value of the problem's variables "
                    f"({', '.join(v.name for v in missing)}) satisfies its constraints",
                )
                return None
            env.update(chosen)
        return env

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
            action = self.check.by_id.get(node.action)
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
            chosen = self.check.locals(method, variables, env, context, call)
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
            return self.check.holds(condition.expr, context, env, when)[0]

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
