"""The plan's actions against the model: each exists, with fitting arguments, its duration and
untimed constraints (checked with the problem's constant values)."""

from __future__ import annotations

import difflib
from fractions import Fraction

from toolchain.chronicles.model import Expr, Op, Param, Ref
from toolchain.chronicles.walk import mentions_time
from toolchain.plan import TimedAction
from toolchain.validate.context import Instance, Room
from toolchain.validate.semantics import EvalError, NeedsTime, Value, at, show_value, text_of


class Actions(Room):
    """Resolves the plan's actions and checks their durations and untimed constraints."""

    def resolve(self, action: TimedAction) -> Instance | None:
        who = self.who(action)
        chronicle = self.table.actions.get(action.name)
        if chronicle is None:
            close = difflib.get_close_matches(action.name, list(self.table.actions), n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            self.violation(
                "action",
                f"{who}: the domain has no action '{action.name}'{hint}",
                action.start,
                [action.id],
            )
            return None
        if action.start < 0:
            self.violation(
                "action", f"{who} starts before the plan's start", action.start, [action.id]
            )
        if action.duration < 0:
            self.violation("action", f"{who} ends before it starts", action.start, [action.id])
        params = chronicle.params
        variables = chronicle.variables
        given = len(action.arguments)
        if given not in (len(params), len(params) + len(variables)):
            self.violation(
                "action",
                f"{who}: {action.name} takes {len(params)} argument(s), the plan gives {given}",
                action.start,
                [action.id],
            )
            return None
        env: dict[str, Value] = {}
        ok = True
        for param, text in zip((*params, *variables), action.arguments, strict=False):
            value = self._argument(text, param, who, action)
            if value is None:
                ok = False
            else:
                env[param.name] = value
        if not ok:
            return None
        env.update(start=action.start, end=action.end, duration=action.duration)
        context = self.table.context(chronicle)
        instance = Instance(action, chronicle, context, env)
        if given == len(params) and variables:
            chosen = self.check.locals(chronicle, variables, env, context, who)
            if chosen is None:
                self.violation(
                    "constraint",
                    f"{who}: no value of its local variables "
                    f"({', '.join(v.name for v in variables)}) satisfies its constraints",
                    action.start,
                    [action.id],
                )
                return None
            env.update(chosen)
        return instance

    def _argument(self, text: str, param: Param, who: str, action: TimedAction) -> Value | None:
        value = self.world.parse_value(text, param.type)
        if value is not None:
            return value
        if text in self.table.objects:
            actual = self.table.objects[text].type
            message = f"{who}: {text} is a {actual}, but {param.name} must be a {param.type}"
        elif str(param.type) in ("boolean", "integer") or not self.table.has_type(str(param.type)):
            message = f"{who}: {text} is not a value of {param.name} ({param.type})"
        else:
            close = difflib.get_close_matches(text, list(self.table.objects), n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            message = f"{who}: there is no object '{text}'{hint}"
        self.violation("action", message, action.start, [action.id])
        return None

    def constraints(self, instance: Instance) -> None:
        action = instance.action
        who = self.who(action)
        for constraint in instance.chronicle.constraints:
            expr = constraint.expr
            text = text_of(expr, instance.context, instance.env)
            try:  # a fluent in a duration is read at the action's start (as PDDL does)
                holds = self.evaluator.holds(expr, instance.context, instance.env, None)
            except NeedsTime:
                try:
                    holds = self.evaluator.holds(
                        expr, instance.context, instance.env, at(action.start)
                    )
                except EvalError as error:
                    self.cannot(f"the constraint {text} of {who}: {error.message}", action.start)
                    continue
            except EvalError as error:
                self.cannot(f"the constraint {text} of {who}: {error.message}", action.start)
                continue
            if holds:
                continue
            if mentions_time(expr, instance.context):
                lasts = f"{who} lasts {self.clock(action.duration)}"
                required = self._duration_value(expr, instance)
                if required is not None:
                    message = f"{lasts}, but its duration must be {required}"
                else:
                    message = f"{lasts}, but its duration must satisfy {text}"
                self.violation("duration", message, action.start, [action.id])
            else:
                self.violation(
                    "constraint", f"{who} breaks its constraint {text}", action.start, [action.id]
                )

    def _duration_value(self, expr: Expr, instance: Instance) -> str | None:
        """For ``duration == e``: ``e = value (mm:ss)``."""
        if not (isinstance(expr, Op) and expr.op == "=="):
            return None
        left, right = expr.args
        if right == Ref("duration"):
            left, right = right, left
        if left != Ref("duration"):
            return None
        try:
            value = self.evaluator.eval(right, instance.context, instance.env, None)
        except EvalError:
            return None
        if not isinstance(value, Fraction):
            return None
        text = text_of(right, instance.context, instance.env)
        shown = f"{text} = {show_value(value)}" if text != show_value(value) else text
        return f"{shown} ({self.clock(value)})"
