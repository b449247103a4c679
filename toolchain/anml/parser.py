"""The ANML-with-hierarchy reader: text to chronicles, with positioned syntax diagnostics."""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from fractions import Fraction
from functools import cache
from pathlib import Path
from typing import Any, cast

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import (
    UnexpectedCharacters,
    UnexpectedEOF,
    UnexpectedInput,
    UnexpectedToken,
    VisitError,
)
from lark.lexer import PatternStr
from lark.tree import Meta, Tree

from toolchain.chronicles.model import (
    END,
    START,
    Assignment,
    BoolType,
    Chronicle,
    Condition,
    Constraint,
    Domain,
    Effect,
    EffectOp,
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
    Problem,
    Quant,
    RealType,
    Ref,
    Span,
    StateVar,
    Subtask,
    TaskDecl,
    TimepointDecl,
    TypeDecl,
    ValueType,
    Wildcard,
)
from toolchain.diagnostics import (
    Diagnostic,
    HanmlError,
    expected_words,
    offset_position,
    read_source,
)

GRAMMAR = Path(__file__).with_name("anml.lark")


@cache
def _parser() -> Lark:
    """The LALR parser, built once per process."""
    return Lark(
        GRAMMAR.read_text(encoding="utf-8"),
        parser="lalr",
        propagate_positions=True,
        maybe_placeholders=True,
        cache=True,  # the parse tables, pickled in the temp dir (keyed by grammar and options)
    )


# ------------------------------------------------------------ intermediate pieces


@dataclass(frozen=True)
class _Name:
    text: str
    span: Span


@dataclass(frozen=True)
class _Params:
    params: tuple[Param, ...]


@dataclass(frozen=True)
class _Untyped:
    name: _Name


@dataclass(frozen=True)
class _EffectRaw:
    """``target op value`` before we know its interval."""

    target: Ref
    op: EffectOp
    value: Expr
    forall: tuple[Param, ...] = ()
    span: Span | None = None


@dataclass(frozen=True)
class _QuantEffects:
    """``forall (...) { x := v; }``: effects under quantified variables."""

    effects: tuple[_EffectRaw, ...]
    span: Span | None = None


@dataclass(frozen=True)
class _Untimed:
    """A statement without an interval: a constraint, or an untimed assignment."""

    item: Expr | _EffectRaw | _QuantEffects
    span: Span | None = None


@dataclass(frozen=True)
class _TypeStmt:
    decl: TypeDecl
    links: tuple[tuple[_Name, _Name], ...]  # chained `A < B < C`: (B, C)


@dataclass(frozen=True)
class _Header:
    kind: str  # "fluent" | "constant"
    var: StateVar


@dataclass(frozen=True)
class _Objects:
    objects: tuple[ObjectDecl, ...]
    in_domain: bool = False  # declared in a file that declares actions, tasks or methods


Piece = Condition | Effect | Constraint | Subtask | TimepointDecl | Param | _Untimed

_EFFECT_OPS: dict[str, EffectOp] = {
    ":=": ":=",
    ":+=": ":+=",
    ":increase": ":+=",
    ":-=": ":-=",
    ":decrease": ":-=",
}


def _is_effect_like(item: object) -> bool:
    return isinstance(item, _EffectRaw | _QuantEffects)


