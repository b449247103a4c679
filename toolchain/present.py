"""Presenting plans: the operator's text timelines, the HMI's JSON, and the raw planner plan."""

from __future__ import annotations

import json
from fractions import Fraction
from typing import Any

from toolchain.plan import Plan, fmt_time, plan_to_json
from toolchain.simplify import OperatorPlan, Step

JSON_SCHEMA_VERSION = 1


def clock(minutes: Fraction) -> str:
    """Minutes from the plan start as ``mm:ss`` (or ``h:mm:ss`` from an hour on)."""
    total = round(minutes * 60)
    hours, rest = divmod(total, 3600)
    mins, secs = divmod(rest, 60)
    return f"{hours}:{mins:02d}:{secs:02d}" if hours else f"{mins:02d}:{secs:02d}"


def _num(value: Fraction) -> int | float:
    return int(value) if value.denominator == 1 else float(value)


def text(plan: OperatorPlan, title: str | None = None) -> str:
    """Aligned timelines, one vehicle after the other, then the makespan."""
    lines: list[str] = []
    if title:
        lines += [title, ""]
    width = max((len(v) for v in plan.timelines), default=0)
    mpu = plan.minutes_per_unit
    for vehicle, steps in plan.timelines.items():
        label = vehicle if plan.known else "actions"
        if not steps:
            lines.append(f"{label:<{width}}  (nothing to do)")
            continue
        for i, step in enumerate(steps):
            who = label if i == 0 else ""
            span = f"{clock(step.start * mpu)}–{clock(step.end * mpu)}"
            lines.append(f"{who:<{width}}  {span}  {step.text}")
    verdict = plan.info.get("optimality")
    lines += ["", f"makespan {clock(plan.makespan * mpu)}" + (f" ({verdict})" if verdict else "")]
    return "\n".join(lines) + "\n"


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
    """The HMI document (schema in docs/plan.md)."""
    data: dict[str, Any] = {
        "schema": JSON_SCHEMA_VERSION,
        "unit_minutes": _num(plan.minutes_per_unit),
        "makespan": _num(plan.makespan * plan.minutes_per_unit),
        **{k: v for k, v in plan.info.items() if isinstance(v, str | int | float | bool)},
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


def raw_text(plan: Plan) -> str:
    """The planner's full plan: timed actions, then the decomposition tree."""
    lines = ["actions:"]
    for a in plan.sorted():
        lines.append(f"  {float(a.start):8.2f}  {a.id}: {a.call}  [{fmt_time(a.duration)}]")
    if plan.decomposition:
        calls = {a.id: a.call for a in plan.actions}
        lines.append("decomposition:")
        for root in plan.decomposition:
            for node in root.walk():
                pad = "  " * (node.id.count("/") + 1)
                task = f"{node.task}({', '.join(node.arguments)})"
                if node.action is not None:
                    lines.append(f"{pad}{node.label}: {calls.get(node.action, task)}")
                else:
                    method = f"{node.method}({', '.join(node.method_arguments)})"
                    lines.append(f"{pad}{node.label}: {task} -> {method}")
    return "\n".join(lines) + "\n"
