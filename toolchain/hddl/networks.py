"""The HDDL reader's keyed definitions and task networks: a definition's ``:key value``
pairs, its parameters and ``:duration``, and a method's or the ``:htn``'s subtasks,
orderings and constraints (the part of :class:`~.reader.Reader` that reads them).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any, cast

from lark import Token, Tree

from toolchain.chronicles import model as m
from toolchain.hddl.formulas import AT_START, Formulas, conjuncts_of, expr
from toolchain.hddl.names import generated_label
from toolchain.hddl.symbols import Symbol, Symbols, ph

__all__ = ["Definitions", "Network"]


@dataclass
class Network:
    """What a method or the problem's ``:htn`` holds besides conditions and effects."""

    params: tuple[m.Param, ...] = ()
    duration: list[m.Constraint] = field(default_factory=list)
    conditions: list[m.Condition] = field(default_factory=list)
    subtasks: list[m.Subtask] = field(default_factory=list)
    chain: list[m.Constraint] = field(default_factory=list)
    orderings: list[m.Constraint] = field(default_factory=list)
    constraints: list[m.Constraint] = field(default_factory=list)

    def ordered_constraints(self) -> tuple[m.Constraint, ...]:
        """Always in this order: duration, orderings, the rest."""
        return (*self.duration, *self.chain, *self.orderings, *self.constraints)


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


def _source_name(node: Any) -> str:
    """The source text of a bare name in an ordering, for messages."""
    if isinstance(node, Tree) and node.children and isinstance(node.children[0], Token):
        return str(node.children[0])
    return "..."


