"""The HDDL reader: HDDL 1 and HDDL 2.1 text to chronicles, with positioned diagnostics.

The mapping to the chronicle model (``docs/hddl.md`` says it at length):

* predicates are boolean fluents with default ``false`` (closed world); ``:functions``
  are numeric fluents (``float``), or object fluents when declared ``- type``;
* ``:action``: preconditions at ``[start]``, effects at ``[end]``, no duration constraint;
  ``:durative-action``: ``:duration`` is one constraint on ``duration``, ``at start`` /
  ``at end`` are the points ``[start]`` / ``[end]``, ``over all`` the open ``(start, end)``;
* ``:method``: the task is ``task``, preconditions at ``[start]``, subtasks keep their
  labels (``task0``, ``task1``... by position when there are none), ``(< a b)`` is
  ``end(a) < start(b)``, ``:ordered-subtasks`` the chain of consecutive orderings,
  ``:constraints`` untimed constraints; ``:durative-method`` adds ``:duration`` and
  timed ``:condition``; constraints are always ordered: duration, orderings, the rest;
* problem: ``:init`` facts are ``[start]`` effects of the initial chronicle (timed
  initial literals ``(at 10 ...)`` at ``[10]``), ``:goal`` conditions at ``[end]``,
  ``:htn`` its subtasks, orderings, constraints and (``:parameters``) variables.

Names are case-insensitive, as in PDDL: one symbol keeps the first spelling seen.
A model name is the HDDL name with ``-`` made ``_`` and ``?`` dropped for variables;
:func:`model_names` renames what would clash in the model (``shot`` the predicate
beside ``shot`` the type becomes ``shot_fluent``), and :func:`local_names` does the same
for variables and labels.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, fields, is_dataclass, replace
from fractions import Fraction
from functools import cache
from pathlib import Path
from typing import Any, cast

from lark import Lark, Token, Tree

from toolchain.chronicles.model import (
    BOOL,
    END,
    ROOT_TYPE,
    START,
    Chronicle,
    Condition,
    Constraint,
    Domain,
    Effect,
    EffectOp,
    Expr,
    Interval,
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
    TypeDecl,
    ValueType,
)
from toolchain.diagnostics import Diagnostic, HanmlError, offset_position, read_source
from toolchain.hddl.names import generated_label, local_names, model_names, sanitize
from toolchain.syntax import Unexpected, blank, describe, lalr, parse, point, span_of, unclosed

__all__ = ["local_names", "model_names", "parse_files", "parse_text"]

GRAMMAR = Path(__file__).with_name("hddl.lark")

Node = Tree[Token] | Token


@cache
def _parser() -> Lark:
    """The LALR parser, built once per process."""
    return lalr(GRAMMAR)


def _ph(namespace: str, key: str) -> str:
    """A placeholder for a name not yet given its model spelling."""
    return f"\0{namespace}\0{key}"


# ---------------------------------------------------------------- intermediate


@dataclass
class _Symbol:
    spelling: str
    span: Span | None


@dataclass
class _TypeInfo:
    spelling: str
    span: Span | None
    parent: str | None  # key of the parent, None for object
    parent_span: Span | None = None


@dataclass
class _Network:
    """What a method or the problem's ``:htn`` holds besides conditions and effects."""

    params: tuple[Param, ...] = ()
    task: Ref | None = None
    duration: list[Constraint] = field(default_factory=list)
    conditions: list[Condition] = field(default_factory=list)
    subtasks: list[tuple[Token | None, Subtask]] = field(default_factory=list)
    chain: list[Constraint] = field(default_factory=list)
    orderings: list[Constraint] = field(default_factory=list)
    constraints: list[Constraint] = field(default_factory=list)


_COMPARISONS: dict[str, OpName] = {"=": "==", "<": "<", "<=": "<=", ">": ">", ">=": ">="}
_ARITH: dict[str, OpName] = {"+": "+", "*": "*", "/": "/", "-": "-"}
_EFFECT_OPS: dict[str, EffectOp] = {"assign": ":=", "increase": ":+=", "decrease": ":-="}
_AT_START = Interval(START, START)
_AT_END = Interval(END, END)
_OVER_ALL = Interval(START, END, True, True)


def _children(tree: Tree[Token]) -> list[Node]:
    return list(tree.children)


def _trees(tree: Tree[Token]) -> list[Tree[Token]]:
    return [c for c in tree.children if isinstance(c, Tree)]


