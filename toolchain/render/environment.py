"""The single strict Jinja environment over domains/, and rendered-file headers with body hashes."""

from __future__ import annotations

import hashlib
import os
import re
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import jinja2

from toolchain.diagnostics import HanmlError, fail

ROOT = Path(__file__).resolve().parents[2]
DOMAINS = Path(os.environ.get("HANML_DOMAINS", ROOT / "domains"))

HEADER_MARK = "// hanml: rendered from "
HASH_MARK = "// hanml-body-sha256: "
_HASH_LINE = re.compile(r"^// hanml-body-sha256: ([0-9a-f]{64})$", re.MULTILINE)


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


def body_hash(body: str) -> str:
    return hashlib.sha256(body.encode("utf-8")).hexdigest()


def with_header(body: str, source: str, template: str) -> str:
    """The rendered file: who made it, then the hash of everything below the header."""
    header = (
        f"{HEADER_MARK}{source} by {template}\n"
        "// Edit freely: `hanml render` refuses to overwrite an edited file without --force.\n"
        f"{HASH_MARK}{body_hash(body)}\n"
    )
    return header + body


@dataclass(frozen=True)
class FileState:
    """What is on disk at a render target."""

    exists: bool
    rendered: bool  # carries a hanml header
    edited: bool  # its body no longer matches the recorded hash


def file_state(path: Path) -> FileState:
    if not path.exists():
        return FileState(False, False, False)
    text = path.read_text(encoding="utf-8", errors="replace")
    match = _HASH_LINE.search(text)
    if not text.startswith(HEADER_MARK) or match is None:
        return FileState(True, False, True)
    body = text[match.end() + 1 :]
    return FileState(True, True, body_hash(body) != match.group(1))
