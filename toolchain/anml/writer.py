"""The ANML writer: chronicle models back to canonical ANML text, the parser's inverse.

``parse_text(write(m)) == m`` for every model the parser can produce from one file,
and ``write(parse_text(write(m))) == write(m)``: the output is the canonical form that
``render`` and ``convert`` write (``hanml fmt`` keeps a file's own order and comments, and
leaves this form as it is: :mod:`.layout`). A model read from a domain file and a problem
file together (``parse_files``) is written back as two files: ``write_domain(m.domain)`` and
``write_problem(m.problem)``; in one file, every ``instance`` of a file that declares
tasks or chronicles belongs to the domain, so the problem's objects would move there.

Canonical layout
----------------
* 4-space indentation, one statement per line, no trailing spaces, one newline at the
  end of the file (an empty model writes as the empty string);
* file order: types, the domain's objects, constants, fluents, tasks (each a group of
  lines), then every action and every method, then the problem: objects, values, then
  the initial chronicle's statements at top level, by group; one blank line between
  groups and between chronicles; consecutive objects of one type share an
  ``instance`` line;
* inside an action: variables, timepoints, constraints, conditions, effects, subtasks;
  inside a method and in the initial chronicle: variables, timepoints, conditions,
  effects, subtasks, constraints (tuple order within each group);
* ``duration := e;`` and ``duration :in [a, b];`` for the duration constraints of actions
  and methods; ``[all]`` for ``[start, end]``, ``(all)`` when both bounds are open,
  ``[e]`` for a point;
* consecutive effects under the same ``when`` condition share one ``when`` block, and
  consecutive effects with the same interval and ``forall`` variables share one
  ``forall`` block; a quantifier that is a whole condition or constraint is laid out one
  item per line, one nested inside an expression stays on one line;
* expressions, intervals and types are printed by :mod:`toolchain.chronicles.printer`
  (this module only adds its refusals of names and numbers ANML cannot read back);
* minimal parentheses: binary operators are left-associative except ``implies`` (right)
  and the comparisons (non-associative); ``-`` directly before a number is part of the
  number, so ``Op("neg", (Lit(1),))`` writes ``-(1)`` and ``Lit(-1)`` writes ``-1``;
* zero-arity references have no parentheses (``moving``), task references always have
  them (``s1 : go();``, ``refines go()``); a subtask without a label (only other front
  ends make one) gets a fresh one, ``t1``, ``t2``...

Numbers: an ``int`` writes as digits, a ``Fraction`` as a decimal that reads back as the
same ``Fraction`` and is never taken for an int (``5.0``, ``0.25``). A fraction with no
finite decimal expansion (``1/3``) has no literal in ANML: in an expression it is written
as the division ``1.0 / 3.0`` (same value, but it reads back as an ``Op``); as a type
bound it cannot be written at all and raises
:class:`~toolchain.diagnostics.NotExpressible` (a ``ValueError``).

Names: keywords are contextual, so most of them still work as names; where the grammar
cannot take a name (a reference called ``forall``, a parameter called ``and``, a
subtask label called ``when``...), :func:`write` raises ``NotExpressible`` rather than
write text that would read back differently. A statement whose first word would be
taken for a keyword (``type := 3;``) is written in parentheses: ``(type := 3);``.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import replace
from fractions import Fraction

from toolchain.anml.spellings import pragma_lines
from toolchain.chronicles.model import (
    Assignment,
    Chronicle,
    Condition,
    Constraint,
    Domain,
    Effect,
    Expr,
    Interval,
    Model,
    ObjectDecl,
    ObjectType,
    Op,
    Param,
    Problem,
    Quant,
    Ref,
    StateVar,
    Subtask,
    TaskDecl,
    TypeDecl,
    ValueType,
)
from toolchain.chronicles.printer import Printer, decimal, leading_word
from toolchain.diagnostics import NotExpressible

__all__ = [
    "INDENT",
    "write",
    "write_chronicle",
    "write_domain",
    "write_expr",
    "write_interval",
    "write_problem",
    "write_type",
]

INDENT = "    "
Spellings = Mapping[str, Mapping[str, str]]

# -------------------------------------------------------------------- keywords

# Never a name where an expression starts: these always begin a literal or a quantifier.
_EXPR_KEYWORDS = frozenset({"true", "false", "forall", "exists"})
# Words that begin a statement at the top level of a file, or inside a body.
_TOP_KEYWORDS = frozenset(
    {"type", "fluent", "constant", "instance", "task", "action", "method"}
    | {"predicate", "function"}  # FAPE's declarations
    | {"when", "goal", "timepoint", "variable"}
)
_BODY_KEYWORDS = frozenset({"when", "goal", "timepoint", "variable", "motivated", "constant"})
# FAPE's `[I] contains s : t(x);`: a statement after an interval cannot start with it.
_AFTER_INTERVAL = "contains"
# A name right after an object type (a parameter, a variable, an object, a fluent...)
# cannot be one of these: the parser's state there also follows a name in an expression.
_BINDER_KEYWORDS = frozenset({"and", "or", "xor", "implies"})
# The type keywords: an object type cannot be called one of these.
_TYPE_KEYWORDS = frozenset({"boolean", "integer", "float", "rational"})

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def _check_name(name: str, what: str) -> str:
    if not _NAME.match(name):
        raise NotExpressible("ANML", f"{what} {name!r} is not an ANML name")
    return name


class _Anml(Printer):
    """The shared printer, refusing what would not read back the same (NotExpressible)."""

    def name(self, name: str, after_op: bool = False) -> str:
        _check_name(name, "name")
        if name in _EXPR_KEYWORDS or (name == "not" and not after_op):
            raise NotExpressible(
                "ANML", f"a reference to {name!r} cannot be written in ANML: it is a keyword"
            )
        return name

    def binder(self, name: str, what: str, vtype: ValueType | str) -> str:
        """A name declared right after its type (``Location l``, ``fluent boolean x``)."""
        _check_name(name, what)
        if name in _BINDER_KEYWORDS and (isinstance(vtype, str | ObjectType)):
            raise NotExpressible(
                "ANML",
                f"{what} {name!r} cannot be written in ANML after an object type: "
                "it is a keyword there",
            )
        return name

    def object_type(self, name: str) -> str:
        _check_name(name, "type")
        if name in _TYPE_KEYWORDS:
            raise NotExpressible("ANML", f"an object type cannot be called {name!r}")
        return name

    def bound(self, value: int | Fraction | None, *, real: bool) -> str:
        if value is None or not real or decimal(Fraction(value)) is not None:
            return super().bound(value, real=real)
        raise NotExpressible(
            "ANML", f"the bound {value} has no finite decimal form and cannot be written"
        )


_ANML = _Anml()
_binder = _ANML.binder
_ref = _ANML.ref
_params = _ANML.params
_first_bound = _ANML.first_bound


def write_type(vtype: ValueType) -> str:
    """``boolean``, ``integer[0, 10]``, ``float``, ``Location``..."""
    return _ANML.type(vtype)


def _type_text(vtype: ValueType | str) -> str:
    return vtype if isinstance(vtype, str) else write_type(vtype)


_Typed = Param | ObjectDecl


def write_expr(expr: Expr) -> str:
    """One expression on one line, with the fewest parentheses that read back the same."""
    return _ANML.expr(expr)


def _statement_expr(expr: Expr, keywords: frozenset[str]) -> str:
    """An expression that starts a statement: parenthesised if its first word is a keyword."""
    text = write_expr(expr)
    if leading_word(text) in keywords:
        return f"({text})"
    return text


def write_interval(interval: Interval) -> str:
    """``[all]``, ``(all)``, ``[e]``, ``[a, b]``, ``(a, b]``, ``[a, b)``, ``(a, b)``."""
    return _ANML.interval(interval)


# ------------------------------------------------------------------ statements


def _indent(lines: Iterable[str], depth: int = 1) -> list[str]:
    return [INDENT * depth + line if line else line for line in lines]


def _block(head: str, items: Sequence[list[str]]) -> list[str]:
    """``head {`` + the items indented + ``};`` (``head {};`` when there are none)."""
    if not items:
        return [f"{head} {{}};"]
    return [f"{head} {{", *_indent(line for item in items for line in item), "};"]


def _quant_lines(quant: Quant) -> list[str]:
    """A whole-statement quantifier: one body item per line (nested ones likewise)."""
    params = _params(quant.params, "quantified variable")
    items = [
        _quant_lines(item) if isinstance(item, Quant) else [f"{write_expr(item)};"]
        for item in quant.body
    ]
    return _block(f"{quant.quantifier} {params}", items)


def _expr_statement(prefix: str, expr: Expr, keywords: frozenset[str]) -> list[str]:
    """``prefix expr;``; a quantifier over the whole expression is laid out on lines."""
    if isinstance(expr, Quant):
        lines = _quant_lines(expr)
        lines[0] = prefix + lines[0]
        return lines
    text = write_expr(expr) if prefix else _statement_expr(expr, keywords)
    if prefix and leading_word(text) == _AFTER_INTERVAL:
        text = f"({text})"
    return [f"{prefix}{text};"]


def _condition(condition: Condition) -> list[str]:
    return _expr_statement(write_interval(condition.interval) + " ", condition.expr, frozenset())


def _effect_text(effect: Effect) -> str:
    return f"{_ref(effect.target)} {effect.op} {write_expr(effect.value)}"


def _effects(effects: Sequence[Effect]) -> list[list[str]]:
    """Effects as statements: shared ``when`` and ``forall`` blocks for runs that agree."""
    statements: list[list[str]] = []
    i = 0
    while i < len(effects):
        effect = effects[i]
        j = i + 1
        if effect.when:
            condition = effect.when[0]
            while j < len(effects) and effects[j].when[:1] == (condition,):
                j += 1
            inner = [replace(e, when=e.when[1:]) for e in effects[i:j]]
            head = f"when {write_interval(condition.interval)} {write_expr(condition.expr)}"
            statements.append(_block(head, _effects(inner)))
        elif effect.forall:
            key = (effect.interval, effect.forall)
            while (
                j < len(effects)
                and not effects[j].when
                and (effects[j].interval, effects[j].forall) == key
            ):
                j += 1
            params = _params(effect.forall, "quantified variable")
            head = f"{write_interval(effect.interval)} forall {params}"
            statements.append(_block(head, [[f"{_effect_text(e)};"] for e in effects[i:j]]))
        else:
            text = _effect_text(effect)
            if leading_word(text) == _AFTER_INTERVAL:
                text = f"({text})"
            statements.append([f"{write_interval(effect.interval)} {text};"])
        i = j
    return statements


def _is_duration(expr: Expr) -> bool:
    return expr == Ref("duration")


def _constraint(constraint: Constraint, kind: str, keywords: frozenset[str]) -> list[str]:
    expr = constraint.expr
    if kind != "initial" and isinstance(expr, Op):
        # `duration := e;` and `duration :in [a, b];`: at top level `duration := e` is a value
        if expr.op == "==" and _is_duration(expr.args[0]):
            return [f"duration := {write_expr(expr.args[1])};"]
        if expr.op == "and":
            low, high = expr.args
            if (
                isinstance(low, Op)
                and low.op == ">="
                and _is_duration(low.args[0])
                and isinstance(high, Op)
                and high.op == "<="
                and _is_duration(high.args[0])
            ):
                lower, upper = _first_bound(low.args[1]), write_expr(high.args[1])
                return [f"duration :in [{lower}, {upper}];"]
    return _expr_statement("", expr, keywords)


def _subtask(subtask: Subtask, label: str, keywords: frozenset[str]) -> str:
    _check_name(label, "subtask label")
    if label in keywords or label in _EXPR_KEYWORDS or label == "not":
        raise NotExpressible(
            "ANML", f"a subtask label cannot be called {label!r} here: it is a keyword"
        )
    task = _check_name(subtask.task, "task")
    args = ", ".join(write_expr(a) for a in subtask.args)
    return f"{label} : {task}({args});"


def _labels(subtasks: Sequence[Subtask]) -> list[str]:
    """Each subtask's label; one without a label gets a fresh ``t1``, ``t2``..."""
    taken = {s.label for s in subtasks if s.label is not None}
    labels: list[str] = []
    counter = 0
    for subtask in subtasks:
        if subtask.label is not None:
            labels.append(subtask.label)
            continue
        counter += 1
        while f"t{counter}" in taken:
            counter += 1
        taken.add(f"t{counter}")
        labels.append(f"t{counter}")
    return labels


