"""The small HDDL form the writer lowers a model to, and the requirements it needs, as data.

A formula is an s-expression (:data:`SExp`): a word, or a tuple of them, written
``(head arg...)`` on one line; ``("at start", f)`` is ``(at start f)``. The rest are the
sections of an HDDL file as the reader knows them (``hddl.lark``): what the
:mod:`.printer` writes out is exactly this, and :func:`requirements` reads the
``:requirements`` off it rather than the lowering noting them as it goes.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import TypeAlias

__all__ = [
    "Action",
    "Definition",
    "DomainForm",
    "Function",
    "Htn",
    "Method",
    "Network",
    "ProblemForm",
    "SExp",
    "TypedNames",
    "requirements",
]

SExp: TypeAlias = "str | tuple[SExp, ...]"

TypedNames: TypeAlias = tuple[tuple[str, ...], str]
"""``a b - type``: names and their type."""

Params: TypeAlias = tuple[tuple[str, str], ...]
"""``?x - type ?y - type``: each variable (without ``?``) with its type."""


@dataclass(frozen=True)
class Function:
    """``(name ?p - t...) - number`` or ``- type`` (an object fluent)."""

    name: str
    params: Params
    type: str


@dataclass(frozen=True)
class Network:
    """A task network: ``:subtasks`` (or ``:ordered-subtasks``), ``:ordering``,
    ``:constraints``."""

    subtasks: tuple[tuple[str | None, SExp], ...] = ()
    """Each call with its label (None: the network is written without labels)."""
    ordered: bool = False
    orderings: tuple[SExp, ...] = ()
    constraints: tuple[SExp, ...] = ()


@dataclass(frozen=True)
class Definition:
    """What an action and a method have: ``:parameters``, and either ``:precondition``
    or, durative, ``:duration`` and ``:condition``."""

    name: str
    params: Params
    durative: bool
    duration: tuple[SExp, ...]
    """The ``:duration`` conjuncts; none: ``(>= ?duration 0)`` for an action, no key for a
    method."""
    conditions: tuple[SExp, ...]


@dataclass(frozen=True)
class Action(Definition):
    """``:action`` or ``:durative-action``."""

    effects: tuple[SExp, ...] = ()


@dataclass(frozen=True)
class Method(Definition):
    """``:method`` or ``:durative-method``: the task it refines and its network."""

    task: SExp = ()
    network: Network = Network()


@dataclass(frozen=True)
class DomainForm:
    name: str
    types: tuple[TypedNames, ...]
    constants: tuple[TypedNames, ...]
    predicates: tuple[tuple[str, Params], ...]
    functions: tuple[Function, ...]
    tasks: tuple[tuple[str, Params], ...]
    actions: tuple[Action, ...]
    methods: tuple[Method, ...]


@dataclass(frozen=True)
class Htn:
    params: Params
    network: Network


@dataclass(frozen=True)
class ProblemForm:
    name: str
    domain: str
    objects: tuple[TypedNames, ...]
    htn: Htn | None
    init: tuple[SExp, ...]
    goals: tuple[SExp, ...]


# ------------------------------------------------------------------ requirements

_NUMERIC = frozenset({"+", "-", "*", "/"})
_COMPARE = frozenset({"<", "<=", ">", ">="})
_TIMED = frozenset({"at start", "at end", "over all"})
_GD_HEADS = {
    "or": ":disjunctive-preconditions",
    "imply": ":disjunctive-preconditions",
    "not": ":negative-preconditions",
    "forall": ":universal-preconditions",
    "exists": ":existential-preconditions",
    "=": ":equality",
}
_EFFECT_HEADS = {
    "forall": ":conditional-effects",
    "when": ":conditional-effects",
    "increase": ":numeric-fluents",
    "decrease": ":numeric-fluents",
    "assign": ":numeric-fluents",
}


def _lists(items: Iterable[SExp]) -> Iterator[tuple[SExp, ...]]:
    return (i for i in items if isinstance(i, tuple) and i)


def _fexp(expr: SExp) -> Iterator[str]:
    """A numeric expression: arithmetic needs numeric fluents."""
    for node in _lists((expr,)):
        if node[0] in _NUMERIC:
            yield ":numeric-fluents"
        for arg in node[1:]:
            yield from _fexp(arg)


def _is_ordering(expr: tuple[SExp, ...]) -> bool:
    """A comparison of numbers and subtasks' timepoints (``(< (end t1) (start t2))``)."""

    def timepoint(node: SExp) -> bool:
        if isinstance(node, str):  # a number (a fraction: "(/ 1.0 3.0)") or a label
            return node[:1].isdigit() or node[:1] in "-.("
        if node[0] in ("start", "end"):
            return len(node) == 2 and isinstance(node[1], str)
        return node[0] in ("+", "-") and all(timepoint(a) for a in node[1:])

    return all(timepoint(a) for a in expr[1:])


def _gd(expr: SExp) -> Iterator[str]:
    """A condition: its connectives, quantifiers and comparisons."""
    for node in _lists((expr,)):
        head = node[0]
        if head in _TIMED:
            yield from _gd(node[1])
        elif head in ("forall", "exists"):
            yield _GD_HEADS[head]
            yield from _gd(node[2])
        elif head in _COMPARE or head == "=":
            yield ":numeric-fluents" if head in _COMPARE else ":equality"
            for arg in node[1:]:
                yield from _fexp(arg)
        elif head in _GD_HEADS or head == "and":
            yield from (_GD_HEADS[head],) if head in _GD_HEADS else ()
            for arg in node[1:]:
                yield from _gd(arg)


def _effect(expr: SExp) -> Iterator[str]:
    for node in _lists((expr,)):
        head = node[0]
        yield from (_EFFECT_HEADS[head],) if head in _EFFECT_HEADS else ()
        if head in _TIMED or head == "and":
            for arg in node[1:]:
                yield from _effect(arg)
        elif head == "forall":
            yield from _effect(node[2])
        elif head == "when":
            yield from _gd(node[1])
            yield from _effect(node[2])
        elif head in ("increase", "decrease", "assign"):
            yield from _fexp(node[2])


def _network(network: Network) -> Iterator[str]:
    for ordering in _lists(network.orderings):
        for arg in ordering[1:]:
            yield from _fexp(arg)
    for constraint in network.constraints:
        if isinstance(constraint, tuple) and constraint and _is_ordering(constraint):
            for arg in constraint[1:]:
                yield from _fexp(arg)
        else:
            yield from _gd(constraint)


def requirements(domain: DomainForm) -> list[str]:
    """The ``:requirements`` of ``domain``, sorted: what its sections and formulas use."""
    out = {":typing", ":hierarchy"}
    if domain.functions:
        numeric = [f.type == "number" for f in domain.functions]
        out.add(":numeric-fluents" if any(numeric) else ":object-fluents")
        if not all(numeric):
            out.add(":object-fluents")
    for action in domain.actions:
        if action.durative:
            out.add(":durative-actions")
        out.update(r for c in (*action.duration, *action.conditions) for r in _gd(c))
        out.update(r for e in action.effects for r in _effect(e))
    for method in domain.methods:
        if method.durative:
            out.add(":durative-actions")
        elif method.conditions:
            out.add(":method-preconditions")
        out.update(r for c in (*method.duration, *method.conditions) for r in _gd(c))
        out.update(_network(method.network))
    return sorted(out)
