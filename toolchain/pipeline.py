"""The pipeline: every job the CLI offers, as plain functions over files and models."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING

from toolchain import mission as mission_io
from toolchain.chronicles.model import Model, Span
from toolchain.diagnostics import Diagnostic, HanmlError
from toolchain.mission import Mission
from toolchain.plan import Plan
from toolchain.simplify import OperatorPlan

if TYPE_CHECKING:  # unified_planning is imported only when solving
    from toolchain.solve import SolveResult

ANML_SUFFIXES = (".anml",)
HDDL_SUFFIXES = (".hddl",)
LANGUAGES = ("anml", "hddl")


def _language(path: Path) -> str:
    if path.suffix.lower() in ANML_SUFFIXES:
        return "anml"
    if path.suffix.lower() in HDDL_SUFFIXES:
        return "hddl"
    raise HanmlError(
        [
            Diagnostic(
                None,
                f"{path}: unknown file type '{path.suffix}'",
                "hanml reads .anml and .hddl files",
            )
        ]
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
        raise HanmlError(
            [
                Diagnostic(
                    None,
                    f"cannot read ANML and HDDL files together: {listing}",
                    "give a domain and a problem in one language "
                    "(hanml convert translates between them)",
                )
            ]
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


def load(paths: Sequence[str | Path], language: str | None = None) -> Model:
    """Read and check files together; every semantic problem is reported at once."""
    from toolchain.chronicles.check import check

    model = parse(paths, language)
    errors = [d for d in check(model) if d.severity == "error"]
    if errors:
        raise HanmlError(errors)
    return model


def summary(model: Model) -> str:
    d, p = model.domain, model.problem
    counts = [
        (len(d.types), "type"),
        (len(d.fluents), "fluent"),
        (len(d.constants), "constant"),
        (len(d.actions), "action"),
        (len(d.tasks), "task"),
        (len(d.methods), "method"),
        (len(p.objects), "object"),
    ]
    return ", ".join(f"{n} {word}{'' if n == 1 else 's'}" for n, word in counts)


# --------------------------------------------------------------------- formatting


@dataclass(frozen=True)
class Formatted:
    path: Path
    original: str
    formatted: str

    @property
    def changed(self) -> bool:
        return self.original != self.formatted


def format_file(path: str | Path) -> Formatted:
    """The canonical form of one file (parsed alone: a domain, a problem, or both)."""
    from toolchain.anml.parser import parse_text
    from toolchain.anml.writer import write

    file = Path(path)
    if _language(file) == "hddl":
        raise HanmlError(
            [
                Diagnostic(
                    None,
                    f"{file}: hanml fmt formats ANML files, not HDDL",
                    "hanml convert FILE... --to hddl writes canonical HDDL",
                )
            ]
        )
    try:
        text = file.read_text(encoding="utf-8")
    except OSError as error:
        raise HanmlError(f"cannot read {file}: {error.strerror}") from None
    return Formatted(file, text, write(parse_text(text, str(file))))


def has_comments(text: str) -> bool:
    from toolchain.anml.parser import _skip_comments

    return _skip_comments(text) != text


def write_atomic(path: str | Path, text: str) -> None:
    """Replace ``path`` with ``text`` so that a crash leaves the old file or the new one."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        if target.exists():
            os.chmod(tmp, target.stat().st_mode & 0o777)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


# ----------------------------------------------------------------------- missions


def load_mission(path: str | Path) -> Mission:
    """A validated mission; its problems become positioned diagnostics."""
    try:
        return mission_io.load_mission(path)
    except mission_io.MissionError as error:
        raise HanmlError([_mission_diagnostic(e) for e in error.errors]) from None


def _mission_diagnostic(error: mission_io.MissionDiagnostic) -> Diagnostic:
    span = None
    if error.line is not None:
        column = error.column or 1
        span = Span(error.file, error.line, column, error.line, column + 1)
    where = "" if span is not None else f"{error.file}: "
    prefix = f"{error.key_path}: " if error.key_path else ""
    return Diagnostic(span, f"{where}{prefix}{error.message}")