class _Builder(Transformer[Token, Model]):
    """Shapes lark's tree into the chronicle model; collects what it cannot accept."""

    def __init__(self, filename: str) -> None:
        super().__init__()
        self.filename = filename
        self.diagnostics: list[Diagnostic] = []

    # -- positions -----------------------------------------------------------

    def _span(self, meta: Meta | Token) -> Span | None:
        if isinstance(meta, Token):
            if meta.line is None:
                return None
            return Span(
                self.filename,
                meta.line,
                meta.column or 1,
                meta.end_line or meta.line,
                meta.end_column or (meta.column or 1),
            )
        if getattr(meta, "empty", True):
            return None
        return Span(self.filename, meta.line, meta.column, meta.end_line, meta.end_column)

    def _error(self, span: Span | None, message: str, hint: str | None = None) -> None:
        self.diagnostics.append(Diagnostic(span, message, hint))

    def _expr(self, item: object, span: Span | None) -> Expr:
        """An expression operand; effects cannot be operands."""
        if _is_effect_like(item):
            self._error(
                getattr(item, "span", None) or span,
                "an assignment cannot be part of an expression",
                "use '==' to compare; ':=' assigns a value in an effect",
            )
            return Lit(False, span)
        return cast(Expr, item)

    # -- names, types, parameters ---------------------------------------------

    @v_args(meta=True)
    def name(self, meta: Meta, children: list[Token]) -> _Name:
        token = children[0]
        span = self._span(token)
        assert span is not None
        return _Name(str(token), span)

    @v_args(meta=True)
    def object_type(self, meta: Meta, children: list[_Name]) -> ValueType:
        return ObjectType(children[0].text, children[0].span)

    @v_args(meta=True)
    def bool_type(self, meta: Meta, children: list[Any]) -> ValueType:
        return BoolType(self._span(meta))

    @v_args(meta=True)
    def int_type(self, meta: Meta, children: list[Any]) -> ValueType:
        bounds = children[0]
        if bounds is None:
            return IntType(span=self._span(meta))
        lower, upper = bounds
        for value in (lower, upper):
            if value is not None and value.denominator != 1:
                self._error(self._span(meta), f"integer bound {float(value)} is not an integer")
        return IntType(
            None if lower is None else int(lower),
            None if upper is None else int(upper),
            self._span(meta),
        )

    @v_args(meta=True)
    def real_type(self, meta: Meta, children: list[Any]) -> ValueType:
        bounds = children[0]
        if bounds is None:
            return RealType(span=self._span(meta))
        return RealType(bounds[0], bounds[1], self._span(meta))

    def range(self, children: list[Fraction | None]) -> tuple[Fraction | None, Fraction | None]:
        return children[0], children[1]

    def bound(self, children: list[Token]) -> Fraction | None:
        token = children[0]
        return None if token.type == "INFINITY" else Fraction(str(token))

    def neg_infinity(self, children: list[Token]) -> None:
        return None

    @v_args(meta=True)
    def typed_param(self, meta: Meta, children: list[Any]) -> Param:
        vtype, name = children
        return Param(name.text, vtype, name.span)

    def untyped_param(self, children: list[_Name]) -> _Untyped:
        return _Untyped(children[0])

    def param_list(self, children: list[Param | _Untyped | None]) -> _Params:
        params: list[Param] = []
        for item in children:
            if item is None:
                continue
            if isinstance(item, _Untyped):
                if not params:
                    self._error(
                        item.name.span,
                        f"parameter '{item.name.text}' has no type",
                        f"write its type before it, e.g. 'Location {item.name.text}'",
                    )
                    continue
                params.append(Param(item.name.text, params[-1].type, item.name.span))
            else:
                params.append(item)
        return _Params(tuple(params))

    # -- declarations --------------------------------------------------------

    @v_args(meta=True)
    def type_decl(self, meta: Meta, children: list[Any]) -> _TypeStmt:
        names = [c for c in children if isinstance(c, _Name)]
        parent = names[1].text if len(names) > 1 else None
        if parent == "object":
            parent = None
        decl = TypeDecl(names[0].text, parent, names[0].span)
        links = tuple(itertools.pairwise(names))
        return _TypeStmt(decl, links)

    def _state_var(self, meta: Meta, children: list[Any]) -> StateVar:
        vtype, name = children[0], children[1]
        params: tuple[Param, ...] = ()
        default: Expr | None = None
        for item in children[2:]:
            if isinstance(item, _Params):
                params = item.params
            elif isinstance(item, Token) or item is None:
                continue
            else:
                default = self._expr(item, self._span(meta))
        return StateVar(name.text, params, vtype, default, name.span)

    @v_args(meta=True)
    def fluent_decl(self, meta: Meta, children: list[Any]) -> _Header:
        return _Header("fluent", self._state_var(meta, children))

    @v_args(meta=True)
    def constant_decl(self, meta: Meta, children: list[Any]) -> _Header:
        return _Header("constant", self._state_var(meta, children))

    def instance_decl(self, children: list[Any]) -> _Objects:
        vtype = children[0]
        if not isinstance(vtype, ObjectType):
            self._error(vtype.span, f"instances must be of an object type, not {vtype}")
            return _Objects(())
        return _Objects(tuple(ObjectDecl(n.text, vtype.name, n.span) for n in children[1:]))

    def task_decl(self, children: list[Any]) -> TaskDecl:
        name, params = children
        return TaskDecl(name.text, params.params, name.span)

    @v_args(meta=True)
    def action_decl(self, meta: Meta, children: list[Any]) -> Chronicle:
        name, params, body = children
        return self._chronicle("action", name.text, params.params, None, body, name.span)

    @v_args(meta=True)
    def method_decl(self, meta: Meta, children: list[Any]) -> Chronicle:
        name, params, task, body = children
        return self._chronicle("method", name.text, params.params, task, body, name.span)

    def body(self, children: list[list[Piece]]) -> list[Piece]:
        return [piece for stmt in children for piece in stmt]

    def _chronicle(
        self,
        kind: str,
        name: str,
        params: tuple[Param, ...],
        task: Ref | None,
        pieces: Iterable[Piece],
        span: Span | None,
    ) -> Chronicle:
        fields = self._sort(pieces, top_level=False)
        return Chronicle(
            kind="action" if kind == "action" else "method",
            name=name,
            params=params,
            task=task,
            span=span,
            **fields,
        )

    def _sort(self, pieces: Iterable[Piece], *, top_level: bool) -> dict[str, Any]:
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
            elif isinstance(piece.item, _EffectRaw):
                raw = piece.item
                if raw.target == Ref("duration") and raw.op == ":=" and not top_level:
                    expr = Op("==", (raw.target, raw.value), raw.span)
                    out["constraints"].append(Constraint(expr, piece.span))
                elif top_level and raw.op == ":=":
                    values.append(Assignment(raw.target, raw.value, piece.span))
                else:
                    self._untimed_effect(piece.span)
            elif isinstance(piece.item, _QuantEffects):
                self._untimed_effect(piece.span)
            else:
                out["constraints"].append(Constraint(piece.item, piece.span))
        result: dict[str, Any] = {key: tuple(value) for key, value in out.items()}
        if top_level:
            result["values"] = tuple(values)
        return result

    def _untimed_effect(self, span: Span | None) -> None:
        self._error(
            span,
            "an effect needs a time",
            "put the interval first, e.g. '[end] loc(a) := t;' or '[start, end] ...'",
        )

    # -- statements ----------------------------------------------------------

    def _timed(self, interval: Interval, item: object, span: Span | None) -> list[Piece]:
        if isinstance(item, _EffectRaw):
            return [self._effect(interval, item, span)]
        if isinstance(item, _QuantEffects):
            return [self._effect(interval, e, span) for e in item.effects]
        return [Condition(interval, cast(Expr, item), span)]

    def _effect(self, interval: Interval, raw: _EffectRaw, span: Span | None) -> Effect:
        return Effect(interval, raw.target, raw.op, raw.value, raw.forall, (), span)

    @v_args(meta=True)
    def timed(self, meta: Meta, children: list[Any]) -> list[Piece]:
        interval, item = children
        return self._timed(interval, item, self._span(meta))

    @v_args(meta=True)
    def goal_timed(self, meta: Meta, children: list[Any]) -> list[Piece]:
        interval, item = children
        if _is_effect_like(item):
            self._error(
                self._span(meta),
                "a goal cannot assign a value",
                "a goal is a condition, e.g. 'goal [end] loc(H) == L8;'",
            )
            return []
        return self._timed(interval, item, self._span(meta))

    @v_args(meta=True)
    def timed_block(self, meta: Meta, children: list[Any]) -> list[Piece]:
        interval, *items = children
        pieces: list[Piece] = []
        for item in items:
            if isinstance(item, list):  # a `when` inside the block
                pieces.extend(item)
            else:
                pieces.extend(self._timed(interval, item, getattr(item, "span", None)))
        return pieces

    @v_args(meta=True)
    def when(self, meta: Meta, children: list[Any]) -> list[Piece]:
        span = self._span(meta)
        interval, cond, *stmts = children
        if interval is None:
            self._error(
                span,
                "a 'when' condition needs a time",
                "write e.g. 'when [start] x { [end] y := true; };'",
            )
            interval = Interval(START, START)
        condition = Condition(interval, self._expr(cond, span), cond.span)
        pieces: list[Piece] = []
        for piece in (p for stmt in stmts for p in stmt):
            if isinstance(piece, Effect):
                pieces.append(replace(piece, when=(condition, *piece.when)))
            else:
                self._error(
                    getattr(piece, "span", None) or span,
                    "only timed effects may appear inside 'when'",
                    "write each effect with its time, e.g. '[end] x := true;'",
                )
        return pieces

    @v_args(meta=True)
    def goal_block(self, meta: Meta, children: list[Any]) -> list[Piece]:
        interval, *stmts = children
        pieces: list[Piece] = []
        for piece in (p for stmt in stmts for p in stmt):
            if isinstance(piece, _Untimed) and interval is not None:
                if _is_effect_like(piece.item):
                    self._error(piece.span, "a goal cannot assign a value")
                    continue
                pieces.append(Condition(interval, cast(Expr, piece.item), piece.span))
            elif isinstance(piece, Condition):
                pieces.append(piece)
            else:
                self._error(
                    getattr(piece, "span", None),
                    "a goal block holds conditions only",
                    "write e.g. 'goal [end] { loc(H) == L8; };'",
                )
        return pieces

    @v_args(meta=True)
    def subtask(self, meta: Meta, children: list[Any]) -> list[Piece]:
        label, ref = children
        return [Subtask(label.text, ref.name, ref.args, self._span(meta))]

    def timepoints(self, children: list[_Name]) -> list[Piece]:
        return [TimepointDecl(n.text, n.span) for n in children]

    def variables(self, children: list[Any]) -> list[Piece]:
        vtype, *names = children
        return [Param(n.text, vtype, n.span) for n in names]

    @v_args(meta=True)
    def duration_in(self, meta: Meta, children: list[Any]) -> list[Piece]:
        name, lower, upper = children
        span = self._span(meta)
        if name.text != "duration":
            self._error(name.span, f"':in' only bounds 'duration', not '{name.text}'")
        duration = Ref("duration", (), name.span)
        expr = Op("and", (Op(">=", (duration, lower)), Op("<=", (duration, upper))), span)
        return [Constraint(expr, span)]

    @v_args(meta=True)
    def untimed(self, meta: Meta, children: list[Any]) -> list[Piece]:
        return [_Untimed(children[0], self._span(meta))]

    @v_args(meta=True)
    def effect(self, meta: Meta, children: list[Any]) -> _EffectRaw:
        if len(children) == 1:  # parenthesised
            return cast(_EffectRaw, children[0])
        target, op, value = children
        span = self._span(meta)
        return _EffectRaw(target, _EFFECT_OPS[str(op)], self._expr(value, span), (), span)

    # -- intervals -----------------------------------------------------------

    def _interval(self, meta: Meta, a: Expr, b: Expr, lo: bool, ro: bool) -> Interval:
        return Interval(a, b, lo, ro, self._span(meta))

    @v_args(meta=True)
    def point(self, meta: Meta, c: list[Any]) -> Interval:
        return self._interval(meta, c[0], c[0], False, False)

    @v_args(meta=True)
    def all(self, meta: Meta, c: list[Any]) -> Interval:
        return self._interval(meta, START, END, False, False)

    @v_args(meta=True)
    def all_open(self, meta: Meta, c: list[Any]) -> Interval:
        return self._interval(meta, START, END, True, True)

    @v_args(meta=True)
    def closed(self, meta: Meta, c: list[Any]) -> Interval:
        return self._interval(meta, c[0], c[1], False, False)

    @v_args(meta=True)
    def right_open(self, meta: Meta, c: list[Any]) -> Interval:
        return self._interval(meta, c[0], c[1], False, True)

    @v_args(meta=True)
    def left_open(self, meta: Meta, c: list[Any]) -> Interval:
        return self._interval(meta, c[0], c[1], True, False)

    @v_args(meta=True)
    def open(self, meta: Meta, c: list[Any]) -> Interval:
        return self._interval(meta, c[0], c[1], True, True)

    # -- expressions ---------------------------------------------------------

    def _op(self, meta: Meta, op: str, args: Sequence[object]) -> Op:
        span = self._span(meta)
        operands = tuple(self._expr(a, span) for a in args)
        return Op(cast(OpName, op), operands, span)

    @v_args(meta=True)
    def implies(self, meta: Meta, c: list[Any]) -> Op:
        return self._op(meta, "implies", c)

    @v_args(meta=True)
    def or_(self, meta: Meta, c: list[Any]) -> Op:
        return self._op(meta, "or", c)

    @v_args(meta=True)
    def xor(self, meta: Meta, c: list[Any]) -> Op:
        return self._op(meta, "xor", c)

    @v_args(meta=True)
    def and_(self, meta: Meta, c: list[Any]) -> Op:
        return self._op(meta, "and", c)

    @v_args(meta=True)
    def not_(self, meta: Meta, c: list[Any]) -> Op:
        return self._op(meta, "not", c)

    @v_args(meta=True)
    def compare(self, meta: Meta, c: list[Any]) -> Op:
        return self._op(meta, str(c[1]), (c[0], c[2]))

    @v_args(meta=True)
    def arith(self, meta: Meta, c: list[Any]) -> Op:
        return self._op(meta, str(c[1]), (c[0], c[2]))

    @v_args(meta=True)
    def neg(self, meta: Meta, c: list[Any]) -> Expr:
        operand = c[1]
        span = self._span(meta)
        # `-1` (the minus sign touching a number) is a number; `- (1)` or `-x` stay operators
        if (
            isinstance(operand, Lit)
            and operand.kind != "bool"
            and operand.span is not None
            and span is not None
            and span.end_column - span.column == operand.span.end_column - operand.span.column + 1
        ):
            return Lit(-operand.value, span)
        return self._op(meta, "neg", (operand,))

    @v_args(meta=True)
    def wildcard(self, meta: Meta, c: list[Any]) -> Wildcard:
        return Wildcard(self._span(meta))

    @v_args(meta=True)
    def quant(self, meta: Meta, c: list[Any]) -> Expr | _QuantEffects:
        keyword, params, *items = c
        span = self._span(meta)
        effects = [i for i in items if _is_effect_like(i)]
        if effects and len(effects) != len(items):
            self._error(span, f"'{keyword}' mixes effects and conditions", "split it in two")
        if effects:
            if str(keyword) != "forall":
                self._error(span, "effects can only be quantified with 'forall'")
            flat: list[_EffectRaw] = []
            for item in effects:
                inner = item.effects if isinstance(item, _QuantEffects) else (item,)
                flat.extend(replace(e, forall=params.params + e.forall) for e in inner)
            return _QuantEffects(tuple(flat), span)
        if str(keyword) == "forall":
            return Quant("forall", params.params, tuple(items), span)
        return Quant("exists", params.params, tuple(items), span)

    @v_args(meta=True)
    def ref(self, meta: Meta, c: list[Any]) -> Ref:
        name = c[0]
        span = self._span(meta)
        args = tuple(self._expr(a, span) for a in c[1:] if a is not None)
        return Ref(name.text, args, span)

    @v_args(meta=True)
    def int_lit(self, meta: Meta, c: list[Token]) -> Lit:
        return Lit(int(str(c[0])), self._span(meta))

    @v_args(meta=True)
    def real_lit(self, meta: Meta, c: list[Token]) -> Lit:
        return Lit(Fraction(str(c[0])), self._span(meta))

    @v_args(meta=True)
    def true_lit(self, meta: Meta, c: list[Token]) -> Lit:
        return Lit(True, self._span(meta))

    @v_args(meta=True)
    def false_lit(self, meta: Meta, c: list[Token]) -> Lit:
        return Lit(False, self._span(meta))

    # -- the file ------------------------------------------------------------

    def start(self, items: list[Any]) -> Model:
        return _assemble(items, self)


