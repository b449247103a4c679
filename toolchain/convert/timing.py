"""Timepoint arithmetic of the chronicle model: `start + 5`, `end(s1)`, `end(s1) + 5 <= start(s2)`.

A timepoint expression is read as a linear sum of timepoints plus a rational constant.
Interval bounds must be one timepoint plus a delay (or a bare number: an absolute time);
temporal constraints must compare two timepoints (or one timepoint and a number) with a
constant delay, which is what unified-planning can say. Nothing here imports unified-planning.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Literal

from toolchain.chronicles.model import Expr, Lit, Op, Ref
from toolchain.chronicles.scope import Context
from toolchain.diagnostics import Span

AnchorKind = Literal["start", "end", "origin", "sub_start", "sub_end", "named"]


@dataclass(frozen=True, order=True)
class Anchor:
    """A timepoint of a chronicle, without delay.

    ``start``/``end``: the chronicle's own; ``origin``: absolute time 0;
    ``sub_start``/``sub_end``: of the subtask ``label``; ``named``: a declared timepoint.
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


class NotTemporal(Exception):
    """The expression mentions no timepoint (it is an ordinary value expression)."""


class TimeError(Exception):
    """A timepoint expression unified-planning cannot express."""

    def __init__(self, span: Span | None, message: str, hint: str | None = None) -> None:
        super().__init__(message)
        self.span = span
        self.message = message
        self.hint = hint


@dataclass
class Linear:
    """``sum(coeff * anchor) + constant``."""

    terms: dict[Anchor, Fraction]
    constant: Fraction

    def scaled(self, k: Fraction) -> Linear:
        return Linear({a: c * k for a, c in self.terms.items()}, self.constant * k)

    def plus(self, other: Linear) -> Linear:
        terms = dict(self.terms)
        for anchor, coeff in other.terms.items():
            terms[anchor] = terms.get(anchor, Fraction(0)) + coeff
        return Linear({a: c for a, c in terms.items() if c != 0}, self.constant + other.constant)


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


def linear(expr: Expr, context: Context) -> Linear:
    """``expr`` as a linear sum of anchors; TimeError when it is not linear in time."""
    if isinstance(expr, Lit):
        if expr.kind == "bool":
            raise TimeError(expr.span, "a boolean is not a time")
        return Linear({}, Fraction(expr.value))
    if isinstance(expr, Ref):
        symbol = context.resolve(expr)
        if symbol is not None and symbol.kind == "duration":
            return Linear({END_ANCHOR: Fraction(1), START_ANCHOR: Fraction(-1)}, Fraction(0))
        anchor = anchor_of(expr, context)
        if anchor is None:
            raise TimeError(
                expr.span,
                f"'{expr.name}' in a timepoint expression: only numbers may be added to a "
                "timepoint",
                "delays must be literal numbers, e.g. 'start + 5'",
            )
        return Linear({anchor: Fraction(1)}, Fraction(0))
    if isinstance(expr, Op):
        if expr.op == "+":
            return linear(expr.args[0], context).plus(linear(expr.args[1], context))
        if expr.op == "-":
            right = linear(expr.args[1], context).scaled(Fraction(-1))
            return linear(expr.args[0], context).plus(right)
        if expr.op == "neg":
            return linear(expr.args[0], context).scaled(Fraction(-1))
        if expr.op == "*":
            left, right = linear(expr.args[0], context), linear(expr.args[1], context)
            if not left.terms:
                return right.scaled(left.constant)
            if not right.terms:
                return left.scaled(right.constant)
        raise TimeError(expr.span, f"'{expr.op}' cannot be applied to timepoints here")
    raise TimeError(getattr(expr, "span", None), "not a timepoint expression")


def timepoint(expr: Expr, context: Context) -> TimePoint:
    """An interval bound: one anchor plus a delay, or a number (absolute time)."""
    form = linear(expr, context)
    if not form.terms:
        return TimePoint(ORIGIN, form.constant)
    if len(form.terms) == 1:
        ((anchor, coeff),) = form.terms.items()
        if coeff == 1:
            return TimePoint(anchor, form.constant)
    raise TimeError(
        getattr(expr, "span", None),
        "a timepoint must be one timepoint plus a constant delay",
        "e.g. 'start', 'end - 2', 'end(s1) + 5' or an absolute time '10'",
    )


ComparisonOp = Literal["<", "<=", "=="]


@dataclass(frozen=True)
class TimeComparison:
    """``left op right`` between two timepoints (``!=`` is the negation of ``==``)."""

    left: TimePoint
    op: ComparisonOp
    right: TimePoint
    negated: bool = False


_FLIP = {">": "<", ">=": "<="}


def comparison(expr: Op, context: Context) -> TimeComparison:
    """``a op b`` over timepoints as ``tp1 + d op tp2`` (TimeError if not of that shape)."""
    op: str = expr.op
    left_expr, right_expr = expr.args
    if op in _FLIP:
        op = _FLIP[op]
        left_expr, right_expr = right_expr, left_expr
    negated = False
    if op == "!=":
        op, negated = "==", True
    if op not in ("<", "<=", "=="):
        raise TimeError(expr.span, f"'{expr.op}' is not a comparison")
    diff = linear(left_expr, context).plus(linear(right_expr, context).scaled(Fraction(-1)))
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
