"""Transitive moves: a move over a static graph, used only through a go-to task, moves
along the graph's transitive closure with the duration of the shortest path (the paper's
*Complete Navigation Graph*, for any domain).

Applicable to a move action ``A`` (:mod:`.patterns`: it changes one object's position and
nothing else) of a go-to task ``g`` when

1. every other condition and constraint of ``A`` and its duration are static: they define
   the graph and its weights (a condition on a state that changes, such as the paper's
   ``walk`` reading ``explored_air(f, t)``, would be skipped on the way: refused);
2. ``A`` is a subtask only of ``g``'s methods (one move to the target, a move then ``g``
   again, ``g`` then a move), and no other method of ``g`` chains another move for the
   same objects;
3. nothing else reads or writes the object's position while a ``g`` task of it runs
   (:func:`.concurrency.interference`): the intermediate places are nobody's business.

The rewrite: new constants ``A_reach`` (and ``A_time`` for the duration) over the closure,
computed with networkx from the problem's values; ``A`` requires ``A_reach`` instead of the
graph; ``g`` reaches its target by one move: a method "move then ``g``" becomes "move to
the target", a method "``g`` then move" goes (a direct method does the same). A plan maps
back by replacing each such move by the moves of its shortest path, in the original
recursion, each starting just after the one before (a small fraction of the plan's
smallest gap between events, so no other event is crossed).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from fractions import Fraction
from itertools import pairwise

import networkx as nx

from toolchain.chronicles.model import (
    BOOL,
    Assignment,
    Chronicle,
    Condition,
    Constraint,
    Expr,
    IntType,
    Lit,
    Model,
    Op,
    RealType,
    Ref,
    StateVar,
    at,
)
from toolchain.chronicles.operators import Value
from toolchain.chronicles.walk import substitute
from toolchain.plan import DecompositionNode, Plan, TimedAction
from toolchain.reformulate.analysis import Analysis, bare_name, free_names, orderings
from toolchain.reformulate.concurrency import interference
from toolchain.reformulate.core import (
    Decision,
    Ids,
    Names,
    Outcome,
    event_gap,
    map_nodes,
    renumber,
    with_domain,
)
from toolchain.reformulate.patterns import Goto, GotoMethod, Move, goto_of, move_of
from toolchain.validate.semantics import EvalError

NAME = "transitive-moves"

MAX_PAIRS = 200_000
"""The most (object, from, to) triples a closure is computed over."""


def close_moves(model: Model) -> Outcome:
    analysis = Analysis(model)
    if not analysis.hierarchical:
        reason = "the model has no tasks: any action may be planned anywhere"
        return Outcome(model, (Decision(NAME, "the model", False, reason),))
    moves: dict[str, Move] = {}
    decisions: list[Decision] = []
    recursive_actions = _used_in_recursions(analysis)
    for action in model.domain.actions:
        found = move_of(action, analysis)
        if isinstance(found, Move):
            moves[action.name] = found
        elif action.name in recursive_actions:
            decisions.append(Decision(NAME, f"action {action.name}", False, found, action.span))
    current = model
    names = Names(model)
    inverses: list[ClosureInverse] = []
    for task in model.domain.tasks:
        goto = goto_of(task, analysis, moves)
        if isinstance(goto, str):
            if any(m.name in recursive_actions for m in moves.values()) and _calls_a_move(
                task.name, analysis, moves
            ):
                decisions.append(
                    Decision(
                        NAME, f"task {task.name}", False, f"not a go-to task: {goto}", task.span
                    )
                )
            continue
        used = dict.fromkeys(m.move for m in goto.methods if m.kind != "arrived" and m.move)
        for move_name in used:
            move = moves[move_name]
            why = _refusal(move, goto, analysis)
            subject = f"action {move_name}"
            if why is not None:
                decisions.append(Decision(NAME, subject, False, why, move.action.span))
                continue
            if model.problem.is_empty:
                why = "the graph is in the problem's values: give the problem file too"
                decisions.append(Decision(NAME, subject, False, why, move.action.span))
                continue
            built = _build(current, move, goto, analysis, names)
            if isinstance(built, str):
                decisions.append(Decision(NAME, subject, False, built, move.action.span))
                continue
            current, inverse, summary = built
            inverses.append(inverse)
            decisions.append(Decision(NAME, subject, True, summary, move.action.span))
    return Outcome(current, tuple(decisions), tuple(inverses))


def _used_in_recursions(analysis: Analysis) -> set[str]:
    """Actions that look like a step of a go-to recursion: one of the two subtasks of a
    method whose other subtask is its own task."""
    out: set[str] = set()
    for method in analysis.model.domain.methods:
        if method.task is None or len(method.subtasks) != 2:
            continue
        if any(s.task == method.task.name for s in method.subtasks):
            out.update(s.task for s in method.subtasks if s.task in analysis.table.actions)
    return out


def _calls_a_move(task: str, analysis: Analysis, moves: dict[str, Move]) -> bool:
    return any(s.task in moves for m in analysis.methods_of.get(task, []) for s in m.subtasks)


def _refusal(move: Move, goto: Goto, analysis: Analysis) -> str | None:
    if move.blocker is not None:
        return move.blocker
    mine = {m.method.name for m in goto.methods if m.move == move.name and m.kind != "arrived"}
    for chronicle, _ in analysis.callers(move.name):
        if chronicle.name not in mine:
            where = "the initial task network" if chronicle.kind == "initial" else chronicle.name
            return (
                f"{where} also uses it, outside {goto.task.name}: one move may not stand for "
                "several there"
            )
    for other in goto.of_kind("then", "after"):
        if other.move == move.name:
            continue
        mover = next(p.type for p in other.method.params if p.name == other.obj)
        if analysis.overlap(mover, move.obj_type):
            return (
                f"{other.method.name} chains another move ({other.move}) for the same objects: "
                "a path mixing both would be lost"
            )
    if not goto.of_kind("arrived") and goto.of_kind("then"):
        return f"{goto.task.name} has no method for an object already at its target"
    why = interference(analysis, goto.position, move.obj_type, goto.task.name, goto.obj)
    if why is not None:
        return f"something else may read the positions on the way: {why}"
    return None


# ---------------------------------------------------------------------- the closure


@dataclass(frozen=True)
class Graph:
    """One object's moves: the original edges with their durations, and the shortest
    path (and its duration) between every two places it connects."""

    edges: dict[tuple[str, str], Fraction]
    paths: dict[tuple[str, str], tuple[str, ...]]
    times: dict[tuple[str, str], Fraction]


def _graphs(move: Move, analysis: Analysis) -> dict[str | None, Graph] | str:
    """Per object (None: one graph for all, when the edges do not depend on it)."""
    table = analysis.table
    obj_type, place_type = move.obj_type, move.place_type
    objects = [o.name for o in table.objects_of(obj_type.name)] if hasattr(obj_type, "name") else []
    places_v = table.values_of(place_type)
    if places_v is None:
        return "its places cannot be listed"
    places = [str(p) for p in places_v]
    mentioned = set()
    for expr in (*move.edge, *([move.duration] if move.duration is not None else [])):
        mentioned |= free_names(expr, [move.obj, move.src, move.dst])
    per_object = move.obj in mentioned
    owners: list[str | None] = list(objects) if per_object else [None]
    if len(owners) * len(places) ** 2 > MAX_PAIRS:
        return f"{len(owners)} objects over {len(places)} places is too large a closure"
    out: dict[str | None, Graph] = {}
    for owner in owners:
        graph = nx.DiGraph()
        graph.add_nodes_from(places)
        edges: dict[tuple[str, str], Fraction] = {}
        for f in places:
            for t in places:
                if f == t:
                    continue
                env: dict[str, Value] = {move.src: f, move.dst: t}
                if owner is not None:
                    env[move.obj] = owner
                elif objects:
                    env[move.obj] = objects[0]
                try:
                    if not all(analysis.evaluate(e, move.action, env) is True for e in move.edge):
                        continue
                    weight = (
                        analysis.evaluate(move.duration, move.action, env)
                        if move.duration is not None
                        else Fraction(0)
                    )
                except EvalError as error:
                    return f"cannot evaluate its graph for {f} → {t}: {error.message}"
                if isinstance(weight, bool) or not isinstance(weight, Fraction) or weight < 0:
                    return f"its duration from {f} to {t} is not a number ≥ 0"
                edges[(f, t)] = weight
                graph.add_edge(f, t, weight=weight)
        paths: dict[tuple[str, str], tuple[str, ...]] = {}
        times: dict[tuple[str, str], Fraction] = {}
        for source, (dist, route) in nx.all_pairs_dijkstra(graph, weight="weight"):
            for target, length in dist.items():
                if target != source:
                    paths[(source, target)] = tuple(route[target])
                    times[(source, target)] = Fraction(length)
        out[owner] = Graph(edges, paths, times)
    return out


def _build(
    model: Model, move: Move, goto: Goto, analysis: Analysis, names: Names
) -> tuple[Model, ClosureInverse, str] | str:
    graphs = _graphs(move, Analysis(model))
    if isinstance(graphs, str):
        return graphs
    action = move.action
    per_object = None not in graphs
    reach_name = names.fresh(f"{action.name}_reach")
    time_name = names.fresh(f"{action.name}_time") if move.duration is not None else None
    by_name = {p.name: p for p in action.params}
    sig = [by_name[n] for n in ((move.obj,) if per_object else ()) + (move.src, move.dst)]
    sig_refs = tuple(Ref(p.name) for p in sig)
    times = [t for g in graphs.values() for t in g.times.values()]
    integral = all(t.denominator == 1 for t in times)
    reach = StateVar(reach_name, tuple(sig), BOOL, span=action.span)
    constants = [reach]
    if time_name is not None:
        kind = IntType() if integral else RealType()
        constants.append(StateVar(time_name, tuple(sig), kind, span=action.span))
    values: list[Assignment] = []
    for owner, graph in graphs.items():
        for (f, t), length in graph.times.items():
            args = tuple(Ref(x) for x in ((owner,) if owner is not None else ()) + (f, t))
            values.append(Assignment(Ref(reach_name, args), Lit(True)))
            if time_name is not None:
                number = Lit(int(length)) if integral else Lit(length)
                values.append(Assignment(Ref(time_name, args), number))
    new_action = _closed_action(move, reach_name, time_name, sig_refs)
    methods = {m.name: m for m in model.domain.methods}
    rewritten: dict[str, Chronicle] = {}
    removed: set[str] = set()
    directs = [m for m in goto.methods if m.kind == "direct" and m.move == move.name]
    for gm in goto.methods:
        if gm.move != move.name:
            continue
        if gm.kind == "then":
            rewritten[gm.method.name] = _then_to_direct(gm, analysis)
        elif gm.kind == "after":
            if directs:
                removed.add(gm.method.name)
            else:
                rewritten[gm.method.name] = _after_to_direct(gm, analysis)
    new_methods = tuple(
        rewritten.get(m.name, m) for m in model.domain.methods if m.name not in removed
    )
    domain = model.domain
    out = with_domain(
        model,
        constants=(*domain.constants, *constants),
        actions=tuple(new_action if a.name == action.name else a for a in domain.actions),
        methods=new_methods,
    )
    out = replace(out, problem=replace(out.problem, values=(*out.problem.values, *values)))
    arrived = next(iter(goto.of_kind("arrived")), None)
    inverse = ClosureInverse(
        move=move,
        goto=goto,
        graphs=graphs,
        rewritten={n: methods[n] for n in rewritten},
        removed={n: methods[n] for n in removed},
        direct=directs[0] if directs else None,
        arrived=arrived,
    )
    pairs = sum(len(g.times) for g in graphs.values())
    edges = sum(len(g.edges) for g in graphs.values())
    changed = ", ".join(sorted(rewritten)) or "none"
    gone = ", ".join(sorted(removed)) or "none"
    summary = (
        f"{edges} edges closed into {pairs} moves with the shortest durations "
        f"({reach_name}{', ' + time_name if time_name else ''}); {goto.task.name} now reaches "
        f"its target in one move (one move instead of a chain: {changed}; dropped: {gone})"
    )
    return out, inverse, summary


def _closed_action(move: Move, reach: str, time: str | None, sig: tuple[Expr, ...]) -> Chronicle:
    action = move.action
    context_edge = set(map(id, move.edge))
    conditions = [c for c in action.conditions if id(c.expr) not in context_edge]
    conditions.append(Condition(at(Ref("start")), Ref(reach, sig)))
    constraints: list[Constraint] = []
    for constraint in action.constraints:
        if id(constraint.expr) in context_edge:
            continue
        if time is not None and _is_duration(constraint):
            constraints.append(Constraint(Op("==", (Ref("duration"), Ref(time, sig)))))
            continue
        constraints.append(constraint)
    return replace(action, conditions=tuple(conditions), constraints=tuple(constraints))


def _is_duration(constraint: Constraint) -> bool:
    expr = constraint.expr
    return isinstance(expr, Op) and expr.op == "==" and Ref("duration") in expr.args


def _then_to_direct(gm: GotoMethod, analysis: Analysis) -> Chronicle:
    """``[A(o, f, i) ; g(o, t)]`` as ``[A(o, f, t)]``: the move goes to the target."""
    method = gm.method
    assert gm.step is not None and gm.move_label is not None
    mapping = {gm.step: Ref(gm.target)}
    subtasks = tuple(
        replace(s, args=tuple(substitute(a, mapping) for a in s.args))
        for s in method.subtasks
        if s.label == gm.move_label
    )
    conditions = tuple(replace(c, expr=substitute(c.expr, mapping)) for c in method.conditions)
    params = tuple(p for p in method.params if p.name != gm.step)
    order = orderings(method, analysis.table)
    constraints = tuple(c for c in method.constraints if c not in order.orderings)
    return replace(
        method, params=params, subtasks=subtasks, conditions=conditions, constraints=constraints
    )


def _after_to_direct(gm: GotoMethod, analysis: Analysis) -> Chronicle:
    """``[g(o, i) ; A(o, i, t)]`` as ``[A(o, i, t)]``: the move leaves from where it is."""
    method = gm.method
    subtasks = tuple(s for s in method.subtasks if s.label == gm.move_label)
    order = orderings(method, analysis.table)
    constraints = tuple(c for c in method.constraints if c not in order.orderings)
    return replace(method, subtasks=subtasks, constraints=constraints)


# --------------------------------------------------------------------- mapping back


@dataclass(frozen=True)
class ClosureInverse:
    """Each move along the closure back to the moves of its shortest path, in the
    original recursion of the go-to task."""

    move: Move
    goto: Goto
    graphs: dict[str | None, Graph]
    rewritten: dict[str, Chronicle]
    """Methods of the go-to task that were rewritten, as they were (by name)."""
    removed: dict[str, Chronicle]
    direct: GotoMethod | None
    arrived: GotoMethod | None

    def apply(self, plan: Plan) -> Plan:
        return _Mapping(self, plan).run()


class _Mapping:
    """One plan through a :class:`ClosureInverse` (fresh ids, the small step, new no-ops)."""

    def __init__(self, inverse: ClosureInverse, plan: Plan) -> None:
        self.inv = inverse
        self.move = inverse.move
        self.goto = inverse.goto
        self.plan = plan
        self.ids = Ids.of(plan)
        self.extra: list[TimedAction] = []
        routes = {a.id: self.route(a) for a in plan.actions if a.name == self.move.name}
        longest = max((len(r) - 1 for r in routes.values()), default=1)
        self.step = event_gap(plan) / (2 * longest + 2)
        self.expanded = {a.id: self.expand(a, routes[a.id]) for a in plan.actions if a.id in routes}

    def run(self) -> Plan:
        actions: list[TimedAction] = []
        for action in self.plan.actions:
            actions.extend(self.expanded.get(action.id, [action]))
        roots = map_nodes(self.plan.decomposition, self.node)
        actions.extend(self.extra)
        ordered = tuple(sorted(actions, key=lambda a: (a.start, a.id)))
        return Plan(ordered, renumber(roots))

    # -- the moves -------------------------------------------------------------------

    def graph(self, obj: str) -> Graph:
        graphs = self.inv.graphs
        return graphs[None] if None in graphs else graphs[obj]

    def roles(self, action: TimedAction) -> tuple[str, str, str]:
        names = [p.name for p in self.move.action.params]
        role = dict(zip(names, action.arguments, strict=False))
        return role[self.move.obj], role[self.move.src], role[self.move.dst]

    def args(self, obj: str, src: str, dst: str) -> tuple[str, ...]:
        role = {self.move.obj: obj, self.move.src: src, self.move.dst: dst}
        return tuple(role[p.name] for p in self.move.action.params)

    def route(self, action: TimedAction) -> tuple[str, ...]:
        obj, src, dst = self.roles(action)
        return self.graph(obj).paths.get((src, dst), (src, dst))

    def expand(self, action: TimedAction, route: tuple[str, ...]) -> list[TimedAction]:
        """The moves of the shortest path, each just after the one before."""
        obj, src, dst = self.roles(action)
        graph = self.graph(obj)
        if len(route) == 2 and graph.edges.get((src, dst)) == action.duration:
            return [action]
        out: list[TimedAction] = []
        clock = action.start
        for a, b in pairwise(route):
            length = graph.edges[(a, b)]
            hop = TimedAction(
                self.ids.fresh(action.id),
                clock,
                length,
                action.name,
                self.args(obj, a, b),
                self.move.action,
            )
            out.append(hop)
            clock += length + self.step
        return out

    # -- the decomposition ----------------------------------------------------------

    def node(self, node: DecompositionNode) -> DecompositionNode:
        if node.task != self.goto.task.name or node.method is None:
            return node
        leaf = next((c for c in node.children if c.action in self.expanded), None)
        if leaf is None or leaf.action is None:
            return node
        hops = self.expanded[leaf.action]
        by_name = {m.method.name: m for m in self.goto.methods}
        if node.method in self.inv.rewritten:
            original = by_name[node.method]
            if original.kind == "then":
                return self.then_chain(node, original, hops)
            return self.after_chain(node, original, hops)
        direct = self.inv.direct
        if direct is not None and node.method == direct.method.name:
            if len(hops) == 1 and hops[0].id == leaf.action:
                return node
            recursive = next(
                (m for m in self.goto.methods if m.kind == "after" and m.move == self.move.name),
                None,
            )
            return node if recursive is None else self.after_chain(node, recursive, hops)
        return node

    def leaf(self, label: str, hop: TimedAction) -> DecompositionNode:
        return DecompositionNode("", label, hop.name, hop.arguments, action=hop.id)

    def task_args(self, node: DecompositionNode, target: str) -> tuple[str, ...]:
        args = list(node.arguments)
        args[self.goto.target] = target
        return tuple(args)

    @staticmethod
    def method_args(method: Chronicle, values: dict[str, str]) -> tuple[str, ...]:
        return tuple(values[p.name] for p in (*method.params, *method.variables))

    @staticmethod
    def refines(gm: GotoMethod, task_args: tuple[str, ...]) -> dict[str, str]:
        assert gm.method.task is not None
        names = [bare_name(a) for a in gm.method.task.args]
        return {n: v for n, v in zip(names, task_args, strict=True) if n is not None}

    def then_chain(
        self, node: DecompositionNode, gm: GotoMethod, hops: list[TimedAction]
    ) -> DecompositionNode:
        """``g(o, t) → m [A(h0, h1), g(o, t) → m [A(h1, h2), ... g(o, t) → arrived]]``."""
        assert gm.step is not None and gm.src is not None
        assert gm.move_label is not None and gm.task_label is not None
        tail = self.arrived(node.arguments, gm.task_label, hops[-1].end + self.step / 2)
        for hop in reversed(hops):
            _, a, b = self.roles(hop)
            values = {**self.refines(gm, node.arguments), gm.src: a, gm.step: b}
            tail = DecompositionNode(
                "",
                gm.task_label,
                node.task,
                node.arguments,
                gm.method.name,
                self.method_args(gm.method, values),
                (self.leaf(gm.move_label, hop), tail),
            )
        return replace(tail, label=node.label)

    def after_chain(
        self, node: DecompositionNode, gm: GotoMethod, hops: list[TimedAction]
    ) -> DecompositionNode:
        """``g(o, t) → m [g(o, h_{k-1}) → ..., A(h_{k-1}, t)]``, innermost a direct move (or
        the object already at the first place)."""
        assert gm.step is not None and gm.move_label is not None and gm.task_label is not None
        direct = self.inv.direct
        inner: DecompositionNode | None = None
        for index, hop in enumerate(hops):
            _, a, b = self.roles(hop)
            args = self.task_args(node, b)
            if index == 0 and direct is not None:
                assert direct.src is not None and direct.move_label is not None
                values = {**self.refines(direct, args), direct.src: a}
                inner = DecompositionNode(
                    "",
                    gm.task_label,
                    node.task,
                    args,
                    direct.method.name,
                    self.method_args(direct.method, values),
                    (self.leaf(direct.move_label, hop),),
                )
                continue
            if inner is None:  # no direct method: the object is already at h0
                inner = self.arrived(
                    self.task_args(node, a), gm.task_label, hop.start - self.step / 2
                )
            values = {**self.refines(gm, args), gm.step: a}
            inner = DecompositionNode(
                "",
                gm.task_label,
                node.task,
                args,
                gm.method.name,
                self.method_args(gm.method, values),
                (inner, self.leaf(gm.move_label, hop)),
            )
        assert inner is not None
        return replace(inner, label=node.label)

    def arrived(self, task_args: tuple[str, ...], label: str, when: Fraction) -> DecompositionNode:
        """The go-to task already at its target: the empty method, or the no-op action at
        ``when``."""
        gm = self.inv.arrived
        assert gm is not None
        values = self.refines(gm, task_args)
        children: tuple[DecompositionNode, ...] = ()
        if gm.move is not None:
            call = gm.method.subtasks[0]
            args = tuple(values[bare_name(a) or ""] for a in call.args)
            base = self.plan.actions[0].id if self.plan.actions else "a"
            noop = TimedAction(self.ids.fresh(base), when, Fraction(0), call.task, args)
            self.extra.append(noop)
            children = (DecompositionNode("", call.label or "t1", call.task, args, action=noop.id),)
        return DecompositionNode(
            "",
            label,
            self.goto.task.name,
            task_args,
            gm.method.name,
            self.method_args(gm.method, values),
            children,
        )
