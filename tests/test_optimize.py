"""`hanml optimize` and `hanml plan --optimize`: each transformation applied where its
pattern holds and refused where it would be unsound (with the reason), the files it writes,
and plans of the optimized model mapped back and validated against the original model.

Small hand-written domains pin each transformation (tests/fixtures/optimize): ``patrol``
(a robot that hops and scans, a cart that only roams: every paper optimization applies)
and ``transport`` (HDDL, "get-to then drive": the closure applies when the deliveries are
ordered, is refused when one truck may interleave them). The CoHoMa natural model with the
reference steps is the paper's case. Tests that solve carry the ``aries`` marker; the IPC
2020 sweep is ``slow``.
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tests.conftest import FIXTURES, ROOT, corpus
from toolchain import pipeline
from toolchain.chronicles.check import check
from toolchain.chronicles.model import Model
from toolchain.cli import app
from toolchain.diagnostics import HanmlError
from toolchain.plan import Plan
from toolchain.reformulate import TRANSFORMATIONS, Optimization, optimize
from toolchain.reformulate.core import Decision
from toolchain.solve import SolveResult, solve
from toolchain.validate import check_plan

runner = CliRunner()
OPT = FIXTURES / "optimize"
PATROL = [OPT / "patrol.anml", OPT / "patrol_problem.anml"]
TRANSPORT = OPT / "transport.hddl"
NATURAL = ROOT / "domains/cohoma/natural.anml"


def step(n: int) -> list[Path]:
    return [NATURAL, ROOT / f"problems/cohoma/step{n}.natural.anml"]


def decisions(o: Optimization, name: str, applied: bool | None = None) -> list[Decision]:
    return [d for d in o.decisions if d.transformation == name and applied in (None, d.applied)]


def about(o: Optimization, name: str, subject: str) -> Decision:
    (found,) = [d for d in decisions(o, name) if d.subject == subject]
    return found


def variant(write_file: Callable[[str, str], Path], old: str, new: str) -> list[Path]:
    """The patrol domain with one change, and its problem."""
    text = PATROL[0].read_text(encoding="utf-8")
    assert old in text
    return [write_file("domain.anml", text.replace(old, new)), PATROL[1]]


def problem_variant(write_file: Callable[[str, str], Path], old: str, new: str) -> list[Path]:
    text = PATROL[1].read_text(encoding="utf-8")
    assert old in text
    return [PATROL[0], write_file("problem.anml", text.replace(old, new))]


def solved_and_mapped(
    original: Model, o: Optimization, depth: int | None, mode: str = "optimal"
) -> tuple[SolveResult, Plan]:
    """Solve the optimized model, check its plan there, map it back and check it in the
    original: both reports must be valid."""
    result = solve(o.model, mode=mode, timeout=60, max_depth=depth)
    assert result.plan is not None, result.message
    own = check_plan(o.model, result.plan)
    assert own.valid, [v.message for v in own.violations]
    back = o.map_back(result.plan)
    report = check_plan(original, back)
    assert report.valid, [v.message for v in report.violations]
    assert report.hierarchy_checked
    return result, back


# ------------------------------------------------------------------ the paper's case


@pytest.mark.parametrize("n", [1, 2, 3])
def test_natural_model_gets_the_three_paper_transformations(n: int) -> None:
    """Without being told about the domain: the objective becomes a condition, robots
    move on the closure, the recursive tasks are factored; the humans' walk is refused
    (its conditions on the way are explorations)."""
    original = pipeline.load(step(n))
    o = optimize(original)
    goal = about(o, "goals-as-conditions", "goal1: goto(H, L8)")
    assert goal.applied and "[end] loc(H) == L8" in goal.detail and "free_H" in goal.detail
    assert goal.span is not None and goal.span.file.endswith(f"step{n}.natural.anml")
    for move in ("fly", "roll"):
        found = about(o, "transitive-moves", f"action {move}")
        assert found.applied and found.span is not None and found.span.line > 0
    walk = about(o, "transitive-moves", "action walk")
    assert not walk.applied and "explored_air(f, t) reads a state that changes" in walk.detail
    factored = {d.subject for d in decisions(o, "factoring", applied=True)}
    assert {"task freedom", "task explore"} <= factored
    freedom = next(d for d in decisions(o, "factoring", True) if d.subject == "task freedom")
    assert "share itself last: freedom_step = [freedom_once; freedom]" in freedom.detail
    assert check(o.model) == []
    init = o.model.problem.init
    assert "goal1" not in [s.label for s in init.subtasks]
    assert [s.label for s in init.subtasks] == ["free_H", "free_uav1", "free_ugv1"]


def test_the_closure_is_the_templates_complete_graph() -> None:
    """The durations on the closure are the shortest paths the optimized template renders
    as its complete navigation graph (docs/model.md), computed independently."""
    o = optimize(pipeline.load(step(2)))
    ours = {
        tuple(a.name for a in v.target.args): v.value
        for v in o.model.problem.values
        if v.target.name in ("fly_time", "roll_time")
    }
    template = pipeline.load(
        [ROOT / "domains/cohoma/optimized.anml", ROOT / "problems/cohoma/step2.optimized.anml"]
    )
    theirs = {
        tuple(a.name for a in v.target.args): v.value
        for v in template.problem.values
        if v.target.name == "dur" and v.target.args[0].name != "H"
    }
    assert ours == theirs and len(ours) == 2 * 13 * 12


# -------------------------------------------------------------------------- files


def test_optimize_writes_ordinary_anml_files(tmp_path: Path) -> None:
    out = tmp_path / "out"
    args = ["optimize", *map(str, step(1)), "-o", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    domain, problem = out / "domain.anml", out / "problem.anml"
    assert f"wrote {domain}" in result.output and "applied: " in result.output
    for path in (domain, problem):
        text = path.read_text(encoding="utf-8")
        assert text.startswith("// hanml optimize: the optimized model of ")
        assert "applied: unreachable, static-conditions, goals-as-conditions" in text
        body = text[text.index("\n", text.index("maps its plans back")) + 1 :]
        formatted = pipeline.format_file(path).formatted
        assert formatted in (text, body)  # the formatter keeps comments, or drops them
        assert pipeline.format_file(path).formatted == formatted  # a fixpoint
    checked = runner.invoke(app, ["check", str(domain), str(problem)])
    assert checked.exit_code == 0 and checked.output.startswith("ok: ")
    assert pipeline.load([domain, problem]) == optimize(pipeline.load(step(1))).model
    again = runner.invoke(app, args)
    assert again.exit_code == 0 and "up to date" in again.output


def test_optimize_never_overwrites_without_force_nor_an_input(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "problem.anml").write_text("// mine\n", encoding="utf-8")
    args = ["optimize", *map(str, PATROL), "-o", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 1 and "exists; not overwritten" in result.output
    assert sorted(p.name for p in out.iterdir()) == ["problem.anml"]
    assert runner.invoke(app, [*args, "--force"]).exit_code == 0
    assert (out / "domain.anml").exists()
    # into the inputs' own directory: the input is refused even with --force
    copy = tmp_path / "in"
    copy.mkdir()
    files = [copy / "domain.anml", copy / "problem.anml"]
    for source, target in zip(PATROL, files, strict=True):
        target.write_text(source.read_text(encoding="utf-8"), encoding="utf-8")
    result = runner.invoke(app, ["optimize", *map(str, files), "-o", str(copy), "--force"])
    assert result.exit_code == 1 and "is an input" in result.output
    assert files[0].read_text(encoding="utf-8") == PATROL[0].read_text(encoding="utf-8")


def test_optimize_writes_hddl_for_hddl(tmp_path: Path) -> None:
    from toolchain.hddl.parser import parse_files as hddl_files

    files = [TRANSPORT, OPT / "transport_ordered.hddl"]
    out = tmp_path / "out"
    result = runner.invoke(app, ["optimize", *map(str, files), "-o", str(out), "--explain"])
    assert result.exit_code == 0, result.output
    domain, problem = out / "domain.hddl", out / "problem.hddl"
    assert domain.read_text(encoding="utf-8").startswith("; hanml optimize: ")
    model = hddl_files([domain, problem])
    assert check(model) == []
    assert "(drive_reach ?l1 - location ?l2 - location)" in domain.read_text(encoding="utf-8")
    assert "transport.hddl:" in result.stdout and "transitive-moves: applied: action drive" in (
        result.stdout
    )


def test_explain_says_where_and_why(tmp_path: Path) -> None:
    result = runner.invoke(app, ["optimize", *map(str, step(2)), "-o", str(tmp_path), "--explain"])
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    walk = next(line for line in lines if "action walk" in line)
    assert walk.startswith(f"{NATURAL.relative_to(ROOT)}:") or walk.startswith(f"{NATURAL}:")
    assert ": transitive-moves: refused: action walk: its condition" in walk
    goal = next(line for line in lines if "goals-as-conditions" in line)
    assert "step2.natural.anml:" in goal and ": applied: goal1: goto(H, L8)" in goal


def test_only_and_unknown_names(tmp_path: Path) -> None:
    o = optimize(pipeline.load(PATROL), only=["factoring"])
    assert o.applied == ("factoring",)
    assert {d.transformation for d in o.decisions} == {"factoring"}
    result = runner.invoke(
        app, ["optimize", *map(str, PATROL), "-o", str(tmp_path), "--only", "closure"]
    )
    assert result.exit_code == 1
    assert "unknown transformation closure" in result.output and "factoring" in result.output
    with pytest.raises(HanmlError, match="names no transformation"):
        pipeline.optimize_files(PATROL, tmp_path, only=" , ")


# ------------------------------------------------------------- recursion factoring


def test_factoring_applies_to_recursive_methods_with_the_recursion_last() -> None:
    o = optimize(pipeline.load(PATROL), only=["factoring"])
    (work,) = decisions(o, "factoring", applied=True)
    assert work.subject == "task work" and "work_scan, work_move" in work.detail
    methods = {m.name: m for m in o.model.domain.methods}
    assert methods["work_scan"].task.name == "work_once"
    assert [s.task for s in methods["work_step"].subtasks] == ["work_once", "work"]
    # the go-to task has one recursive method: nothing to gain, left alone
    assert "visit" not in {t.name.removesuffix("_once") for t in o.model.domain.tasks[4:]}


@pytest.mark.parametrize(
    ("old", "new", "reason"),
    [
        (
            "    end(s2) < start(s3);\n};\n\nmethod work_move",
            "};\n\nmethod work_move",
            "not ordered after every other subtask",
        ),
        (
            "    s1 : visit(r, p);\n    s2 : scan(r, p);",
            "    [end] seen(p);\n    s1 : visit(r, p);\n    s2 : scan(r, p);",
            "its condition [end] seen(p) is not at a place it keeps",
        ),
        (
            "    end(s2) < start(s3);\n};",
            "    end(s2) < start(s3);\n    duration <= 20;\n};",
            "relates the method's own time",
        ),
    ],
    ids=["recursion-not-last", "condition-at-end", "method-duration"],
)
def test_factoring_is_refused_where_it_would_change_the_meaning(
    write_file: Callable[[str, str], Path], old: str, new: str, reason: str
) -> None:
    o = optimize(pipeline.load(variant(write_file, old, new)), only=["factoring"])
    assert not decisions(o, "factoring", applied=True)
    refused = " ".join(d.detail for d in decisions(o, "factoring", applied=False))
    assert reason in refused and "work_scan" in refused


# ---------------------------------------------------------------- transitive moves


def test_transitive_moves_close_the_graph_with_shortest_durations() -> None:
    o = optimize(pipeline.load(PATROL), only=["transitive-moves"])
    hop = about(o, "transitive-moves", "action hop")
    assert hop.applied and "8 edges closed into 12 moves" in hop.detail
    times = {
        tuple(a.name for a in v.target.args): v.value
        for v in o.model.problem.values
        if v.target.name == "hop_time"
    }
    assert times[("P1", "P4")].value == 6  # three hops of 2 beat the shortcut of 9
    assert times[("P4", "P2")].value == 4
    visit_hop = next(m for m in o.model.domain.methods if m.name == "visit_hop")
    assert [s.task for s in visit_hop.subtasks] == ["hop"]  # one move to the target
    assert [p.name for p in visit_hop.params] == ["r", "a", "p"]


@pytest.mark.parametrize(
    ("old", "new", "reason"),
    [
        (
            "    [all] link(a, b);\n    [all] at(r) := b;",
            "    [all] link(a, b);\n    [all] not seen(b);\n    [all] at(r) := b;",
            "its condition [all] not seen(b) reads a state that changes",
        ),
        (
            "method work_done(Robot r) refines work(r) {\n};",
            "method work_done(Robot r) refines work(r) {\n};\n\n"
            "method work_jump(Robot r) refines work(r) {\n    s1 : hop(r, P1, P2);\n};",
            "work_jump also uses it, outside visit",
        ),
    ],
    ids=["condition-on-the-way", "used-outside-the-go-to"],
)
def test_transitive_moves_are_refused_when_unsound(
    write_file: Callable[[str, str], Path], old: str, new: str, reason: str
) -> None:
    o = optimize(pipeline.load(variant(write_file, old, new)), only=["transitive-moves"])
    hop = about(o, "transitive-moves", "action hop")
    assert not hop.applied and reason in hop.detail


def test_transitive_moves_are_refused_when_others_may_see_the_way(
    write_file: Callable[[str, str], Path],
) -> None:
    """Two unordered tasks of one robot: one may read the robot's position while the other
    moves it; a closure would hide the intermediate places."""
    files = problem_variant(write_file, "job : work(r1);", "job : work(r1);\nspare : work(r1);")
    hop = about(optimize(pipeline.load(files)), "transitive-moves", "action hop")
    assert not hop.applied
    assert "job (work) and spare (work) are not ordered" in hop.detail


def test_transitive_moves_need_the_problem() -> None:
    o = optimize(pipeline.load([PATROL[0]]))
    hop = about(o, "transitive-moves", "action hop")
    assert not hop.applied and "give the problem file too" in hop.detail


# ------------------------------------------------------------ goals as conditions


def test_goal_task_becomes_a_condition_achieved_by_the_free_task() -> None:
    o = optimize(pipeline.load(PATROL), only=["goals-as-conditions"])
    goal = about(o, "goals-as-conditions", "deliver: bring(k1, P4)")
    assert goal.applied and "[end] parked(k1) == P4; free_cart achieves it" in goal.detail
    init = o.model.problem.init
    assert [s.label for s in init.subtasks] == ["free_cart", "job"]


@pytest.mark.parametrize(
    ("old", "new", "reason"),
    [
        (
            "job : work(r1);",
            "job : work(r1);\nend(deliver) < start(job);",
            "the constraint end(deliver) < start(job) orders it",
        ),
        ("free_cart : roam(k1);\n", "", "no other task of the initial network moves k1"),
        (
            "job : work(r1);",
            "job : work(r1);\nend(job) < start(free_cart);",
            "free_cart: the constraint end(job) < start(free_cart) holds it back",
        ),
    ],
    ids=["ordered-goal", "no-free-task", "free-task-held-back"],
)
def test_goals_as_conditions_are_refused_when_unsound(
    write_file: Callable[[str, str], Path], old: str, new: str, reason: str
) -> None:
    o = optimize(pipeline.load(problem_variant(write_file, old, new)))
    goal = about(o, "goals-as-conditions", "deliver: bring(k1, P4)")
    assert not goal.applied and reason in goal.detail


def test_goals_as_conditions_are_refused_when_others_need_the_object(
    write_file: Callable[[str, str], Path],
) -> None:
    """The robot's work reads where the cart is: moves after the goal could not be
    dropped, so the goal cannot become a condition at the end."""
    files = variant(
        write_file,
        "    [all] at(r) == p;\n    [end] seen(p) := true;",
        "    [all] at(r) == p;\n    [start] parked(k1) != p;\n    [end] seen(p) := true;",
    )
    goal = about(optimize(pipeline.load(files)), "goals-as-conditions", "deliver: bring(k1, P4)")
    assert not goal.applied and "job (work) may also read or move k1" in goal.detail


# ---------------------------------------------------------------------- clean-ups


def test_unreachable_methods_tasks_and_actions_go() -> None:
    """Step 1 has no obstacle: nothing can secure, so the secure task and its method and
    action are removed, with freedom's securing step."""
    o = optimize(pipeline.load(step(1)), only=["unreachable"])
    gone = {d.subject for d in decisions(o, "unreachable", applied=True)}
    assert gone == {
        "method secure_with_Trap",
        "method freedom_secure",
        "task secure",
        "action secure_Trap",
    }
    assert "secure" not in {t.name for t in o.model.domain.tasks}


