"""Outputs that cannot be written, and render's pair of files (issue 15, points 3 and 4):
a plain message and exit 1, nothing on disk changed; a render killed between its two
renames never leaves a pair that checks."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from tests.conftest import ROOT, missing
from toolchain import pipeline
from toolchain.diagnostics import HanmlError

STEPS = ROOT / "problems" / "cohoma"
FLOOD = ROOT / "problems" / "flood" / "flood.toml"


def _snapshot(directory: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(directory)): p.read_bytes() for p in directory.rglob("*") if p.is_file()
    }


# --------------------------------------------------------------------- the render pair


def _render_killed_between_renames(
    monkeypatch: pytest.MonkeyPatch, mission: Path, out: Path
) -> None:
    real = os.replace
    done: list[str] = []

    def replace_then_die(src: str, dst: str | Path) -> None:
        if Path(dst).parent != out:  # another file (the run cache's entry): not counted
            real(src, dst)
            return
        if done:
            raise SystemExit("killed")  # the process ends between the two renames
        real(src, dst)
        done.append(str(dst))

    with monkeypatch.context() as patch:
        patch.setattr(os, "replace", replace_then_die)
        with pytest.raises(SystemExit):
            pipeline.render(mission, "optimized", out)
    assert done == [str(out / "domain.anml")]


def test_a_render_killed_between_its_two_files_leaves_no_pair_that_checks(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out"
    pipeline.render(FLOOD, "optimized", out)
    pair = [out / "domain.anml", out / "problem.anml"]
    pipeline.load(pair)
    _render_killed_between_renames(monkeypatch, STEPS / "step1.toml", out)
    with pytest.raises(HanmlError) as info:
        pipeline.load(pair)
    [error] = info.value.diagnostics
    assert error.span is not None and error.span.file == str(out / "problem.anml")
    assert error.span.line == 3
    assert "was rendered with another domain than" in error.message
    assert "render the mission again" in (error.hint or "")
    cli = subprocess.run(
        [sys.executable, "-m", "toolchain.cli", "check", *map(str, pair)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert cli.returncode == 1 and f"{out / 'problem.anml'}:3:1: error" in cli.stderr
    assert pipeline.render(STEPS / "step1.toml", "optimized", out) == [out / "problem.anml"]
    pipeline.load(pair)


def test_an_edited_file_is_never_called_a_mixed_pair(tmp_path: Path) -> None:
    out = tmp_path / "out"
    pipeline.render(STEPS / "step1.toml", "optimized", out)
    domain = out / "domain.anml"
    domain.write_text(domain.read_text() + "// an operator's note\n")
    pipeline.load([domain, out / "problem.anml"])
    # the committed renderings share one domain: every step checks with it
    for step in (1, 2, 3):
        pipeline.load(
            [ROOT / "domains/cohoma/optimized.anml", STEPS / f"step{step}.optimized.anml"]
        )


# ------------------------------------------------------------------ unwritable outputs


def _unprivileged() -> list[str]:
    """A command prefix under which a read-only directory is read-only: as root, without
    the capabilities that bypass file permissions."""
    if os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        missing("setpriv (util-linux) is needed to drop root's file capabilities")
    return [setpriv, "--bounding-set", "-dac_override,-dac_read_search", "--inh-caps", "-all"]


@pytest.fixture
def read_only(tmp_path: Path) -> Callable[..., subprocess.CompletedProcess[str]]:
    """Run hanml in ``tmp_path`` whose folder ``ro`` (holding ``ro/existing.toml``) is read-only."""
    locked = tmp_path / "ro"
    locked.mkdir()
    (locked / "existing.toml").write_text("# mine\n")
    (locked / "model.anml").write_text("type  T;\ninstance T a;\n")  # fmt would change it
    locked.chmod(0o555)

    def run(*args: str) -> subprocess.CompletedProcess[str]:
        before = _snapshot(tmp_path)
        result = subprocess.run(
            [*_unprivileged(), sys.executable, "-m", "toolchain.cli", *args],
            cwd=tmp_path,
            env={**os.environ, "PYTHONPATH": str(ROOT)},
            capture_output=True,
            text=True,
            check=False,
        )
        assert _snapshot(tmp_path) == before, "something on disk changed"
        return result

    yield run  # type: ignore[misc]
    locked.chmod(0o755)


MISSION = str(STEPS / "step1.toml")
COMMANDS = {
    "render": ["render", MISSION, "-o", "ro"],
    "render into a new folder": ["render", MISSION, "-o", "ro/new"],
    "render -o FILE": ["render", MISSION, "-o", "ro/existing.toml"],
    "replan": ["replan", MISSION, str(STEPS / "events2.toml"), "-o", "ro/next.toml"],
    "show": ["show", MISSION, "-o", "ro/report.html"],
    "convert": ["convert", "ro/model.anml", "--to", "hddl", "-o", "ro/hddl"],
    "fmt --write": ["fmt", "--write", "ro/model.anml"],
}


@pytest.mark.parametrize("args", COMMANDS.values(), ids=COMMANDS.keys())
def test_an_unwritable_output_is_a_plain_error(
    read_only: Callable[..., subprocess.CompletedProcess[str]], args: list[str]
) -> None:
    result = read_only(*args)
    assert result.returncode == 1, result.stderr
    assert "internal error" not in result.stderr and "Traceback" not in result.stderr
    assert "error: " in result.stderr
    assert any(
        words in result.stderr for words in ("cannot write", "Permission denied", "File exists")
    ), result.stderr


@pytest.mark.aries
def test_advance_into_an_unwritable_folder_is_a_plain_error(
    read_only: Callable[..., subprocess.CompletedProcess[str]], tmp_path: Path
) -> None:
    plan = tmp_path / "plan.json"
    plan.write_text(pipeline.plan_output(pipeline.plan([MISSION], timeout=60), "json").out)
    result = read_only("advance", MISSION, str(plan), "--until", "5", "-o", "ro/next.toml")
    assert result.returncode == 1 and "cannot write ro/next.toml" in result.stderr