class _Reader:
    """Walks lark's trees (one per file) into model pieces with placeholder names, then
    gives every name its model spelling."""

    def __init__(self) -> None:
        self.file = "<string>"
        self.diagnostics: list[Diagnostic] = []
        self.symbols: dict[str, dict[str, _Symbol]] = {}
        self.types: dict[str, _TypeInfo] = {}
        self.implicit: dict[str, _Symbol] = {}
        self.eithers: dict[str, tuple[list[str], Span | None, bool]] = {}
        self.predicates: list[StateVar] = []
        self.functions: list[StateVar] = []
        self.tasks: list[TaskDecl] = []
        self.actions: list[Chronicle] = []
        self.methods: list[Chronicle] = []
        self.constants: list[ObjectDecl] = []
        self.objects: list[ObjectDecl] = []
        self.init: list[Effect] = []
        self.goals: list[Condition] = []
        self.htn: _Network | None = None
        self.scopes: list[str] = []  # variable namespaces, in order
        self.label_scopes: list[str] = []
        self.problem_scopes: set[str] = set()
        # the chronicle being read
        self.scope = "var0"
        self.label_scope = "label0"
        self.durative = False
        self.labels = False  # reading an ordering or a method's constraints

    # -- positions and errors ---------------------------------------------------

    def span(self, node: Node) -> Span | None:
        return span_of(self.file, node)

    def head_span(self, name: Token, tree: Tree[Token]) -> Span | None:
        """From a name to the end of its ``( ... )``: where a caret under the name goes."""
        start, whole = self.span(name), self.span(tree)
        if start is None or whole is None:
            return start or whole
        return Span(self.file, start.line, start.column, whole.end_line, whole.end_column)

    def error(self, span: Span | None, message: str, hint: str | None = None) -> None:
        self.diagnostics.append(Diagnostic(span, message, hint))

    def unsupported(self, node: Node, what: str, hint: str | None = None) -> None:
        self.error(self.span(node), f"{what} has no chronicle form", hint)

    # -- symbols ----------------------------------------------------------------

    def symbol(self, namespace: str, token: Token) -> str:
        """The placeholder of a name (case-insensitive); the first spelling is kept."""
        text = str(token)
        key = text.lower()
        table = self.symbols.setdefault(namespace, {})
        if key not in table:
            table[key] = _Symbol(text, self.span(token))
        return _ph(namespace, key)

    def var(self, token: Token) -> Ref:
        text = str(token)[1:]
        if self.durative and text.lower() == "duration":
            return Ref("duration", (), self._var_span(token))
        key = text.lower()
        table = self.symbols.setdefault(self.scope, {})
        if key not in table:
            table[key] = _Symbol(text, self._var_span(token))
        return Ref(_ph(self.scope, key), (), self._var_span(token))

    def _var_span(self, token: Token) -> Span | None:
        span = self.span(token)
        if span is None:
            return None
        return Span(span.file, span.line, span.column + 1, span.end_line, span.end_column)

    def new_scope(self, *, problem: bool = False) -> None:
        index = len(self.scopes) + 1
        self.scope = f"var{index}"
        self.label_scope = f"label{index}"
        self.scopes.append(self.scope)
        self.label_scopes.append(self.label_scope)
        self.symbols.setdefault(self.scope, {})
        self.symbols.setdefault(self.label_scope, {})
        if problem:
            self.problem_scopes.add(self.scope)

    # -- files ------------------------------------------------------------------

    def read(self, tree: Tree[Token], filename: str) -> None:
        self.file = filename
        for definition in _trees(tree):
            _name, *items = _children(definition)
            if definition.data == "domain":
                for item in items:
                    self.domain_item(cast(Tree[Token], item))
            else:
                for item in items:
                    self.problem_item(cast(Tree[Token], item))

    def domain_item(self, item: Tree[Token]) -> None:
        kind = item.data
        if kind == "requirements":
            return
        if kind == "types":
            self.type_list(cast(Tree[Token], item.children[0]))
        elif kind == "constants":
            self.constants.extend(self.object_list(cast(Tree[Token], item.children[0])))
        elif kind == "predicates":
            for skeleton in _trees(item):
                self.predicates.append(self.skeleton(skeleton, BOOL, Lit(False)))
        elif kind == "functions":
            self.function_list(item)
        elif kind == "task":
            self.task(item)
        elif kind in ("action", "durative_action"):
            self.action(item, durative=kind == "durative_action")
        elif kind in ("method", "durative_method"):
            self.method(item, durative=kind == "durative_method")
        else:
            self.unsupported_section(item, "domain")

    def problem_item(self, item: Tree[Token]) -> None:
        kind = item.data
        if kind in ("requirements", "problem_domain"):
            return
        if kind == "objects":
            self.objects.extend(self.object_list(cast(Tree[Token], item.children[0])))
        elif kind == "init":
            for element in item.children:
                self.init_element(element, _AT_START)
        elif kind == "goal":
            self.durative = False
            self.new_scope(problem=True)
            gd = item.children[0]
            for expr in self.conjuncts(gd):
                self.goals.append(Condition(_AT_END, expr, expr.span))
        elif kind == "htn":
            self.problem_htn(item)
        else:
            self.unsupported_section(item, "problem")

    def unsupported_section(self, item: Tree[Token], where: str) -> None:
        keyword = cast(Token, item.children[0])
        name = str(keyword).lower()
        span = self.span(keyword)
        if name == ":constraints":
            self.error(
                span,
                f"PDDL3 trajectory constraints (':constraints' in a {where}) have no "
                "chronicle form",
                "state them as conditions of the goal or of the methods instead",
            )
        elif name == ":metric":
            self.error(
                span,
                "a plan metric (':metric') has no chronicle form",
                "remove it: hanml plans without an optimisation criterion",
            )
        elif name == ":derived":
            self.error(span, "derived predicates (':derived') have no chronicle form")
        elif name in (":durative-action", ":action", ":method", ":task") and where == "problem":
            self.error(span, f"'{keyword}' belongs in a domain, not in a problem")
        else:
            known = (
                ":requirements :types :constants :predicates :functions :task :action "
                ":durative-action :method :durative-method"
                if where == "domain"
                else ":domain :requirements :objects :htn :init :goal"
            )
            self.error(span, f"unknown {where} section '{keyword}'", f"the sections are {known}")

    # -- types and typed lists ---------------------------------------------------

    def typed(self, tree: Tree[Token]) -> list[tuple[Token, Tree[Token] | None]]:
        """A typed list: each name or variable with its ``- type`` (None: untyped)."""
        out: list[tuple[Token, Tree[Token] | None]] = []
        pending: list[Token] = []
        for child in tree.children:
            if isinstance(child, Token):
                pending.append(child)
                continue
            spec = cast(Tree[Token], child.children[-1])
            if not pending:
                self.error(self.span(child), "'-' with no name before it", "write 'a b - type'")
            out.extend((name, spec) for name in pending)
            pending = []
        out.extend((name, None) for name in pending)
        return out

    def type_ref(self, spec: Tree[Token] | None, *, variable: bool) -> ObjectType:
        """The type of a typed-list entry; ``either`` is widened (see :meth:`assign_eithers`)."""
        if spec is None:
            return ObjectType(ROOT_TYPE)
        if spec.data == "simple_type":
            token = cast(Token, spec.children[0])
            return ObjectType(self.type_name(token), self.span(token))
        alternatives = [cast(Token, t) for t in spec.children]
        keys = [str(t).lower() for t in alternatives]
        for alternative in alternatives:
            self.type_name(alternative)
        placeholder = _ph("either", "|".join(keys) + ("|var" if variable else ""))
        self.eithers[placeholder] = (keys, self.span(spec), variable)
        return ObjectType(placeholder, self.span(spec))

    def type_name(self, token: Token) -> str:
        if str(token).lower() == ROOT_TYPE:
            return ROOT_TYPE
        return self.symbol("type", token)

    def type_list(self, tree: Tree[Token]) -> None:
        for name, spec in self.typed(tree):
            key = str(name).lower()
            if key == ROOT_TYPE:
                continue
            parent: str | None = None
            parent_token: Token | None = None
            if spec is not None and spec.data == "either_type":
                self.error(
                    self.span(spec),
                    f"type '{name}' has several parents (either): the chronicle model has "
                    "single inheritance",
                    "give each type one parent",
                )
            elif spec is not None:
                parent_token = cast(Token, spec.children[0])
                parent = str(parent_token).lower()
                if parent == ROOT_TYPE:
                    parent, parent_token = None, None
            self.symbol("type", name)
            if parent_token is not None:
                self.symbol("type", parent_token)
            self.declare_type(name, parent, parent_token)

    def declare_type(self, name: Token, parent: str | None, parent_token: Token | None) -> None:
        key = str(name).lower()
        parent_span = self.span(parent_token) if parent_token is not None else None
        info = self.types.get(key)
        if info is None:
            self.types[key] = _TypeInfo(str(name), self.span(name), parent, parent_span)
        elif parent is None or parent == info.parent:
            pass  # declared again with the same parent (or none): accepted
        elif info.parent is None:
            info.parent, info.parent_span = parent, parent_span
        else:
            first = self.types[info.parent].spelling if info.parent in self.types else info.parent
            where = f" at {info.parent_span}" if info.parent_span else ""
            self.error(
                parent_span,
                f"type '{name}' declared with parent '{parent_token}', but it already has "
                f"parent '{first}'{where}",
                "the chronicle model has single inheritance: a type has one parent",
            )
        if parent is not None and parent not in self.types and parent_token is not None:
            self.implicit.setdefault(parent, _Symbol(str(parent_token), parent_span))

    def object_list(self, tree: Tree[Token]) -> list[ObjectDecl]:
        out = []
        for name, spec in self.typed(tree):
            if spec is not None and spec.data == "either_type":
                self.error(
                    self.span(spec),
                    f"object '{name}' has an 'either' type: an object has one type in the "
                    "chronicle model",
                )
                continue
            vtype = self.type_ref(spec, variable=False)
            out.append(ObjectDecl(self.symbol("object", name), vtype.name, self.span(name)))
        return out

    def params(self, tree: Tree[Token], *, variable: bool) -> tuple[Param, ...]:
        out = []
        for name, spec in self.typed(tree):
            ref = self.var(name)
            out.append(Param(ref.name, self.type_ref(spec, variable=variable), ref.span))
        return tuple(out)

    def skeleton(self, tree: Tree[Token], vtype: ValueType, default: Expr | None) -> StateVar:
        name = cast(Token, tree.children[0])
        self.new_scope()
        params = self.params(cast(Tree[Token], tree.children[1]), variable=False)
        return StateVar(self.symbol("sv", name), params, vtype, default, self.span(name))

    def function_list(self, item: Tree[Token]) -> None:
        pending: list[Tree[Token]] = []
        for child in _trees(item):
            if child.data == "skeleton":
                pending.append(child)
                continue
            spec = cast(Tree[Token], child.children[-1])
            vtype: ValueType = RealType()
            if spec.data == "either_type":
                self.error(self.span(spec), "a function cannot have an 'either' type")
            else:
                token = cast(Token, spec.children[0])
                if str(token).lower() not in ("number", "float", "int", "integer"):
                    vtype = self.type_ref(spec, variable=False)
            self.functions.extend(self.skeleton(s, vtype, None) for s in pending)
            pending = []
        self.functions.extend(self.skeleton(s, RealType(), None) for s in pending)

    # -- tasks and chronicles ------------------------------------------------------

    def keys(self, trees: Sequence[Node], owner: str) -> dict[str, Tree[Token]]:
        """The ``:key value`` pairs of a definition; a key given twice is an error."""
        out: dict[str, Tree[Token]] = {}
        for key in trees:
            tree = cast(Tree[Token], key)
            if tree.data == "other_key":
                keyword = cast(Token, tree.children[0])
                self.error(
                    self.span(keyword),
                    f"unknown key '{keyword}' in {owner}",
                    _KEY_HINTS.get(owner.split()[0]),
                )
                continue
            name = "subtasks" if tree.data == "ordered_subtasks" else tree.data
            if name in out:
                self.error(self.span(tree), f"{owner} has two '{_KEY_WORDS[name]}' keys")
                continue
            out[name] = tree
        return out

    def task(self, item: Tree[Token]) -> None:
        name = cast(Token, item.children[0])
        keys = self.keys(item.children[1:], f"task '{name}'")
        self.new_scope()
        params: tuple[Param, ...] = ()
        if "parameters" in keys:
            params = self.params(cast(Tree[Token], keys["parameters"].children[0]), variable=False)
        for key in ("precondition", "effect_key"):
            if key in keys:
                self.unsupported(
                    keys[key],
                    "a task's precondition or effect",
                    "put it on the methods (or the actions) instead",
                )
        self.tasks.append(TaskDecl(self.symbol("task", name), params, self.span(name)))

    def action(self, item: Tree[Token], *, durative: bool) -> None:
        name = cast(Token, item.children[0])
        keys = self.keys(item.children[1:], f"action '{name}'")
        self.new_scope()
        self.durative = durative
        params: tuple[Param, ...] = ()
        if "parameters" in keys:
            params = self.params(cast(Tree[Token], keys["parameters"].children[0]), variable=True)
        constraints: list[Constraint] = []
        conditions: list[Condition] = []
        effects: list[Effect] = []
        if durative:
            if "duration" in keys:
                constraints.extend(self.duration(keys["duration"]))
            else:
                self.error(
                    self.span(name),
                    f"durative action '{name}' has no ':duration'",
                    "add e.g. ':duration (= ?duration 5)'",
                )
            if "condition" in keys:
                conditions.extend(self.da_conditions(keys["condition"].children[0]))
            if "da_effect_key" in keys:
                effects.extend(self.da_effects(keys["da_effect_key"].children[0], (), ()))
        else:
            if "precondition" in keys:
                gd = keys["precondition"].children[0]
                conditions.extend(Condition(_AT_START, e, e.span) for e in self.conjuncts(gd))
            if "effect_key" in keys:
                effects.extend(
                    self.effects(keys["effect_key"].children[0], _AT_END, _AT_START, (), ())
                )
        self.actions.append(
            Chronicle(
                kind="action",
                name=self.symbol("action", name),
                params=params,
                constraints=tuple(constraints),
                conditions=tuple(conditions),
                effects=tuple(effects),
                span=self.span(name),
            )
        )
        self.durative = False

    def method(self, item: Tree[Token], *, durative: bool) -> None:
        name = cast(Token, item.children[0])
        keys = self.keys(item.children[1:], f"method '{name}'")
        self.new_scope()
        self.durative = durative
        network = self.network(keys)
        if "method_task" in keys:
            task_tree = keys["method_task"]
            head = cast(Token, task_tree.children[0])
            args = tuple(self.term(t) for t in task_tree.children[1:])
            network.task = Ref(self.symbol("call", head), args, self.head_span(head, task_tree))
        else:
            self.error(
                self.span(name),
                f"method '{name}' has no ':task'",
                "add e.g. ':task (deliver ?p ?l)'",
            )
        self.methods.append(
            Chronicle(
                kind="method",
                name=self.symbol("method", name),
                params=network.params,
                task=network.task,
                constraints=self.ordered_constraints(network),
                conditions=tuple(network.conditions),
                subtasks=tuple(s for _, s in network.subtasks),
                span=self.span(name),
            )
        )
        self.durative = False

    def problem_htn(self, item: Tree[Token]) -> None:
        if self.htn is not None:
            self.error(self.span(item), "the problem has two ':htn' sections")
            return
        keys = self.keys(item.children, "the ':htn' section")
        self.new_scope(problem=True)
        self.durative = False
        self.htn = self.network(keys)

    @staticmethod
    def ordered_constraints(network: _Network) -> tuple[Constraint, ...]:
        return (*network.duration, *network.chain, *network.orderings, *network.constraints)

    def network(self, keys: dict[str, Tree[Token]]) -> _Network:
        network = _Network()
        if "parameters" in keys:
            network.params = self.params(
                cast(Tree[Token], keys["parameters"].children[0]), variable=True
            )
        if "duration" in keys:
            network.duration.extend(self.duration(keys["duration"]))
        if "precondition" in keys:
            gd = keys["precondition"].children[0]
            network.conditions.extend(Condition(_AT_START, e, e.span) for e in self.conjuncts(gd))
        if "condition" in keys:
            network.conditions.extend(self.da_conditions(keys["condition"].children[0]))
        if "subtasks" in keys:
            tree = keys["subtasks"]
            self.subtasks(cast(Tree[Token], tree.children[-1]), network)
            if tree.data == "ordered_subtasks":
                labelled = [s for _, s in network.subtasks]
                for a, b in itertools.pairwise(labelled):
                    first, second = Ref(a.label or "", (), a.span), Ref(b.label or "", (), b.span)
                    network.chain.append(self.before(first, second, b.span))
        if "ordering" in keys:
            self.orderings(keys["ordering"].children[0], network)
        if "constraints" in keys:
            gd = keys["constraints"].children[0]
            self.labels = True
            network.constraints.extend(Constraint(e, e.span) for e in self.conjuncts(gd))
            self.labels = False
        return network

    def duration(self, key: Tree[Token]) -> list[Constraint]:
        gd = key.children[0]
        if isinstance(gd, Tree) and gd.data == "gd_empty":
            return []
        return [Constraint(self.gd(gd), self.span(gd))]

    # -- task networks -----------------------------------------------------------

    def subtasks(self, tree: Tree[Token], network: _Network) -> None:
        items: list[Tree[Token]]
        if tree.data == "no_subtasks":
            items = []
        elif tree.data == "subtask_list":
            items = _trees(tree)
        else:
            items = [tree]
        raw: list[tuple[Token | None, Token, list[Node], Tree[Token]]] = []
        for sub in items:
            if sub.data == "labelled_subtask":
                given = cast(Token, sub.children[0])
                raw.append((given, cast(Token, sub.children[1]), list(sub.children[2:]), sub))
            else:
                raw.append((None, cast(Token, sub.children[0]), list(sub.children[1:]), sub))
        labels = self.symbols[self.label_scope]
        explicit = {str(t).lower() for t, *_ in raw if t is not None}
        for index, (label, name, args, _tree) in enumerate(raw):
            if label is None:
                text = generated_label(index)
                while text.lower() in explicit or text.lower() in labels:
                    text += "_"
                key = text.lower()
                labels[key] = _Symbol(text, None)
                placeholder = _ph(self.label_scope, key)
            else:
                placeholder = self.symbol(self.label_scope, label)
            task = self.symbol("call", name)
            subtask = Subtask(placeholder, task, tuple(self.term(a) for a in args), self.span(name))
            network.subtasks.append((label, subtask))

    def before(self, a: Ref, b: Ref, span: Span | None) -> Constraint:
        """``(< a b)``: ``end(a) < start(b)``."""
        first = Ref("end", (a,), a.span)
        second = Ref("start", (b,), b.span)
        return Constraint(Op("<", (first, second), span), span)

    def orderings(self, tree: Node, network: _Network) -> None:
        assert isinstance(tree, Tree)
        if tree.data == "no_orders":
            return
        items = _trees(tree) if tree.data == "order_list" else [tree]
        for order in items:
            comp, left, right = order.children
            op = str(cast(Tree[Token], comp).children[0])
            span = self.span(order)
            (a, bare_a), (b, bare_b) = self.order_point(left), self.order_point(right)
            if bare_a and bare_b:
                assert isinstance(a, Ref) and isinstance(b, Ref)
                if op == "<":
                    network.orderings.append(self.before(a, b, span))
                elif op == ">":
                    network.orderings.append(self.before(b, a, span))
                else:
                    self.error(
                        span,
                        f"'({op} {_source_name(left)} {_source_name(right)})' orders nothing",
                        "write '(< a b)': a ends before b starts",
                    )
                continue
            ea = Ref("end", (a,), a.span) if bare_a else a
            eb = Ref("start", (b,), b.span) if bare_b else b
            network.orderings.append(Constraint(Op(_COMPARISONS[op], (ea, eb), span), span))

    def order_point(self, node: Node) -> tuple[Expr, bool]:
        """A bare label (and True), or a timepoint expression (and False)."""
        if isinstance(node, Tree) and node.data == "f_name":
            token = cast(Token, node.children[0])
            return Ref(self.symbol(self.label_scope, token), (), self.span(token)), True
        return self.fexp(node, labels=True), False

    # -- formulas ----------------------------------------------------------------

    def term(self, node: Node) -> Ref:
        token = cast(Token, node)
        if token.type == "VARIABLE":
            return self.var(token)
        return Ref(self.symbol("object", token), (), self.span(token))

    def atom(self, tree: Tree[Token]) -> Ref:
        head = cast(Token, tree.children[0])
        args = tuple(self.term(t) for t in tree.children[1:])
        return Ref(self.symbol("sv", head), args, self.head_span(head, tree))

    def conjuncts(self, node: Node) -> list[Expr]:
        """A formula as a list of conjuncts (its top-level ``and`` split, ``()`` empty)."""
        assert isinstance(node, Tree)
        if node.data == "gd_empty":
            return []
        if node.data == "gd_and":
            return [e for child in node.children for e in self.conjuncts(child)]
        return [self.gd(node)]

    def gd(self, node: Node) -> Expr:
        assert isinstance(node, Tree)
        kind, span = node.data, self.span(node)
        if kind == "atom":
            return self.atom(node)
        if kind == "gd_empty":
            return Lit(True, span)
        if kind in ("gd_and", "gd_or"):
            op: OpName = "and" if kind == "gd_and" else "or"
            items = [self.gd(c) for c in node.children]
            if not items:
                return Lit(kind == "gd_and", span)
            return _chain(op, items, span)
        if kind == "gd_not":
            return Op("not", (self.gd(node.children[0]),), span)
        if kind == "gd_imply":
            return Op("implies", (self.gd(node.children[0]), self.gd(node.children[1])), span)
        if kind in ("gd_forall", "gd_exists"):
            params = self.params(cast(Tree[Token], node.children[0]), variable=True)
            body = self.gd(node.children[1])
            return Quant("forall" if kind == "gd_forall" else "exists", params, (body,), span)
        if kind == "gd_compare":
            comp, left, right = node.children
            op = _COMPARISONS[str(cast(Tree[Token], comp).children[0])]
            return Op(op, (self.fexp(left), self.fexp(right)), span)
        raise AssertionError(kind)  # pragma: no cover - the grammar has no other

    def fexp(self, node: Node, *, labels: bool = False) -> Expr:
        """A numeric (or object) expression. In an ordering or a method's constraints,
        ``(start t)`` and ``(end t)`` are the timepoints of the subtask labelled t."""
        assert isinstance(node, Tree)
        kind, span = node.data, self.span(node)
        labels = labels or self.labels
        if kind == "f_apply" and labels and len(node.children) == 2:
            head, arg = node.children
            if str(head).lower() in ("start", "end") and cast(Token, arg).type == "NAME":
                label = Ref(self.symbol(self.label_scope, cast(Token, arg)), (), self.span(arg))
                return Ref(str(head).lower(), (label,), span)
        if kind == "f_number":
            return _number(str(node.children[0]), span)
        if kind == "f_variable":
            return self.var(cast(Token, node.children[0]))
        if kind == "f_name":
            return self.term(node.children[0])
        if kind == "f_apply":
            return self.atom(node)
        op_token = cast(Token, node.children[0])
        args = [self.fexp(c, labels=labels) for c in node.children[1:]]
        if kind == "f_minus" and len(args) == 1:
            return Op("neg", (args[0],), span)
        return _chain(_ARITH[str(op_token)], args, span)

    def da_conditions(self, node: Node) -> list[Condition]:
        assert isinstance(node, Tree)
        kind = node.data
        if kind == "da_empty":
            return []
        if kind == "da_and":
            return [c for child in node.children for c in self.da_conditions(child)]
        if kind == "da_forall":
            params = self.params(cast(Tree[Token], node.children[0]), variable=True)
            return [
                replace(c, expr=Quant("forall", params, (c.expr,), c.span))
                for c in self.da_conditions(node.children[1])
            ]
        timing, gd = node.children
        interval = _TIMINGS[" ".join(str(timing).lower().split())]
        return [Condition(interval, e, e.span) for e in self.conjuncts(gd)]

    def effects(
        self,
        node: Node,
        interval: Interval,
        when_at: Interval,
        forall: tuple[Param, ...],
        when: tuple[Condition, ...],
    ) -> list[Effect]:
        """The effects of an (untimed) effect formula, all at ``interval``; a ``when``
        condition holds at ``when_at``."""
        assert isinstance(node, Tree)
        kind, span = node.data, self.span(node)
        if kind == "eff_empty":
            return []
        if kind == "eff_and":
            return [
                e for c in node.children for e in self.effects(c, interval, when_at, forall, when)
            ]
        if kind == "eff_forall":
            params = self.params(cast(Tree[Token], node.children[0]), variable=True)
            return self.effects(node.children[1], interval, when_at, forall + params, when)
        if kind == "eff_when":
            cond = Condition(when_at, self.gd(node.children[0]), self.span(node.children[0]))
            return self.effects(node.children[1], interval, when_at, forall, (*when, cond))
        if kind in ("eff_add", "eff_delete"):
            target = self.atom(cast(Tree[Token], node.children[0]))
            value = Lit(kind == "eff_add")
            return [Effect(interval, target, ":=", value, forall, when, span)]
        op_tree, head, value_node = node.children
        op_token = cast(Token, cast(Tree[Token], op_tree).children[0])
        word = str(op_token).lower()
        if word not in _EFFECT_OPS:
            self.unsupported(op_token, f"'{op_token}'", "use 'assign', 'increase' or 'decrease'")
            return []
        target = self.f_head(cast(Tree[Token], head))
        return [
            Effect(interval, target, _EFFECT_OPS[word], self.fexp(value_node), forall, when, span)
        ]

    def f_head(self, tree: Tree[Token]) -> Ref:
        head = cast(Token, tree.children[0])
        args = tuple(self.term(t) for t in tree.children[1:])
        return Ref(self.symbol("sv", head), args, self.head_span(head, tree))

    def da_effects(
        self, node: Node, forall: tuple[Param, ...], when: tuple[Condition, ...]
    ) -> list[Effect]:
        assert isinstance(node, Tree)
        kind = node.data
        if kind == "daeff_empty":
            return []
        if kind == "daeff_and":
            return [e for c in node.children for e in self.da_effects(c, forall, when)]
        if kind == "daeff_forall":
            params = self.params(cast(Tree[Token], node.children[0]), variable=True)
            return self.da_effects(node.children[1], forall + params, when)
        if kind == "daeff_when":
            conditions = tuple(self.da_conditions(node.children[0]))
            return self.da_effects(node.children[1], forall, (*when, *conditions))
        timing, effect = node.children
        word = " ".join(str(timing).lower().split())
        if word == "over all":
            self.error(
                self.span(timing),
                "an effect happens 'at start' or 'at end', not 'over all'",
                "continuous effects have no chronicle form",
            )
            return []
        interval = _TIMINGS[word]
        return self.effects(effect, interval, interval, forall, when)

    # -- problem ---------------------------------------------------------------------

    def init_element(self, node: Node, interval: Interval) -> None:
        assert isinstance(node, Tree)
        kind, span = node.data, self.span(node)
        if kind == "init_timed":
            _, time, element = node.children
            point = _number(str(time), self.span(time))
            self.init_element(element, Interval(point, point))
            return
        if kind in ("init_atom", "init_not"):
            head = cast(Token, node.children[0])
            args = tuple(self.term(t) for t in node.children[1:])
            target = Ref(self.symbol("sv", head), args, self.head_span(head, node))
            self.init.append(Effect(interval, target, ":=", Lit(kind == "init_atom"), span=span))
            return
        _, head_tree, value = node.children
        target = self.f_head(cast(Tree[Token], head_tree))
        token = cast(Token, value)
        expr: Expr
        if token.type == "NUMBER":
            expr = _number(str(token), self.span(token))
        else:
            expr = Ref(self.symbol("object", token), (), self.span(token))
        self.init.append(Effect(interval, target, ":=", expr, span=span))

    # -- the model ---------------------------------------------------------------------

    def model(self) -> Model:
        names, spellings = self.assign_names()
        self.assign_eithers(names)
        types = [
            TypeDecl(
                _ph("type", key),
                None if info.parent is None else _ph("type", info.parent),
                info.span,
            )
            for key, info in self.types.items()
        ]
        types += [
            TypeDecl(_ph("type", key), None, s.span)
            for key, s in self.implicit.items()
            if key not in self.types
        ]
        domain = Domain(
            types=tuple(types),
            fluents=(*self.predicates, *self.functions),
            tasks=tuple(self.tasks),
            actions=tuple(self.actions),
            methods=tuple(self.methods),
            objects=tuple(self.constants),
        )
        htn = self.htn or _Network()
        init = Chronicle(
            kind="initial",
            name="initial",
            variables=htn.params,
            constraints=self.ordered_constraints(htn),
            conditions=tuple(self.goals),
            effects=tuple(self.init),
            subtasks=tuple(s for _, s in htn.subtasks),
        )
        problem = Problem(objects=tuple(self.objects), init=init)
        model = cast(Model, _rewrite(Model(domain, problem), names))
        return replace(model, spellings=spellings)

    def assign_names(self) -> tuple[dict[str, str], dict[str, dict[str, str]]]:
        """Every placeholder's model name, and the spelling of every global model name,
        per kind."""
        names: dict[str, str] = {}
        spelled: dict[str, list[str]] = {}

        def keys_of(placeholders: Iterable[str]) -> list[str]:
            return [p.split("\0")[2] for p in placeholders]

        declared = {
            "type": [*self.types, *self.implicit],
            "sv": keys_of(v.name for v in (*self.predicates, *self.functions)),
            "task": keys_of(t.name for t in self.tasks),
            "action": keys_of(a.name for a in self.actions),
            "method": keys_of(m.name for m in self.methods),
            "object": keys_of(o.name for o in (*self.constants, *self.objects)),
        }
        decls: dict[str, list[str]] = {}
        order: dict[str, list[str]] = {}
        for kind, keys in declared.items():
            table = self.symbols.get(kind, {})
            keys = list(dict.fromkeys([*keys, *table]))
            order[kind] = keys
            implicit = {k: s.spelling for k, s in self.implicit.items()} if kind == "type" else {}
            spelled[kind] = [table[k].spelling if k in table else implicit.get(k, k) for k in keys]
            decls[kind] = [sanitize(spelling) for spelling in spelled[kind]]
        given = model_names(decls)
        for kind, keys in order.items():
            for key, name in zip(keys, given[kind], strict=True):
                names[_ph(kind, key)] = name
        for key in self.symbols.get("call", {}):
            names[_ph("call", key)] = (
                names.get(_ph("task", key))
                or names.get(_ph("action", key))
                or sanitize(self.symbols["call"][key].spelling)
            )
        # what a variable would hide: one set for the domain's chronicles, one for the
        # problem's, shared (not copied) by every scope, so that this stays linear
        state_vars = {names[v.name] for v in (*self.predicates, *self.functions)}
        in_domain = {names[d.name] for d in self.constants} | state_vars
        in_problem = set(given["object"]) | state_vars
        no_labels: set[str] = set()
        for scope, labels in zip(self.scopes, self.label_scopes, strict=True):
            visible = in_problem if scope in self.problem_scopes else in_domain
            table = self.symbols.get(scope, {})
            local = local_names([sanitize(s.spelling) for s in table.values()], visible)
            names.update({_ph(scope, k): n for k, n in zip(table, local, strict=True)})
            table = self.symbols.get(labels, {})
            local = local_names([sanitize(s.spelling) for s in table.values()], no_labels, "label")
            names.update({_ph(labels, k): n for k, n in zip(table, local, strict=True)})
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
            return [*out, ROOT_TYPE]

        for placeholder, (keys, span, variable) in self.eithers.items():
            chains = [chain(k) for k in keys]
            common = next((t for t in chains[0] if all(t in c for c in chains)), ROOT_TYPE)
            if variable and common not in keys:
                self.error(
                    span,
                    "an 'either' type on a variable has no chronicle form: a variable has one type",
                    "use a common parent type, or one action or method per type",
                )
            names[placeholder] = ROOT_TYPE if common == ROOT_TYPE else names[_ph("type", common)]


