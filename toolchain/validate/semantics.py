"""The validator's semantics: instants, values, the problem's static values, state timelines
and expression evaluation over the chronicle model (no planner, no unified-planning).

Time
----
Times are exact fractions. An :class:`Instant` is ``value + eps·δ`` for an infinitesimal
``δ > 0``: ``Instant(4, 1)`` is "just after 4", ``Instant(4, -1)`` "just before 4". Open
interval bounds and strict orderings (``end(s1) < start(s2)``) use it, so nothing depends
on a planner's epsilon (Aries separates dependent events by 0.1; any positive gap is
enough here).

State
-----
A state variable's value at an instant ``t`` is its initial value changed by every effect
that ends strictly before ``t``: **an effect at ``e`` is visible strictly after ``e``**, a
condition at exactly ``e`` still sees the old value. During a transition ``[s, e]`` (``s <
e``) the value is undetermined at every instant of ``]s, e]``; at ``s`` it is still the old
value. The initial chronicle's ``[start]`` assignments and the problem's untimed values
are the initial state: they hold from time 0 on, including at 0.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import NamedTuple, TypeAlias

from toolchain.chronicles.model import (
    START,
    BoolType,
    Effect,
    EffectOp,
    Expr,
    IntType,
    Lit,
    Model,
    ObjectType,
    Op,
    Param,
    Quant,
    Ref,
    ValueType,
    Wildcard,
)
from toolchain.chronicles.operators import OPERATORS, OperandKind, Value, same
from toolchain.chronicles.printer import print_expr
from toolchain.chronicles.scope import Context, SymbolTable, Unenumerable
from toolchain.chronicles.walk import substitute
from toolchain.plan import TimedAction

SVKey: TypeAlias = tuple[str, tuple[Value, ...]]
"""A grounded state variable: its name and its argument values."""


class Instant(NamedTuple):
    """``value + eps·δ`` with δ an infinitesimal: tuples compare lexicographically."""

    value: Fraction
    eps: int = 0

    def shift(self, delay: Fraction, eps: int = 0) -> Instant:
        return Instant(self.value + delay, self.eps + eps)


def at(value: Fraction | int) -> Instant:
    return Instant(Fraction(value), 0)


# ---------------------------------------------------------------------------- errors


class EvalError(Exception):
    """An expression cannot be evaluated: a value is undefined, changing, or unknown."""

    def __init__(self, message: str, effect: GroundEffect | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.effect = effect


class NeedsTime(EvalError):
    """A fluent was read where no time is given (a static evaluation)."""


# --------------------------------------------------------------------------- display


def show_value(value: Value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, Fraction):
        if value.denominator == 1:
            return str(value.numerator)
        return f"{float(value):g}"
    return value


def show_key(key: SVKey) -> str:
    name, args = key
    return f"{name}({', '.join(show_value(a) for a in args)})" if args else name


# -------------------------------------------------------------------------- the world


@dataclass(frozen=True)
class _Pattern:
    args: tuple[Value | None, ...]  # None: a wildcard
    value: Value
    wildcards: int
    index: int


class World:
    """What does not depend on the plan: types, objects, and the initial value of every
    state variable (defaults, the problem's untimed values with wildcards — the more
    specific assignment wins, then the later one — and the initial chronicle's
    ``[start]`` assignments, which come last). A boolean without any of these is false
    (the paper's closed world); any other state variable has no value."""

    def __init__(self, model: Model) -> None:
        self.model = model
        self.table = SymbolTable(model)
        self._exact: dict[SVKey, Value] = {}
        self._patterns: dict[str, list[_Pattern]] = {}
        self._defaults: dict[str, Value] = {}
        self._cache: dict[SVKey, Value | None] = {}
        self.problems: list[str] = []
        """Initial values the validator could not read (each is reported)."""
        root = Context(self.table)
        for var in self.table.state_vars.values():
            if var.default is not None:
                try:
                    self._defaults[var.name] = self.static(var.default, root, {})
                except EvalError as error:
                    self.problems.append(f"the default of {var.name}: {error.message}")
        for index, assignment in enumerate(model.problem.values):
            target = assignment.target
            declared = self.table.state_var(target.name)
            if declared is None:
                self.problems.append(f"a value for the unknown state variable {target.name}")
                continue
            args: list[Expr] = list(target.args)
            if args and isinstance(args[-1], Wildcard) and len(args) < len(declared.params):
                args += [args[-1]] * (len(declared.params) - len(args))
            try:
                values = tuple(
                    None if isinstance(a, Wildcard) else self.static(a, root, {}) for a in args
                )
                value = self.static(assignment.value, root, {})
            except EvalError as error:
                self.problems.append(f"the value of {target.name}: {error.message}")
                continue
            wildcards = sum(v is None for v in values)
            if wildcards == 0:
                self._exact[(target.name, tuple(v for v in values if v is not None))] = value
            else:
                self._patterns.setdefault(target.name, []).append(
                    _Pattern(values, value, wildcards, index)
                )
        init = model.problem.init
        init_context = self.table.context(init)
        for effect in init.effects:
            if not is_initial(effect):
                continue
            for env in self.groundings(effect.forall, {}):
                inner = init_context.bind(effect.forall)
                try:
                    key = self.key(effect.target, inner, env)
                    value = self.static(effect.value, inner, env)
                except EvalError as error:
                    self.problems.append(
                        f"the initial value of {effect.target.name}: {error.message}"
                    )
                    continue
                self._exact[key] = value
                self._cache.pop(key, None)

    # -- values ------------------------------------------------------------------

    def initial_keys(self, name: str) -> list[SVKey]:
        """The state variables of ``name`` given an exact initial value."""
        return [key for key in self._exact if key[0] == name]

    def initial(self, key: SVKey) -> Value | None:
        """The initial value of a state variable (None: it has none)."""
        if key in self._cache:
            return self._cache[key]
        value: Value | None = self._exact.get(key)
        if value is None:
            best: _Pattern | None = None
            for pattern in self._patterns.get(key[0], ()):
                if len(pattern.args) != len(key[1]):
                    continue
                matches = all(
                    p is None or same(p, a) for p, a in zip(pattern.args, key[1], strict=True)
                )
                rank = (pattern.wildcards, -pattern.index)
                if matches and (best is None or rank < (best.wildcards, -best.index)):
                    best = pattern
            value = best.value if best is not None else self._defaults.get(key[0])
        if value is None:
            declared = self.table.state_var(key[0])
            if declared is not None and isinstance(declared.type, BoolType):
                value = False  # the closed world: a boolean nobody made true is false
        self._cache[key] = value
        return value

    def constant(self, key: SVKey) -> Value:
        value = self.initial(key)
        if value is None:
            raise EvalError(f"{show_key(key)} has no value")
        return value

    # -- bindings --------------------------------------------------------------------

    def groundings(
        self, params: Sequence[Param], env: Mapping[str, Value]
    ) -> Iterator[dict[str, Value]]:
        """``env`` extended with every combination of values of ``params``."""
        try:
            bindings = self.table.groundings(params)
        except Unenumerable as error:
            raise EvalError(str(error)) from None
        return ({**env, **binding} for binding in bindings)

    def fits(self, value: Value, vtype: ValueType) -> bool:
        if isinstance(vtype, ObjectType):
            decl = self.table.objects.get(value) if isinstance(value, str) else None
            return decl is not None and self.table.is_subtype(decl.type, vtype.name)
        if isinstance(vtype, BoolType):
            return isinstance(value, bool)
        if isinstance(value, bool) or not isinstance(value, Fraction):
            return False
        if isinstance(vtype, IntType) and value.denominator != 1:
            return False
        lower, upper = vtype.lower, vtype.upper
        return (lower is None or value >= lower) and (upper is None or value <= upper)

    def parse_value(self, text: str, vtype: ValueType) -> Value | None:
        """An argument given as text (a plan's ``args``), or None if it does not fit."""
        value: Value
        if isinstance(vtype, ObjectType):
            value = text
        elif isinstance(vtype, BoolType):
            if text not in ("true", "false"):
                return None
            value = text == "true"
        else:
            try:
                value = Fraction(text)
            except (ValueError, ZeroDivisionError):
                return None
        return value if self.fits(value, vtype) else None

    # -- evaluation ------------------------------------------------------------------

    def static(self, expr: Expr, context: Context, env: Mapping[str, Value]) -> Value:
        """The value of an expression that reads no fluent."""
        return Evaluator(self, None).eval(expr, context, env, None)

    def key(self, target: Ref, context: Context, env: Mapping[str, Value]) -> SVKey:
        return (target.name, tuple(self.static(a, context, env) for a in target.args))


def is_initial(effect: Effect) -> bool:
    """An initial chronicle's ``[start] f := v``: part of the initial state."""
    interval = effect.interval
    return interval.is_point and interval.start == START and effect.op == ":=" and not effect.when


# ------------------------------------------------------------------------- timelines


@dataclass(frozen=True)
class GroundEffect:
    """One effect on one state variable: a transition over ``[start, end]`` (an instant
    when they are equal), by ``owner`` (an action id, ``initial``, or a node id)."""

    key: SVKey
    start: Fraction
    end: Fraction
    op: EffectOp
    value: Value
    owner: str
    by: str
    action: TimedAction | None = field(default=None, compare=False)

    @property
    def transition(self) -> bool:
        return self.start < self.end


class Timelines:
    """Every effect of the plan, per state variable, and the value at any instant.

    Linear in the plan: each state variable's effects are sorted once (by end, then start,
    in the order they came), with the value after each one and the earliest start of the
    transitions from each one on, so a value, the times of change inside an interval and
    the effects that touch an interval are found by bisection (:class:`_Index`)."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.effects: dict[SVKey, list[GroundEffect]] = {}
        self.by_name: dict[str, set[SVKey]] = {}
        self._indexes: dict[SVKey, _Index] = {}

    def add(self, effect: GroundEffect) -> None:
        self.effects.setdefault(effect.key, []).append(effect)
        self._indexes.pop(effect.key, None)
        self.by_name.setdefault(effect.key[0], set()).add(effect.key)

    def _index(self, key: SVKey) -> _Index:
        index = self._indexes.get(key)
        if index is None:
            effects = self.effects.get(key, [])
            effects.sort(key=lambda e: (e.end, e.start))  # stable: equal ones as they came
            index = self._indexes[key] = _Index(key, effects, self.world.initial(key))
        return index

    def of(self, key: SVKey) -> list[GroundEffect]:
        return self._index(key).effects if key in self.effects else []

    def value(self, key: SVKey, when: Instant) -> Value:
        if key not in self.effects:
            value = self.world.initial(key)
            if value is None:
                raise EvalError(f"{show_key(key)} has no value")
            return value
        return self._index(key).value(when)

    def keys(self, pattern: tuple[str, tuple[Value, ...] | None]) -> Iterable[SVKey]:
        name, args = pattern
        if args is None:
            return self.by_name.get(name, set())
        return [(name, args)]

    def breakpoints(
        self, patterns: Iterable[tuple[str, tuple[Value, ...] | None]]
    ) -> list[Fraction]:
        """The times at which one of these state variables may change (sorted)."""
        times: set[Fraction] = set()
        for pattern in patterns:
            for key in self.keys(pattern):
                if key in self.effects:
                    times.update(self._index(key).times)
        return sorted(times)

    def breakpoints_within(
        self, patterns: Iterable[tuple[str, tuple[Value, ...] | None]], lo: Fraction, hi: Fraction
    ) -> list[Fraction]:
        """:meth:`breakpoints` from ``lo`` to ``hi`` (both included)."""
        times: set[Fraction] = set()
        for pattern in patterns:
            for key in self.keys(pattern):
                if key in self.effects:
                    all_times = self._index(key).times
                    times.update(
                        all_times[bisect_left(all_times, lo) : bisect_right(all_times, hi)]
                    )
        return sorted(times)

    def touching(self, key: SVKey, lo: Instant, hi: Instant) -> list[GroundEffect]:
        """The effects on ``key`` with ``at(start) <= hi`` and ``lo <= at(end)``, in order."""
        if key not in self.effects:
            return []
        return self._index(key).touching(lo, hi)


class _Index:
    """One state variable's effects, sorted by end (then start), with what a query needs."""

    def __init__(self, key: SVKey, effects: list[GroundEffect], initial: Value | None) -> None:
        self.key = key
        self.effects = effects
        self.ends = [at(e.end) for e in effects]
        self.times = sorted({t for e in effects for t in (e.start, e.end)})
        self.longest = max((e.end - e.start for e in effects), default=Fraction(0))
        # after[i]: the value once effects[:i] are done (an EvalError once one cannot be)
        self.after: list[Value | EvalError | None] = [initial]
        value: Value | EvalError | None = initial
        for effect in effects:
            if isinstance(value, EvalError):
                pass
            elif effect.op == ":=":
                value = effect.value
            elif not isinstance(value, Fraction) or not isinstance(effect.value, Fraction):
                value = EvalError(f"{show_key(key)} has no number to change", effect)
            else:
                value = value + effect.value if effect.op == ":+=" else value - effect.value
            self.after.append(value)
        # first_start[i]: the earliest start of a transition among effects[i:]
        inf = None
        self.first_start: list[Fraction | None] = [inf] * (len(effects) + 1)
        for i in range(len(effects) - 1, -1, -1):
            effect, later = effects[i], self.first_start[i + 1]
            if effect.transition and (later is None or effect.start < later):
                self.first_start[i] = effect.start
            else:
                self.first_start[i] = later

    def value(self, when: Instant) -> Value:
        """The effects that end strictly before ``when`` are done; a transition over it
        leaves the value undetermined (module docstring)."""
        done = bisect_left(self.ends, when)
        value = self.after[done]
        if isinstance(value, EvalError):
            raise value
        earliest = self.first_start[done]
        if earliest is not None and at(earliest) < when:
            for effect in self.effects[done:]:
                if effect.transition and at(effect.start) < when <= at(effect.end):
                    raise EvalError(f"{show_key(self.key)} is changing then ({effect.by})", effect)
        if value is None:
            raise EvalError(f"{show_key(self.key)} has no value")
        return value

    def touching(self, lo: Instant, hi: Instant) -> list[GroundEffect]:
        out: list[GroundEffect] = []
        # an effect that starts by hi ends by hi + the longest effect: the scan stops there
        for i in range(bisect_left(self.ends, lo), len(self.effects)):
            effect = self.effects[i]
            if effect.end > hi.value + self.longest:
                break
            if at(effect.start) <= hi and lo <= self.ends[i]:
                out.append(effect)
        return out


# ------------------------------------------------------------------------ evaluation


ReadPattern: TypeAlias = tuple[str, tuple[Value, ...] | None]
"""A state variable an expression reads; ``None`` arguments: any (they depend on the state)."""


class Evaluator:
    """Evaluates expressions over a binding (``env``: parameters, variables, quantified
    variables, and for actions ``start``/``end``/``duration``) and, for fluents, the
    timelines at an instant."""

    def __init__(self, world: World, timelines: Timelines | None) -> None:
        self.world = world
        self.timelines = timelines

    def holds(
        self, expr: Expr, context: Context, env: Mapping[str, Value], when: Instant | None
    ) -> bool:
        return _truth(self.eval(expr, context, env, when))

    def eval(
        self, expr: Expr, context: Context, env: Mapping[str, Value], when: Instant | None
    ) -> Value:
        if isinstance(expr, Lit):
            return expr.value if isinstance(expr.value, bool) else Fraction(expr.value)
        if isinstance(expr, Ref):
            return self._ref(expr, context, env, when)
        if isinstance(expr, Op):
            return self._op(expr, context, env, when)
        if isinstance(expr, Quant):
            inner = context.bind(expr.params)
            found = expr.quantifier == "forall"
            for grounded in self.world.groundings(expr.params, env):
                if expr.quantifier == "forall":
                    if not all(self.holds(e, inner, grounded, when) for e in expr.body):
                        return False
                elif any(self.holds(e, inner, grounded, when) for e in expr.body):
                    return True
            return found
        raise EvalError("a wildcard '*' has no value here")

    def _ref(
        self, ref: Ref, context: Context, env: Mapping[str, Value], when: Instant | None
    ) -> Value:
        symbol = context.resolve(ref)
        if symbol is None:
            raise EvalError(f"unknown name '{ref.name}'")
        if symbol.kind in ("param", "variable", "quantified", "timepoint", "duration"):
            if symbol.name not in env:
                raise EvalError(f"'{symbol.name}' has no value here")
            return env[symbol.name]
        if symbol.kind == "object":
            return symbol.name
        key = (ref.name, tuple(self.eval(a, context, env, when) for a in ref.args))
        if symbol.kind == "constant":
            return self.world.constant(key)
        if when is None or self.timelines is None:
            raise NeedsTime(f"the fluent {ref.name} is read without a time")
        return self.timelines.value(key, when)

    def _op(
        self, expr: Op, context: Context, env: Mapping[str, Value], when: Instant | None
    ) -> Value:
        """By the operator table: operands of its kind, left to right, and no more of
        them once the first decides (``false and x``)."""
        operator = OPERATORS[expr.op]
        kind = _KINDS[operator.operands]
        first = kind(self.eval(expr.args[0], context, env, when))
        if operator.short_circuit is not None and first is operator.short_circuit[0]:
            return operator.short_circuit[1]
        rest = [kind(self.eval(a, context, env, when)) for a in expr.args[1:]]
        try:
            value: Value = operator.apply(first, *rest)
        except ZeroDivisionError:
            raise EvalError("division by zero") from None
        return value

    # -- reads -------------------------------------------------------------------------

    def reads(self, expr: Expr, context: Context, env: Mapping[str, Value]) -> set[ReadPattern]:
        """The fluents an expression may read (quantifiers expanded; arguments that depend
        on the state give ``None``: any grounding)."""
        out: set[ReadPattern] = set()
        self._reads(expr, context, env, out)
        return out

    def _reads(
        self, expr: Expr, context: Context, env: Mapping[str, Value], out: set[ReadPattern]
    ) -> None:
        if isinstance(expr, Ref):
            for arg in expr.args:
                self._reads(arg, context, env, out)
            symbol = context.resolve(expr)
            if symbol is not None and symbol.kind == "fluent":
                try:
                    args: tuple[Value, ...] | None = tuple(
                        self.world.static(a, context, env) for a in expr.args
                    )
                except EvalError:
                    args = None
                out.add((expr.name, args))
        elif isinstance(expr, Op):
            for arg in expr.args:
                self._reads(arg, context, env, out)
        elif isinstance(expr, Quant):
            inner = context.bind(expr.params)
            for grounded in self.world.groundings(expr.params, env):
                for item in expr.body:
                    self._reads(item, inner, grounded, out)


def _number(value: Value) -> Fraction:
    if isinstance(value, bool) or not isinstance(value, Fraction):
        raise EvalError(f"{show_value(value)} is not a number")
    return value


def _truth(value: Value) -> bool:
    if not isinstance(value, bool):
        raise EvalError(f"{show_value(value)} is not a truth value")
    return value


def _any(value: Value) -> Value:
    return value


_KINDS: dict[OperandKind, Callable[[Value], Value]] = {
    "boolean": _truth,
    "number": _number,
    "any": _any,
}
"""An operand's value as its operator takes it (or an EvalError saying why not)."""


def bindings(context: Context, env: Mapping[str, Value]) -> dict[str, Expr]:
    """The values of a chronicle's parameters and variables in ``env``, as expressions."""
    chronicle = context.chronicle
    if chronicle is None:
        return {}
    out: dict[str, Expr] = {}
    for param in (*chronicle.params, *chronicle.variables):
        if param.name in env and param.name not in out:
            value = env[param.name]
            if isinstance(value, str):
                out[param.name] = Ref(value)
            else:
                out[param.name] = Lit(
                    value if isinstance(value, bool) or value.denominator != 1 else int(value)
                )
    return out


def text_of(expr: Expr, context: Context, env: Mapping[str, Value]) -> str:
    """``expr`` with its parameters replaced by their values, for messages."""
    return print_expr(substitute(expr, bindings(context, env)))
