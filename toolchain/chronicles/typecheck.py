"""Typing of chronicle expressions and statements, with a positioned error for each problem.

:class:`Typer` gives the type of an expression while checking it (names resolved by
:mod:`toolchain.chronicles.scope`, operators by :mod:`toolchain.chronicles.operators`),
and checks what a statement asks of its parts: a boolean condition, timepoint bounds, a
value that fits its state variable, the arguments of a state variable, a task or an
action. :mod:`toolchain.chronicles.check` builds the whole model's check on it.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterable, Sequence
from fractions import Fraction

from toolchain.chronicles.model import (
    BOOL,
    ROOT_TYPE,
    BoolType,
    Condition,
    Expr,
    Interval,
    IntType,
    Lit,
    Model,
    ObjectType,
    Op,
    Param,
    Quant,
    RealType,
    Ref,
    Subtask,
    ValueType,
    Wildcard,
)
from toolchain.chronicles.operators import OPERATORS, OperandKind, Operator
from toolchain.chronicles.printer import show
from toolchain.chronicles.scope import (
    BUILTIN_TIMEPOINTS,
    TIME,
    Context,
    Symbol,
    SymbolTable,
    arith_type,
    type_of,
)
from toolchain.diagnostics import NESTING_LIMIT, Diagnostic, Span

NUMBER_LIMIT = 536_870_910
"""Aries's largest integer: ``IntCst::MAX / 4 - 1`` of its 32-bit ``IntCst`` (aries
``solver/src/core/cst.rs``); a number beyond it ends in Aries's "Value out of range"."""

# ------------------------------------------------------------------ rendering bits


def type_name(vtype: ValueType) -> str:
    """A type as messages show it: a literal's one-point range is just ``integer``."""
    if (
        isinstance(vtype, IntType | RealType)
        and vtype.lower is not None
        and vtype.lower == vtype.upper
    ):
        return "integer" if isinstance(vtype, IntType) else "float"
    return str(vtype)


def article(vtype: ValueType) -> str:
    """``a UAV``, ``an Obstacle``, ``boolean``, ``integer[1, 3]``."""
    if not isinstance(vtype, ObjectType):
        return type_name(vtype)
    name = vtype.name
    first = name[:1].upper()
    vowel = first in "AEIO" or (
        first == "U" and not name.isupper() and not name.lower().startswith(("uni", "use", "usu"))
    )
    return f"{'an' if vowel else 'a'} {name}"


def _describe(expr: Expr, vtype: ValueType) -> str:
    return f"'{show(expr)}' of type {type_name(vtype)}"


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def suggest(name: str, candidates: Iterable[str]) -> str:
    match = difflib.get_close_matches(name, [c for c in candidates if c != name], n=1)
    return f" (did you mean '{match[0]}'?)" if match else ""


KIND_WORDS = {
    "param": "a parameter",
    "variable": "a variable",
    "quantified": "a quantified variable",
    "object": "an object",
    "timepoint": "a timepoint",
    "duration": "the duration",
    "fluent": "a fluent",
    "constant": "a constant",
}


def is_number(vtype: ValueType | None) -> bool:
    return isinstance(vtype, IntType | RealType)


# ------------------------------------------------------------------------ the typer


