"""Rendered files' headers: who made a file, the hash of its body (an edit shows), and for a
problem the hash of the domain rendered with it (a mixed pair shows). No jinja2 here: check
and plan read these headers.

A render writes two files, and no file system renames two files at once: a render killed
between its two renames leaves a new domain beside an old problem. The problem's header
records its domain's body hash, so :func:`mixed_pair` finds such a pair when both files are
as hanml wrote them (an edited file is the user's: it is never called mixed).
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

HEADER_MARK = "// hanml: rendered from "
DOMAIN_MARK = "// hanml-domain-sha256: "
HASH_MARK = "// hanml-body-sha256: "
_HASH_LINE = re.compile(r"^// hanml-body-sha256: ([0-9a-f]{64})$", re.MULTILINE)
_DOMAIN_LINE = re.compile(r"^// hanml-domain-sha256: ([0-9a-f]{64})$", re.MULTILINE)


def body_hash(body: str) -> str:
    return hashlib.sha256(body.encode("utf-8")).hexdigest()


def with_header(body: str, source: str, template: str, domain: str | None = None) -> str:
    """The rendered file: who made it, (for a problem) the hash of the ``domain`` body it
    was rendered with, then the hash of everything below the header."""
    from toolchain.files import one_line

    header = (
        f"{HEADER_MARK}{one_line(source)} by {one_line(template)}\n"
        "// Edit freely: `hanml render` refuses to overwrite an edited file without --force.\n"
    )
    if domain is not None:
        header += f"{DOMAIN_MARK}{body_hash(domain)}\n"
    return header + f"{HASH_MARK}{body_hash(body)}\n" + body


@dataclass(frozen=True)
class FileState:
    """What is on disk at a render target."""

    exists: bool
    rendered: bool  # carries a hanml header
    edited: bool  # its body no longer matches the recorded hash
    body: str | None = None  # the hash of its body, when it carries a header
    domain: str | None = None  # the recorded hash of its domain's body (a problem)


def text_state(text: str) -> FileState:
    match = _HASH_LINE.search(text)
    if not text.startswith(HEADER_MARK) or match is None:
        return FileState(True, False, True)
    body = body_hash(text[match.end() + 1 :])
    domain = _DOMAIN_LINE.search(text, 0, match.start())
    return FileState(True, True, body != match.group(1), body, domain.group(1) if domain else None)


def file_state(path: Path) -> FileState:
    if not path.exists():
        return FileState(False, False, False)
    return text_state(path.read_text(encoding="utf-8", errors="replace"))


def mixed_pair(domain_text: str, problem_text: str) -> bool:
    """Whether an unedited rendered problem was rendered with another domain than the
    unedited rendered domain beside it (an interrupted render)."""
    if not domain_text.startswith(HEADER_MARK) or not problem_text.startswith(HEADER_MARK):
        return False
    domain, problem = text_state(domain_text), text_state(problem_text)
    pristine = domain.rendered and problem.rendered and not domain.edited and not problem.edited
    return pristine and problem.domain is not None and problem.domain != domain.body
