"""The shapes two reformulations recognize: a *move* action (it changes where an object is
and nothing else, over a static graph) and a *go to* task (its methods reach a target
position by moves), in either of their usual spellings:

* functional, as in the paper: ``[start] loc(a) == f; ... [start, end] loc(a) := t;``;
* relational, as in HDDL: ``[start] at(v, f); ... [end] at(v, f) := false; [end] at(v, t)
  := true;``.

A go-to task ``g(o, t)`` has methods of these kinds only (anything else and it is not one):

* ``arrived``: no subtasks, conditions ``pos(o) == t`` or static (``goto_noop``); or one
  subtask, an action that only requires ``pos(o) == t`` (HDDL's ``noop``);
* ``direct``: one move ``A(o, x, t)`` (HDDL's ``m-drive-to``);
* ``then``: a move then the task again, ``[A(o, f, i) ; g(o, t)]`` (the paper's goto);
* ``after``: the task to an intermediate place, then a move, ``[g(o, i) ; A(o, i, t)]``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from toolchain.chronicles.model import (
    Chronicle,
    Condition,
    Constraint,
    Effect,
    Expr,
    Lit,
    Op,
    Ref,
    TaskDecl,
    ValueType,
)
from toolchain.chronicles.printer import print_expr, print_interval
from toolchain.reformulate.analysis import (
    Analysis,
    bare_name,
    free_names,
    label_of,
    orderings,
    param_names,
)

MethodKind = Literal["arrived", "direct", "then", "after"]


@dataclass(frozen=True)
class Move:
    """An action that moves object ``obj`` from ``src`` to ``dst`` (parameter names) and
    does nothing else; ``edge`` are its static conditions and constraints (the graph) and
    ``duration`` the static expression of its duration (None: it takes no time)."""

    action: Chronicle
    obj: str
    src: str
    dst: str
    position: str
    relational: bool
    edge: tuple[Expr, ...]
    duration: Expr | None
    blocker: str | None = None
    """Why moves of this action cannot be chained into one (a condition that reads a
    state that changes, a duration that is not static): None when they can."""

    @property
    def name(self) -> str:
        return self.action.name

    @property
    def obj_type(self) -> ValueType:
        return next(p.type for p in self.action.params if p.name == self.obj)

    @property
    def place_type(self) -> ValueType:
        return next(p.type for p in self.action.params if p.name == self.dst)


def _position_read(expr: Expr, position: str | None = None) -> tuple[str, str, str] | None:
    """``pos(o) == x`` (or ``x == pos(o)``) as ``(pos, o, x)``; ``pos(o, x)`` likewise."""
    if isinstance(expr, Op) and expr.op == "==":
        left, right = expr.args
        for sv, value in ((left, right), (right, left)):
            if isinstance(sv, Ref) and len(sv.args) == 1 and (position in (None, sv.name)):
                obj, place = bare_name(sv.args[0]), bare_name(value)
                if obj is not None and place is not None:
                    return sv.name, obj, place
    if isinstance(expr, Ref) and len(expr.args) == 2 and position in (None, expr.name):
        obj, place = bare_name(expr.args[0]), bare_name(expr.args[1])
        if obj is not None and place is not None:
            return expr.name, obj, place
    return None


def _is_start(condition: Condition) -> bool:
    return condition.interval.is_point and condition.interval.start == Ref("start")


def _guard_pair(effect: Effect) -> set[str | None] | None:
    """The two names of a delete's one guard ``a != b`` — the HDDL reader's "the add wins"
    (``toolchain/hddl/add_wins.py``): the move from a place to itself leaves the object
    there. None: another ``when``."""
    deletes = isinstance(effect.value, Lit) and effect.value.value is False
    if len(effect.when) != 1 or not deletes:
        return None
    expr = effect.when[0].expr
    if isinstance(expr, Op) and expr.op == "!=":
        return {bare_name(a) for a in expr.args}
    return None


def move_of(action: Chronicle, analysis: Analysis) -> Move | str:
    """The action as a move, or why it is not one (said in the model's terms)."""
    if action.variables or action.timepoints:
        return "it has local variables or timepoints"
    if len(action.params) != 3:
        return "it does not have the three parameters of a move (object, from, to)"
    names = [p.name for p in action.params]
    effects = action.effects
    if any(e.forall or (e.when and _guard_pair(e) is None) or e.op != ":=" for e in effects):
        return "its effects are not plain assignments"
    relational = False
    obj = src = dst = position = None
    if len(effects) == 1:
        effect = effects[0]
        target = effect.target
        if len(target.args) == 1 and bare_name(target.args[0]) in names:
            obj, position, dst = bare_name(target.args[0]), target.name, bare_name(effect.value)
    elif len(effects) == 2:
        by_value = {
            e.value: e for e in effects if isinstance(e.value, Lit) and e.value.kind == "bool"
        }
        gone, came = by_value.get(Lit(False)), by_value.get(Lit(True))
        same = (
            gone is not None
            and came is not None
            and gone.target.name == came.target.name
            and gone.interval == came.interval
            and len(gone.target.args) == 2
        )
        if same and gone is not None and came is not None:
            o1, f = (bare_name(a) for a in gone.target.args)
            o2, t = (bare_name(a) for a in came.target.args)
            if o1 is not None and o1 == o2:
                relational = True
                obj, position, src, dst = o1, came.target.name, f, t
    guards = [_guard_pair(e) for e in effects if e.when]
    if guards and not (relational and guards == [{src, dst}]):
        return "its effects are not plain assignments"
    if obj is None or position is None or dst not in names:
        return "it does not change one position and nothing else"
    context = analysis.table.context(action)
    edge: list[Expr] = []
    blocker: str | None = None
    for condition in action.conditions:
        read = _position_read(condition.expr, position)
        if read is not None and read[1] == obj and _is_start(condition) and read[2] in names:
            if src is not None and read[2] != src:
                return f"its position condition names {read[2]}, not where it leaves from"
            src = read[2]
            continue
        if not analysis.is_static(condition.expr, context):
            blocker = blocker or (
                f"its condition {print_interval(condition.interval)} "
                f"{print_expr(condition.expr)} reads a state that changes: one move along a "
                "path would skip the conditions of the moves on the way"
            )
            continue
        edge.append(condition.expr)
    if src is None or src == dst or len({obj, src, dst}) != 3:
        return "it does not require its object at the place it leaves from"
    duration: Expr | None = None
    for constraint in action.constraints:
        found = _duration(constraint)
        if found is not None:
            if duration is not None or not analysis.is_static(found, context):
                blocker = blocker or "its duration is not one expression of static facts"
            duration = found
        elif analysis.is_static(constraint.expr, context):
            edge.append(constraint.expr)
        else:
            blocker = blocker or f"its constraint {print_expr(constraint.expr)} is not static"
    return Move(action, obj, src, dst, position, relational, tuple(edge), duration, blocker)


def _duration(constraint: Constraint) -> Expr | None:
    expr = constraint.expr
    if isinstance(expr, Op) and expr.op == "==":
        left, right = expr.args
        if left == Ref("duration"):
            return right
        if right == Ref("duration"):
            return left
    return None


# ------------------------------------------------------------------------ go-to tasks


@dataclass(frozen=True)
class GotoMethod:
    method: Chronicle
    kind: MethodKind
    move: str | None
    """The move action (``direct``, ``then``, ``after``), or the noop action (``arrived``)."""
    obj: str
    target: str
    step: str | None = None
    """The intermediate place (``then``: where the move goes; ``after``: where it leaves)."""
    src: str | None = None
    """``then`` and ``direct``: the parameter naming where the move leaves from."""
    move_label: str | None = None
    task_label: str | None = None


@dataclass(frozen=True)
class Goto:
    """A go-to task: its object and target parameter positions, the position state
    variable, and every method classified."""

    task: TaskDecl
    obj: int
    target: int
    position: str
    methods: tuple[GotoMethod, ...]

    def of_kind(self, *kinds: MethodKind) -> list[GotoMethod]:
        return [m for m in self.methods if m.kind in kinds]


def goto_of(task: TaskDecl, analysis: Analysis, moves: dict[str, Move]) -> Goto | str:
    """``task`` as a go-to task over the given moves, or why it is not one."""
    methods = analysis.methods_of.get(task.name, [])
    if not methods:
        return "it has no methods"
    found: list[GotoMethod] = []
    slots: set[tuple[int, int, str]] = set()
    for method in methods:
        classified = _classify(method, task, analysis, moves)
        if isinstance(classified, str):
            return f"its method {method.name} {classified}"
        kind, slot = classified
        found.append(kind)
        slots.add(slot)
    if len(slots) != 1:
        return "its methods do not agree on which parameter moves where"
    obj, target, position = slots.pop()
    return Goto(task, obj, target, position, tuple(found))


def _classify(
    method: Chronicle, task: TaskDecl, analysis: Analysis, moves: dict[str, Move]
) -> tuple[GotoMethod, tuple[int, int, str]] | str:
    assert method.task is not None
    refines = [bare_name(a) for a in method.task.args]
    if None in refines or len(set(refines)) != len(refines):
        return "does not refine the task with distinct parameters"
    if method.effects or method.timepoints:
        return "has effects or timepoints"
    index = {name: j for j, name in enumerate(refines) if name is not None}
    context = analysis.table.context(method)
    subtasks = method.subtasks
    calls = [(label_of(method, i), s) for i, s in enumerate(subtasks)]
    moving = [(lbl, s) for lbl, s in calls if s.task in moves]
    recursive = [(lbl, s) for lbl, s in calls if s.task == task.name]
    if not subtasks:
        for condition in method.conditions:
            read = _position_read(condition.expr)
            if read is None or read[0] in analysis.static:
                continue
            if read[1] in index and read[2] in index:
                return _arrived(method, index, read[0], read[1], read[2], None, analysis)
        return "has no subtasks and no condition on where the object is"
    if len(subtasks) == 1 and not moving and not recursive:
        action = analysis.table.actions.get(subtasks[0].task)
        if action is None:
            return "has a subtask that is neither a move nor the task"
        noop = _noop(action, analysis)
        if noop is None:
            return f"has the subtask {subtasks[0].task}, which is neither a move nor a no-op"
        position, obj_i, place_i = noop
        obj, place = (bare_name(subtasks[0].args[i]) for i in (obj_i, place_i))
        if obj not in index or place not in index:
            return "calls its no-op with other arguments"
        assert obj is not None and place is not None
        return _arrived(method, index, position, obj, place, subtasks[0].task, analysis)
    if len(moving) != 1 or len(subtasks) != len(moving) + len(recursive) or len(recursive) > 1:
        return "is not one move, with or without the task again"
    move = moves[moving[0][1].task]
    args = [bare_name(a) for a in moving[0][1].args]
    names = [p.name for p in move.action.params]
    role = dict(zip(names, args, strict=True))
    obj, src, dst = role[move.obj], role[move.src], role[move.dst]
    if obj not in index or None in (src, dst):
        return f"moves another object than the task's ({print_expr(moving[0][1].args[0])})"
    assert obj is not None and src is not None and dst is not None
    order = orderings(method, analysis.table)
    own = set(param_names(method))
    if not recursive:
        if dst not in index or src in index:
            return "moves to somewhere else than the task's target"
        kind: MethodKind = "direct"
        target, step = dst, None
    else:
        lbl_g, call = recursive[0]
        again = [bare_name(a) for a in call.args]
        lbl_m = moving[0][0]
        if again == refines and order.relation(lbl_m, lbl_g) is not None:
            found_target = _target_of(refines, obj)
            if found_target is None:
                return "does not say which argument is the target"
            kind, target, step = "then", found_target, dst
            if src in index or dst in index:
                return "moves between the task's own arguments"
        elif order.relation(lbl_g, lbl_m) is not None and dst in index and src not in index:
            differing = [j for j, (a, b) in enumerate(zip(again, refines, strict=True)) if a != b]
            if len(differing) != 1 or again[differing[0]] != src:
                return "calls the task again with other arguments than the place it moves from"
            kind, target, step = "after", dst, src
        else:
            return "does not order the move and the task again"
    for condition in method.conditions:
        read = _position_read(condition.expr, move.position)
        if (
            read is not None
            and (read[1], read[2]) == (obj, src)
            and kind in ("then", "direct")
            and _is_start(condition)
        ):
            continue
        negated = _negated_position(condition.expr, move.position)
        if negated == (obj, target) and _is_start(condition):
            continue
        if analysis.is_static(condition.expr, context):
            if step is not None and step in free_names(condition.expr, list(own)):
                return "constrains the intermediate place with a condition"
            continue
        return (
            f"has the condition {print_interval(condition.interval)} "
            f"{print_expr(condition.expr)} about more than where the object is"
        )
    for constraint in order.untimed:
        if step is not None and step in free_names(constraint.expr, list(own)):
            return "constrains the intermediate place"
    if order.other:
        return "has temporal constraints other than orderings"
    extra = own - set(index) - {src, step}
    if extra:
        return f"has parameters the pattern does not explain ({', '.join(sorted(extra))})"
    slot = (index[obj], index[target], move.position)
    return (
        GotoMethod(
            method,
            kind,
            move.name,
            obj,
            target,
            step,
            src if kind in ("then", "direct") else None,
            moving[0][0],
            recursive[0][0] if recursive else None,
        ),
        slot,
    )


def _target_of(refines: list[str | None], obj: str) -> str | None:
    """The task parameter that is the target: the one that is not the object (with two)."""
    rest = [n for n in refines if n is not None and n != obj]
    return rest[0] if len(rest) == 1 else None


def _arrived(
    method: Chronicle,
    index: dict[str, int],
    position: str,
    obj: str,
    place: str,
    noop: str | None,
    analysis: Analysis,
) -> tuple[GotoMethod, tuple[int, int, str]] | str:
    context = analysis.table.context(method)
    for condition in method.conditions:
        read = _position_read(condition.expr, position)
        if read is not None and (read[1], read[2]) == (obj, place):
            continue
        if not analysis.is_static(condition.expr, context):
            return f"has the condition {print_expr(condition.expr)} about more than the position"
    extra = set(param_names(method)) - set(index)
    if extra:
        return f"has parameters beyond the task's ({', '.join(sorted(extra))})"
    gm = GotoMethod(method, "arrived", noop, obj, place)
    return gm, (index[obj], index[place], position)


def _noop(action: Chronicle, analysis: Analysis) -> tuple[str, int, int] | None:
    """An action that only requires an object at a place: (position, object, place)."""
    if action.effects or action.variables or action.timepoints:
        return None
    if any(_duration(c) not in (None, Lit(0)) for c in action.constraints):
        return None
    names = [p.name for p in action.params]
    context = analysis.table.context(action)
    found: tuple[str, int, int] | None = None
    for condition in action.conditions:
        read = _position_read(condition.expr)
        if read is not None and read[0] in analysis.static:
            read = None
        if read is not None and read[1] in names and read[2] in names and _is_start(condition):
            if found is not None:
                return None
            found = (read[0], names.index(read[1]), names.index(read[2]))
        elif not analysis.is_static(condition.expr, context):
            return None
    return found


def _negated_position(expr: Expr, position: str) -> tuple[str, str] | None:
    """``pos(o) != t`` or ``not pos(o, t)`` (or ``not pos(o) == t``) as ``(o, t)``."""
    if isinstance(expr, Op) and expr.op == "!=":
        read = _position_read(Op("==", expr.args), position)
        return (read[1], read[2]) if read is not None else None
    if isinstance(expr, Op) and expr.op == "not":
        read = _position_read(expr.args[0], position)
        return (read[1], read[2]) if read is not None else None
    return None
