"""Values the checker used to let through to the planner (issue 15, points 7 and 8): each
reproducer gives a positioned error and exit 1 at check or mission-load time, and nothing on
disk changes."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import FIXTURES, ROOT
from toolchain.mission.load import ANML_KEYWORDS

FLAT = (FIXTURES / "solve" / "flat.anml").read_text()
STEP1 = (ROOT / "problems" / "cohoma" / "step1.toml").read_text()
NATURAL_PROBLEM = (ROOT / "problems" / "cohoma" / "step1.natural.anml").read_text()


def hanml(tmp_path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """Run hanml in ``tmp_path``; nothing there may change."""
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    result = subprocess.run(
        [sys.executable, "-m", "toolchain.cli", *args],
        cwd=tmp_path,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        capture_output=True,
        text=True,
        check=False,
    )
    after = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    assert after == before, "something on disk changed"
    assert "Traceback" not in result.stderr and "internal error" not in result.stderr
    return result


def positioned(result: subprocess.CompletedProcess[str], file: str, message: str) -> None:
    assert result.returncode == 1, result.stderr
    found = re.search(rf"^{re.escape(file)}:(\d+):(\d+): error: (.*)$", result.stderr, re.M)
    assert found is not None, result.stderr
    assert message in result.stderr, result.stderr


ANML_CASES = {
    "negative duration": (
        FLAT.replace("duration := 5;", "duration := -5;"),
        "the duration of action 'drive' is negative",
    ),
    "a timepoint times three": (
        FLAT.replace("[end] visited(b)", "[end + start * 3] visited(b)"),
        "a timepoint must be one timepoint plus a constant delay",
    ),
    "conflicting values": (
        FLAT + "road(A, B) := false;\n",
        "conflicting values for 'road(A, B)': false, and true",
    ),
    "2^63 - 1": (
        FLAT.replace("duration := 5;", "duration := 9223372036854775807;"),
        "the number 9223372036854775807 is out of the planner's range",
    ),
    "260 nested not": (
        FLAT.replace("[end] visited(C);", "[end] " + "not " * 260 + "visited(C);"),
        "nested too deeply",
    ),
    "durations that contradict": (
        FLAT.replace("duration := 5;", "duration >= 5; duration <= 3;"),
        "the temporal constraints of action 'drive' cannot hold together: duration >= 5, "
        "duration <= 3",
    ),
    "1e308 as a decimal": (
        FLAT.replace("duration := 5;", "duration := " + "1" + "0" * 308 + ";"),
        "is out of the planner's range",
    ),
}


@pytest.mark.parametrize("text, message", ANML_CASES.values(), ids=ANML_CASES.keys())
def test_anml_values_are_checked(tmp_path: Path, text: str, message: str) -> None:
    (tmp_path / "f.anml").write_text(text)
    positioned(hanml(tmp_path, "check", "f.anml"), "f.anml", message)


def test_a_negative_duration_constant_is_checked(tmp_path: Path) -> None:
    domain = ROOT / "domains" / "cohoma" / "natural.anml"
    (tmp_path / "p.anml").write_text(
        NATURAL_PROBLEM.replace("dur(H, L1, L5) := 12;", "dur(H, L1, L5) := -12;")
    )
    result = hanml(tmp_path, "check", str(domain), "p.anml")
    positioned(result, "p.anml", "'dur(H, L1, L5)' is the duration of an action")


def test_a_value_given_twice_alike_is_a_warning(tmp_path: Path) -> None:
    (tmp_path / "f.anml").write_text(FLAT + "road(A, B) := true;\n")
    result = hanml(tmp_path, "check", "f.anml")
    assert result.returncode == 0, result.stderr
    assert "f.anml:25:1: warning: 'road(A, B)' is given twice (first given at f.anml:20:1)" in (
        result.stderr
    )


def test_deep_nesting_is_refused_before_convert_writes(tmp_path: Path) -> None:
    text = FLAT.replace("[end] visited(C);", "[end] " + "not " * 260 + "visited(C);")
    (tmp_path / "f.anml").write_text(text)
    result = hanml(tmp_path, "convert", "f.anml", "--to", "hddl", "-o", "out")
    positioned(result, "f.anml", "nested too deeply")
    assert "f.anml:24:407:" in result.stderr  # the 101st 'not'


HDDL = FIXTURES / "hddl"


def test_an_ordering_cycle_in_a_method_is_a_positioned_error(tmp_path: Path) -> None:
    text = (HDDL / "temporal.hddl").read_text()
    cyclic = text.replace("(< t0 t2))", "(< t0 t2) (< t2 t0))")
    assert cyclic != text
    (tmp_path / "d.hddl").write_text(cyclic)
    result = hanml(tmp_path, "check", "d.hddl", str(HDDL / "temporal_problem.hddl"))
    positioned(result, "d.hddl", "the temporal constraints of method 'visit_via' cannot hold")
    assert "d.hddl:28:85:" in result.stderr and "end(t2) < start(t0)" in result.stderr


def test_an_anml_ordering_cycle_is_a_positioned_error(tmp_path: Path) -> None:
    text = """type Robot;
