"""A schedule of the route model: each group's route, the robots' jobs (an action, with the
one move before it) and the walks, with their times. The heuristic builds schedules;
:func:`toolchain.routes.plan.plan_of` turns one into a plan of the route model."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from toolchain.routes.candidates import Route
from toolchain.routes.problem import Need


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
