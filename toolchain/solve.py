"""Solving with Aries through up-aries: modes, bounds, crash handling, plans back in our terms.

:func:`solve` converts a model (or takes a :class:`~toolchain.convert.Conversion`), runs Aries
and returns a :class:`SolveResult` whose plan is plain data (timed actions with the user's
chronicle names and arguments, plus the task/method decomposition tree).

Modes
-----
``first``
    Aries's first plan (``OneshotPlanner(name="aries")``).
``optimal``
    ``aries-opt``. With a depth bound ``D`` it is run at exactly that depth
    (``min_depth = max_depth = D``) and a plan is *optimal within depth D* (up-aries 0.5
    loses the plan found at a shallower depth when a deeper iteration finds nothing better,
    so the iterative deepening is not used). Without a bound it deepens until the timeout and
    never proves optimality on a recursive hierarchy: the best plan comes back, not proven.
``anytime``
    ``AnytimePlanner(name="aries")``: improving plans until the timeout; the best is kept.
    With a depth bound ``D`` it also runs at exactly depth ``D``; when the stream of plans
    ends before the timeout, the search is exhausted and the last (best) plan is *optimal
    within depth D* — the same guarantee as ``optimal``, with every improving plan on the way.

Exit codes (for the CLI): :data:`EXIT_UNSOLVABLE`, :data:`EXIT_TIMEOUT`, :data:`EXIT_CRASH`,
:data:`EXIT_ENGINE_ERROR`.
"""

from __future__ import annotations

import contextlib
import os
import re
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import IO, Any, Literal

from toolchain.chronicles.model import Model
from toolchain.convert import Conversion, ReverseMap, convert
from toolchain.diagnostics import Diagnostic, HanmlError
from toolchain.plan import DecompositionNode, Plan, TimedAction, fmt_time

EXIT_UNSOLVABLE = 4
"""No plan exists (or none within the depth bound)."""
EXIT_TIMEOUT = 5
"""The time limit passed before any plan was found."""
EXIT_CRASH = 6
"""The Aries process died (a panic): the message quotes its log."""
EXIT_ENGINE_ERROR = 7
"""Aries answered with an error (e.g. a construct it does not support)."""

DEFAULT_TIMEOUT = 30.0
"""Seconds, for the default anytime mode."""

KILL_GRACE = 1.0
"""The time limit is a promise: the search ends at ``timeout`` seconds after the solve (or
the command, ``started``) began. Aries is told to stop then, and an Aries that does not (a deep
``aries-opt`` encoding was measured running 80 s on a 20 s limit) is killed this many seconds
later; the best plan streamed so far is kept. See :mod:`toolchain.aries_process`."""

CRASH_RETRIES = 2
"""Aries 0.5 sometimes panics in its temporal network (``stn/theory.rs:549``, "inactive
constraint", while explaining a conflict): a race between its search threads, measured in 2 of
90 step-1 solves with three solves at once and 0 of 30 on an idle machine. A run that crashed
with that panic (:data:`RACES`) is started again, at most this many times, within what is left
of the time limit; after that the crash is reported (exit 6), or, when a plan was already
found, that plan comes back unproven. Any other panic is reported at once."""

EXECUTABLE_ENV = "HANML_ARIES_EXECUTABLE"
"""An Aries executable to use instead of the one shipped with up-aries (fault injection)."""

HORIZONS = (10_000, 50_000_000)
"""The latest time a plan may reach, in the model's time units: Aries bounds every timepoint
by ``ARIES_PLANNING_HORIZON`` (10 000 by default), and answers "unsolvable" when no plan ends
before it. A search runs within the first horizon (the larger one made step 3's proof twice
as slow, measured at a load of 20); an "unsolvable" answer is searched again within the
second, the most Aries can represent (it holds a time as a 32-bit integer of tenths,
``ARIES_LCP_TIME_SCALE`` 10, at most ``IntCst::MAX / 4``: 53 687 091 units). A plan found
within the first is optimal within the second as well, since the metric is the makespan;
"no plan exists" means that none ends before 50 000 000 time units. Without the second run,
a hierarchical problem whose plans go beyond 10 000 (a timed literal at 10 000, Satellite's
times scaled by 10) was reported unsolvable: a wrong verdict."""

