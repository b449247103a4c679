"""Recursion factoring: ``t → base | t_step`` with ``t_step = [t_once ; t]``, and the same
for a subtask that several methods of a task share at their start (the paper's
*Recursive Tasks*: "the actions can be grouped in a goto once task and the goto task can
be moved outside in order to be present only once").

The pattern, for a task ``t`` and a group of at least two of its methods ``m_i``:

* each ``m_i`` refines ``t`` with distinct parameters and has subtasks ``x_i`` plus one
  subtask ``c`` with the same shape in every ``m_i`` (the same task, each argument the
  same parameter of ``t``, a parameter of the method passed on, or the same constant);
* ``c`` is last (every ``x_i`` precedes it, all strictly or all not) or first (it
  precedes every ``x_i``); the recursive case is ``c = t`` last;
* nothing else relates ``c`` in time: no other constraint names it, nor the method's
  ``start``/``end`` (no ``duration <= 20``); no effects, no named timepoints.

The rewrite: one method ``t_step`` (or ``t_<c>_then``) refining ``t`` with the subtasks
``t_once`` and ``c`` in that order (reversed when ``c`` is first), and each ``m_i``, same
name and parameters, now refining ``t_once`` with its ``x_i``. A condition moves with its
``x_i`` when that keeps its instant: a static one always (its value never changes); with
``c`` last, one over ``start`` and the ``x_i``'s timepoints — ``t_once`` then starts with
``t`` (``start(s1) == start`` in ``t_step``) unless no constraint of the model can hold a
task's start back, when starting ``t_once`` later changes nothing (proof in
docs/optimize.md); with ``c`` first, one over the ``x_i``'s timepoints only, and the ones
at the method's ``start`` or ``end`` must be the same in every ``m_i`` (they stay in
``t_step``). Any other method is left alone and said why.

Each plan of the rewritten model maps back node by node: ``t_step [t_once → m_i(x_i),
c]`` is ``m_i(x_i, c)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Literal

from toolchain.chronicles.model import (
    Chronicle,
    Condition,
    Constraint,
    Expr,
    Interval,
    Model,
    Op,
    Param,
    Ref,
    Subtask,
    TaskDecl,
    ValueType,
    at,
)
from toolchain.chronicles.printer import print_expr, print_interval
from toolchain.chronicles.walk import substitute
from toolchain.plan import DecompositionNode, Plan
from toolchain.reformulate.analysis import (
    Analysis,
    Orderings,
    Relation,
    anchors,
    bare_name,
    condition_anchors,
    free_names,
    label_of,
    labels,
    orderings,
    param_names,
)
from toolchain.reformulate.core import (
    Decision,
    Names,
    Outcome,
    fresh_local,
    map_nodes,
    renumber,
    with_domain,
)

NAME = "factoring"

Position = Literal["first", "last"]
ArgShape = tuple[str, int | str]
"""``("task", j)``: the task's j-th parameter; ``("free", k)``: the k-th parameter the
method passes on; ``("expr", text)``: a constant expression."""


@dataclass(frozen=True)
class Candidate:
    """One way a method fits the pattern: ``c`` is its subtask ``index``, ``position``."""

    method: Chronicle
    index: int
    position: Position
    relation: Relation
    shape: tuple[ArgShape, ...]
    free: tuple[str, ...]
    """The method's own parameters passed to ``c`` beyond the task's, in shape order."""
    free_types: tuple[ValueType, ...]
    moved: tuple[Condition, ...]
    """Conditions that go with ``x_i`` into the method refining ``t_once``."""
    kept: tuple[Condition, ...]
    """Dynamic conditions at the method's own start or end (``c`` first): stay in t_step."""
    ties_start: bool
    """A moved dynamic condition reads at the method's start (``c`` last)."""

    @property
    def label(self) -> str:
        return label_of(self.method, self.index)

    @property
    def call(self) -> Subtask:
        return self.method.subtasks[self.index]

    def key(self, recursive: bool) -> tuple[object, ...]:
        return (
            recursive,
            self.position,
            self.call.task,
            self.shape,
            self.free_types,
            self.relation,
        )


