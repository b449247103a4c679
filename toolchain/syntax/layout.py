"""What the two formatters share: a file as the parser's own tokens with its comments between
them (:class:`Piece`), the output's lines (:class:`Lines`), and the proof that a layout
changed nothing but blanks (:func:`same_pieces`).

A formatter here never prints from the model: it lays out the tokens the parser read (so
the language's lexing, contextual keywords included, is the parser's) and keeps every
comment where it was, before or after the same token. Only the blanks between pieces are
chosen: line breaks, indentation and spaces. Each language's rules live beside its grammar
(``anml/layout.py``, ``hddl/layout.py``).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

from lark import Token, Tree


@dataclass(frozen=True)
class Piece:
    """A token, or a comment, with what the source had before it."""

    text: str
    kind: str
    """The token's terminal (``NAME``, ``LBRACE``...), or ``COMMENT`` / ``BLOCK_COMMENT``."""
    newlines: int
    """How many line breaks the blanks before it hold (0: on the line of what precedes)."""
    column: int
    """Its column in the source (0-based)."""
    gap: int
    """The blanks between it and what precedes it on its line (0 at the start of a line)."""

    @property
    def comment(self) -> bool:
        return self.kind in ("COMMENT", "BLOCK_COMMENT")

    @property
    def multiline(self) -> bool:
        return "\n" in self.text


def tokens_of(tree: Tree[Token]) -> list[Token]:
    """Every token of a tree parsed with ``keep_all_tokens``, in the order of the text."""
    found = list(tree.scan_values(lambda v: isinstance(v, Token)))
    return sorted(found, key=lambda t: t.start_pos or 0)


def pieces(text: str, tokens: Sequence[Token], comment: re.Pattern[str]) -> list[Piece]:
    """The file as pieces: each token, and each comment ``comment`` finds between tokens.

    Only blanks and comments lie between tokens (the parser ignores nothing else), so the
    pieces and the blanks between them are the whole text."""
    out: list[Piece] = []
    position = 0

    def gap(end: int) -> int:
        """The comments up to ``end``; returns where the blanks before ``end`` start."""
        start = position
        for match in comment.finditer(text, start, end):
            out.append(_piece(text, start, match.start(), match.group(0), "comment"))
            start = match.end()
        return start

    for token in tokens:
        begin = token.start_pos or 0
        out.append(_piece(text, gap(begin), begin, str(token), token.type))
        position = token.end_pos if token.end_pos is not None else begin + len(token)
    _blanks(text, gap(len(text)), len(text))
    return out


def _piece(text: str, before: int, start: int, body: str, kind: str) -> Piece:
    _blanks(text, before, start)
    if kind == "comment":  # no trailing blanks, on any of its lines
        kind = "BLOCK_COMMENT" if body.startswith("/*") else "COMMENT"
        body = "\n".join(line.rstrip() for line in body.split("\n"))
    line_start = text.rfind("\n", 0, start) + 1
    gap = start - max(before, line_start) if before > 0 else 0
    return Piece(body, kind, text.count("\n", before, start), start - line_start, gap)


def _blanks(text: str, start: int, end: int) -> None:
    if text[start:end].strip():  # pragma: no cover - the parser ignores only blanks
        raise ValueError(f"not blank at offset {start}: {text[start:end][:40]!r}")


def same_pieces(before: Iterable[Piece], after: Iterable[Piece]) -> bool:
    """Whether two readings hold the same tokens and comments, in the same order."""
    return [(p.kind, p.text) for p in before] == [(p.kind, p.text) for p in after]


class Lines:
    """The output, line by line: no trailing blanks, at most one blank line in a row, none at
    the start or the end, one line break at the end (nothing for an empty file)."""

    def __init__(self) -> None:
        self._lines: list[str] = []
        self._current: str | None = None

    @property
    def width(self) -> int:
        """The length of the line being written (0 before the first)."""
        return len(self._current or "")

    @property
    def empty(self) -> bool:
        return self._current is None

    def start(self, indent: int, blank: bool = False) -> None:
        """Begin a new line, after a blank line when ``blank`` (never at the start)."""
        if self._current is not None:
            self._lines.append(self._current)
            if blank:
                self._lines.append("")
        self._current = " " * indent

    def add(self, text: str, space: bool) -> None:
        """Add to the current line, after one space when ``space`` (and the line has text)."""
        if self._current is None:
            self._current = ""
        if space and self._current.strip():
            self._current += " "
        self._current += text

    def comment(self, piece: Piece) -> None:
        """A comment after code on the current line, as many blanks past the code as it had
        (at least one): comments aligned in the source stay aligned when the code before
        them moves alike (a block indented again)."""
        self.add(" " * max(piece.gap, 1) + piece.text, space=False)

    def multiline(self, text: str) -> None:
        """Text holding line breaks (a block comment): kept as it is after its first line."""
        head, *rest = text.split("\n")
        self.add(head, space=False)
        for line in rest:
            self.start(0)
            self.add(line, space=False)

    def text(self) -> str:
        lines = [*self._lines, *([self._current] if self._current is not None else [])]
        lines = [line.rstrip() for line in lines]
        while lines and not lines[-1]:
            lines.pop()
        return "".join(f"{line}\n" for line in lines)


def format_checked(
    text: str,
    filename: str,
    read: Callable[[str, str], list[Piece]],
    lay_out: Callable[[Sequence[Piece]], str],
) -> str:
    """``text`` laid out by ``lay_out``, proven by reading the output again with ``read``:
    the same tokens and comments, or a RuntimeError (a bug in a layout, never the user's)."""
    before = read(text, filename)
    out = lay_out(before)
    if not same_pieces(before, read(out, filename)):  # pragma: no cover - a bug
        raise RuntimeError(f"formatting {filename} would change its tokens or comments")
    return out
