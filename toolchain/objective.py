"""The mission's objective criteria (``[objective] minimize``, docs/mission.md "Objective"):
their names and checks, each one's value for a plan (computed from the mission and the
plan's actions, not from the planner), and what the models count for them.

The makespan comes first; each further criterion is minimized in a further solve with the
earlier ones held at their optimum (``toolchain/pipeline/planning.py``). Aries 0.5 takes one
metric per solve and action costs that are constant integers only (a cost ``dur(a, f, t)``
is refused: "Condition failed: kind(cost) == Constant"), so a distance is an integer fluent
that each move and exploration increases, minimized as its final value.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

from toolchain.mission import Mission
from toolchain.plan import Plan, TimedAction
from toolchain.simplify import role_of

CRITERIA: dict[str, str] = {
    "makespan": "makespan",
    "robot_distance": "robot distance",
    "human_distance": "humans' walking distance",
    "actions": "number of actions",
    "energy": "energy",
    "changes": "changes from the previous plan",
}
"""Each criterion and how the plan's text names it."""

COUNTERS: dict[str, str] = {
    "robot_distance": "robot_distance",
    "human_distance": "human_distance",
    "changes": "changes",
    "energy": "energy",
}
"""The criteria the models count in an integer fluent (of this name), by criterion."""

DISTANCES = ("robot_distance", "human_distance")
"""The criteria counted in length units (metres shown)."""


@dataclass(frozen=True)
class CriterionResult:
    """One criterion's value in the plan shown, and what holds about it."""

    criterion: str
    value: Fraction
    proven: bool
    optimality: str
    first: Fraction | None = None
    """The value in the makespan-only plan (None for the makespan itself)."""
    seconds: float | None = None
    """How long its solve took (None for the makespan: that is the plan's own solve)."""

    @property
    def label(self) -> str:
        return CRITERIA[self.criterion]

    def shown(self, mission: Mission, amount: Fraction | None = None) -> str:
        """The value as the operator reads it: ``28:00``, ``1400 m``, ``9``."""
        from toolchain.present import clock

        amount = self.value if amount is None else amount
        if self.criterion == "makespan":
            return clock(amount * mission.units.time)
        if self.criterion in DISTANCES:
            return f"{_number(amount * mission.units.length)} m"
        if self.criterion == "energy" and mission.batteries is not None:
            return f"{_number(amount)} {mission.batteries.unit}"
        return _number(amount)

    def line(self, mission: Mission) -> str:
        """``robot distance 1400 m (optimal within depth 7 …; makespan-only plan: 2000 m)``."""
        extra = ""
        if self.first is not None and self.first != self.value:
            extra = f"; the makespan's plan: {self.shown(mission, self.first)}"
        return f"{self.label} {self.shown(mission)} ({self.optimality}{extra})"

    def to_json(self, mission: Mission) -> dict[str, object]:
        """The document's ``criteria[]`` entry (docs/plan.md)."""
        unit = "min" if self.criterion == "makespan" else "m" if self.criterion in DISTANCES else ""
        if self.criterion == "energy" and mission.batteries is not None:
            unit = mission.batteries.unit
        scale = (
            mission.units.time
            if self.criterion == "makespan"
            else mission.units.length
            if self.criterion in DISTANCES
            else Fraction(1)
        )
        out: dict[str, object] = {
            "criterion": self.criterion,
            "value": _json_number(self.value * scale),
            "unit": unit,
            "proven": self.proven,
            "optimality": self.optimality,
        }
        if self.first is not None:
            out["makespan_plan_value"] = _json_number(self.first * scale)
        if self.seconds is not None:
            out["seconds"] = round(self.seconds, 2)
        return out


def _number(value: Fraction) -> str:
    return str(value.numerator) if value.denominator == 1 else f"{float(value):g}"


def _json_number(value: Fraction) -> int | float:
    return value.numerator if value.denominator == 1 else float(value)


def criteria_error(names: Sequence[str], batteries: bool = False) -> tuple[int | None, str] | None:
    """The first problem of a ``minimize`` list (the index of the entry, and the message)."""
    seen: set[str] = set()
    for index, name in enumerate(names):
        if name not in CRITERIA:
            close = difflib.get_close_matches(name, list(CRITERIA), n=1)
            hint = f"did you mean '{close[0]}'? " if close else ""
            known = ", ".join(c for c in CRITERIA if c != "changes")  # changes: --previous
            return index, f"unknown criterion '{name}' ({hint}known: {known})"
        if name in seen:
            return index, f"'{name}' is listed twice"
        if name == "changes":
            return index, (
                "'changes' counts the changes from a previous plan: hanml adds it when "
                "`hanml replan … --plan --previous PLAN.json` gives one"
            )
        if name == "energy" and not batteries:
            return (
                index,
                "'energy' is the robots' total battery use: the mission has no [batteries] "
                'section (docs/mission.md, "Batteries")',
            )
        seen.add(name)
    if names[0] != "makespan":
        return 0, (
            "the makespan comes first: each further criterion is minimized with the "
            "makespan held at its optimum"
        )
    return None


