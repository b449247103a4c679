"""The route view of a mission: human groups, robots, what each hop of a route needs done
first (explorations, securings), and the robots' travel times (move-only shortest paths for
plans, the fastest journeys for bounds)."""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property

import networkx as nx

from toolchain.mission import Edge, Kind, Mission, Mode, Obstacle, Vehicle
from toolchain.mission.model import MODES

TICKS = 10
"""Aries's time scale: ticks per time unit. Dependent events are one tick apart (a condition
reads an effect from one tick after it on), so makespans, bounds and verdicts are compared
in ticks, the measure Aries optimizes (docs/model.md, "The route model")."""

EPSILON = Fraction(1, TICKS)
"""One tick, in time units."""


@dataclass(frozen=True)
class Explore:
    """A need: ``edge`` explored in ``mode`` (either way)."""

    edge: Edge
    mode: Mode

    def __str__(self) -> str:
        return f"explore {self.edge} ({self.mode})"


@dataclass(frozen=True)
class Secure:
    """A need: ``obstacle`` secured."""

    obstacle: Obstacle

    def __str__(self) -> str:
        return f"secure {self.obstacle.name} at {self.obstacle.at}"


Need = Explore | Secure


@dataclass(frozen=True)
class Group:
    """Humans with an objective: who, of which kind, from where to where."""

    name: str
    kind: Kind
    start: str
    goal: str


@dataclass(frozen=True)
class Hop:
    """One walk of a route and what must be done before it starts."""

    f: str
    t: str
    edge: Edge
    walk: int
    needs: tuple[Need, ...]