def render(
    mission_path: str | Path, model: str, out_dir: str | Path, force: bool = False
) -> list[Path]:
    """Render ``model`` for a mission into OUT/domain.anml and OUT/problem.anml.

    Both files are checked before anything is written; a target that was edited by hand
    (or not made by hanml) is left alone unless ``force``. Returns the files written.
    """
    from toolchain.anml.parser import parse_text
    from toolchain.chronicles.check import check
    from toolchain.render.cohoma import MODELS, render_model
    from toolchain.render.environment import file_state

    if model not in MODELS:
        raise HanmlError(f"unknown model {model!r} (choose {' or '.join(MODELS)})")
    mission = load_mission(mission_path)
    domain, problem = render_model(mission, model, str(mission_path))
    out = Path(out_dir)
    targets = {out / "domain.anml": domain, out / "problem.anml": problem}
    rendered = parse_text(domain + problem, f"<rendered {model} model>")
    problems = check(rendered)
    if problems:  # a template bug, not the user's
        raise HanmlError(
            [Diagnostic(None, "the rendered files do not check (a template bug):"), *problems]
        )
    refused = []
    for path in targets:
        state = file_state(path)
        if state.exists and state.edited and not force:
            what = "was edited by hand" if state.rendered else "was not made by hanml render"
            refused.append(
                Diagnostic(
                    None,
                    f"{path} {what}; not overwritten",
                    "pass --force to overwrite it, or render into another directory with -o",
                )
            )
    if refused:
        raise HanmlError(refused)
    written = []
    for path, text in targets.items():
        if path.exists() and path.read_text(encoding="utf-8") == text:
            continue
        write_atomic(path, text)
        written.append(path)
    return written


def dump(model: Model) -> str:
    from toolchain.anml.dump import dump_model

    return dump_model(model)


# -------------------------------------------------------------------------- planning


@dataclass(frozen=True)
class PlanJob:
    """A solved plan, ready to present."""

    title: str
    result: SolveResult
    plan: Plan
    operator: OperatorPlan
    model: Model | None = None
    """The model that was solved (the IPC writer reads its HDDL spellings)."""


def planning_model(
    inputs: Sequence[str | Path], model: str = "optimized"
) -> tuple[Model, str, Mission | None]:
    """The checked model to plan: a mission rendered in memory, or planning files."""
    from toolchain.anml.parser import parse_sources
    from toolchain.chronicles.check import check
    from toolchain.render.cohoma import MODELS, render_model

    paths = [Path(p) for p in inputs]
    if len(paths) == 1 and paths[0].suffix.lower() == ".toml":
        if model not in MODELS:
            raise HanmlError(f"unknown model {model!r} (choose {' or '.join(MODELS)})")
        mission = load_mission(paths[0])
        domain, problem = render_model(mission, model, str(paths[0]))
        parsed = parse_sources(
            [
                (f"<{model} domain of {paths[0]}>", domain),
                (f"<{model} problem of {paths[0]}>", problem),
            ]
        )
        errors = check(parsed)
        if errors:
            raise HanmlError(
                [Diagnostic(None, "the rendered files do not check (a template bug):"), *errors]
            )
        return parsed, f"{mission.name}, {model} model", mission
    if any(p.suffix.lower() == ".toml" for p in paths):
        raise HanmlError("plan takes one mission (.toml), or planning files (domain, problem)")
    return load(paths), " + ".join(p.name for p in paths), None


def plan(
    inputs: Sequence[str | Path],
    *,
    model: str = "optimized",
    mode: str = "anytime",
    timeout: float | None = None,
    max_depth: int | None = None,
    on_plan: Callable[[Fraction, float], None] | None = None,
) -> PlanJob:
    """Render (for a mission), convert, solve with Aries and simplify.

    For a mission, the depth bound defaults to one chosen from the mission
    (:func:`toolchain.render.cohoma.depth_bound`); for planning files it is the user's.
    """
    from toolchain.simplify import simplify
    from toolchain.solve import DEFAULT_TIMEOUT, solve

    checked, title, mission = planning_model(inputs, model)
    if mission is not None and max_depth is None and mode != "first":
        from toolchain.render.cohoma import depth_bound

        max_depth = depth_bound(mission)
    result = solve(
        checked,
        mode=mode,  # type: ignore[arg-type]
        timeout=DEFAULT_TIMEOUT if timeout is None else timeout,
        max_depth=max_depth,
        on_plan=on_plan,
    ).raise_for_status()
    assert result.plan is not None
    vehicles = [v.name for v in mission.vehicles] if mission is not None else []
    mpu = mission.units.time if mission is not None else Fraction(1)
    info = {"status": result.status, "optimality": _verdict(result)}
    operator = simplify(result.plan, minutes_per_unit=mpu, vehicles=vehicles, info=info)
    return PlanJob(title, result, result.plan, operator, checked)


def _verdict(result: SolveResult) -> str:
    if result.status == "optimal":
        return "optimal" + (f" within depth {result.depth}" if result.depth is not None else "")
    if result.timed_out:
        return "best plan within the time limit; optimality not proven"
    return "a plan; optimality not proven"


def ipc_plan(job: PlanJob) -> str:
    """The plan in the IPC 2020 hierarchical format (``toolchain.ipc``; HDDL spellings)."""
    from toolchain.ipc import write_ipc

    try:
        return write_ipc(job.plan, job.model)
    except ValueError as error:
        raise HanmlError(f"the plan cannot be written in the IPC format: {error}") from None


# ------------------------------------------------------------------------ conversion