class Typer:
    """Checks expressions and statements of one model; ``diagnostics`` collects the problems."""

    def __init__(self, model: Model) -> None:
        self.model = model
        self.table = SymbolTable(model)
        self.diagnostics: list[Diagnostic] = []
        self.where: Span | None = None  # the statement being checked, for nodes without a span
        self.depth = 0  # of the expression being checked (:meth:`_expr`)

    # -- reporting -------------------------------------------------------------

    def error(self, span: Span | None, message: str, hint: str | None = None) -> None:
        self.diagnostics.append(Diagnostic(span or self.where, message, hint))

    def _at(self, node: object, length: int | None = None) -> Span | None:
        span: Span | None = getattr(node, "span", None)
        if span is None:
            return self.where
        return span.narrow(length) if length is not None else span

    def _name_at(self, ref: Ref) -> Span | None:
        return self._at(ref, len(ref.name))

    # -- types and parameters -----------------------------------------------------

    def _type(self, vtype: ValueType, fallback: Span | None) -> None:
        """A type used in a signature or a declaration must exist."""
        if isinstance(vtype, ObjectType):
            if not self.table.has_type(vtype.name):
                span = vtype.span.narrow(len(vtype.name)) if vtype.span else fallback
                known = [ROOT_TYPE, *self.table.types]
                self.error(span, f"unknown type '{vtype.name}'{suggest(vtype.name, known)}")
        elif (
            isinstance(vtype, IntType | RealType)
            and vtype.lower is not None
            and vtype.upper is not None
            and vtype.lower > vtype.upper
        ):
            self.error(vtype.span or fallback, f"empty range in '{vtype}'")

    def _object_type(self, name: str, span: Span | None) -> None:
        if not self.table.has_type(name):
            known = [ROOT_TYPE, *self.table.types]
            self.error(span, f"unknown type '{name}'{suggest(name, known)}")

    def _params(self, params: Sequence[Param], owner: str) -> None:
        seen: dict[str, Span | None] = {}
        for param in params:
            self._type(param.type, param.span)
            if param.name in seen:
                first = seen[param.name]
                where = f" (first declared at {first})" if first else ""
                self.error(
                    self._at(param, len(param.name)),
                    f"duplicate parameter '{param.name}' in {owner}{where}",
                )
            else:
                seen[param.name] = param.span

    # -- statements --------------------------------------------------------------

    def _condition(self, condition: Condition, context: Context) -> None:
        self.where = condition.span
        self._interval(condition.interval, context)
        self._boolean(condition.expr, context, "condition")

    def _interval(self, interval: Interval, context: Context) -> None:
        bounds = (
            [interval.start] if interval.start == interval.end else [interval.start, interval.end]
        )
        for bound in bounds:
            vtype = self._expr(bound, context)
            if vtype is not None and not is_number(vtype):
                self.error(
                    self._at(bound),
                    f"an interval bound must be a timepoint, got {_describe(bound, vtype)}",
                )
            elif vtype is not None:
                self._timepoint_shape(bound, context)

    def _timepoint_shape(self, bound: Expr, context: Context) -> None:
        """An interval bound is one timepoint plus a delay (``end - 2``), or a number: the
        shape the converter and the validator read (:func:`timing.timepoint`)."""
        from toolchain.chronicles.timing import TimeError, timepoint

        try:
            timepoint(bound, context, value=lambda _: Fraction(1))
        except TimeError as error:
            self.error(error.span or self._at(bound), error.message, error.hint)
        except ZeroDivisionError:
            pass  # the delay's value is not known here (a division by a constant)

    def _boolean(self, expr: Expr, context: Context, what: str) -> None:
        vtype = self._expr(expr, context)
        if vtype is not None and not isinstance(vtype, BoolType):
            self.error(self._at(expr), f"{what} must be boolean, got {_describe(expr, vtype)}")

    def _value(self, expr: Expr, expected: ValueType, context: Context, what: str) -> None:
        vtype = self._expr(expr, context)
        if vtype is not None and not self.table.assignable(vtype, expected):
            self.error(
                self._at(expr),
                f"{what} must be {article(expected)}, got {_describe(expr, vtype)}",
            )

    def _target(self, target: Ref, context: Context, wildcards: bool = False) -> Symbol | None:
        """The state variable an effect or a value assignment changes (arguments checked)."""
        symbol = context.resolve(target)
        if symbol is None:
            self._unknown(target, context)
            for arg in target.args:
                self._expr(arg, context, wildcards)
            return None
        if not symbol.is_state_var:
            self.error(
                self._name_at(target),
                f"cannot assign to '{target.name}': it is {KIND_WORDS[symbol.kind]}, not a fluent",
            )
            return None
        self._arguments(
            target.name, symbol.params, target.args, context, self._name_at(target), wildcards
        )
        return symbol

    # -- expressions -------------------------------------------------------------

    def _unknown(self, ref: Ref, context: Context) -> None:
        if ref.args:
            message = f"unknown fluent '{ref.name}'"
            candidates = context.visible_names(applied=True)
        else:
            message = f"unknown name '{ref.name}'"
            candidates = context.visible_names()
        self.error(self._name_at(ref), message + suggest(ref.name, candidates))

    def _arguments(
        self,
        name: str,
        params: Sequence[Param],
        args: Sequence[Expr],
        context: Context,
        span: Span | None,
        wildcards: bool = False,
    ) -> None:
        """Arity, then each argument's type against its parameter's."""
        trailing = wildcards and bool(args) and isinstance(args[-1], Wildcard)
        if len(args) != len(params) and not (trailing and len(args) <= len(params)):
            self.error(
                span,
                f"'{name}' takes {_plural(len(params), 'argument')}, got {len(args)}",
            )
        for index, arg in enumerate(args):
            vtype = self._expr(arg, context, wildcards)
            if index >= len(params) or vtype is None:
                continue
            expected = params[index].type
            if not self.table.assignable(vtype, expected):
                self.error(
                    self._at(arg),
                    f"argument {index + 1} of '{name}' must be {article(expected)}, "
                    f"got {_describe(arg, vtype)}",
                )

    def _expr(self, expr: Expr, context: Context, wildcards: bool = False) -> ValueType | None:
        """Check ``expr`` and give its type (None when unknown, already reported).

        ``wildcards`` allows a ``*`` here (the arguments of a value assignment). An
        expression nested deeper than :data:`NESTING_LIMIT` is an error at its outermost
        too-deep part: the converter, the writers and the validator recurse into it.
        """
        if self.depth >= NESTING_LIMIT:
            self.error(
                self._at(expr),
                "nested too deeply",
                f"keep expressions under {NESTING_LIMIT} levels deep",
            )
            return None
        self.depth += 1
        try:
            return self._typed(expr, context, wildcards)
        finally:
            self.depth -= 1

    def _typed(self, expr: Expr, context: Context, wildcards: bool) -> ValueType | None:
        if isinstance(expr, Lit):
            value = expr.value
            if (
                not isinstance(value, bool)
                and isinstance(value, int | Fraction)
                and not -NUMBER_LIMIT <= value <= NUMBER_LIMIT
            ):
                self.error(
                    self._at(expr),
                    f"the number {show(expr)} is out of the planner's range",
                    f"Aries plans with integers from -{NUMBER_LIMIT} to {NUMBER_LIMIT}",
                )
            return type_of(expr, context)
        if isinstance(expr, Wildcard):
            if not wildcards:
                self.error(
                    self._at(expr),
                    "wildcard '*' is only allowed in the arguments of a value assignment",
                    "e.g. 'distance(a, *) := 0;' gives every 'distance(a, x)' the value 0",
                )
            return None
        if isinstance(expr, Ref):
            return self._ref(expr, context)
        if isinstance(expr, Quant):
            self._params(expr.params, expr.quantifier)
            inner = context.bind(expr.params)
            for item in expr.body:
                self._boolean(item, inner, "condition")
            return BOOL
        return self._op(expr, context)

    def _ref(self, ref: Ref, context: Context) -> ValueType | None:
        symbol = context.resolve(ref)
        if symbol is None:
            if (
                ref.name in BUILTIN_TIMEPOINTS
                and ref.args
                and context.chronicle is not None
                and ref.name not in self.table.state_vars
            ):
                self._label(ref, context)
                return TIME
            self._unknown(ref, context)
            for arg in ref.args:
                self._expr(arg, context)
            return None
        if symbol.is_state_var:
            self._arguments(ref.name, symbol.params, ref.args, context, self._name_at(ref))
        elif ref.args and not isinstance(symbol.decl, Subtask):
            self.error(
                self._name_at(ref),
                f"'{ref.name}' is {KIND_WORDS[symbol.kind]} and takes no arguments",
            )
            for arg in ref.args:
                self._expr(arg, context)
        vtype = symbol.type
        if isinstance(vtype, ObjectType) and not self.table.has_type(vtype.name):
            return None  # an unknown type, already reported where it is declared
        return vtype

    def _label(self, ref: Ref, context: Context) -> None:
        """``start(x)`` / ``end(x)`` where ``x`` is not a subtask label."""
        arg = ref.args[0] if len(ref.args) == 1 else None
        if isinstance(arg, Ref) and not arg.args:
            hint = suggest(arg.name, context.labels)
            self.error(self._name_at(arg), f"unknown subtask label '{arg.name}'{hint}")
        else:
            self.error(
                self._name_at(ref),
                f"'{ref.name}' takes one subtask label, e.g. '{ref.name}(s1)'",
            )

    def _op(self, expr: Op, context: Context) -> ValueType | None:
        operator = OPERATORS[expr.op]
        operands = [self._expr(arg, context) for arg in expr.args]
        pairs = list(zip(expr.args, operands, strict=True))
        if operator.is_comparison:
            self._comparison(expr, operator, pairs)
            return BOOL
        fits, words = _OPERANDS[operator.operands]
        for arg, vtype in pairs:
            if vtype is not None and not fits(vtype):
                self.error(
                    self._at(arg),
                    f"operand of '{expr.op}' must be {words}, got {_describe(arg, vtype)}",
                )
        return BOOL if operator.result == "boolean" else arith_type(expr, operands)

    def _comparison(
        self, expr: Op, operator: Operator, pairs: list[tuple[Expr, ValueType | None]]
    ) -> None:
        (left, lt), (right, rt) = pairs
        if lt is None or rt is None:
            return
        if operator.operands == "any":
            comparable = (
                (is_number(lt) and is_number(rt))
                or (isinstance(lt, BoolType) and isinstance(rt, BoolType))
                or (
                    isinstance(lt, ObjectType)
                    and isinstance(rt, ObjectType)
                    and (
                        self.table.is_subtype(lt.name, rt.name)
                        or self.table.is_subtype(rt.name, lt.name)
                    )
                )
            )
        else:
            comparable = is_number(lt) and is_number(rt)
        if not comparable:
            self.error(
                self._at(expr),
                f"cannot compare {_describe(left, lt)} with {_describe(right, rt)} "
                f"using '{expr.op}'",
                None if operator.operands == "any" else f"'{expr.op}' compares numbers",
            )


_OPERANDS: dict[OperandKind, tuple[Callable[[ValueType], bool], str]] = {
    "boolean": (lambda t: isinstance(t, BoolType), "boolean"),
    "number": (is_number, "a number"),
}
"""What an operand of a boolean or arithmetic operator must be, and how messages say it."""
