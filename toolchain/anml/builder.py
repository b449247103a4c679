"""The ANML builder: lark's tree to declarations and statements (pieces), rule by rule."""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from dataclasses import replace
from fractions import Fraction
from typing import Any, cast

from lark import Token, v_args
from lark.tree import Meta

from toolchain.anml.expressions import Shaping
from toolchain.anml.fape import lower
from toolchain.anml.pieces import (
    DOT,
    EFFECT_OPS,
    Contained,
    Decomposition,
    EffectRaw,
    FapeAction,
    Field,
    Header,
    Motivated,
    Name,
    Objects,
    Params,
    Piece,
    QuantEffects,
    Transition,
    TypeStmt,
    Untimed,
    Untyped,
    assemble,
    is_effect_like,
    sort_pieces,
)
from toolchain.chronicles import model as m


class Builder(Shaping):
    """Shapes lark's tree into the chronicle model; collects what it cannot accept."""

    # -- names, types, parameters ---------------------------------------------

    @v_args(meta=True)
    def name(self, meta: Meta, children: list[Token]) -> Name:
        token = children[0]
        span = self._span(token)
        assert span is not None
        return Name(str(token), span)

    @v_args(meta=True)
    def object_type(self, meta: Meta, children: list[Name]) -> m.ValueType:
        return m.ObjectType(children[0].text, children[0].span)

    @v_args(meta=True)
    def bool_type(self, meta: Meta, children: list[Any]) -> m.ValueType:
        return m.BoolType(self._span(meta))

    @v_args(meta=True)
    def int_type(self, meta: Meta, children: list[Any]) -> m.ValueType:
        bounds = children[0]
        if bounds is None:
            return m.IntType(span=self._span(meta))
        lower, upper = bounds
        for value in (lower, upper):
            if value is not None and value.denominator != 1:
                self._error(self._span(meta), f"integer bound {float(value)} is not an integer")
        return m.IntType(
            None if lower is None else int(lower),
            None if upper is None else int(upper),
            self._span(meta),
        )

    @v_args(meta=True)
    def real_type(self, meta: Meta, children: list[Any]) -> m.ValueType:
        bounds = children[0]
        if bounds is None:
            return m.RealType(span=self._span(meta))
        return m.RealType(bounds[0], bounds[1], self._span(meta))

    def range(self, children: list[Fraction | None]) -> tuple[Fraction | None, Fraction | None]:
        return children[0], children[1]

    def bound(self, children: list[Token]) -> Fraction | None:
        token = children[0]
        return None if token.type == "INFINITY" else Fraction(str(token))

    def neg_infinity(self, children: list[Token]) -> None:
        return None

    @v_args(meta=True)
    def typed_param(self, meta: Meta, children: list[Any]) -> m.Param:
        vtype, name = children
        return m.Param(name.text, vtype, name.span)

    def untyped_param(self, children: list[Name]) -> Untyped:
        return Untyped(children[0])

    def param_list(self, children: list[m.Param | Untyped | None]) -> Params:
        params: list[m.Param] = []
        for item in children:
            if item is None:
                continue
            if isinstance(item, Untyped):
                if not params:
                    self._error(
                        item.name.span,
                        f"parameter '{item.name.text}' has no type",
                        f"write its type before it, e.g. 'Location {item.name.text}'",
                    )
                    continue
                params.append(m.Param(item.name.text, params[-1].type, item.name.span))
            else:
                params.append(item)
        return Params(tuple(params))

    # -- declarations --------------------------------------------------------

    @v_args(meta=True)
    def type_decl(self, meta: Meta, children: list[Any]) -> TypeStmt:
        names = [c for c in children if isinstance(c, Name)]
        parent = names[1].text if len(names) > 1 else None
        if parent == "object":
            parent = None
        decl = m.TypeDecl(names[0].text, parent, names[0].span)
        links = tuple(itertools.pairwise(names))
        fields = next((c for c in children if isinstance(c, tuple)), ())
        return TypeStmt(decl, links, fields)

    def fields(self, children: list[Field]) -> tuple[Field, ...]:
        return tuple(children)

    @v_args(meta=True)
    def fluent_field(self, meta: Meta, children: list[Any]) -> Field:
        return Field("fluent", self._state_var(meta, children))

    @v_args(meta=True)
    def constant_field(self, meta: Meta, children: list[Any]) -> Field:
        return Field("constant", self._state_var(meta, children))

    @v_args(meta=True)
    def predicate_field(self, meta: Meta, children: list[Any]) -> Field:
        return Field("fluent", self._state_var(meta, [m.BoolType(), *children]))

    @v_args(meta=True)
    def predicate_decl(self, meta: Meta, children: list[Any]) -> Header:
        return Header("fluent", self._state_var(meta, [m.BoolType(), *children]))

    @v_args(meta=True)
    def function_decl(self, meta: Meta, children: list[Any]) -> Header:
        return Header("fluent", self._state_var(meta, children))

    def _state_var(self, meta: Meta, children: list[Any]) -> m.StateVar:
        vtype, name = children[0], children[1]
        params: tuple[m.Param, ...] = ()
        default: m.Expr | None = None
        for item in children[2:]:
            if isinstance(item, Params):
                params = item.params
            elif isinstance(item, Token) or item is None:
                continue
            else:
                default = self._expr(item, self._span(meta))
        return m.StateVar(name.text, params, vtype, default, name.span)

    @v_args(meta=True)
    def fluent_decl(self, meta: Meta, children: list[Any]) -> Header:
        return Header("fluent", self._state_var(meta, children))

    @v_args(meta=True)
    def constant_decl(self, meta: Meta, children: list[Any]) -> Header:
        return Header("constant", self._state_var(meta, children))

    def instance_decl(self, children: list[Any]) -> Objects:
        vtype = children[0]
        if not isinstance(vtype, m.ObjectType):
            self._error(vtype.span, f"instances must be of an object type, not {vtype}")
            return Objects(())
        return Objects(tuple(m.ObjectDecl(n.text, vtype.name, n.span) for n in children[1:]))

    def task_decl(self, children: list[Any]) -> m.TaskDecl:
        name, params = children
        return m.TaskDecl(name.text, params.params, name.span)

    @v_args(meta=True)
    def action_decl(self, meta: Meta, children: list[Any]) -> m.Chronicle | FapeAction:
        name, params, body = children
        if not any(isinstance(p, Contained | Motivated | Decomposition) for p in body):
            return self._chronicle("action", name.text, params.params, None, body, name.span)
        # FAPE's hierarchy: toolchain/anml/fape.py makes the tasks and methods
        common, contained = self._fape_part(body)
        decompositions = []
        for piece in body:
            if isinstance(piece, Decomposition):
                for inner in piece.pieces:
                    if isinstance(inner, Motivated | Decomposition):
                        what = "motivated" if isinstance(inner, Motivated) else ":decomposition"
                        self._error(inner.span, f"'{what}' inside a ':decomposition'")
                pieces, subtasks = self._fape_part(piece.pieces)
                chronicle = self._chronicle("method", name.text, (), None, pieces, piece.span)
                decompositions.append((chronicle, subtasks, piece.span))
        chronicle = self._chronicle("action", name.text, params.params, None, common, name.span)
        motivated = any(isinstance(p, Motivated) for p in body)
        return FapeAction(chronicle, motivated, contained, tuple(decompositions))

    @staticmethod
    def _fape_part(pieces: Iterable[Any]) -> tuple[list[Piece], tuple[Contained, ...]]:
        """The statements of a FAPE action (or decomposition) and its subtasks."""
        plain: list[Piece] = []
        contained: list[Contained] = []
        for piece in pieces:
            if isinstance(piece, Contained):
                contained.append(piece)
            elif isinstance(piece, m.Subtask):
                task = m.Ref(piece.task, piece.args, piece.span)
                contained.append(Contained(piece.label, task, None, False, piece.span))
            elif not isinstance(piece, Motivated | Decomposition):
                plain.append(piece)
        return plain, tuple(contained)

    @v_args(meta=True)
    def method_decl(self, meta: Meta, children: list[Any]) -> m.Chronicle:
        name, params, task, body = children
        return self._chronicle("method", name.text, params.params, task, body, name.span)

    def body(self, children: list[list[Piece]]) -> list[Piece]:
        return [piece for stmt in children for piece in stmt]

    def _chronicle(
        self,
        kind: str,
        name: str,
        params: tuple[m.Param, ...],
        task: m.Ref | None,
        pieces: Iterable[Piece],
        span: m.Span | None,
    ) -> m.Chronicle:
        fields = sort_pieces(pieces, self._error, top_level=False)
        return m.Chronicle(
            kind="action" if kind == "action" else "method",
            name=name,
            params=params,
            task=task,
            span=span,
            **fields,
        )

    # -- statements ----------------------------------------------------------

    def _timed(self, interval: m.Interval, item: object, span: m.Span | None) -> list[Piece]:
        if isinstance(item, Transition):  # FAPE's `[s, e] f == a :-> b`
            first = m.Interval(interval.start, interval.start, span=interval.span)
            before = m.Op("==", (item.target, item.before), item.span)
            return [
                m.Condition(first, before, item.span),
                m.Effect(interval, item.target, ":=", item.after, (), (), item.span),
            ]
        if isinstance(item, EffectRaw):
            return [self._effect(interval, item, span)]
        if isinstance(item, QuantEffects):
            return [self._effect(interval, e, span) for e in item.effects]
        return [m.Condition(interval, cast(m.Expr, item), span)]

    def _effect(self, interval: m.Interval, raw: EffectRaw, span: m.Span | None) -> m.Effect:
        return m.Effect(interval, raw.target, raw.op, raw.value, raw.forall, (), span)

    @v_args(meta=True)
    def timed(self, meta: Meta, children: list[Any]) -> list[Piece]:
        interval, item = children
        return self._timed(interval, item, self._span(meta))

    @v_args(meta=True)
    def goal_timed(self, meta: Meta, children: list[Any]) -> list[Piece]:
        interval, item = children
        if is_effect_like(item):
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
            interval = m.Interval(m.START, m.START)
        condition = m.Condition(interval, self._expr(cond, span), cond.span)
        pieces: list[Piece] = []
        for piece in (p for stmt in stmts for p in stmt):
            if isinstance(piece, m.Effect):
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
            if isinstance(piece, Untimed) and interval is not None:
                if is_effect_like(piece.item):
                    self._error(piece.span, "a goal cannot assign a value")
                    continue
                pieces.append(m.Condition(interval, cast(m.Expr, piece.item), piece.span))
            elif isinstance(piece, m.Condition):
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
        return [m.Subtask(label.text, ref.name, ref.args, self._span(meta))]

    def timepoints(self, children: list[Name]) -> list[Piece]:
        return [m.TimepointDecl(n.text, n.span) for n in children]

    def variables(self, children: list[Any]) -> list[Piece]:
        vtype, *names = children
        return [m.Param(n.text, vtype, n.span) for n in names]

    @v_args(meta=True)
    def duration_in(self, meta: Meta, children: list[Any]) -> list[Piece]:
        name, lower, upper = children
        span = self._span(meta)
        if name.text != "duration":
            self._error(name.span, f"':in' only bounds 'duration', not '{name.text}'")
        duration = m.Ref("duration", (), name.span)
        expr = m.Op("and", (m.Op(">=", (duration, lower)), m.Op("<=", (duration, upper))), span)
        return [m.Constraint(expr, span)]

    # -- FAPE's dialect ------------------------------------------------------

    @v_args(meta=True)
    def motivated(self, meta: Meta, children: list[Any]) -> list[Piece]:
        return [Motivated(self._span(meta))]

    @v_args(meta=True)
    def decomposition(self, meta: Meta, children: list[Any]) -> list[Piece]:
        return [Decomposition(tuple(children[0]), self._span(meta))]

    @v_args(meta=True)
    def contains(self, meta: Meta, children: list[Any]) -> list[Piece]:
        interval, *contained = children
        return [replace(c, interval=interval) for c in contained]

    @v_args(meta=True)
    def labelled(self, meta: Meta, children: list[Any]) -> Contained:
        label, ref = children
        return Contained(label.text, ref, None, False, self._span(meta))

    @v_args(meta=True)
    def unlabelled(self, meta: Meta, children: list[Any]) -> Contained:
        return Contained(None, children[0], None, False, self._span(meta))

    @v_args(meta=True)
    def single_eq(self, meta: Meta, children: list[Any]) -> list[Piece]:
        left, _, right = children
        return [m.Constraint(self._op(meta, "==", (left, right)), self._span(meta))]

    @v_args(meta=True)
    def transition(self, meta: Meta, children: list[Any]) -> Transition | m.Expr:
        target, _, before, after = children
        span = self._span(meta)
        if not isinstance(target, m.Ref):
            self._error(span, "a transition ':->' changes a state variable, not an expression")
            return m.Lit(False, span)
        return Transition(target, self._expr(before, span), self._expr(after, span), span)

    @v_args(meta=True)
    def dot(self, meta: Meta, children: list[Any]) -> m.Ref:
        target, name = children
        return m.Ref(DOT + name.text, (self._expr(target, self._span(meta)),), self._span(meta))

    @v_args(meta=True)
    def untimed(self, meta: Meta, children: list[Any]) -> list[Piece]:
        return [Untimed(children[0], self._span(meta))]

    @v_args(meta=True)
    def effect(self, meta: Meta, children: list[Any]) -> EffectRaw:
        if len(children) == 1:  # parenthesised
            return cast(EffectRaw, children[0])
        target, op, value = children
        span = self._span(meta)
        return EffectRaw(target, EFFECT_OPS[str(op)], self._expr(value, span), (), span)

    # -- the file ------------------------------------------------------------

    def start(self, items: list[Any]) -> m.Model:
        return lower(*assemble(items, self._error), self._error)
