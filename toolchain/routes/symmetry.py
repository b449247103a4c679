"""Symmetry breaking between identical robots (same kind, same start: same abilities and
the same facts): the needs of the route model in one order, and the robots of a class
allowed on each, the first ``p`` robots of the class for the class's ``p``-th need.

Sound (docs/model.md, "Search reductions"): in any plan, rename the robots of a class by
the order of the first need each one meets. The robot ranked ``i`` (from 0) then first
meets a need at a position ``k_i`` with ``k_0 < k_1 < …``, so ``k_i > i``, and it meets no
need before that one: every need it meets is at a position above its rank. The renamed plan
is valid (identical robots are interchangeable) and respects the restriction."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from toolchain.mission import Vehicle
from toolchain.routes.problem import Need, RouteProblem
from toolchain.routes.schedule import Schedule
from toolchain.routes.selection import Selection


def need_order(selection: Selection) -> tuple[Need, ...]:
    """Every need of the selection's routes, once, in route order (groups, routes, hops)."""
    seen: dict[Need, None] = {}
    for _, _, route in selection.routes():
        for hop in route.hops:
            for need in hop.needs:
                seen.setdefault(need, None)
    return tuple(seen)


class Symmetry:
    """Which robots may meet which need (all able ones when ``enabled`` is False)."""

    def __init__(self, problem: RouteProblem, order: Sequence[Need], enabled: bool = True) -> None:
        self.problem = problem
        self.enabled = enabled
        classes = problem.classes
        self._rank: dict[str, int] = {}
        counts: dict[int, int] = {}
        for robot, cls in zip(problem.robots, classes, strict=True):
            self._rank[robot.name] = counts.get(cls, 0)
            counts[cls] = counts.get(cls, 0) + 1
        self._class = {r.name: c for r, c in zip(problem.robots, classes, strict=True)}
        self._position: dict[tuple[Need, int], int] = {}  # (need, class) -> its position, from 1
        seen: dict[int, int] = {}
        for need in order:
            for cls in sorted({self._class[r.name] for r in problem.able(need)}):
                seen[cls] = seen.get(cls, 0) + 1
                self._position[(need, cls)] = seen[cls]

    def allowed(self, need: Need) -> tuple[Vehicle, ...]:
        able = self.problem.able(need)
        if not self.enabled:
            return able
        return tuple(
            r for r in able if self._rank[r.name] < self._position[(need, self._class[r.name])]
        )

    def canonical(self, schedule: Schedule, order: Sequence[Need]) -> Schedule:
        """``schedule`` with the robots of each class renamed by the order of the first need
        each one meets (in ``order``): a schedule the restriction allows."""
        if not self.enabled:
            return schedule
        index = {need: i for i, need in enumerate(order)}
        first: dict[str, int] = {}
        for job in schedule.jobs:
            at = index[job.need]
            first[job.robot] = min(first.get(job.robot, at), at)
        members: dict[int, list[str]] = {}
        for robot in self.problem.robots:
            members.setdefault(self._class[robot.name], []).append(robot.name)
        rename: dict[str, str] = {}
        for names in members.values():
            ranked = sorted(names, key=lambda n: (first.get(n, len(index)), self._rank[n]))
            rename.update(zip(ranked, names, strict=True))
        jobs = tuple(replace(job, robot=rename[job.robot]) for job in schedule.jobs)
        return Schedule(schedule.routes, jobs, schedule.walks)
