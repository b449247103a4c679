"""Mission errors: every problem found in a mission file, printed ``path:line:col: error: …``."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True)
class MissionDiagnostic:
    """One problem: where (line and column are 1-based, None when unknown) and what.

    ``key_path`` is the TOML key path (``edges[3].between[1]``), empty for syntax errors;
    ``message`` does not repeat it.
    """

    file: str
    line: int | None
    column: int | None
    key_path: str
    message: str

    def __str__(self) -> str:
        where = self.file
        if self.line is not None:
            where += f":{self.line}" + (f":{self.column}" if self.column is not None else "")
        what = f"{self.key_path}: {self.message}" if self.key_path else self.message
        return f"{where}: error: {what}"


class MissionError(Exception):
    """An invalid mission: ``errors`` holds every problem, in file order; str() prints them all."""

    def __init__(self, errors: Iterable[MissionDiagnostic]) -> None:
        self.errors = sorted(errors, key=lambda d: (d.line or 0, d.column or 0))
        super().__init__(str(self))

    def __str__(self) -> str:
        return "\n".join(str(e) for e in self.errors)
