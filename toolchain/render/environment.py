"""The single strict Jinja environment over domains/ (the rendered files' headers are in
:mod:`toolchain.render.header`)."""

from __future__ import annotations

from functools import cache
from typing import Any

import jinja2

from toolchain.diagnostics import HanmlError, fail
from toolchain.render import DOMAINS as DOMAINS
from toolchain.render import ROOT as ROOT
from toolchain.render.header import (  # the headers live without jinja2 (check reads them)
    FileState as FileState,
)
from toolchain.render.header import body_hash as body_hash
from toolchain.render.header import file_state as file_state
from toolchain.render.header import with_header as with_header


@cache
def environment() -> jinja2.Environment:
    """Strict: an undefined name is an error, never an empty string."""
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(DOMAINS)),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )


def render_template(name: str, context: dict[str, Any]) -> str:
    try:
        template = environment().get_template(name)
    except jinja2.TemplateNotFound:
        raise HanmlError(f"template {name} not found in {DOMAINS}") from None
    except jinja2.TemplateSyntaxError as error:
        raise fail(f"{error.filename}:{error.lineno}: template error: {error.message}") from None
    try:
        text = template.render(**context)
    except jinja2.UndefinedError as error:
        raise HanmlError(f"template {name}: {error.message}") from None
    return _tidy(text)


def _tidy(text: str) -> str:
    """No trailing spaces, at most one blank line in a row, one final newline."""
    lines = [line.rstrip() for line in text.splitlines()]
    out: list[str] = []
    for line in lines:
        if line == "" and (not out or out[-1] == ""):
            continue
        out.append(line)
    while out and out[-1] == "":
        out.pop()
    return "\n".join(out) + "\n"
