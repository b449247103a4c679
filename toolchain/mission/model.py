"""The mission model: frozen dataclasses for a validated mission, and the derived quantities
(durations, usable and blocked edges, shortest-travel complete graphs) that templates need.

Conventions
-----------
* Names are plain strings; references (``Vehicle.kind``, ``Edge.a``…) hold the name.
* Lengths are in the mission's length unit, speeds in length units per time unit, and every
  duration is a whole number of time units (minutes by default), rounded up. Arithmetic is
  exact (:class:`fractions.Fraction`), so ``3 * 4 = 12`` never becomes 12.000000001 → 13.
* Tuples keep file order; ``Edge.kinds`` and ``ObstacleType.secured_by`` follow the order of
  ``Mission.kinds``; ``Mission.obstacle_types`` lists every parent before its children.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cached_property
from typing import Literal, Protocol, TypeVar

import networkx as nx

Move = Literal["walk", "fly", "roll"]
Mode = Literal["air", "ground"]
MOVES: tuple[Move, ...] = ("walk", "fly", "roll")
MODES: tuple[Mode, ...] = ("air", "ground")
ROOT_OBSTACLE = "Obstacle"


@dataclass(frozen=True)
class Units:
    """What one unit means: ``length`` in metres, ``time`` in minutes."""

    length: Fraction = Fraction(1)
    time: Fraction = Fraction(1)


@dataclass(frozen=True)
class Location:
    name: str
    x: float | None = None
    y: float | None = None


@dataclass(frozen=True)
class Edge:
    """An undirected edge; ``kinds`` are the vehicle kinds allowed on it."""

    a: str
    b: str
    length: Fraction
    kinds: tuple[str, ...]

    @property
    def ends(self) -> tuple[str, str]:
        return (self.a, self.b)

    def joins(self, a: str, b: str) -> bool:
        return {a, b} == {self.a, self.b}

    def touches(self, location: str) -> bool:
        return location in (self.a, self.b)

    def other(self, location: str) -> str:
        """The far end seen from ``location`` (one of the ends)."""
        if not self.touches(location):
            raise ValueError(f"{location} is not an end of edge {self}")
        return self.b if location == self.a else self.a

    def __str__(self) -> str:
        return f"{self.a}–{self.b}"


@dataclass(frozen=True)
class Kind:
    """A vehicle kind: how it moves, whether it is a robot, and how it explores."""

    name: str
    move: Move
    robot: bool
    speed: Fraction
    explore_speed: Fraction
    explores: tuple[Mode, ...] = ()

    @property
    def air(self) -> bool:
        return "air" in self.explores

    @property
    def ground(self) -> bool:
        return "ground" in self.explores


@dataclass(frozen=True)
class Vehicle:
    name: str
    kind: str
    at: str


@dataclass(frozen=True)
class ObstacleType:
    """A type in the hierarchy under ``Obstacle``, with inherited values already resolved."""

    name: str
    parent: str
    secured_by: tuple[str, ...]
    secure_duration: int
    on_site: bool = True


@dataclass(frozen=True)
class Obstacle:
    name: str
    type: str
    at: str
    secured: bool = False


@dataclass(frozen=True)
class Battery:
    """One robot's battery, in the mission's battery unit (whole numbers: no tolerance).

    ``move``, ``explore`` and ``secure`` are consumptions per time unit of the activity;
    ``move_per_length`` and ``explore_per_length``, when given, are per length unit instead
    (they replace ``move`` / ``explore``). A recharge always fills the battery and takes
    ``recharge_duration`` time units."""

    capacity: int
    reserve: int
    initial: int
    move: Fraction = Fraction(0)
    explore: Fraction = Fraction(0)
    secure: Fraction = Fraction(0)
    move_per_length: Fraction | None = None
    explore_per_length: Fraction | None = None
    recharge_duration: int = 0


@dataclass(frozen=True)
class Batteries:
    """The mission's batteries: each robot's (robots not named have none), where robots
    recharge, and the unit the numbers are in (a label)."""

    robots: tuple[tuple[str, Battery], ...]
    charging: tuple[str, ...] = ()
    unit: str = "Wh"

    def of(self, robot: str) -> Battery | None:
        return next((b for name, b in self.robots if name == robot), None)


@dataclass(frozen=True)
class Goal:
    """Where a vehicle (a human group) must be at the end."""

    vehicle: str
    at: str


class _Named(Protocol):
    @property
    def name(self) -> str: ...


_N = TypeVar("_N", bound=_Named)


def _find(items: Iterable[_N], name: str, what: str) -> _N:
    for item in items:
        if item.name == name:
            return item
    raise KeyError(f"unknown {what} {name!r}")


@dataclass(frozen=True)
class Mission:
    name: str
    units: Units
    locations: tuple[Location, ...]
    kinds: tuple[Kind, ...]
    edges: tuple[Edge, ...]
    vehicles: tuple[Vehicle, ...]
    obstacle_types: tuple[ObstacleType, ...] = ()
    obstacles: tuple[Obstacle, ...] = ()
    explored_air: tuple[Edge, ...] = ()
    explored_ground: tuple[Edge, ...] = ()
    objective: tuple[Goal, ...] = ()
    minimize: tuple[str, ...] = ("makespan",)
    """The criteria, most important first (``[objective] minimize``; toolchain/objective.py)."""
    batteries: Batteries | None = None
    file: str = field(default="", compare=False)

    # ------------------------------------------------------------------ lookups

    def location(self, name: str) -> Location:
        return _find(self.locations, name, "location")

    def kind(self, ref: str | Kind) -> Kind:
        return ref if isinstance(ref, Kind) else _find(self.kinds, ref, "kind")

    def vehicle(self, name: str) -> Vehicle:
        return _find(self.vehicles, name, "vehicle")

    def kind_of(self, vehicle: str | Vehicle) -> Kind:
        return self.kind(
            vehicle.kind if isinstance(vehicle, Vehicle) else self.vehicle(vehicle).kind
        )

    def obstacle_type(self, name: str) -> ObstacleType:
        return _find(self.obstacle_types, name, "obstacle type")

    @cached_property
    def _edge_index(self) -> dict[frozenset[str], Edge]:
        return {frozenset(e.ends): e for e in self.edges}

    def edge(self, a: str | Edge | tuple[str, str], b: str | None = None) -> Edge:
        """The edge between two locations, in either order: ``edge("L1", "L5")``."""
        if isinstance(a, Edge):
            return a
        x, y = (a, b) if isinstance(a, str) else a
        if y is None:
            raise TypeError("edge() takes an Edge, a pair of locations or two locations")
        try:
            return self._edge_index[frozenset((x, y))]
        except KeyError:
            raise KeyError(f"no edge between {x!r} and {y!r}") from None

    # ------------------------------------------------------------------ groups

    @property
    def robot_kinds(self) -> tuple[Kind, ...]:
        return tuple(k for k in self.kinds if k.robot)

    @property
    def human_kinds(self) -> tuple[Kind, ...]:
        return tuple(k for k in self.kinds if not k.robot)

    @property
    def robots(self) -> tuple[Vehicle, ...]:
        return tuple(v for v in self.vehicles if self.kind_of(v).robot)

    @property
    def humans(self) -> tuple[Vehicle, ...]:
        return tuple(v for v in self.vehicles if not self.kind_of(v).robot)

    @property
    def unsecured_obstacles(self) -> tuple[Obstacle, ...]:
        return tuple(o for o in self.obstacles if not o.secured)

    def goal(self, vehicle: str) -> str | None:
        """The objective location of ``vehicle``, or None when it has none."""
        return next((g.at for g in self.objective if g.vehicle == vehicle), None)

    # ------------------------------------------------------------------ edges and durations

    def can_use(self, kind: str | Kind, edge: Edge | tuple[str, str]) -> bool:
        return self.kind(kind).name in self.edge(edge).kinds

    def edges_for(self, kind: str | Kind) -> tuple[Edge, ...]:
        """The edges a kind may travel on (ignoring obstacles and exploration)."""
        name = self.kind(kind).name
        return tuple(e for e in self.edges if name in e.kinds)

    def duration(self, kind: str | Kind, edge: Edge | tuple[str, str]) -> int:
        """Time units for ``kind`` to traverse ``edge``, rounded up; ValueError if not allowed."""
        k, e = self.kind(kind), self.edge(edge)
        if k.name not in e.kinds:
            raise ValueError(f"{k.name} may not use edge {e} (allowed: {', '.join(e.kinds)})")
        return math.ceil(e.length / k.speed)

    def explore_duration(self, kind: str | Kind, edge: Edge | tuple[str, str]) -> int:
        """Time units for ``kind`` to explore ``edge`` (ending at the far end), rounded up."""
        k, e = self.kind(kind), self.edge(edge)
        if not k.explores:
            raise ValueError(f"{k.name} does not explore")
        if k.name not in e.kinds:
            raise ValueError(f"{k.name} may not use edge {e} (allowed: {', '.join(e.kinds)})")
        return math.ceil(e.length / k.explore_speed)

    # ------------------------------------------------------------------ batteries

    def battery(self, robot: str | Vehicle) -> Battery | None:
        """The robot's battery, or None (no battery: it never runs out)."""
        name = robot.name if isinstance(robot, Vehicle) else robot
        return self.batteries.of(name) if self.batteries else None

    def move_use(self, robot: str | Vehicle, length: Fraction, minutes: int) -> int:
        """Battery used by a move of ``length`` taking ``minutes``: whole units, rounded up."""
        b = self.battery(robot)
        if b is None:
            return 0
        if b.move_per_length is not None:
            return math.ceil(b.move_per_length * length)
        return math.ceil(b.move * minutes)

    def explore_use(self, robot: str | Vehicle, edge: Edge | tuple[str, str]) -> int:
        """Battery used by exploring ``edge``: whole units, rounded up."""
        b = self.battery(robot)
        if b is None:
            return 0
        e = self.edge(edge)
        if b.explore_per_length is not None:
            return math.ceil(b.explore_per_length * e.length)
        vehicle = robot if isinstance(robot, Vehicle) else self.vehicle(robot)
        return math.ceil(b.explore * self.explore_duration(vehicle.kind, e))

    def secure_use(self, robot: str | Vehicle, obstacle_type: str) -> int:
        """Battery used by securing an obstacle of ``obstacle_type``: whole units, rounded up."""
        b = self.battery(robot)
        if b is None:
            return 0
        return math.ceil(b.secure * self.obstacle_type(obstacle_type).secure_duration)

    def is_explored(self, edge: Edge | tuple[str, str], mode: Mode) -> bool:
        e = self.edge(edge)
        return e in (self.explored_air if mode == "air" else self.explored_ground)

    def blocked_edges(self) -> tuple[Edge, ...]:
        """Edges incident to a location with a known unsecured obstacle: humans may not walk."""
        blocked = {o.at for o in self.unsecured_obstacles}
        return tuple(e for e in self.edges if e.a in blocked or e.b in blocked)

    def graph(self, kind: str | Kind) -> nx.Graph:
        """Every location, and the edges ``kind`` may use weighted by its travel ``duration``."""
        k = self.kind(kind)
        graph = nx.Graph()
        graph.add_nodes_from(loc.name for loc in self.locations)
        for e in self.edges_for(k):
            graph.add_edge(e.a, e.b, weight=self.duration(k, e), edge=e)
        return graph

    def complete_distances(self, kind: str | Kind) -> dict[tuple[str, str], Fraction]:
        """For every pair of :meth:`complete_graph`, the length of the move a robot of
        ``kind`` makes: of the fastest paths, a shortest one."""
        return self._moves(kind)[0]

    def fastest_is_shortest(self, kind: str | Kind) -> bool:
        """Whether each move of :meth:`complete_distances` is also a shortest path between
        its ends (then one such move travels no further than any way between them)."""
        return self._moves(kind)[1]

    def _moves(self, kind: str | Kind) -> tuple[dict[tuple[str, str], Fraction], bool]:
        k = self.kind(kind)
        graph = self.graph(k)
        total = sum((e.length for e in self.edges_for(k)), Fraction(0)) + 1
        # lexicographic (duration, length): the length weighs less than one time unit
        for _, _, data in graph.edges(data=True):
            data["fastest"] = Fraction(data["weight"]) + data["edge"].length / total
            data["length"] = data["edge"].length
        names = [loc.name for loc in self.locations]
        out: dict[tuple[str, str], Fraction] = {}
        shortest = True
        for source in names:
            fastest = nx.single_source_dijkstra_path_length(graph, source, weight="fastest")
            least = nx.single_source_dijkstra_path_length(graph, source, weight="length")
            for t in names:
                if t != source and t in fastest:
                    length = (fastest[t] - math.floor(fastest[t])) * total
                    out[(source, t)] = length
                    shortest = shortest and length == least[t]
        return out, shortest

    def complete_graph(self, kind: str | Kind) -> dict[tuple[str, str], int]:
        """Shortest travel duration for every ordered pair of distinct, connected locations.

        Sums of per-edge rounded durations (Dijkstra); keys follow location order.
        """
        graph = self.graph(kind)
        names = [loc.name for loc in self.locations]
        out: dict[tuple[str, str], int] = {}
        for source in names:
            dist = nx.single_source_dijkstra_path_length(graph, source)
            out.update({(source, t): int(dist[t]) for t in names if t != source and t in dist})
        return out
