"""hanml fmt on HDDL: every comment and the order kept, a fixpoint; over hand-written cases,
the project's HDDL files and the IPC 2020 and HDDL 2.1 corpora (read as pairs: the same
model before and after)."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tests.conftest import FIXTURES, ROOT, corpus
from toolchain import pipeline
from toolchain.cli import app
from toolchain.diagnostics import HanmlError
from toolchain.hddl.layout import format_text, read_pieces

runner = CliRunner()
COMMENT = re.compile(r";[^\n]*")


def comments(text: str) -> list[str]:
    return [m.group(0).rstrip() for m in COMMENT.finditer(text)]


def assert_formatted(text: str) -> str:
    out = format_text(text)
    assert format_text(out) == out, "not a fixpoint"
    assert comments(out) == comments(text)
    before = [(p.kind, p.text) for p in read_pieces(text, "<t>") if not p.comment]
    assert [(p.kind, p.text) for p in read_pieces(out, "<t>") if not p.comment] == before
    return out


def test_indentation_by_depth_and_spacing_are_normalised_comments_kept() -> None:
    text = (
        "; the domain\n"
        "(define (domain d)   ; its name\n"
        "\t(:requirements :typing)\n\n\n\n"
        "  (:predicates ( p  ?x )\n"
        "        (q ?x) )\n"
        "      ; before the action\n"
        "(:action a :parameters (?x)\n"
        "   :precondition (and (p ?x)\n"
        "  (q ?x)    ) ;; trailing\n"
        "   :effect (and (not (p ?x)) (q ?x))\n"
        ")\n"
        ")\n\n"
    )
    assert assert_formatted(text) == (
        "; the domain\n"
        "(define (domain d)   ; its name\n"
        "  (:requirements :typing)\n\n"
        "  (:predicates (p ?x)\n"
        "    (q ?x))\n"
        "  ; before the action\n"
        "  (:action a :parameters (?x)\n"
        "    :precondition (and (p ?x)\n"
        "      (q ?x)) ;; trailing\n"
        "    :effect (and (not (p ?x)) (q ?x))\n"
        "  )\n"
        ")\n"
    )


def test_a_syntax_error_is_the_parsers_positioned_error() -> None:
    with pytest.raises(HanmlError) as error:
        format_text("(define (domain d)\n  (:action a :parameters (x))\n)\n", "bad.hddl")
    (diagnostic,) = error.value.diagnostics
    assert diagnostic.span is not None and (diagnostic.span.file, diagnostic.span.line) == (
        "bad.hddl",
        2,
    )


def test_fmt_write_formats_hddl_in_place(tmp_path: Path) -> None:
    path = tmp_path / "d.hddl"
    path.write_text("(define (domain d) ; mine\n\t(:predicates (p))\n)\n")
    assert runner.invoke(app, ["fmt", "--check", str(path)]).exit_code == 1
    result = runner.invoke(app, ["fmt", "--write", str(path)])
    assert result.exit_code == 0, result.output
    assert path.read_text() == "(define (domain d) ; mine\n  (:predicates (p))\n)\n"
    assert runner.invoke(app, ["fmt", "--check", str(path)]).exit_code == 0


# ------------------------------------------------------------- every file there is


def _format_copies(files: list[Path], tmp_path: Path) -> dict[Path, Path]:
    """``fmt --write`` copies of ``files`` (each folder kept apart); a fixpoint, the same
    comments. Returns each source's formatted copy."""
    copies: dict[Path, Path] = {}
    for index, source in enumerate(files):
        copy = tmp_path / str(index) / source.name
        copy.parent.mkdir()
        shutil.copyfile(source, copy)
        copies[source] = copy
    pipeline.fmt(list(copies.values()), write=True)
    assert pipeline.fmt(list(copies.values()), check=True).code == 0  # a fixpoint
    for source, copy in copies.items():
        assert comments(copy.read_text()) == comments(source.read_text()), source
    return copies


def _same_model(files: list[Path], copies: dict[Path, Path]) -> None:
    assert pipeline.dump(pipeline.parse([copies[f] for f in files])) == pipeline.dump(
        pipeline.parse(files)
    ), files


@pytest.mark.parametrize("name", ["ipc2020-hddl", "hddl21"])
def test_every_file_of_the_hddl_corpora(name: str, tmp_path: Path) -> None:
    folders = sorted(p for p in corpus(name).iterdir() if p.is_dir())
    files = sorted(f for folder in folders for f in folder.glob("*.hddl"))
    copies = _format_copies(files, tmp_path)
    assert len(copies) == len(files) >= (50 if name == "ipc2020-hddl" else 4)
    for folder in folders:
        domain = folder / "domain.hddl"
        for problem in sorted(folder.glob("*.hddl")):
            if problem != domain:
                _same_model([domain, problem], copies)


def test_every_hddl_file_of_the_project(tmp_path: Path) -> None:
    listed = subprocess.run(
        ["git", "ls-files", "*.hddl"], cwd=ROOT, capture_output=True, text=True, check=False
    ).stdout.split()
    files = [ROOT / name for name in listed] or sorted(ROOT.rglob("*.hddl"))
    readable = []
    for source in files:
        try:
            read_pieces(source.read_text(), str(source))
        except HanmlError as refused:
            with pytest.raises(HanmlError) as checked:
                pipeline.parse([source])
            assert str(refused) == str(checked.value)
            continue
        readable.append(source)
    assert len(readable) >= len(files) - 1 >= 9
    copies = _format_copies(readable, tmp_path)
    pairs = [("out_of_order_domain", "out_of_order_problem"), ("temporal", "temporal_problem")]
    folder = FIXTURES / "hddl"
    for domain, problem in pairs:
        _same_model([folder / f"{domain}.hddl", folder / f"{problem}.hddl"], copies)
