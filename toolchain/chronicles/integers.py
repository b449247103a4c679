"""Exact integers for a planner that has no real numbers: the one scaling of a model's numbers.

Aries plans with integers only ("Real types are not supported"), and HDDL's only numeric
type is ``number``: HDDL 2.1 files (and hanml's own HDDL, read back) type every function as
a real. :func:`integral` gives the same model over integers, exactly:

* Numbers that meet, in one comparison, effect or value, form a **group** (union-find over
  the state variables; every timepoint, delay and duration is the group of **time**).
* Each group that holds a real-typed state variable gets the least integer **scale** ``k``
  that makes every number it holds an integer: its literals (additive ones), the values
  given to its state variables, their defaults and type bounds. ``k`` is 1 when they are
  all integers already (HDDL 2.1's ``(= (fuel-left truck-0) 424)``); Satellite's turn
  times such as ``149.2`` give time the scale 10. A group without a real keeps its
  numbers (Aries reads times in tenths itself).
* Every number of a group is multiplied by its scale, and its real-typed state variables
  become integers. A plan of the scaled model is the plan of the original one with every
  time divided by the time scale (:attr:`Integral.time_scale`), which the plan lifting
  does; the independent validator checks that plan against the original model.
* What cannot be made exact is refused with the reason (:class:`Inexact`): in a group with
  a real, a division or a coefficient that is not an integer (``1/2 * x``); in a scaled
  group, a product of two of its numbers (``x * y`` would scale by ``k**2``) or a numeric
  parameter (its values are not scaled).

Up-aries's binary has a switch of its own, ``ARIES_UP_ASSUME_REALS_ARE_INTS``: it reads
every real as an integer, rounding, which is exact only when every value is already one;
it is not used.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field, replace
from fractions import Fraction

from toolchain.chronicles.model import (
    Chronicle,
    Condition,
    Expr,
    Interval,
    IntType,
    Lit,
    Model,
    Op,
    Quant,
    RealType,
    Ref,
    StateVar,
    ValueType,
)
from toolchain.chronicles.operators import OPERATORS
from toolchain.chronicles.scope import Context, SymbolTable
from toolchain.diagnostics import Span

TIME = "<time>"
"""The group of timepoints, delays and durations."""


class Inexact(Exception):
    """A number that no exact integer scaling can hold; ``span`` is where."""

    def __init__(self, span: Span | None, reason: str) -> None:
        super().__init__(reason)
        self.span = span
        self.reason = reason


@dataclass(frozen=True)
class Integral:
    """The model over integers, and the scale of each group (state variable → scale; the
    time scale apart)."""

    model: Model
    scales: dict[str, int] = field(default_factory=dict)
    time_scale: int = 1


# ------------------------------------------------------------------------ the walk


def _is_number(expr: Expr) -> bool:
    return isinstance(expr, Lit) and expr.kind != "bool"


@dataclass
class _Context:
    """One place where numbers meet: its state variables, whether it holds time, and its
    additive literals."""

    names: set[str] = field(default_factory=set)
    time: bool = False
    literals: list[Fraction] = field(default_factory=list)
    product: Span | None = None  # numbers of the group multiplied together: exact at scale 1
    fraction: Span | None = None  # a division or a fractional coefficient: never exact
    fixed: Span | None = None  # a numeric parameter or variable: its values are not scaled


class _Groups:
    """Union-find over state variables and :data:`TIME`."""

    def __init__(self) -> None:
        self.parent: dict[str, str] = {}

    def find(self, name: str) -> str:
        self.parent.setdefault(name, name)
        while self.parent[name] != name:
            self.parent[name] = self.parent[self.parent[name]]
            name = self.parent[name]
        return name

    def union(self, names: Iterable[str]) -> None:
        roots = [self.find(n) for n in names]
        for root in roots[1:]:
            self.parent[self.find(root)] = self.find(roots[0])


class _Scan:
    """Where numbers meet in a model, and what they hold (the first pass)."""

    def __init__(self, model: Model) -> None:
        self.model = model
        self.table = SymbolTable(model)
        self.numeric = {
            v.name for v in (*model.domain.constants, *model.domain.fluents) if _numeric(v.type)
        }
        self.contexts: list[_Context] = []

    def quantity(self, expr: Expr, context: Context, into: _Context, coefficient: bool) -> None:
        """Record ``expr``, a number (``coefficient``: it multiplies another, so it is not
        scaled and must be an integer)."""
        if isinstance(expr, Lit):
            if expr.kind == "bool":
                return
            value = Fraction(expr.value)
            if coefficient:
                if value.denominator != 1 and into.fraction is None:
                    into.fraction = expr.span
            else:
                into.literals.append(value)
            return
        if isinstance(expr, Ref):
            symbol = context.resolve(expr)
            if symbol is not None and symbol.kind in ("timepoint", "duration"):
                into.time = True
            elif symbol is not None and symbol.is_state_var and expr.name in self.numeric:
                into.names.add(expr.name)
            elif symbol is not None and symbol.type is not None and _numeric(symbol.type):
                into.fixed = into.fixed or expr.span  # a numeric parameter: not scalable
            for arg in expr.args:  # object arguments; a numeric one is its own quantity
                self.expression(arg, context)
            return
        if isinstance(expr, Op):
            op = expr.op
            if op in ("+", "-", "neg"):
                for arg in expr.args:
                    self.quantity(arg, context, into, coefficient)
                return
            if op == "*" and len(expr.args) == 2:
                left, right = expr.args
                free = [not self.holds_numbers(a, context) for a in (left, right)]
                if free[0] or free[1]:
                    factor, other = (left, right) if free[0] else (right, left)
                    self.quantity(factor, context, into, True)  # unscaled: an integer
                    self.quantity(other, context, into, coefficient)
                    return
            if op == "*":
                into.product = into.product or expr.span
            if op == "/":
                into.fraction = into.fraction or expr.span
            if op in ("*", "/"):
                for arg in expr.args:
                    self.quantity(arg, context, into, coefficient)
                return
        self.expression(expr, context)

    def holds_numbers(self, expr: Expr, context: Context) -> bool:
        """Whether ``expr`` names a numeric state variable or time (a literal does not)."""
        if isinstance(expr, Ref):
            symbol = context.resolve(expr)
            if symbol is not None and symbol.kind in ("timepoint", "duration"):
                return True
            return symbol is not None and symbol.is_state_var and expr.name in self.numeric
        if isinstance(expr, Op):
            return any(self.holds_numbers(a, context) for a in expr.args)
        return False

    def expression(self, expr: Expr, context: Context) -> None:
        """A boolean or other expression: each numeric comparison in it is a context."""
        if isinstance(expr, Op):
            operator = OPERATORS.get(expr.op)
            if operator is not None and operator.is_comparison and self._numbers(expr, context):
                meeting = _Context()
                for arg in expr.args:
                    self.quantity(arg, context, meeting, False)
                self.contexts.append(meeting)
                return
            for arg in expr.args:
                self.expression(arg, context)
        elif isinstance(expr, Quant):
            inner = context.bind(expr.params)
            for item in expr.body:
                self.expression(item, inner)
        elif isinstance(expr, Ref):
            for arg in expr.args:
                self.expression(arg, context)

    def _numbers(self, expr: Op, context: Context) -> bool:
        return any(self.holds_numbers(a, context) or _is_number(a) for a in expr.args)

    def interval(self, interval: Interval, context: Context) -> None:
        for bound in {id(b): b for b in (interval.start, interval.end)}.values():
            meeting = _Context(time=True)
            self.quantity(bound, context, meeting, False)
            self.contexts.append(meeting)

    def chronicle(self, chronicle: Chronicle) -> None:
        context = self.table.context(chronicle)
        for condition in chronicle.conditions:
            self.interval(condition.interval, context)
            self.expression(condition.expr, context)
        for effect in chronicle.effects:
            inner = context.bind(effect.forall)
            self.interval(effect.interval, inner)
            for when in effect.when:
                self.interval(when.interval, inner)
                self.expression(when.expr, inner)
            if effect.target.name in self.numeric:
                meeting = _Context(names={effect.target.name})
                self.quantity(effect.value, inner, meeting, False)
                self.contexts.append(meeting)
            else:
                self.expression(effect.value, inner)
            for arg in effect.target.args:
                self.expression(arg, inner)
        for constraint in chronicle.constraints:
            self.expression(constraint.expr, context)
        for subtask in chronicle.subtasks:
            for arg in subtask.args:
                self.expression(arg, context)

    def run(self) -> None:
        model = self.model
        for var in (*model.domain.constants, *model.domain.fluents):
            if var.name not in self.numeric:
                continue
            meeting = _Context(names={var.name})
            meeting.literals += _bounds(var.type)
            if var.default is not None:
                self.quantity(var.default, self.table.context(), meeting, False)
            self.contexts.append(meeting)
        for chronicle in (*model.domain.actions, *model.domain.methods, model.problem.init):
            self.chronicle(chronicle)
        for assignment in model.problem.values:
            if assignment.target.name in self.numeric:
                meeting = _Context(names={assignment.target.name})
                self.quantity(assignment.value, self.table.context(), meeting, False)
                self.contexts.append(meeting)


def _numeric(vtype: ValueType) -> bool:
    return isinstance(vtype, IntType | RealType)


def _bounds(vtype: ValueType) -> list[Fraction]:
    if isinstance(vtype, IntType | RealType):
        return [Fraction(b) for b in (vtype.lower, vtype.upper) if b is not None]
    return []


# ------------------------------------------------------------------------- scaling


def integral(model: Model) -> Integral:
    """``model`` with every real number made an exact integer (module docstring); the
    model itself when it has no real-typed state variable and no fractional time.
    Raises :class:`Inexact` for what cannot be made exact."""
    scan = _Scan(model)
    scan.run()
    reals = {
        v.name
        for v in (*model.domain.constants, *model.domain.fluents)
        if isinstance(v.type, RealType)
    }
    groups = _Groups()
    for meeting in scan.contexts:
        members = [*meeting.names, *([TIME] if meeting.time else [])]
        if members:
            groups.union(members)
    scale: dict[str, int] = {}
    products: dict[str, Span | None] = {}
    fractions: dict[str, Span | None] = {}
    fixed: dict[str, Span | None] = {}
    for meeting in scan.contexts:
        members = [*meeting.names, *([TIME] if meeting.time else [])]
        if not members:
            continue
        root = groups.find(members[0])
        k = scale.get(root, 1)
        for value in meeting.literals:
            k = math.lcm(k, value.denominator)
        scale[root] = k
        if meeting.product is not None:
            products.setdefault(root, meeting.product)
        if meeting.fraction is not None:
            fractions.setdefault(root, meeting.fraction)
        if meeting.fixed is not None:
            fixed.setdefault(root, meeting.fixed)
    with_reals = {groups.find(name) for name in reals}
    for root in scale:
        if root not in with_reals:
            scale[root] = 1  # integers and time, as Aries reads them (time in tenths)
    for root in with_reals:
        if root in fractions:
            raise Inexact(
                fractions[root],
                "a division or a coefficient that is not an integer, over numbers that "
                "Aries must hold as integers",
            )
        k = scale.get(root, 1)
        if k != 1 and root in fixed:
            raise Inexact(
                fixed[root],
                f"these numbers need the scale {k} to be integers, but a numeric parameter "
                "among them takes its values unscaled",
            )
        if k != 1 and root in products:
            raise Inexact(
                products[root],
                f"these numbers need the scale {k} to be integers, but a product of two of "
                f"them would need {k}*{k}",
            )
    time_scale = scale.get(groups.find(TIME), 1)
    if not reals and time_scale == 1 and all(k == 1 for k in scale.values()):
        return Integral(model, {}, 1)
    of = {name: scale.get(groups.find(name), 1) for name in scan.numeric}
    rewritten = _Rewrite(scan, of, time_scale, reals).model()
    return Integral(rewritten, {n: k for n, k in of.items() if k != 1}, time_scale)


class _Rewrite:
    """The second pass: every number times its group's scale, reals as integers."""

    def __init__(self, scan: _Scan, of: dict[str, int], time_scale: int, reals: set[str]):
        self.scan = scan
        self.of = of
        self.time_scale = time_scale
        self.reals = reals

    def factor(self, expr: Expr, context: Context, time: bool = False) -> int:
        """The scale of the group ``expr``'s numbers belong to."""
        if time:
            return self.time_scale
        for ref in _refs(expr):
            symbol = context.resolve(ref)
            if symbol is not None and symbol.kind in ("timepoint", "duration"):
                return self.time_scale
            if ref.name in self.of and symbol is not None and symbol.is_state_var:
                return self.of[ref.name]
        return 1

    def quantity(self, expr: Expr, context: Context, k: int) -> Expr:
        if k == 1:
            return self.expression(expr, context)
        if isinstance(expr, Lit):
            return expr if expr.kind == "bool" else _lit(Fraction(expr.value) * k, expr)
        if isinstance(expr, Op) and expr.op in ("+", "-", "neg"):
            return replace(expr, args=tuple(self.quantity(a, context, k) for a in expr.args))
        if isinstance(expr, Op) and expr.op == "*" and len(expr.args) == 2:
            left, right = expr.args
            if not self.scan.holds_numbers(left, context):
                return replace(expr, args=(left, self.quantity(right, context, k)))
            return replace(expr, args=(self.quantity(left, context, k), right))
        if isinstance(expr, Ref):
            return replace(expr, args=tuple(self.expression(a, context) for a in expr.args))
        return self.expression(expr, context)

    def expression(self, expr: Expr, context: Context) -> Expr:
        if isinstance(expr, Op):
            operator = OPERATORS.get(expr.op)
            if (
                operator is not None
                and operator.is_comparison
                and self.scan._numbers(expr, context)
            ):
                k = max(self.factor(a, context) for a in expr.args)
                return replace(expr, args=tuple(self.quantity(a, context, k) for a in expr.args))
            return replace(expr, args=tuple(self.expression(a, context) for a in expr.args))
        if isinstance(expr, Quant):
            inner = context.bind(expr.params)
            return replace(expr, body=tuple(self.expression(e, inner) for e in expr.body))
        if isinstance(expr, Ref) and expr.args:
            return replace(expr, args=tuple(self.expression(a, context) for a in expr.args))
        return expr

    def interval(self, interval: Interval, context: Context) -> Interval:
        k = self.time_scale
        return replace(
            interval,
            start=self.quantity(interval.start, context, k),
            end=self.quantity(interval.end, context, k),
        )

    def chronicle(self, chronicle: Chronicle) -> Chronicle:
        context = self.scan.table.context(chronicle)
        conditions = tuple(self.condition(c, context) for c in chronicle.conditions)
        effects = []
        for effect in chronicle.effects:
            inner = context.bind(effect.forall)
            k = self.of.get(effect.target.name, 1)
            value = (
                self.quantity(effect.value, inner, k)
                if effect.target.name in self.of
                else self.expression(effect.value, inner)
            )
            effects.append(
                replace(
                    effect,
                    interval=self.interval(effect.interval, inner),
                    when=tuple(self.condition(c, inner) for c in effect.when),
                    value=value,
                )
            )
        constraints = tuple(
            replace(c, expr=self.expression(c.expr, context)) for c in chronicle.constraints
        )
        return replace(
            chronicle, conditions=conditions, effects=tuple(effects), constraints=constraints
        )

    def condition(self, condition: Condition, context: Context) -> Condition:
        return replace(
            condition,
            interval=self.interval(condition.interval, context),
            expr=self.expression(condition.expr, context),
        )

    def variable(self, var: StateVar) -> StateVar:
        k = self.of.get(var.name, 1)
        vtype = var.type
        if isinstance(vtype, IntType | RealType):
            lower = None if vtype.lower is None else Fraction(vtype.lower) * k
            upper = None if vtype.upper is None else Fraction(vtype.upper) * k
            if var.name in self.reals or k != 1:
                vtype = IntType(
                    None if lower is None else int(lower),
                    None if upper is None else int(upper),
                    span=vtype.span,
                )
        default = None
        if var.default is not None:
            default = self.quantity(var.default, self.scan.table.context(), k)
        return replace(var, type=vtype, default=default)

    def model(self) -> Model:
        model = self.scan.model
        domain = model.domain
        values = []
        for assignment in model.problem.values:
            k = self.of.get(assignment.target.name, 1)
            context = self.scan.table.context()
            value = (
                self.quantity(assignment.value, context, k)
                if assignment.target.name in self.of
                else assignment.value
            )
            values.append(replace(assignment, value=value))
        return replace(
            model,
            domain=replace(
                domain,
                constants=tuple(self.variable(v) for v in domain.constants),
                fluents=tuple(self.variable(v) for v in domain.fluents),
                actions=tuple(self.chronicle(c) for c in domain.actions),
                methods=tuple(self.chronicle(c) for c in domain.methods),
            ),
            problem=replace(
                model.problem,
                values=tuple(values),
                init=self.chronicle(model.problem.init),
            ),
        )


def _refs(expr: Expr) -> Iterator[Ref]:
    if isinstance(expr, Ref):
        yield expr
    if isinstance(expr, Ref | Op):
        for arg in expr.args:
            yield from _refs(arg)


def _lit(value: Fraction, like: Lit) -> Lit:
    """A literal of ``value``: an integer once scaled."""
    number: int | Fraction = int(value) if value.denominator == 1 else value
    return Lit(number, span=like.span)
