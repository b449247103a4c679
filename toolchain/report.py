"""The operator's pictures: the navigation map and one timeline per vehicle, as SVG or HTML.

``report_svg(mission, plan)`` draws one standalone SVG document: the map (locations at their
coordinates, edges styled by the kinds that may use them, explored edges, obstacles,
vehicles, the objective, the humans' route) above the plan's timelines (labelled bars, a
time axis in minutes, the makespan). ``report_html`` wraps it in a self-contained HTML page
(no scripts, no external fonts or style sheets; a Content-Security-Policy forbids any
request) with the steps as a table. ``read_plan`` reads the JSON that ``hanml plan --json``
prints (docs/plan.md) and checks it against the mission, with positioned errors.

Every drawn thing carries stable classes and ``data-`` attributes for tests and tools:
``<g class="location" data-name="L1">``, ``<g class="edge …" data-a="L1" data-b="L5">``,
``<g class="timeline" data-vehicle="uav1">``, ``<g class="bar explore" …>``… (docs/report.md).
"""

from __future__ import annotations

import html
import itertools
import json
import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from toolchain.chronicles.model import Span
from toolchain.diagnostics import Diagnostic, HanmlError, read_source
from toolchain.mission import Mission
from toolchain.mission.load import known
from toolchain.mission.model import Edge, Kind

SVG_NS = "http://www.w3.org/2000/svg"
LAYOUT_SEED = 7  # spring_layout's seed when locations have no coordinates
STEP_KINDS = ("move", "explore", "secure", "action")
PLAN_HINT = "a plan is what 'hanml plan MISSION.toml --json' prints (docs/plan.md)"

# ------------------------------------------------------------------------ the plan


@dataclass(frozen=True)
class Bar:
    """One step of a vehicle's timeline, in minutes from the start of the plan."""

    start: float
    end: float
    kind: str
    text: str
    target: str | None = None
    route: tuple[str, ...] = ()
    mode: str | None = None
    obstacle: str | None = None


@dataclass(frozen=True)
class ReportPlan:
    """What the report shows of a plan: the timelines, the makespan and the verdict."""

    timelines: dict[str, tuple[Bar, ...]]
    makespan: float
    status: str | None = None
    optimality: str | None = None

    @property
    def end(self) -> float:
        """The last minute drawn: the makespan, or a later step end."""
        ends = [b.end for bars in self.timelines.values() for b in bars]
        return max([self.makespan, *ends])


JsonPath = tuple[str | int, ...]

_WS = re.compile(r"[ \t\n\r]*")
_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)
_SCALAR = re.compile(r"-?(?:0|[1-9]\d*)(?:\.\d+)?(?:[eE][-+]?\d+)?|true|false|null")


def json_positions(text: str) -> dict[JsonPath, tuple[int, int]]:
    """For valid JSON text: every value's key path → (start, end) character offsets."""
    out: dict[JsonPath, tuple[int, int]] = {}

    def skip(i: int) -> int:
        match = _WS.match(text, i)
        return match.end() if match else i

    def value(i: int, path: JsonPath) -> int:
        i = skip(i)
        start = i
        if text[i] == "{":
            i = skip(i + 1)
            while text[i] != "}":
                key = _STRING.match(text, i)
                assert key is not None, "json_positions needs valid JSON"
                i = skip(key.end())  # at ':'
                i = skip(value(i + 1, (*path, json.loads(key.group()))))
                if text[i] == ",":
                    i = skip(i + 1)
            i += 1
        elif text[i] == "[":
            i = skip(i + 1)
            index = 0
            while text[i] != "]":
                i = skip(value(i, (*path, index)))
                index += 1
                if text[i] == ",":
                    i = skip(i + 1)
            i += 1
        else:
            match = (_STRING if text[i] == '"' else _SCALAR).match(text, i)
            assert match is not None, "json_positions needs valid JSON"
            i = match.end()
        out[path] = (start, i)
        return i

    value(0, ())
    return out


def _path_text(path: JsonPath) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out or "the document"