ARIES_ENV = {"ARIES_PLANNING_PREPRO_STATE_VARS": "false"}
"""Set in the Aries process: the state-variable preprocessing crashes on static predicates
over two objects (e.g. ``path(Location, Location)``); the horizon is set per run
(:data:`HORIZONS`)."""

Mode = Literal["first", "optimal", "anytime"]
Status = Literal["optimal", "solved", "unsolvable", "timeout"]


@dataclass
class SolveResult:
    """What a solve gave. ``depth`` is the bound within which optimality was proven (None:
    globally, when ``proven_optimal``), or the bound used."""

    status: Status
    mode: Mode
    plan: Plan | None
    makespan: Fraction | None
    proven_optimal: bool
    depth: int | None
    elapsed: float
    log_path: Path | None
    """Aries's output, kept when there is something to report (a crash); else None."""
    timed_out: bool = False
    improvements: list[tuple[Fraction, float]] = field(default_factory=list)
    up_plan: Any = field(default=None, repr=False, compare=False)
    """The unified-planning plan behind ``plan`` (for UP's and Aries's own validators)."""
    sequential: bool = False
    """A non-temporal problem: ``makespan`` is the plan's length (its number of actions)."""
    crashes: tuple[str, ...] = ()
    """The panics of Aries runs that were started again (:data:`CRASH_RETRIES`)."""
    final_crash: bool = False
    """The last run crashed too: ``plan`` is the best found before, not proven."""
    engine_status: str = ""
    """Aries's last status, as unified-planning names it (``SOLVED_OPTIMALLY``,
    ``UNSOLVABLE_PROVEN``, ``TIMEOUT``, …; ``CRASHED`` after a final crash)."""

    @property
    def exit_code(self) -> int:
        if self.plan is not None:
            return 0
        return EXIT_UNSOLVABLE if self.status == "unsolvable" else EXIT_TIMEOUT

    @property
    def untimed(self) -> bool:
        """The plan takes no time (makespan 0: every action instantaneous). The search ended
        at it, since no plan is shorter; its length was not minimized."""
        return self.plan is not None and self.makespan == 0 and not self.sequential

    def _measure(self) -> str:
        if self.sequential:
            return f"plan length {self.makespan}"
        return f"makespan {fmt_time(self.makespan)}"

    @property
    def message(self) -> str:
        depth = f" within depth {self.depth}" if self.depth is not None else ""
        if self.untimed:
            return "untimed plan found (makespan 0: the search ends; plan length not minimized)"
        if self.status == "optimal":
            return f"optimal{depth} ({self._measure()})"
        if self.status == "solved":
            why = "time limit reached" if self.timed_out else "optimality not proven"
            return f"plan found, {why} ({self._measure()})"
        if self.status == "unsolvable":
            return f"no plan exists{depth}" if depth else "no plan exists"
        return f"no plan found within the time limit ({self.elapsed:.1f}s)"

    def raise_for_status(self) -> SolveResult:
        """Self when there is a plan, else a HanmlError with the status's exit code."""
        if self.plan is None:
            hint = (
                "raise the depth bound (--max-depth)"
                if self.status == "unsolvable" and self.depth is not None
                else "raise the time limit (--timeout)"
                if self.status == "timeout"
                else None
            )
            raise HanmlError([Diagnostic(None, self.message, hint)], exit_code=self.exit_code)
        return self


# ---------------------------------------------------------------------------- solving


@contextlib.contextmanager
def _aries_environment(horizon: int) -> Iterator[None]:
    """The environment variables the Aries process needs, for the time of the call."""
    variables = {**ARIES_ENV, "ARIES_PLANNING_HORIZON": str(horizon)}
    saved = {k: os.environ.get(k) for k in variables}
    os.environ.update(variables)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def _factory(conversion: Conversion) -> Any:
    env = conversion.problem.environment
    env.credits_stream = None
    if "aries-opt" not in env.factory.engines:
        env.factory.add_engine("aries-opt", "up_aries", "AriesOpt")
    return env.factory


