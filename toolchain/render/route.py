"""The route model's template context: a mission and its candidate routes
(:class:`toolchain.routes.Selection`) turned into the facts and methods the templates print."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Collection, Sequence
from typing import Any

from toolchain.mission import Mission
from toolchain.objective import Distances, Job
from toolchain.render.cohoma import Fact, change_facts, domain_context, objects_by_type, whole
from toolchain.routes.choose import Choice
from toolchain.routes.problem import Explore, Secure
from toolchain.routes.selection import Selection, group_label, layout, need_task, park_label
from toolchain.routes.symmetry import Symmetry, need_order


def route_domain_context(
    mission: Mission, selection: Selection, counted: Sequence[str] = ()
) -> dict[str, Any]:
    return {**domain_context(mission, counted=counted), "shared": selection.shared}


def route_problem_context(
    selection: Selection,
    symmetry: bool = True,
    counted: Sequence[str] = (),
    kept: Collection[Job] = (),
    moves: Collection[tuple[str, str, str]] | None = None,
) -> dict[str, Any]:
    """``symmetry``: identical robots restricted to the needs their rank allows
    (:mod:`toolchain.routes.symmetry`; the heuristic's plans are renamed to match).
    ``counted``: the distance counters of further criteria (their ``dist`` facts).
    ``moves``: the only robot moves written (robot, from, to; None: every one it may need)."""
    problem = selection.problem
    allowed = Symmetry(problem, need_order(selection), symmetry).allowed
    mission = problem.mission
    objects = objects_by_type(mission)

    walks: dict[str, set[tuple[str, str]]] = defaultdict(set)  # group -> hops walked
    explorations: dict[str, set[tuple[str, str]]] = {"air": set(), "ground": set()}
    securings = []
    for _, _, route in selection.routes():
        for hop in route.hops:
            walks[route.group.name].add((hop.f, hop.t))
            for need in hop.needs:
                if isinstance(need, Explore):
                    explorations[need.mode].add(need.edge.ends)
                elif need.obstacle not in securings:
                    securings.append(need.obstacle)
    edges = sorted({e for pairs in walks.values() for e in pairs})

    # where each robot may act, hence where it may have to move
    sites: dict[str, set[str]] = {r.name: set() for r in problem.robots}
    for mode, pairs in explorations.items():
        for ends in sorted(pairs):
            for r in allowed(Explore(mission.edge(ends), mode)):  # type: ignore[arg-type]
                sites[r.name].update(ends)
    for o in securings:
        if problem.on_site(o):
            for r in allowed(Secure(o)):
                sites[r.name].add(o.at)

    path: list[Fact] = []
    dur: list[Fact] = []
    dist: list[Fact] = []
    lengths = Distances(mission, complete=True)
    for group in problem.groups:
        for f, t in sorted(walks[group.name]):
            path.append(Fact("path", (group.name, f, t)))
            dur.append(Fact("dur", (group.name, f, t), str(mission.duration(group.kind, (f, t)))))
            if "human_distance" in counted:
                dist.append(Fact("dist", (group.name, f, t), whole(lengths.move(group.name, f, t))))
    order = {loc.name: i for i, loc in enumerate(mission.locations)}
    for r in problem.robots:
        kind = problem.kind(r)
        targets = sorted(sites[r.name], key=order.__getitem__)
        goal = problem.goals.get(r.name)  # its last move: from anywhere it may be
        places = sorted({*targets, goal} if goal is not None else targets, key=order.__getitem__)
        for a in sorted({r.at, *targets}, key=order.__getitem__):
            for b in places:
                minutes = problem.move(kind, a, b)
                if moves is not None and (r.name, a, b) not in moves:
                    continue
                if a != b and minutes is not None:
                    path.append(Fact("path", (r.name, a, b)))
                    dur.append(Fact("dur", (r.name, a, b), str(minutes)))
                    if "robot_distance" in counted:
                        dist.append(Fact("dist", (r.name, a, b), whole(lengths.move(r.name, a, b))))

    explore: list[Fact] = []
    for mode, pairs in explorations.items():
        for ends in sorted(pairs, key=lambda p: (order[p[0]], order[p[1]])):
            edge = mission.edge(ends)
            for r in allowed(Explore(edge, mode)):  # type: ignore[arg-type]
                explore_minutes = str(mission.explore_duration(problem.kind(r), edge))
                for f, t in (edge.ends, edge.ends[::-1]):
                    explore.append(Fact(f"can_explore_{mode}", (r.name, f, t)))
                    explore.append(Fact("edur", (r.name, f, t), explore_minutes))

    obstacles: list[Fact] = []
    for o in securings:
        obstacles.append(Fact("obs_loc", (o.name,), o.at))
        obstacles += [Fact("can_secure", (r.name, o.name)) for r in allowed(Secure(o))]

    initial = [Fact("loc", (v.name,), v.at) for v in mission.vehicles]
    walked = {frozenset(e) for e in edges}
    for mode, explored in (("air", mission.explored_air), ("ground", mission.explored_ground)):
        for edge in explored:
            if frozenset(edge.ends) in walked:
                for f, t in (edge.ends, edge.ends[::-1]):
                    initial.append(Fact(f"explored_{mode}", (f, t)))
    blocked = dict.fromkeys(o.at for o in securings)  # a place may hold several
    initial += [Fact("clear", (place,), "false") for place in blocked]

    routes = []
    for candidates, index, route in selection.routes():
        hops = []
        for hop, step in zip(route.hops, layout(route), strict=True):
            needs = []
            for label, need in step.needs:
                task, args = need_task(need)
                needs.append({"label": label, "task": f"{task}({', '.join(args)})"})
            hops.append({"f": hop.f, "t": hop.t, "label": step.walk, "needs": needs})
        routes.append(
            {
                "method": selection.method(route, index),
                "group": candidates.group.name,
                "text": str(route),
                "bound": f"{float(route.bound):g}",
                "hops": hops,
            }
        )
    return {
        "objects": [{"type": t, "names": names} for t, names in objects.items() if names],
        "path": path,
        "dur": dur,
        "dist": dist + (change_facts(explore + obstacles, kept) if "changes" in counted else []),
        "explore": explore,
        "obstacles": obstacles,
        "initial": initial,
        "routes": routes,
        "closed": selection.closed,
        "groups": [{"name": c.group.name, "label": group_label(c.group)} for c in selection.groups],
        "parks": [
            {"robot": robot, "at": at, "label": park_label(robot)}
            for robot, at in problem.goals.items()
        ],
    }


def render_route(
    mission: Mission,
    source: str,
    choice: Choice | None = None,
    counted: Sequence[str] = (),
    kept: Collection[Job] = (),
) -> tuple[str, str]:
    """The route model's domain and problem files for ``mission``, headers included, with the
    routes of ``choice`` (default: :func:`toolchain.routes.choose.choose`) and its symmetry
    breaking; ``counted``: the counters of further criteria (none by default: the makespan's
    model; :func:`toolchain.render.cohoma.counters`)."""
    from toolchain.render.environment import render_template, with_header
    from toolchain.routes.choose import choose

    choice = choice or choose(mission)
    selection = choice.selection
    domain = render_template(
        "cohoma/route.anml.j2", route_domain_context(mission, selection, counted)
    )
    problem = render_template(
        "cohoma/route_problem.anml.j2",
        route_problem_context(selection, choice.symmetry, counted, kept, _moves(choice)),
    )
    return (
        with_header(domain, source, "domains/cohoma/route.anml.j2"),
        with_header(problem, source, "domains/cohoma/route_problem.anml.j2"),
    )


def _moves(choice: Choice) -> set[tuple[str, str, str]] | None:
    """The robot moves of the choice's schedule, when its model is the schedule's alone."""
    if not choice.schedule_only:
        return None
    schedule = choice.schedule
    out = {(j.robot, j.origin, j.at) for j in schedule.jobs if j.origin is not None}
    return out | {(p.robot, p.origin, p.at) for p in schedule.parks if p.origin is not None}
