"""`make bench BENCH_ARGS=--ipc`: ``hanml optimize`` on the IPC 2020 corpus, both ways in
one run.

For the first problem of every domain of ``$HANML_CORPORA/ipc2020-hddl`` it solves the
original files (mode first, ``limit`` seconds), optimizes them, solves the optimized model
the same way, maps its plan back and validates it against the original model
(toolchain/validate). It prints, per domain, the transformations applied and both results,
then how many domains each transformation applies to, how many instances solve before and
after, every verdict change (solvable before, not after; or "no plan exists" on one side
and a plan on the other) and every mapped-back plan the original model rejects. Solves run
one at a time.
"""

from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
SOLVED = ("optimal", "solved")


@dataclass
class Side:
    status: str  # optimal | solved | timeout | unsolvable | error: ...
    seconds: float
    actions: int | None = None


@dataclass
class Row:
    domain: str
    applied: list[str] = field(default_factory=list)
    before: Side | None = None
    after: Side | None = None
    valid: bool | None = None  # the mapped-back plan, against the original model
    own_valid: bool | None = None  # the planner's plan, against the optimized model
    optimize_s: float = 0.0
    note: str = ""

    @property
    def change(self) -> str | None:
        """A verdict that changed ("no plan exists" on one side, a plan on the other), or
        None."""
        assert self.before is not None and self.after is not None
        b, a = self.before.status, self.after.status
        if b == "unsolvable" and a in SOLVED:
            return "'no plan exists' before, a plan after"
        if a == "unsolvable" and b in SOLVED:
            return "a plan before, 'no plan exists' after"
        if a == "unsolvable" and b != "unsolvable":
            return f"{b} before, 'no plan exists' after (unconfirmed)"
        return None

    @property
    def lost(self) -> bool:
        """Solved before within the limit, not after (slower, not a wrong verdict)."""
        assert self.before is not None and self.after is not None
        return self.before.status in SOLVED and self.after.status not in SOLVED


def _side(result: Any) -> Side:
    status = str(result.status)
    actions = len(result.plan.actions) if result.plan is not None else None
    return Side(status, result.elapsed, actions)


def instances(corpus: Path) -> list[tuple[str, list[Path]]]:
    out = []
    for folder in sorted(p for p in corpus.iterdir() if (p / "domain.hddl").is_file()):
        problems = sorted(folder.glob("*.pb.hddl"))
        if problems:
            out.append((folder.name, [folder / "domain.hddl", problems[0]]))
    return out


def run_one(name: str, files: list[Path], limit: float) -> Row:
    from toolchain import pipeline
    from toolchain.reformulate import optimize
    from toolchain.solve import solve
    from toolchain.validate import check_plan

    row = Row(name)
    original = pipeline.load(files)
    started = time.perf_counter()
    optimization = optimize(original)
    row.optimize_s = time.perf_counter() - started
    row.applied = list(optimization.applied)
    try:
        row.before = _side(solve(original, mode="first", timeout=limit))
    except Exception as error:  # a crash is a measurement too
        row.before = Side(f"error: {str(error).splitlines()[0]}", 0.0)
    try:
        after = solve(optimization.model, mode="first", timeout=limit)
        row.after = _side(after)
        if after.plan is not None:
            row.own_valid = check_plan(optimization.model, after.plan).valid
            report = check_plan(original, optimization.map_back(after.plan))
            row.valid = report.valid
            if not report.valid:
                row.note = report.violations[0].message
    except Exception as error:
        row.after = Side(f"error: {str(error).splitlines()[0]}", 0.0)
    return row


def sweep(limit: float, as_json: bool) -> int:
    from bench.bench import machine
    from toolchain.reformulate import TRANSFORMATIONS

    corpus = Path(os.environ.get("HANML_CORPORA", ROOT.parent / "shared" / "corpora"))
    found = instances(corpus / "ipc2020-hddl") if (corpus / "ipc2020-hddl").is_dir() else []
    if not found:
        print(f"no IPC 2020 corpus at {corpus / 'ipc2020-hddl'}", file=sys.stderr)
        return 1
    import unified_planning.engines  # noqa: F401  (1.3 s of imports, out of the first solve)

    started = time.perf_counter()
    rows: list[Row] = []
    for name, files in found:
        row = run_one(name, files, limit)
        rows.append(row)
        assert row.before is not None and row.after is not None
        print(
            f"  {name}: applied {', '.join(row.applied) or 'none'}; before {row.before.status} "
            f"{row.before.seconds:.1f} s, after {row.after.status} {row.after.seconds:.1f} s, "
            f"mapped back valid={row.valid}",
            file=sys.stderr,
            flush=True,
        )
    solved = SOLVED
    summary = {
        "machine": machine(),
        "limit_s": limit,
        "domains": len(rows),
        "applies_to": {t: sum(t in r.applied for r in rows) for t in TRANSFORMATIONS},
        "any_applied": sum(bool(r.applied) for r in rows),
        "solved_before": sum(r.before is not None and r.before.status in solved for r in rows),
        "solved_after": sum(r.after is not None and r.after.status in solved for r in rows),
        "changes": {r.domain: r.change for r in rows if r.change},
        "lost": [r.domain for r in rows if r.lost],
        "gained": [
            r.domain
            for r in rows
            if r.after is not None
            and r.after.status in solved
            and r.before is not None
            and r.before.status not in solved
        ],
        "invalid": {r.domain: r.note for r in rows if r.valid is False},
        "total_s": time.perf_counter() - started,
        "rows": [asdict(r) for r in rows],
    }
    if as_json:
        print(json.dumps(summary, indent=2))
    else:
        print(render(summary))
    return 1 if summary["changes"] or summary["invalid"] else 0


def render(s: dict[str, Any]) -> str:
    m = s["machine"]
    out = [
        f"hanml optimize on IPC 2020, {m['date']}: {m['cores']} cores, {m['cpu']}; "
        f"first problem of each of {s['domains']} domains, mode first, {s['limit_s']:g} s "
        "per solve",
        "",
        f"{'domain':40} {'before':>16} {'after':>16}  valid  applied",
    ]
    for r in s["rows"]:
        b, a = r["before"], r["after"]
        out.append(
            f"{r['domain']:40} {b['status']:>9} {b['seconds']:5.1f}s "
            f"{a['status']:>9} {a['seconds']:5.1f}s  {r['valid']!s:5}  "
            f"{', '.join(r['applied']) or '—'}"
        )
    out += ["", f"domains a transformation applies to (of {s['domains']}):"]
    out += [f"  {t:20} {n}" for t, n in s["applies_to"].items()]
    out.append(f"  {'any':20} {s['any_applied']}")
    out += [
        "",
        f"solved within {s['limit_s']:g} s: {s['solved_before']} before, "
        f"{s['solved_after']} after (lost: {', '.join(s['lost']) or 'none'}; gained: "
        f"{', '.join(s['gained']) or 'none'})",
        f"verdict changes: {len(s['changes'])}"
        + "".join(f"\n  {d}: {c}" for d, c in s["changes"].items()),
        f"mapped-back plans the original rejects: {len(s['invalid'])}"
        + "".join(f"\n  {d}: {n}" for d, n in s["invalid"].items()),
        "",
        f"total {s['total_s']:.0f} s",
    ]
    return "\n".join(out)
