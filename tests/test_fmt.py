"""hanml fmt: the file's own tokens laid out again, every comment and the order kept, a
fixpoint; over hand-written cases, generated models, the project's files and the corpora."""

from __future__ import annotations

import random
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from tests.conftest import ROOT, corpus, examples
from tests.strategies import models
from toolchain import pipeline
from toolchain.anml.layout import format_text, read_pieces
from toolchain.anml.parser import parse_text
from toolchain.anml.writer import write
from toolchain.cli import app
from toolchain.diagnostics import HanmlError
from toolchain.files import write_all_atomic

runner = CliRunner()
ANML_COMMENT = re.compile(r"//[^\n]*|/\*(?:.|\n)*?\*/")


def comments(text: str, pattern: re.Pattern[str] = ANML_COMMENT) -> list[str]:
    """The comments of a text, each without its trailing blanks (on any of its lines)."""
    return [
        "\n".join(line.rstrip() for line in m.group(0).split("\n")) for m in pattern.finditer(text)
    ]


def tokens(text: str) -> list[tuple[str, str]]:
    return [(p.kind, p.text) for p in read_pieces(text, "<t>") if not p.comment]


def assert_formatted(text: str, name: str = "<t>") -> str:
    """``text`` formatted: the same comments and tokens in the same order, the same model,
    and a fixpoint."""
    out = format_text(text, name)
    assert format_text(out, name) == out, f"{name}: not a fixpoint"
    assert comments(out) == comments(text), f"{name}: comments changed"
    assert tokens(out) == tokens(text), f"{name}: tokens changed"
    assert write(parse_text(out, name)) == write(parse_text(text, name)), f"{name}: meaning"
    return out


# ------------------------------------------------------------------------- layout


def test_spacing_and_indentation_are_normalised() -> None:
    messy = "type   L ;fluent boolean p(L x);  [start]  p( a ):=true;\n"
    assert assert_formatted(messy) == "type L;\nfluent boolean p(L x);\n[start] p(a) := true;\n"
    text = (
        "action go( L a,L b ){\n  duration:=-3 *-x;\n  [ start,end ] p(a):=true;\n"
        "      when [start] not(p(b)){ [end] p(b):=true;};\n}\n"
        "fluent integer [ 0, 5 ] n;fluent integer[-infinity,5] m;\n"
    )
    assert assert_formatted(text) == (
        "action go(L a, L b) {\n"
        "    duration := -3 * -x;\n"
        "    [start, end] p(a) := true;\n"
        "    when [start] not (p(b)) { [end] p(b) := true; };\n"
        "}\n"
        "fluent integer[0, 5] n;\n"
        "fluent integer[-infinity, 5] m;\n"
    )


def test_comments_stay_at_their_statements_and_the_order_is_kept() -> None:
    text = (
        "// the header\n\n\n"
        "instance L a;   // objects first: fmt keeps them first\n"
        "type L;\n"
        "action go(L x) {  // opens the action\n"
        "    /* before the effect */\n"
        "  [end] p(x) := true;\n"
        "  [start] p(x);  // a condition after the effect\n"
        "  // last in the block\n"
        "};\n"
        "fluent boolean p(L x); /* trailing block */\n"
        "/* a block\n"
        "   of two lines */\n"
        "[start] p(a) := false;\n"
    )
    assert assert_formatted(text) == (
        "// the header\n\n"
        "instance L a;   // objects first: fmt keeps them first\n"
        "type L;\n"
        "action go(L x) {  // opens the action\n"
        "    /* before the effect */\n"
        "    [end] p(x) := true;\n"
        "    [start] p(x);  // a condition after the effect\n"
        "    // last in the block\n"
        "};\n"
        "fluent boolean p(L x); /* trailing block */\n"
        "/* a block\n"
        "   of two lines */\n"
        "[start] p(a) := false;\n"
    )


def test_blocks_on_several_lines_get_one_statement_a_line() -> None:
    text = "action a() { [start] x;\n [end] y := 1; [end] z := 2; }\naction b() { [start] x; }\n"
    assert assert_formatted(text) == (
        "action a() {\n    [start] x;\n    [end] y := 1;\n    [end] z := 2;\n}\n"
        "action b() { [start] x; }\n"
    )


