"""Reading the plans the validator checks: hanml's JSON document, or a plain timed action list.

**JSON** (what ``hanml plan --json`` prints, docs/plan.md): the validator reads the raw plan,
``plan.actions`` and ``plan.decomposition``. An operator who edits the plan edits those.
The ``vehicles`` timelines are a rendering of the same actions for people: when a document
has both and the actions behind the ``vehicles`` steps differ from ``plan.actions``, the
document is rejected (it is not clear which of the two the robots and the humans would
follow). A document with only ``vehicles`` is read from the actions behind its steps (no
decomposition: the hierarchy is not checked). A bare ``{"actions": [...], "decomposition":
[...]}`` object is read as the plan part.

**Text**: one action per line, the IPC / unified-planning temporal format::

    0.1: explore_air(uav1, L1, L5) [4]
    4.2: (walk H L1 L5) [12.0]

``START: CALL [DURATION]`` where CALL is ``name(a, b)`` or ``(name a b)``; a missing
duration is 0; blank lines and lines starting with ``;`` or ``#`` are skipped.
"""

from __future__ import annotations

import json
import re
from collections import Counter
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any, Literal

from toolchain.chronicles.model import Span
from toolchain.diagnostics import Diagnostic, HanmlError, read_source
from toolchain.plan import Plan, TimedAction, plan_from_json

HINT = "PLAN is what `hanml plan --json` prints (docs/plan.md), or lines 'START: name(args) [D]'"


@dataclass(frozen=True)
class PlanDocument:
    """A plan as read from a file, with what the document says about itself."""

    plan: Plan
    format: Literal["json", "text"]
    minutes_per_unit: Fraction | None = None
    model: str | None = None
    problems: tuple[str, ...] = ()
    """The document contradicts itself (each becomes a violation)."""
    notes: tuple[str, ...] = field(default=())


def read_plan(path: str | Path) -> PlanDocument:
    """A plan file: JSON when it starts with ``{``, else the text format."""
    file = Path(path)
    text = read_source(file)
    if text.lstrip().startswith("{"):
        return read_json(text, str(file))
    return read_text(text, str(file))


# ------------------------------------------------------------------------------- JSON


def _problem(file: str, where: str, message: str) -> HanmlError:
    return HanmlError(
        [Diagnostic(None, f"{file}: {where}: {message}" if where else f"{file}: {message}", HINT)]
    )


def _number(value: object) -> Fraction | None:
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        return None
    try:
        return Fraction(str(value))
    except (ValueError, ZeroDivisionError):
        return None


def read_json(text: str, file: str = "<plan>") -> PlanDocument:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        span = Span(file, error.lineno, error.colno, error.lineno, error.colno + 1)
        raise HanmlError([Diagnostic(span, f"invalid JSON: {error.msg}", HINT)]) from None
    if not isinstance(data, dict):
        raise _problem(file, "", "expected a JSON object")
    unit = None
    if "unit_minutes" in data:
        unit = _number(data["unit_minutes"])
        if unit is None or unit <= 0:
            raise _problem(file, "unit_minutes", "expected a positive number")
    model = data.get("model")
    if model is not None and not isinstance(model, str):
        raise _problem(file, "model", "expected a string")
    if "actions" in data and "plan" not in data and "vehicles" not in data:
        data = {"plan": data}
    problems: list[str] = []
    notes: list[str] = []
    if "plan" in data:
        part = data["plan"]
        if not isinstance(part, dict):
            raise _problem(file, "plan", "expected an object with 'actions'")
        actions = _actions(part.get("actions"), "plan.actions", file)
        decomposition = part.get("decomposition") or []
        if not isinstance(decomposition, list):
            raise _problem(file, "plan.decomposition", "expected an array")
        for index, node in enumerate(decomposition):
            _node(node, f"plan.decomposition[{index}]", file)
        plan = plan_from_json({"actions": actions, "decomposition": decomposition})
        if isinstance(data.get("vehicles"), list):
            shown = _vehicle_actions(data["vehicles"], file)
            differences = _differences(plan, shown)
            if differences:
                problems.append(
                    "the operator timelines ('vehicles') do not show the plan's actions "
                    f"('plan.actions'): {differences}; the validator reads 'plan.actions' "
                    "(edit those, or remove 'vehicles')"
                )
    elif isinstance(data.get("vehicles"), list):
        shown = _vehicle_actions(data["vehicles"], file)
        plan = plan_from_json({"actions": shown})
        notes.append(
            "the document has no 'plan' part: read the actions behind the 'vehicles' steps"
        )
    else:
        raise _problem(file, "", "no 'plan' (nor 'vehicles'): not a plan document")
    return PlanDocument(plan, "json", unit, model, tuple(problems), tuple(notes))


def _actions(raw: object, where: str, file: str) -> list[dict[str, Any]]:
    if not isinstance(raw, list):
        raise _problem(file, where, "expected an array of actions")
    out = []
    for index, action in enumerate(raw):
        here = f"{where}[{index}]"
        if not isinstance(action, dict):
            raise _problem(file, here, "expected an object")
        for key in ("name", "args", "start", "end"):
            if key not in action:
                raise _problem(file, here, f"missing key '{key}'")
        if not isinstance(action["name"], str) or not action["name"]:
            raise _problem(file, f"{here}.name", "expected a name")
        args = action["args"]
        if not (isinstance(args, list) and all(isinstance(a, str) for a in args)):
            raise _problem(file, f"{here}.args", "expected an array of strings")
        start, end = _number(action["start"]), _number(action["end"])
        if start is None or end is None:
            raise _problem(file, here, "expected numbers 'start' and 'end'")
        ident = action.get("id", f"a{index + 1}")
        if not isinstance(ident, str):
            raise _problem(file, f"{here}.id", "expected a string")
        out.append(
            {
                "id": ident,
                "name": action["name"],
                "args": args,
                "start": str(start),
                "end": str(end),
            }
        )
    return out


