"""Reading the user's files: planning files (ANML, HDDL) into checked models, missions and
events files, and the jobs on planning files alone (``check``, ``fmt``, ``dump``)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from toolchain import mission as mission_io
from toolchain.chronicles.model import Model
from toolchain.diagnostics import Diagnostic, HanmlError, Span, fail, read_source, warn
from toolchain.files import write_all_atomic
from toolchain.mission import Mission
from toolchain.pipeline.outcome import Outcome, lines

if TYPE_CHECKING:
    from toolchain.mission.events import Events

ANML_SUFFIXES = (".anml",)
HDDL_SUFFIXES = (".hddl", ".pddl")
"""IPC problem files are often ``*.pddl``: the HDDL reader reads them (PDDL is HDDL
without hierarchy)."""
LANGUAGES = ("anml", "hddl")


def _language(path: Path) -> str:
    if path.suffix.lower() in ANML_SUFFIXES:
        return "anml"
    if path.suffix.lower() in HDDL_SUFFIXES:
        return "hddl"
    raise fail(
        f"{path}: unknown file type '{path.suffix}'", "hanml reads .anml, .hddl and .pddl files"
    )


def input_language(paths: Sequence[str | Path], language: str | None = None) -> str:
    """The one language of files read together: by suffix, or ``language`` for all."""
    if language is not None:
        if language not in LANGUAGES:
            raise HanmlError(f"unknown language {language!r} (choose anml or hddl)")
        return language
    found = {Path(p): _language(Path(p)) for p in paths}
    if len(set(found.values())) > 1:
        listing = ", ".join(f"{p} ({lang.upper()})" for p, lang in found.items())
        raise fail(
            f"cannot read ANML and HDDL files together: {listing}",
            "give a domain and a problem in one language (hanml convert translates between them)",
        )
    return next(iter(found.values()))


def parse(paths: Sequence[str | Path], language: str | None = None) -> Model:
    """Read files together, in order, into one model (no semantic check).

    The language is the files' suffix (``.anml``, ``.hddl``; one language per read), or
    ``language`` for every file."""
    if not paths:
        raise HanmlError("no input files")
    files = [Path(p) for p in paths]
    if input_language(files, language) == "hddl":
        from toolchain.hddl.parser import parse_files as parse_hddl

        return parse_hddl(files)
    from toolchain.anml.parser import parse_files

    return parse_files(files)


def _mixed_pairs(paths: Sequence[Path]) -> list[Diagnostic]:
    """Rendered files read together that two different renders wrote (a render interrupted
    between its two renames; :mod:`toolchain.render.header`)."""
    from toolchain.render.header import DOMAIN_MARK, HEADER_MARK, mixed_pair

    texts: dict[Path, str] = {}
    for path in paths:
        try:
            with open(path, encoding="utf-8") as handle:
                if handle.read(len(HEADER_MARK)) == HEADER_MARK:
                    texts[path] = HEADER_MARK + handle.read()
        except (OSError, UnicodeDecodeError):
            continue  # the parser says what is wrong with the file
    problems = {p: t for p, t in texts.items() if DOMAIN_MARK in t[:1000]}
    domains = {p: t for p, t in texts.items() if p not in problems}
    out = []
    for problem, problem_text in problems.items():
        for domain, domain_text in domains.items():
            if mixed_pair(domain_text, problem_text):
                line = problem_text[:1000].split(DOMAIN_MARK)[0].count("\n") + 1
                out.append(
                    Diagnostic(
                        Span(str(problem), line, 1, line, len(DOMAIN_MARK)),
                        f"{problem} was rendered with another domain than {domain} (a render "
                        "interrupted between its two files leaves such a pair)",
                        "render the mission again (hanml render MISSION -o DIR)",
                    )
                )
    return out


def _too_deep(paths: Sequence[str | Path]) -> HanmlError:
    """The file that nests deepest (brackets and negations), at its deepest place."""
    from toolchain.diagnostics import nested_too_deeply, too_deep

    texts = {str(p): read_source(p) for p in paths}
    words = ("not",)

    def depth(item: tuple[str, str]) -> int:
        span = too_deep(item[1], item[0], words=words)
        line = item[1].splitlines()[span.line - 1] if item[1] else ""
        return line.count("(") + line.count("[") + line.split().count("not")

    file, text = max(texts.items(), key=depth)
    return nested_too_deeply(text, file, words=words)


def load(paths: Sequence[str | Path], language: str | None = None) -> Model:
    """Read and check files together; every semantic problem is reported at once, and
    rendered files that two renders wrote are refused (:func:`_mixed_pairs`)."""
    from toolchain.chronicles.check import check

    try:
        model = parse(paths, language)
        diagnostics = check(model)
    except RecursionError:  # the readers and the checker recurse into expressions
        raise _too_deep(paths) from None
    mixed = _mixed_pairs([Path(p) for p in paths])
    if mixed:
        raise HanmlError(mixed)
    errors = [d for d in diagnostics if d.severity == "error"]
    if errors:
        raise HanmlError(errors)
    warn([*model.warnings, *diagnostics])  # what the readers accepted, said once
    return model


def summary(model: Model) -> str:
    d = model.domain
    counts = [
        (len(d.types), "type"),
        (len(d.fluents), "fluent"),
        (len(d.constants), "constant"),
        (len(d.actions), "action"),
        (len(d.tasks), "task"),
        (len(d.methods), "method"),
        (len(model.objects), "object"),
    ]
    return ", ".join(f"{n} {word}{'' if n == 1 else 's'}" for n, word in counts)


def dump(model: Model) -> str:
    from toolchain.anml.dump import dump_model

    return dump_model(model)


# --------------------------------------------------------------------- formatting


@dataclass(frozen=True)
class Formatted:
    path: Path
    original: str
    formatted: str

    @property
    def changed(self) -> bool:
        return self.original != self.formatted

    def diff(self) -> str:
        """The change as a unified diff (empty when there is none)."""
        import difflib

        name = str(self.path)
        return "".join(
            difflib.unified_diff(
                self.original.splitlines(keepends=True),
                self.formatted.splitlines(keepends=True),
                name,
                f"{name} (formatted)",
            )
        )


def format_file(path: str | Path) -> Formatted:
    """One file laid out again, its comments and the order of everything in it kept
    (:mod:`toolchain.anml.layout`, :mod:`toolchain.hddl.layout`); read alone, so a domain
    or a problem file."""
    file = Path(path)
    if _language(file) == "hddl":
        from toolchain.hddl.layout import format_text
    else:
        from toolchain.anml.layout import format_text
    text = read_source(file)
    return Formatted(file, text, format_text(text, str(file)))


def fmt(
    paths: Sequence[str | Path], *, check: bool = False, write: bool = False, diff: bool = False
) -> Outcome:
    """``hanml fmt``: print the formatted text; or ``diff`` (what would change); or ``check``
    (exit 1 when a file would change); or ``write`` the changed files in place, all or none
    (every file is formatted before the first is replaced, each replaced atomically)."""
    results = [format_file(p) for p in paths]
    changed = [r for r in results if r.changed]
    if check:
        if changed:
            return Outcome(err=lines(*(f"would reformat {r.path}" for r in changed)), code=1)
        count = len(results)
        return Outcome(out=lines(f"{count} file{'s' if count != 1 else ''} already formatted"))
    if diff:
        return Outcome(out="".join(r.diff() for r in changed))
    if not write:
        return Outcome(out="".join(r.formatted for r in results))
    write_all_atomic({r.path: r.formatted for r in changed})
    return Outcome(err=lines(*(f"reformatted {r.path}" for r in changed)))


# ----------------------------------------------------------------------- missions


def load_mission(path: str | Path) -> Mission:
    """A validated mission; its problems become positioned diagnostics."""
    try:
        return mission_io.load_mission(path)
    except mission_io.MissionError as error:
        raise mission_failure(error) from None


def load_events(path: str | Path) -> Events:
    """A well-formed events file (not yet checked against a mission)."""
    from toolchain.mission.events import EventsError
    from toolchain.mission.events import load_events as read

    try:
        return read(path)
    except EventsError as error:
        raise mission_failure(error) from None


def mission_failure(error: mission_io.MissionError) -> HanmlError:
    """A mission's (or events file's) problems as positioned diagnostics."""
    return HanmlError([mission_diagnostic(e) for e in error.errors])


def mission_diagnostic(error: mission_io.MissionDiagnostic) -> Diagnostic:
    span = None
    if error.line is not None:
        column = error.column or 1
        span = Span(error.file, error.line, column, error.line, column + 1)
    where = "" if span is not None else f"{error.file}: "
    prefix = f"{error.key_path}: " if error.key_path else ""
    return Diagnostic(span, f"{where}{prefix}{error.message}")
