"""What a job prints: its standard output, its messages for standard error, and the exit code."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Outcome:
    """The CLI writes ``out`` to stdout and ``err`` to stderr, then exits with ``code``."""

    out: str = ""
    err: str = ""
    code: int = 0


def lines(*texts: str) -> str:
    """Messages, one a line (an empty result when there are none)."""
    return "".join(f"{t}\n" for t in texts)