def test_a_statement_broken_by_hand_keeps_its_breaks() -> None:
    text = "[all] p(a,\nb) and\n  q(\nc\n);\n"
    assert assert_formatted(text) == "[all] p(a,\n        b) and\n    q(\n        c\n    );\n"


def test_a_trailing_comment_keeps_its_gap() -> None:
    text = "type A;       // aligned\ntype LongName;// one blank\n  type B;  // kept\n"
    assert assert_formatted(text) == (
        "type A;       // aligned\ntype LongName; // one blank\ntype B;  // kept\n"
    )


def test_empty_and_comment_only_files() -> None:
    assert assert_formatted("") == ""
    assert assert_formatted("\n\n  \n") == ""
    assert assert_formatted("  // only a note  \n\n") == "// only a note\n"


def test_a_syntax_error_is_the_parsers_positioned_error() -> None:
    with pytest.raises(HanmlError) as error:
        format_text("type L;\nfluent boolean p(L x)\ntype M;\n", "bad.anml")
    (diagnostic,) = error.value.diagnostics
    assert diagnostic.span is not None
    assert (diagnostic.span.file, diagnostic.span.line) == ("bad.anml", 2)
    assert "expected ';'" in diagnostic.message


@settings(max_examples=examples(40))
@given(models())
def test_canonical_text_is_left_as_it_is(model) -> None:  # type: ignore[no-untyped-def]
    text = write(model)
    assert format_text(text) == text


@settings(max_examples=examples(40))
@given(models(), st.randoms(use_true_random=False))
def test_blanks_put_anywhere_are_taken_out(model, rng: random.Random) -> None:  # type: ignore[no-untyped-def]
    canonical = write(model)
    messy = []
    for piece in read_pieces(canonical, "<t>"):
        if piece.newlines:
            messy.append("\n" * piece.newlines + rng.choice(["", " ", "   ", "\t", " " * 9]))
        elif messy:
            messy.append(rng.choice([" ", "  ", "\t", "   "]))
        messy.append(piece.text)
    assert format_text("".join(messy)) == canonical


# -------------------------------------------------------------------------- the CLI


def test_fmt_prints_the_text_or_the_diff_and_check_flags_changes(tmp_path: Path) -> None:
    messy = tmp_path / "m.anml"
    messy.write_text("// notes\ntype   L ;\n")
    result = runner.invoke(app, ["fmt", str(messy)])
    assert (result.exit_code, result.stdout) == (0, "// notes\ntype L;\n")
    result = runner.invoke(app, ["fmt", "--diff", str(messy)])
    assert result.exit_code == 0
    assert result.stdout.splitlines()[:2] == [f"--- {messy}", f"+++ {messy} (formatted)"]
    assert "-type   L ;\n+type L;\n" in result.stdout
    assert runner.invoke(app, ["fmt", "--check", str(messy)]).exit_code == 1
    assert messy.read_text() == "// notes\ntype   L ;\n"  # printing writes nothing


def test_fmt_write_keeps_comments_and_is_then_clean(tmp_path: Path) -> None:
    path = tmp_path / "c.anml"
    path.write_text("// my notes\ntype   L;  // and more\n")
    result = runner.invoke(app, ["fmt", "--write", str(path)])
    assert result.exit_code == 0, result.output
    assert path.read_text() == "// my notes\ntype L;  // and more\n"
    assert f"reformatted {path}" in result.stderr
    check = runner.invoke(app, ["fmt", "--check", str(path)])
    assert (check.exit_code, check.stdout) == (0, "1 file already formatted\n")
    assert runner.invoke(app, ["fmt", "--diff", str(path)]).stdout == ""


def test_fmt_write_is_all_or_nothing(tmp_path: Path) -> None:
    good, bad = tmp_path / "good.anml", tmp_path / "bad.anml"
    good.write_text("type   L;\n")
    bad.write_text("type L\n")
    result = runner.invoke(app, ["fmt", "--write", str(good), str(bad)])
    assert result.exit_code == 1 and f"{bad}:" in result.output
    assert good.read_text() == "type   L;\n"


