"""The HDDL reader's definitions: domain and problem sections, tasks, actions, methods and
task networks, one handler per grammar rule (a lark Interpreter: each definition opens
its scope, then reads its keys in a fixed order, its formulas by :mod:`.formulas`).

What the reader holds at the end (:class:`Reader`, then :meth:`Reader.model`) is the model
with placeholder names; :mod:`.symbols` gives them their model names.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Literal, cast

from lark import Token, Tree
from lark.visitors import Interpreter

from toolchain.chronicles import model as m
from toolchain.hddl.add_wins import guarded
from toolchain.hddl.casts import narrow_casts
from toolchain.hddl.formulas import AT_END, Formulas
from toolchain.hddl.names import DEFINE, Spellings
from toolchain.hddl.networks import Definitions, Network
from toolchain.hddl.symbols import Symbol, Symbols, TypeInfo, key_of, ph, rewrite

__all__ = ["Reader"]


_SECTIONS = {
    "domain": ":requirements :types :constants :predicates :functions :task :action "
    ":durative-action :method :durative-method",
    "problem": ":domain :requirements :objects :htn :init :goal",
}


_NO_CHRONICLE_FORM: dict[str, tuple[str, str | None]] = {
    ":constraints": (
        "PDDL3 trajectory constraints (':constraints' in a {where}) have no chronicle form",
        "state them as conditions of the goal or of the methods instead",
    ),
    ":metric": (
        "a plan metric (':metric') has no chronicle form",
        "remove it: hanml plans without an optimisation criterion",
    ),
    ":derived": ("derived predicates (':derived') have no chronicle form", None),
}
"""Sections the grammar reads loosely, to say that the chronicle model has no form for
them."""
_DOMAIN_ONLY = frozenset({":durative-action", ":action", ":method", ":task"})


def _is_object(name: str) -> bool:
    """Whether a name read (a placeholder) is an object's."""
    return name.startswith(ph("object", ""))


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
    htn: Network | None = None
    names: dict[str, str] = field(default_factory=dict)  # "domain", "problem": as written
    second_parents: list[tuple[str, Token, m.Span | None]] = field(default_factory=list)
    """Types declared with a second parent: the type's key, the parent, where it is."""


