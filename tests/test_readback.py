"""Everything hanml writes reads back clean (issue 15, point 5): render, replan, advance and
convert, with names and paths that hold anything a command line or a file name can (line
breaks, control characters, DEL, lone surrogates, quotes, non-ASCII). A writer either
writes a file that hanml reads back as what it meant, or refuses with a plain error and
writes nothing."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from tests.conftest import ROOT, examples
from toolchain import pipeline
from toolchain.chronicles.model import Model
from toolchain.diagnostics import HanmlError
from toolchain.mission import load_mission

STEPS = ROOT / "problems" / "cohoma"
# any text, surrogates included (a command line that is not UTF-8 arrives as lone surrogates)
TEXT = st.text(st.characters(exclude_categories=()), max_size=10)
# what a file name may hold on Linux (no '/', no NUL; bytes that are not UTF-8 aside)
FILE_NAME = st.text(
    st.characters(exclude_characters="/\x00", exclude_categories=("Cs",)), min_size=1, max_size=10
).filter(lambda name: name not in (".", ".."))
SETTINGS = settings(
    max_examples=examples(25), suppress_health_check=[HealthCheck.function_scoped_fixture]
)


def _copy(directory: Path, stem: str, source: Path, suffix: str) -> Path:
    target = directory / f"{stem}{suffix}"
    shutil.copyfile(source, target)
    return target


def _renders_and_checks(mission: Path, out: Path) -> None:
    written = pipeline.render(mission, "optimized", out)
    assert sorted(p.name for p in written) == ["domain.anml", "problem.anml"]
    pipeline.load([out / "domain.anml", out / "problem.anml"])


@SETTINGS
@given(name=TEXT, stem=FILE_NAME)
@example(name="x\ny", stem="a\nb")
@example(name="bad\udcff", stem="m")
@example(name="\x7f\r\u2028", stem="\t#")
def test_replan_writes_a_mission_that_reads_back(
    tmp_path_factory: pytest.TempPathFactory, name: str, stem: str
) -> None:
    directory = tmp_path_factory.mktemp("replan")
    mission = _copy(directory, stem, STEPS / "step1.toml", ".toml")
    events = _copy(directory, stem, STEPS / "events2.toml", ".events.toml")
    out = directory / "next.toml"
    try:
        job = pipeline.replan(mission, events, out, name=name)
    except HanmlError:
        assert not out.exists()
        return
    assert load_mission(out) == job.mission
    assert name == "" or job.mission.name == name  # "" is the default name
    _renders_and_checks(out, directory / "rendered")


@pytest.fixture(scope="module")
def step1_plan(tmp_path_factory: pytest.TempPathFactory) -> str:
    job = pipeline.plan([STEPS / "step1.toml"], timeout=60)
    return pipeline.plan_output(job, "json").out


@pytest.mark.aries
@SETTINGS
@given(name=TEXT, stem=FILE_NAME, until=st.integers(0, 30))
@example(name="x\ny", stem="p\nq", until=5)
def test_advance_writes_a_mission_that_reads_back(
    tmp_path_factory: pytest.TempPathFactory, step1_plan: str, name: str, stem: str, until: int
) -> None:
    directory = tmp_path_factory.mktemp("advance")
    mission = _copy(directory, stem, STEPS / "step1.toml", ".toml")
    plan = directory / f"{stem}.json"
    plan.write_text(step1_plan, encoding="utf-8")
    json.loads(plan.read_text(encoding="utf-8"))
    out = directory / "next.toml"
    try:
        job = pipeline.advance(mission, plan, until, out, name=name)
    except HanmlError:
        assert not out.exists()
        return
    assert load_mission(out) == job.mission
    _renders_and_checks(out, directory / "rendered")


@SETTINGS
@given(stem=FILE_NAME)
@example(stem="a\nb")
def test_render_writes_files_that_read_back(
    tmp_path_factory: pytest.TempPathFactory, stem: str
) -> None:
    directory = tmp_path_factory.mktemp("render")
    mission = _copy(directory, stem, STEPS / "step2.toml", ".toml")
    _renders_and_checks(mission, directory / stem)


@SETTINGS
@given(stem=FILE_NAME, target=st.sampled_from(["hddl", "anml"]))
@example(stem="a\nb", target="hddl")
def test_convert_writes_files_that_read_back(
    tmp_path_factory: pytest.TempPathFactory, stem: str, target: str
) -> None:
    directory = tmp_path_factory.mktemp("convert")
    domain = _copy(directory, stem, ROOT / "domains" / "cohoma" / "optimized.anml", ".anml")
    problem = _copy(directory, f"{stem}.pb", STEPS / "step1.optimized.anml", ".anml")
    out = directory / f"out{stem}"
    original = pipeline.load([domain, problem])
    try:
        written = pipeline.convert_files([domain, problem], target, out)
    except HanmlError:
        assert not out.exists() or not any(out.iterdir())
        return
    back = pipeline.load(written)
    assert _shape(back) == _shape(original)  # (HDDL has no constants: they become fluents)


def _shape(model: Model) -> tuple[int, ...]:
    d = model.domain
    return (len(d.types), len(d.actions), len(d.tasks), len(d.methods), len(model.objects))
