"""A schedule of the route model: each group's route, the robots' jobs (an action, with the
one move before it) and the walks, with their times. The heuristic builds schedules;
:func:`toolchain.routes.plan.plan_of` turns one into a plan of the route model."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

from toolchain.routes.candidates import Route
from toolchain.routes.problem import EPSILON, Explore, Need, RouteProblem, Secure


@dataclass(frozen=True)
class Job:
    """A robot meets a need: maybe one move from ``origin`` (at ``move_start``) to ``at``,
    then the action from ``at`` (to ``to`` for an exploration) at ``start``."""

    robot: str
    need: Need
    at: str
    to: str
    start: Fraction
    minutes: int
    origin: str | None = None
    move_start: Fraction = Fraction(0)
    move_minutes: int = 0

    @property
    def end(self) -> Fraction:
        return self.start + self.minutes


@dataclass(frozen=True)
class Walk:
    group: str
    f: str
    t: str
    start: Fraction
    minutes: int

    @property
    def end(self) -> Fraction:
        return self.start + self.minutes


@dataclass(frozen=True)
class Park:
    """A robot's way to its place in the objective, after its last job: one move from
    ``origin`` at ``start`` (None: it is there already)."""

    robot: str
    at: str
    origin: str | None = None
    start: Fraction = Fraction(0)
    minutes: int = 0

    @property
    def end(self) -> Fraction:
        return self.start + self.minutes


@dataclass(frozen=True)
class Schedule:
    """Routes (one per group), jobs (one per need, in the order they were planned), walks
    (in route order per group) and the robots' ways to their places in the objective
    (:func:`toolchain.routes.finish.parked`; empty until then)."""

    routes: tuple[Route, ...]
    jobs: tuple[Job, ...]
    walks: tuple[Walk, ...]
    parks: tuple[Park, ...] = ()

    @property
    def makespan(self) -> Fraction:
        ends = [w.end for w in self.walks] + [j.end for j in self.jobs]
        return max([*ends, *(p.end for p in self.parks)], default=Fraction(0))

    def job(self, need: Need) -> Job:
        return next(j for j in self.jobs if j.need == need)


def from_afar(problem: RouteProblem, need: Secure) -> Job:
    """A securing from a distance: the first able robot, at once (it holds no robot)."""
    minutes = problem.secure_minutes(need.obstacle)
    here = need.obstacle.at
    return Job(problem.securers(need)[0].name, need, here, here, Fraction(0), minutes)


Sequence_ = Sequence[tuple[Need, str, str]]
"""One robot's jobs in order: each need, done from one place (to another, exploring)."""


def timed(
    problem: RouteProblem,
    routes: tuple[Route, ...],
    sequences: Sequence[Sequence_],
    remote: Sequence[Job] = (),
) -> Schedule:
    """The schedule of each robot's job sequence (``sequences[i]``: ``problem.robots[i]``'s),
    each robot as early as it can: one shortest move before a job that starts elsewhere,
    the action one tick after the move, the next move one tick after the action; the
    walks as soon as their needs are met, one tick after (``remote``: securings from a
    distance, kept as they are; those it lacks are :func:`from_afar`). The one timing rule
    of the heuristic's searches."""
    jobs: list[Job] = list(remote)
    for robot, sequence in zip(problem.robots, sequences, strict=True):
        kind = problem.kind(robot)
        at, free = robot.at, Fraction(0)
        for need, start_at, end_at in sequence:
            minutes = (
                problem.explore_minutes(kind, need.edge)
                if isinstance(need, Explore)
                else problem.secure_minutes(need.obstacle)
            )
            if start_at == at:
                job = Job(robot.name, need, start_at, end_at, free, minutes)
            else:
                move = problem.move(kind, at, start_at)
                if move is None:
                    raise ValueError(f"{robot.name} cannot move from {at} to {start_at}")
                job = Job(
                    robot.name,
                    need,
                    start_at,
                    end_at,
                    free + move + EPSILON,
                    minutes,
                    at,
                    free,
                    move,
                )
            jobs.append(job)
            at, free = end_at, job.end + EPSILON
    ends = {j.need: j.end for j in jobs}
    for route in routes:  # a securing from a distance that ``remote`` lacks
        for hop in route.hops:
            for need in hop.needs:
                if need not in ends and isinstance(need, Secure):
                    job = from_afar(problem, need)
                    jobs.append(job)
                    ends[need] = job.end
    return Schedule(routes, tuple(jobs), walks_after(routes, ends))


def walks_after(routes: Sequence[Route], ends: dict[Need, Fraction]) -> tuple[Walk, ...]:
    """Each group's walks as early as they can be: the first from 0, each one tick after
    the one before and after its hop's needs end (``ends``)."""
    walks = []
    for route in routes:
        arrived = Fraction(0)
        for i, hop in enumerate(route.hops):
            begin = arrived if i == 0 else arrived + EPSILON
            for need in hop.needs:
                begin = max(begin, ends[need] + EPSILON)
            walks.append(Walk(route.group.name, hop.f, hop.t, begin, hop.walk))
            arrived = begin + hop.walk
    return tuple(walks)
