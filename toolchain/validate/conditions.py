"""The conditions of the plan's actions: each holds at every instant of its interval, on the
state timelines, and no other action changes what it reads at the instant it is read."""

from __future__ import annotations

from fractions import Fraction

from toolchain.chronicles.model import Condition
from toolchain.chronicles.operators import same
from toolchain.validate.context import Instance, Room
from toolchain.validate.semantics import (
    EvalError,
    GroundEffect,
    Instant,
    NeedsTime,
    ReadPattern,
    at,
    show_key,
    text_of,
)


class Conditions(Room):
    """Checks the conditions of the actions, and says why one fails in plain words."""

    def condition(self, instance: Instance, condition: Condition) -> None:
        action = instance.action
        context, env = instance.context, instance.env
        text = text_of(condition.expr, context, env)
        try:
            lo, hi = self.check.bounds(condition, context, env)
        except EvalError as error:
            self.cannot(f"the condition {text} of {self.who(action)}: {error.message}")
            return
        if lo > hi:
            return  # an empty interval
        where = (
            f"at {self.clock(lo.value)}"
            if lo.value == hi.value
            else (f"from {self.clock(lo.value)} to {self.clock(hi.value)}")
        )
        needs = f"{self.who(action)} needs {text} {where}"
        try:
            patterns = self.evaluator.reads(condition.expr, context, env)
        except EvalError as error:
            self.cannot(f"the condition {text} of {self.who(action)}: {error.message}")
            return
        if not patterns:  # only constants: a fact of the problem
            ok, problem = self.check.holds(condition.expr, context, env, lo)
            if not ok:
                why = f": {problem.message}" if problem is not None else " in the problem"
                self.violation("condition", f"{needs}, but it is false{why}", lo.value, [action.id])
            return
        points = self._samples(patterns, lo, hi)
        for index, point in enumerate(points):
            ok, problem = self.check.holds(condition.expr, context, env, point)
            if ok:
                continue
            if problem is not None and not isinstance(problem, NeedsTime):
                effect = problem.effect
                if effect is not None:
                    message = (
                        f"{needs}, but {show_key(effect.key)} is changing at "
                        f"{self.when(point)}: {effect.by} changes it over "
                        f"{self.effect_times(effect)}"
                    )
                else:
                    message = f"{needs}, but at {self.when(point)} {problem.message}"
            elif index == 0:
                message = f"{needs}, but " + self._first_true(condition, instance, patterns, point)
            else:
                cause = self._cause(patterns, point)
                why = f" ({self._cause_text(cause, point.value)})" if cause is not None else ""
                message = f"{needs}, but it stops holding at {self.clock(point.value)}{why}"
            self.violation("condition", message, point.value, [action.id])
            return
        self._interference(instance, condition, patterns, lo, hi, needs)

    def _samples(self, patterns: set[ReadPattern], lo: Instant, hi: Instant) -> list[Instant]:
        """Instants that cover every state of the read state variables in ``[lo, hi]``."""
        points = {lo, hi}
        for mark in self.timelines.breakpoints_within(patterns, lo.value, hi.value):
            for point in (Instant(mark, 0), Instant(mark, 1)):
                if lo <= point <= hi:
                    points.add(point)
        return sorted(points)

    def _cause(self, patterns: set[ReadPattern], point: Instant) -> GroundEffect | None:
        """The effect (on a read state variable) that changes the state at ``point``."""
        for pattern in patterns:
            for key in self.timelines.keys(pattern):
                for effect in self.timelines.of(key):
                    if effect.end == point.value or (
                        effect.transition and effect.start == point.value
                    ):
                        return effect
        return None

    def _cause_text(self, effect: GroundEffect, time: Fraction) -> str:
        """``explore_ground(ugv1, L1, L2) ends at 10:00``, said of what changes the state."""
        action = effect.action
        when = self.clock(time)
        if action is None:
            return f"the problem sets {show_key(effect.key)} at {when}"
        if time == action.end:
            return f"{effect.by} ends at {when}"
        if time == action.start:
            return f"{effect.by} starts at {when}"
        return f"{effect.by} changes {show_key(effect.key)} at {when}"

    def _first_true(
        self,
        condition: Condition,
        instance: Instance,
        patterns: set[ReadPattern],
        point: Instant,
    ) -> str:
        """Why a condition fails from its start: when it starts to hold, or that it never
        does."""
        context, env = instance.context, instance.env
        for mark in self.timelines.breakpoints(patterns):
            for probe in (Instant(mark, 0), Instant(mark, 1)):
                if probe <= point:
                    continue
                ok, _ = self.check.holds(condition.expr, context, env, probe)
                if ok:
                    cause = self._cause(patterns, probe)
                    why = f" ({self._cause_text(cause, cause.end)})" if cause else ""
                    return f"it only holds after {self.clock(probe.value)}{why}"
        earlier = None
        for pattern in patterns:
            for key in self.timelines.keys(pattern):
                for effect in self.timelines.of(key):
                    if at(effect.end) < point and (earlier is None or effect.end > earlier.end):
                        earlier = effect
        if earlier is not None:
            return (
                f"it does not hold then ({earlier.by} changed "
                f"{show_key(earlier.key)} at {self.clock(earlier.end)}), nor later"
            )
        return "it does not hold (not in the initial state, and no action makes it hold)"

    def _interference(
        self,
        instance: Instance,
        condition: Condition,
        patterns: set[ReadPattern],
        lo: Instant,
        hi: Instant,
        needs: str,
    ) -> None:
        """Another action changing a read state variable at an instant of the condition:
        the order of simultaneous events is not determined (the changes strictly inside
        the interval were caught by the samples)."""
        for pattern in patterns:
            for key in self.timelines.keys(pattern):
                for effect in self.timelines.touching(key, lo, hi):
                    if effect.action is None or effect.owner == instance.id:
                        continue
                    if not self._changes(effect):
                        continue
                    self.violation(
                        "interference",
                        f"{needs}, and {effect.by} changes {show_key(key)} at "
                        f"{self.effect_times(effect)}, the very instant it is read: the order "
                        "of the two is not determined (separate them in time)",
                        max(lo.value, effect.start),
                        [instance.id, effect.action.id],
                    )
                    return

    def _changes(self, effect: GroundEffect) -> bool:
        if effect.transition:
            return True
        if effect.op != ":=":
            return effect.value != 0
        try:
            before = self.timelines.value(effect.key, at(effect.start))
        except EvalError:
            return True
        return not same(before, effect.value)