Job = tuple[str, str, frozenset[str]]
"""A robot's job in a plan: (``air``/``ground``, robot, the edge's ends) for an exploration,
(``secure``, robot, {obstacle}) for a securing."""


def job_of(action: TimedAction) -> Job | None:
    role = role_of(action)
    if role is None or role.kind not in ("explore", "secure"):
        return None
    if role.kind == "explore":
        robot, f, t = action.arguments
        return (role.mode or "", robot, frozenset((f, t)))
    robot, obstacle, _ = action.arguments
    return ("secure", robot, frozenset((obstacle,)))


def kept_jobs(mission: Mission, previous: Plan) -> frozenset[Job]:
    """The previous plan's jobs that ``mission`` still needs done (the edge not yet explored
    in that mode, the obstacle not yet secured): a new plan keeps them by giving each to the
    same robot."""
    secured = {o.name for o in mission.obstacles if o.secured}
    known = {o.name for o in mission.obstacles}
    kept = set()
    for action in previous.actions:
        job = job_of(action)
        if job is None:
            continue
        mode, robot, what = job
        if robot not in {v.name for v in mission.vehicles}:
            continue
        if mode == "secure":
            (obstacle,) = what
            if obstacle in known and obstacle not in secured:
                kept.add(job)
        elif len(what) == 2 and not mission.is_explored(tuple(sorted(what)), mode):  # type: ignore[arg-type]
            kept.add(job)
    return frozenset(kept)


def with_changes(mission: Mission, previous: Plan) -> tuple[Mission, frozenset[Job]]:
    """``mission`` minimizing the changes from ``previous`` right after the makespan, and
    the previous plan's jobs it still needs (:func:`kept_jobs`)."""
    import dataclasses

    minimize = (mission.minimize[0], "changes", *mission.minimize[1:])
    return dataclasses.replace(mission, minimize=minimize), kept_jobs(mission, previous)


def sorted_jobs(jobs: frozenset[Job]) -> list[tuple[str, str, tuple[str, ...]]]:
    return sorted((m, r, tuple(sorted(w))) for m, r, w in jobs)


class Distances:
    """How far each move of a plan takes its vehicle. ``complete``: the model's robots move
    on the complete graph (optimized and route models), a move the fastest way, and of the
    fastest ways a shortest one (:meth:`Mission.complete_distances`); else (natural) a move
    is one edge. Walks and explorations go along one edge."""

    def __init__(
        self, mission: Mission, complete: bool, kept: frozenset[Job] | None = None
    ) -> None:
        self.mission = mission
        self.complete = complete
        self.kept = kept
        """The previous plan's jobs still to do (:func:`kept_jobs`), for ``changes``."""
        self._tables: dict[str, dict[tuple[str, str], Fraction]] = {}

    def move(self, vehicle: str, f: str, t: str, explore: bool = False) -> Fraction:
        kind = self.mission.kind_of(vehicle)
        if self.complete and kind.robot and not explore:
            if kind.name not in self._tables:
                self._tables[kind.name] = self.mission.complete_distances(kind)
            return self._tables[kind.name][(f, t)]
        return Fraction(self.mission.edge((f, t)).length)

    def use(self, action: TimedAction) -> int:
        """The battery ``action`` uses, as the models count it (whole units; a robot without
        a battery, or an action that is not a robot's move, exploration or securing: 0)."""
        role = role_of(action)
        if role is None or role.kind not in ("move", "explore", "secure"):
            return 0
        who = action.arguments[0]
        if not self.mission.kind_of(who).robot:
            return 0
        if role.kind == "secure":
            obstacle = next(o for o in self.mission.obstacles if o.name == action.arguments[1])
            return self.mission.secure_use(who, obstacle.type)
        f, t = action.arguments[1:]
        if role.kind == "explore":
            return self.mission.explore_use(who, (f, t))
        return self.mission.move_use(who, self.move(who, f, t), int(action.duration))

    def exact(self) -> bool:
        """Whether a robot's one move travels no further than any way between its ends (so
        minimizing over the model's moves loses no shorter plan)."""
        if not self.complete:
            return True
        return all(self.mission.fastest_is_shortest(k) for k in self.mission.robot_kinds)

    def value(self, criterion: str, plan: Plan) -> Fraction:
        """The criterion's value for ``plan``: the makespan in time units, distances in
        length units, actions counted, energy in battery units."""
        if criterion == "makespan":
            return plan.makespan
        if criterion == "actions":
            return Fraction(len(plan.actions))
        if criterion == "changes":  # the robots' jobs not in the previous plan, same robot
            kept = self.kept or frozenset()
            jobs = [job_of(a) for a in plan.actions]
            return Fraction(sum(1 for j in jobs if j is not None and j not in kept))
        if criterion == "energy":
            return Fraction(sum(self.use(action) for action in plan.actions))
        if criterion in ("robot_distance", "human_distance"):
            humans = criterion == "human_distance"
            total = Fraction(0)
            for action in plan.actions:
                role = role_of(action)
                if role is None or role.kind not in ("move", "explore") or role.humans != humans:
                    continue
                who, f, t = action.arguments
                total += self.move(who, f, t, explore=role.kind == "explore")
            return total
        raise ValueError(f"no value for the criterion {criterion!r}")
