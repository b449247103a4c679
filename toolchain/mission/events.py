"""Operator events: the TOML file of what the operator validated since the last plan (robots
reported somewhere, edges explored, obstacles detected or secured, vehicles lost, objectives
changed), its validation, and applying it, in order, to a mission to get the next one.

The format is in docs/mission.md ("Events"). Reading (:func:`parse_events`) checks the shape
of the file alone; applying (:func:`apply_events`) checks every event against the mission as
it stands after the events before it, collects every problem, and raises them together as an
:class:`EventsError` positioned in the events file.
"""

from __future__ import annotations

import os
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

from toolchain.mission.errors import MissionDiagnostic, MissionError
from toolchain.mission.load import (
    _NAME,
    RESERVED,
    _describe,
    _syntax_error,
    known,
    parse_mission,
    too_deep_toml,
)
from toolchain.mission.locate import KeyPath, format_path, locate
from toolchain.mission.model import MODES, Batteries, Edge, Goal, Mission, Mode, Obstacle, Vehicle
from toolchain.mission.write import to_toml

EventKind = Literal["reported", "explored", "detected", "secured", "lost", "objective", "battery"]
EVENT_KINDS: tuple[EventKind, ...] = (
    "reported",
    "explored",
    "detected",
    "secured",
    "lost",
    "objective",
    "battery",
)
TOP_KEYS = ("mission", "name", "event")
_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {  # kind -> (required, optional)
    "reported": (("vehicle", "at"), ()),
    "explored": (("between", "mode"), ("by",)),
    "detected": (("obstacle", "type", "at"), ()),
    "secured": (("obstacle",), ("by",)),
    "lost": (("vehicle",), ()),
    "objective": (("vehicle", "at"), ()),
    "battery": (("vehicle", "level"), ()),
}
_NUMBERED = re.compile(r"(.*?)(\d+)\Z")


class EventsError(MissionError):
    """Invalid events (or events that contradict the mission): every problem, in file order."""


# ---------------------------------------------------------------------------- the model


@dataclass(frozen=True, kw_only=True)
class _Event:
    index: int = field(default=-1, compare=False)  # its place in the file: event[index]
    note: str | None = None  # the operator's free text, kept for the log only


@dataclass(frozen=True)
class Reported(_Event):
    """A vehicle was reported at a location."""

    vehicle: str
    at: str


@dataclass(frozen=True)
class Explored(_Event):
    """An edge was explored, by air and/or by ground (``by``: the robot, when known)."""

    between: tuple[str, str]
    modes: tuple[Mode, ...]
    by: str | None = None


@dataclass(frozen=True)
class Detected(_Event):
    """A new obstacle was found."""

    obstacle: str
    type: str
    at: str


@dataclass(frozen=True)
class Secured(_Event):
    """A known obstacle was made safe (``by``: the robot, when known)."""

    obstacle: str
    by: str | None = None


@dataclass(frozen=True)
class Lost(_Event):
    """A robot is lost or unavailable: it leaves the mission."""

    vehicle: str


@dataclass(frozen=True)
class NewObjective(_Event):
    """A vehicle (a human group) must now end at ``at``."""

    vehicle: str
    at: str


@dataclass(frozen=True)
class BatteryLevel(_Event):
    """A robot's battery was measured at ``level`` (in the mission's battery unit)."""

    vehicle: str
    level: int


Event = Reported | Explored | Detected | Secured | Lost | NewObjective | BatteryLevel


@dataclass(frozen=True)
class Events:
    """A validated events file: ``follows`` is the mission they apply to (key ``mission``),
    ``name`` the next mission's name, when given."""

    events: tuple[Event, ...] = ()
    follows: str | None = None
    name: str | None = None
    file: str = field(default="<events>", compare=False)
    positions: Mapping[KeyPath, tuple[int, int]] = field(
        default_factory=dict, compare=False, repr=False
    )

    def diagnostic(self, path: KeyPath, message: str) -> MissionDiagnostic:
        line, column = _position(self.positions, path)
        return MissionDiagnostic(self.file, line, column, format_path(path), message)

    def where(self, index: int) -> str:
        """``event[3], line 12``: for messages pointing at another event."""
        line = _position(self.positions, ("event", index))[0]
        return f"event[{index}]" + ("" if line is None else f", line {line}")


