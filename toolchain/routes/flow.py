"""Whether some work fits on some workers: a transportation problem (each job's amount split
among the workers it may go to, each worker up to its capacity), by augmenting paths."""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence


def fits(
    amounts: Sequence[int], eligible: Sequence[Sequence[int]], capacity: Sequence[int]
) -> bool:
    """Whether each job ``j``'s ``amounts[j]`` can be split among the workers ``eligible[j]``
    with at most ``capacity[w]`` on worker ``w`` (integers)."""
    free = list(capacity)
    flow: list[dict[int, int]] = [{} for _ in amounts]  # job -> worker -> amount on it
    holders: list[set[int]] = [set() for _ in capacity]  # worker -> jobs with some on it
    for job, amount in enumerate(amounts):
        left = amount
        while left > 0:
            found = _augmenting(job, eligible, free, holders)
            if found is None:
                return False
            forward, backward, last = found
            push = min(left, free[last], *(flow[j][w] for j, w in backward))
            for j, w in forward:
                flow[j][w] = flow[j].get(w, 0) + push
                holders[w].add(j)
            for j, w in backward:
                flow[j][w] -= push
                if not flow[j][w]:
                    del flow[j][w]
                    holders[w].discard(j)
            free[last] -= push
            left -= push
    return True


def _augmenting(
    job: int, eligible: Sequence[Sequence[int]], free: list[int], holders: list[set[int]]
) -> tuple[list[tuple[int, int]], list[tuple[int, int]], int] | None:
    """A shortest path job → worker ← job' → worker' … → a worker with free capacity: its
    forward edges (a job sends more to a worker), its backward edges (a job takes back what
    it sent to a worker, for the job before it) and its last worker; None if there is none."""
    by_worker: dict[int, int] = {}  # worker -> the job that reached it
    by_job: dict[int, int] = {}  # job -> the worker it was reached through (it holds flow on it)
    seen = {job}
    queue = deque([job])
    while queue:
        j = queue.popleft()
        for w in eligible[j]:
            if w in by_worker:
                continue
            by_worker[w] = j
            if free[w] > 0:
                forward: list[tuple[int, int]] = []
                backward: list[tuple[int, int]] = []
                at = w
                while True:
                    sender = by_worker[at]
                    forward.append((sender, at))
                    if sender == job:
                        return forward, backward, w
                    at = by_job[sender]
                    backward.append((sender, at))
            for other in holders[w]:
                if other not in seen:
                    seen.add(other)
                    by_job[other] = w
                    queue.append(other)
    return None
