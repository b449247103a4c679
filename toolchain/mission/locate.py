"""Source positions of TOML key paths, for error messages (tomllib gives none for valid text).

A lenient scanner over text that tomllib has already accepted: it records the 1-based line and
column where each value starts, keyed by its path (``("edges", 3, "between", 1)``). Tables
from a ``[header]`` and elements of ``[[arrays]]`` are placed on their header. Best effort:
on anything unexpected it stops and returns what it found so far.
"""

from __future__ import annotations

import bisect
import contextlib
import json
import re
import tomllib

KeyPath = tuple[str | int, ...]

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_SCALAR = re.compile(r"[^,\]}\n#]*")
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def format_path(path: KeyPath) -> str:
    """``("edges", 3, "between", 1)`` → ``edges[3].between[1]``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            key = part if _IDENTIFIER.match(part) else json.dumps(part)
            out += f".{key}" if out else key
    return out


def locate(text: str) -> dict[KeyPath, tuple[int, int]]:
    """The (line, column) of every value, table and array element of a valid TOML text."""
    scanner = _Scanner(text)
    with contextlib.suppress(IndexError, ValueError, AttributeError, tomllib.TOMLDecodeError):
        scanner.document()
    return scanner.found


class _Scanner:
    def __init__(self, text: str) -> None:
        self.text = text
        self.i = 0
        self.found: dict[KeyPath, tuple[int, int]] = {}
        self.line_starts = [0] + [m.end() for m in re.finditer("\n", text)]
        self.array_tables: dict[KeyPath, int] = {}  # [[path]]: elements seen so far

    def where(self) -> tuple[int, int]:
        line = bisect.bisect_right(self.line_starts, self.i)
        return line, self.i - self.line_starts[line - 1] + 1

    def peek(self) -> str:
        return self.text[self.i]  # IndexError at the end stops the scan

    def blank(self, newlines: bool = True) -> None:
        while self.i < len(self.text):
            c = self.text[self.i]
            if c == "#":
                end = self.text.find("\n", self.i)
                self.i = len(self.text) if end < 0 else end
            elif c in " \t\r" or (newlines and c == "\n"):
                self.i += 1
            else:
                return

    def document(self) -> None:
        table: KeyPath = ()
        while True:
            self.blank()
            if self.i >= len(self.text):
                return
            if self.peek() == "[":
                start, many = self.where(), self.text.startswith("[[", self.i)
                self.i += 2 if many else 1
                keys = self.keys()
                self.i += 2 if many else 1
                table = self.header(keys, many, start)
            else:
                self.key_value(table)

    def header(self, keys: KeyPath, many: bool, start: tuple[int, int]) -> KeyPath:
        path: KeyPath = ()
        for key in keys[:-1]:
            path += (key,)
            if path in self.array_tables:
                path += (self.array_tables[path] - 1,)
        path += keys[-1:]
        if many:
            count = self.array_tables.get(path, 0)
            self.array_tables[path] = count + 1
            self.found.setdefault(path, start)
            path += (count,)
        self.found.setdefault(path, start)
        return path

    def keys(self) -> KeyPath:
        keys: list[str] = []
        while True:
            self.blank(newlines=False)
            if self.peek() in "\"'":
                start = self.i
                self.string()
                keys.append(tomllib.loads("k = " + self.text[start : self.i])["k"])
            else:
                match = _BARE_KEY.match(self.text, self.i)
                if match is None:
                    raise ValueError("not a key")
                keys.append(match.group())
                self.i = match.end()
            self.blank(newlines=False)
            if self.peek() != ".":
                return tuple(keys)
            self.i += 1

    def key_value(self, table: KeyPath) -> None:
        path = table + self.keys()
        self.blank(newlines=False)
        self.i += 1  # '='
        self.blank(newlines=False)
        for k in range(len(table) + 1, len(path)):  # dotted keys make tables
            self.found.setdefault(path[:k], self.where())
        self.value(path)

    def value(self, path: KeyPath) -> None:
        self.found[path] = self.where()
        c = self.peek()
        if c in "\"'":
            self.string()
        elif c in "[{":
            self.i += 1
            index = 0
            while True:
                self.blank()
                if self.peek() in "]}":
                    self.i += 1
                    return
                if c == "[":
                    self.value((*path, index))
                    index += 1
                else:
                    self.key_value(path)
                self.blank()
                if self.peek() == ",":
                    self.i += 1
        else:
            match = _SCALAR.match(self.text, self.i)
            if match is None or match.end() == self.i:
                raise ValueError("not a value")
            self.i = match.end()

    def string(self) -> None:
        quote = self.peek()
        delim = quote * 3 if self.text.startswith(quote * 3, self.i) else quote
        self.i += len(delim)
        while not self.text.startswith(delim, self.i):
            if self.i >= len(self.text):
                raise ValueError("unterminated string")
            self.i += 2 if quote == '"' and self.text[self.i] == "\\" else 1
        self.i += len(delim)
        while len(delim) == 3 and self.text.startswith(quote, self.i):  # """a"""" ends in a quote
            self.i += 1
