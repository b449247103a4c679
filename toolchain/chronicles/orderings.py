"""Whether a chronicle's temporal constraints can hold together: a cycle of orderings
(``(< t0 t2) (< t2 t0)``, ``end(s1) < start(s2)`` and ``end(s2) < start(s1)``) makes a
method (or the problem's task network) unusable, and is reported where it closes.

The constraints read are those :func:`timing.comparison` reads with literal delays
(``tp1 + d op tp2``; ``!=`` and delays that are values are left out), with what holds in
every chronicle: ``start <= end``, each labelled subtask within it and
``start(s) <= end(s)``. They form a simple temporal network: a set of them is
inconsistent exactly when the network has a negative cycle, a strict ``<`` counting as an
infinitesimal below 0 (Bellman-Ford from a virtual source, linear in the constraints
times the timepoints, which stays small for a chronicle).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from toolchain.chronicles.model import Chronicle, Op
from toolchain.chronicles.operators import OPERATORS
from toolchain.chronicles.printer import show
from toolchain.chronicles.scope import Context
from toolchain.chronicles.timing import (
    END_ANCHOR,
    START_ANCHOR,
    Anchor,
    TimeError,
    comparison,
)
from toolchain.diagnostics import Span

Weight = tuple[Fraction, int]
"""A bound ``x - y <= c`` (``(c, 0)``) or ``x - y < c`` (``(c, -1)``): the second term
counts infinitesimals, so that a cycle of strict bounds summing to 0 is negative."""


@dataclass(frozen=True)
class Edge:
    """``target - source <= weight``: ``source`` reaches ``target`` at most ``weight`` later."""

    source: Anchor
    target: Anchor
    weight: Weight
    text: str | None  # the constraint as written; None for what every chronicle holds
    span: Span | None


def edges(chronicle: Chronicle, context: Context) -> list[Edge]:
    """The chronicle's temporal constraints as bounds between its timepoints."""
    out: list[Edge] = [Edge(END_ANCHOR, START_ANCHOR, (Fraction(0), 0), None, None)]  # start <= end
    for subtask in chronicle.subtasks:
        if subtask.label is None:
            continue
        first, last = Anchor("sub_start", subtask.label), Anchor("sub_end", subtask.label)
        zero: Weight = (Fraction(0), 0)
        out += [
            Edge(first, START_ANCHOR, zero, None, None),  # start <= start(s)
            Edge(last, first, zero, None, None),  # start(s) <= end(s)
            Edge(END_ANCHOR, last, zero, None, None),  # end(s) <= end
        ]
    for constraint in chronicle.constraints:
        expr = constraint.expr
        if not isinstance(expr, Op) or expr.op not in OPERATORS:
            continue
        if not OPERATORS[expr.op].is_comparison:
            continue
        try:
            bound = comparison(expr, context)
        except (TimeError, ZeroDivisionError):
            continue  # not a constraint between timepoints with literal delays
        if bound.negated:
            continue
        # left.anchor + dl op right.anchor + dr  <=>  left.anchor - right.anchor op dr - dl
        left, right = bound.left, bound.right
        gap = right.delay - left.delay
        text = show(expr)
        span = constraint.span
        strict = -1 if bound.op == "<" else 0
        out.append(Edge(right.anchor, left.anchor, (gap, strict), text, span))
        if bound.op == "==":
            out.append(Edge(left.anchor, right.anchor, (-gap, 0), text, span))
    return out


def cycle(chronicle: Chronicle, context: Context) -> list[Edge] | None:
    """A set of the chronicle's constraints that cannot hold together, in cycle order (None
    when they are consistent)."""
    graph = edges(chronicle, context)
    if not any(e.text is not None for e in graph):
        return None
    nodes = {e.source for e in graph} | {e.target for e in graph}
    distance: dict[Anchor, Weight] = {n: (Fraction(0), 0) for n in nodes}
    before: dict[Anchor, Edge] = {}
    changed: Anchor | None = None
    for _ in range(len(nodes)):
        changed = None
        for edge in graph:
            d, e = distance[edge.source]
            reach = (d + edge.weight[0], e + edge.weight[1])
            if reach < distance[edge.target]:
                distance[edge.target] = reach
                before[edge.target] = edge
                changed = edge.target
        if changed is None:
            return None
    assert changed is not None
    node = changed
    for _ in range(len(nodes)):  # walk back into the cycle
        node = before[node].source
    found: list[Edge] = []
    at = node
    while True:
        edge = before[at]
        found.append(edge)
        at = edge.source
        if at == node:
            break
    found.reverse()
    return found
