"""Planning jobs: the model to plan, solving with Aries, the independent validator on the
planner's plan and on the user's plan files, and what ``plan`` and ``validate`` print."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING

from toolchain.chronicles.model import Model
from toolchain.diagnostics import Diagnostic, HanmlError, NotExpressible
from toolchain.mission import Mission
from toolchain.pipeline.outcome import Outcome, lines
from toolchain.pipeline.sources import load, load_mission
from toolchain.plan import Plan, fmt_time
from toolchain.simplify import OperatorPlan
from toolchain.validate import EXIT_INVALID_PLAN

if TYPE_CHECKING:  # unified_planning is imported only when solving
    from toolchain.objective import CriterionResult, Job
    from toolchain.pipeline.objectives import Solved
    from toolchain.pipeline.routing import RouteRun
    from toolchain.reformulate import Optimization
    from toolchain.render.cohoma import ModelName
    from toolchain.solve import SolveResult
    from toolchain.validate import Report, Violation
    from toolchain.validate.minimal import Removal

PLAN_FORMATS = ("text", "json", "raw", "ipc")
DEFAULT_MODEL = "route"
"""A mission's model when ``--model`` is not given: the route model (docs/model.md, "The
route model"), the fastest and the only one with certified verdicts on missions of the
challenge's size ..."""
FALLBACK_MODEL = "optimized"
"""... and the paper's optimized model where the route model cannot plan the mission
(:func:`toolchain.routes.choose.unsupported`), with a note that says why. It is also the
model a plan file that names none is checked against (``validate``): it reads the objective
as a final condition, so it judges a plan without a decomposition completely."""
MINIMAL_CHECK_LIMIT = 40
"""``validate`` on planning files checks minimality up to this many actions (each removal
is a full validation; missions are always checked)."""


@dataclass(frozen=True)
class PlanJob:
    """A solved plan, ready to present."""

    title: str
    result: SolveResult | None
    """Aries's result (None: the route model's first plan was already proven optimal, or
    ``--mode first`` asked for it)."""
    plan: Plan
    operator: OperatorPlan
    model: Model | None = None
    """The model that was solved (the IPC writer reads its HDDL spellings)."""
    validation: Report | None = None
    """The independent validator's verdict on the plan (toolchain.validate)."""
    optimization: Optimization | None = None
    """With ``--optimize``: the rewrite that was solved (``plan`` is mapped back from it)."""
    own_validation: Report | None = None
    """With ``--optimize``: the verdict on the planner's plan in the optimized model."""
    route: RouteRun | None = None
    """The route model's routes, bounds and verdict (toolchain.pipeline.routing)."""
    removed: tuple[Removal, ...] = ()
    """What was removed from the planner's plan to make it minimal (``plan`` is the rest)."""
    criteria: tuple[CriterionResult, ...] = ()
    """The mission's criteria, when it has more than the makespan (toolchain/objective.py)."""
    mission: Mission | None = None

    @property
    def violations(self) -> tuple[Violation, ...]:
        return self.validation.violations if self.validation is not None else ()


def template_bug(errors: Sequence[Diagnostic]) -> HanmlError:
    return HanmlError(
        [Diagnostic(None, "the rendered files do not check (a template bug):"), *errors]
    )


def model_name(model: str) -> ModelName:
    """A model the templates know (natural, optimized or route), else a HanmlError."""
    from toolchain.render.cohoma import MODELS

    for known in MODELS:
        if model == known:
            return known
    raise HanmlError(f"unknown model {model!r} (choose {', '.join(MODELS[:-1])} or {MODELS[-1]})")


@dataclass(frozen=True)
class ModelChoice:
    """The model a mission is planned (or rendered) with, and why when it is not the one
    asked for."""

    name: str
    note: str | None = None


