"""Exact integers for Aries (toolchain.chronicles.integers): HDDL 2.1 plans (issue 15,
point 10), numbers are scaled exactly or refused with the reason."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest

from tests.conftest import ROOT, corpus
from toolchain import pipeline
from toolchain.anml.parser import parse_text
from toolchain.chronicles.integers import Inexact, integral
from toolchain.chronicles.model import IntType, RealType
from toolchain.diagnostics import HanmlError

DOMAIN = """
type Truck;
fluent float fuel(Truck t);
constant float need(Truck t);
action drive(Truck t) {
  duration := 2.5;
  [start] fuel(t) >= need(t) + 0.25;
  [start] fuel(t) :-= need(t);
};
instance Truck t1;
need(t1) := 1.5;
[start] fuel(t1) := 10;
[end] fuel(t1) <= 9;
"""


def test_fractions_are_scaled_by_their_group() -> None:
    model = parse_text(DOMAIN, "d.anml")
    exact = integral(model)
    assert exact.time_scale == 1  # no real is tied to time: Aries reads 2.5 itself
    assert exact.scales == {"fuel": 4, "need": 4}
    fluents = {v.name: v.type for v in (*exact.model.domain.fluents, *exact.model.domain.constants)}
    assert all(isinstance(t, IntType) for t in fluents.values())
    from toolchain.anml.writer import write

    text = write(exact.model)
    assert "duration := 2.5;" in text
    assert "fuel(t) >= need(t) + 1;" in text
    assert "need(t1) := 6;" in text and "[start] fuel(t1) := 40;" in text
    assert "fuel(t1) <= 36;" in text


def test_integral_reals_become_integers_unscaled() -> None:
    model = parse_text(DOMAIN.replace("2.5", "2").replace("0.25", "1").replace("1.5", "2"))
    exact = integral(model)
    assert exact.time_scale == 1 and exact.scales == {}
    assert all(isinstance(v.type, IntType) for v in exact.model.domain.fluents)
    assert isinstance(model.domain.fluents[0].type, RealType)  # the original is untouched


def test_what_cannot_be_exact_is_refused_with_where() -> None:
    model = parse_text(DOMAIN.replace("need(t) + 0.25", "need(t) * fuel(t)"), "d.anml")
    with pytest.raises(Inexact) as info:
        integral(model)
    assert info.value.span is not None and info.value.span.line == 7
    assert "the scale 2" in info.value.reason and "a product of two of them" in info.value.reason


SATELLITE_LIKE = """
type Dir;
fluent boolean pointing(Dir d) := false;
fluent boolean seen(Dir d) := false;
constant float turn(Dir a, Dir b);
action turn_to(Dir a, Dir b) {
  duration := turn(a, b);
  [start] pointing(a);
  [end] pointing(a) := false;
  [end] pointing(b) := true;
};
instance Dir d1, d2;
turn(d1, d2) := 149.2;
turn(d2, d1) := 12.25;
[start] pointing(d1) := true;
[500] seen(d2) := true;
[end] pointing(d2);
"""


def test_reals_tied_to_time_scale_time() -> None:
    from toolchain.anml.writer import write

    exact = integral(parse_text(SATELLITE_LIKE, "s.anml"))
    assert exact.time_scale == 20 and exact.scales == {"turn": 20}
    text = write(exact.model)
    assert "turn(d1, d2) := 2984;" in text and "turn(d2, d1) := 245;" in text
    assert "[10000] seen(d2) := true;" in text


@pytest.mark.parametrize(
    "change, reason",
    [
        (("duration := turn(a, b);", "duration := turn(a, b) / 2;"), "a division"),
        (("duration := turn(a, b);", "duration := 0.5 * turn(a, b);"), "not an integer"),
    ],
)
def test_divisions_and_fractional_coefficients_are_refused(
    change: tuple[str, str], reason: str
) -> None:
    text = SATELLITE_LIKE.replace(*change)
    assert text != SATELLITE_LIKE
    with pytest.raises(Inexact) as info:
        integral(parse_text(text, "s.anml"))
    assert reason in info.value.reason and info.value.span is not None
    assert info.value.span.line == 7


def test_the_refusal_reaches_the_user_positioned(tmp_path: Path) -> None:
    (tmp_path / "s.anml").write_text(SATELLITE_LIKE.replace("turn(a, b);", "turn(a, b) / 2;"))
    with pytest.raises(HanmlError) as info:
        pipeline.plan([tmp_path / "s.anml"], mode="first", timeout=30)
    (diagnostic,) = info.value.diagnostics
    assert info.value.exit_code == 1 and diagnostic.span is not None
    assert diagnostic.span.line == 7 and "cannot be made exact integers" in diagnostic.message


def _plan(*files: Path, args: tuple[str, ...] = ()) -> str:
    job = pipeline.plan(list(files), mode="first", timeout=120)
    assert job.validation is not None and job.validation.valid
    return pipeline.plan_output(job).out


@pytest.mark.aries
def test_hddl21_transport_plans_with_a_validated_plan() -> None:
    root = corpus("hddl21") / "Transport"
    out = _plan(root / "domain.hddl", root / "problem-1.hddl")
    assert "validated: the plan is valid" in out


@pytest.mark.aries
def test_hddl21_satellite_plans_once_its_turn_times_are_defined(tmp_path: Path) -> None:
    """The corpus problem leaves ``turn-time`` undefined from the satellite's first pointing
    (star0) to every site, so no turn can start: no plan exists, truly. Given those turn
    times (decimals, as the others), it plans, its times scaled by 10 and back."""
    root = corpus("hddl21") / "Satellite"
    with pytest.raises(HanmlError) as info:
        pipeline.plan([root / "domain.hddl", root / "problem.hddl"], mode="first", timeout=60)
    assert info.value.exit_code == 4
    text = (root / "problem.hddl").read_text()
    extra = "".join(
        f"\t\t(= (turn-time {a} {b}) 12.5)\n\t\t(= (turn-time {b} {a}) 12.5)\n"
        for a in ("star0", "groundstation1")
        for b in ("site1", "site2", "site3", "site4", "site5", "star0", "groundstation1")
        if a != b
    )
    problem = tmp_path / "problem.hddl"
    problem.write_text(text.replace("\t(:init\n", "\t(:init\n" + extra, 1))
    assert problem.read_text() != text
    job = pipeline.plan([root / "domain.hddl", problem], mode="first", timeout=120)
    assert job.validation is not None and job.validation.valid
    assert any(a.duration == Fraction(25, 2) for a in job.plan.actions)


@pytest.mark.aries
def test_the_reference_missions_hddl_plans_back_to_28_minutes(tmp_path: Path) -> None:
    pipeline.convert_files(
        [ROOT / "domains/cohoma/optimized.anml", ROOT / "problems/cohoma/step1.optimized.anml"],
        "hddl",
        tmp_path,
    )
    job = pipeline.plan(
        [tmp_path / "domain.hddl", tmp_path / "problem.hddl"],
        mode="optimal",
        max_depth=6,
        timeout=120,
    )
    # Aries's orderings separate dependent events by 0.1 (docs/validate.md): the plan ends
    # at 28.3 where the operator's view rounds to 28:00, as for the mission itself
    assert job.result.status == "optimal" and 28 <= job.result.makespan < 29
    assert job.validation is not None and job.validation.valid
    assert "makespan 28:00 (optimal within depth 6)" in pipeline.plan_output(job).out
