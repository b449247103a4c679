"""The HDDL writer: chronicle models to HDDL 1 text, or HDDL 2.1 where there is time.

Two steps: :mod:`.lower` (with :mod:`.lower_formulas`) lowers the model to the HDDL
form of :mod:`.form`, which also computes the ``:requirements``; :mod:`.printer` writes
that form out.

``parse(write(m)) == m`` for every model the HDDL reader produces (domain and problem
written separately and read back together). A model from ANML is written faithfully
where HDDL can say it, and a :class:`~toolchain.diagnostics.NotExpressible` names what
it cannot say.

Choices (``docs/hddl.md`` has the full list):

* an action is an ``:action`` when its conditions are all at ``[start]``, its effects
  all at ``[end]`` and nothing constrains its duration; otherwise a ``:durative-action``
  (``[all]`` closed is ``at start`` + ``over all`` + ``at end``, or just ``at start`` for
  a static condition); a method is a ``:method`` when its conditions are at ``[start]``
  and its constraints are orderings ``end(a) < start(b)`` or untimed, otherwise a
  ``:durative-method``;
* object-valued state variables are predicates with the value as last argument
  (``loc(v) == l`` is ``(loc ?v ?l)``; an assignment deletes the old value, the one a
  ``[start]`` condition names, or every value with ``forall``), unless
  ``object_fluents="functions"`` (PDDL 3.1 object fluents);
* constants (static state variables) are predicates and functions like the fluents;
  their values and the fluents' defaults become ``:init`` facts, grounded over the
  objects when a default must be spelled out;
* a name renamed by the reader (``shot_fluent`` beside the type ``shot``) is written
  with its original spelling again when the reader would rename it the same way.
"""

from __future__ import annotations

from toolchain.chronicles.model import Model
from toolchain.hddl.lower import Lowering
from toolchain.hddl.lower_formulas import ObjectFluents
from toolchain.hddl.names import defined_name
from toolchain.hddl.printer import print_domain, print_problem

__all__ = ["ObjectFluents", "write", "write_domain", "write_problem"]


def write_domain(
    model: Model, name: str | None = None, *, object_fluents: ObjectFluents = "predicates"
) -> str:
    """The domain of ``model`` as HDDL (HDDL 2.1 where an action or method has time).

    ``name``: the domain's name; by default the one the model was read with, else
    ``domain``."""
    name = name or defined_name(model, "domain") or "domain"
    return print_domain(Lowering(model, object_fluents).domain(name))


def write_problem(
    model: Model,
    name: str | None = None,
    domain: str | None = None,
    *,
    object_fluents: ObjectFluents = "predicates",
) -> str:
    """The problem of ``model`` as HDDL: objects, ``:htn``, ``:init`` and ``:goal``.

    ``name`` and ``domain``: by default the names the model was read with, else
    ``problem`` and ``domain``."""
    name = name or defined_name(model, "problem") or "problem"
    domain = domain or defined_name(model, "domain") or "domain"
    return print_problem(Lowering(model, object_fluents).problem(name, domain))


def write(
    model: Model, name: str | None = None, *, object_fluents: ObjectFluents = "predicates"
) -> tuple[str, str]:
    """The domain and the problem files of ``model``."""
    name = name or defined_name(model, "domain") or "domain"
    problem = defined_name(model, "problem") or f"{name}-problem"
    return (
        write_domain(model, name, object_fluents=object_fluents),
        write_problem(model, problem, name, object_fluents=object_fluents),
    )
