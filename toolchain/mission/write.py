"""Writing missions back to TOML (for replanning: the next mission), so that
``parse_mission(to_toml(m)) == m``."""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from fractions import Fraction

from toolchain.mission.model import ROOT_OBSTACLE, Edge, Mission

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+\Z")
Value = str | bool | int | float | Fraction | Sequence["Value"] | None


def _number(value: Fraction) -> str:
    """An integer, an exact decimal, or a quoted ``"a/b"``."""
    if value.denominator == 1:
        return str(value.numerator)
    if Fraction(repr(float(value))) == value:
        return repr(float(value))
    return json.dumps(str(value))


def _value(value: Value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):  # JSON's escapes are TOML's, but for DEL, raw in JSON
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, Fraction):
        return _number(value)
    if isinstance(value, int | float):
        return repr(value)
    assert value is not None
    return "[" + ", ".join(_value(v) for v in value) + "]"


def _key(key: str) -> str:
    return key if _BARE_KEY.match(key) else _value(key)


def _inline(**pairs: Value) -> str:
    return "{ " + ", ".join(f"{k} = {_value(v)}" for k, v in pairs.items() if v is not None) + " }"


def _array(key: str, items: list[str]) -> list[str]:
    if not items:
        return [f"{key} = []"]
    return [f"{key} = [", *(f"  {item}," for item in items), "]"]


def _rate(speed_key: str, pace_key: str, speed: Fraction) -> str:
    if speed.numerator == 1 and speed.denominator > 1:
        return f"{pace_key} = {speed.denominator}"
    return f"{speed_key} = {_number(speed)}"


def _pairs(edges: tuple[Edge, ...]) -> str:
    return _value([list(e.ends) for e in edges])


def to_toml(mission: Mission) -> str:
    """The mission as TOML text in the layout of ``docs/mission.md``."""
    all_kinds = tuple(k.name for k in mission.kinds)
    length, time = (_number(q) for q in (mission.units.length, mission.units.time))
    out = [
        f"name = {_value(mission.name)}",
        f'units = {{ length = "{length} m", time = "{time} min" }}',
        "",
        *_array(
            "locations", [_inline(name=loc.name, x=loc.x, y=loc.y) for loc in mission.locations]
        ),
        "",
        *_array(
            "edges",
            [
                _inline(
                    between=list(e.ends),
                    length=e.length,
                    kinds=None if e.kinds == all_kinds else list(e.kinds),
                )
                for e in mission.edges
            ],
        ),
        "",
        *_array("vehicles", [_inline(name=v.name, kind=v.kind, at=v.at) for v in mission.vehicles]),
        "",
        *_array(
            "obstacles",
            [
                _inline(name=o.name, type=o.type, at=o.at, secured=o.secured)
                for o in mission.obstacles
            ],
        ),
    ]
    for kind in mission.kinds:
        out += ["", "[[kinds]]", f"name = {_value(kind.name)}", f"move = {_value(kind.move)}"]
        out += [f"robot = {_value(kind.robot)}", _rate("speed", "pace", kind.speed)]
        if kind.explores:
            out.append(f"explores = {_value(list(kind.explores))}")
        if kind.explore_speed != kind.speed:
            out.append(_rate("explore_speed", "explore_pace", kind.explore_speed))
    for t in mission.obstacle_types:
        out += ["", "[[obstacle_types]]", f"name = {_value(t.name)}"]
        if t.parent != ROOT_OBSTACLE:
            out.append(f"parent = {_value(t.parent)}")
        out += [
            f"secured_by = {_value(list(t.secured_by))}",
            f"secure_duration = {t.secure_duration}",
            f"on_site = {_value(t.on_site)}",
        ]
    out += ["", "[explored]", f"air = {_pairs(mission.explored_air)}"]
    out += [f"ground = {_pairs(mission.explored_ground)}", "", "[objective]"]
    out += [f"{_key(g.vehicle)} = {_value(g.at)}" for g in mission.objective]
    if mission.minimize != ("makespan",):
        out.append(f"minimize = {_value(list(mission.minimize))}")
    out += _batteries(mission)
    return "\n".join(out) + "\n"


def _batteries(mission: Mission) -> list[str]:
    """``[batteries]`` with one table per robot (the kinds' values resolved)."""
    b = mission.batteries
    if b is None:
        return []
    out = ["", "[batteries]", f"unit = {_value(b.unit)}", f"charging = {_value(list(b.charging))}"]
    for robot, battery in b.robots:
        out += ["", f"[batteries.{_key(robot)}]"]
        out += [f"{key} = {getattr(battery, key)}" for key in ("capacity", "reserve", "initial")]
        for key in ("move", "explore"):
            per_length = getattr(battery, f"{key}_per_length")
            if per_length is not None:
                out.append(f"{key}_per_length = {_number(per_length)}")
            else:
                out.append(f"{key} = {_number(getattr(battery, key))}")
        out.append(f"secure = {_number(battery.secure)}")
        if battery.recharge_duration:
            out.append(f"recharge_duration = {battery.recharge_duration}")
    return out
