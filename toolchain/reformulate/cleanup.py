"""Cheap sound clean-ups: what no decomposition can use, conditions that always hold, and
method parameters that only one object can take.

* ``unreachable``: in a hierarchical model only actions reached by decomposing the initial
  task network may be planned; a method whose parameters no object fits, or with a static
  condition that no value of its parameters satisfies, never applies; tasks, methods and
  actions that only such methods reach are removed. Plans are unchanged.
* ``static-conditions``: a condition or untimed constraint that reads only facts nothing
  changes (constants, fluents no action or method writes) and holds for every value of the
  parameters it names is removed: it never rules anything out. Plans are unchanged.
* ``ground-static``: a parameter of a method that is not one of its task's arguments and
  that exactly one value satisfies (its type has one object and its static conditions
  allow it) is replaced by that value. Plans map back by giving the method that argument.

With a domain alone (no problem) only what holds for any problem is removed: methods that
no decomposition reaches; no grounding, no evaluation of facts.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace

from toolchain.chronicles.model import (
    Chronicle,
    Condition,
    Constraint,
    Expr,
    Model,
    Param,
    Ref,
    at,
)
from toolchain.chronicles.operators import Value
from toolchain.chronicles.printer import print_expr
from toolchain.chronicles.scope import Unenumerable
from toolchain.chronicles.walk import substitute
from toolchain.plan import DecompositionNode, Plan
from toolchain.reformulate.analysis import Analysis, free_names
from toolchain.reformulate.core import Decision, Outcome, map_nodes, with_domain
from toolchain.validate.semantics import EvalError

UNREACHABLE = "unreachable"
STATIC = "static-conditions"
GROUND = "ground-static"

MAX_GROUNDINGS = 20_000
"""The most bindings a static condition is evaluated over."""


def _statics(chronicle: Chronicle, analysis: Analysis) -> Iterator[tuple[str, Expr]]:
    """Static conditions and untimed static constraints (kind, expression)."""
    context = analysis.table.context(chronicle)
    for condition in chronicle.conditions:
        if analysis.is_static(condition.expr, context):
            yield "condition", condition.expr
    for constraint in chronicle.constraints:
        if analysis.is_static(constraint.expr, context):
            yield "constraint", constraint.expr


def _truth(expr: Expr, chronicle: Chronicle, analysis: Analysis) -> bool | None:
    """True (False) when ``expr`` holds (fails) for every binding of the parameters it
    names; None when it depends on them or cannot be evaluated."""
    params = [p for p in (*chronicle.params, *chronicle.variables)]
    named = free_names(expr, [p.name for p in params])
    used = [p for p in params if p.name in named]
    seen: set[bool] = set()
    try:
        for binding in analysis.table.groundings(used, limit=MAX_GROUNDINGS):
            value = analysis.evaluate(expr, chronicle, binding)
            if not isinstance(value, bool):
                return None
            seen.add(value)
            if len(seen) > 1:
                return None
    except (Unenumerable, EvalError):
        return None
    if not seen:
        return False  # no binding at all: it never holds
    return seen.pop()


# -------------------------------------------------------------------- unreachable


def unreachable(model: Model) -> Outcome:
    analysis = Analysis(model)
    if not analysis.hierarchical:
        reason = "the model has no tasks: every action may be planned"
        return Outcome(model, (Decision(UNREACHABLE, "the model", False, reason),))
    world = not model.problem.is_empty
    dead: dict[str, str] = {}
    for method in model.domain.methods:
        if not analysis.instantiable(method):
            dead[method.name] = "no object fits one of its parameters"
            continue
        if not world:
            continue
        for kind, expr in _statics(method, analysis):
            if _truth(expr, method, analysis) is False:
                dead[method.name] = f"its {kind} {print_expr(expr)} never holds"
                break
    domain = model.domain
    alive = [m for m in domain.methods if m.name not in dead]
    pruned = with_domain(model, methods=tuple(alive))
    reach = Analysis(pruned)
    if model.problem.init.subtasks or model.problem.is_empty:
        reachable = reach.reachable if model.problem.init.subtasks else None
    else:
        reachable = None
    decisions: list[Decision] = []
    for method in domain.methods:
        if method.name in dead:
            decisions.append(
                Decision(UNREACHABLE, f"method {method.name}", True, dead[method.name], method.span)
            )
    if reachable is None:  # a domain alone: only the dead methods go
        if not dead:
            decisions.append(
                Decision(
                    UNREACHABLE,
                    "the domain",
                    False,
                    "without a problem every task may be asked for",
                )
            )
            return Outcome(model, tuple(decisions))
        return Outcome(pruned, tuple(decisions))
    methods = tuple(m for m in alive if m.name in reachable)
    tasks = tuple(t for t in domain.tasks if t.name in reachable)
    actions = tuple(a for a in domain.actions if a.name in reachable)
    for method in alive:
        if method.name not in reachable:
            decisions.append(
                Decision(
                    UNREACHABLE,
                    f"method {method.name}",
                    True,
                    "no decomposition reaches it",
                    method.span,
                )
            )
    for task in domain.tasks:
        if task.name not in reachable:
            decisions.append(
                Decision(
                    UNREACHABLE, f"task {task.name}", True, "no decomposition reaches it", task.span
                )
            )
    for action in domain.actions:
        if action.name not in reachable:
            decisions.append(
                Decision(
                    UNREACHABLE,
                    f"action {action.name}",
                    True,
                    "no decomposition reaches it",
                    action.span,
                )
            )
    if not decisions:
        decisions.append(Decision(UNREACHABLE, "the model", False, "everything is reachable"))
    out = with_domain(model, methods=methods, tasks=tasks, actions=actions)
    return Outcome(out, tuple(decisions))


# ------------------------------------------------------------- static conditions


def static_conditions(model: Model) -> Outcome:
    if model.problem.is_empty:
        reason = "whether a fact always holds depends on the problem: give it too"
        return Outcome(model, (Decision(STATIC, "the model", False, reason),))
    analysis = Analysis(model)
    decisions: list[Decision] = []
    changed: dict[str, Chronicle] = {}
    for chronicle in (*model.domain.actions, *model.domain.methods):
        drop: list[Expr] = []
        for kind, expr in _statics(chronicle, analysis):
            if _truth(expr, chronicle, analysis) is True:
                drop.append(expr)
                decisions.append(
                    Decision(
                        STATIC,
                        f"{chronicle.kind} {chronicle.name}",
                        True,
                        f"its {kind} {print_expr(expr)} holds for every value",
                        chronicle.span,
                    )
                )
        if drop:
            gone = {id(e) for e in drop}
            changed[chronicle.name] = replace(
                chronicle,
                conditions=tuple(c for c in chronicle.conditions if id(c.expr) not in gone),
                constraints=tuple(c for c in chronicle.constraints if id(c.expr) not in gone),
            )
    if not changed:
        return Outcome(
            model, (Decision(STATIC, "the model", False, "no static condition always holds"),)
        )
    domain = model.domain
    out = with_domain(
        model,
        actions=tuple(changed.get(a.name, a) for a in domain.actions),
        methods=tuple(changed.get(m.name, m) for m in domain.methods),
    )
    return Outcome(out, tuple(decisions))


# ----------------------------------------------------------------- ground-static


@dataclass(frozen=True)
class GroundInverse:
    """Give back the grounded parameters to the methods' arguments."""

    grounded: dict[str, tuple[tuple[Param, ...], dict[str, str]]]
    """Method name → its original parameters and the values given to the grounded ones."""

    def apply(self, plan: Plan) -> Plan:
        def node(n: DecompositionNode) -> DecompositionNode:
            if n.method not in self.grounded:
                return n
            params, values = self.grounded[n.method]
            given = iter(n.method_arguments)
            args = tuple(values[p.name] if p.name in values else next(given, "") for p in params)
            return replace(n, method_arguments=args)

        return Plan(plan.actions, map_nodes(plan.decomposition, node))


