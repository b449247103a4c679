"""The CLI's wiring with the pipeline patched (fastapi-cli style): which pipeline job each
command calls with which options, exit codes, and what goes to stdout and to stderr. No
file is read and nothing is solved: the jobs' behaviour is tested with the real planner in
the other test files."""

from __future__ import annotations

import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from tests.conftest import FIXTURES, ROOT
from toolchain import __version__, cli, pipeline
from toolchain.cli import app
from toolchain.diagnostics import HanmlError, fail
from toolchain.pipeline import Outcome

runner = CliRunner()
NATURAL = [FIXTURES / "cohoma_natural.anml", FIXTURES / "cohoma_natural_problem.anml"]
Calls = list[tuple[str, tuple[Any, ...], dict[str, Any]]]


@pytest.fixture
def calls(monkeypatch: pytest.MonkeyPatch) -> Calls:
    """Every pipeline job replaced by a recorder; jobs that return something return a
    stand-in the CLI only passes on (or reads the few fields it prints)."""
    seen: Calls = []

    def recorder(name: str, result: Any) -> Callable[..., Any]:
        def job(*args: Any, **kwargs: Any) -> Any:
            seen.append((name, args, kwargs))
            return result(*args, **kwargs) if callable(result) else result

        return job

    next_mission = pipeline.NextMission(
        Path("next.toml"),
        _Named("cohoma-step2"),
        ("uav1 at L5 (was L1)",),
        ("a note",),  # type: ignore[arg-type]
    )
    stand_ins: dict[str, Any] = {
        "plan": "JOB",
        "plan_output": lambda job, fmt: Outcome(f"{fmt} plan of {job}\n", "", 0),
        "fmt": Outcome("formatted\n", "", 0),
        "validate": Outcome("valid: 2 actions, makespan 05:30\n", "", 0),
        "render": [Path("out/domain.anml")],
        "render_model": lambda path, model: pipeline.ModelChoice(
            model or "optimized", None if model else "route model: why; rendered with ..."
        ),
        "convert_files": [],
        "replan": next_mission,
        "advance": next_mission,
        "show": Path("r.html"),
        "load": "MODEL",
        "summary": "9 types",
        "dump": "chronicles\n",
    }
    for name, result in stand_ins.items():
        monkeypatch.setattr(pipeline, name, recorder(name, result))
    return seen


class _Named:
    def __init__(self, name: str) -> None:
        self.name = name


def only(calls: Calls, name: str) -> tuple[tuple[Any, ...], dict[str, Any]]:
    (found,) = [(args, kwargs) for n, args, kwargs in calls if n == name]
    return found


# ------------------------------------------------------------------------------ plan


@pytest.mark.parametrize(
    ("options", "chosen"),
    [
        ([], "text"),
        (["--json"], "json"),
        (["--raw"], "raw"),
        (["--format", "ipc"], "ipc"),
        (["--format", "json", "--json"], "json"),  # an alias agrees with --format
        (["--format", "raw", "--raw"], "raw"),
    ],
)
def test_plan_formats_and_their_aliases(calls: Calls, options: list[str], chosen: str) -> None:
    result = runner.invoke(app, ["plan", "m.toml", *options])
    assert result.exit_code == 0, result.output
    assert result.stdout == f"{chosen} plan of JOB\n" and result.stderr == ""
    assert only(calls, "plan_output") == (("JOB", chosen), {})


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--format", "xml"], "unknown --format 'xml'"),
        (["--format", "ipc", "--json"], "choose one of --format, --json and --raw"),
        (["--json", "--raw"], "choose one of --format, --json and --raw"),
    ],
)
def test_conflicting_formats_fail_before_solving(
    calls: Calls, options: list[str], message: str
) -> None:
    result = runner.invoke(app, ["plan", "m.toml", *options])
    assert result.exit_code == 1
    assert result.stdout == "" and f"error: {message}" in result.stderr
    assert calls == []