def test_static_conditions_that_always_hold_go() -> None:
    o = optimize(pipeline.load(step(2)), only=["static-conditions"])
    (found,) = decisions(o, "static-conditions", applied=True)
    assert found.subject == "action secure_Trap" and "can_secure(r, o)" in found.detail
    secure = o.model.domain.action("secure_Trap")
    assert secure is not None and "can_secure" not in str(secure.conditions)


def test_ground_static_gives_a_lone_object_to_a_method() -> None:
    o = optimize(pipeline.load(step(2)), only=["ground-static"])
    (found,) = decisions(o, "ground-static", applied=True)
    assert found.subject == "method freedom_secure" and "o = o1" in found.detail
    method = next(m for m in o.model.domain.methods if m.name == "freedom_secure")
    assert [p.name for p in method.params] == ["r"]


# ------------------------------------------------------------- plans map back


@pytest.mark.aries
def test_patrol_plan_maps_back_with_the_moves_on_the_way() -> None:
    original = pipeline.load(PATROL)
    o = optimize(original)
    assert set(o.applied) >= {"goals-as-conditions", "transitive-moves", "factoring"}
    _, back = solved_and_mapped(original, o, depth=6)
    pushes = [a for a in back.actions if a.name == "push"]
    assert [a.arguments for a in pushes] == [
        ("k1", "P1", "P2"),
        ("k1", "P2", "P3"),
        ("k1", "P3", "P4"),
    ]  # the cart's one move along the closure, back to its three pushes
    roots = {n.label: n for n in back.decomposition}
    assert roots["deliver"].method == "bring_there"  # the goal task, achieved at the end
    reference = solve(original, mode="optimal", timeout=60, max_depth=8)
    assert reference.makespan is not None
    assert back.makespan <= reference.makespan


