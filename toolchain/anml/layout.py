"""``hanml fmt`` for ANML: the file's own tokens and comments laid out again, in their order.

Unlike :mod:`.writer` (the canonical text of a model, for ``render`` and ``convert``), this
keeps what a person wrote: every declaration and statement where it was, every comment
before or after the token it followed, blank lines (at most one in a row). Only blanks
change, and :func:`format_text` proves it by reading its output again (the same tokens and
comments, in the same order, or it is a bug of ours). Layout:

* 4 spaces per ``{`` level; a statement or declaration starts a line; a line that continues
  a statement (the person broke it there) is indented one level more, plus one per
  bracket still open;
* a block is laid out one statement per line, ``{`` ending a line and ``}`` starting one,
  when it spans several lines in the source (so a person chooses); a block written on one
  line stays on it, as ``{ a; b; }``;
* one space between tokens, none inside brackets, before ``,`` ``;`` ``.`` or after a
  unary ``-``, none before ``(`` after a name (``f(x)``) or before ``[`` after ``integer``
  (``integer[0, 5]``); a line break before ``{``, ``;`` or ``,`` is removed;
* a comment after code stays on its line, as many blanks after it as in the source;
  a comment on its own line is indented as the code that follows it.

Canonical text (the writer's, the templates') is already in this layout: ``fmt`` leaves
it as it is. The result is a fixpoint: formatting it again changes nothing.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

from lark import Lark, Token

from toolchain.anml.parser import _COMMENT, GRAMMAR, _syntax_error
from toolchain.syntax import lalr, parse
from toolchain.syntax.layout import Lines, Piece, format_checked, pieces, tokens_of

INDENT = 4
_OPEN = frozenset({"LPAR", "LSQB"})
_CLOSE = frozenset({"RPAR", "RSQB"})
_NO_SPACE_BEFORE = frozenset({"RPAR", "RSQB", "COMMA", "SEMICOLON", "DOT"})
_NO_SPACE_AFTER = frozenset({"LPAR", "LSQB", "DOT"})
_JOIN = frozenset({"SEMICOLON", "COMMA", "LBRACE"})
"""Tokens that never start a line (a break before one is removed)."""
_UNARY = frozenset({"neg", "neg_infinity"})
"""The grammar's rules whose ``-`` is unary (its token becomes ``UMINUS``)."""
_RANGED = frozenset({"INTEGER", "FLOAT", "RATIONAL"})


@cache
def _parser() -> Lark:
    """The grammar's parser keeping every token (punctuation too), built once."""
    return lalr(GRAMMAR, maybe_placeholders=True, cache=True, keep_all_tokens=True)


def read_pieces(text: str, filename: str) -> list[Piece]:
    """The file's tokens and comments (a syntax error is the parser's positioned one)."""
    tree = parse(_parser(), text, filename, _syntax_error)
    for node in tree.iter_subtrees():  # the tree tells a unary '-' from a binary one
        if node.data in _UNARY and isinstance(node.children[0], Token):
            node.children[0].type = "UMINUS"
    return pieces(text, tokens_of(tree), _COMMENT)


def format_text(text: str, filename: str = "<string>") -> str:
    """The file laid out again; raises the parser's error on a file that does not read."""
    return format_checked(text, filename, read_pieces, layout)


@dataclass
class _Frame:
    """A block being laid out (the file itself is the outermost)."""

    multiline: bool
    at_start: bool = True
    """Whether the next token starts a statement."""
    brackets: int = 0
    """Brackets opened by the current statement and still open."""


def _multiline_blocks(items: Sequence[Piece]) -> set[int]:
    """The indexes of the ``{`` whose block spans several lines in the source."""
    out: set[int] = set()
    stack: list[tuple[int, bool]] = []
    for index, piece in enumerate(items):
        if stack and (piece.newlines or piece.multiline):
            stack[-1] = (stack[-1][0], True)
        if piece.kind == "LBRACE":
            stack.append((index, False))
        elif piece.kind == "RBRACE" and stack:
            opened, spans = stack.pop()
            if spans:
                out.add(opened)
                if stack:
                    stack[-1] = (stack[-1][0], True)
    return out