def ground_static(model: Model) -> Outcome:
    if model.problem.is_empty:
        reason = "the objects are in the problem: give it too"
        return Outcome(model, (Decision(GROUND, "the model", False, reason),))
    analysis = Analysis(model)
    decisions: list[Decision] = []
    changed: dict[str, Chronicle] = {}
    grounded: dict[str, tuple[tuple[Param, ...], dict[str, str]]] = {}
    for method in model.domain.methods:
        if method.task is None or method.variables:
            continue
        on_task = {a.name for a in method.task.args if isinstance(a, Ref) and not a.args}
        values: dict[str, str] = {}
        for param in method.params:
            if param.name in on_task:
                continue
            value = _only_value(method, param, analysis)
            if value is not None:
                values[param.name] = value
        if not values:
            continue
        mapping: dict[str, Expr] = {name: Ref(v) for name, v in values.items()}
        context_free = tuple(p for p in method.params if p.name not in values)
        conditions = tuple(replace(c, expr=substitute(c.expr, mapping)) for c in method.conditions)
        constraints = tuple(
            replace(c, expr=substitute(c.expr, mapping)) for c in method.constraints
        )
        subtasks = tuple(
            replace(s, args=tuple(substitute(a, mapping) for a in s.args)) for s in method.subtasks
        )
        new = replace(method, params=context_free, subtasks=subtasks)
        new = replace(
            new,
            conditions=_drop_true(conditions, new, analysis),
            constraints=_drop_true_constraints(constraints, new, analysis),
        )
        changed[method.name] = new
        grounded[method.name] = (method.params, values)
        given = ", ".join(f"{k} = {v}" for k, v in values.items())
        decisions.append(
            Decision(
                GROUND, f"method {method.name}", True, f"only one value fits: {given}", method.span
            )
        )
    if not changed:
        return Outcome(
            model, (Decision(GROUND, "the model", False, "no method parameter has a single value"),)
        )
    out = with_domain(model, methods=tuple(changed.get(m.name, m) for m in model.domain.methods))
    return Outcome(out, tuple(decisions), (GroundInverse(grounded),))