def _assemble(items: Iterable[Any], builder: _Builder) -> Model:
    """Group a sequence of parsed items (from one or several files) into a model."""
    types: dict[str, TypeDecl] = {}
    links: list[tuple[_Name, _Name]] = []
    constants: list[StateVar] = []
    fluents: list[StateVar] = []
    tasks: list[TaskDecl] = []
    actions: list[Chronicle] = []
    methods: list[Chronicle] = []
    objects: list[ObjectDecl] = []
    domain_objects: list[ObjectDecl] = []
    pieces: list[Piece] = []
    for item in items:
        if isinstance(item, _TypeStmt):
            decl = item.decl
            if decl.name in types:
                first = types[decl.name]
                builder._error(
                    decl.span,
                    f"duplicate declaration of type '{decl.name}'"
                    + (f" (first declared at {first.span})" if first.span else ""),
                )
            else:
                types[decl.name] = decl
            links.extend(item.links)
        elif isinstance(item, _Header):
            (fluents if item.kind == "fluent" else constants).append(item.var)
        elif isinstance(item, _Objects):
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
            builder._error(
                child.span,
                f"unknown type '{child.text}'",
                f"declare it: 'type {child.text} < {parent.text};'",
            )
        elif linked.parent is None:
            types[child.text] = replace(linked, parent=parent_name)
        elif linked.parent != parent_name:
            builder._error(
                parent.span,
                f"type '{child.text}' already has parent '{linked.parent}', not '{parent.text}'",
                "a type has a single parent",
            )
    fields = builder._sort(pieces, top_level=True)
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


