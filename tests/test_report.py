"""Reports (`hanml show`): the SVG map and timelines, the HTML page, its errors, and a real
browser (headless Chromium) loading it."""

from __future__ import annotations

import dataclasses
import itertools
import json
import os
import shutil
import struct
import subprocess
import xml.etree.ElementTree as ET
import zlib
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from tests.conftest import ROOT, missing
from toolchain import pipeline, present
from toolchain.cli import app
from toolchain.diagnostics import HanmlError, render_all
from toolchain.document import json_positions
from toolchain.mission import Mission, load_mission, to_toml
from toolchain.report import (
    SVG_NS,
    Bar,
    bar_labels,
    fit_label,
    human_routes,
    layout,
    plan_from_doc,
    read_plan,
    report_html,
    report_svg,
)

STEPS = {n: ROOT / "problems" / "cohoma" / f"step{n}.toml" for n in (1, 2, 3)}
NS = {"s": SVG_NS}
runner = CliRunner()


@pytest.fixture(scope="module")
def step1_plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Step 1 planned by the default model (the route model), saved as `plan --json`."""
    job = pipeline.plan([STEPS[1]], mode="optimal")
    path = tmp_path_factory.mktemp("plan") / "step1.json"
    path.write_text(present.json_text(job.operator, job.plan), encoding="utf-8")
    return path


def _svg(text: str) -> ET.Element:
    return ET.fromstring(text.split("\n", 1)[1] if text.startswith("<?xml") else text)


def _groups(root: ET.Element, css: str) -> list[ET.Element]:
    return [g for g in root.iter(f"{{{SVG_NS}}}g") if css in g.get("class", "").split()]


def _edge_key(group: ET.Element) -> frozenset[str]:
    return frozenset((group.get("data-a", ""), group.get("data-b", "")))


def _route_edges(doc: dict[str, Any], mission: Mission) -> set[frozenset[str]]:
    humans = {v.name for v in mission.humans}
    edges = set()
    for vehicle in doc["vehicles"]:
        if vehicle["name"] in humans:
            for step in vehicle["steps"]:
                if step["kind"] == "move":
                    edges |= {frozenset(p) for p in itertools.pairwise(step["route"])}
    return edges


# ------------------------------------------------------------------------ the SVG


@pytest.mark.aries
def test_step1_with_its_plan_draws_map_timelines_and_route(step1_plan: Path) -> None:
    mission = load_mission(STEPS[1])
    doc = json.loads(step1_plan.read_text(encoding="utf-8"))
    root = _svg(report_svg(mission, read_plan(step1_plan, mission)))
    assert root.tag == f"{{{SVG_NS}}}svg"
    drawn = [g.get("data-name") for g in _groups(root, "location")]
    assert drawn == [loc.name for loc in mission.locations]
    timelines = {g.get("data-vehicle"): g for g in _groups(root, "timeline")}
    assert list(timelines) == [v.name for v in mission.vehicles]
    for vehicle in doc["vehicles"]:
        bars = _groups(timelines[vehicle["name"]], "bar")
        assert [(float(b.get("data-start", "")), float(b.get("data-end", ""))) for b in bars] == [
            (s["start"], s["end"]) for s in vehicle["steps"]
        ]
        titles = [b.findtext("s:title", namespaces=NS) or "" for b in bars]
        assert all(t.endswith(s["text"]) for t, s in zip(titles, vehicle["steps"], strict=True))
    expected = _route_edges(doc, mission)
    assert expected, "the humans walk in every plan of step 1"
    on_route = {_edge_key(g) for g in _groups(root, "route")}
    assert on_route == expected
    for group in _groups(root, "route"):
        assert group.get("data-route-of") == "H"
        assert group.find("s:line[@class='route-segment']", NS) is not None
    (mark,) = _groups(root, "makespan")
    assert float(mark.get("data-minutes", "")) == doc["makespan"]
    legend = {g.get("data-item") for g in _groups(root, "legend-item")}
    assert {"route", "bar:humans", "bar:air", "bar:ground"} <= legend


@pytest.mark.parametrize("step", [1, 2, 3])
def test_reference_missions_without_a_plan(step: int) -> None:
    mission = load_mission(STEPS[step])
    root = _svg(report_svg(mission))
    assert [g.get("data-name") for g in _groups(root, "location")] == [
        loc.name for loc in mission.locations
    ]
    assert not _groups(root, "timeline") and not _groups(root, "route")
    edges = {_edge_key(g): g for g in _groups(root, "edge")}
    assert set(edges) == {frozenset(e.ends) for e in mission.edges}
    for edge in mission.edges:
        classes = set(edges[frozenset(edge.ends)].get("class", "").split())
        air, ground = mission.is_explored(edge, "air"), mission.is_explored(edge, "ground")
        assert ("explored-air" in classes) == air
        assert ("explored-ground" in classes) == ground
        assert ("explored-both" in classes) == (air and ground)
        assert ("restricted" in classes) == (len(edge.kinds) < len(mission.kinds))
        assert ("blocked" in classes) == (edge in mission.blocked_edges())
    cliff = edges[frozenset(("L12", "L13"))]
    assert cliff.get("data-kinds") == "UAV" and "no-humans" in cliff.get("class", "")
    legend = {g.get("data-item") for g in _groups(root, "legend-item")}
    assert {"edge:UAV", "edge:Humans UAV UGV", "explored:air", "explored:ground"} <= legend
    assert {(g.get("data-name"), g.get("data-at")) for g in _groups(root, "vehicle")} == {
        (v.name, v.at) for v in mission.vehicles
    }
    assert {(g.get("data-name"), g.get("data-secured")) for g in _groups(root, "obstacle")} == {
        (o.name, "true" if o.secured else "false") for o in mission.obstacles
    }
    assert [(g.get("data-vehicle"), g.get("data-at")) for g in _groups(root, "objective")] == [
        ("H", "L8")
    ]


def test_secured_obstacles_are_drawn_apart(tmp_path: Path) -> None:
    base = load_mission(STEPS[3])
    first, second = base.obstacles
    mission = dataclasses.replace(
        base, obstacles=(dataclasses.replace(first, secured=True), second)
    )
    root = _svg(report_svg(mission))
    classes = {g.get("data-name"): g.get("class") for g in _groups(root, "obstacle")}
    assert classes == {first.name: "obstacle secured", second.name: "obstacle unsecured"}


def _strip_coordinates(mission: Mission, keep: int = 0) -> Mission:
    locations = tuple(
        loc if i < keep else dataclasses.replace(loc, x=None, y=None)
        for i, loc in enumerate(mission.locations)
    )
    return dataclasses.replace(mission, locations=locations)


def test_locations_without_coordinates_get_a_seeded_spring_layout(tmp_path: Path) -> None:
    path = tmp_path / "nocoords.toml"
    path.write_text(to_toml(_strip_coordinates(load_mission(STEPS[2]))), encoding="utf-8")
    mission = load_mission(path)
    assert all(loc.x is None for loc in mission.locations)
    text = report_svg(mission)
    assert text == report_svg(load_mission(path)), "the same mission is drawn alike"
    root = _svg(text)
    width, height = float(root.get("width", "")), float(root.get("height", ""))
    centres = set()
    for group in _groups(root, "location"):
        marker = group.find("s:rect", NS)
        assert marker is not None
        x = float(marker.get("x", "")) + float(marker.get("width", "")) / 2
        y = float(marker.get("y", "")) + 14
        assert 0 < x < width and 0 < y < height
        centres.add((round(x), round(y)))
    assert len(centres) == len(mission.locations)


def test_locations_with_coordinates_keep_them() -> None:
    mission = _strip_coordinates(load_mission(STEPS[1]), keep=5)
    placed = layout(mission)
    for loc in mission.locations[:5]:
        assert placed[loc.name] == (loc.x, loc.y)
    assert len(set(placed.values())) == len(mission.locations)


def test_a_vehicle_without_steps_gets_an_empty_timeline() -> None:
    mission = load_mission(STEPS[1])
    doc = {"vehicles": [{"name": "H", "steps": [_walk(0, 12, ["L1", "L5"])]}]}
    root = _svg(report_svg(mission, plan_from_doc(doc, mission)))
    timelines = {g.get("data-vehicle"): g for g in _groups(root, "timeline")}
    assert list(timelines) == ["H", "uav1", "ugv1"]
    assert timelines["uav1"].find("s:text[@class='idle']", NS) is not None
    assert len(_groups(timelines["H"], "bar")) == 1
    assert float(_groups(root, "makespan")[0].get("data-minutes", "")) == 12


def _walk(start: float, end: float, route: list[str], who: str = "H") -> dict[str, Any]:
    via = f" via {', '.join(route[1:-1])}" if len(route) > 2 else ""
    return {
        "start": start,
        "end": end,
        "kind": "move",
        "text": f"{who} → {route[-1]}{via}",
        "target": route[-1],
        "route": route,
    }


def test_human_routes_join_consecutive_moves() -> None:
    mission = load_mission(STEPS[1])
    doc = {
        "vehicles": [
            {"name": "H", "steps": [_walk(4, 16, ["L1", "L5"]), _walk(16, 28, ["L5", "L8"])]}
        ]
    }
    assert human_routes(mission, plan_from_doc(doc, mission)) == {"H": ("L1", "L5", "L8")}
    assert human_routes(mission, None) == {}


def test_bar_labels_shrink_to_fit() -> None:
    bar = Bar(4, 7, "explore", "uav1 explores L1–L2 (air)", "L2", ("L1", "L2"), "air")
    assert bar_labels(bar, "uav1") == ["explores L1–L2 (air)", "L1–L2"]
    assert fit_label(bar_labels(bar, "uav1"), 400) == "explores L1–L2 (air)"
    assert fit_label(bar_labels(bar, "uav1"), 50) == "L1–L2"
    cut = fit_label(["a long label that never fits"], 40)
    assert cut.endswith("…") and len(cut) < 10
    assert fit_label(["wide"], 5) == ""


def test_text_is_escaped(tmp_path: Path) -> None:
    mission = dataclasses.replace(load_mission(STEPS[1]), name='step <1> & "more"')
    step = {**_walk(0, 12, ["L1", "L5"]), "text": "H → L5 <script>alert('x')</script> & co"}
    plan = plan_from_doc({"vehicles": [{"name": "H", "steps": [step]}]}, mission)
    svg = report_svg(mission, plan)
    root = _svg(svg)
    assert root.get("data-mission") == mission.name
    titles = [t.text for t in root.iter(f"{{{SVG_NS}}}title")]
    assert any(t and t.endswith(step["text"]) for t in titles)
    page = report_html(mission, plan)
    assert "<script" not in svg and "<script" not in page
    assert "&lt;script&gt;" in page


@pytest.mark.aries
def test_html_is_self_contained(step1_plan: Path) -> None:
    mission = load_mission(STEPS[1])
    page = report_html(mission, read_plan(step1_plan, mission))
    assert page.startswith("<!DOCTYPE html>")
    assert 'http-equiv="Content-Security-Policy" content="default-src \'none\'' in page
    lowered = page.lower()
    for remote in ("<script", "<link", "<img", "@import", "url(", "@font-face", "<iframe"):
        assert remote not in lowered, remote
    assert lowered.replace(SVG_NS, "").count("http") == 1  # the http-equiv only
    svg = page[page.index("<svg") : page.index("</svg>") + len("</svg>")]
    root = ET.fromstring(svg)
    assert len(_groups(root, "timeline")) == len(mission.vehicles)
    assert page.count('<tr class="step"') == sum(
        len(v["steps"]) for v in json.loads(step1_plan.read_text(encoding="utf-8"))["vehicles"]
    )


# --------------------------------------------------------------- show and its errors


def test_show_writes_svg_and_html_and_refuses_to_overwrite(tmp_path: Path) -> None:
    svg, page = tmp_path / "r.svg", tmp_path / "out" / "r.html"
    assert pipeline.show(STEPS[2], None, svg) == svg
    ET.parse(svg)
    pipeline.show(STEPS[2], None, page)
    assert page.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    svg.write_text("hand-made", encoding="utf-8")
    with pytest.raises(HanmlError, match="exists; not overwritten") as caught:
        pipeline.show(STEPS[2], None, svg)
    assert "--force" in render_all(caught.value.diagnostics)
    assert svg.read_text(encoding="utf-8") == "hand-made"
    pipeline.show(STEPS[3], None, svg, force=True)
    assert 'data-mission="cohoma-step3"' in svg.read_text(encoding="utf-8")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "r.svg"]  # no temporary left


def test_show_never_overwrites_an_input(tmp_path: Path) -> None:
    mission = tmp_path / "m.svg"
    mission.write_text(STEPS[1].read_text(encoding="utf-8"), encoding="utf-8")
    with pytest.raises(HanmlError, match="is an input"):
        pipeline.show(mission, None, mission, force=True)
    assert mission.read_text(encoding="utf-8") == STEPS[1].read_text(encoding="utf-8")


@pytest.mark.parametrize(
    ("out", "message"),
    [("r.png", "unknown report format '.png'"), ("sub.svg/", "is a directory")],
)
def test_show_checks_the_output(tmp_path: Path, out: str, message: str) -> None:
    target = tmp_path / out
    if out.endswith("/"):
        target.mkdir()
    with pytest.raises(HanmlError, match=message):
        pipeline.show(STEPS[1], None, target, force=True)


PLAN_ERRORS = [
    ('{"vehicles": [\n', "2:1", "invalid JSON: Expecting value"),
    ("[1, 2]", "1:1", "the document: expected a JSON object"),
    ('{"makespan": 3}', "1:1", "the document: missing key 'vehicles'"),
    ('{"schema": 2, "vehicles": []}', "1:12", "schema: unsupported plan schema 2"),
    (
        '{"vehicles": [{"name": "uav9", "steps": []}]}',
        "1:24",
        "vehicles[0].name: unknown vehicle 'uav9' (known: H, uav1, ugv1)",
    ),
    (
        '{"vehicles": [{"name": "H", "steps": [\n'
        '{"start": 0, "end": 4, "kind": "move", "text": "H → L14", "route": ["L1", "L14"]}]}]}',
        "2:75",
        "vehicles[0].steps[0].route[1]: unknown location 'L14' (known: L1…L13)",
    ),
    (
        '{"vehicles": [{"name": "H", "steps": [\n'
        '{"start": 0, "end": 4, "kind": "move", "text": "H → L8", "route": ["L1", "L8"]}]}]}',
        "2:74",
        "vehicles[0].steps[0].route[1]: no edge between 'L1' and 'L8' in the mission",
    ),
    (
        '{"vehicles": [{"name": "uav1", "steps": [\n'
        '{"start": 0, "end": 15, "kind": "secure", "text": "x", "obstacle": "o7"}]}]}',
        "2:68",
        "vehicles[0].steps[0].obstacle: unknown obstacle 'o7' (none defined)",
    ),
    (
        '{"vehicles": [{"name": "H", "steps": [{"start": 5, "end": 4, "kind": "move", '
        '"text": "x"}]}]}',
        "1:59",
        "vehicles[0].steps[0].end: a step must end after it starts (5 to 4)",
    ),
    (
        '{"vehicles": [{"name": "H", "steps": [{"start": "soon", "end": 4}]}]}',
        "1:49",
        'vehicles[0].steps[0].start: expected a number, got "soon"',
    ),
    (
        '{"vehicles": [{"name": "H", "steps": [{"end": 4, "kind": "fly", "text": "x"}]}]}',
        "1:39",
        "vehicles[0].steps[0]: missing key 'start'",
    ),
    (
        '{"vehicles": [{"name": "H", "steps": []}, {"name": "H", "steps": []}]}',
        "1:52",
        "vehicles[1].name: vehicle 'H' has two timelines",
    ),
]


@pytest.mark.parametrize(("text", "where", "message"), PLAN_ERRORS)
def test_bad_plans_are_positioned_errors(
    tmp_path: Path, text: str, where: str, message: str
) -> None:
    plan = tmp_path / "plan.json"
    plan.write_text(text, encoding="utf-8")
    with pytest.raises(HanmlError) as caught:
        pipeline.show(STEPS[1], plan, tmp_path / "r.html")
    shown = render_all(caught.value.diagnostics)
    assert f"{plan}:{where}: error: {message}" in shown, shown
    assert not (tmp_path / "r.html").exists()


@pytest.mark.aries
def test_a_plan_for_another_mission_is_refused_briefly(step1_plan: Path, tmp_path: Path) -> None:
    flood = ROOT / "problems" / "flood" / "flood.toml"
    with pytest.raises(HanmlError) as caught:
        pipeline.show(flood, step1_plan, tmp_path / "r.html")
    errors = caught.value.diagnostics
    assert len(errors) == 10 and "more problems" in (errors[-1].hint or "")
    assert all(d.span is not None and d.span.file == str(step1_plan) for d in errors)


def test_json_positions_give_every_value() -> None:
    text = '{"a": [1, {"b": "x\\"y"}], "c" : null}'
    positions = json_positions(text)
    assert {k: text[s:e] for k, (s, e) in positions.items()} == {
        (): text,
        ("a",): '[1, {"b": "x\\"y"}]',
        ("a", 0): "1",
        ("a", 1): '{"b": "x\\"y"}',
        ("a", 1, "b"): '"x\\"y"',
        ("c",): "null",
    }


@pytest.mark.aries
def test_cli_show(step1_plan: Path, tmp_path: Path) -> None:
    out = tmp_path / "r.html"
    result = runner.invoke(app, ["show", str(STEPS[1]), str(step1_plan), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert f"wrote {out}" in result.output and out.exists()
    again = runner.invoke(app, ["show", str(STEPS[1]), str(step1_plan), "-o", str(out)])
    assert again.exit_code == 1 and "exists; not overwritten" in again.output
    missing = runner.invoke(app, ["show", str(STEPS[1]), str(tmp_path / "no.json"), "-o", "x.svg"])
    assert missing.exit_code == 1
    assert "cannot read" in missing.output and "Traceback" not in missing.output
    no_mission = runner.invoke(app, ["show", str(tmp_path / "no.toml"), "-o", str(out)])
    assert no_mission.exit_code == 1, no_mission.output


# -------------------------------------------------------------------- in a browser

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
    "--virtual-time-budget=3000",
]


def _chromium() -> str:
    found = shutil.which("chromium")
    if found is None and os.access("/usr/bin/chromium", os.X_OK):
        found = "/usr/bin/chromium"
    if found is None:
        missing("no chromium here: install Debian's package 'chromium' (.ci/run does)")
    return found


def _run_chromium(browser: str, profile: Path, *args: str) -> subprocess.CompletedProcess[str]:
    proc = subprocess.run(
        [browser, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc


class _Elements(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.found: list[tuple[str, dict[str, str | None]]] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.found.append((tag, dict(attrs)))

    def classed(self, css: str) -> list[dict[str, str | None]]:
        return [a for _, a in self.found if css in (a.get("class") or "").split()]


def _png_pixels(data: bytes) -> tuple[int, int, list[bytes]]:
    """Width, height and the rows of an 8-bit RGB(A) PNG, unfiltered (no imaging library)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, header = 8, b"", b""
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + length]
        header = body if kind == b"IHDR" else header
        idat += body if kind == b"IDAT" else b""
        pos += 12 + length
    width, height, depth, colour = struct.unpack(">IIBB", header[:10])
    assert depth == 8 and colour in (2, 6), (depth, colour)
    size = 3 if colour == 2 else 4
    raw, stride = zlib.decompress(idat), width * size
    rows: list[bytes] = []
    previous = bytearray(stride)
    for y in range(height):
        kind = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1 : (y + 1) * (stride + 1)])
        for i in range(stride):
            left = line[i - size] if i >= size else 0
            up, corner = previous[i], previous[i - size] if i >= size else 0
            if kind == 1:
                line[i] = (line[i] + left) & 255
            elif kind == 2:
                line[i] = (line[i] + up) & 255
            elif kind == 3:
                line[i] = (line[i] + (left + up) // 2) & 255
            elif kind == 4:
                p = left + up - corner
                pa, pb, pc = abs(p - left), abs(p - up), abs(p - corner)
                pred = left if pa <= pb and pa <= pc else up if pb <= pc else corner
                line[i] = (line[i] + pred) & 255
        rows.append(bytes(line[j] for k in range(0, stride, size) for j in range(k, k + 3)))
        previous = line
    return width, height, rows


@pytest.mark.aries
def test_report_in_headless_chromium(step1_plan: Path, tmp_path: Path) -> None:
    browser = _chromium()
    mission = load_mission(STEPS[1])
    page = tmp_path / "report.html"
    pipeline.show(STEPS[1], step1_plan, page)
    url = page.resolve().as_uri()

    dom = _Elements()
    dom.feed(_run_chromium(browser, tmp_path / "profile1", "--dump-dom", url).stdout)
    assert [a.get("data-name") for a in dom.classed("location")] == [
        loc.name for loc in mission.locations
    ]
    assert [a.get("data-vehicle") for a in dom.classed("timeline")] == [
        v.name for v in mission.vehicles
    ]
    assert dom.classed("route") and dom.classed("makespan")

    svg = _svg(page.read_text(encoding="utf-8").split("<body>\n", 1)[1].split("\n<h2>")[0])
    width, height = int(float(svg.get("width", ""))) + 40, int(float(svg.get("height", ""))) + 40
    shot = tmp_path / "report.png"
    _run_chromium(
        browser,
        tmp_path / "profile2",
        f"--window-size={width},{height}",
        f"--screenshot={shot}",
        url,
    )
    w, h, rows = _png_pixels(shot.read_bytes())
    assert (w, h) == (width, height)
    pixels = [row[i : i + 3] for row in rows for i in range(0, len(row), 3)]
    humans_bar = bytes.fromhex("ffd8a8")  # the fill of the humans' bars: the timeline is drawn
    marker_ink = bytes.fromhex("212529")  # the locations' outline and names: the map is drawn
    assert pixels.count(humans_bar) > 500
    assert pixels.count(marker_ink) > 500