_TIMINGS = {"at start": _AT_START, "at end": _AT_END, "over all": _OVER_ALL}

_KEY_WORDS = {
    "parameters": ":parameters",
    "precondition": ":precondition",
    "effect_key": ":effect",
    "da_effect_key": ":effect",
    "duration": ":duration",
    "condition": ":condition",
    "method_task": ":task",
    "subtasks": ":subtasks",
    "ordering": ":ordering",
    "constraints": ":constraints",
}

_KEY_HINTS = {
    "task": "a task has ':parameters' only",
    "action": "an action has ':parameters', ':precondition' and ':effect' (a durative one "
    "':duration', ':condition' and ':effect')",
    "method": "a method has ':parameters', ':task', ':precondition', ':subtasks' (or "
    "':ordered-subtasks'), ':ordering' and ':constraints'",
    "the": "':htn' has ':parameters', ':subtasks' (or ':ordered-subtasks'), ':ordering' and "
    "':constraints'",
}


def _source_name(node: Node) -> str:
    """The source text of a bare name in an ordering, for messages."""
    if isinstance(node, Tree) and node.children and isinstance(node.children[0], Token):
        return str(node.children[0])
    return "..."


def _number(text: str, span: Span | None) -> Lit:
    return Lit(Fraction(text), span) if "." in text else Lit(int(text), span)


