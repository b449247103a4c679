"""The default model of a mission (no ``--model``): the route model, with the real Aries, on
the reference steps (certified ``optimal``, 28 / 37 / 45 min), the flood mission and the
events chain; its plans read back by ``validate``, ``show`` and ``advance``; and the
fallback to the optimized model, with its note, where the route model cannot plan."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner, Result

from tests.conftest import ROOT
from tests.test_routes import tiny
from toolchain import pipeline
from toolchain.cli import app
from toolchain.mission import load_mission, to_toml

STEPS = ROOT / "problems" / "cohoma"
FLOOD = ROOT / "problems" / "flood" / "flood.toml"
runner = CliRunner()

# the objective sends a robot, not humans: nothing for the route model to plan
ROBOTS_ONLY = tiny(
    '{ between = ["A", "B"], length = 2 }, { between = ["B", "C"], length = 2 }',
    '{ name = "H", kind = "Humans", at = "A" }, { name = "uav1", kind = "UAV", at = "A" }, '
    '{ name = "ugv1", kind = "UGV", at = "A" }',
    'uav1 = "C"',
)
FALLBACK_NOTE = "route model: the objective names no human group; planned with the optimized model"


def invoke(*args: str | Path) -> Result:
    result = runner.invoke(app, [str(a) for a in args])
    assert "Traceback" not in result.output
    return result


@pytest.mark.aries
@pytest.mark.parametrize(("step", "minutes"), [("step1", 28), ("step2", 37), ("step3", 45)])
def test_the_default_is_the_route_model_and_certifies_the_reference_steps(
    step: str, minutes: int
) -> None:
    job = pipeline.plan([STEPS / f"{step}.toml"])  # no model, no mode: the defaults
    info = job.operator.info
    assert info["model"] == "route" and "note" not in info
    assert job.title == f"cohoma-{step}, route model"
    assert job.operator.makespan == minutes
    assert info["verdict"] == "optimal" and info["optimality"] == "optimal"
    assert job.validation is not None and job.validation.valid
    assert job.validation.hierarchy_checked


@pytest.mark.aries
def test_hanml_plan_mission_prints_the_route_models_certified_plan(tmp_path: Path) -> None:
    result = invoke("plan", STEPS / "step1.toml", "-q")
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[:2] == ["Plan for cohoma-step1, route model", ""]
    assert "makespan 28:00 (optimal)" in lines
    assert lines[-1] == "validated: the plan is valid"
    assert not any(line.startswith("note:") for line in lines)


@pytest.mark.aries
def test_a_default_plan_reads_back_in_validate_show_and_advance(tmp_path: Path) -> None:
    plan = tmp_path / "plan.json"
    out = invoke("plan", STEPS / "step2.toml", "--json")
    assert out.exit_code == 0, out.output
    plan.write_text(out.stdout)
    document = json.loads(plan.read_text())
    assert document["model"] == "route" and document["makespan"] == 37
    valid = invoke("validate", STEPS / "step2.toml", plan)
    assert valid.exit_code == 0, valid.output
    assert valid.output.startswith("valid: ") and "makespan 37:" in valid.output
    drawn = invoke("show", STEPS / "step2.toml", plan, "-o", tmp_path / "r.svg")
    assert drawn.exit_code == 0 and (tmp_path / "r.svg").exists()
    later = invoke(
        "advance", STEPS / "step2.toml", plan, "--until", "99", "-o", tmp_path / "e.toml"
    )
    assert later.exit_code == 0, later.output
    assert load_mission(tmp_path / "e.toml").vehicle("H").at == "L8"


@pytest.mark.aries
def test_the_events_chain_and_the_flood_mission_plan_by_default(tmp_path: Path) -> None:
    step2, step3 = tmp_path / "step2.toml", tmp_path / "step3.toml"
    first = invoke("replan", STEPS / "step1.toml", STEPS / "events2.toml", "-o", step2)
    assert first.exit_code == 0, first.output
    second = invoke("replan", step2, STEPS / "events3.toml", "-o", step3, "--plan", "-q")
    assert second.exit_code == 0, second.output
    assert "route model" in second.output
    assert "makespan 45:00 (optimal)" in second.output
    flood = pipeline.plan([FLOOD], timeout=60)
    assert flood.operator.info["model"] == "route"
    assert flood.validation is not None and flood.validation.valid
    assert flood.operator.info["verdict"] in ("optimal", "optimal among routes", "best found")


@pytest.mark.aries
def test_the_default_falls_back_to_the_optimized_model_and_says_why(tmp_path: Path) -> None:
    mission = tmp_path / "robots.toml"
    mission.write_text(to_toml(ROBOTS_ONLY))
    text = invoke("plan", mission, "-q")
    assert text.exit_code == 0, text.output
    lines = text.output.splitlines()
    assert lines[:3] == ["Plan for tiny, optimized model", f"note: {FALLBACK_NOTE}", ""]
    assert lines[-1] == "validated: the plan is valid"
    out = invoke("plan", mission, "--json")
    document = json.loads(out.stdout)
    assert document["model"] == "optimized" and document["note"] == FALLBACK_NOTE
    assert document["validated"] is True
    plan = tmp_path / "plan.json"
    plan.write_text(out.stdout)
    valid = invoke("validate", mission, plan)
    assert valid.exit_code == 0, valid.output
    # asked for by name, the route model refuses, with the reason and the way out
    refused = invoke("plan", mission, "--model", "route")
    assert refused.exit_code == 1
    assert "the objective names no human group; use --model optimized" in refused.output
    rendered = invoke("render", mission, "-o", tmp_path / "out")
    assert rendered.exit_code == 0
    assert rendered.stderr.startswith(
        "note: route model: the objective names no human group; rendered with the optimized model\n"
    )
    assert "optimized.anml.j2" in (tmp_path / "out" / "domain.anml").read_text()


def test_render_writes_the_route_model_by_default(tmp_path: Path) -> None:
    result = invoke("render", STEPS / "step1.toml", "-o", tmp_path)
    assert result.exit_code == 0 and "note:" not in result.stderr
    assert "route.anml.j2" in (tmp_path / "domain.anml").read_text()
    checked = invoke("check", tmp_path / "domain.anml", tmp_path / "problem.anml")
    assert checked.exit_code == 0, checked.output


@pytest.mark.aries
def test_robots_of_the_objective_and_crowded_places_plan_by_default(tmp_path: Path) -> None:
    from tests.test_route_verdicts import CROWDED, PARKED

    for name, mission in (("parked", PARKED["uav1 back"]), ("crowded", CROWDED["two traps"])):
        path = tmp_path / f"{name}.toml"
        path.write_text(to_toml(mission))
        result = invoke("plan", path, "--json")
        assert result.exit_code == 0, result.output
        document = json.loads(result.stdout)
        assert document["model"] == "route" and "note" not in document
        assert document["verdict"] == "optimal" and document["validated"] is True
        plan = tmp_path / f"{name}.json"
        plan.write_text(result.stdout)
        valid = invoke("validate", path, plan)
        assert valid.exit_code == 0, valid.output
    # the paper's models hold one obstacle per place, and say so
    refused = invoke("plan", tmp_path / "crowded.toml", "--model", "optimized")
    assert refused.exit_code == 1
    assert "B holds 2 unsecured obstacles (t, u); the paper's models allow one" in refused.output
