"""Floors of the further criteria (robot distance, human distance, actions) over every plan
whose humans take routes of a closed selection: a plan that meets them is proven minimal
with no solve (docs/mission.md, "Objective")."""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

from toolchain.routes.problem import Explore, Need
from toolchain.routes.selection import Selection

PRODUCT_CAP = 10_000
"""At most this many combinations of the groups' routes are looked at (past it: no floor)."""


def floors(selection: Selection) -> dict[str, Fraction] | None:
    """The least value each criterion can take in a plan whose groups walk routes of
    ``selection``, when its route set is closed (every route left out cannot keep the
    makespan); else None. Each need of a route is met by its own action, an exploration
    covers its edge (so counts the edge's length in the robots' distance), and each hop is a
    walk along its edge: whatever else a plan does only adds to these."""
    if not selection.closed:
        return None
    groups = [c.routes for c in selection.groups]
    if not groups or any(not routes for routes in groups):
        return None
    if math.prod(len(routes) for routes in groups) > PRODUCT_CAP:
        return None
    best: dict[str, Fraction] = {}
    for combination in itertools.product(*groups):
        needs: set[Need] = set()
        walked = Fraction(0)
        walks = 0
        for route in combination:
            for hop in route.hops:
                walks += 1
                walked += Fraction(hop.edge.length)
                needs.update(hop.needs)
        explored = sum(
            (Fraction(n.edge.length) for n in needs if isinstance(n, Explore)), Fraction(0)
        )
        values = {
            "robot_distance": explored,
            "human_distance": walked,
            "actions": Fraction(walks + len(needs)),
        }
        for criterion, value in values.items():
            best[criterion] = min(best.get(criterion, value), value)
    return best
