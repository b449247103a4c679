"""HDDL names and model names, both ways: the naming policy of the HDDL reader and writer.

Reading (:func:`model_names`, :func:`local_names`): a model name is the HDDL name with
``-`` made ``_`` (and ``?`` dropped for variables); what would clash in the model, or is
reserved there, is renamed ``<name>_<suffix>`` (:data:`KIND_SUFFIX`), numbered when that
is taken too: ``shot`` the predicate beside ``shot`` the type becomes ``shot_fluent``.

Writing (:func:`hddl_names`): the original spelling again where the reader would rename
it back the same way, the model name otherwise; what HDDL cannot spell is refused.

The reader also keeps, in the model (:attr:`Model.spellings`), the spelling each name
had in the file: :class:`Spellings` reads it back, for the IPC plan format, whose names
must be the domain file's.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from toolchain.chronicles.model import DEFINE, Model
from toolchain.diagnostics import NotExpressible

__all__ = [
    "DEFINE",
    "KINDS",
    "KIND_SUFFIX",
    "RESERVED",
    "RESERVED_LOCAL",
    "RESERVED_TYPES",
    "Spellings",
    "defined_name",
    "generated_label",
    "hddl_names",
    "local_names",
    "model_names",
    "sanitize",
]

KINDS = ("type", "sv", "task", "action", "method", "object")
"""The kinds of global names: types, state variables, tasks, actions, methods, objects."""

RESERVED = frozenset(
    {"start", "end", "duration", "true", "false", "forall", "exists", "not"}
    | {"and", "or", "xor", "implies"}
)
"""Names a fluent, task, action, method or object cannot keep: ``start``, ``end`` and
``duration`` mean timepoints in a chronicle, the others are ANML keywords."""
RESERVED_TYPES = frozenset({"boolean", "integer", "float", "rational"})
"""Type names that are ANML's built-in types."""
RESERVED_LOCAL = RESERVED | {"when", "goal", "timepoint", "variable"}
"""Names a variable or a subtask label cannot keep."""

KIND_SUFFIX = {
    "type": "type",
    "sv": "fluent",
    "task": "task",
    "action": "action",
    "method": "method",
    "object": "obj",
    "var": "var",
    "label": "label",
}
"""The suffix a renamed name gets: ``<name>_<suffix>``, then ``<name>_<suffix>2``..."""

_GLOBAL_ORDER = ("type", "sv", "task", "action", "method")

HDDL_KEYWORDS = frozenset(
    {"and", "or", "not", "imply", "forall", "exists", "when", "either", "assign"}
    | {"increase", "decrease", "scale-up", "scale-down", "define", "domain", "problem"}
)
"""Words HDDL does not take as a name."""
_HDDL_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]*\Z")


# ------------------------------------------------------------------- reading


def sanitize(name: str) -> str:
    """The model spelling of an HDDL name: ``-`` becomes ``_`` (ANML names have no ``-``)."""
    return name.replace("-", "_")


def generated_label(index: int) -> str:
    """The label of the ``index``-th subtask of a network written without labels."""
    return f"task{index}"


def _fresh(base: str, taken: Iterable[set[str]], reserved: frozenset[str], suffix: str) -> str:
    """``base``, or ``base_<suffix>``, ``base_<suffix>2``...: the first that is in none of
    the ``taken`` sets and not reserved."""
    sets = tuple(taken)

    def free(name: str) -> bool:
        return name not in reserved and not any(name in s for s in sets)

    if free(base):
        return base
    candidate, index = f"{base}_{suffix}", 2
    while not free(candidate):
        candidate = f"{base}_{suffix}{index}"
        index += 1
    return candidate


def model_names(decls: Mapping[str, Sequence[str]]) -> dict[str, list[str]]:
    """Model names for global declarations, per kind, in declaration order.

    ``decls`` maps a kind (``type``, ``sv``, ``task``, ``action``, ``method``, ``object``)
    to the sanitized spellings of its declarations. Types, state variables, tasks,
    actions and methods share one namespace in the model: a name keeps its spelling when
    it is free, the first kind in that order winning; objects must differ from each
    other and from state variables. A clash, or a reserved word, gives
    ``<name>_<suffix>`` (:data:`KIND_SUFFIX`), numbered when that is taken too.
    """
    out: dict[str, list[str]] = {}
    taken: set[str] = set()
    for kind in _GLOBAL_ORDER:
        reserved = RESERVED_TYPES if kind == "type" else RESERVED
        names = []
        for base in decls.get(kind, ()):
            name = _fresh(base, (taken,), reserved, KIND_SUFFIX[kind])
            taken.add(name)
            names.append(name)
        out[kind] = names
    objects: set[str] = set(out["sv"])
    out["object"] = []
    for base in decls.get("object", ()):
        name = _fresh(base, (objects,), RESERVED, KIND_SUFFIX["object"])
        objects.add(name)
        out["object"].append(name)
    return out


