"""Lowering a chronicle model to the HDDL form: the definitions, task networks and files.

An action is an ``:action`` when its conditions are all at ``[start]``, its effects all at
``[end]`` and nothing constrains its duration; otherwise a ``:durative-action``. A method
is a ``:method`` when its conditions are at ``[start]`` and its constraints are orderings
``end(a) < start(b)`` or untimed, otherwise a ``:durative-method``. Constants (static
state variables) are predicates and functions like the fluents; their values and the
fluents' defaults become ``:init`` facts, grounded over the objects where a default
must be spelled out. What HDDL cannot say raises
:class:`~toolchain.diagnostics.NotExpressible`.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import replace

from toolchain.chronicles import model as m
from toolchain.chronicles.scope import Context
from toolchain.chronicles.temporal import instantaneous
from toolchain.chronicles.walk import mentions, substitute
from toolchain.hddl.add_wins import unguarded
from toolchain.hddl.form import (
    Action,
    DomainForm,
    Function,
    Htn,
    Method,
    Network,
    ProblemForm,
    SExp,
    TypedNames,
)
from toolchain.hddl.lower_formulas import (
    AT_END,
    AT_START,
    DURATION,
    OPS,
    TIME,
    TIMEPOINTS,
    FormulaLowering,
    interval_text,
    refuse,
    show_expr,
)
from toolchain.hddl.names import generated_label

__all__ = ["Lowering"]


def _is_ordering(expr: m.Expr) -> bool:
    """A comparison between timepoints of subtasks (``end(a) < start(b)``)."""
    if not isinstance(expr, m.Op) or expr.op not in OPS:
        return False
    return all(_label_time(a) for a in expr.args)


def _label_time(expr: m.Expr) -> bool:
    if isinstance(expr, m.Lit):
        return expr.kind != "bool"
    if isinstance(expr, m.Ref):
        return (
            expr.name in ("start", "end")
            and len(expr.args) == 1
            and isinstance(expr.args[0], m.Ref)
            and not expr.args[0].args
        )
    if isinstance(expr, m.Op) and expr.op in ("+", "-", "neg"):
        return all(_label_time(a) for a in expr.args)
    return False


def _before(expr: m.Expr) -> tuple[str, str] | None:
    """``end(a) < start(b)`` as ``(a, b)``."""
    if not isinstance(expr, m.Op) or expr.op != "<":
        return None
    first, second = expr.args
    if (
        isinstance(first, m.Ref)
        and isinstance(second, m.Ref)
        and (first.name, second.name) == ("end", "start")
        and len(first.args) == len(second.args) == 1
    ):
        a, b = first.args[0], second.args[0]
        if isinstance(a, m.Ref) and isinstance(b, m.Ref) and not a.args and not b.args:
            return a.name, b.name
    return None


def split_constraints(
    constraints: Sequence[m.Constraint], context: Context
) -> tuple[list[m.Constraint], list[m.Constraint], list[m.Constraint]]:
    """Leading duration constraints, then the orderings that follow, then the rest."""
    items = list(constraints)
    durations: list[m.Constraint] = []
    while items and mentions(items[0].expr, context, DURATION):
        durations.append(items.pop(0))
    orderings: list[m.Constraint] = []
    while items and _is_ordering(items[0].expr):
        orderings.append(items.pop(0))
    return durations, orderings, items


class Lowering(FormulaLowering):
    """One model's domain and problem as the HDDL form."""

    # -- definitions ---------------------------------------------------------------

    def chronicle_context(self, chronicle: m.Chronicle, what: str) -> Context:
        if chronicle.variables and chronicle.kind != "initial":
            raise refuse(
                f"{what}: local variables ({', '.join(v.name for v in chronicle.variables)}) "
                "have no HDDL form"
            )
        if chronicle.timepoints:
            raise refuse(f"{what}: named timepoints have no HDDL form")
        return self.table.context(chronicle)

    def action(self, action: m.Chronicle) -> Action:
        what = f"action '{action.name}'"
        context = self.chronicle_context(action, what)
        if action.subtasks:
            raise refuse(f"{what} has subtasks: HDDL actions have none")
        action = self.add_wins(action, what)
        name = self.names.name("action", action.name)
        params = self.params(action.params, what)
        if instantaneous(action, self.table):
            conditions = [self.gd(c.expr, context, what) for c in action.constraints]
            conditions += [self.gd(c.expr, context, what) for c in action.conditions]
            effects = self.effect_items(action, context, what, durative=False)
            return Action(name, params, False, (), tuple(conditions), tuple(effects))
        durations = [c for c in action.constraints if mentions(c.expr, context, DURATION)]
        duration = [self.gd(c.expr, context, what) for c in durations]
        conditions = []
        for constraint in action.constraints:
            if constraint in durations:
                continue
            if mentions(constraint.expr, context, TIMEPOINTS):
                raise refuse(
                    f"{what}: the constraint '{show_expr(constraint.expr)}' has no HDDL 2.1 form"
                )
            conditions.append(("at start", self.gd(constraint.expr, context, what)))
        for condition in action.conditions:
            conditions += self.timed_condition(condition, context, what)
        effects = self.effect_items(action, context, what, durative=True)
        return Action(name, params, True, tuple(duration), tuple(conditions), tuple(effects))

    def add_wins(self, action: m.Chronicle, what: str) -> m.Chronicle:
        """The action as HDDL says it (:mod:`.add_wins`): a delete guarded by "no add of
        the same atom" is written plain (HDDL's add wins); a delete that an add may hit
        without that guard is a conflict in the chronicle model, which HDDL would read as
        "the add wins": the action requires that it does not happen."""
        order = [p.name for p in action.params]

        def is_object(name: str) -> bool:  # a parameter hides an object of its name
            return name in self.object_names and name not in order

        effects, clashes = unguarded(action.effects, order, is_object)
        required: list[m.Constraint] = []
        for delete, found in clashes:
            if delete.when or not found or not all(t.static for t in found):
                raise refuse(
                    f"{what}: the effect '{show_expr(delete.target)} := false' meets an add of "
                    "the same atom, a conflict in the chronicle model that HDDL would read as "
                    "'the add wins'"
                )
            for term in found:
                expr = term.expr(delete.span)
                negated = (
                    m.Op("!=", expr.args, delete.span)
                    if isinstance(expr, m.Op) and expr.op == "=="
                    else m.Op("not", (expr,), delete.span)
                )
                required.append(m.Constraint(negated, delete.span))
        return replace(action, effects=effects, constraints=(*action.constraints, *required))

    def method(self, method: m.Chronicle) -> Method:
        what = f"method '{method.name}'"
        context = self.chronicle_context(method, what)
        if method.effects:
            raise refuse(f"{what} has effects: HDDL methods have none")
        durations, orderings, others = split_constraints(method.constraints, context)
        timed = (
            bool(durations)
            or any(c.interval != AT_START for c in method.conditions)
            or any(_before(c.expr) is None for c in orderings)
            or any(mentions(c.expr, context, TIME) for c in others)
        )
        name = self.names.name("method", method.name)
        params = self.params(method.params, what)
        if method.task is None:
            raise ValueError(f"{what} refines no task")
        task = method.task
        call = (
            self.names.name("task", task.name),
            *(self.term(a, context, what) for a in task.args),
        )
        duration: list[SExp] = []
        if timed:
            duration = [self.gd(c.expr, context, what) for c in durations]
            conditions = [
                t for c in method.conditions for t in self.timed_condition(c, context, what)
            ]
        else:
            conditions = [self.gd(c.expr, context, what) for c in method.conditions]
        network = self.network(method.subtasks, orderings, others, context, what)
        return Method(name, params, timed, tuple(duration), tuple(conditions), call, network)

    def network(
        self,
        subtasks: Sequence[m.Subtask],
        orderings: Sequence[m.Constraint],
        others: Sequence[m.Constraint],
        context: Context,
        what: str,
    ) -> Network:
        labels = [s.label or generated_label(i) for i, s in enumerate(subtasks)]
        pairs = [_before(c.expr) for c in orderings]
        ordered = len(subtasks) > 1 and pairs == list(itertools.pairwise(labels))
        # labels are left out only where nothing names them: `task0`, `task1`... in order,
        # and the network ordered by `:ordered-subtasks` or not ordered at all
        named = not ordered and (bool(orderings) or any(_is_ordering(c.expr) for c in others))
        implicit = not named and labels == [generated_label(i) for i in range(len(subtasks))]
        calls: list[tuple[str | None, SExp]] = []
        for subtask, label in zip(subtasks, labels, strict=True):
            call = (
                self.callable_name(subtask.task),
                *(self.term(a, context, what) for a in subtask.args),
            )
            calls.append((None if implicit else label, call))
        order: list[SExp] = []
        if not ordered:
            for constraint, pair in zip(orderings, pairs, strict=True):
                if pair is None:
                    order.append(self.timing(constraint, context, what))
                else:
                    order.append(("<", *pair))
        constraints: list[SExp] = []
        for constraint in others:
            if _is_ordering(constraint.expr):
                constraints.append(self.timing(constraint, context, what))
            elif mentions(constraint.expr, context, TIMEPOINTS):
                raise refuse(
                    f"{what}: the constraint '{show_expr(constraint.expr)}' has no HDDL 2.1 form"
                )
            else:
                constraints.append(self.gd(constraint.expr, context, what))
        return Network(tuple(calls), ordered, tuple(order), tuple(constraints))

    def timing(self, constraint: m.Constraint, context: Context, what: str) -> SExp:
        """A comparison of subtasks' timepoints: ``(<= (+ (end t1) 2) (start t2))``."""
        expr = constraint.expr
        assert isinstance(expr, m.Op)
        a, b = (self.fexp(x, context, what) for x in expr.args)
        return (OPS[expr.op], a, b)

    # -- the domain -------------------------------------------------------------------

    def domain(self, name: str) -> DomainForm:
        domain = self.model.domain
        types = tuple(
            (tuple(self.type_name(t.name) for t in group), self.type_name(parent or m.ROOT_TYPE))
            for parent, group in itertools.groupby(domain.types, key=lambda t: t.parent)
        )
        constants = self.objects(domain.objects)
        predicates = tuple(self.predicate(v) for v in self.state_vars if self.is_predicate(v))
        functions = tuple(self.function(v) for v in self.state_vars if not self.is_predicate(v))
        tasks = tuple(
            (self.names.name("task", t.name), self.params(t.params, f"task '{t.name}'"))
            for t in domain.tasks
        )
        actions = tuple(self.action(a) for a in domain.actions)
        methods = tuple(self.method(x) for x in domain.methods)
        return DomainForm(name, types, constants, predicates, functions, tasks, actions, methods)

    def objects(self, objects: Sequence[m.ObjectDecl]) -> tuple[TypedNames, ...]:
        return tuple(
            (tuple(self.object_name(o.name) for o in group), self.type_name(type_name))
            for type_name, group in itertools.groupby(objects, key=lambda o: o.type)
        )

    def predicate(self, var: m.StateVar) -> tuple[str, tuple[tuple[str, str], ...]]:
        params = list(var.params)
        if isinstance(var.type, m.ObjectType):
            taken = {p.name for p in params}
            candidates = itertools.chain(["value"], (f"value{i}" for i in itertools.count(2)))
            value = next(n for n in candidates if n not in taken)
            params.append(m.Param(value, var.type))
        return self.sv_name(var.name), self.params(params, f"'{var.name}'")

    def function(self, var: m.StateVar) -> Function:
        params = self.params(var.params, f"'{var.name}'")
        if isinstance(var.type, m.IntType | m.RealType):
            return Function(self.sv_name(var.name), params, "number")
        assert isinstance(var.type, m.ObjectType)
        return Function(self.sv_name(var.name), params, self.type_name(var.type.name))

    # -- the problem ------------------------------------------------------------------

    def problem(self, name: str, domain_name: str) -> ProblemForm:
        model, init = self.model, self.model.problem.init
        what = "the problem"
        context = self.table.context(init)
        if init.timepoints:
            raise refuse(f"{what}: named timepoints have no HDDL form")
        objects = self.objects(model.problem.objects)
        durations, orderings, others = split_constraints(init.constraints, context)
        if durations:
            raise refuse(f"{what}: a constraint on the duration of the problem has no HDDL form")
        htn = None
        if init.subtasks or init.variables or orderings or others:
            params = self.params(init.variables, what)
            htn = Htn(params, self.network(init.subtasks, orderings, others, context, what))
        facts = self.defaults(context) + self.values(context)
        for effect in init.effects:
            if effect.when:
                raise refuse(f"{what}: a conditional initial effect has no HDDL form")
            items = []
            for grounded in self.ground_forall(effect):
                items += self.effect(grounded, context, None, what, initial=True)
            point = effect.interval
            if point == AT_START:
                facts += items
            elif point.is_point and isinstance(point.start, m.Lit) and point.start.kind != "bool":
                time = self.fexp(point.start, context, what)
                facts += [("at", time, i) for i in items]
            else:
                raise refuse(
                    f"{what}: an initial effect over '{interval_text(point)}' has no HDDL form"
                )
        goals = []
        for condition in init.conditions:
            if condition.interval != AT_END:
                raise refuse(
                    f"{what}: the condition '{show_expr(condition.expr)}' over "
                    f"'{interval_text(condition.interval)}' has no HDDL form "
                    "(goals hold at the end)"
                )
            goals.append(self.gd(condition.expr, context, what))
        return ProblemForm(name, domain_name, objects, htn, tuple(facts), tuple(goals))

    def ground_forall(self, effect: m.Effect) -> list[m.Effect]:
        """An initial effect over ``forall`` variables, once per object they range over."""
        if not effect.forall:
            return [effect]
        out = []
        for args in self.groundings(m.StateVar("forall", effect.forall, m.BoolType())):
            mapping = {p.name: a for p, a in zip(effect.forall, args, strict=True)}
            target = substitute(effect.target, mapping)
            assert isinstance(target, m.Ref)
            value = substitute(effect.value, mapping)
            out.append(m.Effect(effect.interval, target, effect.op, value))
        return out

    def groundings(self, var: m.StateVar) -> list[tuple[m.Ref, ...]]:
        """Every tuple of objects ``var``'s parameters range over (HDDL grounds nothing
        else)."""
        for param in var.params:
            if not isinstance(param.type, m.ObjectType):
                raise refuse(
                    f"'{var.name}': a parameter of type {param.type} cannot be "
                    "grounded over objects"
                )
        names = [p.name for p in var.params]
        return [tuple(m.Ref(str(b[n])) for n in names) for b in self.table.groundings(var.params)]

    def defaults(self, context: Context) -> list[SExp]:
        """The default values HDDL's closed world does not give: every grounding the
        initial state does not set."""
        init = self.model.problem.init
        set_at_start = {
            (e.target.name, e.target.args)
            for e in init.effects
            if e.interval == AT_START and not e.forall
        }
        set_at_start |= {(a.target.name, a.target.args) for a in self.model.problem.values}
        out: list[SExp] = []
        for var in self.state_vars:
            default = var.default
            if default is None or (
                isinstance(default, m.Lit) and default.value is False and default.kind == "bool"
            ):
                continue
            for args in self.groundings(var):
                if (var.name, args) in set_at_start:
                    continue
                effect = m.Effect(AT_START, m.Ref(var.name, args), ":=", default)
                what = f"the default of '{var.name}'"
                out += self.effect(effect, context, None, what, initial=True)
        return out

    def values(self, context: Context) -> list[SExp]:
        out: list[SExp] = []
        for assignment in self.model.problem.values:
            target = assignment.target
            var = self.table.state_var(target.name)
            if var is None:
                raise ValueError(f"unknown constant '{target.name}'")
            targets = [target]
            if any(isinstance(a, m.Wildcard) for a in target.args):
                targets = [
                    m.Ref(target.name, g)
                    for g in self.groundings(var)
                    if all(
                        isinstance(a, m.Wildcard) or a == b
                        for a, b in zip(target.args, g, strict=False)
                    )
                ]
            for ref in targets:
                value = assignment.value
                if isinstance(var.type, m.BoolType) and value == m.Lit(False):
                    continue
                effect = m.Effect(AT_START, ref, ":=", value)
                what = f"the value of '{target.name}'"
                out += self.effect(effect, context, None, what, initial=True)
        return out
