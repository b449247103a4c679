"""What the reformulations read off a model: static state variables, the task graph, the
orderings inside a chronicle, and who reads or writes which state variable.

Nothing here changes a model. Every question is answered from the chronicle model with its
shared semantics (:mod:`toolchain.chronicles.scope` for names, :mod:`~toolchain.chronicles.timing`
for time, :mod:`~toolchain.chronicles.walk` for what an expression mentions), so a
transformation and the checker never disagree on what a name denotes.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Literal

from toolchain.chronicles.model import (
    Chronicle,
    Condition,
    Constraint,
    Effect,
    Expr,
    Model,
    ObjectType,
    Op,
    Quant,
    Ref,
    Subtask,
    ValueType,
)
from toolchain.chronicles.operators import Value
from toolchain.chronicles.scope import Context, SymbolTable
from toolchain.chronicles.timing import Anchor, TimeComparison, TimeError, comparison
from toolchain.chronicles.walk import mentions_time, references
from toolchain.validate.semantics import World, is_initial

Relation = Literal["<", "<="]


def label_of(chronicle: Chronicle, index: int) -> str:
    """The label of a subtask: its own, or ``t1``, ``t2``... as the converter names it."""
    label = chronicle.subtasks[index].label
    return label if label is not None else f"t{index + 1}"


def labels(chronicle: Chronicle) -> list[str]:
    return [label_of(chronicle, i) for i in range(len(chronicle.subtasks))]


# ----------------------------------------------------------------------- orderings


@dataclass(frozen=True)
class Orderings:
    """The precedences ``end(a) < start(b)`` (or ``<=``) among the subtasks of a chronicle,
    closed transitively (strict when some step on the way is strict), and the constraints
    that are something else: untimed ones, and temporal ones that are not such an ordering.
    """

    direct: dict[tuple[str, str], Relation]
    closure: dict[tuple[str, str], Relation]
    orderings: tuple[Constraint, ...]
    untimed: tuple[Constraint, ...]
    other: tuple[Constraint, ...]

    def relation(self, a: str, b: str) -> Relation | None:
        """How ``a`` precedes ``b`` (None: the constraints do not order them)."""
        return self.closure.get((a, b))

    def ordered(self, a: str, b: str) -> bool:
        return (a, b) in self.closure or (b, a) in self.closure


def ordering_pair(constraint: Constraint, context: Context) -> tuple[str, str, Relation] | None:
    """``end(a) < start(b)`` / ``end(a) <= start(b)`` as ``(a, b, op)``; None otherwise."""
    expr = constraint.expr
    if not isinstance(expr, Op) or expr.op not in ("<", "<=", ">", ">="):
        return None
    try:
        found: TimeComparison = comparison(expr, context)
    except TimeError:
        return None
    left, right = found.left, found.right
    if found.negated or found.op not in ("<", "<=") or left.delay != 0 or right.delay != 0:
        return None
    if left.anchor.kind != "sub_end" or right.anchor.kind != "sub_start":
        return None
    assert left.anchor.label is not None and right.anchor.label is not None
    relation: Relation = "<" if found.op == "<" else "<="
    return left.anchor.label, right.anchor.label, relation


def orderings(chronicle: Chronicle, table: SymbolTable) -> Orderings:
    context = table.context(chronicle)
    direct: dict[tuple[str, str], Relation] = {}
    kept: list[Constraint] = []
    untimed: list[Constraint] = []
    other: list[Constraint] = []
    for constraint in chronicle.constraints:
        pair = ordering_pair(constraint, context)
        if pair is not None:
            a, b, op = pair
            direct[(a, b)] = "<" if op == "<" or direct.get((a, b)) == "<" else "<="
            kept.append(constraint)
        elif mentions_time(constraint.expr, context):
            other.append(constraint)
        else:
            untimed.append(constraint)
    closure = dict(direct)
    names = labels(chronicle)
    for k in names:  # Floyd–Warshall on "precedes", strict if any step is
        for i in names:
            first = closure.get((i, k))
            if first is None:
                continue
            for j in names:
                second = closure.get((k, j))
                if second is None:
                    continue
                joined: Relation = "<" if "<" in (first, second) else "<="
                if closure.get((i, j)) != "<":
                    closure[(i, j)] = joined
    return Orderings(direct, closure, tuple(kept), tuple(untimed), tuple(other))


def anchors(expr: Expr, context: Context) -> set[Anchor]:
    """The timepoints an interval bound or a constraint names (``start``, ``end(s1)``...)."""
    from toolchain.chronicles.timing import anchor_of

    out: set[Anchor] = set()
    for ref, symbol in references(expr, context):
        if symbol is not None and symbol.kind in ("timepoint", "duration"):
            if symbol.kind == "duration":
                out.update({Anchor("start"), Anchor("end")})
                continue
            anchor = anchor_of(ref, context)
            if anchor is not None:
                out.add(anchor)
    return out


def condition_anchors(condition: Condition, context: Context) -> set[Anchor]:
    return anchors(condition.interval.start, context) | anchors(condition.interval.end, context)


# --------------------------------------------------------------- reads and writes


@dataclass(frozen=True)
class Access:
    """One read or write of a state variable in a chronicle: ``loc(v)`` in ``[start] loc(v)
    == f``. ``args`` are the expressions as written (quantified variables included)."""

    name: str
    args: tuple[Expr, ...]
    chronicle: Chronicle
    write: bool
    interval: tuple[Expr, Expr] | None = None
    """The interval of the condition or effect (None: a constraint or a duration)."""


def _reads(
    expr: Expr, context: Context, chronicle: Chronicle, interval: tuple[Expr, Expr] | None
) -> Iterator[Access]:
    for ref, symbol in references(expr, context):
        if symbol is not None and symbol.is_state_var:
            yield Access(ref.name, ref.args, chronicle, False, interval)


def accesses(chronicle: Chronicle, table: SymbolTable) -> Iterator[Access]:
    """Every read and write of a state variable in ``chronicle`` (a ``when`` guard and the
    value and arguments of an effect are reads)."""
    context = table.context(chronicle)
    for constraint in chronicle.constraints:
        yield from _reads(constraint.expr, context, chronicle, None)
    for condition in chronicle.conditions:
        bounds = (condition.interval.start, condition.interval.end)
        yield from _reads(condition.expr, context, chronicle, bounds)
    for effect in chronicle.effects:
        inner = context.bind(effect.forall)
        bounds = (effect.interval.start, effect.interval.end)
        yield Access(effect.target.name, effect.target.args, chronicle, True, bounds)
        for arg in effect.target.args:
            yield from _reads(arg, inner, chronicle, bounds)
        yield from _reads(effect.value, inner, chronicle, bounds)
        for guard in effect.when:
            yield from _reads(guard.expr, inner, chronicle, bounds)
    for subtask in chronicle.subtasks:
        for arg in subtask.args:
            yield from _reads(arg, context, chronicle, None)


# ------------------------------------------------------------------------ the model


@dataclass
class Analysis:
    """The facts about one model that several transformations ask for."""

    model: Model
    table: SymbolTable = field(init=False)

    def __post_init__(self) -> None:
        self.table = SymbolTable(self.model)

    @cached_property
    def hierarchical(self) -> bool:
        d = self.model.domain
        return bool(d.tasks or d.methods or self.model.problem.init.subtasks)

    @cached_property
    def methods_of(self) -> dict[str, list[Chronicle]]:
        """Task name → the methods refining it, in file order."""
        out: dict[str, list[Chronicle]] = {t.name: [] for t in self.model.domain.tasks}
        for method in self.model.domain.methods:
            if method.task is not None:
                out.setdefault(method.task.name, []).append(method)
        return out

    @cached_property
    def written(self) -> frozenset[str]:
        """State variables some action or method changes, or the problem changes after its
        start (a timed initial effect)."""
        names: set[str] = set()
        for chronicle in (*self.model.domain.actions, *self.model.domain.methods):
            names.update(e.target.name for e in chronicle.effects)
        names.update(e.target.name for e in self.model.problem.init.effects if not is_initial(e))
        return frozenset(names)

    @cached_property
    def static(self) -> frozenset[str]:
        """Constants, and fluents nothing changes: their value is the initial one forever."""
        return frozenset(n for n in self.table.state_vars if n not in self.written)

    @cached_property
    def world(self) -> World:
        """The problem's values, with the fluents nothing changes read as constants (their
        initial value is their value forever)."""
        domain = self.model.domain
        keep = tuple(f for f in domain.fluents if f.name in self.written)
        moved = tuple(f for f in domain.fluents if f.name not in self.written)
        view = replace(
            self.model, domain=replace(domain, constants=(*domain.constants, *moved), fluents=keep)
        )
        return World(view)

    def evaluate(self, expr: Expr, chronicle: Chronicle | None, env: Mapping[str, Value]) -> Value:
        """The value of a static expression in ``chronicle`` with parameters ``env``
        (EvalError when it has none)."""
        world = self.world
        return world.static(expr, world.table.context(chronicle), env)

    def is_static(self, expr: Expr, context: Context) -> bool:
        """Reads no state variable that changes, and no time."""
        for _, symbol in references(expr, context):
            if symbol is None:
                return False
            if symbol.kind in ("timepoint", "duration"):
                return False
            if symbol.is_state_var and symbol.name not in self.static:
                return False
        return True

    @cached_property
    def accesses(self) -> list[Access]:
        out: list[Access] = []
        for chronicle in (
            *self.model.domain.actions,
            *self.model.domain.methods,
            self.model.problem.init,
        ):
            out.extend(accesses(chronicle, self.table))
        return out

    def readers(self, name: str) -> list[Access]:
        return [a for a in self.accesses if a.name == name and not a.write]

    def writers(self, name: str) -> list[Access]:
        return [a for a in self.accesses if a.name == name and a.write]

    # -- the task graph --------------------------------------------------------------

    def callers(self, name: str) -> list[tuple[Chronicle, int]]:
        """Every subtask that names ``name`` (a task or an action): chronicle and index."""
        out: list[tuple[Chronicle, int]] = []
        for chronicle in (*self.model.domain.methods, self.model.problem.init):
            for index, subtask in enumerate(chronicle.subtasks):
                if subtask.task == name:
                    out.append((chronicle, index))
        return out

    @cached_property
    def reachable(self) -> frozenset[str]:
        """Tasks, actions and methods that some decomposition of the initial task network
        can use (by name; every method of a reachable task is reachable unless no object
        fits its parameters)."""
        seen: set[str] = set()
        todo = [s.task for s in self.model.problem.init.subtasks]
        while todo:
            name = todo.pop()
            if name in seen:
                continue
            seen.add(name)
            for method in self.methods_of.get(name, []):
                if not self.instantiable(method):
                    continue
                seen.add(method.name)
                todo.extend(s.task for s in method.subtasks)
        return frozenset(seen)

    def instantiable(self, chronicle: Chronicle) -> bool:
        """Every object-typed parameter has some object of its type (with a problem)."""
        if self.model.problem.is_empty:
            return True
        for param in (*chronicle.params, *chronicle.variables):
            if isinstance(param.type, ObjectType) and not self.table.objects_of(param.type.name):
                return False
        return True

    def subtask_of(self, chronicle: Chronicle, label: str) -> Subtask | None:
        for index, subtask in enumerate(chronicle.subtasks):
            if label_of(chronicle, index) == label:
                return subtask
        return None

    def overlap(self, a: ValueType, b: ValueType) -> bool:
        """Can a value have both types (one is a subtype of the other)?"""
        if isinstance(a, ObjectType) and isinstance(b, ObjectType):
            return self.table.is_subtype(a.name, b.name) or self.table.is_subtype(b.name, a.name)
        return type(a) is type(b)


def param_names(chronicle: Chronicle) -> list[str]:
    return [p.name for p in (*chronicle.params, *chronicle.variables)]


def bare_name(expr: Expr) -> str | None:
    """``x`` for the bare name ``x`` (no arguments), else None."""
    if isinstance(expr, Ref) and not expr.args:
        return expr.name
    return None


def free_names(expr: Expr, names: Sequence[str]) -> set[str]:
    """Which of ``names`` an expression mentions (quantified variables shadow them)."""
    out: set[str] = set()

    def walk(e: Expr, bound: frozenset[str]) -> None:
        if isinstance(e, Ref):
            if not e.args and e.name in names and e.name not in bound:
                out.add(e.name)
            for a in e.args:
                walk(a, bound)
        elif isinstance(e, Op):
            for a in e.args:
                walk(a, bound)
        elif isinstance(e, Quant):
            inner = bound | {p.name for p in e.params}
            for item in e.body:
                walk(item, inner)

    walk(expr, frozenset())
    return out


def effect_names(effect: Effect) -> set[str]:
    """The state variable an effect writes (a set, for symmetry with the readers)."""
    return {effect.target.name}
