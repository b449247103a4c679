"""The shape every reformulation shares: what it decided (applied or refused, where, why),
the model it gives, and how a plan of that model maps back to a plan of the one before.

A transformation is a function ``Model -> Outcome``; :mod:`toolchain.reformulate` runs them
in order. An :class:`Inverse` turns a plan of the rewritten model into a plan of the model
it was rewritten from, with that model's actions, methods and decomposition; the inverses,
applied last to first, map a plan of the optimized model back to the original.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from fractions import Fraction
from itertools import pairwise
from typing import Protocol

from toolchain.chronicles.model import Chronicle, Domain, Model, Param
from toolchain.diagnostics import Span
from toolchain.plan import DecompositionNode, Plan


@dataclass(frozen=True)
class Decision:
    """One place a transformation looked at: applied there, or refused with the reason."""

    transformation: str
    subject: str
    """What it is about, in the model's terms: ``task goto``, ``action fly``."""
    applied: bool
    detail: str
    span: Span | None = None

    def line(self) -> str:
        where = f"{self.span}: " if self.span is not None else ""
        verdict = "applied" if self.applied else "refused"
        return f"{where}{self.transformation}: {verdict}: {self.subject}: {self.detail}"


class Inverse(Protocol):
    """Maps a plan of the rewritten model to a plan of the model before the rewrite."""

    def apply(self, plan: Plan) -> Plan: ...


@dataclass(frozen=True)
class Outcome:
    model: Model
    decisions: tuple[Decision, ...] = ()
    inverses: tuple[Inverse, ...] = ()


Transformation = Callable[[Model], Outcome]


# ------------------------------------------------------------------ rebuilding models


def with_domain(model: Model, **changes: object) -> Model:
    """``model`` with some fields of its domain replaced."""
    return replace(model, domain=replace(model.domain, **changes))  # type: ignore[arg-type]


def replace_methods(domain: Domain, methods: Iterable[Chronicle]) -> tuple[Chronicle, ...]:
    """The domain's methods with those of the same name replaced (in place) and the others
    appended."""
    new = {m.name: m for m in methods}
    out = [new.pop(m.name, m) for m in domain.methods]
    return (*out, *new.values())


class Names:
    """Fresh names that clash with no name of the model (types, state variables, tasks,
    actions, methods, objects, parameters)."""

    def __init__(self, model: Model) -> None:
        d = model.domain
        taken: set[str] = {t.name for t in d.types}
        taken |= {v.name for v in (*d.constants, *d.fluents)}
        taken |= {t.name for t in d.tasks}
        taken |= {c.name for c in (*d.actions, *d.methods)}
        taken |= {o.name for o in model.objects}
        self.taken = taken

    def fresh(self, base: str) -> str:
        name, n = base, 2
        while name in self.taken:
            name, n = f"{base}_{n}", n + 1
        self.taken.add(name)
        return name


def fresh_local(base: str, used: Iterable[str]) -> str:
    """A name not in ``used`` (for parameters and labels inside one chronicle)."""
    taken = set(used)
    name, n = base, 2
    while name in taken:
        name, n = f"{base}{n}", n + 1
    return name


def params_by_name(chronicle: Chronicle) -> dict[str, Param]:
    return {p.name: p for p in (*chronicle.params, *chronicle.variables)}


# ------------------------------------------------------------- plans and their trees


def renumber(nodes: Sequence[DecompositionNode], prefix: str = "") -> tuple[DecompositionNode, ...]:
    """The same trees with every ``id`` recomputed from the labels (``g1/s2/s1``)."""
    out = []
    for node in nodes:
        path = f"{prefix}/{node.label}" if prefix else node.label
        out.append(replace(node, id=path, children=renumber(node.children, path)))
    return tuple(out)


def map_nodes(
    nodes: Sequence[DecompositionNode],
    rewrite: Callable[[DecompositionNode], DecompositionNode],
) -> tuple[DecompositionNode, ...]:
    """Rewrite every node bottom-up: children first, then the node itself."""
    out = []
    for node in nodes:
        node = replace(node, children=map_nodes(node.children, rewrite))
        out.append(rewrite(node))
    return tuple(out)


def event_gap(plan: Plan) -> Fraction:
    """The smallest positive distance between two event times of the plan (an action's
    start or end), or 1 when there is none: what a rewrite may use to fit actions in
    without crossing any other event."""
    times = sorted({t for a in plan.actions for t in (a.start, a.end)})
    gaps = [b - a for a, b in pairwise(times) if b > a]
    return min(gaps, default=Fraction(1))


@dataclass
class Ids:
    """Fresh action ids for a plan (``a7.1``, ``a7.2`` beside ``a7``)."""

    taken: set[str] = field(default_factory=set)

    @classmethod
    def of(cls, plan: Plan) -> Ids:
        return cls({a.id for a in plan.actions})

    def fresh(self, base: str) -> str:
        n = 1
        while f"{base}.{n}" in self.taken:
            n += 1
        name = f"{base}.{n}"
        self.taken.add(name)
        return name
