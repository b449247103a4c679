"""Hypothesis strategies for chronicle models that ANML can represent.

The models are *syntactically* representable (the writer can write them and the parser
reads them back to the same model); they are not type-correct: a fluent may be
applied to the wrong number of arguments, a condition may be an integer. Names come
from a safe alphabet that avoids every keyword of the grammar, so no statement starts
with a word the parser would take for a keyword.

Entry points: :func:`models` (the whole thing), and its parts :func:`exprs`,
:func:`intervals`, :func:`effects`, :func:`chronicles`, :func:`domains`,
:func:`problems`, for tests that need only a piece.
"""

from __future__ import annotations

import operator
import string
from dataclasses import fields, is_dataclass, replace
from fractions import Fraction
from typing import Literal, TypeVar

from hypothesis import strategies as st

from toolchain.chronicles.model import (
    END,
    START,
    Assignment,
    BoolType,
    Chronicle,
    Condition,
    Constraint,
    Domain,
    Effect,
    EffectOp,
    Expr,
    Interval,
    IntType,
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
    StateVar,
    Subtask,
    TaskDecl,
    TimepointDecl,
    TypeDecl,
    ValueType,
    Wildcard,
)

KEYWORDS = frozenset(
    {
        # declarations and statements
        "type", "fluent", "constant", "instance", "task", "action", "method", "refines",
        "when", "goal", "timepoint", "variable",
        # expressions and intervals
        "forall", "exists", "not", "and", "or", "xor", "implies", "true", "false", "all",
        # types
        "boolean", "integer", "float", "rational", "infinity", "object",
        # words with a meaning the writer treats specially
        "duration",
    }
)  # fmt: skip

BINARY_OPS: tuple[OpName, ...] = (
    "and", "or", "xor", "implies",
    "==", "!=", "<", "<=", ">", ">=",
    "+", "-", "*", "/",
)  # fmt: skip

EFFECT_OPS: tuple[EffectOp, ...] = (":=", ":+=", ":-=")

T = TypeVar("T")

# ------------------------------------------------------------------------ names

_FIRST = string.ascii_letters
_REST = string.ascii_letters + string.digits + "_"
names = st.builds(operator.add, st.sampled_from(_FIRST), st.text(_REST, max_size=5)).filter(
    lambda n: n not in KEYWORDS
)
"""A name that is no keyword anywhere in the grammar: ``[A-Za-z][A-Za-z0-9_]{0,5}`` (built
from its two parts: cheaper to draw than ``st.from_regex``)."""

type_names = names.filter(lambda n: n.lower() not in KEYWORDS)


def unique_names(min_size: int = 0, max_size: int = 4) -> st.SearchStrategy[list[str]]:
    return st.lists(names, min_size=min_size, max_size=max_size, unique=True)


# ---------------------------------------------------------------------- numbers


def _finite_fractions() -> st.SearchStrategy[Fraction]:
    """Fractions with a finite decimal expansion (the only ones ANML can spell)."""
    return st.builds(
        lambda n, twos, fives: Fraction(n, 2**twos * 5**fives),
        st.integers(-1000, 1000),
        st.integers(0, 3),
        st.integers(0, 3),
    )


fractions = _finite_fractions()

literals: st.SearchStrategy[Lit] = st.one_of(
    st.builds(Lit, st.integers(-50, 50)),
    st.builds(Lit, st.booleans()),
    st.builds(Lit, fractions),
)

# ------------------------------------------------------------------------ types

value_types: st.SearchStrategy[ValueType] = st.one_of(
    st.just(BoolType()),
    st.builds(
        IntType,
        st.none() | st.integers(-100, 100),
        st.none() | st.integers(-100, 100),
    ),
    st.builds(RealType, st.none() | fractions, st.none() | fractions),
    st.builds(ObjectType, type_names),
)


def params(min_size: int = 0, max_size: int = 3) -> st.SearchStrategy[tuple[Param, ...]]:
    return unique_names(min_size, max_size).flatmap(
        lambda ns: st.tuples(*(st.builds(Param, st.just(n), value_types) for n in ns))
    )


# ------------------------------------------------------------------ expressions

timepoint_refs: st.SearchStrategy[Expr] = st.one_of(
    st.just(START),
    st.just(END),
    st.builds(lambda n: Ref("start", (Ref(n),)), names),
    st.builds(lambda n: Ref("end", (Ref(n),)), names),
)

atoms: st.SearchStrategy[Expr] = st.one_of(
    literals,
    st.builds(Ref, names),
    timepoint_refs,
)


def _compound(children: st.SearchStrategy[Expr]) -> st.SearchStrategy[Expr]:
    return st.one_of(
        st.builds(lambda op, a, b: Op(op, (a, b)), st.sampled_from(BINARY_OPS), children, children),
        st.builds(lambda a: Op("not", (a,)), children),
        st.builds(lambda a: Op("neg", (a,)), children),
        st.builds(Ref, names, st.lists(children, min_size=1, max_size=3).map(tuple)),
        st.builds(
            Quant,
            st.sampled_from(("forall", "exists")),
            params(0, 2),
            st.lists(children, max_size=3).map(tuple),
        ),
    )


