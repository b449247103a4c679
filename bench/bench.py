"""`make bench`: the paper's Table 1 measured here, side by side in one run.

For every reference step and three configurations it solves in anytime mode at the depth
bound the mission gives (repeated, medians reported): the natural model, the hand-made
optimized model, and ``hanml``, the natural model rewritten by ``hanml optimize``
(toolchain/reformulate, which knows nothing of CoHoMa), whose best plan is mapped back and
validated against the natural model. It records the time to the first plan, the time
the best plan first appeared, the time the search ended (optimality proven within the bound)
and the makespan. It then prints the natural/optimized and natural/hanml ratios per step
from those same runs,
the split of hanml's own overhead for the optimized model, the wall time of the whole
`hanml plan` command, and the throughput of our ANML parser against unified-planning's
ANMLReader on the same flat files.

    python -m bench.bench [--runs N] [--limit S] [--json] [--steps step1,step2]
                          [--models natural,optimized,hanml]
    python -m bench.bench --ipc [--limit 60]   # hanml optimize on the IPC 2020 corpus
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from datetime import date
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from toolchain import pipeline  # noqa: E402
from toolchain.anml.parser import parse_files, parse_sources  # noqa: E402
from toolchain.chronicles.check import check  # noqa: E402
from toolchain.render.cohoma import MODELS, depth_bound, render_model  # noqa: E402

STEPS = ("step1", "step2", "step3")
HANML = "hanml"
"""The natural model as ``hanml optimize`` rewrites it (a configuration, not a template)."""
CONFIGURATIONS = (*MODELS, HANML)
"""Every model of the templates, and the tool's rewrite of the natural one."""
PAPER = {  # Table 1 of the paper: seconds to the optimal plan (other hardware, older Aries)
    "natural": {"step1": 333.59, "step2": 328.25, "step3": 308.72},
    "optimized": {"step1": 13.61, "step2": 14.17, "step3": 9.19},
}


@dataclass
class Run:
    status: str  # optimal | solved | timeout | unsolvable | error
    makespan: float | None
    first: float | None  # seconds from the start of the solve
    best: float | None
    end: float  # the solve ended: optimality proven within the depth, or the limit hit
    overhead: dict[str, float] = field(default_factory=dict)
    valid: bool | None = None  # hanml: the mapped-back plan, in the natural model


def _mission(step: str) -> Path:
    return ROOT / "problems" / "cohoma" / f"{step}.toml"


def solve_once(step: str, model: str, limit: float, tight: tuple[str, ...] | None = None) -> Run:
    """One anytime solve at the mission's depth bound, with the overhead split (the route
    model: its own planning, :func:`route_once`); for :data:`HANML`, the natural model
    rewritten by ``hanml optimize``, its plan mapped back and validated against the natural
    model."""
    from toolchain.convert import convert
    from toolchain.reformulate import optimize
    from toolchain.solve import solve
    from toolchain.validate import check_plan

    if model == "route":
        return route_once(step, limit)

    marks: dict[str, float] = {}
    clock = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        marks[name] = now - clock
        clock = now

    mission = pipeline.load_mission(_mission(step))
    lap("mission")
    template = "natural" if model == HANML else model
    domain, problem = render_model(mission, template, str(_mission(step)), tight)  # type: ignore[arg-type]
    lap("render")
    parsed = parse_sources([("domain", domain), ("problem", problem)])
    lap("parse")
    assert not check(parsed)
    lap("check")
    optimization = None
    if model == HANML:
        optimization = optimize(parsed)
        lap("optimize")
    conversion = convert(optimization.model if optimization is not None else parsed)
    lap("convert")
    try:
        result = solve(conversion, mode="anytime", timeout=limit, max_depth=depth_bound(mission))
    except Exception as error:  # a crash is a measurement too
        lap("solve")
        return Run(f"error: {error}".splitlines()[0], None, None, None, marks["solve"], marks)
    lap("solve")
    improvements = result.improvements
    first = improvements[0][1] if improvements else None
    best = None
    if result.makespan is not None:
        best = next(t for m, t in improvements if m == result.makespan)
    makespan = float(result.makespan) if result.makespan is not None else None
    status = result.status + (" (limit)" if result.timed_out else "")
    valid = None
    if optimization is not None and result.plan is not None:
        valid = check_plan(parsed, optimization.map_back(result.plan)).valid
    return Run(status, makespan, first, best, result.elapsed, marks, valid)


