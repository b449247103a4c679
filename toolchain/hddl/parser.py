"""The HDDL reader: HDDL 1 and HDDL 2.1 text to chronicles, with positioned diagnostics.

The mapping to the chronicle model (``docs/hddl.md`` says it at length):

* predicates are boolean fluents with default ``false`` (closed world); ``:functions``
  are numeric fluents (``float``), or object fluents when declared ``- type``;
* ``:action``: preconditions at ``[start]``, effects at ``[end]``, no duration constraint;
  ``:durative-action``: ``:duration`` is one constraint on ``duration``, ``at start`` /
  ``at end`` are the points ``[start]`` / ``[end]``, ``over all`` the open ``(start, end)``;
* ``:method``: the task is ``task``, preconditions at ``[start]``, subtasks keep their
  labels (``task0``, ``task1``... by position when there are none), ``(< a b)`` is
  ``end(a) < start(b)``, ``:ordered-subtasks`` the chain of consecutive orderings,
  ``:constraints`` untimed constraints; ``:durative-method`` adds ``:duration`` and
  timed ``:condition``; constraints are always ordered: duration, orderings, the rest;
* problem: ``:init`` facts are ``[start]`` effects of the initial chronicle (timed
  initial literals ``(at 10 ...)`` at ``[10]``), ``:goal`` conditions at ``[end]``,
  ``:htn`` its subtasks, orderings, constraints and (``:parameters``) variables.

Names are case-insensitive, as in PDDL: one symbol keeps the first spelling seen.
A model name is the HDDL name with ``-`` made ``_`` and ``?`` dropped for variables;
:func:`model_names` renames what would clash in the model (``shot`` the predicate
beside ``shot`` the type becomes ``shot_fluent``), and :func:`local_names` does the same
for variables and labels (:mod:`.names` holds that policy, for the writer too).

This module owns the grammar (``hddl.lark``), its syntax errors in a person's words,
and the entry points; :mod:`.reader` reads the definitions, :mod:`.formulas` the
formulas, and :mod:`.symbols` gives every name its model name.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import replace
from functools import cache
from pathlib import Path

from lark import Lark, Token, Tree

from toolchain.chronicles.model import Model
from toolchain.diagnostics import Diagnostic, HanmlError, offset_position, read_source
from toolchain.hddl.names import local_names, model_names
from toolchain.hddl.reader import Reader
from toolchain.syntax import Unexpected, blank, describe, lalr, parse, point, unclosed

__all__ = ["local_names", "model_names", "parse_files", "parse_text"]

GRAMMAR = Path(__file__).with_name("hddl.lark")


@cache
def _parser() -> Lark:
    """The LALR parser, built once per process."""
    return lalr(GRAMMAR)


# ----------------------------------------------------------------- syntax errors

_TERMINAL_WORDS = {
    "NAME": "a name",
    "VARIABLE": "a variable",
    "NUMBER": "a number",
    "KEYWORD": "a keyword",
    "TIMING": "'at start', 'at end' or 'over all'",
    "AT_TIME": "'at'",
    "ANY": "a value",
    "ARITH": "'+', '*' or '/'",
    "$END": "the end of the file",
}
_COMMENT = re.compile(r";[^\n]*")
_TIMING_HINT = "say when it holds: (at start ...), (at end ...) or (over all ...)"


def _expected(terminals: frozenset[str]) -> str:
    return describe(_parser(), terminals, _TERMINAL_WORDS)


def _word_at(text: str, offset: int) -> str:
    end = offset
    while end < len(text) and not text[end].isspace() and text[end] not in "();":
        end += 1
    return text[offset:end] or text[offset : offset + 1]


def _syntax_error(error: Unexpected, text: str, filename: str) -> Diagnostic:
    expected = error.expected
    if error.found is None:
        word = _word_at(text, error.offset)
        span = point(filename, error.line, error.column, len(word))
        hint = _TIMING_HINT if "TIMING" in expected else None
        return Diagnostic(span, f"unexpected {word!r}; expected {_expected(expected)}", hint)
    clean = blank(text, _COMMENT)
    if error.at_end:
        opened = unclosed(clean, "(", ")")
        if opened is not None:
            span = point(filename, *offset_position(text, opened))
            return Diagnostic(span, "'(' is never closed", "add ')' where this list ends")
        span = point(filename, *offset_position(text, max(len(clean.rstrip()) - 1, 0)))
        return Diagnostic(span, f"unexpected end of file; expected {_expected(expected)}")
    token = error.found
    found = str(token)
    span = point(filename, error.line, error.column, len(found))
    hint = None
    if token.type == "RPAR" and "RPAR" not in expected and token.start_pos is not None:
        closed = _closing_point(clean, token.start_pos)
        if closed is not None:
            (ol, oc), (cl, cc) = closed
            return Diagnostic(
                span,
                "unexpected ')': nothing is open here",
                f"the '(' at {ol}:{oc} is already closed at {cl}:{cc}: look for an extra ')' there",
            )
    if "TIMING" in expected:
        hint = _TIMING_HINT
    elif token.type == "LPAR" and "MINUS" in expected:
        hint = "a type follows '-' as a name: '?x - location' (or '- (either a b)')"
    elif token.type == "RPAR" and expected == {"LPAR", "NAME"}:
        hint = "a type name follows '-': '?x - location'"
    elif token.type == "NAME" and "VARIABLE" in expected and "NAME" not in expected:
        hint = f"variables start with '?': '?{found}'"
    return Diagnostic(span, f"unexpected {found!r}; expected {_expected(expected)}", hint)


def _closing_point(clean: str, offset: int) -> tuple[tuple[int, int], tuple[int, int]] | None:
    """For a ')' at ``offset`` that closes nothing: where the last top-level list opened
    and where it was closed."""
    depth, opened, closed = 0, 0, 0
    for index, char in enumerate(clean[:offset]):
        if char == "(":
            if depth == 0:
                opened = index
            depth += 1
        elif char == ")":
            depth -= 1
            if depth == 0:
                closed = index
    if depth != 0:
        return None
    return offset_position(clean, opened), offset_position(clean, closed)


# ------------------------------------------------------------------ entry points


def _tree(text: str, filename: str) -> Tree[Token]:
    return parse(_parser(), text, filename, _syntax_error)


def parse_text(text: str, filename: str = "<string>") -> Model:
    """Parse one HDDL file: a domain, a problem, or both (several ``define``\\ s)."""
    reader = Reader()
    reader.read(_tree(text, filename), filename)
    return _finish(reader)


def parse_files(paths: Sequence[str | Path]) -> Model:
    """Read several HDDL files together, in order (a domain, then a problem)."""
    reader = Reader()
    for path in paths:
        try:
            tree = _tree(read_source(path), str(path))
        except HanmlError as error:
            reader.s.diagnostics.extend(error.diagnostics)
            continue
        reader.read(tree, str(path))
    return _finish(reader)


def _finish(reader: Reader) -> Model:
    """The model read; every error at once, or the warnings printed (:func:`warn`)."""
    model = reader.model()
    if reader.s.diagnostics:
        raise HanmlError(reader.s.diagnostics)
    if reader.s.warnings:
        model = replace(model, warnings=tuple(sorted(reader.s.warnings, key=Diagnostic.sort_key)))
    return model
