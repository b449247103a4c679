"""Files on disk: atomic writes (one file, or several all-or-nothing) and the one overwrite guard.

Every command that writes goes through :func:`write_files`: nothing is written over an input
(not even with ``--force``), over a directory, or over an existing file with other content
unless ``force`` (or the caller knows the file is its own, unedited output: ``protected``).
A refusal lists every refused target and writes nothing. The writes themselves are atomic
(a temporary file beside the target, fsynced, then renamed), and several targets are
all-or-nothing: every text is staged before the first rename.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

from toolchain.diagnostics import Diagnostic, HanmlError

Protected = Callable[[Path], str | None]
"""Why an existing file must not be replaced without ``--force`` (``"was edited by hand"``),
or None when it may be (a file the command made itself and nobody touched)."""


def one_line(text: str) -> str:
    """``text`` for a one-line comment of a file that hanml reads back: a line break or any
    other character that is not printable (a control character, DEL, a lone surrogate) is
    written as its escape (``\\n``, ``\\x7f``, ``\\udcff``), so the comment stays one line and
    the file stays UTF-8 text."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def _exists(path: Path) -> str | None:
    return "exists"


def same_file(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return a.resolve() == b.resolve()


def _holds(path: Path, text: str) -> bool:
    try:
        return path.read_text(encoding="utf-8") == text
    except (OSError, UnicodeDecodeError):
        return False


def refusals(
    targets: Iterable[Path],
    *,
    force: bool = False,
    inputs: Mapping[str, Path] | None = None,
    elsewhere: str = "choose another file with -o",
    protected: Protected = _exists,
) -> list[Diagnostic]:
    """Why each target may not be written (empty: all may be); the one overwrite policy."""
    out: list[Diagnostic] = []
    for path in targets:
        why: str | None = None
        hint: str | None = f"pass --force to overwrite it, or {elsewhere}"
        for what, source in (inputs or {}).items():
            if same_file(path, source):
                why = f"is an input ({what})"
                hint = f"{elsewhere}: inputs are never overwritten, even with --force"
                break
        else:
            if path.is_dir():
                why, hint = "is a directory", elsewhere
            elif path.exists() and not force:
                why = protected(path)
        if why is not None:
            out.append(
                Diagnostic(None, f"{path} {why}; not overwritten (nothing was written)", hint)
            )
    return out


def check_targets(
    targets: Iterable[Path],
    *,
    force: bool = False,
    inputs: Mapping[str, Path] | None = None,
    elsewhere: str = "choose another file with -o",
    protected: Protected = _exists,
) -> None:
    """Raise the refusals of :func:`refusals`, before any work is done."""
    refused = refusals(
        targets, force=force, inputs=inputs, elsewhere=elsewhere, protected=protected
    )
    if refused:
        raise HanmlError(refused)


def write_files(
    targets: Mapping[Path, str],
    *,
    force: bool = False,
    inputs: Mapping[str, Path] | None = None,
    elsewhere: str = "choose another file with -o",
    protected: Protected = _exists,
) -> list[Path]:
    """Write every target or none, under the overwrite policy; a target that already holds
    its text is left alone (and needs no ``force``). Returns the files written."""
    changed = {path: text for path, text in targets.items() if not _holds(path, text)}
    check_targets(changed, force=force, inputs=inputs, elsewhere=elsewhere, protected=protected)
    write_all_atomic(changed)
    return list(changed)


def write_atomic(path: str | Path, text: str | bytes) -> None:
    """Replace ``path`` with ``text`` (UTF-8 text, or bytes as they are) so that a crash
    leaves the old file or the new one."""
    write_all_atomic({Path(path): text})


def write_all_atomic(targets: Mapping[Path, str | bytes]) -> None:
    """Write every target or none: each text goes to a temporary file beside its target
    (fsynced, with the target's permissions, or the umask's for a new file), then each is
    renamed over its target. On any failure the temporary files are removed; a file that
    cannot be written (permissions, a full disk) is a HanmlError naming it."""
    staged: list[tuple[str, Path]] = []
    umask = os.umask(0)
    os.umask(umask)
    current: Path | None = None
    try:
        for current, text in targets.items():
            current.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(
                prefix=f".{current.name}.", suffix=".tmp", dir=current.parent
            )
            staged.append((tmp, current))
            if isinstance(text, bytes):
                with os.fdopen(fd, "wb") as binary:
                    binary.write(text)
                    binary.flush()
                    os.fsync(binary.fileno())
            else:
                with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as handle:
                    handle.write(text)
                    handle.flush()
                    os.fsync(handle.fileno())
            mode = current.stat().st_mode & 0o777 if current.exists() else 0o666 & ~umask
            os.chmod(tmp, mode)
        for tmp, current in staged:
            os.replace(tmp, current)
    except BaseException as error:
        for tmp, _ in staged:
            Path(tmp).unlink(missing_ok=True)
        if isinstance(error, OSError) and current is not None:
            raise HanmlError(f"cannot write {current}: {error.strerror or error}") from None
        raise
