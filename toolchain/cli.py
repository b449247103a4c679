"""The `hanml` command line: a thin typer layer over toolchain.pipeline."""

from __future__ import annotations

import math
import os
import signal
import sys
import tempfile
import time
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from fractions import Fraction
from functools import wraps
from pathlib import Path
from typing import Annotated, Any, ParamSpec, TypeVar

import typer
from typer.core import TyperCommand, TyperGroup

from toolchain import __version__, pipeline
from toolchain.diagnostics import HanmlError, render_all

STARTED = time.monotonic()
"""When the command started (set again by every invocation): ``plan --timeout`` counts from
here, reading included."""

EXIT_CODES = (
    "Exit codes: 0 done; 1 bad input (a positioned error), or an invalid plan (validate); "
    "2 a usage error (an unknown option); 3 an internal error (a bug in hanml: the message "
    "names a log); 4 no plan exists (within the depth bound; for FAPE files: in hanml's "
    "encoding); 5 no plan found within the time limit (or the route model's search limits); "
    "6 Aries crashed; 7 Aries refused the problem; 8 the planner's plan failed "
    "the independent validator; 130 interrupted (Ctrl-C); 129, 143 ended by SIGHUP, SIGTERM "
    "(Aries ends with hanml)."
)


def _plain_flags(command: TyperCommand | TyperGroup, ctx: Any) -> None:
    """Flags take no value: typer would print ``<bool>`` beside them in --help."""
    for param in command.get_params(ctx):
        if getattr(param, "is_flag", False) and param.metavar is None:
            param.metavar = ""


class _Command(TyperCommand):
    def format_help(self, ctx: Any, formatter: Any) -> None:
        _plain_flags(self, ctx)
        super().format_help(ctx, formatter)


class _Group(TyperGroup):
    def format_help(self, ctx: Any, formatter: Any) -> None:
        _plain_flags(self, ctx)
        super().format_help(ctx, formatter)


app = typer.Typer(
    name="hanml",
    help="Hierarchical temporal planning: ANML with hierarchy, chronicles and Aries.",
    epilog=EXIT_CODES,
    cls=_Group,
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)

P = ParamSpec("P")
R = TypeVar("R")

Files = Annotated[list[Path], typer.Argument(help="Files read together, in order.")]


def _err(text: str) -> None:
    print(text, file=sys.stderr)


def _emit(outcome: pipeline.Outcome) -> None:
    """Print what a job says (stdout, then stderr) and exit with its code."""
    sys.stdout.write(outcome.out)
    sys.stderr.write(outcome.err)
    if outcome.code:
        raise typer.Exit(outcome.code)


EXIT_INTERNAL = 3
"""A bug in hanml (never the user's input): a short message and a log file that it names."""


def log_directory() -> Path:
    """Where internal-error logs go: $XDG_STATE_HOME/hanml, else the temporary directory."""
    state = os.environ.get("XDG_STATE_HOME")
    return Path(state) / "hanml" if state else Path(tempfile.gettempdir())


def write_internal_log(error: BaseException) -> Path | None:
    """The traceback and what ran, in a new ``hanml-internal-*.log``; None if none can be
    written."""
    import platform
    import time

    report = "".join(
        [
            f"hanml {__version__} internal error, {time.strftime('%Y-%m-%d %H:%M:%S %z')}\n",
            f"command: {' '.join(sys.argv)}\n",
            f"python {platform.python_version()} on {platform.platform()}\n\n",
            *traceback.format_exception(error),
        ]
    )
    for directory in dict.fromkeys([log_directory(), Path(tempfile.gettempdir())]):
        try:
            directory.mkdir(parents=True, exist_ok=True)
            fd, name = tempfile.mkstemp(prefix="hanml-internal-", suffix=".log", dir=directory)
            with os.fdopen(fd, "w", encoding="utf-8") as handle:
                handle.write(report)
            return Path(name)
        except OSError:
            continue
    return None


