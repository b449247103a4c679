"""The ANML-with-hierarchy reader: text to chronicles, with positioned syntax diagnostics.

The grammar is ``anml.lark``; :mod:`.builder` shapes its trees (declarations and
statements, :mod:`.expressions` the rest) and :mod:`.pieces` sorts them into a model.
"""

from __future__ import annotations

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
from toolchain.anml.pieces import Objects, assemble
from toolchain.chronicles.model import Chronicle, Model, TaskDecl
from toolchain.diagnostics import Diagnostic, HanmlError, offset_position, read_source
from toolchain.syntax import Unexpected, blank, describe, lalr, parse, point, unclosed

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


# ----------------------------------------------------------------- entry points


def parse_items(text: str, filename: str) -> tuple[list[Any], list[Diagnostic]]:
    """The items of one file (declarations and statements, not yet assembled) and the
    problems found while shaping them. A syntax error raises at once."""
    tree = parse(_parser(), text, filename, _syntax_error)
    builder = Builder(filename)
    try:
        items: list[Any] = [builder.transform(cast(Tree[Token], child)) for child in tree.children]
    except VisitError as error:  # pragma: no cover - a bug in the builder
        raise error.orig_exc from None
    # a file that declares chronicles or tasks is a domain: its instances are the domain's
    if any(isinstance(i, Chronicle | TaskDecl) for i in items):
        items = [replace(i, in_domain=True) if isinstance(i, Objects) else i for i in items]
    return items, builder.diagnostics


def parse_text(text: str, filename: str = "<string>") -> Model:
    """Parse one file holding a domain, a problem, or both."""
    items, diagnostics = parse_items(text, filename)
    return _build([items], diagnostics, filename)


def parse_sources(sources: Sequence[tuple[str, str]]) -> Model:
    """Read (name, text) pairs together, in order, as if they were files."""
    all_items: list[list[Any]] = []
    diagnostics: list[Diagnostic] = []
    for name, text in sources:
        try:
            items, found = parse_items(text, name)
        except HanmlError as error:
            diagnostics.extend(error.diagnostics)
            continue
        all_items.append(items)
        diagnostics.extend(found)
    return _build(all_items, diagnostics, sources[0][0] if sources else "<none>")


def parse_files(paths: Sequence[str | Path]) -> Model:
    """Read several files together, in order (a domain, then a problem)."""
    sources: list[tuple[str, str]] = []
    unreadable: list[Diagnostic] = []
    for path in paths:
        try:
            sources.append((str(path), read_source(path)))
        except HanmlError as error:
            unreadable.extend(error.diagnostics)
    if unreadable:
        raise HanmlError(unreadable)
    return parse_sources(sources)


def _build(item_lists: Sequence[list[Any]], found: list[Diagnostic], filename: str) -> Model:
    builder = Builder(filename)
    builder.diagnostics.extend(found)
    model = assemble((item for items in item_lists for item in items), builder._error)
    if builder.diagnostics:
        raise HanmlError(builder.diagnostics)
    return model