def mission_model(mission: Mission, model: str | None, done: str = "planned") -> ModelChoice:
    """``model`` if given (checked), else :data:`DEFAULT_MODEL`, or :data:`FALLBACK_MODEL`
    with a one-line note (``route model: <reason>; planned with the optimized model``) when
    the route model cannot plan the mission."""
    if model is not None:
        return ModelChoice(model_name(model))
    from toolchain.routes.choose import unsupported

    why = unsupported(mission)
    if why is None:
        return ModelChoice(DEFAULT_MODEL)
    return ModelChoice(
        FALLBACK_MODEL, f"{DEFAULT_MODEL} model: {why}; {done} with the {FALLBACK_MODEL} model"
    )


def rendered(
    mission: Mission,
    mission_path: Path,
    model: str,
    symmetry: bool = True,
    *,
    counted: Sequence[str] = (),
    kept: frozenset[Job] = frozenset(),
) -> tuple[str, str, Model]:
    """A mission rendered with ``model`` (a known one) and the counters ``counted`` (the
    integer fluents of further criteria, :func:`toolchain.render.cohoma.counters`; none for
    the makespan's solve): the domain's and the problem's text, and their checked model (a
    problem in it is a template bug). ``symmetry`` False: the
    route model without its symmetry breaking (every robot may meet every need it can), the
    judge of plans, whoever made them (``validate``: an operator may give a job to an
    identical robot).

    The same mission, model and hanml give the same result: it is kept in the cache
    (:mod:`toolchain.cache`, keyed on the mission's content), and a run that finds it there
    neither renders, nor parses, nor checks again (the route model is rendered each time)."""
    if model == "route":
        from toolchain.pipeline.routing import rendered_route
        from toolchain.routes.choose import choose

        choice = choose(mission, symmetry=symmetry)
        if mission.minimize[1:]:  # the routes a further criterion may take (its plans')
            from toolchain.pipeline.routing import widened

            choice = widened(choice)
        return rendered_route(mission, mission_path, choice, counted=counted, kept=kept)
    from toolchain.cache import cached
    from toolchain.objective import sorted_jobs
    from toolchain.render import DOMAINS

    name = model_name(model)

    def compute() -> tuple[str, str, Model]:
        from toolchain.anml.parser import parse_sources
        from toolchain.chronicles.check import check
        from toolchain.render.cohoma import render_model

        domain, problem = render_model(mission, name, str(mission_path), counted=counted, kept=kept)
        parsed = parse_sources(
            [
                (f"<{model} domain of {mission_path}>", domain),
                (f"<{model} problem of {mission_path}>", problem),
            ]
        )
        errors = check(parsed)
        if errors:
            raise template_bug(errors)
        return domain, problem, parsed

    return cached(
        "rendered",
        (repr(mission), str(mission_path), name, ",".join(counted), repr(sorted_jobs(kept))),
        compute,
        templates=DOMAINS,
        libraries=("jinja2", "lark", "networkx"),
    )


def planning_model(
    inputs: Sequence[str | Path], model: str = FALLBACK_MODEL, symmetry: bool = True
) -> tuple[Model, str, Mission | None]:
    """The checked model to plan: a mission rendered in memory (``symmetry``: see
    :func:`rendered`), or planning files."""
    paths = [Path(p) for p in inputs]
    if len(paths) == 1 and paths[0].suffix.lower() == ".toml":
        model_name(model)
        mission = load_mission(paths[0])
        checked = rendered(mission, paths[0], model, symmetry)[2]
        return checked, f"{mission.name}, {model} model", mission
    if any(p.suffix.lower() == ".toml" for p in paths):
        raise HanmlError("plan takes one mission (.toml), or planning files (domain, problem)")
    return load(paths), " + ".join(p.name for p in paths), None


