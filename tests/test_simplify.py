"""The operator plan: every simplification rule on constructed plans."""

from __future__ import annotations

import json
from fractions import Fraction as F

from toolchain.document import plan_from_json, plan_to_json
from toolchain.plan import DecompositionNode, Plan, TimedAction
from toolchain.present import clock, json_text, text, to_json
from toolchain.simplify import simplify


def act(i: int, name: str, args: str, start: float, end: float) -> TimedAction:
    begin = F(str(start))
    return TimedAction(f"a{i}", begin, F(str(end)) - begin, name, tuple(args.split()))


def texts(plan: Plan) -> dict[str, list[str]]:
    op = simplify(plan)
    return {
        v: [f"{clock(s.start)}-{clock(s.end)} {s.text}" for s in steps]
        for v, steps in op.timelines.items()
    }


def test_consecutive_robot_moves_merge_and_lose_their_origin() -> None:
    plan = Plan(
        (
            act(1, "fly", "uav1 L1 L5", 0, 4),
            act(2, "fly", "uav1 L5 L10", 4.1, 7.1),
            act(3, "fly", "uav1 L10 L12", 7.2, 10.2),
        )
    )
    assert texts(plan) == {"uav1": ["00:00-10:00 uav1 → L12"]}
    step = simplify(plan).timelines["uav1"][0]
    assert step.route == ("L1", "L5", "L10", "L12") and len(step.actions) == 3


def test_human_walks_merge_but_keep_the_route() -> None:
    plan = Plan(
        (
            act(1, "walk", "H L1 L2", 7.1, 16.1),
            act(2, "walk", "H L2 L7", 16.2, 25.2),
            act(3, "walk", "H L7 L8", 25.3, 37.3),
        )
    )
    assert texts(plan) == {"H": ["07:00-37:00 H → L8 via L2, L7"]}


def test_explorations_and_securing_read_as_sentences() -> None:
    plan = Plan(
        (
            act(1, "explore_ground", "ugv1 L1 L2", 0, 3),
            act(2, "secure_Trap", "uav1 o2 L5", 0.1, 15.1),
            act(3, "explore_air", "uav1 L5 L8", 15.2, 19.2),
        )
    )
    assert texts(plan) == {
        "ugv1": ["00:00-03:00 ugv1 explores L1–L2 (ground)"],
        "uav1": ["00:00-15:00 uav1 secures trap o2 at L5", "15:00-19:00 uav1 explores L5–L8 (air)"],
    }


def test_something_else_of_the_robot_in_between_stops_a_merge() -> None:
    plan = Plan(
        (
            act(1, "fly", "uav1 L1 L5", 0, 4),
            act(2, "explore_air", "uav1 L5 L8", 4.1, 8.1),
            act(3, "fly", "uav1 L8 L11", 8.2, 12.2),
            act(4, "fly", "uav1 L11 L10", 12.3, 14.3),
        )
    )
    assert texts(plan)["uav1"] == [
        "00:00-04:00 uav1 → L5",
        "04:00-08:00 uav1 explores L5–L8 (air)",
        "08:00-14:00 uav1 → L10",
    ]


def test_a_wait_between_moves_is_never_hidden() -> None:
    # the humans reach L5 at 16 and wait until 20 for L5–L8 to be explored
    plan = Plan(
        (
            act(1, "walk", "H L1 L5", 4.1, 16.1),
            act(2, "explore_ground", "ugv1 L5 L8", 16.1, 20.1),
            act(3, "walk", "H L5 L8", 20.2, 32.2),
        )
    )
    assert texts(plan)["H"] == ["04:00-16:00 H → L5", "20:00-32:00 H → L8"]


