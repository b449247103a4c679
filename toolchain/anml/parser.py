"""The ANML-with-hierarchy reader: text to chronicles, with positioned syntax diagnostics.

The grammar is ``anml.lark``; :mod:`.builder` shapes its trees (declarations and
statements, :mod:`.expressions` the rest) and :mod:`.pieces` sorts them into a model.
"""

from __future__ import annotations

import heapq
import re
from collections.abc import Sequence
from dataclasses import replace
from functools import cache
from pathlib import Path
from typing import Any, cast

from lark import Lark, Token
from lark.exceptions import VisitError
from lark.tree import Tree

from toolchain.anml.builder import Builder
from toolchain.anml.facts import split_facts
from toolchain.anml.fape import lower, with_domain
from toolchain.anml.pieces import Objects, assemble
from toolchain.anml.spellings import read_pragmas
from toolchain.chronicles.model import Chronicle, Model, TaskDecl
from toolchain.diagnostics import Diagnostic, HanmlError, Span, offset_position, read_source
from toolchain.syntax import (
    Unexpected,
    blank,
    describe,
    indentation,
    lalr,
    open_at,
    parse,
    point,
    span_of,
    starts_line,
    unclosed,
)

GRAMMAR = Path(__file__).with_name("anml.lark")


@cache
def _parser() -> Lark:
    """The LALR parser, built once per process."""
    # cache: the parse tables, pickled in the temp dir (keyed by grammar and options)
    return lalr(GRAMMAR, maybe_placeholders=True, cache=True)


# -------------------------------------------------------------- syntax errors

_TERMINAL_WORDS = {
    "NAME": "a name",
    "SIGNED_INT_NUM": "a number",
    "DECIMAL_NUM": "a number",
    "SIGNED_NUMBER": "a number",
    "ASSIGN": "':='",
    "$END": "the end of the file",
}
_COMMENT = re.compile(r"//[^\n]*|/\*(?:.|\n)*?\*/")


def _expected(terminals: frozenset[str]) -> str:
    return describe(_parser(), terminals, _TERMINAL_WORDS)


def _skip_comments(text: str) -> str:
    """The text with comments blanked out (same length, so offsets stay valid)."""
    return blank(text, _COMMENT)


def _syntax_error(error: Unexpected, text: str, filename: str) -> Diagnostic:
    expected = error.expected
    if error.found is None:
        char = text[error.offset] if error.offset < len(text) else ""
        span = point(filename, error.line, error.column)
        if char == "=":
            return Diagnostic(
                span, "unexpected '='", "write '==' to compare, or ':=' to assign a value"
            )
        return Diagnostic(span, f"unexpected character {char!r}")
    clean = _skip_comments(text)
    if error.at_end and "RBRACE" in expected:
        opened = unclosed(clean, "{", "}")
        if opened is not None:
            line, column = offset_position(text, opened)
            return Diagnostic(
                point(filename, line, column),
                "'{' is never closed",
                "add '};' where the block ends",
            )
    if error.at_end:
        span = point(filename, *offset_position(text, len(clean.rstrip())))
        if "SEMICOLON" in expected:
            return Diagnostic(span, "expected ';' at the end of the file", "add ';'")
        return Diagnostic(span, f"unexpected end of file; expected {_expected(expected)}")
    token = error.found
    found = str(token)
    span = point(filename, error.line, error.column, len(found))
    if token.type == "SINGLE_EQ":  # FAPE's `a = b` is read only as a whole statement
        return Diagnostic(
            point(filename, error.line, error.column),
            "unexpected '='",
            "write '==' to compare, or ':=' to assign a value",
        )
    still_open = _still_open(clean, error.offset)
    if still_open is not None:
        brace, declaration = still_open
        line, column = offset_position(text, brace)
        at_line, at_column = offset_position(text, declaration.start())
        return Diagnostic(
            point(filename, line, column),
            f"this '{{' is never closed: the '{declaration.group(1)}' at "
            f"{filename}:{at_line}:{at_column} is still inside it",
            f"close the block with '}};' before line {at_line}",
        )
    if "SEMICOLON" in expected and token.start_pos is not None:
        before = clean[: token.start_pos].rstrip()
        if before and before.count("\n") + 1 < error.line:
            return Diagnostic(
                point(filename, *offset_position(text, len(before))),
                f"expected ';' after this, found {found!r} on the next line",
                "end every statement and declaration with ';'",
            )
    hint = None
    if token.type in {"EQ"} and expected & {"ASSIGN", "INCREASE"}:
        hint = "an effect assigns with ':='; '==' compares"
    if "SEMICOLON" in expected and token.type == "RBRACE":
        hint = "the statement before '}' needs a ';'"
    return Diagnostic(span, f"unexpected {found!r}; expected {_expected(expected)}", hint)