def _chain(op: OpName, items: Sequence[Expr], span: Span | None) -> Expr:
    """``(op a b c)`` as the left-nested binary ``(a op b) op c``."""
    out = items[0]
    for item in items[1:]:
        out = Op(op, (out, item), span)
    return out


def _rewrite(node: object, names: dict[str, str]) -> object:
    """``node`` with every placeholder replaced by its model name."""
    if isinstance(node, str):
        return names.get(node, _fallback(node)) if node.startswith("\0") else node
    if isinstance(node, tuple):
        return tuple(_rewrite(item, names) for item in node)
    if is_dataclass(node) and not isinstance(node, type | Span):
        changes = {
            f.name: _rewrite(getattr(node, f.name), names)
            for f in fields(node)
            if f.init and f.name != "span"
        }
        return replace(cast(Any, node), **changes)
    return node


def _fallback(placeholder: str) -> str:
    """A name that got no spelling (a label written only in an ordering): its key."""
    return sanitize(placeholder.split("\0")[2])


# ----------------------------------------------------------------- syntax errors

_TERMINAL_WORDS = {
    "NAME": "a name",
    "VARIABLE": "a variable",
    "NUMBER": "a number",
    "KEYWORD": "a keyword",
    "TIMING": "'at start', 'at end' or 'over all'",
    "AT_TIME": "'at'",
    "ANY": "a value",
    "ARITH": "'+', '*' or '/'",
    "$END": "the end of the file",
}
_COMMENT = re.compile(r";[^\n]*")
_TIMING_HINT = "say when it holds: (at start ...), (at end ...) or (over all ...)"


