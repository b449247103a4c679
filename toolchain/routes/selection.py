"""The routes a route model is rendered with, and the names it gives them: each route a
method of the group's ``travel`` task, each need a labelled subtask (``n1``…), each walk a
labelled ``walk`` (``w1``…). The renderer prints these names and the heuristic's plans use
them, so both read them here."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from fractions import Fraction

from toolchain.routes.candidates import Candidates, Route
from toolchain.routes.problem import Explore, Group, Need, RouteProblem

TRAVEL = "travel"
"""The task of a group: ``travel(H)``, one method per candidate route."""


def need_task(need: Need) -> tuple[str, tuple[str, ...]]:
    """The task that meets ``need``: ``open_air(L1, L5)``, ``make_safe(o1)``."""
    if isinstance(need, Explore):
        return f"open_{need.mode}", need.edge.ends
    return "make_safe", (need.obstacle.name,)


@dataclass(frozen=True)
class Step:
    """One hop of a route method: its needs' labels and the walk's label."""

    needs: tuple[tuple[str, Need], ...]
    walk: str


def layout(route: Route) -> tuple[Step, ...]:
    """The labels of a route method's subtasks, in route order: ``n1``… then ``w1``…"""
    steps = []
    count = 0
    for i, hop in enumerate(route.hops):
        labels = []
        for need in hop.needs:
            count += 1
            labels.append((f"n{count}", need))
        steps.append(Step(tuple(labels), f"w{i + 1}"))
    return tuple(steps)


def group_label(group: Group) -> str:
    """The label of the group's task in the initial chronicle."""
    return f"{TRAVEL}_{group.name}"


def park_label(robot: str) -> str:
    """The label of the task of a robot with a place in the objective, in the initial
    chronicle: ``reach(robot, place)``, after its last job (docs/model.md)."""
    return f"park_{robot}"


@dataclass(frozen=True)
class Selection:
    """The candidate routes of every group (``Candidates``, best bound first) that the route
    model holds. ``closed`` when, for every group, every route left out has a bound of at
    least ``limit`` of that group."""

    problem: RouteProblem
    groups: tuple[Candidates, ...]

    @property
    def closed(self) -> bool:
        return all(c.closed for c in self.groups)

    def routes(self) -> Iterator[tuple[Candidates, int, Route]]:
        for c in self.groups:
            for i, route in enumerate(c.routes):
                yield c, i, route

    @staticmethod
    def method(route: Route, index: int) -> str:
        """The route's method: ``H_route1`` for the first (best bound) route of ``H``."""
        return f"{route.group.name}_route{index + 1}"

    def index(self, route: Route) -> int:
        for c in self.groups:
            if c.group == route.group:
                return c.routes.index(route)
        raise ValueError(f"route {route} is not in the selection")

    @property
    def shared(self) -> bool:
        """Several groups: one group's need may be met by another's action."""
        return len(self.groups) > 1

    def lower_bound(self) -> Fraction:
        """A lower bound on every plan's makespan: each group arrives no earlier than the
        bound of its best route (listed, or left out: at least ``limit``)."""
        return max((b for c in self.groups if (b := c.best_bound) is not None), default=Fraction(0))
