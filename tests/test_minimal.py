"""No wasted step (docs/plan.md): the validator's minimality (toolchain/validate/minimal.py),
the models' locks (an edge explored once per mode, an obstacle secured once) and what
`hanml validate` says. The planner's plans of the reference steps are checked for
minimality in tests/test_plan.py."""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

from typer.testing import CliRunner

from tests.conftest import FIXTURES, ROOT
from toolchain.cli import app
from toolchain.document import read_plan, read_text
from toolchain.pipeline.planning import planning_model
from toolchain.plan import Plan
from toolchain.validate import check_plan
from toolchain.validate.minimal import candidates, minimize, removable

HERE = FIXTURES / "validate"
STEPS = ROOT / "problems" / "cohoma"
runner = CliRunner()

# A valid plan of step 1 (Aries's, flat): the UAV flies to L8 and explores back.
STEP1_LINES = """\
0.1: explore_air(uav1, L1, L5) [4]
0.1: explore_ground(ugv1, L1, L5) [4]
4.2: fly(uav1, L5, L8) [4]
4.2: walk(H, L1, L5) [12]
8.3: explore_air(uav1, L8, L5) [4]
8.4: explore_ground(ugv1, L5, L8) [4]
16.3: walk(H, L5, L8) [12]
"""


def test_a_securing_nobody_needs_is_found_and_removed() -> None:
    """Step 3 as Aries planned it, edited: the UAV then flies to L5 and secures the trap
    there, which the humans (via L2, L7) never pass; it ends before they arrive."""
    model, _, _ = planning_model([STEPS / "step3.toml"])
    plan = read_plan(HERE / "step3_wasted.json").plan
    assert check_plan(model, plan).valid
    found = removable(model, plan)
    assert [sorted(a.id for a in r.actions) for r in found] == [["a12", "a13"]]
    assert found[0].node == "free_uav1/s2/s2" and found[0].kept == "free_uav1/s2/s2/s2"
    kept, done = minimize(model, plan)
    assert [a.id for a in kept.actions] == [f"a{i}" for i in range(1, 12)]
    assert [r.node for r in done] == ["free_uav1/s2/s2"]
    report = check_plan(model, kept)
    assert report.valid and report.hierarchy_checked and kept.makespan == plan.makespan
    assert removable(model, kept) == []


def test_hanml_validate_says_whether_a_plan_is_minimal(tmp_path: Path) -> None:
    wasted = runner.invoke(
        app, ["validate", str(STEPS / "step3.toml"), str(HERE / "step3_wasted.json")]
    )
    assert wasted.exit_code == 0, wasted.output
    assert wasted.output.splitlines() == [
        "valid: 13 actions, makespan 45:24, not minimal: 1 part can be removed, the plan "
        "staying valid with no greater makespan:",
        "  - fly(uav1, L2, L5) at 14:24, secure_Trap(uav1, o1, L5) at 21:30 (the step "
        "free_uav1/s2/s2 of the decomposition)",
    ]
    document = json.loads((HERE / "step3_wasted.json").read_text(encoding="utf-8"))
    document["plan"]["actions"] = document["plan"]["actions"][:11]
    root = next(r for r in document["plan"]["decomposition"] if r["id"] == "free_uav1")
    last = root["subtasks"][1]["subtasks"][1]
    last.update(method="freedom_noop", method_args=["uav1"], subtasks=[])
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(document), encoding="utf-8")
    minimal = runner.invoke(app, ["validate", str(STEPS / "step3.toml"), str(path)])
    assert (minimal.exit_code, minimal.output) == (
        0,
        "valid: 11 actions, makespan 45:24, minimal\n",
    )


def test_a_flat_plan_loses_single_actions() -> None:
    """Without a decomposition each action alone is a candidate: a last roll back to L5 is
    removable; the fly before the UAV explores back from L8 is not."""
    model, _, _ = planning_model([STEPS / "step1.toml"])
    plan = read_text(STEP1_LINES + "12.5: roll(ugv1, L8, L5) [4]\n").plan
    assert len(list(candidates(plan))) == 8
    assert check_plan(model, plan).valid
    assert [[a.call for a in r.actions] for r in removable(model, plan)] == [["roll(ugv1, L8, L5)"]]
    kept, _ = minimize(model, plan)
    assert kept.actions == read_text(STEP1_LINES).plan.actions
    assert removable(model, kept) == []


def test_a_removal_may_shorten_the_plan() -> None:
    """A roll after the humans have arrived goes, and the makespan it set with it."""
    model, _, _ = planning_model([STEPS / "step1.toml"])
    plan = read_text(STEP1_LINES + "30: roll(ugv1, L8, L5) [4]\n").plan
    (found,) = removable(model, plan)
    assert found.plan.makespan == Fraction(283, 10) < plan.makespan


def test_two_robots_cannot_secure_one_obstacle_at_once() -> None:
    """The securing lock: the obstacle is locked while it is secured (first mode once had
    both robots secure the trap at L2 together)."""
    model, _, _ = planning_model([STEPS / "step3.toml"])
    plan = read_text("0: secure_Trap(ugv1, o2, L2) [15]\n0: secure_Trap(uav1, o2, L2) [15]\n").plan
    messages = "\n".join(v.message for v in check_plan(model, plan).violations)
    assert "secured(o2)" in messages, messages
    alone = Plan(plan.actions[:1])
    assert not any("secured(o2)" in v.message for v in check_plan(model, alone).violations)


def test_an_edge_is_explored_once_per_mode() -> None:
    """The exploration lock: a second exploration of L1–L5 by air is refused, after the
    first (already explored) or during it (locked), in either direction."""
    model, _, _ = planning_model([HERE / "step1_two_uavs.toml"])
    for second in ("4.1: explore_air(uav2, L5, L1) [4]", "1: explore_air(uav2, L1, L5) [4]"):
        plan = read_text(f"0: explore_air(uav1, L1, L5) [4]\n{second}\n").plan
        messages = "\n".join(v.message for v in check_plan(model, plan).violations)
        assert "explored_air" in messages, (second, messages)
