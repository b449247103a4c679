"""Planning a mission with the route model (docs/model.md, "The route model"): its routes
and bounds, the heuristic's first plan (validated, shown at once), Aries on the routes that
could beat it with that plan's makespan as a deadline, and the verdict with its
certificate."""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from toolchain.chronicles.model import Constraint, Lit, Model, Op, Ref
from toolchain.mission import Mission
from toolchain.plan import Plan

if TYPE_CHECKING:
    from toolchain.diagnostics import HanmlError
    from toolchain.objective import CriterionResult, Job
    from toolchain.pipeline.objectives import Lexicographic, Solved
    from toolchain.pipeline.planning import PlanJob
    from toolchain.routes.choose import Choice
    from toolchain.routes.schedule import Schedule
    from toolchain.routes.selection import Selection
    from toolchain.solve import SolveResult
    from toolchain.validate import Report
    from toolchain.validate.minimal import Removal

ROUTE = "route"
"""The route model's name (``--model route``)."""

SCHEDULER_SHARE = 0.75
"""The route scheduler searches within this share of the time limit; Aries gets the rest
when the scheduler proves nothing."""

SCHEDULER_NODES = 50_000_000
"""... and within this many nodes (the time limit ends it first on any machine)."""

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
            return f"optimal among {self.routes} route{'s' if self.routes != 1 else ''}"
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
    searched: Searched | None = None  # the route scheduler's search, when it ran
    best_seconds: float | None = None  # ... to the plan shown (None: the first)
    proof_seconds: float | None = None  # ... to the proof of its verdict (None: none)


def with_deadline(model: Model, labels: list[str], deadline: int) -> Model:
    """``model`` with every task of the initial chronicle named in ``labels`` ending at
    ``deadline`` (whole time units) at the latest.

    Aries reads an integer bound in whole units (``end(t) < 46`` is ``end(t) <= 45``, measured
    on step 3) and refuses a fractional one, so a deadline cannot exclude plans tick by tick:
    the caller gives one that keeps its own plan (``ceil`` of its makespan), and the deadline
    only narrows the search, it proves nothing by itself."""
    init = model.problem.init
    added = tuple(
        Constraint(Op("<=", (Ref("end", (Ref(label),)), Lit(deadline)))) for label in labels
    )
    problem = dataclasses.replace(
        model.problem, init=dataclasses.replace(init, constraints=init.constraints + added)
    )
    return dataclasses.replace(model, problem=problem)


def rendered_route(
    mission: Mission,
    source: str | Path,
    choice: Choice | None = None,
    counted: Sequence[str] = (),
    kept: frozenset[Job] = frozenset(),
) -> tuple[str, str, Model]:
    """The route model for ``choice`` (default: the mission's own) with the counters
    ``counted`` (none for the makespan), rendered, parsed and checked (a problem in it is a
    template bug): domain text, problem text, model."""
    from toolchain.anml.parser import parse_sources
    from toolchain.chronicles.check import check
    from toolchain.pipeline.planning import template_bug
    from toolchain.render.route import render_route

    domain, problem = render_route(mission, str(source), choice, counted, kept)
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
    started: float | None = None,
    mission: Mission | None = None,
    previous: Plan | None = None,
) -> PlanJob:
    """``hanml plan MISSION --model route``: the plan, simplified, with its verdict
    (``mission``: the one at ``path``, when it was read already)."""
    from toolchain.pipeline.planning import PlanJob
    from toolchain.pipeline.sources import load_mission
    from toolchain.simplify import simplify

    mission = load_mission(path) if mission is None else mission
    kept: frozenset[Job] = frozenset()
    if previous is not None:
        from toolchain.objective import with_changes

        mission, kept = with_changes(mission, previous)
    further = mission.minimize[1:] if mode != "first" else ()
    if timeout is None and further:  # the default limit is per criterion; a given one is all
        from toolchain.solve import DEFAULT_TIMEOUT

        timeout = DEFAULT_TIMEOUT * (1 + len(further))
    started = time.monotonic() if started is None else started
    run = plan_route(
        mission,
        path,
        mode=mode,
        timeout=timeout,
        on_plan=on_plan,
        on_bound=on_bound,
        started=started,
    )
    mpu = mission.units.time
    verdict = run.verdict
    plan, validation, model = run.plan, run.validation, run.model
    solved: tuple[Solved, ...] = ()
    if further and validation.valid:
        from toolchain.validate import check_plan

        assert timeout is not None  # set above when there are further criteria
        lex = route_criteria(mission, path, run, mode, started + timeout, kept)
        solved = lex.solved
        if lex.model is not None:
            plan, model = lex.plan, lex.model
            validation = check_plan(model, plan, minutes_per_unit=mpu)
    removed: tuple[Removal, ...] = ()
    if validation.valid:  # no wasted step (docs/plan.md): what can go goes
        from toolchain.validate import check_plan
        from toolchain.validate.minimal import minimize

        plan, removed = minimize(model, plan, minutes_per_unit=mpu)
        if removed:
            validation = check_plan(model, plan, minutes_per_unit=mpu)
    info: dict[str, object] = {
        "status": "optimal" if verdict.kind == "optimal" else "solved",
        "optimality": verdict.words(mpu),
        "verdict": verdict.kind,
        "lower_bound": float(verdict.shown_bound * mpu),
        "certificate": verdict.certificate,
        "routes": verdict.routes,
        "model": ROUTE,
        "validated": validation.valid,
    }
    criteria: tuple[CriterionResult, ...] = ()
    if solved:
        from toolchain.objective import Distances
        from toolchain.pipeline.objectives import criteria_of

        lengths = Distances(mission, complete=True, kept=kept)
        proven = verdict.kind == "optimal"
        criteria = criteria_of(lengths, plan, proven, verdict.words(mpu), solved)
        info["criteria"] = [c.to_json(mission) for c in criteria]
    vehicles = [v.name for v in mission.vehicles]
    operator = simplify(plan, minutes_per_unit=mpu, vehicles=vehicles, info=info)
    title = f"{mission.name}, {ROUTE} model"
    return PlanJob(
        title,
        run.result,
        plan,
        operator,
        model,
        validation,
        route=run,
        removed=removed,
        criteria=criteria,
        mission=mission,
    )


