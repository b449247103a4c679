"""Planning a mission with the route model (docs/model.md, "The route model"): its routes
and bounds, the heuristic's first plan (validated, shown at once), Aries on the routes that
could beat it with that plan's makespan as a deadline, and the verdict with its
certificate."""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from toolchain.chronicles.model import Constraint, Lit, Model, Op, Ref
from toolchain.mission import Mission
from toolchain.plan import Plan

if TYPE_CHECKING:
    from toolchain.pipeline.planning import PlanJob
    from toolchain.routes.choose import Choice
    from toolchain.solve import SolveResult
    from toolchain.validate import Report

ROUTE = "route"
"""The route model's name (``--model route``)."""

HORIZON = 10_000
"""Aries plans within this many time units (its ``ARIES_PLANNING_HORIZON``): beyond it, its
"no better plan" proves nothing."""

Kind = Literal["optimal", "optimal among routes", "best found"]


@dataclass(frozen=True)
class Verdict:
    """How good the plan is, and why. Makespans and bounds in time units, as Aries measures
    them (one tick between dependent events)."""

    kind: Kind
    makespan: Fraction
    lower_bound: Fraction
    routes: int  # the routes the model held (all groups)
    certificate: str

    def words(self, minutes_per_unit: Fraction = Fraction(1)) -> str:
        """``optimal``, ``optimal among K routes`` or ``best found, lower bound L``."""
        from toolchain.present import clock

        if self.kind == "optimal":
            return "optimal"
        if self.kind == "optimal among routes":
            return f"optimal among {self.routes} routes"
        return f"best found, lower bound {clock(self.shown_bound * minutes_per_unit)}"

    @property
    def shown_bound(self) -> Fraction:
        """The bound in whole time units, as the operator's makespan reads (starts rounded
        down): every plan's operator makespan is at least this."""
        return Fraction(math.floor(self.lower_bound))


@dataclass(frozen=True)
class RouteRun:
    """What planning with the route model gave: the chosen routes, the plan shown and its
    validation, Aries's result when it ran, and the verdict."""

    choice: Choice
    model: Model
    plan: Plan
    validation: Report
    verdict: Verdict
    result: SolveResult | None
    first_seconds: float  # from the start of planning to the first validated plan


def with_deadline(model: Model, labels: list[str], deadline: int) -> Model:
    """``model`` with every task of the initial chronicle named in ``labels`` ending before
    ``deadline`` (time units): only plans better than that deadline remain."""
    init = model.problem.init
    added = tuple(
        Constraint(Op("<", (Ref("end", (Ref(label),)), Lit(deadline)))) for label in labels
    )
    problem = dataclasses.replace(
        model.problem, init=dataclasses.replace(init, constraints=init.constraints + added)
    )
    return dataclasses.replace(model, problem=problem)


def rendered_route(
    mission: Mission, source: str | Path, choice: Choice | None = None
) -> tuple[str, str, Model]:
    """The route model for ``choice`` (default: the mission's own), rendered, parsed and
    checked (a problem in it is a template bug): domain text, problem text, model."""
    from toolchain.anml.parser import parse_sources
    from toolchain.chronicles.check import check
    from toolchain.pipeline.planning import template_bug
    from toolchain.render.route import render_route

    domain, problem = render_route(mission, str(source), choice)
    parsed = parse_sources(
        [(f"<route domain of {source}>", domain), (f"<route problem of {source}>", problem)]
    )
    errors = [d for d in check(parsed) if d.severity == "error"]
    if errors:
        raise template_bug(errors)
    return domain, problem, parsed


def route_job(
    path: Path,
    mode: str,
    timeout: float | None,
    on_plan: Callable[[Fraction, float], None] | None,
    on_bound: Callable[[Fraction], None] | None,
) -> PlanJob:
    """``hanml plan MISSION --model route``: the plan, simplified, with its verdict."""
    from toolchain.pipeline.planning import PlanJob
    from toolchain.pipeline.sources import load_mission
    from toolchain.simplify import simplify

    mission = load_mission(path)
    run = plan_route(mission, path, mode=mode, timeout=timeout, on_plan=on_plan, on_bound=on_bound)
    mpu = mission.units.time
    verdict = run.verdict
    info: dict[str, object] = {
        "status": "optimal" if verdict.kind == "optimal" else "solved",
        "optimality": verdict.words(mpu),
        "verdict": verdict.kind,
        "lower_bound": float(verdict.shown_bound * mpu),
        "certificate": verdict.certificate,
        "routes": verdict.routes,
        "model": ROUTE,
        "validated": run.validation.valid,
    }
    vehicles = [v.name for v in mission.vehicles]
    operator = simplify(run.plan, minutes_per_unit=mpu, vehicles=vehicles, info=info)
    title = f"{mission.name}, {ROUTE} model"
    return PlanJob(title, run.result, run.plan, operator, run.model, run.validation, route=run)


