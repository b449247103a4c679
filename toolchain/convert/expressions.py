"""Expressions of the chronicle model as unified-planning FNodes.

Names are resolved with :mod:`toolchain.chronicles.scope`; local names (parameters,
variables, quantified variables being expanded) come from a substitution. Operators Aries
does not read (``implies``, ``xor``, boolean ``==``) are rewritten into ``and``/``or``/``not``
(an equivalence). Quantifiers over a finite domain (objects of a type, booleans, a small
bounded integer range) are expanded into conjunctions/disjunctions over the problem's
objects, which is exact since the objects are fixed; others stay UP ``Forall``/``Exists``.
Timepoints are only allowed where a ``time`` builder is given (constraints).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from fractions import Fraction

import unified_planning.model as upm
from unified_planning.environment import Environment
from unified_planning.model import FNode
from unified_planning.model.expression import ExpressionManager

from toolchain.chronicles.model import (
    BoolType,
    Expr,
    IntType,
    Lit,
    Op,
    Param,
    Quant,
    RealType,
    Ref,
    ValueType,
    Wildcard,
)
from toolchain.chronicles.operators import OPERATORS, OpName, Value
from toolchain.chronicles.scope import Context, SymbolTable, Unenumerable
from toolchain.chronicles.timing import TimeComparison, TimeError, TimePoint, comparison
from toolchain.chronicles.walk import mentions_time
from toolchain.convert.refused import Refused, span_of
from toolchain.diagnostics import Span

MAX_EXPANSION = 10_000
"""Largest domain (product of the quantified variables' domains) expanded in place."""

Subst = Mapping[str, FNode]
TimeBuilder = Callable[[TimePoint, Span | None], FNode]


def negation(em: ExpressionManager, node: FNode) -> FNode:
    """``not node`` with the negation pushed down to the atoms (``not (a and b)`` is
    ``not a or not b``): Aries reads ``not`` only on an atom or a comparison."""
    if node.is_and():
        return em.Or(*[negation(em, a) for a in node.args])
    if node.is_or():
        return em.And(*[negation(em, a) for a in node.args])
    if node.is_not():
        return node.arg(0)
    return em.Not(node)


def _iff(em: ExpressionManager, a: FNode, b: FNode) -> FNode:
    return em.Or(em.And(a, b), em.And(negation(em, a), negation(em, b)))


def _equals(em: ExpressionManager, a: FNode, b: FNode) -> FNode:
    """``==``: a boolean equivalence is spelled with and/or/not (Aries reads no boolean ``==``)."""
    if a.type.is_bool_type() and b.type.is_bool_type():
        return _iff(em, a, b)
    return em.Equals(a, b)


UP_OPERATORS: dict[OpName, Callable[..., FNode]] = {
    "not": negation,
    "and": lambda em, a, b: em.And(a, b),
    "or": lambda em, a, b: em.Or(a, b),
    "implies": lambda em, a, b: em.Or(negation(em, a), b),
    "xor": lambda em, a, b: em.Or(em.And(a, negation(em, b)), em.And(negation(em, a), b)),
    "==": _equals,
    "!=": lambda em, a, b: negation(em, _equals(em, a, b)),
    "<": lambda em, a, b: em.LT(a, b),
    "<=": lambda em, a, b: em.LE(a, b),
    ">": lambda em, a, b: em.GT(a, b),
    ">=": lambda em, a, b: em.GE(a, b),
    "+": lambda em, a, b: em.Plus(a, b),
    "-": lambda em, a, b: em.Minus(a, b),
    "*": lambda em, a, b: em.Times(a, b),
    "/": lambda em, a, b: em.Div(a, b),
    "neg": lambda em, a: em.Times(em.Int(-1), a),
}
"""Each operator of :data:`~toolchain.chronicles.operators.OPERATORS` as unified-planning
builds it (operators Aries does not read rewritten into an equivalent; negations pushed
down to the atoms)."""


class Expressions:
    """Builds FNodes for the model's expressions in one UP environment."""

    def __init__(
        self,
        env: Environment,
        table: SymbolTable,
        user_types: Mapping[str, upm.Type],
        fluents: Mapping[str, upm.Fluent],
        objects: Mapping[str, upm.Object],
    ) -> None:
        self.env = env
        self.em = env.expression_manager
        self.tm = env.type_manager
        self.table = table
        self.user_types = user_types
        self.fluents = fluents
        self.objects = objects

    # -- types ----------------------------------------------------------------

    def up_type(self, vtype: ValueType, span: Span | None = None) -> upm.Type:
        if isinstance(vtype, BoolType):
            return self.tm.BoolType()
        if isinstance(vtype, IntType):
            return self.tm.IntType(vtype.lower, vtype.upper)
        if isinstance(vtype, RealType):
            return self.tm.RealType(vtype.lower, vtype.upper)
        if vtype.name not in self.user_types:
            raise Refused(span or vtype.span, f"unknown type '{vtype.name}'")
        return self.user_types[vtype.name]

    def constant(self, value: Value) -> FNode:
        """A value of the chronicle model (an object's name, a boolean, a number)."""
        if isinstance(value, bool):
            return self.em.Bool(value)
        if isinstance(value, str):
            return self.em.ObjectExp(self.objects[value])
        if value.denominator == 1:
            return self.em.Int(int(value))
        return self.em.Real(value)

    def domain(self, vtype: ValueType) -> list[FNode] | None:
        """Every value of a type when there are finitely (and few enough) many, else None."""
        values = self.table.values_of(vtype)
        if values is None:
            return None
        return [self.constant(v) for v in values if not isinstance(v, str) or v in self.objects]

    def groundings(
        self, params: Sequence[Param], subst: Subst, limit: int | None = MAX_EXPANSION
    ) -> Iterator[dict[str, FNode]]:
        """``subst`` extended with every binding of ``params``; raises
        :class:`~toolchain.chronicles.scope.Unenumerable` when there are too many."""
        bindings = self.table.groundings(params, limit=limit)

        def generate() -> Iterator[dict[str, FNode]]:
            for binding in bindings:
                if all(not isinstance(v, str) or v in self.objects for v in binding.values()):
                    yield {**subst, **{k: self.constant(v) for k, v in binding.items()}}

        return generate()

    # -- values ---------------------------------------------------------------

    def value(
        self,
        expr: Expr,
        context: Context,
        subst: Subst,
        time: TimeBuilder | None = None,
    ) -> FNode:
        """The FNode of ``expr``; ``time`` builds timepoints (None: timepoints are refused)."""
        em = self.em
        if isinstance(expr, Lit):
            if expr.kind == "bool":
                return em.Bool(bool(expr.value))
            if expr.kind == "int":
                return em.Int(int(expr.value))
            return em.Real(Fraction(expr.value))
        if isinstance(expr, Wildcard):
            raise Refused(expr.span, "a wildcard '*' is only allowed in a value assignment")
        if isinstance(expr, Ref):
            return self._ref(expr, context, subst, time)
        if isinstance(expr, Quant):
            return self._quant(expr, context, subst, time)
        if isinstance(expr, Op):
            return self._op(expr, context, subst, time)
        raise Refused(span_of(expr), f"cannot convert {expr!r}")  # pragma: no cover

    def _ref(self, ref: Ref, context: Context, subst: Subst, time: TimeBuilder | None) -> FNode:
        if not ref.args and ref.name in subst:
            return subst[ref.name]
        symbol = context.resolve(ref)
        if symbol is None:
            raise Refused(ref.span, f"unknown name '{ref.name}'")
        if symbol.kind == "object":
            return self.em.ObjectExp(self.objects[symbol.name])
        if symbol.kind in ("fluent", "constant"):
            fluent = self.fluents.get(symbol.name)
            if fluent is None:
                raise Refused(ref.span, f"unknown state variable '{ref.name}'")
            args = [self.value(a, context, subst, time) for a in ref.args]
            if len(args) != fluent.arity:
                raise Refused(
                    ref.span,
                    f"'{ref.name}' takes {fluent.arity} argument(s), got {len(args)}",
                )
            return self.em.FluentExp(fluent, args)
        if symbol.kind in ("timepoint", "duration"):
            raise Refused(
                ref.span,
                f"the timepoint '{ref.name}' may only appear in a temporal constraint or an "
                "interval",
            )
        raise Refused(ref.span, f"'{ref.name}' is not bound here")

    def _quant(
        self, quant: Quant, context: Context, subst: Subst, time: TimeBuilder | None
    ) -> FNode:
        inner = context.bind(quant.params)
        # names bound by the quantifier shadow outer substitutions
        outer = {k: v for k, v in subst.items() if k not in {p.name for p in quant.params}}
        combine = self.em.And if quant.quantifier == "forall" else self.em.Or
        try:
            grounded = self.groundings(quant.params, outer)
        except Unenumerable:
            pass  # a UP quantifier
        else:
            parts = [
                combine(*[self.value(e, inner, g, time) for e in quant.body]) for g in grounded
            ]
            if quant.quantifier == "forall":
                return self.em.And(*parts)
            return self.em.Or(*parts)
        variables = [
            upm.Variable(p.name, self.up_type(p.type, p.span), self.env) for p in quant.params
        ]
        bound = dict(outer)
        bound.update({v.name: self.em.VariableExp(v) for v in variables})
        body = combine(*[self.value(e, inner, bound, time) for e in quant.body])
        if quant.quantifier == "forall":
            return self.em.Forall(body, *variables)
        return self.em.Exists(body, *variables)

    def _op(self, expr: Op, context: Context, subst: Subst, time: TimeBuilder | None) -> FNode:
        if OPERATORS[expr.op].is_comparison and any(mentions_time(a, context) for a in expr.args):
            if time is None:
                raise Refused(
                    expr.span,
                    "timepoints may only be compared in a constraint of the chronicle",
                )
            return self.time_comparison(expr, context, time)
        args = [self.value(a, context, subst, time) for a in expr.args]
        return UP_OPERATORS[expr.op](self.em, *args)

    def time_comparison(self, expr: Op, context: Context, time: TimeBuilder) -> FNode:
        try:
            cmp: TimeComparison = comparison(expr, context)
        except TimeError as err:
            raise Refused(err.span or expr.span, err.message, err.hint) from err
        left, right = time(cmp.left, expr.span), time(cmp.right, expr.span)
        if cmp.op == "<":
            node = self.em.LT(left, right)
        elif cmp.op == "<=":
            node = self.em.LE(left, right)
        else:
            node = self.em.Equals(left, right)
        return self.em.Not(node) if cmp.negated else node

    # -- analysis ---------------------------------------------------------------

    def fluent_reads(self, node: FNode) -> list[FNode]:
        """The fluent expressions read by ``node`` (including inside arguments)."""
        found: list[FNode] = []
        seen: set[FNode] = set()
        stack = [node]
        while stack:
            current = stack.pop()
            if current in seen:
                continue
            seen.add(current)
            if current.is_fluent_exp():
                found.append(current)
            stack.extend(current.args)
        return found

    def reads_dynamic(self, node: FNode, static: set[str]) -> bool:
        """Does ``node`` read a fluent that is not static (a user constant)?"""
        return any(f.fluent().name not in static for f in self.fluent_reads(node))

    def free_variables(self, node: FNode) -> list[upm.Variable]:
        return sorted(self.env.free_vars_oracle.get_free_variables(node), key=lambda v: v.name)
