"""A schedule as a plan of the route model: timed actions and the decomposition the route
model's templates give them (names from :mod:`toolchain.routes.selection`), so that the
independent validator checks it like any plan of Aries."""

from __future__ import annotations

from fractions import Fraction

from toolchain.plan import DecompositionNode, Plan, TimedAction
from toolchain.routes.problem import Explore, Need, RouteProblem
from toolchain.routes.schedule import Job, Park, Schedule
from toolchain.routes.selection import Selection, group_label, layout, need_task, park_label


class _Builder:
    def __init__(self, problem: RouteProblem) -> None:
        self.problem = problem
        self.actions: list[TimedAction] = []

    def action(
        self, path: str, label: str, name: str, args: tuple[str, ...], start: Fraction, minutes: int
    ) -> DecompositionNode:
        ident = f"a{len(self.actions) + 1}"
        self.actions.append(TimedAction(ident, start, Fraction(minutes), name, args))
        return DecompositionNode(f"{path}/{label}", label, name, args, action=ident)

    def reach(self, path: str, job: Job) -> DecompositionNode:
        node = f"{path}/s1"
        robot, at = job.robot, job.at
        if job.origin is None:
            return DecompositionNode(node, "s1", "reach", (robot, at), "reach_here", (robot, at))
        kind = self.problem.mission.kind_of(robot)
        move = kind.move
        child = self.action(
            node, "s1", move, (robot, job.origin, at), job.move_start, job.move_minutes
        )
        return DecompositionNode(
            node, "s1", "reach", (robot, at), f"reach_{move}", (robot, job.origin, at), (child,)
        )

    def park(self, park: Park) -> DecompositionNode:
        """The initial chronicle's ``reach(robot, place)`` of a robot of the objective."""
        label, robot, at = park_label(park.robot), park.robot, park.at
        if park.origin is None:
            return DecompositionNode(label, label, "reach", (robot, at), "reach_here", (robot, at))
        move = self.problem.mission.kind_of(robot).move
        child = self.action(label, "s1", move, (robot, park.origin, at), park.start, park.minutes)
        method_args = (robot, park.origin, at)
        return DecompositionNode(
            label, label, "reach", (robot, at), f"reach_{move}", method_args, (child,)
        )

    def need(self, path: str, label: str, need: Need, job: Job | None) -> DecompositionNode:
        task, args = need_task(need)
        node = f"{path}/{label}"
        if job is None:  # met by another group's job
            return DecompositionNode(node, label, task, args, f"{task}_done", args)
        robot = job.robot
        if isinstance(need, Explore):
            forward = job.at == need.edge.a
            method = f"{task}_{'from' if forward else 'to'}"
            steps = (
                self.reach(node, job),
                self.action(
                    node,
                    "s2",
                    f"explore_{need.mode}",
                    (robot, job.at, job.to),
                    job.start,
                    job.minutes,
                ),
            )
            return DecompositionNode(node, label, task, args, method, (robot, *args), steps)
        obstacle = need.obstacle
        secure = self.action(
            node,
            "s2" if self.problem.on_site(obstacle) else "s1",
            f"secure_{obstacle.type}",
            (robot, obstacle.name, obstacle.at),
            job.start,
            job.minutes,
        )
        children: tuple[DecompositionNode, ...] = (secure,)
        if self.problem.on_site(obstacle):
            children = (self.reach(node, job), secure)
        return DecompositionNode(
            node,
            label,
            task,
            args,
            f"make_safe_{obstacle.type}",
            (robot, obstacle.name, obstacle.at),
            children,
        )


def plan_of(selection: Selection, schedule: Schedule) -> Plan:
    """The plan of the route model that ``schedule`` describes (its routes must be in the
    selection). A need several groups share is met in the first group's route method, and
    marked done (``_done`` methods) in the others'."""
    builder = _Builder(selection.problem)
    jobs = {job.need: job for job in schedule.jobs}
    walks = {(w.group, w.f, w.t): w for w in schedule.walks}
    owned: set[Need] = set()
    roots = []
    for route in schedule.routes:
        label = group_label(route.group)
        children = []
        for hop, step in zip(route.hops, layout(route), strict=True):
            for need_label, need in step.needs:
                job = None if need in owned else jobs[need]
                owned.add(need)
                children.append(builder.need(label, need_label, need, job))
            walk = walks[(route.group.name, hop.f, hop.t)]
            children.append(
                builder.action(
                    label,
                    step.walk,
                    "walk",
                    (route.group.name, hop.f, hop.t),
                    walk.start,
                    walk.minutes,
                )
            )
        method = selection.method(route, selection.index(route))
        roots.append(
            DecompositionNode(
                label, label, "travel", (route.group.name,), method, (), tuple(children)
            )
        )
    roots += [builder.park(park) for park in schedule.parks]
    return Plan(tuple(builder.actions), tuple(roots))