def _position(
    positions: Mapping[KeyPath, tuple[int, int]], path: KeyPath
) -> tuple[int | None, int | None]:
    for k in range(len(path), 0, -1):
        if path[:k] in positions:
            return positions[path[:k]]
    return None, None


# ---------------------------------------------------------------------------- reading


def load_events(path: str | os.PathLike[str]) -> Events:
    """Read an events file; EventsError lists every problem of its shape."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise EventsError(
            [MissionDiagnostic(str(path), None, None, "", f"cannot read events: {exc}")]
        ) from None
    return parse_events(text, str(path))


def parse_events(text: str, filename: str = "<events>") -> Events:
    """Validate the shape of an events file given as TOML text (not yet against a mission)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise EventsError([_syntax_error(exc, text, filename)]) from None
    except RecursionError:
        raise EventsError(too_deep_toml(text, filename).errors) from None
    reader = _Reader(filename, locate(text))
    events = reader.read(data)
    if reader.errors:
        raise EventsError(reader.errors)
    return events


class _Reader:
    def __init__(self, file: str, positions: dict[KeyPath, tuple[int, int]]) -> None:
        self.file = file
        self.positions = positions
        self.errors: list[MissionDiagnostic] = []

    def error(self, path: KeyPath, message: str) -> None:
        line, column = _position(self.positions, path)
        self.errors.append(MissionDiagnostic(self.file, line, column, format_path(path), message))

    def string(self, t: Mapping[str, Any], path: KeyPath, key: str) -> str | None:
        if key not in t:
            return None
        value = t[key]
        if not isinstance(value, str):
            self.error((*path, key), f"expected a string, got {_describe(value)}")
            return None
        return value

    def read(self, data: dict[str, Any]) -> Events:
        for key in data:
            if key not in TOP_KEYS:
                self.error((key,), f"unknown key '{key}' (expected: {', '.join(TOP_KEYS)})")
        follows = self.string(data, (), "mission")
        name = self.string(data, (), "name")
        if name is not None and not name.strip():
            self.error(("name",), "the next mission's name must not be empty")
        raw = data.get("event", [])
        if not isinstance(raw, list):
            self.error(("event",), f"expected an array of tables, got {_describe(raw)}")
            raw = []
        events = [self.event(item, i) for i, item in enumerate(raw)]
        return Events(
            tuple(e for e in events if e is not None), follows, name, self.file, self.positions
        )

    def event(self, item: object, index: int) -> Event | None:
        path: KeyPath = ("event", index)
        if not isinstance(item, dict):
            self.error(path, f"expected a table, got {_describe(item)}")
            return None
        kinds = ", ".join(EVENT_KINDS)
        if "kind" not in item:
            self.error(path, f"missing key 'kind' (one of: {kinds})")
            return None
        kind = item["kind"]
        if kind not in EVENT_KINDS:
            what = f"'{kind}'" if isinstance(kind, str) else _describe(kind)
            self.error((*path, "kind"), f"unknown event kind {what} (known: {kinds})")
            return None
        required, optional = _KEYS[kind]
        expected = ("kind", *required, *optional, "note")
        before = len(self.errors)
        for key in item:
            if key not in expected:
                self.error(
                    (*path, key),
                    f"unknown key '{key}' (expected for kind = \"{kind}\": {', '.join(expected)})",
                )
        for key in required:
            if key not in item:
                self.error(path, f"missing key '{key}' (a '{kind}' event needs it)")
        s = {k: self.string(item, path, k) for k in ("vehicle", "at", "obstacle", "type", "by")}
        note = self.string(item, path, "note")
        between = self.pair(item, path) if "between" in item else None
        modes = self.modes(item, path) if "mode" in item else None
        if kind == "detected" and s["obstacle"] is not None:
            self.check_name((*path, "obstacle"), s["obstacle"])
        level = item.get("level")
        if "level" in item and (isinstance(level, bool) or not isinstance(level, int)):
            self.error(
                (*path, "level"),
                f"expected a whole number of battery units, got {_describe(level)}",
            )
        if len(self.errors) > before:
            return None
        common: dict[str, Any] = {"index": index, "note": note}
        if kind == "reported":
            return Reported(str(s["vehicle"]), str(s["at"]), **common)
        if kind == "explored":
            assert between is not None and modes is not None
            return Explored(between, modes, s["by"], **common)
        if kind == "detected":
            return Detected(str(s["obstacle"]), str(s["type"]), str(s["at"]), **common)
        if kind == "secured":
            return Secured(str(s["obstacle"]), s["by"], **common)
        if kind == "lost":
            return Lost(str(s["vehicle"]), **common)
        if kind == "battery":
            return BatteryLevel(str(s["vehicle"]), int(item["level"]), **common)
        return NewObjective(str(s["vehicle"]), str(s["at"]), **common)

    def pair(self, item: Mapping[str, Any], path: KeyPath) -> tuple[str, str] | None:
        value, at = item["between"], (*path, "between")
        if not (isinstance(value, list) and len(value) == 2):
            self.error(at, f"expected two locations, got {_describe(value)}")
            return None
        for i, end in enumerate(value):
            if not isinstance(end, str):
                self.error((*at, i), f"expected a location name, got {_describe(end)}")
                return None
        if value[0] == value[1]:
            self.error(at, f"self-loop: both ends are '{value[0]}'")
            return None
        return (value[0], value[1])

    def modes(self, item: Mapping[str, Any], path: KeyPath) -> tuple[Mode, ...] | None:
        """``mode = "air"`` or ``mode = ["air", "ground"]``."""
        value, at = item["mode"], (*path, "mode")
        values = value if isinstance(value, list) else [value]
        if not values:
            self.error(at, "must name at least one exploration mode (air, ground)")
            return None
        out: list[Mode] = []
        for i, mode in enumerate(values):
            where = (*at, i) if isinstance(value, list) else at
            if mode not in MODES:
                what = f"'{mode}'" if isinstance(mode, str) else _describe(mode)
                self.error(where, f"unknown exploration mode {what} (known: air, ground)")
                return None
            if mode in out:
                self.error(where, f"mode '{mode}' given twice")
                return None
            out.append(mode)
        return tuple(out)

    def check_name(self, path: KeyPath, name: str) -> None:
        if not _NAME.match(name):
            self.error(path, f"invalid name '{name}': use letters, digits and _, not first a digit")
        elif name in RESERVED:
            self.error(path, f"name '{name}' is reserved (a planning type)")


