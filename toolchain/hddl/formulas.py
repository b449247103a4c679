"""The HDDL reader's formulas: lark's trees of conditions, numeric expressions, effects and
initial facts to chronicle pieces, one handler per grammar rule (a lark Transformer).

The handlers run bottom-up, while :class:`~.symbols.Symbols` holds the chronicle being
read: a variable ``?x`` is one of its variables, ``?duration`` its duration when it is
durative, and ``(start t)`` the start of its subtask ``t`` in an ordering or a method's
``:constraints``. An effect is made at ``[end]`` and a ``when`` condition at ``[start]``;
:func:`at` moves them where a durative action says.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Any, TypeAlias

from lark import Token, Transformer, v_args
from lark.tree import Meta

from toolchain.chronicles import model as m
from toolchain.hddl.symbols import Symbols, TypeSpec

__all__ = ["AT_END", "AT_START", "Formulas", "at", "number"]

AT_START = m.Interval(m.START, m.START)
AT_END = m.Interval(m.END, m.END)
OVER_ALL = m.Interval(m.START, m.END, True, True)
TIMINGS = {"at start": AT_START, "at end": AT_END, "over all": OVER_ALL}

_COMPARISONS: dict[str, m.OpName] = {"=": "==", "<": "<", "<=": "<=", ">": ">", ">=": ">="}
_ARITH: dict[str, m.OpName] = {"+": "+", "*": "*", "/": "/", "-": "-"}
_EFFECT_OPS: dict[str, m.EffectOp] = {"assign": ":=", "increase": ":+=", "decrease": ":-="}


def number(text: str, span: m.Span | None) -> m.Lit:
    return m.Lit(Fraction(text), span) if "." in text else m.Lit(int(text), span)


def timing(token: Token) -> str:
    """``at start``, ``at end`` or ``over all``, whatever the case and spacing."""
    return " ".join(str(token).lower().split())


def _chain(op: m.OpName, items: Sequence[m.Expr], span: m.Span | None) -> m.Expr:
    """``(op a b c)`` as the left-nested binary ``(a op b) op c``."""
    out = items[0]
    for item in items[1:]:
        out = m.Op(op, (out, item), span)
    return out


def at(effects: Sequence[m.Effect], interval: m.Interval) -> list[m.Effect]:
    """Effects made at ``[end]`` (their ``when`` at ``[start]``) moved to ``interval``: a
    durative action's ``(at start ...)`` or ``(at end ...)``."""
    out = []
    for effect in effects:
        when = tuple(
            replace(c, interval=interval) if c.interval is _WHEN else c for c in effect.when
        )
        out.append(replace(effect, interval=interval, when=when))
    return out


_WHEN = m.Interval(m.START, m.START)
"""The interval of a ``when`` condition of a plain effect (an identity :func:`at` knows)."""
_INIT = m.Interval(m.START, m.START)
"""The interval of an initial fact (an identity: a timed fact keeps its innermost time)."""


@dataclass(frozen=True)
class And:
    """A conjunction (or ``()``): an operand as the chain of its direct children, and at
    the top of a condition its conjuncts, nested top-level ``and`` flattened."""

    expr: m.Expr
    conjuncts: tuple[m.Expr, ...]


Gd: TypeAlias = "m.Expr | And"


def expr(gd: Gd) -> m.Expr:
    """A condition as one expression."""
    return gd.expr if isinstance(gd, And) else gd


def conjuncts_of(gd: Gd) -> tuple[m.Expr, ...]:
    """A condition as its conjuncts (its top-level ``and`` split, ``()`` none)."""
    return gd.conjuncts if isinstance(gd, And) else (gd,)


