"""What the report shows of a plan: the operator timelines of a plan document
(:mod:`toolchain.document`, read with ``need="view"``), checked against the mission."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from toolchain.diagnostics import Diagnostic
from toolchain.document import (
    JsonPath,
    PlanDocument,
    ViewStep,
    limited,
    read_data,
    read_json_file,
)
from toolchain.mission import Mission
from toolchain.mission.load import known


@dataclass(frozen=True)
class Bar:
    """One step of a vehicle's timeline, in minutes from the start of the plan."""

    start: float
    end: float
    kind: str
    text: str
    target: str | None = None
    route: tuple[str, ...] = ()
    mode: str | None = None
    obstacle: str | None = None


@dataclass(frozen=True)
class ReportPlan:
    """What the report shows of a plan: the timelines, the makespan and the verdict."""

    timelines: dict[str, tuple[Bar, ...]]
    makespan: float
    status: str | None = None
    optimality: str | None = None
    criteria: tuple[str, ...] = ()
    """The further criteria's lines (the plan document's ``criteria``, makespan aside)."""
    charges: dict[str, tuple[tuple[float, float], ...]] = field(default_factory=dict)
    """Each robot's battery level (minute, level) after each change, from minute 0, as the
    validator computes it on the chronicles (toolchain.validate.battery)."""

    @property
    def end(self) -> float:
        """The last minute drawn: the makespan, or a later step end."""
        ends = [b.end for bars in self.timelines.values() for b in bars]
        return max([self.makespan, *ends])


def _bar(step: ViewStep) -> Bar:
    start, end = float(step.start), float(step.end)
    return Bar(start, end, step.kind, step.text, step.target, step.route, step.mode, step.obstacle)


def _joined(mission: Mission, vehicle: str, a: str, b: str) -> bool:
    """Whether a step may go from ``a`` to ``b``: an edge, or for a robot a shortest path
    (the optimized model moves robots on the complete graph of its kind)."""
    try:
        mission.edge(a, b)
        return True
    except KeyError:
        kind = mission.kind_of(vehicle)
        return kind.robot and (a, b) in mission.complete_graph(kind)


def _checked(document: PlanDocument, mission: Mission) -> ReportPlan:
    """The timelines of ``document`` when every name in them is the mission's; at most
    LIMIT problems, positioned in the document."""
    at = document.locator
    document.time_unit(mission.units.time)  # a stated unit must be the mission's
    errors: list[Diagnostic] = []

    def is_known(path: JsonPath, name: str, what: str, names: Sequence[str]) -> bool:
        if name in names:
            return True
        errors.append(at.error(path, f"unknown {what} {name!r} ({known(names)})"))
        return False

    vehicles = [v.name for v in mission.vehicles]
    locations = [loc.name for loc in mission.locations]
    obstacles = [o.name for o in mission.obstacles]
    timelines: dict[str, tuple[Bar, ...]] = {}
    for timeline in document.timelines:
        if not is_known((*timeline.path, "name"), timeline.vehicle, "vehicle", vehicles):
            continue
        bars = []
        for step in timeline.steps:
            before = len(errors)
            if step.target is not None and step.kind != "action":
                is_known((*step.path, "target"), step.target, "location", locations)
            good = all(  # every unknown location is said
                [
                    is_known((*step.path, "route", k), loc, "location", locations)
                    for k, loc in enumerate(step.route)
                ]
            )
            for k, (a, b) in enumerate(itertools.pairwise(step.route) if good else ()):
                if not _joined(mission, timeline.vehicle, a, b):
                    errors.append(
                        at.error(
                            (*step.path, "route", k + 1),
                            f"no edge between {a!r} and {b!r} in the mission",
                            "was this plan made for another mission?",
                        )
                    )
            if step.obstacle is not None:
                is_known((*step.path, "obstacle"), step.obstacle, "obstacle", obstacles)
            if len(errors) == before:
                bars.append(_bar(step))
        timelines[timeline.vehicle] = tuple(bars)
    if errors:
        raise limited(errors, at.file, "was this plan made for another mission?")
    ordered = {v: timelines[v] for v in vehicles if v in timelines}
    ends = [b.end for bars in ordered.values() for b in bars]
    makespan = float(document.makespan) if document.makespan is not None else max(ends, default=0.0)
    further = tuple(c for c in document.criteria if not c.startswith("makespan "))
    return ReportPlan(ordered, makespan, document.status, document.optimality, further)


def plan_from_doc(doc: Any, mission: Mission, file: str = "<plan>") -> ReportPlan:
    """A plan document (already decoded) checked against ``mission``; unpositioned errors."""
    return _checked(read_data(doc, file, need="view"), mission)


def read_plan(path: str | Path, mission: Mission) -> ReportPlan:
    """Read PLAN.json and check it against ``mission``; every problem is positioned."""
    return _checked(read_json_file(path, need="view"), mission)