@dataclass(frozen=True)
class FactorInverse:
    """``t_step [t_once → m_i(x_i), c]`` back to ``m_i(x_i, c)``."""

    step: str
    once_label: str
    shared_label: str
    members: dict[str, tuple[Chronicle, str]]
    """Method name → the original method and the label of ``c`` in it."""

    def apply(self, plan: Plan) -> Plan:
        return Plan(plan.actions, renumber(map_nodes(plan.decomposition, self._node)))

    def _node(self, node: DecompositionNode) -> DecompositionNode:
        if node.method != self.step:
            return node
        by_label = {child.label: child for child in node.children}
        once, shared = by_label.get(self.once_label), by_label.get(self.shared_label)
        if once is None or shared is None or once.method not in self.members:
            return node  # not a decomposition of this model: the validator will say so
        original, label = self.members[once.method]
        inner = {child.label: child for child in once.children}
        children = []
        for name in labels(original):
            if name == label:
                children.append(replace(shared, label=label))
            elif name in inner:
                children.append(inner[name])
        return replace(
            node,
            method=original.name,
            method_arguments=once.method_arguments,
            children=tuple(children),
        )


def factor(model: Model) -> Outcome:
    analysis = Analysis(model)
    if not analysis.hierarchical:
        return Outcome(model, (Decision(NAME, "the model", False, "it has no tasks"),))
    names = Names(model)
    tie = _starts_bounded(analysis)
    decisions: list[Decision] = []
    inverses: list[FactorInverse] = []
    replaced: dict[str, Chronicle] = {}
    added_methods: list[Chronicle] = []
    added_tasks: list[TaskDecl] = []
    for task in model.domain.tasks:
        methods = analysis.methods_of.get(task.name, [])
        found: dict[str, list[Candidate]] = {}
        refusals: list[str] = []
        for method in methods:
            candidates, why = _candidates(method, task, analysis)
            if candidates:
                found[method.name] = candidates
            elif why and any(s.task == task.name for s in method.subtasks):
                refusals.append(f"{method.name}: {why}")
        groups, group_refusals = _groups(task, found)
        refusals += group_refusals
        if not groups:
            if refusals:
                decisions.append(
                    Decision(NAME, f"task {task.name}", False, "; ".join(refusals), task.span)
                )
            continue
        for group in groups:
            rewrite = _rewrite(task, group, names, tie)
            added_tasks.append(rewrite.once_task)
            added_methods.append(rewrite.step)
            replaced.update({m.name: m for m in rewrite.members})
            inverses.append(rewrite.inverse)
            decisions.append(Decision(NAME, f"task {task.name}", True, rewrite.summary, task.span))
        for why in refusals:
            decisions.append(Decision(NAME, f"task {task.name}", False, why, task.span))
    if not added_methods:
        if not decisions:
            decisions.append(
                Decision(NAME, "the model", False, "no task has two methods of that shape")
            )
        return Outcome(model, tuple(decisions))
    methods = [replaced.get(m.name, m) for m in model.domain.methods]
    out = with_domain(
        model,
        tasks=(*model.domain.tasks, *added_tasks),
        methods=(*methods, *added_methods),
    )
    return Outcome(out, tuple(decisions), tuple(inverses))


# --------------------------------------------------------------------- the pattern


def _starts_bounded(analysis: Analysis) -> bool:
    """Can some constraint hold a task's start back (bound it from above)? Orderings
    ``end(a) < start(b)`` only push starts later; anything else might."""
    for method in analysis.model.domain.methods:
        if orderings(method, analysis.table).other:
            return True
    init = analysis.model.problem.init
    context = analysis.table.context(init)
    for constraint in orderings(init, analysis.table).other:
        if any(a.kind == "sub_start" for a in anchors(constraint.expr, context)):
            return True
    return False


