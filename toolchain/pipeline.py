"""The pipeline: every job the CLI offers, as plain functions over files and models."""

from __future__ import annotations

import os
import re
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from toolchain import mission as mission_io
from toolchain.chronicles.model import Model, Span
from toolchain.diagnostics import Diagnostic, HanmlError, NotExpressible, read_source
from toolchain.mission import Mission
from toolchain.plan import Plan
from toolchain.simplify import OperatorPlan
from toolchain.validate import EXIT_INVALID_PLAN as EXIT_INVALID_PLAN  # for the CLI

if TYPE_CHECKING:  # unified_planning is imported only when solving
    from toolchain.mission.events import Events
    from toolchain.solve import SolveResult
    from toolchain.validate import Report, Violation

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
    text = read_source(file)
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
        else:  # mkstemp makes 0600 files; a new file gets the usual permissions
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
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
    validation: Report | None = None
    """The independent validator's verdict on the plan (toolchain.validate)."""

    @property
    def violations(self) -> tuple[Violation, ...]:
        return self.validation.violations if self.validation is not None else ()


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
    from toolchain.validate import check_plan

    validation = check_plan(checked, result.plan, minutes_per_unit=mpu)
    info: dict[str, object] = {"status": result.status, "optimality": _verdict(result)}
    if mission is not None:
        info["model"] = model  # `hanml validate MISSION PLAN.json` renders this model
    info["validated"] = validation.valid
    operator = simplify(result.plan, minutes_per_unit=mpu, vehicles=vehicles, info=info)
    return PlanJob(title, result, result.plan, operator, checked, validation)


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
    except NotExpressible as error:
        raise HanmlError(f"the plan cannot be written in the IPC format: {error}") from None


# ------------------------------------------------------------------------ validation


@dataclass(frozen=True)
class ValidationJob:
    """A plan file checked by the independent validator (toolchain.validate)."""

    title: str
    plan: Plan
    report: Report
    minutes_per_unit: Fraction


def validate_plan(
    inputs: Sequence[str | Path], plan_path: str | Path, model: str | None = None
) -> ValidationJob:
    """Check a plan file (``hanml plan --json``, or ``START: name(args) [D]`` lines) against
    a mission (rendered with ``model``, else the model the JSON records, else optimized) or
    planning files. The rules are in docs/validate.md."""
    from dataclasses import replace

    from toolchain.validate import Violation, check_plan
    from toolchain.validate.reading import read_plan

    document = read_plan(plan_path)
    chosen = model or document.model or "optimized"
    checked, title, mission = planning_model(inputs, chosen)
    unit = document.minutes_per_unit
    if mission is not None:
        if unit is not None and unit != mission.units.time:
            raise HanmlError(
                f"{plan_path}: the plan's time unit is {unit} min, the mission's "
                f"{mission.units.time} min: not a plan of this mission"
            )
        unit = mission.units.time
    plan_ = document.plan
    notes = list(document.notes)
    if document.format == "text":
        plan_, renamed = _match_case(checked, plan_)
        if renamed:
            notes.append(f"names matched ignoring case: {', '.join(renamed)}")
    if model is not None and document.model is not None and model != document.model:
        notes.append(f"the plan was made with the {document.model} model; checked with {model}")
    report = check_plan(checked, plan_, minutes_per_unit=unit or Fraction(1))
    problems = tuple(Violation("document", p) for p in document.problems)
    report = replace(
        report, violations=problems + report.violations, notes=tuple(notes) + report.notes
    )
    return ValidationJob(title, plan_, report, unit or Fraction(1))