TARGET_SUFFIX = {"anml": ".anml", "hddl": ".hddl"}


def _hddl_name(stem: str, default: str) -> str:
    """A file stem as an HDDL name (``instance.1.pb`` → ``instance-1-pb``)."""
    name = re.sub(r"[^A-Za-z0-9_-]+", "-", stem).strip("-_")
    return name if name[:1].isalpha() else default


def converted(
    model: Model, to: str, sources: Sequence[Path], source_language: str
) -> dict[str, str]:
    """The files of ``model`` in language ``to``: ``domain.EXT``, and ``problem.EXT`` when
    the model has a problem. What the language cannot say is a HanmlError."""
    if to not in TARGET_SUFFIX:
        raise HanmlError(f"unknown target language {to!r} (choose anml or hddl)")
    ext = TARGET_SUFFIX[to]
    has_problem = not model.problem.is_empty
    try:
        if to == "anml":
            from toolchain.anml.writer import write_domain, write_problem

            files = {f"domain{ext}": write_domain(model.domain)}
            if has_problem:
                files[f"problem{ext}"] = write_problem(model.problem)
            return files
        from toolchain.hddl import writer as hddl

        # HDDL can only say object fluents as PDDL 3.1 object functions: keep them so; from
        # ANML write predicates (what IPC planners read)
        fluents: Literal["predicates", "functions"] = (
            "functions" if source_language == "hddl" else "predicates"
        )
        domain = _hddl_name(sources[0].stem, "domain")
        files = {f"domain{ext}": hddl.write_domain(model, domain, object_fluents=fluents)}
        if has_problem:
            problem = _hddl_name(sources[-1].stem, "problem") if len(sources) > 1 else "problem"
            files[f"problem{ext}"] = hddl.write_problem(
                model, problem, domain, object_fluents=fluents
            )
        return files
    except ValueError as error:
        raise HanmlError(
            [
                Diagnostic(
                    None,
                    f"cannot write {' + '.join(map(str, sources))} as {to.upper()}: {error}",
                    f"change the model so that {to.upper()} can say it, "
                    "or keep it in its language",
                )
            ]
        ) from None


def _check_converted(files: dict[str, str], to: str) -> None:
    """Read the written text back and check it: a failure is a writer bug, said so."""
    from toolchain.chronicles.check import check

    names = sorted(files, key=lambda n: not n.startswith("domain"))
    if to == "hddl":
        from toolchain.hddl.parser import parse_text as parse_hddl

        model = parse_hddl("".join(files[n] for n in names), "<converted HDDL>")
    else:
        from toolchain.anml.parser import parse_sources

        model = parse_sources([(f"<converted {n}>", files[n]) for n in names])
    errors = [d for d in check(model) if d.severity == "error"]
    if errors:
        raise HanmlError(
            [Diagnostic(None, f"the converted {to.upper()} does not check (a writer bug):"), *errors]
        )


def _write_all_atomic(targets: dict[Path, str]) -> None:
    """Write every target or none: all texts go to temporary files first, then each is
    renamed over its target."""
    staged: list[tuple[str, Path]] = []
    umask = os.umask(0)
    os.umask(umask)
    try:
        for target, text in targets.items():
            target.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
            staged.append((tmp, target))
            with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as handle:
                handle.write(text)
                handle.flush()
                os.fsync(handle.fileno())
            mode = target.stat().st_mode & 0o777 if target.exists() else 0o666 & ~umask
            os.chmod(tmp, mode)
        for tmp, target in staged:
            os.replace(tmp, target)
    except BaseException:
        for tmp, _ in staged:
            Path(tmp).unlink(missing_ok=True)
        raise


def convert_files(
    inputs: Sequence[str | Path],
    to: str,
    out_dir: str | Path,
    *,
    source: str | None = None,
    force: bool = False,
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
    files = converted(model, to, paths, language)
    _check_converted(files, to)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise HanmlError(
            [Diagnostic(None, f"{out} is a file", "-o names a directory (it gets domain.EXT)")]
        )
    targets = {out / name: text for name, text in files.items()}
    changed: dict[Path, str] = {}
    refused = []
    for path, text in targets.items():
        if path.is_dir():
            refused.append(Diagnostic(None, f"{path} is a directory; not overwritten"))
            continue
        if path.exists():
            try:
                same = path.read_text(encoding="utf-8") == text
            except (OSError, UnicodeDecodeError):
                same = False
            if same:
                continue
            if not force:
                refused.append(
                    Diagnostic(
                        None,
                        f"{path} exists; not overwritten (nothing was written)",
                        "pass --force to overwrite it, or convert into another directory",
                    )
                )
                continue
        changed[path] = text
    if refused:
        raise HanmlError(refused)
    _write_all_atomic(changed)
    return list(changed)
