"""The report's batteries: each robot's charge over the plan as a step line, on the time
scale of the timelines, with its capacity and its reserve (never crossed)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from toolchain.mission import Mission
from toolchain.report.plan import ReportPlan
from toolchain.report.svg import DANGER, MUTED, SAFE, TIMELINE_LABEL, num, put_text, put_title, sub

CHART = 64.0  # the height of one robot's chart
GAP = 18.0


def draw_batteries(
    svg: ET.Element, mission: Mission, plan: ReportPlan, top: float, width: float
) -> float:
    """One chart per robot with a battery and levels; returns the height used (0: none)."""
    robots = [r.name for r in mission.robots if mission.battery(r) and r.name in plan.charges]
    if not robots or mission.batteries is None:
        return 0.0
    unit = mission.batteries.unit
    area = sub(svg, "g", class_="batteries", data_unit=unit)
    put_text(area, 16, top + 20, "Batteries", {"class": "title"})
    put_text(area, 112, top + 20, f"charge over the plan, in {unit}", {"class": "subtitle"})
    left, right = TIMELINE_LABEL, width - 24
    span = plan.end if plan.end > 0 else 1.0
    scale = (right - left) / span
    y0 = top + 36
    for robot in robots:
        battery = mission.battery(robot)
        assert battery is not None
        levels = plan.charges[robot]
        low = min(level for _, level in levels)
        group = sub(
            area,
            "g",
            class_="battery",
            data_robot=robot,
            data_capacity=battery.capacity,
            data_reserve=battery.reserve,
            data_lowest=num(low),
            data_levels=" ".join(f"{num(t)}:{num(v)}" for t, v in levels),
        )
        put_text(group, 16, y0 + CHART / 2 + 4, robot, {"class": "name", "font-weight": "bold"})

        def y(level: float, y0: float = y0, capacity: int = battery.capacity) -> float:
            return y0 + CHART * (1 - level / capacity)

        sub(
            group,
            "rect",
            x=left,
            y=y0,
            width=right - left,
            height=CHART,
            fill="#f8f9fa",
            stroke="#dee2e6",
        )
        sub(
            group,
            "line",
            class_="reserve",
            x1=left,
            y1=y(battery.reserve),
            x2=right,
            y2=y(battery.reserve),
            stroke=DANGER,
            stroke_width=1.2,
            stroke_dasharray="5 3",
        )
        put_text(
            group,
            right - 4,
            y(battery.reserve) - 3,
            f"reserve {battery.reserve} {unit}",
            {"font-size": "9px", "fill": DANGER, "text-anchor": "end"},
        )
        put_text(
            group,
            left - 4,
            y0 + 9,
            f"{battery.capacity}",
            {"font-size": "9px", "fill": MUTED, "text-anchor": "end"},
        )
        points: list[tuple[float, float]] = []
        for t, level in levels:
            x = left + t * scale
            if points:
                points.append((x, points[-1][1]))
            points.append((x, y(level)))
        points.append((left + span * scale, points[-1][1]))
        below = low < battery.reserve
        sub(
            group,
            "polyline",
            class_="charge",
            points=" ".join(f"{num(px)},{num(py)}" for px, py in points),
            fill="none",
            stroke=DANGER if below else SAFE,
            stroke_width=2,
        )
        put_title(
            group,
            f"{robot}: from {num(levels[0][1])} to {num(levels[-1][1])} {unit}, lowest "
            f"{num(low)} {unit} (reserve {battery.reserve}, capacity {battery.capacity})",
        )
        y0 += CHART + GAP
    return y0 - top
