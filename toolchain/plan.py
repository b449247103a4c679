"""The planner-neutral plan: timed actions in the user's terms and their decomposition tree."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from toolchain.chronicles.model import Chronicle


def fmt_time(value: Fraction | None) -> str:
    if value is None:
        return "?"
    if value.denominator == 1:
        return str(value.numerator)
    return f"{float(value):g}"


@dataclass(frozen=True)
class TimedAction:
    """One action of the plan, as the user wrote it."""

    id: str
    start: Fraction
    duration: Fraction
    name: str
    arguments: tuple[str, ...]
    chronicle: Chronicle | None = field(default=None, compare=False, repr=False)

    @property
    def end(self) -> Fraction:
        return self.start + self.duration

    @property
    def call(self) -> str:
        return f"{self.name}({', '.join(self.arguments)})"

    def __str__(self) -> str:
        return f"{fmt_time(self.start)}: {self.call} [{fmt_time(self.duration)}]"


@dataclass(frozen=True)
class DecompositionNode:
    """A subtask of the decomposition: a task refined by a method, or an action.

    ``id`` is the path of labels from the initial task network (``g1/s2/s1``); ``action`` is
    the :class:`TimedAction` id of a leaf.
    """

    id: str
    label: str
    task: str
    arguments: tuple[str, ...]
    method: str | None = None
    method_arguments: tuple[str, ...] = ()
    children: tuple[DecompositionNode, ...] = ()
    action: str | None = None

    def walk(self) -> Iterator[DecompositionNode]:
        yield self
        for child in self.children:
            yield from child.walk()


@dataclass(frozen=True)
class Plan:
    actions: tuple[TimedAction, ...]
    decomposition: tuple[DecompositionNode, ...] = ()

    @property
    def makespan(self) -> Fraction:
        return max((a.end for a in self.actions), default=Fraction(0))

    def sorted(self) -> tuple[TimedAction, ...]:
        return tuple(sorted(self.actions, key=lambda a: (a.start, a.end, a.id)))

    def __str__(self) -> str:
        return "\n".join(str(a) for a in self.actions)


# ---------------------------------------------------------------------------- JSON


def _num(value: Fraction) -> int | float:
    return int(value) if value.denominator == 1 else float(value)


def _node_json(node: DecompositionNode) -> dict[str, Any]:
    data: dict[str, Any] = {"id": node.id, "task": node.task, "args": list(node.arguments)}
    if node.action is not None:
        data["action"] = node.action
    else:
        data["method"] = node.method
        data["method_args"] = list(node.method_arguments)
        data["subtasks"] = [_node_json(c) for c in node.children]
    return data


def plan_to_json(plan: Plan) -> dict[str, Any]:
    return {
        "actions": [
            {
                "id": a.id,
                "name": a.name,
                "args": list(a.arguments),
                "start": _num(a.start),
                "end": _num(a.end),
            }
            for a in plan.sorted()
        ],
        "decomposition": [_node_json(n) for n in plan.decomposition],
    }


def _node_from_json(data: dict[str, Any]) -> DecompositionNode:
    ident = str(data["id"])
    return DecompositionNode(
        ident,
        ident.rsplit("/", 1)[-1],
        str(data["task"]),
        tuple(map(str, data.get("args", ()))),
        None if data.get("method") is None else str(data["method"]),
        tuple(map(str, data.get("method_args", ()))),
        tuple(_node_from_json(c) for c in data.get("subtasks", ())),
        None if data.get("action") is None else str(data["action"]),
    )


def plan_from_json(data: dict[str, Any]) -> Plan:
    """The inverse of :func:`plan_to_json` (times become exact fractions)."""
    actions = []
    for a in data["actions"]:
        start = Fraction(str(a["start"]))
        actions.append(
            TimedAction(
                str(a["id"]),
                start,
                Fraction(str(a["end"])) - start,
                str(a["name"]),
                tuple(str(x) for x in a["args"]),
            )
        )
    nodes = tuple(_node_from_json(n) for n in data.get("decomposition") or ())
    return Plan(tuple(actions), nodes)