def widened(choice: Choice) -> Choice:
    """``choice`` with, for each group, every route whose bound is below the next whole time
    unit after its first plan's makespan (the routes a further criterion may take with the
    makespan held: it holds at most that plan's whole makespan), after the routes it holds
    (so their methods keep their names). ``closed``: no route left out could keep it."""
    from toolchain.routes.candidates import Candidates, candidates
    from toolchain.routes.choose import MODEL_ROUTES

    below = Fraction(math.floor(choice.schedule.makespan) + 1)
    groups = []
    for c in choice.selection.groups:
        found = candidates(choice.bounds, c.group, below, MODEL_ROUTES)
        held = {r.hops for r in c.routes}
        extra = tuple(r for r in found.routes if r.hops not in held)
        closed = found.closed or (c.closed and c.limit is not None and c.limit >= below)
        limit = below if closed else found.limit
        groups.append(Candidates(c.group, (*c.routes, *extra), closed, limit))
    selection = dataclasses.replace(choice.selection, groups=tuple(groups))
    return dataclasses.replace(choice, selection=selection)


def route_criteria(
    mission: Mission,
    path: Path,
    run: RouteRun,
    mode: str,
    deadline: float,
    kept: frozenset[Job] = frozenset(),
) -> Lexicographic:
    """The mission's further criteria on the route model, the makespan of ``run``'s plan
    held (:func:`toolchain.pipeline.objectives.lexicographic`). The model holds every route
    of each group whose bound is within the held makespan (a route beyond it cannot keep
    the makespan), with the criteria's counters. An Aries proof on it is a proof over every
    plan of the mission when that route set is closed, no robot explores faster than it
    moves, and each move of the complete graph is also a shortest way (docs/mission.md,
    "Objective"); else the value is the least of the model's plans, and not called proven."""
    from toolchain.objective import Distances
    from toolchain.pipeline.objectives import Lexicographic, Scope, lexicographic
    from toolchain.render.cohoma import counters
    from toolchain.routes.choose import MODEL_ROUTES

    wider = widened(run.choice)
    if "changes" in mission.minimize:  # renaming identical robots changes their jobs
        wider = dataclasses.replace(wider, symmetry=False)
    selection = wider.selection
    if not kept:  # the plan in hand meets every floor: nothing to solve
        settled = settled_by_floors(mission, run.plan, selection)
        if settled is not None:
            return Lexicographic(run.plan, None, None, settled)
    groups = selection.groups
    counted = rendered_route(mission, path, wider, counters(mission), kept)[2]
    distances = Distances(mission, complete=True, kept=kept)
    routes = sum(len(c.routes) for c in groups)
    words = f"{_routes(routes)} searched"
    if not selection.closed:
        scope = Scope(words, False, f"other routes were not searched ({MODEL_ROUTES} per group)")
    elif not wider.problem.moves_only:
        scope = Scope(words, False, "robots that explore faster than they move may take other ways")
    elif not distances.exact():
        scope = Scope(
            words,
            False,
            "the model moves robots the fastest way between two places, and a slower way "
            "is shorter here",
        )
    else:
        scope = Scope(words)
    return lexicographic(
        mission, run.plan, counted, distances, mode="optimal", deadline=deadline, scope=scope
    )


