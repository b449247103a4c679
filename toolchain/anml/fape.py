"""FAPE's hierarchical ANML lowered to hanml's chronicles: fields and ``x.f``, abstract
actions as tasks and methods, the problem's subtasks, and the free insertion of actions
that are not ``motivated`` (docs/anml.md, *FAPE's dialect*, states the mapping)."""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from toolchain.anml.pieces import DOT, Contained, FapeAction, FapeParts, Report
from toolchain.chronicles import model as m

# ------------------------------------------------------------------ files

_PROBLEM = re.compile(r"^(?P<name>.+?)\.[^.]+\.pb\.anml$")


def with_domain(paths: Sequence[Path]) -> list[Path]:
    """FAPE's file convention: ``NAME.ID.pb.anml`` is read after ``NAME.dom.anml`` (taken
    from the problem's folder when it is not among ``paths``); domains come first."""
    out = list(paths)
    for path in paths:
        match = _PROBLEM.match(path.name)
        if match is None:
            continue
        domain = path.with_name(f"{match['name']}.dom.anml")
        if domain.exists() and not any(_same(domain, p) for p in out):
            out.insert(0, domain)
    domains = [p for p in out if p.name.endswith(".dom.anml")]
    return [*domains, *(p for p in out if p not in domains)]


def _same(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:  # pragma: no cover - an unreadable path is the reader's to report
        return a == b


# ------------------------------------------------------------ expressions


def _map(
    expr: m.Expr, fn: Callable[[m.Ref, frozenset[str]], m.Expr], bound: frozenset[str]
) -> m.Expr:
    """``expr`` with ``fn`` applied to every reference, innermost first (``bound``: the
    quantified names in scope)."""
    if isinstance(expr, m.Ref):
        args = tuple(_map(a, fn, bound) for a in expr.args)
        return fn(replace(expr, args=args) if args else expr, bound)
    if isinstance(expr, m.Op):
        return replace(expr, args=tuple(_map(a, fn, bound) for a in expr.args))
    if isinstance(expr, m.Quant):
        inner = bound | {p.name for p in expr.params}
        return replace(expr, body=tuple(_map(e, fn, inner) for e in expr.body))
    return expr


Rewrite = Callable[[m.Expr, dict[str, m.ValueType]], m.Expr]


def _interval(i: m.Interval, f: Rewrite, scope: dict[str, m.ValueType]) -> m.Interval:
    return replace(i, start=f(i.start, scope), end=f(i.end, scope))


def _chronicle(c: m.Chronicle, f: Rewrite, scope: dict[str, m.ValueType]) -> m.Chronicle:
    """Every expression of ``c`` rewritten by ``f`` (``scope``: the variables' types)."""
    scope = {**scope, **{p.name: p.type for p in (*c.params, *c.variables)}}

    def effect(e: m.Effect) -> m.Effect:
        inner = {**scope, **{p.name: p.type for p in e.forall}}
        target = f(e.target, inner)
        return replace(
            e,
            interval=_interval(e.interval, f, inner),
            target=target if isinstance(target, m.Ref) else e.target,
            value=f(e.value, inner),
            when=tuple(condition(w) for w in e.when),
        )

    def condition(k: m.Condition) -> m.Condition:
        return replace(k, interval=_interval(k.interval, f, scope), expr=f(k.expr, scope))

    return replace(
        c,
        task=_ref(c.task, f, scope) if c.task else None,
        constraints=tuple(replace(k, expr=f(k.expr, scope)) for k in c.constraints),
        conditions=tuple(condition(k) for k in c.conditions),
        effects=tuple(effect(e) for e in c.effects),
        subtasks=tuple(replace(s, args=tuple(f(a, scope) for a in s.args)) for s in c.subtasks),
    )


def _ref(r: m.Ref, f: Rewrite, scope: dict[str, m.ValueType]) -> m.Ref:
    out = f(r, scope)
    return out if isinstance(out, m.Ref) else r


def _contained(c: Contained, f: Rewrite, scope: dict[str, m.ValueType]) -> Contained:
    interval = _interval(c.interval, f, scope) if c.interval else None
    return replace(c, task=_ref(c.task, f, scope), interval=interval)


def _action(a: FapeAction, f: Rewrite) -> FapeAction:
    chron = _chronicle(a.chronicle, f, {})
    scope = {p.name: p.type for p in (*chron.params, *chron.variables)}
    decompositions = tuple(
        (_chronicle(d, f, scope), tuple(_contained(c, f, {**scope, **_vars(d)}) for c in cs), s)
        for d, cs, s in a.decompositions
    )
    contained = tuple(_contained(c, f, scope) for c in a.contained)
    return replace(a, chronicle=chron, contained=contained, decompositions=decompositions)


def _vars(c: m.Chronicle) -> dict[str, m.ValueType]:
    return {p.name: p.type for p in c.variables}


# ------------------------------------------------------------ x.f, fields


class _Fields:
    """Names the state variable of each field (``f``, or ``T_f`` where several types have
    an ``f``) and resolves every ``x.f`` by the type of ``x``."""

    def __init__(self, model: m.Model, parts: FapeParts, error: Report) -> None:
        self.model, self.parts, self.error = model, parts, error
        d = model.domain
        self.parents = {t.name: t.parent for t in d.types}
        taken = {v.name for v in (*d.fluents, *d.constants)} | {a.name for a in d.actions}
        taken |= {a.chronicle.name for a in parts.actions} | set(self.parents)
        counts: dict[str, int] = {}
        for _, field in parts.fields:
            counts[field.var.name] = counts.get(field.var.name, 0) + 1
        self.fields: dict[tuple[str, str], m.StateVar] = {}
        self.fluents: list[m.StateVar] = []
        self.constants: list[m.StateVar] = []
        for owner, field in parts.fields:
            var = field.var
            name = var.name
            if counts[name] > 1 or name in taken:
                name = f"{owner}_{name}"
            this = m.Param("self", m.ObjectType(owner), var.span)
            lowered = replace(var, name=name, params=(this, *var.params))
            if (owner, var.name) in self.fields:
                error(var.span, f"type '{owner}' has two fields '{var.name}'")
            self.fields[owner, var.name] = lowered
            (self.fluents if field.kind == "fluent" else self.constants).append(lowered)
        self.objects = {o.name: o.type for o in model.objects}
        self.types: dict[str, m.ValueType] = {
            v.name: v.type for v in (*d.fluents, *d.constants, *self.fluents, *self.constants)
        }

    def run(self) -> tuple[m.Model, FapeParts]:
        d, p = self.model.domain, self.model.problem
        domain = replace(
            d,
            fluents=(*d.fluents, *self.fluents),
            constants=(*d.constants, *self.constants),
            actions=tuple(_chronicle(a, self.rewrite, {}) for a in d.actions),
            methods=tuple(_chronicle(a, self.rewrite, {}) for a in d.methods),
        )
        values = tuple(
            replace(v, target=_ref(v.target, self.rewrite, {}), value=self.rewrite(v.value, {}))
            for v in p.values
        )
        init = _chronicle(p.init, self.rewrite, {})
        scope = {v.name: v.type for v in p.init.variables}
        parts = replace(
            self.parts,
            actions=tuple(_action(a, self.rewrite) for a in self.parts.actions),
            contained=tuple(_contained(c, self.rewrite, scope) for c in self.parts.contained),
            fields=(),
        )
        model = replace(self.model, domain=domain, problem=replace(p, values=values, init=init))
        return model, parts

    def rewrite(self, expr: m.Expr, scope: dict[str, m.ValueType]) -> m.Expr:
        return _map(expr, lambda r, bound: self._resolve(r, scope), frozenset())

    def _type(self, expr: m.Expr, scope: dict[str, m.ValueType]) -> str | None:
        if not isinstance(expr, m.Ref):
            return None
        vtype = scope.get(expr.name) if not expr.args else None
        if vtype is None and not expr.args and expr.name in self.objects:
            return self.objects[expr.name]
        vtype = vtype or self.types.get(expr.name)
        return vtype.name if isinstance(vtype, m.ObjectType) else None

    def _resolve(self, ref: m.Ref, scope: dict[str, m.ValueType]) -> m.Expr:
        if not ref.name.startswith(DOT):
            return ref
        field, target = ref.name[len(DOT) :], ref.args[0]
        owner = self._type(target, scope)
        if owner is None:
            self.error(ref.span, f"cannot tell the type of the object before '.{field}'")
            return ref
        seen: str | None = owner
        while seen is not None:
            var = self.fields.get((seen, field))
            if var is not None:
                return m.Ref(var.name, (target,), ref.span)
            seen = self.parents.get(seen)
        self.error(
            ref.span,
            f"type '{owner}' has no field '{field}'",
            f"declare it: 'type {owner} with {{ variable T {field}; }};'",
        )
        return ref


def _has_dots(model: m.Model) -> bool:
    found = False

    def look(expr: m.Expr, scope: dict[str, m.ValueType]) -> m.Expr:
        nonlocal found

        def mark(r: m.Ref, bound: frozenset[str]) -> m.Expr:
            nonlocal found
            found = found or r.name.startswith(DOT)
            return r

        return _map(expr, mark, frozenset())

    for chron in (*model.domain.actions, *model.domain.methods, model.problem.init):
        _chronicle(chron, look, {})
    for value in model.problem.values:
        look(value.target, {})
        look(value.value, {})
    return found


# ------------------------------------------------------------------ hierarchy

_START, _END = m.START, m.END


def _is(expr: m.Expr, name: str) -> bool:
    return isinstance(expr, m.Ref) and expr.name == name and not expr.args


@dataclass
class _Names:
    """Fresh names, never one the model already uses."""

    taken: set[str]

    def fresh(self, base: str) -> str:
        name, n = base, 1
        while name in self.taken:
            n += 1
            name = f"{base}_{n}"
        self.taken.add(name)
        return name


class _Hierarchy:
    """Abstract actions as tasks and methods, the problem's subtasks, free insertion."""

    def __init__(self, model: m.Model, parts: FapeParts, error: Report) -> None:
        self.model, self.parts, self.error = model, parts, error
        d = model.domain
        plain = [FapeAction(a, False, (), ()) for a in d.actions]
        self.actions = [*plain, *parts.actions]
        self.callable = {a.chronicle.name for a in self.actions}
        self.names = _Names(
            {t.name for t in d.types}
            | {v.name for v in (*d.fluents, *d.constants)}
            | {o.name for o in model.objects}
            | self.callable
        )
        self.globals = self.names.taken | {"start", "end", "duration"}
        self.bodies: list[m.Chronicle] = []
        self.locals: dict[str, tuple[m.Param, ...]] = {}

    def run(self) -> m.Model:
        d, p = self.model.domain, self.model.problem
        hanml: list[m.TaskDecl | m.Chronicle] = [*d.tasks, *d.methods]
        for decl in hanml:
            self.error(
                decl.span,
                "FAPE's hierarchy (motivated, :decomposition, contains) cannot be mixed with "
                f"hanml's tasks and methods ('{decl.name}')",
                "write the model in one dialect",
            )
        actions: list[m.Chronicle] = []
        tasks: list[m.TaskDecl] = []
        methods: list[m.Chronicle] = []
        free: list[m.Chronicle] = []
        split = [(a, *self._subtasks(a.chronicle)) for a in self.actions]
        for action, chron, extra in split:
            if not action.decompositions and not action.contained and not extra:
                self.locals[chron.name] = chron.variables
        for action, chron, extra in split:
            contained = (*action.contained, *extra)
            if not action.decompositions and not contained:
                # its local constants are trailing parameters: a subtask gives them fresh ones
                chron = replace(chron, params=(*chron.params, *chron.variables), variables=())
                if not any(_own_time(k) for k in chron.constraints):
                    chron = replace(chron, constraints=(*chron.constraints, _SOME_DURATION))
                chron = replace(chron, conditions=_instants(chron))
                actions.append(chron)
            else:
                tasks.append(m.TaskDecl(chron.name, chron.params, chron.span))
                methods.extend(self._methods(replace(action, chronicle=chron), contained))
            if not action.motivated:
                free.append(chron)
        fluents, constants, init = self._problem(p.init)
        domain = replace(
            d,
            fluents=(*d.fluents, *fluents),
            constants=constants,
            tasks=tuple(tasks),
            actions=(*actions, *self.bodies),
            methods=tuple(methods),
        )
        model = replace(self.model, domain=domain, problem=replace(p, init=init))
        return self._free(model, free)

    # -- subtasks ------------------------------------------------------------

    def _subtasks(self, chron: m.Chronicle) -> tuple[m.Chronicle, list[Contained]]:
        """FAPE's ``[I] a(x);`` and ``a(x);`` naming an action are subtasks, not conditions."""
        found: list[Contained] = []
        conditions = []
        for cond in chron.conditions:
            if isinstance(cond.expr, m.Ref) and cond.expr.name in self.callable:
                found.append(Contained(None, cond.expr, cond.interval, True, cond.span))
            else:
                conditions.append(cond)
        constraints = []
        for k in chron.constraints:
            if isinstance(k.expr, m.Ref) and k.expr.name in self.callable:
                found.append(Contained(None, k.expr, None, False, k.span))
            else:
                constraints.append(k)
        return replace(chron, conditions=tuple(conditions), constraints=tuple(constraints)), found

    def _place(
        self, contained: Iterable[Contained], local: set[str]
    ) -> tuple[list[m.Subtask], list[m.Constraint], list[m.Param]]:
        """Labelled subtasks, the constraints that place them in time, and the variables
        given to the local constants of the actions they name."""
        subtasks: list[m.Subtask] = []
        constraints: list[m.Constraint] = []
        variables: list[m.Param] = []
        labels = _Names(set(local) | {c.label for c in contained if c.label})
        for c in contained:
            label = c.label or labels.fresh(c.task.name)
            extra = [
                m.Param(labels.fresh(f"{label}_{v.name}"), v.type, v.span)
                for v in self.locals.get(c.task.name, ())
            ]
            variables.extend(extra)
            args = (*c.task.args, *(m.Ref(v.name) for v in extra))
            subtasks.append(m.Subtask(label, c.task.name, args, c.span))
            if c.interval is None:
                continue
            first = m.Ref("start", (m.Ref(label),))
            last = m.Ref("end", (m.Ref(label),))
            a, b = c.interval.start, c.interval.end
            pairs: list[tuple[m.Expr, str, m.Expr]]
            if c.exact:
                pairs = [(first, "==", a), (last, "==", b)]
            else:
                # implied: a method spans its subtasks, the plan lies in the initial chronicle
                pairs = [(a, "<=", first), (last, "<=", b)]
                pairs = [(x, op, y) for x, op, y in pairs if not (_is(x, "start") or _is(y, "end"))]
            constraints.extend(
                m.Constraint(m.Op(op, (x, y), c.span), c.span)  # type: ignore[arg-type]
                for x, op, y in pairs
            )
        return subtasks, constraints, variables

    def _methods(self, action: FapeAction, contained: Sequence[Contained]) -> list[m.Chronicle]:
        common = action.chronicle
        ways = action.decompositions or ((m.Chronicle(kind="method", name=common.name), (), None),)
        methods = []
        for number, (way, way_contained, span) in enumerate(ways, 1):
            way, extra = self._subtasks(way)
            everything = (*contained, *way_contained, *extra)
            variables = (*common.variables, *way.variables)
            local = {p.name for p in (*common.params, *variables)}
            subtasks, placing, given = self._place(everything, local)
            labels = {s.label for s in subtasks if s.label}
            method = m.Chronicle(  # its local constants are parameters (HDDL can say it)
                kind="method",
                name=self.names.fresh(f"{common.name}_{number}"),
                params=(*common.params, *variables, *given),
                task=m.Ref(common.name, tuple(m.Ref(p.name) for p in common.params)),
                timepoints=(*common.timepoints, *way.timepoints),
                constraints=(*common.constraints, *way.constraints, *placing),
                conditions=(*common.conditions, *way.conditions),
                effects=(*common.effects, *way.effects),
                subtasks=tuple(subtasks),
                span=span or common.span,
            )
            method = self._timepoints(method, everything, local | labels)
            methods.append(method)
        return methods

    def _timepoints(
        self, method: m.Chronicle, contained: Sequence[Contained], local: set[str]
    ) -> m.Chronicle:
        """Undeclared names in intervals are timepoints (FAPE's ``[t1, t2] fire(k);``); if a
        subtask may lie outside the action (``t1 < start``), the action's own ``start`` and
        ``end`` become two timepoints of the method, which spans its subtasks."""
        declared = local | self.globals | {t.name for t in method.timepoints}
        bounds = [c.interval for c in contained if c.interval is not None]
        bounds += [k.interval for k in method.conditions] + [e.interval for e in method.effects]
        new: list[m.TimepointDecl] = []
        for interval in bounds:
            for expr in (interval.start, interval.end):
                for name in _bare_names(expr):
                    if name not in declared:
                        declared.add(name)
                        new.append(m.TimepointDecl(name, interval.span))
        method = replace(method, timepoints=(*method.timepoints, *new))
        inside = all(c.interval is None or _inside(c.interval, local) for c in contained)
        if method.effects or (
            not method.subtasks and any(_own_time(k) for k in method.constraints)
        ):
            return self._body(method, local, inside)
        if inside:
            return method
        begin, finish = (self.names.fresh(f"{method.name}_{x}") for x in ("start", "end"))
        inner = _rename(method, m.Ref(begin), m.Ref(finish))
        order = m.Constraint(m.Op("<=", (m.Ref(begin), m.Ref(finish))))
        timepoints = (m.TimepointDecl(begin), m.TimepointDecl(finish), *inner.timepoints)
        return replace(inner, timepoints=timepoints, constraints=(*inner.constraints, order))

    def _body(self, method: m.Chronicle, local: set[str], inside: bool) -> m.Chronicle:
        """An abstract action with effects: its effects, the conditions over its own
        interval and its duration go to an action ``M_body`` that is the FAPE action's
        interval (a method has no effects)."""
        own = [k for k in method.conditions if _own(k.interval)]
        timed = [k for k in method.constraints if _own_time(k)]
        for effect in method.effects:
            if not _own(effect.interval):
                self.error(
                    effect.span,
                    "an effect of an abstract action must be timed by its own start and end",
                    "FAPE's abstract actions become hanml methods, whose effects go to an action",
                )
        timed_new = timed or [_SOME_DURATION]
        params = (*method.params, *method.variables)
        body = m.Chronicle(
            kind="action",
            name=self.names.fresh(f"{method.name}_body"),
            params=params,
            constraints=tuple(timed_new),
            conditions=tuple(own),
            effects=method.effects,
            span=method.span,
        )
        self.bodies.append(body)
        label = _Names(local | {s.label for s in method.subtasks if s.label}).fresh("body")
        rest = replace(
            method,
            conditions=tuple(k for k in method.conditions if k not in own),
            constraints=tuple(k for k in method.constraints if k not in timed),
            effects=(),
        )
        first, last = (m.Ref(x, (m.Ref(label),)) for x in ("start", "end"))
        rest = _rename(rest, first, last)
        call = m.Subtask(label, body.name, tuple(m.Ref(p.name) for p in params), method.span)
        pinned = (m.Op("==", (m.START, first)), m.Op("==", (m.END, last))) if inside else ()
        return replace(
            rest,
            subtasks=(*rest.subtasks, call),
            constraints=(*rest.constraints, *(m.Constraint(p) for p in pinned)),
        )

    # -- the problem ---------------------------------------------------------

    def _problem(
        self, init: m.Chronicle
    ) -> tuple[list[m.StateVar], tuple[m.StateVar, ...], m.Chronicle]:
        """FAPE's problem: its ``variable``s are fluents, a ``constant`` without arguments
        nor value is a variable the planner chooses, subtasks name actions."""
        d, values = self.model.domain, self.model.problem.values
        fluents = [m.StateVar(v.name, (), v.type, None, v.span) for v in init.variables]
        given = {v.target.name for v in values}
        unbound = [c for c in d.constants if not c.params and c.name not in given]
        constants = tuple(c for c in d.constants if c not in unbound)
        variables = tuple(m.Param(c.name, c.type, c.span) for c in unbound)
        chron, extra = self._subtasks(replace(init, variables=variables))
        local = {v.name for v in variables}
        subtasks, placing, fresh = self._place((*self.parts.contained, *extra), local)
        chron = replace(
            chron,
            variables=(*chron.variables, *fresh),
            subtasks=(*chron.subtasks, *subtasks),
            constraints=(*chron.constraints, *placing),
        )
        return fluents, constants, chron

    # -- free insertion ------------------------------------------------------

    def _free(self, model: m.Model, free: Sequence[m.Chronicle]) -> m.Model:
        """Actions that are not ``motivated`` may be inserted anywhere: a task ``insert``
        that either does nothing or inserts one of them and ``insert`` again."""
        if not free:
            return model
        names = self.names
        insert, one = names.fresh("insert"), names.fresh("insert_one")

        def method(
            name: str, params: tuple[m.Param, ...], task: str, *subs: m.Subtask
        ) -> m.Chronicle:
            return m.Chronicle(
                kind="method",
                name=names.fresh(name),
                params=params,
                task=m.Ref(task),
                subtasks=subs,
            )

        methods = [
            method(f"{insert}_none", (), insert),
            method(
                f"{insert}_step",
                (),
                insert,
                m.Subtask("one", one, ()),
                m.Subtask("rest", insert, ()),
            ),
        ]
        for action in free:
            args = tuple(m.Ref(p.name) for p in action.params)
            methods.append(
                method(
                    f"{insert}_{action.name}", action.params, one, m.Subtask("a", action.name, args)
                )
            )
        d, p = model.domain, model.problem
        label = _Names({s.label for s in p.init.subtasks if s.label}).fresh(insert)
        init = replace(p.init, subtasks=(*p.init.subtasks, m.Subtask(label, insert, ())))
        domain = replace(
            d,
            tasks=(*d.tasks, m.TaskDecl(insert, ()), m.TaskDecl(one, ())),
            methods=(*d.methods, *methods),
        )
        return replace(model, domain=domain, problem=replace(p, init=init))


MAX_DURATION = 10**6
"""The longest an action may last when FAPE gives it no duration (as the converter's
AUX_MAX_DURATION: longer loses the plan, never admits a wrong one)."""


_DURATION = m.Ref("duration")
_SOME_DURATION = m.Constraint(
    m.Op("and", (m.Op(">=", (_DURATION, m.Lit(1))), m.Op("<=", (_DURATION, m.Lit(MAX_DURATION)))))
)
"""FAPE's action without a duration: it lasts at least one time unit (``start < end``)."""


def _own_time(constraint: m.Constraint) -> bool:
    """Does the constraint bound the chronicle's own duration (``end = start + 1``)?"""
    names = set(_bare_names(constraint.expr))
    timed = any(r.name in ("start", "end") and r.args for r in _refs(constraint.expr))
    return "duration" in names or (bool(names) and names <= {"start", "end"} and not timed)


def _instants(chron: m.Chronicle) -> tuple[m.Condition, ...]:
    """FAPE reads an effect at ``t`` as holding at ``t`` and a transition from ``t`` as
    leaving the value defined at ``t``; in UP's reading an action's conditions at ``t``
    come before its effects at ``t``. So a condition ``[a, b] f == v`` is ``(a, b]`` when
    the action itself makes ``f`` be ``v`` at ``a``, and ``[a, b)`` plus ``[b]`` when
    its own transition of ``f`` starts at ``b`` (the same meaning, both ways)."""
    out: list[m.Condition] = []
    for cond in chron.conditions:
        i, expr = cond.interval, cond.expr
        target, value = (
            (expr.args[0], expr.args[1])
            if isinstance(expr, m.Op) and expr.op == "=="
            else (expr, m.Lit(True))
        )
        if i.is_point or not isinstance(target, m.Ref):
            out.append(cond)
            continue
        effects = [e for e in chron.effects if e.target == target and not e.when and not e.forall]
        if not i.left_open and any(e.interval.end == i.start and e.value == value for e in effects):
            i = replace(i, left_open=True)
        if not i.right_open and any(
            not e.interval.is_point and e.interval.start == i.end for e in effects
        ):
            out.append(replace(cond, interval=replace(i, right_open=True)))
            out.append(replace(cond, interval=m.Interval(i.end, i.end, span=i.span)))
            continue
        out.append(replace(cond, interval=i))
    return tuple(out)


def _rename(method: m.Chronicle, begin: m.Expr, finish: m.Expr) -> m.Chronicle:
    """``method`` with the FAPE action's ``start``, ``end`` and ``duration`` replaced."""
    renames = {"start": begin, "end": finish, "duration": m.Op("-", (finish, begin))}

    def rename(expr: m.Expr, scope: dict[str, m.ValueType]) -> m.Expr:
        return _map(expr, lambda r, b: r if r.args else renames.get(r.name, r), frozenset())

    return replace(_chronicle(replace(method, task=None), rename, {}), task=method.task)


def _own(interval: m.Interval) -> bool:
    """Is the interval timed by the chronicle's own ``start`` and ``end`` only?"""
    return all(
        n in ("start", "end") for e in (interval.start, interval.end) for n in _bare_names(e)
    ) and not any(
        isinstance(r, m.Ref) and r.args for r in _refs(interval.start) + _refs(interval.end)
    )


def _refs(expr: m.Expr) -> list[m.Ref]:
    if isinstance(expr, m.Ref):
        return [expr, *(r for a in expr.args for r in _refs(a))]
    if isinstance(expr, m.Op):
        return [r for a in expr.args for r in _refs(a)]
    return []


def _bare_names(expr: m.Expr) -> list[str]:
    if isinstance(expr, m.Ref):
        if not expr.args:
            return [expr.name]
        if expr.name in ("start", "end"):
            return []
        return [n for a in expr.args for n in _bare_names(a)]
    if isinstance(expr, m.Op):
        return [n for a in expr.args for n in _bare_names(a)]
    return []


def _inside(interval: m.Interval, local: set[str]) -> bool:
    """Are both bounds ``start``, ``end``, ``start(s)`` or ``end(s)`` (of a subtask)?"""

    def anchored(expr: m.Expr) -> bool:
        if _is(expr, "start") or _is(expr, "end"):
            return True
        return (
            isinstance(expr, m.Ref)
            and expr.name in ("start", "end")
            and len(expr.args) == 1
            and isinstance(expr.args[0], m.Ref)
            and expr.args[0].name in local
        )

    return anchored(interval.start) and anchored(interval.end)


# ------------------------------------------------------------------ entry point


def lower(model: m.Model, parts: FapeParts, error: Report) -> m.Model:
    """The model FAPE's files mean, in hanml's terms (unchanged for hanml's own ANML)."""
    if parts.fields or parts.hierarchical or _has_dots(model):
        model, parts = _Fields(model, parts, error).run()
    if not parts.hierarchical:
        return model
    return replace(_Hierarchy(model, parts, error).run(), inexact=INEXACT)


INEXACT = (
    "hanml's encoding of FAPE's dialect is stricter than FAPE (its integer time, where '<' "
    "is one unit; free insertion through a task: docs/anml.md), so FAPE may find a plan"
)
"""Why a "no plan" of a model read from FAPE's hierarchy proves nothing of the files."""
