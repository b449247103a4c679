"""The CoHoMa models' template context: a mission turned into the facts the templates print."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Literal

from toolchain.diagnostics import HanmlError
from toolchain.mission import Edge, Mission
from toolchain.objective import Distances, Job

ModelName = Literal["natural", "optimized", "route"]
MODELS: tuple[ModelName, ...] = ("natural", "optimized", "route")
"""The paper's two models, and the route model (docs/model.md; render/route.py)."""

# Sound reformulations of the optimized model (docs/model.md, "Tightening the optimized
# model"); the natural model is the paper's and gets none.
TIGHTENINGS: tuple[str, ...] = (
    "robot_goto_once",  # robots reach any target in one move of the complete graph
    "robot_freedom_no_goto",  # a robot's free steps explore or secure (each has its goto)
    "human_freedom_once",  # humans' freedom is one goto, which walks any route
    "explore_walkable",  # explore only edges humans may walk, unexplored, once per edge
)

# the paper's vehicle types, one per way of moving
CATEGORY = {"walk": "Humans", "fly": "UAV", "roll": "UGV"}


@dataclass(frozen=True)
class Fact:
    """One static fact or initial value: ``name(args) := value``."""

    name: str
    args: tuple[str, ...]
    value: str = "true"

    def __str__(self) -> str:
        return f"{self.name}({', '.join(self.args)}) := {self.value};"


def whole(length: Fraction) -> str:
    if length.denominator != 1:  # the mission's loader refuses such lengths
        raise ValueError(f"a distance counter needs whole lengths, got {length}")
    return str(length.numerator)


def _both_ways(edge: Edge) -> tuple[tuple[str, str], tuple[str, str]]:
    return (edge.a, edge.b), (edge.b, edge.a)


def counters(mission: Mission) -> list[str]:
    """The integer fluents the models count for the mission's further criteria."""
    from toolchain.objective import COUNTERS

    return [COUNTERS[c] for c in mission.minimize if c in COUNTERS]


def domain_context(
    mission: Mission, tight: tuple[str, ...] = (), counted: Sequence[str] = ()
) -> dict[str, Any]:
    kind_types = [
        {"name": k.name, "parent": CATEGORY[k.move]}
        for k in mission.kinds
        if k.name != CATEGORY[k.move]
    ]
    obstacle_types = [
        {
            "name": t.name,
            "parent": t.parent,
            "duration": t.secure_duration,
            "on_site": t.on_site,
        }
        for t in mission.obstacle_types
    ]
    return {
        "mission": mission.name,
        "kind_types": kind_types,
        "obstacle_types": obstacle_types,
        "has_remote": any(not t.on_site for t in mission.obstacle_types),
        "has_on_site": any(t.on_site for t in mission.obstacle_types),
        "battery": has_batteries(mission),
        "tight": tight,
        "crowded": bool(crowded(mission)),
        "counters": list(counted),
    }


def crowded(mission: Mission) -> dict[str, list[str]]:
    """The places that hold several unsecured obstacles, and their names. The paper's models
    refuse them (one ``clear(l)`` per place: securing one obstacle would clear it); the route
    model plans them, every obstacle secured, and then holds a robot's position while it
    secures on site, so that it secures one at a time (docs/model.md, "The route model")."""
    at: dict[str, list[str]] = defaultdict(list)
    for o in mission.unsecured_obstacles:
        at[o.at].append(o.name)
    return {place: names for place, names in at.items() if len(names) > 1}


def has_batteries(mission: Mission) -> bool:
    """Whether some robot of the mission has a battery (the models then track charges)."""
    return bool(mission.batteries and mission.batteries.robots)


def battery_facts(
    mission: Mission, dur: list[Fact], explore: list[Fact], complete: bool
) -> list[Fact]:
    """Each robot's battery as integer constants, and its initial charge (the robots without
    a battery get 0 everywhere: they use nothing and never recharge). ``complete``: robots
    move on the complete graph, a move the length of :meth:`Mission.complete_distances` (of
    the fastest ways, a shortest one, as the distance criteria count it); else one edge."""
    assert mission.batteries is not None
    out: list[Fact] = []
    robots = {r.name: r for r in mission.robots}
    for r in mission.robots:
        b = mission.battery(r)
        out.append(Fact("capacity", (r.name,), str(b.capacity if b else 0)))
        out.append(Fact("reserve", (r.name,), str(b.reserve if b else 0)))
        out.append(Fact("recharge_dur", (r.name,), str(max(1, b.recharge_duration) if b else 1)))
    for fact in dur:
        robot = robots.get(fact.args[0])
        if robot is not None:
            f, t = fact.args[1:]
            length = (
                mission.complete_distances(robot.kind)[(f, t)]
                if complete
                else mission.edge(f, t).length
            )
            use = mission.move_use(robot, length, int(fact.value))
            out.append(Fact("move_use", fact.args, str(use)))
    for fact in explore:
        if fact.name == "edur":
            use = mission.explore_use(fact.args[0], fact.args[1:])  # type: ignore[arg-type]
            out.append(Fact("explore_use", fact.args, str(use)))
    for o in mission.obstacles:
        secured_by = mission.obstacle_type(o.type).secured_by
        for r in mission.robots:
            if r.kind in secured_by:
                out.append(Fact("secure_use", (r.name, o.name), str(mission.secure_use(r, o.type))))
    out += [Fact("charger", (loc,)) for loc in mission.batteries.charging]
    return out


