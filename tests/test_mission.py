"""Tests for toolchain.mission: the reference missions, derived durations and graphs,
the TOML round trip, and one test per class of validation error."""

from __future__ import annotations

import dataclasses
from fractions import Fraction
from pathlib import Path

import pytest

from toolchain.mission import (
    Edge,
    Mission,
    MissionDiagnostic,
    MissionError,
    load_mission,
    parse_mission,
    to_toml,
)

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = sorted(
    p for p in (ROOT / "problems").glob("**/*.toml") if not p.name.startswith("events")
)
COHOMA = ROOT / "problems" / "cohoma"


@pytest.fixture(scope="module")
def step1() -> Mission:
    return load_mission(COHOMA / "step1.toml")


@pytest.fixture(scope="module")
def step2() -> Mission:
    return load_mission(COHOMA / "step2.toml")


@pytest.fixture(scope="module")
def step3() -> Mission:
    return load_mission(COHOMA / "step3.toml")


def pairs(edges: tuple[Edge, ...]) -> set[frozenset[str]]:
    return {frozenset(e.ends) for e in edges}


# --------------------------------------------------------------------------- every mission


def test_problems_found() -> None:
    names = {p.relative_to(ROOT / "problems").as_posix() for p in PROBLEMS}
    assert {"cohoma/step1.toml", "cohoma/step2.toml", "cohoma/step3.toml"} <= names
    assert any(n.startswith("flood/") for n in names)


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_mission_validates_and_round_trips(path: Path) -> None:
    mission = load_mission(path)
    assert mission.locations and mission.vehicles and mission.objective
    text = to_toml(mission)
    again = parse_mission(text, "again.toml")
    assert again == mission
    assert to_toml(again) == text


# --------------------------------------------------------------------------- the reference


def test_reference_contents(step1: Mission) -> None:
    assert [loc.name for loc in step1.locations] == [f"L{i}" for i in range(1, 14)]
    assert all(loc.x is not None and loc.y is not None for loc in step1.locations)
    assert step1.location("L1").x < step1.location("L8").x  # type: ignore[operator]
    assert len(step1.edges) == 17
    assert step1.units.length == 100 and step1.units.time == 1
    assert [(v.name, v.kind, v.at) for v in step1.vehicles] == [
        ("H", "Humans", "L1"),
        ("uav1", "UAV", "L1"),
        ("ugv1", "UGV", "L1"),
    ]
    assert [k.name for k in step1.robot_kinds] == ["UAV", "UGV"]
    assert [k.name for k in step1.human_kinds] == ["Humans"]
    assert [v.name for v in step1.robots] == ["uav1", "ugv1"]
    assert [v.name for v in step1.humans] == ["H"]
    assert step1.goal("H") == "L8" and step1.goal("uav1") is None
    assert step1.kind("UAV").air and not step1.kind("UAV").ground
    assert step1.kind("UGV").ground and not step1.kind("UGV").air
    assert [k.move for k in step1.kinds] == ["walk", "fly", "roll"]
    (trap,) = step1.obstacle_types
    assert (trap.name, trap.parent, trap.secured_by, trap.secure_duration, trap.on_site) == (
        "Trap",
        "Obstacle",
        ("UAV", "UGV"),
        15,
        True,
    )
    assert step1.obstacles == () and step1.explored_air == () and step1.explored_ground == ()


def test_reference_durations(step1: Mission) -> None:
    assert step1.duration("Humans", ("L1", "L5")) == 12
    assert step1.duration("Humans", ("L5", "L1")) == 12  # undirected
    assert step1.duration("UGV", step1.edge("L1", "L5")) == 4
    assert step1.duration("UAV", ("L12", "L13")) == 3
    assert step1.explore_duration("UAV", ("L12", "L13")) == 3
    assert step1.explore_duration("UGV", ("L9", "L8")) == 5
    cliff = step1.edge("L13", "L12")
    assert cliff.kinds == ("UAV",)
    assert not step1.can_use("UGV", cliff) and not step1.can_use("Humans", cliff)
    assert cliff not in step1.edges_for("UGV") and cliff in step1.edges_for("UAV")
    assert len(step1.edges_for("UGV")) == 16
    with pytest.raises(ValueError, match="UGV may not use edge L12–L13"):
        step1.duration("UGV", cliff)
    with pytest.raises(ValueError, match="Humans does not explore"):
        step1.explore_duration("Humans", ("L1", "L5"))
    with pytest.raises(KeyError, match="no edge between 'L1' and 'L8'"):
        step1.edge("L1", "L8")