def settled_by_floors(
    mission: Mission, plan: Plan, selection: Selection
) -> tuple[Solved, ...] | None:
    """Each further criterion of ``mission`` proven minimal for ``plan`` by the floors of
    the route set (:func:`toolchain.routes.floors.floors`), in the mission's order, when the
    plan meets every one of them; else None (a solve decides). Sound in lexicographic order:
    a floor over every plan that keeps the makespan is also one over those that keep the
    earlier criteria too."""
    from toolchain.objective import Distances
    from toolchain.pipeline.objectives import Solved, held_makespan
    from toolchain.present import clock
    from toolchain.routes.floors import floors

    now = time.monotonic()
    least = floors(selection)
    if least is None:
        return None
    distances = Distances(mission, complete=True)
    further = mission.minimize[1:]
    values = {c: distances.value(c, plan) for c in further}
    if any(c not in least or values[c] > least[c] for c in further):
        return None
    held = clock(held_makespan(plan) * mission.units.time)
    words = f"proven minimal by the route floors, the makespan held at {held}"
    seconds = time.monotonic() - now
    return tuple(Solved(c, True, words, values[c], seconds) for c in further)


def plan_route(
    mission: Mission,
    source: str | Path,
    *,
    mode: str = "anytime",
    timeout: float | None = None,
    on_plan: Callable[[Fraction, float], None] | None = None,
    on_bound: Callable[[Fraction], None] | None = None,
    started: float | None = None,
    cap: int | None = None,
    symmetry: bool = True,
    scheduler: bool = True,
) -> RouteRun:
    """The route model's plan for ``mission``. ``mode``: ``first`` stops at the heuristic's
    plan; ``optimal`` and ``anytime`` then run Aries (``aries-opt``, or the anytime planner)
    unless the bounds already prove that plan optimal. The time limit counts from ``started``
    (``time.monotonic()``; default: now). ``cap``: routes per group in the model (default
    :data:`toolchain.routes.choose.MODEL_ROUTES`); ``symmetry``: identical robots restricted
    by rank (:mod:`toolchain.routes.symmetry`); ``scheduler``: the route scheduler searches
    first (:mod:`toolchain.routes.search`; else Aries alone)."""
    from toolchain.routes.choose import choose
    from toolchain.routes.plan import plan_of
    from toolchain.validate import check_plan

    started = time.monotonic() if started is None else started
    mpu = mission.units.time
    choice = choose(mission, cap, symmetry)
    # the first plan, validated on the route model of its own routes (small: quick to render,
    # parse and check), is shown at once; then the whole model, on which it is validated again
    own = own_routes(choice)
    first = plan_of(own.selection, own.schedule)
    report = check_plan(rendered_route(mission, source, own)[2], first, minutes_per_unit=mpu)
    _require_valid(report)
    first_seconds = time.monotonic() - started
    lower = choice.lower_bound
    if on_bound is not None:
        on_bound(lower)
    if on_plan is not None:
        on_plan(first.makespan, first_seconds)
    model = rendered_route(mission, source, choice)[2]
    first = plan_of(choice.selection, choice.schedule)
    report = check_plan(model, first, minutes_per_unit=mpu)
    _require_valid(report)
    best, best_report = first, report
    result: SolveResult | None = None
    searched: Searched | None = None
    ran = mode != "first" and lower < first.makespan
    best_seconds: float | None = None
    failure: HanmlError | None = None  # Aries's failure, when it failed
    if ran and scheduler:
        from toolchain.solve import DEFAULT_TIMEOUT

        limit = DEFAULT_TIMEOUT if timeout is None else timeout
        searched, found = _schedule_routes(
            choice, model, started + SCHEDULER_SHARE * limit, started, on_plan, on_bound
        )
        if found is not None:
            best, best_report = found, check_plan(model, found, minutes_per_unit=mpu)
            best_seconds = searched.best_seconds
    proof_seconds = None if searched is None or not searched.complete else searched.seconds
    if ran and (searched is None or not searched.complete):
        bound = lower if searched is None else max(lower, searched.lower_bound)
        if best.makespan > bound:
            result, failure = _search(
                model, choice, best.makespan, timeout, started, on_plan, first_seconds
            )
        if result is not None and result.plan is not None and result.plan.makespan < best.makespan:
            # validated against the model without the deadline; an invalid plan is reported
            # (exit 8), never shown
            best = result.plan
            best_report = check_plan(model, best, minutes_per_unit=mpu)
            best_seconds = next(t for m, t in result.improvements if m == result.makespan)
        if result is not None:
            proof_seconds = result.elapsed
    verdict = decide(choice, best.makespan, result, ran, searched, failure)
    if verdict.kind == "best found":
        proof_seconds = None
    elif proof_seconds is None:  # the bounds, at once
        proof_seconds = first_seconds
    return RouteRun(
        choice,
        model,
        best,
        best_report,
        verdict,
        result,
        first_seconds,
        searched,
        best_seconds,
        proof_seconds,
    )


