"""The ANML builder's rules for intervals and expressions, over what every rule needs:
positions and the problems found."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from fractions import Fraction
from typing import Any, cast

from lark import Token, Transformer, v_args
from lark.tree import Meta

from toolchain.anml.pieces import EffectRaw, QuantEffects, is_effect_like
from toolchain.chronicles import model as m
from toolchain.diagnostics import Diagnostic
from toolchain.syntax import span_of


def _interval(
    left_open: bool, right_open: bool, *, point: bool = False, whole: bool = False
) -> Callable[..., m.Interval]:
    """The rule for one bracket shape: ``[a, b)`` is ``_interval(False, True)``."""

    @v_args(meta=True)
    def rule(self: Shaping, meta: Meta, c: list[Any]) -> m.Interval:
        start, end = (m.START, m.END) if whole else (c[0], c[0] if point else c[1])
        return m.Interval(start, end, left_open, right_open, self._span(meta))

    return rule


def _operator(op: str) -> Callable[..., m.Op]:
    """The rule for a connective: its operands, whatever their number."""

    @v_args(meta=True)
    def rule(self: Shaping, meta: Meta, c: list[Any]) -> m.Op:
        return self._op(meta, op, c)

    return rule


class Shaping(Transformer[Token, Any]):
    """The rules for intervals and expressions, and what every rule needs: positions and
    the problems found (the builder adds declarations and statements)."""

    def __init__(self, filename: str) -> None:
        super().__init__()
        self.filename = filename
        self.diagnostics: list[Diagnostic] = []

    # -- positions -----------------------------------------------------------

    def _span(self, meta: Meta | Token) -> m.Span | None:
        return span_of(self.filename, meta)

    def _error(self, span: m.Span | None, message: str, hint: str | None = None) -> None:
        self.diagnostics.append(Diagnostic(span, message, hint))

    def _expr(self, item: object, span: m.Span | None) -> m.Expr:
        """An expression operand; effects cannot be operands."""
        if is_effect_like(item):
            self._error(
                getattr(item, "span", None) or span,
                "an assignment cannot be part of an expression",
                "use '==' to compare; ':=' assigns a value in an effect",
            )
            return m.Lit(False, span)
        return cast(m.Expr, item)

    # -- intervals -----------------------------------------------------------
    # one rule per bracket shape: which ends are open, and whether it is [all]

    point = _interval(False, False, point=True)
    all = _interval(False, False, whole=True)
    all_open = _interval(True, True, whole=True)
    closed = _interval(False, False)
    right_open = _interval(False, True)
    left_open = _interval(True, False)
    open = _interval(True, True)

    # -- expressions ---------------------------------------------------------

    def _op(self, meta: Meta, op: str, args: Sequence[object]) -> m.Op:
        span = self._span(meta)
        operands = tuple(self._expr(a, span) for a in args)
        return m.Op(cast(m.OpName, op), operands, span)

    implies = _operator("implies")
    or_ = _operator("or")
    xor = _operator("xor")
    and_ = _operator("and")
    not_ = _operator("not")

    @v_args(meta=True)
    def compare(self, meta: Meta, c: list[Any]) -> m.Op:
        """``a op b`` (a comparison, or arithmetic: ``arith`` is this rule too)."""
        return self._op(meta, str(c[1]), (c[0], c[2]))

    arith = compare

    @v_args(meta=True)
    def neg(self, meta: Meta, c: list[Any]) -> m.Expr:
        operand = c[1]
        span = self._span(meta)
        # `-1` (the minus sign touching a number) is a number; `- (1)` or `-x` stay operators
        if (
            isinstance(operand, m.Lit)
            and operand.kind != "bool"
            and operand.span is not None
            and span is not None
            and span.end_column - span.column == operand.span.end_column - operand.span.column + 1
        ):
            return m.Lit(-operand.value, span)
        return self._op(meta, "neg", (operand,))

    @v_args(meta=True)
    def wildcard(self, meta: Meta, c: list[Any]) -> m.Wildcard:
        return m.Wildcard(self._span(meta))

    @v_args(meta=True)
    def quant(self, meta: Meta, c: list[Any]) -> m.Expr | QuantEffects:
        keyword, params, *items = c
        span = self._span(meta)
        effects = [i for i in items if is_effect_like(i)]
        if effects and len(effects) != len(items):
            self._error(span, f"'{keyword}' mixes effects and conditions", "split it in two")
        if effects:
            if str(keyword) != "forall":
                self._error(span, "effects can only be quantified with 'forall'")
            flat: list[EffectRaw] = []
            for item in effects:
                inner = item.effects if isinstance(item, QuantEffects) else (item,)
                flat.extend(replace(e, forall=params.params + e.forall) for e in inner)
            return QuantEffects(tuple(flat), span)
        if str(keyword) == "forall":
            return m.Quant("forall", params.params, tuple(items), span)
        return m.Quant("exists", params.params, tuple(items), span)

    @v_args(meta=True)
    def ref(self, meta: Meta, c: list[Any]) -> m.Ref:
        name = c[0]
        span = self._span(meta)
        args = tuple(self._expr(a, span) for a in c[1:] if a is not None)
        return m.Ref(name.text, args, span)

    @v_args(meta=True)
    def int_lit(self, meta: Meta, c: list[Token]) -> m.Lit:
        return m.Lit(int(str(c[0])), self._span(meta))

    @v_args(meta=True)
    def real_lit(self, meta: Meta, c: list[Token]) -> m.Lit:
        return m.Lit(Fraction(str(c[0])), self._span(meta))

    @v_args(meta=True)
    def true_lit(self, meta: Meta, c: list[Token]) -> m.Lit:
        return m.Lit(True, self._span(meta))

    @v_args(meta=True)
    def false_lit(self, meta: Meta, c: list[Token]) -> m.Lit:
        return m.Lit(False, self._span(meta))
