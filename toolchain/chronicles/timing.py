"""Linear time arithmetic of chronicles: `start + 5`, `end(s1)`, `end(s1) + 5 <= start(s2)`.

A timepoint expression is read as a linear sum of timepoints (:class:`Anchor`) plus a
rational constant (:class:`Linear`). An interval bound is one timepoint plus a delay, or a
number: an absolute time (:func:`timepoint`); a temporal constraint compares two of them
(:func:`difference`, :func:`comparison`). The converter (delays must be literal numbers:
unified-planning's timings) and the validator (delays may be any value without time, such
as a constant's, which it evaluates) both read time here; nothing here imports
unified-planning.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from dataclasses import dataclass
from fractions import Fraction
from typing import Generic, Literal, TypeVar

from toolchain.chronicles.model import Expr, Lit, Op, Ref
from toolchain.chronicles.operators import OPERATORS
from toolchain.chronicles.scope import Context
from toolchain.chronicles.walk import mentions_time
from toolchain.diagnostics import Span

AnchorKind = Literal["start", "end", "origin", "sub_start", "sub_end", "named"]


@dataclass(frozen=True, order=True)
class Anchor:
    """A timepoint of a chronicle, without delay.

    ``start``/``end``: the chronicle's own; ``origin``: absolute time 0;
    ``sub_start``/``sub_end``: of the subtask ``label``; ``named``: a declared timepoint.
    Its text is the name the chronicle gives it: ``start``, ``end(s1)``, ``mid``.
    """

    kind: AnchorKind
    label: str | None = None

    def __str__(self) -> str:
        if self.kind in ("sub_start", "sub_end"):
            return f"{self.kind[4:]}({self.label})"
        if self.kind == "named":
            return str(self.label)
        return self.kind


ORIGIN = Anchor("origin")
START_ANCHOR = Anchor("start")
END_ANCHOR = Anchor("end")


@dataclass(frozen=True, order=True)
class TimePoint:
    """``anchor + delay``."""

    anchor: Anchor
    delay: Fraction = Fraction(0)

    def __str__(self) -> str:
        if self.delay == 0:
            return str(self.anchor)
        if self.anchor == ORIGIN:
            return str(self.delay)
        sign = "+" if self.delay > 0 else "-"
        return f"{self.anchor} {sign} {abs(self.delay)}"


class TimeError(Exception):
    """A timepoint expression that is not linear in time (or not of the shape asked for)."""

    def __init__(self, span: Span | None, message: str, hint: str | None = None) -> None:
        super().__init__(message)
        self.span = span
        self.message = message
        self.hint = hint


K = TypeVar("K", bound=Hashable)
K2 = TypeVar("K2", bound=Hashable)


@dataclass
class Linear(Generic[K]):
    """``sum(coeff * term) + constant``; terms are anchors, or whatever they are renamed to."""

    terms: dict[K, Fraction]
    constant: Fraction

    def scaled(self, k: Fraction) -> Linear[K]:
        return Linear({a: c * k for a, c in self.terms.items()}, self.constant * k)

    def plus(self, other: Linear[K], sign: int = 1) -> Linear[K]:
        terms = dict(self.terms)
        for term, coeff in other.terms.items():
            terms[term] = terms.get(term, Fraction(0)) + sign * coeff
        return Linear(
            {a: c for a, c in terms.items() if c != 0}, self.constant + sign * other.constant
        )

    def minus(self, other: Linear[K]) -> Linear[K]:
        return self.plus(other, -1)

    def renamed(self, rename: Callable[[K], K2]) -> Linear[K2]:
        """The same sum over ``rename(term)`` (terms renamed alike are added up)."""
        out: Linear[K2] = Linear({}, self.constant)
        for term, coeff in self.terms.items():
            out = out.plus(Linear({rename(term): coeff}, Fraction(0)))
        return out


ValueOf = Callable[[Expr], Fraction]
"""The value of a subexpression without time (a delay such as ``dur(a, f, t)``)."""


def anchor_of(ref: Ref, context: Context) -> Anchor | None:
    """The anchor a Ref names, or None when it is not a timepoint."""
    symbol = context.resolve(ref)
    if symbol is None or symbol.kind != "timepoint":
        return None
    if ref.args:
        label = ref.args[0].name if isinstance(ref.args[0], Ref) else None
        return Anchor("sub_start" if ref.name == "start" else "sub_end", label)
    if symbol.name in ("start", "end") and symbol.decl is None:
        return START_ANCHOR if symbol.name == "start" else END_ANCHOR
    return Anchor("named", symbol.name)


def _span(expr: Expr) -> Span | None:
    return getattr(expr, "span", None)


def linear(expr: Expr, context: Context, value: ValueOf | None = None) -> Linear[Anchor]:
    """``expr`` as a linear sum of anchors; TimeError when it is not linear in time.

    Without ``value`` the delays must be literal numbers; with it, any subexpression that
    names no timepoint is a number given by ``value``.
    """
    if isinstance(expr, Lit):
        if expr.kind == "bool":
            raise TimeError(expr.span, "a boolean is not a time")
        return Linear({}, Fraction(expr.value))
    if isinstance(expr, Ref):
        symbol = context.resolve(expr)
        if symbol is not None and symbol.kind == "duration":
            return Linear({END_ANCHOR: Fraction(1), START_ANCHOR: Fraction(-1)}, Fraction(0))
        anchor = anchor_of(expr, context)
        if anchor is not None:
            return Linear({anchor: Fraction(1)}, Fraction(0))
        if value is None:
            raise TimeError(
                expr.span,
                f"'{expr.name}' in a timepoint expression: only numbers may be added to a "
                "timepoint",
                "delays must be literal numbers, e.g. 'start + 5'",
            )
    elif isinstance(expr, Op) and expr.op in ("+", "-", "neg", "*", "/"):
        forms = [linear(a, context, value) for a in expr.args]
        if expr.op == "neg":
            return forms[0].scaled(Fraction(-1))
        left, right = forms
        if expr.op in ("+", "-"):
            return left.plus(right, 1 if expr.op == "+" else -1)
        if expr.op == "*" and not left.terms:
            return right.scaled(left.constant)
        if not right.terms and (expr.op == "*" or right.constant != 0):
            return left.scaled(right.constant if expr.op == "*" else 1 / right.constant)
        raise TimeError(expr.span, f"'{expr.op}' cannot be applied to timepoints here")
    if value is not None and isinstance(expr, Ref | Op) and not mentions_time(expr, context):
        return Linear({}, value(expr))
    if isinstance(expr, Op):
        raise TimeError(expr.span, f"'{expr.op}' cannot be applied to timepoints here")
    raise TimeError(_span(expr), "not a timepoint expression")


def timepoint(expr: Expr, context: Context, value: ValueOf | None = None) -> TimePoint:
    """An interval bound: one anchor plus a delay, or a number (absolute time)."""
    form = linear(expr, context, value)
    if not form.terms:
        return TimePoint(ORIGIN, form.constant)
    if len(form.terms) == 1:
        ((anchor, coeff),) = form.terms.items()
        if coeff == 1:
            return TimePoint(anchor, form.constant)
    raise TimeError(
        _span(expr),
        "a timepoint must be one timepoint plus a constant delay",
        "e.g. 'start', 'end - 2', 'end(s1) + 5' or an absolute time '10'",
    )


def difference(expr: Op, context: Context, value: ValueOf | None = None) -> Linear[Anchor]:
    """``left - right`` of a comparison ``left op right`` (the constraint is ``diff op 0``)."""
    left, right = expr.args
    return linear(left, context, value).minus(linear(right, context, value))


ComparisonOp = Literal["<", "<=", "=="]


@dataclass(frozen=True)
class TimeComparison:
    """``left op right`` between two timepoints (``!=`` is the negation of ``==``)."""

    left: TimePoint
    op: ComparisonOp
    right: TimePoint
    negated: bool = False


def comparison(expr: Op, context: Context) -> TimeComparison:
    """``a op b`` over timepoints as ``tp1 + d op tp2`` (TimeError if not of that shape)."""
    op: str = expr.op
    operator = OPERATORS[expr.op]
    if not operator.is_comparison:
        raise TimeError(expr.span, f"'{expr.op}' is not a comparison")
    diff = difference(expr, context)
    if op in (">", ">="):  # a > b  <=>  b < a
        op, diff = str(operator.mirror), diff.scaled(Fraction(-1))
    negated = op == "!="
    if negated:
        op = "=="
    # diff op 0, with diff = sum(c * anchor) + k
    positive = [a for a, c in diff.terms.items() if c == 1]
    negative = [a for a, c in diff.terms.items() if c == -1]
    if len(diff.terms) == 2 and len(positive) == 1 and len(negative) == 1:
        # p - n + k op 0  <=>  p + k op n
        left, right = TimePoint(positive[0], diff.constant), TimePoint(negative[0])
    elif len(diff.terms) == 1 and positive:
        # p + k op 0  <=>  p + k op origin
        left, right = TimePoint(positive[0], diff.constant), TimePoint(ORIGIN)
    elif len(diff.terms) == 1 and negative:
        # -n + k op 0  <=>  origin + k op n
        left, right = TimePoint(ORIGIN, diff.constant), TimePoint(negative[0])
    else:
        raise TimeError(
            expr.span,
            "a temporal constraint must compare two timepoints with a constant delay",
            "e.g. 'end(s1) + 5 <= start(s2)' or 'duration <= 20'",
        )
    return TimeComparison(left, op, right, negated)  # type: ignore[arg-type]
