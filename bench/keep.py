"""`make bench`, replanning that keeps what works: on each case (a mission, the plan made
for it, and what happened since), the next mission is planned twice, one solve at a time:
afresh, and with the previous plan (`hanml replan --plan --previous`, its robots' jobs kept
where the makespan allows). It prints each plan's makespan, the jobs changed from the
previous plan (new jobs, or jobs given to another robot), and the time of the changes'
solve. Cases: the reference events (step 1's plan then events2, step 2's plan then
events3), and generated ones: step 1 with a second UAV, the previous plan giving the air
explorations to uav2 (an operator's edit), advanced along that plan by 0, 2, 4 and 6
minutes (`hanml advance`).

    python -m bench.keep [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.bench import machine  # noqa: E402
from toolchain import pipeline  # noqa: E402
from toolchain.document import read_plan  # noqa: E402
from toolchain.objective import Distances, kept_jobs  # noqa: E402

STEPS = ROOT / "problems" / "cohoma"


def _write_plan(job: pipeline.PlanJob, path: Path, swap: bool = False) -> Path:
    text = pipeline.plan_text(job, "json")
    if swap:  # the operator gave uav1's jobs to uav2
        text = text.replace("uav1", "uavX").replace("uav2", "uav1").replace("uavX", "uav2")
    path.write_text(text, encoding="utf-8")
    return path


def case(name: str, mission: Path, previous_json: Path) -> dict[str, Any]:
    previous = read_plan(previous_json).plan
    loaded = pipeline.load_mission(mission)
    kept = kept_jobs(loaded, previous)
    count = Distances(loaded, complete=True, kept=kept)
    fresh = pipeline.plan([mission])
    started = time.perf_counter()
    keeping = pipeline.plan([mission], previous=previous)
    seconds = time.perf_counter() - started
    changes = next(c for c in keeping.criteria if c.criterion == "changes")
    return {
        "case": name,
        "jobs_to_keep": len(kept),
        "fresh_makespan": float(fresh.operator.makespan),
        "fresh_changes": int(count.value("changes", fresh.plan)),
        "kept_makespan": float(keeping.operator.makespan),
        "kept_changes": int(changes.value),
        "proven": changes.proven,
        "verdict": changes.optimality,
        "changes_solve_s": changes.seconds,
        "planning_s": seconds,
    }


def run() -> dict[str, Any]:
    load = [round(x, 2) for x in os.getloadavg()]
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        tmp = Path(scratch)
        step1 = _write_plan(pipeline.plan([STEPS / "step1.toml"]), tmp / "step1.json")
        rows.append(case("events2 (step 1's plan)", STEPS / "step2.toml", step1))
        step2 = _write_plan(pipeline.plan([STEPS / "step2.toml"]), tmp / "step2.json")
        rows.append(case("events3 (step 2's plan)", STEPS / "step3.toml", step2))
        text = (STEPS / "step1.toml").read_text(encoding="utf-8")
        uav1 = '{ name = "uav1", kind = "UAV", at = "L1" },'
        two = tmp / "two.toml"
        two.write_text(text.replace(uav1, uav1 + '\n  { name = "uav2", kind = "UAV", at = "L1" },'))
        edited = _write_plan(pipeline.plan([two]), tmp / "two.json", swap=True)
        for minute in (0, 2, 4, 6):
            after = tmp / f"two-{minute}.toml"
            pipeline.advance(two, edited, minute, after, force=True)
            rows.append(case(f"two UAVs, advanced {minute} min", after, edited))
            print(f"  {rows[-1]}", file=sys.stderr, flush=True)
    return {"machine": machine(), "load": load, "rows": rows}


def render(report: dict[str, Any]) -> str:
    m = report["machine"]
    rows = report["rows"]
    changed = sum(1 for r in rows if r["kept_makespan"] != r["fresh_makespan"])
    lines = [
        "replanning that keeps what works (the changes minimized after the makespan)",
        f"machine: {m.get('cpu', '?')} ({m.get('cores')} cores), {m.get('date')}, load at "
        f"start {report['load']}",
        f"  {'case':34} {'to keep':>7} {'makespan':>13} {'changes':>9} {'solve':>7}  proven",
    ]
    for r in rows:
        span = f"{r['fresh_makespan']:g} -> {r['kept_makespan']:g}"
        moved = f"{r['fresh_changes']} -> {r['kept_changes']}"
        solve = "-" if r["changes_solve_s"] is None else f"{r['changes_solve_s']:.1f}s"
        lines.append(
            f"  {r['case']:34} {r['jobs_to_keep']:>7} {span:>13} {moved:>9} {solve:>7}  "
            f"{r['proven']}"
        )
    lines.append(f"the makespan changed in {changed} of {len(rows)} cases")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    report = run()
    print(json.dumps(report, indent=2) if args.json else render(report))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
