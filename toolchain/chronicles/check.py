"""The semantic check of a model: name resolution and type checking, after parsing.

:func:`check` walks the whole model, collects every problem as a :class:`Diagnostic`
(never stopping at the first) and returns them sorted by position. Names are resolved with
:mod:`toolchain.chronicles.scope`, so the checker, the converter and every front end agree
on what a name means.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterable, Sequence

from toolchain.chronicles.model import (
    BOOL,
    ROOT_TYPE,
    START,
    BoolType,
    Chronicle,
    Condition,
    Effect,
    Expr,
    Interval,
    IntType,
    Lit,
    Model,
    ObjectDecl,
    ObjectType,
    Op,
    Param,
    Quant,
    RealType,
    Ref,
    StateVar,
    Subtask,
    TaskDecl,
    TypeDecl,
    ValueType,
    Wildcard,
)
from toolchain.chronicles.operators import OPERATORS, OperandKind, Operator
from toolchain.chronicles.printer import show
from toolchain.chronicles.scope import (
    BUILTIN_TIMEPOINTS,
    TIME,
    Context,
    Symbol,
    SymbolTable,
    arith_type,
    type_of,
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


# ------------------------------------------------------------------ rendering bits


def type_name(vtype: ValueType) -> str:
    """A type as messages show it: a literal's one-point range is just ``integer``."""
    if (
        isinstance(vtype, IntType | RealType)
        and vtype.lower is not None
        and vtype.lower == vtype.upper
    ):
        return "integer" if isinstance(vtype, IntType) else "float"
    return str(vtype)


def _expected(vtype: ValueType) -> str:
    """``a UAV``, ``an Obstacle``, ``boolean``, ``integer[1, 3]``."""
    if not isinstance(vtype, ObjectType):
        return type_name(vtype)
    name = vtype.name
    first = name[:1].upper()
    vowel = first in "AEIO" or (
        first == "U" and not name.isupper() and not name.lower().startswith(("uni", "use", "usu"))
    )
    return f"{'an' if vowel else 'a'} {name}"


def _describe(expr: Expr, vtype: ValueType) -> str:
    return f"'{show(expr)}' of type {type_name(vtype)}"


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _suggest(name: str, candidates: Iterable[str]) -> str:
    match = difflib.get_close_matches(name, [c for c in candidates if c != name], n=1)
    return f" (did you mean '{match[0]}'?)" if match else ""


_KIND_WORDS = {
    "param": "a parameter",
    "variable": "a variable",
    "quantified": "a quantified variable",
    "object": "an object",
    "timepoint": "a timepoint",
    "duration": "the duration",
    "fluent": "a fluent",
    "constant": "a constant",
}


def _is_number(vtype: ValueType | None) -> bool:
    return isinstance(vtype, IntType | RealType)


# --------------------------------------------------------------------- the checker


