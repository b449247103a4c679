"""Shared by the lark front ends: a language package, so that neither imports the other.

Lark is imported only in language packages (``anml/``, ``hddl/``, this one). The two
front ends each say what their grammar's errors mean (hints, words for
terminals); the mechanics are here once: a node's :class:`Span`, the blanking of comments
(so that offsets stay valid), the last opener left unclosed, lark's error as plain data
(:class:`Unexpected`), a terminal in a person's words, and parsing with the error turned
into a positioned :class:`~toolchain.diagnostics.HanmlError`.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken
from lark.lexer import PatternStr
from lark.tree import Meta

from toolchain.chronicles.model import Span
from toolchain.diagnostics import Diagnostic, HanmlError, expected_words

__all__ = [
    "Unexpected",
    "blank",
    "describe",
    "indentation",
    "lalr",
    "open_at",
    "parse",
    "point",
    "span_of",
    "starts_line",
    "unclosed",
]


def lalr(grammar: Path, **options: Any) -> Lark:
    """An LALR parser for ``grammar`` that keeps positions (build it once per process)."""
    return Lark(
        grammar.read_text(encoding="utf-8"), parser="lalr", propagate_positions=True, **options
    )


# ------------------------------------------------------------------------ positions


def span_of(file: str, node: Token | Tree[Token] | Meta) -> Span | None:
    """Where a token, a tree or a tree's ``meta`` lies in ``file`` (None: nowhere)."""
    if isinstance(node, Token):
        if node.line is None:
            return None
        column = node.column or 1
        return Span(file, node.line, column, node.end_line or node.line, node.end_column or column)
    meta = node.meta if isinstance(node, Tree) else node
    if getattr(meta, "empty", True):
        return None
    return Span(file, meta.line, meta.column, meta.end_line, meta.end_column)


def point(file: str, line: int, column: int, width: int = 1) -> Span:
    """``width`` characters on one line: where a caret goes."""
    return Span(file, line, column, line, column + max(width, 1))


def blank(text: str, comment: re.Pattern[str]) -> str:
    """``text`` with every match of ``comment`` made spaces (newlines kept): same length,
    so offsets into it are offsets into ``text``."""
    return comment.sub(lambda m: re.sub(r"[^\n]", " ", m.group(0)), text)


def open_at(clean: str, opener: str, closer: str, end: int | None = None) -> list[int]:
    """The offsets of every ``opener`` still open at offset ``end`` (the end of the text
    by default), outermost first (``clean``: comments blanked)."""
    depth: list[int] = []
    for offset, char in enumerate(clean[:end]):
        if char == opener:
            depth.append(offset)
        elif char == closer and depth:
            depth.pop()
    return depth


def unclosed(clean: str, opener: str, closer: str) -> int | None:
    """The offset of the last ``opener`` that no ``closer`` closes (``clean``: comments
    blanked), or None."""
    depth = open_at(clean, opener, closer)
    return depth[-1] if depth else None


def indentation(text: str, offset: int) -> int:
    """How many blanks start the line holding ``offset``."""
    start = text.rfind("\n", 0, offset) + 1
    line = text[start:]
    return len(line) - len(line.lstrip(" \t"))


def starts_line(text: str, offset: int) -> bool:
    """Whether only blanks come before ``offset`` on its line."""
    start = text.rfind("\n", 0, offset) + 1
    return not text[start:offset].strip()


# ----------------------------------------------------------------------- lark errors


@dataclass(frozen=True)
class Unexpected:
    """A lark syntax error as plain data: where, what was found, what would do."""

    line: int
    column: int
    offset: int
    """Where the unexpected text starts (a character offset)."""
    found: Token | None
    """The token found; None for an unexpected character."""
    expected: frozenset[str]
    """The terminals that would do (for an unexpected character: the allowed ones)."""

    @property
    def at_end(self) -> bool:
        return self.found is not None and self.found.type == "$END"

    @classmethod
    def of(cls, error: UnexpectedInput) -> Unexpected:
        line = getattr(error, "line", None) or 1
        column = getattr(error, "column", None) or 1
        if isinstance(error, UnexpectedCharacters):
            return cls(line, column, error.pos_in_stream or 0, None, frozenset(error.allowed or ()))
        assert isinstance(error, UnexpectedToken | UnexpectedEOF)
        token = error.token
        if isinstance(error, UnexpectedEOF):
            token = Token("$END", "", token.start_pos, token.line, token.column)
        expected = frozenset(error.expected) if isinstance(error, UnexpectedToken) else frozenset()
        return cls(line, column, token.start_pos or 0, token, expected)


def describe(parser: Lark, terminals: Iterable[str], words: Mapping[str, str]) -> str:
    """Terminals as a person would name them (``';', a name`` rather than ``SEMICOLON,
    NAME``): ``words`` first, then a terminal's literal text, then its name."""
    literal = {
        t.name: f"'{t.pattern.value}'"
        for t in parser.terminals
        if isinstance(t.pattern, PatternStr)
    }
    return expected_words(words.get(t) or literal.get(t) or t.lower() for t in terminals)


def parse(
    parser: Lark,
    text: str,
    filename: str,
    explain: Callable[[Unexpected, str, str], Diagnostic],
) -> Tree[Token]:
    """``text`` parsed, or a HanmlError with ``explain``'s diagnostic of the syntax error."""
    try:
        return parser.parse(text)
    except UnexpectedInput as error:
        raise HanmlError([explain(Unexpected.of(error), text, filename)]) from None