def test_complete_graph(step1: Mission) -> None:
    ugv = step1.complete_graph("UGV")
    assert ugv[("L1", "L12")] == 10  # L1-L5-L10-L12
    assert ugv[("L12", "L1")] == 10
    assert ugv[("L13", "L12")] == 17  # not the cliff: L13-L9-L8-L11-L10-L12
    uav = step1.complete_graph("UAV")
    assert uav[("L13", "L12")] == 3
    assert uav[("L1", "L8")] == 8
    assert len(uav) == 13 * 12 and all(a != b for a, b in uav)
    humans = step1.complete_graph("Humans")
    assert humans[("L1", "L8")] == 24  # 8 units at 3 min each, via L5


def test_exact_durations() -> None:
    # 2.1 / 0.3 is 7.000000000000001 in floats: rounding that up would give 8
    text = MINI.replace("length = 2 }", "length = 2.1 }").replace("speed = 1\n", "speed = 0.3\n")
    mission = parse_mission(text)
    assert mission.edge("L1", "L2").length == Fraction(21, 10)
    assert mission.kind("UAV").speed == Fraction(3, 10)
    assert mission.duration("UAV", ("L1", "L2")) == 7
    assert mission.duration("Humans", ("L1", "L2")) == 7  # 2.1 units at 3 min: 6.3 → 7


def test_blocked_edges(step1: Mission, step2: Mission, step3: Mission) -> None:
    assert step1.blocked_edges() == ()
    assert pairs(step2.blocked_edges()) == {
        frozenset(p) for p in (("L1", "L5"), ("L5", "L8"), ("L5", "L10"))
    }
    assert pairs(step3.blocked_edges()) == pairs(step2.blocked_edges()) | {
        frozenset(p) for p in (("L1", "L2"), ("L2", "L7"), ("L2", "L6"))
    }
    secured = dataclasses.replace(
        step3, obstacles=tuple(dataclasses.replace(o, secured=True) for o in step3.obstacles)
    )
    assert secured.blocked_edges() == ()


def test_steps_build_on_each_other(step1: Mission, step2: Mission, step3: Mission) -> None:
    assert [(v.name, v.at) for v in step2.vehicles] == [("H", "L1"), ("uav1", "L5"), ("ugv1", "L5")]
    assert [(v.name, v.at) for v in step3.vehicles] == [("H", "L1"), ("uav1", "L2"), ("ugv1", "L2")]
    assert [(o.name, o.type, o.at, o.secured) for o in step2.obstacles] == [
        ("o1", "Trap", "L5", False)
    ]
    assert [(o.name, o.at) for o in step3.obstacles] == [("o1", "L5"), ("o2", "L2")]
    assert pairs(step2.explored_air) == pairs(step2.explored_ground) == {frozenset(("L1", "L5"))}
    assert (
        pairs(step3.explored_air)
        == pairs(step3.explored_ground)
        == {
            frozenset(("L1", "L5")),
            frozenset(("L1", "L2")),
        }
    )
    assert step2.is_explored(("L5", "L1"), "air") and not step2.is_explored(("L1", "L2"), "air")
    same = ("units", "locations", "kinds", "edges", "obstacle_types", "objective")
    for field in same:
        assert getattr(step1, field) == getattr(step2, field) == getattr(step3, field)


def test_flood_mission() -> None:
    flood = load_mission(ROOT / "problems" / "flood" / "flood.toml")
    assert len(flood.locations) >= 18
    assert len(flood.robots) == 4 and len(flood.humans) == 1
    assert {k.name: k.robot for k in flood.kinds} == {"Humans": False, "UAV": True, "UGV": True}
    types = {t.name: t for t in flood.obstacle_types}
    assert [t.name for t in flood.obstacle_types].index("Debris") < [
        t.name for t in flood.obstacle_types
    ].index("Landslide")
    assert types["Debris"].secured_by == ("UGV",) and types["Debris"].secure_duration == 20
    assert types["Landslide"].parent == "Debris"  # inherits secured_by and on_site
    assert types["Landslide"].secured_by == ("UGV",) and types["Landslide"].on_site
    assert types["Flooded"].secured_by == ("UAV",) and not types["Flooded"].on_site
    assert any(e.kinds == ("UAV",) for e in flood.edges)
    assert flood.units.length == 1
    assert flood.duration("Humans", ("school", "library")) == 5  # 250 m at 60 m/min
    assert flood.explore_duration("UGV", ("school", "market")) == 4  # 300 m at 80 m/min
    # the secured landslide at the ridge blocks nothing; the debris at the warehouse does
    blocked = flood.blocked_edges()
    assert not any(e.touches("ridge") for e in blocked)
    assert any(e.touches("warehouse") for e in blocked)


