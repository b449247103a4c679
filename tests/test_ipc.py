"""The IPC 2020 hierarchical plan format: the writer, the reader, the checker of its rules,
HDDL spellings, and `hanml plan --format ipc` on a CoHoMa plan and on HDDL plans."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path
from types import SimpleNamespace
from typing import cast

import pytest
from typer.testing import CliRunner

from tests.conftest import FIXTURES, ROOT
from toolchain import ipc, pipeline
from toolchain.cli import app
from toolchain.diagnostics import HanmlError
from toolchain.hddl.parser import parse_text as hddl_text
from toolchain.ipc import IpcNames, check_ipc, read_ipc, write_ipc
from toolchain.plan import DecompositionNode, Plan, TimedAction

runner = CliRunner()
NAMES = [FIXTURES / "ipc" / "names_domain.hddl", FIXTURES / "ipc" / "names_problem.hddl"]
COHOMA = [ROOT / "domains/cohoma/optimized.anml", ROOT / "problems/cohoma/step1.optimized.anml"]


def _action(ident: str, start: int, name: str, *args: str, duration: int = 0) -> TimedAction:
    return TimedAction(ident, Fraction(start), Fraction(duration), name, args)


def _leaf(path: str, name: str, action: str, *args: str) -> DecompositionNode:
    return DecompositionNode(path, path.rsplit("/", 1)[-1], name, args, action=action)


def _node(
    path: str, task: str, args: tuple[str, ...], method: str, *children: DecompositionNode
) -> DecompositionNode:
    return DecompositionNode(path, path.rsplit("/", 1)[-1], task, args, method, (), tuple(children))


# a deliver task refined into get_to (drive) then load (pick); a second root: a bare action
PLAN = Plan(
    (
        _action("a2", 1, "pick", "t", "p"),
        _action("a1", 0, "drive", "t", "l1", "l2"),
        _action("a3", 2, "noop", "t"),
    ),
    (
        _node(
            "g1",
            "deliver",
            ("p", "l2"),
            "m_deliver",
            _node("g1/s1", "get_to", ("t", "l2"), "m_drive", _leaf("g1/s1/s1", "drive", "a1")),
            _node("g1/s2", "load", ("t", "p"), "m_load", _leaf("g1/s2/s1", "pick", "a2")),
            _node("g1/s3", "arrive", ("t",), "m_there"),
        ),
        _leaf("g2", "noop", "a3"),
    ),
)

EXPECTED = """\
==>
0 drive t l1 l2
1 pick t p
2 noop t
root 3 2
3 deliver p l2 -> m_deliver 4 5 6
4 get_to t l2 -> m_drive 0
5 load t p -> m_load 1
6 arrive t -> m_there
<==
"""


def test_write_numbers_actions_in_start_order_then_tasks_depth_first() -> None:
    text = write_ipc(PLAN)
    assert text == EXPECTED
    assert check_ipc(text) == []


def test_temporal_plan_keeps_its_times_as_comments_before_the_plan() -> None:
    plan = Plan(
        (
            _action("a1", 0, "walk", "h", duration=12),
            _action("a2", 0, "fly", "u", duration=4),
            TimedAction("a3", Fraction(9, 2), Fraction(1, 3), "roll", ("g",)),
        )
    )
    text = write_ipc(plan)
    head, body = text.split("==>\n")
    assert head.splitlines()[1:] == ["; 0 0 4", "; 1 0 12", "; 2 4.5 0.333333"]
    assert all(line.startswith(";") for line in head.splitlines())
    # no hierarchy: the actions are the roots
    assert body == "0 fly u\n1 walk h\n2 roll g\nroot 0 1 2\n<==\n"
    assert check_ipc(text) == []


def test_siblings_are_written_in_executed_order() -> None:
    """A partially ordered method whose second subtask ran first: the line lists a
    topological order; an empty subtask stays after the sibling declared before it."""
    plan = Plan(
        (_action("a1", 0, "b"), _action("a2", 5, "a")),
        (
            _node(
                "g1",
                "t",
                (),
                "m",
                _leaf("g1/x", "a", "a2"),
                _node("g1/y", "e", (), "m_empty"),
                _leaf("g1/z", "b", "a1"),
            ),
        ),
    )
    assert "2 t -> m 0 1 3\n" in write_ipc(plan)


def test_a_decomposition_that_is_no_tree_over_the_actions_is_refused() -> None:
    twice = Plan((_action("a1", 0, "x"),), (_leaf("g1", "x", "a1"), _leaf("g2", "x", "a1")))
    with pytest.raises(ValueError, match="leaf of two subtasks"):
        write_ipc(twice)
    missing = Plan((), (_leaf("g1", "x", "a9"),))
    with pytest.raises(ValueError, match="no action in the plan"):
        write_ipc(missing)


def test_only_a_refusal_is_said_as_the_format_cannot_say_it(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``ipc_plan`` turns the writer's refusal into a message; a plain ValueError (a bug in
    the writer) goes through as what it is."""
    twice = Plan((_action("a1", 0, "x"),), (_leaf("g1", "x", "a1"), _leaf("g2", "x", "a1")))
    job = cast(pipeline.PlanJob, SimpleNamespace(plan=twice, model=None))
    with pytest.raises(HanmlError, match="cannot be written in the IPC format: action 'a1'"):
        pipeline.ipc_plan(job)

    def broken(plan: Plan, model: object = None) -> str:
        raise ValueError("zip() argument 2 is shorter than argument 1")

    monkeypatch.setattr(ipc, "write_ipc", broken)
    with pytest.raises(ValueError, match="zip") as caught:
        pipeline.ipc_plan(cast(pipeline.PlanJob, SimpleNamespace(plan=PLAN, model=None)))
    assert not isinstance(caught.value, HanmlError)


