"""Seeded arenas for the scale table of `make bench`: a W×H grid with perturbed coordinates,
some UAV-only edges, known traps, the humans from one corner to the opposite one, and a
fleet of UAVs and UGVs at the humans' corner.

    python -m bench.arena 6 6 --uavs 3 --ugvs 6 --traps 4 --seed 1 > arena.toml

The kinds are the reference mission's (problems/cohoma/step1.toml): humans 3 min per 100 m,
UAVs and UGVs 100 m/min, exploring as fast as they move, traps secured on site in 15 min by
either kind. Lengths are in units of 100 m; grid spacing is 3 units, each coordinate moved
by up to ``jitter`` units, each edge as long as its ends are apart (one decimal, rounded up).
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

SPACING = 3.0
KINDS = (
    Kind("Humans", "walk", False, Fraction(1, 3), Fraction(1, 3)),
    Kind("UAV", "fly", True, Fraction(1), Fraction(1), ("air",)),
    Kind("UGV", "roll", True, Fraction(1), Fraction(1), ("ground",)),
)
TRAP = ObstacleType("Trap", "Obstacle", ("UAV", "UGV"), 15, True)
JAMMER = ObstacleType("Jammer", "Obstacle", ("UAV",), 10, False)  # made safe from a distance


def name(row: int, col: int) -> str:
    return f"L{row}_{col}"


def arena(
    width: int,
    height: int,
    *,
    uavs: int = 1,
    ugvs: int = 1,
    traps: int = 2,
    jammers: int = 0,
    seed: int = 0,
    jitter: float = 0.6,
    uav_only: float = 0.1,
    explore_pace: Fraction | None = None,
    spread: bool = False,
) -> Mission:
    """A generated mission (validated: it reads back from its own TOML)."""
    rng = random.Random(seed)
    fleet_kinds: tuple[Kind, ...] = KINDS
    if explore_pace is not None:  # robots explore slower than they move
        fleet_kinds = tuple(
            Kind(k.name, k.move, k.robot, k.speed, 1 / explore_pace, k.explores) if k.robot else k
            for k in KINDS
        )
    where = {
        (r, c): (
            c * SPACING + rng.uniform(-jitter, jitter),
            r * SPACING + rng.uniform(-jitter, jitter),
        )
        for r in range(height)
        for c in range(width)
    }
    start, goal = (0, 0), (height - 1, width - 1)
    pairs = [((r, c), (r, c + 1)) for r in range(height) for c in range(width - 1)]
    pairs += [((r, c), (r + 1, c)) for r in range(height - 1) for c in range(width)]
    cliffs: set[tuple[tuple[int, int], tuple[int, int]]] = set()
    walkable = nx.Graph(pairs)
    for pair in rng.sample(pairs, len(pairs)):
        if len(cliffs) >= round(uav_only * len(pairs)):
            break
        if start in pair or goal in pair:
            continue
        walkable.remove_edge(*pair)
        if nx.has_path(walkable, start, goal) and all(d > 0 for _, d in walkable.degree()):
            cliffs.add(pair)
        else:
            walkable.add_edge(*pair)
    edges = []
    for a, b in pairs:
        (xa, ya), (xb, yb) = where[a], where[b]
        length = Fraction(math.ceil(math.hypot(xa - xb, ya - yb) * 10), 10)
        kinds = ("UAV",) if (a, b) in cliffs else ("Humans", "UAV", "UGV")
        edges.append(Edge(name(*a), name(*b), length, kinds))
    inner = [p for p in where if p not in (start, goal)]
    trapped = rng.sample(inner, min(traps + jammers, len(inner)))
    here = name(*start)
    corners = [name(*start), name(0, width - 1), name(height - 1, 0), name(*goal)]

    def base(i: int) -> str:  # spread: robots start at the corners in turn
        return corners[i % len(corners)] if spread else here

    vehicles = [Vehicle("H", "Humans", here)]
    vehicles += [Vehicle(f"uav{i + 1}", "UAV", base(i)) for i in range(uavs)]
    vehicles += [Vehicle(f"ugv{i + 1}", "UGV", base(i + 1)) for i in range(ugvs)]
    mission = Mission(
        name=f"arena-{width}x{height}-{uavs}uav-{ugvs}ugv-{traps}traps-seed{seed}",
        units=Units(Fraction(100), Fraction(1)),
        locations=tuple(
            Location(name(*p), round(x, 2), round(y, 2)) for p, (x, y) in where.items()
        ),
        kinds=fleet_kinds,
        edges=tuple(edges),
        vehicles=tuple(vehicles),
        obstacle_types=(TRAP, JAMMER) if jammers else (TRAP,),
        obstacles=tuple(
            Obstacle(f"trap{i + 1}", "Trap", name(*p)) for i, p in enumerate(trapped[:traps])
        )
        + tuple(
            Obstacle(f"jammer{i + 1}", "Jammer", name(*p)) for i, p in enumerate(trapped[traps:])
        ),
        objective=(Goal("H", name(*goal)),),
    )
    return parse_mission(to_toml(mission), f"<{mission.name}>")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("width", type=int)
    parser.add_argument("height", type=int)
    parser.add_argument("--uavs", type=int, default=1)
    parser.add_argument("--ugvs", type=int, default=1)
    parser.add_argument("--traps", type=int, default=2)
    parser.add_argument("--jammers", type=int, default=0, help="secured from a distance")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--explore-pace", type=Fraction, default=None, help="min per 100 m")
    parser.add_argument("--spread", action="store_true", help="robots start at the corners")
    args = parser.parse_args(argv)
    mission = arena(
        args.width,
        args.height,
        uavs=args.uavs,
        ugvs=args.ugvs,
        traps=args.traps,
        jammers=args.jammers,
        seed=args.seed,
        explore_pace=args.explore_pace,
        spread=args.spread,
    )
    print(to_toml(mission), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
