"""Unique names for the unified-planning problem (UP wants one namespace for everything)."""

from __future__ import annotations

import re

_INVALID = re.compile(r"[^A-Za-z0-9_]")


class Names:
    """Hands out names that are unique across types, fluents, objects, actions, tasks, methods.

    A user name is kept as it is when free; a clash (or a converter-made name) gets a
    numeric suffix: ``goto`` → ``goto_2``.
    """

    def __init__(self) -> None:
        self._used: set[str] = set()

    def reserve(self, name: str) -> None:
        self._used.add(name)

    def taken(self, name: str) -> bool:
        return name in self._used

    def fresh(self, base: str) -> str:
        base = _INVALID.sub("_", base) or "x"
        name, index = base, 2
        while name in self._used:
            name = f"{base}_{index}"
            index += 1
        self._used.add(name)
        return name
