"""The cache of what is the same from run to run: results keyed on the content that makes them.

``hanml plan MISSION`` renders, parses and checks the same files on every run of the same
mission; :func:`cached` keeps such a result (pickled) and gives it back when the same inputs
come again, so the run skips the work and the imports behind it (jinja2, networkx, lark).

It is safe by construction:

* **keyed on content**: the key is a SHA-256 of the job's name, of its inputs (as the
  caller spells them out: texts, not paths or times), and of everything that could change
  the result: the text of every source file of hanml (``toolchain/**``) and of every
  template (``domains/**/*.j2``), the Python version, and where each library the job uses
  is installed and when it was written. A change to any of them is another key: an entry
  is never stale, it is only left unused;
* **atomic**: an entry is written to a temporary file beside it, then renamed
  (:func:`toolchain.files.write_atomic`); a reader sees a whole entry or none;
* **checked on the way back**: an entry holds its own key; an entry that does not unpickle,
  or holds another key, is a miss (and is removed);
* **never in the way**: a cache that cannot be read or written is no cache (the job runs
  as without one); only a successful result is kept, never an error.

Where: ``$HANML_CACHE_DIR``, else ``$XDG_CACHE_HOME/hanml``, else ``~/.cache/hanml`` (made
private to the user: an entry is a pickle). ``HANML_CACHE=off`` turns it off. At most
:data:`MAX_ENTRIES` entries are kept, the least recently used removed first.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import os
import pickle
import sys
from collections.abc import Callable, Sequence
from functools import cache
from pathlib import Path
from typing import TypeVar

__all__ = ["MAX_ENTRIES", "cache_dir", "cached"]

T = TypeVar("T")

MAX_ENTRIES = 32
_PACKAGE = Path(__file__).resolve().parent
_SOURCE_SUFFIXES = (".py", ".lark", ".j2")


def cache_dir() -> Path | None:
    """Where the entries go; None when the cache is off."""
    if os.environ.get("HANML_CACHE", "").lower() in ("off", "0", "false", "no"):
        return None
    explicit = os.environ.get("HANML_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "hanml"


@cache
def _code_fingerprint(templates: Path, libraries: tuple[str, ...]) -> bytes:
    """A digest of everything but the inputs that a cached result depends on."""
    digest = hashlib.sha256(sys.version.encode())
    files = sorted(p for p in _PACKAGE.rglob("*") if p.suffix in _SOURCE_SUFFIXES)
    files += sorted(templates.rglob("*.j2")) if templates.is_dir() else []
    for path in files:
        digest.update(str(path).encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    for name in libraries:
        spec = importlib.util.find_spec(name)
        origin = spec.origin if spec is not None else None
        if origin is None:
            digest.update(f"{name}: none\0".encode())
            continue
        info = os.stat(origin)
        digest.update(f"{name}: {origin} {info.st_size} {info.st_mtime_ns}\0".encode())
    return digest.digest()


def _key(job: str, inputs: Sequence[str], templates: Path, libraries: tuple[str, ...]) -> str:
    digest = hashlib.sha256(_code_fingerprint(templates, libraries))
    digest.update(job.encode() + b"\0")
    for text in inputs:
        encoded = text.encode("utf-8", "surrogatepass")
        digest.update(str(len(encoded)).encode() + b":" + encoded)
    return digest.hexdigest()


def cached(
    job: str,
    inputs: Sequence[str],
    compute: Callable[[], T],
    *,
    templates: Path,
    libraries: tuple[str, ...] = (),
) -> T:
    """``compute()``, or the value it gave before for the same ``job`` and ``inputs``
    (module docstring). ``templates``: the directory of the templates the job reads;
    ``libraries``: the top-level modules it uses. An exception of ``compute`` passes
    through, and nothing is kept."""
    where = cache_dir()
    if where is None:
        return compute()
    try:
        key = _key(job, inputs, templates, libraries)
    except OSError:
        return compute()
    entry = where / f"{key}.pickle"
    with contextlib.suppress(OSError):
        data = entry.read_bytes()
        try:
            stored_key, value = pickle.loads(data)
        except Exception:  # a damaged entry (any unpickling error) is a miss
            stored_key, value = None, None
        if stored_key == key:
            with contextlib.suppress(OSError):
                os.utime(entry)  # recently used
            return value
        entry.unlink(missing_ok=True)
    value = compute()
    _store(where, entry, key, value)
    return value


def _store(where: Path, entry: Path, key: str, value: object) -> None:
    from toolchain.diagnostics import HanmlError
    from toolchain.files import write_atomic

    try:
        data = pickle.dumps((key, value), protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:  # pragma: no cover - a value that does not pickle is not kept
        return
    try:
        where.mkdir(mode=0o700, parents=True, exist_ok=True)
        write_atomic(entry, data)
        _prune(where)
    except (OSError, HanmlError):
        return


def _prune(where: Path) -> None:
    """Keep the :data:`MAX_ENTRIES` most recently used entries."""
    entries = []
    for path in where.glob("*.pickle"):
        with contextlib.suppress(OSError):
            entries.append((path.stat().st_mtime_ns, path))
    entries.sort(reverse=True)
    for _, path in entries[MAX_ENTRIES:]:
        with contextlib.suppress(OSError):
            path.unlink()
