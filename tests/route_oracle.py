"""A brute-force optimum for tiny missions, written apart from toolchain.routes: every simple
route of every group, every assignment of what the walks need to the robots, in every
order, each robot doing its jobs as early as it can (one shortest move before a job, one
tick between dependent events, as Aries schedules them), then each robot of the objective
moving to its place (one shortest move, one tick after its last job); every unsecured
obstacle at a place secured before the humans walk to or from it. Exponential: for a
handful of needs only."""

from __future__ import annotations

import functools
import itertools
from fractions import Fraction

import networkx as nx

from toolchain.mission import Mission

TICK = Fraction(1, 10)


def _moves(mission: Mission, kind: str) -> dict[str, dict[str, int]]:
    graph = nx.Graph()
    graph.add_nodes_from(loc.name for loc in mission.locations)
    for e in mission.edges_for(kind):
        graph.add_edge(e.a, e.b, weight=mission.duration(kind, e))
    return {a: dict(d) for a, d in nx.all_pairs_dijkstra_path_length(graph)}


@functools.cache
def optimum(mission: Mission) -> Fraction:
    """The smallest makespan, in time units with ticks, over the plans described above
    (remembered: several test modules ask it of the same missions)."""
    at_place: dict[str, list] = {}  # type: ignore[type-arg]
    for o in mission.unsecured_obstacles:
        at_place.setdefault(o.at, []).append(o)
    best = _optimum(mission, at_place)
    assert best is not None, "no plan"
    return best


def _optimum(mission: Mission, blocking: dict) -> Fraction | None:  # type: ignore[type-arg]
    """The optimum when every obstacle of ``blocking[place]`` must be secured before a walk
    to or from the place."""
    robots = list(mission.robots)
    kinds = {r.name: r.kind for r in robots}
    groups = [
        (g.vehicle, mission.vehicle(g.vehicle).at, g.at)
        for g in mission.objective
        if g.vehicle not in kinds
    ]
    goals = {g.vehicle: g.at for g in mission.objective if g.vehicle in kinds}
    moves = {k.name: _moves(mission, k.name) for k in mission.robot_kinds}

    def routes(who: str, start: str, goal: str) -> list[list[str]]:
        kind = mission.kind_of(who)
        graph = nx.Graph([e.ends for e in mission.edges_for(kind)])
        if start == goal:
            return [[start]]
        return [list(p) for p in nx.all_simple_paths(graph, start, goal)]

    best: Fraction | None = None
    for chosen in itertools.product(*(routes(*g) for g in groups)):
        hop_needs: list[list[list[tuple]]] = []  # group -> hop -> needs
        needs: list[tuple] = []
        for path in chosen:
            per_hop = []
            for i, (f, t) in enumerate(itertools.pairwise(path)):
                edge = mission.edge(f, t)
                here = [
                    ("explore", mode, edge)
                    for mode in ("air", "ground")
                    if not mission.is_explored(edge, mode)  # type: ignore[arg-type]
                ]
                for place in (f, t) if i == 0 else (t,):
                    here += [("secure", o) for o in blocking.get(place, ())]
                per_hop.append(here)
                needs += [n for n in here if n not in needs]
            hop_needs.append(per_hop)
        for found in _all_schedules(mission, robots, moves, needs):
            if found is None:
                continue
            ends, state = found
            makespan = max(ends.values(), default=Fraction(0))
            arrivals = [_arrival(moves[kinds[r]], *state[r], goal) for r, goal in goals.items()]
            if None in arrivals:
                continue
            makespan = max([makespan, *arrivals])  # type: ignore[list-item]
            for (who, _, _), path, per_hop in zip(groups, chosen, hop_needs, strict=True):
                time = Fraction(0)
                for i, (f, t) in enumerate(itertools.pairwise(path)):
                    start = time if i == 0 else time + TICK
                    for n in per_hop[i]:
                        start = max(start, ends[n] + TICK)
                    time = start + mission.duration(mission.kind_of(who), (f, t))
                makespan = max(makespan, time)
            if best is None or makespan < best:
                best = makespan
    return best


def _arrival(moves: dict, at: str, free: Fraction, goal: str) -> Fraction | None:  # type: ignore[type-arg]
    """When a robot at ``at`` from ``free`` on reaches ``goal`` by one shortest move."""
    if at == goal:
        return Fraction(0)  # there already: its last job's end is counted
    d = moves[at].get(goal)
    return None if d is None else free + d


def _all_schedules(mission, robots, moves, needs):  # type: ignore[no-untyped-def]
    """The end time of every need and where each robot is then, free from when, for every
    way of doing them (None for impossible ones)."""
    occupying = []
    ends0: dict = {}
    for n in needs:
        if n[0] == "secure" and not mission.obstacle_type(n[1].type).on_site:
            able = [r for r in robots if r.kind in mission.obstacle_type(n[1].type).secured_by]
            if not able:
                yield None
                return
            ends0[n] = Fraction(mission.obstacle_type(n[1].type).secure_duration)
        else:
            occupying.append(n)

    def options(n, robot):  # (start place, end place, minutes)
        kind = mission.kind_of(robot)
        if n[0] == "explore":
            _, mode, edge = n
            if mode not in kind.explores or not mission.can_use(kind, edge):
                return []
            minutes = mission.explore_duration(kind, edge)
            return [(edge.a, edge.b, minutes), (edge.b, edge.a, minutes)]
        obstacle = n[1]
        otype = mission.obstacle_type(obstacle.type)
        if robot.kind not in otype.secured_by:
            return []
        return [(obstacle.at, obstacle.at, otype.secure_duration)]

    state = {r.name: (r.at, Fraction(0)) for r in robots}  # where, free from

    # A robot's jobs depend on nothing but its own earlier jobs: each way of doing the needs
    # is an ordered list of jobs per robot (the first robot's, then the next one's, ...),
    # each met once (not once per interleaving of the robots' lists).
    def extend(i: int, left: list, ends: dict):  # type: ignore[no-untyped-def]
        if i == len(robots):
            if not left:
                yield dict(ends), dict(state)
            return
        robot = robots[i]
        yield from extend(i + 1, left, ends)  # robot i does nothing more
        at, free = state[robot.name]
        for n in left:
            rest = [m for m in left if m is not n]
            for a, b, minutes in options(n, robot):
                if at == a:
                    start = free
                else:
                    d = moves[robot.kind][at].get(a)
                    if d is None:
                        continue
                    start = free + d + TICK
                end = start + minutes
                state[robot.name] = (b, end + TICK)
                ends[n] = end
                yield from extend(i, rest, ends)  # robot i's next job, or none
                del ends[n]
                state[robot.name] = (at, free)

    yield from extend(0, occupying, ends0)