def solve(
    problem: Model | Conversion,
    *,
    mode: Mode = "anytime",
    timeout: float | None = DEFAULT_TIMEOUT,
    max_depth: int | None = None,
    min_depth: int | None = None,
    on_plan: Callable[[Fraction, float], None] | None = None,
    log_path: str | Path | None = None,
    executable: str | Path | None = None,
    started: float | None = None,
    rank: Callable[[Plan], Fraction] | None = None,
) -> SolveResult:
    """Solve with Aries.

    ``rank`` values a plan when the problem's metric is not the makespan (a further
    criterion, toolchain/objective.py): the best plan is the one of least rank, and
    ``on_plan`` gets ranks.

    ``timeout`` is wall-clock seconds from ``started`` (a ``time.monotonic()`` value; default:
    the call), conversion included (None: no limit — only sensible with a depth bound); Aries
    gets what is left and is killed :data:`KILL_GRACE` seconds after. ``on_plan(makespan,
    elapsed)`` is called for every improving plan. ``log_path`` keeps Aries's output; by
    default it goes to a fresh ``hanml-aries-*.log`` in the temp dir that is removed unless
    there is something to report (a crash, an engine error: their message names it).
    ``executable`` (or ``$HANML_ARIES_EXECUTABLE``) replaces the Aries binary.

    A search whose best makespan is 0 is complete (no plan is shorter): it ends at once, and
    the plan is proven optimal.

    Raises HanmlError(exit_code=EXIT_CRASH) when Aries dies, EXIT_ENGINE_ERROR when it
    answers with an error; unsolvable and timeout come back as a result (see
    :meth:`SolveResult.raise_for_status`).
    """
    started = time.monotonic() if started is None else started
    deadline = None if timeout is None else started + timeout
    if mode not in ("first", "optimal", "anytime"):
        raise HanmlError(f"unknown solving mode '{mode}' (first, optimal or anytime)")
    conversion = problem if isinstance(problem, Conversion) else convert(problem)
    with AriesLog(None if log_path is None else Path(log_path)) as log:
        result = _solve(
            conversion,
            mode,
            deadline,
            max_depth,
            min_depth,
            on_plan,
            log,
            exe=(executable or os.environ.get(EXECUTABLE_ENV)),
            started=started,
            rank=rank,
        )
        result.log_path = log.keep() if result.crashes else log.path
    return result


class AriesLog:
    """Aries's output. Without a ``path`` it goes to an anonymous temporary file (nothing
    on disk, however hanml ends) that :meth:`keep` writes out as ``hanml-aries-*.log`` in
    the temp dir when there is something to report; with a ``path``, to that file."""

    def __init__(self, path: Path | None) -> None:
        self.path = path
        self.stream: IO[str]
        if path is None:
            self.stream = tempfile.TemporaryFile(  # noqa: SIM115 (closed on exit)
                "w+", encoding="utf-8", prefix="hanml-aries-"
            )
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            self.stream = open(path, "w+", encoding="utf-8")  # noqa: SIM115 (closed on exit)

    def __enter__(self) -> AriesLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stream.close()

    def text(self) -> str:
        """Everything written so far (by Aries through the file descriptor, too)."""
        self.stream.flush()
        with open(self.stream.fileno(), encoding="utf-8", errors="replace", closefd=False) as f:
            f.seek(0)
            return f.read()

    def keep(self) -> Path:
        """The log as a file on disk (written out from the temporary file once)."""
        if self.path is None:
            handle, name = tempfile.mkstemp(prefix="hanml-aries-", suffix=".log")
            with os.fdopen(handle, "w", encoding="utf-8") as out:
                out.write(self.text())
            self.path = Path(name)
        return self.path


def _solve(
    conversion: Conversion,
    mode: Mode,
    deadline: float | None,
    max_depth: int | None,
    min_depth: int | None,
    on_plan: Callable[[Fraction, float], None] | None,
    log: AriesLog,
    *,
    exe: str | Path | None,
    started: float,
    rank: Callable[[Plan], Fraction] | None = None,
) -> SolveResult:
    params: dict[str, Any] = {}
    if exe:
        params["executable"] = str(exe)
    depth: int | None = None
    if max_depth is not None:
        depth = max_depth
        params["max_depth"] = max_depth
        if mode in ("optimal", "anytime"):
            params["min_depth"] = max_depth  # see the module docstring
    if min_depth is not None and "min_depth" not in params:
        params["min_depth"] = min_depth
    run = _Run(conversion, mode, None, depth, on_plan, log, rank=rank)
    run.started = started
    crashes: list[str] = []
    horizons = list(HORIZONS)
    while True:
        left = None if deadline is None else deadline - time.monotonic()
        if left is not None and left <= 0:
            # the time went on reading and converting, or on the first horizon only
            run.final_status = "TIMEOUT"
            break
        try:
            _attempt(run, params, left, deadline, horizons[0])
            if run.final_status.startswith("UNSOLVABLE") and len(horizons) > 1:
                horizons.pop(0)
                continue  # no plan ends within the first horizon: search within the second
        except HanmlError as error:
            out_of_time = deadline is not None and deadline - time.monotonic() < 1.0
            message = error.diagnostics[0].message
            if error.exit_code != EXIT_CRASH or out_of_time or not _is_race(message):
                raise
            crashes.append(message)
            if len(crashes) <= CRASH_RETRIES:
                continue  # Aries's nondeterministic panic: run the search again
            if run.best is None:
                raise
            run.final_status = "CRASHED"  # keep the best plan found, not proven
        break
    return run.result(time.monotonic() - started, tuple(crashes))


