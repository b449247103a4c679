"""The optimizer's jobs: ``hanml optimize`` (planning files in, the optimized model out, in
the same language) and the reformulation behind ``hanml plan --optimize``."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from toolchain.chronicles.model import Model
from toolchain.diagnostics import HanmlError, fail
from toolchain.files import write_files
from toolchain.pipeline.conversion import _check_converted, converted
from toolchain.pipeline.outcome import lines
from toolchain.pipeline.sources import input_language, load
from toolchain.reformulate import TRANSFORMATIONS, Optimization, optimize

COMMENT = {"anml": "//", "hddl": ";"}


@dataclass(frozen=True)
class OptimizeJob:
    optimization: Optimization
    written: list[Path]
    files: dict[Path, str]


def parse_only(only: str | None) -> list[str] | None:
    """``--only a,b`` as a list of transformation names (None: all of them)."""
    if only is None:
        return None
    names = [n.strip() for n in only.split(",") if n.strip()]
    if not names:
        raise HanmlError(
            f"--only names no transformation (choose among {', '.join(TRANSFORMATIONS)})"
        )
    return names


def header(optimization: Optimization, sources: Sequence[Path], language: str) -> str:
    """What produced the files, as comments of their language."""
    mark = COMMENT[language]
    applied = ", ".join(optimization.applied) or "none (the model was left as it was)"
    said = [
        f"hanml optimize: the optimized model of {' + '.join(str(p) for p in sources)}",
        f"transformations applied: {applied}",
        "`hanml optimize --explain` says where and why; `hanml plan --optimize` on the original",
        "files solves this model and maps its plans back to them.",
    ]
    return "".join(f"{mark} {line}\n" for line in said)


def optimized_files(
    inputs: Sequence[str | Path],
    out_dir: str | Path,
    *,
    only: str | None = None,
    source: str | None = None,
) -> tuple[Optimization, dict[Path, str]]:
    """The optimized model of planning files, as files in their language (not written):
    each read back and checked first (a failure there is a bug, never the user's)."""
    paths = [Path(p) for p in inputs]
    if not paths:
        raise HanmlError("no input files")
    language = input_language(paths, source)
    model = load(paths, language)
    optimization = optimize(model, parse_only(only))
    texts = converted(optimization.model, language, paths, language)
    top = header(optimization, paths, language)
    texts = {name: top + text for name, text in texts.items()}
    _check_converted(texts, language)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise fail(f"{out} is a file", "-o names a directory (it gets domain.EXT)")
    return optimization, {out / name: text for name, text in texts.items()}


def optimize_files(
    inputs: Sequence[str | Path],
    out_dir: str | Path,
    *,
    only: str | None = None,
    source: str | None = None,
    force: bool = False,
) -> OptimizeJob:
    """``hanml optimize``: write ``DIR/domain.EXT`` (and ``DIR/problem.EXT``), all or none,
    never over an input nor, without ``force``, over another file."""
    optimization, files = optimized_files(inputs, out_dir, only=only, source=source)
    inputs_by_name = {f"input {i + 1}": Path(p) for i, p in enumerate(inputs)}
    written = write_files(
        files, force=force, inputs=inputs_by_name, elsewhere="optimize into another directory"
    )
    return OptimizeJob(optimization, written, files)


def explanation(optimization: Optimization) -> str:
    """``--explain``: every decision, ruff-style (``path:line:col: name: applied: ...``)."""
    if not optimization.decisions:
        return lines("no transformation had anything to look at")
    return lines(*(d.line() for d in optimization.decisions))


def reformulated(model: Model, only: str | None = None) -> Optimization:
    """The optimization of a checked model, for ``plan --optimize``."""
    return optimize(model, parse_only(only))
