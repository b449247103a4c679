"""Translating planning files between ANML and HDDL (``hanml convert``): the written text is
read back and checked before anything is written."""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Literal

from toolchain.chronicles.model import Model
from toolchain.diagnostics import Diagnostic, HanmlError, NotExpressible, fail, render_all
from toolchain.files import write_files
from toolchain.pipeline.sources import input_language, load

TARGET_SUFFIX = {"anml": ".anml", "hddl": ".hddl"}


def _hddl_name(stem: str, default: str) -> str:
    """A file stem as an HDDL name (``instance.1.pb`` → ``instance-1-pb``)."""
    name = re.sub(r"[^A-Za-z0-9_-]+", "-", stem).strip("-_")
    return name if name[:1].isalpha() else default


def converted(
    model: Model,
    to: str,
    sources: Sequence[Path],
    source_language: str,
    object_fluents: str | None = None,
) -> dict[str, str]:
    """The files of ``model`` in language ``to``: ``domain.EXT``, and ``problem.EXT`` when
    the model has a problem. What the language cannot say is a HanmlError.

    ``object_fluents`` (HDDL): ``predicates`` (the value as a last argument, what IPC
    planners read) or ``functions`` (PDDL 3.1 object functions); by default functions from
    HDDL (where they were functions: the model is kept), predicates from ANML."""
    if object_fluents not in (None, "predicates", "functions"):
        raise HanmlError(
            f"unknown object fluent encoding {object_fluents!r} (predicates or functions)"
        )
    if to not in TARGET_SUFFIX:
        raise HanmlError(f"unknown target language {to!r} (choose anml or hddl)")
    ext = TARGET_SUFFIX[to]
    has_problem = not model.problem.is_empty
    try:
        if to == "anml":
            from toolchain.anml.writer import write_domain, write_problem

            files = {f"domain{ext}": write_domain(model.domain, model.spellings)}
            if has_problem:
                files[f"problem{ext}"] = write_problem(model.problem, model.spellings)
            return files
        from toolchain.hddl import writer as hddl
        from toolchain.hddl.names import defined_name

        fluents: Literal["predicates", "functions"] = (
            "functions"
            if object_fluents == "functions"
            or (object_fluents is None and source_language == "hddl")
            else "predicates"
        )
        domain = defined_name(model, "domain") or _hddl_name(sources[0].stem, "domain")
        files = {f"domain{ext}": hddl.write_domain(model, domain, object_fluents=fluents)}
        if has_problem:
            problem = defined_name(model, "problem") or (
                _hddl_name(sources[-1].stem, "problem") if len(sources) > 1 else "problem"
            )
            files[f"problem{ext}"] = hddl.write_problem(
                model, problem, domain, object_fluents=fluents
            )
        return files
    except NotExpressible as error:
        raise HanmlError(
            [
                Diagnostic(
                    None,
                    f"cannot write {' + '.join(map(str, sources))} as {to.upper()}: {error}",
                    f"change the model so that {to.upper()} can say it, or keep it in its language",
                )
            ]
        ) from None


class WriterBug(Exception):
    """Text a writer produced does not read back and check: a bug in hanml, never in the
    user's files. The CLI reports it as an internal error; its diagnostics are in the log."""


def _check_converted(files: dict[str, str], to: str) -> None:
    """Read the written text back and check it: a failure is a :class:`WriterBug`."""
    from toolchain.chronicles.check import check

    names = sorted(files, key=lambda n: not n.startswith("domain"))
    if to == "hddl":  # the HDDL reader reads a domain and its problem as one text
        sources = {"<converted HDDL>": "".join(files[n] for n in names)}
    else:
        sources = {f"<converted {n}>": files[n] for n in names}
    try:
        if to == "hddl":
            from toolchain.hddl.parser import parse_text as parse_hddl

            model = parse_hddl(sources["<converted HDDL>"], "<converted HDDL>")
        else:
            from toolchain.anml.parser import parse_sources

            model = parse_sources(list(sources.items()))
        errors = [d for d in check(model) if d.severity == "error"]
    except HanmlError as error:
        errors = [d for d in error.diagnostics if d.severity == "error"]
    if errors:
        count = f"{len(errors)} error{'s' if len(errors) > 1 else ''}"
        bug = WriterBug(
            f"the converted {to.upper()} does not check ({count}; the first: {errors[0].message})"
        )
        bug.add_note(render_all(errors, sources))
        raise bug


def convert_files(
    inputs: Sequence[str | Path],
    to: str,
    out_dir: str | Path,
    *,
    source: str | None = None,
    force: bool = False,
    object_fluents: str | None = None,
) -> list[Path]:
    """Translate planning files (a domain, then a problem) into ``to`` (anml or hddl).

    The source language is the files' suffix, or ``source``. OUT is a directory that gets
    ``domain.EXT`` and, when the input has a problem, ``problem.EXT``. The input is checked
    first, the output read back and checked; nothing is written unless every target can
    be: an existing file with other content is left alone unless ``force``. Returns the
    files written (a target that already holds the text is not rewritten)."""
    paths = [Path(p) for p in inputs]
    if not paths:
        raise HanmlError("no input files")
    language = input_language(paths, source)
    model = load(paths, language)
    files = converted(model, to, paths, language, object_fluents)
    _check_converted(files, to)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise fail(f"{out} is a file", "-o names a directory (it gets domain.EXT)")
    return write_files(
        {out / name: text for name, text in files.items()},
        force=force,
        elsewhere="convert into another directory",
    )
