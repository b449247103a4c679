"""The run-to-run cache (toolchain/cache.py): keyed on content, atomic, never stale, never in
the way; and UP imported without ConfigSpace (toolchain/convert/light.py)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from toolchain import cache
from toolchain.cache import cached


@pytest.fixture
def where(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("HANML_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("HANML_CACHE", raising=False)
    return tmp_path / "cache"


def counting(value: object) -> tuple[list[int], object]:
    calls: list[int] = []

    def compute() -> object:
        calls.append(1)
        return value

    return calls, compute


def test_the_same_inputs_are_computed_once(where: Path, tmp_path: Path) -> None:
    calls, compute = counting({"a": [1, 2]})
    first = cached("job", ("x", "y"), compute, templates=tmp_path)
    again = cached("job", ("x", "y"), compute, templates=tmp_path)
    assert first == again == {"a": [1, 2]} and len(calls) == 1
    assert len(list(where.glob("*.pickle"))) == 1
    # other inputs, another job, or the same texts split otherwise: other keys
    cached("job", ("x", "z"), compute, templates=tmp_path)
    cached("other", ("x", "y"), compute, templates=tmp_path)
    cached("job", ("xy",), compute, templates=tmp_path)
    cached("job", ("x", "y", ""), compute, templates=tmp_path)
    assert len(calls) == 5


def test_a_changed_template_is_another_key(where: Path, tmp_path: Path) -> None:
    templates = tmp_path / "domains"
    templates.mkdir()
    (templates / "t.anml.j2").write_text("one")
    calls, compute = counting(1)
    cached("job", ("x",), compute, templates=templates)
    cache._code_fingerprint.cache_clear()
    (templates / "t.anml.j2").write_text("two")
    cached("job", ("x",), compute, templates=templates)
    assert len(calls) == 2
    cache._code_fingerprint.cache_clear()


def test_a_damaged_or_foreign_entry_is_a_miss(where: Path, tmp_path: Path) -> None:
    calls, compute = counting("value")
    cached("job", ("x",), compute, templates=tmp_path)
    (entry,) = where.glob("*.pickle")
    entry.write_bytes(entry.read_bytes()[:20])  # truncated
    assert cached("job", ("x",), compute, templates=tmp_path) == "value"
    assert len(calls) == 2
    import pickle

    entry.write_bytes(pickle.dumps(("another key", "wrong")))
    assert cached("job", ("x",), compute, templates=tmp_path) == "value"
    assert len(calls) == 3


def test_an_error_is_never_kept(where: Path, tmp_path: Path) -> None:
    def fail() -> None:
        raise ValueError("no")

    for _ in range(2):
        with pytest.raises(ValueError):
            cached("job", ("x",), fail, templates=tmp_path)
    assert not where.exists() or not list(where.glob("*.pickle"))


def test_an_unwritable_cache_is_no_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("HANML_CACHE_DIR", str(blocker / "cache"))  # under a file: cannot exist
    calls, compute = counting(3)
    assert cached("job", ("x",), compute, templates=tmp_path) == 3
    assert cached("job", ("x",), compute, templates=tmp_path) == 3
    assert len(calls) == 2


def test_the_cache_can_be_turned_off(
    where: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("HANML_CACHE", "off")
    calls, compute = counting(3)
    cached("job", ("x",), compute, templates=tmp_path)
    cached("job", ("x",), compute, templates=tmp_path)
    assert len(calls) == 2 and not where.exists()


def test_old_entries_are_removed(
    where: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(cache, "MAX_ENTRIES", 3)
    for i in range(5):
        cached("job", (str(i),), lambda i=i: i, templates=tmp_path)  # type: ignore[misc]
    assert len(list(where.glob("*.pickle"))) == 3


def test_a_rendered_mission_comes_back_from_the_cache_as_it_was(where: Path) -> None:
    from toolchain.mission import load_mission
    from toolchain.pipeline.planning import rendered

    path = Path(__file__).resolve().parents[1] / "problems/cohoma/step1.toml"
    mission = load_mission(path)
    first = rendered(mission, path, "optimized")
    assert len(list(where.glob("*.pickle"))) == 1
    again = rendered(mission, path, "optimized")
    assert again == first and again[2] is not first[2]  # read back, not the same object
    rendered(mission, path, "natural")
    assert len(list(where.glob("*.pickle"))) == 2


def test_up_is_imported_without_configspace_until_it_is_used() -> None:
    """The stand-in (convert/light.py) keeps scipy out of a plan; the real ConfigSpace comes
    at the first use."""
    code = (
        "import sys\n"
        "import toolchain.convert, up_aries\n"
        "from unified_planning.engines.engine import Engine\n"
        "print('scipy' in sys.modules, 'ConfigSpace.api' in sys.modules)\n"
        "space = Engine.get_configuration_space()\n"
        "import ConfigSpace\n"
        "print(type(space) is ConfigSpace.ConfigurationSpace, 'scipy' in sys.modules)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    ).stdout.split()
    assert out == ["False", "False", "True", "True"]
