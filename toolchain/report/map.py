"""The report's map: locations at their coordinates, then one layer each for the edges, the
objective, the locations, the obstacles and the vehicles, and the legend."""

from __future__ import annotations

import itertools
import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from toolchain.mission import Mission
from toolchain.mission.model import Edge, Kind
from toolchain.report.plan import ReportPlan
from toolchain.report.svg import (
    AIR,
    DANGER,
    GOAL,
    GROUND,
    HUMANS,
    KIND_PALETTE,
    LEGEND_WIDTH,
    MAP_MAX_HEIGHT,
    MAP_MAX_WIDTH,
    MAP_PAD,
    PALETTE,
    ROUTE,
    SAFE,
    num,
    put_text,
    put_title,
    sub,
    text_width,
)

LAYOUT_SEED = 7  # spring_layout's seed when locations have no coordinates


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


@dataclass
class _Canvas:
    """The map being drawn: each location's point and half width, the free directions around
    it, and the boxes its labels took (to keep the map in its frame)."""

    mission: Mission
    at: dict[str, tuple[float, float]]
    half: dict[str, float]
    free: dict[str, list[float]]
    boxes: list[tuple[float, float, float, float]] = field(default_factory=list)
    """left, top, width, height"""


def draw_map(
    svg: ET.Element, mission: Mission, plan: ReportPlan | None, top: float
) -> tuple[float, float]:
    """The map and its legend, layer after layer; returns (width, height) of the area used."""
    coords = layout(mission)
    frame = _frame(list(coords.values()), top)
    at = {name: frame(p) for name, p in coords.items()}
    colors = _kind_colors(mission)
    styles = _edge_styles(mission)
    routes = human_routes(mission, plan)
    world = sub(svg, "g", class_="map")
    _edges_layer(sub(world, "g", class_="edges"), mission, at, styles, routes)
    canvas = _Canvas(
        mission,
        at,
        {loc.name: max(28.0, text_width(loc.name, 11) + 10) / 2 for loc in mission.locations},
        {name: _free_directions(name, mission, at) for name in at},
    )
    places = sub(world, "g", class_="locations")  # under the objective's rings
    _objective_layer(world, canvas)
    _locations_layer(places, canvas)
    _obstacles_layer(sub(world, "g", class_="obstacles"), canvas)
    _vehicles_layer(sub(world, "g", class_="vehicles"), canvas, colors)

    # Labels set off from locations near the border may leave the frame: move the map in.
    boxes = canvas.boxes
    shift_x = max(0.0, 8 - min(b[0] for b in boxes))
    shift_y = max(0.0, top + 4 - min(b[1] for b in boxes))
    width = max(frame.width, max(b[0] + b[2] for b in boxes) + 8) + shift_x
    height = max(frame.height, max(b[1] + b[3] for b in boxes) + 8 - top) + shift_y
    if shift_x or shift_y:
        world.set("transform", f"translate({num(shift_x)},{num(shift_y)})")
    _draw_legend(svg, mission, styles, colors, bool(routes), width, top)
    return width + 20 + LEGEND_WIDTH, height


def _edges_layer(
    edges: ET.Element,
    mission: Mission,
    at: Mapping[str, tuple[float, float]],
    styles: Mapping[tuple[str, ...], tuple[str, str | None]],
    routes: Mapping[str, tuple[str, ...]],
) -> None:
    """Every edge, with the human groups whose route takes it."""
    on_route: dict[frozenset[str], list[str]] = {}
    for human, route in routes.items():
        for a, b in itertools.pairwise(route):
            on_route.setdefault(frozenset((a, b)), []).append(human)
    for edge in mission.edges:
        _draw_edge(edges, edge, mission, at, styles, on_route.get(frozenset(edge.ends), []))


