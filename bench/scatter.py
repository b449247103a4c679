"""Seeded arenas of a second design, independent of bench/arena.py's grid: random points
joined by their Gabriel graph, robots that are as slow as the humans or slower, for tests
and the scale table of `make bench`.

    python -m bench.scatter 36 --uavs 3 --ugvs 6 --traps 4 --seed 1 > field.toml

* **Places**: ``n`` points drawn in a square (about 9 square units per point, the grid's
  density), none closer than 1.2 units to another.
* **Edges**: the Gabriel graph (``a``–``b`` when no other point lies in the circle whose
  diameter is ``a``–``b``): planar, connected, about two edges per place, with degrees and
  angles unlike a grid's; each edge as long as its ends are apart (one decimal, rounded up).
  Some edges are for UAVs only, and a few are closed to UGVs (and known explored by ground);
  the humans' start and goal stay joined.
* **Fleet**: per seed, the robots move at 1/3 to 1/6 unit per minute (the humans walk at
  1/3) and explore at that speed or up to twice slower; each robot starts at a random place
  (some with the humans); some edges are known explored already.
* **Humans**: one group, or two (per seed), from near one side of the square to near the
  opposite one.
* **Obstacles**: traps secured on site (by either kind, 8–20 min per seed), and jammers
  made safe from a distance by a UAV.
"""

from __future__ import annotations

import argparse
import math
import random
from fractions import Fraction

import networkx as nx

from toolchain.mission import (
    Edge,
    Goal,
    Kind,
    Location,
    Mission,
    Obstacle,
    ObstacleType,
    Units,
    Vehicle,
    parse_mission,
    to_toml,
)

AREA_PER_PLACE = 9.0
MIN_APART = 1.2
HUMANS = Kind("Humans", "walk", False, Fraction(1, 3), Fraction(1, 3))


def _points(rng: random.Random, n: int) -> list[tuple[float, float]]:
    side = math.sqrt(AREA_PER_PLACE * n)
    points: list[tuple[float, float]] = []
    while len(points) < n:
        p = (rng.uniform(0, side), rng.uniform(0, side))
        if all(math.dist(p, q) >= MIN_APART for q in points):
            points.append(p)
    return points


def gabriel(points: list[tuple[float, float]]) -> list[tuple[int, int]]:
    """The pairs with no third point inside the circle on their diameter."""
    pairs = []
    for i, a in enumerate(points):
        for j in range(i + 1, len(points)):
            b = points[j]
            middle = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
            radius = math.dist(a, b) / 2
            if all(
                math.dist(middle, c) >= radius - 1e-9
                for k, c in enumerate(points)
                if k not in (i, j)
            ):
                pairs.append((i, j))
    return pairs