def test_fmt_write_goes_through_the_atomic_writer(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "a.anml"
    path.write_text("type   L;\n")
    written: list[dict[Path, str]] = []

    def record(targets: dict[Path, str]) -> None:
        written.append(dict(targets))
        write_all_atomic(targets)

    monkeypatch.setattr("toolchain.pipeline.sources.write_all_atomic", record)
    pipeline.fmt([path], write=True)
    assert written == [{path: "type L;\n"}]

    def broken(fd: int) -> None:
        raise OSError(28, "No space left on device")

    path.write_text("type   M;\n")
    monkeypatch.setattr("toolchain.files.os.fsync", broken)
    result = runner.invoke(app, ["fmt", "--write", str(path)])
    assert result.exit_code == 1 and "cannot write" in result.output
    assert path.read_text() == "type   M;\n"
    assert [p.name for p in tmp_path.iterdir()] == ["a.anml"]  # no temporary file left


# ------------------------------------------------------------- every file there is


def _format_tree(files: list[Path], tmp_path: Path, *, alone: bool = True) -> dict[Path, Path]:
    """Copy ``files``, ``fmt --write`` the copies, and check each against its original: the
    same comments, a fixpoint, and (``alone``: each file read by itself) the same model.
    Returns the copy of each file that reads. A file that does not read is refused by fmt
    with the parser's own error, as ``check`` refuses it, and left as it is."""
    copies: dict[Path, Path] = {}
    for index, source in enumerate(files):
        copy = tmp_path / f"{index}_{source.name}"
        shutil.copyfile(source, copy)
        try:
            pipeline.fmt([copy], write=True)
        except HanmlError as refused:
            with pytest.raises(HanmlError) as checked:
                parse_text(source.read_text(encoding="utf-8"), str(copy))
            assert str(refused) == str(checked.value)
            assert copy.read_bytes() == source.read_bytes()
            continue
        copies[source] = copy
    assert pipeline.fmt(list(copies.values()), check=True).code == 0  # a fixpoint
    for source, copy in copies.items():
        original, formatted = source.read_text(encoding="utf-8"), copy.read_text(encoding="utf-8")
        assert comments(formatted) == comments(original), source
        if alone:
            assert _meaning([copy]) == _meaning([source]), source
    return copies


def _meaning(files: list[Path]) -> str:
    """The files' model read together, in the paper's layout (or that they have none)."""
    try:
        return pipeline.dump(pipeline.parse(files))
    except (HanmlError, ValueError):
        return "no model"


def _project_files(pattern: str) -> list[Path]:
    listed = subprocess.run(
        ["git", "ls-files", pattern], cwd=ROOT, capture_output=True, text=True, check=False
    ).stdout.split()
    return [ROOT / name for name in listed] or sorted(ROOT.rglob(pattern))


def test_every_anml_file_of_the_project(tmp_path: Path) -> None:
    files = _project_files("*.anml")
    copies = _format_tree(files, tmp_path)
    assert len(copies) == len(files) >= 20
    rendered = [f for f in files if f.parent.parent.name in ("domains", "problems")]
    assert len(rendered) >= 8
    for path in rendered:  # canonical text (the templates') is left as it is
        assert copies[path].read_text(encoding="utf-8") == path.read_text(encoding="utf-8"), path


def test_every_file_of_up_anml_tests(tmp_path: Path) -> None:
    files = sorted(corpus("up-anml").glob("*.anml"))
    assert len(_format_tree(files, tmp_path)) == len(files) == 16


def test_every_fape_file_formats_or_is_refused_as_check_refuses_it(tmp_path: Path) -> None:
    """FAPE's files, read as FAPE reads them: a domain, then each of its problems."""
    files = sorted(corpus("fape-hier").rglob("*.anml"))
    assert len(files) == 97
    copies = _format_tree(files, tmp_path, alone=False)
    for domain in (f for f in files if f.name.endswith(".dom.anml")):
        for problem in sorted(domain.parent.glob("*.pb.anml")):
            if domain in copies and problem in copies:
                pair = [domain, problem]
                assert _meaning([copies[f] for f in pair]) == _meaning(pair), pair
