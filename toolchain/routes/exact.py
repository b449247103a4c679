"""The route scheduler: the best schedule on given routes (one per group), by a depth-first
branch and bound over the robots' job sequences, with a lower bound when it stops early.

The schedules are the heuristic's (:func:`toolchain.routes.schedule.timed`): each robot
meets its needs in a sequence, one shortest move before each, as early as it can; the
humans walk as soon as their hops' needs are met. Their makespan is
``max(the walks alone, max over needs n of (end(n) + tail(n)))``, where ``tail(n)`` is the
walking left after the need's hop (with its ticks), the largest over the groups whose
route needs it (docs/model.md, "The route scheduler").

* **Kinds apart.** Robots of different kinds share no need but those several kinds can
  meet (a trap either kind secures): each such need is given to a kind in turn, and each
  kind's needs are then scheduled on its robots alone. A kind's part need only be as good
  as the worst part already scheduled, so its search stops at the first schedule that is.
* **Each schedule once.** Jobs are added in the order they start (a tie: by robot), each
  to the end of its robot's sequence; of the robots of a class (identical) that have done
  nothing yet, only the first may take a job.
* **Bounds.** A partial schedule is cut when a need left, done next by its best robot from
  where that robot is (its fastest journey, never before the last job added started), or
  a robot of the objective's way to its place, cannot end before the best schedule found.

The search is bounded by nodes and by a clock; when either ends it, the lower bound is the
least bound of the parts it did not search."""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from fractions import Fraction

from toolchain.routes.candidates import Route
from toolchain.routes.problem import TICKS, Explore, Need, RouteProblem, Secure

NEVER = 10**12
"""A tick no schedule reaches."""

CLOCK_EVERY = 1024
"""Nodes between two looks at the clock."""

Sequences = tuple[tuple[tuple[Need, str, str], ...], ...]
"""Each robot's jobs in order (``problem.robots``'s order): need, from, to."""


@dataclass
class Budget:
    """What a search may spend: nodes, and a deadline on ``time.monotonic()`` (None: none)."""

    nodes: int
    deadline: float | None = None
    out: bool = False

    def share(self, nodes: int) -> Budget:
        """A part of this budget, of at most ``nodes`` (the same deadline); give it back
        with :meth:`settle`."""
        return Budget(min(nodes, self.nodes), self.deadline, self.out)

    def settle(self, part: Budget, nodes: int) -> None:
        """Charge what ``part`` (shared with ``nodes``) spent."""
        self.nodes -= min(nodes, self.nodes) - max(part.nodes, 0)
        if self.nodes <= 0 or (self.deadline is not None and time.monotonic() >= self.deadline):
            self.out = True

    def spend(self) -> bool:
        """One node; False once the budget is out."""
        self.nodes -= 1
        if self.nodes < 0:
            self.out = True
        elif self.deadline is not None and self.nodes % CLOCK_EVERY == 0:
            self.out = time.monotonic() >= self.deadline
        return not self.out


@dataclass(frozen=True)
class Outcome:
    """What the scheduler knows about the routes' best schedule, in ticks: ``value``, the
    best found below the ``upper`` asked (``upper`` itself when none was); ``lower``, a bound
    no schedule beats. ``sequences`` for ``value`` (None when nothing below ``upper``)."""

    value: int
    lower: int
    sequences: Sequences | None

    @property
    def settled(self) -> bool:
        """The best schedule is known (or known to be no better than ``upper``)."""
        return self.lower >= self.value


