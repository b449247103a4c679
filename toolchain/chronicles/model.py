"""The chronicle model of the paper's Background section, as frozen dataclasses.

Nothing here knows about a file language: the ANML and HDDL front ends both build
these objects, and every later stage (check, convert, write, dump) reads them.

Conventions
-----------
* Every element keeps the place it came from in ``span`` (a
  :class:`toolchain.diagnostics.Span`, also reachable as ``model.Span`` for the front
  ends); spans never take part in equality or hashing, so two models that differ only in
  layout are equal.
* Names inside expressions stay unresolved :class:`Ref` nodes (``loc(a)``, ``a``,
  ``start``, ``end(s1)``): what a name denotes (parameter, object, fluent, constant,
  timepoint) is decided by :mod:`toolchain.chronicles.scope`, the same way for every
  front end.
* Chronicle contents are tuples in source order; the writer keeps that order.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Literal, TypeAlias

from toolchain.chronicles.operators import OpName
from toolchain.diagnostics import Diagnostic, Span


def _span() -> Span | None:
    return field(default=None, compare=False, hash=False, repr=False)


# --------------------------------------------------------------------------- types


@dataclass(frozen=True)
class BoolType:
    span: Span | None = _span()

    def __str__(self) -> str:
        return "boolean"


@dataclass(frozen=True)
class IntType:
    """An integer, optionally bounded (``integer[0, 300]``)."""

    lower: int | None = None
    upper: int | None = None
    span: Span | None = _span()

    def __str__(self) -> str:
        if self.lower is None and self.upper is None:
            return "integer"
        lo = "-infinity" if self.lower is None else str(self.lower)
        hi = "infinity" if self.upper is None else str(self.upper)
        return f"integer[{lo}, {hi}]"


@dataclass(frozen=True)
class RealType:
    """A rational number (ANML's ``float`` or ``rational``), optionally bounded."""

    lower: Fraction | None = None
    upper: Fraction | None = None
    span: Span | None = _span()

    def __str__(self) -> str:
        if self.lower is None and self.upper is None:
            return "float"
        return f"float[{_num(self.lower)}, {_num(self.upper)}]"


@dataclass(frozen=True)
class ObjectType:
    """A user type (or the implicit root ``object``)."""

    name: str
    span: Span | None = _span()

    def __str__(self) -> str:
        return self.name


ValueType: TypeAlias = BoolType | IntType | RealType | ObjectType
BOOL = BoolType()
ROOT_TYPE = "object"


def _num(value: Fraction | int | None) -> str:
    if value is None:
        return "infinity"
    if isinstance(value, Fraction) and value.denominator != 1:
        return str(float(value))
    return str(int(value))


@dataclass(frozen=True)
class TypeDecl:
    """``type Robot < Vehicle;``: ``parent`` is None for a child of the root ``object``."""

    name: str
    parent: str | None = None
    span: Span | None = _span()


@dataclass(frozen=True)
class Param:
    """A typed variable: a parameter, a local variable or a quantified variable."""

    name: str
    type: ValueType
    span: Span | None = _span()


@dataclass(frozen=True)
class StateVar:
    """A fluent (dynamic) or a constant (static) function with a typed signature.

    ``default`` is the value every grounding takes unless told otherwise
    (``fluent boolean x := false;``).
    """

    name: str
    params: tuple[Param, ...]
    type: ValueType
    default: Expr | None = None
    span: Span | None = _span()


@dataclass(frozen=True)
class TaskDecl:
    """``task goto(Vehicle v, Location t);``"""

    name: str
    params: tuple[Param, ...]
    span: Span | None = _span()


@dataclass(frozen=True)
class ObjectDecl:
    """``instance Location L1;``"""

    name: str
    type: str
    span: Span | None = _span()


# --------------------------------------------------------------------- expressions


LitValue: TypeAlias = bool | int | Fraction


@dataclass(frozen=True)
class Lit:
    """A literal. ``kind`` keeps ``true`` apart from ``1`` and ``1`` from ``1.0``."""

    value: LitValue
    span: Span | None = _span()
    kind: str = field(init=False, default="")

    def __post_init__(self) -> None:
        if isinstance(self.value, bool):
            kind = "bool"
        elif isinstance(self.value, int):
            kind = "int"
        elif isinstance(self.value, Fraction):
            kind = "real"
        else:  # pragma: no cover - guarded by the type checker
            raise TypeError(f"not a literal value: {self.value!r}")
        object.__setattr__(self, "kind", kind)


@dataclass(frozen=True)
class Ref:
    """A name, applied to arguments or not: ``loc(a)``, ``a``, ``start``, ``end(s1)``."""

    name: str
    args: tuple[Expr, ...] = ()
    span: Span | None = _span()


@dataclass(frozen=True)
class Wildcard:
    """``*`` in the arguments of a value assignment: every object of the parameter's type."""

    span: Span | None = _span()


@dataclass(frozen=True)
class Op:
    """An operator applied to operands; ``neg`` is unary minus."""

    op: OpName
    args: tuple[Expr, ...]
    span: Span | None = _span()


@dataclass(frozen=True)
class Quant:
    """``forall (Location l) { e1; e2; }``: the body is a conjunction (a disjunction for exists)."""

    quantifier: Literal["forall", "exists"]
    params: tuple[Param, ...]
    body: tuple[Expr, ...]
    span: Span | None = _span()


Expr: TypeAlias = Lit | Ref | Wildcard | Op | Quant


# ------------------------------------------------------------ chronicle statements


@dataclass(frozen=True)
class Interval:
    """``[s, e]``: two timepoint expressions; ``(`` / ``)`` make a bound open."""

    start: Expr
    end: Expr
    left_open: bool = False
    right_open: bool = False
    span: Span | None = _span()

    @property
    def is_point(self) -> bool:
        return self.start == self.end and not self.left_open and not self.right_open


START: Ref = Ref("start")
END: Ref = Ref("end")
ALL = Interval(START, END)


def at(point: Expr) -> Interval:
    return Interval(point, point)


@dataclass(frozen=True)
class Condition:
    """``[s, e] expr``: ``expr`` holds over the whole interval."""

    interval: Interval
    expr: Expr
    span: Span | None = _span()


EffectOp: TypeAlias = Literal[":=", ":+=", ":-="]


@dataclass(frozen=True)
class Effect:
    """``[s, e] sv(args) := v``: undetermined in ``]s, e[``, ``v`` from ``e`` on.

    ``:+=`` and ``:-=`` increase and decrease. ``forall`` binds variables over which
    the effect is repeated; ``when`` holds conditions that make it conditional.
    """

    interval: Interval
    target: Ref
    op: EffectOp
    value: Expr
    forall: tuple[Param, ...] = ()
    when: tuple[Condition, ...] = ()
    span: Span | None = _span()


@dataclass(frozen=True)
class Constraint:
    """A constraint without a time: ``f != t``, ``duration == dur(a, f, t)``,
    ``end(s1) < start(s2)``."""

    expr: Expr
    span: Span | None = _span()


@dataclass(frozen=True)
class Subtask:
    """``s1 : goto(a, t);``: its timepoints are ``start(s1)`` and ``end(s1)``."""

    label: str | None
    task: str
    args: tuple[Expr, ...]
    span: Span | None = _span()


@dataclass(frozen=True)
class TimepointDecl:
    """``timepoint mid;``: a named timepoint of V_T besides ``start`` and ``end``."""

    name: str
    span: Span | None = _span()


ChronicleKind: TypeAlias = Literal["action", "method", "initial"]


@dataclass(frozen=True)
class Chronicle:
    """The paper's (V, T, X, C, E, S).

    * V: ``params`` and ``variables`` (V_O), ``start``, ``end`` and ``timepoints`` (V_T);
    * T: ``task`` for a method; an action achieves the task named after itself; the
      initial chronicle achieves none;
    * X: ``constraints``; C: ``conditions``; E: ``effects``; S: ``subtasks``.
    """

    kind: ChronicleKind
    name: str
    params: tuple[Param, ...] = ()
    task: Ref | None = None
    variables: tuple[Param, ...] = ()
    timepoints: tuple[TimepointDecl, ...] = ()
    constraints: tuple[Constraint, ...] = ()
    conditions: tuple[Condition, ...] = ()
    effects: tuple[Effect, ...] = ()
    subtasks: tuple[Subtask, ...] = ()
    span: Span | None = _span()

    @property
    def achieved_task(self) -> Ref | None:
        """T: the task this chronicle achieves (an action achieves itself)."""
        if self.kind == "action":
            return Ref(self.name, tuple(Ref(p.name) for p in self.params))
        return self.task


@dataclass(frozen=True)
class Assignment:
    """A value given without a time, in a problem: ``path(L1, L2) := true;``."""

    target: Ref
    value: Expr
    span: Span | None = _span()


@dataclass(frozen=True)
class Domain:
    """Types, state variables, tasks and chronicles; ``objects`` are the domain's own
    objects (HDDL's ``:constants``; ``instance`` declarations in a domain file)."""

    types: tuple[TypeDecl, ...] = ()
    constants: tuple[StateVar, ...] = ()
    fluents: tuple[StateVar, ...] = ()
    tasks: tuple[TaskDecl, ...] = ()
    actions: tuple[Chronicle, ...] = ()
    methods: tuple[Chronicle, ...] = ()
    objects: tuple[ObjectDecl, ...] = ()

    def type(self, name: str) -> TypeDecl | None:
        return next((t for t in self.types if t.name == name), None)

    def state_var(self, name: str) -> StateVar | None:
        return next((f for f in (*self.fluents, *self.constants) if f.name == name), None)

    def task(self, name: str) -> TaskDecl | None:
        return next((t for t in self.tasks if t.name == name), None)

    def action(self, name: str) -> Chronicle | None:
        return next((a for a in self.actions if a.name == name), None)


def _initial() -> Chronicle:
    return Chronicle(kind="initial", name="initial")


@dataclass(frozen=True)
class Problem:
    """Objects, untimed values (of constants) and the initial chronicle.

    The initial chronicle holds the initial effects (``[start] loc(H) := L1;``), the
    goal conditions (``[end] loc(H) == L8;``) and the goal subtasks with their orderings.
    """

    objects: tuple[ObjectDecl, ...] = ()
    values: tuple[Assignment, ...] = ()
    init: Chronicle = field(default_factory=_initial)

    @property
    def is_empty(self) -> bool:
        return self == Problem()


DEFINE = "define"
"""The table of :attr:`Model.spellings` that holds no model names but the names of the
domain and of the problem, under the keys ``domain`` and ``problem`` (HDDL's
``(define (domain transport) ...)``)."""


@dataclass(frozen=True)
class Model:
    """What a set of files read together holds: a domain and (maybe empty) problem."""

    domain: Domain = field(default_factory=Domain)
    problem: Problem = field(default_factory=Problem)
    spellings: Mapping[str, Mapping[str, str]] = field(
        default_factory=dict, compare=False, hash=False, repr=False
    )
    """How the source spelled the names a front end had to change, per kind of name:
    model name → name in the file (HDDL's ``pick-up`` is ``pick_up`` here); the table
    :data:`DEFINE` holds the names of the domain and the problem instead. Like a span, it
    never takes part in equality; an ANML file keeps it in ``// @hddl`` comment lines
    (``toolchain/anml/spellings.py``)."""
    warnings: tuple[Diagnostic, ...] = field(default=(), compare=False, hash=False, repr=False)
    """What a front end accepted but the user should know (an IPC file's redundant type
    parent, a narrowed variable...): positioned warnings, never part of equality."""
    inexact: str | None = field(default=None, compare=False, hash=False, repr=False)
    """Why a plan of the source may have no counterpart here (FAPE's dialect, read into a
    stricter encoding): then "no plan" from the planner is no proof that none exists."""

    @property
    def objects(self) -> tuple[ObjectDecl, ...]:
        """Every object: the domain's, then the problem's."""
        return (*self.domain.objects, *self.problem.objects)
