"""hanml's files in other tools: unified-planning's PDDLReader reads the HDDL hanml writes.

For every IPC 2020 domain + instance, UP reads hanml's HDDL output to the same problem as
the original files: the same actions, methods, tasks, objects, fluents and types (by
name), the same subtasks and number of orderings in each method, the same initial facts
and goals, the same problem name. The four biggest readings (UP's reader takes
seconds on them) are marked ``slow``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from unified_planning.io import PDDLReader

from tests.conftest import corpus
from tests.test_hddl_solve import IPC2020
from toolchain.hddl.parser import parse_files
from toolchain.hddl.writer import write_domain, write_problem

SLOW_TO_READ = {
    "2020-to-Minecraft-Player",
    "2020-po-Monroe-Fully-Observable",
    "2020-to-Monroe-Fully-Observable",
    "2020-po-Monroe-Partially-Observable",
    "2020-to-Monroe-Partially-Observable",
}
"""UP's reader takes 1–4 s on each of them (measured), twice per test."""


def _instance(name: str) -> tuple[Path, Path]:
    root = corpus("ipc2020-hddl") / name
    return root / "domain.hddl", sorted(root.glob("*.pb.hddl"))[0]


def _contents(problem: Any) -> dict[str, list[str]]:
    """What the test compares: the declarations by name, the methods' networks (their
    subtasks in order, how many orderings), the initial facts and goals."""
    return {
        "actions": sorted(a.name for a in problem.actions),
        "methods": sorted(m.name for m in problem.methods),
        "tasks": sorted(t.name for t in problem.tasks),
        "objects": sorted(o.name for o in problem.all_objects),
        "fluents": sorted(f.name for f in problem.fluents),
        "types": sorted(str(t) for t in problem.user_types),
        "initial facts": sorted(map(str, problem.explicit_initial_values)),
        "goals": sorted(map(str, problem.goals)),
        "networks": sorted(
            f"{m.name}: {[s.task.name for s in m.subtasks]} {len(m.constraints)} orderings"
            for m in problem.methods
        ),
        "name": [problem.name],
    }


@pytest.mark.parametrize(
    "name",
    [pytest.param(n, marks=[pytest.mark.slow] if n in SLOW_TO_READ else [], id=n) for n in IPC2020],
)
def test_up_reads_hanml_hddl_as_the_original(name: str, tmp_path: Path) -> None:
    domain, problem = _instance(name)
    original = PDDLReader().parse_problem(str(domain), str(problem))
    model = parse_files([domain, problem])
    (tmp_path / "domain.hddl").write_text(write_domain(model), encoding="utf-8")
    (tmp_path / "problem.hddl").write_text(write_problem(model), encoding="utf-8")
    ours = PDDLReader().parse_problem(str(tmp_path / "domain.hddl"), str(tmp_path / "problem.hddl"))
    expected, found = _contents(original), _contents(ours)
    for key in expected:
        assert found[key] == expected[key], key
    # the counts of the criterion, said once more
    assert len(ours.actions) == len(original.actions) > 0
    assert len(ours.methods) == len(original.methods) > 0
