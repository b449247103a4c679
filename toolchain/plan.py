"""The planner-neutral plan: timed actions in the user's terms and their decomposition tree."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from fractions import Fraction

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
