"""The Aries process's lifetime: no solver outlives hanml, none outlives its time limit.

up-aries starts its server (``up-aries … serve``) with :class:`subprocess.Popen` in
``up_aries.solver._Server.__init__``. :class:`AriesProcesses` gives that module its own
``subprocess.Popen`` for the time of a solve, so that every process it starts is

* in a **process group of its own** (``process_group=0``): a kill reaches the whole group,
  a wrapper script's children included, and the terminal's Ctrl-C goes to hanml only, which
  then ends the group itself;
* tied to hanml's life: on Linux by a **parent-death signal** (``prctl(PR_SET_PDEATHSIG,
  SIGKILL)``, set in the child before it runs Aries), so that even a ``kill -9`` of hanml or a
  crash of the interpreter ends Aries at once; where ``prctl`` is not available (or
  ``HANML_PARENT_WATCH=process`` asks for it), by a **watcher process** of its own session
  that waits for hanml's end on a pipe (its end of file comes however hanml ends) and then
  kills the group;
* logged, when up-aries is given no output stream, to an anonymous temporary file (up-aries
  would leave an ``aries-PORT.*`` file in the temp dir);
* killed when it outlives the **deadline** (a ``time.monotonic()`` value), and at the end of
  the solve, whatever the way out (a result, an exception, a signal turned into one by the
  CLI);
* given up at once when it **exits before it answers** (a crash at start): up-aries waits
  up to 2 s for its server (``grpc.channel_ready_future(channel).result(2)``); a server that
  is gone will never answer, so its wait ends with the timeout up-aries expects as soon as the
  process is seen gone (:class:`_ReadyUnlessGone`), and the crash is reported (or the known
  race run again) without the 2 s.

The parent-death signal belongs to the thread that started the process: a solve started in a
thread must end before its thread does (every caller here solves in the calling thread).
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
import types
from collections.abc import Callable
from typing import IO, Any

PARENT_WATCH_ENV = "HANML_PARENT_WATCH"
"""``process``: use the watcher process even where the parent-death signal is available
(the tests exercise both)."""

_PR_SET_PDEATHSIG = 1

_WATCHER = (
    "import os, signal, sys\n"
    "sys.stdin.buffer.read()\n"  # end of file: hanml closed the pipe, or hanml is gone
    "try:\n"
    "    os.killpg(int(sys.argv[1]), signal.SIGKILL)\n"
    "except OSError:\n"
    "    pass\n"
)


def _pdeathsig_setter() -> Callable[[], None] | None:
    """A function that makes the calling (child) process receive SIGKILL when its parent
    dies, resolved before the fork; None where ``prctl`` is not available."""
    if not sys.platform.startswith("linux") or os.environ.get(PARENT_WATCH_ENV) == "process":
        return None
    try:
        import ctypes

        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    parent = os.getpid()

    def set_pdeathsig() -> None:
        prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        if os.getppid() != parent:  # the parent died before the signal was set
            os._exit(1)

    return set_pdeathsig


def _anonymous_file(mode: str = "w", **kwargs: Any) -> IO[Any]:
    """up-aries logs a server started without an output stream (aries-val) to a named
    ``aries-PORT.*`` file that it never removes: an anonymous one instead."""
    return tempfile.TemporaryFile(mode)


def kill_group(process: subprocess.Popen[Any]) -> bool:
    """Kill the process and its group (its own, see the module docstring); whether it was
    still running."""
    running = process.poll() is None
    with contextlib.suppress(OSError):
        os.killpg(process.pid, signal.SIGKILL)
    if running:
        with contextlib.suppress(OSError):
            process.kill()
    return running


class AriesProcesses:
    """Records, ties to hanml and kills the Aries processes started inside it (module
    docstring). ``deadline``: when they are killed (``time.monotonic()``; None: never
    before the end); :attr:`fired` tells whether that happened to a running one."""

    def __init__(self, deadline: float | None) -> None:
        self.deadline = deadline
        self.fired = False
        self.processes: list[subprocess.Popen[Any]] = []
        self.watchers: list[subprocess.Popen[bytes]] = []
        self._timer: threading.Timer | None = None
        self._restore: Callable[[], None] | None = None
        self._lock = threading.Lock()

    def __enter__(self) -> AriesProcesses:
        from up_aries import solver as aries_solver

        original = aries_solver.subprocess, aries_solver.tempfile, aries_solver.grpc
        aries_solver.subprocess = types.SimpleNamespace(
            **{**vars(subprocess), "Popen": self._popen}
        )
        aries_solver.tempfile = types.SimpleNamespace(
            **{**vars(tempfile), "NamedTemporaryFile": _anonymous_file}
        )
        grpc = original[2]
        aries_solver.grpc = types.SimpleNamespace(
            **{**vars(grpc), "channel_ready_future": self._channel_ready_future}
        )

        def restore() -> None:
            aries_solver.subprocess, aries_solver.tempfile, aries_solver.grpc = original

        self._restore = restore
        if self.deadline is not None:
            delay = max(0.0, self.deadline - time.monotonic())
            self._timer = threading.Timer(delay, self._expire)
            self._timer.daemon = True
            self._timer.start()
        return self

    def _popen(self, args: Any, **kwargs: Any) -> subprocess.Popen[Any]:
        setter = _pdeathsig_setter()
        kwargs["process_group"] = 0
        if setter is not None:
            kwargs["preexec_fn"] = setter
        process: subprocess.Popen[Any] = subprocess.Popen(args, **kwargs)
        with self._lock:
            self.processes.append(process)
        if setter is None:
            self.watchers.append(self._watch(process.pid))
        if self.deadline is not None and time.monotonic() >= self.deadline:
            self._expire()
        return process

    def _channel_ready_future(self, channel: Any) -> _ReadyUnlessGone:
        """up-aries's wait for the server it has just started (the last process here)."""
        import grpc

        with self._lock:
            process = self.processes[-1] if self.processes else None
        return _ReadyUnlessGone(grpc.channel_ready_future(channel), process, channel)

    @staticmethod
    def _watch(group: int) -> subprocess.Popen[bytes]:
        return subprocess.Popen(
            [sys.executable, "-S", "-I", "-c", _WATCHER, str(group)],
            stdin=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,  # a hangup or Ctrl-C of hanml's terminal spares it
        )

    def _expire(self) -> None:
        with self._lock:
            for process in self.processes:
                if kill_group(process):
                    self.fired = True

    def __exit__(self, *exc: object) -> None:
        if self._timer is not None:
            self._timer.cancel()
        if self._restore is not None:
            self._restore()
        for watcher in self.watchers:  # first, so that it never kills a reused group id
            with contextlib.suppress(Exception):
                watcher.kill()
                watcher.wait(timeout=5)
            if watcher.stdin is not None:
                watcher.stdin.close()
        with self._lock:
            for process in self.processes:  # never leave an Aries process behind
                kill_group(process)
                with contextlib.suppress(Exception):
                    process.wait(timeout=5)


class _ReadyUnlessGone:
    """A gRPC channel-ready future that also watches the server process: its
    :meth:`result` waits in short slices and, once the process has exited, raises the
    timeout at once (module docstring). Anything else is the gRPC future's."""

    SLICE = 0.02  # seconds between two looks at the process

    def __init__(
        self, future: Any, process: subprocess.Popen[Any] | None, channel: Any = None
    ) -> None:
        self._future = future
        self._process = process
        self._channel = channel

    def result(self, timeout: float | None = None) -> Any:
        import grpc

        end = None if timeout is None else time.monotonic() + timeout
        while True:
            left = self.SLICE if end is None else max(0.0, min(self.SLICE, end - time.monotonic()))
            try:
                return self._future.result(left)
            except grpc.FutureTimeoutError:
                gone = self._process is not None and self._process.poll() is not None
                if gone or (end is not None and time.monotonic() >= end):
                    self._future.cancel()
                    if self._channel is not None:  # no gRPC thread left at the next fork
                        self._channel.close()
                    raise

    def __getattr__(self, name: str) -> Any:
        return getattr(self._future, name)
