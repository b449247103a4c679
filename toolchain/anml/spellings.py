"""The HDDL spellings of an ANML file: ``// @hddl`` comment lines, both ways.

ANML names cannot hold ``-``; HDDL names often do (``pick-up``, ``city-loc-0``). The HDDL
reader gives them model names with ``_`` (``pick_up``) and keeps the spelling each name had
in :attr:`Model.spellings`. An ANML file keeps that table in comments, so that
HDDL → ANML → HDDL gives back every original name, and the names of the domain and the
problem:

```anml
// @hddl domain transport
// @hddl action pick-up drop
// @hddl object city-loc-0 city-loc-1 truck-0
// @hddl fluent shot_fluent=shot
```

One line per kind of name (``domain``, ``problem``, ``type``, ``fluent``, ``task``,
``action``, ``method``, ``object``), wrapped when long. An item is the HDDL spelling of a
model name: ``pick-up`` alone is the model name ``pick_up`` (``-`` made ``_``), and
``model=spelling`` says it in full where the name was renamed another way. Names spelled as
in the model are not listed. The lines are comments: they change nothing in the model
(spellings, like positions, take no part in its equality), a reader that does not know
them (UP's ANML reader, an editor) ignores them, and a line that does not read as above is
an ordinary comment.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping

from toolchain.chronicles.model import DEFINE

__all__ = ["PRAGMA", "pragma_lines", "read_pragmas"]

PRAGMA = "// @hddl"
_WIDTH = 88

_WORDS = {"sv": "fluent"}
"""The word of a kind in a pragma line where it is not the kind's own name."""
_KINDS = {_WORDS.get(k, k): k for k in ("type", "sv", "task", "action", "method", "object")}
_DEFINE_WORDS = ("domain", "problem")
_HDDL_NAME = r"[A-Za-z_][A-Za-z0-9_\-]*"
_ITEM = re.compile(rf"(?:([A-Za-z_][A-Za-z0-9_]*)=)?({_HDDL_NAME})\Z")
_LINE = re.compile(r"^[ \t]*//[ \t]*@hddl[ \t]+([a-z]+)((?:[ \t]+\S+)+)[ \t]*$", re.MULTILINE)


def _model_name(spelling: str) -> str:
    return spelling.replace("-", "_")


def pragma_lines(
    spellings: Mapping[str, Mapping[str, str]],
    kinds: Iterable[str],
    *,
    define: Iterable[str] = (),
    only: Mapping[str, set[str]] | None = None,
) -> list[str]:
    """The ``// @hddl`` lines of the ``kinds`` of names in ``spellings`` (and the names of
    ``define``: ``domain``, ``problem``, from the table :data:`DEFINE`). ``only``: per kind, the
    model names to list (the objects of the file being written)."""
    lines: list[str] = []
    defined = spellings.get(DEFINE, {})
    for word in define:
        name = defined.get(word)
        if name is not None and re.fullmatch(_HDDL_NAME, name):
            lines.append(f"{PRAGMA} {word} {name}")
    for kind in kinds:
        wanted = (only or {}).get(kind)
        items = []
        for model, spelling in spellings.get(kind, {}).items():
            if spelling == model or (wanted is not None and model not in wanted):
                continue
            if not re.fullmatch(_HDDL_NAME, spelling):
                continue
            items.append(spelling if _model_name(spelling) == model else f"{model}={spelling}")
        lines.extend(_wrapped(f"{PRAGMA} {_WORDS.get(kind, kind)}", items))
    return lines


def _wrapped(head: str, items: list[str]) -> list[str]:
    lines: list[str] = []
    line = head
    for item in items:
        if line != head and len(line) + 1 + len(item) > _WIDTH:
            lines.append(line)
            line = head
        line += " " + item
    if line != head:
        lines.append(line)
    return lines


def read_pragmas(text: str) -> dict[str, dict[str, str]]:
    """The spellings the ``// @hddl`` lines of ``text`` give: per kind, model name →
    HDDL spelling; :data:`DEFINE` holds the names of the domain and the problem. Lines that do
    not read as pragma lines are comments like any other."""
    out: dict[str, dict[str, str]] = {}
    for match in _LINE.finditer(text):
        word, rest = match.group(1), match.group(2).split()
        if word in _DEFINE_WORDS:
            if len(rest) == 1 and re.fullmatch(_HDDL_NAME, rest[0]):
                out.setdefault(DEFINE, {})[word] = rest[0]
            continue
        kind = _KINDS.get(word)
        if kind is None:
            continue
        items = [_ITEM.match(item) for item in rest]
        if not all(items):
            continue
        table = out.setdefault(kind, {})
        for item in items:
            assert item is not None
            model, spelling = item.group(1), item.group(2)
            table[model or _model_name(spelling)] = spelling
    return out