def plan_route(
    mission: Mission,
    source: str | Path,
    *,
    mode: str = "anytime",
    timeout: float | None = None,
    on_plan: Callable[[Fraction, float], None] | None = None,
    on_bound: Callable[[Fraction], None] | None = None,
) -> RouteRun:
    """The route model's plan for ``mission``. ``mode``: ``first`` stops at the heuristic's
    plan; ``optimal`` and ``anytime`` then run Aries (``aries-opt``, or the anytime planner)
    unless the bounds already prove that plan optimal."""
    from toolchain.routes.choose import choose
    from toolchain.routes.plan import plan_of
    from toolchain.routes.selection import group_label
    from toolchain.solve import DEFAULT_TIMEOUT
    from toolchain.validate import check_plan

    started = time.monotonic()
    mpu = mission.units.time
    choice = choose(mission)
    model = rendered_route(mission, source, choice)[2]
    first = plan_of(choice.selection, choice.schedule)
    report = check_plan(model, first, minutes_per_unit=mpu)
    if not report.valid:  # the heuristic built a plan its own model rejects: our bug
        problems = "; ".join(v.message for v in report.violations[:3])
        raise RuntimeError(f"the route heuristic's plan is invalid: {problems}")
    first_seconds = time.monotonic() - started
    lower = choice.lower_bound
    best, best_report = first, report
    if on_bound is not None:
        on_bound(lower)
    if on_plan is not None:
        on_plan(first.makespan, first_seconds)
    result: SolveResult | None = None
    if mode != "first" and lower < first.makespan:
        from toolchain.solve import solve

        def improved(makespan: Fraction, elapsed: float) -> None:
            if on_plan is not None and makespan < first.makespan:
                on_plan(makespan, elapsed + first_seconds)

        labels = [group_label(c.group) for c in choice.selection.groups]
        result = solve(
            with_deadline(model, labels, math.ceil(first.makespan)),
            mode="optimal" if mode == "optimal" else "anytime",
            timeout=DEFAULT_TIMEOUT if timeout is None else timeout,
            on_plan=improved,
        )
        if result.plan is not None and result.plan.makespan < best.makespan:
            # validated against the model without the deadline; an invalid plan is reported
            # (exit 8), never shown
            best = result.plan
            best_report = check_plan(model, best, minutes_per_unit=mpu)
    verdict = decide(choice, best.makespan, result)
    return RouteRun(choice, model, best, best_report, verdict, result, first_seconds)


def searched_everything(result: SolveResult) -> bool:
    """Whether Aries's search ended on its own over the whole (non-recursive) hierarchy:
    its answer, a plan proven optimal or no plan, is then a proof."""
    if result.timed_out or result.final_crash or result.crashes:
        return False
    if result.engine_status == "SOLVED_OPTIMALLY":
        return True
    if not result.engine_status.startswith("UNSOLVABLE"):
        return False
    try:
        log = result.log_path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return False
    return "Solving with depth ∞" in log  # every decomposition was encoded


def decide(choice: Choice, makespan: Fraction, result: SolveResult | None) -> Verdict:
    """The verdict on a plan of ``makespan`` (docs/model.md, "Verdicts")."""
    from toolchain.present import clock

    selection = choice.selection
    lower = selection.lower_bound()
    routes = sum(len(c.routes) for c in selection.groups)
    if lower >= makespan:
        return Verdict(
            "optimal",
            makespan,
            makespan,
            routes,
            "no route of the humans can end sooner, whatever the robots do (route bounds)",
        )
    proven = (
        result is not None
        and choice.problem.moves_only
        and makespan < HORIZON
        and searched_everything(result)
        and (result.makespan is None or result.makespan <= makespan)  # consistent with it
    )
    if proven and selection.closed:
        return Verdict(
            "optimal",
            makespan,
            makespan,
            routes,
            f"Aries searched all {routes} routes whose bound is below "
            f"{clock(math.floor(choice.schedule.makespan))}; every other route's bound is "
            "at least that",
        )
    if proven:
        return Verdict(
            "optimal among routes",
            makespan,
            lower,
            routes,
            f"Aries searched the {routes} routes with the best bounds; others were not",
        )
    why = "the time limit ended the search" if result is not None else "Aries did not run"
    if result is not None and not choice.problem.moves_only:
        why = "robots that explore faster than they move may take other ways"
    return Verdict("best found", makespan, lower, routes, why)
