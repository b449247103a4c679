"""A first plan, fast: greedy list scheduling on candidate routes. Hop after hop, each need
not yet met goes to the robot that can meet it earliest (one move, then the action), and
the humans walk as soon as the hop's needs are met. Several routes and need orders are
tried; the best schedule is kept. Its makespan is an upper bound for the search."""

from __future__ import annotations

import heapq
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction

from toolchain.routes.bounds import Bounds
from toolchain.routes.candidates import Candidates, Route
from toolchain.routes.problem import EPSILON, Explore, Need, RouteProblem
from toolchain.routes.schedule import Job, Schedule, Walk, from_afar

ROUTES_TRIED = 24
"""Routes per group given to the greedy scheduler (the best bounds first)."""


@dataclass
class _Fleet:
    """Where each robot is and when it can start its next move or action."""

    problem: RouteProblem
    at: dict[str, str] = field(default_factory=dict)
    free: dict[str, Fraction] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for r in self.problem.robots:
            self.at[r.name] = r.at
            self.free[r.name] = Fraction(0)

    def options(self, need: Need) -> list[Job]:
        """Every way one robot can meet ``need`` now, as a job."""
        problem = self.problem
        out = []
        if isinstance(need, Explore):
            robots = list(problem.explorers(need))
            sites = [need.edge.ends, need.edge.ends[::-1]]
        else:
            robots = list(problem.securers(need))
            here = need.obstacle.at
            sites = [(here, here)]
            if not problem.on_site(need.obstacle):  # from a distance: at once, anywhere
                return [from_afar(problem, need)] if robots else []
        for r in robots:
            kind = problem.kind(r)
            minutes = (
                problem.explore_minutes(kind, need.edge)
                if isinstance(need, Explore)
                else problem.secure_minutes(need.obstacle)
            )
            for start_at, end_at in sites:
                origin = self.at[r.name]
                if origin == start_at:
                    out.append(Job(r.name, need, start_at, end_at, self.free[r.name], minutes))
                    continue
                move = problem.move(kind, origin, start_at)
                if move is None:
                    continue
                begin = self.free[r.name]
                out.append(
                    Job(
                        r.name,
                        need,
                        start_at,
                        end_at,
                        begin + move + EPSILON,
                        minutes,
                        origin,
                        begin,
                        move,
                    )
                )
        return out

    def commit(self, job: Job) -> None:
        """The robot is busy until the job's end, then at its far end (a securing from a
        distance keeps it free: it does not hold the robot's position)."""
        if isinstance(job.need, Explore) or self.problem.on_site(job.need.obstacle):
            self.at[job.robot] = job.to
            self.free[job.robot] = job.end + EPSILON


NeedOrder = Callable[[Bounds, Sequence[Need]], list[Need]]


def route_order(bounds: Bounds, needs: Sequence[Need]) -> list[Need]:
    return list(needs)


def hardest_first(bounds: Bounds, needs: Sequence[Need]) -> list[Need]:
    return sorted(needs, key=lambda n: -bounds.ready(n))


ORDERS: tuple[NeedOrder, ...] = (hardest_first, route_order)


def greedy(
    bounds: Bounds, routes: Sequence[Route], order: NeedOrder = hardest_first
) -> Schedule | None:
    """One schedule for these routes (one per group), or None when a need cannot be met."""
    fleet = _Fleet(bounds.problem)
    jobs: dict[Need, Job] = {}
    walks: list[Walk] = []
    # the groups advance together: always the one that arrived first walks on
    queue = [(Fraction(0), i, 0) for i, route in enumerate(routes) if route.hops]
    heapq.heapify(queue)
    while queue:
        arrived, i, index = heapq.heappop(queue)
        route = routes[i]
        hop = route.hops[index]
        for need in order(bounds, [n for n in hop.needs if n not in jobs]):
            options = fleet.options(need)
            if not options:
                return None
            job = min(options, key=lambda j: (j.end, j.move_minutes))
            fleet.commit(job)
            jobs[need] = job
        start = arrived if index == 0 else arrived + EPSILON
        if hop.needs:
            start = max(start, max(jobs[n].end for n in hop.needs) + EPSILON)
        walk = Walk(route.group.name, hop.f, hop.t, start, hop.walk)
        walks.append(walk)
        if index + 1 < len(route.hops):
            heapq.heappush(queue, (walk.end, i, index + 1))
    return Schedule(tuple(routes), tuple(jobs.values()), tuple(walks))


def first_schedules(
    bounds: Bounds, groups: Sequence[Candidates], tried: int = ROUTES_TRIED
) -> list[Schedule]:
    """Greedy schedules, best first, one per combination of routes tried: each group's
    best-bound route first, then each group in turn tries its next routes with the others
    kept (coordinate descent)."""
    if any(not c.routes for c in groups):
        return []
    found: dict[tuple[Route, ...], Schedule] = {}

    def attempt(routes: list[Route]) -> None:
        for order in ORDERS:
            schedule = greedy(bounds, routes, order)
            key = tuple(routes)
            if schedule is not None and (
                key not in found or schedule.makespan < found[key].makespan
            ):
                found[key] = schedule

    chosen = [c.routes[0] for c in groups]
    attempt(chosen)
    for g, c in enumerate(groups):
        best = min(found.values(), key=lambda s: s.makespan, default=None)
        for route in c.routes[1:tried]:
            if best is not None and route.bound >= best.makespan:
                break  # no schedule on it can be better
            attempt([*chosen[:g], route, *chosen[g + 1 :]])
        best = min(found.values(), key=lambda s: s.makespan, default=None)
        if best is not None:
            chosen = list(best.routes)
    return sorted(found.values(), key=lambda s: s.makespan)