def _grouped(items: Sequence[_Typed]) -> list[tuple[str | ValueType, list[str]]]:
    """Consecutive items of one type together: ``[(type, [names])]``."""
    groups: list[tuple[str | ValueType, list[str]]] = []
    for item in items:
        if groups and groups[-1][0] == item.type:
            groups[-1][1].append(item.name)
        else:
            groups.append((item.type, [item.name]))
    return groups


def _sections(chronicle: Chronicle, keywords: frozenset[str]) -> list[list[list[str]]]:
    """The chronicle's statements, in canonical order, by group (each a list of statements)."""
    variables = [
        [f"variable {_type_text(t)} {', '.join(_binder(n, 'variable', t) for n in names)};"]
        for t, names in _grouped(chronicle.variables)
    ]
    names = [_check_name(t.name, "timepoint") for t in chronicle.timepoints]
    timepoints = [[f"timepoint {', '.join(names)};"]] if names else []
    constraints = [_constraint(c, chronicle.kind, keywords) for c in chronicle.constraints]
    conditions = [_condition(c) for c in chronicle.conditions]
    effects = _effects(chronicle.effects)
    labels = _labels(chronicle.subtasks)
    subtasks = [
        [_subtask(s, label, keywords)] for s, label in zip(chronicle.subtasks, labels, strict=True)
    ]
    if chronicle.kind == "action":
        return [variables, timepoints, constraints, conditions, effects, subtasks]
    return [variables, timepoints, conditions, effects, subtasks, constraints]