class RouteProblem:
    """The facts of a mission that routes, bounds and the heuristic read."""

    def __init__(self, mission: Mission) -> None:
        self.mission = mission
        self.groups = tuple(
            Group(g.vehicle, mission.kind_of(g.vehicle), mission.vehicle(g.vehicle).at, g.at)
            for g in mission.objective
            if not mission.kind_of(g.vehicle).robot
        )
        self.robots: tuple[Vehicle, ...] = mission.robots
        self.goals: dict[str, str] = {
            g.vehicle: g.at for g in mission.objective if mission.kind_of(g.vehicle).robot
        }
        """Robots with a place to reach in the objective, and that place."""
        self._blocking: dict[str, tuple[Obstacle, ...]] = {}
        """The unsecured obstacles at each place: a walk to or from it needs every one
        secured (the paper's templates refuse a place with several; docs/model.md)."""
        for o in mission.unsecured_obstacles:
            self._blocking[o.at] = (*self._blocking.get(o.at, ()), o)
        self._moves: dict[tuple[str, str], dict[str, int]] = {}
        self._hops: dict[tuple[str, str, str, bool], Hop] = {}
        self._able: dict[Need, tuple[Vehicle, ...]] = {}
        self._kinds: dict[str, Kind] = {}
        self._fastest: dict[tuple[str, str], dict[str, int]] = {}
        self._fast_graphs: dict[str, nx.Graph] = {}
        self._explore: dict[tuple[str, str, str], int] = {}

    # ------------------------------------------------------------------ robots

    def kind(self, robot: Vehicle) -> Kind:
        if robot.name not in self._kinds:
            self._kinds[robot.name] = self.mission.kind_of(robot)
        return self._kinds[robot.name]

    def explore_minutes(self, kind: Kind, edge: Edge) -> int:
        """``Mission.explore_duration``, remembered (the heuristic asks it often)."""
        key = (kind.name, edge.a, edge.b)
        if key not in self._explore:
            self._explore[key] = self.mission.explore_duration(kind, edge)
        return self._explore[key]

    @cached_property
    def moves_only(self) -> bool:
        """No robot explores faster than it moves: one move of the complete graph is then a
        fastest way between two places (else an exploration is a faster move, which the route
        model's ``reach`` does not take, and it proves nothing)."""
        return all(k.explore_speed <= k.speed for k in self.mission.robot_kinds if k.explores)

    def move(self, kind: Kind, a: str, b: str) -> int | None:
        """Minutes of ``kind``'s shortest move from ``a`` to ``b`` (None: no way)."""
        if a == b:
            return 0
        key = (kind.name, a)
        if key not in self._moves:
            graph = nx.Graph()
            graph.add_weighted_edges_from(
                (e.a, e.b, self.mission.duration(kind, e)) for e in self.mission.edges_for(kind)
            )
            self._moves[key] = (
                nx.single_source_dijkstra_path_length(graph, a) if a in graph else {a: 0}
            )
        found = self._moves[key].get(b)
        return None if found is None else int(found)

    def journey(self, robot: Vehicle, to: str) -> int | None:
        """A lower bound on the minutes ``robot`` needs to get from its start to ``to`` by any
        actions: each edge at the faster of moving and exploring it (None: never)."""
        return self.fastest(robot, robot.at, to)

    def fastest(self, robot: Vehicle, a: str, b: str) -> int | None:
        """A lower bound on the minutes ``robot`` needs from ``a`` to ``b`` by any actions
        (each edge at the faster of moving and exploring it; None: never)."""
        if a == b:
            return 0
        kind = self.kind(robot)
        key = (kind.name, a)
        if key not in self._fastest:
            self._fastest[key] = (
                nx.single_source_dijkstra_path_length(self._fast_graph(kind), a)
                if a in self._fast_graph(kind)
                else {a: 0}
            )
        found = self._fastest[key].get(b)
        return None if found is None else int(found)

    def _fast_graph(self, kind: Kind) -> nx.Graph:
        if kind.name not in self._fast_graphs:
            graph = nx.Graph()
            for e in self.mission.edges_for(kind):
                minutes = self.mission.duration(kind, e)
                if kind.explores:
                    minutes = min(minutes, self.mission.explore_duration(kind, e))
                graph.add_edge(e.a, e.b, weight=minutes)
            self._fast_graphs[kind.name] = graph
        return self._fast_graphs[kind.name]

    def explorers(self, need: Explore) -> tuple[Vehicle, ...]:
        """The robots able to meet an exploration need."""
        if need not in self._able:
            self._able[need] = tuple(
                r
                for r in self.robots
                if need.mode in self.kind(r).explores and self.mission.can_use(r.kind, need.edge)
            )
        return self._able[need]

    def securers(self, need: Secure) -> tuple[Vehicle, ...]:
        """The robots able to secure the need's obstacle."""
        if need not in self._able:
            kinds = self.mission.obstacle_type(need.obstacle.type).secured_by
            self._able[need] = tuple(r for r in self.robots if r.kind in kinds)
        return self._able[need]

    def able(self, need: Need) -> tuple[Vehicle, ...]:
        return self.explorers(need) if isinstance(need, Explore) else self.securers(need)

    def occupies(self, need: Need) -> bool:
        """Whether meeting ``need`` holds a robot (all but securing from a distance)."""
        return isinstance(need, Explore) or self.on_site(need.obstacle)

    @cached_property
    def classes(self) -> tuple[int, ...]:
        """Identical robots (same kind, same place, same place to reach in the objective, if
        any) share a class number."""
        seen: dict[tuple[str, str, str | None], int] = {}
        return tuple(
            seen.setdefault((r.kind, r.at, self.goals.get(r.name)), len(seen)) for r in self.robots
        )

    def secure_minutes(self, obstacle: Obstacle) -> int:
        return self.mission.obstacle_type(obstacle.type).secure_duration

    def on_site(self, obstacle: Obstacle) -> bool:
        return self.mission.obstacle_type(obstacle.type).on_site

    # ------------------------------------------------------------------ routes

    def walkable(self, group: Group) -> nx.Graph:
        """The edges ``group`` may walk, weighted by its walking minutes."""
        graph = nx.Graph()
        graph.add_node(group.start)
        for e in self.mission.edges_for(group.kind):
            graph.add_edge(e.a, e.b, weight=self.mission.duration(group.kind, e), edge=e)
        return graph

    def hop(self, group: Group, f: str, t: str, first: bool) -> Hop:
        """The walk ``f`` → ``t`` and its needs: the edge explored in each mode it lacks, and
        every unsecured obstacle at ``t`` (and at ``f`` for a route's first hop: later hops
        start where the previous one's needs were met)."""
        key = (group.name, f, t, first)
        if key in self._hops:
            return self._hops[key]
        edge = self.mission.edge(f, t)
        needs: list[Need] = [
            Explore(edge, mode) for mode in MODES if not self.mission.is_explored(edge, mode)
        ]
        for place in (f, t) if first else (t,):
            needs += [Secure(o) for o in self._blocking.get(place, ())]
        hop = Hop(f, t, edge, self.mission.duration(group.kind, edge), tuple(needs))
        self._hops[key] = hop
        return hop

    def hops(self, group: Group, locations: tuple[str, ...]) -> tuple[Hop, ...]:
        return tuple(
            self.hop(group, f, t, i == 0) for i, (f, t) in enumerate(itertools.pairwise(locations))
        )
