"""Batteries: each robot's charge over the plan, checked against its reserve, in the words an
operator reads ("uav1's battery falls to 12 at 14:00, below its reserve 20").

The battery vocabulary of the CoHoMa models (docs/model.md, "Batteries"): a fluent
``charge(r)`` and a constant ``reserve(r)`` of the same arguments (in HDDL, a function
nothing changes). The charge's timeline is
the one the other rooms check conditions on, built from the initial state and every effect
of the plan (:class:`~toolchain.validate.semantics.Timelines`), so this check depends on
the planner no more than they do; it is the one that names the robot, the level and the
minute, whatever the actions' own conditions say.
"""

from __future__ import annotations

from fractions import Fraction

from toolchain.validate.context import Room
from toolchain.validate.semantics import EvalError, SVKey, Value

CHARGE = "charge"
RESERVE = "reserve"


def charge_levels(room: Room, key: SVKey) -> list[tuple[Fraction, Value, str]]:
    """``(time, level after, owner)`` for each change of one charge, in time order (the
    initial level at time 0, owner ``initial``)."""
    out: list[tuple[Fraction, Value, str]] = []
    initial = room.world.initial(key)
    if initial is not None:
        out.append((Fraction(0), initial, "initial"))
    value = initial
    for effect in room.timelines.of(key):
        if effect.op == ":=":
            value = effect.value
        elif isinstance(value, Fraction) and isinstance(effect.value, Fraction):
            value = value + effect.value if effect.op == ":+=" else value - effect.value
        else:
            break  # no number to change: the effects room says so
        out.append((effect.end, value, effect.owner))
    return out


class Batteries(Room):
    """The first time each robot's charge falls below its reserve."""

    def run(self) -> None:
        if CHARGE not in self.table.fluents or RESERVE not in self.table.state_vars:
            return  # a reserve may be a fluent nothing changes (HDDL has no constants)
        keys = set(self.timelines.by_name.get(CHARGE, ()))
        keys |= set(self.world.initial_keys(CHARGE))
        for key in sorted(keys, key=str):
            if self.timelines.of((RESERVE, key[1])):
                continue  # a reserve the plan changes: no level to hold (the conditions hold)
            try:
                reserve = self.world.constant((RESERVE, key[1]))
            except EvalError:
                continue  # the conditions that read it say so
            if not isinstance(reserve, Fraction):
                continue
            robot = ", ".join(str(a) for a in key[1])
            levels = charge_levels(self, key)
            self.check.charges[robot] = tuple(
                (time, level, owner) for time, level, owner in levels if isinstance(level, Fraction)
            )
            for time, level, owner in levels:
                if isinstance(level, Fraction) and level < reserve:
                    by = "" if owner == "initial" else f" ({self._call(owner)})"
                    self.violation(
                        "battery",
                        f"{robot}'s battery falls to {_number(level)} at {self.clock(time)}"
                        f"{by}, below its reserve {_number(reserve)}",
                        time,
                        () if owner == "initial" else (owner,),
                    )
                    break

    def _call(self, owner: str) -> str:
        action = self.check.by_id.get(owner)
        return owner if action is None else self.who(action)


def _number(value: Fraction) -> str:
    return str(value.numerator) if value.denominator == 1 else str(float(value))