def _body(chronicle: Chronicle) -> list[str]:
    return [
        line
        for section in _sections(chronicle, _BODY_KEYWORDS)
        for statement in section
        for line in statement
    ]


def write_chronicle(chronicle: Chronicle) -> str:
    """An action or a method declaration (``action ... { ... };``)."""
    return "\n".join(_chronicle_lines(chronicle)) + "\n"


def _chronicle_lines(chronicle: Chronicle) -> list[str]:
    name = _check_name(chronicle.name, chronicle.kind)
    head = f"{chronicle.kind} {name}{_params(chronicle.params)}"
    if chronicle.kind == "method":
        if chronicle.task is None:
            raise NotExpressible("ANML", f"method {name!r} refines no task")
        task = _check_name(chronicle.task.name, "task")
        args = ", ".join(write_expr(a) for a in chronicle.task.args)
        head += f" refines {task}({args})"
    elif chronicle.kind != "action":
        raise ValueError("only actions and methods are declarations; see write_problem")
    body = _body(chronicle)
    if not body:
        return [f"{head} {{}};"]
    return [f"{head} {{", *_indent(body), "};"]


# ---------------------------------------------------------------- declarations


def _type_decl(decl: TypeDecl) -> str:
    name = _check_name(decl.name, "type")
    if decl.parent is None:
        return f"type {name};"
    return f"type {name} < {_check_name(decl.parent, 'type')};"