# -------------------------------------------------------------- syntax errors

_TERMINAL_WORDS = {
    "NAME": "a name",
    "SIGNED_INT_NUM": "a number",
    "DECIMAL_NUM": "a number",
    "SIGNED_NUMBER": "a number",
    "$END": "the end of the file",
}


def _describe(terminal: str) -> str:
    """A terminal as a person would name it: ``';'`` rather than ``SEMICOLON``."""
    if terminal in _TERMINAL_WORDS:
        return _TERMINAL_WORDS[terminal]
    for term in _parser().terminals:
        if term.name == terminal:
            if isinstance(term.pattern, PatternStr):
                return f"'{term.pattern.value}'"
            return f"'{term.pattern.value}'" if terminal == "ASSIGN" else terminal.lower()
    return terminal.lower()


def _expected(terminals: Iterable[str]) -> str:
    return expected_words(_describe(t) for t in terminals)


def _skip_comments(text: str) -> str:
    """The text with comments blanked out (same length, so offsets stay valid)."""
    return re.sub(
        r"//[^\n]*|/\*(?:.|\n)*?\*/",
        lambda m: re.sub(r"[^\n]", " ", m.group(0)),
        text,
    )


def _syntax_error(error: UnexpectedInput, text: str, filename: str) -> Diagnostic:
    line = getattr(error, "line", None) or 1
    column = getattr(error, "column", None) or 1
    if isinstance(error, UnexpectedCharacters):
        pos = error.pos_in_stream or 0
        char = text[pos] if pos < len(text) else ""
        span = Span(filename, line, column, line, column + 1)
        if char == "=":
            return Diagnostic(
                span,
                "unexpected '='",
                "write '==' to compare, or ':=' to assign a value",
            )
        return Diagnostic(span, f"unexpected character {char!r}")
    assert isinstance(error, UnexpectedToken | UnexpectedEOF)
    token = error.token
    expected = set(error.expected) if isinstance(error, UnexpectedToken) else set()
    at_end = token.type == "$END" or isinstance(error, UnexpectedEOF)
    clean = _skip_comments(text)
    if at_end and "RBRACE" in expected:
        depth: list[int] = []
        for offset, char in enumerate(clean):
            if char == "{":
                depth.append(offset)
            elif char == "}" and depth:
                depth.pop()
        if depth:
            bl, bc = offset_position(text, depth[-1])
            return Diagnostic(
                Span(filename, bl, bc, bl, bc + 1),
                "'{' is never closed",
                "add '};' where the block ends",
            )
    if at_end:
        last = len(clean.rstrip())
        el, ec = offset_position(text, last)
        span = Span(filename, el, ec, el, ec + 1)
        if "SEMICOLON" in expected:
            return Diagnostic(span, "expected ';' at the end of the file", "add ';'")
        return Diagnostic(span, f"unexpected end of file; expected {_expected(expected)}")
    found = str(token)
    span = Span(filename, line, column, line, column + max(len(found), 1))
    if "SEMICOLON" in expected and token.start_pos is not None:
        before = clean[: token.start_pos].rstrip()
        if before and before.count("\n") + 1 < line:
            pl, pc = offset_position(text, len(before))
            return Diagnostic(
                Span(filename, pl, pc, pl, pc + 1),
                f"expected ';' after this, found {found!r} on the next line",
                "end every statement and declaration with ';'",
            )
    hint = None
    if token.type in {"EQ"} and expected & {"ASSIGN", "INCREASE"}:
        hint = "an effect assigns with ':='; '==' compares"
    if "SEMICOLON" in expected and token.type == "RBRACE":
        hint = "the statement before '}' needs a ';'"
    return Diagnostic(span, f"unexpected {found!r}; expected {_expected(expected)}", hint)