class _PlanReader:
    """Checks a plan document against a mission, collecting positioned problems."""

    def __init__(self, mission: Mission, file: str, text: str | None) -> None:
        self.mission = mission
        self.file = file
        self.text = text
        self.positions = json_positions(text) if text is not None else {}
        self.errors: list[Diagnostic] = []

    def span(self, path: JsonPath) -> Span | None:
        if self.text is None:
            return None
        while path not in self.positions and path:
            path = path[:-1]
        start, end = self.positions.get(path, (0, 1))
        line = self.text.count("\n", 0, start) + 1
        column = start - (self.text.rfind("\n", 0, start) + 1) + 1
        first_line_end = self.text.find("\n", start)
        if first_line_end != -1:
            end = min(end, first_line_end)
        return Span(self.file, line, column, line, column + max(end - start, 1))

    def error(self, path: JsonPath, message: str, hint: str | None = None) -> None:
        span = self.span(path)
        where = "" if span is not None else f"{self.file}: "
        self.errors.append(Diagnostic(span, f"{where}{_path_text(path)}: {message}", hint))

    def get(
        self, data: Mapping[str, Any], path: JsonPath, key: str, types: tuple[type, ...]
    ) -> Any:
        value = data.get(key)
        if value is not None and (
            not isinstance(value, types) or (isinstance(value, bool) and bool not in types)
        ):
            names = " or ".join("a number" if t in (int, float) else _TYPE_NAMES[t] for t in types)
            names = names.replace("a number or a number", "a number")
            self.error((*path, key), f"expected {names}, got {json.dumps(value)[:40]}")
            return None
        return value

    def failure(self, limit: int = 10) -> HanmlError:
        """The problems found, the first ``limit`` of them, in file order."""
        errors = sorted(self.errors, key=Diagnostic.sort_key)
        if len(errors) > limit:
            more = len(errors) - limit
            hint = f"… and {more} more problem{'s' if more > 1 else ''} in {self.file}: "
            hint += "was this plan made for another mission?"
            errors = [*errors[: limit - 1], replace(errors[limit - 1], hint=hint)]
        return HanmlError(errors)

    def known(self, path: JsonPath, name: str, what: str, names: Sequence[str]) -> bool:
        if name in names:
            return True
        self.error(path, f"unknown {what} {name!r} ({known(names)})")
        return False

    def read(self, doc: Any) -> ReportPlan:
        if not isinstance(doc, dict):
            self.error((), "expected a JSON object (an operator plan)", PLAN_HINT)
            raise self.failure()
        schema = doc.get("schema", 1)
        if schema != 1:
            self.error(("schema",), f"unsupported plan schema {json.dumps(schema)} (expected 1)")
        raw_vehicles = doc.get("vehicles")
        if not isinstance(raw_vehicles, list):
            message = "missing key 'vehicles'" if raw_vehicles is None else "expected a list"
            self.error(("vehicles",) if "vehicles" in doc else (), message, PLAN_HINT)
            raise self.failure()
        timelines: dict[str, tuple[Bar, ...]] = {}
        names = [v.name for v in self.mission.vehicles]
        for i, raw in enumerate(raw_vehicles):
            path: JsonPath = ("vehicles", i)
            if not isinstance(raw, dict):
                self.error(path, "expected an object with 'name' and 'steps'")
                continue
            name = self.get(raw, path, "name", (str,))
            steps = self.get(raw, path, "steps", (list,))
            if name is None:
                if "name" not in raw:
                    self.error(path, "missing key 'name'")
                continue
            if not self.known((*path, "name"), name, "vehicle", names):
                continue
            if name in timelines:
                self.error((*path, "name"), f"vehicle {name!r} has two timelines")
                continue
            bars = [self.step(s, (*path, "steps", j), name) for j, s in enumerate(steps or [])]
            timelines[name] = tuple(b for b in bars if b is not None)
        makespan = self.get(doc, (), "makespan", (int, float))
        status = self.get(doc, (), "status", (str,))
        optimality = self.get(doc, (), "optimality", (str,))
        if isinstance(makespan, int | float) and makespan < 0:
            self.error(("makespan",), f"makespan must not be negative, got {makespan}")
        if self.errors:
            raise self.failure()
        ordered = {v: timelines[v] for v in names if v in timelines}
        ends = [b.end for bars in ordered.values() for b in bars]
        total = float(makespan) if makespan is not None else max(ends, default=0.0)
        return ReportPlan(ordered, total, status, optimality)

    def step(self, raw: Any, path: JsonPath, vehicle: str) -> Bar | None:
        if not isinstance(raw, dict):
            self.error(path, "expected a step object (start, end, kind, text)")
            return None
        before = len(self.errors)
        start = self.get(raw, path, "start", (int, float))
        end = self.get(raw, path, "end", (int, float))
        kind = self.get(raw, path, "kind", (str,))
        text = self.get(raw, path, "text", (str,))
        target = self.get(raw, path, "target", (str,))
        route = self.get(raw, path, "route", (list,)) or []
        mode = self.get(raw, path, "mode", (str,))
        obstacle = self.get(raw, path, "obstacle", (str,))
        for key in ("start", "end", "kind", "text"):
            if key not in raw:
                self.error(path, f"missing key {key!r}")
        if len(self.errors) > before:
            return None
        if start < 0 or end < start:
            self.error((*path, "end"), f"a step must end after it starts ({start} to {end})")
        if kind not in STEP_KINDS:
            self.error(
                (*path, "kind"), f"unknown step kind {kind!r} (known: {', '.join(STEP_KINDS)})"
            )
        if mode is not None and mode not in ("air", "ground"):
            self.error((*path, "mode"), f"unknown exploration mode {mode!r} (air or ground)")
        locations = [loc.name for loc in self.mission.locations]
        if target is not None and kind != "action":
            self.known((*path, "target"), target, "location", locations)
        good = True
        for k, loc in enumerate(route):
            if not isinstance(loc, str):
                self.error((*path, "route", k), f"expected a location name, got {json.dumps(loc)}")
                good = False
            elif not self.known((*path, "route", k), loc, "location", locations):
                good = False
        if good:
            for k, (a, b) in enumerate(itertools.pairwise(route)):
                try:
                    self.mission.edge(a, b)
                except KeyError:
                    self.error(
                        (*path, "route", k + 1),
                        f"no edge between {a!r} and {b!r} in the mission",
                        "was this plan made for another mission?",
                    )
        if obstacle is not None:
            names = [o.name for o in self.mission.obstacles]
            self.known((*path, "obstacle"), obstacle, "obstacle", names)
        if len(self.errors) > before:
            return None
        return Bar(float(start), float(end), kind, text, target, tuple(route), mode, obstacle)