def _state_var(keyword: str, var: StateVar) -> str:
    text = f"{keyword} {write_type(var.type)} {_binder(var.name, keyword, var.type)}"
    if var.params:
        text += _params(var.params)
    if var.default is not None:
        text += f" := {write_expr(var.default)}"
    return text + ";"


def _task_decl(task: TaskDecl) -> str:
    return f"task {_check_name(task.name, 'task')}{_params(task.params)};"


def _join(blocks: Iterable[list[str]]) -> str:
    """Non-empty blocks of lines, one blank line apart, ending with one newline."""
    kept = ["\n".join(block) for block in blocks if block]
    return "\n\n".join(kept) + "\n" if kept else ""


def _instances(objects: Sequence[ObjectDecl]) -> list[str]:
    """``instance T a, b;``: consecutive objects of one type on one line."""
    lines = []
    for vtype, names in _grouped(objects):
        type_name = _check_name(_type_text(vtype), "type")
        if type_name in _TYPE_KEYWORDS:
            raise NotExpressible("ANML", f"objects cannot be of type {type_name!r}")
        lines.append(
            f"instance {type_name} {', '.join(_binder(n, 'object', type_name) for n in names)};"
        )
    return lines


def _domain_blocks(domain: Domain) -> list[list[str]]:
    return [
        [_type_decl(t) for t in domain.types],
        _instances(domain.objects),
        [_state_var("constant", c) for c in domain.constants],
        [_state_var("fluent", f) for f in domain.fluents],
        [_task_decl(t) for t in domain.tasks],
        *(_chronicle_lines(a) for a in domain.actions),
        *(_chronicle_lines(m) for m in domain.methods),
    ]


