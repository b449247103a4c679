"""Improving a schedule by local search. Given each robot's sequence of jobs, the schedule
follows (each robot as early as it can, the humans as soon as their hop's needs are met), so
the search moves one job at a time: to another place in its robot's sequence, to another
robot, or done from the other end of its edge. A change is kept when the makespan drops, or
stays and the walks end sooner in sum. Times are integer ticks.

The search is bounded by work, not by time: at most a given number of schedules are
evaluated, so the same mission gives the same schedule on any machine, at any load (the
route set, the model rendered from it and ``hanml validate``'s re-rendering depend on it)."""

from __future__ import annotations

import math
import random
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

from toolchain.routes.bounds import Bounds
from toolchain.routes.problem import TICKS, Explore, Need
from toolchain.routes.schedule import Job, Schedule, timed

KICKED = 3
"""Jobs moved at random by each kick of the iterated local search."""

KICK_SEED = 1
"""The kicks' random generator is seeded: the same search on every run."""


@dataclass(frozen=True)
class _Task:
    """A job as the search sees it: the need (and its number), where it starts and ends,
    how long (ticks)."""

    key: int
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
        self.keys: dict[Need, int] = {}
        for job in schedule.jobs:
            self.keys.setdefault(job.need, len(self.keys))
        self.sequences: list[list[_Task]] = [[] for _ in self.robots]
        self.remote: dict[Need, Job] = {}
        self.fixed = [0] * len(self.keys)  # the ends of the securings from a distance
        for job in sorted(schedule.jobs, key=lambda j: j.start):
            key = self.keys[job.need]
            if problem.occupies(job.need):
                task = _Task(key, job.need, job.at, job.to, TICKS * job.minutes)
                self.sequences[self.index[job.robot]].append(task)
            else:
                self.remote[job.need] = job
                self.fixed[key] = int(TICKS * job.end)
        # each route as (walk ticks, the numbers of its needs) per hop
        self.walks = [
            [(TICKS * hop.walk, tuple(self.keys[n] for n in hop.needs)) for hop in route.hops]
            for route in self.routes
        ]
        self._moves: dict[tuple[int, str, str], int | None] = {}
        self.ends: list[list[int]] = [self._run(i, s) for i, s in enumerate(self.sequences)]
        self._options: dict[tuple[int, int], list[_Task]] = {}
        self.budget = 0
        """Schedules left to evaluate; the search stops when it runs out."""

    @property
    def spent(self) -> bool:
        return self.budget <= 0

    # ------------------------------------------------------------------ evaluation

    def _move(self, robot: int, a: str, b: str) -> int | None:
        key = (robot, a, b)
        if key not in self._moves:
            minutes = self.problem.move(self.problem.kind(self.robots[robot]), a, b)
            self._moves[key] = None if minutes is None else TICKS * minutes
        return self._moves[key]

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
        """(makespan, sum of the walks' ends), in ticks; one unit of the budget."""
        self.budget -= 1
        done = self.fixed[:]
        for sequence, times in zip(sequences, ends):  # noqa: B905 (as long: made together)
            for task, end in zip(sequence, times):  # noqa: B905
                done[task.key] = end
        makespan = max(done) if done else 0
        total = 0
        for hops in self.walks:
            arrived = -1  # the first walk may start at 0
            for walk, needs in hops:
                start = arrived + 1
                for key in needs:
                    end = done[key]
                    if end >= start:
                        start = end + 1
                arrived = start + walk
                total += arrived
            if arrived > makespan:
                makespan = arrived
        return makespan, total

    # ------------------------------------------------------------------ moves

    def options(self, task: _Task, robot: int) -> list[_Task]:
        """The ways ``robot`` can do ``task``'s need (both ends of an edge)."""
        key = (task.key, robot)
        if key not in self._options:
            need, r = task.need, self.robots[robot]
            out: list[_Task] = []
            if r in self.problem.able(need):
                kind = self.problem.kind(r)
                if isinstance(need, Explore):
                    length = TICKS * self.problem.explore_minutes(kind, need.edge)
                    a, b = need.edge.ends
                    out = [_Task(task.key, need, a, b, length), _Task(task.key, need, b, a, length)]
                else:
                    length = TICKS * self.problem.secure_minutes(need.obstacle)
                    out = [_Task(task.key, need, need.obstacle.at, need.obstacle.at, length)]
            self._options[key] = out
        return self._options[key]

    def step(self) -> bool:
        """One pass over every job, keeping the best change for each; False if none helped."""
        improved = self._swaps()
        best = self.score(self.sequences, self.ends)
        for source in range(len(self.robots)):
            position = 0
            while position < len(self.sequences[source]):
                if self.spent:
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

    def _swaps(self) -> bool:
        """Two jobs next to each other in a sequence exchanged, each done from either end."""
        best = self.score(self.sequences, self.ends)
        improved = False
        for robot, sequence in enumerate(self.sequences):
            for i in range(len(sequence) - 1):
                if self.spent:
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

    def kick(self, rng: random.Random, count: int) -> None:
        """``count`` jobs, drawn at random, each moved to a random place of a random able
        robot's sequence (done from a random end of its edge)."""
        for _ in range(count):
            busy = [i for i, sequence in enumerate(self.sequences) if sequence]
            if not busy:
                return
            source = rng.choice(busy)
            position = rng.randrange(len(self.sequences[source]))
            task = self.sequences[source].pop(position)
            self.ends[source] = self._run(source, self.sequences[source])
            ways = [(r, o) for r in range(len(self.robots)) for o in self.options(task, r)]
            rng.shuffle(ways)
            for target, option in ways:
                trial = list(self.sequences[target])
                trial.insert(rng.randrange(len(trial) + 1), option)
                trial_ends = self._run(target, trial)
                if trial_ends:
                    self.sequences[target], self.ends[target] = trial, trial_ends
                    break
            else:  # nowhere else: back where it was
                self.sequences[source].insert(position, task)
                self.ends[source] = self._run(source, self.sequences[source])

    # ------------------------------------------------------------------ the result

    def schedule(self) -> Schedule:
        sequences = [[(t.need, t.at, t.to) for t in s] for s in self.sequences]
        return timed(self.problem, self.routes, sequences, list(self.remote.values()))


