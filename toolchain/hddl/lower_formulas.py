"""Lowering chronicle expressions to HDDL formulas: terms, conditions, effects, and when.

Object-valued state variables are predicates with the value as last argument
(``loc(v) == l`` is ``(loc ?v ?l)``; an assignment deletes the old value, the one a
condition at the same point names, or every value with ``forall``), unless
``object_fluents="functions"`` (PDDL 3.1 object fluents). An object fluent inside the
arguments of another is a fresh variable bound by ``exists``.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import Literal, TypeAlias

from toolchain.chronicles import model as m
from toolchain.chronicles.printer import decimal, show
from toolchain.chronicles.scope import Context, SymbolKind, SymbolTable, type_of
from toolchain.chronicles.walk import mentions_fluent
from toolchain.diagnostics import NotExpressible
from toolchain.hddl.form import SExp
from toolchain.hddl.names import hddl_names

__all__ = [
    "DURATION",
    "TIME",
    "TIMEPOINTS",
    "FormulaLowering",
    "ObjectFluents",
    "interval_text",
    "number",
]

ObjectFluents = Literal["predicates", "functions"]
_Build: TypeAlias = Callable[[m.Expr, Context], SExp]

OPS = {"==": "=", "<": "<", "<=": "<=", ">": ">", ">=": ">="}
"""Comparisons: the model's operator → HDDL's."""
AT_START = m.Interval(m.START, m.START)
AT_END = m.Interval(m.END, m.END)


def refuse(reason: str) -> NotExpressible:
    return NotExpressible("HDDL", reason)


def number(value: int | Fraction) -> str:
    """A number as HDDL reads it back to the same value (``0.25``; ``(/ 1.0 3.0)``)."""
    if isinstance(value, int):
        return str(value)
    text = decimal(value)
    return f"(/ {value.numerator}.0 {value.denominator}.0)" if text is None else text


def _flatten(op: str, expr: m.Expr) -> list[m.Expr]:
    """The operands of a left-nested chain ``((a op b) op c)``."""
    if isinstance(expr, m.Op) and expr.op == op and len(expr.args) == 2:
        return [*_flatten(op, expr.args[0]), expr.args[1]]
    return [expr]


DURATION: frozenset[SymbolKind] = frozenset({"duration"})
TIMEPOINTS: frozenset[SymbolKind] = frozenset({"timepoint"})
TIME = DURATION | TIMEPOINTS


def _conjunction(items: Sequence[SExp]) -> SExp:
    return items[0] if len(items) == 1 else ("and", *items)


def _timed(when: str | None, formula: SExp) -> SExp:
    """``(at start f)`` / ``(at end f)``; ``f`` itself outside a durative action."""
    return formula if when is None else (f"at {when}", formula)


def _ref(expr: m.Expr) -> m.Ref:
    assert isinstance(expr, m.Ref)
    return expr


def interval_text(interval: m.Interval) -> str:
    left = "(" if interval.left_open else "["
    right = ")" if interval.right_open else "]"
    if interval.is_point:
        return f"[{show_expr(interval.start)}]"
    return f"{left}{show_expr(interval.start)}, {show_expr(interval.end)}{right}"


def show_expr(expr: m.Expr) -> str:
    return show(expr, 60)


class FormulaLowering:
    """The names and formulas of one model in HDDL (see the module's docstring)."""

    def __init__(self, model: m.Model, object_fluents: ObjectFluents) -> None:
        self.model = model
        self.table = SymbolTable(model)
        self.object_fluents = object_fluents
        domain = model.domain
        every = (*domain.fluents, *domain.constants)
        self.state_vars: list[m.StateVar] = [
            *[v for v in every if self.is_predicate(v)],
            *[v for v in every if not self.is_predicate(v)],
        ]
        self.names = hddl_names(
            {
                "type": [t.name for t in domain.types],
                "sv": [v.name for v in self.state_vars],
                "task": [t.name for t in domain.tasks],
                "action": [a.name for a in domain.actions],
                "method": [x.name for x in domain.methods],
                "object": [o.name for o in model.objects],
            },
            {
                s.task
                for c in (*domain.methods, model.problem.init)
                for s in c.subtasks
                if domain.task(s.task) is None
            },
            model.spellings,
        )
        self.fresh = 0
        self.object_names = {o.name for o in model.objects}

    # -- classification and names --------------------------------------------------

    def is_predicate(self, var: m.StateVar) -> bool:
        if isinstance(var.type, m.BoolType):
            return True
        return isinstance(var.type, m.ObjectType) and self.object_fluents == "predicates"

    def object_valued(self, name: str) -> m.StateVar | None:
        """The state variable ``name`` if it is object-valued and written as a predicate."""
        var = self.table.state_var(name)
        if var is not None and isinstance(var.type, m.ObjectType):
            return var if self.object_fluents == "predicates" else None
        return None

    def type_name(self, name: str) -> str:
        return m.ROOT_TYPE if name == m.ROOT_TYPE else self.names.name("type", name)

    def sv_name(self, name: str) -> str:
        return self.names.name("sv", name)

    def object_name(self, name: str) -> str:
        return self.names.name("object", name)

    def callable_name(self, name: str) -> str:
        tasks = self.names.tables.get("task", {})
        return tasks[name] if name in tasks else self.names.name("action", name)

    def params(self, params: Sequence[m.Param], what: str) -> tuple[tuple[str, str], ...]:
        out = []
        for param in params:
            if not isinstance(param.type, m.ObjectType):
                raise refuse(
                    f"{what}: parameter '{param.name}' of type {param.type} cannot be written "
                    "in HDDL (parameters are objects)"
                )
            out.append((param.name, self.type_name(param.type.name)))
        return tuple(out)

    def variables(self, params: Sequence[m.Param], what: str) -> tuple[str, ...]:
        """``(?x - t ?y - u)`` as the words of a list."""
        return tuple(w for n, t in self.params(params, what) for w in (f"?{n}", "-", t))

    def fresh_var(self, context: Context) -> str:
        while True:
            self.fresh += 1
            name = f"x{self.fresh}"
            if context.local(name) is None and self.table.global_symbol(name) is None:
                return name

    # -- terms -------------------------------------------------------------------------

    def term(self, expr: m.Expr, context: Context, what: str) -> SExp:
        """An object or a variable, or (in functions mode) an object fluent."""
        if isinstance(expr, m.Ref):
            symbol = context.resolve(expr)
            kind = None if symbol is None else symbol.kind
            if kind in ("param", "variable", "quantified"):
                return f"?{expr.name}"
            if kind == "object" or (symbol is None and not expr.args):
                return self.object_name(expr.name)
            if kind == "duration":
                return "?duration"
            if symbol is not None and symbol.is_state_var and self.object_valued(expr.name) is None:
                return self.apply(expr, context, what)
        raise refuse(f"{what}: '{show_expr(expr)}' is not an object or a variable in HDDL")

    def apply(self, ref: m.Ref, context: Context, what: str) -> SExp:
        return (self.sv_name(ref.name), *(self.term(a, context, what) for a in ref.args))

    def apply_object(self, ref: m.Ref, context: Context, what: str) -> SExp:
        """``(loc ?v ?l)``: an object fluent and its value, as a predicate."""
        return self.apply(ref, context, what)

    def fexp(self, expr: m.Expr, context: Context, what: str) -> SExp:
        if isinstance(expr, m.Lit):
            if expr.kind == "bool":
                raise refuse(f"{what}: a boolean literal cannot be a number in HDDL")
            return number(expr.value if isinstance(expr.value, Fraction) else int(expr.value))
        if isinstance(expr, m.Op) and expr.op in ("+", "-", "*", "/"):
            items = _flatten(expr.op, expr)
            return (expr.op, *(self.fexp(i, context, what) for i in items))
        if isinstance(expr, m.Op) and expr.op == "neg":
            return ("-", self.fexp(expr.args[0], context, what))
        if isinstance(expr, m.Ref) and expr.name in ("start", "end") and len(expr.args) == 1:
            label = expr.args[0]
            if isinstance(label, m.Ref) and context.label(label.name) is not None:
                return (expr.name, label.name)
        if isinstance(expr, m.Ref):
            return self.term(expr, context, what)
        raise refuse(f"{what}: '{show_expr(expr)}' cannot be written as an HDDL term")

    # -- conditions ------------------------------------------------------------------

    def gd(self, expr: m.Expr, context: Context, what: str) -> SExp:
        """A goal description (a condition)."""
        if isinstance(expr, m.Lit) and expr.kind == "bool":
            return ("and",) if expr.value else ("or",)
        if isinstance(expr, m.Op):
            if expr.op in ("and", "or"):
                return (expr.op, *(self.gd(i, context, what) for i in _flatten(expr.op, expr)))
            if expr.op == "not":
                return ("not", self.gd(expr.args[0], context, what))
            if expr.op in ("implies", "xor"):
                a, b = (self.gd(x, context, what) for x in expr.args)
                if expr.op == "implies":
                    return ("imply", a, b)
                return ("or", ("and", a, ("not", b)), ("and", ("not", a), b))
            if expr.op in OPS or expr.op == "!=":
                return self.comparison(expr, context, what)
        if isinstance(expr, m.Quant):
            inner = context.bind(expr.params)
            body = [self.gd(b, inner, what) for b in expr.body]
            joined = (
                body[0]
                if len(body) == 1
                else ("and" if expr.quantifier == "forall" else "or", *body)
            )
            return (expr.quantifier, self.variables(expr.params, what), joined)
        if isinstance(expr, m.Ref):
            symbol = context.resolve(expr)
            if symbol is not None and symbol.is_state_var and isinstance(symbol.type, m.BoolType):
                return self.lifted(expr, context, what, lambda e, c: self.apply(_ref(e), c, what))
        raise refuse(f"{what}: '{show_expr(expr)}' cannot be written as an HDDL condition")

    def comparison(self, expr: m.Op, context: Context, what: str) -> SExp:
        left, right = expr.args
        negate = expr.op == "!="
        op: m.OpName = "==" if negate else expr.op
        text: SExp
        if op == "==" and (self.is_bool(left, context) or self.is_bool(right, context)):
            text = self.bool_equality(left, right, context, what)
        elif op == "==" and (
            self.is_object_fluent(left, context) or self.is_object_fluent(right, context)
        ):
            fluent, value = (left, right) if self.is_object_fluent(left, context) else (right, left)
            assert isinstance(fluent, m.Ref)
            with_value = m.Ref(fluent.name, (*fluent.args, value))
            text = self.lifted(
                with_value, context, what, lambda e, c: self.apply_object(_ref(e), c, what)
            )
        else:

            def build(e: m.Expr, c: Context) -> SExp:
                assert isinstance(e, m.Op)
                a, b = e.args
                return (OPS[e.op], self.fexp(a, c, what), self.fexp(b, c, what))

            text = self.lifted(m.Op(op, (left, right)), context, what, build)
        return ("not", text) if negate else text

    def bool_equality(self, left: m.Expr, right: m.Expr, context: Context, what: str) -> SExp:
        for a, b in ((left, right), (right, left)):
            if isinstance(b, m.Lit) and b.kind == "bool":
                text = self.gd(a, context, what)
                return text if b.value else ("not", text)
        x, y = self.gd(left, context, what), self.gd(right, context, what)
        return ("or", ("and", x, y), ("and", ("not", x), ("not", y)))

    def is_bool(self, expr: m.Expr, context: Context) -> bool:
        return isinstance(type_of(expr, context), m.BoolType)

    def is_object_fluent(self, expr: m.Expr, context: Context) -> bool:
        if not isinstance(expr, m.Ref):
            return False
        symbol = context.resolve(expr)
        return (
            symbol is not None and symbol.is_state_var and self.object_valued(expr.name) is not None
        )

    def lifted(self, expr: m.Expr, context: Context, what: str, build: _Build) -> SExp:
        """``build(expr)``, with every object fluent inside its arguments replaced by a
        fresh variable bound by ``exists``: ``clear(loc(v))`` is
        ``(exists (?x1 - Location) (and (loc ?v ?x1) (clear ?x1)))``."""
        bindings: list[tuple[m.Param, m.Ref]] = []

        def replace_inner(node: m.Expr, top: bool) -> m.Expr:
            if isinstance(node, m.Ref):
                ref = m.Ref(node.name, tuple(replace_inner(a, False) for a in node.args))
                if not top and self.is_object_fluent(node, context):
                    var = self.object_valued(node.name)
                    assert var is not None and isinstance(var.type, m.ObjectType)
                    param = m.Param(self.fresh_var(context), var.type)
                    bindings.append((param, ref))
                    return m.Ref(param.name)
                return ref
            if isinstance(node, m.Op):
                return m.Op(node.op, tuple(replace_inner(a, False) for a in node.args))
            return node

        inner = replace_inner(expr, True)
        if not bindings:
            return build(inner, context)
        bound = context.bind([p for p, _ in bindings])
        parts = [
            self.apply_object(m.Ref(r.name, (*r.args, m.Ref(p.name))), bound, what)
            for p, r in bindings
        ]
        parts.append(build(inner, bound))
        return ("exists", self.variables([p for p, _ in bindings], what), ("and", *parts))

    def timed_condition(self, condition: m.Condition, context: Context, what: str) -> list[SExp]:
        interval = condition.interval
        text = self.gd(condition.expr, context, what)
        if interval == AT_START:
            return [("at start", text)]
        if interval == AT_END:
            return [("at end", text)]
        if interval.start == m.START and interval.end == m.END:
            if not mentions_fluent(condition.expr, context):
                return [("at start", text)]
            out: list[SExp] = [] if interval.left_open else [("at start", text)]
            out.append(("over all", text))
            if not interval.right_open:
                out.append(("at end", text))
            return out
        raise refuse(
            f"{what}: a condition over '{interval_text(interval)}' has no HDDL 2.1 form "
            "(only at start, at end and over all)"
        )

    # -- effects ------------------------------------------------------------------------

    def effect(
        self,
        effect: m.Effect,
        context: Context,
        old: m.Expr | None,
        what: str,
        *,
        initial: bool = False,
        at: str | None = None,
        delete_at: str | None = None,
    ) -> list[SExp]:
        """One effect as HDDL literals (an object fluent gives a delete and an add); in
        the initial state a value is ``(= (f a) 5)``, a fact needs no delete. In a
        durative action each literal is timed ``at`` (the delete of an object fluent's old
        value ``delete_at``)."""
        target = effect.target
        var = self.table.state_var(target.name)
        if var is None:
            raise ValueError(f"{what}: unknown state variable '{target.name}'")
        value = effect.value
        if effect.op != ":=":
            word = "increase" if effect.op == ":+=" else "decrease"
            head = self.apply(target, context, what)
            return [_timed(at, (word, head, self.fexp(value, context, what)))]
        if isinstance(var.type, m.BoolType):
            if isinstance(value, m.Lit) and value.kind == "bool":
                atom = self.apply(target, context, what)
                return [_timed(at, atom if value.value else ("not", atom))]
            raise refuse(
                f"{what}: '{show_expr(value)}' as the value of a predicate has no "
                "HDDL form (only true and false)"
            )
        if self.object_valued(target.name) is not None:
            assert isinstance(var.type, m.ObjectType)
            add = self.apply_object(m.Ref(target.name, (*target.args, value)), context, what)
            if initial:
                return [add]
            when = delete_at or at
            if old is not None:
                delete = self.apply_object(m.Ref(target.name, (*target.args, old)), context, what)
                return [_timed(when, ("not", delete)), _timed(at, add)]
            x = m.Param(self.fresh_var(context), var.type)
            inner = context.bind([x])
            every = m.Ref(target.name, (*target.args, m.Ref(x.name)))
            delete = self.apply_object(every, inner, what)
            each = (f"?{x.name}", "-", self.type_name(var.type.name))
            return [("forall", each, _timed(when, ("not", delete))), _timed(at, add)]
        head = self.apply(target, context, what)
        return [_timed(at, ("=" if initial else "assign", head, self.fexp(value, context, what)))]

    def old_value(
        self, chronicle: m.Chronicle, effect: m.Effect, context: Context
    ) -> m.Expr | None:
        """The value an object fluent has when ``effect`` starts, if a condition says it."""
        if self.object_valued(effect.target.name) is None:
            return None
        for cond in chronicle.conditions:
            if not cond.interval.is_point or cond.interval.start != effect.interval.start:
                continue
            expr = cond.expr
            if isinstance(expr, m.Op) and expr.op == "==":
                for a, b in (expr.args, expr.args[::-1]):
                    if a == effect.target and not self.is_object_fluent(b, context):
                        return b
        return None

    def effect_items(
        self, chronicle: m.Chronicle, context: Context, what: str, *, durative: bool
    ) -> list[SExp]:
        """Effects, consecutive ones under the same ``forall`` and ``when`` grouped."""
        out: list[SExp] = []
        for (forall, when), group in itertools.groupby(
            chronicle.effects, key=lambda e: (e.forall, e.when)
        ):
            inner = context.bind(forall)
            items: list[SExp] = []
            for effect in group:
                old = self.old_value(chronicle, effect, inner)
                items += self.timed_effect(effect, inner, old, what, durative=durative)
            if not forall and not when:
                out += items
                continue
            text = _conjunction(items)
            if when:
                if durative:
                    conds = [c for w in when for c in self.timed_condition(w, inner, what)]
                else:
                    conds = [self.gd(w.expr, inner, what) for w in when]
                text = ("when", _conjunction(conds), text)
            if forall:
                text = ("forall", self.variables(forall, what), text)
            out.append(text)
        return out

    def timed_effect(
        self, effect: m.Effect, context: Context, old: m.Expr | None, what: str, *, durative: bool
    ) -> list[SExp]:
        if not durative:
            return self.effect(effect, context, old, what)
        interval = effect.interval
        if interval in (AT_START, AT_END):
            at = "start" if interval.start == m.START else "end"
            return self.effect(effect, context, old, what, at=at)
        if interval == m.Interval(m.START, m.END):
            # a transition: undetermined during the action, the new value at its end
            value = effect.value
            if self.object_valued(effect.target.name) is not None:
                return self.effect(effect, context, old, what, at="end", delete_at="start")
            if effect.op == ":=" and isinstance(value, m.Lit) and value.kind == "bool":
                if not value.value:
                    return self.effect(effect, context, old, what, at="start")
                negated = m.Effect(effect.interval, effect.target, ":=", m.Lit(False))
                return [
                    *self.effect(negated, context, old, what, at="start"),
                    *self.effect(effect, context, old, what, at="end"),
                ]
            return self.effect(effect, context, old, what, at="end")
        raise refuse(
            f"{what}: an effect over '{interval_text(interval)}' has no HDDL 2.1 form "
            "(only at start, at end, or a [start, end] transition)"
        )