def _expected(terminals: frozenset[str]) -> str:
    return describe(_parser(), terminals, _TERMINAL_WORDS)


def _word_at(text: str, offset: int) -> str:
    end = offset
    while end < len(text) and not text[end].isspace() and text[end] not in "();":
        end += 1
    return text[offset:end] or text[offset : offset + 1]


def _syntax_error(error: Unexpected, text: str, filename: str) -> Diagnostic:
    expected = error.expected
    if error.found is None:
        word = _word_at(text, error.offset)
        span = point(filename, error.line, error.column, len(word))
        hint = _TIMING_HINT if "TIMING" in expected else None
        return Diagnostic(span, f"unexpected {word!r}; expected {_expected(expected)}", hint)
    clean = blank(text, _COMMENT)
    if error.at_end:
        opened = unclosed(clean, "(", ")")
        if opened is not None:
            span = point(filename, *offset_position(text, opened))
            return Diagnostic(span, "'(' is never closed", "add ')' where this list ends")
        span = point(filename, *offset_position(text, max(len(clean.rstrip()) - 1, 0)))
        return Diagnostic(span, f"unexpected end of file; expected {_expected(expected)}")
    token = error.found
    found = str(token)
    span = point(filename, error.line, error.column, len(found))
    hint = None
    if token.type == "RPAR" and "RPAR" not in expected and token.start_pos is not None:
        closed = _closing_point(clean, token.start_pos)
        if closed is not None:
            (ol, oc), (cl, cc) = closed
            return Diagnostic(
                span,
                "unexpected ')': nothing is open here",
                f"the '(' at {ol}:{oc} is already closed at {cl}:{cc}: look for an extra ')' there",
            )
    if "TIMING" in expected:
        hint = _TIMING_HINT
    elif token.type == "LPAR" and "MINUS" in expected:
        hint = "a type follows '-' as a name: '?x - location' (or '- (either a b)')"
    elif token.type == "RPAR" and expected == {"LPAR", "NAME"}:
        hint = "a type name follows '-': '?x - location'"
    elif token.type == "NAME" and "VARIABLE" in expected and "NAME" not in expected:
        hint = f"variables start with '?': '?{found}'"
    return Diagnostic(span, f"unexpected {found!r}; expected {_expected(expected)}", hint)