def scatter(
    places: int,
    *,
    uavs: int = 3,
    ugvs: int = 6,
    traps: int = 4,
    jammers: int | None = None,
    groups: int | None = None,
    explored: float = 0.1,
    seed: int = 0,
) -> Mission:
    """A generated mission (validated: it reads back from its own TOML). ``jammers`` and
    ``groups`` default to a seeded choice (0–2 jammers, 1 or 2 groups); ``explored``: the
    share of edges known explored already, in each mode."""
    rng = random.Random(f"scatter-{places}-{seed}")
    points = _points(rng, places)
    names = [f"P{i + 1}" for i in range(places)]
    pairs = gabriel(points)
    groups = rng.choice((1, 2)) if groups is None else groups
    jammers = rng.choice((0, 1, 2)) if jammers is None else jammers
    # the humans: from near one side to near the opposite one (a random axis)
    axis = rng.randrange(2)

    def along(i: int) -> float:
        return points[i][axis]

    side_places = max(groups, min(places // 3, max(3, places // 8)))
    low = sorted(range(places), key=along)[:side_places]
    high = sorted(range(places), key=along)[-side_places:]
    starts = rng.sample(low, groups)
    goals = rng.sample(high, groups)
    # UAV-only edges and edges closed to UGVs, the humans' ways kept
    walkable = nx.Graph(pairs)
    closed: dict[tuple[int, int], tuple[str, ...]] = {}
    wanted = round(rng.uniform(0.08, 0.18) * len(pairs))
    for pair in rng.sample(pairs, len(pairs)):
        if len(closed) >= wanted:
            break
        walkable.remove_edge(*pair)
        if all(nx.has_path(walkable, s, g) for s, g in zip(starts, goals, strict=True)):
            closed[pair] = ("UAV",) if rng.random() < 0.75 else ("Humans", "UAV")
        else:
            walkable.add_edge(*pair)
    # the fleet: as slow as the humans or slower, exploring at that speed or slower
    pace = Fraction(rng.choice((3, 4, 5)))  # minutes per unit
    uav = Kind("UAV", "fly", True, 1 / pace, 1 / (pace * rng.choice((1, Fraction(3, 2), 2))))
    ugv_pace = pace + rng.choice((0, 1))
    ugv = Kind("UGV", "roll", True, 1 / ugv_pace, 1 / (ugv_pace * rng.choice((1, Fraction(3, 2)))))
    uav = Kind(uav.name, uav.move, True, uav.speed, uav.explore_speed, ("air",))
    ugv = Kind(ugv.name, ugv.move, True, ugv.speed, ugv.explore_speed, ("ground",))
    edges = []
    for a, b in pairs:
        length = Fraction(math.ceil(math.dist(points[a], points[b]) * 10), 10)
        edges.append(Edge(names[a], names[b], length, closed.get((a, b), ("Humans", "UAV", "UGV"))))
    explored_air = tuple(e for e in edges if rng.random() < explored)
    explored_ground = tuple(  # an edge closed to UGVs is walkable once explored by ground
        e
        for e in edges
        if ("UGV" not in e.kinds and "Humans" in e.kinds) or rng.random() < explored
    )

    # the robots: each at a random place, or with the humans
    def base() -> str:
        return names[rng.choice(starts)] if rng.random() < 0.3 else rng.choice(names)

    vehicles = [Vehicle(f"H{i + 1}", "Humans", names[s]) for i, s in enumerate(starts)]
    vehicles += [Vehicle(f"uav{i + 1}", "UAV", base()) for i in range(uavs)]
    vehicles += [Vehicle(f"ugv{i + 1}", "UGV", base()) for i in range(ugvs)]
    trap = ObstacleType("Trap", "Obstacle", ("UAV", "UGV"), rng.randint(8, 20), True)
    jammer = ObstacleType("Jammer", "Obstacle", ("UAV",), rng.randint(5, 15), False)
    free = [i for i in range(places) if i not in (*starts, *goals)]
    placed = rng.sample(free, min(traps + jammers, len(free)))
    obstacles = tuple(
        Obstacle(f"trap{i + 1}", "Trap", names[p]) for i, p in enumerate(placed[:traps])
    )
    obstacles += tuple(
        Obstacle(f"jammer{i + 1}", "Jammer", names[p]) for i, p in enumerate(placed[traps:])
    )
    mission = Mission(
        name=f"scatter-{places}-{uavs}uav-{ugvs}ugv-{traps}traps-seed{seed}",
        units=Units(Fraction(100), Fraction(1)),
        locations=tuple(
            Location(n, round(x, 2), round(y, 2)) for n, (x, y) in zip(names, points, strict=True)
        ),
        kinds=(HUMANS, uav, ugv),
        edges=tuple(edges),
        vehicles=tuple(vehicles),
        obstacle_types=(trap, jammer) if jammers else (trap,),
        obstacles=obstacles,
        explored_air=explored_air,
        explored_ground=explored_ground,
        objective=tuple(Goal(f"H{i + 1}", names[g]) for i, g in enumerate(goals)),
    )
    return parse_mission(to_toml(mission), f"<{mission.name}>")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("places", type=int)
    parser.add_argument("--uavs", type=int, default=3)
    parser.add_argument("--ugvs", type=int, default=6)
    parser.add_argument("--traps", type=int, default=4)
    parser.add_argument("--jammers", type=int, default=None, help="default: seeded 0-2")
    parser.add_argument("--groups", type=int, default=None, help="default: seeded 1 or 2")
    parser.add_argument("--explored", type=float, default=0.1, help="share explored, per mode")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    mission = scatter(
        args.places,
        uavs=args.uavs,
        ugvs=args.ugvs,
        traps=args.traps,
        jammers=args.jammers,
        groups=args.groups,
        explored=args.explored,
        seed=args.seed,
    )
    print(to_toml(mission), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