def plan(
    inputs: Sequence[str | Path],
    *,
    model: str | None = None,
    mode: str = "anytime",
    timeout: float | None = None,
    max_depth: int | None = None,
    on_plan: Callable[[Fraction, float], None] | None = None,
    started: float | None = None,
    optimize: bool = False,
    on_bound: Callable[[Fraction], None] | None = None,
    previous: Plan | None = None,
) -> PlanJob:
    """Render (for a mission), convert, solve with Aries, validate and simplify.

    For a mission, the model defaults to :func:`mission_model`'s choice (with ``optimize``:
    the optimized model, a rewrite of planning files); for planning files it is unused.
    For a mission, the depth bound defaults to one chosen from the mission
    (:func:`toolchain.render.cohoma.depth_bound`); for planning files it is the user's.
    The time limit counts from ``started`` (``time.monotonic()``; default: now), reading and
    converting included.
    With ``optimize`` the model is rewritten by :mod:`toolchain.reformulate` first, the
    optimized model is solved (within the depth bound, of that model) and its plan is
    mapped back and validated against the original model.
    The route model plans a mission its own way (:mod:`toolchain.pipeline.routing`);
    ``on_bound`` hears its lower bound.
    ``previous``: the plan made before for a mission (replanning): the changes from it are
    minimized right after the makespan (docs/mission.md, "objective").
    """
    import time

    started = time.monotonic() if started is None else started
    note = None
    loaded = None  # the mission, read once
    if model is None:
        model = FALLBACK_MODEL
        if _mission_input(inputs) and not optimize:
            loaded = load_mission(Path(inputs[0]))
            choice = mission_model(loaded, None)
            model, note = choice.name, choice.note
    if model == "route" and _mission_input(inputs):
        from toolchain.pipeline.routing import route_job

        if optimize:
            raise HanmlError("--optimize rewrites planning files; the route model is not one")
        if max_depth is not None:
            raise HanmlError(
                "--max-depth bounds the decomposition of the paper's models (--model natural "
                "or optimized); the route model's depth is the same for every route, so it "
                "takes no bound"
            )
        return route_job(
            Path(inputs[0]), mode, timeout, on_plan, on_bound, started, loaded, previous
        )
    # unified_planning and the Aries client only now: the route model may need neither
    from toolchain.simplify import simplify
    from toolchain.solve import DEFAULT_TIMEOUT, EXIT_UNSOLVABLE, solve
    from toolchain.validate import check_plan
    from toolchain.validate.minimal import minimize

    checked, title, mission = planning_model(inputs, model)
    kept: frozenset[Job] = frozenset()
    if mission is not None and previous is not None:
        from toolchain.objective import with_changes

        mission, kept = with_changes(mission, previous)
    further = mission.minimize[1:] if mission is not None and mode != "first" else ()
    if mission is not None and max_depth is None and mode != "first":
        from toolchain.render.cohoma import depth_bound

        max_depth = depth_bound(mission, model)  # type: ignore[arg-type]
    optimization = None
    target = checked
    if optimize:
        from toolchain.pipeline.optimizing import reformulated

        optimization = reformulated(checked)
        target = optimization.model
        title += ", optimized by hanml"
        further = ()  # the further criteria are the CoHoMa models' counters
    if timeout is None:  # the default limit is per criterion; a given one is the total
        timeout = DEFAULT_TIMEOUT * (1 + len(further))
    result = solve(
        target,
        mode=mode,  # type: ignore[arg-type]
        timeout=timeout,
        max_depth=max_depth,
        on_plan=on_plan,
        started=started,
    )
    limit = battery_limit(mission, model)
    if result.status == "unsolvable" and limit is not None:
        raise HanmlError(
            [Diagnostic(None, f"{result.message}, {limit}", "raise the depth bound (--max-depth)")],
            exit_code=EXIT_UNSOLVABLE,
        )
    if result.status == "unsolvable" and checked.inexact:
        raise HanmlError(
            f"no plan for hanml's encoding of these files; that is no proof: {checked.inexact}",
            exit_code=EXIT_UNSOLVABLE,
        )
    result.raise_for_status()
    assert result.plan is not None
    vehicles = [v.name for v in mission.vehicles] if mission is not None else []
    mpu = mission.units.time if mission is not None else Fraction(1)
    plan_, own = result.plan, None
    if optimization is not None:
        own = check_plan(target, result.plan, minutes_per_unit=mpu)
        plan_ = optimization.map_back(result.plan)
    validation = check_plan(checked, plan_, minutes_per_unit=mpu)
    verdict = _verdict(result) + (" of the optimized model" if optimization is not None else "")
    if limit is not None and result.status == "optimal":
        verdict += f", {limit}"
    makespan_proven = result.status == "optimal"
    solved: tuple[Solved, ...] = ()
    if mission is not None and further and validation.valid:
        from toolchain.objective import Distances
        from toolchain.pipeline.objectives import lexicographic, scope_of
        from toolchain.render.cohoma import counters

        distances = Distances(mission, complete=model != "natural", kept=kept)
        lex = lexicographic(
            mission,
            plan_,
            rendered(mission, Path(inputs[0]), model, counted=counters(mission), kept=kept)[2],
            distances,
            mode=mode,
            deadline=started + timeout,
            max_depth=max_depth,
            scope=scope_of(distances, relative=battery_limit(mission, model) or ""),
        )
        solved = lex.solved
        if lex.model is not None:
            plan_, checked = lex.plan, lex.model  # job.result stays the makespan's solve
            validation = check_plan(checked, plan_, minutes_per_unit=mpu)
    removed: tuple[Removal, ...] = ()
    if validation.valid and mission is not None:  # no wasted step: what can go goes
        plan_, removed = minimize(checked, plan_, minutes_per_unit=mpu)
        if removed:
            validation = check_plan(checked, plan_, minutes_per_unit=mpu)
    info: dict[str, object] = {
        "status": "optimal" if makespan_proven else result.status,
        "optimality": verdict,
    }
    if mission is not None:
        info["model"] = model  # `hanml validate MISSION PLAN.json` renders this model
    if note is not None:
        info["note"] = note  # why the default model is not the route model
    info["validated"] = validation.valid
    if result.sequential:
        info["sequential"] = True  # a non-temporal problem: the i-th action at time i
    criteria: tuple[CriterionResult, ...] = ()
    if solved:
        from toolchain.objective import Distances
        from toolchain.pipeline.objectives import criteria_of

        assert mission is not None
        lengths = Distances(mission, complete=model != "natural", kept=kept)
        criteria = criteria_of(lengths, plan_, makespan_proven, verdict, solved)
        info["criteria"] = [c.to_json(mission) for c in criteria]
    operator = simplify(plan_, minutes_per_unit=mpu, vehicles=vehicles, info=info)
    return PlanJob(
        title,
        result,
        plan_,
        operator,
        checked,
        validation,
        optimization,
        own,
        removed=removed,
        criteria=criteria,
        mission=mission,
    )


