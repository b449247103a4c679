"""Reading missions: TOML text to a validated :class:`Mission`, every error collected with its
key path and (best effort) line, then raised together as one :class:`MissionError`."""

from __future__ import annotations

import math
import os
import re
import tomllib
from collections import defaultdict
from collections.abc import Sequence
from fractions import Fraction
from pathlib import Path
from typing import Any, cast

import networkx as nx

from toolchain.chronicles import typecheck
from toolchain.diagnostics import NESTING_LIMIT, too_deep
from toolchain.mission.battery import read_batteries
from toolchain.mission.errors import MissionDiagnostic, MissionError
from toolchain.mission.locate import KeyPath, format_path, locate
from toolchain.mission.model import (
    MODES,
    MOVES,
    ROOT_OBSTACLE,
    Edge,
    Goal,
    Kind,
    Location,
    Mission,
    Obstacle,
    ObstacleType,
    Units,
    Vehicle,
)

RESERVED = frozenset({"Vehicle", "Robot", "Obstacle", "Location"})
ANML_KEYWORDS = frozenset(
    {"action", "all", "and", "boolean", "constant", "exists", "false", "float", "fluent"}
    | {"forall", "goal", "implies", "infinity", "instance", "integer", "method", "not", "or"}
    | {"rational", "refines", "task", "timepoint", "true", "type", "variable", "when", "xor"}
    | {"start", "end", "duration"}
    | {"contains", "function", "motivated", "predicate", "with"}  # FAPE's dialect
)
"""The words of toolchain/anml/anml.lark and its built-in timepoints: a mission's names
become ANML names, so none may be one of these (a test keeps the list in step)."""
NUMBER_LIMIT = typecheck.NUMBER_LIMIT
"""Aries's largest integer: a distance, a duration or a coordinate beyond it cannot be
planned."""
LENGTH_UNITS = {"m": Fraction(1), "km": Fraction(1000)}
TIME_UNITS = {"s": Fraction(1, 60), "min": Fraction(1), "h": Fraction(60)}
TOP_KEYS = (
    "name",
    "units",
    "locations",
    "edges",
    "kinds",
    "vehicles",
    "obstacle_types",
    "obstacles",
    "explored",
    "objective",
    "batteries",
)
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_QUANTITY = re.compile(r"\s*([0-9][0-9./]*)?\s*([a-z]+)\s*\Z")
_NUMBERED = re.compile(r"(.*?)(\d+)\Z")
_TOML_POSITION = re.compile(r"\s*\(at (?:line (\d+), column (\d+)|end of document)\)\Z")

Table = dict[str, Any]


def load_mission(path: str | os.PathLike[str]) -> Mission:
    """Read and validate a mission file; MissionError lists every problem."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise MissionError(
            [MissionDiagnostic(str(path), None, None, "", f"cannot read mission: {exc}")]
        ) from None
    return parse_mission(text, str(path))


def parse_mission(text: str, filename: str = "<mission>") -> Mission:
    """Validate a mission given as TOML text; ``filename`` is used in messages only."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise MissionError([_syntax_error(exc, text, filename)]) from None
    except RecursionError:
        raise too_deep_toml(text, filename) from None
    reader = _Reader(text, filename)
    mission = reader.mission(data)
    if reader.errors:
        raise MissionError(reader.errors)
    return mission


def too_deep_toml(text: str, filename: str) -> MissionError:
    """TOML nested beyond the reader's stack (tomllib recurses), at the deepest bracket."""
    where = too_deep(text, filename)
    return MissionError(
        [
            MissionDiagnostic(
                filename,
                where.line,
                where.column,
                "",
                f"invalid TOML: nested too deeply (keep arrays under {NESTING_LIMIT} levels)",
            )
        ]
    )


def _syntax_error(exc: tomllib.TOMLDecodeError, text: str, filename: str) -> MissionDiagnostic:
    message = str(exc)
    match = _TOML_POSITION.search(message)
    line: int | None = None
    column: int | None = None
    if match:
        message = message[: match.start()]
        if match.group(1):
            line, column = int(match.group(1)), int(match.group(2))
        else:
            line, column = text.count("\n") + 1, len(text) - (text.rfind("\n") + 1) + 1
    return MissionDiagnostic(filename, line, column, "", f"invalid TOML: {message}")


