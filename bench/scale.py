"""The scale table of `make bench`: generated arenas planned with each model, one solve at
a time, each within a time limit. For every run: the time to the first plan, to the best
plan and to the proof, the makespan, the lower bound and the gap, and whether the run hit
its limit.

    python -m bench.scale [--limit S] [--paper-limit S] [--models route,route-aries,...]
                          [--sizes 6x6,8x8] [--families together,scatter] [--seeds 1,2,3] [--json]

Three families of arenas:

* ``together`` (bench/arena.py): a perturbed grid, the fleet with the humans at the start,
  exploring as fast as it moves;
* ``spread-slow`` (bench/arena.py): the same grid, the fleet spread over the corners,
  exploring at 4 min per 100 m (slower than the humans walk);
* ``scatter`` (bench/scatter.py, designed apart): random points joined by their Gabriel
  graph, as many places as the W×H grid, robots as slow as the humans or slower, 1–2 groups,
  jammers; one arena per seed.

Models: ``route`` (the default: the route scheduler, then Aries if it proves nothing),
``route-aries`` (Aries alone: the scheduler's ablation), ``route-nosym`` (Aries alone without
symmetry breaking: that one's ablation), all measured in the same run, and the paper's
``optimized`` and ``natural`` (anytime at the mission's depth bound, their own
``--paper-limit``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass
from fractions import Fraction
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.arena import arena  # noqa: E402
from bench.bench import machine  # noqa: E402
from bench.scatter import scatter  # noqa: E402
from toolchain.mission import Mission  # noqa: E402

SIZES = {  # W×H: (UAVs, UGVs, traps)
    "4x4": (1, 1, 2),
    "5x5": (2, 2, 3),
    "6x6": (3, 6, 4),
    "8x8": (3, 6, 4),
}
FAMILIES = {
    "together": {},
    "spread-slow": {"spread": True, "explore_pace": Fraction(4)},
    "scatter": None,  # bench/scatter.py
}
MODELS = ("route", "route-aries", "route-nosym", "optimized", "natural")
ROUTE_MODELS = ("route", "route-aries", "route-nosym")


@dataclass
class Row:
    arena: str
    family: str
    model: str
    verdict: str
    makespan: float | None
    lower_bound: float | None
    first: float | None  # seconds from the start of planning (rendering included)
    best: float | None
    proof: float | None
    limit_hit: bool
    load: float

    @property
    def gap(self) -> float | None:
        if self.makespan is None or not self.lower_bound:
            return None
        return (self.makespan - self.lower_bound) / self.lower_bound


def _load() -> float:
    with open("/proc/loadavg", encoding="ascii") as f:
        return float(f.read().split()[0])


def route_row(mission: Mission, name: str, family: str, limit: float, model: str) -> Row:
    """``route`` (the route scheduler, then Aries), ``route-aries`` (Aries alone) or
    ``route-nosym`` (Aries alone, no symmetry breaking)."""
    from toolchain.pipeline.routing import plan_route

    started = time.monotonic()
    load = _load()
    run = plan_route(
        mission,
        name,
        mode="optimal",
        timeout=limit,
        started=started,
        symmetry=model != "route-nosym",
        scheduler=model == "route",
    )
    verdict = run.verdict
    result = run.result
    return Row(
        name,
        family,
        model,
        verdict.words(mission.units.time),
        float(run.plan.makespan),
        float(verdict.lower_bound),
        run.first_seconds,
        run.first_seconds if run.best_seconds is None else run.best_seconds,
        run.proof_seconds,
        bool(result is not None and result.timed_out),
        load,
    )


def paper_row(mission: Mission, name: str, family: str, model: str, limit: float) -> Row:
    """A paper model, anytime at the mission's depth bound (it gives no lower bound)."""
    from toolchain.convert import convert
    from toolchain.pipeline.planning import rendered
    from toolchain.render.cohoma import depth_bound
    from toolchain.solve import solve

    started = time.monotonic()
    load = _load()
    try:
        conversion = convert(rendered(mission, Path(name), model)[2])
        result = solve(
            conversion,
            mode="anytime",
            timeout=limit,
            max_depth=depth_bound(mission),
            started=started,
        )
    except Exception as error:  # a crash is a measurement too
        message = str(error).splitlines()[0][:60]
        return Row(name, family, model, f"error: {message}", *(None,) * 5, False, load)
    first = result.improvements[0][1] if result.improvements else None
    best = None
    if result.makespan is not None:
        best = next(t for m, t in result.improvements if m == result.makespan)
    verdict = {
        "optimal": f"optimal within depth {result.depth}",
        "solved": "best found",
        "timeout": "no plan",
        "unsolvable": "no plan within the depth",
    }[result.status]
    return Row(
        name,
        family,
        model,
        verdict,
        None if result.makespan is None else float(result.makespan),
        None,
        first,
        best,
        result.elapsed if result.status == "optimal" else None,
        result.timed_out,
        load,
    )


