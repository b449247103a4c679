"""Choosing the route model's routes: the heuristic's first schedule on the best-bound
routes, then every route whose bound is below its makespan (the only ones that could do
better), its own route included."""

from __future__ import annotations

import time
from dataclasses import dataclass
from fractions import Fraction

from toolchain.diagnostics import Diagnostic, HanmlError
from toolchain.mission import Mission
from toolchain.routes.bounds import NEVER, Bounds
from toolchain.routes.candidates import Candidates, Route, candidates
from toolchain.routes.exact import Budget, Scheduler, ticks
from toolchain.routes.finish import finished
from toolchain.routes.finish import floor as park_floor
from toolchain.routes.heuristic import ROUTES_TRIED, first_schedules
from toolchain.routes.improve import improve
from toolchain.routes.problem import TICKS, Group, RouteProblem
from toolchain.routes.schedule import Schedule, timed
from toolchain.routes.selection import Selection
from toolchain.routes.symmetry import Symmetry, need_order

MODEL_ROUTES = 50
"""At most this many routes per group in the rendered model (the best bounds first)."""

IMPROVE_BUDGET = 15_000
"""The iterated local search's work (toolchain.routes.improve, seeded random kicks) on each
of the first schedules, in schedules evaluated: a budget of work, not of time, so the
routes chosen and the model rendered are the same on every machine and at every load..."""

IMPROVED = 3
"""... the greedy schedules of the best this many route choices."""

FIRST_NODES = 10_000
"""The route scheduler's nodes (toolchain.routes.exact) on the first schedule's routes,
after the local search: work, not time, for the same reason."""

EXIT_NO_PLAN = 4
"""The exit code of "no plan exists" (``toolchain.solve.EXIT_UNSOLVABLE``)."""
EXIT_NOT_FOUND = 5
"""The exit code of "no plan found" within the limits (``toolchain.solve.EXIT_TIMEOUT``):
no proof that none exists."""


@dataclass(frozen=True)
class Choice:
    """What the route model is rendered from: the routes, and the heuristic's schedule on
    one of them (its makespan bounds the search)."""

    problem: RouteProblem
    bounds: Bounds
    selection: Selection
    schedule: Schedule
    seconds: float  # spent choosing, the heuristic included
    symmetry: bool = True
    """Identical robots are restricted by rank (toolchain.routes.symmetry); ``schedule``
    is renamed to match."""
    parking: Fraction = Fraction(0)
    """The robots of the objective's bound on every plan (toolchain.routes.finish.floor)."""
    schedule_only: bool = False
    """The model is the schedule's alone: its routes, and only the robots' moves it makes
    (a part of the whole model's plans, quick to render: the first plan's first check)."""

    @property
    def lower_bound(self) -> Fraction:
        """A lower bound on every plan's makespan: the humans' (each group's best route
        bound) and the robots' of the objective (their fastest ways to their places)."""
        return max(self.selection.lower_bound(), self.parking)