def _candidates(
    method: Chronicle, task: TaskDecl, analysis: Analysis
) -> tuple[list[Candidate], str | None]:
    """The ways ``method`` fits the pattern, or why it does not."""
    if method.task is None:
        return [], None
    refines = [bare_name(a) for a in method.task.args]
    if None in refines or len(set(refines)) != len(refines):
        return [], "its task's arguments are not distinct parameters"
    if len(method.subtasks) < 2:
        return [], None
    if method.effects:
        return [], "it has effects"
    if method.timepoints:
        return [], "it declares timepoints"
    order = orderings(method, analysis.table)
    names = labels(method)
    task_index = {name: j for j, name in enumerate(refines) if name is not None}
    out: list[Candidate] = []
    reasons: list[str] = []
    for index, label in enumerate(names):
        others = [n for n in names if n != label]
        for position in ("last", "first"):
            pairs = [(o, label) if position == "last" else (label, o) for o in others]
            relations = {order.relation(a, b) for a, b in pairs}
            if None in relations or len(relations) != 1:
                continue
            relation = relations.pop()
            assert relation is not None
            where: Position = "last" if position == "last" else "first"
            found = _fit(method, index, where, relation, order, task_index, analysis)
            if isinstance(found, str):
                reasons.append(found)
            else:
                out.append(found)
    if not out and reasons:
        return [], reasons[0]
    if not out and any(s.task == task.name for s in method.subtasks):
        return [], "its recursive subtask is not ordered after every other subtask"
    return out, None


def _fit(
    method: Chronicle,
    index: int,
    position: Position,
    relation: Relation,
    order: Orderings,
    task_index: dict[str, int],
    analysis: Analysis,
) -> Candidate | str:
    table = analysis.table
    context = table.context(method)
    label = label_of(method, index)
    call = method.subtasks[index]
    x_labels = {label_of(method, i) for i in range(len(method.subtasks)) if i != index}
    x_anchor_labels = x_labels
    for constraint in order.other:
        found = anchors(constraint.expr, context)
        if any(a.kind in ("start", "end") for a in found):
            return f"its constraint {print_expr(constraint.expr)} relates the method's own time"
        if any(a.label == label for a in found):
            return f"its constraint {print_expr(constraint.expr)} relates {label} otherwise"
    shape: list[ArgShape] = []
    free: list[str] = []
    params = {p.name: p for p in (*method.params, *method.variables)}
    for arg in call.args:
        name = bare_name(arg)
        if name is not None and name in task_index:
            shape.append(("task", task_index[name]))
        elif name is not None and name in params:
            if name not in free:
                free.append(name)
            shape.append(("free", free.index(name)))
        elif not free_names(arg, param_names(method)):
            shape.append(("expr", print_expr(arg)))
        else:
            return f"the argument {print_expr(arg)} of {label} is computed from parameters"
    moved: list[Condition] = []
    kept: list[Condition] = []
    ties = False
    for condition in method.conditions:
        if analysis.is_static(condition.expr, context):
            moved.append(replace(condition, interval=at(Ref("start"))))
            continue
        found = condition_anchors(condition, context)
        own = {a.kind for a in found if a.kind in ("start", "end", "origin", "named")}
        subs = {a.label for a in found if a.kind in ("sub_start", "sub_end")}
        on_x = subs <= x_anchor_labels
        if position == "last" and on_x and own <= {"start"}:
            moved.append(condition)
            ties = ties or "start" in own
        elif position == "first" and on_x and not own and subs:
            moved.append(condition)
        elif position == "first" and not subs and own <= {"start"}:
            kept.append(condition)
        else:
            where = print_interval(condition.interval)
            return f"its condition {where} {print_expr(condition.expr)} is not at a place it keeps"
    return Candidate(
        method,
        index,
        position,
        relation,
        tuple(shape),
        tuple(free),
        tuple(params[n].type for n in free),
        tuple(moved),
        tuple(kept),
        ties,
    )