def test_plan_passes_its_options_on(calls: Calls) -> None:
    args = ["plan", "d.anml", "p.anml", "-m", "natural", "--mode", "optimal", "--timeout", "7.5"]
    result = runner.invoke(app, [*args, "--max-depth", "4", "-q"])
    assert result.exit_code == 0, result.output
    (inputs,), options = only(calls, "plan")
    assert inputs == [Path("d.anml"), Path("p.anml")]
    assert options == {
        "model": "natural",
        "mode": "optimal",
        "timeout": 7.5,
        "max_depth": 4,
        "on_plan": None,  # -q, and stderr is not a terminal here anyway
        "started": cli.STARTED,  # the time limit counts from the command's start
        "on_bound": None,
    }
    defaults = runner.invoke(app, ["plan", "m.toml"])
    assert defaults.exit_code == 0
    assert calls[-2][2] == {
        "model": None,  # the pipeline chooses (pipeline.mission_model)
        "mode": "anytime",
        "timeout": None,
        "max_depth": None,
        "on_plan": None,
        "started": cli.STARTED,
        "on_bound": None,
    }


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--timeout", "-5"], "--timeout -5: a number of seconds above 0"),
        (["--timeout", "nan"], "--timeout nan: a number of seconds above 0"),
        (["--timeout", "inf"], "--timeout inf: a number of seconds above 0"),
        (["--timeout", "0"], "--timeout 0: a number of seconds above 0"),
        (
            ["--timeout", "1e300"],
            "--timeout 1e+300: a number of seconds above 0 and at most 1000000",
        ),
        (["--max-depth", "-1"], "--max-depth -1: a whole number from 0 to 10000"),
        (["--max-depth", "99999999999"], "--max-depth 99999999999: a whole number"),
        (["--mode", "bogus"], "--mode 'bogus': choose first, optimal or anytime"),
        (["--model", "bogus"], "unknown model 'bogus'"),
    ],
)
@pytest.mark.parametrize("command", ["plan", "replan"])
def test_bad_solving_values_fail_at_once(
    calls: Calls, options: list[str], message: str, command: str
) -> None:
    args = ["m.toml"] if command == "plan" else ["m.toml", "e.toml", "-o", "n.toml"]
    result = runner.invoke(app, [command, *args, *options])
    assert result.exit_code == 1, result.output
    assert result.stdout == "" and f"error: {message}" in result.stderr
    assert [call for call in calls if call[0] != "model_name"] == []


def test_an_outcome_is_printed_as_it_says(monkeypatch: pytest.MonkeyPatch, calls: Calls) -> None:
    invalid = Outcome("raw plan\n", "error: the planner's plan is invalid\n", 8)
    monkeypatch.setattr(pipeline, "plan_output", lambda job, fmt: invalid)
    result = runner.invoke(app, ["plan", "m.toml", "--raw"])
    assert result.exit_code == 8
    assert result.stdout == "raw plan\n"
    assert result.stderr == "error: the planner's plan is invalid\n"


