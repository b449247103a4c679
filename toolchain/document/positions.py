"""Where things are in a JSON file: every value's span by key path, and positioned problems
(at most :data:`LIMIT` shown at once)."""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

from toolchain.diagnostics import Diagnostic, HanmlError, Span, offset_position

JsonPath = tuple[str | int, ...]
LIMIT = 10
"""At most this many problems are shown at once (the last one says how many more)."""


_WS = re.compile(r"[ \t\n\r]*")
_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)
_SCALAR = re.compile(r"-?(?:0|[1-9]\d*)(?:\.\d+)?(?:[eE][-+]?\d+)?|true|false|null|NaN|-?Infinity")


def json_positions(text: str) -> dict[JsonPath, tuple[int, int]]:
    """For JSON that :func:`json.loads` accepts: every value's key path → (start, end)
    character offsets."""
    out: dict[JsonPath, tuple[int, int]] = {}

    def skip(i: int) -> int:
        match = _WS.match(text, i)
        return match.end() if match else i

    def value(i: int, path: JsonPath) -> int:
        i = skip(i)
        start = i
        if text[i] == "{":
            i = skip(i + 1)
            while text[i] != "}":
                key = _STRING.match(text, i)
                assert key is not None, "json_positions needs valid JSON"
                i = skip(key.end())  # at ':'
                i = skip(value(i + 1, (*path, json.loads(key.group()))))
                if text[i] == ",":
                    i = skip(i + 1)
            i += 1
        elif text[i] == "[":
            i = skip(i + 1)
            index = 0
            while text[i] != "]":
                i = skip(value(i, (*path, index)))
                index += 1
                if text[i] == ",":
                    i = skip(i + 1)
            i += 1
        else:
            match = (_STRING if text[i] == '"' else _SCALAR).match(text, i)
            assert match is not None, "json_positions needs valid JSON"
            i = match.end()
        out[path] = (start, i)
        return i

    value(0, ())
    return out


def path_text(path: JsonPath) -> str:
    """``("plan", "actions", 0)`` → ``plan.actions[0]``; the root is "the document"."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out or "the document"


@dataclass(frozen=True)
class Locator:
    """Spans of a JSON file's values, by key path (none for a document given decoded)."""

    file: str
    text: str | None = None
    positions: Mapping[JsonPath, tuple[int, int]] = field(default_factory=dict)

    @classmethod
    def of(cls, file: str, text: str | None) -> Locator:
        return cls(file, text, json_positions(text) if text is not None else {})

    def span(self, path: JsonPath) -> Span | None:
        """The value at ``path`` (or its nearest enclosing value), on its first line."""
        if self.text is None:
            return None
        while path not in self.positions and path:
            path = path[:-1]
        start, end = self.positions.get(path, (0, 1))
        line, column = offset_position(self.text, start)
        first_line_end = self.text.find("\n", start)
        if first_line_end != -1:
            end = min(end, first_line_end)
        return Span(self.file, line, column, line, column + max(end - start, 1))

    def error(self, path: JsonPath, message: str, hint: str | None = None) -> Diagnostic:
        span = self.span(path)
        where = "" if span is not None else f"{self.file}: "
        return Diagnostic(span, f"{where}{path_text(path)}: {message}", hint)


def limited(errors: Sequence[Diagnostic], file: str, why: str = "") -> HanmlError:
    """The problems of one file, in file order, the first :data:`LIMIT` of them; the last
    shown says how many more there are (and ``why`` so many, when the caller knows)."""
    ordered = sorted(errors, key=Diagnostic.sort_key)
    if len(ordered) > LIMIT:
        more = len(ordered) - LIMIT
        hint = f"… and {more} more problem{'s' if more > 1 else ''} in {file}"
        hint += f": {why}" if why else ""
        ordered = [*ordered[: LIMIT - 1], replace(ordered[LIMIT - 1], hint=hint)]
    return HanmlError(ordered)
