"""Files on disk (toolchain.files): the one overwrite guard and the atomic writes."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from toolchain.diagnostics import HanmlError
from toolchain.files import check_targets, write_all_atomic, write_files


def messages(error: pytest.ExceptionInfo[HanmlError]) -> list[tuple[str, str | None]]:
    return [(d.message, d.hint) for d in error.value.diagnostics]


def test_the_guard_never_writes_over_an_input_a_directory_or_without_force(
    tmp_path: Path,
) -> None:
    source, existing, folder = tmp_path / "in.toml", tmp_path / "old.toml", tmp_path / "d"
    source.write_text("mine", encoding="utf-8")
    existing.write_text("kept", encoding="utf-8")
    folder.mkdir()
    with pytest.raises(HanmlError) as caught:
        check_targets(
            [tmp_path / "." / "in.toml", existing, folder],
            inputs={"the mission": source},
            force=False,
        )
    assert messages(caught) == sorted(
        [
            (
                f"{tmp_path / '.' / 'in.toml'} is an input (the mission); not overwritten "
                "(nothing was written)",
                "choose another file with -o: inputs are never overwritten, even with --force",
            ),
            (
                f"{existing} exists; not overwritten (nothing was written)",
                "pass --force to overwrite it, or choose another file with -o",
            ),
            (
                f"{folder} is a directory; not overwritten (nothing was written)",
                "choose another file with -o",
            ),
        ]
    )
    with pytest.raises(HanmlError, match="is an input"):
        check_targets([source], inputs={"the mission": source}, force=True)
    check_targets([existing], force=True)  # --force: an existing file may go


def test_writes_are_all_or_nothing(tmp_path: Path) -> None:
    kept, fresh = tmp_path / "a.txt", tmp_path / "b.txt"
    kept.write_text("mine", encoding="utf-8")
    with pytest.raises(HanmlError, match="exists; not overwritten"):
        write_files({fresh: "new", kept: "other"})
    assert not fresh.exists() and kept.read_text(encoding="utf-8") == "mine"
    assert write_files({fresh: "new", kept: "mine"}) == [fresh]  # the same text needs no force
    assert write_files({fresh: "new", kept: "mine"}) == []


def test_a_failed_write_leaves_nothing_behind_and_names_the_file(tmp_path: Path) -> None:
    first, blocked = tmp_path / "first.txt", tmp_path / "a-file"
    blocked.write_text("", encoding="utf-8")
    with pytest.raises(HanmlError) as caught:
        write_all_atomic({first: "one", blocked / "second.txt": "two"})
    (message,) = [d.message for d in caught.value.diagnostics]
    assert message.startswith(f"cannot write {blocked / 'second.txt'}: ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]  # no first, no temporary


def test_permissions_are_kept_and_new_files_follow_the_umask(tmp_path: Path) -> None:
    script = tmp_path / "run.sh"
    script.write_text("old", encoding="utf-8")
    script.chmod(0o751)
    write_all_atomic({script: "new", tmp_path / "new.txt": "x"})
    assert script.stat().st_mode & 0o777 == 0o751 and script.read_text() == "new"
    umask = os.umask(0)
    os.umask(umask)
    assert (tmp_path / "new.txt").stat().st_mode & 0o777 == 0o666 & ~umask