def battery_limit(mission: Mission | None, model: str) -> str | None:
    """What the optimized model's verdicts are relative to on a battery mission: its robots
    move in one complete-graph move, with at most one recharge on the way (docs/model.md,
    "Batteries"); None when nothing is left out."""
    from toolchain.render.cohoma import has_batteries

    if mission is None or model != "optimized" or not has_batteries(mission):
        return None
    return "among plans with at most one recharge between two steps of a robot"


def _mission_input(inputs: Sequence[str | Path]) -> bool:
    return len(inputs) == 1 and Path(inputs[0]).suffix.lower() == ".toml"


def _verdict(result: SolveResult) -> str:
    if result.untimed:
        return "untimed: the search ends at the first plan; plan length not minimized"
    if result.status == "optimal":
        return "optimal" + (f" within depth {result.depth}" if result.depth is not None else "")
    if result.timed_out:
        return "best plan within the time limit; optimality not proven"
    if result.final_crash:
        return "best plan before Aries crashed; optimality not proven"
    return "a plan; optimality not proven"


def ipc_plan(job: PlanJob) -> str:
    """The plan in the IPC 2020 hierarchical format (``toolchain.ipc``; HDDL spellings)."""
    from toolchain.ipc import write_ipc

    try:
        return write_ipc(job.plan, job.model)
    except NotExpressible as error:
        raise HanmlError(f"the plan cannot be written in the IPC format: {error}") from None