def test_to_toml_writes_fractions_and_units() -> None:
    mission = parse_mission(MINI.replace("speed = 1\n", 'speed = "2/3"\n'))
    text = to_toml(mission)
    assert 'speed = "2/3"' in text and "pace = 3" in text and 'length = "100 m"' in text
    assert parse_mission(text) == mission


# --------------------------------------------------------------------------- validation

MINI = """\
name = "mini"
units = { length = "100 m" }
locations = [
  { name = "L1" },
  { name = "L2" },
  { name = "L3" },
  { name = "L4" },
]
edges = [
  { between = ["L1", "L2"], length = 2 },
  { between = ["L2", "L3"], length = 3 },
  { between = ["L3", "L4"], length = 1, kinds = ["UAV"] },
  { between = ["L1", "L4"], length = 5 },
]
vehicles = [
  { name = "H", kind = "Humans", at = "L1" },
  { name = "uav1", kind = "UAV", at = "L1" },
]
obstacles = [{ name = "o1", type = "Trap", at = "L2" }]

[[kinds]]
name = "Humans"
move = "walk"
pace = 3

[[kinds]]
name = "UAV"
move = "fly"
speed = 1
explores = ["air"]

[[obstacle_types]]
name = "Trap"
secured_by = ["UAV"]
secure_duration = 15

[objective]
H = "L4"
"""


def edit(old: str, new: str) -> str:
    assert MINI.count(old) == 1, old
    return MINI.replace(old, new)


def errors(tmp_path: Path, text: str) -> list[MissionDiagnostic]:
    path = tmp_path / "mission.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(MissionError) as info:
        load_mission(path)
    for error in info.value.errors:
        assert error.file == str(path)
        assert str(error) in str(info.value)
    assert str(info.value).count("\n") == len(info.value.errors) - 1
    return info.value.errors


def position(text: str, needle: str) -> tuple[int, int]:
    """1-based line and column of the only occurrence of ``needle``."""
    assert text.count(needle) == 1, needle
    before = text[: text.index(needle)]
    return before.count("\n") + 1, len(before) - (before.rfind("\n") + 1) + 1


def only(found: list[MissionDiagnostic]) -> MissionDiagnostic:
    assert len(found) == 1, "\n".join(map(str, found))
    return found[0]


def test_mini_is_valid() -> None:
    mission = parse_mission(MINI)
    assert mission.name == "mini" and mission.goal("H") == "L4"
    assert mission.obstacles[0].secured is False


def test_unknown_location(tmp_path: Path) -> None:
    text = edit('["L1", "L4"]', '["L1", "L14"]')
    error = only(errors(tmp_path, text))
    assert error.key_path == "edges[3].between[1]"
    assert error.message == "unknown location 'L14' (known: L1…L4)"
    assert (error.line, error.column) == position(text, '"L14"')
    assert str(error) == (
        f"{tmp_path / 'mission.toml'}:{error.line}:{error.column}: error: "
        "edges[3].between[1]: unknown location 'L14' (known: L1…L4)"
    )


def test_unknown_vehicle_in_objective(tmp_path: Path) -> None:
    text = edit('H = "L4"', 'H = "L4"\nG = "L4"')
    error = only(errors(tmp_path, text))
    assert error.key_path == "objective.G"
    assert error.message == "unknown vehicle 'G' (known: H, uav1)"
    assert error.line == position(text, 'G = "L4"')[0]


def test_unknown_kind(tmp_path: Path) -> None:
    text = edit('kind = "UAV"', 'kind = "UAVs"')
    error = only(errors(tmp_path, text))
    assert (error.key_path, error.message) == (
        "vehicles[1].kind",
        "unknown kind 'UAVs' (known: Humans, UAV)",
    )
    assert (error.line, error.column) == position(text, '"UAVs"')