def route_once(step: str, limit: float) -> Run:
    """The route model's planning (bounds, first plan, Aries unless the bounds prove it)."""
    from toolchain.pipeline.routing import plan_route

    started = time.monotonic()
    mission = pipeline.load_mission(_mission(step))
    run = plan_route(mission, _mission(step), mode="optimal", timeout=limit, started=started)
    end = time.monotonic() - started
    best = run.first_seconds
    result = run.result
    if result is not None and result.plan is not None and result.plan is run.plan:
        best = next(t for m, t in result.improvements if m == result.makespan)
    status = "optimal" if run.verdict.kind == "optimal" else run.verdict.words()
    return Run(status, float(run.plan.makespan), run.first_seconds, best, end)


def median(values: list[float | None]) -> float | None:
    known = [v for v in values if v is not None]
    return statistics.median(known) if known else None


def cli_wall_time(step: str) -> float:
    """The whole `hanml plan` command, interpreter start-up included."""
    hanml = Path(sys.executable).with_name("hanml")
    started = time.perf_counter()
    subprocess.run(
        [str(hanml), "plan", str(_mission(step)), "--quiet"],
        check=True,
        capture_output=True,
        text=True,
    )
    return time.perf_counter() - started


def parse_throughput(repeat: int = 5) -> dict[str, Any]:
    """Characters per second through our parser and through unified-planning's ANMLReader."""
    from unified_planning.io import ANMLReader

    corpus = Path(os.environ.get("HANML_CORPORA", ROOT.parent / "shared" / "corpora"))
    files = sorted((corpus / "up-anml").glob("*.anml"))
    if not files:
        return {"skipped": f"no corpus at {corpus}"}
    rejected = []  # files of its own test suite that UP's reader does not read
    for path in list(files):
        try:
            ANMLReader().parse_problem(str(path))
        except Exception:
            rejected.append(path.name)
            files.remove(path)
    size = sum(len(f.read_text()) for f in files)

    def timed(parse: Any) -> float:
        best = float("inf")
        for _ in range(repeat):
            started = time.perf_counter()
            for path in files:
                parse(path)
            best = min(best, time.perf_counter() - started)
        return best

    ours = timed(lambda p: parse_files([p]))
    theirs = timed(lambda p: ANMLReader().parse_problem(str(p)))
    return {
        "files": len(files),
        "characters": size,
        "hanml_s": ours,
        "up_s": theirs,
        "hanml_chars_per_s": size / ours,
        "up_chars_per_s": size / theirs,
        "speedup": theirs / ours,
        "up_rejects": rejected,
    }


def machine() -> dict[str, Any]:
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    from importlib.metadata import version

    return {
        "date": date.today().isoformat(),
        "cores": os.cpu_count(),
        "cpu": cpu,
        "python": platform.python_version(),
        "up_aries": version("up-aries"),
        "unified_planning": version("unified-planning"),
    }


