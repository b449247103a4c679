"""`hanml dump`: every chronicle in the paper's layout (V, T, X, C, E, S), in ANML notation."""

from __future__ import annotations

from collections.abc import Iterable

from toolchain.chronicles.model import (
    Chronicle,
    Condition,
    Effect,
    Interval,
    Model,
    Param,
    Problem,
    Ref,
)
from toolchain.chronicles.printer import print_expr

_EFFECT_ARROW = {":=": "<-", ":+=": "+=", ":-=": "-="}
_WIDTH = len("constraints: ")


def _interval(interval: Interval) -> str:
    left = "]" if interval.left_open else "["
    right = "[" if interval.right_open else "]"
    return f"{left}{print_expr(interval.start)}, {print_expr(interval.end)}{right}"


def _params(params: Iterable[Param]) -> str:
    return ", ".join(f"{p.type} {p.name}" for p in params)


def _call(name: str, args: Iterable[object]) -> str:
    return f"{name}({', '.join(print_expr(a) for a in args)})"  # type: ignore[arg-type]


def _condition(c: Condition) -> str:
    return f"{_interval(c.interval)} {print_expr(c.expr)}"


def _effect(e: Effect) -> str:
    text = (
        f"{_interval(e.interval)} {print_expr(e.target)} "
        f"{_EFFECT_ARROW[e.op]} {print_expr(e.value)}"
    )
    if e.forall:
        text = f"forall ({_params(e.forall)}) {text}"
    if e.when:
        text += " when " + " and ".join(_condition(c) for c in e.when)
    return text


def _section(key: str, lines: list[str]) -> list[str]:
    if not lines:
        return []
    head = f"  {key + ':':<{_WIDTH}}"
    pad = " " * len(head)
    return [head + lines[0], *(pad + line for line in lines[1:])]


def dump_chronicle(chronicle: Chronicle, problem: Problem | None = None) -> str:
    if chronicle.kind == "initial":
        title = "initial chronicle"
    else:
        title = f"{chronicle.kind} {_call(chronicle.name, (Ref(p.name) for p in chronicle.params))}"
    variables = [_params(chronicle.params)] if chronicle.params else []
    if chronicle.variables:
        variables.append("local " + _params(chronicle.variables))
    timepoints = ["start", "end", *(t.name for t in chronicle.timepoints)]
    variables.append("timepoints " + ", ".join(timepoints))
    task = chronicle.achieved_task
    constraints = [print_expr(c.expr) for c in chronicle.constraints]
    effects = [_effect(e) for e in chronicle.effects]
    if chronicle.kind == "initial":
        constraints.insert(0, "start == 0")
        if problem is not None:
            effects = [
                f"[start, start] {print_expr(v.target)} <- {print_expr(v.value)}"
                for v in problem.values
            ] + effects
    lines = [title]
    lines += _section("variables", variables)
    lines += _section("task", [f"[start, end] {_call(task.name, task.args)}"] if task else [])
    lines += _section("constraints", constraints)
    lines += _section("conditions", [_condition(c) for c in chronicle.conditions])
    lines += _section("effects", effects)
    lines += _section(
        "subtasks",
        [
            f"[start({s.label}), end({s.label})] {s.label}: {_call(s.task, s.args)}"
            for s in chronicle.subtasks
        ],
    )
    return "\n".join(lines) + "\n"


def dump_model(model: Model) -> str:
    chronicles = [dump_chronicle(c) for c in (*model.domain.actions, *model.domain.methods)]
    problem = model.problem
    if not problem.is_empty:
        objects = ", ".join(f"{o.type} {o.name}" for o in problem.objects)
        text = dump_chronicle(problem.init, problem)
        if objects:
            text = f"objects: {objects}\n\n" + text
        chronicles.append(text)
    return "\n".join(chronicles)