_TYPE_NAMES: dict[type, str] = {str: "a string", list: "a list", dict: "an object"}


def plan_from_doc(doc: Any, mission: Mission, file: str = "<plan>") -> ReportPlan:
    """A plan document (already decoded) checked against ``mission``; unpositioned errors."""
    return _PlanReader(mission, file, None).read(doc)


def read_plan(path: str | Path, mission: Mission) -> ReportPlan:
    """Read PLAN.json and check it against ``mission``; every problem is positioned."""
    file = Path(path)
    try:
        text = read_source(file)
    except HanmlError as error:  # with a word on what a plan is
        raise HanmlError([replace(d, hint=PLAN_HINT) for d in error.diagnostics]) from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as error:
        span = Span(str(file), error.lineno, error.colno, error.lineno, error.colno + 1)
        raise HanmlError([Diagnostic(span, f"invalid JSON: {error.msg}", PLAN_HINT)]) from None
    return _PlanReader(mission, str(file), text).read(doc)


# ------------------------------------------------------------------------- drawing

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
    "action": ("#f1f3f5", MUTED),
}


def _n(value: float) -> str:
    text = f"{value:.1f}"
    return text[:-2] if text.endswith(".0") else text


def _sub(
    parent: ET.Element, tag: str, attrs: Mapping[str, object] | None = None, **more: object
) -> ET.Element:
    """A child element; keyword attributes read ``stroke_width=2`` as ``stroke-width="2"``
    and ``class_=…`` as ``class=…``."""
    items = {**(attrs or {}), **{k.rstrip("_").replace("_", "-"): v for k, v in more.items()}}
    return ET.SubElement(parent, tag, {k: _attr(v) for k, v in items.items()})