class Reader(Definitions, Interpreter[Token, None]):
    """Reads lark's trees (one per file) into model pieces with placeholder names."""

    def __init__(self) -> None:
        self.s = Symbols()
        self.formulas = Formulas(self.s)
        self.where = "domain"
        self.out = _Read()
        self.domain_names: dict[bool, tuple[str, m.Span | None]] = {}  # define: True

    def read(self, tree: Tree[Token], filename: str) -> None:
        self.s.file = filename
        self.visit(tree)

    # -- files and sections ---------------------------------------------------------

    def start(self, tree: Tree[Token]) -> None:
        self.visit_children(tree)

    def domain(self, tree: Tree[Token]) -> None:
        self.where = "domain"
        self._domain_name(cast(Token, tree.children[0]), defined=True)
        self.visit_children(tree)

    def problem(self, tree: Tree[Token]) -> None:
        self.where = "problem"
        self.out.names.setdefault("problem", str(tree.children[0]))
        self.visit_children(tree)

    def requirements(self, tree: Tree[Token]) -> None:
        pass

    def problem_domain(self, tree: Tree[Token]) -> None:
        self._domain_name(cast(Token, tree.children[0]), defined=False)

    def _domain_name(self, name: Token, *, defined: bool) -> None:
        """The domain's name, from its ``define`` or a problem's ``(:domain ...)``: a
        problem that names another domain than the one read with it is a warning (the
        files are read together as given; IPC 2020's po-Transport problems name
        ``domain_htn`` for the domain ``transport``)."""
        self.out.names.setdefault("domain", str(name))
        if defined in self.domain_names:
            return
        self.domain_names[defined] = (str(name), self.s.span(name))
        if len(self.domain_names) < 2:
            return
        (domain, at), (named, where) = self.domain_names[True], self.domain_names[False]
        if domain.lower() != named.lower():
            self.s.warn(
                where,
                f"the problem is for domain '{named}', but the domain read is '{domain}'"
                + (f" ({at})" if at is not None else ""),
                "the files are read together as given: check that they belong together",
            )

    def unsupported(self, tree: Tree[Token]) -> None:
        keyword = cast(Token, tree.children[0])
        name, where, span = str(keyword).lower(), self.where, self.s.span(keyword)
        if name in _NO_CHRONICLE_FORM:
            message, hint = _NO_CHRONICLE_FORM[name]
            self.s.error(span, message.format(where=where), hint)
        elif name in _DOMAIN_ONLY and where == "problem":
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
        else:  # a second parent: decided once every type is known (second_parents)
            assert parent_token is not None
            self.out.second_parents.append((key, parent_token, parent_span))
        if parent is not None and parent not in types and parent_token is not None:
            self.s.implicit.setdefault(parent, Symbol(str(parent_token), parent_span))

    def second_parents(self) -> None:
        """A type declared with two parents (``T - A`` and ``T - B``): one below the other
        is clear — ``T`` is below both — so the nearer parent is kept, with a warning;
        two parents neither below the other need multiple inheritance, which the chronicle
        model does not have: an error at the second."""
        types = self.s.types

        def above(key: str) -> list[str]:
            chain = [key]
            while (parent := getattr(types.get(chain[-1]), "parent", None)) is not None:
                if parent in chain:
                    break  # a cycle: the checker reports it
                chain.append(parent)
            return chain[1:]

        for key, token, span in self.out.second_parents:
            info = types[key]
            assert info.parent is not None
            new, old = str(token).lower(), info.parent
            spelled = types[old].spelling if old in types else old
            if new in above(key):  # new is above old: nothing to change
                self.s.warn(
                    span,
                    f"type '{info.spelling}' is declared below '{token}' and below "
                    f"'{spelled}', which is itself below '{token}': '{info.spelling} - "
                    f"{token}' says nothing more",
                    "remove the redundant declaration",
                )
            elif old in above(new) or old == new:
                info.parent, info.parent_span = new, span
                self.s.warn(
                    span,
                    f"type '{info.spelling}' is declared below '{spelled}' and below "
                    f"'{token}', which is itself below '{spelled}': its parent is '{token}'",
                    "remove the redundant declaration",
                )
            else:
                where = f" (at {info.parent_span})" if info.parent_span else ""
                self.s.error(
                    span,
                    f"type '{info.spelling}' has two parents, '{spelled}'{where} and "
                    f"'{token}', neither below the other: the chronicle model has single "
                    "inheritance",
                    "give the type one parent, or make one parent a subtype of the other",
                )

    def own_objects(self) -> list[m.ObjectDecl]:
        """The problem's objects without the domain's constants it declares again: with
        the same type that is the same object (a warning), with another an error."""
        constants = {c.name: c for c in self.out.constants}
        kept = []
        for obj in self.out.objects:
            constant = constants.get(obj.name)
            if constant is None:
                kept.append(obj)
                continue
            name = self.s.tables["object"][key_of(obj.name)].spelling
            where = f" at {constant.span}" if constant.span else ""
            if constant.type == obj.type:
                self.s.warn(
                    obj.span,
                    f"the object '{name}' is the domain's constant '{name}'{where}, of the "
                    "same type: one object",
                    "leave it out of the problem's ':objects'",
                )
            else:
                self.s.error(
                    obj.span,
                    f"the object '{name}' is declared as a {self.type_spelling(obj.type)}, "
                    f"but it is the domain's constant '{name}'{where}, a "
                    f"{self.type_spelling(constant.type)}",
                    "an object has one type: rename one of them",
                )
        return kept

    def type_spelling(self, placeholder: str) -> str:
        if placeholder == m.ROOT_TYPE:
            return placeholder
        key = key_of(placeholder)
        info = self.s.types.get(key)
        return info.spelling if info is not None else self.s.implicit[key].spelling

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

    def task(self, tree: Tree[Token]) -> None:
        name, keys = self.begin(tree, "task")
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
        name, keys = self.begin(tree, "action", durative=durative)
        params = self.parameters(keys, variable=True)
        constraints: list[m.Constraint] = []
        if not durative:
            conditions = self.preconditions(keys)
            effects = self.read_key(keys, "effect_key")
        else:
            if "duration" in keys:
                constraints = self.duration(keys["duration"])
            else:
                self.s.error(
                    self.s.span(name),
                    f"durative action '{name}' has no ':duration'",
                    "add e.g. ':duration (= ?duration 5)'",
                )
            conditions = self.read_key(keys, "condition")
            effects = self.read_key(keys, "da_effect_key")
        effects = list(guarded(effects, [p.name for p in params], _is_object, self.mixed_guard))
        self.define(
            "action",
            name,
            params=params,
            constraints=tuple(constraints),
            conditions=tuple(conditions),
            effects=tuple(effects),
        )

    def mixed_guard(self, effect: m.Effect) -> None:
        self.s.error(
            effect.span,
            "this delete may hit the atom of an add whose 'when' conditions are at several "
            "times: 'the add wins' has no chronicle form here",
            "split the action, or give the add's conditions one time",
        )

    def method(self, tree: Tree[Token]) -> None:
        self.chronicle_of_method(tree, durative=False)

    def durative_method(self, tree: Tree[Token]) -> None:
        self.chronicle_of_method(tree, durative=True)

    def chronicle_of_method(self, tree: Tree[Token], *, durative: bool) -> None:
        name, keys = self.begin(tree, "method", durative=durative)
        network = self.network(keys)
        task: m.Ref | None = None
        if "method_task" in keys:
            task = self.formulas.apply("call", *self.head(keys["method_task"]))
        else:
            hint = "add e.g. ':task (deliver ?p ?l)'"
            self.s.error(self.s.span(name), f"method '{name}' has no ':task'", hint)
        self.define(
            "method",
            name,
            params=network.params,
            task=task,
            constraints=network.ordered_constraints(),
            conditions=tuple(network.conditions),
            subtasks=tuple(network.subtasks),
        )

    def define(self, kind: Literal["action", "method"], name: Token, **parts: Any) -> None:
        """The chronicle of an action or a method, once its keys are read; its scope closes."""
        chronicle = m.Chronicle(
            kind=kind, name=self.s.symbol(kind, name), span=self.s.span(name), **parts
        )
        (self.out.actions if kind == "action" else self.out.methods).append(chronicle)
        self.s.durative = False

    # -- the problem ----------------------------------------------------------------------

    def init(self, tree: Tree[Token]) -> None:
        self.out.init.extend(self.formula(tree))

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
        self.second_parents()
        out.objects = self.own_objects()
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
        htn = out.htn or Network()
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
        if out.names:
            spellings[DEFINE] = dict(out.names)
        model = narrow_casts(model, s.warn, s.error, Spellings(spellings))
        return replace(model, spellings=spellings)