def known(names: Sequence[str]) -> str:
    """``known: L1…L13``, ``known: H, uav1, ugv1`` or a shortened list."""
    if not names:
        return "none defined"
    numbered = [_NUMBERED.match(n) for n in names]
    if len(names) > 3 and all(numbered):
        prefixes = {m.group(1) for m in numbered if m}
        numbers = sorted(int(m.group(2)) for m in numbered if m)
        if len(prefixes) == 1 and numbers == list(range(numbers[0], numbers[0] + len(numbers))):
            (prefix,) = prefixes
            return f"known: {prefix}{numbers[0]}…{prefix}{numbers[-1]}"
    if len(names) <= 8:
        return "known: " + ", ".join(names)
    return f"known: {', '.join(names[:6])}, …, {names[-1]}; {len(names)} in all"


def _describe(value: object) -> str:
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"string '{value}'"
    if isinstance(value, int | float):
        return f"number {value}"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__


def _fraction(value: object) -> Fraction | None:
    """An exact number from an integer, a float (its decimal text) or a string like ``"1/3"``."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int):
        return Fraction(value)
    try:
        if isinstance(value, float) and math.isfinite(value):
            return Fraction(repr(value))
        if isinstance(value, str):
            return Fraction(value.strip())
    except (ValueError, ZeroDivisionError):
        pass
    return None


class _Tables:
    """Positioned, typed access to a parsed TOML document (every problem collected with its
    key path and line), and the names declared in it so far."""

    def __init__(self, text: str, file: str) -> None:
        self.text = text
        self.file = file
        self.errors: list[MissionDiagnostic] = []
        self.paths: dict[str, KeyPath] = {}  # every name declared so far -> its table
        self.declared: defaultdict[str, list[str]] = defaultdict(list)  # "kind" -> names
        self._positions: dict[KeyPath, tuple[int, int]] | None = None

    # ------------------------------------------------------------------ reporting

    def position(self, path: KeyPath) -> tuple[int | None, int | None]:
        if self._positions is None:
            self._positions = locate(self.text)
        for k in range(len(path), 0, -1):
            if path[:k] in self._positions:
                return self._positions[path[:k]]
        return None, None

    def error(self, path: KeyPath, message: str) -> None:
        line, column = self.position(path)
        self.errors.append(MissionDiagnostic(self.file, line, column, format_path(path), message))

    def where(self, path: KeyPath) -> str:
        line = self.position(path)[0]
        return format_path(path) + ("" if line is None else f", line {line}")

    # ------------------------------------------------------------------ typed access

    def table(
        self, value: object, path: KeyPath, keys: Sequence[str] | None, required: Sequence[str] = ()
    ) -> Table | None:
        """``value`` if a table; reports keys not in ``keys`` (unless None) and missing keys."""
        if not isinstance(value, dict):
            self.error(path, f"expected a table, got {_describe(value)}")
            return None
        for key in value:
            if keys is not None and key not in keys:
                self.error((*path, key), f"unknown key '{key}' (expected: {', '.join(keys)})")
        for key in required:
            if key not in value:
                self.error(path, f"missing key '{key}'")
        return value

    def array(self, data: Table, key: str) -> list[tuple[KeyPath, object]]:
        value = data.get(key, [])
        if not isinstance(value, list):
            self.error((key,), f"expected an array, got {_describe(value)}")
            return []
        return [((key, i), item) for i, item in enumerate(value)]

    def typed(
        self, t: Table, path: KeyPath, key: str, kind: type | tuple[type, ...], what: str
    ) -> Any:
        """``t[key]`` when present and of the right type, else None (reported)."""
        if key not in t:
            return None
        value = t[key]
        if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
            self.error((*path, key), f"expected {what}, got {_describe(value)}")
            return None
        return value

    def string(self, t: Table, path: KeyPath, key: str) -> str | None:
        return cast("str | None", self.typed(t, path, key, str, "a string"))

    def boolean(self, t: Table, path: KeyPath, key: str, default: bool) -> bool:
        value = self.typed(t, path, key, bool, "true or false")
        return default if value is None else bool(value)

    def coordinate(self, t: Table, path: KeyPath, key: str) -> float | None:
        value = self.typed(t, path, key, (int, float), "a number")
        if value is None:
            return None
        if not math.isfinite(value) or abs(value) > NUMBER_LIMIT:
            self.error((*path, key), f"{key} must be a finite number, got {value}")
            return None
        return float(value)

    def number(self, t: Table, path: KeyPath, key: str) -> Fraction | None:
        """A positive number (integer, decimal or ``"a/b"``)."""
        if key not in t:
            return None
        value = _fraction(t[key])
        if value is None:
            self.error((*path, key), f"expected a number, got {_describe(t[key])}")
        elif value <= 0:
            self.error((*path, key), f"{key} must be positive, got {t[key]}")
            return None
        elif not 1 / NUMBER_LIMIT <= value <= NUMBER_LIMIT:
            self.error(
                (*path, key),
                f"{key} {t[key]} is out of the planner's range "
                f"(Aries plans with numbers from 1/{NUMBER_LIMIT} to {NUMBER_LIMIT})",
            )
            return None
        return value

    def strings(self, t: Table, path: KeyPath, key: str) -> list[tuple[KeyPath, str]] | None:
        value = self.typed(t, path, key, list, "an array of strings")
        if value is None:
            return None
        out = []
        for i, item in enumerate(value):
            if isinstance(item, str):
                out.append(((*path, key, i), item))
            else:
                self.error((*path, key, i), f"expected a string, got {_describe(item)}")
        return out

    # ------------------------------------------------------------------ names and references

    def name(self, t: Table, path: KeyPath, what: str) -> str | None:
        """Register the ``name`` of a ``what`` (location, kind…); None if invalid or taken."""
        name = self.string(t, path, "name")
        if name is None:
            return None
        at = (*path, "name")
        if not _NAME.match(name):
            self.error(at, f"invalid name '{name}': use letters, digits and _, not first a digit")
        elif name in RESERVED:
            self.error(at, f"name '{name}' is reserved (a planning type)")
        elif name in ANML_KEYWORDS:
            self.error(at, f"name '{name}' is an ANML keyword: choose another name")
        elif name in self.paths:
            self.error(
                at, f"duplicate name '{name}' (already used by {self.where(self.paths[name])})"
            )
        else:
            self.paths[name] = path
            self.declared[what].append(name)
            return name
        return None

    def ref(self, path: KeyPath, value: str, what: str) -> bool:
        """Whether ``value`` names a declared ``what`` (reported if not)."""
        names = self.declared[what]
        if value in names:
            return True
        self.error(path, f"unknown {what} '{value}' ({known(names)})")
        return False

    def refs(self, t: Table, path: KeyPath, key: str, what: str) -> tuple[str, ...] | None:
        """A non-empty list of declared names, in declaration order; None if invalid."""
        items = self.strings(t, path, key)
        if items is None:
            return None
        if not items:
            self.error((*path, key), f"must name at least one {what}")
        given = {value for p, value in items if self.ref(p, value, what)}
        return tuple(n for n in self.declared[what] if n in given) if given else None

    def pair(self, value: object, path: KeyPath) -> tuple[str, str] | None:
        """Two distinct declared locations."""
        if not (isinstance(value, list) and len(value) == 2):
            self.error(path, f"expected two locations, got {_describe(value)}")
            return None
        ok = True
        for i, end in enumerate(value):
            if not isinstance(end, str):
                self.error((*path, i), f"expected a location name, got {_describe(end)}")
                ok = False
            else:
                ok = self.ref((*path, i), end, "location") and ok
        if ok and value[0] == value[1]:
            self.error(path, f"self-loop: both ends are '{value[0]}'")
            return None
        return (value[0], value[1]) if ok else None


class _Reader(_Tables):
    """Validates the mission's sections piece by piece, keeping only the valid pieces."""

    def mission(self, data: Table) -> Mission:
        self.table(data, (), TOP_KEYS, ("locations", "kinds", "vehicles", "objective"))
        units = self.units(data)
        before = len(self.errors)
        locations = self.locations(data)
        kinds = self.kinds(data)
        edges = self.edges(data)
        graph_ok = len(self.errors) == before  # else reachability errors would only cascade
        vehicles = self.vehicles(data)
        types = self.obstacle_types(data, kinds)
        obstacles = self.obstacles(data)
        explored_air, explored_ground = self.explored(data, edges)
        mission = Mission(
            name=self.string(data, (), "name") or Path(self.file).stem,
            units=units,
            locations=tuple(locations),
            kinds=tuple(kinds.values()),
            edges=tuple(edges),
            vehicles=tuple(vehicles),
            obstacle_types=tuple(types),
            obstacles=tuple(obstacles),
            explored_air=explored_air,
            explored_ground=explored_ground,
            objective=tuple(self.objective(data)),
            minimize=self.minimize(data, edges),
            batteries=read_batteries(self, data, kinds, vehicles),
            file=self.file,
        )
        if graph_ok:
            self.check_reachable(mission)
        self.check_durations(mission)
        return mission

    def check_durations(self, mission: Mission) -> None:
        """Every move and exploration takes a number of time units that Aries can hold."""
        for index, edge in enumerate(mission.edges):
            for kind in mission.kinds:
                if kind.name not in edge.kinds:
                    continue
                slowest = min(kind.speed, kind.explore_speed) if kind.explores else kind.speed
                if edge.length / slowest > NUMBER_LIMIT:
                    self.error(
                        ("edges", index, "length"),
                        f"{kind.name} takes over {NUMBER_LIMIT} time units on {edge}: out of "
                        "the planner's range (a larger time unit, units.time, may help)",
                    )
                    break

    def units(self, data: Table) -> Units:
        t = self.table(data.get("units", {}), ("units",), ("length", "time")) or {}
        return Units(self.quantity(t, "length", LENGTH_UNITS), self.quantity(t, "time", TIME_UNITS))

    def quantity(self, t: Table, key: str, units: dict[str, Fraction]) -> Fraction:
        """``"100 m"``, ``"1 min"``, or a bare number in the base unit (m, min)."""
        if key not in t:
            return Fraction(1)
        value = t[key]
        match = _QUANTITY.match(value) if isinstance(value, str) else None
        amount = _fraction(match.group(1) or "1") if match else _fraction(value)
        if amount is not None and amount > 0 and (match is None or match.group(2) in units):
            return amount * (units[match.group(2)] if match else 1)
        example = '"100 m"' if "m" in units else '"1 min"'
        self.error(
            ("units", key),
            f"expected a positive quantity like {example} (units: {', '.join(units)}), "
            f"got {_describe(value)}",
        )
        return Fraction(1)

    def locations(self, data: Table) -> list[Location]:
        out = []
        for path, raw in self.array(data, "locations"):
            t = self.table(raw, path, ("name", "x", "y"), ("name",))
            if t is None:
                continue
            name = self.name(t, path, "location")
            x, y = self.coordinate(t, path, "x"), self.coordinate(t, path, "y")
            if ("x" in t) != ("y" in t):
                self.error(path, "give both coordinates x and y, or neither")
            if name is not None:
                out.append(Location(name, x, y))
        return out

    def kinds(self, data: Table) -> dict[str, Kind]:
        out: dict[str, Kind] = {}
        keys = (
            "name",
            "move",
            "robot",
            "speed",
            "pace",
            "explores",
            "explore_speed",
            "explore_pace",
        )
        for path, raw in self.array(data, "kinds"):
            t = self.table(raw, path, keys, ("name", "move"))
            if t is None:
                continue
            name = self.name(t, path, "kind")
            move = self.string(t, path, "move")
            if move is not None and move not in MOVES:
                self.error((*path, "move"), f"unknown move '{move}' (known: {', '.join(MOVES)})")
                move = None
            robot = self.boolean(t, path, "robot", default=move != "walk")
            speed = self.rate(t, path, "speed", "pace", required=True)
            explore_speed = self.rate(t, path, "explore_speed", "explore_pace") or speed
            modes = self.strings(t, path, "explores") or []
            for p, mode in modes:
                if mode not in MODES:
                    self.error(p, f"unknown exploration mode '{mode}' (known: air, ground)")
            if modes and not robot:
                self.error((*path, "explores"), "only robots explore (this kind has robot = false)")
            if name and move and speed and explore_speed:
                explores = tuple(m for m in MODES if m in {v for _, v in modes})
                out[name] = Kind(name, move, robot, speed, explore_speed, explores)
        return out

    def rate(
        self, t: Table, path: KeyPath, speed: str, pace: str, required: bool = False
    ) -> Fraction | None:
        """A speed (length units per time unit), given directly or as a pace (its inverse)."""
        if speed in t and pace in t:
            self.error((*path, pace), f"give either '{speed}' or '{pace}', not both")
            return None
        if pace in t:
            value = self.number(t, path, pace)
            return None if value is None else 1 / value
        if speed not in t and required:
            self.error(path, f"missing key '{speed}' (or '{pace}')")
        return self.number(t, path, speed)

    def edges(self, data: Table) -> list[Edge]:
        out: list[Edge] = []
        seen: dict[frozenset[str], KeyPath] = {}
        for path, raw in self.array(data, "edges"):
            t = self.table(raw, path, ("between", "length", "kinds"), ("between", "length"))
            if t is None:
                continue
            ends = self.pair(t["between"], (*path, "between")) if "between" in t else None
            length = self.number(t, path, "length")
            every = tuple(self.declared["kind"])
            allowed = self.refs(t, path, "kinds", "kind") if "kinds" in t else every
            if ends is not None and frozenset(ends) in seen:
                first = self.where(seen[frozenset(ends)])
                self.error((*path, "between"), f"duplicate edge {ends[0]}–{ends[1]} ({first})")
            elif ends is not None and length is not None and allowed is not None:
                seen[frozenset(ends)] = path
                out.append(Edge(ends[0], ends[1], length, allowed))
        return out

    def vehicles(self, data: Table) -> list[Vehicle]:
        out = []
        for path, raw in self.array(data, "vehicles"):
            t = self.table(raw, path, ("name", "kind", "at"), ("name", "kind", "at"))
            if t is None:
                continue
            name = self.name(t, path, "vehicle")
            kind, at = self.string(t, path, "kind"), self.string(t, path, "at")
            ok = kind is not None and self.ref((*path, "kind"), kind, "kind")
            ok = at is not None and self.ref((*path, "at"), at, "location") and ok
            if ok and name and kind and at:
                out.append(Vehicle(name, kind, at))
        return out

    def obstacle_types(self, data: Table, kinds: dict[str, Kind]) -> list[ObstacleType]:
        """Types with inherited values resolved, parents first."""
        keys = ("name", "parent", "secured_by", "secure_duration", "on_site")
        given: dict[str, tuple[KeyPath, Table]] = {}  # name -> (path, the valid values given)
        for path, raw in self.array(data, "obstacle_types"):
            t = self.table(raw, path, keys, ("name",))
            name = self.name(t, path, "obstacle type") if t is not None else None
            if t is None or name is None:
                continue
            values: Table = {"parent": self.string(t, path, "parent") or ROOT_OBSTACLE}
            if "secured_by" in t:
                values["secured_by"] = secured_by = self.refs(t, path, "secured_by", "kind")
                for kind in secured_by or ():
                    if kind in kinds and not kinds[kind].robot:
                        index = t["secured_by"].index(kind)
                        self.error((*path, "secured_by", index), f"'{kind}' is not a robot kind")
            if "secure_duration" in t:
                duration = self.number(t, path, "secure_duration")
                values["secure_duration"] = None if duration is None else math.ceil(duration)
            if "on_site" in t:
                values["on_site"] = self.typed(t, path, "on_site", bool, "true or false")
            given[name] = (path, values)
        out: dict[str, ObstacleType | None] = {}  # resolved (None: invalid), parents first

        def resolve(name: str, chain: tuple[str, ...]) -> ObstacleType | None:
            if name not in out:
                result = resolve_new(name, chain)
                out[name] = out.get(name, result)
            return out[name]

        def resolve_new(name: str, chain: tuple[str, ...]) -> ObstacleType | None:
            path, values = given[name]
            parent = values["parent"]
            if name in chain:
                cycle = " → ".join((*chain[chain.index(name) :], name))
                self.error((*path, "parent"), f"obstacle types form a cycle: {cycle}")
                return None
            inherited: ObstacleType | None = ObstacleType(ROOT_OBSTACLE, "", (), 0, True)
            if parent != ROOT_OBSTACLE:
                known_parent = self.ref((*path, "parent"), parent, "obstacle type")
                inherited = resolve(parent, (*chain, name)) if known_parent else None
            if inherited is None:
                return None
            secured_by = values.get("secured_by", inherited.secured_by)
            duration = values.get("secure_duration", inherited.secure_duration)
            on_site = values.get("on_site", inherited.on_site)
            for key, value in (("secured_by", secured_by), ("secure_duration", duration)):
                if not value and key not in values:
                    self.error(path, f"missing key '{key}' (not given by a parent type either)")
            if not (secured_by and duration and on_site is not None):
                return None
            return ObstacleType(name, parent, secured_by, duration, on_site)

        for name in given:
            resolve(name, ())
        return [t for t in out.values() if t is not None]

    def obstacles(self, data: Table) -> list[Obstacle]:
        out = []
        for path, raw in self.array(data, "obstacles"):
            t = self.table(raw, path, ("name", "type", "at", "secured"), ("name", "type", "at"))
            if t is None:
                continue
            name = self.name(t, path, "obstacle")
            kind, at = self.string(t, path, "type"), self.string(t, path, "at")
            secured = self.boolean(t, path, "secured", default=False)
            ok = kind is not None and self.ref((*path, "type"), kind, "obstacle type")
            ok = at is not None and self.ref((*path, "at"), at, "location") and ok
            if ok and name and kind and at:
                out.append(Obstacle(name, kind, at, secured))
        return out

    def explored(self, data: Table, edges: list[Edge]) -> list[tuple[Edge, ...]]:
        """The explored edges by air, then by ground."""
        t = self.table(data.get("explored", {}), ("explored",), MODES) or {}
        out: list[tuple[Edge, ...]] = []
        for mode in MODES:
            found: list[Edge] = []
            for path, value in self.array(t, mode):
                path = ("explored", *path)
                ends = self.pair(value, path)
                edge = next((e for e in edges if e.joins(*ends)), None) if ends else None
                if ends and edge is None:
                    self.error(path, f"no edge between '{ends[0]}' and '{ends[1]}'")
                elif edge is not None and edge not in found:
                    found.append(edge)
            out.append(tuple(found))
        return out

    def minimize(self, data: Table, edges: Sequence[Edge]) -> tuple[str, ...]:
        """``[objective] minimize``: known criteria, each once, the makespan first; distances
        need whole edge lengths."""
        from toolchain.objective import DISTANCES, criteria_error

        t = data.get("objective", {})
        if not isinstance(t, dict) or "minimize" not in t:
            return ("makespan",)
        path: KeyPath = ("objective", "minimize")
        value = t["minimize"]
        if not (isinstance(value, list) and value and all(isinstance(c, str) for c in value)):
            self.error(path, f"expected a non-empty array of criteria, got {_describe(value)}")
            return ("makespan",)
        problem = criteria_error(tuple(value), isinstance(data.get("batteries"), dict))
        if problem is not None:
            index, message = problem
            self.error((*path, index) if index is not None else path, message)
            return ("makespan",)
        if any(c in DISTANCES for c in value):
            for index, edge in enumerate(edges):
                if edge.length.denominator != 1:
                    self.error(
                        ("edges", index, "length"),
                        f"{', '.join(c for c in value if c in DISTANCES)} counts whole length "
                        f"units, but the edge {edge.a}–{edge.b} is {float(edge.length):g} long "
                        "(choose a smaller length unit)",
                    )
                    return ("makespan",)
        return tuple(value)

    def objective(self, data: Table) -> list[Goal]:
        t = self.table(data.get("objective", {}), ("objective",), None)
        if t is None:
            return []
        t = {k: v for k, v in t.items() if k != "minimize"}
        if not t and "objective" in data:
            self.error(("objective",), "must give the final location of at least one vehicle")
        out = []
        for vehicle, at in t.items():
            path = ("objective", vehicle)
            if not self.ref(path, vehicle, "vehicle"):
                continue
            if not isinstance(at, str):
                self.error(path, f"expected a location, got {_describe(at)}")
            elif self.ref(path, at, "location"):
                out.append(Goal(vehicle, at))
        return out

    def check_reachable(self, mission: Mission) -> None:
        """Each goal is reachable on the edges its kind may use (obstacles and exploration aside:
        robots can explore and secure)."""
        vehicles = {v.name: v for v in mission.vehicles}
        kinds = {k.name for k in mission.kinds}
        for goal in mission.objective:
            vehicle = vehicles.get(goal.vehicle)
            if vehicle is None or vehicle.kind not in kinds:
                continue
            if not nx.has_path(mission.graph(vehicle.kind), vehicle.at, goal.at):
                self.error(
                    ("objective", goal.vehicle),
                    f"'{goal.at}' can never be reached by {goal.vehicle} ({vehicle.kind}) "
                    f"from '{vehicle.at}': no path on the edges {vehicle.kind} may use",
                )
