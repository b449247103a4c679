"""The report's timelines: one row of labelled bars per vehicle, a time axis in minutes and
the makespan."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence

from toolchain.mission import Mission
from toolchain.report.plan import Bar, ReportPlan
from toolchain.report.svg import (
    BAR_HEIGHT,
    BAR_STYLE,
    CHAR_WIDTH,
    DANGER,
    ROW,
    TIMELINE_LABEL,
    num,
    put_text,
    put_title,
    sub,
    text_width,
)


def _bar_style(bar: Bar, mission: Mission, vehicle: str) -> tuple[str, str, str]:
    """(class, fill, stroke) of a bar."""
    if bar.kind == "explore":
        mode = bar.mode or "air"
        return f"explore {mode}", *BAR_STYLE[mode if mode in BAR_STYLE else "move"]
    if bar.kind == "move":
        humans = not mission.kind_of(vehicle).robot
        return "move", *BAR_STYLE["humans" if humans else "move"]
    return bar.kind, *BAR_STYLE.get(bar.kind, BAR_STYLE["action"])


def bar_labels(bar: Bar, vehicle: str) -> list[str]:
    """Labels for a bar, longest first: the step's text without the vehicle, then shorter."""
    text = bar.text
    if text.startswith(vehicle + " "):
        text = text[len(vehicle) + 1 :]
    labels = [text]
    if bar.kind == "move" and bar.target:
        labels.append(f"→ {bar.target}")
    elif bar.kind == "explore" and len(bar.route) == 2:
        labels.append(f"{bar.route[0]}–{bar.route[1]}")
    elif bar.kind == "secure" and bar.obstacle:
        labels += [f"secures {bar.obstacle}", bar.obstacle]
    elif bar.kind == "recharge":
        labels += ["recharges", "⚡"]
    return labels


def fit_label(labels: Sequence[str], width: float, size: float = 11) -> str:
    """The first label that fits ``width`` pixels, else the last one cut with '…' (maybe '')."""
    room = width - 8
    for label in labels:
        if text_width(label, size) <= room:
            return label
    last = labels[-1]
    keep = int(room / (size * CHAR_WIDTH)) - 1
    return last[:keep] + "…" if keep >= 1 else ""


def _tick_step(span: float, width: float) -> float:
    for step in (1, 2, 5, 10, 15, 20, 30, 60, 120, 180, 240, 360, 720, 1440):
        if span / step <= max(width / 70, 2):
            return float(step)
    return float(10 ** math.ceil(math.log10(span / 10)))


def _minutes(value: float) -> str:
    return num(value) + " min"


def draw_timelines(
    svg: ET.Element, mission: Mission, plan: ReportPlan, top: float, width: float
) -> float:
    """One row per vehicle, the time axis and the makespan; returns the height used."""
    area = sub(svg, "g", class_="timelines", data_makespan=plan.makespan)
    verdict = f" ({plan.optimality or plan.status})" if plan.optimality or plan.status else ""
    verdict += "".join(f" · {line.split(' (')[0]}" for line in plan.criteria)
    put_text(area, 16, top + 20, "Plan", {"class": "title"})
    put_text(
        area, 64, top + 20, f"makespan {_minutes(plan.makespan)}{verdict}", {"class": "subtitle"}
    )
    left, right = TIMELINE_LABEL, width - 24
    span = plan.end if plan.end > 0 else 1.0
    scale = (right - left) / span
    rows_top = top + 36
    vehicles = [v.name for v in mission.vehicles]
    rows_bottom = rows_top + ROW * len(vehicles)
    axis = sub(area, "g", class_="axis")
    step = _tick_step(span, right - left)
    tick = 0.0
    while tick <= span + 1e-9:
        x = left + tick * scale
        sub(axis, "line", x1=x, y1=rows_top, x2=x, y2=rows_bottom)
        put_text(axis, x, rows_bottom + 14, num(tick))
        tick += step
    put_text(axis, (left + right) / 2, rows_bottom + 30, "minutes from the start of the plan")
    legend_x = left
    keys = ["humans", "move", "air", "ground", "secure", "action"]
    if mission.batteries:
        keys.insert(5, "recharge")
    for key in keys:
        label = {
            "humans": "humans walk",
            "move": "robot moves",
            "air": "explore (air)",
            "ground": "explore (ground)",
            "secure": "secure",
            "recharge": "recharge",
            "action": "other",
        }[key]
        fill, stroke = BAR_STYLE[key]
        item = sub(area, "g", class_="legend-item", data_item=f"bar:{key}")
        ly = rows_bottom + 44
        sub(item, "rect", x=legend_x, y=ly, width=14, height=11, fill=fill, stroke=stroke)
        put_text(item, legend_x + 18, ly + 9.5, label, {"font-size": "10px"})
        legend_x += text_width(label, 10) + 34
    for row, vehicle in enumerate(vehicles):
        y = rows_top + ROW * row
        group = sub(area, "g", class_="timeline", data_vehicle=vehicle)
        if row % 2 == 0:
            sub(group, "rect", x=8, y=y, width=width - 16, height=ROW, fill="#f8f9fa")
        put_text(group, 16, y + ROW / 2 + 4, vehicle, {"class": "name"})
        bars = plan.timelines.get(vehicle, ())
        if not bars:
            put_text(group, left + 6, y + ROW / 2 + 4, "(nothing to do)", {"class": "idle"})
        for bar in bars:
            css, fill, stroke = _bar_style(bar, mission, vehicle)
            x0, x1 = left + bar.start * scale, left + bar.end * scale
            w = max(x1 - x0, 1.5)
            by = y + (ROW - BAR_HEIGHT) / 2
            attrs: dict[str, object] = {
                "class": f"bar {css}",
                "data-start": bar.start,
                "data-end": bar.end,
            }
            if bar.target:
                attrs["data-target"] = bar.target
            item = sub(group, "g", attrs)
            sub(
                item,
                "rect",
                x=x0,
                y=by,
                width=w,
                height=BAR_HEIGHT,
                rx=3,
                fill=fill,
                stroke=stroke,
                stroke_width=1.2,
            )
            label = fit_label(bar_labels(bar, vehicle), w)
            if label:
                put_text(item, x0 + 4, by + 15, label)
            put_title(item, f"{num(bar.start)}–{num(bar.end)} min: {bar.text}")
    mark = sub(area, "g", class_="makespan", data_minutes=plan.makespan)
    mx = left + plan.makespan * scale
    sub(
        mark,
        "line",
        x1=mx,
        y1=rows_top - 4,
        x2=mx,
        y2=rows_bottom + 2,
        stroke=DANGER,
        stroke_width=2,
        stroke_dasharray="4 3",
    )
    anchor = "end" if mx > right - 60 else "start"
    put_text(
        mark,
        mx + (-4 if anchor == "end" else 4),
        rows_top - 6,
        _minutes(plan.makespan),
        {"text-anchor": anchor},
    )
    return rows_bottom + 64 - top
