"""``hanml fmt`` for HDDL: the file's own tokens and comments indented again, in their order.

Unlike :mod:`.writer` (the canonical text of a model, for ``convert``), this keeps what a
person wrote: every section, action, method and fact where it was, every ``;`` comment
before or after the token it followed, the line breaks, blank lines (at most one in a
row). Only blanks change, and :func:`format_text` proves it by reading its output again
(the same tokens and comments, in the same order, or it is a bug of ours). Layout:

* a line is indented 2 spaces per ``(`` still open where it starts (a line that starts
  with ``)`` after that ``)`` closes), tabs included;
* one space between tokens, none after ``(`` or before ``)``;
* a comment after code stays on its line, as many blanks after it as in the source; a
  comment on its own line is indented as the code that follows it;
* no trailing blanks, at most one blank line in a row, none at the start or the end, one
  final line break.

The result is a fixpoint: formatting it again changes nothing.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache

from lark import Lark

from toolchain.hddl.parser import _COMMENT, GRAMMAR, _syntax_error
from toolchain.syntax import lalr, parse
from toolchain.syntax.layout import Lines, Piece, format_checked, pieces, tokens_of

INDENT = 2


@cache
def _parser() -> Lark:
    """The grammar's parser keeping every token (the parentheses too), built once."""
    return lalr(GRAMMAR, cache=True, keep_all_tokens=True)


def read_pieces(text: str, filename: str) -> list[Piece]:
    """The file's tokens and comments (a syntax error is the parser's positioned one)."""
    tree = parse(_parser(), text, filename, _syntax_error)
    return pieces(text, tokens_of(tree), _COMMENT)


def format_text(text: str, filename: str = "<string>") -> str:
    """The file laid out again; raises the parser's error on a file that does not read."""
    return format_checked(text, filename, read_pieces, layout)


def layout(items: Sequence[Piece]) -> str:
    """The pieces of one file, laid out (see the module's docstring)."""
    out = Lines()
    depth = 0
    previous: Piece | None = None
    for piece in items:
        closing = piece.kind == "RPAR"
        if piece.comment and previous is not None and not piece.newlines:
            out.comment(piece)
        elif previous is None or piece.newlines or previous.comment:
            out.start(INDENT * max(depth - closing, 0), blank=piece.newlines > 1)
            out.multiline(piece.text)
        else:
            out.add("", space=previous.kind != "LPAR" and not closing)
            out.multiline(piece.text)  # one line, but for a token like 'at<newline>start'
        if not piece.comment:
            depth = max(depth + (piece.kind == "LPAR") - closing, 0)
        previous = piece
    return out.text()