def _closing_point(clean: str, offset: int) -> tuple[tuple[int, int], tuple[int, int]] | None:
    """For a ')' at ``offset`` that closes nothing: where the last top-level list opened
    and where it was closed."""
    depth, opened, closed = 0, 0, 0
    for index, char in enumerate(clean[:offset]):
        if char == "(":
            if depth == 0:
                opened = index
            depth += 1
        elif char == ")":
            depth -= 1
            if depth == 0:
                closed = index
    if depth != 0:
        return None
    return offset_position(clean, opened), offset_position(clean, closed)


# ------------------------------------------------------------------ entry points


def _tree(text: str, filename: str) -> Tree[Token]:
    return parse(_parser(), text, filename, _syntax_error)


def parse_text(text: str, filename: str = "<string>") -> Model:
    """Parse one HDDL file: a domain, a problem, or both (several ``define``\\ s)."""
    reader = _Reader()
    reader.read(_tree(text, filename), filename)
    return _finish(reader)


def parse_files(paths: Sequence[str | Path]) -> Model:
    """Read several HDDL files together, in order (a domain, then a problem)."""
    reader = _Reader()
    for path in paths:
        try:
            tree = _tree(read_source(path), str(path))
        except HanmlError as error:
            reader.diagnostics.extend(error.diagnostics)
            continue
        reader.read(tree, str(path))
    return _finish(reader)


def _finish(reader: _Reader) -> Model:
    model = reader.model()
    if reader.diagnostics:
        raise HanmlError(reader.diagnostics)
    return model
