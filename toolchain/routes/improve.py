"""Improving a schedule by local search. Given each robot's sequence of jobs, the schedule
follows (each robot as early as it can, the humans as soon as their hop's needs are met), so
the search moves one job at a time: to another place in its robot's sequence, to another
robot, or done from the other end of its edge. A change is kept when the makespan drops, or
stays and the walks end sooner in sum. Times are integer ticks."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

from toolchain.routes.bounds import Bounds
from toolchain.routes.problem import TICKS, Explore, Need
from toolchain.routes.schedule import Job, Schedule, Walk


@dataclass(frozen=True)
class _Task:
    """A job as the search sees it: the need, where it starts and ends, how long (ticks)."""

    need: Need
    at: str
    to: str
    length: int


class _Search:
    def __init__(self, bounds: Bounds, schedule: Schedule) -> None:
        problem = bounds.problem
        self.problem = problem
        self.routes = schedule.routes
        self.robots = problem.robots
        self.index = {r.name: i for i, r in enumerate(self.robots)}
        self.sequences: list[list[_Task]] = [[] for _ in self.robots]
        self.remote: dict[Need, Job] = {}
        for job in sorted(schedule.jobs, key=lambda j: j.start):
            if problem.occupies(job.need):
                task = _Task(job.need, job.at, job.to, TICKS * job.minutes)
                self.sequences[self.index[job.robot]].append(task)
            else:
                self.remote[job.need] = job
        self.ends: list[list[int]] = [self._run(i, s) for i, s in enumerate(self.sequences)]
        self._options: dict[tuple[Need, int], list[_Task]] = {}

    # ------------------------------------------------------------------ evaluation

    def _move(self, robot: int, a: str, b: str) -> int | None:
        minutes = self.problem.move(self.problem.kind(self.robots[robot]), a, b)
        return None if minutes is None else TICKS * minutes

    def _run(self, robot: int, sequence: Sequence[_Task]) -> list[int]:
        """The end tick of each job of a robot's sequence (empty if a move is impossible)."""
        at, free, out = self.robots[robot].at, 0, []
        for task in sequence:
            if task.at == at:
                start = free
            else:
                move = self._move(robot, at, task.at)
                if move is None:
                    return []
                start = free + move + 1
            out.append(start + task.length)
            at, free = task.to, start + task.length + 1
        return out

    def score(self, sequences: list[list[_Task]], ends: list[list[int]]) -> tuple[int, int]:
        """(makespan, sum of the walks' ends), in ticks."""
        done: dict[Need, int] = {}
        for sequence, times in zip(sequences, ends, strict=True):
            for task, end in zip(sequence, times, strict=True):
                done[task.need] = end
        for need, job in self.remote.items():
            done[need] = int(TICKS * job.end)
        makespan = max(done.values(), default=0)
        total = 0
        for route in self.routes:
            arrived = 0
            for i, hop in enumerate(route.hops):
                start = arrived if i == 0 else arrived + 1
                for need in hop.needs:
                    start = max(start, done[need] + 1)
                arrived = start + TICKS * hop.walk
                total += arrived
            makespan = max(makespan, arrived)
        return makespan, total

    # ------------------------------------------------------------------ moves

    def options(self, task: _Task, robot: int) -> list[_Task]:
        """The ways ``robot`` can do ``task``'s need (both ends of an edge)."""
        key = (task.need, robot)
        if key not in self._options:
            need, r = task.need, self.robots[robot]
            out: list[_Task] = []
            if r in self.problem.able(need):
                kind = self.problem.kind(r)
                if isinstance(need, Explore):
                    length = TICKS * self.problem.mission.explore_duration(kind, need.edge)
                    a, b = need.edge.ends
                    out = [_Task(need, a, b, length), _Task(need, b, a, length)]
                else:
                    length = TICKS * self.problem.secure_minutes(need.obstacle)
                    out = [_Task(need, need.obstacle.at, need.obstacle.at, length)]
            self._options[key] = out
        return self._options[key]

    def step(self, deadline: float) -> bool:
        """One pass over every job, keeping the best change for each; False if none helped."""
        improved = self._swaps(deadline)
        best = self.score(self.sequences, self.ends)
        for source in range(len(self.robots)):
            position = 0
            while position < len(self.sequences[source]):
                if time.monotonic() > deadline:
                    return improved
                task = self.sequences[source][position]
                rest = self.sequences[source][:position] + self.sequences[source][position + 1 :]
                found = self._best_place(task, source, rest, best)
                if found is None:
                    position += 1
                    continue
                best, target, sequence = found
                self.sequences[source] = rest
                self.ends[source] = self._run(source, rest)
                self.sequences[target] = sequence
                self.ends[target] = self._run(target, sequence)
                improved = True
        return improved

    def _swaps(self, deadline: float) -> bool:
        """Two jobs next to each other in a sequence exchanged, each done from either end."""
        best = self.score(self.sequences, self.ends)
        improved = False
        for robot, sequence in enumerate(self.sequences):
            for i in range(len(sequence) - 1):
                if time.monotonic() > deadline:
                    return improved
                first, second = self.sequences[robot][i], self.sequences[robot][i + 1]
                for a in self.options(second, robot):
                    for b in self.options(first, robot):
                        trial = [*self.sequences[robot][:i], a, b, *self.sequences[robot][i + 2 :]]
                        trial_ends = self._run(robot, trial)
                        if not trial_ends:
                            continue
                        sequences, ends = list(self.sequences), list(self.ends)
                        sequences[robot], ends[robot] = trial, trial_ends
                        score = self.score(sequences, ends)
                        if score < best:
                            best, improved = score, True
                            self.sequences[robot], self.ends[robot] = trial, trial_ends
        return improved

    def _best_place(
        self, task: _Task, source: int, rest: list[_Task], best: tuple[int, int]
    ) -> tuple[tuple[int, int], int, list[_Task]] | None:
        found = None
        rest_ends = self._run(source, rest)
        for target in range(len(self.robots)):
            base = rest if target == source else self.sequences[target]
            for option in self.options(task, target):
                for place in range(len(base) + 1):
                    sequence = [*base[:place], option, *base[place:]]
                    target_ends = self._run(target, sequence)
                    if not target_ends:
                        continue
                    sequences, ends = list(self.sequences), list(self.ends)
                    sequences[source], ends[source] = rest, rest_ends
                    sequences[target], ends[target] = sequence, target_ends
                    score = self.score(sequences, ends)
                    if score < best:
                        best, found = score, (score, target, sequence)
        return found

    # ------------------------------------------------------------------ the result

    def schedule(self) -> Schedule:
        jobs: list[Job] = list(self.remote.values())
        for robot, sequence in enumerate(self.sequences):
            r = self.robots[robot]
            at, free = r.at, 0
            for task in sequence:
                minutes = task.length // TICKS
                if task.at == at:
                    jobs.append(Job(r.name, task.need, task.at, task.to, _time(free), minutes))
                    start = free
                else:
                    move = self._move(robot, at, task.at)
                    assert move is not None
                    start = free + move + 1
                    jobs.append(
                        Job(
                            r.name,
                            task.need,
                            task.at,
                            task.to,
                            _time(start),
                            minutes,
                            at,
                            _time(free),
                            move // TICKS,
                        )
                    )
                at, free = task.to, start + task.length + 1
        ends = {j.need: j.end for j in jobs}
        walks = []
        for route in self.routes:
            arrived = Fraction(0)
            for i, hop in enumerate(route.hops):
                begin = arrived if i == 0 else arrived + Fraction(1, TICKS)
                for need in hop.needs:
                    begin = max(begin, ends[need] + Fraction(1, TICKS))
                walks.append(Walk(route.group.name, hop.f, hop.t, begin, hop.walk))
                arrived = begin + hop.walk
        return Schedule(self.routes, tuple(jobs), tuple(walks))


def _time(ticks: int) -> Fraction:
    return Fraction(ticks, TICKS)


def improve(
    bounds: Bounds, schedule: Schedule, seconds: float, target: Fraction | None = None
) -> Schedule:
    """A schedule at least as good as ``schedule`` on the same routes, by local search for
    at most ``seconds`` (or until the makespan reaches ``target``, a lower bound)."""
    deadline = time.monotonic() + seconds
    search = _Search(bounds, schedule)
    while time.monotonic() < deadline:
        if target is not None and _time(search.score(search.sequences, search.ends)[0]) <= target:
            break
        if not search.step(deadline):
            break
    better = search.schedule()
    return better if better.makespan < schedule.makespan else schedule
