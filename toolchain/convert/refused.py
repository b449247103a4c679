"""Refusals: a construct the conversion to unified-planning deliberately cannot express.

Only a :class:`Refused` (and a :class:`~toolchain.chronicles.timing.TimeError`, a time
expression of a shape UP cannot say) becomes a message about the user's model; any other
exception in the converter is a bug of ours and reaches the CLI as an internal error.
"""

from __future__ import annotations

from toolchain.diagnostics import Diagnostic, HanmlError, Span


class Refused(HanmlError):
    """A construct the conversion refuses on purpose, with where it is and why."""

    def __init__(self, span: Span | None, message: str, hint: str | None = None) -> None:
        self.diagnostic = Diagnostic(span, message, hint)
        super().__init__([self.diagnostic])

    @property
    def span(self) -> Span | None:
        return self.diagnostic.span

    @property
    def message(self) -> str:
        return self.diagnostic.message

    @property
    def hint(self) -> str | None:
        return self.diagnostic.hint

    def at(self, fallback: Span | None) -> Diagnostic:
        """The diagnostic, placed at ``fallback`` when the refusal has no place of its own."""
        if self.diagnostic.span is not None or fallback is None:
            return self.diagnostic
        return Diagnostic(fallback, self.message, self.hint)


def span_of(node: object) -> Span | None:
    span = getattr(node, "span", None)
    return span if isinstance(span, Span) else None
