"""The semantic check of a model: name resolution and type checking, after parsing.

:func:`check` walks the whole model, collects every problem as a :class:`Diagnostic`
(never stopping at the first) and returns them sorted by position. Names are resolved with
:mod:`toolchain.chronicles.scope`, so the checker, the converter and every front end agree
on what a name means; expressions and statements are typed by
:mod:`toolchain.chronicles.typecheck`, and this module checks the declarations and every
chronicle with it.
"""

from __future__ import annotations

from collections.abc import Sequence

from toolchain.chronicles import orderings
from toolchain.chronicles.model import (
    ROOT_TYPE,
    START,
    Chronicle,
    Effect,
    Expr,
    IntType,
    Lit,
    Model,
    ObjectDecl,
    Op,
    RealType,
    Ref,
    StateVar,
    Subtask,
    TaskDecl,
    TypeDecl,
)
from toolchain.chronicles.printer import print_expr, show
from toolchain.chronicles.scope import (
    BUILTIN_TIMEPOINTS,
    Context,
    Symbol,
)
from toolchain.chronicles.typecheck import (
    Typer,
    is_number,
    suggest,
    type_name,
)
from toolchain.diagnostics import Diagnostic, HanmlError, Span

__all__ = ["check", "ensure_valid", "show", "type_name"]


def check(model: Model) -> list[Diagnostic]:
    """Every name-resolution and typing problem of ``model``, sorted by position."""
    return _Checker(model).run()


def ensure_valid(model: Model) -> Model:
    """``model`` itself if it checks clean; otherwise raise :class:`HanmlError`."""
    diagnostics = check(model)
    if any(d.severity == "error" for d in diagnostics):
        raise HanmlError(diagnostics)
    return model


# --------------------------------------------------------------------- the checker