RACES = ("stn/theory.rs", "inactive constraint", "failed to connect to Aries")
"""What the panic of the known race (:data:`CRASH_RETRIES`) says, and up-aries's words when
its server did not answer within its 2 s start-up window (seen at a load of 10 on 2 cores):
both are run again; other panics are final."""


def _is_race(message: str) -> bool:
    return any(marker in message for marker in RACES)


def _engine_errors() -> tuple[type[Exception], ...]:
    """What a failing Aries raises through up-aries: gRPC errors (the process died or
    refused), UP's exception (no connection), OS errors (no executable)."""
    import grpc
    from unified_planning.exceptions import UPException

    return (grpc.RpcError, UPException, OSError)


def _attempt(
    run: _Run,
    params: dict[str, Any],
    timeout: float | None,
    deadline: float | None,
    horizon: int,
) -> None:
    """One Aries run within ``timeout`` seconds (killed :data:`KILL_GRACE` after
    ``deadline``); its output goes to the run's log (after the output of a crashed run, so
    that the panic stays in it)."""
    from toolchain.aries_process import AriesProcesses

    run.timeout = timeout
    watchdog = AriesProcesses(None if deadline is None else deadline + KILL_GRACE)
    try:
        with _aries_environment(horizon), watchdog:
            run.stream = run.log.stream
            run.final_status = ""
            if run.mode == "anytime":
                run.anytime(params)
            else:
                run.oneshot(params)
    except HanmlError:
        raise
    except _engine_errors() as err:  # the engine failed (any other exception is a bug of ours)
        if not watchdog.fired:
            raise _engine_failure(err, run.log) from err
        run.final_status = "TIMEOUT"


@dataclass
class _Run:
    conversion: Conversion
    mode: Mode
    timeout: float | None
    depth: int | None
    on_plan: Callable[[Fraction, float], None] | None
    log: AriesLog
    stream: IO[str] | None = None
    started: float = 0.0
    best: Plan | None = None
    best_makespan: Fraction | None = None
    best_up: Any = None
    final_status: str = ""
    improvements: list[tuple[Fraction, float]] = field(default_factory=list)
    rank: Callable[[Plan], Fraction] | None = None
    best_rank: Fraction | None = None

    def _offer(self, up_result: Any) -> None:
        if up_result.plan is None:
            return
        plan = lift_plan(up_result.plan, self.conversion.reverse)
        value = plan.makespan if self.rank is None else self.rank(plan)
        if self.best_rank is None or value < self.best_rank:
            self.best, self.best_makespan, self.best_rank = plan, plan.makespan, value
            self.best_up = up_result.plan
            elapsed = time.monotonic() - self.started
            self.improvements.append((value, elapsed))
            if self.on_plan is not None:
                self.on_plan(value, elapsed)

    def oneshot(self, params: dict[str, Any]) -> None:
        factory = _factory(self.conversion)
        name = "aries-opt" if self.mode == "optimal" else "aries"
        with factory.OneshotPlanner(name=name, params=params) as planner:
            planner.skip_checks = True  # Aries reads temporal task networks UP calls unsupported
            result = planner.solve(
                self.conversion.problem, timeout=self.timeout, output_stream=self.stream
            )
        self.final_status = result.status.name
        self._offer(result)
        _check_engine_error(result, self.log)

    def anytime(self, params: dict[str, Any]) -> None:
        factory = _factory(self.conversion)
        with factory.AnytimePlanner(name="aries", params=params) as planner:
            planner.skip_checks = True
            for result in planner.get_solutions(
                self.conversion.problem, timeout=self.timeout, output_stream=self.stream
            ):
                self.final_status = result.status.name
                self._offer(result)
                _check_engine_error(result, self.log)
                if self.best_rank == 0:
                    break  # complete: no plan is better (Aries would search to the limit)

    def result(self, elapsed: float, crashes: tuple[str, ...] = ()) -> SolveResult:
        final = self.final_status
        # at a fixed depth, a search that ends with a plan and no timeout has exhausted it
        proven = final == "SOLVED_OPTIMALLY" or (
            self.mode in ("optimal", "anytime")
            and self.depth is not None
            and final == "SOLVED_SATISFICING"
        )
        timed_out = final == "TIMEOUT"
        status: Status
        if self.best is not None:
            status = "optimal" if proven else "solved"
        elif final.startswith("UNSOLVABLE"):
            status = "unsolvable"
        else:
            status = "timeout"
        depth = self.depth
        if status == "optimal" and final == "SOLVED_OPTIMALLY":
            depth = None  # globally optimal
        return SolveResult(
            status=status,
            mode=self.mode,
            plan=self.best,
            makespan=self.best_makespan,
            proven_optimal=status == "optimal",
            depth=depth,
            elapsed=elapsed,
            log_path=self.log.path,
            timed_out=timed_out,
            improvements=list(self.improvements),
            up_plan=self.best_up,
            sequential=self.conversion.instantaneous,
            crashes=crashes,
            final_crash=final == "CRASHED",
            engine_status=final,
        )


