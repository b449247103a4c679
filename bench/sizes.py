"""Sizes that must cost linear time (issue 15.9): generated inputs at growing sizes, timed
side by side in one run, with the time per unit of size at each step (flat = linear).

    python -m bench.sizes [--quick] [--json]

* ``hddl predicates``: an HDDL domain declaring N predicates (and an action and a method
  over them), read and named (``toolchain.hddl.parser.parse_text``);
* ``anml MB``: an ANML problem of N MB (thousands of constant facts, timed initial values
  and subtasks over a small hierarchical domain), parsed and checked (``hanml check``);
* ``plan lines``: a plan of N actions of the validator's ``basics`` fixture, read and
  validated (``hanml validate``), a robot going back and forth.

The targets of the issue: 20k HDDL predicates ≤ 3 s, 5 MB of ANML ≤ 10 s, a 10k-line plan
validated ≤ 5 s.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
BASICS = ROOT / "tests" / "fixtures" / "validate"


def hddl_domain(n: int) -> str:
    predicates = "\n".join(f"    (p{i} ?x - obj)" for i in range(n))
    return (
        "(define (domain big)\n"
        "  (:requirements :typing :hierarchy)\n"
        "  (:types obj)\n"
        f"  (:predicates\n{predicates}\n  )\n"
        "  (:task t :parameters (?x - obj))\n"
        "  (:method m :parameters (?x - obj) :task (t ?x)\n"
        "    :precondition (p0 ?x) :ordered-subtasks (a ?x))\n"
        f"  (:action a :parameters (?x - obj) :precondition (p0 ?x)\n"
        f"    :effect (and (not (p0 ?x)) (p{n - 1} ?x)))\n"
        ")\n"
    )


ANML_DOMAIN = """\
type Place;
type Robot;
constant integer dist(Place f, Place t);
constant boolean road(Place f, Place t);
fluent Place at(Robot r);
fluent boolean seen(Place p) := false;
task visit(Robot r, Place p);
action go(Robot r, Place f, Place t) {
    duration := dist(f, t);
    [start] at(r) == f;
    [all] road(f, t);
    [start, end] at(r) := t;
    [end] seen(t) := true;
};
method visit_go(Robot r, Place f, Place p) refines visit(r, p) {
    [start] at(r) == f;
    s1 : go(r, f, p);
};
"""


def anml_problem(megabytes: float) -> str:
    """About ``megabytes`` of problem: dist and road facts over a growing set of places,
    one robot per place with its timed start, a subtask every 20 places."""
    places = 10
    while 2 * places * places * 30 < megabytes * 1_000_000:
        places += 10
    names = [f"P{i}" for i in range(places)]
    out = [f"instance Place {', '.join(names)};"]
    out.append(f"instance Robot {', '.join(f'r{i}' for i in range(places))};")
    for i, f in enumerate(names):
        for j, t in enumerate(names):
            if f != t:
                out.append(f"dist({f}, {t}) := {1 + (i * 7 + j * 3) % 50};")
                out.append(f"road({f}, {t}) := {'true' if (i + j) % 3 else 'false'};")
    for i, f in enumerate(names):
        out.append(f"[start] at(r{i}) := {f};")
    for i in range(0, places, 20):
        out.append(f"v{i} : visit(r{i}, {names[(i + 1) % places]});")
    return "\n".join(out) + "\n"


def plan_lines(n: int) -> str:
    """A valid plan of ``n`` moves of r1 between A and B (basics.anml)."""
    lines = ["0.0: look(r2, B) [2]"]  # the goal: r2 starts at B
    for i in range(n - 1):  # A to B takes 3, B to A 5; half a minute between moves
        start = 9 * (i // 2) + (0 if i % 2 == 0 else 3.5)
        call, duration = ("go(r1, A, B)", 3) if i % 2 == 0 else ("go(r1, B, A)", 5)
        lines.append(f"{start}: {call} [{duration}]")
    return "\n".join(lines) + "\n"


def timed(job: Callable[[], object]) -> float:
    started = time.perf_counter()
    job()
    return time.perf_counter() - started


def measure(quick: bool) -> list[dict[str, Any]]:
    from toolchain.hddl.parser import parse_text as parse_hddl
    from toolchain.pipeline import load
    from toolchain.pipeline.planning import validate

    rows: list[dict[str, Any]] = []
    scale = (1, 2, 4) if quick else (1, 2, 4, 8)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for k in scale:
            n = 2500 * k
            text = hddl_domain(n)
            seconds = timed(lambda text=text: parse_hddl(text))  # type: ignore[misc]
            rows.append({"input": "hddl predicates", "size": n, "s": seconds})
        for k in scale:
            mb = 0.625 * k
            domain, problem = work / "d.anml", work / "p.anml"
            domain.write_text(ANML_DOMAIN)
            problem.write_text(anml_problem(mb))
            size = round(problem.stat().st_size / 1e6, 2)

            def run_check(domain: Path = domain, problem: Path = problem) -> None:
                load([domain, problem])  # what `hanml check` does: parse, check (or raise)

            rows.append({"input": "anml MB", "size": size, "s": timed(run_check)})
        for k in scale:
            n = 1250 * k
            plan = work / "plan.txt"
            plan.write_text(plan_lines(n))
            inputs = [BASICS / "basics.anml", BASICS / "basics_problem.anml", plan]

            def run_validate(inputs: list[Path] = inputs) -> None:
                outcome = validate(inputs)
                assert outcome.code == 0, outcome

            rows.append({"input": "plan lines", "size": n, "s": timed(run_validate)})
    return rows


def table(rows: list[dict[str, Any]]) -> str:
    out = [
        "| input | size | time | time per unit, relative to the smallest |",
        "|---|---:|---:|---:|",
    ]
    first: dict[str, float] = {}
    for row in rows:
        per_unit = row["s"] / row["size"]
        base = first.setdefault(row["input"], per_unit)
        out.append(f"| {row['input']} | {row['size']} | {row['s']:.2f} s | {per_unit / base:.2f} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="sizes 1, 2, 4 (default 1 to 8)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    rows = measure(args.quick)
    print(json.dumps(rows, indent=2) if args.json else table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