def test_a_move_is_split_where_another_vehicle_enables_the_next_leg() -> None:
    # no visible wait, but the exploration of L5–L8 ends just as the humans reach L5
    plan = Plan(
        (
            act(1, "walk", "H L1 L5", 4.1, 16.1),
            act(2, "explore_air", "uav1 L5 L8", 12.1, 16.1),
            act(3, "walk", "H L5 L8", 16.2, 28.2),
        )
    )
    assert texts(plan)["H"] == ["04:00-16:00 H → L5", "16:00-28:00 H → L8"]
    # an exploration elsewhere, or long before, does not split it
    plan = Plan(
        (
            act(1, "walk", "H L1 L5", 4.1, 16.1),
            act(2, "explore_air", "uav1 L5 L8", 4.1, 8.1),
            act(3, "walk", "H L5 L8", 16.2, 28.2),
        )
    )
    assert texts(plan)["H"] == ["04:00-28:00 H → L8 via L5"]


def test_epsilons_are_removed_without_inverting_order() -> None:
    plan = Plan(
        (
            act(1, "fly", "uav1 L1 L2", 0.3, 3.3),
            act(2, "roll", "ugv1 L1 L3", 0.2, 3.2),
            act(3, "walk", "H L1 L5", 0.1, 12.1),
        )
    )
    op = simplify(plan)
    starts = [(s.vehicle, s.start) for s in op.steps]
    assert [s for _, s in starts] == [0, 0, 0]
    assert op.makespan == 12
    ordered = sorted(plan.actions, key=lambda a: a.start)
    cleaned = [simplify(Plan((a,))).steps[0].start for a in ordered]
    assert cleaned == sorted(cleaned)


def test_timelines_follow_the_given_vehicle_order_and_show_idle_vehicles() -> None:
    plan = Plan((act(1, "fly", "uav1 L1 L5", 0, 4),))
    op = simplify(plan, vehicles=["H", "uav1", "ugv1"])
    assert list(op.timelines) == ["H", "uav1", "ugv1"]
    out = text(op)
    assert "H     (nothing to do)" in out
    assert out.endswith("makespan 04:00\n")


def test_unknown_domains_give_the_plain_action_list() -> None:
    plan = Plan((act(1, "pick", "r1 b1", 0, 2), act(2, "drop", "r1 b1", 2.1, 3.1)))
    op = simplify(plan)
    assert not op.known
    assert [s.text for s in op.steps] == ["pick(r1, b1)", "drop(r1, b1)"]


def test_clock_format() -> None:
    assert clock(F(0)) == "00:00"
    assert clock(F(28)) == "28:00"
    assert clock(F(75)) == "1:15:00"
    assert clock(F(1, 2)) == "00:30"


def test_json_schema() -> None:
    plan = Plan((act(1, "walk", "H L1 L5", 4.1, 16.1), act(2, "walk", "H L5 L8", 16.2, 28.2)))
    data = json.loads(json_text(simplify(plan, info={"status": "optimal"}), plan))
    assert data["schema"] == 1 and data["makespan"] == 28 and data["status"] == "optimal"
    (humans,) = data["vehicles"]
    assert humans["name"] == "H"
    (step,) = humans["steps"]
    assert step == {
        "start": 4,
        "end": 28,
        "kind": "move",
        "text": "H → L8 via L5",
        "target": "L8",
        "route": ["L1", "L5", "L8"],
        "mode": None,
        "obstacle": None,
        "actions": [
            {"name": "walk", "args": ["H", "L1", "L5"], "start": 4.1, "end": 16.1},
            {"name": "walk", "args": ["H", "L5", "L8"], "start": 16.2, "end": 28.2},
        ],
    }
    assert plan_from_json(data["plan"]) == plan
    assert to_json(simplify(plan))["vehicles"][0]["steps"][0]["route"] == ["L1", "L5", "L8"]


def test_plan_json_round_trip_keeps_the_decomposition() -> None:
    leaf = DecompositionNode("g1/s1/s1", "s1", "fly", ("uav1", "L1", "L5"), action="a1")
    once = DecompositionNode(
        "g1/s1",
        "s1",
        "goto_once",
        ("uav1", "L5"),
        "goto_once_fly",
        ("uav1", "L1", "L5", "L5"),
        (leaf,),
    )
    root = DecompositionNode(
        "g1", "g1", "goto", ("uav1", "L5"), "goto_step", ("uav1", "L5"), (once,)
    )
    plan = Plan((act(1, "fly", "uav1 L1 L5", 0, 4),), (root,))
    assert plan_from_json(plan_to_json(plan)) == plan
