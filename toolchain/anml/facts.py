"""Simple facts read without lark: ``path(UAV, L1, L8) := true;``, one a line, at top level.

A problem file is mostly such facts (thousands, rendered from a mission), and lark's LALR
parser, written in Python, reads about 5k of them a second. :func:`split_facts` finds the
lines that hold exactly one fact, ``NAME(NAME, ...) := VALUE;`` with a name, an integer,
a decimal, ``true`` or ``false`` as the value, and builds for each the very items the
grammar and :class:`~toolchain.anml.builder.Builder` would (same objects, same spans). It
hands back the text with those lines blanked (same length: every other offset, line and
column stays where it was) for lark to read the rest.

A line is taken only when nothing else can claim it: outside any ``{`` (comments blanked
first), after a finished statement (the text before it ends with ``;``, or is empty), and
with nothing but blanks or a comment after its ``;``. Anything else (a negative number, a
fact split over lines, two facts on a line…) goes to lark as before; a syntax error anywhere is
lark's, at the same position.
"""

from __future__ import annotations

import re
from fractions import Fraction

from toolchain.anml.pieces import EffectRaw, Untimed
from toolchain.chronicles import model as m

__all__ = ["split_facts"]

_NAME = r"[A-Za-z_][A-Za-z0-9_]*"
_FACT = re.compile(
    rf"[ \t]*({_NAME})[ \t]*\(([ \t]*{_NAME}[ \t]*(?:,[ \t]*{_NAME}[ \t]*)*)\)"
    rf"[ \t]*:=[ \t]*({_NAME}|[0-9]+\.[0-9]+|[0-9]+)[ \t]*;[ \t]*"
)
_ARG = re.compile(_NAME)
_KEYWORDS = frozenset(
    # words the grammar reads as keywords where a fact's name, argument or value stands
    {"type", "fluent", "constant", "instance", "task", "action", "method", "when", "goal"}
    | {"timepoint", "variable", "not", "forall", "exists", "true", "false", "infinity"}
    | {"and", "or", "xor", "implies", "all"}
)
_VALUE_WORDS = frozenset({"true", "false"})


def split_facts(text: str, clean: str, filename: str) -> tuple[str, list[tuple[int, object]]]:
    """The text for lark (the simple facts blanked) and the facts' items, each with its
    offset in the text. ``clean``: ``text`` with its comments blanked (same length)."""
    items: list[tuple[int, object]] = []
    keep: list[str] = []
    depth = 0
    finished = True  # the text before the line ends a statement (or is empty)
    offset = 0
    taken = 0
    for line_number, line in enumerate(clean.splitlines(keepends=True), start=1):
        body = line.rstrip("\r\n")
        fact = _FACT.fullmatch(body) if depth == 0 and finished and "(" in body else None
        if fact is not None and _plain(fact):
            items.append((offset, _item(fact, filename, line_number)))
            keep.append(text[taken:offset])
            keep.append(re.sub(r"[^\r\n]", " ", text[offset : offset + len(line)]))
            taken = offset + len(line)
        else:
            depth += line.count("{") - line.count("}")
            stripped = body.rstrip()
            if stripped:
                finished = stripped.endswith(";")
        offset += len(line)
    if not items:
        return text, []
    keep.append(text[taken:])
    return "".join(keep), items


def _plain(fact: re.Match[str]) -> bool:
    """No keyword where lark's contextual lexer would read one (``true`` may be a value)."""
    names = [fact.group(1), *_ARG.findall(fact.group(2))]
    value = fact.group(3)
    return not _KEYWORDS.intersection(names) and (value in _VALUE_WORDS or value not in _KEYWORDS)


def _item(fact: re.Match[str], filename: str, line: int) -> list[Untimed]:
    """The builder's items for one fact line (``untimed`` of an ``effect``)."""

    def span(start: int, end: int) -> m.Span:
        return m.Span(filename, line, start + 1, line, end + 1)

    args = tuple(
        m.Ref(a.group(0), (), span(fact.start(2) + a.start(), fact.start(2) + a.end()))
        for a in _ARG.finditer(fact.group(2))
    )
    target = m.Ref(fact.group(1), args, span(fact.start(1), fact.end(2) + 1))
    text = fact.group(3)
    where = span(fact.start(3), fact.end(3))
    value: m.Expr
    if text in _VALUE_WORDS:
        value = m.Lit(text == "true", where)
    elif text[0].isdigit():
        value = m.Lit(Fraction(text) if "." in text else int(text), where)
    else:
        value = m.Ref(text, (), where)
    whole = span(fact.start(1), fact.end(3))
    return [Untimed(EffectRaw(target, ":=", value, (), whole), whole)]