def _only_value(method: Chronicle, param: Param, analysis: Analysis) -> str | None:
    """The one object ``param`` can take, given the static conditions on it alone."""
    values = analysis.table.values_of(param.type)
    if values is None or not all(isinstance(v, str) for v in values):
        return None
    names = [p.name for p in method.params]
    alone = [e for _, e in _statics(method, analysis) if free_names(e, names) == {param.name}]
    fits: list[Value] = []
    for value in values:
        try:
            if all(analysis.evaluate(e, method, {param.name: value}) is True for e in alone):
                fits.append(value)
        except EvalError:
            return None
    if len(fits) != 1 or not isinstance(fits[0], str):
        return None
    return fits[0]


def _drop_true(
    conditions: tuple[Condition, ...], method: Chronicle, analysis: Analysis
) -> tuple[Condition, ...]:
    context = analysis.table.context(method)
    out = []
    for condition in conditions:
        names = [p.name for p in method.params]
        if not free_names(condition.expr, names) and analysis.is_static(condition.expr, context):
            try:
                if analysis.evaluate(condition.expr, method, {}) is True:
                    continue
            except EvalError:
                pass
        out.append(condition)
    return tuple(out)


def _drop_true_constraints(
    constraints: tuple[Constraint, ...], method: Chronicle, analysis: Analysis
) -> tuple[Constraint, ...]:
    kept = _drop_true(
        tuple(Condition(at(Ref("start")), c.expr) for c in constraints), method, analysis
    )
    exprs = {id(c.expr) for c in kept}
    return tuple(c for c in constraints if id(c.expr) in exprs)
