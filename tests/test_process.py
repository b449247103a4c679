"""No solver outlives hanml, and the time limit is kept: real signals sent to a running
``hanml plan``, then a look at the process table (toolchain.aries_process)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

import toolchain.solve as solving
from tests.conftest import FIXTURES, ROOT
from toolchain.aries_process import PARENT_WATCH_ENV
from toolchain.diagnostics import HanmlError
from toolchain.solve import EXIT_CRASH, solve

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")

UNREACHABLE = FIXTURES / "solve" / "unreachable.anml"  # Aries searches until the limit
HANML = [sys.executable, "-m", "toolchain.cli"]


def _logs(directory: Path) -> list[Path]:
    """Aries logs in ``directory``: ours (``hanml-aries-*``) and up-aries's (``aries-*``)."""
    return [p for p in directory.iterdir() if p.name.startswith(("hanml-aries-", "aries-"))]


def _alive(pid: int) -> bool:
    """Running (a zombie is dead: nobody may be left to reap it in a container)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def _aries_processes() -> dict[int, int]:
    """Every running ``up-aries … serve`` process: pid → parent pid."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            argv = (entry / "cmdline").read_bytes().split(b"\0")
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        if b"serve" in argv and any(b"up-aries" in part for part in argv[:1]):
            fields = stat.rsplit(")", 1)[1].split()
            if fields[0] != "Z":
                found[int(entry.name)] = int(fields[1])
    return found


def _start_plan(env: dict[str, str] | None = None) -> tuple[subprocess.Popen[bytes], int]:
    """``hanml plan`` on a problem Aries cannot solve, with a long limit; and its Aries."""
    command = [*HANML, "plan", str(UNREACHABLE)]
    hanml = subprocess.Popen(
        [*command, "--mode", "first", "--timeout", "120", "-q"],
        cwd=ROOT,
        env={**os.environ, **(env or {})},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    until = time.monotonic() + 60
    while time.monotonic() < until:
        children = [pid for pid, parent in _aries_processes().items() if parent == hanml.pid]
        if children:
            time.sleep(0.5)  # Aries is serving and solving
            return hanml, children[0]
        if hanml.poll() is not None:
            break
        time.sleep(0.05)
    hanml.kill()
    pytest.fail(f"hanml started no Aries: {hanml.communicate()[1].decode()}")


def _gone(pid: int, within: float = 5.0) -> bool:
    until = time.monotonic() + within
    while time.monotonic() < until:
        if not _alive(pid):
            return True
        time.sleep(0.05)
    return False


@pytest.mark.aries
@pytest.mark.parametrize(
    ("sig", "code", "watch"),
    [
        (signal.SIGTERM, 128 + signal.SIGTERM, "prctl"),
        (signal.SIGKILL, -signal.SIGKILL, "prctl"),
        # SIGHUP has SIGTERM's handler (cli.py): slow, as SIGTERM with the watcher, whose
        # cleanup is SIGTERM's and whose watcher SIGKILL's with the watcher shows at work
        pytest.param(signal.SIGHUP, 128 + signal.SIGHUP, "prctl", marks=pytest.mark.slow),
        (signal.SIGINT, 130, "prctl"),
        (signal.SIGSEGV, -signal.SIGSEGV, "prctl"),  # a crash of the interpreter
        (signal.SIGKILL, -signal.SIGKILL, "process"),  # the watcher process instead of prctl
        pytest.param(signal.SIGTERM, 128 + signal.SIGTERM, "process", marks=pytest.mark.slow),
    ],
    ids=["SIGTERM", "SIGKILL", "SIGHUP", "SIGINT", "crash", "SIGKILL-watcher", "SIGTERM-watcher"],
)
def test_no_solver_outlives_hanml(sig: signal.Signals, code: int, watch: str) -> None:
    hanml, aries = _start_plan({PARENT_WATCH_ENV: watch, "PYTHONFAULTHANDLER": ""})
    os.kill(hanml.pid, sig)
    try:
        assert hanml.wait(timeout=20) == code
    finally:
        hanml.kill()
    assert _gone(aries), f"Aries {aries} still runs after hanml got {sig.name}"
    if code > 0:
        assert "Traceback" not in hanml.communicate()[1].decode()


def _wall(args: list[str]) -> tuple[subprocess.CompletedProcess[str], float]:
    started = time.monotonic()
    result = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, check=False)
    return result, time.monotonic() - started


@pytest.mark.aries  # by hand: the Aries of a hanml process the harness does not see
def test_the_time_limit_counts_from_the_command_and_is_kept() -> None:
    # what the promise leaves out: the interpreter's start, hanml's imports and exit,
    # measured here, now, by a command that does the same without solving
    _, baseline = _wall([*HANML, "check", str(UNREACHABLE)])
    started = time.monotonic()
    result = subprocess.run(
        [*HANML, "plan", str(UNREACHABLE), "--mode", "first", "--timeout", "3", "-q"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    elapsed = time.monotonic() - started
    assert result.returncode == 5, result.stderr
    assert "no plan found within the time limit" in result.stderr
    # the promise: the limit and the kill grace, plus what it leaves out (twice, for noise)
    assert elapsed < 3 + solving.KILL_GRACE + 1 + 2 * baseline, (elapsed, baseline)


@pytest.mark.aries
def test_a_successful_plan_leaves_no_log(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    from tests.test_solve import load

    result = solve(load("flat"), mode="first", timeout=10)
    assert result.plan is not None and result.log_path is None
    timeout = solve(load("unreachable"), mode="first", timeout=1)
    assert timeout.plan is None and timeout.log_path is None
    assert _logs(tmp_path) == []


def test_a_crash_keeps_its_log_and_names_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from tests.test_solve import fake_executable, load

    exe = fake_executable(
        tmp_path,
        "crashing-aries",
        "#!/bin/sh\necho \"thread 'main' panicked at src/bin/server.rs:12:9:\"\nexit 101\n",
    )
    logs = tmp_path / "tmp"
    logs.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(logs))
    with pytest.raises(HanmlError) as info:
        solve(load("flat"), mode="first", timeout=5, executable=exe)
    assert info.value.exit_code == EXIT_CRASH
    kept = _logs(logs)
    assert len(kept) == 1 and kept[0].name.startswith("hanml-aries-")
    assert "panicked at src/bin/server.rs" in kept[0].read_text()
    assert str(kept[0]) in (info.value.diagnostics[0].hint or "")


@pytest.mark.aries
def test_aries_val_leaves_no_named_log(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """up-aries logs a server given no output stream to ``aries-PORT.*``: not inside ours."""
    from up_aries import solver as aries_solver

    from toolchain.aries_process import AriesProcesses

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    with AriesProcesses(time.monotonic() + 30) as processes:
        server = aries_solver._Server(str(aries_solver._find_executable()))
        assert server._process.poll() is None
    assert not _alive(processes.processes[0].pid)
    assert _logs(tmp_path) == []
