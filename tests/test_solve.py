"""Solving with the real Aries on small problems, and its failures (fault injection).

Aries runs several threads that race: a satisficing plan's makespan is never asserted, only
the optimum of ``optimal`` mode within a depth bound (which Aries proves).
"""

from __future__ import annotations

import os
import stat
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest

import toolchain.solve as solving
from tests.conftest import FIXTURES
from toolchain.anml.parser import parse_files, parse_text
from toolchain.convert import Conversion, convert
from toolchain.diagnostics import HanmlError
from toolchain.solve import (
    EXIT_CRASH,
    EXIT_ENGINE_ERROR,
    EXIT_TIMEOUT,
    EXIT_UNSOLVABLE,
    Plan,
    SolveResult,
    solve,
)

SOLVE = FIXTURES / "solve"


def load(name: str) -> Conversion:
    return convert(parse_files([SOLVE / f"{name}.anml"]))


def aries_binary() -> str:
    from up_aries.solver import _find_executable

    return str(_find_executable())


def fake_executable(tmp_path: Path, name: str, body: str) -> Path:
    path = tmp_path / name
    path.write_text(body, encoding="utf-8")
    path.chmod(path.stat().st_mode | stat.S_IEXEC)
    return path


def flights(plan: Plan) -> list[tuple[str, str]]:
    return [(a.arguments[1], a.arguments[2]) for a in plan.actions if a.name == "fly"]


def assert_reaches(plan: Plan, start: str, goal: str) -> None:
    """The flights of the plan chain from ``start`` to ``goal``, one after the other."""
    here = start
    previous_end = Fraction(-1)
    for action in sorted((a for a in plan.actions if a.name == "fly"), key=lambda a: a.start):
        assert action.arguments[1] == here
        assert action.start > previous_end
        here, previous_end = action.arguments[2], action.end
    assert here == goal


# ------------------------------------------------------------------------- plans


@pytest.mark.aries
def test_a_flat_temporal_problem(tmp_path: Path) -> None:
    log = tmp_path / "aries.log"
    result = solve(load("flat"), mode="first", timeout=10, log_path=log)
    assert result.status in ("solved", "optimal")
    assert result.plan is not None and result.exit_code == 0
    drives = [(a.arguments, a.duration) for a in result.plan.actions]
    assert (("r1", "A", "B"), 5) in drives and (("r1", "B", "C"), 5) in drives
    assert result.makespan is not None and result.makespan >= 10
    assert result.plan.decomposition == ()
    assert result.log_path == log and "Serving" in log.read_text()
    assert result.elapsed < 10


@pytest.mark.aries
def test_first_plan_of_a_recursive_hierarchy() -> None:
    result = solve(load("goto"), mode="first", timeout=10)
    assert result.plan is not None and not result.proven_optimal
    assert_reaches(result.plan, "L1", "L4")
    (root,) = result.plan.decomposition
    assert (root.id, root.task, root.arguments) == ("g1", "goto", ("u", "L4"))
    assert root.method == "goto_step"
    assert [(c.label, c.task) for c in root.children] == [("s1", "fly"), ("s2", "goto")]
    assert root.children[1].id == "g1/s2"
    leaves = [n for n in root.walk() if n.action is not None]
    ids = {a.id for a in result.plan.actions}
    assert {n.action for n in leaves} == ids  # every action hangs in the tree
    assert all(n.task == "fly" for n in leaves)
    assert any(n.method == "goto_noop" for n in root.walk())


@pytest.mark.aries
def test_optimal_within_a_depth_bound() -> None:
    result = solve(load("goto"), mode="optimal", timeout=20, max_depth=6)
    assert result.status == "optimal" and result.proven_optimal
    assert result.depth == 6
    # L1 -> L2 -> L3 -> L4 (3 x 10, plus Aries's 0.1 separations) beats L1 -> L3 -> L4 (35.1)
    assert result.makespan == Fraction(151, 5)
    assert result.plan is not None
    assert flights(result.plan) == [("L1", "L2"), ("L2", "L3"), ("L3", "L4")]
    assert result.message == "optimal within depth 6 (makespan 30.2)"


