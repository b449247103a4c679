"""What the ANML builder makes before a model exists: statements not yet given their
chronicle (pieces), and how pieces are sorted into chronicles and files into a model."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace
from typing import Any, Protocol

from toolchain.chronicles import model as m


class Report(Protocol):
    """Where a problem goes."""

    def __call__(self, span: m.Span | None, message: str, hint: str | None = None) -> None: ...


@dataclass(frozen=True)
class Name:
    text: str
    span: m.Span


@dataclass(frozen=True)
class Params:
    params: tuple[m.Param, ...]


@dataclass(frozen=True)
class Untyped:
    name: Name


@dataclass(frozen=True)
class EffectRaw:
    """``target op value`` before we know its interval."""

    target: m.Ref
    op: m.EffectOp
    value: m.Expr
    forall: tuple[m.Param, ...] = ()
    span: m.Span | None = None


@dataclass(frozen=True)
class QuantEffects:
    """``forall (...) { x := v; }``: effects under quantified variables."""

    effects: tuple[EffectRaw, ...]
    span: m.Span | None = None


@dataclass(frozen=True)
class Untimed:
    """A statement without an interval: a constraint, or an untimed assignment."""

    item: m.Expr | EffectRaw | QuantEffects
    span: m.Span | None = None


@dataclass(frozen=True)
class Field:
    """FAPE's ``type T with { variable U f; }``: a state variable of each ``T`` (``x.f``);
    ``var`` has the field's own parameters only (the object comes first once named)."""

    kind: str  # "fluent" | "constant"
    var: m.StateVar


@dataclass(frozen=True)
class TypeStmt:
    decl: m.TypeDecl
    links: tuple[tuple[Name, Name], ...]  # chained `A < B < C`: (B, C)
    fields: tuple[Field, ...] = ()


# ------------------------------------------------------------- FAPE's dialect


@dataclass(frozen=True)
class Transition:
    """FAPE's ``f == a :-> b``: ``f`` is ``a`` where the interval starts, ``b`` at its end."""

    target: m.Ref
    before: m.Expr
    after: m.Expr
    span: m.Span | None = None


@dataclass(frozen=True)
class Contained:
    """A FAPE subtask: ``[I] contains s : t(x);`` (inside ``I``), ``[I] t(x);`` (exactly
    over ``I``: ``exact``), or ``t(x);`` without a time (``interval`` None)."""

    label: str | None
    task: m.Ref
    interval: m.Interval | None
    exact: bool
    span: m.Span | None = None


@dataclass(frozen=True)
class Motivated:
    """FAPE's ``motivated;``: the action only comes from a decomposition."""

    span: m.Span | None = None


@dataclass(frozen=True)
class Decomposition:
    """FAPE's ``:decomposition { ... };``: one way to carry out an abstract action."""

    pieces: tuple[Any, ...]
    span: m.Span | None = None


@dataclass(frozen=True)
class FapeAction:
    """An action with FAPE's hierarchy in it: ``chronicle`` holds the body outside the
    decompositions, ``contained`` its subtasks; :mod:`.fape` makes tasks and methods."""

    chronicle: m.Chronicle
    motivated: bool
    contained: tuple[Contained, ...]
    decompositions: tuple[tuple[m.Chronicle, tuple[Contained, ...], m.Span | None], ...]


@dataclass(frozen=True)
class Header:
    kind: str  # "fluent" | "constant"
    var: m.StateVar


@dataclass(frozen=True)
class Objects:
    objects: tuple[m.ObjectDecl, ...]
    in_domain: bool = False  # declared in a file that declares actions, tasks or methods


Piece = (
    m.Condition
    | m.Effect
    | m.Constraint
    | m.Subtask
    | m.TimepointDecl
    | m.Param
    | Untimed
    | Contained
    | Motivated
    | Decomposition
)

EFFECT_OPS: dict[str, m.EffectOp] = {
    ":=": ":=",
    ":+=": ":+=",
    ":increase": ":+=",
    ":-=": ":-=",
    ":decrease": ":-=",
}


DOT = "."
"""FAPE's ``x.f`` is read as ``Ref(".f", (x,))`` until :mod:`.fape` names its state variable."""


def is_effect_like(item: object) -> bool:
    return isinstance(item, EffectRaw | QuantEffects | Transition)


# ------------------------------------------------------------------ sorting


_FIELD: dict[type, str] = {
    m.Param: "variables",
    m.TimepointDecl: "timepoints",
    m.Constraint: "constraints",
    m.Condition: "conditions",
    m.Effect: "effects",
    m.Subtask: "subtasks",
}
"""The chronicle field (V, X, C, E, S) each kind of statement goes to."""