def _internal_error(error: Exception) -> None:
    """A bug of ours: a short message on stderr, the traceback in a log it names (on screen
    only with HANML_DEBUG, or when no log can be written)."""
    log = write_internal_log(error)
    if os.environ.get("HANML_DEBUG") or log is None:
        traceback.print_exception(error, file=sys.stderr)
    said = str(error).strip().splitlines()
    what = type(error).__name__ + (f": {said[0][:200]}" if said else "")
    where = f"the log: {log}" if log is not None else "the traceback above (no log was written)"
    _err(f"internal error: {what} — this is a bug in hanml; please report it with {where}")


class Terminated(BaseException):
    """SIGTERM or SIGHUP, raised in the main thread so that every ``finally`` runs (the Aries
    process is ended; temporary files are removed)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _terminate(signum: int, frame: object) -> None:
    raise Terminated(signum)


def guarded(func: Callable[P, R]) -> Callable[P, R]:
    """Turn every failure into a message and an exit code: never a traceback."""

    @wraps(func)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return func(*args, **kwargs)
        except HanmlError as error:
            _err(render_all(error.diagnostics))
            raise typer.Exit(error.exit_code) from None
        except typer.Exit:
            raise
        except KeyboardInterrupt:
            _err("interrupted")
            raise typer.Exit(130) from None
        except Terminated as ended:
            _err(f"ended by {signal.Signals(ended.signum).name}")
            raise typer.Exit(128 + ended.signum) from None
        except Exception as error:  # a bug of ours: say so, briefly, and keep the traceback
            _internal_error(error)
            raise typer.Exit(EXIT_INTERNAL) from None

    return wrapper


ModelOpt = Annotated[
    str | None,
    typer.Option(
        "--model",
        "-m",
        metavar="MODEL",
        show_default=False,
        help="For a mission: natural, optimized or route (default: route, or optimized where "
        "the route model cannot plan the mission, with a note saying why).",
    ),
]


@app.callback(invoke_without_command=True)
def _root(
    version: Annotated[bool, typer.Option("--version", help="Print the version.")] = False,
) -> None:
    global STARTED
    STARTED = time.monotonic()
    if version:
        print(f"hanml {__version__}")
        raise typer.Exit(0)


@app.command(cls=_Command)
@guarded
def check(files: Files) -> None:
    """Parse and check FILES (a domain, then a problem); print a summary or the errors."""
    model = pipeline.load(files)
    print(f"ok: {pipeline.summary(model)}")


@app.command(cls=_Command)
@guarded
def fmt(
    files: Files,
    check_only: Annotated[
        bool, typer.Option("--check", help="Only report files that would change (exit 1).")
    ] = False,
    diff: Annotated[bool, typer.Option("--diff", help="Print what would change.")] = False,
    write: Annotated[bool, typer.Option("--write", help="Rewrite the files in place.")] = False,
) -> None:
    """Lay FILES out again, keeping every comment and the order of everything: print them
    (or check, show the diff, or rewrite them)."""
    _emit(pipeline.fmt(files, check=check_only, write=write, diff=diff))


@app.command(cls=_Command)
@guarded
def dump(files: Files) -> None:
    """Print every chronicle of FILES in the paper's layout."""
    sys.stdout.write(pipeline.dump(pipeline.load(files)))


@app.command(cls=_Command)
@guarded
def render(
    mission: Annotated[Path, typer.Argument(help="The mission (TOML).")],
    model: ModelOpt = None,
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory.")] = Path("out"),
    force: Annotated[
        bool, typer.Option("--force", help="Overwrite files that were edited by hand.")
    ] = False,
) -> None:
    """Render a mission into OUT/domain.anml and OUT/problem.anml."""
    chosen = pipeline.render_model(mission, model)
    if chosen.note is not None:
        _err(f"note: {chosen.note}")
    written = pipeline.render(mission, chosen.name, out, force)
    for path in written:
        _err(f"wrote {path}")
    if not written:
        _err(f"{out}/domain.anml and {out}/problem.anml are up to date")