# ----------------------------------------------------------------- entry points


def parse_items(text: str, filename: str) -> tuple[list[Any], list[Diagnostic]]:
    """The items of one file (declarations and statements, not yet assembled) and the
    problems found while shaping them. A syntax error raises at once."""
    try:
        tree = _parser().parse(text)
    except UnexpectedInput as error:
        raise HanmlError([_syntax_error(error, text, filename)]) from None
    builder = _Builder(filename)
    try:
        items: list[Any] = [builder.transform(cast(Tree[Token], child)) for child in tree.children]
    except VisitError as error:  # pragma: no cover - a bug in the builder
        raise error.orig_exc from None
    # a file that declares chronicles or tasks is a domain: its instances are the domain's
    if any(isinstance(i, Chronicle | TaskDecl) for i in items):
        items = [replace(i, in_domain=True) if isinstance(i, _Objects) else i for i in items]
    return items, builder.diagnostics


def parse_text(text: str, filename: str = "<string>") -> Model:
    """Parse one file holding a domain, a problem, or both."""
    items, diagnostics = parse_items(text, filename)
    return _build([items], diagnostics, filename)


def parse_sources(sources: Sequence[tuple[str, str]]) -> Model:
    """Read (name, text) pairs together, in order, as if they were files."""
    all_items: list[list[Any]] = []
    diagnostics: list[Diagnostic] = []
    for name, text in sources:
        try:
            items, found = parse_items(text, name)
        except HanmlError as error:
            diagnostics.extend(error.diagnostics)
            continue
        all_items.append(items)
        diagnostics.extend(found)
    return _build(all_items, diagnostics, sources[0][0] if sources else "<none>")


def parse_files(paths: Sequence[str | Path]) -> Model:
    """Read several files together, in order (a domain, then a problem)."""
    sources: list[tuple[str, str]] = []
    unreadable: list[Diagnostic] = []
    for path in paths:
        try:
            sources.append((str(path), read_source(path)))
        except HanmlError as error:
            unreadable.extend(error.diagnostics)
    if unreadable:
        raise HanmlError(unreadable)
    return parse_sources(sources)


def _build(item_lists: Sequence[list[Any]], found: list[Diagnostic], filename: str) -> Model:
    builder = _Builder(filename)
    builder.diagnostics.extend(found)
    model = _assemble((item for items in item_lists for item in items), builder)
    if builder.diagnostics:
        raise HanmlError(builder.diagnostics)
    return model