task go(Robot r);
action step(Robot r) { duration := 1; };
method twice(Robot r) refines go(r) {
  a : step(r);
  b : step(r);
  end(a) <= start(b);
  end(b) + 2 <= start(a);
};
instance Robot r1;
g : go(r1);
"""
    (tmp_path / "f.anml").write_text(text)
    result = hanml(tmp_path, "check", "f.anml")
    positioned(result, "f.anml", "the temporal constraints of method 'twice' cannot hold")
    assert "f.anml:8:3:" in result.stderr
    assert "end(b) + 2 <= start(a)" in result.stderr and "end(a) <= start(b)" in result.stderr


def test_a_problem_for_another_domain_is_a_positioned_warning(tmp_path: Path) -> None:
    text = (HDDL / "temporal_problem.hddl").read_text()
    (tmp_path / "p.hddl").write_text(text.replace("(:domain temporal)", "(:domain other)"))
    result = hanml(tmp_path, "check", str(HDDL / "temporal.hddl"), "p.hddl")
    assert result.returncode == 0, result.stderr
    assert (
        "p.hddl:2:12: warning: the problem is for domain 'other', but the domain read is "
        "'temporal'" in result.stderr
    )


MISSION_CASES = {
    "nan coordinate": (STEP1.replace("x = 0.0,", "x = nan,", 1), "x must be a finite number"),
    "inf coordinate": (STEP1.replace("x = 0.0,", "x = inf,", 1), "x must be a finite number"),
    "length 1e308": (
        re.sub(r"length = \d+", "length = 1e308", STEP1, count=1),
        "is out of the planner's range",
    ),
    "speed 1e-300": (
        re.sub(r"speed = [\d.]+", "speed = 1e-300", STEP1, count=1),
        "is out of the planner's range",
    ),
    "a keyword as a name": (
        STEP1.replace('"uav1"', '"end"'),
        "name 'end' is an ANML keyword",
    ),
    "3000 nested arrays": (
        STEP1 + "deep = " + "[" * 3000 + "]" * 3000 + "\n",
        "nested too deeply",
    ),
}


@pytest.mark.parametrize("text, message", MISSION_CASES.values(), ids=MISSION_CASES.keys())
def test_mission_values_are_checked_at_load(tmp_path: Path, text: str, message: str) -> None:
    assert text != STEP1
    (tmp_path / "m.toml").write_text(text)
    positioned(hanml(tmp_path, "render", "m.toml", "-o", "out"), "m.toml", message)


def test_a_deep_json_plan_is_a_positioned_error(tmp_path: Path) -> None:
    (tmp_path / "m.toml").write_text(STEP1)
    (tmp_path / "p.json").write_text('{"plan": ' + "[" * 100_000 + "]" * 100_000 + "}")
    result = hanml(tmp_path, "show", "m.toml", "p.json", "-o", "r.html")
    positioned(result, "p.json", "nested too deeply")


def test_the_keyword_list_is_the_grammars() -> None:
    grammar = (ROOT / "toolchain" / "anml" / "anml.lark").read_text()
    words = set(re.findall(r'"([a-z_]+)"i?', grammar))
    assert words <= ANML_KEYWORDS
