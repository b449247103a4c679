"""Name resolution over the chronicle model: the symbol table, what a Ref denotes, expression types.

Shared by the checker and later stages (the converter to unified-planning), so that every
front end (ANML, HDDL) gives a name the same meaning.

* :class:`SymbolTable` indexes a :class:`Model` (first declaration wins; duplicates are the
  checker's business): the type hierarchy under the implicit root ``object``, objects,
  state variables, tasks, actions and methods.
* :class:`Context` is a place inside a chronicle (or outside any, for untimed values);
  :meth:`Context.resolve` tells what a :class:`Ref` denotes as a :class:`Symbol`.
* :func:`type_of` gives the :data:`ValueType` of an expression, or None when it is unknown.
* :meth:`SymbolTable.groundings` lists the bindings of parameters to values (the one
  grounding over objects, booleans and small integer ranges, for every stage).

Lookup order for a name inside a chronicle: quantified variables (innermost first),
parameters and local variables, named timepoints, then ``start``/``end``/``duration``,
then objects, fluents and constants. ``start(label)``/``end(label)`` name the timepoints
of the subtask ``label``.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Literal, TypeAlias, TypeVar

from toolchain.chronicles.model import (
    BOOL,
    ROOT_TYPE,
    BoolType,
    Chronicle,
    Expr,
    IntType,
    Lit,
    Model,
    ObjectDecl,
    ObjectType,
    Op,
    Param,
    Quant,
    RealType,
    Ref,
    StateVar,
    Subtask,
    TaskDecl,
    TimepointDecl,
    TypeDecl,
    ValueType,
)
from toolchain.chronicles.operators import OPERATORS, Value

SymbolKind: TypeAlias = Literal[
    "param",  # a parameter of the chronicle
    "variable",  # a local variable (V_O beyond the parameters)
    "quantified",  # a variable bound by forall/exists or by a forall effect
    "timepoint",  # start, end, a declared timepoint, start(label), end(label)
    "duration",  # duration = end - start
    "object",  # a problem object
    "fluent",  # a dynamic state variable
    "constant",  # a static state variable
]

Declaration: TypeAlias = Param | ObjectDecl | StateVar | TimepointDecl | Subtask | None

TIME = RealType()
"""The type of timepoints and durations (time is rational)."""

MAX_DOMAIN = 10_000
"""The most values a type may have to be enumerated (quantifiers, forall effects, wildcards)."""

BUILTIN_TIMEPOINTS = ("start", "end")
DURATION = "duration"


class Unenumerable(Exception):
    """Bindings of parameters that cannot be listed: a type without a finite, small set of
    values (``param``), or too many bindings together (``size``)."""

    def __init__(self, param: Param, size: int | None = None) -> None:
        super().__init__(f"cannot enumerate {param.name} of type {param.type}")
        self.param = param
        self.size = size


@dataclass(frozen=True)
class Symbol:
    """What a name denotes. ``decl`` is its declaration (None for ``start``/``end``/``duration``;
    the :class:`Subtask` for ``start(label)``); ``type`` its value type."""

    kind: SymbolKind
    name: str
    type: ValueType | None
    decl: Declaration = None

    @property
    def params(self) -> tuple[Param, ...]:
        """The signature of a fluent or constant (empty for anything else)."""
        return self.decl.params if isinstance(self.decl, StateVar) else ()

    @property
    def is_state_var(self) -> bool:
        return self.kind in ("fluent", "constant")


SubtaskTarget: TypeAlias = TaskDecl | Chronicle
"""What a subtask may name: a task or an action."""


class SymbolTable:
    """The global names of a model. The first declaration of a name wins."""

    def __init__(self, model: Model) -> None:
        domain = model.domain
        self.model = model
        self.types: dict[str, TypeDecl] = _first(domain.types)
        self.fluents: dict[str, StateVar] = _first(domain.fluents)
        self.constants: dict[str, StateVar] = _first(domain.constants)
        self.state_vars: dict[str, StateVar] = {**self.constants, **self.fluents}
        self.tasks: dict[str, TaskDecl] = _first(domain.tasks)
        self.actions: dict[str, Chronicle] = _first(domain.actions)
        self.methods: dict[str, Chronicle] = _first(domain.methods)
        self.objects: dict[str, ObjectDecl] = _first(model.objects)
        self._ancestors: dict[str, tuple[str, ...]] = {}

    # -- types ---------------------------------------------------------------

    def has_type(self, name: str) -> bool:
        return name == ROOT_TYPE or name in self.types

    def parent(self, name: str) -> str | None:
        """The declared parent (``object`` for a top type; None for ``object`` or unknown)."""
        if name == ROOT_TYPE or name not in self.types:
            return None
        return self.types[name].parent or ROOT_TYPE

    def ancestors(self, name: str) -> list[str]:
        """Strict ancestors, nearest first, ending with ``object`` (stops on a cycle)."""
        if name not in self._ancestors:
            out: list[str] = []
            current = self.parent(name)
            while current is not None and current not in out and current != name:
                out.append(current)
                current = self.parent(current)
            self._ancestors[name] = tuple(out)
        return list(self._ancestors[name])

    def is_subtype(self, a: str, b: str) -> bool:
        """``a`` is ``b`` or a descendant of ``b`` (everything is an ``object``)."""
        return a == b or b == ROOT_TYPE or b in self.ancestors(a)

    def subtypes(self, name: str) -> list[str]:
        """``name`` and every declared type below it."""
        below = [t for t in self.types if t != name and self.is_subtype(t, name)]
        return [name, *below]

    def objects_of(self, type_name: str) -> list[ObjectDecl]:
        """The objects of a type, including those of its subtypes, in declaration order."""
        return [o for o in self.objects.values() if self.is_subtype(o.type, type_name)]

    # -- grounding -------------------------------------------------------------

    def values_of(self, vtype: ValueType, limit: int = MAX_DOMAIN) -> list[Value] | None:
        """Every value of a type: its objects (with its subtypes'), both booleans, or the
        integers of a bounded range of at most ``limit``; None when there are more."""
        if isinstance(vtype, ObjectType):
            return [o.name for o in self.objects_of(vtype.name)]
        if isinstance(vtype, BoolType):
            return [False, True]
        if isinstance(vtype, IntType) and vtype.lower is not None and vtype.upper is not None:
            if vtype.upper - vtype.lower + 1 > limit:
                return None
            return [Fraction(i) for i in range(vtype.lower, vtype.upper + 1)]
        return None

    def groundings(
        self, params: Sequence[Param], limit: int | None = None
    ) -> Iterator[dict[str, Value]]:
        """Every binding of ``params`` to values, in order (the last parameter varies
        fastest). Raises :class:`Unenumerable` when a parameter's type has too many values,
        or (with ``limit``) when there are more than ``limit`` bindings."""
        domains: list[list[Value]] = []
        size = 1
        for param in params:
            values = self.values_of(param.type)
            if values is None:
                raise Unenumerable(param)
            size *= max(len(values), 1)
            if limit is not None and size > limit:
                raise Unenumerable(param, size)
            domains.append(values)
        names = [p.name for p in params]
        return (dict(zip(names, combo, strict=True)) for combo in itertools.product(*domains))

    def assignable(self, actual: ValueType, expected: ValueType) -> bool:
        """May a value of type ``actual`` be used where ``expected`` is required?

        Objects follow the hierarchy; integers fit integers and reals; bounded numbers
        must overlap the expected range (a literal must lie in it); booleans fit booleans.
        """
        if isinstance(expected, ObjectType):
            return isinstance(actual, ObjectType) and self.is_subtype(actual.name, expected.name)
        if isinstance(expected, BoolType):
            return isinstance(actual, BoolType)
        if isinstance(expected, IntType) and not isinstance(actual, IntType):
            return False
        if not isinstance(actual, IntType | RealType):
            return False
        assert isinstance(expected, IntType | RealType)
        return _overlap(actual, expected)

    # -- state variables, tasks ------------------------------------------------

    def state_var(self, name: str) -> StateVar | None:
        return self.state_vars.get(name)

    def is_constant(self, name: str) -> bool:
        var = self.state_vars.get(name)
        return var is not None and self.constants.get(name) is var

    def callable(self, name: str) -> SubtaskTarget | None:
        """What a subtask named ``name`` achieves: a task, else an action."""
        return self.tasks.get(name) or self.actions.get(name)

    def global_symbol(self, name: str) -> Symbol | None:
        """An object, fluent or constant by that name."""
        if name in self.objects:
            decl = self.objects[name]
            return Symbol("object", name, ObjectType(decl.type), decl)
        var = self.state_vars.get(name)
        if var is not None:
            kind: SymbolKind = "constant" if self.is_constant(name) else "fluent"
            return Symbol(kind, name, var.type, var)
        return None

    def context(self, chronicle: Chronicle | None = None) -> Context:
        return Context(self, chronicle)


@dataclass(frozen=True)
class Context:
    """A place where names are resolved: a chronicle and the quantified variables in scope."""

    table: SymbolTable
    chronicle: Chronicle | None = None
    quantified: tuple[Param, ...] = ()
    _locals: dict[str, Symbol] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self._locals:
            return
        chron = self.chronicle
        if chron is None:
            return
        local: dict[str, Symbol] = {}
        for tp in reversed(chron.timepoints):
            local[tp.name] = Symbol("timepoint", tp.name, TIME, tp)
        for var in reversed(chron.variables):
            local[var.name] = Symbol("variable", var.name, var.type, var)
        for param in reversed(chron.params):
            local[param.name] = Symbol("param", param.name, param.type, param)
        self._locals.update(local)

    def bind(self, params: Sequence[Param]) -> Context:
        """This context with ``params`` quantified (they shadow everything else)."""
        return Context(self.table, self.chronicle, (*self.quantified, *params), self._locals)

    def label(self, name: str) -> Subtask | None:
        """The subtask labelled ``name`` in this chronicle."""
        if self.chronicle is None:
            return None
        return next((s for s in self.chronicle.subtasks if s.label == name), None)

    @property
    def labels(self) -> list[str]:
        if self.chronicle is None:
            return []
        return [s.label for s in self.chronicle.subtasks if s.label is not None]

    def local(self, name: str) -> Symbol | None:
        """A quantified variable, parameter, local variable or named timepoint."""
        for param in reversed(self.quantified):
            if param.name == name:
                return Symbol("quantified", name, param.type, param)
        return self._locals.get(name)

    def resolve(self, ref: Ref) -> Symbol | None:
        """What ``ref`` denotes here, by its name (and, for ``start``/``end``, its argument).

        Arity and argument types are not checked: a fluent applied to the wrong number of
        arguments still resolves to the fluent. None when the name is unknown.
        """
        name = ref.name
        if ref.args and name in BUILTIN_TIMEPOINTS and self.chronicle is not None:
            label = _label_of(ref)
            if label is not None and self.label(label) is not None:
                return Symbol("timepoint", f"{name}({label})", TIME, self.label(label))
            if name not in self.table.state_vars:
                return None
        if not ref.args:
            found = self.local(name)
            if found is not None:
                return found
            if self.chronicle is not None:
                if name in BUILTIN_TIMEPOINTS:
                    return Symbol("timepoint", name, TIME)
                if name == DURATION:
                    return Symbol("duration", name, TIME)
        return self.table.global_symbol(name)

    def visible_names(self, *, applied: bool = False) -> list[str]:
        """Candidates for a did-you-mean: state variables if ``applied``, else every name."""
        if applied:
            return list(self.table.state_vars)
        names: list[str] = [p.name for p in self.quantified]
        names += list(self._locals)
        if self.chronicle is not None:
            names += [*BUILTIN_TIMEPOINTS, DURATION]
        names += list(self.table.objects)
        names += list(self.table.state_vars)
        return list(dict.fromkeys(names))


def _label_of(ref: Ref) -> str | None:
    """``s1`` in ``end(s1)``, when the argument is a bare name."""
    if len(ref.args) == 1:
        arg = ref.args[0]
        if isinstance(arg, Ref) and not arg.args:
            return arg.name
    return None


def type_of(expr: Expr, context: Context) -> ValueType | None:
    """The value type of ``expr`` here, or None when unknown (an unknown name, a wildcard,
    an ill-typed operand). Literals get a one-point range (``5`` is ``integer[5, 5]``)."""
    if isinstance(expr, Lit):
        if expr.kind == "bool":
            return BOOL
        if expr.kind == "int":
            value = int(expr.value)
            return IntType(value, value)
        return RealType(Fraction(expr.value), Fraction(expr.value))
    if isinstance(expr, Ref):
        symbol = context.resolve(expr)
        return None if symbol is None else symbol.type
    if isinstance(expr, Quant):
        return BOOL
    if isinstance(expr, Op):
        if OPERATORS[expr.op].result == "boolean":
            return BOOL
        return arith_type(expr, [type_of(a, context) for a in expr.args])
    return None  # a Wildcard


def arith_type(expr: Op, operands: Sequence[ValueType | None]) -> ValueType | None:
    """The type of an arithmetic operation given its operands' types (None if one is not a
    number). Integer ``+``, ``-`` and ``neg`` keep track of bounds; ``/`` gives a real."""
    if any(not isinstance(t, IntType | RealType) for t in operands):
        return None
    numbers = [t for t in operands if isinstance(t, IntType | RealType)]
    integral = all(isinstance(t, IntType) for t in numbers) and expr.op != "/"
    lo: int | None
    hi: int | None
    if integral and expr.op in ("+", "-", "neg"):
        ints = [t for t in numbers if isinstance(t, IntType)]
        if expr.op == "neg":
            lo = None if ints[0].upper is None else -ints[0].upper
            hi = None if ints[0].lower is None else -ints[0].lower
        elif expr.op == "+":
            lo = _add(ints[0].lower, ints[1].lower)
            hi = _add(ints[0].upper, ints[1].upper)
        else:
            lo = _add(ints[0].lower, _negate(ints[1].upper))
            hi = _add(ints[0].upper, _negate(ints[1].lower))
        return IntType(lo, hi)
    return IntType() if integral else RealType()


def _add(a: int | None, b: int | None) -> int | None:
    return None if a is None or b is None else a + b


def _negate(a: int | None) -> int | None:
    return None if a is None else -a


def _overlap(actual: IntType | RealType, expected: IntType | RealType) -> bool:
    """Do the two ranges intersect (an unknown bound is unbounded)?"""
    if expected.upper is not None and actual.lower is not None and actual.lower > expected.upper:
        return False
    return not (
        expected.lower is not None and actual.upper is not None and actual.upper < expected.lower
    )


_Named = TypeVar("_Named", TypeDecl, StateVar, TaskDecl, Chronicle, ObjectDecl)


def _first(decls: Sequence[_Named]) -> dict[str, _Named]:
    out: dict[str, _Named] = {}
    for decl in decls:
        out.setdefault(decl.name, decl)
    return out