@pytest.mark.aries
@pytest.mark.parametrize("name", TRANSFORMATIONS)
def test_each_transformation_alone_keeps_plans_valid(name: str) -> None:
    original = pipeline.load(PATROL)
    solved_and_mapped(original, optimize(original, only=[name]), depth=8)


@pytest.mark.aries
def test_hddl_get_to_then_drive_maps_back() -> None:
    files = [TRANSPORT, OPT / "transport_ordered.hddl"]
    original = pipeline.load(files)
    o = optimize(original)
    drive = about(o, "transitive-moves", "action drive")
    assert drive.applied and "dropped: m_drive_to_via" in drive.detail
    result, back = solved_and_mapped(original, o, depth=None, mode="first")
    assert len(back.actions) > len(result.plan.actions)


@pytest.mark.aries
def test_hddl_unordered_deliveries_keep_the_chain() -> None:
    files = [TRANSPORT, OPT / "transport_unordered.hddl"]
    original = pipeline.load(files)
    o = optimize(original)
    drive = about(o, "transitive-moves", "action drive")
    assert not drive.applied and "task0 (deliver) and task1 (deliver)" in drive.detail
    solved_and_mapped(original, o, depth=None, mode="first")


@pytest.mark.aries
def test_plan_optimize_validates_against_the_natural_model() -> None:
    result = runner.invoke(
        app, ["plan", *map(str, step(1)), "--optimize", "--max-depth", "6", "-q"]
    )
    assert result.exit_code == 0, result.output
    assert "optimized by hanml" in result.stdout
    assert "(optimal within depth 6 of the optimized model)" in result.stdout
    assert "validated: the plan is valid" in result.stdout
    assert "makespan 28:" in result.stdout