class _Live:
    """What the progress line says: the best makespan so far and the lower bound."""

    def __init__(self, show: Callable[[str], None]) -> None:
        self.show = show
        self.best: Fraction | None = None
        self.lower: Fraction | None = None

    def plan(self, makespan: Fraction, elapsed: float) -> None:
        self.best = makespan
        self._say()

    def bound(self, lower: Fraction) -> None:
        self.lower = lower
        self._say()

    def _say(self) -> None:
        text = "solving with Aries"
        text += ", no plan yet" if self.best is None else f", best makespan {float(self.best):g}"
        if self.lower is not None:
            text += f", lower bound {float(self.lower):g}"
        self.show(text)


@contextmanager
def _progress(enabled: bool) -> Iterator[_Live | None]:
    """A live line on stderr (elapsed time, best makespan so far, lower bound) while Aries
    works."""
    if not enabled:
        yield None
        return
    from rich.console import Console
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    console = Console(stderr=True)
    with Progress(
        SpinnerColumn(),
        TextColumn("{task.description}"),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    ) as progress:
        task = progress.add_task("solving with Aries, no plan yet", total=None)
        # refreshed at each news, not only by the 10 Hz timer: a short search shows it too
        yield _Live(lambda text: progress.update(task, description=text, refresh=True))


def _refuse(option: str, value: object, rule: str) -> None:
    raise HanmlError(f"{option} {value}: {rule}")


MAX_TIMEOUT = 1_000_000.0
"""Seconds (11.6 days): more is surely a typo, and the timer cannot take an unbounded wait."""
MAX_DEPTH = 10_000
"""Decomposition levels (each costs Aries 3 to 10 times the one before)."""
MODES = ("first", "optimal", "anytime")


def check_plan_options(
    *, mode: str, timeout: float | None, max_depth: int | None, model: str | None = None
) -> None:
    """The solving options, checked before anything is read (exit 1)."""
    if mode not in MODES:
        _refuse("--mode", repr(mode), f"choose {', '.join(MODES[:-1])} or {MODES[-1]}")
    if model is not None:
        pipeline.model_name(model)
    if timeout is not None and not (math.isfinite(timeout) and 0 < timeout <= MAX_TIMEOUT):
        _refuse(
            "--timeout",
            f"{timeout:g}",
            f"a number of seconds above 0 and at most {MAX_TIMEOUT:.0f}, counted from the "
            "start of the command",
        )
    if max_depth is not None and not 0 <= max_depth <= MAX_DEPTH:
        _refuse("--max-depth", max_depth, f"a whole number from 0 to {MAX_DEPTH}")


ModeOpt = Annotated[
    str,
    typer.Option(
        "--mode",
        metavar="MODE",
        help="first, optimal (within --max-depth) or anytime (improving plans until the "
        "search is complete or the time is up).",
    ),
]
TimeoutOpt = Annotated[
    float | None,
    typer.Option(
        "--timeout",
        metavar="SECONDS",
        show_default=False,
        help="Wall-clock seconds for the whole command (default 30), reading included; "
        "hanml ends Aries at most 1 s after (then validates and prints). The search ends "
        "sooner when it is complete: a proof, an exhausted depth bound, or an untimed plan.",
    ),
]
DepthOpt = Annotated[
    int | None,
    typer.Option(
        "--max-depth",
        metavar="DEPTH",
        help="Decomposition depth bound (default for a mission: its own).",
    ),
]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="No progress line.")]
RawOpt = Annotated[bool, typer.Option("--raw", help="The planner's full plan (--format raw).")]
JsonOpt = Annotated[bool, typer.Option("--json", help="The HMI's JSON document (--format json).")]


def _solve_and_print(
    inputs: list[Path],
    *,
    model: str | None,
    mode: str,
    timeout: float | None,
    max_depth: int | None,
    quiet: bool,
    output_format: str,
    optimize: bool = False,
    previous: Path | None = None,
) -> None:
    """Plan, and print what the pipeline says of the plan (``pipeline.plan_output``)."""
    extra: dict[str, Any] = {"optimize": True} if optimize else {}
    if previous is not None:
        from toolchain.document import read_plan

        extra["previous"] = read_plan(previous).plan
    with _progress(not quiet and sys.stderr.isatty()) as live:
        job = pipeline.plan(
            inputs,
            model=model,
            mode=mode,
            timeout=timeout,
            max_depth=max_depth,
            started=STARTED,
            on_plan=None if live is None else live.plan,
            on_bound=None if live is None else live.bound,
            **extra,
        )
    _emit(pipeline.plan_output(job, output_format))