def output_format(chosen: str | None, *, json: bool = False, raw: bool = False) -> str:
    """The one output format of ``--format`` and its aliases ``--json`` (``--format json``)
    and ``--raw`` (``--format raw``): text by default; two different choices are an error."""
    if chosen is not None and chosen not in PLAN_FORMATS:
        raise HanmlError(f"unknown --format {chosen!r} ({', '.join(PLAN_FORMATS)})")
    aliases = [name for name, on in (("json", json), ("raw", raw)) if on]
    choices = {*aliases, *([chosen] if chosen is not None else [])}
    if len(choices) > 1:
        raise HanmlError("choose one of --format, --json and --raw")
    return choices.pop() if choices else "text"


def plan_text(job: PlanJob, output_format: str = "text") -> str:
    """A solved plan as the CLI prints it: text timelines, the HMI's JSON, the raw plan or
    the IPC format (:data:`PLAN_FORMATS`)."""
    from toolchain import document, present

    if output_format == "ipc":
        return ipc_plan(job)
    if output_format == "json":
        return document.json_text(job.operator, job.plan)
    if output_format == "raw":
        return present.raw_text(job.plan) + _removed_text(job)
    if output_format == "text":
        text = present.text(job.operator, f"Plan for {job.title}")
        if job.mission is not None:
            text += lines(*(c.line(job.mission) for c in job.criteria[1:]))
        return text
    raise HanmlError(f"unknown format {output_format!r} ({', '.join(PLAN_FORMATS)})")


def _removed_text(job: PlanJob) -> str:
    """``--raw``: what the planner's plan had that was removed (docs/plan.md, "No wasted
    step")."""
    if not job.removed:
        return ""
    out = ["removed (not needed: the plan stays valid with the same makespan without them):"]
    for removal in job.removed:
        for action in sorted(removal.actions, key=lambda a: (a.start, a.id)):
            span = f"[{fmt_time(action.duration)}]"
            out.append(f"  {float(action.start):8.2f}  {action.id}: {action.call}  {span}")
        if removal.node is not None:
            out.append(f"  with the step {removal.node}, which {removal.kept} replaces")
    return lines(*out)


def plan_output(job: PlanJob, output_format: str = "text") -> Outcome:
    """What ``hanml plan`` prints. A planner plan the independent validator rejects is never
    shown as a plan: the violations go to stderr and the exit code is EXIT_INVALID_PLAN (8);
    with ``raw`` the planner's plan is printed first, for whoever debugs it. Text and raw
    plans end with the validator's verdict (JSON carries ``validated``; IPC is strict)."""
    if job.violations:
        count = len(job.violations)
        err = [
            f"error: the planner's plan is invalid ({count} violation{'s' if count > 1 else ''}):"
        ]
        err += [f"  - {v.message}" for v in job.violations[:10]]
        if count > 10:
            err.append(f"  ... and {count - 10} more")
        if job.optimization is not None and job.own_validation is not None:
            if job.own_validation.valid:
                cause = "a wrong rewrite of the optimizer (a bug in hanml's reformulate)"
            else:
                cause = "invalid in the optimized model too: a bug in Aries or hanml's encoding"
            err.append(f"  hint: the plan was mapped back from the optimized model: {cause}")
        else:
            err.append(
                "  hint: this is a bug in Aries or in hanml's encoding; --raw prints the plan"
            )
        out = plan_text(job, "raw") if output_format == "raw" else ""
        return Outcome(out, lines(*err), EXIT_INVALID_PLAN)
    out = plan_text(job, output_format)
    if output_format in ("text", "raw") and job.validation is not None:
        verdict = "validated: the plan is valid"
        if not job.validation.hierarchy_checked and job.validation.notes:
            verdict += f" ({job.validation.notes[0]})"
        out += lines(verdict)
    return Outcome(out)


# ------------------------------------------------------------------------ validation


@dataclass(frozen=True)
class ValidationJob:
    """A plan file checked by the independent validator (toolchain.validate)."""

    title: str
    plan: Plan
    report: Report
    minutes_per_unit: Fraction
    removable: tuple[Removal, ...] = ()
    """For a valid plan: the parts that could go, the plan staying valid with no greater
    makespan (empty: the plan is minimal; docs/plan.md, "No wasted step")."""
    minimality_checked: bool = False


