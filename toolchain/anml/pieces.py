"""What the ANML builder makes before a model exists: statements not yet given their
chronicle (pieces), and how pieces are sorted into chronicles and files into a model."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace
from typing import Any, Protocol

from toolchain.chronicles.model import (
    Assignment,
    Chronicle,
    Condition,
    Constraint,
    Domain,
    Effect,
    EffectOp,
    Expr,
    Model,
    ObjectDecl,
    Op,
    Param,
    Problem,
    Ref,
    Span,
    StateVar,
    Subtask,
    TaskDecl,
    TimepointDecl,
    TypeDecl,
)


class Report(Protocol):
    """Where a problem goes."""

    def __call__(self, span: Span | None, message: str, hint: str | None = None) -> None: ...


@dataclass(frozen=True)
class Name:
    text: str
    span: Span


@dataclass(frozen=True)
class Params:
    params: tuple[Param, ...]


@dataclass(frozen=True)
class Untyped:
    name: Name


@dataclass(frozen=True)
class EffectRaw:
    """``target op value`` before we know its interval."""

    target: Ref
    op: EffectOp
    value: Expr
    forall: tuple[Param, ...] = ()
    span: Span | None = None


@dataclass(frozen=True)
class QuantEffects:
    """``forall (...) { x := v; }``: effects under quantified variables."""

    effects: tuple[EffectRaw, ...]
    span: Span | None = None


@dataclass(frozen=True)
class Untimed:
    """A statement without an interval: a constraint, or an untimed assignment."""

    item: Expr | EffectRaw | QuantEffects
    span: Span | None = None


@dataclass(frozen=True)
class TypeStmt:
    decl: TypeDecl
    links: tuple[tuple[Name, Name], ...]  # chained `A < B < C`: (B, C)


@dataclass(frozen=True)
class Header:
    kind: str  # "fluent" | "constant"
    var: StateVar


@dataclass(frozen=True)
class Objects:
    objects: tuple[ObjectDecl, ...]
    in_domain: bool = False  # declared in a file that declares actions, tasks or methods


Piece = Condition | Effect | Constraint | Subtask | TimepointDecl | Param | Untimed

EFFECT_OPS: dict[str, EffectOp] = {
    ":=": ":=",
    ":+=": ":+=",
    ":increase": ":+=",
    ":-=": ":-=",
    ":decrease": ":-=",
}


def is_effect_like(item: object) -> bool:
    return isinstance(item, EffectRaw | QuantEffects)


# ------------------------------------------------------------------ sorting


def sort_pieces(pieces: Iterable[Piece], error: Report, *, top_level: bool) -> dict[str, Any]:
    """Distribute statements into V, X, C, E, S (and untimed values at top level)."""
    out: dict[str, list[Any]] = {
        "variables": [],
        "timepoints": [],
        "constraints": [],
        "conditions": [],
        "effects": [],
        "subtasks": [],
    }
    values: list[Assignment] = []
    for piece in pieces:
        if isinstance(piece, Param):
            out["variables"].append(piece)
        elif isinstance(piece, TimepointDecl):
            out["timepoints"].append(piece)
        elif isinstance(piece, Constraint):
            out["constraints"].append(piece)
        elif isinstance(piece, Condition):
            out["conditions"].append(piece)
        elif isinstance(piece, Effect):
            out["effects"].append(piece)
        elif isinstance(piece, Subtask):
            out["subtasks"].append(piece)
        elif isinstance(piece.item, EffectRaw):
            raw = piece.item
            if raw.target == Ref("duration") and raw.op == ":=" and not top_level:
                expr = Op("==", (raw.target, raw.value), raw.span)
                out["constraints"].append(Constraint(expr, piece.span))
            elif top_level and raw.op == ":=":
                values.append(Assignment(raw.target, raw.value, piece.span))
            else:
                _untimed_effect(piece.span, error)
        elif isinstance(piece.item, QuantEffects):
            _untimed_effect(piece.span, error)
        else:
            out["constraints"].append(Constraint(piece.item, piece.span))
    result: dict[str, Any] = {key: tuple(value) for key, value in out.items()}
    if top_level:
        result["values"] = tuple(values)
    return result


def _untimed_effect(span: Span | None, error: Report) -> None:
    error(
        span,
        "an effect needs a time",
        "put the interval first, e.g. '[end] loc(a) := t;' or '[start, end] ...'",
    )


def assemble(items: Iterable[Any], error: Report) -> Model:
    """Group a sequence of parsed items (from one or several files) into a model."""
    types: dict[str, TypeDecl] = {}
    links: list[tuple[Name, Name]] = []
    constants: list[StateVar] = []
    fluents: list[StateVar] = []
    tasks: list[TaskDecl] = []
    actions: list[Chronicle] = []
    methods: list[Chronicle] = []
    objects: list[ObjectDecl] = []
    domain_objects: list[ObjectDecl] = []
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
        elif isinstance(item, Header):
            (fluents if item.kind == "fluent" else constants).append(item.var)
        elif isinstance(item, Objects):
            (domain_objects if item.in_domain else objects).extend(item.objects)
        elif isinstance(item, TaskDecl):
            tasks.append(item)
        elif isinstance(item, Chronicle):
            (actions if item.kind == "action" else methods).append(item)
        else:
            pieces.extend(item)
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
    init = Chronicle(kind="initial", name="initial", **fields)
    domain = Domain(
        tuple(types.values()),
        tuple(constants),
        tuple(fluents),
        tuple(tasks),
        tuple(actions),
        tuple(methods),
        tuple(domain_objects),
    )
    return Model(domain, Problem(tuple(objects), values, init))