exprs: st.SearchStrategy[Expr] = st.recursive(atoms, _compound, max_leaves=8)
"""Any expression: nested operators, references with arguments, quantifiers."""

small_exprs: st.SearchStrategy[Expr] = st.recursive(atoms, _compound, max_leaves=3)

timepoints: st.SearchStrategy[Expr] = st.one_of(
    timepoint_refs,
    st.builds(Lit, st.integers(0, 100)),
    st.builds(
        lambda tp, op, k: Op(op, (tp, Lit(k))),
        timepoint_refs,
        st.sampled_from(("+", "-")),
        st.integers(0, 20),
    ),
    small_exprs,
)
"""Timepoint expressions: ``start``, ``end(s1)``, ``start + 10``, ``10``..."""

intervals: st.SearchStrategy[Interval] = st.one_of(
    st.just(Interval(START, END)),
    st.just(Interval(START, END, True, True)),
    timepoints.map(lambda t: Interval(t, t)),
    st.builds(Interval, timepoints, timepoints, st.booleans(), st.booleans()),
)
"""``[all]``, ``(all)``, points, and two-bound intervals with open or closed ends."""

# ------------------------------------------------------------------- statements

conditions: st.SearchStrategy[Condition] = st.builds(Condition, intervals, exprs)

targets: st.SearchStrategy[Ref] = st.builds(
    Ref, names, st.lists(small_exprs, max_size=3).map(tuple)
)

effects: st.SearchStrategy[Effect] = st.builds(
    Effect,
    intervals,
    targets,
    st.sampled_from(EFFECT_OPS),
    exprs,
    params(0, 2),
    st.lists(conditions, max_size=2).map(tuple),
)
"""Effects, some under ``forall`` variables, some conditional (``when``)."""


def _duration(e: Expr) -> Expr:
    return Op("==", (Ref("duration"), e))


def _duration_in(a: Expr, b: Expr) -> Expr:
    d = Ref("duration")
    return Op("and", (Op(">=", (d, a)), Op("<=", (d, b))))


def constraints(kind: str) -> st.SearchStrategy[Constraint]:
    """Constraints; in actions and methods also ``duration := e`` and ``duration :in``."""
    ordering = st.builds(
        lambda a, op, b: Op(op, (Ref("end", (Ref(a),)), Ref("start", (Ref(b),)))),
        names,
        st.sampled_from(("<", "<=", "==")),
        names,
    )
    plain = st.one_of(exprs, ordering)
    if kind == "initial":
        return st.builds(Constraint, plain)
    return st.builds(
        Constraint,
        st.one_of(
            plain, small_exprs.map(_duration), st.builds(_duration_in, small_exprs, small_exprs)
        ),
    )


def subtasks(max_size: int = 3) -> st.SearchStrategy[tuple[Subtask, ...]]:
    """Labelled subtasks (labels are unique within a chronicle)."""
    return unique_names(0, max_size).flatmap(
        lambda labels: st.tuples(
            *(
                st.builds(
                    Subtask,
                    st.just(label),
                    names,
                    st.lists(small_exprs, max_size=3).map(tuple),
                )
                for label in labels
            )
        )
    )


def chronicles(kind: Literal["action", "method", "initial"]) -> st.SearchStrategy[Chronicle]:
    """An action, a method (refining some task) or an initial chronicle."""
    is_initial = kind == "initial"
    task = (
        st.builds(Ref, names, st.lists(st.builds(Ref, names), max_size=3).map(tuple))
        if kind == "method"
        else st.none()
    )
    return st.builds(
        Chronicle,
        kind=st.just(kind),
        name=st.just("initial") if is_initial else names,
        params=st.just(()) if is_initial else params(),
        task=task,
        variables=params(0, 2),
        timepoints=unique_names(0, 2).map(lambda ns: tuple(TimepointDecl(n) for n in ns)),
        constraints=st.lists(constraints(kind), max_size=3).map(tuple),
        conditions=st.lists(conditions, max_size=3).map(tuple),
        effects=st.lists(effects, max_size=3).map(tuple),
        subtasks=subtasks(),
    )


# ------------------------------------------------------------ domains, problems


def _types(decl_names: list[str]) -> st.SearchStrategy[tuple[TypeDecl, ...]]:
    return st.tuples(
        *(
            st.builds(TypeDecl, st.just(n), st.none() | st.sampled_from(decl_names) | type_names)
            for n in decl_names
        )
    )


state_vars: st.SearchStrategy[StateVar] = st.builds(
    StateVar, names, params(), value_types, st.none() | small_exprs
)