@pytest.mark.aries
@pytest.mark.parametrize(
    ("n", "minutes"),
    [
        (1, 28),
        pytest.param(2, 37, marks=pytest.mark.slow),
        pytest.param(3, 45, marks=pytest.mark.slow),
    ],
)
def test_reference_steps_keep_their_makespans(n: int, minutes: int) -> None:
    """Within depth 7 of the optimized model (the natural model's mission bound), the
    optima of the reference steps: 28, 37, 45 minutes; each plan validates against the
    natural model."""
    original = pipeline.load(step(n))
    o = optimize(original)
    result, back = solved_and_mapped(original, o, depth=7 if n > 1 else 6)
    assert result.status == "optimal"
    assert int(back.makespan) == minutes


# --------------------------------------------------------------- the IPC corpus


@pytest.mark.slow
@pytest.mark.aries
def test_ipc2020_verdicts_do_not_change() -> None:
    """Every domain of the corpus, before and after: a domain solved before is solved
    after (60 s each, mode first), and every mapped-back plan validates against the
    original files. The measured table (make bench-ipc) is in docs/benchmarks.md."""
    from tests.test_hddl_solve import IPC2020, _instance

    corpus("ipc2020-hddl")
    changed: list[str] = []
    for name in IPC2020:
        files = _instance(name)
        original = pipeline.load(files)
        before = solve(original, mode="first", timeout=60)
        o = optimize(original)
        after = solve(o.model, mode="first", timeout=60)
        if before.plan is not None and after.plan is None:
            changed.append(f"{name}: {after.message}")
        if after.plan is not None:
            report = check_plan(original, o.map_back(after.plan))
            if not report.valid:
                changed.append(f"{name}: {report.violations[0].message}")
        if before.status == "unsolvable" and after.plan is not None:
            changed.append(f"{name}: unsolvable before, solved after")
    assert not changed, changed


def test_fractions_stay_exact_in_mapped_times() -> None:
    from toolchain.plan import TimedAction
    from toolchain.reformulate.core import event_gap

    plan = Plan(
        (
            TimedAction("a1", Fraction(0), Fraction(2), "hop", ("r1", "P1", "P3")),
            TimedAction("a2", Fraction(21, 10), Fraction(1), "scan", ("r1", "P3")),
        )
    )
    assert event_gap(plan) == Fraction(1, 10)