@pytest.mark.aries
def test_anytime_reports_improving_plans() -> None:
    seen: list[tuple[Fraction, float]] = []
    result = solve(
        load("goto"), mode="anytime", timeout=2, on_plan=lambda m, t: seen.append((m, t))
    )
    assert result.plan is not None and seen
    assert [m for m, _ in seen] == sorted((m for m, _ in seen), reverse=True)
    assert result.makespan == seen[-1][0] == result.plan.makespan
    assert result.improvements == seen
    assert not result.proven_optimal  # recursive: Aries never proves it without a bound
    assert_reaches(result.plan, "L1", "L4")


@pytest.mark.aries
def test_the_transition_lock_keeps_readers_out_of_a_flight() -> None:
    result = solve(load("transition"), mode="first", timeout=10)
    assert result.plan is not None
    (scan,) = [a for a in result.plan.actions if a.name == "scan"]
    (fly,) = [a for a in result.plan.actions if a.name == "fly"]
    assert scan.end < fly.start  # loc(u) is undefined while u flies


@pytest.mark.aries
def test_a_method_condition_over_all_holds_during_the_method() -> None:
    result = solve(load("method_all"), mode="first", timeout=10)
    assert result.plan is not None
    (fly,) = result.plan.actions
    assert fly.start >= 20  # 'safe' is false in [5, 20[


@pytest.mark.aries
def test_delays_timepoints_method_effects_variants_and_deadlines() -> None:
    result = solve(load("encodings"), mode="first", timeout=10)
    assert result.plan is not None
    by_name = {a.name: a for a in result.plan.actions}
    assert set(by_name) == {"fly", "shoot", "light"}  # check/marker actions are hidden
    assert by_name["shoot"].start >= by_name["fly"].end + 5
    assert by_name["light"].end <= by_name["shoot"].start
    assert by_name["shoot"].end <= 40
    assert [n.id for n in result.plan.decomposition] == ["g1", "g2"]  # in source order
    survey = result.plan.decomposition[0]
    # the variant wrapper is hidden: shoot is a leaf of survey_m, as written
    assert [(c.label, c.task) for c in survey.children] == [("s1", "fly"), ("s2", "shoot")]
    assert all(c.action is not None for c in survey.children)


# ------------------------------------------------------------------------ statuses


@pytest.mark.aries
def test_unsolvable_within_the_depth_bound() -> None:
    result = solve(load("unreachable"), mode="first", timeout=10, max_depth=5)
    assert result.status == "unsolvable" and result.plan is None
    assert result.depth == 5 and result.exit_code == EXIT_UNSOLVABLE
    assert result.message == "no plan exists within depth 5"
    with pytest.raises(HanmlError) as info:
        result.raise_for_status()
    assert info.value.exit_code == EXIT_UNSOLVABLE


@pytest.mark.aries
def test_unsolvable_non_recursive_hierarchy() -> None:
    result = solve(load("impossible"), mode="optimal", timeout=10)
    assert result.status == "unsolvable" and result.exit_code == EXIT_UNSOLVABLE


@pytest.mark.aries
def test_timeout_without_a_plan() -> None:
    result = solve(load("unreachable"), mode="first", timeout=1)
    assert result.status == "timeout" and result.plan is None
    assert result.exit_code == EXIT_TIMEOUT
    assert "time limit" in result.message
    assert result.elapsed < 8


