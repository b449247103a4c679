"""HDDL through the pipeline: `hanml check`/`plan` read .hddl, `hanml convert` translates
between ANML and HDDL (round trips, refusals, atomic writes), and the IPC 2020 domains
solve with Aries.

The corpus solve runs the ten fastest domains measured (docs/hddl.md, "Solving"); the
other 18 are marked ``slow`` (``make test-slow``): the ones that do not solve are strict
expected failures, with the reason measured, so a domain that starts solving fails the run
until the table is updated.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from tests.conftest import FIXTURES, ROOT, corpus
from toolchain import pipeline
from toolchain.chronicles.check import check
from toolchain.cli import app
from toolchain.diagnostics import HanmlError
from toolchain.hddl.parser import parse_files as hddl_files
from toolchain.ipc import check_ipc, read_ipc

runner = CliRunner()
HDDL = FIXTURES / "hddl"

IPC2020 = [
    "2020-po-Monroe-Fully-Observable",
    "2020-po-Monroe-Partially-Observable",
    "2020-po-PCP",
    "2020-po-Rover",
    "2020-po-Satellite",
    "2020-po-Transport",
    "2020-to-AssemblyHierarchical",
    "2020-to-Blocksworld-GTOHP",
    "2020-to-Blocksworld-HPDDL",
    "2020-to-Childsnack",
    "2020-to-Depots",
    "2020-to-Elevator-Learned-ECAI-16",
    "2020-to-Entertainment",
    "2020-to-Factories-simple",
    "2020-to-Hiking",
    "2020-to-Logistics-Learned-ECAI-16",
    "2020-to-Minecraft-Player",
    "2020-to-Minecraft-Regular",
    "2020-to-Monroe-Fully-Observable",
    "2020-to-Monroe-Partially-Observable",
    "2020-to-Multiarm-Blocksworld",
    "2020-to-Robot",
    "2020-to-Rover-GTOHP",
    "2020-to-Satellite-GTOHP",
    "2020-to-Snake",
    "2020-to-Towers",
    "2020-to-Transport",
    "2020-to-Woodworking",
]

FAST = {
    "2020-po-Satellite",
    "2020-po-Transport",
    "2020-to-AssemblyHierarchical",
    "2020-to-Childsnack",
    "2020-to-Elevator-Learned-ECAI-16",
    "2020-to-Factories-simple",
    "2020-to-Monroe-Fully-Observable",
    "2020-to-Robot",
    "2020-to-Rover-GTOHP",
    "2020-to-Satellite-GTOHP",
}
"""The ten fastest to solve, measured (docs/hddl.md): each well under 5 s."""

UNSOLVED = {
    "2020-to-Blocksworld-HPDDL": "no plan within 60 s",
    "2020-to-Logistics-Learned-ECAI-16": "no plan within 60 s",
    "2020-to-Minecraft-Player": "no plan within 60 s",
    "2020-to-Multiarm-Blocksworld": "no plan within 60 s",
}

TIMEOUT = {"2020-to-Minecraft-Regular": 150}
"""Seconds, where 60 is not enough: Minecraft-Regular was solved in 57 s and in 70 s, and
timed out at 60 s (a strict expected failure at 60 s would fail whenever it is lucky)."""

SLOW_TO_CONVERT = {"2020-to-Minecraft-Player"}
"""Its 190 KB problem takes the ANML parser over 10 s."""


def _instance(name: str) -> list[Path]:
    root = corpus("ipc2020-hddl") / name
    return [root / "domain.hddl", sorted(root.glob("*.pb.hddl"))[0]]


def _solve_param(name: str) -> object:
    marks: list[pytest.MarkDecorator] = []
    if name not in FAST:
        marks.append(pytest.mark.slow)
    if name in UNSOLVED:
        marks.append(pytest.mark.xfail(reason=UNSOLVED[name], strict=True))
    return pytest.param(name, marks=marks, id=name)


# ------------------------------------------------------------------------ reading


def test_check_and_dump_read_hddl() -> None:
    files = [str(HDDL / "temporal.hddl"), str(HDDL / "temporal_problem.hddl")]
    result = runner.invoke(app, ["check", *files])
    assert result.exit_code == 0, result.output
    assert result.output.startswith("ok: ")
    assert "action move(" in runner.invoke(app, ["dump", *files]).output


def test_anml_and_hddl_are_not_read_together(tmp_path: Path) -> None:
    result = runner.invoke(
        app,
        ["check", str(ROOT / "domains/cohoma/optimized.anml"), str(HDDL / "clash_problem.hddl")],
    )
    assert result.exit_code == 1
    assert "cannot read ANML and HDDL files together" in result.output
    assert "optimized.anml (ANML)" in result.output and "clash_problem.hddl (HDDL)" in result.output


def test_hddl_errors_are_positioned_and_exit_1() -> None:
    result = runner.invoke(app, ["check", str(HDDL / "syntax_error.hddl")])
    assert result.exit_code == 1
    assert result.output.startswith(f"{HDDL / 'syntax_error.hddl'}:")
    assert "Traceback" not in result.output


# ------------------------------------------------------------------------ convert


def _round_trip(files: list[Path], tmp: Path, object_fluents: str | None = None) -> None:
    """HDDL → ANML → HDDL gives the chronicles read from the original files, and the
    original names: the same text as HDDL → HDDL (whose names are the source's)."""
    before = pipeline.load(files)
    anml = pipeline.convert_files(files, "anml", tmp / "anml")
    assert [p.name for p in anml] == ["domain.anml", "problem.anml"][: len(anml)]
    assert pipeline.load(anml) == before
    hddl = pipeline.convert_files(anml, "hddl", tmp / "hddl", object_fluents=object_fluents)
    assert pipeline.load(hddl) == before
    direct = pipeline.convert_files(
        files, "hddl", tmp / "direct", object_fluents=object_fluents or "predicates"
    )
    assert [p.read_text() for p in hddl] == [p.read_text() for p in direct]


@pytest.mark.parametrize(
    "files",
    [
        ["clash_domain.hddl", "clash_problem.hddl"],
        ["out_of_order_domain.hddl", "out_of_order_problem.hddl"],
        ["temporal.hddl", "temporal_problem.hddl"],
        ["names.hddl"],
        ["duplicate_type.hddl"],
    ],
    ids=lambda files: files[0].removesuffix(".hddl"),
)
def test_round_trip_fixtures(files: list[str], tmp_path: Path) -> None:
    _round_trip([HDDL / f for f in files], tmp_path)


def test_round_trip_object_functions(tmp_path: Path) -> None:
    """HDDL object functions stay functions (HDDL → HDDL keeps the model)."""
    source = tmp_path / "objects.hddl"
    source.write_text(
        "(define (domain objects) (:requirements :typing :object-fluents :hierarchy)\n"
        "  (:types robot place) (:functions (where ?r - robot) - place)\n"
        "  (:task go :parameters (?r - robot ?p - place))\n"
        "  (:action move :parameters (?r - robot ?p - place)\n"
        "    :precondition (not (= (where ?r) ?p)) :effect (assign (where ?r) ?p))\n"
        "  (:method go :parameters (?r - robot ?p - place) :task (go ?r ?p)"
        " :subtasks (move ?r ?p)))\n",
        encoding="utf-8",
    )
    _round_trip([source], tmp_path, "functions")
    assert "(where ?r - robot) - place" in (tmp_path / "hddl/domain.hddl").read_text()
    # HDDL → HDDL keeps them functions by default; from ANML they are predicates
    pipeline.convert_files([source], "hddl", tmp_path / "same")
    assert "(where ?r - robot) - place" in (tmp_path / "same/domain.hddl").read_text()
    result = runner.invoke(
        app,
        ["convert", str(tmp_path / "anml/domain.anml"), "--to", "hddl", "-o", str(tmp_path / "p")],
    )
    assert result.exit_code == 0, result.output
    assert "(where ?r - robot ?value - place)" in (tmp_path / "p/domain.hddl").read_text()
    args = ["convert", str(source), "--to", "hddl", "-o", str(tmp_path / "q")]
    result = runner.invoke(app, [*args, "--object-fluents", "values"])
    assert result.exit_code == 1 and "unknown object fluent encoding 'values'" in result.output


@pytest.mark.parametrize(
    "name",
    [
        pytest.param(n, marks=[pytest.mark.slow] if n in SLOW_TO_CONVERT else [], id=n)
        for n in IPC2020
    ],
)
def test_round_trip_corpus(name: str, tmp_path: Path) -> None:
    _round_trip(_instance(name), tmp_path)


def test_convert_cli_writes_a_directory(tmp_path: Path) -> None:
    files = [str(HDDL / "clash_domain.hddl"), str(HDDL / "clash_problem.hddl")]
    out = tmp_path / "out"
    result = runner.invoke(app, ["convert", *files, "--to", "anml", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == ["domain.anml", "problem.anml"]
    assert f"wrote {out / 'domain.anml'}" in result.output
    # again: nothing to do
    result = runner.invoke(app, ["convert", *files, "--to", "anml", "-o", str(out)])
    assert result.exit_code == 0 and "up to date" in result.output
    # a domain alone gives domain.EXT alone
    alone = tmp_path / "alone"
    result = runner.invoke(app, ["convert", files[0], "--to", "anml", "-o", str(alone)])
    assert result.exit_code == 0, result.output
    assert [p.name for p in alone.iterdir()] == ["domain.anml"]


def test_convert_never_overwrites_without_force_and_writes_all_or_nothing(
    tmp_path: Path,
) -> None:
    files = [str(HDDL / "clash_domain.hddl"), str(HDDL / "clash_problem.hddl")]
    out = tmp_path / "out"
    out.mkdir()
    (out / "problem.anml").write_text("// mine\n", encoding="utf-8")
    args = ["convert", *files, "--to", "anml", "-o", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 1
    assert f"{out / 'problem.anml'} exists; not overwritten" in result.output
    assert "--force" in result.output
    assert sorted(p.name for p in out.iterdir()) == ["problem.anml"]  # domain not written
    assert (out / "problem.anml").read_text() == "// mine\n"
    result = runner.invoke(app, [*args, "--force"])
    assert result.exit_code == 0, result.output
    assert pipeline.load([out / "domain.anml", out / "problem.anml"]) == pipeline.load(files)
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


def test_convert_refuses_a_file_as_out_dir(tmp_path: Path) -> None:
    out = tmp_path / "file"
    out.write_text("x")
    result = runner.invoke(
        app, ["convert", str(HDDL / "names.hddl"), "--to", "anml", "-o", str(out)]
    )
    assert result.exit_code == 1 and "is a file" in result.output


def test_convert_from_overrides_the_suffix(tmp_path: Path) -> None:
    source = tmp_path / "domain.txt"
    source.write_text((HDDL / "names.hddl").read_text(encoding="utf-8"), encoding="utf-8")
    args = ["convert", str(source), "--to", "anml", "-o", str(tmp_path / "out")]
    assert "unknown file type '.txt'" in runner.invoke(app, args).output
    result = runner.invoke(app, [*args, "--from", "hddl"])
    assert result.exit_code == 0, result.output
    assert pipeline.load([tmp_path / "out/domain.anml"]) == pipeline.load([HDDL / "names.hddl"])
    result = runner.invoke(app, [*args, "--from", "pddl"])
    assert result.exit_code == 1 and "unknown language 'pddl'" in result.output
    result = runner.invoke(
        app, ["convert", str(source), "--from", "hddl", "--to", "shop", "-o", str(tmp_path / "x")]
    )
    assert result.exit_code == 1 and "unknown target language 'shop'" in result.output


def test_what_hddl_cannot_say_is_a_clear_error(tmp_path: Path) -> None:
    source = tmp_path / "late.anml"
    source.write_text(
        "type Robot;\nfluent boolean ready(Robot r);\n"
        "action a(Robot r) {\n  duration := 5;\n  [start + 2] ready(r);\n};\n",
        encoding="utf-8",
    )
    result = runner.invoke(app, ["convert", str(source), "--to", "hddl", "-o", str(tmp_path / "o")])
    assert result.exit_code == 1
    assert result.output.startswith(f"error: cannot write {source} as HDDL: ")
    assert "Traceback" not in result.output and "internal error" not in result.output
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("variant", ["optimized", "natural"])
def test_cohoma_to_hddl21_checks_clean(variant: str, tmp_path: Path) -> None:
    files = [
        ROOT / f"domains/cohoma/{variant}.anml",
        ROOT / f"problems/cohoma/step1.{variant}.anml",
    ]
    written = pipeline.convert_files(files, "hddl", tmp_path)
    assert [p.name for p in written] == ["domain.hddl", "problem.hddl"]
    domain = written[0].read_text(encoding="utf-8")
    assert domain.startswith(f"(define (domain {variant})")
    assert ":durative-actions" in domain and ":durative-action walk" in domain
    assert written[1].read_text(encoding="utf-8").startswith("(define (problem step1-")
    model = hddl_files(written)
    assert check(model) == []
    original = pipeline.load(files)
    assert {a.name for a in model.domain.actions} == {a.name for a in original.domain.actions}
    assert {m.name for m in model.domain.methods} == {m.name for m in original.domain.methods}


def test_a_writer_bug_is_not_a_message_about_the_model(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Only a deliberate refusal (NotExpressible) is said as "cannot write ... as HDDL": a
    plain ValueError from the writer (a ``zip(strict=True)`` mismatch) is a bug, and
    reaches the CLI as an internal error, with nothing written."""
    from toolchain.hddl import writer

    def broken(*args: object, **kwargs: object) -> str:
        raise ValueError("zip() argument 2 is shorter than argument 1")

    monkeypatch.setattr(writer, "write_domain", broken)
    source = HDDL / "names.hddl"
    with pytest.raises(ValueError, match="zip") as caught:
        pipeline.convert_files([source], "hddl", tmp_path / "o")
    assert not isinstance(caught.value, HanmlError)
    result = runner.invoke(app, ["convert", str(source), "--to", "hddl", "-o", str(tmp_path / "o")])
    assert result.exit_code not in (0, 1)
    assert "internal error" in result.output and "cannot write" not in result.output
    assert not (tmp_path / "o").exists()


def test_pipeline_convert_raises_hanml_errors(tmp_path: Path) -> None:
    with pytest.raises(HanmlError, match="no input files"):
        pipeline.convert_files([], "hddl", tmp_path)
    with pytest.raises(HanmlError, match="cannot read"):
        pipeline.convert_files([tmp_path / "missing.hddl"], "anml", tmp_path / "o")


# ------------------------------------------------------------------------ solving


@pytest.mark.aries
def test_plan_reads_hddl_and_instantaneous_actions_take_no_time() -> None:
    files = _instance("2020-po-Transport")
    job = pipeline.plan(files, mode="first", timeout=60)
    assert job.result.status in ("solved", "optimal")
    assert job.plan.actions and all(a.duration == 0 for a in job.plan.actions)
    assert {a.name for a in job.plan.actions} <= {"drive", "pick_up", "drop", "noop"}
    assert job.model is not None and check_ipc(pipeline.ipc_plan(job), job.model) == []


@pytest.mark.aries
@pytest.mark.parametrize("name", [_solve_param(n) for n in IPC2020])
def test_ipc2020_domain_solves(name: str) -> None:
    files = _instance(name)
    timeout = str(TIMEOUT.get(name, 60))
    args = ["plan", *map(str, files), "--mode", "first", "--timeout", timeout, "-q"]
    result = runner.invoke(app, [*args, "--format", "ipc"])
    assert result.exit_code == 0, result.output
    text = result.stdout
    assert check_ipc(text, pipeline.load(files)) == []
    assert read_ipc(text).roots  # (Robot's goal holds at first: no action, one method)