@app.command(cls=_Command, epilog=EXIT_CODES)
@guarded
def plan(
    inputs: Annotated[
        list[Path], typer.Argument(help="MISSION.toml, or DOMAIN PROBLEM planning files.")
    ],
    model: ModelOpt = None,
    mode: ModeOpt = "anytime",
    timeout: TimeoutOpt = None,
    max_depth: DepthOpt = None,
    as_json: JsonOpt = False,
    raw: RawOpt = False,
    quiet: QuietOpt = False,
    output_format: Annotated[
        str | None,
        typer.Option(
            "--format",
            help="text, json, raw, or ipc (the IPC 2020 hierarchical plan format).",
        ),
    ] = None,
    optimize: Annotated[
        bool,
        typer.Option(
            "--optimize",
            help="Solve the model hanml optimize gives, map the plan back, validate it here "
            "(a mission: its optimized model unless --model says otherwise).",
        ),
    ] = False,
) -> None:
    """Solve a mission (or planning files) with Aries and print the operator plan."""
    check_plan_options(mode=mode, timeout=timeout, max_depth=max_depth, model=model)
    chosen = pipeline.output_format(output_format, json=as_json, raw=raw)
    _solve_and_print(
        inputs,
        model=model,
        mode=mode,
        timeout=timeout,
        max_depth=max_depth,
        quiet=quiet,
        output_format=chosen,
        optimize=optimize,
    )


@app.command(cls=_Command)
@guarded
def optimize(
    inputs: Files,
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory.")],
    only: Annotated[
        str | None,
        typer.Option("--only", help="Comma-separated transformations to run (default: all)."),
    ] = None,
    explain: Annotated[
        bool, typer.Option("--explain", help="List each transformation: applied where, or why not.")
    ] = False,
    source: Annotated[
        str | None, typer.Option("--from", help="The inputs' language (default: by suffix).")
    ] = None,
    force: Annotated[
        bool, typer.Option("--force", help="Overwrite existing files in OUT.")
    ] = False,
) -> None:
    """Rewrite a domain (and problem) with the paper's optimizations, into OUT/domain.EXT
    (and OUT/problem.EXT), in the inputs' language."""
    job = pipeline.optimize_files(inputs, out, only=only, source=source, force=force)
    if explain:
        sys.stdout.write(pipeline.explanation(job.optimization))
    for path in job.written:
        _err(f"wrote {path}")
    if not job.written:
        _err(f"the files in {out} are up to date")
    applied = ", ".join(job.optimization.applied) or "none"
    _err(f"applied: {applied}")


@app.command()
@guarded
def convert(
    inputs: Files,
    to: Annotated[str, typer.Option("--to", help="The language to write: anml or hddl.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory.")],
    source: Annotated[
        str | None,
        typer.Option("--from", help="The inputs' language (default: by suffix)."),
    ] = None,
    force: Annotated[
        bool, typer.Option("--force", help="Overwrite existing files in OUT.")
    ] = False,
    object_fluents: Annotated[
        str | None,
        typer.Option(
            "--object-fluents",
            help="HDDL: predicates or functions (default: functions from HDDL, else predicates).",
        ),
    ] = None,
) -> None:
    """Translate a domain (and a problem) between ANML and HDDL: OUT/domain.EXT, OUT/problem.EXT."""
    written = pipeline.convert_files(
        inputs, to, out, source=source, force=force, object_fluents=object_fluents
    )
    for path in written:
        _err(f"wrote {path}")
    if not written:
        _err(f"the files in {out} are up to date")


def _report_next(job: pipeline.NextMission) -> None:
    for line in job.changes:
        _err(f"  {line}")
    for line in job.notes:
        _err(f"note: {line}")
    _err(f"wrote {job.path} ({job.mission.name})")


NextOut = Annotated[Path, typer.Option("--out", "-o", help="The next mission (a new file).")]
NextName = Annotated[
    str | None, typer.Option("--name", help="The next mission's name (default: step N+1).")
]
OverwriteNext = Annotated[
    bool,
    typer.Option("--force", help="Overwrite an existing -o file (never an input)."),
]


