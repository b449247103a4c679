"""Reading a mission's ``[batteries]`` section (docs/mission.md, "Batteries"): per-kind and
per-robot tables resolved to one :class:`Battery` per robot, every error positioned."""

from __future__ import annotations

import math
from fractions import Fraction
from typing import TYPE_CHECKING, Any

from toolchain.mission.model import Batteries, Battery, Kind, Vehicle

if TYPE_CHECKING:
    from toolchain.mission.load import _Tables
    from toolchain.mission.locate import KeyPath

SECTION_KEYS = ("unit", "charging", "recharge_duration")
"""Keys of ``[batteries]`` itself; every other key is a table for a kind or a robot."""
BATTERY_KEYS = (
    "capacity",
    "reserve",
    "initial",
    "move",
    "explore",
    "secure",
    "move_per_length",
    "explore_per_length",
    "recharge_duration",
)
_WHOLE = ("capacity", "reserve", "initial")
_RATES = ("move", "explore", "secure", "move_per_length", "explore_per_length")


def read_batteries(
    reader: _Tables, data: dict[str, Any], kinds: dict[str, Kind], vehicles: list[Vehicle]
) -> Batteries | None:
    """The batteries of ``data["batteries"]``, or None when the section is absent."""
    if "batteries" not in data:
        return None
    root: KeyPath = ("batteries",)
    section = reader.table(data["batteries"], root, None)
    if section is None:
        return None
    unit = reader.string(section, root, "unit") or "Wh"
    charging: list[str] = []
    for path, name in reader.strings(section, root, "charging") or []:
        if reader.ref(path, name, "location") and name not in charging:
            charging.append(name)
    shared: dict[str, Any] = {}
    if "recharge_duration" in section:
        shared["recharge_duration"] = _duration(reader, section, root)
    robots = {v.name: v for v in vehicles if v.kind in kinds and kinds[v.kind].robot}
    given: dict[str, tuple[KeyPath, dict[str, Any]]] = {}
    for key, raw in section.items():
        if key in SECTION_KEYS:
            continue
        path = (*root, key)
        if key in kinds and not kinds[key].robot:
            reader.error(path, f"'{key}' is not a robot kind: only robots have batteries")
            continue
        if key not in kinds and key not in robots:
            names = [*(k for k in kinds if kinds[k].robot), *robots]
            reader.error(
                path,
                f"unknown key '{key}': expected {', '.join(SECTION_KEYS)}, or a robot kind or "
                f"robot for a battery table (known: {', '.join(names) or 'none'})",
            )
            continue
        t = reader.table(raw, path, BATTERY_KEYS)
        if t is not None:
            given[key] = (path, _values(reader, t, path))
    out: list[tuple[str, Battery]] = []
    for name, vehicle in robots.items():
        tables = [given[k] for k in (vehicle.kind, name) if k in given]
        if not tables:
            continue
        values = dict(shared)
        for _, v in tables:
            for per_minute, per_length in (
                ("move", "move_per_length"),
                ("explore", "explore_per_length"),
            ):  # a robot's own rate replaces its kind's, whichever way it is given
                if per_minute in v or per_length in v:
                    values.pop(per_minute, None)
                    values.pop(per_length, None)
            values.update(v)
        path = tables[-1][0]
        battery = _battery(reader, name, values, path, tables, bool(charging))
        if battery is not None:
            out.append((name, battery))
    return Batteries(tuple(out), tuple(charging), unit)


def _duration(reader: _Tables, t: dict[str, Any], path: KeyPath) -> int | None:
    value = reader.number(t, path, "recharge_duration")
    return None if value is None else math.ceil(value)


def _values(reader: _Tables, t: dict[str, Any], path: KeyPath) -> dict[str, Any]:
    """The valid values one table gives (None for an invalid one: reported already)."""
    out: dict[str, Any] = {}
    for key in _WHOLE:
        if key in t:
            out[key] = _whole(reader, t, path, key)
    for key in _RATES:
        if key in t:
            out[key] = _rate(reader, t, path, key)
    if "recharge_duration" in t:
        out["recharge_duration"] = _duration(reader, t, path)
    for per_minute, per_length in (("move", "move_per_length"), ("explore", "explore_per_length")):
        if per_minute in t and per_length in t:
            reader.error(
                (*path, per_length), f"give either '{per_minute}' or '{per_length}', not both"
            )
    return out


def _whole(reader: _Tables, t: dict[str, Any], path: KeyPath, key: str) -> int | None:
    value = _number(reader, t, path, key, whole=True)
    return None if value is None else int(value)


def _rate(reader: _Tables, t: dict[str, Any], path: KeyPath, key: str) -> Fraction | None:
    return _number(reader, t, path, key, whole=False)


def _number(
    reader: _Tables, t: dict[str, Any], path: KeyPath, key: str, *, whole: bool
) -> Fraction | None:
    """``t[key]``, a number at least 0 within the planner's range (``whole``: and a whole
    number of battery units), or None after a positioned error."""
    from toolchain.mission.load import NUMBER_LIMIT, _describe, _fraction

    value = _fraction(t[key])
    if value is None:
        reader.error((*path, key), f"expected a number, got {_describe(t[key])}")
    elif value < 0:
        reader.error((*path, key), f"{key} must not be negative, got {t[key]}")
    elif whole and value.denominator != 1:
        reader.error(
            (*path, key),
            f"{key} must be a whole number of battery units, got {t[key]} (choose a smaller "
            "unit, e.g. '0.1 Wh', so that every level is whole: batteries have no tolerance)",
        )
    elif value > NUMBER_LIMIT:
        reader.error((*path, key), f"{key} {t[key]} is out of the planner's range")
    else:
        return value
    return None


def _battery(
    reader: _Tables,
    robot: str,
    values: dict[str, Any],
    path: KeyPath,
    tables: list[tuple[KeyPath, dict[str, Any]]],
    charging: bool,
) -> Battery | None:
    """One robot's battery from its merged values; range errors at the table giving them."""

    def at(key: str) -> KeyPath:
        owner = next((p for p, v in reversed(tables) if key in v), path)
        return (*owner, key)

    if any(v is None for v in values.values()):
        return None  # an invalid value, reported already
    if "capacity" not in values:
        reader.error(path, f"missing key 'capacity' (the battery of {robot})")
        return None
    capacity = values["capacity"]
    if capacity <= 0:
        reader.error(at("capacity"), f"capacity must be positive, got {capacity}")
        return None
    reserve = values.get("reserve", 0)
    initial = values.get("initial", capacity)
    ok = True
    if reserve > capacity:
        reader.error(
            at("reserve"),
            f"{robot}'s reserve {reserve} is above its capacity {capacity} "
            "(the reserve is the level never crossed: at most the capacity)",
        )
        ok = False
    if initial > capacity:
        reader.error(
            at("initial"),
            f"{robot}'s initial charge {initial} is out of range: from 0 to its capacity "
            f"{capacity}",
        )
        ok = False
    if charging and "recharge_duration" not in values:
        reader.error(
            path,
            f"missing key 'recharge_duration' (how long {robot} takes to recharge; it may be "
            "given once in [batteries])",
        )
        ok = False
    if not ok:
        return None
    return Battery(
        capacity=capacity,
        reserve=reserve,
        initial=initial,
        move=values.get("move", Fraction(0)),
        explore=values.get("explore", Fraction(0)),
        secure=values.get("secure", Fraction(0)),
        move_per_length=values.get("move_per_length"),
        explore_per_length=values.get("explore_per_length"),
        recharge_duration=values.get("recharge_duration", 0),
    )