@dataclass(frozen=True)
class Searched:
    """What the route scheduler proved over every route (toolchain.routes.search)."""

    combinations: int
    complete: bool
    lower_bound: Fraction  # time units: no plan ends sooner
    beyond: int = 0  # routes left out of the model, scheduled alone for the bound
    seconds: float = 0.0  # from the start of planning to the search's end
    best_seconds: float | None = None  # ... to its best plan (None: it found none)


def _schedule_routes(
    choice: Choice,
    model: Model,
    deadline: float,
    started: float,
    on_plan: Callable[[Fraction, float], None] | None,
    on_bound: Callable[[Fraction], None] | None,
) -> tuple[Searched, Plan | None]:
    """The route scheduler over the selection (toolchain.routes.search) until ``deadline``
    (``time.monotonic()``): what it proved, and its best plan when better than the first
    (validated on ``model``: a plan it rejects is our bug, an internal error)."""
    from toolchain.routes.exact import Budget, ticks
    from toolchain.routes.finish import finished
    from toolchain.routes.plan import plan_of
    from toolchain.routes.problem import TICKS
    from toolchain.routes.search import search
    from toolchain.routes.symmetry import Symmetry, need_order
    from toolchain.validate import check_plan

    problem, selection = choice.problem, choice.selection
    order = need_order(selection)
    symmetry = Symmetry(problem, order, choice.symmetry)

    def finish(schedule: Schedule) -> Schedule:
        return finished(problem, symmetry.canonical(schedule, order))

    times: list[float] = []

    def better(schedule: Schedule) -> None:
        times.append(time.monotonic() - started)
        if on_plan is not None:
            on_plan(schedule.makespan, times[-1])

    budget = Budget(SCHEDULER_NODES, deadline)
    done = search(
        selection,
        choice.schedule,
        budget,
        finish,
        on_better=better,
        bounds=choice.bounds,
        known=ticks(choice.lower_bound),
    )
    lower = Fraction(done.lower, TICKS)
    if on_bound is not None and not done.complete and lower > choice.lower_bound:
        on_bound(lower)
    if not problem.moves_only:  # plans may travel faster than the scheduler's moves
        lower = choice.lower_bound
    proved = Searched(
        done.combinations,
        done.complete,
        max(lower, choice.lower_bound),
        done.beyond,
        time.monotonic() - started,
        times[-1] if times else None,
    )
    if done.schedule is None:
        return proved, None
    plan = plan_of(selection, done.schedule)
    _require_valid(check_plan(model, plan, minutes_per_unit=choice.problem.mission.units.time))
    return proved, plan


def own_routes(choice: Choice) -> Choice:
    """``choice`` with each group's model holding only the route of the first schedule and
    the robots' moves it makes, and no symmetry breaking (every able robot may meet every
    need): a route model whose plans are plans of the whole one, up to the routes' method
    names."""
    from toolchain.routes.candidates import Candidates
    from toolchain.routes.selection import Selection

    groups = tuple(
        Candidates(c.group, (route,), True, c.limit)
        for c, route in zip(choice.selection.groups, choice.schedule.routes, strict=True)
    )
    selection = Selection(choice.problem, groups)
    return dataclasses.replace(choice, selection=selection, symmetry=False, schedule_only=True)


def _require_valid(report: Report) -> None:
    if not report.valid:  # the heuristic built a plan its own model rejects: our bug
        problems = "; ".join(v.message for v in report.violations[:3])
        raise RuntimeError(f"the route heuristic's plan is invalid: {problems}")