# ------------------------------------------------------------------------- failures

_PANIC = re.compile(r"panicked at|^Error:|^error:", re.IGNORECASE)


def panic_lines(text: str) -> list[str]:
    """The panic (or error) lines of an Aries log, with the message line after a panic."""
    lines = text.splitlines()
    for index, line in enumerate(lines):
        if "panicked at" in line:
            out = [line.strip()]
            if index + 1 < len(lines) and lines[index + 1].strip():
                out.append(lines[index + 1].strip())
            return out
    errors = [line.strip() for line in lines if _PANIC.search(line.strip())]
    return errors[:3]


def _engine_failure(err: Exception, aries_log: AriesLog) -> HanmlError:
    text = aries_log.text()
    panic = panic_lines(text)
    log = aries_log.keep()
    detail = _error_detail(err)
    if panic:
        quoted = " / ".join(panic)
        return HanmlError(
            [
                Diagnostic(
                    None,
                    f"Aries crashed: {quoted}",
                    f"the full log is in {log}",
                )
            ],
            exit_code=EXIT_CRASH,
        )
    crashed = "socket closed" in detail.lower() or "failed to connect" in detail.lower()
    if crashed or "unavailable" in detail.lower():
        tail = [line for line in text.splitlines() if line.strip()][-3:]
        last = f"; last log lines: {' / '.join(tail)}" if tail else ""
        return HanmlError(
            [Diagnostic(None, f"Aries crashed ({detail}){last}", f"the full log is in {log}")],
            exit_code=EXIT_CRASH,
        )
    return HanmlError(
        [Diagnostic(None, f"Aries failed: {detail}", f"the full log is in {log}")],
        exit_code=EXIT_ENGINE_ERROR,
    )


def _error_detail(err: Exception) -> str:
    details = getattr(err, "details", None)
    if callable(details):
        with contextlib.suppress(Exception):
            text = details()
            if text:
                return str(text)
    return str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__


def _check_engine_error(result: Any, aries_log: AriesLog) -> None:
    """Aries reports an internal error (e.g. an unsupported construct) as INTERNAL_ERROR."""
    if result.status.name not in ("INTERNAL_ERROR", "UNSUPPORTED_PROBLEM"):
        return
    log = aries_log.keep()
    messages = [str(m.message) for m in (result.log_messages or [])]
    text = "; ".join(messages) or result.status.name
    hint = f"log: {log}"
    for needle, advice in _ENGINE_ADVICE:
        if needle in text:
            hint = f"{advice}; log: {log}"
            break
    raise HanmlError(
        [Diagnostic(None, f"Aries could not solve the problem: {text}", hint)],
        exit_code=EXIT_ENGINE_ERROR,
    )


_ENGINE_ADVICE = (
    ("Real", "Aries does not support real numbers ('float'/'rational'): use integers"),
    ("Not a symbol", "Aries does not support integer parameters of state variables"),
    ("Unsupported", "Aries does not support this construct"),
)


