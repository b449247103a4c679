"""The shared context of one conversion: the UP problem being built and what each room reads.

The converter's rooms (:mod:`~toolchain.convert.declarations`, :mod:`~toolchain.convert.actions`,
:mod:`~toolchain.convert.networks`) all write into one :class:`Lowering`: the
unified-planning problem, the names handed out, the reverse map, the refusals collected so
far and the encodings applied, and the UP objects made for the model's types, fluents,
objects and tasks. Its methods are what more than one room needs: running one element
under :meth:`Lowering.guard`, the transition locks a read needs, interval bounds as
timepoints, and UP timings.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import unified_planning.model as upm
from unified_planning.environment import Environment
from unified_planning.model import FNode
from unified_planning.model.htn import HierarchicalProblem, Task, TaskNetwork
from unified_planning.model.timing import Timing

from toolchain.chronicles.model import Chronicle, Expr, Interval, Lit, Model, Param, Ref, StateVar
from toolchain.chronicles.scope import Context, SymbolTable
from toolchain.chronicles.temporal import non_temporal
from toolchain.chronicles.timing import TimeError, TimePoint, timepoint
from toolchain.convert.expressions import Expressions
from toolchain.convert.names import Names
from toolchain.convert.refused import Refused
from toolchain.convert.reverse import ReverseMap
from toolchain.diagnostics import Diagnostic, Span

TimeSpec = Any  # a UP Timing or TimeInterval
TimingOf = Callable[[TimePoint, Span | None], Timing]
"""How a chronicle's timepoints become UP timings (an action's, a method's, the problem's)."""


@dataclass
class Target:
    """What a subtask may name once converted: a UP task or a UP action. ``arity`` counts
    the user's arguments; ``extra`` are the types of the converter's own trailing
    parameters (spare atoms: see :mod:`~toolchain.convert.actions`), which a subtask leaves
    to the planner."""

    target: Any  # Task | DurativeAction
    arity: int
    extra: tuple[upm.Type, ...] = ()


class Lowering:
    """One model being converted: the UP problem and the maps from the model's names."""

    def __init__(self, model: Model, env: Environment | None = None) -> None:
        self.model = model
        self.env = env or Environment()  # a fresh one: type names of two models never meet
        self.env.credits_stream = None
        self.em = self.env.expression_manager
        self.table = SymbolTable(model)
        domain, problem = model.domain, model.problem
        self.hierarchical = bool(domain.tasks or domain.methods or problem.init.subtasks)
        self.instantaneous = non_temporal(model, self.table)
        """An HDDL 1 model (:mod:`toolchain.chronicles.temporal`): instantaneous UP actions,
        untimed conditions, goals and effects, no metric of time."""
        self.problem: upm.Problem = (
            HierarchicalProblem("hanml", self.env)
            if self.hierarchical
            else upm.Problem("hanml", self.env)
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
        self.callables: dict[str, Target] = {}
        self._constants: dict[tuple[object, ...], FNode] = {}
        self.up_names: dict[tuple[str, str], str] = {}
        self._marker: upm.DurativeAction | None = None
        self.spare_positions: dict[str, int] = {}
        """State variable → the argument a guarded effect on it redirects to a spare atom."""
        self.spare_needed: set[str] = set()
        """The model types whose spare supertype ``spare_types`` makes."""
        self.spare_types: dict[str, upm.Type] = {}
        """Model type → its UP supertype that also holds the spare objects."""
        self.exprs = Expressions(self.env, self.table, self.user_types, self.fluents, self.objects)

    @property
    def hierarchical_problem(self) -> HierarchicalProblem:
        assert isinstance(self.problem, HierarchicalProblem)
        return self.problem

    # -- refusals and encodings ----------------------------------------------------

    def guard(self, span: Span | None, action: Callable[..., object], *args: Any) -> bool:
        """Run ``action(*args)`` for one element of the model; a refusal becomes a
        Diagnostic (False) and the conversion goes on with the next element. Any other
        exception is a bug and propagates."""
        try:
            action(*args)
        except Refused as refused:
            self.diagnostics.append(refused.at(span))
            return False
        except TimeError as err:
            self.diagnostics.append(Diagnostic(err.span or span, err.message, err.hint))
            return False
        return True

    def encoded(self, owner: str, what: str) -> None:
        """Say that something of ``owner`` (a chronicle, a state variable) is encoded."""
        self.encodings.append(f"'{owner}': {what}")

    def up(self, category: str, name: str) -> str:
        """The UP name given to a user's type, state variable, object, task..."""
        return self.up_names.get((category, name), name)

    # -- values and signatures ---------------------------------------------------------

    def signature(self, params: Sequence[Param]) -> list[upm.Parameter]:
        return [upm.Parameter(p.name, self.exprs.up_type(p.type, p.span), self.env) for p in params]

    def params_subst(self, params: Sequence[Param]) -> tuple[list[upm.Parameter], dict[str, FNode]]:
        up_params = self.signature(params)
        return up_params, {p.name: self.em.ParameterExp(p) for p in up_params}

    def constant_value(self, expr: Expr, span: Span | None) -> FNode:
        # a bare name or a literal means the same everywhere: converted once (a problem's
        # thousands of facts name the same few objects); a refusal is never remembered
        key = _plain_key(expr)
        known = self._constants.get(key) if key is not None else None
        if known is not None:
            return known
        node = self.exprs.value(expr, self.table.context(None), {})
        node = self.env.simplifier.simplify(node)
        if not (node.is_constant() or node.is_object_exp()):
            raise Refused(span, "a value given without a time must be a literal or an object")
        if key is not None:
            self._constants[key] = node
        return node

    def number(self, value: Fraction) -> FNode:
        if value.denominator == 1:
            return self.em.Int(int(value))
        return self.em.Real(value)

    def state_var(self, target: Ref) -> StateVar:
        sv = self.table.state_var(target.name)
        if sv is None or target.name not in self.fluents:
            raise Refused(target.span, f"unknown state variable '{target.name}'")
        return sv

    # -- transition locks ------------------------------------------------------------------

    def locks_for(self, node: FNode) -> list[FNode]:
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

    def lock_of_target(self, target: FNode) -> FNode | None:
        user = self.reverse.fluents.get(target.fluent().name)
        if user is None or user not in self.transition:
            return None
        return self.em.FluentExp(self.transition[user], list(target.args))

    # -- time --------------------------------------------------------------------------

    def interval_points(self, interval: Interval, context: Context) -> tuple[TimePoint, TimePoint]:
        try:
            return timepoint(interval.start, context), timepoint(interval.end, context)
        except TimeError as err:
            raise Refused(err.span or interval.span, err.message, err.hint) from err

    def time_of(
        self,
        interval: Interval,
        start: TimePoint,
        end: TimePoint,
        timing: TimingOf,
        span: Span | None,
    ) -> TimeSpec:
        """The UP timing (one instant) or time interval of ``[start, end]``."""
        point = start == end
        if point and (interval.left_open or interval.right_open):
            raise Refused(
                interval.span or span, "an open interval around a single instant is empty"
            )
        lo = timing(start, interval.span or span)
        if point:
            return lo
        hi = timing(end, interval.span or span)
        return upm.TimeInterval(lo, hi, interval.left_open, interval.right_open)

    # -- what task networks name -----------------------------------------------------------

    def marker_action(self) -> upm.DurativeAction:
        """The zero-duration action that stands for a named timepoint."""
        if self._marker is None:
            action = upm.DurativeAction(self.names.fresh("timepoint"), OrderedDict(), self.env)
            action.set_fixed_duration(0)
            self.problem.add_action(action)
            self._marker = action
        return self._marker

    def spare_object(self, type_name: str) -> upm.Object:
        """A new object of the spare supertype of ``type_name``: no parameter of the model
        ranges over it, so an atom that holds it is read by nothing."""
        obj = upm.Object(
            self.names.fresh(f"spare_{type_name}"), self.spare_types[type_name], self.env
        )
        self.problem.add_object(obj)
        return obj

    def callable_of(self, label: str | None, task: str, span: Span | None) -> Target:
        found = self.callables.get(task)
        if found is None:
            raise Refused(span, f"the subtask '{label}' names the unknown task '{task}'")
        return found

    def context(self, chronicle: Chronicle | None) -> Context:
        return self.table.context(chronicle)


class Room:
    """A part of the converter. It reads and writes one :class:`Lowering`, whose problem,
    maps and lists it holds under the same names (the same objects, never replaced)."""

    def __init__(self, state: Lowering) -> None:
        self.state = state
        self.model, self.env, self.em = state.model, state.env, state.em
        self.table, self.exprs, self.problem = state.table, state.exprs, state.problem
        self.names, self.reverse, self.hierarchical = state.names, state.reverse, state.hierarchical
        self.user_types, self.fluents, self.objects = state.user_types, state.fluents, state.objects
        self.static, self.transition = state.static, state.transition
        self.tasks, self.callables = state.tasks, state.callables


def _plain_key(expr: Expr) -> tuple[object, ...] | None:
    """What identifies a bare name or a literal (None for anything else)."""
    if isinstance(expr, Ref) and not expr.args:
        return ("name", expr.name)
    if isinstance(expr, Lit):
        return ("literal", expr.kind, expr.value)
    return None
