"""The converter's driver: a chronicle :class:`Model` to a unified-planning (hierarchical) problem.

Phases, in order (like UP's own readers): the declarations (names, types, fluents —
constants are static fluents —, objects, constant values, transition locks, tasks:
:mod:`~toolchain.convert.declarations`), the actions (:mod:`~toolchain.convert.actions`),
the methods and the initial chronicle (initial values, timed effects, goals, initial task
network: :mod:`~toolchain.convert.networks`), the makespan metric. They share one
:class:`~toolchain.convert.lowering.Lowering`.

A construct that cannot be expressed soundly is refused
(:class:`~toolchain.convert.refused.Refused`) with a positioned Diagnostic; every refusal
of the model is collected and raised together as one :class:`HanmlError`. Any other
exception is a bug and propagates as it is.

The encodings of what UP cannot say directly (conditions of a method over an interval,
method effects, transition effects ``[s, e] f := v``, named timepoints, conditional effects)
are described in ``docs/model.md`` ("Encoding chronicles in unified-planning"), and each
one applied is listed in :attr:`Conversion.encodings`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import unified_planning.model as upm
from unified_planning.environment import Environment
from unified_planning.model.htn import HierarchicalProblem
from unified_planning.model.metrics import (
    MinimizeExpressionOnFinalState,
    MinimizeMakespan,
    MinimizeSequentialPlanLength,
)

from toolchain.chronicles.model import Model
from toolchain.convert.actions import Actions
from toolchain.convert.declarations import Declarations
from toolchain.convert.lowering import Lowering
from toolchain.convert.networks import AUX_MAX_DURATION, Networks
from toolchain.convert.reverse import ReverseMap
from toolchain.diagnostics import HanmlError

__all__ = [
    "AUX_MAX_DURATION",
    "Conversion",
    "Converter",
    "Objective",
    "convert",
]


@dataclass(frozen=True)
class Objective:
    """What a further solve of a lexicographic objective minimizes (toolchain/objective.py):
    the final value of the integer fluent ``fluent`` (None: the number of actions), with
    every task of the initial network ending strictly before ``deadline`` (the makespan
    held; None: no deadline, the caller put one in the model) and the final value of each
    fluent in ``held`` at most its bound (an earlier criterion held at its optimum)."""

    fluent: str | None
    deadline: int | None = None
    held: tuple[tuple[str, int], ...] = ()


@dataclass
class Conversion:
    """The UP problem, the reverse map, and what was encoded."""

    problem: upm.Problem
    reverse: ReverseMap
    model: Model
    hierarchical: bool
    instantaneous: bool = False
    """A non-temporal model: instantaneous actions, plans are sequential
    (:mod:`toolchain.chronicles.temporal`)."""
    encodings: list[str] = field(default_factory=list)
    """One line per non-native encoding applied, ``'owner': what`` (for ``--explain``)."""

    @property
    def hierarchical_problem(self) -> HierarchicalProblem:
        assert isinstance(self.problem, HierarchicalProblem)
        return self.problem


class Converter:
    """Chronicles → ``up.model.htn.HierarchicalProblem`` (or a flat ``up.model.Problem``).

    A model is hierarchical when it declares tasks or methods or its initial chronicle has
    subtasks; otherwise it is a generative temporal problem (any action may be inserted).
    """

    def __init__(
        self, model: Model, *, env: Environment | None = None, objective: Objective | None = None
    ) -> None:
        self.state = Lowering(model, env)
        self.objective = objective
        self.declarations = Declarations(self.state)
        self.actions = Actions(self.state)
        self.networks = Networks(self.state, self.actions)

    def convert(self) -> Conversion:
        state = self.state
        for phase in (
            self.declarations.run,
            self.actions.run,
            self.networks.methods,
            self.networks.initial,
        ):
            phase()
        if self.objective is not None:
            if not state.diagnostics:
                self._objective(self.objective)
        elif state.instantaneous:
            state.problem.add_quality_metric(MinimizeSequentialPlanLength(state.env))
        else:
            state.problem.add_quality_metric(MinimizeMakespan(state.env))
        if state.diagnostics:
            raise HanmlError(state.diagnostics)
        return Conversion(
            state.problem,
            state.reverse,
            state.model,
            state.hierarchical,
            state.instantaneous,
            list(state.encodings),
        )

    def _objective(self, objective: Objective) -> None:
        state = self.state
        em = state.env.expression_manager
        fluents = state.fluents
        for name in [objective.fluent, *(n for n, _ in objective.held)]:
            if name is not None and name not in fluents:
                raise HanmlError(f"the objective needs the fluent {name!r}, which the model lacks")
        if objective.fluent is None:
            state.problem.add_quality_metric(MinimizeSequentialPlanLength(state.env))
        else:
            counter = fluents[objective.fluent]()
            state.problem.add_quality_metric(
                MinimizeExpressionOnFinalState(counter, environment=state.env)
            )
        for name, bound in objective.held:
            state.problem.add_goal(em.LE(fluents[name](), bound))
        if objective.deadline is not None:
            if not state.hierarchical:
                raise HanmlError("a deadline needs a hierarchical problem (its initial tasks)")
            network = state.hierarchical_problem.task_network
            for subtask in network.subtasks:
                network.add_constraint(em.LT(subtask.end, objective.deadline))


def convert(
    model: Model, *, env: Environment | None = None, objective: Objective | None = None
) -> Conversion:
    """Convert ``model`` (raises HanmlError listing every refused construct); the metric is
    the makespan, or ``objective``'s. Its numbers are made exact integers first
    (:func:`toolchain.chronicles.integers.integral`: Aries has no real numbers); a plan's
    times come back in the model's units, and ``objective``'s deadline and bounds are
    scaled with the model."""
    from toolchain.chronicles.integers import Inexact, integral
    from toolchain.convert.refused import Refused

    try:
        exact = integral(model)
    except Inexact as error:
        raise Refused(
            error.span,
            f"these numbers cannot be made exact integers: {error.reason}",
            "Aries plans with integers only (docs/model.md, 'Numbers')",
        ) from None
    if objective is not None:
        deadline = objective.deadline
        if deadline is not None:
            deadline *= exact.time_scale  # an integer scale: the deadline stays integral
        held = tuple((n, b * exact.scales.get(n, 1)) for n, b in objective.held)
        objective = Objective(objective.fluent, deadline, held)
    conversion = Converter(exact.model, env=env, objective=objective).convert()
    conversion.reverse.time_scale = exact.time_scale
    if exact.time_scale != 1:
        conversion.encodings.append(f"'time': scaled by {exact.time_scale} to be integers")
    for name, k in sorted(exact.scales.items()):
        conversion.encodings.append(f"'{name}': scaled by {k} to be integers")
    return conversion