def _value(value: Assignment) -> str:
    text = f"{_ref(value.target)} := {write_expr(value.value)}"
    if leading_word(text) in _TOP_KEYWORDS:
        return f"({text});"
    return text + ";"


def _problem_blocks(problem: Problem) -> list[list[str]]:
    sections = _sections(problem.init, _TOP_KEYWORDS)
    return [
        _instances(problem.objects),
        [_value(v) for v in problem.values],
        *([line for statement in section for line in statement] for section in sections),
    ]


_DOMAIN_KINDS = ("type", "sv", "task", "action", "method")


def _domain_pragmas(domain: Domain, spellings: Spellings) -> list[str]:
    objects = {"object": {o.name for o in domain.objects}}
    kinds = (*_DOMAIN_KINDS, "object")
    return pragma_lines(spellings, kinds, define=("domain",), only=objects)


def _problem_pragmas(problem: Problem, spellings: Spellings) -> list[str]:
    objects = {"object": {o.name for o in problem.objects}}
    return pragma_lines(spellings, ("object",), define=("problem",), only=objects)


def write_domain(domain: Domain, spellings: Spellings | None = None) -> str:
    """Types, the domain's objects, constants, fluents, tasks, actions and methods;
    first the ``// @hddl`` lines of ``spellings`` (:attr:`Model.spellings`) for them."""
    return _join([_domain_pragmas(domain, spellings or {}), *_domain_blocks(domain)])


def write_problem(problem: Problem, spellings: Spellings | None = None) -> str:
    """Objects, values, then the initial chronicle's statements at top level; first the
    ``// @hddl`` lines of ``spellings`` for the problem's name and objects."""
    return _join([_problem_pragmas(problem, spellings or {}), *_problem_blocks(problem)])


def write(model: Model) -> str:
    """The whole model as one canonical ANML file (domain first, then problem), with the
    ``// @hddl`` lines of its spellings first."""
    objects = {"object": {o.name for o in model.objects}}
    pragmas = pragma_lines(
        model.spellings, (*_DOMAIN_KINDS, "object"), define=("domain", "problem"), only=objects
    )
    return _join([pragmas, *_domain_blocks(model.domain), *_problem_blocks(model.problem)])