def ticks(time: Fraction) -> int:
    """``time`` (time units) in ticks, rounded up."""
    return -(-time.numerator * TICKS // time.denominator)


def tails(routes: tuple[Route, ...]) -> tuple[dict[Need, int], int]:
    """For each need of the routes, the ticks from its end to the last arrival it holds
    back at the earliest (the largest over the routes); and the walks' own makespan."""
    tail: dict[Need, int] = {}
    walks = 0
    for route in routes:
        after = 0
        ahead = []
        for i in range(len(route.hops) - 1, -1, -1):
            after += TICKS * route.hops[i].walk + (1 if i < len(route.hops) - 1 else 0)
            ahead.append(after)
        ahead.reverse()
        walks = max(walks, ahead[0] if ahead else 0)
        for hop, left in zip(route.hops, ahead, strict=True):
            for need in hop.needs:
                tail[need] = max(tail.get(need, 0), 1 + left)
    return tail, walks


class Scheduler:
    """The route scheduler of one mission (parts already scheduled are remembered)."""

    def __init__(self, problem: RouteProblem) -> None:
        self.problem = problem
        self._memo: dict[tuple[object, ...], tuple[Outcome, int]] = {}
        self.nodes = 0
        """Nodes searched so far, by every call."""

    def best(self, routes: tuple[Route, ...], upper: int, budget: Budget) -> Outcome:
        """The best schedule on ``routes`` below ``upper`` ticks, as far as ``budget`` lets."""
        problem = self.problem
        tail, walks = tails(routes)
        floor = walks
        occupied = []
        for need, left in tail.items():
            if problem.occupies(need):
                occupied.append(need)
            elif isinstance(need, Secure) and problem.able(need):  # from a distance, at once
                floor = max(floor, TICKS * problem.secure_minutes(need.obstacle) + left)
            else:
                return Outcome(upper, NEVER, None)
        if any(not problem.able(n) for n in occupied):
            return Outcome(upper, NEVER, None)
        if floor >= upper:
            return Outcome(upper, floor, None)
        size: dict[str, int] = {}
        for r in problem.robots:
            size[problem.kind(r).name] = size.get(problem.kind(r).name, 0) + 1
        parked = sorted({problem.kind(r).name for r in problem.robots if r.name in problem.goals})
        kinds_of = {n: sorted({problem.kind(r).name for r in problem.able(n)}) for n in occupied}
        alone = [n for n in occupied if len(kinds_of[n]) == 1]
        shared = [n for n in occupied if len(kinds_of[n]) > 1]
        best_value, best_sequences = upper, None
        lower = NEVER
        for choice in itertools.product(*(kinds_of[n] for n in shared)):
            parts: dict[str, list[Need]] = {k: [] for k in parked}
            for n in alone:
                parts.setdefault(kinds_of[n][0], []).append(n)
            for n, k in zip(shared, choice, strict=True):
                parts.setdefault(k, []).append(n)
            # the most loaded kind first: it decides, the others need only keep up with it
            order = sorted(parts.items(), key=lambda kv: (-len(kv[1]) / size[kv[0]], kv[0]))
            worst, low, pieces = floor, floor, []
            for kind, needs in order:
                part = self._part(kind, needs, tail, best_value, worst, budget)
                low = max(low, part.lower)
                worst = max(worst, part.value)
                pieces.append(part.sequences)
                if worst >= best_value:
                    break
            lower = min(lower, low)
            if worst < best_value:
                best_value = worst
                best_sequences = _merged(len(problem.robots), pieces)
            if budget.out:
                break
        else:
            return Outcome(best_value, min(lower, best_value), best_sequences)
        # the budget ran out before every way of sharing the needs was tried
        return Outcome(best_value, min(lower, best_value, floor), best_sequences)

    def _part(
        self,
        kind: str,
        needs: list[Need],
        tail: dict[Need, int],
        upper: int,
        enough: int,
        budget: Budget,
    ) -> Outcome:
        """One kind's part: its needs on its robots, below ``upper``; a schedule of at most
        ``enough`` ends the search (the part then decides nothing)."""
        key = (kind, tuple(sorted((str(n), tail[n]) for n in needs)))
        known = self._memo.get(key)
        if known is not None:
            outcome, asked = known
            if outcome.settled and outcome.value < asked:  # its best, exactly
                if outcome.value < upper:
                    return outcome
                return Outcome(upper, outcome.value, None)
            if outcome.settled and upper <= asked:  # nothing below asked, so below upper
                return Outcome(upper, max(outcome.lower, upper), None)
            if outcome.value <= enough and outcome.value < upper:  # good enough again
                return outcome
        search = _Part(self.problem, kind, needs, tail, upper, enough, budget)
        outcome = search.run()
        self.nodes += search.nodes
        if not budget.out:
            self._memo[key] = (outcome, upper)
        return outcome


def _merged(robots: int, pieces: list[Sequences | None]) -> Sequences:
    out: list[tuple[tuple[Need, str, str], ...]] = [() for _ in range(robots)]
    for piece in pieces:
        if piece is None:
            continue
        for i, sequence in enumerate(piece):
            if sequence:
                out[i] = sequence
    return tuple(out)


class _Part:
    """The branch and bound of one kind's part (module docstring)."""

    def __init__(
        self,
        problem: RouteProblem,
        kind: str,
        needs: list[Need],
        tail: dict[Need, int],
        upper: int,
        enough: int,
        budget: Budget,
    ) -> None:
        self.problem = problem
        self.budget = budget
        self.enough = enough
        robots = [i for i, r in enumerate(problem.robots) if problem.kind(r).name == kind]
        self.robots = robots
        self.needs = needs
        self.tail = [tail[n] for n in needs]
        places = sorted(
            {problem.robots[w].at for w in robots}
            | {
                p
                for n in needs
                for p in (n.edge.ends if isinstance(n, Explore) else (n.obstacle.at,))
            }
            | {
                problem.goals[problem.robots[w].name]
                for w in robots
                if problem.robots[w].name in problem.goals
            }
        )
        self.places = places
        index = {p: i for i, p in enumerate(places)}
        self.options: list[list[tuple[int, int, int, int]]] = []  # (robot, from, to, ticks)
        for n in needs:
            out = []
            for w in robots:
                robot = problem.robots[w]
                if robot not in problem.able(n):
                    continue
                if isinstance(n, Explore):
                    ticks = TICKS * problem.explore_minutes(problem.kind(robot), n.edge)
                    a, b = (index[p] for p in n.edge.ends)
                    out += [(w, a, b, ticks), (w, b, a, ticks)]
                else:
                    ticks = TICKS * problem.secure_minutes(n.obstacle)
                    at = index[n.obstacle.at]
                    out.append((w, at, at, ticks))
            self.options.append(out)
        count = len(problem.robots)
        self.move: list[list[list[int | None]]] = [[] for _ in range(count)]  # ticks, +1 to act
        self.fast: list[list[list[int | None]]] = [[] for _ in range(count)]
        for w in robots:
            robot = problem.robots[w]
            kind_ = problem.kind(robot)
            self.move[w] = [
                [_way(problem.move(kind_, a, b), a == b) for b in places] for a in places
            ]
            self.fast[w] = [
                [_way(problem.fastest(robot, a, b), a == b) for b in places] for a in places
            ]
        self.goal = [-1] * count
        for w in robots:
            name = problem.robots[w].name
            if name in problem.goals:
                self.goal[w] = index[problem.goals[name]]
        self.parked = [w for w in robots if self.goal[w] >= 0]
        classes = problem.classes
        self.twins = {w: [v for v in robots if v < w and classes[v] == classes[w]] for w in robots}
        self.pos = [0] * count
        for w in robots:
            self.pos[w] = index[problem.robots[w].at]
        self.free = [0] * count
        self.used = [False] * count
        self.sequences: list[list[tuple[int, int, int]]] = [[] for _ in range(count)]
        self.best = upper
        self.found: Sequences | None = None
        self.open = NEVER  # the least bound of what the budget cut off
        self.nodes = 0
        self.stopped = False

    def run(self) -> Outcome:
        if not self.needs and not self.parked:
            return (
                Outcome(0, 0, tuple(() for _ in self.problem.robots))
                if self.best > 0
                else (Outcome(self.best, 0, None))
            )
        if any(not o for o in self.options):
            return Outcome(self.best, NEVER, None)
        full = (1 << len(self.needs)) - 1
        self._search(0, full, -1, -1, 0, 0)
        if self.stopped:  # good enough: its exact value decides nothing
            return Outcome(self.best, 0, self.found)
        return Outcome(self.best, min(self.best, self.open), self.found)

    def _unused_twin(self, w: int) -> bool:
        """``w`` has done nothing and an identical robot before it has done nothing either."""
        used = self.used
        return not used[w] and any(not used[v] for v in self.twins[w])

    def _parking(self) -> int:
        out = 0
        for w in self.parked:
            if self.pos[w] != self.goal[w]:
                way = self.move[w][self.pos[w]][self.goal[w]]
                assert way is not None  # its jobs keep it where it can go (finish.floor)
                out = max(out, self.free[w] + way - 1)
        return out

    def _search(
        self, done: int, full: int, last: int, last_robot: int, value: int, floor: int
    ) -> bool:
        """Search below this node (``value``: the partial schedule's; ``floor``: a bound on
        every schedule below); False when the budget cut it."""
        self.nodes += 1
        if not self.budget.spend():
            self.open = min(self.open, floor)
            return False
        if done == full:
            value = max(value, self._parking())
            if value < self.best:
                self.best = value
                self.found = self._sequences()
                if value <= self.enough:
                    self.stopped = True
            return True
        best = self.best
        pos, free, move, fast = self.pos, self.free, self.move, self.fast
        bound = value
        children = []
        for n, options in enumerate(self.options):
            if done >> n & 1:
                continue
            tail = self.tail[n]
            least = NEVER
            for w, a, b, ticks in options:
                if self._unused_twin(w):
                    continue
                way = fast[w][pos[w]][a]
                if way is not None:
                    least = min(least, max(free[w] + way, last) + ticks + tail)
                step = move[w][pos[w]][a]
                if step is None:
                    continue
                start = free[w] + step
                if start < last or (start == last and w <= last_robot):
                    continue  # an earlier start: its job would have been added before
                end = start + ticks + tail
                if end < best:
                    children.append((end, n, w, a, b, ticks, start))
            if least >= best:
                return True
            bound = max(bound, least)
        for w in self.parked:
            if pos[w] != self.goal[w]:
                way = fast[w][pos[w]][self.goal[w]]
                if way is not None:
                    bound = max(bound, free[w] + way - 1)
        if bound >= best:
            return True
        children.sort(key=lambda c: (c[6], c[0]))  # the earliest start first
        for i, (end, n, w, a, b, ticks, start) in enumerate(children):
            if max(value, end) >= self.best:
                continue
            saved = pos[w], free[w], self.used[w]
            pos[w], free[w], self.used[w] = b, start + ticks + 1, True
            self.sequences[w].append((n, a, b))
            whole = self._search(done | 1 << n, full, start, w, max(value, end), max(bound, end))
            self.sequences[w].pop()
            pos[w], free[w], self.used[w] = saved
            if self.stopped:
                return True
            if not whole:
                rest = [max(bound, e) for e, *_ in children[i + 1 :]]
                self.open = min([self.open, *rest])
                return False
        return True

    def _sequences(self) -> Sequences:
        out = []
        for sequence in self.sequences:
            out.append(
                tuple((self.needs[n], self.places[a], self.places[b]) for n, a, b in sequence)
            )
        return tuple(out)


def _way(minutes: int | None, there: bool) -> int | None:
    """A way's ticks up to the start of the action after it: none when ``there``, else the
    move and one tick (None: no way)."""
    if there:
        return 0
    return None if minutes is None else TICKS * minutes + 1
