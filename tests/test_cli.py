"""The CLI end to end: summaries, diagnostics on stderr, exit codes, formatting, dump."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from typer.testing import CliRunner

from tests.conftest import FIXTURES, ROOT
from toolchain.cli import app

runner = CliRunner()
NATURAL = [FIXTURES / "cohoma_natural.anml", FIXTURES / "cohoma_natural_problem.anml"]


def test_check_prints_a_summary() -> None:
    result = runner.invoke(app, ["check", *map(str, NATURAL)])
    assert result.exit_code == 0, result.output
    assert result.output == (
        "ok: 9 types, 5 fluents, 3 constants, 7 actions, 4 tasks, 14 methods, 8 objects\n"
    )


def test_check_reports_every_error_with_position_and_caret(write_file) -> None:  # type: ignore[no-untyped-def]
    bad = write_file(
        "bad.anml",
        "type Location;\nfluent Location loc(Location v);\n"
        "action a(Location f) {\n  [start] lco(f) == f;\n  [end] loc(f, f) := f;\n};\n",
    )
    result = runner.invoke(app, ["check", str(bad)])
    assert result.exit_code == 1
    assert result.output.splitlines()[:3] == [
        f"{bad}:4:11: error: unknown fluent 'lco' (did you mean 'loc'?)",
        "   4 |   [start] lco(f) == f;",
        "     |           ^^^",
    ]
    assert f"{bad}:5:9: error: 'loc' takes 1 argument, got 2" in result.output


def test_syntax_error_exits_1_without_traceback(write_file) -> None:  # type: ignore[no-untyped-def]
    bad = write_file("bad.anml", "action a() {\n  [start] x = 1;\n};\n")
    proc = subprocess.run(
        [sys.executable, "-m", "toolchain.cli", "check", str(bad)],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert proc.returncode == 1
    assert proc.stdout == ""
    assert proc.stderr.startswith(f"{bad}:2:13: error: unexpected '='")
    assert "Traceback" not in proc.stderr


def test_missing_file_and_unknown_suffix_are_clear_errors(tmp_path: Path) -> None:
    result = runner.invoke(app, ["check", str(tmp_path / "nope.anml")])
    assert result.exit_code == 1
    assert "cannot read" in result.output and "No such file" in result.output
    other = tmp_path / "x.txt"
    other.write_text("")
    result = runner.invoke(app, ["check", str(other)])
    assert result.exit_code == 1 and "unknown file type '.txt'" in result.output


def test_fmt_prints_canonical_text_and_check_flags_changes(write_file) -> None:  # type: ignore[no-untyped-def]
    messy = write_file("m.anml", "type   L ;fluent boolean p(L x);  [start]  p( a ):=true;\n")
    result = runner.invoke(app, ["fmt", str(messy)])
    assert result.exit_code == 0
    canonical = result.output
    assert "type L;" in canonical and "[start] p(a) := true;" in canonical
    assert runner.invoke(app, ["fmt", "--check", str(messy)]).exit_code == 1
    tidy = write_file("t.anml", canonical)
    check = runner.invoke(app, ["fmt", "--check", str(tidy)])
    assert check.exit_code == 0, check.output


def test_dump_prints_the_papers_chronicles() -> None:
    result = runner.invoke(app, ["dump", *map(str, NATURAL)])
    assert result.exit_code == 0, result.output
    walk = result.output.split("\n\n")[0]
    assert walk == "\n".join(
        [
            "action walk(h, f, t)",
            "  variables:   Humans h, Location f, Location t",
            "               timepoints start, end",
            "  task:        [start, end] walk(h, f, t)",
            "  constraints: f != t",
            "               duration == dur(h, f, t)",
            "  conditions:  [start, start] loc(h) == f",
            "               [start, end] path(f, t)",
            "               [start, end] explored_air(f, t)",
            "               [start, end] explored_ground(f, t)",
            "               [start, end] not obstacle_at(t)",
            "  effects:     [start, end] loc(h) <- t",
        ]
    )
    assert "method goto_uav(" in result.output
    assert "  subtasks:    [start(s1), end(s1)] s1: fly(" in result.output
    assert "initial chronicle\n" in result.output
    assert "  constraints: start == 0" in result.output
