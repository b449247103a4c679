"""Reading the plan document: one checked pass over the JSON, with positioned problems; what
is read depends on the caller's need (the raw plan, or the operator timelines)."""

from __future__ import annotations

import json
import math
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from fractions import Fraction
from pathlib import Path
from typing import Any, Literal

from toolchain.diagnostics import (
    Diagnostic,
    HanmlError,
    Span,
    nested_too_deeply,
    read_source,
)
from toolchain.document.positions import JsonPath, Locator, limited, path_text
from toolchain.document.write import SCHEMA_VERSION
from toolchain.plan import DecompositionNode, Plan, TimedAction, fmt_time

STEP_KINDS = ("move", "explore", "secure", "recharge", "action")
MODES = ("air", "ground")
HINT = "a plan is what `hanml plan --json` prints (docs/plan.md)"
TEXT_HINT = f"{HINT}, or lines 'START: name(args) [D]'"
Need = Literal["plan", "view"]


@dataclass(frozen=True)
class ViewStep:
    """One step of the operator timelines, in minutes from the plan's start."""

    start: Fraction
    end: Fraction
    kind: str
    text: str
    target: str | None
    route: tuple[str, ...]
    mode: str | None
    obstacle: str | None
    path: JsonPath


@dataclass(frozen=True)
class Timeline:
    vehicle: str
    steps: tuple[ViewStep, ...]
    path: JsonPath


@dataclass(frozen=True)
class PlanDocument:
    """A plan as read from a file, with what the document says about itself."""

    plan: Plan
    format: Literal["json", "text"]
    minutes_per_unit: Fraction | None = None
    """``unit_minutes`` when the document states it (see :meth:`time_unit`)."""
    model: str | None = None
    problems: tuple[str, ...] = ()
    """The document contradicts itself (each becomes a violation for the validator)."""
    notes: tuple[str, ...] = ()
    where: tuple[JsonPath, ...] = ()
    """Where each of ``plan.actions`` is in a JSON file (``("plan", "actions", 2)``)."""
    timelines: tuple[Timeline, ...] = ()
    """The operator timelines (read with ``need="view"``)."""
    makespan: Fraction | None = None
    status: str | None = None
    optimality: str | None = None
    validated: bool | None = None
    criteria: tuple[str, ...] = ()
    """The further criteria as read (``robot_distance 1400 m (optimal …)``), for ``show``."""
    locator: Locator = field(default_factory=lambda: Locator("<plan>"), compare=False)

    def time_unit(self, mission_unit: Fraction | None) -> Fraction:
        """Minutes per time unit of the raw times: the one rule. ``unit_minutes`` must be the
        mission's when both are known; a missing one means the mission's (one minute for
        planning files, ``mission_unit`` None)."""
        unit = self.minutes_per_unit
        if mission_unit is None:
            return unit or Fraction(1)
        if unit is not None and unit != mission_unit:
            message = (
                f"the plan's time unit is {unit} min, the mission's {mission_unit} min: "
                "not a plan of this mission"
            )
            raise HanmlError([self.locator.error(("unit_minutes",), message, HINT)])
        return mission_unit


