"""The HDDL writer: chronicle models to HDDL 1 text, or HDDL 2.1 where there is time.

``parse(write(m)) == m`` for every model the HDDL reader produces (domain and problem
written separately and read back together). A model from ANML is written faithfully
where HDDL can say it, and a :class:`~toolchain.diagnostics.NotExpressible` names what
it cannot say.

Choices (``docs/hddl.md`` has the full list):

* an action is an ``:action`` when its conditions are all at ``[start]``, its effects
  all at ``[end]`` and nothing constrains its duration; otherwise a ``:durative-action``
  (``[all]`` closed is ``at start`` + ``over all`` + ``at end``, or just ``at start`` for
  a static condition); a method is a ``:method`` when its conditions are at ``[start]``
  and its constraints are orderings ``end(a) < start(b)`` or untimed, otherwise a
  ``:durative-method``;
* object-valued state variables are predicates with the value as last argument
  (``loc(v) == l`` is ``(loc ?v ?l)``; an assignment deletes the old value, the one a
  ``[start]`` condition names, or every value with ``forall``), unless
  ``object_fluents="functions"`` (PDDL 3.1 object fluents);
* constants (static state variables) are predicates and functions like the fluents;
  their values and the fluents' defaults become ``:init`` facts, grounded over the
  objects when a default must be spelled out;
* a name renamed by the reader (``shot_fluent`` beside the type ``shot``) is written
  with its original spelling again when the reader would rename it the same way.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Sequence
from fractions import Fraction
from typing import Literal, TypeAlias

from toolchain.chronicles.check import show
from toolchain.chronicles.model import (
    END,
    ROOT_TYPE,
    START,
    BoolType,
    Chronicle,
    Condition,
    Constraint,
    Effect,
    Expr,
    Interval,
    IntType,
    Lit,
    Model,
    ObjectDecl,
    ObjectType,
    Op,
    OpName,
    Param,
    Quant,
    RealType,
    Ref,
    StateVar,
    Subtask,
    Wildcard,
)
from toolchain.chronicles.scope import Context, SymbolTable, type_of
from toolchain.diagnostics import NotExpressible
from toolchain.hddl.names import generated_label, hddl_names

__all__ = ["ObjectFluents", "write", "write_domain", "write_problem"]

ObjectFluents = Literal["predicates", "functions"]
_Build: TypeAlias = Callable[[Expr, Context], str]

INDENT = "  "

_OPS = {"==": "=", "<": "<", "<=": "<=", ">": ">", ">=": ">="}


# ----------------------------------------------------------------------- numbers


def _number(value: int | Fraction) -> str:
    if isinstance(value, int):
        return str(value)
    if value.denominator == 1:
        return f"{value.numerator}.0"
    den = value.denominator
    twos = fives = 0
    while den % 2 == 0:
        den //= 2
        twos += 1
    while den % 5 == 0:
        den //= 5
        fives += 1
    if den != 1:
        return f"(/ {value.numerator}.0 {value.denominator}.0)"
    digits = max(twos, fives)
    scaled = value * 10**digits
    sign = "-" if scaled < 0 else ""
    text = str(abs(scaled.numerator)).rjust(digits + 1, "0")
    return f"{sign}{text[:-digits]}.{text[-digits:]}"


# ---------------------------------------------------------------------- writer


def _flatten(op: str, expr: Expr) -> list[Expr]:
    """The operands of a left-nested chain ``((a op b) op c)``."""
    if isinstance(expr, Op) and expr.op == op and len(expr.args) == 2:
        return [*_flatten(op, expr.args[0]), expr.args[1]]
    return [expr]


def _is_ordering(expr: Expr) -> bool:
    """A comparison between timepoints of subtasks (``end(a) < start(b)``)."""
    if not isinstance(expr, Op) or expr.op not in _OPS:
        return False
    return all(_label_time(a) for a in expr.args)


def _label_time(expr: Expr) -> bool:
    if isinstance(expr, Lit):
        return expr.kind != "bool"
    if isinstance(expr, Ref):
        return (
            expr.name in ("start", "end")
            and len(expr.args) == 1
            and isinstance(expr.args[0], Ref)
            and not expr.args[0].args
        )
    if isinstance(expr, Op) and expr.op in ("+", "-", "neg"):
        return all(_label_time(a) for a in expr.args)
    return False


def _before(expr: Expr) -> tuple[str, str] | None:
    """``end(a) < start(b)`` as ``(a, b)``."""
    if (
        isinstance(expr, Op)
        and expr.op == "<"
        and all(isinstance(a, Ref) and len(a.args) == 1 for a in expr.args)
    ):
        first, second = expr.args
        assert isinstance(first, Ref) and isinstance(second, Ref)
        if first.name == "end" and second.name == "start":
            a, b = first.args[0], second.args[0]
            if isinstance(a, Ref) and isinstance(b, Ref) and not a.args and not b.args:
                return a.name, b.name
    return None


def _mentions(expr: Expr, names: Iterable[str]) -> bool:
    wanted = set(names)

    def walk(node: Expr) -> bool:
        if isinstance(node, Ref):
            return node.name in wanted or any(walk(a) for a in node.args)
        if isinstance(node, Op):
            return any(walk(a) for a in node.args)
        if isinstance(node, Quant):
            return any(walk(a) for a in node.body)
        return False

    return walk(expr)


class _Writer:
    def __init__(self, model: Model, object_fluents: ObjectFluents) -> None:
        self.model = model
        self.table = SymbolTable(model)
        self.object_fluents = object_fluents
        self.requirements: set[str] = {":typing", ":hierarchy"}
        domain = model.domain
        self.state_vars: list[StateVar] = [
            *[v for v in (*domain.fluents, *domain.constants) if self.is_predicate(v)],
            *[v for v in (*domain.fluents, *domain.constants) if not self.is_predicate(v)],
        ]
        self.names = hddl_names(
            {
                "type": [t.name for t in domain.types],
                "sv": [v.name for v in self.state_vars],
                "task": [t.name for t in domain.tasks],
                "action": [a.name for a in domain.actions],
                "method": [m.name for m in domain.methods],
                "object": [o.name for o in model.objects],
            },
            {
                s.task
                for c in (*domain.methods, model.problem.init)
                for s in c.subtasks
                if domain.task(s.task) is None
            },
        )
        self.fresh = 0

    # -- classification ------------------------------------------------------------

    def is_predicate(self, var: StateVar) -> bool:
        if isinstance(var.type, BoolType):
            return True
        return isinstance(var.type, ObjectType) and self.object_fluents == "predicates"

    def object_valued(self, name: str) -> StateVar | None:
        """The state variable ``name`` if it is object-valued and written as a predicate."""
        var = self.table.state_var(name)
        if var is not None and isinstance(var.type, ObjectType):
            return var if self.object_fluents == "predicates" else None
        return None

    # -- names ------------------------------------------------------------------------

    def type_name(self, name: str) -> str:
        if name == ROOT_TYPE:
            return ROOT_TYPE
        return self.names.name("type", name)

    def sv_name(self, name: str) -> str:
        return self.names.name("sv", name)

    def callable_name(self, name: str) -> str:
        tasks = self.names.tables.get("task", {})
        return tasks[name] if name in tasks else self.names.name("action", name)

    def params(self, params: Sequence[Param], what: str) -> str:
        out = []
        for param in params:
            if not isinstance(param.type, ObjectType):
                raise NotExpressible(
                    "HDDL",
                    f"{what}: parameter '{param.name}' of type {param.type} cannot be written "
                    "in HDDL (parameters are objects)",
                )
            out.append(f"?{param.name} - {self.type_name(param.type.name)}")
        return " ".join(out)

    def fresh_var(self, context: Context) -> str:
        while True:
            self.fresh += 1
            name = f"x{self.fresh}"
            if context.local(name) is None and self.table.global_symbol(name) is None:
                return name

    # -- expressions ------------------------------------------------------------------

    def term(self, expr: Expr, context: Context, what: str) -> str:
        """An object or a variable, or (in functions mode) an object fluent."""
        if isinstance(expr, Ref):
            symbol = context.resolve(expr)
            if symbol is not None and symbol.kind in ("param", "variable", "quantified"):
                return f"?{expr.name}"
            if symbol is not None and symbol.kind == "object":
                return self.names.name("object", expr.name)
            if symbol is not None and symbol.kind == "duration":
                return "?duration"
            if symbol is not None and symbol.is_state_var and self.object_valued(expr.name) is None:
                return self.apply(expr, context, what)
            if symbol is None and not expr.args:
                return self.names.name("object", expr.name)
        raise NotExpressible(
            "HDDL", f"{what}: '{_show(expr)}' is not an object or a variable in HDDL"
        )

    def apply(self, ref: Ref, context: Context, what: str) -> str:
        args = " ".join(self.term(a, context, what) for a in ref.args)
        return f"({self.sv_name(ref.name)}{' ' + args if args else ''})"

    def fexp(self, expr: Expr, context: Context, what: str) -> str:
        if isinstance(expr, Lit):
            if expr.kind == "bool":
                raise NotExpressible(
                    "HDDL", f"{what}: a boolean literal cannot be a number in HDDL"
                )
            return _number(expr.value if isinstance(expr.value, Fraction) else int(expr.value))
        if isinstance(expr, Op) and expr.op in ("+", "-", "*", "/"):
            self.requirements.add(":numeric-fluents")
            items = _flatten(expr.op, expr)
            return f"({expr.op} {' '.join(self.fexp(i, context, what) for i in items)})"
        if isinstance(expr, Op) and expr.op == "neg":
            return f"(- {self.fexp(expr.args[0], context, what)})"
        if isinstance(expr, Ref) and expr.name in ("start", "end") and len(expr.args) == 1:
            label = expr.args[0]
            if isinstance(label, Ref) and context.label(label.name) is not None:
                return f"({expr.name} {label.name})"
        if isinstance(expr, Ref):
            return self.term(expr, context, what)
        raise NotExpressible("HDDL", f"{what}: '{_show(expr)}' cannot be written as an HDDL term")

    def gd(self, expr: Expr, context: Context, what: str) -> str:
        """A goal description (a condition)."""
        if isinstance(expr, Lit) and expr.kind == "bool":
            return "(and)" if expr.value else "(or)"
        if isinstance(expr, Op):
            if expr.op in ("and", "or"):
                if expr.op == "or":
                    self.requirements.add(":disjunctive-preconditions")
                items = _flatten(expr.op, expr)
                return f"({expr.op} {' '.join(self.gd(i, context, what) for i in items)})"
            if expr.op == "not":
                self.requirements.add(":negative-preconditions")
                return f"(not {self.gd(expr.args[0], context, what)})"
            if expr.op == "implies":
                self.requirements.add(":disjunctive-preconditions")
                a, b = (self.gd(x, context, what) for x in expr.args)
                return f"(imply {a} {b})"
            if expr.op == "xor":
                self.requirements.add(":disjunctive-preconditions")
                a, b = (self.gd(x, context, what) for x in expr.args)
                return f"(or (and {a} (not {b})) (and (not {a}) {b}))"
            if expr.op in _OPS or expr.op == "!=":
                return self.comparison(expr, context, what)
        if isinstance(expr, Quant):
            self.requirements.add(
                ":universal-preconditions"
                if expr.quantifier == "forall"
                else ":existential-preconditions"
            )
            inner = context.bind(expr.params)
            body = [self.gd(b, inner, what) for b in expr.body]
            joined = (
                body[0]
                if len(body) == 1
                else (f"({'and' if expr.quantifier == 'forall' else 'or'} {' '.join(body)})")
            )
            return f"({expr.quantifier} ({self.params(expr.params, what)}) {joined})"
        if isinstance(expr, Ref):
            symbol = context.resolve(expr)
            if symbol is not None and symbol.is_state_var and isinstance(symbol.type, BoolType):
                return self.lifted(expr, context, what, lambda e, c: self.apply(_ref(e), c, what))
        raise NotExpressible(
            "HDDL", f"{what}: '{_show(expr)}' cannot be written as an HDDL condition"
        )

    def comparison(self, expr: Op, context: Context, what: str) -> str:
        left, right = expr.args
        negate = expr.op == "!="
        op: OpName = "==" if negate else expr.op
        if op == "==" and (self.is_bool(left, context) or self.is_bool(right, context)):
            text = self.bool_equality(left, right, context, what)
        elif op == "==" and (
            self.is_object_fluent(left, context) or self.is_object_fluent(right, context)
        ):
            fluent, value = (left, right) if self.is_object_fluent(left, context) else (right, left)
            assert isinstance(fluent, Ref)
            with_value = Ref(fluent.name, (*fluent.args, value))
            text = self.lifted(
                with_value, context, what, lambda e, c: self.apply_object(_ref(e), c, what)
            )
        else:
            self.requirements.add(":equality" if op == "==" else ":numeric-fluents")

            def build(e: Expr, c: Context) -> str:
                assert isinstance(e, Op)
                a, b = e.args
                return f"({_OPS[e.op]} {self.fexp(a, c, what)} {self.fexp(b, c, what)})"

            text = self.lifted(Op(op, (left, right)), context, what, build)
        if negate:
            self.requirements.add(":negative-preconditions")
            return f"(not {text})"
        return text

    def bool_equality(self, left: Expr, right: Expr, context: Context, what: str) -> str:
        for a, b in ((left, right), (right, left)):
            if isinstance(b, Lit) and b.kind == "bool":
                text = self.gd(a, context, what)
                if b.value:
                    return text
                self.requirements.add(":negative-preconditions")
                return f"(not {text})"
        x, y = self.gd(left, context, what), self.gd(right, context, what)
        self.requirements.update({":disjunctive-preconditions", ":negative-preconditions"})
        return f"(or (and {x} {y}) (and (not {x}) (not {y})))"

    def is_bool(self, expr: Expr, context: Context) -> bool:
        return isinstance(type_of(expr, context), BoolType)

    def is_object_fluent(self, expr: Expr, context: Context) -> bool:
        if not isinstance(expr, Ref):
            return False
        symbol = context.resolve(expr)
        return (
            symbol is not None and symbol.is_state_var and self.object_valued(expr.name) is not None
        )

    def apply_object(self, ref: Ref, context: Context, what: str) -> str:
        """``(loc ?v ?l)``: an object fluent and its value, as a predicate."""
        args = " ".join(self.term(a, context, what) for a in ref.args)
        return f"({self.sv_name(ref.name)} {args})"

    def lifted(self, expr: Expr, context: Context, what: str, build: _Build) -> str:
        """``build(expr)``, with every object fluent inside its arguments replaced by a
        fresh variable bound by ``exists``: ``clear(loc(v))`` is
        ``(exists (?x1 - Location) (and (loc ?v ?x1) (clear ?x1)))``."""
        bindings: list[tuple[Param, Ref]] = []

        def replace_inner(node: Expr, top: bool) -> Expr:
            if isinstance(node, Ref):
                ref = Ref(node.name, tuple(replace_inner(a, False) for a in node.args))
                if not top and self.is_object_fluent(node, context):
                    var = self.object_valued(node.name)
                    assert var is not None and isinstance(var.type, ObjectType)
                    param = Param(self.fresh_var(context), var.type)
                    bindings.append((param, ref))
                    return Ref(param.name)
                return ref
            if isinstance(node, Op):
                return Op(node.op, tuple(replace_inner(a, False) for a in node.args))
            return node

        inner = replace_inner(expr, True)
        if not bindings:
            return build(inner, context)
        bound = context.bind([p for p, _ in bindings])
        self.requirements.add(":existential-preconditions")
        parts = [
            self.apply_object(Ref(r.name, (*r.args, Ref(p.name))), bound, what) for p, r in bindings
        ]
        parts.append(build(inner, bound))
        params = " ".join(f"?{p.name} - {self.type_name(_object_type(p))}" for p, _ in bindings)
        return f"(exists ({params}) (and {' '.join(parts)}))"

    # -- effects ------------------------------------------------------------------------

    def effect(
        self,
        effect: Effect,
        context: Context,
        old: Expr | None,
        what: str,
        *,
        initial: bool = False,
        at: str | None = None,
        delete_at: str | None = None,
    ) -> list[str]:
        """One effect as HDDL literals (an object fluent gives a delete and an add); in
        the initial state a value is ``(= (f a) 5)``, a fact needs no delete. In a
        durative action each literal is timed ``at`` (the delete of an object fluent's old
        value ``delete_at``)."""

        def timed(text: str, when: str | None = at) -> str:
            return text if when is None else f"(at {when} {text})"

        target = effect.target
        var = self.table.state_var(target.name)
        if var is None:
            raise ValueError(f"{what}: unknown state variable '{target.name}'")
        value = effect.value
        if effect.op != ":=":
            self.requirements.add(":numeric-fluents")
            word = "increase" if effect.op == ":+=" else "decrease"
            head = self.apply(target, context, what)
            return [timed(f"({word} {head} {self.fexp(value, context, what)})")]
        if isinstance(var.type, BoolType):
            if isinstance(value, Lit) and value.kind == "bool":
                atom = self.apply(target, context, what)
                return [timed(atom if value.value else f"(not {atom})")]
            raise NotExpressible(
                "HDDL",
                f"{what}: '{_show(value)}' as the value of a predicate has no "
                "HDDL form (only true and false)",
            )
        if self.object_valued(target.name) is not None:
            assert isinstance(var.type, ObjectType)
            add = self.apply_object(Ref(target.name, (*target.args, value)), context, what)
            if initial:
                return [add]
            when = delete_at or at
            if old is not None:
                delete = self.apply_object(Ref(target.name, (*target.args, old)), context, what)
                return [timed(f"(not {delete})", when), timed(add)]
            x = Param(self.fresh_var(context), var.type)
            inner = context.bind([x])
            delete = self.apply_object(Ref(target.name, (*target.args, Ref(x.name))), inner, what)
            self.requirements.add(":conditional-effects")
            every = f"?{x.name} - {self.type_name(var.type.name)}"
            return [f"(forall ({every}) {timed(f'(not {delete})', when)})", timed(add)]
        self.requirements.add(":numeric-fluents")
        head = self.apply(target, context, what)
        word = "=" if initial else "assign"
        return [timed(f"({word} {head} {self.fexp(value, context, what)})")]

    def old_value(self, chronicle: Chronicle, effect: Effect, context: Context) -> Expr | None:
        """The value an object fluent has when ``effect`` starts, if a condition says it."""
        if self.object_valued(effect.target.name) is None:
            return None
        for cond in chronicle.conditions:
            if not cond.interval.is_point or cond.interval.start != effect.interval.start:
                continue
            expr = cond.expr
            if isinstance(expr, Op) and expr.op == "==":
                for a, b in (expr.args, expr.args[::-1]):
                    if a == effect.target and not self.is_object_fluent(b, context):
                        return b
        return None

    # -- chronicles -----------------------------------------------------------------------

    def chronicle_context(self, chronicle: Chronicle, what: str) -> Context:
        if chronicle.variables and chronicle.kind != "initial":
            raise NotExpressible(
                "HDDL",
                f"{what}: local variables ({', '.join(v.name for v in chronicle.variables)}) "
                "have no HDDL form",
            )
        if chronicle.timepoints:
            raise NotExpressible("HDDL", f"{what}: named timepoints have no HDDL form")
        return self.table.context(chronicle)

    def is_instantaneous(self, action: Chronicle) -> bool:
        if any(_mentions(c.expr, ("duration", "start", "end")) for c in action.constraints):
            return False
        if any(c.interval != Interval(START, START) for c in action.conditions):
            return False
        for effect in action.effects:
            if effect.interval != Interval(END, END):
                return False
            if any(w.interval != Interval(START, START) for w in effect.when):
                return False
        return True

    def action(self, action: Chronicle) -> list[str]:
        name = self.names.name("action", action.name)
        what = f"action '{action.name}'"
        context = self.chronicle_context(action, what)
        if action.subtasks:
            raise NotExpressible("HDDL", f"{what} has subtasks: HDDL actions have none")
        lines = [
            f"(:{'action' if self.is_instantaneous(action) else 'durative-action'} {name}",
            f"{INDENT}:parameters ({self.params(action.params, what)})",
        ]
        if self.is_instantaneous(action):
            conditions = [self.gd(c.expr, context, what) for c in action.constraints]
            conditions += [self.gd(c.expr, context, what) for c in action.conditions]
            effects = self.effect_items(action, context, what, durative=False)
            lines += _section(":precondition", conditions)
            lines += _section(":effect", effects)
        else:
            self.requirements.add(":durative-actions")
            durations = [c for c in action.constraints if _mentions(c.expr, ("duration",))]
            others = [c for c in action.constraints if c not in durations]
            texts = [self.gd(c.expr, context, what) for c in durations]
            duration = (
                texts[0]
                if len(texts) == 1
                else (f"(and {' '.join(texts)})" if texts else "(>= ?duration 0)")
            )
            lines.append(f"{INDENT}:duration {duration}")
            conditions = []
            for constraint in others:
                if _mentions(constraint.expr, ("start", "end")):
                    raise NotExpressible(
                        "HDDL",
                        f"{what}: the constraint '{_show(constraint.expr)}' has no HDDL 2.1 form",
                    )
                conditions.append(f"(at start {self.gd(constraint.expr, context, what)})")
            for condition in action.conditions:
                conditions += self.timed_condition(condition, context, what)
            lines += _section(":condition", conditions)
            lines += _section(":effect", self.effect_items(action, context, what, durative=True))
        lines.append(")")
        return lines

    def timed_condition(self, condition: Condition, context: Context, what: str) -> list[str]:
        interval = condition.interval
        text = self.gd(condition.expr, context, what)
        if interval == Interval(START, START):
            return [f"(at start {text})"]
        if interval == Interval(END, END):
            return [f"(at end {text})"]
        if interval.start == START and interval.end == END:
            if not self.dynamic(condition.expr, context):
                return [f"(at start {text})"]
            out = [] if interval.left_open else [f"(at start {text})"]
            out.append(f"(over all {text})")
            if not interval.right_open:
                out.append(f"(at end {text})")
            return out
        raise NotExpressible(
            "HDDL",
            f"{what}: a condition over '{_interval(interval)}' has no HDDL 2.1 form "
            "(only at start, at end and over all)",
        )

    def dynamic(self, expr: Expr, context: Context) -> bool:
        """Does ``expr`` read a fluent (a state variable that can change)?"""
        if isinstance(expr, Ref):
            symbol = context.resolve(expr)
            if symbol is not None and symbol.kind == "fluent":
                return True
            return any(self.dynamic(a, context) for a in expr.args)
        if isinstance(expr, Op):
            return any(self.dynamic(a, context) for a in expr.args)
        if isinstance(expr, Quant):
            inner = context.bind(expr.params)
            return any(self.dynamic(b, inner) for b in expr.body)
        return False

    def effect_items(
        self, chronicle: Chronicle, context: Context, what: str, *, durative: bool
    ) -> list[str]:
        """Effects, consecutive ones under the same ``forall`` and ``when`` grouped."""
        out: list[str] = []
        for (forall, when), group in itertools.groupby(
            chronicle.effects, key=lambda e: (e.forall, e.when)
        ):
            inner = context.bind(forall)
            items: list[str] = []
            for effect in group:
                old = self.old_value(chronicle, effect, inner)
                items += self.timed_effect(effect, inner, old, what, durative=durative)
            if not forall and not when:
                out += items
                continue
            text = items[0] if len(items) == 1 else f"(and {' '.join(items)})"
            if when:
                self.requirements.add(":conditional-effects")
                if durative:
                    conds = [c for w in when for c in self.timed_condition(w, inner, what)]
                else:
                    conds = [self.gd(w.expr, inner, what) for w in when]
                cond = conds[0] if len(conds) == 1 else f"(and {' '.join(conds)})"
                text = f"(when {cond} {text})"
            if forall:
                self.requirements.add(":conditional-effects")
                text = f"(forall ({self.params(forall, what)}) {text})"
            out.append(text)
        return out

    def timed_effect(
        self, effect: Effect, context: Context, old: Expr | None, what: str, *, durative: bool
    ) -> list[str]:
        if not durative:
            return self.effect(effect, context, old, what)
        interval = effect.interval
        if interval in (Interval(START, START), Interval(END, END)):
            at = "start" if interval.start == START else "end"
            return self.effect(effect, context, old, what, at=at)
        if interval == Interval(START, END):
            # a transition: undetermined during the action, the new value at its end
            value = effect.value
            if self.object_valued(effect.target.name) is not None:
                return self.effect(effect, context, old, what, at="end", delete_at="start")
            if effect.op == ":=" and isinstance(value, Lit) and value.kind == "bool":
                if not value.value:
                    return self.effect(effect, context, old, what, at="start")
                negated = Effect(effect.interval, effect.target, ":=", Lit(False))
                return [
                    *self.effect(negated, context, old, what, at="start"),
                    *self.effect(effect, context, old, what, at="end"),
                ]
            return self.effect(effect, context, old, what, at="end")
        raise NotExpressible(
            "HDDL",
            f"{what}: an effect over '{_interval(interval)}' has no HDDL 2.1 form "
            "(only at start, at end, or a [start, end] transition)",
        )

    def method(self, method: Chronicle) -> list[str]:
        name = self.names.name("method", method.name)
        what = f"method '{method.name}'"
        context = self.chronicle_context(method, what)
        if method.effects:
            raise NotExpressible("HDDL", f"{what} has effects: HDDL methods have none")
        durations, orderings, others = self.split_constraints(method.constraints)
        timed = (
            bool(durations)
            or any(c.interval != Interval(START, START) for c in method.conditions)
            or any(_before(c.expr) is None for c in orderings)
        )
        if any(_mentions(c.expr, ("start", "end", "duration")) for c in others):
            timed = True
        lines = [
            f"(:{'durative-method' if timed else 'method'} {name}",
            f"{INDENT}:parameters ({self.params(method.params, what)})",
        ]
        if method.task is None:
            raise ValueError(f"{what} refines no task")
        task = method.task
        args = "".join(" " + self.term(a, context, what) for a in task.args)
        lines.append(f"{INDENT}:task ({self.names.name('task', task.name)}{args})")
        if timed:
            self.requirements.add(":durative-actions")
            texts = [self.gd(c.expr, context, what) for c in durations]
            if texts:
                duration = texts[0] if len(texts) == 1 else f"(and {' '.join(texts)})"
                lines.append(f"{INDENT}:duration {duration}")
            conditions = [
                t for c in method.conditions for t in self.timed_condition(c, context, what)
            ]
            lines += _section(":condition", conditions)
        else:
            if method.conditions:
                self.requirements.add(":method-preconditions")
            lines += _section(
                ":precondition", [self.gd(c.expr, context, what) for c in method.conditions]
            )
        lines += self.network(method.subtasks, orderings, others, context, what)
        lines.append(")")
        return lines

    @staticmethod
    def split_constraints(
        constraints: Sequence[Constraint],
    ) -> tuple[list[Constraint], list[Constraint], list[Constraint]]:
        """Leading duration constraints, then the orderings that follow, then the rest."""
        items = list(constraints)
        durations: list[Constraint] = []
        while items and _mentions(items[0].expr, ("duration",)):
            durations.append(items.pop(0))
        orderings: list[Constraint] = []
        while items and _is_ordering(items[0].expr):
            orderings.append(items.pop(0))
        return durations, orderings, items

    def network(
        self,
        subtasks: Sequence[Subtask],
        orderings: Sequence[Constraint],
        others: Sequence[Constraint],
        context: Context,
        what: str,
    ) -> list[str]:
        labels = [s.label or generated_label(i) for i, s in enumerate(subtasks)]
        chain = [(a, b) for a, b in itertools.pairwise(labels)]
        pairs = [_before(c.expr) for c in orderings]
        ordered = len(subtasks) > 1 and pairs == chain
        implicit = labels == [generated_label(i) for i in range(len(subtasks))]
        items = []
        for subtask, label in zip(subtasks, labels, strict=True):
            args = "".join(" " + self.term(a, context, what) for a in subtask.args)
            call = f"({self.callable_name(subtask.task)}{args})"
            items.append(call if implicit else f"({label} {call})")
        lines: list[str] = []
        if subtasks:
            key = ":ordered-subtasks" if ordered else ":subtasks"
            lines += _section(key, items)
        if orderings and not ordered:
            texts = []
            for constraint, pair in zip(orderings, pairs, strict=True):
                if pair is not None:
                    texts.append(f"(< {pair[0]} {pair[1]})")
                else:
                    expr = constraint.expr
                    assert isinstance(expr, Op)
                    a, b = (self.fexp(x, context, what) for x in expr.args)
                    texts.append(f"({_OPS[expr.op]} {a} {b})")
            lines += _section(":ordering", texts)
        if others:
            texts = []
            for constraint in others:
                if _mentions(constraint.expr, ("start", "end")) and not _is_ordering(
                    constraint.expr
                ):
                    raise NotExpressible(
                        "HDDL",
                        f"{what}: the constraint '{_show(constraint.expr)}' has no HDDL 2.1 form",
                    )
                if _is_ordering(constraint.expr):
                    expr = constraint.expr
                    assert isinstance(expr, Op)
                    a, b = (self.fexp(x, context, what) for x in expr.args)
                    texts.append(f"({_OPS[expr.op]} {a} {b})")
                else:
                    texts.append(self.gd(constraint.expr, context, what))
            lines += _section(":constraints", texts)
        return lines

    # -- files ---------------------------------------------------------------------------

    def domain(self, name: str) -> str:
        domain = self.model.domain
        body: list[str] = []
        if domain.types:
            lines = []
            for parent, group in itertools.groupby(domain.types, key=lambda t: t.parent):
                names = " ".join(self.type_name(t.name) for t in group)
                lines.append(f"{names} - {self.type_name(parent or ROOT_TYPE)}")
            body += _block("(:types", lines)
        if domain.objects:
            body += _block("(:constants", self.objects(domain.objects))
        predicates = [v for v in self.state_vars if self.is_predicate(v)]
        functions = [v for v in self.state_vars if not self.is_predicate(v)]
        if predicates:
            body += _block("(:predicates", [self.predicate(v) for v in predicates])
        if functions:
            numeric = any(isinstance(v.type, IntType | RealType) for v in functions)
            self.requirements.add(":numeric-fluents" if numeric else ":object-fluents")
            if not all(isinstance(v.type, IntType | RealType) for v in functions):
                self.requirements.add(":object-fluents")
            body += _block("(:functions", [self.function(v) for v in functions])
        tasks = []
        for task in domain.tasks:
            params = self.params(task.params, f"task '{task.name}'")
            tasks.append(f"(:task {self.names.name('task', task.name)} :parameters ({params}))")
        chronicles = [self.action(a) for a in domain.actions]
        chronicles += [self.method(m) for m in domain.methods]
        parts = [body] if body else []
        if tasks:
            parts.append([f"{INDENT}{t}" for t in tasks])
        parts += [[f"{INDENT}{line}" for line in c] for c in chronicles]
        requirements = " ".join(sorted(self.requirements))
        head = [f"(define (domain {name})", f"{INDENT}(:requirements {requirements})"]
        out = head + [line for part in _join(parts) for line in part] + [")"]
        return "\n".join(out) + "\n"

    def objects(self, objects: Sequence[ObjectDecl]) -> list[str]:
        lines = []
        for type_name, group in itertools.groupby(objects, key=lambda o: o.type):
            names = " ".join(self.names.name("object", o.name) for o in group)
            lines.append(f"{names} - {self.type_name(type_name)}")
        return lines

    def predicate(self, var: StateVar) -> str:
        params = list(var.params)
        if isinstance(var.type, ObjectType):
            taken = {p.name for p in params}
            candidates = itertools.chain(["value"], (f"value{i}" for i in itertools.count(2)))
            value = next(n for n in candidates if n not in taken)
            params.append(Param(value, var.type))
        text = self.params(params, f"'{var.name}'")
        return f"({self.sv_name(var.name)}{' ' + text if text else ''})"

    def function(self, var: StateVar) -> str:
        text = self.params(var.params, f"'{var.name}'")
        head = f"({self.sv_name(var.name)}{' ' + text if text else ''})"
        if isinstance(var.type, IntType | RealType):
            return f"{head} - number"
        assert isinstance(var.type, ObjectType)
        return f"{head} - {self.type_name(var.type.name)}"

    def problem(self, name: str, domain_name: str) -> str:
        model, init = self.model, self.model.problem.init
        what = "the problem"
        context = self.table.context(init)
        if init.timepoints:
            raise NotExpressible("HDDL", f"{what}: named timepoints have no HDDL form")
        body: list[list[str]] = [[f"{INDENT}(:domain {domain_name})"]]
        if model.problem.objects:
            body.append(_block("(:objects", self.objects(model.problem.objects)))
        durations, orderings, others = self.split_constraints(init.constraints)
        if durations:
            raise NotExpressible(
                "HDDL", f"{what}: a constraint on the duration of the problem has no HDDL form"
            )
        if init.subtasks or init.variables or orderings or others:
            lines = ["(:htn", f"{INDENT}:parameters ({self.params(init.variables, what)})"]
            lines += self.network(init.subtasks, orderings, others, context, what)
            lines.append(")")
            body.append([f"{INDENT}{line}" for line in lines])
        facts = self.defaults(context) + self.values(context)
        for effect in init.effects:
            if effect.when:
                raise NotExpressible(
                    "HDDL", f"{what}: a conditional initial effect has no HDDL form"
                )
            items = []
            for grounded in self.ground_forall(effect):
                items += self.effect(grounded, context, None, what, initial=True)
            point = effect.interval
            if point == Interval(START, START):
                facts += items
            elif point.is_point and isinstance(point.start, Lit) and point.start.kind != "bool":
                self.requirements.add(":timed-initial-literals")
                time = self.fexp(point.start, context, what)
                facts += [f"(at {time} {i})" for i in items]
            else:
                raise NotExpressible(
                    "HDDL", f"{what}: an initial effect over '{_interval(point)}' has no HDDL form"
                )
        body.append(_block("(:init", facts))
        goals = []
        for condition in init.conditions:
            if condition.interval != Interval(END, END):
                raise NotExpressible(
                    "HDDL",
                    f"{what}: the condition '{_show(condition.expr)}' over "
                    f"'{_interval(condition.interval)}' has no HDDL form "
                    "(goals hold at the end)",
                )
            goals.append(self.gd(condition.expr, context, what))
        if goals:
            body.append(
                _block("(:goal", [goals[0] if len(goals) == 1 else "(and " + " ".join(goals) + ")"])
            )
        out = [f"(define (problem {name})"] + [line for part in body for line in part] + [")"]
        return "\n".join(out) + "\n"

    def ground_forall(self, effect: Effect) -> list[Effect]:
        """An initial effect over ``forall`` variables, once per object they range over."""
        if not effect.forall:
            return [effect]
        out = []
        for args in self.groundings(StateVar("forall", effect.forall, BoolType())):
            mapping = {p.name: a for p, a in zip(effect.forall, args, strict=True)}
            target = _substitute(effect.target, mapping)
            assert isinstance(target, Ref)
            value = _substitute(effect.value, mapping)
            out.append(Effect(effect.interval, target, effect.op, value))
        return out

    def groundings(self, var: StateVar) -> list[tuple[Ref, ...]]:
        pools = []
        for param in var.params:
            if not isinstance(param.type, ObjectType):
                raise NotExpressible(
                    "HDDL",
                    f"'{var.name}': a parameter of type {param.type} cannot be "
                    "grounded over objects",
                )
            pools.append([Ref(o.name) for o in self.table.objects_of(param.type.name)])
        return [tuple(args) for args in itertools.product(*pools)]

    def defaults(self, context: Context) -> list[str]:
        """The default values HDDL's closed world does not give: every grounding the
        initial state does not set."""
        init = self.model.problem.init
        set_at_start = {
            (e.target.name, e.target.args)
            for e in init.effects
            if e.interval == Interval(START, START) and not e.forall
        }
        set_at_start |= {(a.target.name, a.target.args) for a in self.model.problem.values}
        out: list[str] = []
        for var in self.state_vars:
            default = var.default
            if default is None or (
                isinstance(default, Lit) and default.value is False and default.kind == "bool"
            ):
                continue
            for args in self.groundings(var):
                if (var.name, args) in set_at_start:
                    continue
                effect = Effect(Interval(START, START), Ref(var.name, args), ":=", default)
                out += self.effect(
                    effect, context, None, f"the default of '{var.name}'", initial=True
                )
        return out

    def values(self, context: Context) -> list[str]:
        out: list[str] = []
        for assignment in self.model.problem.values:
            target = assignment.target
            var = self.table.state_var(target.name)
            if var is None:
                raise ValueError(f"unknown constant '{target.name}'")
            targets = [target]
            if any(isinstance(a, Wildcard) for a in target.args):
                targets = [
                    Ref(target.name, g)
                    for g in self.groundings(var)
                    if all(
                        isinstance(a, Wildcard) or a == b
                        for a, b in zip(target.args, g, strict=False)
                    )
                ]
            for ref in targets:
                value = assignment.value
                if isinstance(var.type, BoolType) and value == Lit(False):
                    continue
                effect = Effect(Interval(START, START), ref, ":=", value)
                out += self.effect(
                    effect, context, None, f"the value of '{target.name}'", initial=True
                )
        return out


def _substitute(expr: Expr, mapping: dict[str, Ref]) -> Expr:
    """``expr`` with the variables of ``mapping`` replaced by objects."""
    if isinstance(expr, Ref):
        if not expr.args and expr.name in mapping:
            return mapping[expr.name]
        return Ref(expr.name, tuple(_substitute(a, mapping) for a in expr.args))
    if isinstance(expr, Op):
        return Op(expr.op, tuple(_substitute(a, mapping) for a in expr.args))
    return expr


def _ref(expr: Expr) -> Ref:
    assert isinstance(expr, Ref)
    return expr


def _object_type(param: Param) -> str:
    assert isinstance(param.type, ObjectType)
    return param.type.name


def _section(key: str, items: Sequence[str]) -> list[str]:
    """``:key item`` or ``:key (and item...)`` one item a line; nothing when empty, except
    ``:effect`` and friends keep ``()``."""
    if not items:
        return []
    if len(items) == 1:
        return [f"{INDENT}{key} {items[0]}"]
    return [f"{INDENT}{key} (and", *[f"{INDENT * 2}{i}" for i in items], f"{INDENT})"]


def _block(head: str, lines: Sequence[str]) -> list[str]:
    return [f"{INDENT}{head}", *[f"{INDENT * 2}{line}" for line in lines], f"{INDENT})"]


def _join(parts: Sequence[list[str]]) -> list[list[str]]:
    """Parts separated by a blank line."""
    out: list[list[str]] = []
    for index, part in enumerate(parts):
        out.append(part if index == 0 else ["", *part])
    return out


def _interval(interval: Interval) -> str:
    left = "(" if interval.left_open else "["
    right = ")" if interval.right_open else "]"
    if interval.is_point:
        return f"[{_show(interval.start)}]"
    return f"{left}{_show(interval.start)}, {_show(interval.end)}{right}"


def _show(expr: Expr) -> str:
    return show(expr, 60)


# ------------------------------------------------------------------ entry points


def write_domain(
    model: Model, name: str = "domain", *, object_fluents: ObjectFluents = "predicates"
) -> str:
    """The domain of ``model`` as HDDL (HDDL 2.1 where an action or method has time)."""
    return _Writer(model, object_fluents).domain(name)


def write_problem(
    model: Model,
    name: str = "problem",
    domain: str = "domain",
    *,
    object_fluents: ObjectFluents = "predicates",
) -> str:
    """The problem of ``model`` as HDDL: objects, ``:htn``, ``:init`` and ``:goal``."""
    return _Writer(model, object_fluents).problem(name, domain)


def write(
    model: Model, name: str = "domain", *, object_fluents: ObjectFluents = "predicates"
) -> tuple[str, str]:
    """The domain and the problem files of ``model``."""
    return (
        write_domain(model, name, object_fluents=object_fluents),
        write_problem(model, f"{name}-problem", name, object_fluents=object_fluents),
    )