def validate_plan(
    inputs: Sequence[str | Path], plan_path: str | Path, model: str | None = None
) -> ValidationJob:
    """Check a plan file (``hanml plan --json``, or ``START: name(args) [D]`` lines) against
    a mission (rendered with ``model``, else the model the JSON records, else optimized) or
    planning files. The rules are in docs/validate.md."""
    from toolchain.document import read_plan
    from toolchain.validate import Violation, check_plan
    from toolchain.validate.minimal import removable

    document = read_plan(plan_path)
    chosen = model or document.model or FALLBACK_MODEL
    checked, title, mission = planning_model(inputs, chosen, symmetry=False)
    unit = document.time_unit(mission.units.time if mission is not None else None)
    plan_ = document.plan
    notes = list(document.notes)
    if document.format == "text":
        plan_, renamed = _match_case(checked, plan_)
        if renamed:
            notes.append(f"names matched ignoring case: {', '.join(renamed)}")
    if model is not None and document.model is not None and model != document.model:
        notes.append(f"the plan was made with the {document.model} model; checked with {model}")
    report = check_plan(checked, plan_, minutes_per_unit=unit)
    problems = tuple(Violation("document", p) for p in document.problems)
    report = replace(
        report, violations=problems + report.violations, notes=tuple(notes) + report.notes
    )
    spare: tuple[Removal, ...] = ()
    minimality = mission is not None or len(plan_.actions) <= MINIMAL_CHECK_LIMIT
    if report.valid and minimality:
        spare = tuple(removable(checked, plan_, minutes_per_unit=unit))
    elif report.valid:
        report = replace(
            report,
            notes=(
                *report.notes,
                f"minimality not checked: the plan has more than {MINIMAL_CHECK_LIMIT} actions",
            ),
        )
    return ValidationJob(title, plan_, report, unit, spare, report.valid and minimality)


def validate(
    inputs: Sequence[str | Path], model: str | None = None, show_all: bool = False
) -> Outcome:
    """``hanml validate INPUTS... PLAN``: exit 0 and ``valid: N actions, makespan mm:ss``, or
    exit 1 and the violations (every one when there are at most 12 or ``show_all``, else
    the first ten)."""
    if len(inputs) < 2:
        raise HanmlError("validate takes MISSION.toml PLAN, or DOMAIN PROBLEM PLAN")
    job = validate_plan(inputs[:-1], inputs[-1], model)
    report = job.report
    out = [f"note: {note}" for note in report.notes]
    if report.valid:
        count = report.actions
        makespan = minutes(report.makespan * job.minutes_per_unit)
        verdict = f"valid: {count} action{'s' if count != 1 else ''}, makespan {makespan}"
        if not job.removable:
            out.append(f"{verdict}, minimal" if job.minimality_checked else verdict)
            return Outcome(lines(*out))
        spare = len(job.removable)
        out.append(
            f"{verdict}, not minimal: {spare} part{'s' if spare != 1 else ''} can be removed, "
            "the plan staying valid with no greater makespan:"
        )
        out += [f"  - {r.describe(job.minutes_per_unit)}" for r in job.removable[:10]]
        if spare > 10:
            out.append(f"  ... and {spare - 10} more")
        return Outcome(lines(*out))
    violations = report.violations
    shown = violations if show_all or len(violations) <= 12 else violations[:10]
    out.append(f"invalid: {len(violations)} violation{'s' if len(violations) != 1 else ''}")
    out += [f"  - {violation.message}" for violation in shown]
    if len(shown) < len(violations):
        out.append(f"  ... and {len(violations) - len(shown)} more (--all prints them)")
    return Outcome(lines(*out), code=1)


def _match_case(model: Model, plan_: Plan) -> tuple[Plan, list[str]]:
    """IPC plans are often lower case: names unknown as written but matching one action or
    object ignoring case are read as that one."""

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


def minutes(value: Fraction) -> str:
    """A time in minutes as the operator reads it (``mm:ss``)."""
    from toolchain.present import clock

    return clock(value)