_DECLARATION = re.compile(r"(type|fluent|constant|instance|task|action|method)\b")


def _still_open(clean: str, offset: int) -> tuple[int, re.Match[str]] | None:
    """The ``{`` a syntax error at ``offset`` shows to be unclosed, as rustc finds it: the
    statement the error is in starts a line with a declaration (``action``, ``type``...),
    indented no deeper than the line that opened the innermost ``{`` still open there —
    where that block should have ended."""
    opened = open_at(clean, "{", "}", offset)
    if not opened:
        return None
    start = max(clean.rfind(c, opened[-1], offset) for c in ";{}") + 1
    start += len(clean[start:offset]) - len(clean[start:offset].lstrip())
    declaration = _DECLARATION.match(clean, start)
    if (
        declaration is not None
        and starts_line(clean, start)
        and indentation(clean, start) <= indentation(clean, opened[-1])
    ):
        return opened[-1], declaration
    return None


# ----------------------------------------------------------------- entry points


def parse_items(text: str, filename: str) -> tuple[list[Any], list[Diagnostic]]:
    """The items of one file (declarations and statements, not yet assembled) and the
    problems found while shaping them. A syntax error raises at once."""
    rest, facts = split_facts(text, _skip_comments(text), filename)

    def explain(error: Unexpected, _rest: str, name: str) -> Diagnostic:
        return _syntax_error(error, text, name)  # offsets in `rest` are offsets in `text`

    tree = parse(_parser(), rest, filename, explain)
    builder = Builder(filename)
    try:
        parsed = [
            (child.meta.start_pos if not child.meta.empty else 0, builder.transform(child))
            for child in cast(list[Tree[Token]], tree.children)
        ]
    except VisitError as error:  # pragma: no cover - a bug in the builder
        raise error.orig_exc from None
    # the simple facts read beside lark go back in their place (both lists are in order)
    items: list[Any] = [item for _, item in heapq.merge(parsed, facts, key=lambda p: p[0])]
    # a file that declares chronicles or tasks is a domain: its instances are the domain's
    if any(isinstance(i, Chronicle | TaskDecl) for i in items):
        items = [replace(i, in_domain=True) if isinstance(i, Objects) else i for i in items]
    return items, builder.diagnostics


_FAPE_RULES = {
    "motivated": "motivated",
    "decomposition": ":decomposition",
    "contains": "contains",
    "fields": "with",
    "transition": ":->",
    "dot": "x.f",
    "single_eq": "=",
    "predicate_decl": "predicate",
    "function_decl": "function",
}


def fape_construct(text: str, filename: str) -> tuple[str, Span] | None:
    """The first construct of FAPE's dialect in a file (what it is, where), if any."""
    tree = parse(_parser(), text, filename, _syntax_error)
    for node in tree.iter_subtrees_topdown():
        what = _FAPE_RULES.get(str(node.data))
        span = span_of(filename, node.meta) if what else None
        if what and span is not None:
            return what, span
    return None


def parse_text(text: str, filename: str = "<string>") -> Model:
    """Parse one file holding a domain, a problem, or both."""
    items, diagnostics = parse_items(text, filename)
    return _build([items], diagnostics, filename, read_pragmas(text))


def parse_sources(sources: Sequence[tuple[str, str]]) -> Model:
    """Read (name, text) pairs together, in order, as if they were files."""
    all_items: list[list[Any]] = []
    diagnostics: list[Diagnostic] = []
    spellings: dict[str, dict[str, str]] = {}
    for name, text in sources:
        try:
            items, found = parse_items(text, name)
        except HanmlError as error:
            diagnostics.extend(error.diagnostics)
            continue
        all_items.append(items)
        diagnostics.extend(found)
        for kind, table in read_pragmas(text).items():
            spellings.setdefault(kind, {}).update(table)
    return _build(all_items, diagnostics, sources[0][0] if sources else "<none>", spellings)


def parse_files(paths: Sequence[str | Path]) -> Model:
    """Read several files together, in order (a domain, then a problem)."""
    sources: list[tuple[str, str]] = []
    unreadable: list[Diagnostic] = []
    for path in with_domain([Path(p) for p in paths]):
        try:
            sources.append((str(path), read_source(path)))
        except HanmlError as error:
            unreadable.extend(error.diagnostics)
    if unreadable:
        raise HanmlError(unreadable)
    return parse_sources(sources)


def _build(
    item_lists: Sequence[list[Any]],
    found: list[Diagnostic],
    filename: str,
    spellings: dict[str, dict[str, str]],
) -> Model:
    builder = Builder(filename)
    builder.diagnostics.extend(found)
    parts = assemble((item for items in item_lists for item in items), builder._error)
    model = lower(*parts, builder._error)
    if builder.diagnostics:
        raise HanmlError(builder.diagnostics)
    return replace(model, spellings=spellings) if spellings else model
