"""The HDDL reader's symbols: placeholders for names while a file is read, then their
model names (by the policy of :mod:`.names`) put in with one pass over the model.

Names are case-insensitive, as in PDDL: a symbol is its lower-case text in a namespace
(``type``, ``sv``, ``task``, ``action``, ``method``, ``object``, ``call`` for what a
subtask names, one ``varN`` and ``labelN`` per chronicle) and keeps the first spelling
seen. Until every file is read a name is the placeholder ``\\0namespace\\0key``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, fields, is_dataclass
from typing import Any

from lark import Token, Tree
from lark.tree import Meta

from toolchain.chronicles import model as m
from toolchain.diagnostics import Diagnostic
from toolchain.hddl.names import local_names, model_names, sanitize
from toolchain.syntax import span_of

__all__ = ["Symbols", "TypeSpec", "ph", "rewrite"]

Node = Tree[Token] | Token


def ph(namespace: str, key: str) -> str:
    """A placeholder for a name not yet given its model spelling."""
    return f"\0{namespace}\0{key}"


def key_of(placeholder: str) -> str:
    return placeholder.split("\0")[2]


@dataclass
class Symbol:
    spelling: str
    span: m.Span | None


@dataclass
class TypeInfo:
    spelling: str
    span: m.Span | None
    parent: str | None  # key of the parent, None for object
    parent_span: m.Span | None = None


@dataclass(frozen=True)
class TypeSpec:
    """What follows ``-`` in a typed list: a type name, or ``(either a b...)``."""

    names: tuple[Token, ...]
    either: bool
    span: m.Span | None
    dash: m.Span | None = None
    """Where ``- type`` is (for a dash with no names before it)."""


class Symbols:
    """Every name read so far, the chronicle being read (its scopes), and the problems."""

    def __init__(self) -> None:
        self.file = "<string>"
        self.diagnostics: list[Diagnostic] = []
        self.warnings: list[Diagnostic] = []
        self.tables: dict[str, dict[str, Symbol]] = {}
        self.types: dict[str, TypeInfo] = {}
        self.implicit: dict[str, Symbol] = {}
        self.eithers: dict[str, tuple[list[str], m.Span | None, bool]] = {}
        self.scopes: list[str] = []  # variable namespaces, in order
        self.label_scopes: list[str] = []
        self.problem_scopes: set[str] = set()
        self.scope = "var0"
        self.label_scope = "label0"
        self.durative = False
        self.labels = False  # reading an ordering or a method's constraints

    # -- positions and errors ----------------------------------------------------

    def span(self, node: Node | Meta) -> m.Span | None:
        if isinstance(node, Token) and node.line is not None:  # the common case, first
            column = node.column or 1
            end = node.end_column or column
            return m.Span(self.file, node.line, column, node.end_line or node.line, end)
        return span_of(self.file, node)

    def error(self, span: m.Span | None, message: str, hint: str | None = None) -> None:
        self.diagnostics.append(Diagnostic(span, message, hint))

    def warn(self, span: m.Span | None, message: str, hint: str | None = None) -> None:
        self.warnings.append(Diagnostic(span, message, hint, "warning"))

    # -- symbols -------------------------------------------------------------------

    def symbol(self, namespace: str, token: Token) -> str:
        """The placeholder of a name (case-insensitive); the first spelling is kept."""
        text = str(token)
        key = text.lower()
        table = self.tables.setdefault(namespace, {})
        if key not in table:
            table[key] = Symbol(text, self.span(token))
        return ph(namespace, key)

    def ref(self, namespace: str, token: Token) -> m.Ref:
        return m.Ref(self.symbol(namespace, token), (), self.span(token))

    def var(self, token: Token) -> m.Ref:
        text = str(token)[1:]
        span = None
        if token.line is not None:  # without the '?'
            column = (token.column or 1) + 1
            end = token.end_column or column - 1
            span = m.Span(self.file, token.line, column, token.end_line or token.line, end)
        if self.durative and text.lower() == "duration":
            return m.Ref("duration", (), span)
        key = text.lower()
        table = self.tables.setdefault(self.scope, {})
        if key not in table:
            table[key] = Symbol(text, span)
        return m.Ref(ph(self.scope, key), (), span)

    def term(self, token: Token) -> m.Ref:
        """A variable or an object."""
        return self.var(token) if token.type == "VARIABLE" else self.ref("object", token)

    def new_scope(self, *, problem: bool = False, durative: bool = False) -> None:
        index = len(self.scopes) + 1
        self.scope = f"var{index}"
        self.label_scope = f"label{index}"
        self.scopes.append(self.scope)
        self.label_scopes.append(self.label_scope)
        self.tables.setdefault(self.scope, {})
        self.tables.setdefault(self.label_scope, {})
        if problem:
            self.problem_scopes.add(self.scope)
        self.durative = durative

    # -- typed lists ---------------------------------------------------------------

    def typed(self, items: Iterable[Token | TypeSpec]) -> list[tuple[Token, TypeSpec | None]]:
        """A typed list: each name or variable with its ``- type`` (None: untyped)."""
        out: list[tuple[Token, TypeSpec | None]] = []
        pending: list[Token] = []
        for item in items:
            if isinstance(item, Token):
                pending.append(item)
                continue
            if not pending:
                self.error(item.dash, "'-' with no name before it", "write 'a b - type'")
            out.extend((name, item) for name in pending)
            pending = []
        out.extend((name, None) for name in pending)
        return out

    def typed_tree(self, tree: Tree[Token]) -> list[tuple[Token, TypeSpec | None]]:
        """:meth:`typed` of a ``typed_names`` or ``typed_vars`` tree."""
        return self.typed(c if isinstance(c, Token) else self.spec(c) for c in tree.children)

    def spec(self, dash: Tree[Token]) -> TypeSpec:
        """The type of a ``dash_type`` tree."""
        spec = dash.children[-1]
        assert isinstance(spec, Tree)
        names = tuple(c for c in spec.children if isinstance(c, Token))
        either = spec.data == "either_type"
        return TypeSpec(names, either, self.span(spec), self.span(dash))

    def type_ref(self, spec: TypeSpec | None, *, variable: bool) -> m.ObjectType:
        """The type of a typed-list entry; ``either`` is widened (see :func:`assign_eithers`)."""
        if spec is None:
            return m.ObjectType(m.ROOT_TYPE)
        if not spec.either:
            token = spec.names[0]
            return m.ObjectType(self.type_name(token), self.span(token))
        keys = [str(t).lower() for t in spec.names]
        for alternative in spec.names:
            self.type_name(alternative)
        placeholder = ph("either", "|".join(keys) + ("|var" if variable else ""))
        self.eithers[placeholder] = (keys, spec.span, variable)
        return m.ObjectType(placeholder, spec.span)

    def type_name(self, token: Token) -> str:
        if str(token).lower() == m.ROOT_TYPE:
            return m.ROOT_TYPE
        return self.symbol("type", token)

    def params(
        self, typed: Iterable[tuple[Token, TypeSpec | None]], *, variable: bool
    ) -> tuple[m.Param, ...]:
        out = []
        for name, spec in typed:
            ref = self.var(name)
            out.append(m.Param(ref.name, self.type_ref(spec, variable=variable), ref.span))
        return tuple(out)

    # -- model names -----------------------------------------------------------------

    def assign_names(
        self, declared: dict[str, list[str]], constants: Sequence[str], state_vars: Sequence[str]
    ) -> tuple[dict[str, str], dict[str, dict[str, str]]]:
        """Every placeholder's model name, and the spelling of every global model name,
        per kind. ``declared``: the keys of the declarations of each kind, in order;
        ``constants`` and ``state_vars``: the placeholders of the domain's objects and of
        the state variables (what a variable must not hide)."""
        names: dict[str, str] = {}
        spelled: dict[str, list[str]] = {}
        decls: dict[str, list[str]] = {}
        order: dict[str, list[str]] = {}
        for kind, keys in declared.items():
            table = self.tables.get(kind, {})
            keys = list(dict.fromkeys([*keys, *table]))
            order[kind] = keys
            implicit = {k: s.spelling for k, s in self.implicit.items()} if kind == "type" else {}
            spelled[kind] = [table[k].spelling if k in table else implicit.get(k, k) for k in keys]
            decls[kind] = [sanitize(spelling) for spelling in spelled[kind]]
        given = model_names(decls)
        for kind, keys in order.items():
            for key, name in zip(keys, given[kind], strict=True):
                names[ph(kind, key)] = name
        calls = self.tables.get("call", {})
        for key, symbol in calls.items():
            names[ph("call", key)] = (
                names.get(ph("task", key))
                or names.get(ph("action", key))
                or sanitize(symbol.spelling)
            )
        # what a variable would hide: one set for the domain's chronicles, one for the
        # problem's, shared (not copied) by every scope, so that this stays linear
        hidden = {names[v] for v in state_vars}
        in_domain = {names[c] for c in constants} | hidden
        in_problem = set(given["object"]) | hidden
        no_labels: set[str] = set()
        for scope, labels in zip(self.scopes, self.label_scopes, strict=True):
            visible = in_problem if scope in self.problem_scopes else in_domain
            table = self.tables.get(scope, {})
            local = local_names([sanitize(s.spelling) for s in table.values()], visible)
            names.update({ph(scope, k): n for k, n in zip(table, local, strict=True)})
            table = self.tables.get(labels, {})
            local = local_names([sanitize(s.spelling) for s in table.values()], no_labels, "label")
            names.update({ph(labels, k): n for k, n in zip(table, local, strict=True)})
        spellings = {kind: dict(zip(given[kind], spelled[kind], strict=True)) for kind in spelled}
        return names, spellings

    def assign_eithers(self, names: dict[str, str]) -> None:
        """``(either a b)``: the nearest common ancestor of the alternatives. A variable
        of such a type would range over more objects, so there it must be exact: one
        alternative must contain all the others."""
        parents = {key: info.parent for key, info in self.types.items()}

        def chain(key: str) -> list[str]:
            out = [key]
            while (parent := parents.get(out[-1])) is not None and parent not in out:
                out.append(parent)
            return [*out, m.ROOT_TYPE]

        for placeholder, (keys, span, variable) in self.eithers.items():
            chains = [chain(k) for k in keys]
            common = next((t for t in chains[0] if all(t in c for c in chains)), m.ROOT_TYPE)
            if variable and common not in keys:
                self.error(
                    span,
                    "an 'either' type on a variable has no chronicle form: a variable has one type",
                    "use a common parent type, or one action or method per type",
                )
            names[placeholder] = m.ROOT_TYPE if common == m.ROOT_TYPE else names[ph("type", common)]


# ------------------------------------------------------------------------ rewriting

_Fields = Callable[[Any, "_Rewriting"], Any]
_FIELDS: dict[type, _Fields] = {}


def rewrite(node: Any, names: dict[str, str]) -> Any:
    """``node`` with every placeholder replaced by its model name (a name that got
    none, a label written only in an ordering, is its key). A node without placeholders
    is returned as it is, and a node met twice (``[start]``, shared by every condition
    at the start) is rewritten once."""
    return _Rewriting(names)(node)


class _Rewriting:
    def __init__(self, names: dict[str, str]) -> None:
        self.names = names
        self.done: dict[int, Any] = {}  # id of a node of the model read → its rewrite

    def __call__(self, node: Any) -> Any:
        if isinstance(node, str):
            if node.startswith("\0"):
                name = self.names.get(node)
                return sanitize(key_of(node)) if name is None else name
            return node
        if isinstance(node, tuple):
            items = tuple(self(item) for item in node)
            return node if all(a is b for a, b in zip(items, node, strict=True)) else items
        done = self.done.get(id(node))
        if done is None:
            rewriter = _FIELDS.get(type(node))
            if rewriter is None:
                rewriter = _FIELDS[type(node)] = _fields(type(node))
            done = self.done[id(node)] = rewriter(node, self)
        return done


def _fields(cls: type) -> _Fields:
    """The rewrite of one dataclass: its fields but spans (one function per class)."""
    if not is_dataclass(cls) or cls is m.Span:
        return lambda node, rewrite: node
    names_of = [f.name for f in fields(cls) if f.init and f.name != "span"]
    has_span = "span" in cls.__dataclass_fields__

    def rewrite_fields(node: Any, rewrite: _Rewriting) -> Any:
        old = [getattr(node, f) for f in names_of]
        new = [rewrite(v) for v in old]
        if all(a is b for a, b in zip(new, old, strict=True)):
            return node
        kwargs = dict(zip(names_of, new, strict=True))
        if has_span:
            kwargs["span"] = node.span
        return cls(**kwargs)

    return rewrite_fields
