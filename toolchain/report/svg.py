"""SVG drawing for the report: the palette and the style sheet, and small element helpers."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping

SVG_NS = "http://www.w3.org/2000/svg"
FONT = "DejaVu Sans, Helvetica, Arial, sans-serif"
CHAR_WIDTH = 0.62  # of the font size: a generous average width, to fit labels in bars
MAP_MAX_WIDTH = 900.0
MAP_MAX_HEIGHT = 600.0
MAP_PAD = 56.0
LEGEND_WIDTH = 230.0
MIN_WIDTH = 980.0
TIMELINE_LABEL = 90.0
ROW = 34.0
BAR_HEIGHT = 22.0

INK = "#212529"
MUTED = "#868e96"
HUMANS = "#e8590c"
AIR = "#1c7ed6"
GROUND = "#8d5524"
ROUTE = "#ff922b"
DANGER = "#e03131"
SAFE = "#2f9e44"
GOAL = "#5f3dc4"
PALETTE = ("#7048e8", "#0c8599", "#c2255c", "#5c940d", "#e67700", "#1864ab")
KIND_PALETTE = ("#1c7ed6", "#8d5524", "#0c8599", "#c2255c", "#5c940d", "#364fc7")

CSS = f"""
text {{ font-family: {FONT}; fill: {INK}; }}
.title {{ font-size: 17px; font-weight: bold; }}
.subtitle {{ font-size: 12px; fill: #495057; }}
.location .marker {{ fill: #ffffff; stroke: {INK}; stroke-width: 2; }}
.location text {{ font-size: 11px; font-weight: bold; text-anchor: middle; }}
.edge .length {{ font-size: 9px; fill: {MUTED}; text-anchor: middle;
  paint-order: stroke; stroke: #ffffff; stroke-width: 3px; }}
.vehicle text {{ font-size: 10px; font-weight: bold; fill: #ffffff; }}
.obstacle text {{ font-size: 10px; font-weight: bold; }}
.objective text {{ font-size: 10px; font-weight: bold; fill: {GOAL}; text-anchor: middle; }}
.legend text {{ font-size: 11px; }}
.legend .heading {{ font-weight: bold; font-size: 12px; }}
.timeline .name {{ font-size: 12px; font-weight: bold; }}
.timeline .idle {{ font-size: 11px; fill: {MUTED}; font-style: italic; }}
.bar text {{ font-size: 11px; }}
.axis text {{ font-size: 10px; fill: #495057; text-anchor: middle; }}
.axis line {{ stroke: #dee2e6; stroke-width: 1; }}
.makespan text {{ font-size: 11px; font-weight: bold; fill: {DANGER}; }}
""".strip()

BAR_STYLE: dict[str, tuple[str, str]] = {  # fill, stroke
    "move": ("#e9ecef", "#495057"),
    "humans": ("#ffd8a8", HUMANS),
    "air": ("#a5d8ff", AIR),
    "ground": ("#e6ccb2", GROUND),
    "secure": ("#ffc9c9", DANGER),
    "recharge": ("#d3f9d8", SAFE),
    "action": ("#f1f3f5", MUTED),
}


def num(value: float) -> str:
    text = f"{value:.1f}"
    return text[:-2] if text.endswith(".0") else text


def sub(
    parent: ET.Element, tag: str, attrs: Mapping[str, object] | None = None, **more: object
) -> ET.Element:
    """A child element; keyword attributes read ``stroke_width=2`` as ``stroke-width="2"``
    and ``class_=…`` as ``class=…``."""
    items = {**(attrs or {}), **{k.rstrip("_").replace("_", "-"): v for k, v in more.items()}}
    return ET.SubElement(parent, tag, {k: attr_text(v) for k, v in items.items()})


def attr_text(value: object) -> str:
    if isinstance(value, float):
        return num(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def put_text(
    parent: ET.Element, x: float, y: float, text: str, attrs: Mapping[str, object] | None = None
) -> ET.Element:
    element = sub(parent, "text", {"x": x, "y": y, **(attrs or {})})
    element.text = text
    return element


def put_title(parent: ET.Element, text: str) -> None:
    sub(parent, "title").text = text


def text_width(text: str, size: float) -> float:
    """An estimate of a label's width in pixels (no font metrics: a generous average)."""
    return len(text) * size * CHAR_WIDTH


def triangle(cx: float, cy: float, size: float = 8.0) -> str:
    points = ((cx, cy - size), (cx + size, cy + 0.75 * size), (cx - size, cy + 0.75 * size))
    return " ".join(f"{num(px)},{num(py)}" for px, py in points)
