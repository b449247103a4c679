"""Domain-agnostic reformulations of the chronicle model: the paper's *Optimizations*, done
by the tool (``hanml optimize``), each applied only where its soundness condition holds.

:func:`optimize` runs them in order on a checked model and returns an
:class:`Optimization`: the rewritten model, every :class:`~.core.Decision` (where a
transformation applied, with the source position of the task or action, or why it was
refused), and :meth:`Optimization.map_back`, which turns a plan of the rewritten model into
a plan of the original one, with the original actions, methods and decomposition. A wrong
rewrite therefore shows up as a plan of the original that the validator rejects.

The transformations (docs/optimize.md states each one's soundness condition):

* ``unreachable`` (:mod:`.cleanup`): methods, tasks and actions no decomposition of the
  initial task network can use;
* ``static-conditions`` (:mod:`.cleanup`): conditions on facts that never change and hold
  for every value of the parameters;
* ``goals-as-conditions`` (:mod:`.goals`): a goal task that ends in a state, when the free
  tasks can achieve that state, becomes a condition at the end;
* ``transitive-moves`` (:mod:`.closure`): a move over a static graph, used only through a
  recursive "go to" task, moves along the transitive closure with the shortest duration;
* ``factoring`` (:mod:`.factoring`): ``t → base | t_step``, ``t_step = [t_once ; t]``, and
  the same for a subtask several methods share;
* ``ground-static`` (:mod:`.cleanup`): a method parameter that only one object can take.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

from toolchain.chronicles.model import Model
from toolchain.diagnostics import HanmlError
from toolchain.plan import Plan
from toolchain.reformulate.core import Decision, Inverse, Outcome, Transformation

__all__ = ["TRANSFORMATIONS", "Decision", "Optimization", "optimize"]


def _pipeline() -> list[tuple[str, Transformation]]:
    from toolchain.reformulate.cleanup import ground_static, static_conditions, unreachable
    from toolchain.reformulate.closure import close_moves
    from toolchain.reformulate.factoring import factor
    from toolchain.reformulate.goals import goals_as_conditions

    return [
        ("unreachable", unreachable),
        ("static-conditions", static_conditions),
        ("goals-as-conditions", goals_as_conditions),
        ("transitive-moves", close_moves),
        ("factoring", factor),
        ("ground-static", ground_static),
    ]


TRANSFORMATIONS: tuple[str, ...] = (
    "unreachable",
    "static-conditions",
    "goals-as-conditions",
    "transitive-moves",
    "factoring",
    "ground-static",
)
"""Their names, in the order they run (``--only`` takes a comma-separated subset)."""


@dataclass(frozen=True)
class Optimization:
    original: Model
    model: Model
    decisions: tuple[Decision, ...]
    inverses: tuple[Inverse, ...]
    applied: tuple[str, ...]
    """The transformations that changed the model, in order."""

    def map_back(self, plan: Plan) -> Plan:
        """A plan of :attr:`model` as a plan of :attr:`original`."""
        for inverse in reversed(self.inverses):
            plan = inverse.apply(plan)
        return plan


def optimize(model: Model, only: Collection[str] | None = None) -> Optimization:
    """Every transformation (or those in ``only``), in order, on a checked model."""
    if only is not None:
        unknown = sorted(set(only) - set(TRANSFORMATIONS))
        if unknown:
            raise HanmlError(
                f"unknown transformation {', '.join(unknown)} (choose among "
                f"{', '.join(TRANSFORMATIONS)})"
            )
    current = model
    decisions: list[Decision] = []
    inverses: list[Inverse] = []
    applied: list[str] = []
    for name, run in _pipeline():
        if only is not None and name not in only:
            continue
        outcome: Outcome = run(current)
        decisions.extend(outcome.decisions)
        inverses.extend(outcome.inverses)
        if outcome.model != current:
            applied.append(name)
        current = outcome.model
    return Optimization(model, current, tuple(decisions), tuple(inverses), tuple(applied))