def _number(value: object) -> Fraction | None:
    """A JSON number as an exact fraction (``4.1`` is 41/10); None for anything else."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return Fraction(str(value))


_EXPECTED = {
    str: "a string",
    list: "an array",
    dict: "an object",
    bool: "true or false",
    Fraction: "a number",
}


class _Reader:
    """One pass over a decoded document, collecting positioned problems."""

    def __init__(self, locator: Locator) -> None:
        self.at = locator
        self.errors: list[Diagnostic] = []

    def error(self, path: JsonPath, message: str, hint: str | None = None) -> None:
        self.errors.append(self.at.error(path, message, hint))

    def get(
        self, data: Mapping[str, Any], path: JsonPath, key: str, kind: type, required: bool = False
    ) -> Any:
        """``data[key]`` when it is of ``kind`` (a number: a Fraction), None when it is absent
        or null (an error when ``required``: :meth:`missing` says when it is absent), else None
        and an error."""
        value = data.get(key)
        if value is None:
            if required and key in data:
                self.error((*path, key), f"expected {_EXPECTED[kind]}, got null")
            return None
        if kind is Fraction:
            number = _number(value)
            if number is None:
                self.error((*path, key), f"expected a number, got {json.dumps(value)[:40]}")
            return number
        if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
            self.error((*path, key), f"expected {_EXPECTED[kind]}, got {json.dumps(value)[:40]}")
            return None
        return value

    def missing(self, data: Mapping[str, Any], path: JsonPath, keys: Sequence[str]) -> bool:
        absent = [k for k in keys if k not in data]
        for key in absent:
            self.error(path, f"missing key {key!r}")
        return bool(absent)

    def names(self, data: Mapping[str, Any], path: JsonPath, key: str) -> tuple[str, ...]:
        value = data.get(key, [])
        if not (isinstance(value, list) and all(isinstance(a, str) for a in value)):
            self.error((*path, key), "expected an array of strings")
            return ()
        return tuple(value)

    # ---------------------------------------------------------------- the header

    def header(self, data: Mapping[str, Any]) -> dict[str, Any]:
        schema = data.get("schema", SCHEMA_VERSION)
        if schema != SCHEMA_VERSION or isinstance(schema, bool):
            self.error(
                ("schema",),
                f"unsupported plan schema {json.dumps(schema)} (expected {SCHEMA_VERSION})",
            )
            raise limited(self.errors, self.at.file)
        unit = self.get(data, (), "unit_minutes", Fraction)
        if unit is not None and unit <= 0:
            self.error(("unit_minutes",), f"expected a positive number, got {data['unit_minutes']}")
        makespan = self.get(data, (), "makespan", Fraction)
        if makespan is not None and makespan < 0:
            self.error(("makespan",), f"makespan must not be negative, got {data['makespan']}")
        return {
            "minutes_per_unit": unit,
            "makespan": makespan,
            "criteria": self.criteria(data),
            "status": self.get(data, (), "status", str),
            "optimality": self.get(data, (), "optimality", str),
            "model": self.get(data, (), "model", str),
            "validated": self.get(data, (), "validated", bool),
        }

    def criteria(self, data: Mapping[str, Any]) -> tuple[str, ...]:
        """``criteria[]``: each a criterion, its value, unit and what holds (docs/plan.md)."""
        raw = data.get("criteria", [])
        if not isinstance(raw, list):
            self.error(("criteria",), "expected an array of criteria")
            return ()
        out: list[str] = []
        for index, item in enumerate(raw):
            path: JsonPath = ("criteria", index)
            if not isinstance(item, dict):
                self.error(path, "expected an object")
                continue
            before = len(self.errors)
            self.missing(item, path, ("criterion", "value"))
            name = self.get(item, path, "criterion", str, required=True)
            value = self.get(item, path, "value", Fraction, required=True)
            unit = self.get(item, path, "unit", str) or ""
            verdict = self.get(item, path, "optimality", str)
            if len(self.errors) > before or name is None or value is None:
                continue
            shown = str(value.numerator) if value.denominator == 1 else f"{float(value):g}"
            text = f"{name.replace('_', ' ')} {shown}{' ' + unit if unit else ''}"
            out.append(text + (f" ({verdict})" if verdict else ""))
        return tuple(out)

    # ---------------------------------------------------------------- the raw plan

    def actions(
        self, raw: object, path: JsonPath, ids: bool = True
    ) -> list[tuple[TimedAction, JsonPath]]:
        """Timed actions (``name``, ``args``, ``start`` ≤ ``end``, and an optional unique
        ``id``, else ``a1``, ``a2``… when ``ids``)."""
        out: list[tuple[TimedAction, JsonPath]] = []
        if not isinstance(raw, list):
            self.error(path, "expected an array of actions")
            return out
        seen: dict[str, JsonPath] = {}
        for index, action in enumerate(raw):
            here = (*path, index)
            if not isinstance(action, dict):
                self.error(here, "expected an object")
                continue
            before = len(self.errors)
            self.missing(action, here, ("name", "args", "start", "end"))
            name = self.get(action, here, "name", str, required=True)
            args = self.names(action, here, "args")
            start = self.get(action, here, "start", Fraction, required=True)
            end = self.get(action, here, "end", Fraction, required=True)
            ident = self.get(action, here, "id", str) if ids else None
            if name == "":
                self.error((*here, "name"), "expected a name")
            if len(self.errors) > before:
                continue
            if end < start:
                self.error(here, "expected numbers 'start' ≤ 'end'")
                continue
            ident = ident or f"a{index + 1}"
            if ident in seen:
                self.error((*here, "id"), f"action id {ident!r} is also {path_text(seen[ident])}")
                continue
            seen[ident] = (*here, "id")
            out.append((TimedAction(ident, start, end - start, name, args), here))
        return out

    def node(self, raw: object, path: JsonPath) -> DecompositionNode | None:
        if not isinstance(raw, dict):
            self.error(path, "expected an object")
            return None
        before = len(self.errors)
        for key in ("id", "task"):
            if not isinstance(raw.get(key), str):
                self.error((*path, key), "expected a string")
        args = self.names(raw, path, "args")
        action = self.get(raw, path, "action", str)
        method = self.get(raw, path, "method", str)
        method_args = self.names(raw, path, "method_args")
        subtasks = self.get(raw, path, "subtasks", list) or []
        children = [self.node(c, (*path, "subtasks", i)) for i, c in enumerate(subtasks)]
        if len(self.errors) > before:
            return None
        ident = str(raw["id"])
        if action is not None:
            return DecompositionNode(
                ident, ident.rsplit("/", 1)[-1], raw["task"], args, action=action
            )
        kids = tuple(c for c in children if c is not None)
        return DecompositionNode(
            ident, ident.rsplit("/", 1)[-1], raw["task"], args, method, method_args, kids
        )

    def plan_part(self, part: object, path: JsonPath) -> tuple[Plan, tuple[JsonPath, ...]]:
        if not isinstance(part, dict) or not isinstance(part.get("actions"), list):
            self.error(path, "expected an object with an array 'actions'")
            return Plan(()), ()
        actions = self.actions(part["actions"], (*path, "actions"))
        decomposition = part.get("decomposition") or []
        if not isinstance(decomposition, list):
            self.error((*path, "decomposition"), "expected an array")
            decomposition = []
        nodes = [self.node(n, (*path, "decomposition", i)) for i, n in enumerate(decomposition)]
        plan = Plan(tuple(a for a, _ in actions), tuple(n for n in nodes if n is not None))
        return plan, tuple(p for _, p in actions)

    # ---------------------------------------------------------------- the timelines

    def vehicles(self, data: Mapping[str, Any]) -> list[tuple[Mapping[str, Any], JsonPath]]:
        """Each vehicle object with its path (``vehicles`` is an array)."""
        out: list[tuple[Mapping[str, Any], JsonPath]] = []
        names: dict[str, JsonPath] = {}
        for i, raw in enumerate(data["vehicles"]):
            path: JsonPath = ("vehicles", i)
            if not isinstance(raw, dict):
                self.error(path, "expected an object with 'name' and 'steps'")
                continue
            name = self.get(raw, path, "name", str, required=True)
            if name is None and "name" not in raw:
                self.error(path, "missing key 'name'")
            if name is not None and name in names:
                self.error((*path, "name"), f"vehicle {name!r} has two timelines")
                continue
            if name is not None:
                names[name] = path
            if self.get(raw, path, "steps", list) is not None or "steps" not in raw:
                out.append((raw, path))
        return out

    def behind_steps(self, data: Mapping[str, Any]) -> list[tuple[TimedAction, JsonPath]]:
        """The actions behind the steps of every timeline (ids ``a1``, ``a2``…)."""
        out: list[tuple[TimedAction, JsonPath]] = []
        for vehicle, path in self.vehicles(data):
            for j, step in enumerate(vehicle.get("steps") or []):
                here = (*path, "steps", j)
                if not isinstance(step, dict) or not isinstance(step.get("actions"), list):
                    self.error(here, "expected an object with 'actions'")
                    continue
                for action, where in self.actions(step["actions"], (*here, "actions"), ids=False):
                    out.append((replace(action, id=f"a{len(out) + 1}"), where))
        return out

    def timelines(self, data: Mapping[str, Any]) -> tuple[Timeline, ...]:
        out = []
        for vehicle, path in self.vehicles(data):
            steps = [
                self.step(s, (*path, "steps", j)) for j, s in enumerate(vehicle.get("steps") or [])
            ]
            name = vehicle.get("name")
            if isinstance(name, str):
                out.append(Timeline(name, tuple(s for s in steps if s is not None), path))
        return tuple(out)

    def step(self, raw: object, path: JsonPath) -> ViewStep | None:
        if not isinstance(raw, dict):
            self.error(path, "expected a step object (start, end, kind, text)")
            return None
        before = len(self.errors)
        start = self.get(raw, path, "start", Fraction, required=True)
        end = self.get(raw, path, "end", Fraction, required=True)
        kind = self.get(raw, path, "kind", str, required=True)
        text = self.get(raw, path, "text", str, required=True)
        target = self.get(raw, path, "target", str)
        route = self.get(raw, path, "route", list) or []
        mode = self.get(raw, path, "mode", str)
        obstacle = self.get(raw, path, "obstacle", str)
        for k, location in enumerate(route):
            if not isinstance(location, str):
                message = f"expected a location name, got {json.dumps(location)}"
                self.error((*path, "route", k), message)
        if "actions" in raw:
            self.actions(raw["actions"], (*path, "actions"), ids=False)
        if self.missing(raw, path, ("start", "end", "kind", "text")) or len(self.errors) > before:
            return None
        if start < 0:
            self.error((*path, "start"), f"a step cannot start before minute 0 ({fmt_time(start)})")
        elif end < start:
            message = f"a step must end after it starts ({fmt_time(start)} to {fmt_time(end)})"
            self.error((*path, "end"), message)
        if kind not in STEP_KINDS:
            known = ", ".join(STEP_KINDS)
            self.error((*path, "kind"), f"unknown step kind {kind!r} (known: {known})")
        if mode is not None and mode not in MODES:
            self.error((*path, "mode"), f"unknown exploration mode {mode!r} (air or ground)")
        if len(self.errors) > before:
            return None
        return ViewStep(start, end, kind, text, target, tuple(route), mode, obstacle, path)


def _differences(plan: Plan, shown: Sequence[TimedAction]) -> str:
    def key(a: TimedAction) -> str:
        return f"{a.call} {float(a.start):g}–{float(a.end):g}"

    planned = Counter(key(a) for a in plan.actions)
    drawn = Counter(key(a) for a in shown)
    only_plan = sorted((planned - drawn).elements())
    only_shown = sorted((drawn - planned).elements())
    parts = []
    if only_shown:
        parts.append("shown but not planned: " + "; ".join(only_shown[:3]))
    if only_plan:
        parts.append("planned but not shown: " + "; ".join(only_plan[:3]))
    return ", ".join(parts)


def _decode(text: str, file: str, hint: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError as error:
        span = Span(file, error.lineno, error.colno, error.lineno, error.colno + 1)
        raise HanmlError([Diagnostic(span, f"invalid JSON: {error.msg}", hint)]) from None


def read_json(text: str, file: str = "<plan>", need: Need = "plan") -> PlanDocument:
    """A JSON plan document, checked (see the module's docstring for ``need``)."""
    try:
        return read_data(_decode(text, file, HINT), file, text, need)
    except RecursionError:  # json.loads, the positions and the decomposition recurse
        raise nested_too_deeply(text, file) from None


def read_data(
    data: Any, file: str = "<plan>", text: str | None = None, need: Need = "plan"
) -> PlanDocument:
    """A decoded document, checked; its problems are positioned when ``text`` is given."""
    locator = Locator.of(file, text)
    reader = _Reader(locator)
    if not isinstance(data, dict):
        reader.error((), "expected a JSON object (a plan document)", HINT)
        raise limited(reader.errors, file)
    if need == "plan" and "actions" in data and "plan" not in data and "vehicles" not in data:
        header = reader.header(data)
        plan, where = reader.plan_part(data, ())
        if reader.errors:
            raise limited(reader.errors, file)
        return PlanDocument(plan, "json", where=where, locator=locator, **header)
    header = reader.header(data)
    vehicles = data.get("vehicles")
    if vehicles is not None and not isinstance(vehicles, list):
        reader.error(("vehicles",), "expected an array of timelines")
        vehicles = None
    problems: list[str] = []
    notes: list[str] = []
    plan, where = Plan(()), ()
    timelines: tuple[Timeline, ...] = ()
    if need == "view":
        if vehicles is None and "vehicles" not in data:
            reader.error((), "missing key 'vehicles'", HINT)
        elif vehicles is not None:
            timelines = reader.timelines(data)
    elif "plan" in data:
        plan, where = reader.plan_part(data["plan"], ("plan",))
        if vehicles is not None:
            differences = _differences(plan, [a for a, _ in reader.behind_steps(data)])
            if differences:
                problems.append(
                    "the operator timelines ('vehicles') do not show the plan's actions "
                    f"('plan.actions'): {differences}; hanml reads 'plan.actions' "
                    "(edit those, or remove 'vehicles')"
                )
    elif vehicles is not None:
        shown = reader.behind_steps(data)
        plan, where = Plan(tuple(a for a, _ in shown)), tuple(p for _, p in shown)
        notes.append(
            "the document has no 'plan' part: read the actions behind the 'vehicles' steps"
        )
    elif not reader.errors:
        reader.error((), "no 'plan' (nor 'vehicles'): not a plan document", HINT)
    if reader.errors:
        raise limited(reader.errors, file)
    return PlanDocument(
        plan,
        "json",
        problems=tuple(problems),
        notes=tuple(notes),
        where=where,
        timelines=timelines,
        locator=locator,
        **header,
    )


def read_file(path: str | Path, hint: str) -> str:
    try:
        return read_source(path)
    except HanmlError as error:  # with a word on what a plan is
        raise HanmlError([replace(d, hint=hint) for d in error.diagnostics]) from None


def read_json_file(path: str | Path, need: Need = "plan") -> PlanDocument:
    """A JSON plan file (``hanml plan --json``), checked; every problem is positioned."""
    return read_json(read_file(path, HINT), str(path), need)
