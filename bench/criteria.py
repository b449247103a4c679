"""`make bench`, the second criterion: what minimizing the robot distance after the makespan
(the reference missions' ``minimize = ["makespan", "robot_distance"]``) costs and gives,
measured side by side in one run. For each step and model, the mission is planned twice,
one solve at a time: without its second criterion (the makespan alone), then as shipped.
It prints each plan's makespan and robot distance, whether each is proven, the time of
the whole planning, and the time of the second criterion's solve.

    python -m bench.criteria [--steps step1,step2,step3] [--models route,optimized]
                             [--limit S] [--json]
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
from toolchain.objective import Distances  # noqa: E402

STEPS = ("step1", "step2", "step3")
MODELS = ("route", "optimized")


def makespan_only(mission: Path, directory: Path) -> Path:
    """A copy of ``mission`` without its ``minimize`` line (the makespan alone)."""
    lines = mission.read_text(encoding="utf-8").splitlines()
    kept = [line for line in lines if not line.startswith("minimize =")]
    path = directory / mission.name
    path.write_text("\n".join(kept) + "\n", encoding="utf-8")
    return path


def measure(mission: Path, model: str, limit: float) -> dict[str, Any]:
    """One planning: its operator makespan, robot distance, what is proven, and times."""
    started = time.perf_counter()
    job = pipeline.plan([mission], model=model, timeout=limit)
    seconds = time.perf_counter() - started
    loaded = pipeline.load_mission(mission)
    distance = Distances(loaded, complete=model != "natural").value("robot_distance", job.plan)
    further = job.criteria[1] if len(job.criteria) > 1 else None
    proven = job.operator.info.get("status") == "optimal"
    return {
        "makespan": float(job.operator.makespan),
        "makespan_proven": proven,
        "robot_distance_m": float(distance * loaded.units.length),
        "distance_proven": further.proven if further is not None else None,
        "distance_verdict": further.optimality if further is not None else None,
        "seconds": seconds,
        "second_solve_s": further.seconds if further is not None else None,
    }


def run(steps: list[str], models: list[str], limit: float) -> dict[str, Any]:
    load = [round(x, 2) for x in os.getloadavg()]
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        for step in steps:
            shipped = ROOT / "problems" / "cohoma" / f"{step}.toml"
            alone = makespan_only(shipped, Path(scratch))
            for model in models:
                first = measure(alone, model, limit)
                both = measure(shipped, model, 2 * limit)
                rows.append({"step": step, "model": model, "alone": first, "shipped": both})
                print(f"  {model:9} {step}: {first} / {both}", file=sys.stderr, flush=True)
    return {"machine": machine(), "load": load, "limit_s": limit, "rows": rows}


def _s(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f}s"


def render(report: dict[str, Any]) -> str:
    m = report["machine"]
    lines = [
        "the second criterion (robot distance, the makespan held), side by side in one run",
        f"machine: {m.get('cpu', '?')} ({m.get('cores')} cores), {m.get('date')}, load at start "
        f"{report.get('load')}; limit "
        f"{report['limit_s']:g} s per criterion",
        f"  {'model':9} {'step':6} {'makespan':>13} {'robot distance':>16} {'time':>15} "
        f"{'2nd solve':>9}  distance proven",
    ]
    for row in report["rows"]:
        a, b = row["alone"], row["shipped"]
        span = f"{a['makespan']:g} -> {b['makespan']:g}"
        dist = f"{a['robot_distance_m']:g} -> {b['robot_distance_m']:g} m"
        times = f"{_s(a['seconds'])} -> {_s(b['seconds'])}"
        lines.append(
            f"  {row['model']:9} {row['step']:6} {span:>13} {dist:>16} {times:>15} "
            f"{_s(b['second_solve_s']):>9}  {b['distance_proven']}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", default=",".join(STEPS))
    parser.add_argument("--models", default=",".join(MODELS))
    parser.add_argument("--limit", type=float, default=60.0, help="seconds per criterion")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    report = run(args.steps.split(","), args.models.split(","), args.limit)
    print(json.dumps(report, indent=2) if args.json else render(report))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
