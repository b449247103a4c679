"""The route search: the route scheduler (:mod:`toolchain.routes.exact`) over every
combination of the selection's routes (one per group) that could beat the best schedule so
far, best bounds first, with the lower bound over all plans that it proves.

A combination is skipped when one of its routes alone cannot beat the best schedule (the
other groups' needs only add work), and the search ends when the next combination's route
bounds reach it. Every route left out of the selection has a bound of at least its group's
limit. So when the search ends on its own, the best schedule is a best plan of the route
model over every route (docs/model.md, "The route scheduler")."""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

from toolchain.routes.bounds import Bounds
from toolchain.routes.candidates import ROUTE_CAP, Route, candidates
from toolchain.routes.exact import NEVER, Budget, Outcome, Scheduler, ticks
from toolchain.routes.problem import TICKS
from toolchain.routes.schedule import Schedule, timed
from toolchain.routes.selection import Selection

COMBINATION_NODES = 1_000_000
"""At most this many of the budget's nodes for one combination of routes (a few seconds)."""

COMBINATIONS_CAP = 200_000
"""At most this many route combinations are ordered; past it, the search proves nothing."""


@dataclass(frozen=True)
class Searched:
    """What the route search found: a schedule better than the one it started from (None:
    none), a lower bound on every plan in ticks, the combinations it scheduled, and
    whether it ended on its own (the bound then is the best schedule's makespan)."""

    schedule: Schedule | None
    lower: int
    combinations: int
    complete: bool
    beyond: int = 0
    """Routes left out of the selection, scheduled alone for the bound."""


def _ticks(route: Route) -> int:
    return ticks(route.bound)


def search(
    selection: Selection,
    start: Schedule,
    budget: Budget,
    finish: Callable[[Schedule], Schedule],
    scheduler: Scheduler | None = None,
    on_better: Callable[[Schedule], None] | None = None,
    bounds: Bounds | None = None,
    known: int = 0,
) -> Searched:
    """Schedules on the selection's routes better than ``start`` (whose makespan is the
    upper bound), within ``budget``. ``finish`` makes a timed schedule a plan's (robots
    renamed, parked: ``start`` is one); ``on_better`` sees each better schedule. Securings
    from a distance are kept as ``start`` has them (they start at once). With ``bounds``,
    the routes the selection left out are scheduled alone too, for the lower bound.
    ``known``: a lower bound already proved (ticks); a schedule that reaches it ends the
    search."""
    problem = selection.problem
    scheduler = Scheduler(problem) if scheduler is None else scheduler
    remote = [j for j in start.jobs if not problem.occupies(j.need)]
    best = _whole_ticks(start)
    groups = [c.routes for c in selection.groups]
    # every route left out of the selection has a bound of at least its group's limit
    outside = min((ticks(c.limit) for c in selection.groups if c.limit is not None), default=NEVER)
    total = 1
    for routes in groups:
        total *= len(routes)
    if total > COMBINATIONS_CAP:
        return Searched(None, 0, 0, False)
    combos = sorted(
        itertools.product(*(range(len(r)) for r in groups)),
        key=lambda combo: (max(_ticks(groups[g][i]) for g, i in enumerate(combo)), combo),
    )
    alone: dict[tuple[int, int], Outcome] = {}
    found: Schedule | None = None
    lower = NEVER  # over the combinations scheduled
    done = 0
    complete = True
    for combo in combos:
        if best <= known:
            return Searched(found, best, done, True)
        routes = tuple(groups[g][i] for g, i in enumerate(combo))
        floor = max(_ticks(r) for r in routes)
        if floor >= best:
            break  # this one, and every one after it, cannot do better
        if budget.out:
            lower = min(lower, floor)
            complete = False
            break
        if len(routes) > 1:  # each route alone first: cheap, and often enough
            cut = False
            for g, i in enumerate(combo):
                single = alone.get((g, i))
                if single is None or (not single.settled and single.value >= best):
                    single = _within(scheduler, (routes[g],), best, budget)
                    alone[(g, i)] = single
                floor = max(floor, single.lower)  # the others' needs only add work
                if single.lower >= best:
                    cut = True
                    break
            if cut:
                continue
            if budget.out:
                lower = min(lower, floor)
                complete = False
                break
        outcome = _within(scheduler, routes, best, budget)
        done += 1
        if not outcome.settled:
            complete = False
            lower = min(lower, max(outcome.lower, floor))
        if outcome.sequences is not None and outcome.value < best:
            schedule = finish(timed(problem, routes, outcome.sequences, remote))
            span = _whole_ticks(schedule)
            if span > outcome.value:  # finished later (securings of a place set apart): the
                complete = False  # combination's best lies between, unproven
                lower = min(lower, outcome.value)
            if span < best:
                best = span
                found = schedule
                if on_better is not None:
                    on_better(schedule)
    if complete:
        lower = best
    beyond = 0
    if complete and outside < best and known < best and bounds is not None and not budget.out:
        outside, beyond = _beyond(selection, bounds, scheduler, best, budget)
    return Searched(found, min(lower, best, outside), done, complete, beyond)


def _beyond(
    selection: Selection, bounds: Bounds, scheduler: Scheduler, best: int, budget: Budget
) -> tuple[int, int]:
    """A lower bound on the plans on a route left out of the selection: each such route
    whose bound is below ``best`` (up to ROUTE_CAP per group), scheduled alone (the other
    groups only add work); the limit of the routes past those. With the routes scheduled."""
    lower, count = NEVER, 0
    for c in selection.groups:
        if c.closed and c.limit is not None and ticks(c.limit) >= best:
            continue
        more = candidates(bounds, c.group, Fraction(best, TICKS), ROUTE_CAP)
        if more.limit is not None and not more.closed:
            lower = min(lower, ticks(more.limit))
        held = {r.hops for r in c.routes}
        for route in more.routes:
            if route.hops in held:
                continue
            single = scheduler.best((route,), best, budget)
            count += 1
            lower = min(lower, single.lower)
            if budget.out:
                return min(lower, ticks(route.bound)), count
    return lower, count


def _within(scheduler: Scheduler, routes: tuple[Route, ...], best: int, budget: Budget) -> Outcome:
    """The scheduler on ``routes``, within COMBINATION_NODES of ``budget``: one hard
    combination leaves the others their chance (it stays unsettled, its bound kept)."""
    part = budget.share(COMBINATION_NODES)
    outcome = scheduler.best(routes, best, part)
    budget.settle(part, COMBINATION_NODES)
    return outcome


def _whole_ticks(schedule: Schedule) -> int:
    return ticks(schedule.makespan)
