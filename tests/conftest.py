"""Shared test helpers: markers, the hypothesis profiles, prerequisites that skip locally and
fail on CI (the external corpora, a browser), and small file writers.

Markers (registered in pyproject.toml; ``--strict-markers`` refuses any other):

* ``slow``: deselected unless ``--slow`` is given (``make test-slow``). The default run keeps
  one of each kind of slow thing; the rest is here.
* ``aries``: the test runs the real Aries (a solve, or aries-val), itself or through a
  fixture. ``-m "not aries"`` runs everything else. A test that starts up-aries's binary
  without the marker fails, so the marker cannot go stale; a wrapper script that runs the
  binary itself is not seen, and its tests carry the marker by hand.

Hypothesis: profile ``ci`` (derandomized, no deadline, no example database) when ``CI`` is
set, else ``dev`` (random, no deadline); ``HYPOTHESIS_PROFILE`` chooses another. A property
sets its example count with :func:`examples`: the full count with ``--slow``, a quarter of
it in the default run.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Generator, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import pytest
from hypothesis import HealthCheck, settings

if TYPE_CHECKING:
    from toolchain.pipeline import PlanJob

pytest_plugins = ["pytester"]  # tests/test_harness.py runs pytest on small test files

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "tests" / "fixtures"


# ------------------------------------------------------------------------ CI or not


def on_ci() -> bool:
    """Whether the suite runs on CI: ``CI`` is set to anything but empty, ``0`` or ``false``."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false")


def missing(reason: str) -> NoReturn:
    """Something a test needs is absent here: skip it with ``reason``, or fail on CI, where
    nothing may be missing (a skip there would be a test that passes by not running)."""
    if on_ci():
        pytest.fail(f"{reason} (CI is set: this must be present)", pytrace=False)
    # reported at the test, not here (pytest's own skip marks do the same)
    raise pytest.skip.Exception(reason, _use_item_location=True)


def corpora_dir() -> Path:
    """The external corpora: $HANML_CORPORA, else ../shared/corpora beside the checkout."""
    return Path(os.environ.get("HANML_CORPORA", ROOT.parent / "shared" / "corpora"))


def corpus(name: str) -> Path:
    """One corpus folder; when it is absent the calling test is skipped, or fails on CI."""
    path = corpora_dir() / name
    if not path.is_dir():
        missing(f"corpus {name!r} not found at {path} (set HANML_CORPORA)")
    return path


# ------------------------------------------------------------------ the run cache


@pytest.fixture(autouse=True, scope="session")
def _own_cache(tmp_path_factory: pytest.TempPathFactory) -> Generator[None, None, None]:
    """The suite's runs share a cache of their own (toolchain/cache.py), not the user's."""
    before = os.environ.get("HANML_CACHE_DIR")
    os.environ["HANML_CACHE_DIR"] = str(tmp_path_factory.mktemp("hanml-cache"))
    yield
    if before is None:
        os.environ.pop("HANML_CACHE_DIR", None)
    else:
        os.environ["HANML_CACHE_DIR"] = before


@pytest.fixture(autouse=True, scope="session")
def _own_tmp(tmp_path_factory: pytest.TempPathFactory) -> Generator[None, None, None]:
    """The logs the suite's injected faults leave (a crash keeps its log, as it should) go
    to a folder of the run's own, in this process (``tempfile``) and in the commands it
    starts (``TMPDIR``), not into the machine's /tmp."""
    import tempfile

    before, folder = os.environ.get("TMPDIR"), tmp_path_factory.mktemp("tmp")
    os.environ["TMPDIR"], tempfile.tempdir = str(folder), str(folder)
    yield
    tempfile.tempdir = None
    if before is None:
        os.environ.pop("TMPDIR", None)
    else:
        os.environ["TMPDIR"] = before


# ----------------------------------------------------------------------- hypothesis

_HEALTH = [HealthCheck.too_slow]  # the shared 2-core machine makes generation slow at times
settings.register_profile(
    "ci", derandomize=True, deadline=None, database=None, print_blob=True,
    suppress_health_check=_HEALTH,
)  # fmt: skip
settings.register_profile("dev", deadline=None, print_blob=True, suppress_health_check=_HEALTH)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if on_ci() else "dev"))

_FULL_COUNTS = {"on": False}  # set by pytest_configure, before any test module is imported


def examples(full: int) -> int:
    """How many examples a property tries: ``full`` with ``--slow`` (``make test-slow``), a
    quarter of it (at least 5) in the default run, which stays under its time budget. Read
    when the test module is imported, which is after :func:`pytest_configure`."""
    return full if _FULL_COUNTS["on"] else max(5, full // 4)


# -------------------------------------------------------------------------- markers


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--slow", action="store_true", help="also run the tests marked slow (make test-slow)"
    )


def pytest_configure(config: pytest.Config) -> None:
    _FULL_COUNTS["on"] = bool(config.getoption("--slow"))


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if config.getoption("--slow"):
        return
    slow = [item for item in items if item.get_closest_marker("slow")]
    if slow:
        config.hook.pytest_deselected(items=slow)
        items[:] = [item for item in items if not item.get_closest_marker("slow")]


def _aries_command(args: Iterable[Any]) -> bool:
    """Whether a process command line is up-aries starting the real Aries (``… serve
    --address``, from its package's ``bin``); a fake executable is not Aries."""
    argv = [str(a) for a in args] if isinstance(args, list | tuple) else [str(args)]
    return "serve" in argv and "--address" in argv and "up_aries" in Path(argv[0]).parts


class _AriesWatch:
    """Which test starts Aries: an audit hook on ``subprocess.Popen`` (no import of up-aries,
    which costs a second and a half, just to watch it)."""

    current: str | None = None
    started: set[str] = set()  # noqa: RUF012 (one watch per process)

    @classmethod
    def hook(cls, event: str, args: tuple[Any, ...]) -> None:
        if event == "subprocess.Popen" and cls.current is not None and _aries_command(args[1]):
            cls.started.add(cls.current)


sys.addaudithook(_AriesWatch.hook)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(
    item: pytest.Item, nextitem: pytest.Item | None
) -> Generator[None, object, object]:
    _AriesWatch.current = item.nodeid
    try:
        return (yield)
    finally:
        _AriesWatch.current = None


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(
    item: pytest.Item, call: pytest.CallInfo[None]
) -> Generator[None, pytest.TestReport, pytest.TestReport]:
    report = yield
    if (
        call.when in ("setup", "call")
        and item.nodeid in _AriesWatch.started
        and not item.get_closest_marker("aries")
        and report.outcome != "failed"
    ):
        report.outcome = "failed"
        report.longrepr = (
            f"{item.nodeid} started Aries (in its {call.when}, or a fixture's) but is not "
            "marked: add @pytest.mark.aries"
        )
        _AriesWatch.started.discard(item.nodeid)  # reported once
    return report


# ------------------------------------------------------------ shared real solves


@pytest.fixture(scope="session")
def step1_optimal() -> PlanJob:
    """The optimized model's optimal plan of the reference step 1 (depth 6, 28 min), solved
    by the real Aries once for the modules that read it (tests/test_validate.py,
    tests/test_replan.py); the tests that ask for it are marked ``aries``."""
    from toolchain import pipeline

    step1 = ROOT / "problems" / "cohoma" / "step1.toml"
    return pipeline.plan([step1], model="optimized", mode="optimal", max_depth=6, timeout=60)


# ---------------------------------------------------------------------------- files


@pytest.fixture
def write_file(tmp_path: Path) -> Callable[[str, str], Path]:
    def _write(name: str, text: str) -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return _write
