"""Effects into the state timelines, in time order where they read the state, and the
conflicts between them: no two changes of one state variable may overlap or touch."""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

from toolchain.chronicles.model import Condition
from toolchain.validate.context import Room, Source
from toolchain.validate.semantics import (
    EvalError,
    GroundEffect,
    NeedsTime,
    SVKey,
    at,
    is_initial,
    show_key,
    text_of,
)


class Effects(Room):
    """Grounds every effect of the plan and of the problem into the timelines."""

    def run(self) -> None:
        """Every effect into the timelines: first those whose target and value are static,
        then the others (and the conditional ones) in time order, against the state."""
        init = self.model.problem.init
        sources = [
            Source(i.chronicle, i.context, i.env, i.id, i.action.call, i.action)
            for i in self.check.instances.values()
        ]
        sources.append(
            Source(init, self.table.context(init), {"start": Fraction(0)}, "initial", "the problem")
        )
        for method in self.table.methods.values():
            if method.effects:
                self.cannot(f"the effects of the method {method.name}")
        deferred: list[tuple[Fraction, int, Source, int]] = []
        for source in sources:
            for index, effect in enumerate(source.chronicle.effects):
                if source.owner == "initial" and is_initial(effect):
                    continue  # part of the initial state
                if self.table.is_constant(effect.target.name):
                    self.cannot(f"an effect of {source.by} on the constant {effect.target.name}")
                    continue
                try:
                    start = self.check.time(effect.interval.start, source.context, source.env)
                    if effect.when:
                        guard = min(
                            self.check.time(c.interval.start, source.context, source.env)
                            for c in effect.when
                        )
                        deferred.append((guard, len(deferred), source, index))
                        continue
                except EvalError as error:
                    self.cannot(f"an effect of {source.by}: {error.message}")
                    continue
                if not self._add_effect(source, index, static=True):
                    deferred.append((start, len(deferred), source, index))
        for _, _, source, index in sorted(deferred, key=lambda d: (d[0], d[1])):
            effect = source.chronicle.effects[index]
            if effect.when and not self._guard(effect.when, source):
                continue
            self._add_effect(source, index, static=False)

    def _guard(self, guards: Sequence[Condition], source: Source) -> bool:
        context, env, action = source.context, source.env, source.action
        for guard in guards:
            try:
                lo, hi = self.check.bounds(guard, context, env)
            except EvalError as error:
                self.cannot(f"a 'when' guard of {source.by}: {error.message}")
                return False
            if lo != hi:
                self.cannot(f"a 'when' guard over an interval in {source.by}")
                return False
            try:
                if not self.evaluator.holds(guard.expr, context, env, lo):
                    return False
            except EvalError as error:
                text = text_of(guard.expr, context, env)
                self.violation(
                    "condition",
                    f"{source.by}: whether its 'when' guard {text} holds at {self.when(lo)} is "
                    f"not determined: {error.message}",
                    lo.value,
                    [action.id] if action is not None else [],
                )
                return False
        return True

    def _add_effect(self, source: Source, index: int, *, static: bool) -> bool:
        """Ground one effect (over its forall) into the timelines; False when ``static``
        and it reads the state (it is added later, in time order)."""
        effect = source.chronicle.effects[index]
        context, env, action = source.context, source.env, source.action
        try:
            start = self.check.time(effect.interval.start, context, env)
            end = self.check.time(effect.interval.end, context, env)
            groundings = list(self.world.groundings(effect.forall, env))
        except EvalError as error:
            self.cannot(f"an effect of {source.by}: {error.message}")
            return True
        if self.table.state_var(effect.target.name) is None:
            self.cannot(f"an effect on the unknown state variable {effect.target.name}")
            return True
        inner = context.bind(effect.forall)
        when = None if static else at(start)
        ground: list[GroundEffect] = []
        for grounded in groundings:
            try:
                args = tuple(
                    self.evaluator.eval(a, inner, grounded, when) for a in effect.target.args
                )
                value = self.evaluator.eval(effect.value, inner, grounded, when)
            except NeedsTime:
                return False
            except EvalError as error:
                self.violation(
                    "condition",
                    f"{source.by}: its effect on {effect.target.name} at {self.clock(start)} "
                    f"cannot be made: {error.message}",
                    start,
                    [action.id] if action is not None else [],
                )
                continue
            key = (effect.target.name, args)
            ground.append(
                GroundEffect(key, start, end, effect.op, value, source.owner, source.by, action)
            )
        for item in ground:
            self.timelines.add(item)
        return True

    def conflicts(self) -> None:
        for key, effects in self.timelines.effects.items():
            ordered = sorted(effects, key=lambda e: (e.start, e.end))
            latest: GroundEffect | None = None
            for effect in ordered:
                if latest is not None and effect.start <= latest.end:
                    commutative = (
                        effect.op != ":="
                        and latest.op != ":="
                        and not (effect.transition or latest.transition)
                    )
                    if not commutative:
                        self._conflict(key, latest, effect)
                if latest is None or effect.end > latest.end:
                    latest = effect

    def _conflict(self, key: SVKey, first: GroundEffect, second: GroundEffect) -> None:
        both = (
            f"{first.by} ({self.effect_times(first)}) and {second.by} ({self.effect_times(second)})"
        )
        if first.end == second.start and not (first.transition and second.transition):
            when = f"both at {self.clock(first.end)}"
        elif first.end == second.start:
            when = f"at {self.clock(first.end)}, one right as the other ends"
        else:
            when = f"over {self.clock(second.start)}–{self.clock(min(first.end, second.end))}"
        ids = [a.id for a in (first.action, second.action) if a is not None]
        self.violation(
            "conflict",
            f"{both} both change {show_key(key)} {when}: its value would be undetermined "
            "(separate them in time)",
            second.start,
            ids,
        )