def worth_exploring(mission: Mission, edge: Edge, mode: str) -> bool:
    """An exploration in ``mode`` can help: humans may walk the edge, it is not explored in
    that mode yet, and every mode it still lacks has a robot able to explore it."""
    if not any(mission.can_use(k, edge) for k in mission.human_kinds):
        return False
    if mission.is_explored(edge, mode):  # type: ignore[arg-type]
        return False
    return all(
        mission.is_explored(edge, m)
        or any(m in k.explores and mission.can_use(k, edge) for k in mission.robot_kinds)
        for m in ("air", "ground")
    )


def objects_by_type(mission: Mission) -> dict[str, list[str]]:
    """The mission's objects under their ANML type: vehicles by kind, the locations, the
    obstacles by type (what every problem template declares)."""
    objects: dict[str, list[str]] = defaultdict(list)
    for v in mission.vehicles:
        objects[v.kind].append(v.name)
    objects["Location"] = [loc.name for loc in mission.locations]
    for o in mission.obstacles:
        objects[o.type].append(o.name)
    return objects


def change_facts(facts: Sequence[Fact], kept: Collection[Job]) -> list[Fact]:
    """For the ``changes`` counter: each exploration and securing a problem allows
    (its ``can_explore_*`` and ``can_secure`` facts) counts 0 when it is a job of the
    previous plan (``kept``), else 1."""
    out = []
    for fact in facts:
        if fact.name.startswith("can_explore_"):
            mode = fact.name.removeprefix("can_explore_")
            r, f, t = fact.args
            job: Job = (mode, r, frozenset((f, t)))
            out.append(Fact(f"change_{mode}", fact.args, "0" if job in kept else "1"))
        elif fact.name == "can_secure":
            r, o = fact.args
            job = ("secure", r, frozenset((o,)))
            out.append(Fact("change_secure", fact.args, "0" if job in kept else "1"))
    return out


def problem_context(
    mission: Mission,
    model: ModelName,
    tight: tuple[str, ...] = (),
    counted: Sequence[str] = (),
    kept: Collection[Job] = (),
) -> dict[str, Any]:
    for location, names in crowded(mission).items():
        raise HanmlError(
            f"{mission.file or mission.name}: {location} holds {len(names)} unsecured "
            f"obstacles ({', '.join(names)}); the paper's models allow one per location: "
            "secure or merge them, or plan with the route model (the default)"
        )
    objects = objects_by_type(mission)

    path: list[Fact] = []
    dur: list[Fact] = []
    explore: list[Fact] = []
    dist: list[Fact] = []
    lengths = Distances(mission, complete=model == "optimized")
    for v in mission.vehicles:
        kind = mission.kind_of(v)
        counted_here = ("robot_distance" if kind.robot else "human_distance") in counted
        if kind.robot and model == "optimized":
            for (f, t), minutes in mission.complete_graph(kind).items():
                path.append(Fact("path", (v.name, f, t)))
                dur.append(Fact("dur", (v.name, f, t), str(minutes)))
                if counted_here:
                    dist.append(Fact("dist", (v.name, f, t), whole(lengths.move(v.name, f, t))))
        else:
            for edge in mission.edges_for(kind):
                for f, t in _both_ways(edge):
                    path.append(Fact("path", (v.name, f, t)))
                    dur.append(Fact("dur", (v.name, f, t), str(mission.duration(kind, edge))))
                    if counted_here:
                        dist.append(Fact("dist", (v.name, f, t), whole(edge.length)))
        for mode in kind.explores:
            for edge in mission.edges_for(kind):
                if "explore_walkable" in tight and not worth_exploring(mission, edge, mode):
                    continue
                explore_minutes = str(mission.explore_duration(kind, edge))
                for f, t in _both_ways(edge):
                    explore.append(Fact(f"can_explore_{mode}", (v.name, f, t)))
                    explore.append(Fact("edur", (v.name, f, t), explore_minutes))

    if "explore_walkable" in tight:
        explore += [
            Fact("explore_edge", e.ends)
            for e in mission.edges
            if any(worth_exploring(mission, e, m) for m in ("air", "ground"))
        ]

    obstacles: list[Fact] = []
    for o in mission.obstacles:
        obstacles.append(Fact("obs_loc", (o.name,), o.at))
        secured_by = mission.obstacle_type(o.type).secured_by
        for r in mission.robots:
            if r.kind in secured_by:
                obstacles.append(Fact("can_secure", (r.name, o.name)))

    initial = [Fact("loc", (v.name,), v.at) for v in mission.vehicles]
    for mode, edges in (("air", mission.explored_air), ("ground", mission.explored_ground)):
        for edge in edges:
            for f, t in _both_ways(edge):
                initial.append(Fact(f"explored_{mode}", (f, t)))
    initial += [Fact("clear", (o.at,), "false") for o in mission.unsecured_obstacles]
    initial += [Fact("secured", (o.name,)) for o in mission.obstacles if o.secured]
    complete = model == "optimized"
    batteries = battery_facts(mission, dur, explore, complete) if has_batteries(mission) else []
    for r in mission.robots if batteries else ():
        b = mission.battery(r)
        initial.append(Fact("charge", (r.name,), str(b.initial if b else 0)))

    return {
        "mission": mission.name,
        "model": model,
        "objects": [{"type": t, "names": names} for t, names in objects.items() if names],
        "path": path,
        "dur": dur,
        "dist": dist + (change_facts(explore + obstacles, kept) if "changes" in counted else []),
        "explore": explore,
        "obstacles": obstacles,
        "batteries": batteries,
        "initial": initial,
        "goals": [{"vehicle": g.vehicle, "at": g.at} for g in mission.objective],
        "vehicles": [v.name for v in mission.vehicles],
        "tight": tight,
    }