@app.command(cls=_Command)
@guarded
def replan(
    mission: Annotated[Path, typer.Argument(help="The mission the last plan was made for.")],
    events: Annotated[Path, typer.Argument(help="The events the operator validated (TOML).")],
    out: NextOut,
    name: NextName = None,
    force: OverwriteNext = False,
    then_plan: Annotated[
        bool,
        typer.Option("--plan", help="Then plan the next mission and print the plan."),
    ] = False,
    previous: Annotated[
        Path | None,
        typer.Option(
            "--previous",
            help="With --plan: the plan made for MISSION (hanml plan --json); the new plan "
            "keeps its robots' jobs where the makespan allows.",
        ),
    ] = None,
    model: ModelOpt = None,
    mode: ModeOpt = "anytime",
    timeout: TimeoutOpt = None,
    max_depth: DepthOpt = None,
    as_json: Annotated[
        bool,
        typer.Option("--json", help="With --plan: the JSON document (--format json)."),
    ] = False,
    quiet: QuietOpt = False,
    output_format: Annotated[
        str | None, typer.Option("--format", help="With --plan: text, json, raw or ipc.")
    ] = None,
) -> None:
    """Apply EVENTS to MISSION and write the next mission (and plan it with --plan)."""
    check_plan_options(mode=mode, timeout=timeout, max_depth=max_depth, model=model)
    chosen = pipeline.output_format(output_format, json=as_json)
    if previous is not None and not then_plan:
        raise HanmlError("--previous gives the plan to keep: it needs --plan")
    job = pipeline.replan(mission, events, out, name=name, force=force)
    _report_next(job)
    if then_plan:
        _solve_and_print(
            [job.path],
            model=model,
            mode=mode,
            timeout=timeout,
            max_depth=max_depth,
            quiet=quiet,
            output_format=chosen,
            previous=previous,
        )


@app.command(cls=_Command)
@guarded
def advance(
    mission: Annotated[Path, typer.Argument(help="The mission the plan was made for.")],
    plan_json: Annotated[Path, typer.Argument(help="The plan: `hanml plan --json` output.")],
    until: Annotated[float, typer.Option("--until", help="Minutes from the plan's start (≥ 0).")],
    out: NextOut,
    name: Annotated[
        str | None, typer.Option("--name", help="A new name (default: the mission's).")
    ] = None,
    force: OverwriteNext = False,
) -> None:
    """Write the mission's state once the plan has run until minute T (--until)."""
    _report_next(pipeline.advance(mission, plan_json, until, out, name=name, force=force))


@app.command(cls=_Command)
@guarded
def show(
    mission: Annotated[Path, typer.Argument(help="The mission (TOML).")],
    plan_json: Annotated[
        Path | None, typer.Argument(help="Its plan: what 'hanml plan --json' prints.")
    ] = None,
    out: Annotated[
        Path, typer.Option("--out", "-o", help="The report: .html (a page) or .svg.")
    ] = Path("report.html"),
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing -o file.")] = False,
) -> None:
    """Draw the mission's map (and the plan's timelines) into a self-contained report."""
    _err(f"wrote {pipeline.show(mission, plan_json, out, force)}")


@app.command(cls=_Command)
@guarded
def validate(
    inputs: Annotated[
        list[Path],
        typer.Argument(help="MISSION.toml PLAN, or DOMAIN PROBLEM PLAN (PLAN: JSON or text)."),
    ],
    model: Annotated[
        str | None,
        typer.Option("--model", "-m", help="For a mission: the model (default: the plan's)."),
    ] = None,
    show_all: Annotated[bool, typer.Option("--all", help="Print every violation.")] = False,
) -> None:
    """Check a plan independently of the planner: exit 0 when valid, 1 when not."""
    _emit(pipeline.validate(inputs, model, show_all))


def main() -> None:
    for name in ("SIGTERM", "SIGHUP"):
        number = getattr(signal, name, None)
        if number is not None:
            signal.signal(number, _terminate)
    app()


if __name__ == "__main__":
    main()
