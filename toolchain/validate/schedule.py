"""The validator's scheduler: times for the timepoints a plan does not give (the starts and
ends of tasks and methods), as the least solution of difference constraints and windows.

The plan fixes its actions' times; a task refined by a method spans its subtasks, and its
method's orderings (``end(s1) < start(s2)``, delays) and conditions (``[start] loc(v) ==
f``, ``[all] loc(v) == t``) constrain it. Every rule here only ever *raises* a lower bound:

* ``edge(src, dst, d, k)``: ``dst ≥ src + d + k·δ`` (a strict ``<`` is ``k = 1``);
* ``window(var, W)``: ``var + offset`` lies in the set ``W`` of instants where a condition
  holds (a union of intervals, from the state timelines);
* ``span(A, B, W)``: the interval ``[A + a, B + b]`` lies inside one interval of ``W``.

The solutions of such constraints are closed under the pointwise minimum, so if any
schedule exists the least one does, and raising bounds until nothing changes finds it. A
*fixed* timepoint (an action's start or end, the origin) that would have to be raised is
a violation, explained by the chain of rules that raised it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction

from toolchain.chronicles.timing import Linear
from toolchain.validate.semantics import Instant

Window = tuple[Instant, Instant | None]
"""A closed interval of instants; None: unbounded above."""


@dataclass
class _Var:
    describe: str
    fixed: Instant | None
    value: Instant
    why: tuple[str | None, int | None] = (None, None)
    raises: int = 0


@dataclass(frozen=True)
class _Edge:
    src: int
    dst: int
    delay: Fraction
    eps: int
    reason: str | None


@dataclass(frozen=True)
class _Window:
    var: int
    delay: Fraction
    eps: int
    windows: tuple[Window, ...]
    reason: str


@dataclass(frozen=True)
class _Span:
    a: int
    a_delay: Fraction
    a_eps: int
    b: int
    b_delay: Fraction
    b_eps: int
    windows: tuple[Window, ...]
    reason: str


@dataclass(frozen=True)
class Failure:
    """Why no schedule exists: the timepoint, the bound it would need, the reasons."""

    var: str
    value: Instant | None
    needed: Instant | None
    reasons: tuple[str, ...]
    source: str | None
    source_value: Instant | None
    reason: str | None = None
    """The rule that failed directly (a window that never holds again)."""
    source_fixed: bool = False
    """The chain starts at a time the plan gives (an action's start or end, the origin)."""


@dataclass
class Scheduler:
    variables: list[_Var] = field(default_factory=list)
    edges: list[_Edge] = field(default_factory=list)
    windows: list[_Window] = field(default_factory=list)
    spans: list[_Span] = field(default_factory=list)
    floor: Instant = Instant(Fraction(0), 0)

    def var(self, describe: str, fixed: Instant | None = None) -> int:
        start = fixed if fixed is not None else self.floor
        self.variables.append(_Var(describe, fixed, start))
        return len(self.variables) - 1

    def value(self, var: int) -> Instant:
        return self.variables[var].value

    def describe(self, var: int) -> str:
        return self.variables[var].describe

    def evaluate(self, form: Linear[int]) -> tuple[Fraction, Fraction]:
        """``Σ coef·var + constant`` at the current bounds, as ``(value, eps)``."""
        total, eps = form.constant, Fraction(0)
        for var, coef in form.terms.items():
            instant = self.value(var)
            total += coef * instant.value
            eps += coef * instant.eps
        return total, eps

    def edge(
        self,
        src: int,
        dst: int,
        delay: Fraction = Fraction(0),
        eps: int = 0,
        reason: str | None = None,
    ) -> None:
        self.edges.append(_Edge(src, dst, delay, eps, reason))

    def window(
        self,
        var: int,
        windows: list[Window],
        reason: str,
        delay: Fraction = Fraction(0),
        eps: int = 0,
    ) -> None:
        self.windows.append(_Window(var, delay, eps, tuple(windows), reason))

    def span(
        self,
        a: tuple[int, Fraction, int],
        b: tuple[int, Fraction, int],
        windows: list[Window],
        reason: str,
    ) -> None:
        self.spans.append(_Span(*a, *b, tuple(windows), reason))

    # -- solving -----------------------------------------------------------------------

    def solve(self, max_failures: int = 5) -> list[Failure]:
        """Raise bounds to the least fixpoint. Each rule that would move a fixed timepoint,
        or whose condition never holds again, is a Failure; it is then set aside and the
        others go on (so independent problems are all reported, up to ``max_failures``)."""
        limit = 50 + 4 * len(self.variables) * (
            2 + max((len(w.windows) for w in self.windows), default=0)
        )
        failures: list[Failure] = []
        dead: set[tuple[str, int]] = set()

        def fail(kind: str, index: int, failure: Failure) -> None:
            dead.add((kind, index))
            failures.append(failure)

        changed = True
        while changed and len(failures) < max_failures:
            changed = False
            for index, edge in enumerate(self.edges):
                if ("edge", index) in dead:
                    continue
                need = self.value(edge.src).shift(edge.delay, edge.eps)
                failure, raised = self._raise(edge.dst, need, edge.reason, edge.src, limit)
                if failure is not None:
                    fail("edge", index, failure)
                    if failure.value is None:
                        return failures  # a contradiction: nothing sensible follows
                changed |= raised
            for index, rule in enumerate(self.windows):
                if ("window", index) in dead:
                    continue
                here = self.value(rule.var).shift(rule.delay, rule.eps)
                found = _next_in(rule.windows, here)
                if found is None:
                    fail("window", index, self._failure(rule.var, None, rule.reason))
                    continue
                if found > here:
                    need = found.shift(-rule.delay, -rule.eps)
                    failure, raised = self._raise(rule.var, need, rule.reason, rule.var, limit)
                    if failure is not None:
                        fail("window", index, failure)
                    changed |= raised
            for index, span in enumerate(self.spans):
                if ("span", index) in dead:
                    continue
                low = self.value(span.a).shift(span.a_delay, span.a_eps)
                high = self.value(span.b).shift(span.b_delay, span.b_eps)
                if low > high:
                    continue  # an empty interval holds
                position = _window_index(span.windows, high)
                if position is None:
                    fail("span", index, self._failure(span.b, None, span.reason))
                    continue
                lo, _ = span.windows[position]
                for var, delay, eps, current in (
                    (span.b, span.b_delay, span.b_eps, high),
                    (span.a, span.a_delay, span.a_eps, low),
                ):
                    if lo > current:
                        need = lo.shift(-delay, -eps)
                        failure, raised = self._raise(var, need, span.reason, span.b, limit)
                        if failure is not None:
                            fail("span", index, failure)
                            break
                        changed |= raised
        return failures

    def _raise(
        self, var: int, need: Instant, reason: str | None, src: int | None, limit: int
    ) -> tuple[Failure | None, bool]:
        """Raise ``var`` to ``need`` (the failure, and whether it moved)."""
        target = self.variables[var]
        if need <= target.value:
            return None, False
        if target.fixed is not None:
            return self._failure(var, need, reason, src), False
        target.value = need
        target.why = (reason, src if src != var else target.why[1])
        target.raises += 1
        if target.raises > limit:
            failure = Failure(
                target.describe, None, None, ("the orderings contradict each other",), None, None
            )
            return failure, True
        return None, True

    def _failure(
        self, var: int, need: Instant | None, reason: str | None, src: int | None = None
    ) -> Failure:
        """``var`` cannot take ``need`` (or, with ``need`` None, no instant of the failing
        rule's windows is left): the rules that brought it there, latest first."""
        target = self.variables[var]
        reasons: list[str] = [reason] if reason is not None else []
        current = src if need is not None else var
        seen: set[int] = set()
        source: int | None = None
        while current is not None and current not in seen:
            seen.add(current)
            why, previous = self.variables[current].why
            if why is not None and why not in reasons:
                reasons.append(why)
            source = current
            current = previous
        origin = self.variables[source] if source is not None and source != var else None
        return Failure(
            target.describe,
            target.value,
            need,
            tuple(reasons),
            origin.describe if origin is not None else None,
            origin.value if origin is not None else None,
            reason if need is None else None,
            origin is not None and origin.fixed is not None,
        )


def _next_in(windows: tuple[Window, ...], here: Instant) -> Instant | None:
    """The first instant ≥ ``here`` inside one of the (sorted, disjoint) windows."""
    index = _window_index(windows, here)
    if index is None:
        return None
    lo, _ = windows[index]
    return max(lo, here)


def _window_index(windows: tuple[Window, ...], here: Instant) -> int | None:
    """The first window that ends at or after ``here``."""
    for index, (_, hi) in enumerate(windows):
        if hi is None or hi >= here:
            return index
    return None


def windows_of(points: list[Fraction], holds: Callable[[Instant], bool]) -> list[Window]:
    """The instants from time 0 on where ``holds`` is true, as sorted disjoint windows,
    given the (sorted) times at which the state may change."""
    marks = sorted({Fraction(0), *(p for p in points if p >= 0)})
    pieces: list[tuple[Instant, Instant | None, Instant]] = []
    for index, mark in enumerate(marks):
        point = Instant(mark, 0)
        pieces.append((point, point, point))
        after = Instant(mark, 1)
        upper = Instant(marks[index + 1], -1) if index + 1 < len(marks) else None
        pieces.append((after, upper, after))
    out: list[Window] = []
    for lo, hi, probe in pieces:
        if not holds(probe):
            continue
        if out and out[-1][1] is not None and _adjacent(out[-1][1], lo):
            out[-1] = (out[-1][0], hi)
        else:
            out.append((lo, hi))
    return out


def _adjacent(end: Instant, start: Instant) -> bool:
    """Do two pieces of the partition touch (a point and the open segment after it)?"""
    return (end.value == start.value and end.eps + 1 == start.eps) or (
        end.eps == -1 and start.eps == 0 and end.value == start.value
    )