def choose(mission: Mission, cap: int | None = None, symmetry: bool = True) -> Choice:
    """The routes to model (at most ``cap`` per group, default MODEL_ROUTES), with identical
    robots restricted by rank unless ``symmetry`` is False. Raises
    HanmlError (exit 4) when no plan exists: a group has no route whose needs the fleet can
    all meet."""
    started = time.perf_counter()
    cap = MODEL_ROUTES if cap is None else cap
    refuse_unsupported(mission)
    problem = RouteProblem(mission)
    parking = park_floor(problem)
    bounds = Bounds(problem)
    quick = [candidates(bounds, g, None, ROUTES_TRIED, tight=False) for g in problem.groups]
    for c in quick:
        if not c.routes:
            raise _no_route(problem, bounds, c.group, c.closed)
    greedy = first_schedules(bounds, quick)
    assert greedy  # every route listed has needs the fleet can meet
    floor = max(b for c in quick if (b := c.best_bound) is not None)  # cheap bounds
    tries = greedy[:IMPROVED]
    schedule = min(
        (improve(bounds, s, IMPROVE_BUDGET, floor) for s in tries), key=lambda s: s.makespan
    )
    schedule = _scheduled(problem, schedule)
    kept = []
    used = []  # the schedule's routes, as the selection holds them (with their tight bound)
    upper = finished(problem, schedule).makespan  # the plan's, robots of the objective parked
    for c, route in zip(quick, schedule.routes, strict=True):
        below = candidates(bounds, c.group, upper, cap)
        mine = next((r for r in below.routes if r.hops == route.hops), None)
        if mine is None:  # its bound is the makespan: nothing on it can do better
            mine = Route(route.group, route.hops, Fraction(bounds.strict(route.hops), TICKS))
            below = Candidates(c.group, (*below.routes, mine), below.closed, below.limit)
        kept.append(below)
        used.append(mine)
    schedule = Schedule(tuple(used), schedule.jobs, schedule.walks)
    selection = Selection(problem, tuple(kept))
    order = need_order(selection)
    schedule = Symmetry(problem, order, symmetry).canonical(schedule, order)
    schedule = finished(problem, schedule)  # after renaming: the robots' own places
    seconds = time.perf_counter() - started
    return Choice(problem, bounds, selection, schedule, seconds, symmetry, parking)


def _scheduled(problem: RouteProblem, schedule: Schedule) -> Schedule:
    """``schedule``, or the route scheduler's better one on its routes (within FIRST_NODES)."""
    upper = finished(problem, schedule).makespan
    found = Scheduler(problem).best(schedule.routes, ticks(upper), Budget(FIRST_NODES))
    if found.sequences is None:
        return schedule
    remote = [j for j in schedule.jobs if not problem.occupies(j.need)]
    better = timed(problem, schedule.routes, found.sequences, remote)
    return better if finished(problem, better).makespan < upper else schedule


def unsupported(mission: Mission) -> str | None:
    """Why the route model cannot plan ``mission`` (None: it can): the objective names no
    human group, or robots have batteries (its first plan, its deadline and its route set
    would ignore charges)."""
    if mission.batteries and mission.batteries.robots:
        named = ", ".join(r for r, _ in mission.batteries.robots)
        return f"robots have batteries ({named}), which it does not plan yet"
    if all(mission.kind_of(g.vehicle).robot for g in mission.objective):
        return "the objective names no human group"
    return None


def refuse_unsupported(mission: Mission) -> None:
    """What the route model does not plan (:func:`unsupported`), refused (exit 1) rather than
    planned wrong."""
    why = unsupported(mission)
    if why is not None:
        raise HanmlError(
            f"the route model cannot plan this mission: {why}; use --model optimized",
            exit_code=1,
        )


def _no_route(problem: RouteProblem, bounds: Bounds, group: Group, closed: bool) -> HanmlError:
    """Why no plan exists (or why none was found)."""
    if not closed:
        return HanmlError(
            f"no route for {group.name} found within the search limits (the route model looks "
            "at the best routes first); that is no proof that there is none",
            exit_code=EXIT_NOT_FOUND,
        )
    import networkx as nx

    graph = problem.walkable(group)
    why = "no robot of the fleet can meet what its routes need"
    try:
        path = nx.shortest_path(graph, group.start, group.goal, weight="weight")
    except (nx.NetworkXNoPath, nx.NodeNotFound):
        path = []
    for hop in problem.hops(group, tuple(path)):
        impossible = [n for n in hop.needs if bounds.ready(n) >= NEVER]
        if impossible:
            why = f"on its shortest route, {', '.join(map(str, impossible))}: no robot can"
            break
    return HanmlError(
        [
            Diagnostic(
                None,
                f"no plan exists: every route of {group.name} from {group.start} to "
                f"{group.goal} needs something no robot can do ({why})",
            )
        ],
        exit_code=EXIT_NO_PLAN,
    )