def sort_pieces(pieces: Iterable[Piece], error: Report, *, top_level: bool) -> dict[str, Any]:
    """Distribute statements into V, X, C, E, S (and untimed values at top level)."""
    out: dict[str, list[Any]] = {name: [] for name in _FIELD.values()}
    values: list[m.Assignment] = []
    for piece in pieces:
        if not isinstance(piece, Untimed):
            out[_FIELD[type(piece)]].append(piece)
        elif isinstance(piece.item, EffectRaw):
            raw = piece.item
            if raw.target == m.Ref("duration") and raw.op == ":=" and not top_level:
                expr = m.Op("==", (raw.target, raw.value), raw.span)
                out["constraints"].append(m.Constraint(expr, piece.span))
            elif top_level and raw.op == ":=":
                values.append(m.Assignment(raw.target, raw.value, piece.span))
            else:
                _untimed_effect(piece.span, error)
        elif isinstance(piece.item, QuantEffects | Transition):
            _untimed_effect(piece.span, error)
        else:
            out["constraints"].append(m.Constraint(piece.item, piece.span))
    result: dict[str, Any] = {key: tuple(value) for key, value in out.items()}
    if top_level:
        result["values"] = tuple(values)
    return result


def _untimed_effect(span: m.Span | None, error: Report) -> None:
    error(
        span,
        "an effect needs a time",
        "put the interval first, e.g. '[end] loc(a) := t;' or '[start, end] ...'",
    )


@dataclass(frozen=True)
class FapeParts:
    """What FAPE's dialect adds to a model, for :mod:`.fape` to lower."""

    actions: tuple[FapeAction, ...] = ()
    contained: tuple[Contained, ...] = ()  # the problem's subtasks
    fields: tuple[tuple[str, Field], ...] = ()  # (type, field)

    @property
    def hierarchical(self) -> bool:
        return bool(self.actions or self.contained)


def assemble(items: Iterable[Any], error: Report) -> tuple[m.Model, FapeParts]:
    """Group a sequence of parsed items (from one or several files) into a model, and
    what FAPE's dialect adds to it."""
    fape_actions: list[FapeAction] = []
    contained: list[Contained] = []
    type_fields: list[tuple[str, Field]] = []
    types: dict[str, m.TypeDecl] = {}
    links: list[tuple[Name, Name]] = []
    constants: list[m.StateVar] = []
    fluents: list[m.StateVar] = []
    tasks: list[m.TaskDecl] = []
    actions: list[m.Chronicle] = []
    methods: list[m.Chronicle] = []
    objects: list[m.ObjectDecl] = []
    domain_objects: list[m.ObjectDecl] = []
    pieces: list[Piece] = []
    for item in items:
        if isinstance(item, TypeStmt):
            decl = item.decl
            if decl.name in types:
                first = types[decl.name]
                error(
                    decl.span,
                    f"duplicate declaration of type '{decl.name}'"
                    + (f" (first declared at {first.span})" if first.span else ""),
                )
            else:
                types[decl.name] = decl
            links.extend(item.links)
            type_fields.extend((decl.name, f) for f in item.fields)
        elif isinstance(item, Header):
            (fluents if item.kind == "fluent" else constants).append(item.var)
        elif isinstance(item, Objects):
            (domain_objects if item.in_domain else objects).extend(item.objects)
        elif isinstance(item, m.TaskDecl):
            tasks.append(item)
        elif isinstance(item, m.Chronicle):
            (actions if item.kind == "action" else methods).append(item)
        elif isinstance(item, FapeAction):
            fape_actions.append(item)
        else:
            for piece in item:
                if isinstance(piece, Contained):
                    contained.append(piece)
                elif isinstance(piece, Motivated | Decomposition):
                    error(piece.span, "'motivated' and ':decomposition' belong in an action")
                else:
                    pieces.append(piece)
    for child, parent in links:
        linked = types.get(child.text)
        parent_name = None if parent.text == "object" else parent.text
        if linked is None:
            error(
                child.span,
                f"unknown type '{child.text}'",
                f"declare it: 'type {child.text} < {parent.text};'",
            )
        elif linked.parent is None:
            types[child.text] = replace(linked, parent=parent_name)
        elif linked.parent != parent_name:
            error(
                parent.span,
                f"type '{child.text}' already has parent '{linked.parent}', not '{parent.text}'",
                "a type has a single parent",
            )
    fields = sort_pieces(pieces, error, top_level=True)
    values = fields.pop("values")
    init = m.Chronicle(kind="initial", name="initial", **fields)
    domain = m.Domain(
        tuple(types.values()),
        tuple(constants),
        tuple(fluents),
        tuple(tasks),
        tuple(actions),
        tuple(methods),
        tuple(domain_objects),
    )
    parts = FapeParts(tuple(fape_actions), tuple(contained), tuple(type_fields))
    return m.Model(domain, m.Problem(tuple(objects), values, init)), parts