class _Checker:
    def __init__(self, model: Model) -> None:
        self.model = model
        self.table = SymbolTable(model)
        self.diagnostics: list[Diagnostic] = []
        self.where: Span | None = None  # the statement being checked, for nodes without a span
        self.files: dict[str, int] = {}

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
        for assignment in problem.values:
            self.where = assignment.span
            self._assignment_target(assignment.target, assignment.value)
        unique = list(dict.fromkeys(self.diagnostics))
        return sorted(unique, key=Diagnostic.sort_key)

    # -- reporting -------------------------------------------------------------

    def error(self, span: Span | None, message: str, hint: str | None = None) -> None:
        self.diagnostics.append(Diagnostic(span or self.where, message, hint))

    def _at(self, node: object, length: int | None = None) -> Span | None:
        span: Span | None = getattr(node, "span", None)
        if span is None:
            return self.where
        return span.narrow(length) if length is not None else span

    def _name_at(self, ref: Ref) -> Span | None:
        return self._at(ref, len(ref.name))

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
                    f"unknown type '{decl.parent}'{_suggest(decl.parent, known)}",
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

    def _type(self, vtype: ValueType, fallback: Span | None) -> None:
        """A type used in a signature or a declaration must exist."""
        if isinstance(vtype, ObjectType):
            if not self.table.has_type(vtype.name):
                span = vtype.span.narrow(len(vtype.name)) if vtype.span else fallback
                known = [ROOT_TYPE, *self.table.types]
                self.error(span, f"unknown type '{vtype.name}'{_suggest(vtype.name, known)}")
        elif (
            isinstance(vtype, IntType | RealType)
            and vtype.lower is not None
            and vtype.upper is not None
            and vtype.lower > vtype.upper
        ):
            self.error(vtype.span or fallback, f"empty range in '{vtype}'")

    def _object_type(self, name: str, span: Span | None) -> None:
        if not self.table.has_type(name):
            known = [ROOT_TYPE, *self.table.types]
            self.error(span, f"unknown type '{name}'{_suggest(name, known)}")

    def _params(self, params: Sequence[Param], owner: str) -> None:
        seen: dict[str, Span | None] = {}
        for param in params:
            self._type(param.type, param.span)
            if param.name in seen:
                first = seen[param.name]
                where = f" (first declared at {first})" if first else ""
                self.error(
                    self._at(param, len(param.name)),
                    f"duplicate parameter '{param.name}' in {owner}{where}",
                )
            else:
                seen[param.name] = param.span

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
                hint = _suggest(task.name, self.table.tasks)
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
            self.error(span, f"unknown task '{subtask.task}'{_suggest(subtask.task, known)}")
            for arg in subtask.args:
                self._expr(arg, context)
            return
        params = target.params
        self._arguments(subtask.task, params, subtask.args, context, span)

    # -- statements --------------------------------------------------------------

    def _condition(self, condition: Condition, context: Context) -> None:
        self.where = condition.span
        self._interval(condition.interval, context)
        self._boolean(condition.expr, context, "condition")

    def _interval(self, interval: Interval, context: Context) -> None:
        bounds = (
            [interval.start] if interval.start == interval.end else [interval.start, interval.end]
        )
        for bound in bounds:
            vtype = self._expr(bound, context)
            if vtype is not None and not _is_number(vtype):
                self.error(
                    self._at(bound),
                    f"an interval bound must be a timepoint, got {_describe(bound, vtype)}",
                )

    def _boolean(self, expr: Expr, context: Context, what: str) -> None:
        vtype = self._expr(expr, context)
        if vtype is not None and not isinstance(vtype, BoolType):
            self.error(self._at(expr), f"{what} must be boolean, got {_describe(expr, vtype)}")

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
        if effect.op != ":=" and target_type is not None and not _is_number(target_type):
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

    def _value(self, expr: Expr, expected: ValueType, context: Context, what: str) -> None:
        vtype = self._expr(expr, context)
        if vtype is not None and not self.table.assignable(vtype, expected):
            self.error(
                self._at(expr),
                f"{what} must be {_expected(expected)}, got {_describe(expr, vtype)}",
            )

    def _target(self, target: Ref, context: Context, wildcards: bool = False) -> Symbol | None:
        """The state variable an effect or a value assignment changes (arguments checked)."""
        symbol = context.resolve(target)
        if symbol is None:
            self._unknown(target, context)
            for arg in target.args:
                self._expr(arg, context, wildcards)
            return None
        if not symbol.is_state_var:
            self.error(
                self._name_at(target),
                f"cannot assign to '{target.name}': it is {_KIND_WORDS[symbol.kind]}, not a fluent",
            )
            return None
        self._arguments(
            target.name, symbol.params, target.args, context, self._name_at(target), wildcards
        )
        return symbol

    def _assignment_target(self, target: Ref, value: Expr) -> None:
        context = self.table.context()
        symbol = self._target(target, context, wildcards=True)
        if symbol is None or symbol.type is None:
            self._expr(value, context)
        else:
            self._value(value, symbol.type, context, f"value of '{target.name}'")

    # -- expressions -------------------------------------------------------------

    def _unknown(self, ref: Ref, context: Context) -> None:
        if ref.args:
            message = f"unknown fluent '{ref.name}'"
            candidates = context.visible_names(applied=True)
        else:
            message = f"unknown name '{ref.name}'"
            candidates = context.visible_names()
        self.error(self._name_at(ref), message + _suggest(ref.name, candidates))

    def _arguments(
        self,
        name: str,
        params: Sequence[Param],
        args: Sequence[Expr],
        context: Context,
        span: Span | None,
        wildcards: bool = False,
    ) -> None:
        """Arity, then each argument's type against its parameter's."""
        trailing = wildcards and bool(args) and isinstance(args[-1], Wildcard)
        if len(args) != len(params) and not (trailing and len(args) <= len(params)):
            self.error(
                span,
                f"'{name}' takes {_plural(len(params), 'argument')}, got {len(args)}",
            )
        for index, arg in enumerate(args):
            vtype = self._expr(arg, context, wildcards)
            if index >= len(params) or vtype is None:
                continue
            expected = params[index].type
            if not self.table.assignable(vtype, expected):
                self.error(
                    self._at(arg),
                    f"argument {index + 1} of '{name}' must be {_expected(expected)}, "
                    f"got {_describe(arg, vtype)}",
                )

    def _expr(self, expr: Expr, context: Context, wildcards: bool = False) -> ValueType | None:
        """Check ``expr`` and give its type (None when unknown, already reported).

        ``wildcards`` allows a ``*`` here (the arguments of a value assignment).
        """
        if isinstance(expr, Lit):
            return type_of(expr, context)
        if isinstance(expr, Wildcard):
            if not wildcards:
                self.error(
                    self._at(expr),
                    "wildcard '*' is only allowed in the arguments of a value assignment",
                    "e.g. 'distance(a, *) := 0;' gives every 'distance(a, x)' the value 0",
                )
            return None
        if isinstance(expr, Ref):
            return self._ref(expr, context)
        if isinstance(expr, Quant):
            self._params(expr.params, expr.quantifier)
            inner = context.bind(expr.params)
            for item in expr.body:
                self._boolean(item, inner, "condition")
            return BOOL
        return self._op(expr, context)

    def _ref(self, ref: Ref, context: Context) -> ValueType | None:
        symbol = context.resolve(ref)
        if symbol is None:
            if (
                ref.name in BUILTIN_TIMEPOINTS
                and ref.args
                and context.chronicle is not None
                and ref.name not in self.table.state_vars
            ):
                self._label(ref, context)
                return TIME
            self._unknown(ref, context)
            for arg in ref.args:
                self._expr(arg, context)
            return None
        if symbol.is_state_var:
            self._arguments(ref.name, symbol.params, ref.args, context, self._name_at(ref))
        elif ref.args and not isinstance(symbol.decl, Subtask):
            self.error(
                self._name_at(ref),
                f"'{ref.name}' is {_KIND_WORDS[symbol.kind]} and takes no arguments",
            )
            for arg in ref.args:
                self._expr(arg, context)
        vtype = symbol.type
        if isinstance(vtype, ObjectType) and not self.table.has_type(vtype.name):
            return None  # an unknown type, already reported where it is declared
        return vtype

    def _label(self, ref: Ref, context: Context) -> None:
        """``start(x)`` / ``end(x)`` where ``x`` is not a subtask label."""
        arg = ref.args[0] if len(ref.args) == 1 else None
        if isinstance(arg, Ref) and not arg.args:
            hint = _suggest(arg.name, context.labels)
            self.error(self._name_at(arg), f"unknown subtask label '{arg.name}'{hint}")
        else:
            self.error(
                self._name_at(ref),
                f"'{ref.name}' takes one subtask label, e.g. '{ref.name}(s1)'",
            )

    def _op(self, expr: Op, context: Context) -> ValueType | None:
        operator = OPERATORS[expr.op]
        operands = [self._expr(arg, context) for arg in expr.args]
        pairs = list(zip(expr.args, operands, strict=True))
        if operator.is_comparison:
            self._comparison(expr, operator, pairs)
            return BOOL
        fits, words = _OPERANDS[operator.operands]
        for arg, vtype in pairs:
            if vtype is not None and not fits(vtype):
                self.error(
                    self._at(arg),
                    f"operand of '{expr.op}' must be {words}, got {_describe(arg, vtype)}",
                )
        return BOOL if operator.result == "boolean" else arith_type(expr, operands)

    def _comparison(
        self, expr: Op, operator: Operator, pairs: list[tuple[Expr, ValueType | None]]
    ) -> None:
        (left, lt), (right, rt) = pairs
        if lt is None or rt is None:
            return
        if operator.operands == "any":
            comparable = (
                (_is_number(lt) and _is_number(rt))
                or (isinstance(lt, BoolType) and isinstance(rt, BoolType))
                or (
                    isinstance(lt, ObjectType)
                    and isinstance(rt, ObjectType)
                    and (
                        self.table.is_subtype(lt.name, rt.name)
                        or self.table.is_subtype(rt.name, lt.name)
                    )
                )
            )
        else:
            comparable = _is_number(lt) and _is_number(rt)
        if not comparable:
            self.error(
                self._at(expr),
                f"cannot compare {_describe(left, lt)} with {_describe(right, rt)} "
                f"using '{expr.op}'",
                None if operator.operands == "any" else f"'{expr.op}' compares numbers",
            )


_OPERANDS: dict[OperandKind, tuple[Callable[[ValueType], bool], str]] = {
    "boolean": (lambda t: isinstance(t, BoolType), "boolean"),
    "number": (_is_number, "a number"),
}
"""What an operand of a boolean or arithmetic operator must be, and how messages say it."""