def _match_case(model: Model, plan_: Plan) -> tuple[Plan, list[str]]:
    """IPC plans are often lower case: names unknown as written but matching one action or
    object ignoring case are read as that one."""
    from dataclasses import replace

    def index(names: Sequence[str]) -> dict[str, str]:
        lower: dict[str, list[str]] = {}
        for name in names:
            lower.setdefault(name.lower(), []).append(name)
        return {k: v[0] for k, v in lower.items() if len(v) == 1}

    action_names = {a.name for a in model.domain.actions}
    object_names = {o.name for o in model.objects}
    actions_ci, objects_ci = index(sorted(action_names)), index(sorted(object_names))
    renamed: dict[str, str] = {}

    def fix(name: str, known: set[str], lookup: dict[str, str]) -> str:
        if name in known or name.lower() not in lookup:
            return name
        renamed[name] = lookup[name.lower()]
        return lookup[name.lower()]

    actions = tuple(
        replace(
            a,
            name=fix(a.name, action_names, actions_ci),
            arguments=tuple(fix(x, object_names, objects_ci) for x in a.arguments),
        )
        for a in plan_.actions
    )
    return Plan(actions, plan_.decomposition), [f"{k} as {v}" for k, v in sorted(renamed.items())]


# ------------------------------------------------------------------------ conversion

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

            files = {f"domain{ext}": write_domain(model.domain)}
            if has_problem:
                files[f"problem{ext}"] = write_problem(model.problem)
            return files
        from toolchain.hddl import writer as hddl

        fluents: Literal["predicates", "functions"] = (
            "functions"
            if object_fluents == "functions"
            or (object_fluents is None and source_language == "hddl")
            else "predicates"
        )
        domain = _hddl_name(sources[0].stem, "domain")
        files = {f"domain{ext}": hddl.write_domain(model, domain, object_fluents=fluents)}
        if has_problem:
            problem = _hddl_name(sources[-1].stem, "problem") if len(sources) > 1 else "problem"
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
            [
                Diagnostic(None, f"the converted {to.upper()} does not check (a writer bug):"),
                *errors,
            ]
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


# ------------------------------------------------------------------------ replanning


@dataclass(frozen=True)
class NextMission:
    """The next mission, written by :func:`replan` or :func:`advance`: what changed, and
    notes for the operator (an edge explored again, actions still running)."""

    path: Path
    mission: Mission
    changes: tuple[str, ...]
    notes: tuple[str, ...] = ()