def arenas(sizes: str, families: str, seeds: str) -> list[tuple[str, str, Mission]]:
    """(name, family, mission) for each size and family: the grid families at the first
    seed, the scatter family at every seed."""
    out = []
    seed_list = [int(x) for x in seeds.split(",")]
    for size in sizes.split(","):
        width, height = (int(x) for x in size.split("x"))
        uavs, ugvs, traps = SIZES.get(size, (3, 6, 4))
        for family in families.split(","):
            if FAMILIES[family] is None:
                for seed in seed_list:
                    mission = scatter(width * height, uavs=uavs, ugvs=ugvs, traps=traps, seed=seed)
                    name = f"{width * height} places {uavs}+{ugvs} s{seed}"
                    out.append((name, family, mission))
                continue
            mission = arena(
                width, height, uavs=uavs, ugvs=ugvs, traps=traps, seed=seed_list[0],
                **FAMILIES[family],  # type: ignore[arg-type]
            )  # fmt: skip
            out.append((f"{size} {uavs}+{ugvs}", family, mission))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=float, default=60.0, help="seconds per route run")
    parser.add_argument("--paper-limit", type=float, default=30.0, help="per paper-model run")
    parser.add_argument("--models", default=",".join(MODELS))
    parser.add_argument("--sizes", default="6x6,8x8")
    parser.add_argument("--families", default=",".join(FAMILIES))
    parser.add_argument("--seeds", default="1,2,3", help="the scatter family's; the grids' first")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    rows: list[Row] = []
    for name, family, mission in arenas(args.sizes, args.families, args.seeds):
        for model in args.models.split(","):
            if model in ROUTE_MODELS:
                row = route_row(mission, name, family, args.limit, model)
            else:
                row = paper_row(mission, name, family, model, args.paper_limit)
            rows.append(row)
            print(f"  {row}", file=sys.stderr, flush=True)
    if args.json:
        found = [asdict(r) | {"gap": r.gap} for r in rows]
        limits = {"limit_s": args.limit, "paper_limit_s": args.paper_limit}
        print(json.dumps({"machine": machine(), **limits, "rows": found}, indent=2))
        return 0
    print(table(rows, args.limit, args.paper_limit, args.seeds))
    for on_model, off_model, title in ABLATIONS:
        ablation = ablation_table(rows, on_model, off_model, title)
        if ablation:
            print()
            print(ablation)
    return 0


ABLATIONS = (
    ("route", "route-aries", "the route scheduler, on / off (Aries alone)"),
    ("route-aries", "route-nosym", "symmetry breaking in Aries's model, on / off"),
)


def ablation_table(rows: list[Row], on_model: str, off_model: str, title: str) -> str:
    """Two variants of the route model on the same arenas, from the same run."""
    pairs = []
    for r in rows:
        if r.model != on_model:
            continue
        other = next(
            (
                o
                for o in rows
                if o.model == off_model and (o.arena, o.family) == (r.arena, r.family)
            ),
            None,
        )
        if other is not None:
            pairs.append((r, other))
    if not pairs:
        return ""
    lines = [
        f"{title} (same run; `—`: no proof):",
        "",
        "| arena | family | makespan on | makespan off | best plan on | best plan off "
        "| proof on | proof off | verdict on | verdict off |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for on, off in pairs:
        lines.append(
            f"| {on.arena} | {on.family} | {_m(on.makespan)} | {_m(off.makespan)} | "
            f"{_s(on.best)} | {_s(off.best)} | {_s(on.proof)} | {_s(off.proof)} | "
            f"{_v(on)} | {_v(off)} |"
        )
    return "\n".join(lines)


def _v(r: Row) -> str:
    return r.verdict + (" (limit)" if r.limit_hit else "")


def _s(value: float | None) -> str:
    return "—" if value is None else f"{value:.2f}s"


def _m(value: float | None) -> str:
    return "—" if value is None else f"{value:g}"


def table(rows: list[Row], limit: float, paper_limit: float, seeds: str) -> str:
    m = machine()
    lines = [
        f"scale table, {m['date']}: {m['cores']} cores, {m['cpu']}; seeds {seeds}, "
        f"{limit:g} s per route run, {paper_limit:g} s per paper-model run, one run at a time "
        "(makespans and bounds in minutes with Aries's 0.1 ticks, times from the start of "
        "planning, `(limit)`: the run hit its limit, "
        "load: the 1-minute load average at its start)",
        "",
        "| arena | family | model | first plan | best plan | proof | makespan | lower bound "
        "| gap | verdict | load |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        gap = "—" if r.gap is None else f"{100 * r.gap:.1f} %"
        verdict = _v(r)
        lines.append(
            f"| {r.arena} | {r.family} | {r.model} | {_s(r.first)} | {_s(r.best)} | "
            f"{_s(r.proof)} | {_m(r.makespan)} | {_m(r.lower_bound)} | {gap} | {verdict} | "
            f"{r.load:.1f} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
