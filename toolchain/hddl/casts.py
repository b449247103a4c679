"""IPC files as they are: a variable of a supertype passed where a subtype is wanted.

HDDL planners ground a method over the objects of its parameters' types and keep the
groundings whose subtasks exist: a method ``(?v - vehicle)`` with the subtask
``(drive ?v ...)`` where ``drive`` takes a ``truck`` applies only where ``?v`` is a truck —
a cast. The chronicle model types every argument, so the reader writes that meaning out:
the variable's type is narrowed to the subtype (a warning says so, at the argument). Two
uses that want types neither below the other can never hold together (a type has one
parent): an error there.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from toolchain.chronicles import model as m
from toolchain.hddl.names import Spellings

__all__ = ["narrow_casts"]

Report = Callable[[m.Span | None, str, str | None], None]


def narrow_casts(model: m.Model, warn: Report, error: Report, names: Spellings) -> m.Model:
    """``model`` with the variables of its methods and of the problem's task network
    narrowed to the types their subtasks (and a method's task) take; ``names`` spells the
    model's names as the file did, for the messages."""
    parents = {t.name: t.parent or m.ROOT_TYPE for t in model.domain.types}
    signatures: dict[str, tuple[m.Param, ...]] = {t.name: t.params for t in model.domain.tasks}
    tasks = set(signatures)
    for action in model.domain.actions:
        signatures.setdefault(action.name, action.params)

    def below(a: str, b: str) -> bool:
        """Whether type ``a`` is ``b`` or below it."""
        if b == m.ROOT_TYPE:
            return True
        seen = set()
        while a != m.ROOT_TYPE and a not in seen:
            if a == b:
                return True
            seen.add(a)
            a = parents.get(a, m.ROOT_TYPE)
        return False

    def narrowed(chronicle: m.Chronicle) -> m.Chronicle:
        declared = {p.name: p for p in (*chronicle.params, *chronicle.variables)}
        types: dict[str, str] = {}
        uses: list[tuple[str, tuple[m.Expr, ...], tuple[m.Param, ...]]] = [
            (s.task, s.args, signatures.get(s.task, ())) for s in chronicle.subtasks
        ]
        if chronicle.task is not None:
            task = chronicle.task
            uses.insert(0, (task.name, task.args, signatures.get(task.name, ())))
        for callee, args, params in uses:
            for arg, param in zip(args, params, strict=False):
                if not isinstance(arg, m.Ref) or arg.args or arg.name not in declared:
                    continue
                have_type = declared[arg.name].type
                if not isinstance(have_type, m.ObjectType) or not isinstance(
                    param.type, m.ObjectType
                ):
                    continue
                have = types.get(arg.name, have_type.name)
                want = param.type.name
                if below(have, want):
                    continue
                kind = "task" if callee in tasks else "action"
                what = f"'?{arg.name}' (a {names.name('type', have)})"
                into = f"'{names.name(kind, callee)}' as a {names.name('type', want)}"
                if below(want, have):
                    types[arg.name] = want
                    warn(
                        arg.span,
                        f"{what} is passed to {into}: {_what(chronicle, names)} applies only "
                        "where it is one, as HDDL planners ground it (its type is narrowed)",
                        f"declare '?{arg.name}' - {names.name('type', want)}",
                    )
                else:
                    error(
                        arg.span,
                        f"{what} is passed to {into}: no object is both (a type has one parent)",
                        "pass a variable of that type",
                    )
        if not types:
            return chronicle

        def retyped(params: tuple[m.Param, ...]) -> tuple[m.Param, ...]:
            return tuple(
                replace(p, type=m.ObjectType(types[p.name], p.type.span)) if p.name in types else p
                for p in params
            )

        return replace(
            chronicle, params=retyped(chronicle.params), variables=retyped(chronicle.variables)
        )

    methods = tuple(narrowed(x) for x in model.domain.methods)
    init = narrowed(model.problem.init)
    if methods == model.domain.methods and init == model.problem.init:
        return model
    domain = replace(model.domain, methods=methods)
    return replace(model, domain=domain, problem=replace(model.problem, init=init))


def _what(chronicle: m.Chronicle, names: Spellings) -> str:
    if chronicle.kind == "initial":
        return "the problem's task network"
    return f"the method '{names.name('method', chronicle.name)}'"