def test_a_user_error_keeps_its_exit_code_and_goes_to_stderr(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def times_out(*args: Any, **kwargs: Any) -> Any:
        raise HanmlError("no plan within 1 s", exit_code=4)

    monkeypatch.setattr(pipeline, "plan", times_out)
    result = runner.invoke(app, ["plan", "m.toml"])
    assert result.exit_code == 4
    assert result.stdout == "" and result.stderr == "error: no plan within 1 s\n"


# --------------------------------------------------------------------- other commands


def test_check_dump_and_fmt(calls: Calls) -> None:
    result = runner.invoke(app, ["check", "a.anml", "b.anml"])
    assert (result.exit_code, result.stdout) == (0, "ok: 9 types\n")
    assert only(calls, "load") == (([Path("a.anml"), Path("b.anml")],), {})
    result = runner.invoke(app, ["dump", "a.anml"])
    assert (result.exit_code, result.stdout) == (0, "chronicles\n")
    result = runner.invoke(app, ["fmt", "a.anml", "--write"])
    assert (result.exit_code, result.stdout) == (0, "formatted\n")
    assert only(calls, "fmt") == (
        ([Path("a.anml")],),
        {"check": False, "write": True, "diff": False},
    )


def test_fmt_check_exits_with_the_jobs_code(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(
        pipeline, "fmt", lambda *a, **k: Outcome(err="would reformat a.anml\n", code=1)
    )
    result = runner.invoke(app, ["fmt", "--check", "a.anml"])
    assert (result.exit_code, result.stdout, result.stderr) == (1, "", "would reformat a.anml\n")


def test_validate(calls: Calls) -> None:
    result = runner.invoke(app, ["validate", "m.toml", "p.json", "-m", "natural", "--all"])
    assert (result.exit_code, result.stdout) == (0, "valid: 2 actions, makespan 05:30\n")
    assert only(calls, "validate") == (([Path("m.toml"), Path("p.json")], "natural", True), {})


def test_render_and_convert_say_what_they_wrote_on_stderr(calls: Calls) -> None:
    result = runner.invoke(app, ["render", "m.toml", "-o", "out", "--force", "-m", "natural"])
    assert (result.exit_code, result.stdout, result.stderr) == (0, "", "wrote out/domain.anml\n")
    assert only(calls, "render_model") == ((Path("m.toml"), "natural"), {})
    assert only(calls, "render") == ((Path("m.toml"), "natural", Path("out"), True), {})
    calls.clear()  # the default model: the pipeline's choice, and its note first
    result = runner.invoke(app, ["render", "m.toml", "-o", "out"])
    assert (result.exit_code, result.stdout) == (0, "")
    assert result.stderr == "note: route model: why; rendered with ...\nwrote out/domain.anml\n"
    assert only(calls, "render_model") == ((Path("m.toml"), None), {})
    assert only(calls, "render") == ((Path("m.toml"), "optimized", Path("out"), False), {})
    result = runner.invoke(app, ["convert", "d.hddl", "--to", "anml", "-o", "o", "--from", "hddl"])
    assert result.exit_code == 0 and result.stderr == "the files in o are up to date\n"
    assert only(calls, "convert_files") == (
        ([Path("d.hddl")], "anml", Path("o")),
        {"source": "hddl", "force": False, "object_fluents": None},
    )


def test_replan_then_plan(calls: Calls) -> None:
    args = ["replan", "m.toml", "e.toml", "-o", "next.toml", "--name", "s2", "--plan", "--json"]
    result = runner.invoke(app, [*args, "--mode", "first"])
    assert result.exit_code == 0, result.output
    assert result.stderr == (
        "  uav1 at L5 (was L1)\nnote: a note\nwrote next.toml (cohoma-step2)\n"
    )
    assert result.stdout == "json plan of JOB\n"
    assert only(calls, "replan") == (
        (Path("m.toml"), Path("e.toml"), Path("next.toml")),
        {"name": "s2", "force": False},
    )
    (planned,), options = only(calls, "plan")
    assert planned == [Path("next.toml")] and options["mode"] == "first"
    assert options["model"] is None  # the pipeline chooses
    conflict = runner.invoke(
        app, ["replan", "m.toml", "e.toml", "-o", "n.toml", "--json", "--format", "text"]
    )
    assert conflict.exit_code == 1 and "choose one of" in conflict.stderr
    assert len([c for c in calls if c[0] == "replan"]) == 1  # nothing written


def test_advance_and_show(calls: Calls) -> None:
    result = runner.invoke(
        app, ["advance", "m.toml", "p.json", "--until", "4.5", "-o", "n.toml", "--force"]
    )
    assert result.exit_code == 0 and result.stdout == ""
    assert only(calls, "advance") == (
        (Path("m.toml"), Path("p.json"), 4.5, Path("n.toml")),
        {"name": None, "force": True},
    )
    result = runner.invoke(app, ["show", "m.toml", "-o", "r.svg"])
    assert (result.exit_code, result.stderr) == (0, "wrote r.html\n")
    assert only(calls, "show") == ((Path("m.toml"), None, Path("r.svg"), False), {})


def test_usage_errors_are_typers(calls: Calls) -> None:
    result = runner.invoke(app, ["advance", "m.toml", "p.json", "--until", "soon", "-o", "n"])
    assert result.exit_code == 2 and calls == []
    assert runner.invoke(app, ["--version"]).stdout == f"hanml {__version__}\n"


# ----------------------------------------------------------------- internal errors


def broken(*args: Any, **kwargs: Any) -> Any:
    return {}["lost"]  # a bug of ours, as the converter's KeyError would be


def test_a_bug_is_an_internal_error_with_a_log(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    monkeypatch.delenv("HANML_DEBUG", raising=False)
    monkeypatch.setattr(pipeline, "plan", broken)
    result = runner.invoke(app, ["plan", "m.toml"])
    assert result.exit_code == 3
    assert result.stdout == "" and "Traceback" not in result.stderr
    (log,) = (tmp_path / "state" / "hanml").glob("hanml-internal-*.log")
    assert result.stderr == (
        "internal error: KeyError: 'lost' — this is a bug in hanml; "
        f"please report it with the log: {log}\n"
    )
    text = log.read_text(encoding="utf-8")
    assert text.startswith(f"hanml {__version__} internal error, ")
    assert "Traceback (most recent call last):" in text and "in broken" in text
    assert text.rstrip().endswith("KeyError: 'lost'")


def test_hanml_debug_also_prints_the_traceback(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path))
    monkeypatch.setenv("HANML_DEBUG", "1")
    monkeypatch.setattr(pipeline, "validate", broken)
    result = runner.invoke(app, ["validate", "m.toml", "p.json"])
    assert result.exit_code == 3
    assert "Traceback (most recent call last):" in result.stderr
    assert result.stderr.rstrip().endswith(f"{next((tmp_path / 'hanml').glob('*.log'))}")


def test_without_a_state_directory_the_log_goes_to_the_temporary_one(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    blocked = tmp_path / "a-file"
    blocked.write_text("", encoding="utf-8")
    monkeypatch.setenv("XDG_STATE_HOME", str(blocked))  # cannot hold a directory
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(pipeline, "show", broken)
    result = runner.invoke(app, ["show", "m.toml"])
    assert result.exit_code == 3
    (log,) = (tmp_path / "tmp").glob("hanml-internal-*.log")
    assert f"the log: {log}" in result.stderr


def test_a_user_error_raised_deep_down_is_not_an_internal_error(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def refused(*args: Any, **kwargs: Any) -> Any:
        raise fail("out.toml exists; not overwritten", "pass --force")

    monkeypatch.setattr(pipeline, "replan", refused)
    result = runner.invoke(app, ["replan", "m.toml", "e.toml", "-o", "out.toml"])
    assert result.exit_code == 1
    assert result.stderr == "error: out.toml exists; not overwritten\n  hint: pass --force\n"


def test_keyboard_interrupt(monkeypatch: pytest.MonkeyPatch) -> None:
    def interrupted(*args: Any, **kwargs: Any) -> Any:
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "plan", interrupted)
    result = runner.invoke(app, ["plan", "m.toml"])
    assert (result.exit_code, result.stderr) == (130, "interrupted\n")


def test_a_real_process_shows_no_traceback(tmp_path: Path) -> None:
    """End to end, in a process of its own: a bug deep in a job (the summary of `check`,
    broken here) reaches the terminal as one line, exit 3, and the log holds the rest."""
    code = (
        "import sys, toolchain.pipeline as p; p.summary = lambda model: {}['lost']; "
        "from toolchain.cli import main; sys.argv[0] = 'hanml'; main()"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, "check", *map(str, NATURAL)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={"PATH": "/usr/bin:/bin", "XDG_STATE_HOME": str(tmp_path), "PYTHONPATH": str(ROOT)},
    )
    assert proc.returncode == 3 and proc.stdout == ""
    assert proc.stderr.startswith("internal error: KeyError: 'lost' — this is a bug in hanml")
    assert "Traceback" not in proc.stderr and len(proc.stderr.splitlines()) == 1
    (log,) = (tmp_path / "hanml").glob("hanml-internal-*.log")
    assert "command: hanml check " in log.read_text(encoding="utf-8")


def test_a_writer_whose_text_does_not_read_back_is_an_internal_error(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """Fault injection in the real pipeline: the HDDL writer writes a domain that does not
    parse. That is hanml's bug, not the user's model: exit 3, the diagnostics in the log."""
    from toolchain.hddl import writer

    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    monkeypatch.setattr(writer, "write_domain", lambda *a, **k: "(define (domain d) (:bogus))\n")
    out = tmp_path / "out"
    result = runner.invoke(app, ["convert", *map(str, NATURAL), "--to", "hddl", "-o", str(out)])
    assert result.exit_code == 3 and not out.exists()
    assert result.stderr.startswith(
        "internal error: WriterBug: the converted HDDL does not check (1 error; the first: "
    )
    (log,) = (tmp_path / "state" / "hanml").glob("hanml-internal-*.log")
    text = log.read_text(encoding="utf-8")
    assert "<converted HDDL>:1:21: error: unknown domain section ':bogus'" in text
    assert "(define (domain d) (:bogus))" in text  # the line, quoted
