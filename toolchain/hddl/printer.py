"""The HDDL printer: the HDDL form (:mod:`.form`) as text, the reader's inverse.

One layout, so that the written form is canonical: sections one item a line, a formula
on one line, two spaces a level, a blank line between a domain's definitions.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

from toolchain.hddl.form import (
    Action,
    DomainForm,
    Method,
    Network,
    ProblemForm,
    SExp,
    TypedNames,
    requirements,
)

__all__ = ["INDENT", "print_domain", "print_problem", "sexp"]

INDENT = "  "


def sexp(expr: SExp) -> str:
    """A formula on one line."""
    if isinstance(expr, str):
        return expr
    return "(" + " ".join(sexp(e) for e in expr) + ")"


def params(items: Sequence[tuple[str, str]]) -> str:
    return " ".join(f"?{name} - {type_name}" for name, type_name in items)


def _head(name: str, items: Sequence[tuple[str, str]]) -> str:
    text = params(items)
    return f"({name}{' ' + text if text else ''})"


def _section(key: str, items: Sequence[SExp]) -> list[str]:
    """``:key item`` or ``:key (and item...)`` one item a line; nothing when empty."""
    if not items:
        return []
    if len(items) == 1:
        return [f"{INDENT}{key} {sexp(items[0])}"]
    return [f"{INDENT}{key} (and", *[f"{INDENT * 2}{sexp(i)}" for i in items], f"{INDENT})"]


def _block(head: str, lines: Sequence[str]) -> list[str]:
    return [f"{INDENT}{head}", *[f"{INDENT * 2}{line}" for line in lines], f"{INDENT})"]


def _typed(groups: Sequence[TypedNames]) -> list[str]:
    return [f"{' '.join(names)} - {type_name}" for names, type_name in groups]


def _conjunction(items: Sequence[SExp]) -> str:
    return sexp(items[0]) if len(items) == 1 else sexp(("and", *items))


def _network(network: Network) -> list[str]:
    lines: list[str] = []
    calls = [call if label is None else (label, call) for label, call in network.subtasks]
    lines += _section(":ordered-subtasks" if network.ordered else ":subtasks", calls)
    lines += _section(":ordering", network.orderings)
    lines += _section(":constraints", network.constraints)
    return lines


def _action(action: Action) -> list[str]:
    keyword = "durative-action" if action.durative else "action"
    lines = [f"(:{keyword} {action.name}", f"{INDENT}:parameters ({params(action.params)})"]
    if action.durative:
        duration = _conjunction(action.duration) if action.duration else "(>= ?duration 0)"
        lines.append(f"{INDENT}:duration {duration}")
    lines += _section(":condition" if action.durative else ":precondition", action.conditions)
    lines += _section(":effect", action.effects)
    return [*lines, ")"]


def _method(method: Method) -> list[str]:
    keyword = "durative-method" if method.durative else "method"
    lines = [
        f"(:{keyword} {method.name}",
        f"{INDENT}:parameters ({params(method.params)})",
        f"{INDENT}:task {sexp(method.task)}",
    ]
    if method.duration:
        lines.append(f"{INDENT}:duration {_conjunction(method.duration)}")
    lines += _section(":condition" if method.durative else ":precondition", method.conditions)
    lines += _network(method.network)
    return [*lines, ")"]


def print_domain(domain: DomainForm) -> str:
    body: list[str] = []
    if domain.types:
        body += _block("(:types", _typed(domain.types))
    if domain.constants:
        body += _block("(:constants", _typed(domain.constants))
    if domain.predicates:
        body += _block("(:predicates", [_head(n, p) for n, p in domain.predicates])
    if domain.functions:
        lines = [f"{_head(f.name, f.params)} - {f.type}" for f in domain.functions]
        body += _block("(:functions", lines)
    parts = [body] if body else []
    if domain.tasks:
        parts.append(
            [f"{INDENT}(:task {name} :parameters ({params(p)}))" for name, p in domain.tasks]
        )
    # tasks, methods, actions: the order of the HDDL paper's grammar, which UP's reader and
    # pandaPIparser require
    for definition in itertools.chain(map(_method, domain.methods), map(_action, domain.actions)):
        parts.append([f"{INDENT}{line}" for line in definition])
    head = [
        f"(define (domain {domain.name})",
        f"{INDENT}(:requirements {' '.join(requirements(domain))})",
    ]
    blank_separated = [line for i, part in enumerate(parts) for line in ([""] * (i > 0) + part)]
    return "\n".join([*head, *blank_separated, ")"]) + "\n"


def print_problem(problem: ProblemForm) -> str:
    lines = [f"(define (problem {problem.name})", f"{INDENT}(:domain {problem.domain})"]
    if problem.objects:
        lines += _block("(:objects", _typed(problem.objects))
    if problem.htn is not None:
        htn = ["(:htn", f"{INDENT}:parameters ({params(problem.htn.params)})"]
        htn += [*_network(problem.htn.network), ")"]
        lines += [f"{INDENT}{line}" for line in htn]
    lines += _block("(:init", [sexp(fact) for fact in problem.init])
    if problem.goals:
        lines += _block("(:goal", [_conjunction(problem.goals)])
    return "\n".join([*lines, ")"]) + "\n"