def _objective_layer(world: ET.Element, canvas: _Canvas) -> None:
    """A dashed ring around each human group's destination, labelled once per location."""
    goals: dict[str, list[str]] = {}
    for goal in canvas.mission.objective:
        goals.setdefault(goal.at, []).append(goal.vehicle)
    for name, vehicles in goals.items():
        x, y = canvas.at[name]
        label = f"goal of {', '.join(vehicles)}"
        width = text_width(label, 10)
        left, top_ = _place(x, y, canvas.free[name][2], width, 12.0, canvas.half[name] + 7, 21.0)
        canvas.boxes.append((left, top_, width, 12.0))
        for who in vehicles:
            group = sub(world, "g", class_="objective", data_vehicle=who, data_at=name)
            sub(
                group,
                "rect",
                x=x - canvas.half[name] - 5,
                y=y - 19,
                width=2 * canvas.half[name] + 10,
                height=38.0,
                rx=19.0,
                fill="none",
                stroke=GOAL,
                stroke_width=3,
                stroke_dasharray="5 3",
            )
            if who == vehicles[0]:
                put_text(group, left + width / 2, top_ + 10, label)
            put_title(group, f"objective: {who} at {name}")


def _locations_layer(places: ET.Element, canvas: _Canvas) -> None:
    """Each location: a labelled marker at its point."""
    for loc in canvas.mission.locations:
        x, y = canvas.at[loc.name]
        group = sub(places, "g", class_="location", data_name=loc.name)
        width = 2 * canvas.half[loc.name]
        canvas.boxes.append((x - width / 2 - 5, y - 19, width + 10, 38.0))
        sub(
            group,
            "rect",
            x=x - width / 2,
            y=y - 14,
            width=width,
            height=28.0,
            rx=14.0,
            class_="marker",
        )
        put_text(group, x, y + 4, loc.name)
        where = f" ({num(loc.x)}, {num(loc.y)})" if loc.x is not None and loc.y is not None else ""
        put_title(group, f"{loc.name}{where}")


def _obstacles_layer(hazards: ET.Element, canvas: _Canvas) -> None:
    """The known obstacles beside their location: red when not secured, green when secured."""
    for name in canvas.at:
        here = [o for o in canvas.mission.obstacles if o.at == name]
        if not here:
            continue
        x, y = canvas.at[name]
        left, top_ = _place(
            x, y, canvas.free[name][1], 20.0 * len(here), 28.0, canvas.half[name] + 4, 18.0
        )
        canvas.boxes.append((left, top_, 20.0 * len(here), 28.0))
        for i, obstacle in enumerate(here):
            cx, cy = left + 10 + 20 * i, top_ + 9
            state = "secured" if obstacle.secured else "unsecured"
            group = sub(
                hazards,
                "g",
                class_=f"obstacle {state}",
                data_name=obstacle.name,
                data_type=obstacle.type,
                data_at=obstacle.at,
                data_secured=obstacle.secured,
            )
            colour = SAFE if obstacle.secured else DANGER
            sub(
                group,
                "polygon",
                points=triangle(cx, cy),
                fill=colour,
                stroke="#ffffff",
                stroke_width=1.5,
            )
            put_text(
                group,
                cx,
                cy + 4.5,
                "✓" if obstacle.secured else "!",
                {"text-anchor": "middle", "fill": "#ffffff", "font-size": "9px"},
            )
            put_text(group, cx, cy + 19, obstacle.name, {"text-anchor": "middle", "fill": colour})
            put_title(group, f"{obstacle.type} {obstacle.name} at {obstacle.at}, {state}")