class Formulas(Transformer[Token, object]):
    """The rules for formulas (see the module's docstring)."""

    def __init__(self, symbols: Symbols) -> None:
        super().__init__(visit_tokens=False)
        self.s = symbols

    def _span(self, meta: Meta) -> m.Span | None:
        return self.s.span(meta)

    # -- typed variables ---------------------------------------------------------

    @v_args(meta=True)
    def simple_type(self, meta: Meta, children: list[Token]) -> TypeSpec:
        return TypeSpec(tuple(children), False, self._span(meta))

    @v_args(meta=True)
    def either_type(self, meta: Meta, children: list[Token]) -> TypeSpec:
        return TypeSpec(tuple(children), True, self._span(meta))

    @v_args(meta=True)
    def dash_type(self, meta: Meta, children: list[TypeSpec]) -> TypeSpec:
        return replace(children[0], dash=self._span(meta))

    def typed_vars(self, children: list[Token | TypeSpec]) -> tuple[m.Param, ...]:
        """Quantified variables: declared (in the chronicle's scope) before the body."""
        return self.s.params(self.s.typed(children), variable=True)

    # -- conditions ----------------------------------------------------------------

    @v_args(meta=True)
    def atom(self, meta: Meta, children: list[Token]) -> m.Ref:
        return self.apply("sv", children[0], children[1:], meta)

    @v_args(meta=True)
    def gd_empty(self, meta: Meta, children: list[object]) -> Gd:
        return And(m.Lit(True, self._span(meta)), ())

    @v_args(meta=True)
    def gd_and(self, meta: Meta, children: list[Gd]) -> Gd:
        span = self._span(meta)
        direct = [expr(c) for c in children]
        conjuncts = tuple(e for c in children for e in conjuncts_of(c))
        return And(_chain("and", direct, span) if direct else m.Lit(True, span), conjuncts)

    @v_args(meta=True)
    def gd_or(self, meta: Meta, children: list[Gd]) -> m.Expr:
        span = self._span(meta)
        return _chain("or", [expr(c) for c in children], span) if children else m.Lit(False, span)

    @v_args(meta=True)
    def gd_not(self, meta: Meta, children: list[Gd]) -> m.Expr:
        return m.Op("not", (expr(children[0]),), self._span(meta))

    @v_args(meta=True)
    def gd_imply(self, meta: Meta, children: list[Gd]) -> m.Expr:
        return m.Op("implies", (expr(children[0]), expr(children[1])), self._span(meta))

    @v_args(meta=True)
    def gd_forall(self, meta: Meta, children: list[Any]) -> m.Expr:
        params, body = children
        return m.Quant("forall", params, (expr(body),), self._span(meta))

    @v_args(meta=True)
    def gd_exists(self, meta: Meta, children: list[Any]) -> m.Expr:
        params, body = children
        return m.Quant("exists", params, (expr(body),), self._span(meta))

    @v_args(meta=True)
    def when_gd(self, meta: Meta, children: list[Gd]) -> m.Condition:
        """The condition of a ``when`` (at ``[start]`` until :func:`at` moves it)."""
        return m.Condition(_WHEN, expr(children[0]), self._span(meta))

    @v_args(meta=True)
    def gd_compare(self, meta: Meta, children: list[Any]) -> m.Expr:
        op, left, right = children
        return m.Op(_COMPARISONS[str(op)], (left, right), self._span(meta))

    def comp(self, children: list[Token]) -> Token:
        return children[0]

    # -- numeric expressions -------------------------------------------------------

    @v_args(meta=True)
    def f_number(self, meta: Meta, children: list[Token]) -> m.Expr:
        return number(str(children[0]), self._span(meta))

    def f_variable(self, children: list[Token]) -> m.Expr:
        return self.s.var(children[0])

    def f_name(self, children: list[Token]) -> m.Expr:
        return self.s.term(children[0])

    @v_args(meta=True)
    def f_apply(self, meta: Meta, children: list[Token]) -> m.Expr:
        head = children[0]
        if self.s.labels and len(children) == 2 and str(head).lower() in ("start", "end"):
            label = children[1]
            if label.type == "NAME":
                ref = self.s.ref(self.s.label_scope, label)
                return m.Ref(str(head).lower(), (ref,), self._span(meta))
        return self.apply("sv", head, children[1:], meta)

    def apply(self, namespace: str, head: Token, args: Sequence[Token], meta: Meta) -> m.Ref:
        """``(name term...)``: the span is from the name to the closing parenthesis."""
        name = self.s.symbol(namespace, head)
        terms = tuple(self.s.term(t) for t in args)
        if head.line is not None and not getattr(meta, "empty", True):
            column = head.column or 1
            span = m.Span(self.s.file, head.line, column, meta.end_line, meta.end_column)
            return m.Ref(name, terms, span)
        return m.Ref(name, terms, self.s.span(head) or self._span(meta))

    @v_args(meta=True)
    def f_arith(self, meta: Meta, children: list[Any]) -> m.Expr:
        op, *args = children
        return _chain(_ARITH[str(op)], args, self._span(meta))

    @v_args(meta=True)
    def f_minus(self, meta: Meta, children: list[Any]) -> m.Expr:
        _, *args = children
        if len(args) == 1:
            return m.Op("neg", (args[0],), self._span(meta))
        return _chain("-", args, self._span(meta))

    @v_args(meta=True)
    def f_head(self, meta: Meta, children: list[Token]) -> m.Ref:
        return self.apply("sv", children[0], children[1:], meta)

    # -- lists of conditions and of effects ------------------------------------------
    # ``()`` is nothing, ``(and ...)`` the items of its parts, in order

    def nothing(self, children: list[object]) -> list[object]:
        return []

    def together(self, children: list[list[object]]) -> list[object]:
        return [item for child in children for item in child]

    da_empty = eff_empty = daeff_empty = nothing
    da_and = eff_and = daeff_and = together

    # -- durative conditions ----------------------------------------------------------

    def da_timed(self, children: list[Any]) -> list[m.Condition]:
        token, gd = children
        return [m.Condition(TIMINGS[timing(token)], e, e.span) for e in conjuncts_of(gd)]

    def da_forall(self, children: list[Any]) -> list[m.Condition]:
        params, conditions = children
        return [replace(c, expr=m.Quant("forall", params, (c.expr,), c.span)) for c in conditions]

    # -- effects ------------------------------------------------------------------------

    def eff_forall(self, children: list[Any]) -> list[m.Effect]:
        params, effects = children
        return [replace(e, forall=params + e.forall) for e in effects]

    def eff_when(self, children: list[Any]) -> list[m.Effect]:
        condition, effects = children
        return [replace(e, when=(condition, *e.when)) for e in effects]

    @v_args(meta=True)
    def eff_add(self, meta: Meta, children: list[m.Ref]) -> list[m.Effect]:
        return [m.Effect(AT_END, children[0], ":=", m.Lit(True), span=self._span(meta))]

    @v_args(meta=True)
    def eff_delete(self, meta: Meta, children: list[m.Ref]) -> list[m.Effect]:
        return [m.Effect(AT_END, children[0], ":=", m.Lit(False), span=self._span(meta))]

    @v_args(meta=True)
    def eff_assign(self, meta: Meta, children: list[Any]) -> list[m.Effect]:
        op, target, value = children
        assert isinstance(op, Token) and isinstance(target, m.Ref)
        word = str(op).lower()
        if word not in _EFFECT_OPS:
            hint = "use 'assign', 'increase' or 'decrease'"
            self.s.error(self.s.span(op), f"'{op}' has no chronicle form", hint)
            return []
        span = self._span(meta)
        return [m.Effect(AT_END, target, _EFFECT_OPS[word], value, span=span)]

    def assign_op(self, children: list[Token]) -> Token:
        return children[0]

    # -- durative effects ------------------------------------------------------------

    def daeff_timed(self, children: list[Any]) -> list[m.Effect]:
        token, effects = children
        assert isinstance(token, Token)
        word = timing(token)
        if word == "over all":
            self.s.error(
                self.s.span(token),
                "an effect happens 'at start' or 'at end', not 'over all'",
                "continuous effects have no chronicle form",
            )
            return []
        return at(effects, TIMINGS[word])

    def daeff_forall(self, children: list[Any]) -> list[m.Effect]:
        return self.eff_forall(children)

    def daeff_when(self, children: list[Any]) -> list[m.Effect]:
        conditions, effects = children
        return [replace(e, when=(*conditions, *e.when)) for e in effects]

    # -- initial facts ----------------------------------------------------------------

    def init(self, children: list[m.Effect]) -> list[m.Effect]:
        """``(:init fact...)``: the facts, in order."""
        return children

    @v_args(meta=True)
    def init_atom(self, meta: Meta, children: list[Token]) -> m.Effect:
        target = self.apply("sv", children[0], children[1:], meta)
        return m.Effect(_INIT, target, ":=", m.Lit(True), span=self._span(meta))

    @v_args(meta=True)
    def init_not(self, meta: Meta, children: list[Token]) -> m.Effect:
        target = self.apply("sv", children[0], children[1:], meta)
        return m.Effect(_INIT, target, ":=", m.Lit(False), span=self._span(meta))

    @v_args(meta=True)
    def init_value(self, meta: Meta, children: list[Any]) -> m.Effect:
        _, target, token = children
        value: m.Expr
        if token.type == "NUMBER":
            value = number(str(token), self.s.span(token))
        else:
            value = self.s.ref("object", token)
        return m.Effect(_INIT, target, ":=", value, span=self._span(meta))

    def init_timed(self, children: list[Any]) -> m.Effect:
        """``(at 10 fact)``: the fact at ``[10]`` (the innermost time, if nested)."""
        _, time, fact = children
        if fact.interval is not _INIT:
            return fact
        point = number(str(time), self.s.span(time))
        return replace(fact, interval=m.Interval(point, point))
