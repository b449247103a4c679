"""Diagnostics: source spans, positioned errors and warnings, rendered ruff-style with a caret."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

Severity = Literal["error", "warning"]


@dataclass(frozen=True, order=True)
class Span:
    """A region of a source file: 1-based line and column, end exclusive."""

    file: str
    line: int
    column: int
    end_line: int
    end_column: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"

    def narrow(self, length: int) -> Span:
        """The first ``length`` characters of this span (for a caret under a name)."""
        return Span(self.file, self.line, self.column, self.line, self.column + max(length, 1))


@dataclass(frozen=True)
class Diagnostic:
    """One problem in a file: where, what, and optionally how to fix it."""

    span: Span | None
    message: str
    hint: str | None = None
    severity: Severity = "error"

    def sort_key(self) -> tuple[str, int, int, str]:
        if self.span is None:
            return ("", 0, 0, self.message)
        return (self.span.file, self.span.line, self.span.column, self.message)


class HanmlError(Exception):
    """A user-facing failure: the CLI prints the diagnostics and exits with ``exit_code``."""

    def __init__(self, diagnostics: Iterable[Diagnostic] | str, exit_code: int = 1) -> None:
        if isinstance(diagnostics, str):
            diagnostics = [Diagnostic(None, diagnostics)]
        self.diagnostics: list[Diagnostic] = sorted(diagnostics, key=Diagnostic.sort_key)
        self.exit_code = exit_code
        super().__init__("\n".join(d.message for d in self.diagnostics))


class NotExpressible(HanmlError, ValueError):
    """What a target format cannot say, refused on purpose by its writer: "cannot be
    written in HDDL (or IPC, ANML) because …". The message is the reason.

    Callers that turn a refusal into a message for the user catch this class, never a
    bare :class:`ValueError`, so that a bug (a ``zip(strict=True)`` mismatch) stays an
    internal error. It is a ``ValueError`` too because the writers documented that.
    """

    def __init__(self, target: str, reason: str) -> None:
        self.target = target
        self.reason = reason
        super().__init__(reason)


@dataclass
class Sources:
    """The text of every file read, so diagnostics can quote the offending line."""

    texts: dict[str, str] = field(default_factory=dict)

    def add(self, name: str, text: str) -> None:
        self.texts[name] = text

    def line(self, name: str, line: int) -> str | None:
        text = self.texts.get(name)
        if text is None:
            try:
                with open(name, encoding="utf-8") as handle:
                    text = handle.read()
            except OSError:
                return None
            self.texts[name] = text
        lines = text.splitlines()
        return lines[line - 1] if 0 < line <= len(lines) else None


def read_source(path: str | Path) -> str:
    """A source file's text, or a HanmlError saying why it cannot be read."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except OSError as error:
        raise HanmlError(f"cannot read {path}: {error.strerror}") from None
    except UnicodeDecodeError:
        raise HanmlError(f"cannot read {path}: not UTF-8 text") from None


def offset_position(text: str, offset: int) -> tuple[int, int]:
    """The 1-based line and column of a character offset in ``text``."""
    line = text.count("\n", 0, offset) + 1
    column = offset - (text.rfind("\n", 0, offset) + 1) + 1
    return line, column


NESTING_LIMIT = 100
"""Brackets nested deeper than this are where a too-deep file is reported."""


def too_deep(text: str, file: str, *, words: tuple[str, ...] = ()) -> Span:
    """Where ``text`` nests too deeply for a reader that recursed out of its stack: the first
    bracket (``[``, ``{``, ``(``) deeper than :data:`NESTING_LIMIT` outside double-quoted
    strings; else the line with the most brackets and ``words`` (such as ANML's ``not``)."""
    depth, quoted, escaped = 0, False, False
    for offset, char in enumerate(text):
        if quoted:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == '"':
                quoted = False
        elif char == '"':
            quoted = True
        elif char in "[{(":
            depth += 1
            if depth > NESTING_LIMIT:
                line, column = offset_position(text, offset)
                return Span(file, line, column, line, column + 1)
        elif char in "]})":
            depth = max(0, depth - 1)
    lines = text.splitlines() or [""]
    count = [sum(line.count(c) for c in "[{(") + sum(line.split().count(w) for w in words)
             for line in lines]  # fmt: skip
    best = count.index(max(count)) + 1
    return Span(file, best, 1, best, 2)


def nested_too_deeply(text: str, file: str, *, words: tuple[str, ...] = ()) -> HanmlError:
    return HanmlError(
        [
            Diagnostic(
                too_deep(text, file, words=words),
                "nested too deeply to be read",
                f"keep brackets and negations under {NESTING_LIMIT} levels deep",
            )
        ]
    )


def expected_words(words: Iterable[str], most: int = 8) -> str:
    """What a parser expected, in a person's words (``';', a name``), shortest list first."""
    unique = sorted(set(words))
    if len(unique) > most:
        unique = [*[w for w in unique if w.startswith("'")][: most - 1], "..."]
    return ", ".join(unique)


def render(diagnostic: Diagnostic, sources: Sources | Mapping[str, str] | None = None) -> str:
    """``path:line:col: error: message``, then the line with its number and a caret."""
    if sources is None:
        sources = Sources()
    elif not isinstance(sources, Sources):
        sources = Sources(dict(sources))
    span = diagnostic.span
    head = f"{diagnostic.severity}: {diagnostic.message}"
    if span is None:
        out = [head]
    else:
        out = [f"{span}: {head}"]
        text = sources.line(span.file, span.line)
        if text is not None:
            text = text.expandtabs(1)
            width = len(str(span.line))
            length = (
                span.end_column - span.column
                if span.end_line == span.line and span.end_column > span.column
                else max(len(text) - span.column + 1, 1)
            )
            out.append(f"{span.line:>{width + 3}} | {text}")
            out.append(f"{'':>{width + 3}} | {' ' * (span.column - 1)}{'^' * length}")
    if diagnostic.hint:
        out.append(f"  hint: {diagnostic.hint}")
    return "\n".join(out)


def render_all(
    diagnostics: Iterable[Diagnostic], sources: Sources | Mapping[str, str] | None = None
) -> str:
    return "\n".join(render(d, sources) for d in diagnostics)


def warn(diagnostics: Iterable[Diagnostic]) -> None:
    """Print warnings on stderr, positioned as errors are, while the command goes on (what
    it prints on stdout, such as a JSON plan, stays clean)."""
    import sys

    text = render_all(d for d in diagnostics if d.severity == "warning")
    if text:
        print(text, file=sys.stderr)


def fail(message: str, hint: str | None = None) -> HanmlError:
    """An error without a position (``raise fail(...)``): a message and maybe a hint."""
    return HanmlError([Diagnostic(None, message, hint)])
