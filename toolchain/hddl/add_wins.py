"""PDDL's rule for an action that deletes and adds the same atom, in chronicles: the add wins.

In PDDL and HDDL an action's deletes are applied before its adds, so
``(and (not (level ?s ?a)) (level ?s ?b))`` with ``?a = ?b`` leaves ``(level ?s ?a)``
true. In the chronicle model two effects on one state variable at one time are a
conflict (the chronicle is inconsistent), so the reader writes the PDDL meaning out: each
delete that an add of the same action and time may hit is guarded by "the add does not
hit this atom",

```anml
when [end] a != b {
    [end] level(s, a) := false;
};
[end] level(s, b) := true;
```

exact for every binding: where ``a = b`` only the add happens, elsewhere both. The guard of
a delete ``p(x...)`` is the conjunction, over the adds ``p(y...)`` at the same time, of
"not (x = y, position by position)" — with the add's own ``when`` conditions in it, and
its ``forall`` variables under ``exists`` — simplified: positions equal as written drop
out, two different objects never meet (that add is left out), a term implied by another
is dropped (``a != b`` makes ``not (p == q and a == b)`` redundant). A delete that some
unconditional add always hits never happens and is left out.

:func:`guarded` makes the guards (the reader); :func:`unguarded` takes them off again
(the writer: HDDL says it by itself), and says which delete/add pairs of a model *without*
the guards are conflicts that HDDL would read as "the add wins" (an action from ANML: the
writer makes them preconditions).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from toolchain.chronicles import model as m
from toolchain.chronicles.walk import substitute

__all__ = ["Term", "guarded", "unguarded"]

IsObject = Callable[[str], bool]
"""Whether a name (in the chronicle) is an object of the model."""


@dataclass(frozen=True)
class Term:
    """One add that may hit a delete: where the arguments must be equal, and under what
    (the add's ``when``, its ``forall`` variables)."""

    equal: tuple[tuple[m.Expr, m.Expr], ...]
    when: tuple[m.Condition, ...]
    forall: tuple[m.Param, ...]

    @property
    def static(self) -> bool:
        return not self.when and not self.forall

    def expr(self, span: m.Span | None) -> m.Expr:
        """ "The add hits the atom" (without its ``when`` conditions' times)."""
        parts: list[m.Expr] = [m.Op("==", (a, b), span) for a, b in self.equal]
        parts += [c.expr for c in self.when]
        body: m.Expr = parts[0] if parts else m.Lit(True, span)
        for part in parts[1:]:
            body = m.Op("and", (body, part), span)
        if self.forall:
            return m.Quant("exists", self.forall, (body,), span)
        return body


def _is_delete(effect: m.Effect) -> bool:
    return effect.op == ":=" and isinstance(effect.value, m.Lit) and effect.value.value is False


def _is_add(effect: m.Effect) -> bool:
    return effect.op == ":=" and isinstance(effect.value, m.Lit) and effect.value.value is True


def _rank(order: Sequence[str]) -> Callable[[m.Expr], tuple[int, str]]:
    index = {name: i for i, name in enumerate(order)}

    def rank(expr: m.Expr) -> tuple[int, str]:
        name = expr.name if isinstance(expr, m.Ref) else ""
        return index.get(name, len(index)), name

    return rank


def terms(
    delete: m.Effect,
    effects: Sequence[m.Effect],
    order: Sequence[str],
    is_object: IsObject,
) -> list[Term] | None:
    """The adds of ``effects`` that may hit ``delete`` (same state variable, same time),
    simplified; None when one always hits it."""
    rank = _rank(order)
    out: list[Term] = []
    for add in effects:
        if not _is_add(add) or add.target.name != delete.target.name:
            continue
        add = _apart(add, delete)
        if add.interval != delete.interval or len(add.target.args) != len(delete.target.args):
            continue
        equal: list[tuple[m.Expr, m.Expr]] = []
        never = False
        for x, y in zip(delete.target.args, add.target.args, strict=True):
            if x == y:
                continue
            if _object(x, is_object) and _object(y, is_object):
                never = True  # two different objects
                break
            equal.append((x, y) if rank(x) <= rank(y) else (y, x))
        if never:
            continue
        pairs = tuple(sorted(set(equal), key=lambda p: (rank(p[0]), rank(p[1]))))
        term = Term(pairs, add.when, add.forall)
        if term.static and not term.equal:
            return None  # this add always hits the atom: the delete never happens
        out.append(term)
    # "not s" implies "not (s and more)": a term whose equalities hold a static term's goes
    kept: list[Term] = []
    for term in sorted(out, key=lambda t: (not t.static, len(t.equal))):
        if term not in kept and not any(k.static and set(k.equal) <= set(term.equal) for k in kept):
            kept.append(term)
    return sorted(kept, key=out.index)


def _apart(add: m.Effect, delete: m.Effect) -> m.Effect:
    """``add`` with its ``forall`` variables renamed apart from the delete's own (each
    effect's ``forall`` binds its variables: ``?z`` of one is not ``?z`` of the other)."""
    taken = {p.name for p in delete.forall}
    clash = [p for p in add.forall if p.name in taken]
    if not clash:
        return add
    taken |= {p.name for p in add.forall}
    names: dict[str, str] = {}
    for param in clash:
        index = 1
        while f"{param.name}_{index}" in taken:
            index += 1
        names[param.name] = f"{param.name}_{index}"
        taken.add(names[param.name])
    mapping: dict[str, m.Expr] = {old: m.Ref(new) for old, new in names.items()}
    target = substitute(add.target, mapping)
    assert isinstance(target, m.Ref)
    return replace(
        add,
        target=target,
        forall=tuple(replace(p, name=names.get(p.name, p.name)) for p in add.forall),
        when=tuple(replace(c, expr=substitute(c.expr, mapping)) for c in add.when),
    )


def _object(expr: m.Expr, is_object: IsObject) -> bool:
    return isinstance(expr, m.Ref) and not expr.args and is_object(expr.name)


def guard(delete: m.Effect, found: Sequence[Term]) -> tuple[m.Condition, ...]:
    """The ``when`` conditions "no add hits it": one per time (the static ones at the
    delete's own time)."""
    span = delete.span
    point = m.Interval(delete.interval.start, delete.interval.start)
    by_time: dict[m.Interval, list[m.Expr]] = {}
    for term in found:
        times = {c.interval for c in term.when}
        interval = next(iter(times)) if len(times) == 1 else point
        by_time.setdefault(interval, []).append(_negation(term.expr(span), span))
    out = []
    for interval, parts in by_time.items():
        expr = parts[0]
        for part in parts[1:]:
            expr = m.Op("and", (expr, part), span)
        out.append(m.Condition(interval, expr, span))
    return tuple(out)


def _negation(expr: m.Expr, span: m.Span | None) -> m.Expr:
    if isinstance(expr, m.Op) and expr.op == "==":
        return m.Op("!=", expr.args, span)
    return m.Op("not", (expr,), span)


def mixed_times(found: Sequence[Term]) -> bool:
    """Whether an add that may hit a delete has ``when`` conditions at several times
    (its negation is no conjunction of timed conditions)."""
    return any(len({c.interval for c in t.when}) > 1 for t in found)


def guarded(
    effects: Sequence[m.Effect],
    order: Sequence[str],
    is_object: IsObject,
    refuse: Callable[[m.Effect], None],
) -> tuple[m.Effect, ...]:
    """``effects`` with every delete an add may hit guarded (the module's docstring);
    ``refuse`` is told of a delete whose guard has no chronicle form."""
    out = []
    for effect in effects:
        if not _is_delete(effect):
            out.append(effect)
            continue
        found = terms(effect, effects, order, is_object)
        if found is None:
            continue
        if mixed_times(found):
            refuse(effect)
            out.append(effect)
            continue
        if found:
            effect = replace(effect, when=(*guard(effect, found), *effect.when))
        out.append(effect)
    return tuple(out)


def unguarded(
    effects: Sequence[m.Effect], order: Sequence[str], is_object: IsObject
) -> tuple[tuple[m.Effect, ...], list[tuple[m.Effect, list[Term]]]]:
    """``effects`` as HDDL says them, and the conflicts HDDL cannot say.

    A delete guarded as :func:`guarded` guards it is written without the guard (HDDL's
    semantics adds it back). A delete that an add may hit *without* that guard is a
    conflict in the chronicle model where it hits, which HDDL would read as "the add
    wins": it is returned with the adds' terms (none: an add always hits it)."""
    out = []
    clashes: list[tuple[m.Effect, list[Term]]] = []
    for effect in effects:
        if _is_delete(effect):
            found = terms(effect, effects, order, is_object)
            made = guard(effect, found) if found else ()
            if found is None:
                clashes.append((effect, []))
            elif found and effect.when[: len(made)] == made:
                effect = replace(effect, when=effect.when[len(made) :])
            elif found:
                clashes.append((effect, found))
        out.append(effect)
    return tuple(out), clashes