BASE_DEPTH = 4  # freedom -> freedom_step -> freedom_once -> explore -> explore_once -> action


def depth_bound(mission: Mission, model: ModelName = "optimized") -> int:
    """The decomposition depth to plan within, chosen from the mission.

    For each human group, take its fewest-hop route to the objective (on the edges humans
    may walk) and count its hops plus the unsecured obstacles on it: that is how many free
    steps (an exploration or a securing each) a robot needs to open that route. Depth
    ``BASE_DEPTH + steps`` is enough for every robot to take that many steps, so the plan
    that follows the obvious route and everything shorter within the same budget is
    searched; the result is *optimal within that depth*.

    In the natural model a robot's detour to a charging location and back is part of its
    edge-by-edge goto: on a battery mission, that model gets twice the most hops from a
    location to its nearest charging location on top (the optimized model's recharges ride
    on its one-move goto: no extra depth).
    """
    import networkx as nx

    unsecured = {o.at for o in mission.unsecured_obstacles}
    steps = 0
    for goal in mission.objective:
        kind = mission.kind_of(goal.vehicle)
        graph = nx.Graph([e.ends for e in mission.edges_for(kind)])
        start = mission.vehicle(goal.vehicle).at
        try:
            route = nx.shortest_path(graph, start, goal.at)
        except (nx.NetworkXNoPath, nx.NodeNotFound):
            continue
        steps = max(steps, len(route) - 1 + sum(1 for loc in route if loc in unsecured))
    if model == "natural" and has_batteries(mission) and mission.batteries:
        steps += 2 * _charger_hops(mission, mission.batteries.charging)
    return BASE_DEPTH + steps


def _charger_hops(mission: Mission, chargers: tuple[str, ...]) -> int:
    """The most edges from a location to its nearest charging location (on the edges some
    robot may use)."""
    import networkx as nx

    graph = nx.Graph([e.ends for k in mission.robot_kinds for e in mission.edges_for(k)])
    sources = [c for c in chargers if c in graph]
    if not sources:
        return 0
    hops = nx.multi_source_dijkstra_path_length(graph, sources)
    return int(max(hops.values(), default=0))


def render_model(
    mission: Mission,
    model: ModelName,
    source: str,
    tight: tuple[str, ...] | None = None,
    counted: Sequence[str] = (),
    kept: Collection[Job] = (),
) -> tuple[str, str]:
    """The domain and problem files of ``model`` for ``mission``, headers included.

    ``tight``: the tightenings of the optimized model to apply (default: all of them).
    ``counted``: the counters of further criteria to render (:func:`counters`; none by
    default: the makespan's model, the one ``hanml render`` writes).
    """
    from toolchain.render.environment import render_template, with_header

    if model not in MODELS:
        raise HanmlError(f"unknown model {model!r} (known: {', '.join(MODELS)})")
    if model == "route":
        from toolchain.render.route import render_route

        if tight:
            raise HanmlError("the route model takes no tightening")
        return render_route(mission, source)
    domain_template = f"cohoma/{model}.anml.j2"
    problem_template = "cohoma/problem.anml.j2"
    if tight is None:
        tight = TIGHTENINGS if model == "optimized" else ()
    unknown = sorted(set(tight) - set(TIGHTENINGS))
    if model == "natural" and tight:
        raise HanmlError("the natural model is the paper's: it takes no tightening")
    if unknown:
        raise HanmlError(
            f"unknown tightening {', '.join(unknown)} (known: {', '.join(TIGHTENINGS)})"
        )
    domain = render_template(domain_template, domain_context(mission, tight, counted))
    problem = render_template(
        problem_template, problem_context(mission, model, tight, counted, kept)
    )
    return (
        with_header(domain, source, f"domains/{domain_template}"),
        with_header(problem, source, f"domains/{problem_template}", domain=domain),
    )
