"""The test harness itself (tests/conftest.py): what is missing skips here and fails on CI,
and the ``aries`` marker is enforced."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import _aries_command, corpus, missing, on_ci


@pytest.mark.parametrize(
    ("value", "expected"),
    [(None, False), ("", False), ("0", False), ("false", False), ("true", True), ("1", True)],
)
def test_ci_is_any_value_but_empty_0_or_false(
    value: str | None, expected: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    if value is None:
        monkeypatch.delenv("CI", raising=False)
    else:
        monkeypatch.setenv("CI", value)
    assert on_ci() is expected


def test_missing_skips_here_and_fails_on_ci(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="no widget"):
        missing("no widget")
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match=r"no widget \(CI is set"):
        missing("no widget")


def test_a_missing_corpus_fails_on_ci(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("HANML_CORPORA", str(tmp_path))
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="corpus 'up-anml' not found at "):
        corpus("up-anml")


def test_only_the_real_aries_counts_as_aries() -> None:
    real = "/x/site-packages/up_aries/bin/up-aries_linux_amd64"
    assert _aries_command([real, "serve", "--address", "127.0.0.1:2222"])
    assert not _aries_command(["/tmp/fake/aries", "serve", "--address", "127.0.0.1:2222"])
    assert not _aries_command([real, "--version"])
    assert not _aries_command("ls -l")


ENFORCED = """
import subprocess, pytest

def start(exe):
    subprocess.run([exe, "serve", "--address", "127.0.0.1:1"], check=True)

def test_unmarked(exe):
    start(exe)

@pytest.mark.aries
def test_marked(exe):
    start(exe)

@pytest.fixture(scope="module")
def solved(exe):
    start(exe)

def test_unmarked_through_a_fixture(solved):
    pass
"""


def test_a_test_that_starts_aries_unmarked_fails(pytester: pytest.Pytester) -> None:
    """In a fresh process, the harness of this suite, with a stand-in in a folder named like
    up-aries's (only its path and arguments are looked at)."""
    bin_dir = pytester.path / "up_aries" / "bin"
    bin_dir.mkdir(parents=True)
    exe = bin_dir / "aries"
    exe.write_text("#!/bin/sh\nexit 0\n", encoding="utf-8")
    exe.chmod(0o755)
    conftest = Path(__file__).with_name("conftest.py").read_text(encoding="utf-8")
    pytester.makeconftest(
        conftest
        + f"\n\n@pytest.fixture(scope='module')\ndef exe() -> str:\n    return {str(exe)!r}\n"
    )
    pytester.makepyfile(test_enforced=ENFORCED)
    pytester.makeini("[pytest]\nmarkers =\n    slow: x\n    aries: x\n")
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--strict-markers")
    result.assert_outcomes(passed=1, failed=1, errors=1)
    result.stdout.fnmatch_lines(
        ["*test_unmarked started Aries (in its call, or a fixture's) but is not marked*"]
    )
