"""Goals as conditions: a goal task ``g: goto(o, t)`` of the initial task network becomes the
condition ``[end] pos(o) == t``, and the free tasks achieve it (the paper's *Objectives as
Conditions*: "the only way for the humans to be at L8 is to use the goto(H, L8) hidden in
the freedom(H) subtask").

Applied to a subtask ``g`` of the initial task network when

1. its task is a go-to task (:mod:`.patterns`) with an *arrived* method, called on
   problem objects, and nothing in the initial network orders ``g`` or reads its times;
2. another subtask ``F`` of the initial network (a *free* task) can reach the same go-to
   task for the same object towards any place: a method of ``F``'s task is ``[goto(o, l) ;
   F]`` or ``[goto(o, l)]`` with ``l`` its own parameter, and ``F`` has a method without
   subtasks (it may stop); every other method of ``F``'s task cannot apply to the object;
   no constraint or condition of the initial network names ``F``'s times (it may move the
   object whenever the goal task would have);
3. nothing but go-to tasks reads or writes the object's position
   (:func:`.concurrency.summaries`): moves after the goal can be dropped, moves of both
   tasks regrouped under ``F``.

Soundness, both ways (docs/optimize.md): a plan of the rewritten model ends with ``pos(o)
== t``, so ``g`` is achieved by its arrived method at the end of the plan, which is how a
plan maps back; a plan of the original, with the object's moves after its arrival dropped,
gives a plan of the rewritten one in which ``F`` makes them (1–3).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from fractions import Fraction

from toolchain.chronicles.model import (
    END,
    Chronicle,
    Condition,
    Expr,
    Model,
    ObjectType,
    Op,
    Ref,
    Subtask,
    at,
)
from toolchain.chronicles.printer import print_expr
from toolchain.plan import DecompositionNode, Plan, TimedAction
from toolchain.reformulate.analysis import (
    Analysis,
    anchors,
    bare_name,
    condition_anchors,
    label_of,
    labels,
    orderings,
)
from toolchain.reformulate.concurrency import ANY, summaries
from toolchain.reformulate.core import Decision, Ids, Outcome, renumber
from toolchain.reformulate.patterns import Goto, GotoMethod, Move, goto_of, move_of

NAME = "goals-as-conditions"


def goals_as_conditions(model: Model) -> Outcome:
    analysis = Analysis(model)
    init = model.problem.init
    if not init.subtasks:
        return Outcome(model, (Decision(NAME, "the problem", False, "it has no goal tasks"),))
    moves = {a.name: m for a in model.domain.actions if isinstance(m := move_of(a, analysis), Move)}
    decisions: list[Decision] = []
    inverses: list[GoalInverse] = []
    drop: set[int] = set()
    added: list[Condition] = []
    gotos = 0
    for index, subtask in enumerate(init.subtasks):
        task = analysis.table.tasks.get(subtask.task)
        if task is None:
            continue
        goto = goto_of(task, analysis, moves)
        if isinstance(goto, str):
            continue
        gotos += 1
        label = label_of(init, index)
        subject = f"{label}: {subtask.task}({', '.join(print_expr(a) for a in subtask.args)})"
        span = subtask.span or task.span
        found = _check(index, goto, analysis, drop)
        if isinstance(found, str):
            decisions.append(Decision(NAME, subject, False, found, span))
            continue
        condition, free_label, arrived = found
        drop.add(index)
        added.append(condition)
        inverses.append(GoalInverse(label, subtask, arrived, labels(init)))
        decisions.append(
            Decision(
                NAME,
                subject,
                True,
                f"the condition [end] {print_expr(condition.expr)}; {free_label} achieves it",
                span,
            )
        )
    if not gotos:
        decisions.append(
            Decision(NAME, "the problem", False, "no task of its initial network is a go-to task")
        )
    if not drop:
        return Outcome(model, tuple(decisions))
    new_init = replace(
        init,
        subtasks=tuple(s for i, s in enumerate(init.subtasks) if i not in drop),
        conditions=(*init.conditions, *added),
    )
    out = replace(model, problem=replace(model.problem, init=new_init))
    return Outcome(out, tuple(decisions), tuple(inverses))


def _check(
    index: int, goto: Goto, analysis: Analysis, dropped: set[int]
) -> tuple[Condition, str, GotoMethod] | str:
    init = analysis.model.problem.init
    table = analysis.table
    context = table.context(init)
    label = label_of(init, index)
    subtask = init.subtasks[index]
    for constraint in init.constraints:
        if any(a.label == label for a in anchors(constraint.expr, context)):
            return f"the constraint {print_expr(constraint.expr)} orders it"
    for condition in init.conditions:
        if any(a.label == label for a in condition_anchors(condition, context)):
            return "a condition of the problem reads its times"
    obj, target = (bare_name(subtask.args[i]) for i in (goto.obj, goto.target))
    if obj not in table.objects or target not in table.objects:
        return "its object and target are not objects of the problem"
    assert obj is not None and target is not None
    arrived = [m for m in goto.of_kind("arrived")]
    if not arrived:
        return f"{goto.task.name} has no method for an object already at its target"
    free = _free_task(index, goto, obj, analysis, dropped)
    if isinstance(free, str):
        return free
    found = summaries(analysis, goto.position, _type_of(obj, analysis), goto.task.name, goto.obj)
    for other, call in enumerate(init.subtasks):
        if other in (index, free) or other in dropped:
            continue
        slots = found.touch.get(call.task, set())
        for slot in slots:
            if slot == ANY or bare_name(call.args[slot]) == obj:
                return (
                    f"{label_of(init, other)} ({call.task}) may also read or move {obj}: "
                    "the moves after the goal could not be dropped"
                )
    expr: Expr
    if _relational(goto, analysis):
        expr = Ref(goto.position, (Ref(obj), Ref(target)))
    else:
        expr = Op("==", (Ref(goto.position, (Ref(obj),)), Ref(target)))
    empty = [m for m in arrived if not m.method.subtasks]
    return Condition(at(END), expr), label_of(init, free), (empty or arrived)[0]


def _relational(goto: Goto, analysis: Analysis) -> bool:
    var = analysis.table.state_var(goto.position)
    return var is not None and len(var.params) == 2 and str(var.type) == "boolean"


def _type_of(obj: str, analysis: Analysis) -> ObjectType:
    return ObjectType(analysis.table.objects[obj].type)


def _free_task(
    index: int, goto: Goto, obj: str, analysis: Analysis, dropped: set[int]
) -> int | str:
    """The subtask of the initial network that can go anywhere with ``obj``, or why none."""
    init = analysis.model.problem.init
    reasons: list[str] = []
    for other, call in enumerate(init.subtasks):
        if other == index or other in dropped:
            continue
        why = _frees(call, goto, obj, analysis)
        if why is None:
            why = _held_back(label_of(init, other), analysis)
        if why is None:
            return other
        if why:
            reasons.append(f"{label_of(init, other)}: {why}")
    if reasons:
        return "no free task achieves it (" + "; ".join(reasons) + ")"
    return f"no other task of the initial network moves {obj}"


def _held_back(label: str, analysis: Analysis) -> str | None:
    """Why the free task ``label`` could not make the goal's moves when the goal task
    would (a constraint or a condition of the initial network names its times), or None."""
    init = analysis.model.problem.init
    context = analysis.table.context(init)
    for constraint in init.constraints:
        if any(a.label == label for a in anchors(constraint.expr, context)):
            return f"the constraint {print_expr(constraint.expr)} holds it back"
    for condition in init.conditions:
        if any(a.label == label for a in condition_anchors(condition, context)):
            return "a condition of the problem reads its times"
    return None


def _frees(call: Subtask, goto: Goto, obj: str, analysis: Analysis) -> str | None:
    """None when ``call`` is a free task for ``obj``; "" when it does not involve it."""
    methods = analysis.methods_of.get(call.task, [])
    slots = [i for i, a in enumerate(call.args) if bare_name(a) == obj]
    if not slots or not methods:
        return ""
    slot = slots[0]
    kind = _type_of(obj, analysis)
    stops = reaches = False
    for method in methods:
        assert method.task is not None
        name = bare_name(method.task.args[slot])
        param = next((p for p in method.params if p.name == name), None)
        if param is None:
            return f"{method.name} does not take the object as a parameter"
        if not analysis.overlap(param.type, kind):
            continue
        if not method.subtasks:
            stops = stops or not method.conditions
            continue
        shape = _goes_anywhere(method, call.task, goto, name, analysis)
        if shape is not None:
            return f"{method.name} {shape}"
        reaches = True
    if not reaches:
        return f"none of its methods calls {goto.task.name} for {obj} towards any place"
    if not stops:
        return "it has no method that stops"
    return None


def _goes_anywhere(
    method: Chronicle, free: str, goto: Goto, obj: str | None, analysis: Analysis
) -> str | None:
    """None when ``method`` is ``[goto(obj, l) ; free(same)]`` or ``[goto(obj, l)]``."""
    assert method.task is not None
    calls = [(label_of(method, i), s) for i, s in enumerate(method.subtasks)]
    gotos = [(lbl, s) for lbl, s in calls if s.task == goto.task.name]
    again = [(lbl, s) for lbl, s in calls if s.task == free]
    if len(gotos) != 1 or len(calls) != len(gotos) + len(again) or len(again) > 1:
        return f"does more than {goto.task.name} (and {free} again)"
    lbl_g, g = gotos[0]
    if bare_name(g.args[goto.obj]) != obj:
        return f"calls {goto.task.name} for another object"
    place = bare_name(g.args[goto.target])
    refines = [bare_name(a) for a in method.task.args]
    if place is None or place in refines or place not in {p.name for p in method.params}:
        return f"does not let {goto.task.name} go to any place"
    if method.conditions or method.effects:
        return "has conditions or effects"
    if again:
        lbl_f, f = again[0]
        if [bare_name(a) for a in f.args] != refines:
            return f"calls {free} again with other arguments"
        if orderings(method, analysis.table).relation(lbl_g, lbl_f) is None:
            return f"does not order {goto.task.name} before {free}"
    return None


@dataclass(frozen=True)
class GoalInverse:
    """The goal task back in the initial network, achieved at the end of the plan."""

    label: str
    subtask: Subtask
    arrived: GotoMethod
    order: list[str]

    def apply(self, plan: Plan) -> Plan:
        args = tuple(bare_name(a) or print_expr(a) for a in self.subtask.args)
        method = self.arrived.method
        assert method.task is not None
        values = {bare_name(a): v for a, v in zip(method.task.args, args, strict=True)}
        margs = tuple(values[p.name] for p in method.params)
        children: tuple[DecompositionNode, ...] = ()
        actions = list(plan.actions)
        if self.arrived.move is not None:  # a no-op action at the end of the plan
            call = method.subtasks[0]
            noop_args = tuple(values[bare_name(a)] for a in call.args)
            ids = Ids.of(plan)
            noop = TimedAction(ids.fresh("goal"), plan.makespan, Fraction(0), call.task, noop_args)
            actions.append(noop)
            children = (
                DecompositionNode("", call.label or "t1", call.task, noop_args, action=noop.id),
            )
        node = DecompositionNode(
            self.label, self.label, self.subtask.task, args, method.name, margs, children
        )
        rank = {lbl: i for i, lbl in enumerate(self.order)}
        roots = sorted((*plan.decomposition, node), key=lambda n: rank.get(n.label, len(rank)))
        return Plan(tuple(actions), renumber(roots))