def improve(
    bounds: Bounds,
    schedule: Schedule,
    budget: int,
    target: Fraction | None = None,
    kicks: bool = True,
) -> Schedule:
    """A schedule at least as good as ``schedule`` on the same routes, by local search
    evaluating at most about ``budget`` schedules (or until the makespan reaches ``target``,
    a lower bound). With ``kicks``, an iterated local search: from the best schedule so far,
    a few jobs are moved at random (a seeded generator) and the search descends again.
    Deterministic: no clock is read."""
    search = _Search(bounds, schedule)
    search.budget = budget
    goal = None if target is None else math.ceil(TICKS * target)

    def descend() -> tuple[int, int]:
        score = search.score(search.sequences, search.ends)
        while not search.spent and (goal is None or score[0] > goal):
            if not search.step():
                break
            score = search.score(search.sequences, search.ends)
        return score

    best = descend()
    kept = ([list(s) for s in search.sequences], [list(e) for e in search.ends])
    rng = random.Random(KICK_SEED)
    while kicks and not search.spent and (goal is None or best[0] > goal):
        search.sequences = [list(s) for s in kept[0]]
        search.ends = [list(e) for e in kept[1]]
        search.kick(rng, KICKED)
        found = descend()
        if found < best:
            best = found
            kept = ([list(s) for s in search.sequences], [list(e) for e in search.ends])
    search.sequences, search.ends = kept
    better = search.schedule()
    return better if better.makespan < schedule.makespan else schedule
