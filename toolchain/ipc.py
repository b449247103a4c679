"""The IPC 2020 hierarchical plan format: writing a :class:`~toolchain.plan.Plan`, reading
it back, and checking the format's rules.

The format (pandaPIparser's verifier, https://ipc2020.hierarchical-task.net/)::

    ==>
    0 drive truck-0 city-loc-2 city-loc-1
    1 pick-up truck-0 city-loc-1 package-0 capacity-0 capacity-1
    root 2
    2 get-to truck-0 city-loc-1 -> m-drive-to 0
    <==

the primitive actions in execution order (``id name args``), the ``root`` line (the ids of
the initial task network's tasks), one line per decomposed task (``id task args -> method
subtask-ids``), ids being non-negative integers. The verifier ignores everything before
``==>`` and reads nothing after ``<==``; it has no comments inside the plan. So the times of
a temporal plan, which the format cannot say, are written as ``;`` lines *before* ``==>``
(``; id start duration``): the verifier skips them.

Names are the HDDL spelling when the model came from HDDL (the reader keeps it:
:class:`~toolchain.hddl.names.Spellings`; ``pick_up`` is written ``pick-up``,
``fill_action`` is written ``fill``), else the model's names.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from toolchain.chronicles.model import Chronicle, Model, TaskDecl
from toolchain.diagnostics import NotExpressible
from toolchain.hddl.names import Spellings
from toolchain.plan import DecompositionNode, Plan, fmt_time

__all__ = [
    "IpcMethod",
    "IpcNames",
    "IpcPlan",
    "IpcStep",
    "check_ipc",
    "read_ipc",
    "write_ipc",
]

BEGIN = "==>"
END = "<=="
ROOT = "root"
ARROW = "->"

# ---------------------------------------------------------------------------- names


@dataclass
class IpcNames:
    """Model names → the names to write (one table per HDDL namespace)."""

    tasks: dict[str, str] = field(default_factory=dict)
    """Tasks and actions (a leaf of the decomposition names its action)."""
    methods: dict[str, str] = field(default_factory=dict)
    objects: dict[str, str] = field(default_factory=dict)

    @classmethod
    def of(cls, model: Model | None) -> IpcNames:
        """The HDDL spellings the reader kept in ``model`` (none for a model from ANML)."""
        if model is None:
            return cls()
        spelled = Spellings.of(model)
        tasks = {**spelled.table("task"), **spelled.table("action")}
        return cls(tasks, spelled.table("method"), spelled.table("object"))

    def task(self, name: str) -> str:
        return self.tasks.get(name, name)

    def method(self, name: str) -> str:
        return self.methods.get(name, name)

    def objects_of(self, args: Iterable[str]) -> list[str]:
        return [self.objects.get(a, a) for a in args]


# ---------------------------------------------------------------------------- writing


def write_ipc(plan: Plan, model: Model | None = None) -> str:
    """``plan`` in the IPC hierarchical format (``model``: where the names come from).

    Actions are numbered 0, 1, ... in start order (ties: end, then the plan's order),
    decomposed tasks after them in depth-first order. Actions that no decomposition
    produced (a plan without hierarchy) are root tasks. A temporal plan (an action with a
    non-zero duration) gets its times as ``; id start duration`` lines before ``==>``.

    Raises NotExpressible when the decomposition is not a tree over the plan's actions.
    """
    names = IpcNames.of(model)
    actions = plan.sorted()
    number = {a.id: index for index, a in enumerate(actions)}
    used: set[str] = set()
    abstract: list[tuple[int, DecompositionNode, list[int]]] = []
    next_id = len(actions)

    def visit(node: DecompositionNode) -> int:
        nonlocal next_id
        if node.action is not None or node.method is None:
            if node.action is None or node.action not in number:
                raise NotExpressible(
                    "IPC", f"subtask '{node.id}' ({node.task}) has no action in the plan"
                )
            if node.action in used:
                raise NotExpressible("IPC", f"action '{node.action}' is the leaf of two subtasks")
            used.add(node.action)
            return number[node.action]
        ident = next_id
        next_id += 1
        entry: tuple[int, DecompositionNode, list[int]] = (ident, node, [])
        abstract.append(entry)
        entry[2].extend(visit(child) for child in _executed_order(node.children, number))
        return ident

    roots = [visit(node) for node in _executed_order(plan.decomposition, number)]
    roots += [number[a.id] for a in actions if a.id not in used]

    out: list[str] = []
    if any(a.duration != 0 for a in actions):
        out.append("; times (the IPC format has none): id start duration")
        out += [f"; {number[a.id]} {fmt_time(a.start)} {fmt_time(a.duration)}" for a in actions]
    out.append(BEGIN)
    for a in actions:
        out.append(_line(number[a.id], names.task(a.name), names.objects_of(a.arguments)))
    out.append(" ".join([ROOT, *map(str, roots)]))
    for ident, node, children in abstract:
        assert node.method is not None
        head = _line(ident, names.task(node.task), names.objects_of(node.arguments))
        out.append(" ".join([head, ARROW, names.method(node.method), *map(str, children)]))
    out.append(END)
    return "\n".join(out) + "\n"


def _executed_order(
    nodes: Sequence[DecompositionNode], number: dict[str, int]
) -> list[DecompositionNode]:
    """Sibling subtasks by their first action in the plan: a topological order of any
    ordering between them, as the format wants for partially ordered methods (the
    declaration order when it is one). A subtask without actions stays after the sibling
    declared before it."""
    keys: list[int] = []
    for node in nodes:
        first = [number[n.action] for n in node.walk() if n.action in number]
        keys.append(min(first) if first else (keys[-1] if keys else -1))
    order = sorted(range(len(nodes)), key=lambda i: keys[i])
    return [nodes[i] for i in order]


def _line(ident: int, name: str, args: Sequence[str]) -> str:
    return " ".join([str(ident), name, *args])


# ---------------------------------------------------------------------------- reading


@dataclass(frozen=True)
class IpcStep:
    """A primitive action line: ``id name args``."""

    id: int
    name: str
    args: tuple[str, ...]
    line: int


@dataclass(frozen=True)
class IpcMethod:
    """A decomposition line: ``id task args -> method subtasks``."""

    id: int
    task: str
    args: tuple[str, ...]
    method: str
    subtasks: tuple[int, ...]
    line: int


@dataclass(frozen=True)
class IpcPlan:
    actions: tuple[IpcStep, ...]
    roots: tuple[int, ...]
    methods: tuple[IpcMethod, ...]
    root_line: int
    problems: tuple[str, ...] = ()
    """What does not read as the format (the syntax rules); see :func:`check_ipc`."""


def _ident(word: str) -> int | None:
    return int(word) if word.isdigit() else None


def read_ipc(text: str) -> IpcPlan:
    """The plan in ``text`` (everything before ``==>`` is ignored, as by the verifier).

    Lines that do not read as the format are skipped and described in ``problems``."""
    lines = text.splitlines()
    problems: list[str] = []
    begin = next((i for i, line in enumerate(lines) if line.strip().startswith(BEGIN)), None)
    if begin is None:
        return IpcPlan((), (), (), 0, ("no '==>' line: the plan has not begun",))
    if lines[begin].strip() != BEGIN:
        problems.append(f"line {begin + 1}: nothing may follow '==>' on its line")
    actions: list[IpcStep] = []
    methods: list[IpcMethod] = []
    roots: list[int] = []
    root_line = 0
    end_line = 0
    section = "actions"
    for index in range(begin + 1, len(lines)):
        number = index + 1
        words = lines[index].split()
        if not words:
            continue
        if end_line:
            problems.append(f"line {number}: text after '<==' (the plan has ended)")
            break
        if words[0] == END:
            end_line = number
            continue
        if section == "actions" and words[0] == ROOT:
            section, root_line = "methods", number
            for word in words[1:]:
                value = _ident(word)
                if value is None:
                    problems.append(f"line {number}: root id '{word}' is not an integer")
                else:
                    roots.append(value)
            continue
        ident = _ident(words[0])
        if ident is None:
            problems.append(f"line {number}: '{words[0]}' is not an id (a non-negative integer)")
            continue
        if section == "actions":
            if len(words) < 2 or ARROW in words:
                problems.append(f"line {number}: an action line is 'id name args'")
                continue
            actions.append(IpcStep(ident, words[1], tuple(words[2:]), number))
            continue
        if ARROW not in words[1:] or words.index(ARROW) < 2:
            problems.append(f"line {number}: a method line is 'id task args -> method subtasks'")
            continue
        arrow = words.index(ARROW)
        if arrow + 1 >= len(words):
            problems.append(f"line {number}: no method name after '->'")
            continue
        subtasks = []
        for word in words[arrow + 2 :]:
            value = _ident(word)
            if value is None:
                problems.append(f"line {number}: subtask id '{word}' is not an integer")
            else:
                subtasks.append(value)
        methods.append(
            IpcMethod(
                ident,
                words[1],
                tuple(words[2:arrow]),
                words[arrow + 1],
                tuple(subtasks),
                number,
            )
        )
    if not root_line:
        problems.append("no 'root' line")
    if not end_line:
        problems.append("no '<==' line: the plan does not end")
    return IpcPlan(tuple(actions), tuple(roots), tuple(methods), root_line, tuple(problems))


# ---------------------------------------------------------------------------- checking


def check_ipc(text: str, model: Model | None = None) -> list[str]:
    """Every broken rule of the format in ``text`` (empty: the plan keeps them all).

    The rules: the lines read as the format (``==>``, action lines, ``root``, method lines,
    ``<==``); ids are unique (actions and methods together); the root line is there and
    names defined ids; every method line's subtasks are defined (as actions or method
    lines); every id other than a root is a subtask of exactly one method line, once, and a
    root is no subtask; every action is reached from the roots.

    With ``model`` (the domain and problem the plan is for, names as :class:`IpcNames`
    writes them), also: action lines name actions, task lines tasks, with their arity; the
    method is a method of the task; its subtask ids name the tasks of the method's
    subtasks (as a multiset: the order of a partially ordered method is free), and the
    root ids those of the problem's task network.
    """
    plan = read_ipc(text)
    problems = _structure(plan)
    if model is not None:
        problems += _against(plan, model)
    return problems


def _structure(plan: IpcPlan) -> list[str]:
    problems = list(plan.problems)
    items: list[IpcStep | IpcMethod] = [*plan.actions, *plan.methods]
    where: dict[int, int] = {}
    for item in items:
        if item.id in where:
            problems.append(
                f"line {item.line}: id {item.id} is already defined line {where[item.id]}"
            )
        else:
            where[item.id] = item.line
    if plan.root_line and not plan.roots and (plan.actions or plan.methods):
        problems.append(f"line {plan.root_line}: the root line names no task")
    seen: dict[int, int] = {}
    for root in plan.roots:
        if root not in where:
            problems.append(f"line {plan.root_line}: root {root} is not defined")
        if root in seen:
            problems.append(f"line {plan.root_line}: root {root} is named twice")
        seen[root] = plan.root_line
    for method in plan.methods:
        for sub in method.subtasks:
            if sub not in where:
                problems.append(f"line {method.line}: subtask {sub} is not defined")
            elif sub in plan.roots:
                problems.append(f"line {method.line}: subtask {sub} is a root task")
            elif sub in seen:
                problems.append(
                    f"line {method.line}: subtask {sub} is already a subtask line {seen[sub]}"
                )
            seen.setdefault(sub, method.line)
    for item in items:
        if item.id not in seen:
            what = "action" if isinstance(item, IpcStep) else "task"
            problems.append(f"line {item.line}: {what} {item.id} is neither a root nor a subtask")
    children = {m.id: m.subtasks for m in plan.methods}
    reached: set[int] = set()
    stack = [r for r in plan.roots if r in where]
    while stack:
        ident = stack.pop()
        if ident in reached:
            continue
        reached.add(ident)
        stack.extend(children.get(ident, ()))
    for item in items:
        if item.id in seen and item.id not in reached:
            problems.append(f"line {item.line}: id {item.id} is not reached from the roots")
    return problems


def _against(plan: IpcPlan, model: Model) -> list[str]:
    """The plan's names and decompositions against the model's declarations."""
    names = IpcNames.of(model)
    domain = model.domain
    actions = {names.task(a.name): a for a in domain.actions}
    tasks = {names.task(t.name): t for t in domain.tasks}
    methods = {names.method(m.name): m for m in domain.methods}
    problems: list[str] = []
    name_of: dict[int, str] = {}

    def declared(
        line: int, name: str, args: Sequence[str], decl: Chronicle | TaskDecl | None, what: str
    ) -> None:
        if decl is None:
            problems.append(f"line {line}: '{name}' is not {what} of the domain")
        elif len(args) != len(decl.params):
            problems.append(
                f"line {line}: '{name}' takes {len(decl.params)} arguments, got {len(args)}"
            )

    for step in plan.actions:
        name_of[step.id] = step.name
        declared(step.line, step.name, step.args, actions.get(step.name), "an action")
    for line in plan.methods:
        name_of[line.id] = line.task
        declared(line.line, line.task, line.args, tasks.get(line.task), "a task")
    for line in plan.methods:
        method = methods.get(line.method)
        if method is None:
            problems.append(f"line {line.line}: '{line.method}' is not a method of the domain")
            continue
        achieved = names.task(method.task.name) if method.task is not None else None
        if achieved != line.task:
            problems.append(
                f"line {line.line}: method '{line.method}' refines '{achieved}', not '{line.task}'"
            )
        expected = sorted(names.task(s.task) for s in method.subtasks)
        got = sorted(name_of.get(i, "?") for i in line.subtasks)
        if expected != got:
            problems.append(
                f"line {line.line}: method '{line.method}' has subtasks {expected}, the line "
                f"gives {got}"
            )
    if model.problem.init.subtasks:
        expected = sorted(names.task(s.task) for s in model.problem.init.subtasks)
        got = sorted(name_of.get(i, "?") for i in plan.roots)
        if expected != got:
            problems.append(
                f"line {plan.root_line}: the problem's task network is {expected}, the root "
                f"line gives {got}"
            )
    return problems