def _groups(
    task: TaskDecl, found: dict[str, list[Candidate]]
) -> tuple[list[list[Candidate]], list[str]]:
    """Disjoint groups of at least two methods, recursive ones first, then the largest."""
    by_key: dict[tuple[object, ...], list[Candidate]] = {}
    for candidates in found.values():
        for c in candidates:
            recursive = c.call.task == task.name and c.position == "last"
            by_key.setdefault(c.key(recursive), []).append(c)
    ranked = sorted(by_key.items(), key=lambda kv: (not kv[0][0], -len(kv[1])))
    used: set[str] = set()
    groups: list[list[Candidate]] = []
    refusals: list[str] = []
    for _key, members in ranked:
        members = [c for c in members if c.method.name not in used]
        if len(members) < 2:
            continue
        if members[0].position == "first":
            kept = {_canonical_conditions(c, c.kept) for c in members}
            if len(kept) != 1:
                names = ", ".join(c.method.name for c in members)
                refusals.append(
                    f"{names} share {members[0].call.task} first, but their conditions at "
                    "the start differ"
                )
                continue
        groups.append(members)
        used.update(c.method.name for c in members)
    return groups, refusals


def _renaming(c: Candidate, task: TaskDecl, free_names_: Sequence[str]) -> dict[str, Expr]:
    """The method's names of the task's parameters and of the passed-on ones → t_step's."""
    assert c.method.task is not None
    mapping: dict[str, Expr] = {}
    for arg, param in zip(c.method.task.args, task.params, strict=True):
        name = bare_name(arg)
        assert name is not None
        mapping[name] = Ref(param.name)
    for name, new in zip(c.free, free_names_, strict=True):
        mapping[name] = Ref(new)
    return mapping


def _canonical_conditions(c: Candidate, conditions: Sequence[Condition]) -> frozenset[str]:
    assert c.method.task is not None
    mapping = {bare_name(a): Ref(f"#{j}") for j, a in enumerate(c.method.task.args)}
    mapping.update({n: Ref(f"#f{k}") for k, n in enumerate(c.free)})
    clean = {k: v for k, v in mapping.items() if k is not None}
    return frozenset(
        f"{print_interval(cond.interval)} {print_expr(substitute(cond.expr, clean))}"
        for cond in conditions
    )


@dataclass(frozen=True)
class _Rewrite:
    once_task: TaskDecl
    step: Chronicle
    members: tuple[Chronicle, ...]
    inverse: FactorInverse
    summary: str


def _rewrite(task: TaskDecl, group: list[Candidate], names: Names, tie: bool) -> _Rewrite:
    first = group[0]
    recursive = first.call.task == task.name and first.position == "last"
    task_params = [p.name for p in task.params]
    free = [fresh_local(n, task_params) for n in first.free]
    free_params = tuple(Param(n, t) for n, t in zip(free, first.free_types, strict=True))
    step_params = (*task.params, *free_params)
    once_name = names.fresh(f"{task.name}_once")
    if recursive:
        step_name = names.fresh(f"{task.name}_step")
    elif first.position == "first":
        step_name = names.fresh(f"{task.name}_{first.call.task}_then")
    else:
        step_name = names.fresh(f"{task.name}_then_{first.call.task}")
    once_task = TaskDecl(once_name, step_params, task.span)
    once_label, shared_label = ("s1", "s2") if first.position == "last" else ("s2", "s1")
    once_call = Subtask(once_label, once_name, tuple(Ref(p.name) for p in step_params))
    shared_args: list[Expr] = []
    for (kind, value), arg in zip(first.shape, first.call.args, strict=True):
        if kind == "task":
            assert isinstance(value, int)
            shared_args.append(Ref(task_params[value]))
        elif kind == "free":
            assert isinstance(value, int)
            shared_args.append(Ref(free[value]))
        else:
            shared_args.append(arg)
    shared_call = Subtask(shared_label, first.call.task, tuple(shared_args), first.call.span)
    last = first.position == "last"
    subtasks = (once_call, shared_call) if last else (shared_call, once_call)
    before, after = "s1", "s2"
    constraints = [Constraint(_precedes(before, after, first.relation))]
    if first.position == "last" and tie and any(c.ties_start for c in group):
        constraints.append(Constraint(Op("==", (Ref("start", (Ref(once_label),)), Ref("start")))))
    conditions = _step_conditions(task, group, free)
    step = Chronicle(
        kind="method",
        name=step_name,
        params=step_params,
        task=Ref(task.name, tuple(Ref(p.name) for p in task.params)),
        conditions=tuple(conditions),
        subtasks=subtasks,
        constraints=tuple(constraints),
        span=task.span,
    )
    members = tuple(_member(c, once_name) for c in group)
    inverse = FactorInverse(
        step_name, once_label, shared_label, {c.method.name: (c.method, c.label) for c in group}
    )
    methods = ", ".join(c.method.name for c in group)
    shared = "itself" if recursive else first.call.task
    summary = (
        f"{len(group)} methods ({methods}) share {shared} {first.position}: "
        f"{step_name} = [{'; '.join(s.task for s in subtasks)}], {once_name} chooses among them"
    )
    return _Rewrite(once_task, step, members, inverse, summary)