def _search(
    model: Model,
    choice: Choice,
    upper: Fraction,
    timeout: float | None,
    started: float,
    on_plan: Callable[[Fraction, float], None] | None,
    first_seconds: float,
) -> tuple[SolveResult | None, HanmlError | None]:
    """Aries's anytime search on the route model, within the plan's makespan rounded up
    (a deadline that keeps that plan: Aries proves its own optimum, see ``with_deadline``).
    A crash of Aries before any plan of its own, or its refusal, leaves the plan standing
    (no result, and what Aries said)."""
    from toolchain.diagnostics import HanmlError
    from toolchain.routes.selection import group_label, park_label
    from toolchain.solve import DEFAULT_TIMEOUT, EXIT_CRASH, EXIT_ENGINE_ERROR, solve

    def improved(makespan: Fraction, elapsed: float) -> None:
        if on_plan is not None and makespan < upper:
            on_plan(makespan, max(elapsed, first_seconds))

    labels = [group_label(c.group) for c in choice.selection.groups]
    labels += [park_label(robot) for robot in choice.problem.goals]
    try:
        result = solve(
            with_deadline(model, labels, math.ceil(upper)),
            mode="anytime",
            timeout=DEFAULT_TIMEOUT if timeout is None else timeout,
            on_plan=improved,
            started=started,
        )
        return result, None
    except HanmlError as error:
        if error.exit_code not in (EXIT_CRASH, EXIT_ENGINE_ERROR):
            raise
        return None, error


def searched_everything(result: SolveResult) -> bool:
    """Whether Aries's search ended on its own with a plan proven optimal over the whole
    (non-recursive) hierarchy. Nothing else is a proof: an unsolvable answer contradicts the
    first plan, which the deadline keeps."""
    if result.timed_out or result.final_crash or result.crashes:
        return False
    return result.engine_status == "SOLVED_OPTIMALLY" and result.plan is not None


def decide(
    choice: Choice,
    makespan: Fraction,
    result: SolveResult | None,
    ran: bool = True,
    searched: Searched | None = None,
    failure: HanmlError | None = None,
) -> Verdict:
    """The verdict on a plan of ``makespan`` (docs/model.md, "Verdicts"); ``ran``: the
    searches were started (``result`` None then: Aries did not run, or failed before a
    plan of its own, saying ``failure``); ``searched``: what the route scheduler proved."""
    selection = choice.selection
    lower = choice.lower_bound
    routes = sum(len(c.routes) for c in selection.groups)
    if lower >= makespan:
        why = "no route of the humans can end sooner, whatever the robots do (route bounds)"
        if choice.parking > selection.lower_bound():
            why = "no robot of the objective can reach its place sooner (its fastest way)"
        return Verdict("optimal", makespan, makespan, routes, why)
    if searched is not None and searched.lower_bound >= makespan:
        what = (
            f"route whose bound is below this makespan ({_routes(searched.combinations)}"
            if len(selection.groups) == 1
            else "combination of the groups' routes whose bound is below this makespan "
            f"({_combinations(searched.combinations)}"
        )
        if searched.beyond:
            what += f"; and {_routes(searched.beyond)} the model left out, each alone"
        return Verdict(
            "optimal",
            makespan,
            makespan,
            routes,
            f"the route scheduler searched every schedule on every {what})",
        )
    if searched is not None and searched.complete and choice.problem.moves_only:
        beyond = (
            f", and {_routes(searched.beyond)} it left out, each alone" if searched.beyond else ""
        )
        return Verdict(
            "optimal among routes",
            makespan,
            max(lower, searched.lower_bound),
            routes,
            f"the route scheduler searched every schedule of the {_routes(routes)} the model "
            f"holds{beyond}; routes past those were not searched",
        )
    if searched is not None:
        lower = max(lower, searched.lower_bound)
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
            f"Aries proved this plan optimal on the {_routes(routes)} whose bound is below the "
            "first plan's makespan; every other route's bound is at least that",
        )
    if proven:
        return Verdict(
            "optimal among routes",
            makespan,
            lower,
            routes,
            f"Aries proved this plan optimal on the {_routes(routes)} with the best bounds; "
            "other routes were not searched",
        )
    if not ran:
        why = "the first plan only (--mode first): no search"
    elif not choice.problem.moves_only:
        why = "robots that explore faster than they move may take other ways"
    elif failure is not None and failure.exit_code == _engine_error():
        why = f"Aries could not search: {failure}"
    elif result is None or result.final_crash or result.crashes:
        why = "Aries crashed during the search"
    elif result.timed_out:
        why = "the time limit ended the search"
    else:
        why = f"Aries's search gave no proof ({result.engine_status or 'no answer'})"
    return Verdict("best found", makespan, lower, routes, why)


def _engine_error() -> int:
    from toolchain.solve import EXIT_ENGINE_ERROR  # Aries ran: its client is loaded

    return EXIT_ENGINE_ERROR


def _combinations(count: int) -> str:
    return f"{count} combination" + ("" if count == 1 else "s")


def _routes(count: int) -> str:
    return f"{count} route" + ("" if count == 1 else "s")