def layout(items: Sequence[Piece]) -> str:
    """The pieces of one file, laid out (see the module's docstring)."""
    return _Layout(items).run()


class _Layout:
    def __init__(self, items: Sequence[Piece]) -> None:
        self.items = items
        self.multiline = _multiline_blocks(items)
        self.frames = [_Frame(multiline=True)]
        self.out = Lines()
        self.previous: Piece | None = None
        self.code: Piece | None = None  # the last token

    def run(self) -> str:
        for index, piece in enumerate(self.items):
            if piece.comment:
                self.comment(piece)
            else:
                self.token(index, piece)
            self.previous = piece
        return self.out.text()

    # -- where lines start

    def indent(self, piece: Piece) -> int:
        frame, depth = self.frames[-1], len(self.frames) - 1
        if piece.kind == "RBRACE":
            return INDENT * max(depth - 1, 0)
        if frame.at_start:
            return INDENT * depth
        brackets = frame.brackets - (piece.kind in _CLOSE)
        return INDENT * (depth + 1 + max(brackets, 0))

    def new_line(self, piece: Piece) -> None:
        after_brace = self.previous is not None and self.previous.kind == "LBRACE"
        blank = piece.newlines > 1 and not after_brace and piece.kind != "RBRACE"
        self.out.start(self.indent(piece), blank)

    def breaks(self, piece: Piece) -> bool:
        """Whether ``piece`` (a token) starts a line."""
        previous, frame, kind = self.previous, self.frames[-1], piece.kind
        if previous is None:
            return True
        if previous.kind == "COMMENT" or (previous.comment and piece.newlines):
            return True
        if piece.kind in ("SEMICOLON", "COMMA"):
            return False
        if frame.multiline and self.code is not None and (frame.at_start or kind == "RBRACE"):
            return True
        if piece.kind in _JOIN:
            return False
        return piece.newlines > 0

    # -- pieces

    def comment(self, piece: Piece) -> None:
        if self.previous is not None and not piece.newlines and not self.out.empty:
            self.out.comment(piece)
            return
        self.new_line(piece)
        self.out.multiline(piece.text)

    def token(self, index: int, piece: Piece) -> None:
        if self.breaks(piece):
            self.new_line(piece)
            self.out.add(piece.text, space=False)
        else:
            self.out.add(piece.text, space=self.space(piece))
        self.advance(index, piece)

    def space(self, piece: Piece) -> bool:
        before = self.previous
        if before is None or before.comment:
            return True
        kind, prior = piece.kind, before.kind
        if kind in _NO_SPACE_BEFORE or prior in _NO_SPACE_AFTER:
            return False
        if prior == "UMINUS":
            return False
        if kind == "LPAR" and prior == "NAME":
            return False
        if kind == "LSQB" and prior in _RANGED:
            return False
        return not (prior == "LBRACE" and kind == "RBRACE")

    def advance(self, index: int, piece: Piece) -> None:
        frame, kind = self.frames[-1], piece.kind
        self.code = piece
        if kind == "SEMICOLON":
            frame.at_start, frame.brackets = True, 0
            return
        frame.at_start = False
        if kind in _OPEN:
            frame.brackets += 1
        elif kind in _CLOSE:
            frame.brackets = max(frame.brackets - 1, 0)
        elif kind == "LBRACE":
            self.frames.append(_Frame(multiline=index in self.multiline))
        elif kind == "RBRACE" and len(self.frames) > 1:
            closed = self.frames.pop()
            outer = self.frames[-1]
            # a declaration's block ends it (`action a() { ... }`, the ';' is optional)
            if closed.multiline and outer.brackets == 0 and len(self.frames) == 1:
                outer.at_start = True
