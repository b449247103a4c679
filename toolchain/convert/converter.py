"""The phased converter: a chronicle :class:`Model` to a unified-planning (hierarchical) problem.

Phases, in order (like UP's own readers): names, types, fluents (constants are static
fluents), objects, constant values, transition locks, tasks, actions, methods, the initial
chronicle (initial values, timed effects, goals, initial task network), the makespan metric.
A construct that cannot be expressed soundly is refused with a positioned Diagnostic; every
refusal of the model is collected and raised together as one :class:`HanmlError`.

The encodings of what UP cannot say directly (conditions of a method over an interval,
method effects, transition effects ``[s, e] f := v``, named timepoints, conditional effects)
are described in ``docs/model.md`` ("Encoding chronicles in unified-planning").
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Literal

import unified_planning.model as upm
from unified_planning.environment import Environment
from unified_planning.exceptions import UPException
from unified_planning.model import FNode
from unified_planning.model.htn import HierarchicalProblem, Method, Task, TaskNetwork
from unified_planning.model.htn.task import Subtask as UPSubtask
from unified_planning.model.metrics import MinimizeMakespan
from unified_planning.model.timing import Timepoint, TimepointKind, Timing

from toolchain.chronicles.model import (
    ROOT_TYPE,
    Assignment,
    BoolType,
    Chronicle,
    Condition,
    Constraint,
    Effect,
    Expr,
    Interval,
    Model,
    ObjectType,
    Op,
    Param,
    Ref,
    StateVar,
    Subtask,
    ValueType,
    Wildcard,
)
from toolchain.chronicles.operators import OPERATORS
from toolchain.chronicles.scope import Context, SymbolTable, Unenumerable
from toolchain.chronicles.timing import (
    END_ANCHOR,
    ORIGIN,
    START_ANCHOR,
    TimeError,
    TimePoint,
    difference,
    timepoint,
)
from toolchain.chronicles.walk import mentions_time
from toolchain.convert.expressions import Expressions, Refused, Subst, span_of
from toolchain.convert.names import Names
from toolchain.convert.reverse import ActionOrigin, ActionRole, MethodOrigin, ReverseMap
from toolchain.diagnostics import Diagnostic, HanmlError, Span

AUX_MAX_DURATION = 1_000_000
"""Upper bound of the duration of a check action spanning a method interval (UP needs one)."""

MAX_CONDITIONAL_GROUPS = 5
"""An action with more distinct ``when`` guards than this is refused (2^n variants)."""

TRANSITION_PREFIX = "in_transition_"


# ------------------------------------------------------------------------ results


@dataclass
class Conversion:
    """The UP problem, the reverse map, and what was encoded."""

    problem: upm.Problem
    reverse: ReverseMap
    model: Model
    hierarchical: bool
    encodings: list[str] = field(default_factory=list)
    """One line per non-native encoding applied (for ``--explain``-style output)."""

    @property
    def hierarchical_problem(self) -> HierarchicalProblem:
        assert isinstance(self.problem, HierarchicalProblem)
        return self.problem


# ------------------------------------------------------------ intermediate actions

TimeSpec = Any  # a UP Timing or TimeInterval
EffectKind = Literal["assign", "increase", "decrease"]


@dataclass
class _Eff:
    timing: Timing
    kind: EffectKind
    fluent: FNode
    value: FNode


@dataclass
class _Group:
    """Effects that happen together, under the same ``when`` guard (empty: always).

    ``guards`` are conditions needed only when the effects happen (transition locks).
    """

    when: tuple[tuple[TimeSpec, FNode], ...]
    effects: list[_Eff] = field(default_factory=list)
    guards: list[tuple[TimeSpec, FNode]] = field(default_factory=list)
    span: Span | None = None


@dataclass
class _ActionSpec:
    """A durative action before it becomes one UP action (or one per conditional variant)."""

    base: str
    chronicle: Chronicle
    role: ActionRole
    arity: int
    params: list[upm.Parameter]
    span: Span | None
    duration: tuple[str, Any, Any] = ("fixed", 0, 0)
    conditions: list[tuple[TimeSpec, FNode]] = field(default_factory=list)
    groups: list[_Group] = field(default_factory=list)
    label: str | None = None

    def group(self, when: tuple[tuple[TimeSpec, FNode], ...], span: Span | None) -> _Group:
        for existing in self.groups:
            if existing.when == when:
                return existing
        created = _Group(when, span=span)
        self.groups.append(created)
        return created


@dataclass
class _Callable:
    """What a subtask may name once converted: a UP task or a UP action."""

    target: Any  # Task | DurativeAction
    arity: int


# ---------------------------------------------------------------------- converter


class Converter:
    """Chronicles → ``up.model.htn.HierarchicalProblem`` (or a flat ``up.model.Problem``).

    A model is hierarchical when it declares tasks or methods or its initial chronicle has
    subtasks; otherwise it is a generative temporal problem (any action may be inserted).
    """

    def __init__(self, model: Model, *, env: Environment | None = None) -> None:
        self.model = model
        self.env = env or Environment()  # a fresh one: type names of two models never meet
        self.env.credits_stream = None
        self.em = self.env.expression_manager
        self.table = SymbolTable(model)
        domain, problem = model.domain, model.problem
        self.hierarchical = bool(domain.tasks or domain.methods or problem.init.subtasks)
        name = "hanml"
        self.problem: upm.Problem = (
            HierarchicalProblem(name, self.env)
            if self.hierarchical
            else upm.Problem(name, self.env)
        )
        if isinstance(self.problem, HierarchicalProblem):
            # UP 1.3 builds the initial task network in the global environment
            self.problem._initial_task_network = TaskNetwork(self.env)
        self.names = Names()
        self.reverse = ReverseMap()
        self.diagnostics: list[Diagnostic] = []
        self.encodings: list[str] = []
        self.user_types: dict[str, upm.Type] = {}
        self.fluents: dict[str, upm.Fluent] = {}
        self.objects: dict[str, upm.Object] = {}
        self.static: set[str] = set()  # UP names of user constants
        self.transition: dict[str, upm.Fluent] = {}  # user state variable → its lock fluent
        self.tasks: dict[str, Task] = {}
        self.callables: dict[str, _Callable] = {}
        self._up_names: dict[tuple[str, str], str] = {}
        self._marker: upm.DurativeAction | None = None
        self.exprs = Expressions(self.env, self.table, self.user_types, self.fluents, self.objects)

    # -- driver ----------------------------------------------------------------

    def convert(self) -> Conversion:
        for phase in (
            self._names,
            self._types,
            self._fluents,
            self._objects,
            self._values,
            self._transitions,
            self._tasks,
            self._actions,
            self._methods,
            self._initial,
            self._metric,
        ):
            phase()
        if self.diagnostics:
            raise HanmlError(self.diagnostics)
        return Conversion(
            self.problem, self.reverse, self.model, self.hierarchical, list(self.encodings)
        )

    def _guard(
        self, what: str, span: Span | None, action: Callable[..., object], *args: Any
    ) -> bool:
        """Run ``action(*args)`` for one element; a refusal becomes a Diagnostic (False)."""
        try:
            action(*args)
        except Refused as refused:
            self.diagnostics.append(Diagnostic(refused.span or span, refused.message, refused.hint))
            return False
        except TimeError as err:
            self.diagnostics.append(Diagnostic(err.span or span, err.message, err.hint))
            return False
        except (UPException, AssertionError, ValueError, TypeError, KeyError) as err:
            detail = str(err) or type(err).__name__
            self.diagnostics.append(
                Diagnostic(span, f"unified-planning cannot express {what}: {detail}")
            )
            return False
        return True

    def _up(self, category: str, name: str) -> str:
        return self._up_names.get((category, name), name)

    # -- phase: names ------------------------------------------------------------

    def _names(self) -> None:
        """Reserve every user name first, so converter-made names never take one."""
        domain = self.model.domain
        groups: list[tuple[str, Iterable[str]]] = [
            ("type", [t.name for t in domain.types if t.name != ROOT_TYPE]),
            ("sv", [s.name for s in (*domain.fluents, *domain.constants)]),
            ("object", [o.name for o in self.model.objects]),
            ("task", [t.name for t in domain.tasks]),
            ("action", [a.name for a in domain.actions]),
            ("method", [m.name for m in domain.methods]),
        ]
        for category, names in groups:
            for name in names:
                if (category, name) not in self._up_names:
                    self._up_names[(category, name)] = self.names.fresh(name)

    # -- phase: types ------------------------------------------------------------

    def _uses_root(self) -> bool:
        def value_types() -> Iterable[ValueType]:
            domain = self.model.domain
            for sv in (*domain.fluents, *domain.constants):
                yield sv.type
                yield from (p.type for p in sv.params)
            for task in domain.tasks:
                yield from (p.type for p in task.params)
            for chron in (*domain.actions, *domain.methods, self.model.problem.init):
                yield from (p.type for p in (*chron.params, *chron.variables))

        if any(o.type == ROOT_TYPE for o in self.model.objects):
            return True
        return any(isinstance(t, ObjectType) and t.name == ROOT_TYPE for t in value_types())

    def _types(self) -> None:
        root: upm.Type | None = None
        if self._uses_root():
            root = self.env.type_manager.UserType(self.names.fresh(ROOT_TYPE))
            self.user_types[ROOT_TYPE] = root
        decls = {t.name: t for t in self.model.domain.types if t.name != ROOT_TYPE}

        def make(name: str, trail: tuple[str, ...]) -> upm.Type:
            if name in self.user_types:
                return self.user_types[name]
            decl = decls.get(name)
            if decl is None:
                raise Refused(None, f"unknown type '{name}'")
            if name in trail:
                raise Refused(decl.span, f"the type hierarchy has a cycle through '{name}'")
            father = root
            if decl.parent is not None and decl.parent != ROOT_TYPE:
                if decl.parent not in decls:
                    raise Refused(
                        decl.span, f"type '{name}' extends the unknown type '{decl.parent}'"
                    )
                father = make(decl.parent, (*trail, name))
            created = self.env.type_manager.UserType(self._up("type", name), father)
            self.user_types[name] = created
            return created

        for decl in decls.values():
            self._guard(f"type '{decl.name}'", decl.span, make, decl.name, ())

    # -- phase: fluents and constants ---------------------------------------------

    def _signature(self, params: Sequence[Param]) -> list[upm.Parameter]:
        return [upm.Parameter(p.name, self.exprs.up_type(p.type, p.span), self.env) for p in params]

    def _fluents(self) -> None:
        domain = self.model.domain
        seen: set[str] = set()
        for sv, static in [(f, False) for f in domain.fluents] + [
            (c, True) for c in domain.constants
        ]:
            if sv.name in seen:
                continue
            seen.add(sv.name)
            kind = "constant" if static else "fluent"
            self._guard(f"{kind} '{sv.name}'", sv.span, self._fluent, sv, static)

    def _fluent(self, sv: StateVar, static: bool) -> None:
        up_name = self._up("sv", sv.name)
        fluent = upm.Fluent(
            up_name, self.exprs.up_type(sv.type, sv.span), self._signature(sv.params), self.env
        )
        default = self._default(sv)
        if default is None:
            self.problem.add_fluent(fluent)
        else:
            self.problem.add_fluent(fluent, default_initial_value=default)
        self.fluents[sv.name] = fluent
        self.reverse.fluents[up_name] = sv.name
        if static:
            self.static.add(up_name)

    def _default(self, sv: StateVar) -> FNode | None:
        """The declared default; booleans default to false (the paper's closed world)."""
        if sv.default is not None:
            return self._constant_value(sv.default, span_of(sv.default) or sv.span)
        if isinstance(sv.type, BoolType):
            return self.em.FALSE()
        return None

    def _constant_value(self, expr: Expr, span: Span | None) -> FNode:
        node = self.exprs.value(expr, self.table.context(None), {})
        node = self.env.simplifier.simplify(node)
        if not (node.is_constant() or node.is_object_exp()):
            raise Refused(span, "a value given without a time must be a literal or an object")
        return node

    # -- phase: objects ------------------------------------------------------------

    def _objects(self) -> None:
        for decl in self.model.objects:
            if decl.name in self.objects:
                continue

            def make(d: Any = decl) -> None:
                if d.type not in self.user_types:
                    raise Refused(d.span, f"object '{d.name}' has the unknown type '{d.type}'")
                up_name = self._up("object", d.name)
                obj = upm.Object(up_name, self.user_types[d.type], self.env)
                self.problem.add_object(obj)
                self.objects[d.name] = obj
                self.reverse.objects[up_name] = d.name

            self._guard(f"object '{decl.name}'", decl.span, make)

    # -- phase: constant values (Problem.values) ------------------------------------

    def _values(self) -> None:
        """Untimed values: wildcards expand over the parameter's type; a more specific
        assignment (fewer wildcards) wins over a less specific one, then the later wins."""
        expanded: list[tuple[int, int, list[tuple[FNode, FNode]]]] = []
        for index, assignment in enumerate(self.model.problem.values):

            def expand(a: Assignment = assignment, i: int = index) -> None:
                pairs, wildcards = self._expand_assignment(a)
                expanded.append((wildcards, i, pairs))

            self._guard("a value assignment", assignment.span, expand)
        for _, _, pairs in sorted(expanded, key=lambda item: (-item[0], item[1])):
            for target, value in pairs:
                self.problem.set_initial_value(target, value)

    def _state_var(self, target: Ref) -> StateVar:
        sv = self.table.state_var(target.name)
        if sv is None or target.name not in self.fluents:
            raise Refused(target.span, f"unknown state variable '{target.name}'")
        return sv

    def _expand_assignment(self, assignment: Assignment) -> tuple[list[tuple[FNode, FNode]], int]:
        """The (target, value) pairs of one assignment and how many wildcards it has."""
        target = assignment.target
        sv = self._state_var(target)
        args: list[Expr] = list(target.args)
        if args and isinstance(args[-1], Wildcard) and len(args) < len(sv.params):
            args += [Wildcard(args[-1].span)] * (len(sv.params) - len(args))
        wildcards = sum(isinstance(a, Wildcard) for a in args)
        if len(args) != len(sv.params):
            raise Refused(
                target.span, f"'{target.name}' takes {len(sv.params)} argument(s), got {len(args)}"
            )
        fixed = {
            i: self._constant_value(a, span_of(a) or target.span)
            for i, a in enumerate(args)
            if not isinstance(a, Wildcard)
        }
        # one slot per wildcard, named by its position (a signature may repeat a name)
        slots = [Param(str(i), p.type) for i, p in enumerate(sv.params) if i not in fixed]
        try:
            bindings = list(self.exprs.groundings(slots, {}, limit=None))
        except Unenumerable as err:
            index = int(err.param.name)
            raise Refused(
                args[index].span,
                f"a wildcard for the parameter '{sv.params[index].name}' of '{sv.name}' needs a "
                "finite type",
            ) from None
        value = self._constant_value(assignment.value, span_of(assignment.value) or assignment.span)
        fluent = self.fluents[sv.name]
        out: list[tuple[FNode, FNode]] = []
        for binding in bindings:
            full = [fixed[i] if i in fixed else binding[str(i)] for i in range(len(args))]
            out.append((self.em.FluentExp(fluent, full), value))
        return out, wildcards

    # -- phase: transition locks ------------------------------------------------------

    def _transitions(self) -> None:
        """A state variable written by a transition ``[s, e] f := v`` (s before e) gets a
        boolean lock ``in_transition_f`` with the same parameters (see docs/model.md)."""
        chronicles = (
            *self.model.domain.actions,
            *self.model.domain.methods,
            self.model.problem.init,
        )
        for chron in chronicles:
            context = self.table.context(chron)
            for effect in chron.effects:
                name = effect.target.name
                if name in self.transition or name not in self.fluents:
                    continue
                try:
                    start = timepoint(effect.interval.start, context)
                    end = timepoint(effect.interval.end, context)
                except TimeError:
                    continue
                if start != end:
                    original = self.fluents[name]
                    lock = upm.Fluent(
                        self.names.fresh(f"{TRANSITION_PREFIX}{name}"),
                        self.env.type_manager.BoolType(),
                        list(original.signature),
                        self.env,
                    )
                    self.problem.add_fluent(lock, default_initial_value=False)
                    self.transition[name] = lock
                    self.reverse.fluents[lock.name] = None
                    self.encodings.append(
                        f"transition effects on '{name}' are locked by the fluent '{lock.name}'"
                    )

    def _locks_for(self, node: FNode) -> list[FNode]:
        """``not in_transition_f(args)`` for each read of a transition-locked fluent."""
        out: list[FNode] = []
        by_up_name = {
            f.name: (user, lock)
            for user, lock in self.transition.items()
            for f in [self.fluents[user]]
        }
        for read in self.exprs.fluent_reads(node):
            entry = by_up_name.get(read.fluent().name)
            if entry is None:
                continue
            lock_read = self.em.Not(self.em.FluentExp(entry[1], list(read.args)))
            variables = self.exprs.free_variables(lock_read)
            out.append(self.em.Forall(lock_read, *variables) if variables else lock_read)
        return out

    def _lock_of_target(self, target: FNode) -> FNode | None:
        user = self.reverse.fluents.get(target.fluent().name)
        if user is None or user not in self.transition:
            return None
        return self.em.FluentExp(self.transition[user], list(target.args))

    # -- phase: tasks ------------------------------------------------------------------

    def _tasks(self) -> None:
        for decl in self.model.domain.tasks:
            if decl.name in self.tasks:
                continue

            def make(d: Any = decl) -> None:
                up_name = self._up("task", d.name)
                task = Task(up_name, self._signature(d.params), self.env)
                assert isinstance(self.problem, HierarchicalProblem)
                self.problem.add_task(task)
                self.tasks[d.name] = task
                self.reverse.tasks[up_name] = d.name
                self.callables[d.name] = _Callable(task, len(d.params))

            self._guard(f"task '{decl.name}'", decl.span, make)

    # -- timings --------------------------------------------------------------------------

    def _action_timing(self, point: TimePoint, span: Span | None) -> Timing:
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

    def _network_timing(
        self, point: TimePoint, span: Span | None, markers: dict[str, str], initial: bool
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

    @staticmethod
    def _time_spec(start: Timing, end: Timing, interval: Interval, point: bool) -> TimeSpec:
        if point:
            return start
        return upm.TimeInterval(start, end, interval.left_open, interval.right_open)

    def _interval_points(self, interval: Interval, context: Context) -> tuple[TimePoint, TimePoint]:
        try:
            return timepoint(interval.start, context), timepoint(interval.end, context)
        except TimeError as err:
            raise Refused(err.span or interval.span, err.message, err.hint) from err

    # -- phase: actions ------------------------------------------------------------------

    def _actions(self) -> None:
        seen: set[str] = set()
        for chron in self.model.domain.actions:
            if chron.name in seen:
                continue
            seen.add(chron.name)
            self._guard(f"action '{chron.name}'", chron.span, self._action, chron)

    def _params_subst(
        self, params: Sequence[Param]
    ) -> tuple[list[upm.Parameter], dict[str, FNode]]:
        up_params = self._signature(params)
        subst = {p.name: self.em.ParameterExp(p) for p in up_params}
        return up_params, subst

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
        params, subst = self._params_subst((*chron.params, *chron.variables))
        spec = _ActionSpec(
            self._up("action", chron.name), chron, "action", len(chron.params), params, chron.span
        )
        timing = self._action_timing
        self._duration(spec, chron, context, subst)
        for condition in chron.conditions:
            self._condition_into(spec, condition, context, subst, timing)
        for effect in chron.effects:
            self._effect_into(spec, effect, context, subst, timing)
        self._emit_action(spec, user_name=chron.name)

    def _duration(
        self, spec: _ActionSpec, chron: Chronicle, context: Context, subst: Subst
    ) -> None:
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
            for lock in self._locks_for(node):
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
                return op, self._number(-diff.constant)
            if diff.terms == {END_ANCHOR: -1, START_ANCHOR: 1}:
                return mirror, self._number(diff.constant)
            return None
        if mentions_time(right, context):
            return None
        return op, self.exprs.value(right, context, subst)

    def _number(self, value: Fraction) -> FNode:
        if value.denominator == 1:
            return self.em.Int(int(value))
        return self.em.Real(value)

    def _condition_into(
        self,
        spec: _ActionSpec,
        condition: Condition,
        context: Context,
        subst: Subst,
        timing: Callable[[TimePoint, Span | None], Timing],
    ) -> None:
        start, end = self._interval_points(condition.interval, context)
        when = self._time_of(condition.interval, start, end, timing, condition.span)
        node = self.exprs.value(condition.expr, context, subst)
        spec.conditions.append((when, node))
        for lock in self._locks_for(node):
            spec.conditions.append((when, lock))

    def _time_of(
        self,
        interval: Interval,
        start: TimePoint,
        end: TimePoint,
        timing: Callable[[TimePoint, Span | None], Timing],
        span: Span | None,
    ) -> TimeSpec:
        point = start == end
        if point and (interval.left_open or interval.right_open):
            raise Refused(
                interval.span or span, "an open interval around a single instant is empty"
            )
        lo = timing(start, interval.span or span)
        hi = lo if point else timing(end, interval.span or span)
        return self._time_spec(lo, hi, interval, point)

    def _effect_into(
        self,
        spec: _ActionSpec,
        effect: Effect,
        context: Context,
        subst: Subst,
        timing: Callable[[TimePoint, Span | None], Timing],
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
        spec: _ActionSpec,
        effect: Effect,
        context: Context,
        subst: Subst,
        timing: Callable[[TimePoint, Span | None], Timing],
    ) -> None:
        span = effect.span
        start, end = self._interval_points(effect.interval, context)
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
            cs, ce = self._interval_points(cond.interval, context)
            cond_time = self._time_of(cond.interval, cs, ce, timing, cond.span)
            node = self.exprs.value(cond.expr, context, subst)
            when.append((cond_time, node))
            # the guard is read in every variant (held or negated): its locks always apply
            spec.conditions.extend((cond_time, lock) for lock in self._locks_for(node))
        first = effect.when[0] if effect.when else None
        where = (first.interval.span or first.span) if first is not None else None
        group = spec.group(tuple(when), where or span)
        kind: EffectKind = {":=": "assign", ":+=": "increase", ":-=": "decrease"}[effect.op]  # type: ignore[assignment]
        t_start = timing(start, effect.interval.span or span)
        lock = self._lock_of_target(target)
        # reads in the target's arguments and in the value happen when the value is written
        t_end = t_start if start == end else timing(end, effect.interval.span or span)
        for read_lock in self._locks_for(value) + [
            lk for a in target.args for lk in self._locks_for(a)
        ]:
            guards.append((t_end, read_lock))
        if start == end:
            if lock is not None:
                guards.append((t_start, self.em.Not(lock)))
            group.effects.append(_Eff(t_start, kind, target, value))
        else:
            assert lock is not None  # created by the transition phase
            guards.append((t_start, self.em.Not(lock)))
            group.effects.append(_Eff(t_start, "assign", lock, self.em.TRUE()))
            group.effects.append(_Eff(t_end, kind, target, value))
            group.effects.append(_Eff(t_end, "assign", lock, self.em.FALSE()))
        group.guards.extend(guards)

    def _emit_action(self, spec: _ActionSpec, user_name: str | None = None) -> _Callable:
        """Create the UP action(s) of a spec; conditional effects are split into variants
        (wrapped in a task of the action's name when the problem is hierarchical)."""
        conditional = [g for g in spec.groups if g.when]
        always = [g for g in spec.groups if not g.when]
        if not conditional:
            action = self._make_action(spec.base, spec, always, [])
            self._record_action(action, spec, "action" if spec.role == "action" else spec.role)
            result = _Callable(action, len(spec.params))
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
            self.encodings.append(
                f"'{spec.chronicle.name}': conditional effects split into {len(variants)} variants"
            )
            if self.hierarchical:
                result = self._wrap_variants(spec, variants)
            else:
                result = _Callable(variants[0], len(spec.params))
        if user_name is not None:
            self.callables.setdefault(user_name, result)
        return result

    def _negated_guard(self, group: _Group) -> tuple[TimeSpec, FNode]:
        times = {t for t, _ in group.when}
        if len(times) != 1 or isinstance(next(iter(times)), upm.TimeInterval):
            raise Refused(
                group.span,
                "a conditional effect whose 'when' condition spans an interval (or several "
                "instants) cannot be split into variants",
                "guard it with a condition at one instant, e.g. 'when [start] c { ... }'",
            )
        (when,) = times
        return when, self.em.Not(self.em.And(*[c for _, c in group.when]))

    def _make_action(
        self,
        name: str,
        spec: _ActionSpec,
        groups: Sequence[_Group],
        extra: Sequence[tuple[TimeSpec, FNode]],
    ) -> upm.DurativeAction:
        params = OrderedDict((p.name, p.type) for p in spec.params)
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

    def _record_action(
        self, action: upm.DurativeAction, spec: _ActionSpec, role: ActionRole
    ) -> None:
        self.reverse.actions[action.name] = ActionOrigin(
            action.name, spec.chronicle, role, spec.arity, spec.label
        )

    def _wrap_variants(
        self, spec: _ActionSpec, variants: Sequence[upm.DurativeAction]
    ) -> _Callable:
        """A task named after the action, with one method per variant (start/end aligned)."""
        assert isinstance(self.problem, HierarchicalProblem)
        task = Task(spec.base, list(spec.params), self.env)  # the base name is reserved
        self.problem.add_task(task)
        self.reverse.tasks[task.name] = spec.chronicle.name
        for variant in variants:
            method = Method(self.names.fresh(f"{variant.name}_m"), list(spec.params), self.env)
            method.set_task(task, *method.parameters)
            sub = method.add_subtask(
                UPSubtask(variant, *method.parameters, ident="variant", _env=self.env)
            )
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
        return _Callable(task, len(spec.params))

    # -- phase: methods ----------------------------------------------------------------------

    def _methods(self) -> None:
        seen: set[str] = set()
        for chron in self.model.domain.methods:
            if chron.name in seen:
                continue
            seen.add(chron.name)
            self._guard(f"method '{chron.name}'", chron.span, self._method, chron)

    def _method(self, chron: Chronicle) -> None:
        assert isinstance(self.problem, HierarchicalProblem)
        context = self.table.context(chron)
        if chron.task is None or chron.task.name not in self.tasks:
            name = chron.task.name if chron.task else "?"
            raise Refused(
                (chron.task.span if chron.task else None) or chron.span,
                f"method '{chron.name}' refines the unknown task '{name}'",
            )
        params, subst = self._params_subst((*chron.params, *chron.variables))
        method = Method(self._up("method", chron.name), params, self.env)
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
        self.problem.add_method(method)
        self.reverse.methods[method.name] = MethodOrigin(
            method.name, chron, "method", len(chron.params)
        )

    # -- phase: initial chronicle ----------------------------------------------------------------

    def _initial(self) -> None:
        init = self.model.problem.init
        context = self.table.context(init)
        for effect in init.effects:
            self._guard("an initial effect", effect.span, self._initial_effect, effect, context)
        self.reverse.initial_labels = tuple(s.label for s in init.subtasks if s.label)
        if self.hierarchical:
            network = _Network(self, init, context, None, initial=True)
            self._guard("the initial task network", init.span, network.build)
        else:
            self._guard("the problem", init.span, self._flat_initial, init, context)

    def _initial_effect(self, effect: Effect, context: Context) -> None:
        """``[start] f := v`` is an initial value; ``[t] f := v`` a timed initial effect."""
        start, end = self._interval_points(effect.interval, context)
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
        sv = self._state_var(effect.target)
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
        sv = self._state_var(effect.target)
        if self.table.is_constant(sv.name):
            raise Refused(
                effect.target.span or effect.span,
                f"the constant '{sv.name}' changes after the start",
                "only fluents change over time; declare it 'fluent'",
            )

        def timing(point: TimePoint, span: Span | None) -> Timing:
            return Timing(point.delay, Timepoint(TimepointKind.GLOBAL_START))

        spec = _ActionSpec("initial", self.model.problem.init, "check", 0, [], effect.span)
        self._effect_into(spec, effect, context, {}, timing)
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

    def _goal(self, condition: Condition, context: Context, markers: dict[str, str]) -> bool:
        """A condition of the initial chronicle at absolute times / its end: a (timed) goal.
        False when it is relative to a subtask (the task network checks it)."""
        start, end = self._interval_points(condition.interval, context)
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
        nodes = [node, *self._locks_for(node)]

        def timing(point: TimePoint, span: Span | None) -> Timing:
            return self._network_timing(point, span, markers, initial=True)

        if start == end == TimePoint(END_ANCHOR):
            for n in nodes:
                self.problem.add_goal(n)
            return True
        when = self._time_of(condition.interval, start, end, timing, condition.span)
        for n in nodes:
            self.problem.add_timed_goal(when, n)
        return True

    def _flat_initial(self, init: Chronicle, context: Context) -> None:
        for tp in init.timepoints:
            raise Refused(tp.span, f"the timepoint '{tp.name}' in a problem without tasks")
        for var in init.variables:
            raise Refused(var.span, f"the variable '{var.name}' in a problem without tasks")
        for condition in init.conditions:
            self._guard("a goal", condition.span, self._flat_goal, condition, context)
        for constraint in init.constraints:
            self._guard(
                "a constraint",
                constraint.span,
                self._flat_constraint,
                constraint,
                context,
            )

    def _flat_goal(self, condition: Condition, context: Context) -> None:
        if not self._goal(condition, context, {}):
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

    # -- phase: metric -----------------------------------------------------------------------------

    def _metric(self) -> None:
        self.problem.add_quality_metric(MinimizeMakespan(self.env))

    # -- helpers used by networks ----------------------------------------------------------

    def marker_action(self) -> upm.DurativeAction:
        """The zero-duration action that stands for a named timepoint."""
        if self._marker is None:
            action = upm.DurativeAction(self.names.fresh("timepoint"), OrderedDict(), self.env)
            action.set_fixed_duration(0)
            self.problem.add_action(action)
            self._marker = action
        return self._marker

    def callable_of(self, sub: Subtask) -> _Callable:
        found = self.callables.get(sub.task)
        if found is None:
            raise Refused(
                sub.span, f"the subtask '{sub.label}' names the unknown task '{sub.task}'"
            )
        return found


# ------------------------------------------------------------------------ task networks


class _Network:
    """The task network of a method or of the initial chronicle.

    Subtasks, constraints and method preconditions map directly; conditions and effects UP
    cannot attach to a method (anything but a ``[start]`` condition) become *check* actions:
    extra subtasks whose start and end are pinned to the interval by constraints, carrying
    the conditions over their own ``[start, end]`` (docs/model.md). Named timepoints become
    zero-duration *marker* subtasks.
    """

    def __init__(
        self,
        conv: Converter,
        chron: Chronicle,
        context: Context,
        method: Method | None,
        *,
        initial: bool,
    ) -> None:
        self.conv = conv
        self.em = conv.em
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
        problem = self.conv.problem
        assert isinstance(problem, HierarchicalProblem)
        return problem.task_network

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
        param = upm.Parameter(name, up_type, self.conv.env)
        self.method._parameters[name] = param  # UP has no add_parameter on methods
        self.subst[name] = self.em.ParameterExp(param)
        return param

    def equal(self, param: upm.Parameter, value: FNode, span: Span | None) -> None:
        """``param == value``: a constraint, or a precondition when ``value`` reads a constant."""
        node = self.em.Equals(self.em.ParameterExp(param), value)
        self._static_requirement(node, span)

    def _static_requirement(self, node: FNode, span: Span | None) -> None:
        """A requirement over parameters and constants only (the same at every instant)."""
        reads = self.conv.exprs.fluent_reads(node)
        if any(r.fluent().name not in self.conv.static for r in reads):
            raise Refused(
                span,
                "a value computed from a fluent here has no time",
                "bind a variable with a timed condition, e.g. 'variable Location l; "
                "[start] loc(o) == l;' and use 'l'",
            )
        if not reads:
            self.network.add_constraint(node)
        elif self.method is not None:
            self.method.add_precondition(node)
        else:
            problem = self.conv.problem
            problem.add_timed_goal(Timing(0, Timepoint(TimepointKind.GLOBAL_START)), node)

    def timing(self, point: TimePoint, span: Span | None) -> Timing:
        return self.conv._network_timing(point, span, self.markers, self.initial)

    # -- build -----------------------------------------------------------------

    def build(self) -> None:
        conv, chron = self.conv, self.chron
        if self.initial:
            for var in chron.variables:
                up_type = conv.exprs.up_type(var.type, var.span)
                variable = self.network.add_variable(var.name, up_type)
                self.subst[var.name] = self.em.ParameterExp(variable)
        for tp in chron.timepoints:
            ident = self.idents.fresh(tp.name)
            self.markers[tp.name] = ident
            marker = conv.marker_action()
            conv.reverse.actions.setdefault(
                marker.name, ActionOrigin(marker.name, chron, "marker", 0, None)
            )
            self.network.add_subtask(UPSubtask(marker, ident=ident, _env=conv.env))
            conv.encodings.append(
                f"'{chron.name}': the timepoint '{tp.name}' is a zero-duration marker subtask"
            )
        subtasks = self._subtasks()
        for constraint in chron.constraints:
            conv._guard("a constraint", constraint.span, self._constraint, constraint)
        self._conditions_and_effects(subtasks)

    def _subtasks(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        conv = self.conv
        for index, sub in enumerate(self.chron.subtasks):
            label = sub.label or self.idents.fresh(f"t{index + 1}")
            if label in out:
                raise Refused(sub.span, f"two subtasks are labelled '{label}'")

            def make(s: Subtask = sub, label: str = label) -> None:
                target = conv.callable_of(s)
                if len(s.args) != target.arity:
                    raise Refused(
                        s.span,
                        f"'{s.task}' takes {target.arity} argument(s), got {len(s.args)}",
                    )
                args = [self._argument(a, s) for a in s.args]
                out[label] = self.network.add_subtask(
                    UPSubtask(target.target, *args, ident=label, _env=conv.env)
                )

            conv._guard(f"the subtask '{label}'", sub.span, make)
        return out

    def _argument(self, arg: Expr, sub: Subtask) -> FNode:
        node = self.conv.exprs.value(arg, self.context, self.subst)
        if not self.conv.exprs.fluent_reads(node):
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
            node = self.conv.exprs.value(expr, self.context, self.subst, time=self.timing)
            self.network.add_constraint(node)
            return
        node = self.conv.exprs.value(expr, self.context, self.subst)
        self._static_requirement(node, constraint.span)

    # -- conditions and effects -----------------------------------------------------

    def _conditions_and_effects(self, subtasks: dict[str, Any]) -> None:
        conv, chron, context = self.conv, self.chron, self.context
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
                if self.initial and conv._goal(c, context, self.markers):
                    return
                start, end = conv._interval_points(c.interval, context)
                node = conv.exprs.value(c.expr, context, self.subst)
                static = not conv.exprs.reads_dynamic(node, conv.static)
                at_start = start == end == TimePoint(START_ANCHOR)
                if self.method is not None and (at_start or static or instantaneous):
                    for n in [node, *conv._locks_for(node)]:
                        self.method.add_precondition(n)
                    return
                checks.setdefault((start, end), []).append(c)

            conv._guard("a condition", condition.span, place)
        for effect in chron.effects:

            def place_effect(e: Effect = effect) -> None:
                start, end = conv._interval_points(e.interval, context)
                if self.initial:
                    global_anchors = (ORIGIN, START_ANCHOR, END_ANCHOR)
                    if start.anchor in global_anchors and end.anchor in global_anchors:
                        return  # an initial value or a timed effect (done before)
                checks.setdefault((start, end), []).append(e)

            conv._guard("an effect", effect.span, place_effect)
        for (start, end), items in checks.items():
            conv._guard("a check", items[0].span, self._check, start, end, items)

    def _at_bounds(self, condition: Condition) -> bool:
        try:
            start, end = self.conv._interval_points(condition.interval, self.context)
        except Refused:
            return False
        return {start, end} <= {TimePoint(START_ANCHOR), TimePoint(END_ANCHOR)}

    def _check(self, start: TimePoint, end: TimePoint, items: list[Condition | Effect]) -> None:
        """One check action spanning [start, end], pinned there by constraints."""
        conv = self.conv
        if self.method is not None:
            params = list(self.method.parameters)
        else:
            params = [upm.Parameter(v.name, v.type, conv.env) for v in self.network.variables]
        subst = {p.name: self.em.ParameterExp(p) for p in params}
        point = start == end
        name = conv.names.fresh(f"{self.chron.name}_check")
        spec = _ActionSpec(name, self.chron, "check", len(params), params, items[0].span)
        same_anchor = start.anchor == end.anchor and end.delay >= start.delay
        if point or same_anchor:
            spec.duration = ("fixed", conv._number(end.delay - start.delay), None)
        else:
            spec.duration = ("closed", self.em.Int(0), self.em.Int(AUX_MAX_DURATION))
        local_start = TimePoint(START_ANCHOR)
        local_end = TimePoint(START_ANCHOR) if point else TimePoint(END_ANCHOR)

        def local(tp: TimePoint, span: Span | None) -> Timing:
            return conv._action_timing(tp, span)

        for item in items:
            rebased = _rebase(item, local_start, local_end)
            if isinstance(item, Condition):
                assert isinstance(rebased, Condition)
                node = conv.exprs.value(item.expr, self.context, subst)
                when = conv._time_of(rebased.interval, local_start, local_end, local, item.span)
                spec.conditions.append((when, node))
                for lock in conv._locks_for(node):
                    spec.conditions.append((when, lock))
            else:
                assert isinstance(rebased, Effect)
                conv._effect_into(spec, rebased, self.context, subst, local)
        callable_ = conv._emit_action(spec)
        ident = self.idents.fresh("check")
        args = [self.em.ParameterExp(p) for p in params]
        sub = self.network.add_subtask(
            UPSubtask(callable_.target, *args, ident=ident, _env=conv.env)
        )
        span = items[0].span
        self.network.add_constraint(self.em.Equals(Timing(0, sub.start), self.timing(start, span)))
        if not (point or same_anchor):
            self.network.add_constraint(self.em.Equals(Timing(0, sub.end), self.timing(end, span)))
        conv.encodings.append(
            f"'{self.chron.name}': {len(items)} condition(s)/effect(s) over [{start}, {end}] "
            f"checked by the action '{name}'"
        )


def _rebase(item: Condition | Effect, start: TimePoint, end: TimePoint) -> Condition | Effect:
    """The item with its interval replaced by the check action's own [start, end]."""
    from dataclasses import replace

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


def _conjuncts(expr: Expr) -> list[Expr]:
    if isinstance(expr, Op) and expr.op == "and":
        return [*_conjuncts(expr.args[0]), *_conjuncts(expr.args[1])]
    return [expr]


def _is_duration(expr: Expr, context: Context) -> bool:
    if not isinstance(expr, Ref) or expr.args:
        return False
    symbol = context.resolve(expr)
    return symbol is not None and symbol.kind == "duration"


def convert(model: Model, *, env: Environment | None = None) -> Conversion:
    """Convert ``model`` (raises HanmlError listing every refused construct)."""
    return Converter(model, env=env).convert()


__all__ = [
    "AUX_MAX_DURATION",
    "Conversion",
    "Converter",
    "convert",
]
