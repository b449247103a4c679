"""Lower bounds on when a group can arrive, in ticks (``TICKS`` per time unit).

* ``ready(need)``: when the need can be met at the earliest, by the best placed robot
  alone: its fastest journey there, one tick, its action.
* ``bound(hops)``: each walk starts one tick after the previous one ends and after its
  needs are ready (robots may be everywhere at once): cheap, for searching routes.
* ``tight(hops)``: also, before each walk every need of the hops so far has been met by
  robots that do one thing at a time (:func:`toolchain.routes.fit.earliest`).
* ``strict(hops)``: for a whole route of a mission with one group, ``tight`` where a robot
  also needs to travel between two of its jobs: at least from the nearest place where
  another need of the route it could meet ends (every robot action of a plan on the route
  meets one of its needs, docs/model.md), each edge at the faster of moving and exploring
  it, and one tick more when it has to travel.

Each is at most the makespan of any plan in which the group walks those hops."""

from __future__ import annotations

from collections.abc import Sequence

from toolchain.routes.fit import Option, earliest
from toolchain.routes.problem import TICKS, Explore, Hop, Need, RouteProblem, Vehicle

NEVER = 10**12
"""A tick no plan reaches (a need no robot can meet)."""


class Bounds:
    """Cached bounds over one mission's :class:`RouteProblem`."""

    def __init__(self, problem: RouteProblem) -> None:
        self.problem = problem
        self._work: dict[Need, tuple[Option, ...]] = {}
        self._ready: dict[Need, int] = {}
        self._prefix: dict[tuple[Hop, ...], tuple[int, tuple[Need, ...]]] = {}

    # ------------------------------------------------------------------ needs

    def arrival(self, robot: Vehicle, place: str) -> int | None:
        """The earliest tick ``robot`` can start an action at ``place``."""
        if robot.at == place:
            return 0
        minutes = self.problem.journey(robot, place)
        return None if minutes is None else TICKS * minutes + 1

    def work(self, need: Need) -> tuple[Option, ...]:
        """Each robot able to meet ``need`` (that holds the robot): its earliest start and
        how long it takes, in ticks."""
        if need not in self._work:
            problem = self.problem
            out = []
            able = problem.able(need)
            for i, robot in enumerate(problem.robots):
                if robot not in able:
                    continue
                if isinstance(need, Explore):
                    starts = [self.arrival(robot, end) for end in need.edge.ends]
                    minutes = problem.explore_minutes(problem.kind(robot), need.edge)
                else:
                    starts = [self.arrival(robot, need.obstacle.at)]
                    minutes = problem.secure_minutes(need.obstacle)
                known = [s for s in starts if s is not None]
                if known:
                    out.append(Option(i, min(known), TICKS * minutes))
            self._work[need] = tuple(out)
        return self._work[need]

    def ready(self, need: Need) -> int:
        """The earliest tick ``need`` can be met (its action's end); NEVER if it cannot."""
        if need not in self._ready:
            problem = self.problem
            if not problem.occupies(need):  # from a distance, from the start
                assert not isinstance(need, Explore)
                minutes = problem.secure_minutes(need.obstacle)
                self._ready[need] = TICKS * minutes if problem.able(need) else NEVER
            else:
                ends = [o.begin + o.length for o in self.work(need)]
                self._ready[need] = min(ends, default=NEVER)
        return self._ready[need]

    def hop_ready(self, hop: Hop) -> int:
        """The earliest start of the hop's walk: one tick after its last need is met."""
        if not hop.needs:
            return 0
        return max(self.ready(n) for n in hop.needs) + 1

    # ------------------------------------------------------------------ routes

    def advance(self, arrived: int, hop: Hop, first: bool) -> int:
        """The group's arrival after ``hop``, at the earliest, having arrived at ``arrived``."""
        start = max(arrived if first else arrived + 1, self.hop_ready(hop))
        return start + TICKS * hop.walk

    def bound(self, hops: Sequence[Hop]) -> int:
        arrived = 0
        for i, hop in enumerate(hops):
            arrived = self.advance(arrived, hop, i == 0)
        return arrived

    def tight(self, hops: tuple[Hop, ...]) -> int:
        """``bound`` raised by the robots' work (module docstring); cached by prefix."""
        if not hops:
            return 0
        if hops in self._prefix:
            return self._prefix[hops][0]
        before, busy = (
            (0, ()) if len(hops) == 1 else (self.tight(hops[:-1]), self._prefix[hops[:-1]][1])
        )
        hop = hops[-1]
        first = len(hops) == 1
        start = max(before if first else before + 1, self.hop_ready(hop))
        added = tuple(n for n in hop.needs if self.problem.occupies(n))
        if added:
            busy = (*busy, *added)
            done = earliest([self.work(n) for n in busy], self.problem.classes, start - 1)
            start = NEVER if done is None else max(start, done + 1)
        arrived = min(NEVER, start + TICKS * hop.walk)
        self._prefix[hops] = (arrived, busy)
        return arrived

    def strict(self, hops: tuple[Hop, ...]) -> int:
        """``tight`` raised by the robots' travel between their jobs, for a whole route
        (module docstring). With several groups, a robot may travel from another group's
        need, anywhere: ``tight`` alone."""
        base = self.tight(hops)
        problem = self.problem
        if len(problem.groups) != 1 or base >= NEVER:
            return base
        needs = [n for hop in hops for n in hop.needs if problem.occupies(n)]
        if len(needs) < 2:
            return base
        work = {n: self._with_setups(n, needs) for n in needs}
        arrived, busy = 0, []
        for i, hop in enumerate(hops):
            start = max(arrived if i == 0 else arrived + 1, self.hop_ready(hop))
            added = [n for n in hop.needs if problem.occupies(n)]
            if added:
                busy += added
                done = earliest([work[n] for n in busy], problem.classes, start - 1)
                start = NEVER if done is None else max(start, done + 1)
            arrived = min(NEVER, start + TICKS * hop.walk)
        return max(base, arrived)

    def _with_setups(self, need: Need, needs: list[Need]) -> tuple[Option, ...]:
        """``work(need)``, each option with its setup: the least travel (ticks, one more
        when there is a way to go) from the end of another of ``needs`` the robot can meet
        to a start of ``need``; NEVER when it can meet no other."""
        problem = self.problem
        out = []
        for option in self.work(need):
            robot = problem.robots[option.worker]
            setup = NEVER
            for other in needs:
                if other == need or robot not in problem.able(other):
                    continue
                for end in _places(other):
                    for begin in _places(need):
                        if end == begin:
                            setup = 0
                            break
                        minutes = problem.fastest(robot, end, begin)
                        if minutes is not None:
                            setup = min(setup, TICKS * minutes + 1)
                    if setup == 0:
                        break
                if setup == 0:
                    break
            out.append(Option(option.worker, option.begin, option.length, setup))
        return tuple(out)


def _places(need: Need) -> tuple[str, ...]:
    """Where meeting ``need`` may start or end (either end of an edge; the obstacle)."""
    return need.edge.ends if isinstance(need, Explore) else (need.obstacle.at,)
