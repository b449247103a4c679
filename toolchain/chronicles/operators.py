"""The operator table: what each operator of chronicle expressions takes, gives and computes.

One row per :data:`OpName`, read by every stage that handles an operator application: the
type checker (:mod:`toolchain.chronicles.check`: what the operands must be, what the
result is), the converter (:mod:`toolchain.convert.expressions`: which operators compare,
and its own table of unified-planning builders, one per row) and the validator's evaluator
(:mod:`toolchain.validate.semantics`: the value on plain values).

Values are what a state variable or a parameter holds in a plan: a boolean, a number
(always a :class:`~fractions.Fraction`) or an object's name (:data:`Value`).
"""

from __future__ import annotations

import operator
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Literal, TypeAlias

OpName: TypeAlias = Literal[
    "not", "and", "or", "xor", "implies",
    "==", "!=", "<", "<=", ">", ">=",
    "+", "-", "*", "/", "neg",
]  # fmt: skip

Value: TypeAlias = bool | Fraction | str
"""A value: a boolean, a number (always a Fraction) or an object name."""

OperandKind: TypeAlias = Literal["boolean", "number", "any"]
ResultKind: TypeAlias = Literal["boolean", "number"]


def same(a: Value, b: Value) -> bool:
    """Equality that keeps booleans apart from numbers (``True == 1`` in Python)."""
    if isinstance(a, bool) or isinstance(b, bool):
        return isinstance(a, bool) and isinstance(b, bool) and a is b
    return a == b


@dataclass(frozen=True)
class Operator:
    """One operator.

    * ``operands``: what every operand must be (``any``: of comparable types, for ``==``);
    * ``result``: a truth value or a number;
    * ``apply``: the value, given the operands' values (already of the operand kind);
    * ``short_circuit``: ``(v, r)``, when the first operand is ``v`` the value is ``r``
      whatever the others (``false and x`` is false): the others are not evaluated;
    * ``mirror``: a comparison with its operands swapped (``a > b`` is ``b < a``).
    """

    name: OpName
    arity: int
    operands: OperandKind
    result: ResultKind
    apply: Callable[..., Any]
    short_circuit: tuple[bool, bool] | None = None
    mirror: OpName | None = None

    @property
    def is_comparison(self) -> bool:
        """Compares two values (numbers, or anything for ``==``/``!=``) into a truth value."""
        return self.result == "boolean" and self.operands != "boolean"


def _implies(a: bool, b: bool) -> bool:
    return (not a) or b


def _differ(a: Value, b: Value) -> bool:
    return not same(a, b)


_ROWS = (
    Operator("not", 1, "boolean", "boolean", operator.not_),
    Operator("and", 2, "boolean", "boolean", operator.and_, short_circuit=(False, False)),
    Operator("or", 2, "boolean", "boolean", operator.or_, short_circuit=(True, True)),
    Operator("xor", 2, "boolean", "boolean", operator.ne),
    Operator("implies", 2, "boolean", "boolean", _implies, short_circuit=(False, True)),
    Operator("==", 2, "any", "boolean", same, mirror="=="),
    Operator("!=", 2, "any", "boolean", _differ, mirror="!="),
    Operator("<", 2, "number", "boolean", operator.lt, mirror=">"),
    Operator("<=", 2, "number", "boolean", operator.le, mirror=">="),
    Operator(">", 2, "number", "boolean", operator.gt, mirror="<"),
    Operator(">=", 2, "number", "boolean", operator.ge, mirror="<="),
    Operator("+", 2, "number", "number", operator.add),
    Operator("-", 2, "number", "number", operator.sub),
    Operator("*", 2, "number", "number", operator.mul),
    Operator("/", 2, "number", "number", operator.truediv),
    Operator("neg", 1, "number", "number", operator.neg),
)

OPERATORS: dict[OpName, Operator] = {row.name: row for row in _ROWS}
"""Every operator by name (the parser's, the checker's, the converter's, the validator's)."""

BOOLEAN_OPS = frozenset(n for n, o in OPERATORS.items() if o.operands == "boolean")
COMPARISON_OPS = frozenset(n for n, o in OPERATORS.items() if o.is_comparison)
ARITHMETIC_OPS = frozenset(n for n, o in OPERATORS.items() if o.result == "number")
