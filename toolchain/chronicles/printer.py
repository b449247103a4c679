"""The one expression printer: chronicle expressions, intervals and types in ANML notation.

Every stage that shows an expression uses it: the checker's messages (:func:`show`), the
validator's messages, ``hanml dump`` and the ANML writer. :class:`Printer` writes the
fewest parentheses that read back the same (the grammar's precedence, below) and prints
every name as it is; the ANML writer subclasses it to refuse names the grammar cannot
take back (keywords) and numbers that have no literal (:class:`Printer` hooks
:meth:`~Printer.name`, :meth:`~Printer.binder`, :meth:`~Printer.object_type` and
:meth:`~Printer.bound`).

Precedence, loose to tight: ``implies`` (right-associative), ``or``, ``xor``, ``and``,
``not``, the comparisons (non-associative), ``+ -``, ``* /``, unary ``-``, atoms. ``-``
directly before a number is part of the number, so ``Op("neg", (Lit(1),))`` prints
``-(1)`` and ``Lit(-1)`` prints ``-1``. An ``int`` prints as digits, a ``Fraction`` as a
decimal that is never taken for an int (``5.0``, ``0.25``); one without a finite decimal
form (``1/3``) as the division ``1.0 / 3.0``.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from fractions import Fraction

from toolchain.chronicles.model import (
    END,
    START,
    BoolType,
    Expr,
    Interval,
    IntType,
    Lit,
    ObjectType,
    Op,
    Param,
    Quant,
    RealType,
    Ref,
    ValueType,
    Wildcard,
)
from toolchain.chronicles.operators import COMPARISON_OPS

__all__ = [
    "Printer",
    "decimal",
    "leading_word",
    "print_expr",
    "print_interval",
    "print_type",
    "show",
]

# Binding strength, low to high (the grammar's rule chain).
IMPLIES, OR, XOR, AND, NOT, CMP, SUM, PROD, UNARY, ATOM = range(1, 11)

# op -> (its level, least level of the left operand, least level of the right operand)
_BINARY: dict[str, tuple[int, int, int]] = {
    "implies": (IMPLIES, OR, IMPLIES),
    "or": (OR, OR, XOR),
    "xor": (XOR, XOR, AND),
    "and": (AND, AND, NOT),
    **{op: (CMP, SUM, SUM) for op in COMPARISON_OPS},
    "+": (SUM, SUM, PROD),
    "-": (SUM, SUM, PROD),
    "*": (PROD, PROD, UNARY),
    "/": (PROD, PROD, UNARY),
}

NAME_NOT_AFTER = frozenset({*COMPARISON_OPS, "+", "-", "*", "/", "neg"})
"""After these operators ANML's lexer cannot take ``not`` as a keyword, so a reference may
be called ``not`` there (``x == not``); everywhere else it is the operator."""

_LEADING_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def leading_word(text: str) -> str | None:
    """The name ``text`` starts with, if any (a statement's first word)."""
    match = _LEADING_WORD.match(text)
    return match.group(0) if match else None


def decimal(value: Fraction) -> str | None:
    """``value`` as a finite decimal with at least one fractional digit, if it has one."""
    den = value.denominator
    twos = fives = 0
    while den % 2 == 0:
        den //= 2
        twos += 1
    while den % 5 == 0:
        den //= 5
        fives += 1
    if den != 1:
        return None
    digits = max(twos, fives)
    scaled = abs(value.numerator) * 10**digits // value.denominator
    whole, frac = divmod(scaled, 10**digits)
    sign = "-" if value < 0 else ""
    return f"{sign}{whole}.{str(frac).zfill(digits) if digits else '0'}"


class Printer:
    """Expressions, intervals and types in ANML notation, names as they are."""

    # -- hooks (the ANML writer checks names and numbers here) -----------------------

    def name(self, name: str, after_op: bool = False) -> str:
        """A reference's name; ``after_op``: the token before is an operator."""
        return name

    def binder(self, name: str, what: str, vtype: ValueType | str) -> str:
        """A name declared right after its type (``Location l``)."""
        return name

    def object_type(self, name: str) -> str:
        return name

    def bound(self, value: int | Fraction | None, *, real: bool) -> str:
        """A type bound: ``infinity``, digits, or a decimal (else the fraction ``1/3``)."""
        if value is None:
            return "infinity"
        if not real:
            return str(int(value))
        text = decimal(Fraction(value))
        return text if text is not None else str(Fraction(value))

    # -- types ---------------------------------------------------------------------

    def type(self, vtype: ValueType) -> str:
        """``boolean``, ``integer[0, 10]``, ``float``, ``Location``..."""
        if isinstance(vtype, BoolType):
            return "boolean"
        if isinstance(vtype, IntType | RealType):
            real = isinstance(vtype, RealType)
            keyword = "float" if real else "integer"
            if vtype.lower is None and vtype.upper is None:
                return keyword
            lower = "-infinity" if vtype.lower is None else self.bound(vtype.lower, real=real)
            return f"{keyword}[{lower}, {self.bound(vtype.upper, real=real)}]"
        if isinstance(vtype, ObjectType):
            return self.object_type(vtype.name)
        raise TypeError(f"not a type: {vtype!r}")

    def param(self, param: Param, what: str = "parameter") -> str:
        return f"{self.type(param.type)} {self.binder(param.name, what, param.type)}"

    def params(self, params: Iterable[Param], what: str = "parameter") -> str:
        return "(" + ", ".join(self.param(p, what) for p in params) + ")"

    # -- expressions -----------------------------------------------------------------

    def expr(self, expr: Expr) -> str:
        """One expression on one line, with the fewest parentheses that read back the same."""
        return self.operand(expr, IMPLIES)

    def ref(self, ref: Ref, after_op: bool = False) -> str:
        name = self.name(ref.name, after_op)
        if not ref.args:
            return name
        return f"{name}({', '.join(self.operand(a, IMPLIES) for a in ref.args)})"

    def operand(self, expr: Expr, least: int, after_op: bool = False) -> str:
        """``expr`` where the grammar takes a ``least``-level expression: parenthesised if
        looser. ``after_op``: the token before is an arithmetic or comparison operator."""
        if _level(expr) < least:
            return f"({self._expr(expr, False)})"
        return self._expr(expr, after_op)

    def _expr(self, expr: Expr, after_op: bool) -> str:
        if isinstance(expr, Lit):
            return _lit(expr)
        if isinstance(expr, Ref):
            return self.ref(expr, after_op)
        if isinstance(expr, Wildcard):
            return "*"
        if isinstance(expr, Quant):
            items = "".join(f" {self.operand(item, IMPLIES)};" for item in expr.body)
            params = self.params(expr.params, "quantified variable")
            return f"{expr.quantifier} {params} {{{items}{' ' if items else ''}}}"
        if isinstance(expr, Op):
            return self._op(expr, after_op)
        raise TypeError(f"not an expression: {expr!r}")

    def _op(self, expr: Op, after_op: bool) -> str:
        if expr.op == "not":
            (operand,) = expr.args
            return f"not {self.operand(operand, NOT)}"
        if expr.op == "neg":
            (operand,) = expr.args
            folds = isinstance(operand, Lit) and operand.kind != "bool"
            nested = isinstance(operand, Op) and operand.op == "neg"
            if folds or nested or _level(operand) < UNARY:
                return f"-({self._expr(operand, False)})"
            return f"-{self._expr(operand, True)}"
        if expr.op not in _BINARY or len(expr.args) != 2:
            raise ValueError(f"operator {expr.op!r} with {len(expr.args)} operands")
        _, left_least, right_least = _BINARY[expr.op]
        left, right = expr.args
        return (
            f"{self.operand(left, left_least, after_op)} {expr.op} "
            f"{self.operand(right, right_least, expr.op in NAME_NOT_AFTER)}"
        )

    # -- intervals ---------------------------------------------------------------------

    def first_bound(self, expr: Expr) -> str:
        """The first expression inside an interval: ``all`` there would be the keyword."""
        text = self.expr(expr)
        return f"({text})" if leading_word(text) == "all" else text

    def interval(self, interval: Interval) -> str:
        """``[all]``, ``(all)``, ``[e]``, ``[a, b]``, ``(a, b]``, ``[a, b)``, ``(a, b)``."""
        if interval.start == START and interval.end == END:
            if not interval.left_open and not interval.right_open:
                return "[all]"
            if interval.left_open and interval.right_open:
                return "(all)"
        if interval.is_point:
            return f"[{self.first_bound(interval.start)}]"
        left = "(" if interval.left_open else "["
        right = ")" if interval.right_open else "]"
        return f"{left}{self.first_bound(interval.start)}, {self.expr(interval.end)}{right}"


def _level(expr: Expr) -> int:
    """How tightly the printed form of ``expr`` binds."""
    if isinstance(expr, Lit):
        if expr.kind == "bool":
            return ATOM
        if expr.kind == "real" and decimal(Fraction(expr.value)) is None:
            return PROD  # printed as a division
        return UNARY if expr.value < 0 else ATOM
    if isinstance(expr, Op):
        if expr.op == "not":
            return NOT
        if expr.op == "neg":
            return UNARY
        return _BINARY[expr.op][0]
    return ATOM


def _lit(lit: Lit) -> str:
    if lit.kind == "bool":
        return "true" if lit.value else "false"
    if lit.kind == "int":
        return str(lit.value)
    value = Fraction(lit.value)
    text = decimal(value)
    if text is not None:
        return text
    return f"{decimal(Fraction(value.numerator))} / {decimal(Fraction(value.denominator))}"


PRINTER = Printer()


def print_expr(expr: Expr) -> str:
    """``expr`` in ANML notation, on one line."""
    return PRINTER.expr(expr)


def print_interval(interval: Interval) -> str:
    return PRINTER.interval(interval)


def print_type(vtype: ValueType) -> str:
    return PRINTER.type(vtype)


def show(expr: Expr, limit: int = 40) -> str:
    """``expr`` for a message: printed, and cut to ``limit`` characters."""
    text = print_expr(expr)
    return text if len(text) <= limit else text[: limit - 3] + "..."
