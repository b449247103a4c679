"""Shared test helpers: where the external corpora live, and small file writers."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "tests" / "fixtures"


def corpora_dir() -> Path:
    """The external corpora: $HANML_CORPORA, else ../shared/corpora beside the checkout."""
    return Path(os.environ.get("HANML_CORPORA", ROOT.parent / "shared" / "corpora"))


def corpus(name: str) -> Path:
    """One corpus folder; the calling test is skipped when it is absent."""
    path = corpora_dir() / name
    if not path.is_dir():
        pytest.skip(f"corpus {name!r} not found at {path} (set HANML_CORPORA)")
    return path


@pytest.fixture
def write_file(tmp_path: Path):  # type: ignore[no-untyped-def]
    def _write(name: str, text: str) -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return _write