@pytest.mark.aries  # the real Aries, behind a wrapper the harness does not see
def test_the_watchdog_stops_an_aries_that_ignores_its_time_limit(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the fake freezes the real Aries (SIGSTOP) half a second after it starts serving
    exe = fake_executable(
        tmp_path,
        "frozen-aries",
        f'#!/bin/sh\n(sleep 0.5; kill -STOP $$) &\nexec "{aries_binary()}" "$@"\n',
    )
    monkeypatch.setattr(solving, "KILL_GRACE", 0.5)
    result = solve(load("unreachable"), mode="first", timeout=1, executable=exe)
    assert result.status == "timeout" and result.exit_code == EXIT_TIMEOUT
    assert result.elapsed < 6


# ------------------------------------------------------------------ fault injection


def test_a_crash_at_start_quotes_the_panic(tmp_path: Path) -> None:
    exe = fake_executable(
        tmp_path,
        "crashing-aries",
        "#!/bin/sh\n"
        "echo \"thread 'main' panicked at src/bin/server.rs:12:9:\"\n"
        "echo 'called `Result::unwrap()` on an `Err` value: injected'\n"
        "exit 101\n",
    )
    with pytest.raises(HanmlError) as info:
        solve(load("flat"), mode="first", timeout=5, executable=exe)
    assert info.value.exit_code == EXIT_CRASH
    message = info.value.diagnostics[0].message
    assert message.startswith("Aries crashed: thread 'main' panicked at src/bin/server.rs:12:9:")
    assert "injected" in message


class _NeverReady:
    """A gRPC channel-ready future whose server never answers: each wait times out at once."""

    def __init__(self) -> None:
        self.asked: list[float | None] = []
        self.cancelled = self.closed = False

    def result(self, timeout: float | None = None) -> None:
        import grpc

        self.asked.append(timeout)
        raise grpc.FutureTimeoutError()

    def cancel(self) -> bool:
        self.cancelled = True
        return True

    def close(self) -> None:  # the channel's, here on the same stand-in
        self.closed = True


def test_the_wait_for_a_server_that_is_gone_ends_at_once() -> None:
    """up-aries waits 2 s for its server to answer; once the server process has exited (a
    crash at start) the wait ends with the same timeout at the next look, and the channel is
    closed (a gRPC thread left polling it was seen to abort the next Aries at its fork);
    a live server is waited for until the end of the time up-aries gives it."""
    import grpc

    from toolchain.aries_process import _ReadyUnlessGone

    gone = subprocess.Popen(["true"])
    gone.wait()
    never = _NeverReady()
    with pytest.raises(grpc.FutureTimeoutError):
        _ReadyUnlessGone(never, gone, never).result(5)
    assert len(never.asked) == 1 and never.cancelled and never.closed
    alive = subprocess.Popen(["sleep", "30"])
    try:
        never = _NeverReady()
        with pytest.raises(grpc.FutureTimeoutError):
            _ReadyUnlessGone(never, alive, never).result(0.2)
        assert len(never.asked) > 1 and never.cancelled and never.closed
        assert all(t is not None and t <= _ReadyUnlessGone.SLICE for t in never.asked)
    finally:
        alive.kill()
        alive.wait()


@pytest.mark.aries  # the real Aries, behind a wrapper the harness does not see
def test_a_crash_while_solving_quotes_the_panic(tmp_path: Path) -> None:
    # the fake serves with the real Aries, then dies with a panic in the middle of the solve
    exe = fake_executable(
        tmp_path,
        "dying-aries",
        f"#!{sys.executable}\n"
        "import subprocess, sys, time\n"
        f"server = subprocess.Popen([{aries_binary()!r}, *sys.argv[1:]])\n"
        "time.sleep(1.0)\n"
        "print(\"thread 'main' panicked at planning/planners/src/encode.rs:42:5:\", flush=True)\n"
        "print('index out of bounds: injected', flush=True)\n"
        "server.kill()\n"
        "sys.exit(101)\n",
    )
    with pytest.raises(HanmlError) as info:
        solve(load("unreachable"), mode="optimal", timeout=10, executable=exe)
    assert info.value.exit_code == EXIT_CRASH
    message = info.value.diagnostics[0].message
    assert "panicked at planning/planners/src/encode.rs:42:5:" in message
    assert "index out of bounds: injected" in message
    assert info.value.diagnostics[0].hint is not None and "log" in info.value.diagnostics[0].hint


@pytest.mark.aries  # the real Aries, behind a wrapper the harness does not see
def test_the_known_aries_race_is_run_again(tmp_path: Path) -> None:
    # the fake panics as Aries 0.5's STN race does, on its first run only; then it is Aries
    count = tmp_path / "runs"
    exe = fake_executable(
        tmp_path,
        "racy-aries",
        "#!/bin/sh\n"
        f'n=$(cat "{count}" 2>/dev/null || echo 0); echo $((n + 1)) > "{count}"\n'
        'if [ "$n" -eq 0 ]; then\n'
        "  echo \"thread '<unnamed>' panicked at crates/planning/src/stn/theory.rs:549:9:\"\n"
        "  echo 'inactive constraint'\n"
        "  exit 101\n"
        "fi\n"
        f'exec "{aries_binary()}" "$@"\n',
    )
    result = solve(load("flat"), mode="first", timeout=20, executable=exe)
    assert result.plan is not None and result.status == "solved"
    assert len(result.crashes) == 1 and "inactive constraint" in result.crashes[0]
    assert count.read_text().strip() == "2"


def test_another_panic_is_not_run_again(tmp_path: Path) -> None:
    count = tmp_path / "runs"
    exe = fake_executable(
        tmp_path,
        "panicking-aries",
        "#!/bin/sh\n"
        f'n=$(cat "{count}" 2>/dev/null || echo 0); echo $((n + 1)) > "{count}"\n'
        "echo \"thread 'main' panicked at src/bin/server.rs:12:9:\"\n"
        "exit 101\n",
    )
    with pytest.raises(HanmlError) as info:
        solve(load("flat"), mode="first", timeout=5, executable=exe)
    assert info.value.exit_code == EXIT_CRASH
    assert count.read_text().strip() == "1"


@pytest.mark.aries
def test_a_real_aries_panic_is_reported() -> None:
    # up-aries 0.5 panics on a numeric condition over an interval
    with pytest.raises(HanmlError) as info:
        solve(load("numeric_crash"), mode="first", timeout=10)
    assert info.value.exit_code == EXIT_CRASH
    message = info.value.diagnostics[0].message
    assert message.startswith("Aries crashed: thread")
    assert "Only instantaneous numerical conditions are supported" in message


def test_the_aries_process_gets_its_environment(tmp_path: Path) -> None:
    exe = fake_executable(
        tmp_path,
        "env-aries",
        '#!/bin/sh\necho "error: prepro=$ARIES_PLANNING_PREPRO_STATE_VARS"\nexit 1\n',
    )
    before = os.environ.get("ARIES_PLANNING_PREPRO_STATE_VARS")
    with pytest.raises(HanmlError) as info:
        solve(load("flat"), mode="first", timeout=5, executable=exe)
    assert "prepro=false" in info.value.diagnostics[0].message
    assert os.environ.get("ARIES_PLANNING_PREPRO_STATE_VARS") == before  # restored


def test_the_executable_can_come_from_the_environment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    exe = fake_executable(tmp_path, "env-exe", "#!/bin/sh\necho 'error: from the env'\nexit 1\n")
    monkeypatch.setenv(solving.EXECUTABLE_ENV, str(exe))
    with pytest.raises(HanmlError) as info:
        solve(load("flat"), mode="first", timeout=5)
    assert "from the env" in info.value.diagnostics[0].message


@pytest.mark.aries
def test_an_unsupported_construct_is_an_engine_error() -> None:
    """A product of two fluents: Aries has no nonlinear arithmetic (a real, which it refused
    as well, is now made an exact integer by the converter: test_integers.py)."""
    extra = "\nfluent integer a := 2;\nfluent integer b := 3;\n[end] a * b > 5;\n"
    conversion = convert(parse_text((SOLVE / "flat.anml").read_text() + extra, "product.anml"))
    with pytest.raises(HanmlError) as info:
        solve(conversion, mode="first", timeout=5)
    assert info.value.exit_code == EXIT_ENGINE_ERROR
    assert "Unsupported operator up:times" in info.value.diagnostics[0].message


@pytest.mark.aries
def test_result_type() -> None:
    result = solve(load("flat"), mode="first", timeout=10)
    assert isinstance(result, SolveResult)
    assert result.mode == "first"
    assert str(result.plan).splitlines()[0].startswith("0: drive(r1, A, B)")
