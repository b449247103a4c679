"""Who may look at an object's position while it is on its way: the condition under which
a chain of moves can become one move (and a goal task can move into a free task) without
losing a plan.

For a position state variable ``pos`` (its first argument is the object), a type of
objects and a go-to task ``g``, :func:`interference` computes for every task and action
the argument positions through which it may *touch* ``pos(o)`` (read or write it) and
those through which it may *hold* a ``g(o, ...)`` task, to a fixpoint over the methods.
Then, in every method and in the initial task network, two subtasks that may involve the
same object, one holding ``g`` and the other touching ``pos``, must be ordered; and a
method's own condition on ``pos`` of such an object must be at its start or its end. When
that holds, nothing outside a ``g(o, ...)`` task reads or writes ``pos(o)`` while it runs:
the moves inside it are the only ones who see where ``o`` is on the way.

Parameters are compared conservatively: two different parameters may name the same object
(unless their types cannot meet), an argument that is not a parameter (an object, an
expression) may name any object of a type that meets the given one.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from toolchain.chronicles.model import Chronicle, Expr, ObjectType, Ref, ValueType
from toolchain.chronicles.walk import references
from toolchain.reformulate.analysis import Analysis, bare_name, label_of, orderings

ANY = -1
"""A slot: some object that no argument names."""


@dataclass(frozen=True)
class Who:
    """An object inside one chronicle: a parameter, a problem object, or anything (None)."""

    name: str | None
    is_object: bool = False


def _who_of(expr: Expr, chronicle: Chronicle, analysis: Analysis, wanted: ValueType) -> Who | None:
    """What ``expr`` (an argument in ``chronicle``) may denote, or None if it cannot be an
    object of the wanted type."""
    name = bare_name(expr)
    params = {p.name: p.type for p in (*chronicle.params, *chronicle.variables)}
    if name is not None and name in params:
        return Who(name) if analysis.overlap(params[name], wanted) else None
    if name is not None and name in analysis.table.objects:
        kind = ObjectType(analysis.table.objects[name].type)
        return Who(name, True) if analysis.overlap(kind, wanted) else None
    return Who(None)


def _may_share(a: Who, b: Who) -> bool:
    if a.name is None or b.name is None:
        return True
    if a.is_object and b.is_object:
        return a.name == b.name
    return True


@dataclass
class Summaries:
    touch: dict[str, set[int]]
    hold: dict[str, set[int]]


def _slot(who: Who, chronicle: Chronicle) -> int | None:
    """The task parameter a ``Who`` is, in a method; ANY when it is none of them."""
    if chronicle.kind != "method" or chronicle.task is None:
        return ANY
    refines = [bare_name(a) for a in chronicle.task.args]
    if who.name is not None and not who.is_object and who.name in refines:
        return refines.index(who.name)
    return ANY


def summaries(
    analysis: Analysis, position: str, wanted: ValueType, goto: str, obj: int
) -> Summaries:
    touch: dict[str, set[int]] = {}
    hold: dict[str, set[int]] = {goto: {obj}}
    for action in analysis.model.domain.actions:
        slots: set[int] = set()
        for who in _own_touches(action, analysis, position, wanted):
            slots.add(_param_slot(who, action))
        touch[action.name] = slots
    changed = True
    while changed:
        changed = False
        for method in analysis.model.domain.methods:
            if method.task is None:
                continue
            task = method.task.name
            t_slots = touch.setdefault(task, set())
            h_slots = hold.setdefault(task, set())
            before = (len(t_slots), len(h_slots))
            for who in _own_touches(method, analysis, position, wanted):
                slot = _slot(who, method)
                if slot is not None:
                    t_slots.add(slot)
            for _label, call_touch, call_hold in _calls(method, analysis, touch, hold, wanted):
                t_slots.update(s for s in (_slot(w, method) for w in call_touch) if s is not None)
                h_slots.update(s for s in (_slot(w, method) for w in call_hold) if s is not None)
            if (len(t_slots), len(h_slots)) != before:
                changed = True
    return Summaries(touch, hold)


def _param_slot(who: Who, action: Chronicle) -> int:
    names = [p.name for p in action.params]
    if who.name is not None and not who.is_object and who.name in names:
        return names.index(who.name)
    return ANY


def _own_touches(
    chronicle: Chronicle, analysis: Analysis, position: str, wanted: ValueType
) -> Iterator[Who]:
    for access in analysis.accesses:
        if access.chronicle is not chronicle or access.name != position or not access.args:
            continue
        who = _who_of(access.args[0], chronicle, analysis, wanted)
        if who is not None:
            yield who


def _calls(
    chronicle: Chronicle,
    analysis: Analysis,
    touch: dict[str, set[int]],
    hold: dict[str, set[int]],
    wanted: ValueType,
) -> Iterator[tuple[str, list[Who], list[Who]]]:
    """Each subtask with the objects it may touch and those it may hold the task for."""
    for index, subtask in enumerate(chronicle.subtasks):

        def whos(slots: set[int], args: tuple[Expr, ...] = subtask.args) -> list[Who]:
            out: list[Who] = []
            for slot in slots:
                if slot == ANY or slot >= len(args):
                    out.append(Who(None))
                    continue
                who = _who_of(args[slot], chronicle, analysis, wanted)
                if who is not None:
                    out.append(who)
            return out

        yield (
            label_of(chronicle, index),
            whos(touch.get(subtask.task, set())),
            whos(hold.get(subtask.task, set())),
        )


def interference(
    analysis: Analysis, position: str, wanted: ValueType, goto: str, obj: int
) -> str | None:
    """Why something may read or write ``position`` of an object of type ``wanted`` while a
    ``goto`` task of that object runs (None: nothing may)."""
    found = summaries(analysis, position, wanted, goto, obj)
    chronicles = [*analysis.model.domain.methods, analysis.model.problem.init]
    for chronicle in chronicles:
        calls = list(_calls(chronicle, analysis, found.touch, found.hold, wanted))
        order = orderings(chronicle, analysis.table)
        where = "the initial task network" if chronicle.kind == "initial" else chronicle.name
        tasks = {label_of(chronicle, i): s.task for i, s in enumerate(chronicle.subtasks)}
        for a, _, holds in calls:
            if not holds:
                continue
            for b, touches, _ in calls:
                if a == b or order.ordered(a, b):
                    continue
                if any(_may_share(x, y) for x in holds for y in touches):
                    return (
                        f"in {where}, the subtasks {a} ({tasks[a]}) and {b} ({tasks[b]}) are "
                        f"not ordered and may both involve one object's {position}"
                    )
            own = [
                c
                for c in chronicle.conditions
                if not (c.interval.is_point and c.interval.start in (Ref("start"), Ref("end")))
                and any(
                    _may_share(x, w)
                    for x in holds
                    for w in _condition_whos(chronicle, c.expr, analysis, position, wanted)
                )
            ]
            if own:
                return f"{where} reads {position} over an interval while {a} may move the object"
    return None


def _condition_whos(
    chronicle: Chronicle, expr: Expr, analysis: Analysis, position: str, wanted: ValueType
) -> list[Who]:
    context = analysis.table.context(chronicle)
    out: list[Who] = []
    for ref, symbol in references(expr, context):
        if symbol is not None and ref.name == position and ref.args:
            who = _who_of(ref.args[0], chronicle, analysis, wanted)
            if who is not None:
                out.append(who)
    return out