def test_unknown_kind_on_edge_and_in_secured_by(tmp_path: Path) -> None:
    text = edit('kinds = ["UAV"]', 'kinds = ["Boat"]').replace(
        'secured_by = ["UAV"]', 'secured_by = ["Humans"]'
    )
    found = errors(tmp_path, text)
    assert [(e.key_path, e.message) for e in found] == [
        ("edges[2].kinds[0]", "unknown kind 'Boat' (known: Humans, UAV)"),
        ("obstacle_types[0].secured_by[0]", "'Humans' is not a robot kind"),
    ]


def test_unknown_obstacle_type(tmp_path: Path) -> None:
    text = edit('type = "Trap"', 'type = "Mine"')
    error = only(errors(tmp_path, text))
    assert (error.key_path, error.message) == (
        "obstacles[0].type",
        "unknown obstacle type 'Mine' (known: Trap)",
    )
    assert (error.line, error.column) == position(text, '"Mine"')


def test_unknown_parent_and_cycle(tmp_path: Path) -> None:
    cycle = '\n[[obstacle_types]]\nname = "Pit"\nparent = "Hole"\n'
    cycle += '\n[[obstacle_types]]\nname = "Hole"\nparent = "Pit"\n'
    text = edit("secure_duration = 15\n", 'secure_duration = 15\nparent = "Hazard"\n' + cycle)
    found = errors(tmp_path, text)
    assert [(e.key_path, e.message) for e in found] == [
        ("obstacle_types[0].parent", "unknown obstacle type 'Hazard' (known: Trap, Pit, Hole)"),
        ("obstacle_types[1].parent", "obstacle types form a cycle: Pit → Hole → Pit"),
    ]
    assert found[1].line == position(text, 'parent = "Hole"')[0]


def test_duplicate_names(tmp_path: Path) -> None:
    text = edit('{ name = "L3" }', '{ name = "L2" }').replace('name = "uav1"', 'name = "H"')
    found = {e.key_path: e for e in errors(tmp_path, text)}
    first_l2 = position(text, '{ name = "L2" },\n  { name = "L2" }')[0]
    first_h = position(text, '"H", kind = "Humans"')[0]
    assert found["locations[2].name"].message == (
        f"duplicate name 'L2' (already used by locations[1], line {first_l2})"
    )
    assert found["locations[2].name"].line == first_l2 + 1
    assert found["vehicles[1].name"].message == (
        f"duplicate name 'H' (already used by vehicles[0], line {first_h})"
    )
    assert found["vehicles[1].name"].line == position(text, '"H", kind = "UAV"')[0]
    # references to the now missing L3 are reported too
    assert found["edges[1].between[1]"].message == "unknown location 'L3' (known: L1, L2, L4)"
    assert found["edges[2].between[0]"].message == "unknown location 'L3' (known: L1, L2, L4)"
    assert len(found) == 4


def test_duplicate_names_across_kinds_of_things(tmp_path: Path) -> None:
    text = edit('name = "o1"', 'name = "L1"').replace('name = "Trap"', 'name = "Robot"')
    found = errors(tmp_path, text)
    messages = [(e.key_path, e.message) for e in found]
    assert ("obstacle_types[0].name", "name 'Robot' is reserved (a planning type)") in messages
    assert any(
        path == "obstacles[0].name"
        and message.startswith("duplicate name 'L1' (already used by locations[0]")
        for path, message in messages
    )


def test_duplicate_edge(tmp_path: Path) -> None:
    text = edit('["L1", "L4"], length = 5', '["L2", "L1"], length = 5')
    error = only(errors(tmp_path, text))
    assert error.key_path == "edges[3].between"
    assert error.message.startswith("duplicate edge L2–L1 (edges[0], line ")


@pytest.mark.parametrize("length", ["0", "-1", "-0.5"])
def test_non_positive_length(tmp_path: Path, length: str) -> None:
    text = edit("length = 3 }", f"length = {length} }}")
    error = only(errors(tmp_path, text))
    assert error.key_path == "edges[1].length"
    assert error.message == f"length must be positive, got {length}"
    assert (error.line, error.column) == position(text, f"{length} }}")


def test_self_loop(tmp_path: Path) -> None:
    text = edit('["L2", "L3"]', '["L3", "L3"]')
    error = only(errors(tmp_path, text))
    assert (error.key_path, error.message) == ("edges[1].between", "self-loop: both ends are 'L3'")
    assert (error.line, error.column) == position(text, '["L3", "L3"]')