# ----------------------------------------------------------------------- plan lifting


def lift_plan(up_plan: Any, reverse: ReverseMap) -> Plan:
    """A UP plan (time-triggered, sequential, or hierarchical) in the user's terms. The
    actions of a sequential plan take no time, the ``i``-th at time ``i`` (from 1): its
    makespan is its length."""
    hierarchical = hasattr(up_plan, "action_plan") and hasattr(up_plan, "decomposition")
    timed = up_plan.action_plan if hierarchical else up_plan
    ids: dict[int, str] = {}
    actions: list[TimedAction] = []
    scale = Fraction(reverse.time_scale)
    if hasattr(timed, "timed_actions"):
        entries = sorted(
            timed.timed_actions, key=lambda e: (Fraction(e[0]), e[1].action.name, str(e[1]))
        )
    else:  # a sequential plan (a non-temporal problem): the i-th action at time i
        entries = [(Fraction(i), a, Fraction(0)) for i, a in enumerate(timed.actions, 1)]
        scale = Fraction(1)  # steps, not times
    for start, instance, duration in entries:
        origin = reverse.action(instance.action.name)
        if origin is not None and origin.hidden:
            continue
        args = tuple(reverse.object(str(p)) for p in instance.actual_parameters)
        name = origin.name if origin is not None else instance.action.name
        arity = origin.arity if origin is not None else len(args)
        action_id = f"a{len(actions) + 1}"
        ids[id(instance)] = action_id
        actions.append(
            TimedAction(
                action_id,
                Fraction(start) / scale,
                Fraction(duration if duration is not None else 0) / scale,
                name,
                args[:arity],
                origin.chronicle if origin is not None else None,
            )
        )
    roots: tuple[DecompositionNode, ...] = ()
    if hierarchical:
        roots = tuple(_nodes(up_plan.decomposition, reverse, ids, "", reverse.initial_labels))
    return Plan(tuple(actions), roots)


def _in_order(items: Any, order: Sequence[str]) -> list[tuple[Any, Any]]:
    """Subtasks in the order the user wrote them (unknown labels last)."""
    rank = {label: index for index, label in enumerate(order)}
    return sorted(items, key=lambda item: rank.get(str(item[0]), len(rank)))


def _nodes(
    decomposition: Any,
    reverse: ReverseMap,
    ids: dict[int, str],
    prefix: str,
    order: Sequence[str] = (),
) -> Iterator[DecompositionNode]:
    for ident, element in _in_order(decomposition.subtasks.items(), order):
        label = reverse.label(str(ident))
        path = f"{prefix}/{label}" if prefix else label
        if hasattr(element, "method"):  # a MethodInstance
            origin = reverse.method(element.method.name)
            args = tuple(reverse.object(str(p)) for p in element.parameters)
            labels = [s.label for s in origin.chronicle.subtasks if s.label] if origin else []
            children = tuple(_nodes(element.decomposition, reverse, ids, path, labels))
            task = element.method.achieved_task
            task_name = reverse.tasks.get(task.task.name, task.task.name)
            task_args = _task_arguments(element, reverse)
            if origin is not None and origin.hidden:
                # a variant wrapper: the chosen variant stands for the user's action
                for child in children:
                    yield DecompositionNode(
                        path, label, task_name, task_args, children=(), action=child.action
                    )
                continue
            yield DecompositionNode(
                path,
                label,
                task_name,
                task_args,
                origin.name if origin is not None else element.method.name,
                args[: origin.arity] if origin is not None else args,
                children,
            )
        else:  # an ActionInstance
            action_origin = reverse.action(element.action.name)
            if action_origin is not None and action_origin.hidden:
                continue
            args = tuple(reverse.object(str(p)) for p in element.actual_parameters)
            name = action_origin.name if action_origin is not None else element.action.name
            arity = action_origin.arity if action_origin is not None else len(args)
            yield DecompositionNode(path, label, name, args[:arity], action=ids.get(id(element)))


def _task_arguments(method_instance: Any, reverse: ReverseMap) -> tuple[str, ...]:
    """The achieved task's arguments, read through the method's parameter binding."""
    method = method_instance.method
    binding = dict(zip(method.parameters, method_instance.parameters, strict=False))
    out = []
    for param in method.achieved_task.parameters:
        value = binding.get(param)
        out.append(reverse.object(str(value)) if value is not None else param.name)
    return tuple(out)