# ---------------------------------------------------------------------------- applying


@dataclass(frozen=True)
class Applied:
    """The next mission, what changed (one line each, in event order), and harmless oddities
    worth telling the operator (an edge explored again)."""

    mission: Mission
    changes: tuple[str, ...]
    notes: tuple[str, ...] = ()


def next_name(name: str) -> str:
    """The next mission's default name: ``cohoma-step1`` → ``cohoma-step2``, ``flood`` →
    ``flood-2`` (a trailing number is incremented, keeping its width)."""
    match = _NUMBERED.match(name)
    if match is None:
        return f"{name}-2"
    digits = match.group(2)
    return match.group(1) + str(int(digits) + 1).zfill(len(digits))


def apply_events(mission: Mission, events: Events, name: str | None = None) -> Applied:
    """The mission after ``events``, in order; EventsError lists every contradiction.

    The next mission is named ``name``, else the events' ``name``, else :func:`next_name`.
    """
    state = _State(mission, events)
    if events.follows is not None and events.follows != mission.name:
        state.error(
            ("mission",),
            f"these events follow mission '{events.follows}', not '{mission.name}' "
            f"({mission.file or 'the mission given'})",
        )
    for event in events.events:
        state.apply(event)
    next_mission = replace(state.mission(), name=name or events.name or next_name(mission.name))
    if not state.errors:
        try:  # the whole mission again: e.g. an objective that can no longer be reached
            parse_mission(to_toml(next_mission), events.file)
        except MissionError as error:
            state.errors += [
                MissionDiagnostic(
                    events.file,
                    None,
                    None,
                    "",
                    "the next mission would be invalid: "
                    + (f"{d.key_path}: " if d.key_path else "")
                    + d.message,
                )
                for d in error.errors
            ]
    if state.errors:
        raise EventsError(state.errors)
    return Applied(next_mission, tuple(state.changes), tuple(state.notes))


