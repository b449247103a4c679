"""The operator plan: a solved plan reduced to one short timeline per vehicle.

Rules (docs/plan.md has examples):

* only actions are kept; the decomposition is the planner's business;
* times lose Aries's epsilons: a start is rounded down to the mission's time unit, an end is
  that start plus the action's duration rounded to the unit (rounding down is monotone, so the
  order of starts is never inverted);
* consecutive moves of one robot merge into one move to the last target ("uav1 → L12");
  consecutive walks of humans merge into one move that keeps the route ("H → L8 via L2, L7");
* a merge never hides a step another vehicle waits for: moves are not merged across a
  wait, nor across the end of another vehicle's exploration or securing that touches the
  location where the two moves meet.

The simplifier knows actions by name through :data:`ROLES`, the table the CoHoMa templates
follow: ``walk``/``fly``/``roll(vehicle, from, to)``, ``explore_air``/``explore_ground(robot,
from, to)``, ``secure_<Type>(robot, obstacle, location)``. A plan with none of them is shown
as a plain action list.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Literal

from toolchain.plan import Plan, TimedAction

StepKind = Literal["move", "explore", "secure", "recharge", "action"]


@dataclass(frozen=True)
class Role:
    kind: StepKind
    humans: bool = False  # moves that keep their route
    mode: str | None = None  # exploration mode


ROLES: dict[str, Role] = {
    "walk": Role("move", humans=True),
    "fly": Role("move"),
    "roll": Role("move"),
    "explore_air": Role("explore", mode="air"),
    "explore_ground": Role("explore", mode="ground"),
}
SECURE_PREFIX = "secure_"
RECHARGE = "recharge"  # recharge(robot, location): the battery filled (docs/mission.md)


def role_of(action: TimedAction) -> Role | None:
    if action.name in ROLES and len(action.arguments) == 3:
        return ROLES[action.name]
    if action.name.startswith(SECURE_PREFIX) and len(action.arguments) == 3:
        return Role("secure")
    if action.name == RECHARGE and len(action.arguments) == 2:
        return Role("recharge")
    return None


@dataclass(frozen=True)
class Step:
    """One line of a vehicle's timeline."""

    vehicle: str
    kind: StepKind
    start: Fraction
    end: Fraction
    text: str
    target: str | None = None
    route: tuple[str, ...] = ()  # every location visited, origin first (moves)
    mode: str | None = None
    obstacle: str | None = None
    actions: tuple[TimedAction, ...] = ()


@dataclass(frozen=True)
class OperatorPlan:
    timelines: dict[str, tuple[Step, ...]]
    makespan: Fraction
    minutes_per_unit: Fraction = Fraction(1)  # times are in the mission's time unit
    known: bool = True  # False: a domain the simplifier does not know (plain list)
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def steps(self) -> list[Step]:
        return sorted(
            (s for steps in self.timelines.values() for s in steps),
            key=lambda s: (s.start, s.vehicle),
        )


def clean_times(action: TimedAction) -> tuple[Fraction, Fraction]:
    """Start rounded down to the time unit, end = start + duration rounded to the unit."""
    start = Fraction(math.floor(action.start))
    return start, start + round(action.duration)


def _describe(action: TimedAction, role: Role) -> str:
    who, a, b = action.arguments
    if role.kind == "explore":
        return f"{who} explores {a}–{b} ({role.mode})"
    if role.kind == "secure":
        kind = action.name[len(SECURE_PREFIX) :]
        return f"{who} secures {kind.lower()} {a} at {b}"
    return f"{who} → {b}"


def _move_text(vehicle: str, route: Sequence[str], humans: bool) -> str:
    text = f"{vehicle} → {route[-1]}"
    if humans and len(route) > 2:
        text += " via " + ", ".join(route[1:-1])
    return text


def simplify(
    plan: Plan,
    minutes_per_unit: Fraction = Fraction(1),
    vehicles: Iterable[str] = (),
    info: dict[str, Any] | None = None,
) -> OperatorPlan:
    """The operator's view of ``plan``; ``vehicles`` fixes the order of the timelines and
    ``minutes_per_unit`` says what one time unit of the plan is."""
    actions = plan.sorted()
    roles = {a.id: role_of(a) for a in actions}
    if not any(roles.values()):
        plain = tuple(
            Step("", "action", *clean_times(a), text=a.call, actions=(a,)) for a in actions
        )
        return OperatorPlan(
            {"": plain}, _makespan(plain), minutes_per_unit, known=False, info=info or {}
        )

    timed = {a.id: clean_times(a) for a in actions}
    # moments another vehicle's exploration or securing ends, with the locations it touches
    enablers = [
        (a.arguments[0], timed[a.id][1], set(a.arguments[1:]))
        for a in actions
        if (r := roles[a.id]) is not None and r.kind in ("explore", "secure")
    ]

    def waits_for_other(vehicle: str, at: str, arrive: Fraction, leave: Fraction) -> bool:
        if leave > arrive:
            return True
        return any(
            other != vehicle and arrive <= moment <= leave and at in places
            for other, moment, places in enablers
        )

    order = list(dict.fromkeys([*vehicles, *(a.arguments[0] for a in actions if roles[a.id])]))
    timelines: dict[str, list[Step]] = {v: [] for v in order}
    for action in actions:
        role = roles[action.id]
        start, end = timed[action.id]
        if role is None:
            owner = (
                action.arguments[0] if action.arguments and action.arguments[0] in timelines else ""
            )
            timelines.setdefault(owner, []).append(
                Step(owner, "action", start, end, action.call, actions=(action,))
            )
            continue
        if role.kind == "recharge":
            robot, place = action.arguments
            text = f"{robot} recharges at {place}"
            timelines[robot].append(
                Step(robot, "recharge", start, end, text, target=place, actions=(action,))
            )
            continue
        vehicle, origin, target = action.arguments
        steps = timelines[vehicle]
        last = steps[-1] if steps else None
        if (
            role.kind == "move"
            and last is not None
            and last.kind == "move"
            and last.route[-1] == origin
            and not waits_for_other(vehicle, origin, last.end, start)
        ):
            route = (*last.route, target)
            steps[-1] = Step(
                vehicle,
                "move",
                last.start,
                end,
                _move_text(vehicle, route, role.humans),
                target=target,
                route=route,
                actions=(*last.actions, action),
            )
            continue
        if role.kind == "move":
            steps.append(
                Step(
                    vehicle,
                    "move",
                    start,
                    end,
                    _move_text(vehicle, (origin, target), role.humans),
                    target=target,
                    route=(origin, target),
                    actions=(action,),
                )
            )
        elif role.kind == "explore":
            steps.append(
                Step(
                    vehicle,
                    "explore",
                    start,
                    end,
                    _describe(action, role),
                    target=target,
                    route=(origin, target),
                    mode=role.mode,
                    actions=(action,),
                )
            )
        else:
            steps.append(
                Step(
                    vehicle,
                    "secure",
                    start,
                    end,
                    _describe(action, role),
                    target=target,
                    obstacle=origin,
                    actions=(action,),
                )
            )
    frozen = {v: tuple(s) for v, s in timelines.items()}
    every = [s for steps in frozen.values() for s in steps]
    return OperatorPlan(frozen, _makespan(every), minutes_per_unit, True, info or {})


def _makespan(steps: Iterable[Step]) -> Fraction:
    return max((s.end for s in steps), default=Fraction(0))
