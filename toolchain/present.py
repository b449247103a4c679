"""Presenting plans: the operator's text timelines and the raw planner plan (the HMI's JSON is
:mod:`toolchain.document`'s writer)."""

from __future__ import annotations

from fractions import Fraction

from toolchain.document import json_text as json_text  # the JSON is the document's writer
from toolchain.document import to_json as to_json
from toolchain.plan import Plan, fmt_time
from toolchain.simplify import OperatorPlan


def clock(minutes: Fraction | float) -> str:
    """Minutes from the plan start as ``mm:ss`` (or ``h:mm:ss`` from an hour on)."""
    total = round(minutes * 60)
    hours, rest = divmod(total, 3600)
    mins, secs = divmod(rest, 60)
    return f"{hours}:{mins:02d}:{secs:02d}" if hours else f"{mins:02d}:{secs:02d}"


def text(plan: OperatorPlan, title: str | None = None) -> str:
    """Aligned timelines, one vehicle after the other, then the makespan."""
    lines: list[str] = []
    if title:
        lines.append(title)
    if plan.info.get("note"):  # the default model could not plan it: why, and which did
        lines.append(f"note: {plan.info['note']}")
    if lines:
        lines.append("")
    if plan.info.get("sequential"):
        return _steps(plan, lines)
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
    if plan.info.get("certificate"):
        lines.append(f"why: {plan.info['certificate']}")
    return "\n".join(lines) + "\n"


def _steps(plan: OperatorPlan, lines: list[str]) -> str:
    """A sequential plan (a non-temporal problem): numbered steps, then its length."""
    steps = sorted((s for v in plan.timelines.values() for s in v), key=lambda s: s.start)
    width = len(str(len(steps)))
    lines += [f"{i:>{width}}. {step.text}" for i, step in enumerate(steps, 1)]
    if not steps:
        lines.append("(nothing to do)")
    verdict = plan.info.get("optimality")
    lines += ["", f"plan length {len(steps)}" + (f" ({verdict})" if verdict else "")]
    return "\n".join(lines) + "\n"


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