def test_read_gives_the_lines_back() -> None:
    plan = read_ipc("planner noise\n" + EXPECTED)
    assert [(a.id, a.name, a.args) for a in plan.actions] == [
        (0, "drive", ("t", "l1", "l2")),
        (1, "pick", ("t", "p")),
        (2, "noop", ("t",)),
    ]
    assert plan.roots == (3, 2)
    assert [(m.id, m.task, m.args, m.method, m.subtasks) for m in plan.methods][:2] == [
        (3, "deliver", ("p", "l2"), "m_deliver", (4, 5, 6)),
        (4, "get_to", ("t", "l2"), "m_drive", (0,)),
    ]
    assert plan.methods[-1].subtasks == ()
    assert plan.problems == ()


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda t: t.replace("==>\n", ""), "no '==>' line"),
        (lambda t: t.replace("==>\n", "==> x\n"), "nothing may follow '==>'"),
        (lambda t: t.replace("<==\n", ""), "no '<==' line"),
        (lambda t: t + "0 late\n", "text after '<=='"),
        (lambda t: t.replace("root 3 2\n", ""), "no 'root' line"),
        (lambda t: t.replace("1 pick", "0 pick"), "id 0 is already defined line 2"),
        (lambda t: t.replace("6 arrive", "1 arrive"), "id 1 is already defined line 3"),
        (lambda t: t.replace("root 3 2", "root 3 2 9"), "root 9 is not defined"),
        (lambda t: t.replace("root 3 2", "root 3 2 2"), "root 2 is named twice"),
        (lambda t: t.replace("m_drive 0", "m_drive 8"), "subtask 8 is not defined"),
        (lambda t: t.replace("m_drive 0", "m_drive 0 1"), "subtask 1 is already a subtask"),
        (lambda t: t.replace("m_drive 0", "m_drive 0 2"), "subtask 2 is a root task"),
        (lambda t: t.replace("m_load 1", "m_load"), "action 1 is neither a root nor a subtask"),
        (lambda t: t.replace("root 3 2", "root 2"), "task 3 is neither a root nor a subtask"),
        (lambda t: t.replace("m_drive 0", "m_drive x"), "subtask id 'x' is not an integer"),
        (lambda t: t.replace("5 load t p -> m_load 1", "5 load t p m_load 1"), "a method line"),
        (lambda t: t.replace("2 noop t", "two noop t"), "'two' is not an id"),
        (lambda t: t.replace("root 3 2", "root"), "the root line names no task"),
    ],
)
def test_checker_reports_each_broken_rule(edit, message: str) -> None:  # type: ignore[no-untyped-def]
    problems = check_ipc(edit(EXPECTED))
    assert any(message in p for p in problems), problems


def test_checker_finds_a_cycle_the_roots_do_not_reach() -> None:
    text = EXPECTED.replace("<==", "7 a -> m 8\n8 b -> m 7\n<==")
    problems = check_ipc(text)
    assert "line 10: id 7 is not reached from the roots" in problems
    assert "line 11: id 8 is not reached from the roots" in problems


def test_hddl_spellings_come_back() -> None:
    model = pipeline.load(NAMES)
    names = IpcNames.of(model)
    assert names.task("pour_in") == "pour-in"
    assert names.task("serve_two") == "serve-two"
    assert names.method("serve_two_method") == "serve-two"  # renamed for the clash
    assert names.method("m_dirty") == "m-dirty"
    assert names.objects_of(["full_obj", "shot_2", "unknown"]) == ["full", "shot-2", "unknown"]
    anml = IpcNames.of(pipeline.load(COHOMA))  # ANML names are written as they are
    assert anml.tasks == {} and anml.objects == {}


