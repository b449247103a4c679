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


# ------------------------------------------------- UP's writer on hanml's UP problems


def _written_and_read(problem: Any, tmp: Path) -> Any:
    from unified_planning.io import PDDLWriter

    writer = PDDLWriter(problem)
    writer.write_domain(str(tmp / "up_domain.hddl"))
    writer.write_problem(str(tmp / "up_problem.hddl"))
    return PDDLReader().parse_problem(str(tmp / "up_domain.hddl"), str(tmp / "up_problem.hddl"))


def _conjuncts(items: Any) -> list[str]:
    return sorted(str(c) for item in items for c in (item.args if item.is_and() else [item]))


def _ordering(network: Any) -> str:
    """A network's subtasks and the order on them, as the writer can say it: a total order
    in its order (written ``:ordered-subtasks``), else every precedence it implies."""
    task = {s.identifier: s.task.name.lower() for s in network.subtasks}
    total = network.total_order()
    if total is not None:
        return f"{[task[i] for i in total]}"
    pairs = set(network.partial_order() or ())
    while True:  # the transitive closure
        more = {(a, d) for a, b in pairs for c, d in pairs if b == c} - pairs
        if not more:
            break
        pairs |= more
    return f"{sorted(task.values())} {sorted((task[a], task[b]) for a, b in pairs)}"


def _up_contents(problem: Any) -> dict[str, list[str]]:
    """What survives UP's writer and reader: the declarations by name, the methods'
    networks, the initial facts and goals (printed), the kind of every action."""
    contents = _contents(problem)
    del contents["name"], contents["types"]  # the writer names the problem; see below
    # the writer renames a type named as a PDDL keyword ('object' → 'object_')
    contents["types"] = sorted(t.name.removesuffix("_") for t in problem.user_types)
    contents["initial facts"] = sorted(  # PDDL writes the true ones (and numbers)
        f"{k} = {v}" for k, v in problem.explicit_initial_values.items() if not v.is_false()
    )
    contents["goals"] = _conjuncts(problem.goals)
    contents["networks"] = sorted(f"{m.name}: {_ordering(m)}" for m in problem.methods)
    contents["action kinds"] = sorted(f"{a.name}: {type(a).__name__}" for a in problem.actions)
    contents["preconditions"] = sorted(
        # counted: the writer renames a parameter that clashes with a name (c → c_0)
        f"{x.name}: {len(_conjuncts(x.preconditions))}"
        for x in (*problem.actions, *problem.methods)
    )
    contents["effects"] = sorted(f"{a.name}: {len(a.effects)}" for a in problem.actions)
    # HDDL is case-insensitive: UP's reader lowercases the names
    return {key: sorted(x.lower() for x in items) for key, items in contents.items()}


def test_the_non_temporal_corpus_models_are_the_ipc_2020_ones() -> None:
    """Which corpus models the round trip below covers: every IPC 2020 model is
    non-temporal; UP's ANML files and the HDDL 2.1 benchmarks are temporal."""
    from toolchain.anml.parser import parse_files as parse_anml
    from toolchain.chronicles.scope import SymbolTable
    from toolchain.chronicles.temporal import non_temporal

    temporal = [parse_anml([path]) for path in sorted(corpus("up-anml").glob("*.anml"))]
    for folder in sorted(p for p in corpus("hddl21").iterdir() if p.is_dir()):
        temporal.append(parse_files(sorted(folder.glob("*.hddl"))[:2]))
    assert len(temporal) == 18
    assert not any(non_temporal(m, SymbolTable(m)) for m in temporal)
    for name in IPC2020:
        model = parse_files(list(_instance(name)))
        assert non_temporal(model, SymbolTable(model)), name


@pytest.mark.parametrize(
    "name",
    [pytest.param(n, marks=[pytest.mark.slow] if n in SLOW_TO_READ else [], id=n) for n in IPC2020],
)
def test_up_writer_round_trips_the_up_problem_of_a_non_temporal_model(
    name: str, tmp_path: Path
) -> None:
    """A non-temporal (HDDL 1) model is an ordinary UP problem: instantaneous actions,
    untimed conditions and goals, no constraint UP's HDDL writer refuses; it writes it, and
    its reader reads back the same problem."""
    from unified_planning.model import InstantaneousAction

    from toolchain.convert import convert

    domain, problem = _instance(name)
    conversion = convert(parse_files([domain, problem]))
    ours = conversion.problem
    assert ours.actions and all(isinstance(a, InstantaneousAction) for a in ours.actions)
    assert not ours.kind.has_continuous_time() and not ours.kind.has_discrete_time()
    again = _written_and_read(ours, tmp_path)
    expected, found = _up_contents(ours), _up_contents(again)
    for key in expected:
        assert found[key] == expected[key], key