objects: st.SearchStrategy[tuple[ObjectDecl, ...]] = st.lists(
    st.builds(ObjectDecl, names, type_names), max_size=4
).map(tuple)

domains: st.SearchStrategy[Domain] = st.builds(
    Domain,
    st.lists(type_names, max_size=4, unique=True).flatmap(_types),
    st.lists(state_vars, max_size=3).map(tuple),
    st.lists(state_vars, max_size=3).map(tuple),
    st.lists(st.builds(TaskDecl, names, params()), max_size=2).map(tuple),
    st.lists(chronicles("action"), max_size=2).map(tuple),
    st.lists(chronicles("method"), max_size=2).map(tuple),
    objects,
)
"""Types (with parents), constants and fluents (with defaults), tasks, actions, methods,
and the domain's own objects."""


def declares_chronicles(domain: Domain) -> bool:
    """Whether a file holding ``domain`` makes its ``instance`` lines the domain's."""
    return bool(domain.tasks or domain.actions or domain.methods)


_value_args: st.SearchStrategy[Expr] = st.one_of(
    st.builds(Ref, names), st.builds(Wildcard), literals
)

values: st.SearchStrategy[Assignment] = st.builds(
    Assignment,
    st.builds(Ref, names, st.lists(_value_args, max_size=3).map(tuple)),
    small_exprs,
)
"""Untimed values, wildcard arguments included: ``distance(a, *) := 0;``."""

problems: st.SearchStrategy[Problem] = st.builds(
    Problem, objects, st.lists(values, max_size=3).map(tuple), chronicles("initial")
)
"""Objects, values, and an initial chronicle: initial and timed effects, goals, goal
subtasks and their orderings."""


@st.composite
def models(draw: st.DrawFn, *, split: bool = False) -> Model:
    """Whole models: a domain and a problem (either may be empty).

    As the parser builds them: the ``instance`` lines of a file that declares tasks or
    chronicles are the domain's objects, those of any other file the problem's. With
    ``split=False`` the model comes from one file (only one side has objects); with
    ``split=True`` from a domain file and a problem file read together.
    """
    domain = draw(domains)
    problem = draw(problems)
    if not declares_chronicles(domain):
        domain = replace(domain, objects=())
    elif not split:
        problem = replace(problem, objects=())
    return Model(domain, problem)


# ------------------------------------------------------------ keywords as names

_NOT_NAMES = frozenset({"op", "quantifier", "kind"})  # str fields that hold no name
_KEEP = frozenset({"initial"})  # the initial chronicle's fixed name


def _names_in(node: object, found: set[str]) -> None:
    if isinstance(node, tuple):
        for item in node:
            _names_in(item, found)
    elif is_dataclass(node):
        for f in fields(node):
            value = getattr(node, f.name)
            if isinstance(value, str) and f.name not in _NOT_NAMES:
                found.add(value)
            else:
                _names_in(value, found)


def names_in(node: object) -> set[str]:
    """Every name in ``node``: types, fluents, objects, labels, parameters..."""
    found: set[str] = set()
    _names_in(node, found)
    return found


def rename(node: T, mapping: dict[str, str]) -> T:
    """``node`` with every name in ``mapping`` replaced (spans, ops and kinds untouched)."""
    if isinstance(node, tuple):
        return tuple(rename(item, mapping) for item in node)  # type: ignore[return-value]
    if not is_dataclass(node) or isinstance(node, type):
        return node
    changes: dict[str, object] = {}
    for f in fields(node):
        if not f.init:
            continue
        value = getattr(node, f.name)
        if isinstance(value, str) and f.name not in _NOT_NAMES:
            changes[f.name] = mapping.get(value, value)
        elif isinstance(value, tuple) or is_dataclass(value):
            changes[f.name] = rename(value, mapping)
    return replace(node, **changes)


# `object` is left out: `type A < object;` is `type A;`, a rename into it is no model
# the parser builds.
GRAMMAR_WORDS = tuple(
    sorted((KEYWORDS - {"object"}) | {"start", "end", "in", "increase", "decrease"})
)


@st.composite
def models_with_keyword_names(draw: st.DrawFn) -> Model:
    """A model where some names (any of them: types, fluents, labels, parameters...) are
    replaced by words the grammar uses. Many of these cannot be written; the writer
    must then refuse (``ValueError``) rather than write text that reads back differently."""
    model = draw(models())
    found = names_in(model)
    candidates = sorted(found - _KEEP)
    if not candidates:
        return model
    chosen = draw(st.lists(st.sampled_from(candidates), min_size=1, max_size=3, unique=True))
    free = [w for w in GRAMMAR_WORDS if w not in found]  # no two names may merge
    size = min(len(chosen), len(free))
    words = draw(st.lists(st.sampled_from(free), min_size=size, max_size=size, unique=True))
    return rename(model, dict(zip(chosen, words, strict=False)))