def _same_file(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return a.resolve() == b.resolve()


def _check_next_output(out: Path, inputs: dict[str, Path], force: bool) -> None:
    """Never the inputs (not even with --force); an existing file only with --force."""
    for what, path in inputs.items():
        if _same_file(out, path):
            raise HanmlError(
                [
                    Diagnostic(
                        None,
                        f"{out} is the {what}; not overwritten (nothing was written)",
                        "write the next mission to a new file with -o: inputs are never "
                        "overwritten, even with --force",
                    )
                ]
            )
    if out.is_dir():
        raise HanmlError(
            [Diagnostic(None, f"{out} is a directory", "-o names the next mission's file")]
        )
    if out.exists() and not force:
        raise HanmlError(
            [
                Diagnostic(
                    None,
                    f"{out} exists; not overwritten (nothing was written)",
                    "pass --force to overwrite it, or choose another file with -o",
                )
            ]
        )


def _write_next(out: Path, mission: Mission, header: Sequence[str]) -> None:
    text = "".join(f"# {line}\n" for line in header) + "\n" + mission_io.to_toml(mission)
    write_atomic(out, text)


def load_events(path: str | Path) -> Events:
    """A well-formed events file (not yet checked against a mission)."""
    from toolchain.mission.events import EventsError
    from toolchain.mission.events import load_events as read

    try:
        return read(path)
    except EventsError as error:
        raise HanmlError([_mission_diagnostic(e) for e in error.errors]) from None


def replan(
    mission_path: str | Path,
    events_path: str | Path,
    out: str | Path,
    *,
    name: str | None = None,
    force: bool = False,
) -> NextMission:
    """Apply an events file to a mission and write the next mission to ``out`` (never over
    an input; over an existing file only with ``force``). Nothing is written on error."""
    from toolchain.mission.events import EventsError, apply_events

    target = Path(out)
    inputs = {"input mission": Path(mission_path), "events file": Path(events_path)}
    _check_next_output(target, inputs, force)
    mission = load_mission(mission_path)
    events = load_events(events_path)
    try:
        applied = apply_events(mission, events, name)
    except EventsError as error:
        raise HanmlError([_mission_diagnostic(e) for e in error.errors]) from None
    header = [
        f"{applied.mission.name}: made by `hanml replan {mission_path} {events_path}`.",
        "Format: docs/mission.md.",
    ]
    _write_next(target, applied.mission, header)
    return NextMission(target, applied.mission, applied.changes, applied.notes)


def _json_problem(path: Path, where: str, message: str) -> HanmlError:
    return HanmlError(
        [
            Diagnostic(
                None,
                f"{path}: {where}: {message}" if where else f"{path}: {message}",
                "PLAN.json is what `hanml plan MISSION.toml --json` prints (docs/plan.md)",
            )
        ]
    )


def _json_number(value: object) -> Fraction | None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    return Fraction(str(value))


def load_plan_json(path: str | Path) -> tuple[Plan, Fraction]:
    """The raw plan of a ``hanml plan --json`` document (its ``plan`` part, else the actions
    behind the operator steps) and the minutes per time unit; problems are clear errors."""
    import json

    from toolchain.plan import plan_from_json

    file = Path(path)
    text = read_source(file)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        span = Span(str(file), error.lineno, error.colno, error.lineno, error.colno + 1)
        raise HanmlError([Diagnostic(span, f"invalid JSON: {error.msg}")]) from None
    if not isinstance(data, dict):
        raise _json_problem(file, "", "expected a JSON object")
    unit = _json_number(data.get("unit_minutes", 1))
    if unit is None or unit <= 0:
        raise _json_problem(file, "unit_minutes", "expected a positive number")
    raw: list[tuple[str, object]]
    if "plan" in data:
        part = data["plan"]
        actions = part.get("actions") if isinstance(part, dict) else None
        if not isinstance(actions, list):
            raise _json_problem(file, "plan", "expected an object with an array 'actions'")
        raw = [(f"plan.actions[{i}]", a) for i, a in enumerate(actions)]
    elif isinstance(data.get("vehicles"), list):
        raw = []
        for i, vehicle in enumerate(data["vehicles"]):
            steps = vehicle.get("steps") if isinstance(vehicle, dict) else None
            if not isinstance(steps, list):
                raise _json_problem(file, f"vehicles[{i}]", "expected an object with 'steps'")
            for j, step in enumerate(steps):
                behind = step.get("actions") if isinstance(step, dict) else None
                if not isinstance(behind, list):
                    where = f"vehicles[{i}].steps[{j}]"
                    raise _json_problem(file, where, "expected an object with 'actions'")
                raw += [(f"vehicles[{i}].steps[{j}].actions[{k}]", a) for k, a in enumerate(behind)]
    else:
        raise _json_problem(file, "", "no 'plan' (nor 'vehicles'): not a plan document")
    checked = []
    for where, action in raw:
        if not isinstance(action, dict):
            raise _json_problem(file, where, "expected an object")
        for key in ("name", "args", "start", "end"):
            if key not in action:
                raise _json_problem(file, where, f"missing key '{key}'")
        start, end = _json_number(action["start"]), _json_number(action["end"])
        if not isinstance(action["name"], str):
            raise _json_problem(file, f"{where}.name", "expected a string")
        args = action["args"]
        if not (isinstance(args, list) and all(isinstance(a, str) for a in args)):
            raise _json_problem(file, f"{where}.args", "expected an array of strings")
        if start is None or end is None or end < start:
            raise _json_problem(file, where, "expected numbers 'start' ≤ 'end'")
        checked.append({**action, "id": where})  # ids only name the action in messages
    return plan_from_json({"actions": checked}), unit


def advance(
    mission_path: str | Path,
    plan_path: str | Path,
    until: Fraction | float,
    out: str | Path,
    *,
    name: str | None = None,
    force: bool = False,
) -> NextMission:
    """The mission after the plan (``hanml plan --json``) has run until minute ``until``,
    written to ``out`` (the rules are in toolchain/mission/advance.py and docs/mission.md)."""
    from toolchain.mission.advance import Activity, AdvanceError
    from toolchain.mission.advance import advance as run
    from toolchain.plan import fmt_time
    from toolchain.simplify import clean_times

    minute = until if isinstance(until, Fraction) else Fraction(str(until))
    if minute < 0:
        raise HanmlError(
            [
                Diagnostic(
                    None,
                    f"--until must be a minute ≥ 0, got {fmt_time(minute)}",
                    "--until T: minutes from the plan's start",
                )
            ]
        )
    target = Path(out)
    inputs = {"input mission": Path(mission_path), "plan file": Path(plan_path)}
    _check_next_output(target, inputs, force)
    mission = load_mission(mission_path)
    plan_, unit = load_plan_json(plan_path)
    if unit != mission.units.time:
        raise _json_problem(
            Path(plan_path),
            "unit_minutes",
            f"the plan's time unit is {unit} min, the mission's {mission.units.time} min: "
            "not a plan of this mission",
        )
    activities = []
    for action in plan_.actions:
        start, end = clean_times(action)
        activities.append(
            Activity(action.name, action.arguments, start * unit, end * unit, action.id)
        )
    try:
        advanced = run(mission, activities, minute, source=str(plan_path), name=name)
    except AdvanceError as error:
        raise HanmlError([_mission_diagnostic(e) for e in error.errors]) from None
    notes = list(advanced.notes)
    if minute > advanced.plan_end:
        notes.append(
            f"minute {fmt_time(minute)} is past the plan's end "
            f"(minute {fmt_time(advanced.plan_end)}): "
            "the state at its end"
        )
    header = [
        f"{advanced.mission.name} at minute {fmt_time(minute)} of {plan_path}: "
        "made by `hanml advance`.",
        "Format: docs/mission.md.",
    ]
    _write_next(target, advanced.mission, header)
    return NextMission(target, advanced.mission, advanced.changes, tuple(notes))


# -------------------------------------------------------------------------- reports


def show(
    mission_path: str | Path,
    plan_path: str | Path | None,
    out: str | Path,
    force: bool = False,
) -> Path:
    """Draw the mission's map (and the plan's timelines) into ``out`` (.html or .svg).

    The plan is the JSON of ``hanml plan --json``, checked against the mission. ``out`` is
    written atomically, never over an input, and over an existing file only with ``force``.
    """
    from toolchain.report import REPORT_FORMATS, read_plan

    target = Path(out)
    suffix = target.suffix.lower()
    if suffix not in REPORT_FORMATS:
        raise HanmlError(
            [
                Diagnostic(
                    None,
                    f"{target}: unknown report format '{target.suffix}'",
                    "name the output report.html (a page) or report.svg (one picture)",
                )
            ]
        )
    inputs = [Path(mission_path)] + ([Path(plan_path)] if plan_path is not None else [])
    for path in inputs:
        if target.exists() and path.exists() and os.path.samefile(target, path):
            raise HanmlError(f"{target} is an input; not overwritten (choose another -o)")
    if target.is_dir():
        raise HanmlError(f"{target} is a directory; -o names the report file")
    if target.exists() and not force:
        raise HanmlError(
            [
                Diagnostic(
                    None,
                    f"{target} exists; not overwritten",
                    "pass --force to overwrite it, or choose another file with -o",
                )
            ]
        )
    mission = load_mission(mission_path)
    plan = read_plan(plan_path, mission) if plan_path is not None else None
    write_atomic(target, REPORT_FORMATS[suffix](mission, plan))
    return target


PLAN_FORMATS = ("text", "json", "raw", "ipc")


def plan_text(job: PlanJob, output_format: str = "text") -> str:
    """A solved plan as the CLI prints it: text timelines, the HMI's JSON, the raw plan or
    the IPC format (:data:`PLAN_FORMATS`)."""
    from toolchain import present

    if output_format == "ipc":
        return ipc_plan(job)
    if output_format == "json":
        return present.json_text(job.operator, job.plan)
    if output_format == "raw":
        return present.raw_text(job.plan)
    if output_format == "text":
        return present.text(job.operator, f"Plan for {job.title}")
    raise HanmlError(f"unknown format {output_format!r} ({', '.join(PLAN_FORMATS)})")


def minutes(value: Fraction) -> str:
    """A time in minutes as the operator reads it (``mm:ss``)."""
    from toolchain.present import clock

    return clock(value)