def _precedes(a: str, b: str, relation: Relation) -> Expr:
    return Op(relation, (Ref("end", (Ref(a),)), Ref("start", (Ref(b),))))


def _step_conditions(task: TaskDecl, group: list[Candidate], free: list[str]) -> list[Condition]:
    """With ``c`` first, the conditions every method has at its start (required the same);
    with ``c`` last, those at ``[start]`` over the task's parameters that every method has
    (copies: the methods keep theirs)."""
    first = group[0]
    mapping = _renaming(first, task, free)
    if first.position == "first":
        return [replace(c, expr=substitute(c.expr, mapping)) for c in first.kept]
    assert first.method.task is not None
    on_task = {bare_name(a) for a in first.method.task.args}
    out: list[Condition] = []
    for condition in first.moved:
        if condition.interval != at(Ref("start")):
            continue
        if not free_names(condition.expr, param_names(first.method)) <= on_task:
            continue
        expr = substitute(condition.expr, mapping)
        if _everyone_has(task, group, free, condition.interval, expr):
            out.append(replace(condition, expr=expr))
    return out


def _everyone_has(
    task: TaskDecl, group: list[Candidate], free: list[str], interval: Interval, expr: Expr
) -> bool:
    for c in group:
        mapping = _renaming(c, task, free)
        mine = {print_expr(substitute(m.expr, mapping)) for m in c.moved if m.interval == interval}
        if print_expr(expr) not in mine:
            return False
    return True


def _member(c: Candidate, once_name: str) -> Chronicle:
    """The method, now refining ``t_once`` with its ``x_i`` only."""
    method = c.method
    assert method.task is not None
    args = (*method.task.args, *(Ref(n) for n in c.free))
    context_labels = {c.label}
    keep_constraints = []
    order = [s for i, s in enumerate(method.subtasks) if i != c.index]
    for constraint in method.constraints:
        if _mentions_label(constraint.expr, context_labels):
            continue
        keep_constraints.append(constraint)
    return replace(
        method,
        task=Ref(once_name, tuple(args), method.task.span),
        subtasks=tuple(order),
        conditions=c.moved,
        constraints=tuple(keep_constraints),
    )


def _mentions_label(expr: Expr, names: set[str]) -> bool:
    if isinstance(expr, Ref):
        if expr.name in ("start", "end") and len(expr.args) == 1:
            inner = bare_name(expr.args[0])
            if inner in names:
                return True
        return any(_mentions_label(a, names) for a in expr.args)
    if isinstance(expr, Op):
        return any(_mentions_label(a, names) for a in expr.args)
    return False