def _fmt(value: float | None, unit: str = "s") -> str:
    return "—" if value is None else f"{value:.2f}{unit}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--limit", type=float, default=150.0, help="seconds per solve")
    parser.add_argument("--steps", default=",".join(STEPS))
    parser.add_argument("--models", default=",".join(CONFIGURATIONS))
    parser.add_argument("--json", action="store_true")
    parser.add_argument(
        "--ipc",
        action="store_true",
        help="instead: hanml optimize on the IPC 2020 corpus, before and after (bench/ipc.py)",
    )
    parser.add_argument(
        "--ablation",
        action="store_true",
        help="instead: the optimized model with each tightening switched off in turn",
    )
    parser.add_argument(
        "--render", metavar="JSON", help="instead: print a report saved with --json again"
    )
    args = parser.parse_args(argv)
    if args.render:
        saved = json.loads(Path(args.render).read_text(encoding="utf-8"))
        if "rows" in saved:  # a --ipc report
            from bench.ipc import render as render_ipc

            print(render_ipc(saved))
            return 0
        saved["ratios"] = compare(saved["table"])
        print(render(saved))
        return 0
    if args.ipc:
        from bench.ipc import sweep

        return sweep(60.0 if args.limit == parser.get_default("limit") else args.limit, args.json)
    if args.ablation:
        return ablation(args.steps.split(","), args.runs, args.limit, args.json)
    steps = args.steps.split(",")
    models = args.models.split(",")
    started = time.perf_counter()
    runs: dict[str, dict[str, list[Run]]] = {m: {s: [] for s in steps} for m in models}
    for _ in range(args.runs):  # interleaved, so drift hits every configuration alike
        for step in steps:
            for model in models:
                run = solve_once(step, model, args.limit)
                runs[model][step].append(run)
                valid = "" if run.valid is None else f", mapped back: valid={run.valid}"
                print(
                    f"  {model:9} {step}: {run.status}, makespan {run.makespan}, "
                    f"best at {_fmt(run.best)}, ended at {_fmt(run.end)}{valid}",
                    file=sys.stderr,
                    flush=True,
                )
    table: dict[str, dict[str, dict[str, Any]]] = {}
    for model in models:
        for step in steps:
            rs = runs[model][step]
            table.setdefault(model, {})[step] = {
                "status": sorted({r.status for r in rs}),
                "makespan": median([r.makespan for r in rs]),
                "first": median([r.first for r in rs]),
                "best": median([r.best for r in rs]),
                "proof": median([r.end for r in rs if r.status == "optimal"]),
                "end": median([r.end for r in rs]),
                "depth": depth_bound(pipeline.load_mission(_mission(step))),
                "valid": sorted({str(r.valid) for r in rs if r.valid is not None}),
                "runs": [asdict(r) for r in rs],
            }
    ratios = compare(table)
    overhead: dict[str, dict[str, float | None]] = {}
    for other in ("optimized", HANML):
        if other in models:
            every = [r for s in steps for r in runs[other][s]]
            keys = [k for k in every[0].overhead if k != "solve"] + ["solve"]
            overhead[other] = {k: median([r.overhead.get(k) for r in every]) for k in keys}
    wall = {step: cli_wall_time(step) for step in steps}
    throughput = parse_throughput()
    report = {
        "machine": machine(),
        "runs_per_configuration": args.runs,
        "limit_s": args.limit,
        "table": table,
        "ratios": ratios,
        "overhead": overhead,
        "cli_wall_s": wall,
        "parse": throughput,
        "paper": PAPER,
        "total_s": time.perf_counter() - started,
    }
    if args.json:
        print(json.dumps(report, indent=2, default=str))
    else:
        print(render(report))
    return 0


def ratio(nat: dict[str, Any], opt: dict[str, Any], key: str) -> tuple[float | None, bool]:
    """natural / other for ``key`` (first, best, end), and whether it is only a lower
    bound: the natural model hit the limit before it got there (no plan, a worse best
    plan, no proof), so its own time is at least the end of its search."""
    if not opt[key]:
        return None, False
    limited = any("limit" in s or s == "timeout" for s in nat["status"])
    if key == "first":
        reached = nat["first"] is not None
    elif key == "best":
        reached = nat["makespan"] is not None and nat["makespan"] <= opt["makespan"] + 1e-6
    else:
        reached = not limited
    if reached and nat[key]:
        return nat[key] / opt[key], False
    return nat["end"] / opt[key], True


def compare(table: dict[str, dict[str, dict[str, Any]]]) -> dict[str, Any]:
    """The ratios natural / optimized and natural / hanml per step, from the same runs."""
    out: dict[str, Any] = {}
    for other in ("optimized", HANML):
        if "natural" in table and other in table:
            for step, nat in table["natural"].items():
                cells = {}
                for key in ("first", "best", "end"):
                    value, bound = ratio(nat, table[other][step], key)
                    cells[key], cells[f"{key}_bound"] = value, bound
                out.setdefault(other, {})[step] = cells
    return out


