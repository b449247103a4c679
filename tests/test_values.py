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