class _State:
    """The mission as it stands after the events applied so far."""

    def __init__(self, mission: Mission, events: Events) -> None:
        self.base = mission
        self.events = events
        self.errors: list[MissionDiagnostic] = []
        self.changes: list[str] = []
        self.notes: list[str] = []
        self.vehicles = {v.name: v for v in mission.vehicles}
        self.lost: dict[str, int] = {}  # vehicle -> index of the event
        self.obstacles = {o.name: o for o in mission.obstacles}
        self.detected: dict[str, int] = {}  # obstacle -> index of its detection event
        self.secured: dict[str, int] = {}  # obstacle -> index of its securing event
        self.explored: dict[Mode, list[Edge]] = {
            "air": list(mission.explored_air),
            "ground": list(mission.explored_ground),
        }
        self.goals = {g.vehicle: g.at for g in mission.objective}
        self.charges: dict[str, int] = {}  # robot -> its measured battery level
        self.detections: dict[str, int] = {}  # obstacle -> index of its first detection
        for e in events.events:
            if isinstance(e, Detected):
                self.detections.setdefault(e.obstacle, e.index)
        self.names = {
            **{n.name: "a location" for n in mission.locations},
            **{n.name: "a vehicle kind" for n in mission.kinds},
            **{n.name: "a vehicle" for n in mission.vehicles},
            **{n.name: "an obstacle type" for n in mission.obstacle_types},
            **{n.name: "an obstacle of the mission" for n in mission.obstacles},
        }

    def error(self, path: KeyPath, message: str) -> None:
        self.errors.append(self.events.diagnostic(path, message))

    def mission(self) -> Mission:
        return replace(
            self.base,
            vehicles=tuple(self.vehicles.values()),
            obstacles=tuple(self.obstacles.values()),
            explored_air=tuple(self.explored["air"]),
            explored_ground=tuple(self.explored["ground"]),
            objective=tuple(Goal(v, at) for v, at in self.goals.items()),
            batteries=self.batteries(),
            file="",
        )

    def batteries(self) -> Batteries | None:
        """The batteries of the robots still in the mission, at their measured levels."""
        b = self.base.batteries
        if b is None:
            return None
        robots = tuple(
            (name, replace(battery, initial=self.charges.get(name, battery.initial)))
            for name, battery in b.robots
            if name in self.vehicles
        )
        return replace(b, robots=robots)

    # ------------------------------------------------------------------ references

    def vehicle(self, path: KeyPath, name: str) -> Vehicle | None:
        if name in self.lost:
            self.error(path, f"vehicle '{name}' was lost ({self.events.where(self.lost[name])})")
            return None
        if name not in self.vehicles:
            self.error(path, f"unknown vehicle '{name}' ({known(list(self.vehicles))})")
            return None
        return self.vehicles[name]

    def robot(self, path: KeyPath, name: str) -> Vehicle | None:
        vehicle = self.vehicle(path, name)
        if vehicle is not None and not self.base.kind(vehicle.kind).robot:
            self.error(path, f"'{name}' is not a robot ({vehicle.kind})")
            return None
        return vehicle

    def location(self, path: KeyPath, name: str) -> bool:
        names = [loc.name for loc in self.base.locations]
        if name in names:
            return True
        self.error(path, f"unknown location '{name}' ({known(names)})")
        return False

    def obstacle(self, path: KeyPath, name: str, index: int) -> Obstacle | None:
        if name in self.obstacles:
            return self.obstacles[name]
        later = self.detections.get(name)
        if later is not None and later > index:
            self.error(
                path,
                f"obstacle '{name}' is secured before it is detected "
                f"({self.events.where(later)}); put the detection first",
            )
        elif later is None:
            self.error(
                path,
                f"obstacle '{name}' was never detected ({known(list(self.obstacles))}); "
                "add a 'detected' event before this one",
            )
        return None  # a detection that failed is reported there

    # ------------------------------------------------------------------ events

    def apply(self, event: Event) -> None:
        path: KeyPath = ("event", event.index)
        if isinstance(event, Reported):
            self.reported(event, path)
        elif isinstance(event, Explored):
            self.explored_edge(event, path)
        elif isinstance(event, Detected):
            self.detect(event, path)
        elif isinstance(event, Secured):
            self.secure(event, path)
        elif isinstance(event, Lost):
            self.lose(event, path)
        elif isinstance(event, BatteryLevel):
            self.battery(event, path)
        else:
            self.objective(event, path)

    def reported(self, event: Reported, path: KeyPath) -> None:
        vehicle = self.vehicle((*path, "vehicle"), event.vehicle)
        if self.location((*path, "at"), event.at) and vehicle is not None:
            if vehicle.at != event.at:
                self.changes.append(f"{vehicle.name} at {event.at} (was {vehicle.at})")
            self.vehicles[vehicle.name] = replace(vehicle, at=event.at)

    def explored_edge(self, event: Explored, path: KeyPath) -> None:
        a, b = event.between
        ok = self.location((*path, "between", 0), a)
        if not (self.location((*path, "between", 1), b) and ok):
            return
        try:
            edge = self.base.edge(a, b)
        except KeyError:
            self.error((*path, "between"), f"no edge between '{a}' and '{b}'")
            return
        robot = self.robot((*path, "by"), event.by) if event.by is not None else None
        if event.by is not None and robot is None:
            return
        for mode in event.modes:
            if robot is not None:
                kind = self.base.kind(robot.kind)
                if mode not in kind.explores:
                    explores = " and ".join(kind.explores) or "nothing"
                    self.error(
                        (*path, "mode"),
                        f"{robot.name} ({kind.name}) does not explore by {mode} "
                        f"(it explores {'by ' if kind.explores else ''}{explores})",
                    )
                    continue
                if not self.base.can_use(kind, edge):
                    self.error(
                        (*path, "between"), f"{robot.name} ({kind.name}) may not use edge {edge}"
                    )
                    continue
            elif not self.someone_explores(mode, edge, path):
                continue
            if edge in self.explored[mode]:
                self.notes.append(f"{edge} was already explored by {mode}")
                continue
            self.explored[mode].append(edge)
            self.changes.append(f"{edge} explored by {mode}")

    def someone_explores(self, mode: Mode, edge: Edge, path: KeyPath) -> bool:
        """Whether a robot of the mission (not lost) explores by ``mode`` on ``edge``."""
        kinds = {self.base.kind(v.kind) for v in self.vehicles.values()}
        by_mode = sorted((k for k in kinds if mode in k.explores), key=lambda k: k.name)
        if not by_mode:
            self.error((*path, "mode"), f"no robot of the mission explores by {mode}")
            return False
        if not any(self.base.can_use(k, edge) for k in by_mode):
            names = ", ".join(k.name for k in by_mode)
            self.error(
                (*path, "between"),
                f"edge {edge} cannot be explored by {mode}: {names} may not use it "
                f"(allowed: {', '.join(edge.kinds)})",
            )
            return False
        return True

    def detect(self, event: Detected, path: KeyPath) -> None:
        name = event.obstacle
        at_name = (*path, "obstacle")
        if name in self.detected:
            first = self.events.where(self.detected[name])
            self.error(at_name, f"obstacle '{name}' is detected twice (first at {first})")
            return
        if name in self.obstacles or name in self.names:
            what = self.names.get(name, "an obstacle")
            self.error(at_name, f"name '{name}' is already used by {what}: choose a new name")
            return
        types = [t.name for t in self.base.obstacle_types]
        ok = event.type in types
        if not ok:
            self.error((*path, "type"), f"unknown obstacle type '{event.type}' ({known(types)})")
        if self.location((*path, "at"), event.at) and ok:
            self.obstacles[name] = Obstacle(name, event.type, event.at, secured=False)
            self.detected[name] = event.index
            self.changes.append(f"{event.type} {name} detected at {event.at}")

    def secure(self, event: Secured, path: KeyPath) -> None:
        obstacle = self.obstacle((*path, "obstacle"), event.obstacle, event.index)
        robot = self.robot((*path, "by"), event.by) if event.by is not None else None
        if obstacle is None or (event.by is not None and robot is None):
            return
        if obstacle.secured:
            since = (
                f" ({self.events.where(self.secured[obstacle.name])})"
                if obstacle.name in self.secured
                else " (in the mission)"
            )
            self.error((*path, "obstacle"), f"obstacle '{obstacle.name}' is already secured{since}")
            return
        otype = self.base.obstacle_type(obstacle.type)
        if robot is not None and robot.kind not in otype.secured_by:
            self.error(
                (*path, "by"),
                f"{robot.name} ({robot.kind}) cannot secure a {otype.name} "
                f"(secured by: {', '.join(otype.secured_by)})",
            )
            return
        self.obstacles[obstacle.name] = replace(obstacle, secured=True)
        self.secured[obstacle.name] = event.index
        self.changes.append(f"{obstacle.type} {obstacle.name} at {obstacle.at} secured")

    def lose(self, event: Lost, path: KeyPath) -> None:
        vehicle = self.vehicle((*path, "vehicle"), event.vehicle)
        if vehicle is None:
            return
        if not self.base.kind(vehicle.kind).robot:
            self.error(
                (*path, "vehicle"),
                f"only robots can be lost: '{vehicle.name}' is a human group ({vehicle.kind})",
            )
            return
        del self.vehicles[vehicle.name]
        self.lost[vehicle.name] = event.index
        self.changes.append(f"{vehicle.name} lost: removed from the mission")
        if self.goals.pop(vehicle.name, None) is not None:
            self.changes.append(f"objective of {vehicle.name} dropped")

    def battery(self, event: BatteryLevel, path: KeyPath) -> None:
        robot = self.robot((*path, "vehicle"), event.vehicle)
        if robot is None:
            return
        battery = self.base.battery(robot.name)
        if battery is None:
            self.error(
                (*path, "vehicle"),
                f"{robot.name} has no battery in the mission (add one under [batteries])",
            )
        elif not 0 <= event.level <= battery.capacity:
            self.error(
                (*path, "level"),
                f"{robot.name}'s battery level {event.level} is out of range: from 0 to its "
                f"capacity {battery.capacity}",
            )
        else:
            before = self.charges.get(robot.name, battery.initial)
            if before != event.level:
                self.changes.append(f"{robot.name}'s battery at {event.level} (was {before})")
            self.charges[robot.name] = event.level

    def objective(self, event: NewObjective, path: KeyPath) -> None:
        vehicle = self.vehicle((*path, "vehicle"), event.vehicle)
        if self.location((*path, "at"), event.at) and vehicle is not None:
            before = self.goals.get(vehicle.name)
            if before != event.at:
                was = f" (was {before})" if before else ""
                self.changes.append(f"objective: {vehicle.name} to {event.at}{was}")
            self.goals[vehicle.name] = event.at