class _Checker(Typer):
    """The whole model: declarations (duplicates, the type hierarchy), then every chronicle."""

    def __init__(self, model: Model) -> None:
        super().__init__(model)
        self.files: dict[str, int] = {}
        self.durations: set[str] = set()  # constants an action's duration equals

    # -- values ------------------------------------------------------------------

    def _duration(self, chronicle: Chronicle, expr: Expr, context: Context) -> None:
        """A duration that is a negative number (``duration := -5``) can never hold; one
        that is a constant (``duration := dur(a, b)``) is checked at the constant's values."""
        if not (isinstance(expr, Op) and expr.op == "==" and len(expr.args) == 2):
            return
        left, right = expr.args
        for this, other in ((left, right), (right, left)):
            symbol = context.resolve(this) if isinstance(this, Ref) else None
            if symbol is None or symbol.kind != "duration":
                continue
            if _negative(other):
                self.error(
                    self._at(other),
                    f"the duration of action '{chronicle.name}' is negative: {show(other)}",
                    "a duration is a number of time units, 0 or more",
                )
            elif isinstance(other, Ref):
                named = context.resolve(other)
                if named is not None and named.kind == "constant":
                    self.durations.add(named.name)

    def _given_once(
        self, target: Ref, value: Expr, given: dict[str, tuple[Expr, Span | None]]
    ) -> None:
        """A value given twice must be the same (a warning), never another (an error);
        a constant that is an action's duration cannot be negative."""
        key = print_expr(target)  # in full: show() cuts long names alike
        if target.name in self.durations and _negative(value):
            self.error(
                self._at(value),
                f"'{key}' is the duration of an action and cannot be negative: {show(value)}",
            )
        if key not in given:
            given[key] = (value, target.span)
            return
        first, where = given[key]
        at = f" (first given at {where})" if where else ""
        if show(first) == show(value):
            self.diagnostics.append(
                Diagnostic(target.span, f"'{key}' is given twice{at}", severity="warning")
            )
        else:
            self.error(
                self._at(target),
                f"conflicting values for '{key}': {show(value)}, and {show(first)}{at}",
                "give each value once",
            )

    def run(self) -> list[Diagnostic]:
        domain, problem = self.model.domain, self.model.problem
        self._declarations()
        self._hierarchy()
        for var in (*domain.constants, *domain.fluents):
            self.where = var.span
            self._params(var.params, f"'{var.name}'")
            self._type(var.type, var.span)
            if var.default is not None:
                self._value(var.default, var.type, self.table.context(), f"default of '{var.name}'")
        for task in domain.tasks:
            self.where = task.span
            self._params(task.params, f"'{task.name}'")
        for obj in self.model.objects:
            self._object_type(obj.type, obj.span)
        for chronicle in (*domain.actions, *domain.methods, problem.init):
            self._chronicle(chronicle)
        given: dict[str, tuple[Expr, Span | None]] = {}
        for assignment in problem.values:
            self.where = assignment.span
            self._assignment_target(assignment.target, assignment.value)
            self._given_once(assignment.target, assignment.value, given)
        unique = list(dict.fromkeys(self.diagnostics))
        return sorted(unique, key=Diagnostic.sort_key)

    # -- declarations ------------------------------------------------------------

    def _rank(self, span: Span | None) -> tuple[int, int, int]:
        if span is None:
            return (len(self.files) + 1, 0, 0)
        rank = self.files.setdefault(span.file, len(self.files))
        return (rank, span.line, span.column)

    def _duplicates(self, decls: Sequence[tuple[str, Span | None]]) -> None:
        """One diagnostic per declaration of a name already declared earlier."""
        ordered = sorted(enumerate(decls), key=lambda d: (self._rank(d[1][1]), d[0]))
        first: dict[str, Span | None] = {}
        for _, (name, span) in ordered:
            if name in first:
                where = f" (first declared at {first[name]})" if first[name] else ""
                self.error(span, f"duplicate declaration of '{name}'{where}")
            else:
                first[name] = span

    def _declarations(self) -> None:
        domain = self.model.domain
        spans: list[TypeDecl | StateVar | TaskDecl | Chronicle | ObjectDecl] = [
            *domain.types,
            *domain.constants,
            *domain.fluents,
            *domain.tasks,
            *domain.actions,
            *domain.methods,
            *self.model.objects,
        ]
        for decl in spans:  # file order = the order files first appear in the model
            self._rank(decl.span)
        types = [t for t in domain.types if not (t.name == ROOT_TYPE and t.parent is None)]
        seen_parent: dict[str, tuple[str | None, Span | None]] = {}
        redeclared: set[int] = set()
        for index, decl in enumerate(types):
            if decl.name in seen_parent and seen_parent[decl.name][0] != decl.parent:
                parent, span = seen_parent[decl.name]
                where = f" at {span}" if span else ""
                self.error(
                    self._at(decl, len(decl.name)),
                    f"type '{decl.name}' redeclared with parent '{decl.parent or ROOT_TYPE}' "
                    f"(first declared with parent '{parent or ROOT_TYPE}'{where})",
                    "a type has a single parent",
                )
                redeclared.add(index)
            seen_parent.setdefault(decl.name, (decl.parent, decl.span))
        names: list[tuple[str, Span | None]] = [
            (t.name, t.span) for i, t in enumerate(types) if i not in redeclared
        ]
        for group in (domain.constants, domain.fluents, domain.tasks):
            names += [(d.name, d.span) for d in group]
        names += [(c.name, c.span) for c in (*domain.actions, *domain.methods)]
        self._duplicates(names)
        state_vars = [(v.name, v.span) for v in (*domain.constants, *domain.fluents)]
        objects = [(o.name, o.span) for o in self.model.objects]
        self._duplicates(objects)
        # an object may not share its name with a state variable: both are bare names
        first_var = dict(reversed(state_vars))
        first_object = dict(reversed(objects))
        clashes = [n for n in first_object if n in first_var]
        self._duplicates(
            [(n, first_var[n]) for n in clashes] + [(n, first_object[n]) for n in clashes]
        )

    def _hierarchy(self) -> None:
        table = self.table
        known = [ROOT_TYPE, *table.types]
        reported: set[str] = set()
        for decl in self.model.domain.types:
            self.where = decl.span
            if decl.name == ROOT_TYPE:
                if decl.parent is not None:
                    self.error(
                        self._at(decl, len(decl.name)),
                        f"the root type '{ROOT_TYPE}' cannot have a parent",
                    )
                continue
            if decl.parent is not None and not table.has_type(decl.parent):
                self.error(
                    self._at(decl, len(decl.name)),
                    f"unknown type '{decl.parent}'{suggest(decl.parent, known)}",
                    f"declare it: 'type {decl.parent};'",
                )
            if decl.name in reported or table.types.get(decl.name) is not decl:
                continue
            chain = [decl.name]
            current = table.types[decl.name].parent
            while current is not None and current in table.types and current not in chain:
                chain.append(current)
                current = table.types[current].parent
            if current is not None and current in chain:
                cycle = chain[chain.index(current) :]
                if current == decl.name:
                    reported.update(cycle)
                    self.error(
                        self._at(decl, len(decl.name)),
                        f"cycle in the type hierarchy: {' < '.join([*cycle, current])}",
                        "every type must descend from 'object'",
                    )

    # -- chronicles --------------------------------------------------------------

    def _chronicle(self, chronicle: Chronicle) -> None:
        self.where = chronicle.span
        table = self.table
        kind = {"action": "action", "method": "method", "initial": "the initial chronicle"}
        owner = (
            kind[chronicle.kind]
            if chronicle.kind == "initial"
            else f"{chronicle.kind} '{chronicle.name}'"
        )
        self._params((*chronicle.params, *chronicle.variables), owner)
        declared = [p.name for p in (*chronicle.params, *chronicle.variables)]
        for tp in chronicle.timepoints:
            if tp.name in declared or tp.name in (*BUILTIN_TIMEPOINTS, "duration"):
                self.error(
                    self._at(tp, len(tp.name)),
                    f"duplicate declaration of '{tp.name}' in {owner}",
                )
            declared.append(tp.name)
        context = table.context(chronicle)

        if chronicle.kind == "method":
            self._method_task(chronicle, context)

        for constraint in chronicle.constraints:
            self.where = constraint.span
            self._boolean(constraint.expr, context, "constraint")
            if chronicle.kind == "action":
                self._duration(chronicle, constraint.expr, context)
        self._orderings(chronicle, context, owner)
        for condition in chronicle.conditions:
            self._condition(condition, context)
        for effect in chronicle.effects:
            self._effect(chronicle, effect, context)
        labels: dict[str, Span | None] = {}
        for subtask in chronicle.subtasks:
            self.where = subtask.span
            if chronicle.kind == "action":
                self.error(
                    self._subtask_span(subtask),
                    f"action '{chronicle.name}' has a subtask: actions have no subtasks",
                    "decompose with a method instead",
                )
            if subtask.label is not None:
                if subtask.label in labels:
                    first = labels[subtask.label]
                    where = f" (first declared at {first})" if first else ""
                    self.error(
                        self._at(subtask, len(subtask.label)),
                        f"duplicate subtask label '{subtask.label}'{where}",
                    )
                else:
                    labels[subtask.label] = subtask.span
            self._subtask(subtask, context)

    def _orderings(self, chronicle: Chronicle, context: Context, owner: str) -> None:
        """Temporal constraints that cannot hold together, such as a cycle of orderings
        (:mod:`.orderings`): an error at the last of them, naming them all."""
        found = orderings.cycle(chronicle, context)
        if not found:
            return
        written = [e for e in found if e.text is not None]
        spans = [e.span for e in written if e.span is not None]
        if any(_within(d.span, s) for d in self.diagnostics for s in spans):
            return  # already an error there (a negative duration)
        texts = list(dict.fromkeys(e.text for e in written if e.text is not None))
        implied = (
            ", with start <= start(s) <= end(s) <= end for each subtask s"
            if any(e.source.kind.startswith("sub_") for e in found if e.text is None)
            else ", with start <= end"
            if len(written) < len(found)
            else ""
        )
        self.error(
            max(spans) if spans else chronicle.span,
            f"the temporal constraints of {owner} cannot hold together: "
            f"{', '.join(texts)}{implied}",
            "together they put a timepoint before itself: remove or change one of them",
        )

    def _method_task(self, method: Chronicle, context: Context) -> None:
        task = method.task
        if task is None:
            self.error(method.span, f"method '{method.name}' refines no task")
            return
        self.where = task.span or method.span
        decl = self.table.tasks.get(task.name)
        if decl is None:
            if task.name in self.table.actions:
                message = f"'{task.name}' is an action: a method refines a task"
                self.error(self._name_at(task), message, f"declare 'task {task.name}(...);'")
            else:
                hint = suggest(task.name, self.table.tasks)
                self.error(self._name_at(task), f"unknown task '{task.name}'{hint}")
            for arg in task.args:
                self._expr(arg, context)
            return
        self._arguments(task.name, decl.params, task.args, context, self._name_at(task))

    def _subtask_span(self, subtask: Subtask) -> Span | None:
        """Where the task name of ``label : task(args)`` is: right before its '('."""
        span = subtask.span
        if span is None:
            return self.where
        first = subtask.args[0].span if subtask.args else None
        if first is not None and first.line == span.line:
            column = first.column - 1 - len(subtask.task)
            if column >= span.column + len(subtask.label or ""):
                return Span(span.file, span.line, column, span.line, column + len(subtask.task))
        return span

    def _subtask(self, subtask: Subtask, context: Context) -> None:
        target = self.table.callable(subtask.task)
        span = self._subtask_span(subtask)
        if target is None:
            known = [*self.table.tasks, *self.table.actions]
            self.error(span, f"unknown task '{subtask.task}'{suggest(subtask.task, known)}")
            for arg in subtask.args:
                self._expr(arg, context)
            return
        params = target.params
        self._arguments(subtask.task, params, subtask.args, context, span)

    def _effect(self, chronicle: Chronicle, effect: Effect, context: Context) -> None:
        self.where = effect.span
        if chronicle.kind == "method":
            self.error(
                effect.span,
                f"method '{chronicle.name}' has an effect: methods have no effects",
                "effects belong to actions: add an action with this effect as a subtask",
            )
        self._params(effect.forall, "forall")
        inner = context.bind(effect.forall)
        self._interval(effect.interval, inner)
        for condition in effect.when:
            self._condition(condition, inner)
            self.where = effect.span
        symbol = self._target(effect.target, inner)
        at_start = effect.interval.is_point and (
            effect.interval.start == START
            or (
                isinstance(effect.interval.start, Lit)
                and effect.interval.start.kind != "bool"
                and effect.interval.start.value == 0
            )
        )
        initial_value = chronicle.kind == "initial" and at_start
        if symbol is not None and symbol.kind == "constant" and not initial_value:
            self.error(
                self._name_at(effect.target),
                f"cannot change constant '{symbol.name}': constants are static",
                f"give its value in the problem: '{show(effect.target)} := ...;'",
            )
        self._effect_value(effect, symbol, inner)

    def _effect_value(self, effect: Effect, symbol: Symbol | None, context: Context) -> None:
        target_type = symbol.type if symbol is not None and symbol.is_state_var else None
        if effect.op != ":=" and target_type is not None and not is_number(target_type):
            self.error(
                self._name_at(effect.target),
                f"'{effect.op}' needs a numeric fluent, but '{effect.target.name}' is "
                f"{type_name(target_type)}",
            )
            target_type = None
        if target_type is None:
            self._expr(effect.value, context)
            return
        if effect.op == ":=":
            expected = target_type
        else:
            expected = IntType() if isinstance(target_type, IntType) else RealType()
        self._value(effect.value, expected, context, f"value of '{effect.target.name}'")

    def _assignment_target(self, target: Ref, value: Expr) -> None:
        context = self.table.context()
        symbol = self._target(target, context, wildcards=True)
        if symbol is None or symbol.type is None:
            self._expr(value, context)
        else:
            self._value(value, symbol.type, context, f"value of '{target.name}'")


def _within(inner: Span | None, outer: Span) -> bool:
    return (
        inner is not None
        and inner.file == outer.file
        and (outer.line, outer.column) <= (inner.line, inner.column)
        and (inner.end_line, inner.end_column) <= (outer.end_line, outer.end_column)
    )


def _negative(expr: Expr) -> bool:
    """A literal number below 0 (``-5``, ``neg 5``)."""
    if isinstance(expr, Lit):
        return expr.kind != "bool" and expr.value < 0
    if isinstance(expr, Op) and expr.op == "neg" and len(expr.args) == 1:
        inner = expr.args[0]
        return isinstance(inner, Lit) and inner.kind != "bool" and inner.value > 0
    return False
