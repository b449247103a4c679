"""Advancing a mission along a plan: the mission's state after the plan has run until minute T
(where each vehicle is, which edges are explored, which obstacles are secured).

One rule: an action counts when it has *ended* by T. A vehicle in the middle of an action at
T is where that action started (a robot is not assumed to have arrived, an exploration not
yet done is not explored, a securing not finished leaves the obstacle unsecured); the action
is reported as running. Times are the operator's minutes (the plan's cleaned times, see
docs/plan.md), so "until minute 4" after ``00:00–04:00 uav1 explores L1–L5`` has uav1 at L5.

The plan is given as plain :class:`Activity` records (the pipeline reads them from
``hanml plan --json``); actions are recognised from the mission itself: a kind's move
(``walk``, ``fly``, ``roll``), ``explore_<mode>`` and ``secure_<ObstacleType>``. The whole
plan is checked against the mission (vehicles, locations, obstacles, where each vehicle is
when its next action starts), so a plan made for another mission is refused.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from fractions import Fraction

from toolchain.mission.errors import MissionDiagnostic, MissionError
from toolchain.mission.model import (
    MODES,
    MOVES,
    ROOT_OBSTACLE,
    Batteries,
    Edge,
    Mission,
    Mode,
)


class AdvanceError(MissionError):
    """A plan that does not fit the mission, or a bad time: every problem found."""


@dataclass(frozen=True)
class Activity:
    """One action of a plan, in minutes from the plan's start; ``ref`` says where it comes
    from, for messages (``plan.actions[2]``)."""

    name: str
    arguments: tuple[str, ...]
    start: Fraction
    end: Fraction
    ref: str = ""

    @property
    def call(self) -> str:
        return f"{self.name}({', '.join(self.arguments)})"


@dataclass(frozen=True)
class Advanced:
    """The mission at minute ``until``, the actions done and running then, what changed
    (one line each), and a note for each running action."""

    mission: Mission
    until: Fraction
    plan_end: Fraction
    done: tuple[Activity, ...]
    running: tuple[Activity, ...]
    changes: tuple[str, ...]
    notes: tuple[str, ...] = ()


def _minutes(value: Fraction) -> str:
    return str(value.numerator) if value.denominator == 1 else f"{float(value):g}"


def _charged(mission: Mission, charges: Mapping[str, int], changes: list[str]) -> Batteries | None:
    """The mission's batteries with the robots' levels at the minute advanced to."""
    b = mission.batteries
    if b is None:
        return None
    robots = []
    for robot, battery in b.robots:
        level = max(0, min(battery.capacity, charges.get(robot, battery.initial)))
        if level != battery.initial:
            changes.append(f"{robot}'s battery at {level} {b.unit} (was {battery.initial})")
        robots.append((robot, replace(battery, initial=level)))
    return replace(b, robots=tuple(robots))


def advance(
    mission: Mission,
    activities: Iterable[Activity],
    until: Fraction,
    *,
    source: str = "<plan>",
    name: str | None = None,
    charges: Mapping[str, int] | None = None,
) -> Advanced:
    """The mission after the plan has run until minute ``until`` (≥ 0; past the plan's end,
    the state at its end). Keeps the mission's name unless ``name`` is given. ``charges``:
    each robot's battery level at ``until`` (what the plan used, a running action's use
    counted and a running recharge not: the conservative level), when the mission has
    batteries."""
    actions = sorted(activities, key=lambda a: (a.start, a.end, a.ref))
    errors: list[MissionDiagnostic] = []

    def error(ref: str, message: str) -> None:
        errors.append(MissionDiagnostic(source, None, None, ref, message))

    if until < 0:
        error("", f"--until must be a minute ≥ 0, got {_minutes(until)}")
    vehicles = {v.name: v for v in mission.vehicles}
    where = {v.name: v.at for v in mission.vehicles}  # following the whole plan, for checks
    position = dict(where)  # following the actions done by `until`
    explored: dict[Mode, list[Edge]] = {
        "air": list(mission.explored_air),
        "ground": list(mission.explored_ground),
    }
    obstacles = {o.name: o for o in mission.obstacles}
    locations = {loc.name for loc in mission.locations}
    types = {t.name: t for t in mission.obstacle_types}
    done: list[Activity] = []
    running: list[Activity] = []
    changes: list[str] = []
    for action in actions:
        ref = action.ref
        if action.end < action.start:
            error(ref, f"{action.call} ends (minute {action.end}) before it starts")
            continue
        if action.name == "recharge" and len(action.arguments) == 2:
            who, at = action.arguments
            if mission.battery(who) is None:
                error(ref, f"{action.call}: {who} has no battery in this mission")
            elif where[who] != at:
                error(ref, f"{action.call}: {who} is at {where[who]}, not at {at}")
            elif action.end <= until:
                done.append(action)
            elif action.start < until:
                running.append(action)
            continue
        if len(action.arguments) != 3:
            error(ref, f"{action.call}: expected 3 arguments, got {len(action.arguments)}")
            continue
        who, x, y = action.arguments
        if who not in vehicles:
            error(ref, f"{action.call}: unknown vehicle '{who}': not a plan of this mission")
            continue
        kind = mission.kind_of(who)
        mode = next((m for m in MODES if action.name == f"explore_{m}"), None)
        secures = action.name.startswith("secure_") and action.name[7:] in types
        if action.name in MOVES or mode is not None:
            bad = [loc for loc in (x, y) if loc not in locations]
            if bad:
                error(ref, f"{action.call}: unknown location '{bad[0]}'")
                continue
            if action.name in MOVES and action.name != kind.move:
                error(ref, f"{action.call}: {who} is a {kind.name}, which does not {action.name}")
                continue
            if mode is not None and mode not in kind.explores:
                error(ref, f"{action.call}: {who} ({kind.name}) does not explore by {mode}")
                continue
            if where[who] != x:
                error(
                    ref,
                    f"{action.call} starts from {x}, but {who} is at {where[who]} then: "
                    "not a plan of this mission",
                )
                where[who] = y  # follow the plan from there: one error, not a cascade
                continue
            where[who] = y
            edge: Edge | None = None
            if mode is not None:
                try:
                    edge = mission.edge(x, y)
                except KeyError:
                    error(ref, f"{action.call}: no edge between '{x}' and '{y}'")
                    continue
            if action.end <= until:
                done.append(action)
                position[who] = y
                if mode is not None and edge is not None and edge not in explored[mode]:
                    explored[mode].append(edge)
                    changes.append(f"{edge} explored by {mode}")
            elif action.start < until:
                running.append(action)
        elif secures:
            obstacle = obstacles.get(x)
            if obstacle is None:
                error(ref, f"{action.call}: unknown obstacle '{x}': not a plan of this mission")
                continue
            otype = types[obstacle.type]
            ancestors = [otype.name]
            while ancestors[-1] != ROOT_OBSTACLE:
                ancestors.append(types[ancestors[-1]].parent)
            if action.name[7:] not in ancestors:
                error(ref, f"{action.call}: {x} is a {obstacle.type}")
                continue
            if kind.name not in otype.secured_by:
                error(ref, f"{action.call}: {who} ({kind.name}) cannot secure a {otype.name}")
                continue
            if otype.on_site and where[who] != y:
                error(ref, f"{action.call}: {who} is at {where[who]}, not at {y}")
                continue
            if action.end <= until:
                done.append(action)
                if not obstacle.secured:
                    obstacles[x] = replace(obstacle, secured=True)
                    changes.append(f"{obstacle.type} {x} at {obstacle.at} secured")
            elif action.start < until:
                running.append(action)
        else:
            error(ref, f"unknown action '{action.name}': not an action of this mission's domain")
    if errors:
        raise AdvanceError(errors)
    moved = [
        f"{v.name} at {position[v.name]} (was {v.at})"
        for v in mission.vehicles
        if position[v.name] != v.at
    ]
    notes = [
        f"{a.arguments[0]} is in the middle of {a.call} (minutes {_minutes(a.start)}–"
        f"{_minutes(a.end)}): it does not count yet; {a.arguments[0]} stays at "
        f"{position[a.arguments[0]]}"
        for a in running
    ]
    next_mission = replace(
        mission,
        name=name or mission.name,
        vehicles=tuple(replace(v, at=position[v.name]) for v in mission.vehicles),
        obstacles=tuple(obstacles.values()),
        explored_air=tuple(explored["air"]),
        explored_ground=tuple(explored["ground"]),
        batteries=_charged(mission, charges or {}, changes),
        file="",
    )
    plan_end = max((a.end for a in actions), default=Fraction(0))
    return Advanced(
        next_mission,
        until,
        plan_end,
        tuple(done),
        tuple(running),
        (*moved, *changes),
        tuple(notes),
    )
