"""Candidate routes of a human group, best bound first: every simple route whose lower bound
is below a limit, or as many as a cap allows (then the set is not *closed*)."""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from fractions import Fraction

import networkx as nx

from toolchain.routes.bounds import NEVER, Bounds
from toolchain.routes.problem import TICKS, Group, Hop

ROUTE_CAP = 400
"""At most this many routes per group go into the route model (more would make it slow to
render and to solve); past it, the verdict says `optimal among K routes` at best."""

EXPANSION_CAP = 200_000
"""At most this many partial routes are extended while looking for candidates."""


@dataclass(frozen=True)
class Route:
    """A simple route of a group, its hops and its lower bound (time units)."""

    group: Group
    hops: tuple[Hop, ...]
    bound: Fraction

    @property
    def locations(self) -> tuple[str, ...]:
        return (self.group.start, *(h.t for h in self.hops))

    @property
    def walking(self) -> int:
        return sum(h.walk for h in self.hops)

    def __str__(self) -> str:
        return " → ".join(self.locations)


@dataclass(frozen=True)
class Candidates:
    """Routes of one group in increasing bound. ``closed``: every route of the group that is
    not listed has a bound of at least ``limit`` (time units; None: there is none)."""

    group: Group
    routes: tuple[Route, ...]
    closed: bool
    limit: Fraction | None

    @property
    def best_bound(self) -> Fraction | None:
        """A lower bound on the group's arrival in any plan (None: no plan exists)."""
        first = self.routes[0].bound if self.routes else None
        return min((b for b in (first, self.limit) if b is not None), default=None)


def remaining(bounds: Bounds, group: Group) -> dict[str, int]:
    """For each location, a lower bound in ticks from arriving there to arriving at the
    goal: the walks left, each one tick after the one before."""
    graph = bounds.problem.walkable(group)
    if group.goal not in graph:
        return {}
    found = nx.single_source_dijkstra_path_length(
        graph, group.goal, weight=lambda a, b, d: TICKS * d["weight"] + 1
    )
    return {place: int(t) for place, t in found.items()}


def candidates(
    bounds: Bounds,
    group: Group,
    below: Fraction | None = None,
    cap: int = ROUTE_CAP,
    *,
    tight: bool = True,
    expansions: int = EXPANSION_CAP,
) -> Candidates:
    """The group's simple routes with a bound below ``below`` (all, when None), best first,
    at most ``cap`` of them; bounds are ``Bounds.strict`` (``tight``) or ``Bounds.bound``.

    Best-first search over partial routes: a partial route's key (its cheap bound plus
    ``remaining``) never exceeds the bound of a route extending it, so once the smallest key
    reaches ``below``, every route not yet listed has a bound of at least ``below``."""
    limit = NEVER if below is None else _ticks(below)
    if group.start == group.goal:
        return Candidates(group, (Route(group, (), Fraction(0)),), True, below)
    rest = remaining(bounds, group)
    if group.start not in rest:  # no route at all
        return Candidates(group, (), True, None)
    problem = bounds.problem
    graph = problem.walkable(group)
    found: list[tuple[int, Route]] = []
    counter = 0
    heap: list[tuple[int, int, int, tuple[str, ...], tuple[Hop, ...]]] = [
        (rest[group.start] - 1, 0, 0, (group.start,), ())
    ]
    closed = True
    while heap:
        key, _, arrived, path, hops = heap[0]
        if key >= limit:
            break
        heapq.heappop(heap)
        if path[-1] == group.goal:
            value = bounds.tight(hops) if tight else arrived
            if tight and value < limit:
                value = bounds.strict(hops)
            if value < limit:
                if len(found) >= cap:  # one route too many: the set is not closed
                    closed = False
                    heapq.heappush(heap, (value, 0, arrived, path, hops))
                    break
                found.append((value, Route(group, hops, Fraction(value, TICKS))))
            continue
        expansions -= 1
        if expansions < 0:
            heapq.heappush(heap, (key, 0, arrived, path, hops))
            closed = False
            break
        for there in graph.neighbors(path[-1]):
            if there in path or there not in rest:
                continue
            hop = problem.hop(group, path[-1], there, not hops)
            after = bounds.advance(arrived, hop, not hops)
            if after >= NEVER:
                continue  # a need nobody can meet
            counter += 1
            heapq.heappush(
                heap, (after + rest[there], counter, after, (*path, there), (*hops, hop))
            )
    routes = tuple(r for _, r in sorted(found, key=lambda x: x[0]))
    if closed:  # every route left out has a bound of at least `below` (or makes no plan)
        return Candidates(group, routes, True, below)
    return Candidates(group, routes, False, Fraction(min(limit, heap[0][0]), TICKS))


def _ticks(time: Fraction) -> int:
    return -(-time.numerator * TICKS // time.denominator)  # rounded up
