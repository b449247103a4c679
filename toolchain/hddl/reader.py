"""The HDDL reader's definitions: domain and problem sections, tasks, actions, methods and
task networks, one handler per grammar rule (a lark Interpreter: each definition opens
its scope, then reads its keys in a fixed order, its formulas by :mod:`.formulas`).

What the reader holds at the end (:class:`Reader`, then :meth:`Reader.model`) is the model
with placeholder names; :mod:`.symbols` gives them their model names.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace
from typing import Any, cast

from lark import Token, Tree
from lark.visitors import Interpreter

from toolchain.chronicles import model as m
from toolchain.hddl.formulas import AT_END, AT_START, Formulas, conjuncts_of, expr
from toolchain.hddl.names import generated_label
from toolchain.hddl.symbols import Symbol, Symbols, TypeInfo, key_of, ph, rewrite

__all__ = ["Reader"]


@dataclass
class _Network:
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

_SECTIONS = {
    "domain": ":requirements :types :constants :predicates :functions :task :action "
    ":durative-action :method :durative-method",
    "problem": ":domain :requirements :objects :htn :init :goal",
}


def _source_name(node: Any) -> str:
    """The source text of a bare name in an ordering, for messages."""
    if isinstance(node, Tree) and node.children and isinstance(node.children[0], Token):
        return str(node.children[0])
    return "..."


@dataclass
class _Read:
    """What the files declared so far, in order."""

    predicates: list[m.StateVar] = field(default_factory=list)
    functions: list[m.StateVar] = field(default_factory=list)
    tasks: list[m.TaskDecl] = field(default_factory=list)
    actions: list[m.Chronicle] = field(default_factory=list)
    methods: list[m.Chronicle] = field(default_factory=list)
    constants: list[m.ObjectDecl] = field(default_factory=list)
    objects: list[m.ObjectDecl] = field(default_factory=list)
    init: list[m.Effect] = field(default_factory=list)
    goals: list[m.Condition] = field(default_factory=list)
    htn: _Network | None = None


class Reader(Interpreter[Token, None]):
    """Reads lark's trees (one per file) into model pieces with placeholder names."""

    def __init__(self) -> None:
        self.s = Symbols()
        self.formulas = Formulas(self.s)
        self.where = "domain"
        self.out = _Read()

    def read(self, tree: Tree[Token], filename: str) -> None:
        self.s.file = filename
        self.visit(tree)

    def formula(self, tree: Any) -> Any:
        return self.formulas.transform(tree)

    def conjuncts(self, tree: Any) -> tuple[m.Expr, ...]:
        return conjuncts_of(self.formula(tree))

    # -- files and sections ---------------------------------------------------------

    def start(self, tree: Tree[Token]) -> None:
        self.visit_children(tree)

    def domain(self, tree: Tree[Token]) -> None:
        self.where = "domain"
        self.visit_children(tree)

    def problem(self, tree: Tree[Token]) -> None:
        self.where = "problem"
        self.visit_children(tree)

    def requirements(self, tree: Tree[Token]) -> None:
        pass

    def problem_domain(self, tree: Tree[Token]) -> None:
        pass

    def unsupported(self, tree: Tree[Token]) -> None:
        keyword = cast(Token, tree.children[0])
        name, where, span = str(keyword).lower(), self.where, self.s.span(keyword)
        if name == ":constraints":
            self.s.error(
                span,
                f"PDDL3 trajectory constraints (':constraints' in a {where}) have no "
                "chronicle form",
                "state them as conditions of the goal or of the methods instead",
            )
        elif name == ":metric":
            self.s.error(
                span,
                "a plan metric (':metric') has no chronicle form",
                "remove it: hanml plans without an optimisation criterion",
            )
        elif name == ":derived":
            self.s.error(span, "derived predicates (':derived') have no chronicle form")
        elif name in (":durative-action", ":action", ":method", ":task") and where == "problem":
            self.s.error(span, f"'{keyword}' belongs in a domain, not in a problem")
        else:
            hint = f"the sections are {_SECTIONS[where]}"
            self.s.error(span, f"unknown {where} section '{keyword}'", hint)

    # -- types, objects, state variables ----------------------------------------------

    def types(self, tree: Tree[Token]) -> None:
        for name, spec in self.s.typed_tree(cast(Tree[Token], tree.children[0])):
            if str(name).lower() == m.ROOT_TYPE:
                continue
            parent: Token | None = None
            if spec is not None and spec.either:
                self.s.error(
                    spec.span,
                    f"type '{name}' has several parents (either): the chronicle model has "
                    "single inheritance",
                    "give each type one parent",
                )
            elif spec is not None and str(spec.names[0]).lower() != m.ROOT_TYPE:
                parent = spec.names[0]
            self.s.symbol("type", name)
            if parent is not None:
                self.s.symbol("type", parent)
            self.declare_type(name, parent)

    def declare_type(self, name: Token, parent_token: Token | None) -> None:
        key = str(name).lower()
        parent = None if parent_token is None else str(parent_token).lower()
        parent_span = self.s.span(parent_token) if parent_token is not None else None
        types = self.s.types
        info = types.get(key)
        if info is None:
            types[key] = TypeInfo(str(name), self.s.span(name), parent, parent_span)
        elif parent is None or parent == info.parent:
            pass  # declared again with the same parent (or none): accepted
        elif info.parent is None:
            info.parent, info.parent_span = parent, parent_span
        else:
            first = types[info.parent].spelling if info.parent in types else info.parent
            where = f" at {info.parent_span}" if info.parent_span else ""
            self.s.error(
                parent_span,
                f"type '{name}' declared with parent '{parent_token}', but it already has "
                f"parent '{first}'{where}",
                "the chronicle model has single inheritance: a type has one parent",
            )
        if parent is not None and parent not in types and parent_token is not None:
            self.s.implicit.setdefault(parent, Symbol(str(parent_token), parent_span))

    def object_list(self, tree: Tree[Token]) -> list[m.ObjectDecl]:
        out = []
        for name, spec in self.s.typed_tree(cast(Tree[Token], tree.children[0])):
            if spec is not None and spec.either:
                self.s.error(
                    spec.span,
                    f"object '{name}' has an 'either' type: an object has one type in the "
                    "chronicle model",
                )
                continue
            vtype = self.s.type_ref(spec, variable=False)
            out.append(m.ObjectDecl(self.s.symbol("object", name), vtype.name, self.s.span(name)))
        return out

    def constants(self, tree: Tree[Token]) -> None:
        self.out.constants.extend(self.object_list(tree))

    def objects(self, tree: Tree[Token]) -> None:
        self.out.objects.extend(self.object_list(tree))

    def skeleton(self, tree: Tree[Token], vtype: m.ValueType, default: m.Expr | None) -> m.StateVar:
        name = cast(Token, tree.children[0])
        self.s.new_scope()
        typed = self.s.typed_tree(cast(Tree[Token], tree.children[1]))
        params = self.s.params(typed, variable=False)
        return m.StateVar(self.s.symbol("sv", name), params, vtype, default, self.s.span(name))

    def predicates(self, tree: Tree[Token]) -> None:
        for skeleton in tree.children:
            self.out.predicates.append(
                self.skeleton(cast(Tree[Token], skeleton), m.BOOL, m.Lit(False))
            )

    def functions(self, tree: Tree[Token]) -> None:
        pending: list[Tree[Token]] = []
        for child in cast(list[Tree[Token]], tree.children):
            if child.data == "skeleton":
                pending.append(child)
                continue
            spec = self.s.spec(child)
            vtype: m.ValueType = m.RealType()
            if spec.either:
                self.s.error(spec.span, "a function cannot have an 'either' type")
            elif str(spec.names[0]).lower() not in ("number", "float", "int", "integer"):
                vtype = self.s.type_ref(spec, variable=False)
            self.out.functions.extend(self.skeleton(s, vtype, None) for s in pending)
            pending = []
        self.out.functions.extend(self.skeleton(s, m.RealType(), None) for s in pending)

    # -- tasks and chronicles ------------------------------------------------------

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

    def parameters(self, keys: dict[str, Tree[Token]], *, variable: bool) -> tuple[m.Param, ...]:
        if "parameters" not in keys:
            return ()
        typed = self.s.typed_tree(cast(Tree[Token], keys["parameters"].children[0]))
        return self.s.params(typed, variable=variable)

    def task(self, tree: Tree[Token]) -> None:
        name = cast(Token, tree.children[0])
        keys = self.keys(tree.children[1:], f"task '{name}'")
        self.s.new_scope()
        params = self.parameters(keys, variable=False)
        for key in ("precondition", "effect_key"):
            if key in keys:
                self.s.error(
                    self.s.span(keys[key]),
                    "a task's precondition or effect has no chronicle form",
                    "put it on the methods (or the actions) instead",
                )
        self.out.tasks.append(m.TaskDecl(self.s.symbol("task", name), params, self.s.span(name)))

    def action(self, tree: Tree[Token]) -> None:
        self.chronicle_of_action(tree, durative=False)

    def durative_action(self, tree: Tree[Token]) -> None:
        self.chronicle_of_action(tree, durative=True)

    def chronicle_of_action(self, tree: Tree[Token], *, durative: bool) -> None:
        name = cast(Token, tree.children[0])
        keys = self.keys(tree.children[1:], f"action '{name}'")
        self.s.new_scope(durative=durative)
        params = self.parameters(keys, variable=True)
        constraints: list[m.Constraint] = []
        conditions: list[m.Condition] = []
        effects: list[m.Effect] = []
        if durative:
            if "duration" in keys:
                constraints.extend(self.duration(keys["duration"]))
            else:
                self.s.error(
                    self.s.span(name),
                    f"durative action '{name}' has no ':duration'",
                    "add e.g. ':duration (= ?duration 5)'",
                )
            if "condition" in keys:
                conditions.extend(self.formula(keys["condition"].children[0]))
            if "da_effect_key" in keys:
                effects.extend(self.formula(keys["da_effect_key"].children[0]))
        else:
            if "precondition" in keys:
                gd = keys["precondition"].children[0]
                conditions.extend(m.Condition(AT_START, e, e.span) for e in self.conjuncts(gd))
            if "effect_key" in keys:
                effects.extend(self.formula(keys["effect_key"].children[0]))
        chronicle = m.Chronicle(
            kind="action",
            name=self.s.symbol("action", name),
            params=params,
            constraints=tuple(constraints),
            conditions=tuple(conditions),
            effects=tuple(effects),
            span=self.s.span(name),
        )
        self.out.actions.append(chronicle)
        self.s.durative = False

    def method(self, tree: Tree[Token]) -> None:
        self.chronicle_of_method(tree, durative=False)

    def durative_method(self, tree: Tree[Token]) -> None:
        self.chronicle_of_method(tree, durative=True)

    def chronicle_of_method(self, tree: Tree[Token], *, durative: bool) -> None:
        name = cast(Token, tree.children[0])
        keys = self.keys(tree.children[1:], f"method '{name}'")
        self.s.new_scope(durative=durative)
        network = self.network(keys)
        task: m.Ref | None = None
        if "method_task" in keys:
            task = self.formulas.apply("call", *self.head(keys["method_task"]))
        else:
            self.s.error(
                self.s.span(name),
                f"method '{name}' has no ':task'",
                "add e.g. ':task (deliver ?p ?l)'",
            )
        chronicle = m.Chronicle(
            kind="method",
            name=self.s.symbol("method", name),
            params=network.params,
            task=task,
            constraints=network.ordered_constraints(),
            conditions=tuple(network.conditions),
            subtasks=tuple(network.subtasks),
            span=self.s.span(name),
        )
        self.out.methods.append(chronicle)
        self.s.durative = False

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

    def network(self, keys: dict[str, Tree[Token]]) -> _Network:
        network = _Network(self.parameters(keys, variable=True))
        if "duration" in keys:
            network.duration.extend(self.duration(keys["duration"]))
        if "precondition" in keys:
            gd = keys["precondition"].children[0]
            network.conditions.extend(m.Condition(AT_START, e, e.span) for e in self.conjuncts(gd))
        if "condition" in keys:
            network.conditions.extend(self.formula(keys["condition"].children[0]))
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

    def subtasks(self, tree: Tree[Token], network: _Network) -> None:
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

    def orderings(self, tree: Tree[Token], network: _Network) -> None:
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

    # -- the problem ----------------------------------------------------------------------

    def init(self, tree: Tree[Token]) -> None:
        self.out.init.extend(self.formula(element) for element in tree.children)

    def goal(self, tree: Tree[Token]) -> None:
        self.s.new_scope(problem=True)
        for e in self.conjuncts(tree.children[0]):
            self.out.goals.append(m.Condition(AT_END, e, e.span))

    def htn(self, tree: Tree[Token]) -> None:
        if self.out.htn is not None:
            self.s.error(self.s.span(tree), "the problem has two ':htn' sections")
            return
        keys = self.keys(tree.children, "the ':htn' section")
        self.s.new_scope(problem=True)
        self.out.htn = self.network(keys)

    # -- the model ------------------------------------------------------------------------

    def model(self) -> m.Model:
        """The model read, with every name given its model spelling."""
        out, s = self.out, self.s
        state_vars = [v.name for v in (*out.predicates, *out.functions)]
        declared = {
            "type": [*s.types, *s.implicit],
            "sv": [key_of(p) for p in state_vars],
            "task": [key_of(t.name) for t in out.tasks],
            "action": [key_of(a.name) for a in out.actions],
            "method": [key_of(x.name) for x in out.methods],
            "object": [key_of(o.name) for o in (*out.constants, *out.objects)],
        }
        names, spellings = s.assign_names(declared, [c.name for c in out.constants], state_vars)
        s.assign_eithers(names)
        types = [
            m.TypeDecl(ph("type", k), None if i.parent is None else ph("type", i.parent), i.span)
            for k, i in s.types.items()
        ]
        types += [
            m.TypeDecl(ph("type", k), None, sym.span)
            for k, sym in s.implicit.items()
            if k not in s.types
        ]
        domain = m.Domain(
            types=tuple(types),
            fluents=(*out.predicates, *out.functions),
            tasks=tuple(out.tasks),
            actions=tuple(out.actions),
            methods=tuple(out.methods),
            objects=tuple(out.constants),
        )
        htn = out.htn or _Network()
        init = m.Chronicle(
            kind="initial",
            name="initial",
            variables=htn.params,
            constraints=htn.ordered_constraints(),
            conditions=tuple(out.goals),
            effects=tuple(out.init),
            subtasks=tuple(htn.subtasks),
        )
        problem = m.Problem(objects=tuple(out.objects), init=init)
        model = cast(m.Model, rewrite(m.Model(domain, problem), names))
        return replace(model, spellings=spellings)


_COMPARISONS: dict[str, m.OpName] = {"=": "==", "<": "<", "<=": "<=", ">": ">", ">=": ">="}


def _before(a: m.Ref, b: m.Ref, span: m.Span | None) -> m.Constraint:
    """``(< a b)``: ``end(a) < start(b)``."""
    first = m.Ref("end", (a,), a.span)
    second = m.Ref("start", (b,), b.span)
    return m.Constraint(m.Op("<", (first, second), span), span)
