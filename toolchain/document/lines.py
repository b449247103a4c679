"""Plan lines: the IPC / unified-planning temporal format, ``START: name(args) [DURATION]``
(or ``START: (name a b) [DURATION]``), one action per line, read with positioned errors."""

from __future__ import annotations

import re
from fractions import Fraction
from pathlib import Path

from toolchain.diagnostics import Diagnostic, HanmlError, Span, fail
from toolchain.document.positions import Locator
from toolchain.document.read import TEXT_HINT, PlanDocument, read_file, read_json
from toolchain.plan import Plan, TimedAction

_LINE = re.compile(
    r"^\s*(?P<start>[-+0-9./eE]+)\s*:\s*(?P<call>\(.*?\)|[^\[]+?)\s*"
    r"(?:\[\s*(?P<duration>[-+0-9./eE]+)\s*\])?\s*(?:;.*)?$"
)
_CALL = re.compile(r"^(?P<name>[A-Za-z_][\w\-]*)\s*\((?P<args>.*)\)$")


def _text_number(value: str) -> Fraction | None:
    try:
        return Fraction(value)
    except (ValueError, ZeroDivisionError):
        return None


def read_text(text: str, file: str = "<plan>") -> PlanDocument:
    """Plan lines, ``START: name(args) [DURATION]``; each problem is positioned."""
    actions: list[TimedAction] = []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith((";", "#")):
            continue
        match = _LINE.match(line)
        if match is None:
            raise _line_error(file, number, line, 1, "expected 'START: name(args) [DURATION]'")
        start = _text_number(match["start"])
        if start is None:
            raise _line_error(file, number, line, match.start("start") + 1, "not a time")
        duration = Fraction(0)
        if match["duration"] is not None:
            value = _text_number(match["duration"])
            if value is None or value < 0:
                column = match.start("duration") + 1
                raise _line_error(file, number, line, column, "not a duration")
            duration = value
        call = match["call"].strip()
        if call.startswith("("):
            words = call[1:-1].split()
            if not words:
                raise _line_error(file, number, line, match.start("call") + 1, "no action name")
            name, args = words[0], tuple(words[1:])
        else:
            found = _CALL.match(call)
            if found is None:
                column = match.start("call") + 1
                raise _line_error(file, number, line, column, "expected name(args) or (name args)")
            name = found["name"]
            inner = found["args"].strip()
            args = tuple(a.strip() for a in inner.split(",")) if inner else ()
            if any(not a for a in args):
                column = match.start("call") + 1
                raise _line_error(file, number, line, column, "an empty argument")
        actions.append(TimedAction(f"a{len(actions) + 1}", start, duration, name, args))
    if not actions:
        raise fail(f"{file}: no action in the plan", TEXT_HINT)
    return PlanDocument(Plan(tuple(actions)), "text", locator=Locator(file))


def _line_error(file: str, number: int, line: str, column: int, message: str) -> HanmlError:
    length = max(len(line.rstrip()) - column + 1, 1)
    span = Span(file, number, column, number, column + length)
    return HanmlError([Diagnostic(span, message, TEXT_HINT)])


def read_plan(path: str | Path) -> PlanDocument:
    """A plan file for the validator: JSON when it starts with ``{``, else plan lines."""
    text = read_file(path, TEXT_HINT)
    if text.lstrip().startswith("{"):
        return read_json(text, str(path))
    return read_text(text, str(path))
