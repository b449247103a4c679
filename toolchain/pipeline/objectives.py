"""Lexicographic objectives: after the makespan's solve, one further solve per criterion of
the mission (``[objective] minimize``), each with the earlier ones held at their best
(docs/mission.md, "Objective"). The values themselves are :mod:`toolchain.objective`'s."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING

from toolchain.chronicles.model import Model
from toolchain.diagnostics import HanmlError
from toolchain.mission import Mission
from toolchain.objective import COUNTERS, CriterionResult, Distances
from toolchain.plan import Plan

if TYPE_CHECKING:
    from toolchain.solve import SolveResult


CRASH_TRIES = 3
"""A further solve whose Aries crashed is run again, this many times in all (measured: one
crash in six solves of step 3's route model, ``No such key``)."""


@dataclass(frozen=True)
class Solved:
    """What the solve of one further criterion gave."""

    criterion: str
    proven: bool
    optimality: str
    first: Fraction
    """The makespan-only plan's value."""
    seconds: float


@dataclass(frozen=True)
class Lexicographic:
    plan: Plan
    """The chosen plan (the makespan's own when no further solve did better)."""
    model: Model | None
    """The model ``plan`` is checked against (the counted one), None: the makespan's plan
    stands, checked against its own model."""
    result: SolveResult | None
    """The further solve that gave ``plan`` (None: the makespan's plan stands)."""
    solved: tuple[Solved, ...]


@dataclass(frozen=True)
class Scope:
    """What an Aries proof on the counted model proves: ``words`` qualify it (``within
    depth 6``, ``among 12 routes``; empty: nothing to add), and ``exact`` says whether it is
    a proof over every plan of the mission (else the criterion is not called proven)."""

    words: str = ""
    exact: bool = True
    why: str = ""
    """Why not exact (said with the value)."""
    relative: str = ""
    """What even an exact proof is relative to (said with it), e.g. the optimized model's
    plans with at most one recharge between two steps of a robot."""


def scope_of(distances: Distances, words: str = "", relative: str = "") -> Scope:
    """The scope of a proof on a model whose robots move as ``distances`` says."""
    if distances.exact():
        return Scope(words, relative=relative)
    return Scope(
        words,
        exact=False,
        why="the model moves robots the fastest way between two places, and a slower way "
        "is shorter here",
        relative=relative,
    )


def held_makespan(plan: Plan) -> int:
    """The makespan a further solve holds, in whole time units: the operator's makespan of
    ``plan`` (:func:`operator_makespan`, a whole number for whole durations)."""
    return math.floor(operator_makespan(plan))


def lexicographic(
    mission: Mission,
    first_plan: Plan,
    counted: Model,
    distances: Distances,
    *,
    mode: str,
    deadline: float,
    max_depth: int | None = None,
    scope: Scope = Scope(),
) -> Lexicographic:
    """Minimize each further criterion of ``mission`` in turn, from the makespan's plan
    ``first_plan``, on ``counted`` (the same model with the criteria's counters). Each solve
    holds the makespan (every initial task ends before the next whole time unit after the
    operator's makespan, so the operator's makespan stays; checked on the plan) and the
    earlier counters at their values; a plan is taken only when it is valid, holds them, and
    is no worse on the criterion."""
    from toolchain.convert import Objective, convert
    from toolchain.solve import EXIT_CRASH, solve
    from toolchain.validate import check_plan

    further = mission.minimize[1:]
    hold = held_makespan(first_plan)
    held: list[tuple[str, int]] = []
    chosen: Plan = first_plan
    chosen_model: Model | None = None
    chosen_result: SolveResult | None = None
    solved: list[Solved] = []
    for criterion in further:
        before = distances.value(criterion, chosen)
        objective = Objective(COUNTERS.get(criterion), hold + 1, tuple(held))
        now = time.monotonic()
        outcome: SolveResult | None = None
        crashed: HanmlError | None = None
        for _ in range(CRASH_TRIES):  # Aries 0.5 panics now and then on these problems
            try:
                outcome = solve(
                    convert(counted, objective=objective),
                    mode=mode,  # type: ignore[arg-type]
                    timeout=max(deadline - time.monotonic(), 0.001),
                    max_depth=max_depth,
                    started=time.monotonic(),
                    rank=lambda plan, c=criterion: distances.value(c, plan),  # type: ignore[misc]
                )
                break
            except HanmlError as error:
                if error.exit_code != EXIT_CRASH:
                    raise
                crashed = error
                if time.monotonic() >= deadline:
                    break
        if outcome is None:  # Aries crashed each time: the plan in hand stands
            assert crashed is not None
            seconds = time.monotonic() - now
            first = distances.value(criterion, first_plan)
            words = f"not improved: {_first_line(crashed)}; optimality not proven"
            solved.append(Solved(criterion, False, words, first, seconds))
            if criterion in COUNTERS:
                held.append((COUNTERS[criterion], int(distances.value(criterion, chosen))))
            continue
        seconds = time.monotonic() - now
        plan = outcome.plan
        taken = (
            plan is not None
            and distances.value(criterion, plan) <= before
            and operator_makespan(plan) <= hold
            and all(distances.value(c, plan) <= distances.value(c, chosen) for c in _counted(held))
            and check_plan(counted, plan, minutes_per_unit=mission.units.time).valid
        )
        if taken:
            assert plan is not None
            chosen, chosen_model, chosen_result = plan, counted, outcome
        # a count of none is the least there is (every counter only grows): proven outright
        none = taken and plan is not None and distances.value(criterion, plan) == 0
        proven = none or (taken and _proof(outcome) and scope.exact)
        first = distances.value(criterion, first_plan)
        solved.append(
            Solved(
                criterion,
                proven,
                _verdict(outcome, taken, scope, mission, hold, none),
                first,
                seconds,
            )
        )
        if criterion in COUNTERS:
            held.append((COUNTERS[criterion], int(distances.value(criterion, chosen))))
    return Lexicographic(chosen, chosen_model, chosen_result, tuple(solved))


def _first_line(error: HanmlError) -> str:
    return str(error).strip().splitlines()[0] if str(error).strip() else "no message"


def _proof(outcome: SolveResult) -> bool:
    """Aries's search ended on its own with its plan proven optimal (within its depth)."""
    return (
        outcome.status == "optimal"
        and not outcome.timed_out
        and not outcome.crashes
        and not outcome.final_crash
    )


def _counted(held: list[tuple[str, int]]) -> list[str]:
    by_fluent = {fluent: criterion for criterion, fluent in COUNTERS.items()}
    return [by_fluent[name] for name, _ in held]


def _verdict(
    outcome: SolveResult, taken: bool, scope: Scope, mission: Mission, hold: int, none: bool
) -> str:
    from toolchain.present import clock

    held = f"the makespan held at {clock(hold * mission.units.time)}"
    if none:
        return f"proven minimal: none, {held}"
    if taken and _proof(outcome):
        within = f" within depth {outcome.depth}" if outcome.depth is not None else ""
        if scope.exact:
            relative = f", {scope.relative}" if scope.relative else ""
            return f"proven minimal{within}{relative}, {held}"
        words = f", {scope.words}" if scope.words else ""
        return f"least of the model's plans{within}, {held}{words}; not proven: {scope.why}"
    if not taken and outcome.plan is not None:
        return "not improved on the makespan's plan within the time limit; optimality not proven"
    if outcome.plan is None and outcome.timed_out:
        return "not improved: no plan within the time limit; optimality not proven"
    if outcome.plan is None:
        return f"not improved: Aries found no plan with {held} (status {outcome.status})"
    if outcome.timed_out:
        return f"best plan within the time limit, {held}; optimality not proven"
    return f"a plan, {held}; optimality not proven"


def criteria_of(
    distances: Distances,
    plan: Plan,
    makespan_proven: bool,
    makespan_verdict: str,
    solved: tuple[Solved, ...],
) -> tuple[CriterionResult, ...]:
    """Each criterion's value in the plan shown (after the wasted steps went), first the
    makespan as the operator reads it."""
    makespan = CriterionResult(
        "makespan", operator_makespan(plan), makespan_proven, makespan_verdict
    )
    rest = [
        CriterionResult(
            s.criterion,
            distances.value(s.criterion, plan),
            s.proven,
            s.optimality,
            s.first,
            s.seconds,
        )
        for s in solved
    ]
    return (makespan, *rest)


def operator_makespan(plan: Plan) -> Fraction:
    """The makespan the operator sees (docs/plan.md, "Times"), in time units."""
    return max((math.floor(a.start) + a.duration for a in plan.actions), default=Fraction(0))
