"""Rendering missions into the paper's two models: clean output, goldens, hand edits."""

from __future__ import annotations

import difflib
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tests.conftest import ROOT
from toolchain import pipeline
from toolchain.cli import app
from toolchain.diagnostics import HanmlError
from toolchain.render.golden import expected, goldens

MISSIONS = sorted(p for p in (ROOT / "problems").rglob("*.toml") if not p.stem.startswith("events"))
STEPS = [p for p in MISSIONS if p.parent.name == "cohoma" and p.stem.startswith("step")]
runner = CliRunner()


@pytest.mark.parametrize("model", ["natural", "optimized", "route"])
@pytest.mark.parametrize("mission", MISSIONS, ids=lambda p: p.stem)
def test_every_mission_renders_and_checks_clean(mission: Path, model: str, tmp_path: Path) -> None:
    if model == "route" and "[batteries" in mission.read_text(encoding="utf-8"):
        with pytest.raises(HanmlError, match="which it does not plan yet"):
            pipeline.render(mission, model, tmp_path)
        return
    written = pipeline.render(mission, model, tmp_path)
    assert sorted(p.name for p in written) == ["domain.anml", "problem.anml"]
    result = runner.invoke(
        app, ["check", str(tmp_path / "domain.anml"), str(tmp_path / "problem.anml")]
    )
    assert result.exit_code == 0, result.output
    assert result.output.startswith("ok: ")


@pytest.mark.parametrize("golden", goldens(), ids=lambda g: g.path)
def test_committed_renderings_match_the_templates(golden) -> None:  # type: ignore[no-untyped-def]
    committed = (ROOT / golden.path).read_text(encoding="utf-8")
    fresh = expected(golden)
    if committed != fresh:
        diff = "".join(
            difflib.unified_diff(
                committed.splitlines(True), fresh.splitlines(True), golden.path, "rendered"
            )
        )
        pytest.fail(f"{golden.path} is stale; run `make golden`\n{diff[:4000]}")


def test_rendered_files_read_well() -> None:
    text = (ROOT / "domains/cohoma/natural.anml").read_text()
    assert text.startswith(
        "// hanml: rendered from problems/cohoma/step1.toml by domains/cohoma/natural.anml.j2\n"
    )
    assert "\n\n\n" not in text and " \n" not in text and text.endswith(";\n")


def test_models_differ_as_the_paper_says() -> None:
    natural = (ROOT / "problems/cohoma/step1.natural.anml").read_text()
    optimized = (ROOT / "problems/cohoma/step1.optimized.anml").read_text()
    assert "goal1 : goto(H, L8);" in natural and "[end] loc(H) == L8;" not in natural
    assert "[end] loc(H) == L8;" in optimized and "goto(H, L8)" not in optimized
    # complete graph for robots only: L1 to L8 directly by air, never on foot
    assert "dur(uav1, L1, L8) := 8;" in optimized and "dur(uav1, L1, L8)" not in natural
    assert "path(H, L1, L8)" not in optimized
    domain = (ROOT / "domains/cohoma/optimized.anml").read_text()
    assert "task goto_once(Vehicle v, Location t);" in domain


def test_render_refuses_to_overwrite_a_hand_edit(tmp_path: Path) -> None:
    mission = STEPS[0]
    pipeline.render(mission, "optimized", tmp_path)
    domain = tmp_path / "domain.anml"
    edited = domain.read_text() + "// tuned by hand\n"
    domain.write_text(edited)
    result = runner.invoke(app, ["render", str(mission), "-o", str(tmp_path)])
    assert result.exit_code == 1
    assert f"{domain} was edited by hand; not overwritten" in result.output
    assert "--force" in result.output
    assert domain.read_text() == edited  # nothing lost
    result = runner.invoke(app, ["render", str(mission), "-o", str(tmp_path), "--force"])
    assert result.exit_code == 0, result.output
    assert domain.read_text() != edited


def test_render_refuses_a_file_it_did_not_make(tmp_path: Path) -> None:
    (tmp_path / "problem.anml").write_text("instance Location L1;\n")
    with pytest.raises(HanmlError, match="was not made by hanml render"):
        pipeline.render(STEPS[0], "natural", tmp_path)
    assert (tmp_path / "problem.anml").read_text() == "instance Location L1;\n"
    assert not (tmp_path / "domain.anml").exists()  # all or nothing


def test_rerender_of_an_untouched_file_is_allowed(tmp_path: Path) -> None:
    pipeline.render(STEPS[0], "natural", tmp_path)
    assert pipeline.render(STEPS[0], "natural", tmp_path) == []
    # another mission rewrites both: the domain's header names the mission that made it
    assert len(pipeline.render(STEPS[1], "natural", tmp_path)) == 2


def test_bad_mission_is_a_positioned_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text((ROOT / "problems/cohoma/step1.toml").read_text().replace('"L13"]', '"L14"]', 1))
    result = runner.invoke(app, ["render", str(bad), "-o", str(tmp_path / "out")])
    assert result.exit_code == 1
    assert "unknown location 'L14'" in result.output
    assert f"{bad}:" in result.output
    assert "Traceback" not in result.output