def _vehicles_layer(fleet: ET.Element, canvas: _Canvas, colors: Mapping[str, str]) -> None:
    """Each vehicle as a badge in its kind's colour beside where it is."""
    for name in canvas.at:
        fleet_here = [v for v in canvas.mission.vehicles if v.at == name]
        if not fleet_here:
            continue
        x, y = canvas.at[name]
        widths = [text_width(v.name, 10) + 10 for v in fleet_here]
        size = (max(widths), 17.0 * len(fleet_here) - 2)
        left, top_ = _place(x, y, canvas.free[name][0], *size, canvas.half[name] + 4, 18.0)
        canvas.boxes.append((left, top_, *size))
        for i, (vehicle, width) in enumerate(zip(fleet_here, widths, strict=True)):
            bx, by = left, top_ + 17 * i
            group = sub(
                fleet,
                "g",
                class_="vehicle",
                data_name=vehicle.name,
                data_kind=vehicle.kind,
                data_at=vehicle.at,
            )
            sub(
                group,
                "rect",
                x=bx,
                y=by,
                width=width,
                height=15.0,
                rx=7.5,
                fill=colors[vehicle.kind],
            )
            put_text(group, bx + 5, by + 11, vehicle.name)
            put_title(group, f"{vehicle.name} ({vehicle.kind}) at {vehicle.at}")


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


def triangle(cx: float, cy: float, size: float = 8.0) -> str:
    points = ((cx, cy - size), (cx + size, cy + 0.75 * size), (cx - size, cy + 0.75 * size))
    return " ".join(f"{num(px)},{num(py)}" for px, py in points)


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
    group = sub(parent, "g", attrs)
    line = {"x1": x1, "y1": y1, "x2": x2, "y2": y2}
    if humans:
        sub(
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
    sub(group, "line", base)
    length = math.hypot(x2 - x1, y2 - y1) or 1.0
    nx_, ny_ = -(y2 - y1) / length, (x2 - x1) / length
    for mode, on, offset, tint in (("air", air, 4.5, AIR), ("ground", ground, -4.5, GROUND)):
        if on:
            sub(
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
    put_text(group, mx, my, _length_text(edge, mission), {"class": "length"})
    explored = [m for m, on in (("air", air), ("ground", ground)) if on]
    facts = [f"{edge}: {_length_text(edge, mission)}", _kinds_label(edge.kinds, mission)]
    if explored:
        facts.append(f"explored by {' and '.join(explored)}")
    if humans:
        facts.append(f"route of {', '.join(humans)}")
    put_title(group, "; ".join(facts))


def _draw_legend(
    svg: ET.Element,
    mission: Mission,
    styles: Mapping[tuple[str, ...], tuple[str, str | None]],
    colors: Mapping[str, str],
    has_route: bool,
    left: float,
    top: float,
) -> None:
    legend = sub(svg, "g", class_="legend")
    x, y = left + 30, top + 30

    def item(key: str, label: str) -> ET.Element:
        nonlocal y
        group = sub(legend, "g", class_="legend-item", data_item=key)
        put_text(group, x + 40, y + 4, label)
        y += 20
        return group

    put_text(legend, x, y, "Map", {"class": "heading"})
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
        sub(group, "line", attrs)
    for mode, tint in (("air", AIR), ("ground", GROUND)):
        group = item(f"explored:{mode}", f"explored by {mode}")
        sub(group, "line", x1=x, y1=y - 20, x2=x + 30, y2=y - 20, stroke=tint, stroke_width=2.5)
    if has_route:
        group = item("route", "humans' route (plan)")
        sub(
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
        sub(group, "polygon", points=triangle(x + 15, y - 19), fill=colour)
    group = item("objective", "objective")
    sub(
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
    put_text(legend, x, y, "Vehicles", {"class": "heading"})
    y += 20
    for kind in mission.kinds:
        group = item(f"kind:{kind.name}", f"{kind.name} ({_kind_summary(kind)})")
        sub(group, "rect", x=x + 3, y=y - 27.5, width=24, height=15, rx=7.5, fill=colors[kind.name])


def _kind_summary(kind: Kind) -> str:
    """``walk``, ``fly, explores by air``…"""
    if kind.explores:
        return f"{kind.move}, explores by {' and '.join(kind.explores)}"
    return kind.move if not kind.robot else f"{kind.move}, robot"
