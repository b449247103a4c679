"""When can some jobs be done by some workers, at the earliest? A relaxation for lower
bounds: each job goes to one worker who could start it at ``begin`` and needs ``length``;
a worker does its jobs one after the other (one tick between two), from the earliest
``begin`` of its jobs on. A job may say how long the worker needs at least to get to it
from any job it could do before (``setup``); the worker's first job needs none (its
``begin`` counts the way from the start), so a worker pays the sum of its jobs' setups but
the largest. The jobs' order is left out, so the answer is never later than the truth.
Times are integer ticks."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from toolchain.routes.flow import fits

SEARCH_BUDGET = 4000
"""Nodes of the exact assignment search per check; past it the check says "fits" (the
answer stays a lower bound, only less tight)."""


@dataclass(frozen=True)
class Option:
    """Worker ``worker`` can start the job at ``begin`` and needs ``length``."""

    worker: int
    begin: int
    length: int
    setup: int = 0


def earliest(jobs: Sequence[Sequence[Option]], classes: Sequence[int], at_least: int) -> int | None:
    """The earliest ``T >= at_least`` by which every job can be done (None: never).
    ``classes[w]``: workers of one class have the same options (identical robots)."""
    if any(not options for options in jobs):
        return None
    if _feasible(jobs, classes, at_least):
        return at_least
    low = at_least
    high = max(o.begin for options in jobs for o in options) + sum(
        min(o.length for o in options) + 1 for options in jobs
    )
    high = max(high, at_least + 1)
    while not _feasible(jobs, classes, high):  # slower workers only
        high = 2 * high
        if high > 10**9:
            return None
    while high - low > 1:  # feasible at high, not at low
        middle = (low + high) // 2
        if _feasible(jobs, classes, middle):
            high = middle
        else:
            low = middle
    return high


def _feasible(jobs: Sequence[Sequence[Option]], classes: Sequence[int], deadline: int) -> bool:
    usable = [[o for o in options if o.begin + o.length <= deadline] for options in jobs]
    if any(not options for options in usable):
        return False
    workers = len(classes)
    first = [deadline] * workers
    for options in usable:
        for o in options:
            first[o.worker] = min(first[o.worker], o.begin)
    # split as one likes: a quick necessary condition
    amounts = [min(o.length for o in options) + 1 for options in usable]
    eligible = [sorted({o.worker for o in options}) for options in usable]
    capacity = [deadline - first[w] + 1 for w in range(workers)]
    if not fits(amounts, eligible, capacity):
        return False
    return _assign(usable, classes, deadline)


def _assign(jobs: list[list[Option]], classes: Sequence[int], deadline: int) -> bool:
    """Each job to one worker, by depth-first search (hardest jobs first); identical
    workers in the same state are tried once."""
    order = sorted(range(len(jobs)), key=lambda j: (len(jobs[j]), -max(o.length for o in jobs[j])))
    load = [0] * len(classes)  # ticks of work, one between two jobs included
    start = [deadline + 1] * len(classes)  # earliest begin of its jobs
    setups = [0] * len(classes)  # the sum of its jobs' setups ...
    largest = [0] * len(classes)  # ... and the largest, which its first job does not pay
    budget = [SEARCH_BUDGET]

    def place(k: int) -> bool:
        if k == len(order):
            return True
        budget[0] -= 1
        if budget[0] < 0:
            return True  # out of budget: say it fits, the bound stays valid
        tried: set[tuple[int, int, int, int, int]] = set()
        for o in sorted(jobs[order[k]], key=lambda o: load[o.worker]):
            w = o.worker
            state = (classes[w], load[w], start[w], setups[w], largest[w])
            if state in tried:
                continue
            tried.add(state)
            new_start = min(start[w], o.begin)
            new_load = load[w] + o.length + (1 if load[w] else 0)
            new_setups, new_largest = setups[w] + o.setup, max(largest[w], o.setup)
            if new_start + new_load + new_setups - new_largest > deadline:
                continue
            saved = load[w], start[w], setups[w], largest[w]
            load[w], start[w], setups[w], largest[w] = new_load, new_start, new_setups, new_largest
            if place(k + 1):
                return True
            load[w], start[w], setups[w], largest[w] = saved
        return False

    return place(0)
