"""Jobs on missions: rendering their planning files, the next mission (``replan``,
``advance``) and the report (``show``); every output goes through :mod:`toolchain.files`."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path

from toolchain import mission as mission_io
from toolchain.diagnostics import Diagnostic, HanmlError, fail
from toolchain.files import check_targets, one_line, write_files
from toolchain.mission import Mission
from toolchain.pipeline.planning import ModelChoice, mission_model, model_name, rendered
from toolchain.pipeline.sources import (
    load_events,
    load_mission,
    mission_diagnostic,
    mission_failure,
)


def _render_protected(path: Path) -> str | None:
    """A rendered file nobody edited may be replaced; anything else needs --force."""
    from toolchain.render.environment import file_state

    state = file_state(path)
    if not state.edited:
        return None
    return "was edited by hand" if state.rendered else "was not made by hanml render"


def render_model(mission_path: str | Path, model: str | None) -> ModelChoice:
    """The model ``render`` writes for a mission: ``model`` if given, else the default
    (:func:`toolchain.pipeline.planning.mission_model`, with its note when it falls back)."""
    if model is not None:
        return ModelChoice(model_name(model))
    return mission_model(load_mission(mission_path), None, "rendered")


def render(
    mission_path: str | Path, model: str, out_dir: str | Path, force: bool = False
) -> list[Path]:
    """Render ``model`` for a mission into OUT/domain.anml and OUT/problem.anml.

    Both files are checked before anything is written; a target that was edited by hand
    (or not made by hanml) is left alone unless ``force``. Returns the files written.
    """
    model_name(model)
    mission = load_mission(mission_path)
    domain, problem, _ = rendered(mission, Path(mission_path), model)
    out = Path(out_dir)
    return write_files(
        {out / "domain.anml": domain, out / "problem.anml": problem},
        force=force,
        elsewhere="render into another directory with -o",
        protected=_render_protected,
    )


# ------------------------------------------------------------------------ replanning


@dataclass(frozen=True)
class NextMission:
    """The next mission, written by :func:`replan` or :func:`advance`: what changed, and
    notes for the operator (an edge explored again, actions still running)."""

    path: Path
    mission: Mission
    changes: tuple[str, ...]
    notes: tuple[str, ...] = ()


def _write_next(
    out: Path, mission: Mission, header: Sequence[str], inputs: dict[str, Path]
) -> None:
    """Write the next mission, once it reads back as itself (a name that TOML cannot hold,
    such as one with a lone surrogate from a non-UTF-8 command line, is refused)."""
    text = "".join(f"# {one_line(line)}\n" for line in header) + "\n"
    try:
        text += mission_io.to_toml(mission)
        text.encode("utf-8")
        same = mission_io.parse_mission(text, str(out)) == mission
    except (UnicodeEncodeError, mission_io.MissionError):
        same = False
    if not same:
        raise HanmlError(
            [
                Diagnostic(
                    None,
                    f"the next mission cannot be written so that it reads back the same "
                    f"(its name '{one_line(mission.name)}'?); nothing was written",
                    "choose a plain name with --name",
                )
            ]
        )
    write_files({out: text}, force=True, inputs=inputs)  # --force was checked before the work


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
    inputs = {"the mission": Path(mission_path), "the events file": Path(events_path)}
    check_targets([target], force=force, inputs=inputs)
    mission = load_mission(mission_path)
    events = load_events(events_path)
    try:
        applied = apply_events(mission, events, name)
    except EventsError as error:
        raise mission_failure(error) from None
    header = [
        f"{applied.mission.name}: made by `hanml replan {mission_path} {events_path}`.",
        "Format: docs/mission.md.",
    ]
    _write_next(target, applied.mission, header, inputs)
    return NextMission(target, applied.mission, applied.changes, applied.notes)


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
    from toolchain.document import path_text, read_json_file
    from toolchain.mission.advance import Activity, AdvanceError
    from toolchain.mission.advance import advance as run
    from toolchain.plan import fmt_time
    from toolchain.simplify import clean_times

    minute = until if isinstance(until, Fraction) else Fraction(str(until))
    if minute < 0:
        raise fail(
            f"--until must be a minute ≥ 0, got {fmt_time(minute)}",
            "--until T: minutes from the plan's start",
        )
    target = Path(out)
    inputs = {"the mission": Path(mission_path), "the plan file": Path(plan_path)}
    check_targets([target], force=force, inputs=inputs)
    mission = load_mission(mission_path)
    document = read_json_file(plan_path)
    if document.problems:
        raise HanmlError([document.locator.error(("vehicles",), p) for p in document.problems])
    unit = document.time_unit(mission.units.time)
    activities = []
    located = {}  # each activity's place in the file, to position what is wrong with it
    for action, where in zip(document.plan.actions, document.where, strict=True):
        start, end = clean_times(action)
        ref = path_text(where)
        located[ref] = where
        activities.append(Activity(action.name, action.arguments, start * unit, end * unit, ref))
    charges = None
    if mission.batteries:  # the levels at `minute`: every change made by then
        charges = {
            robot: _level_at(points, minute)
            for robot, points in charge_levels(mission_path, plan_path).items()
            if points
        }
    try:
        advanced = run(
            mission, activities, minute, source=str(plan_path), name=name, charges=charges
        )
    except AdvanceError as error:
        raise HanmlError(
            document.locator.error(located[e.key_path], e.message)
            if e.key_path in located
            else mission_diagnostic(e)
            for e in error.errors
        ) from None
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
    _write_next(target, advanced.mission, header, inputs)
    return NextMission(target, advanced.mission, advanced.changes, tuple(notes))


# -------------------------------------------------------------------------- reports


def charge_levels(
    mission_path: str | Path, plan_path: str | Path
) -> dict[str, tuple[tuple[Fraction, Fraction, bool], ...]]:
    """Each robot's battery levels over the plan, (minute, level after, whether the change
    is at an action's start), as the validator computes them on the chronicles of the
    mission's model (the plan's actions, not its drawn steps); minutes are the operator's
    (an action's cleaned start or end, docs/plan.md)."""
    from toolchain.pipeline.planning import validate_plan
    from toolchain.simplify import clean_times

    job = validate_plan([mission_path], plan_path)
    unit = job.minutes_per_unit
    actions = {a.id: a for a in job.plan.actions}
    out: dict[str, tuple[tuple[Fraction, Fraction, bool], ...]] = {}
    for robot, levels in job.report.charges.items():
        points = []
        for time, level, owner in levels:
            action = actions.get(owner)
            at_start = False
            if action is not None:
                start, end = clean_times(action)
                at_start = time == action.start
                time = start if at_start else end
            points.append((time * unit, level, at_start))
        out[robot] = tuple(points)
    return out


def _level_at(points: Sequence[tuple[Fraction, Fraction, bool]], minute: Fraction) -> int:
    """The level once the plan has run until ``minute``: a use at an action's start counts
    once the action has started (before ``minute``), a recharge once it has ended."""
    level = points[0][1]
    for time, value, at_start in points:
        if time < minute or (time == minute and not at_start):
            level = value
    return int(level)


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
        raise fail(
            f"{target}: unknown report format '{target.suffix}'",
            "name the output report.html (a page) or report.svg (one picture)",
        )
    inputs = {"the mission": Path(mission_path)}
    if plan_path is not None:
        inputs["the plan file"] = Path(plan_path)
    check_targets([target], force=force, inputs=inputs)
    mission = load_mission(mission_path)
    plan = read_plan(plan_path, mission) if plan_path is not None else None
    if plan is not None and plan_path is not None and mission.batteries:
        levels = charge_levels(mission_path, plan_path)
        charges = {r: tuple((float(t), float(v)) for t, v, _ in p) for r, p in levels.items()}
        plan = replace(plan, charges=charges)
    write_files({target: REPORT_FORMATS[suffix](mission, plan)}, force=True, inputs=inputs)
    return target