def test_spellings_come_from_the_model_not_from_the_files(tmp_path: Path) -> None:
    """The reader keeps the HDDL spellings in the model: a source file changed (or gone)
    since changes nothing, and a model read from text has them too."""
    copies = []
    for source in NAMES:
        copy = tmp_path / source.name
        copy.write_text(source.read_text(encoding="utf-8"), encoding="utf-8")
        copies.append(copy)
    model = pipeline.load(copies)
    for copy in copies:
        copy.write_text("; nothing here any more\n", encoding="utf-8")
    names = IpcNames.of(model)
    assert names.task("pour_in") == "pour-in" and names.method("m_dirty") == "m-dirty"
    text = "".join(source.read_text(encoding="utf-8") for source in NAMES)
    assert IpcNames.of(hddl_text(text)).objects_of(["shot_2"]) == ["shot-2"]


@pytest.mark.aries
def test_plan_format_ipc_on_an_hddl_problem() -> None:
    result = runner.invoke(app, ["plan", *map(str, NAMES), "--mode", "first", "--format", "ipc"])
    assert result.exit_code == 0, result.output
    text = result.stdout
    model = pipeline.load(NAMES)
    assert check_ipc(text, model) == []
    plan = read_ipc(text)
    assert sorted((a.name, a.args) for a in plan.actions) == [
        ("pour-in", ("full",)),
        ("pour-in", ("shot-2",)),
        ("wash-up", ("shot-2",)),
    ]
    wash = next(a.id for a in plan.actions if a.name == "wash-up")
    pour = next(a.id for a in plan.actions if a.args == ("shot-2",) and a.name == "pour-in")
    assert wash < pour  # execution order
    lines = {(m.task, m.args): m for m in plan.methods}
    assert lines["serve-two", ("full", "shot-2")].method == "serve-two"
    assert lines["fill-shot", ("full",)].method == "m-clean"
    assert lines["fill-shot", ("shot-2",)].method == "m-dirty"
    assert lines["fill-shot", ("shot-2",)].subtasks == (wash, pour)
    assert not text.startswith(";")  # no times for an HDDL 1 plan


@pytest.mark.aries
def test_model_check_catches_wrong_names_and_decompositions() -> None:
    model = pipeline.load(NAMES)
    text = write_ipc(pipeline.plan(NAMES, mode="first").plan, model)
    assert check_ipc(text, model) == []
    assert any("is not an action" in p for p in check_ipc(text.replace("pour-in", "pour"), model))
    assert any("has subtasks" in p for p in check_ipc(text.replace("m-clean", "m-dirty"), model))
    assert any("not a method" in p for p in check_ipc(text.replace("-> serve-two", "-> x"), model))
    assert any(
        "takes 1 arguments, got 2" in p
        for p in check_ipc(text.replace("wash-up shot-2", "wash-up shot-2 full"), model)
    )


@pytest.mark.aries
def test_plan_format_ipc_on_the_cohoma_plan() -> None:
    args = ["plan", *map(str, COHOMA), "--mode", "optimal", "--max-depth", "6", "-q"]
    result = runner.invoke(app, [*args, "--format", "ipc"])
    assert result.exit_code == 0, result.output
    text = result.stdout
    model = pipeline.load(COHOMA)
    assert check_ipc(text) == []
    assert check_ipc(text, model) == []
    plan = read_ipc(text)
    # the times the format has no place for are comments before '==>'
    head = text.split("==>")[0].splitlines()
    assert head[0].startswith("; times")
    times = [line.split() for line in head[1:]]
    assert [int(t[1]) for t in times] == [a.id for a in plan.actions]
    starts = [Fraction(t[2]) for t in times]
    assert starts == sorted(starts)
    assert {a.name for a in plan.actions} <= {a.name for a in model.domain.actions}
    assert any(a.name == "walk" and a.args[0] == "H" for a in plan.actions)
    # the roots are the problem's goal tasks: one freedom task per agent
    assert len(plan.roots) == len(model.problem.init.subtasks)


def test_plan_format_is_validated() -> None:
    result = runner.invoke(app, ["plan", *map(str, NAMES), "--format", "xml"])
    assert result.exit_code == 1 and "unknown --format 'xml'" in result.output
    result = runner.invoke(app, ["plan", *map(str, NAMES), "--format", "ipc", "--json"])
    assert result.exit_code == 1 and "choose one of --format, --json and --raw" in result.output
