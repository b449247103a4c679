"""The report's documents: the whole picture as one SVG, or a self-contained HTML page with
the steps as a table (no scripts, no requests)."""

from __future__ import annotations

import html
import xml.etree.ElementTree as ET
from collections.abc import Iterator

from toolchain.mission import Mission
from toolchain.present import clock
from toolchain.report.batteries import draw_batteries
from toolchain.report.map import draw_map
from toolchain.report.plan import ReportPlan
from toolchain.report.svg import (
    CSS,
    FONT,
    INK,
    MIN_WIDTH,
    SVG_NS,
    num,
    put_text,
    sub,
)
from toolchain.report.timelines import draw_timelines


def report_element(mission: Mission, plan: ReportPlan | None = None) -> ET.Element:
    """The whole picture as an ``<svg>`` element: a title, the map, then the timelines."""
    svg = ET.Element(
        "svg", {"xmlns": SVG_NS, "class": "hanml-report", "data-mission": mission.name}
    )
    sub(svg, "title").text = f"{mission.name}: map" + (" and plan" if plan else "")
    sub(svg, "style").text = "\n" + CSS + "\n"
    sub(svg, "rect", x=0, y=0, width="100%", height="100%", fill="#ffffff")
    put_text(svg, 16, 26, mission.name, {"class": "title"})
    facts = f"{len(mission.locations)} locations, {len(mission.edges)} edges, "
    facts += f"{len(mission.vehicles)} vehicles, {len(mission.obstacles)} known obstacles"
    put_text(svg, 16, 44, facts, {"class": "subtitle"})
    map_w, map_h = draw_map(svg, mission, plan, 48)
    width = max(map_w, MIN_WIDTH)
    height = 48 + map_h
    if plan is not None:
        height += draw_timelines(svg, mission, plan, height, width)
        height += draw_batteries(svg, mission, plan, height, width)
    height += 8
    svg.set("width", num(width))
    svg.set("height", num(height))
    svg.set("viewBox", f"0 0 {num(width)} {num(height)}")
    return svg


def report_svg(mission: Mission, plan: ReportPlan | None = None) -> str:
    """A standalone SVG document (well-formed XML)."""
    svg = report_element(mission, plan)
    ET.indent(svg, space=" ")
    body = ET.tostring(svg, encoding="unicode")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + body + "\n"


CSP = "default-src 'none'; style-src 'unsafe-inline'; img-src data:"
PAGE_CSS = f"""
body {{ font-family: {FONT}; color: {INK}; margin: 16px; background: #ffffff; }}
h1 {{ font-size: 20px; margin: 0 0 8px 0; }}
h2 {{ font-size: 16px; margin: 20px 0 6px 0; }}
table {{ border-collapse: collapse; font-size: 13px; }}
td, th {{ border-bottom: 1px solid #dee2e6; padding: 3px 10px; text-align: left; }}
td.time {{ font-variant-numeric: tabular-nums; white-space: nowrap; }}
""".strip()


def _rows(mission: Mission, plan: ReportPlan) -> Iterator[str]:
    for vehicle in mission.vehicles:
        for bar in plan.timelines.get(vehicle.name, ()):
            span = f"{clock(bar.start)}–{clock(bar.end)}"
            yield (
                f'<tr class="step" data-vehicle="{html.escape(vehicle.name)}">'
                f"<td>{html.escape(vehicle.name)}</td>"
                f'<td class="time">{span}</td><td>{html.escape(bar.text)}</td></tr>'
            )


def report_html(mission: Mission, plan: ReportPlan | None = None) -> str:
    """A self-contained HTML page: the SVG inline, then the steps as a table; no requests."""
    svg = report_element(mission, plan)
    ET.indent(svg, space=" ")
    title = html.escape(f"hanml: {mission.name}")
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        f'<meta http-equiv="Content-Security-Policy" content="{CSP}">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{title}</title>",
        f"<style>\n{PAGE_CSS}\n</style>",
        "</head>",
        "<body>",
        ET.tostring(svg, encoding="unicode"),
    ]
    if plan is not None:
        verdict = html.escape(plan.optimality or plan.status or "")
        parts += [
            "<h2>Steps</h2>",
            f'<p class="makespan">makespan {clock(plan.makespan)}'
            + (f" ({verdict})" if verdict else "")
            + "</p>",
            *(f'<p class="criterion">{html.escape(line)}</p>' for line in plan.criteria),
            "<table>",
            "<tr><th>vehicle</th><th>time</th><th>step</th></tr>",
            *_rows(mission, plan),
            "</table>",
        ]
    parts += ["</body>", "</html>"]
    return "\n".join(parts) + "\n"


REPORT_FORMATS = {".html": report_html, ".htm": report_html, ".svg": report_svg}
