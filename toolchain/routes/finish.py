"""The last touches to a schedule before it becomes a plan: securings of one place ending
apart, and each robot of the objective's last move to its place (the schedule's
``parks``); with the lower bound those robots' ways give on every plan."""

from __future__ import annotations

from dataclasses import replace
from fractions import Fraction

from toolchain.routes.problem import EPSILON, Explore, RouteProblem
from toolchain.routes.schedule import Job, Park, Schedule, walks_after


def finished(problem: RouteProblem, schedule: Schedule) -> Schedule:
    """``schedule`` made a plan's: :func:`separated`, then :func:`parked`."""
    return parked(problem, separated(problem, schedule))


def _clashes(problem: RouteProblem, jobs: tuple[Job, ...]) -> bool:
    ends: set[tuple[str, Fraction]] = set()
    for job in jobs:
        if not isinstance(job.need, Explore):
            key = (job.at, job.end)
            if key in ends:
                return True
            ends.add(key)
    return False


def separated(problem: RouteProblem, schedule: Schedule) -> Schedule:
    """``schedule`` with no two securings of one place ending at the same instant: each
    sets ``clear(place)`` at its end, and two changes of one state variable at one instant
    are a conflict (a place holds several obstacles). Jobs are timed again in the order
    they started, each robot as early as it can, a securing one tick later while it would
    end with another of its place; then the walks, as early as their needs allow. Unchanged
    when nothing clashes."""
    if not _clashes(problem, schedule.jobs):
        return schedule
    state = {r.name: (r.at, Fraction(0)) for r in problem.robots}
    ends: set[tuple[str, Fraction]] = set()
    jobs: list[Job] = []
    for job in sorted(schedule.jobs, key=lambda j: j.start):
        holds = problem.occupies(job.need)
        if holds:
            at, free = state[job.robot]
            if at == job.at:
                job = replace(job, start=free, origin=None, move_start=Fraction(0), move_minutes=0)
            else:
                move = problem.move(problem.kind(problem.mission.vehicle(job.robot)), at, job.at)
                assert move is not None  # it made that move before
                job = replace(
                    job,
                    start=free + move + EPSILON,
                    origin=at,
                    move_start=free,
                    move_minutes=move,
                )
        if not isinstance(job.need, Explore):
            while (job.at, job.end) in ends:
                job = replace(job, start=job.start + EPSILON)
            ends.add((job.at, job.end))
        if holds:
            state[job.robot] = (job.to, job.end + EPSILON)
        jobs.append(job)
    walks = walks_after(schedule.routes, {job.need: job.end for job in jobs})
    return replace(schedule, jobs=tuple(jobs), walks=walks)


def parked(problem: RouteProblem, schedule: Schedule) -> Schedule:
    """``schedule`` with each robot of the objective moved to its place once its last job
    holding it is done (one tick after it; a securing from a distance holds no robot), by
    one shortest move, or not at all when it is there."""
    parks = []
    for robot in problem.robots:
        goal = problem.goals.get(robot.name)
        if goal is None:
            continue
        at, free = robot.at, Fraction(0)
        mine = [j for j in schedule.jobs if j.robot == robot.name and problem.occupies(j.need)]
        if mine:
            last = max(mine, key=lambda j: j.end)
            at, free = last.to, last.end + EPSILON
        if at == goal:
            parks.append(Park(robot.name, goal))
            continue
        minutes = problem.move(problem.kind(robot), at, goal)
        if minutes is None:  # never: its jobs keep it where its start can reach (floor)
            raise ValueError(f"{robot.name} cannot move from {at} to {goal}")
        parks.append(Park(robot.name, goal, at, free, minutes))
    return replace(schedule, parks=tuple(parks))


def floor(problem: RouteProblem) -> Fraction:
    """A lower bound on every plan's makespan from the robots of the objective: each one's
    fastest journey to its place (each edge at the faster of moving and exploring it), in
    time units (the mission's loader makes sure each place can be reached)."""
    out = Fraction(0)
    for robot in problem.robots:
        goal = problem.goals.get(robot.name)
        if goal is not None:
            minutes = problem.journey(robot, goal)
            if minutes is None:
                raise ValueError(f"{robot.name} can never reach {goal}")
            out = max(out, Fraction(minutes))
    return out
