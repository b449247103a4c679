"""The planner-neutral plan: timed actions and their decomposition, as Aries returned them."""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any


@dataclass(frozen=True)
class PlannedAction:
    """One action occurrence: the chronicle the user wrote, with object arguments."""

    id: str
    name: str
    args: tuple[str, ...]
    start: Fraction
    end: Fraction

    @property
    def duration(self) -> Fraction:
        return self.end - self.start

    def __str__(self) -> str:
        return f"{self.name}({', '.join(self.args)})"


@dataclass(frozen=True)
class Refinement:
    """A task of the decomposition, refined by a method into subtasks (ids of other
    refinements, or of actions)."""

    id: str
    task: str
    args: tuple[str, ...]
    method: str
    method_args: tuple[str, ...]
    subtasks: tuple[str, ...]


@dataclass(frozen=True)
class Plan:
    actions: tuple[PlannedAction, ...]
    refinements: tuple[Refinement, ...] = ()
    roots: tuple[str, ...] = ()  # ids of the initial chronicle's subtasks, in order
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    @property
    def makespan(self) -> Fraction:
        return max((a.end for a in self.actions), default=Fraction(0))

    @property
    def is_hierarchical(self) -> bool:
        return bool(self.refinements)

    def sorted(self) -> tuple[PlannedAction, ...]:
        return tuple(sorted(self.actions, key=lambda a: (a.start, a.end, a.id)))


def _num(value: Fraction) -> int | float:
    return int(value) if value.denominator == 1 else float(value)


def plan_to_json(plan: Plan) -> dict[str, Any]:
    return {
        "actions": [
            {
                "id": a.id,
                "name": a.name,
                "args": list(a.args),
                "start": _num(a.start),
                "end": _num(a.end),
            }
            for a in plan.sorted()
        ],
        "decomposition": {
            "roots": list(plan.roots),
            "refinements": [
                {
                    "id": r.id,
                    "task": r.task,
                    "args": list(r.args),
                    "method": r.method,
                    "method_args": list(r.method_args),
                    "subtasks": list(r.subtasks),
                }
                for r in plan.refinements
            ],
        },
    }


def plan_from_json(data: dict[str, Any]) -> Plan:
    """The inverse of :func:`plan_to_json` (times become exact fractions)."""
    actions = tuple(
        PlannedAction(
            str(a["id"]),
            str(a["name"]),
            tuple(str(x) for x in a["args"]),
            Fraction(str(a["start"])),
            Fraction(str(a["end"])),
        )
        for a in data["actions"]
    )
    decomposition = data.get("decomposition") or {}
    refinements = tuple(
        Refinement(
            str(r["id"]),
            str(r["task"]),
            tuple(map(str, r["args"])),
            str(r["method"]),
            tuple(map(str, r.get("method_args", ()))),
            tuple(map(str, r["subtasks"])),
        )
        for r in decomposition.get("refinements", ())
    )
    return Plan(actions, refinements, tuple(map(str, decomposition.get("roots", ()))))