def _node(node: object, where: str, file: str) -> None:
    if not isinstance(node, dict):
        raise _problem(file, where, "expected an object")
    for key in ("id", "task"):
        if not isinstance(node.get(key), str):
            raise _problem(file, f"{where}.{key}", "expected a string")
    args = node.get("args", [])
    if not (isinstance(args, list) and all(isinstance(a, str) for a in args)):
        raise _problem(file, f"{where}.args", "expected an array of strings")
    if node.get("action") is not None:
        if not isinstance(node["action"], str):
            raise _problem(file, f"{where}.action", "expected an action id")
        return
    method_args = node.get("method_args", [])
    if not (isinstance(method_args, list) and all(isinstance(a, str) for a in method_args)):
        raise _problem(file, f"{where}.method_args", "expected an array of strings")
    if node.get("method") is not None and not isinstance(node["method"], str):
        raise _problem(file, f"{where}.method", "expected a method name")
    subtasks = node.get("subtasks", [])
    if not isinstance(subtasks, list):
        raise _problem(file, f"{where}.subtasks", "expected an array")
    for index, child in enumerate(subtasks):
        _node(child, f"{where}.subtasks[{index}]", file)


def _vehicle_actions(vehicles: list[Any], file: str) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    for i, vehicle in enumerate(vehicles):
        steps = vehicle.get("steps") if isinstance(vehicle, dict) else None
        if not isinstance(steps, list):
            raise _problem(file, f"vehicles[{i}]", "expected an object with 'steps'")
        for j, step in enumerate(steps):
            behind = step.get("actions") if isinstance(step, dict) else None
            where = f"vehicles[{i}].steps[{j}].actions"
            for action in _actions(behind, where, file):
                out.append({**action, "id": f"a{len(out) + 1}"})
    return out


def _differences(plan: Plan, shown: list[dict[str, Any]]) -> str:
    def key(name: str, args: list[str] | tuple[str, ...], start: Fraction, end: Fraction) -> str:
        return f"{name}({', '.join(args)}) {float(start):g}–{float(end):g}"

    planned = Counter(key(a.name, a.arguments, a.start, a.end) for a in plan.actions)
    drawn = Counter(
        key(a["name"], a["args"], Fraction(a["start"]), Fraction(a["end"])) for a in shown
    )
    only_plan = sorted((planned - drawn).elements())
    only_shown = sorted((drawn - planned).elements())
    parts = []
    if only_shown:
        parts.append("shown but not planned: " + "; ".join(only_shown[:3]))
    if only_plan:
        parts.append("planned but not shown: " + "; ".join(only_plan[:3]))
    return ", ".join(parts)


# ------------------------------------------------------------------------------- text

_LINE = re.compile(
    r"^\s*(?P<start>[-+0-9./eE]+)\s*:\s*(?P<call>\(.*?\)|[^\[]+?)\s*"
    r"(?:\[\s*(?P<duration>[-+0-9./eE]+)\s*\])?\s*(?:;.*)?$"
)
_CALL = re.compile(r"^(?P<name>[A-Za-z_][\w\-]*)\s*\((?P<args>.*)\)$")


def read_text(text: str, file: str = "<plan>") -> PlanDocument:
    actions: list[TimedAction] = []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith((";", "#")):
            continue
        match = _LINE.match(line)
        if match is None:
            raise _line_error(file, number, line, 1, "expected 'START: name(args) [DURATION]'")
        start = _number(match["start"])
        if start is None:
            raise _line_error(file, number, line, match.start("start") + 1, "not a time")
        duration = Fraction(0)
        if match["duration"] is not None:
            value = _number(match["duration"])
            if value is None or value < 0:
                column = match.start("duration") + 1
                raise _line_error(file, number, line, column, "not a duration")
            duration = value
        call = match["call"].strip()
        if call.startswith("("):
            words = call[1:-1].split()
            if not words:
                raise _line_error(file, number, line, match.start("call") + 1, "no action name")
            name, args = words[0], tuple(words[1:])
        else:
            found = _CALL.match(call)
            if found is None:
                column = match.start("call") + 1
                raise _line_error(file, number, line, column, "expected name(args) or (name args)")
            name = found["name"]
            inner = found["args"].strip()
            args = tuple(a.strip() for a in inner.split(",")) if inner else ()
            if any(not a for a in args):
                column = match.start("call") + 1
                raise _line_error(file, number, line, column, "an empty argument")
        actions.append(TimedAction(f"a{len(actions) + 1}", start, duration, name, args))
    if not actions:
        raise HanmlError([Diagnostic(None, f"{file}: no action in the plan", HINT)])
    return PlanDocument(Plan(tuple(actions)), "text")


def _line_error(file: str, number: int, line: str, column: int, message: str) -> HanmlError:
    length = max(len(line.rstrip()) - column + 1, 1)
    span = Span(file, number, column, number, column + length)
    return HanmlError([Diagnostic(span, message, HINT)])