class Definitions:
    """Reading keys, parameters and task networks (a base of the reader)."""

    s: Symbols
    formulas: Formulas

    def formula(self, tree: Any) -> Any:
        return self.formulas.transform(tree)

    def conjuncts(self, tree: Any) -> tuple[m.Expr, ...]:
        return conjuncts_of(self.formula(tree))

    def keys(self, trees: list[Any], owner: str) -> dict[str, Tree[Token]]:
        """The ``:key value`` pairs of a definition; a key given twice is an error."""
        out: dict[str, Tree[Token]] = {}
        for tree in cast(list[Tree[Token]], trees):
            if tree.data == "other_key":
                keyword = cast(Token, tree.children[0])
                hint = _KEY_HINTS.get(owner.split()[0])
                self.s.error(self.s.span(keyword), f"unknown key '{keyword}' in {owner}", hint)
                continue
            name = "subtasks" if tree.data == "ordered_subtasks" else tree.data
            if name in out:
                self.s.error(self.s.span(tree), f"{owner} has two '{_KEY_WORDS[name]}' keys")
                continue
            out[name] = tree
        return out

    def begin(
        self, tree: Tree[Token], what: str, *, durative: bool = False
    ) -> tuple[Token, dict[str, Tree[Token]]]:
        """A definition's name and keys, its scope opened."""
        name = cast(Token, tree.children[0])
        keys = self.keys(tree.children[1:], f"{what} '{name}'")
        self.s.new_scope(durative=durative)
        return name, keys

    def read_key(self, keys: dict[str, Tree[Token]], key: str) -> list[Any]:
        """The conditions or effects of a ``:condition`` or ``:effect`` key (none: [])."""
        return list(self.formula(keys[key].children[0])) if key in keys else []

    def preconditions(self, keys: dict[str, Tree[Token]]) -> list[m.Condition]:
        """``:precondition``: its conjuncts at ``[start]``."""
        if "precondition" not in keys:
            return []
        gd = keys["precondition"].children[0]
        return [m.Condition(AT_START, e, e.span) for e in self.conjuncts(gd)]

    def parameters(self, keys: dict[str, Tree[Token]], *, variable: bool) -> tuple[m.Param, ...]:
        if "parameters" not in keys:
            return ()
        typed = self.s.typed_tree(cast(Tree[Token], keys["parameters"].children[0]))
        return self.s.params(typed, variable=variable)

    @staticmethod
    def head(tree: Tree[Token]) -> tuple[Token, list[Token], Any]:
        """``(name term...)``: the name, the terms, and where the list is."""
        children = cast(list[Token], tree.children)
        return children[0], children[1:], tree.meta

    def duration(self, key: Tree[Token]) -> list[m.Constraint]:
        gd = key.children[0]
        if isinstance(gd, Tree) and gd.data == "gd_empty":
            return []
        return [m.Constraint(expr(self.formula(gd)), self.s.span(cast(Tree[Token], gd)))]

    # -- task networks -----------------------------------------------------------------

    def network(self, keys: dict[str, Tree[Token]]) -> Network:
        network = Network(self.parameters(keys, variable=True))
        if "duration" in keys:
            network.duration.extend(self.duration(keys["duration"]))
        network.conditions.extend(self.preconditions(keys))
        network.conditions.extend(self.read_key(keys, "condition"))
        if "subtasks" in keys:
            tree = keys["subtasks"]
            self.subtasks(cast(Tree[Token], tree.children[-1]), network)
            if tree.data == "ordered_subtasks":
                for a, b in itertools.pairwise(network.subtasks):
                    first = m.Ref(a.label or "", (), a.span)
                    second = m.Ref(b.label or "", (), b.span)
                    network.chain.append(_before(first, second, b.span))
        if "ordering" in keys:
            self.orderings(cast(Tree[Token], keys["ordering"].children[0]), network)
        if "constraints" in keys:
            self.s.labels = True
            gd = keys["constraints"].children[0]
            network.constraints.extend(m.Constraint(e, e.span) for e in self.conjuncts(gd))
            self.s.labels = False
        return network

    def subtasks(self, tree: Tree[Token], network: Network) -> None:
        if tree.data == "no_subtasks":
            items: list[Tree[Token]] = []
        elif tree.data == "subtask_list":
            items = cast(list[Tree[Token]], tree.children)
        else:
            items = [tree]
        calls: list[tuple[Token | None, list[Token]]] = []
        for sub in items:
            children = cast(list[Token], sub.children)
            labelled = sub.data == "labelled_subtask"
            calls.append((children[0], children[1:]) if labelled else (None, children))
        labels = self.s.tables[self.s.label_scope]
        explicit = {str(label).lower() for label, _ in calls if label is not None}
        for index, (label, (name, *args)) in enumerate(calls):
            if label is None:
                text = generated_label(index)
                while text.lower() in explicit or text.lower() in labels:
                    text += "_"
                labels[text.lower()] = Symbol(text, None)
                placeholder = ph(self.s.label_scope, text.lower())
            else:
                placeholder = self.s.symbol(self.s.label_scope, label)
            task = self.s.symbol("call", name)
            terms = tuple(self.s.term(a) for a in args)
            network.subtasks.append(m.Subtask(placeholder, task, terms, self.s.span(name)))

    def orderings(self, tree: Tree[Token], network: Network) -> None:
        if tree.data == "no_orders":
            return
        orders = cast(list[Tree[Token]], tree.children if tree.data == "order_list" else [tree])
        for order in orders:
            comp, left, right = order.children
            op = str(cast(Tree[Token], comp).children[0])
            span = self.s.span(order)
            (a, bare_a), (b, bare_b) = self.order_point(left), self.order_point(right)
            if bare_a and bare_b:
                assert isinstance(a, m.Ref) and isinstance(b, m.Ref)
                if op in ("<", ">"):
                    first, second = (a, b) if op == "<" else (b, a)
                    network.orderings.append(_before(first, second, span))
                else:
                    self.s.error(
                        span,
                        f"'({op} {_source_name(left)} {_source_name(right)})' orders nothing",
                        "write '(< a b)': a ends before b starts",
                    )
                continue
            ea = m.Ref("end", (a,), a.span) if bare_a else a
            eb = m.Ref("start", (b,), b.span) if bare_b else b
            comparison = m.Op(_COMPARISONS[op], (ea, eb), span)
            network.orderings.append(m.Constraint(comparison, span))

    def order_point(self, node: Any) -> tuple[m.Expr, bool]:
        """A bare label (and True), or a timepoint expression (and False)."""
        if isinstance(node, Tree) and node.data == "f_name":
            return self.s.ref(self.s.label_scope, cast(Token, node.children[0])), True
        self.s.labels = True
        point = self.formula(node)
        self.s.labels = False
        return point, False


_COMPARISONS: dict[str, m.OpName] = {"=": "==", "<": "<", "<=": "<=", ">": ">", ">=": ">="}


def _before(a: m.Ref, b: m.Ref, span: m.Span | None) -> m.Constraint:
    """``(< a b)``: ``end(a) < start(b)``."""
    first = m.Ref("end", (a,), a.span)
    second = m.Ref("start", (b,), b.span)
    return m.Constraint(m.Op("<", (first, second), span), span)