def test_unreachable_objective(tmp_path: Path) -> None:
    text = edit('["L1", "L4"], length = 5', '["L1", "L4"], length = 5, kinds = ["UAV"]')
    error = only(errors(tmp_path, text))
    assert error.key_path == "objective.H"
    assert error.message == (
        "'L4' can never be reached by H (Humans) from 'L1': no path on the edges Humans may use"
    )
    assert error.line == position(text, 'H = "L4"')[0]


def test_obstacles_and_exploration_do_not_make_objective_unreachable() -> None:
    text = edit('at = "L2" }', 'at = "L1" }') + '\n[explored]\nair = [["L1", "L2"]]\n'
    mission = parse_mission(text)
    assert pairs(mission.blocked_edges()) == {frozenset(("L1", "L2")), frozenset(("L1", "L4"))}


def test_toml_syntax_error(tmp_path: Path) -> None:
    text = edit('H = "L4"', "H = L4")
    error = only(errors(tmp_path, text))
    assert error.key_path == ""
    assert error.message == "invalid TOML: Invalid value"
    assert (error.line, error.column) == position(text, "L4\n")
    assert str(error).endswith(f":{error.line}:{error.column}: error: invalid TOML: Invalid value")


def test_toml_syntax_error_at_end(tmp_path: Path) -> None:
    error = only(errors(tmp_path, 'locations = [\n  { name = "L1" },\n'))
    assert error.message.startswith("invalid TOML: ") and error.line == 3


def test_unknown_and_missing_keys(tmp_path: Path) -> None:
    text = edit("pace = 3\n", "lenght = 3\n").replace("edges = [", "egdes = []\nedges = [")
    found = errors(tmp_path, text)
    top = "name, units, locations, edges, kinds, vehicles, obstacle_types, obstacles, explored"
    keys = "name, move, robot, speed, pace, explores, explore_speed, explore_pace"
    assert [(e.key_path, e.message) for e in found] == [
        ("egdes", f"unknown key 'egdes' (expected: {top}, objective, batteries)"),
        ("kinds[0]", "missing key 'speed' (or 'pace')"),
        ("kinds[0].lenght", f"unknown key 'lenght' (expected: {keys})"),
    ]
    assert found[0].line == position(text, "egdes")[0]
    assert found[1].line == position(text, "lenght")[0] - 3  # the [[kinds]] header
    assert found[2].line == position(text, "lenght")[0]


def test_bad_values(tmp_path: Path) -> None:
    text = (
        edit('move = "fly"', 'move = "swim"')
        .replace('units = { length = "100 m" }', 'units = { length = "100 furlongs" }')
        .replace('explores = ["air"]', 'explores = ["sea"]')
        .replace("secure_duration = 15", 'secure_duration = "soon"')
        .replace('{ name = "L4" }', '{ name = "4L", x = 1 }')
    )
    found = {e.key_path: e.message for e in errors(tmp_path, text)}
    assert found["units.length"].startswith('expected a positive quantity like "100 m"')
    assert found["kinds[1].move"] == "unknown move 'swim' (known: walk, fly, roll)"
    assert found["kinds[1].explores[0]"] == "unknown exploration mode 'sea' (known: air, ground)"
    assert found["obstacle_types[0].secure_duration"] == "expected a number, got string 'soon'"
    assert found["locations[3].name"].startswith("invalid name '4L'")
    assert found["locations[3]"] == "give both coordinates x and y, or neither"


def test_collects_every_error_in_file_order(tmp_path: Path) -> None:
    text = (
        edit('["L1", "L4"]', '["L1", "L14"]')
        .replace('["L2", "L3"]', '["L3", "L3"]')
        .replace('type = "Trap"', 'type = "Mine"')
        .replace('H = "L4"', 'H = "L4"\nG = "L4"')
    )
    found = errors(tmp_path, text)
    assert [e.key_path for e in found] == [
        "edges[1].between",
        "edges[3].between[1]",
        "obstacles[0].type",
        "objective.G",
    ]
    assert all(e.line is not None for e in found)
    lines = [e.line or 0 for e in found]
    assert lines == sorted(lines) and len(set(lines)) == 4


def test_unreadable_file(tmp_path: Path) -> None:
    with pytest.raises(MissionError, match=r"missing\.toml: error: cannot read mission"):
        load_mission(tmp_path / "missing.toml")
