"""Writing the plan document (``hanml plan --json``): the header, the operator timelines and
the raw plan part; :func:`plan_from_json` is the raw part's inverse."""

from __future__ import annotations

import json
from collections.abc import Mapping
from fractions import Fraction
from typing import Any

from toolchain.plan import DecompositionNode, Plan, TimedAction
from toolchain.simplify import OperatorPlan, Step

SCHEMA_VERSION = 1
"""The document's ``schema``; a reader refuses any other (a missing one is this one)."""


def _num(value: Fraction) -> int | float:
    return int(value) if value.denominator == 1 else float(value)


def _node_json(node: DecompositionNode) -> dict[str, Any]:
    data: dict[str, Any] = {"id": node.id, "task": node.task, "args": list(node.arguments)}
    if node.action is not None:
        data["action"] = node.action
    else:
        data["method"] = node.method
        data["method_args"] = list(node.method_arguments)
        data["subtasks"] = [_node_json(c) for c in node.children]
    return data


def plan_to_json(plan: Plan) -> dict[str, Any]:
    """The raw plan part: timed actions (plan time units) and the decomposition tree."""
    return {
        "actions": [
            {
                "id": a.id,
                "name": a.name,
                "args": list(a.arguments),
                "start": _num(a.start),
                "end": _num(a.end),
            }
            for a in plan.sorted()
        ],
        "decomposition": [_node_json(n) for n in plan.decomposition],
    }


def _node_from_json(data: Mapping[str, Any]) -> DecompositionNode:
    ident = str(data["id"])
    return DecompositionNode(
        ident,
        ident.rsplit("/", 1)[-1],
        str(data["task"]),
        tuple(map(str, data.get("args", ()))),
        None if data.get("method") is None else str(data["method"]),
        tuple(map(str, data.get("method_args", ()))),
        tuple(_node_from_json(c) for c in data.get("subtasks", ())),
        None if data.get("action") is None else str(data["action"]),
    )


def plan_from_json(data: Mapping[str, Any]) -> Plan:
    """The inverse of :func:`plan_to_json` (times become exact fractions); for checked data
    (:func:`read_json` checks a document first)."""
    actions = []
    for a in data["actions"]:
        start = Fraction(str(a["start"]))
        actions.append(
            TimedAction(
                str(a["id"]),
                start,
                Fraction(str(a["end"])) - start,
                str(a["name"]),
                tuple(str(x) for x in a["args"]),
            )
        )
    nodes = tuple(_node_from_json(n) for n in data.get("decomposition") or ())
    return Plan(tuple(actions), nodes)


def _step_json(step: Step, mpu: Fraction) -> dict[str, Any]:
    return {
        "start": _num(step.start * mpu),
        "end": _num(step.end * mpu),
        "kind": step.kind,
        "text": step.text,
        "target": step.target,
        "route": list(step.route),
        "mode": step.mode,
        "obstacle": step.obstacle,
        "actions": [
            {
                "name": a.name,
                "args": list(a.arguments),
                "start": _num(a.start),
                "end": _num(a.end),
            }
            for a in step.actions
        ],
    }


def to_json(plan: OperatorPlan, raw: Plan | None = None) -> dict[str, Any]:
    """The document (docs/plan.md): the header, the operator timelines, the raw plan."""
    data: dict[str, Any] = {
        "schema": SCHEMA_VERSION,
        "unit_minutes": _num(plan.minutes_per_unit),
        "makespan": _num(plan.makespan * plan.minutes_per_unit),
        **{k: v for k, v in plan.info.items() if isinstance(v, str | int | float | bool | list)},
        "vehicles": [
            {"name": v, "steps": [_step_json(s, plan.minutes_per_unit) for s in steps]}
            for v, steps in plan.timelines.items()
        ],
    }
    if raw is not None:
        data["plan"] = plan_to_json(raw)
    return data


def json_text(plan: OperatorPlan, raw: Plan | None = None) -> str:
    return json.dumps(to_json(plan, raw), indent=2, ensure_ascii=False) + "\n"