def local_names(
    bases: Sequence[str], visible: Iterable[str] | set[str], suffix: str = "var"
) -> list[str]:
    """Model names for the variables (or labels) of one chronicle, in order: each keeps
    its spelling unless it is reserved, visible (an object or a state variable it would
    hide) or already given to another one.

    ``visible`` is read, never copied, when it is a set: one set can serve every
    chronicle, so naming all of a file's variables takes time linear in their number."""
    shared = visible if isinstance(visible, set) else set(visible)
    taken: set[str] = set()
    names = []
    for base in bases:
        name = _fresh(base, (taken, shared), RESERVED_LOCAL, suffix)
        taken.add(name)
        names.append(name)
    return names


# ------------------------------------------------------------------- writing


def _strip(name: str, kind: str) -> str:
    """The spelling the reader renamed into ``name`` (``shot_fluent`` → ``shot``)."""
    match = re.fullmatch(rf"(.+)_{KIND_SUFFIX[kind]}\d*", name)
    return match.group(1) if match else name


def _clashes(groups: Iterable[Iterable[str]]) -> list[str]:
    out = []
    for group in groups:
        seen: dict[str, str] = {}
        for name in group:
            if name.lower() in seen:
                out.append(f"'{seen[name.lower()]}' and '{name}'")
            seen.setdefault(name.lower(), name)
    return out


def hddl_names(
    decls: Mapping[str, Sequence[str]],
    called: set[str],
    spellings: Mapping[str, Mapping[str, str]] | None = None,
) -> Spellings:
    """The HDDL spelling of every global model name in ``decls`` (kind → names).

    The spellings the source had (``spellings``, :attr:`Model.spellings`: ``pick_up`` was
    ``pick-up``), else the original spelling of a renamed name (``shot_fluent`` was
    ``shot``), where the reader would read them back to exactly these model names; the
    model names otherwise. HDDL is case-insensitive: names that differ only by case in
    one HDDL namespace cannot be written. A subtask names a task or an action, so an
    action that is a subtask somewhere (in ``called``) must not share its name with a
    task. Raises :class:`NotExpressible` for what cannot be written."""

    def groups(d: Mapping[str, Sequence[str]]) -> list[Sequence[str]]:
        actions = [n for n, m in zip(d["action"], decls["action"], strict=True) if m in called]
        return [d["type"], d["sv"], [*d["task"], *actions], d["method"], d["object"]]

    problems = _clashes(groups(decls))
    if problems:
        raise NotExpressible(
            "HDDL",
            "names that differ only by case cannot be written in HDDL (it is "
            f"case-insensitive): {', '.join(problems)}",
        )
    for kind, names in decls.items():
        for name in names:
            if not _HDDL_NAME.match(name) or name.lower() in HDDL_KEYWORDS:
                raise NotExpressible("HDDL", f"{kind} name '{name}' cannot be written in HDDL")
    kept = spellings or {}
    stripped = {kind: [_strip(n, kind) for n in names] for kind, names in decls.items()}
    as_written = {
        kind: [
            _spelled(kept.get(kind, {}).get(n), s)
            for n, s in zip(names, stripped[kind], strict=True)
        ]
        for kind, names in decls.items()
    }
    chosen: Mapping[str, Sequence[str]] = decls
    for candidate in (as_written, stripped):
        sanitized = {kind: [sanitize(n) for n in names] for kind, names in candidate.items()}
        if model_names(sanitized) == decls and not _clashes(groups(candidate)):
            chosen = candidate
            break
    return Spellings(
        {kind: dict(zip(names, chosen[kind], strict=True)) for kind, names in decls.items()}
    )


def _spelled(spelling: str | None, fallback: str) -> str:
    """A kept spelling HDDL can write, else ``fallback``."""
    if spelling is None or not _HDDL_NAME.match(spelling) or spelling.lower() in HDDL_KEYWORDS:
        return fallback
    return spelling


# ----------------------------------------------------------------- spellings


@dataclass(frozen=True)
class Spellings:
    """Model name → HDDL name, one table per kind (:data:`KINDS`); a name not in its
    table is written as it is."""

    tables: Mapping[str, Mapping[str, str]] = field(default_factory=dict)

    @classmethod
    def of(cls, model: Model) -> Spellings:
        """The spellings the HDDL reader kept in ``model`` (none for other models)."""
        return cls(model.spellings)

    def name(self, kind: str, name: str) -> str:
        return self.tables.get(kind, {}).get(name, name)

    def table(self, kind: str) -> dict[str, str]:
        return dict(self.tables.get(kind, {}))


def defined_name(model: Model, which: str) -> str | None:
    """The name of the domain or of the problem (``which``) the model was read with, when
    HDDL can write it (:data:`DEFINE`)."""
    name = model.spellings.get(DEFINE, {}).get(which)
    if name is None or not _HDDL_NAME.match(name) or name.lower() in HDDL_KEYWORDS:
        return None
    return name
