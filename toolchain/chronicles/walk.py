"""Walking chronicle expressions: what they mention, and substituting names in them.

The one walker every stage asks "does this expression mention time, a fluent, a
variable": :func:`references` yields every :class:`Ref` with what it denotes, quantifiers
binding their variables on the way down; :func:`mentions` and its two common cases,
:func:`mentions_time` and :func:`mentions_fluent`, are built on it. :func:`substitute`
replaces free names by expressions (a quantifier's own variables are never replaced).
"""

from __future__ import annotations

from collections.abc import Collection, Iterator, Mapping
from dataclasses import replace

from toolchain.chronicles.model import Expr, Op, Quant, Ref
from toolchain.chronicles.scope import Context, Symbol, SymbolKind

TIME_KINDS: frozenset[SymbolKind] = frozenset({"timepoint", "duration"})
FLUENT_KINDS: frozenset[SymbolKind] = frozenset({"fluent"})


def references(expr: Expr, context: Context) -> Iterator[tuple[Ref, Symbol | None]]:
    """Every name in ``expr``, outermost first, with what it denotes there (None: unknown)."""
    if isinstance(expr, Ref):
        yield expr, context.resolve(expr)
        for arg in expr.args:
            yield from references(arg, context)
    elif isinstance(expr, Op):
        for arg in expr.args:
            yield from references(arg, context)
    elif isinstance(expr, Quant):
        inner = context.bind(expr.params)
        for item in expr.body:
            yield from references(item, inner)


def mentions(expr: Expr, context: Context, kinds: Collection[SymbolKind]) -> bool:
    """Does ``expr`` name something of one of these kinds?"""
    return any(s is not None and s.kind in kinds for _, s in references(expr, context))


def mentions_time(expr: Expr, context: Context) -> bool:
    """Does an expression name a timepoint (``start``, ``end(s1)``, ``duration``...)?"""
    return mentions(expr, context, TIME_KINDS)


def mentions_fluent(expr: Expr, context: Context) -> bool:
    """Does an expression read a fluent (anything that changes over time)?"""
    return mentions(expr, context, FLUENT_KINDS)


def substitute(expr: Expr, mapping: Mapping[str, Expr]) -> Expr:
    """``expr`` with every free bare name of ``mapping`` replaced (spans are kept)."""
    if not mapping:
        return expr
    if isinstance(expr, Ref):
        if not expr.args:
            return mapping.get(expr.name, expr)
        return replace(expr, args=tuple(substitute(a, mapping) for a in expr.args))
    if isinstance(expr, Op):
        return replace(expr, args=tuple(substitute(a, mapping) for a in expr.args))
    if isinstance(expr, Quant):
        bound = {p.name for p in expr.params}
        inner = {k: v for k, v in mapping.items() if k not in bound}
        return replace(expr, body=tuple(substitute(e, inner) for e in expr.body))
    return expr
