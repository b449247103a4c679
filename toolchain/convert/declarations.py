"""The converter's declarations: names, types, fluents and constants, objects, values, locks, tasks.

Everything the chronicles then refer to, made in the order UP's own readers do: every user
name reserved first (so names the converter makes never take one), the type hierarchy,
fluents (constants are static fluents), objects, the problem's untimed values, the
transition locks of the state variables some effect changes over an interval, the tasks.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import unified_planning.model as upm
from unified_planning.model import FNode
from unified_planning.model.htn import Task

from toolchain.chronicles.model import (
    ROOT_TYPE,
    Assignment,
    BoolType,
    Expr,
    ObjectType,
    Param,
    StateVar,
    ValueType,
    Wildcard,
)
from toolchain.chronicles.scope import Unenumerable
from toolchain.chronicles.timing import TimeError, timepoint
from toolchain.chronicles.walk import mentions_fluent
from toolchain.convert.lowering import Room, Target
from toolchain.convert.refused import Refused, span_of

TRANSITION_PREFIX = "in_transition_"


class Declarations(Room):
    """Makes the UP types, fluents, objects, initial values, locks and tasks of a model."""

    def run(self) -> None:
        for phase in (
            self._names,
            self._spares,
            self._types,
            self._fluents,
            self._objects,
            self._values,
            self._transitions,
            self._tasks,
        ):
            phase()

    def _names(self) -> None:
        """Reserve every user name first, so converter-made names never take one."""
        domain = self.model.domain
        groups: list[tuple[str, Iterable[str]]] = [
            ("type", [t.name for t in domain.types if t.name != ROOT_TYPE]),
            ("sv", [s.name for s in (*domain.fluents, *domain.constants)]),
            ("object", [o.name for o in self.model.objects]),
            ("task", [t.name for t in domain.tasks]),
            ("action", [a.name for a in domain.actions]),
            ("method", [m.name for m in domain.methods]),
        ]
        for category, names in groups:
            for name in names:
                if (category, name) not in self.state.up_names:
                    self.state.up_names[(category, name)] = self.names.fresh(name)

    def _spares(self) -> None:
        """The state variables some action writes under a ``when`` that reads no fluent (a
        guard on its parameters, as the HDDL reader's "the add wins"): each gets one
        argument (the first of a declared object type) that such an effect redirects to a
        spare object where its guard fails (docs/model.md, "Guards on parameters")."""
        domain = self.model.domain
        declared = {t.name for t in domain.types}
        for action in domain.actions:
            context = self.table.context(action)
            for effect in action.effects:
                name = effect.target.name
                if not effect.when or name in self.state.spare_positions:
                    continue
                inner = context.bind(effect.forall) if effect.forall else context
                if any(mentions_fluent(c.expr, inner) for c in effect.when):
                    continue
                sv = self.table.state_var(name)
                if sv is None:
                    continue
                for index, param in enumerate(sv.params):
                    if isinstance(param.type, ObjectType) and param.type.name in declared:
                        self.state.spare_positions[name] = index
                        self.state.spare_needed.add(param.type.name)
                        break

    def _uses_root(self) -> bool:
        def value_types() -> Iterable[ValueType]:
            domain = self.model.domain
            for sv in (*domain.fluents, *domain.constants):
                yield sv.type
                yield from (p.type for p in sv.params)
            for task in domain.tasks:
                yield from (p.type for p in task.params)
            for chron in (*domain.actions, *domain.methods, self.model.problem.init):
                yield from (p.type for p in (*chron.params, *chron.variables))

        if any(o.type == ROOT_TYPE for o in self.model.objects):
            return True
        return any(isinstance(t, ObjectType) and t.name == ROOT_TYPE for t in value_types())

    def _types(self) -> None:
        root: upm.Type | None = None
        if self._uses_root():
            root = self.env.type_manager.UserType(self.names.fresh(ROOT_TYPE))
            self.user_types[ROOT_TYPE] = root
        decls = {t.name: t for t in self.model.domain.types if t.name != ROOT_TYPE}

        def make(name: str, trail: tuple[str, ...]) -> upm.Type:
            if name in self.user_types:
                return self.user_types[name]
            decl = decls.get(name)
            if decl is None:
                raise Refused(None, f"unknown type '{name}'")
            if name in trail:
                raise Refused(decl.span, f"the type hierarchy has a cycle through '{name}'")
            father = root
            if decl.parent is not None and decl.parent != ROOT_TYPE:
                if decl.parent not in decls:
                    raise Refused(
                        decl.span, f"type '{name}' extends the unknown type '{decl.parent}'"
                    )
                father = make(decl.parent, (*trail, name))
            if name in self.state.spare_needed:  # a supertype holding the spare objects too
                father = self.env.type_manager.UserType(
                    self.names.fresh(f"{self.state.up('type', name)}_or_spare"), father
                )
                self.state.spare_types[name] = father
            created = self.env.type_manager.UserType(self.state.up("type", name), father)
            self.user_types[name] = created
            return created

        for decl in decls.values():
            self.state.guard(decl.span, make, decl.name, ())

    def _fluents(self) -> None:
        domain = self.model.domain
        seen: set[str] = set()
        for sv, static in [(f, False) for f in domain.fluents] + [
            (c, True) for c in domain.constants
        ]:
            if sv.name in seen:
                continue
            seen.add(sv.name)
            self.state.guard(sv.span, self._fluent, sv, static)

    def _fluent(self, sv: StateVar, static: bool) -> None:
        up_name = self.state.up("sv", sv.name)
        signature = self.state.signature(sv.params)
        spare = self.state.spare_positions.get(sv.name)
        if spare is not None:  # that argument also takes the spare objects
            param = sv.params[spare]
            assert isinstance(param.type, ObjectType)
            signature[spare] = upm.Parameter(
                signature[spare].name, self.state.spare_types[param.type.name], self.env
            )
        fluent = upm.Fluent(up_name, self.exprs.up_type(sv.type, sv.span), signature, self.env)
        default = self._default(sv)
        if default is None:
            self.problem.add_fluent(fluent)
        else:
            self.problem.add_fluent(fluent, default_initial_value=default)
        self.fluents[sv.name] = fluent
        self.reverse.fluents[up_name] = sv.name
        if static:
            self.static.add(up_name)

    def _default(self, sv: StateVar) -> FNode | None:
        """The declared default; booleans default to false (the paper's closed world)."""
        if sv.default is not None:
            return self.state.constant_value(sv.default, span_of(sv.default) or sv.span)
        if isinstance(sv.type, BoolType):
            return self.em.FALSE()
        return None

    def _objects(self) -> None:
        for decl in self.model.objects:
            if decl.name in self.objects:
                continue

            def make(d: Any = decl) -> None:
                if d.type not in self.user_types:
                    raise Refused(d.span, f"object '{d.name}' has the unknown type '{d.type}'")
                up_name = self.state.up("object", d.name)
                obj = upm.Object(up_name, self.user_types[d.type], self.env)
                self.problem.add_object(obj)
                self.objects[d.name] = obj
                self.reverse.objects[up_name] = d.name

            self.state.guard(decl.span, make)

    def _values(self) -> None:
        """Untimed values: wildcards expand over the parameter's type; a more specific
        assignment (fewer wildcards) wins over a less specific one, then the later wins."""
        expanded: list[tuple[int, int, list[tuple[FNode, FNode]]]] = []
        for index, assignment in enumerate(self.model.problem.values):

            def expand(a: Assignment = assignment, i: int = index) -> None:
                pairs, wildcards = self._expand_assignment(a)
                expanded.append((wildcards, i, pairs))

            self.state.guard(assignment.span, expand)
        for _, _, pairs in sorted(expanded, key=lambda item: (-item[0], item[1])):
            for target, value in pairs:
                self.problem.set_initial_value(target, value)

    def _expand_assignment(self, assignment: Assignment) -> tuple[list[tuple[FNode, FNode]], int]:
        """The (target, value) pairs of one assignment and how many wildcards it has."""
        target = assignment.target
        sv = self.state.state_var(target)
        args: list[Expr] = list(target.args)
        if args and isinstance(args[-1], Wildcard) and len(args) < len(sv.params):
            args += [Wildcard(args[-1].span)] * (len(sv.params) - len(args))
        wildcards = sum(isinstance(a, Wildcard) for a in args)
        if len(args) != len(sv.params):
            raise Refused(
                target.span, f"'{target.name}' takes {len(sv.params)} argument(s), got {len(args)}"
            )
        fixed = {
            i: self.state.constant_value(a, span_of(a) or target.span)
            for i, a in enumerate(args)
            if not isinstance(a, Wildcard)
        }
        # one slot per wildcard, named by its position (a signature may repeat a name)
        slots = [Param(str(i), p.type) for i, p in enumerate(sv.params) if i not in fixed]
        try:
            bindings = list(self.exprs.groundings(slots, {}, limit=None))
        except Unenumerable as err:
            index = int(err.param.name)
            raise Refused(
                args[index].span,
                f"a wildcard for the parameter '{sv.params[index].name}' of '{sv.name}' needs a "
                "finite type",
            ) from None
        value = self.state.constant_value(
            assignment.value, span_of(assignment.value) or assignment.span
        )
        fluent = self.fluents[sv.name]
        out: list[tuple[FNode, FNode]] = []
        for binding in bindings:
            full = [fixed[i] if i in fixed else binding[str(i)] for i in range(len(args))]
            out.append((self.em.FluentExp(fluent, full), value))
        return out, wildcards

    def _transitions(self) -> None:
        """A state variable written by a transition ``[s, e] f := v`` (s before e) gets a
        boolean lock ``in_transition_f`` with the same parameters (see docs/model.md)."""
        chronicles = (
            *self.model.domain.actions,
            *self.model.domain.methods,
            self.model.problem.init,
        )
        for chron in chronicles:
            context = self.table.context(chron)
            for effect in chron.effects:
                name = effect.target.name
                if name in self.transition or name not in self.fluents:
                    continue
                try:
                    start = timepoint(effect.interval.start, context)
                    end = timepoint(effect.interval.end, context)
                except TimeError:
                    continue
                if start != end:
                    original = self.fluents[name]
                    lock = upm.Fluent(
                        self.names.fresh(f"{TRANSITION_PREFIX}{name}"),
                        self.env.type_manager.BoolType(),
                        list(original.signature),
                        self.env,
                    )
                    self.problem.add_fluent(lock, default_initial_value=False)
                    self.transition[name] = lock
                    self.reverse.fluents[lock.name] = None
                    self.state.encoded(
                        name, f"its transition effects are locked by the fluent '{lock.name}'"
                    )

    def _tasks(self) -> None:
        for decl in self.model.domain.tasks:
            if decl.name in self.tasks:
                continue

            def make(d: Any = decl) -> None:
                up_name = self.state.up("task", d.name)
                task = Task(up_name, self.state.signature(d.params), self.env)
                self.state.hierarchical_problem.add_task(task)
                self.tasks[d.name] = task
                self.reverse.tasks[up_name] = d.name
                self.callables[d.name] = Target(task, len(d.params))

            self.state.guard(decl.span, make)
