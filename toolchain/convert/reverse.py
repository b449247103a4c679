"""The reverse map of a conversion: unified-planning names back to the chronicles the user wrote.

The converter adds elements the user never wrote (check actions for method conditions,
variants of actions with conditional effects, the task that wraps those variants, the
``in_transition_*`` fluents). Each UP name created by the converter is recorded here with
the chronicle it came from and whether it should be shown, so a plan comes back in the
user's own terms: user actions with the user's arguments, auxiliary steps hidden.

Plain data only: nothing here imports unified-planning.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from toolchain.chronicles.model import Chronicle

ActionRole = Literal["action", "variant", "check", "marker"]
"""``action``: a user action; ``variant``: one case of a user action with conditional effects;
``check``: conditions/effects of a method or of the initial chronicle over an interval;
``marker``: a named timepoint of a method or of the initial chronicle."""

MethodRole = Literal["method", "wrapper"]
"""``method``: a user method; ``wrapper``: the method choosing one variant of an action."""


@dataclass(frozen=True)
class ActionOrigin:
    """Where a UP action comes from.

    ``chronicle`` is the user action (role action/variant) or the method/initial chronicle
    the auxiliary action serves (role check/marker). The first ``arity`` UP parameters are the
    chronicle's own parameters (local variables follow them).
    """

    up_name: str
    chronicle: Chronicle
    role: ActionRole
    arity: int
    label: str | None = None

    @property
    def hidden(self) -> bool:
        return self.role in ("check", "marker")

    @property
    def name(self) -> str:
        """The name the user knows: the chronicle's."""
        return self.chronicle.name


@dataclass(frozen=True)
class MethodOrigin:
    """Where a UP method comes from: a user method, or a wrapper around an action variant."""

    up_name: str
    chronicle: Chronicle
    role: MethodRole
    arity: int

    @property
    def hidden(self) -> bool:
        return self.role == "wrapper"

    @property
    def name(self) -> str:
        return self.chronicle.name


@dataclass
class ReverseMap:
    """UP names → the user's elements."""

    actions: dict[str, ActionOrigin] = field(default_factory=dict)
    methods: dict[str, MethodOrigin] = field(default_factory=dict)
    tasks: dict[str, str] = field(default_factory=dict)
    """UP task name → the user's task (or action, for a variant wrapper) name."""
    objects: dict[str, str] = field(default_factory=dict)
    """UP object name → the user's object name."""
    fluents: dict[str, str | None] = field(default_factory=dict)
    """UP fluent name → the user's state variable, None for a converter-made fluent."""
    subtasks: dict[str, str] = field(default_factory=dict)
    """UP subtask identifier → the user's label, for labels that had to be renamed."""
    initial_labels: tuple[str, ...] = ()
    """The labels of the initial chronicle's subtasks, in source order."""
    time_scale: int = 1
    """UP time units per model time unit (:mod:`toolchain.chronicles.integers`): a plan's
    times are divided by it."""

    def action(self, up_name: str) -> ActionOrigin | None:
        return self.actions.get(up_name)

    def method(self, up_name: str) -> MethodOrigin | None:
        return self.methods.get(up_name)

    def object(self, up_name: str) -> str:
        return self.objects.get(up_name, up_name)

    def label(self, up_ident: str) -> str:
        return self.subtasks.get(up_ident, up_ident)

    def user_actions(self) -> dict[str, Chronicle]:
        """UP action name → user action chronicle, for every action the user would recognise."""
        return {n: o.chronicle for n, o in self.actions.items() if not o.hidden}
