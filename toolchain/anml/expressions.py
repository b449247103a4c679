"""The ANML builder's rules for intervals and expressions, over what every rule needs:
positions and the problems found."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from fractions import Fraction
from typing import Any, cast

from lark import Token, Transformer, v_args
from lark.tree import Meta

from toolchain.anml.pieces import EffectRaw, QuantEffects, is_effect_like
from toolchain.chronicles.model import (
    END,
    START,
    Expr,
    Interval,
    Lit,
    Op,
    OpName,
    Quant,
    Ref,
    Span,
    Wildcard,
)
from toolchain.diagnostics import Diagnostic
from toolchain.syntax import span_of


class Shaping(Transformer[Token, Any]):
    """The rules for intervals and expressions, and what every rule needs: positions and
    the problems found (the builder adds declarations and statements)."""

    def __init__(self, filename: str) -> None:
        super().__init__()
        self.filename = filename
        self.diagnostics: list[Diagnostic] = []

    # -- positions -----------------------------------------------------------

    def _span(self, meta: Meta | Token) -> Span | None:
        return span_of(self.filename, meta)

    def _error(self, span: Span | None, message: str, hint: str | None = None) -> None:
        self.diagnostics.append(Diagnostic(span, message, hint))

    def _expr(self, item: object, span: Span | None) -> Expr:
        """An expression operand; effects cannot be operands."""
        if is_effect_like(item):
            self._error(
                getattr(item, "span", None) or span,
                "an assignment cannot be part of an expression",
                "use '==' to compare; ':=' assigns a value in an effect",
            )
            return Lit(False, span)
        return cast(Expr, item)

    # -- intervals -----------------------------------------------------------

    def _interval(self, meta: Meta, a: Expr, b: Expr, lo: bool, ro: bool) -> Interval:
        return Interval(a, b, lo, ro, self._span(meta))

    @v_args(meta=True)
    def point(self, meta: Meta, c: list[Any]) -> Interval:
        return self._interval(meta, c[0], c[0], False, False)

    @v_args(meta=True)
    def all(self, meta: Meta, c: list[Any]) -> Interval:
        return self._interval(meta, START, END, False, False)

    @v_args(meta=True)
    def all_open(self, meta: Meta, c: list[Any]) -> Interval:
        return self._interval(meta, START, END, True, True)

    @v_args(meta=True)
    def closed(self, meta: Meta, c: list[Any]) -> Interval:
        return self._interval(meta, c[0], c[1], False, False)

    @v_args(meta=True)
    def right_open(self, meta: Meta, c: list[Any]) -> Interval:
        return self._interval(meta, c[0], c[1], False, True)

    @v_args(meta=True)
    def left_open(self, meta: Meta, c: list[Any]) -> Interval:
        return self._interval(meta, c[0], c[1], True, False)

    @v_args(meta=True)
    def open(self, meta: Meta, c: list[Any]) -> Interval:
        return self._interval(meta, c[0], c[1], True, True)

    # -- expressions ---------------------------------------------------------

    def _op(self, meta: Meta, op: str, args: Sequence[object]) -> Op:
        span = self._span(meta)
        operands = tuple(self._expr(a, span) for a in args)
        return Op(cast(OpName, op), operands, span)

    @v_args(meta=True)
    def implies(self, meta: Meta, c: list[Any]) -> Op:
        return self._op(meta, "implies", c)

    @v_args(meta=True)
    def or_(self, meta: Meta, c: list[Any]) -> Op:
        return self._op(meta, "or", c)

    @v_args(meta=True)
    def xor(self, meta: Meta, c: list[Any]) -> Op:
        return self._op(meta, "xor", c)

    @v_args(meta=True)
    def and_(self, meta: Meta, c: list[Any]) -> Op:
        return self._op(meta, "and", c)

    @v_args(meta=True)
    def not_(self, meta: Meta, c: list[Any]) -> Op:
        return self._op(meta, "not", c)

    @v_args(meta=True)
    def compare(self, meta: Meta, c: list[Any]) -> Op:
        return self._op(meta, str(c[1]), (c[0], c[2]))

    @v_args(meta=True)
    def arith(self, meta: Meta, c: list[Any]) -> Op:
        return self._op(meta, str(c[1]), (c[0], c[2]))

    @v_args(meta=True)
    def neg(self, meta: Meta, c: list[Any]) -> Expr:
        operand = c[1]
        span = self._span(meta)
        # `-1` (the minus sign touching a number) is a number; `- (1)` or `-x` stay operators
        if (
            isinstance(operand, Lit)
            and operand.kind != "bool"
            and operand.span is not None
            and span is not None
            and span.end_column - span.column == operand.span.end_column - operand.span.column + 1
        ):
            return Lit(-operand.value, span)
        return self._op(meta, "neg", (operand,))

    @v_args(meta=True)
    def wildcard(self, meta: Meta, c: list[Any]) -> Wildcard:
        return Wildcard(self._span(meta))

    @v_args(meta=True)
    def quant(self, meta: Meta, c: list[Any]) -> Expr | QuantEffects:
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
            return Quant("forall", params.params, tuple(items), span)
        return Quant("exists", params.params, tuple(items), span)

    @v_args(meta=True)
    def ref(self, meta: Meta, c: list[Any]) -> Ref:
        name = c[0]
        span = self._span(meta)
        args = tuple(self._expr(a, span) for a in c[1:] if a is not None)
        return Ref(name.text, args, span)

    @v_args(meta=True)
    def int_lit(self, meta: Meta, c: list[Token]) -> Lit:
        return Lit(int(str(c[0])), self._span(meta))

    @v_args(meta=True)
    def real_lit(self, meta: Meta, c: list[Token]) -> Lit:
        return Lit(Fraction(str(c[0])), self._span(meta))

    @v_args(meta=True)
    def true_lit(self, meta: Meta, c: list[Token]) -> Lit:
        return Lit(True, self._span(meta))

    @v_args(meta=True)
    def false_lit(self, meta: Meta, c: list[Token]) -> Lit:
        return Lit(False, self._span(meta))