def ablation(steps: list[str], runs: int, limit: float, as_json: bool) -> int:
    """The effect of each tightening of the optimized model (docs/model.md)."""
    from toolchain.render.cohoma import TIGHTENINGS

    configs: dict[str, tuple[str, ...]] = {"paper's optimized": (), "all tightenings": TIGHTENINGS}
    for name in TIGHTENINGS:
        configs[f"all but {name}"] = tuple(t for t in TIGHTENINGS if t != name)
    rows: dict[str, dict[str, Any]] = {}
    for label, tight in configs.items():
        for step in steps:
            rs = [solve_once(step, "optimized", limit, tight) for _ in range(runs)]
            rows.setdefault(label, {})[step] = {
                "makespan": median([r.makespan for r in rs]),
                "best": median([r.best for r in rs]),
                "end": median([r.end for r in rs]),
                "status": sorted({r.status for r in rs}),
            }
            print(f"  {label}, {step}: {rows[label][step]}", file=sys.stderr, flush=True)
    if as_json:
        print(json.dumps({"machine": machine(), "ablation": rows}, indent=2))
        return 0
    m = machine()
    print(f"ablation, {m['date']}, {m['cores']} cores, {m['cpu']}; {runs} runs, medians")
    print(f"{'configuration':34} " + " ".join(f"{s:>26}" for s in steps))
    for label, by_step in rows.items():
        cells = [
            f"{_fmt(r['makespan'], '')} best {_fmt(r['best'])} end {_fmt(r['end'])}"
            for r in by_step.values()
        ]
        print(f"{label:34} " + " ".join(f"{c:>26}" for c in cells))
    return 0


def render(report: dict[str, Any]) -> str:
    m = report["machine"]
    lines = [
        f"hanml bench, {m['date']}: {m['cores']} cores, {m['cpu']}; Python {m['python']}, "
        f"up-aries {m['up_aries']}, unified-planning {m['unified_planning']}",
        f"{report['runs_per_configuration']} runs per configuration (medians), anytime mode at "
        f"the mission's depth bound, {report['limit_s']:g} s limit per solve",
        "",
        f"{'model':10} {'step':6} {'depth':>5} {'makespan':>9} {'first plan':>11} "
        f"{'best plan':>10} {'proof':>8}  status",
    ]
    for model, steps in report["table"].items():
        for step, row in steps.items():
            valid = f"; mapped back: valid {'/'.join(row['valid'])}" if row["valid"] else ""
            lines.append(
                f"{model:10} {step:6} {row['depth']:>5} {_fmt(row['makespan'], ''):>9} "
                f"{_fmt(row['first']):>11} {_fmt(row['best']):>10} {_fmt(row['proof']):>8}  "
                f"{', '.join(row['status'])}{valid}"
            )
    for other, by_step in report["ratios"].items():
        title = f"natural / {other} (same runs)"
        lines += [
            "",
            f"{title:33} first plan   best plan   end of search  (≥: natural hit the limit)",
        ]
        for step, r in by_step.items():
            cells = [
                ("≥ " if r[f"{k}_bound"] else "") + _fmt(r[k], "x")
                for k in ("first", "best", "end")
            ]
            lines.append(f"  {step:32} {cells[0]:>10} {cells[1]:>11} {cells[2]:>15}")
    for other, split in report["overhead"].items():
        lines += ["", f"hanml's own time, {other} (median per run):"]
        lines.append("  " + ", ".join(f"{k} {_fmt(v)}" for k, v in split.items()))
    lines += ["", "`hanml plan STEP` wall time (start-up included):"]
    lines.append("  " + ", ".join(f"{s} {_fmt(t)}" for s, t in report["cli_wall_s"].items()))
    p = report["parse"]
    lines += [""]
    if "skipped" in p:
        lines.append(f"parse throughput: skipped ({p['skipped']})")
    else:
        lines.append(
            f"parse throughput on {p['files']} UP corpus files ({p['characters']} chars): "
            f"hanml {p['hanml_chars_per_s'] / 1000:.0f}k chars/s, UP ANMLReader "
            f"{p['up_chars_per_s'] / 1000:.0f}k chars/s: {p['speedup']:.1f}x"
        )
        if p["up_rejects"]:
            lines.append(f"  (UP's reader rejects, left out: {', '.join(p['up_rejects'])})")
    lines += ["", f"total {report['total_s']:.0f} s"]
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