def _attr(value: object) -> str:
    if isinstance(value, float):
        return _n(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def _text(
    parent: ET.Element, x: float, y: float, text: str, attrs: Mapping[str, object] | None = None
) -> ET.Element:
    element = _sub(parent, "text", {"x": x, "y": y, **(attrs or {})})
    element.text = text
    return element


def _title(parent: ET.Element, text: str) -> None:
    _sub(parent, "title").text = text


def text_width(text: str, size: float) -> float:
    """An estimate of a label's width in pixels (no font metrics: a generous average)."""
    return len(text) * size * CHAR_WIDTH


def layout(mission: Mission) -> dict[str, tuple[float, float]]:
    """Each location's drawing coordinates (y up): its own, else a seeded spring layout.

    Locations with coordinates stay where they are; the others are placed around them by
    networkx's spring layout (``seed=LAYOUT_SEED``), so the same mission is always drawn alike.
    """
    given = {loc.name: (loc.x, loc.y) for loc in mission.locations}
    fixed = {
        n: (float(x), float(y)) for n, (x, y) in given.items() if x is not None and y is not None
    }
    if len(fixed) == len(given):
        return fixed
    import networkx as nx

    graph = nx.Graph()
    graph.add_nodes_from(given)
    graph.add_edges_from(e.ends for e in mission.edges)
    if fixed:
        spread = max(
            max(x for x, _ in fixed.values()) - min(x for x, _ in fixed.values()),
            max(y for _, y in fixed.values()) - min(y for _, y in fixed.values()),
            1.0,
        )
        pos = nx.spring_layout(
            graph, pos=fixed, fixed=list(fixed), seed=LAYOUT_SEED, k=spread / math.sqrt(len(given))
        )
    else:
        pos = nx.spring_layout(graph, seed=LAYOUT_SEED)
    return {name: (float(pos[name][0]), float(pos[name][1])) for name in given}


@dataclass(frozen=True)
class _Frame:
    """Mission coordinates → SVG pixels, for the map area."""

    scale: float
    min_x: float
    max_y: float
    width: float
    height: float
    top: float

    def __call__(self, point: tuple[float, float]) -> tuple[float, float]:
        x, y = point
        return (
            MAP_PAD + (x - self.min_x) * self.scale,
            self.top + MAP_PAD + (self.max_y - y) * self.scale,
        )


def _frame(points: Sequence[tuple[float, float]], top: float) -> _Frame:
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    dx, dy = max(xs) - min(xs), max(ys) - min(ys)
    inner_w, inner_h = MAP_MAX_WIDTH - 2 * MAP_PAD, MAP_MAX_HEIGHT - 2 * MAP_PAD
    scale = min(inner_w / dx if dx else math.inf, inner_h / dy if dy else math.inf)
    if math.isinf(scale):
        scale = 1.0
    width = max(dx * scale + 2 * MAP_PAD, 320.0)
    height = max(dy * scale + 2 * MAP_PAD, 260.0)
    return _Frame(scale, min(xs), max(ys), width, height, top)


def _kind_colors(mission: Mission) -> dict[str, str]:
    colors: dict[str, str] = {}
    others = iter(KIND_PALETTE[2:] * 4)
    for kind in mission.kinds:
        if not kind.robot:
            colors[kind.name] = HUMANS
        elif kind.air and not kind.ground:
            colors[kind.name] = AIR
        elif kind.ground and not kind.air:
            colors[kind.name] = GROUND
        else:
            colors[kind.name] = next(others)
    return colors


def _kinds_label(kinds: Sequence[str], mission: Mission) -> str:
    if len(kinds) == len(mission.kinds):
        return "every kind"
    return f"{', '.join(kinds)} only"


def _edge_styles(mission: Mission) -> dict[tuple[str, ...], tuple[str, str | None]]:
    """Each set of allowed kinds → (colour, dash pattern); every kind: solid grey."""
    styles: dict[tuple[str, ...], tuple[str, str | None]] = {}
    palette = iter(PALETTE * 4)
    for edge in mission.edges:
        if edge.kinds in styles:
            continue
        if len(edge.kinds) == len(mission.kinds):
            styles[edge.kinds] = ("#adb5bd", None)
        else:
            styles[edge.kinds] = (next(palette), "9 5")
    return dict(sorted(styles.items(), key=lambda kv: (-len(kv[0]), kv[0])))


def human_routes(mission: Mission, plan: ReportPlan | None) -> dict[str, tuple[str, ...]]:
    """Each human group's walk in the plan: the locations in order, origin first."""
    if plan is None:
        return {}
    routes: dict[str, tuple[str, ...]] = {}
    for vehicle in mission.humans:
        route: list[str] = []
        for bar in plan.timelines.get(vehicle.name, ()):
            if bar.kind != "move" or not bar.route:
                continue
            route += bar.route[1:] if route and route[-1] == bar.route[0] else bar.route
        if route:
            routes[vehicle.name] = tuple(route)
    return routes


def _length_text(edge: Edge, mission: Mission) -> str:
    metres = edge.length * mission.units.length
    if metres >= 1000:
        return f"{float(metres / 1000):g} km"
    return f"{float(metres):g} m"


def _draw_map(
    svg: ET.Element, mission: Mission, plan: ReportPlan | None, top: float
) -> tuple[float, float]:
    """The map and its legend; returns (width, height) of the area used."""
    coords = layout(mission)
    frame = _frame(list(coords.values()), top)
    at = {name: frame(p) for name, p in coords.items()}
    colors = _kind_colors(mission)
    styles = _edge_styles(mission)
    routes = human_routes(mission, plan)
    on_route: dict[frozenset[str], list[str]] = {}
    for human, route in routes.items():
        for a, b in itertools.pairwise(route):
            on_route.setdefault(frozenset((a, b)), []).append(human)

    world = _sub(svg, "g", class_="map")
    edges = _sub(world, "g", class_="edges")
    for edge in mission.edges:
        _draw_edge(edges, edge, mission, at, styles, on_route.get(frozenset(edge.ends), []))

    free = {name: _free_directions(name, mission, at) for name in at}
    boxes: list[tuple[float, float, float, float]] = []  # left, top, width, height
    half = {loc.name: max(28.0, text_width(loc.name, 11) + 10) / 2 for loc in mission.locations}
    places = _sub(world, "g", class_="locations")
    goals: dict[str, list[str]] = {}
    for goal in mission.objective:
        goals.setdefault(goal.at, []).append(goal.vehicle)
    for name, vehicles in goals.items():
        x, y = at[name]
        label = f"goal of {', '.join(vehicles)}"
        width = text_width(label, 10)
        left, top_ = _place(x, y, free[name][2], width, 12.0, half[name] + 7, 21.0)
        boxes.append((left, top_, width, 12.0))
        for who in vehicles:
            group = _sub(world, "g", class_="objective", data_vehicle=who, data_at=name)
            _sub(
                group,
                "rect",
                x=x - half[name] - 5,
                y=y - 19,
                width=2 * half[name] + 10,
                height=38.0,
                rx=19.0,
                fill="none",
                stroke=GOAL,
                stroke_width=3,
                stroke_dasharray="5 3",
            )
            if who == vehicles[0]:
                _text(group, left + width / 2, top_ + 10, label)
            _title(group, f"objective: {who} at {name}")
    for loc in mission.locations:
        x, y = at[loc.name]
        group = _sub(places, "g", class_="location", data_name=loc.name)
        width = 2 * half[loc.name]
        boxes.append((x - width / 2 - 5, y - 19, width + 10, 38.0))
        _sub(
            group,
            "rect",
            x=x - width / 2,
            y=y - 14,
            width=width,
            height=28.0,
            rx=14.0,
            class_="marker",
        )
        _text(group, x, y + 4, loc.name)
        where = f" ({_n(loc.x)}, {_n(loc.y)})" if loc.x is not None and loc.y is not None else ""
        _title(group, f"{loc.name}{where}")

    hazards = _sub(world, "g", class_="obstacles")
    for name in at:
        here = [o for o in mission.obstacles if o.at == name]
        if not here:
            continue
        x, y = at[name]
        left, top_ = _place(x, y, free[name][1], 20.0 * len(here), 28.0, half[name] + 4, 18.0)
        boxes.append((left, top_, 20.0 * len(here), 28.0))
        for i, obstacle in enumerate(here):
            cx, cy = left + 10 + 20 * i, top_ + 9
            state = "secured" if obstacle.secured else "unsecured"
            group = _sub(
                hazards,
                "g",
                class_=f"obstacle {state}",
                data_name=obstacle.name,
                data_type=obstacle.type,
                data_at=obstacle.at,
                data_secured=obstacle.secured,
            )
            colour = SAFE if obstacle.secured else DANGER
            _sub(
                group,
                "polygon",
                points=_triangle(cx, cy),
                fill=colour,
                stroke="#ffffff",
                stroke_width=1.5,
            )
            _text(
                group,
                cx,
                cy + 4.5,
                "✓" if obstacle.secured else "!",
                {"text-anchor": "middle", "fill": "#ffffff", "font-size": "9px"},
            )
            _text(group, cx, cy + 19, obstacle.name, {"text-anchor": "middle", "fill": colour})
            _title(group, f"{obstacle.type} {obstacle.name} at {obstacle.at}, {state}")

    fleet = _sub(world, "g", class_="vehicles")
    for name in at:
        fleet_here = [v for v in mission.vehicles if v.at == name]
        if not fleet_here:
            continue
        x, y = at[name]
        widths = [text_width(v.name, 10) + 10 for v in fleet_here]
        size = (max(widths), 17.0 * len(fleet_here) - 2)
        left, top_ = _place(x, y, free[name][0], *size, half[name] + 4, 18.0)
        boxes.append((left, top_, *size))
        for i, (vehicle, width) in enumerate(zip(fleet_here, widths, strict=True)):
            bx, by = left, top_ + 17 * i
            group = _sub(
                fleet,
                "g",
                class_="vehicle",
                data_name=vehicle.name,
                data_kind=vehicle.kind,
                data_at=vehicle.at,
            )
            _sub(
                group,
                "rect",
                x=bx,
                y=by,
                width=width,
                height=15.0,
                rx=7.5,
                fill=colors[vehicle.kind],
            )
            _text(group, bx + 5, by + 11, vehicle.name)
            _title(group, f"{vehicle.name} ({vehicle.kind}) at {vehicle.at}")

    # Labels set off from locations near the border may leave the frame: move the map in.
    shift_x = max(0.0, 8 - min(b[0] for b in boxes))
    shift_y = max(0.0, top + 4 - min(b[1] for b in boxes))
    width = max(frame.width, max(b[0] + b[2] for b in boxes) + 8) + shift_x
    height = max(frame.height, max(b[1] + b[3] for b in boxes) + 8 - top) + shift_y
    if shift_x or shift_y:
        world.set("transform", f"translate({_n(shift_x)},{_n(shift_y)})")
    _draw_legend(svg, mission, styles, colors, bool(routes), width, top)
    return width + 20 + LEGEND_WIDTH, height


# Directions around a location (radians, SVG's y down), in order of preference on ties:
# vehicles take the best, obstacles the next, the objective's label the third.
_DIRECTIONS = tuple(math.radians(d) for d in (-45, 135, 45, -135, -90, 90, 0, 180))


def _free_directions(
    name: str, mission: Mission, at: Mapping[str, tuple[float, float]]
) -> list[float]:
    """Directions around a location, the farthest from its edges first (three, distinct)."""
    x, y = at[name]
    angles = [
        math.atan2(at[e.other(name)][1] - y, at[e.other(name)][0] - x)
        for e in mission.edges
        if e.touches(name)
    ]

    def gap(direction: float, taken: Sequence[float]) -> float:
        others = [*angles, *taken]
        if not others:
            return math.pi
        return min(abs((direction - a + math.pi) % (2 * math.pi) - math.pi) for a in others)

    chosen: list[float] = []
    for _ in range(3):
        best = max(
            (d for d in _DIRECTIONS if d not in chosen),
            key=lambda d: round(gap(d, chosen), 3),  # max keeps the first of equals
        )
        chosen.append(best)
    return chosen


def _place(
    x: float,
    y: float,
    direction: float,
    width: float,
    height: float,
    reach_x: float,
    reach_y: float,
) -> tuple[float, float]:
    """The top-left corner of a ``width`` × ``height`` box set off from (x, y) that way, at
    ``reach_x`` sideways and ``reach_y`` up or down (a location's half size and a gap)."""
    dx, dy = math.cos(direction), math.sin(direction)
    ax, ay = x + reach_x * dx, y + reach_y * dy
    left = ax if dx > 0.3 else ax - width if dx < -0.3 else ax - width / 2
    top = ay if dy > 0.3 else ay - height if dy < -0.3 else ay - height / 2
    return left, top


def _triangle(cx: float, cy: float, size: float = 8.0) -> str:
    points = ((cx, cy - size), (cx + size, cy + 0.75 * size), (cx - size, cy + 0.75 * size))
    return " ".join(f"{_n(px)},{_n(py)}" for px, py in points)


def _draw_edge(
    parent: ET.Element,
    edge: Edge,
    mission: Mission,
    at: Mapping[str, tuple[float, float]],
    styles: Mapping[tuple[str, ...], tuple[str, str | None]],
    humans: Sequence[str],
) -> None:
    (x1, y1), (x2, y2) = at[edge.a], at[edge.b]
    air, ground = mission.is_explored(edge, "air"), mission.is_explored(edge, "ground")
    classes = ["edge", "all-kinds" if len(edge.kinds) == len(mission.kinds) else "restricted"]
    if air and ground:
        classes.append("explored-both")
    classes += [c for c, on in (("explored-air", air), ("explored-ground", ground)) if on]
    if any(not mission.can_use(k, edge) for k in mission.human_kinds):
        classes.append("no-humans")
    if edge in mission.blocked_edges():
        classes.append("blocked")
    if humans:
        classes.append("route")
    attrs: dict[str, object] = {
        "class": " ".join(classes),
        "data-a": edge.a,
        "data-b": edge.b,
        "data-kinds": " ".join(edge.kinds),
    }
    if humans:
        attrs["data-route-of"] = " ".join(humans)
    group = _sub(parent, "g", attrs)
    line = {"x1": x1, "y1": y1, "x2": x2, "y2": y2}
    if humans:
        _sub(
            group,
            "line",
            {
                **line,
                "class": "route-segment",
                "stroke": ROUTE,
                "stroke-width": 13,
                "stroke-opacity": 0.55,
                "stroke-linecap": "round",
            },
        )
    colour, dash = styles[edge.kinds]
    base = {**line, "class": "track", "stroke": colour, "stroke-width": 3}
    if dash:
        base["stroke-dasharray"] = dash
    _sub(group, "line", base)
    length = math.hypot(x2 - x1, y2 - y1) or 1.0
    nx_, ny_ = -(y2 - y1) / length, (x2 - x1) / length
    for mode, on, offset, tint in (("air", air, 4.5, AIR), ("ground", ground, -4.5, GROUND)):
        if on:
            _sub(
                group,
                "line",
                x1=x1 + nx_ * offset,
                y1=y1 + ny_ * offset,
                x2=x2 + nx_ * offset,
                y2=y2 + ny_ * offset,
                class_=f"explored {mode}",
                stroke=tint,
                stroke_width=2.5,
            )
    mx, my = (x1 + x2) / 2 + nx_ * 11, (y1 + y2) / 2 + ny_ * 11 + 3
    _text(group, mx, my, _length_text(edge, mission), {"class": "length"})
    explored = [m for m, on in (("air", air), ("ground", ground)) if on]
    facts = [f"{edge}: {_length_text(edge, mission)}", _kinds_label(edge.kinds, mission)]
    if explored:
        facts.append(f"explored by {' and '.join(explored)}")
    if humans:
        facts.append(f"route of {', '.join(humans)}")
    _title(group, "; ".join(facts))


def _draw_legend(
    svg: ET.Element,
    mission: Mission,
    styles: Mapping[tuple[str, ...], tuple[str, str | None]],
    colors: Mapping[str, str],
    has_route: bool,
    left: float,
    top: float,
) -> None:
    legend = _sub(svg, "g", class_="legend")
    x, y = left + 30, top + 30

    def item(key: str, label: str) -> ET.Element:
        nonlocal y
        group = _sub(legend, "g", class_="legend-item", data_item=key)
        _text(group, x + 40, y + 4, label)
        y += 20
        return group

    _text(legend, x, y, "Map", {"class": "heading"})
    y += 20
    for kinds, (colour, dash) in styles.items():
        group = item("edge:" + " ".join(kinds), f"edge: {_kinds_label(kinds, mission)}")
        attrs: dict[str, object] = {
            "x1": x,
            "y1": y - 20,
            "x2": x + 30,
            "y2": y - 20,
            "stroke": colour,
            "stroke-width": 3,
        }
        if dash:
            attrs["stroke-dasharray"] = dash
        _sub(group, "line", attrs)
    for mode, tint in (("air", AIR), ("ground", GROUND)):
        group = item(f"explored:{mode}", f"explored by {mode}")
        _sub(group, "line", x1=x, y1=y - 20, x2=x + 30, y2=y - 20, stroke=tint, stroke_width=2.5)
    if has_route:
        group = item("route", "humans' route (plan)")
        _sub(
            group,
            "line",
            x1=x,
            y1=y - 20,
            x2=x + 30,
            y2=y - 20,
            stroke=ROUTE,
            stroke_width=11,
            stroke_opacity=0.55,
            stroke_linecap="round",
        )
    for secured, colour, label in (
        (False, DANGER, "obstacle, not secured"),
        (True, SAFE, "obstacle, secured"),
    ):
        group = item("obstacle:" + ("secured" if secured else "unsecured"), label)
        _sub(group, "polygon", points=_triangle(x + 15, y - 19), fill=colour)
    group = item("objective", "objective")
    _sub(
        group,
        "circle",
        cx=x + 15,
        cy=y - 20,
        r=8.0,
        fill="none",
        stroke=GOAL,
        stroke_width=2.5,
        stroke_dasharray="4 2",
    )
    y += 6
    _text(legend, x, y, "Vehicles", {"class": "heading"})
    y += 20
    for kind in mission.kinds:
        group = item(f"kind:{kind.name}", f"{kind.name} ({_kind_summary(kind)})")
        _sub(
            group, "rect", x=x + 3, y=y - 27.5, width=24, height=15, rx=7.5, fill=colors[kind.name]
        )


def _kind_summary(kind: Kind) -> str:
    """``walk``, ``fly, explores by air``…"""
    if kind.explores:
        return f"{kind.move}, explores by {' and '.join(kind.explores)}"
    return kind.move if not kind.robot else f"{kind.move}, robot"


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
    return _n(value) + " min"


def _draw_timelines(
    svg: ET.Element, mission: Mission, plan: ReportPlan, top: float, width: float
) -> float:
    """One row per vehicle, the time axis and the makespan; returns the height used."""
    area = _sub(svg, "g", class_="timelines", data_makespan=plan.makespan)
    verdict = f" ({plan.optimality or plan.status})" if plan.optimality or plan.status else ""
    _text(area, 16, top + 20, "Plan", {"class": "title"})
    _text(area, 64, top + 20, f"makespan {_minutes(plan.makespan)}{verdict}", {"class": "subtitle"})
    left, right = TIMELINE_LABEL, width - 24
    span = plan.end if plan.end > 0 else 1.0
    scale = (right - left) / span
    rows_top = top + 36
    vehicles = [v.name for v in mission.vehicles]
    rows_bottom = rows_top + ROW * len(vehicles)
    axis = _sub(area, "g", class_="axis")
    step = _tick_step(span, right - left)
    tick = 0.0
    while tick <= span + 1e-9:
        x = left + tick * scale
        _sub(axis, "line", x1=x, y1=rows_top, x2=x, y2=rows_bottom)
        _text(axis, x, rows_bottom + 14, _n(tick))
        tick += step
    _text(axis, (left + right) / 2, rows_bottom + 30, "minutes from the start of the plan")
    legend_x = left
    for key in ("humans", "move", "air", "ground", "secure", "action"):
        label = {
            "humans": "humans walk",
            "move": "robot moves",
            "air": "explore (air)",
            "ground": "explore (ground)",
            "secure": "secure",
            "action": "other",
        }[key]
        fill, stroke = BAR_STYLE[key]
        item = _sub(area, "g", class_="legend-item", data_item=f"bar:{key}")
        ly = rows_bottom + 44
        _sub(item, "rect", x=legend_x, y=ly, width=14, height=11, fill=fill, stroke=stroke)
        _text(item, legend_x + 18, ly + 9.5, label, {"font-size": "10px"})
        legend_x += text_width(label, 10) + 34
    for row, vehicle in enumerate(vehicles):
        y = rows_top + ROW * row
        group = _sub(area, "g", class_="timeline", data_vehicle=vehicle)
        if row % 2 == 0:
            _sub(group, "rect", x=8, y=y, width=width - 16, height=ROW, fill="#f8f9fa")
        _text(group, 16, y + ROW / 2 + 4, vehicle, {"class": "name"})
        bars = plan.timelines.get(vehicle, ())
        if not bars:
            _text(group, left + 6, y + ROW / 2 + 4, "(nothing to do)", {"class": "idle"})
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
            item = _sub(group, "g", attrs)
            _sub(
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
                _text(item, x0 + 4, by + 15, label)
            _title(item, f"{_n(bar.start)}–{_n(bar.end)} min: {bar.text}")
    mark = _sub(area, "g", class_="makespan", data_minutes=plan.makespan)
    mx = left + plan.makespan * scale
    _sub(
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
    _text(
        mark,
        mx + (-4 if anchor == "end" else 4),
        rows_top - 6,
        _minutes(plan.makespan),
        {"text-anchor": anchor},
    )
    return rows_bottom + 64 - top


def report_element(mission: Mission, plan: ReportPlan | None = None) -> ET.Element:
    """The whole picture as an ``<svg>`` element: a title, the map, then the timelines."""
    svg = ET.Element(
        "svg", {"xmlns": SVG_NS, "class": "hanml-report", "data-mission": mission.name}
    )
    _sub(svg, "title").text = f"{mission.name}: map" + (" and plan" if plan else "")
    _sub(svg, "style").text = "\n" + CSS + "\n"
    _sub(svg, "rect", x=0, y=0, width="100%", height="100%", fill="#ffffff")
    _text(svg, 16, 26, mission.name, {"class": "title"})
    facts = f"{len(mission.locations)} locations, {len(mission.edges)} edges, "
    facts += f"{len(mission.vehicles)} vehicles, {len(mission.obstacles)} known obstacles"
    _text(svg, 16, 44, facts, {"class": "subtitle"})
    map_w, map_h = _draw_map(svg, mission, plan, 48)
    width = max(map_w, MIN_WIDTH)
    height = 48 + map_h
    if plan is not None:
        height += _draw_timelines(svg, mission, plan, height, width)
    height += 8
    svg.set("width", _n(width))
    svg.set("height", _n(height))
    svg.set("viewBox", f"0 0 {_n(width)} {_n(height)}")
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


def _clock(minutes: float) -> str:
    total = round(minutes * 60)
    hours, rest = divmod(total, 3600)
    mins, secs = divmod(rest, 60)
    return f"{hours}:{mins:02d}:{secs:02d}" if hours else f"{mins:02d}:{secs:02d}"


def _rows(mission: Mission, plan: ReportPlan) -> Iterator[str]:
    for vehicle in mission.vehicles:
        for bar in plan.timelines.get(vehicle.name, ()):
            span = f"{_clock(bar.start)}–{_clock(bar.end)}"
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
            f'<p class="makespan">makespan {_clock(plan.makespan)}'
            + (f" ({verdict})" if verdict else "")
            + "</p>",
            "<table>",
            "<tr><th>vehicle</th><th>time</th><th>step</th></tr>",
            *_rows(mission, plan),
            "</table>",
        ]
    parts += ["</body>", "</html>"]
    return "\n".join(parts) + "\n"


REPORT_FORMATS = {".html": report_html, ".htm": report_html, ".svg": report_svg}
