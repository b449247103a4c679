"""The plan document: ``hanml plan --json`` (schema version, writer, reader with positioned
errors) and the plain ``START: name(args) [D]`` plan lines; docs/plan.md is its reference.

**Writing**: :func:`to_json` / :func:`json_text` turn an operator plan (and the raw plan) into
the document; :func:`plan_to_json` / :func:`plan_from_json` are the raw plan part and its
inverse.

**Reading**: :func:`read_json` checks a document and says where each problem is
(``plan.json:3:14: error: plan.actions[0].args: expected an array of strings``), at most
:data:`LIMIT` problems at once. It reads what its caller needs:

* ``need="plan"`` (``hanml advance``, ``hanml validate``): the raw plan, ``plan.actions`` and
  ``plan.decomposition``. The ``vehicles`` timelines are a rendering of the same actions for
  people: when the actions behind their steps differ from ``plan.actions`` the document
  contradicts itself (:attr:`PlanDocument.problems`). A document with only ``vehicles`` is read
  from the actions behind its steps (no decomposition). A bare ``{"actions": [...]}`` object
  is read as the plan part.
* ``need="view"`` (``hanml show``): the operator timelines, ``vehicles[].steps``.

The header (``schema``, ``unit_minutes``, ``makespan``, ``status``, ``optimality``, ``model``,
``validated``) is always checked. ``end < start`` is an error everywhere. A missing
``unit_minutes`` means the time unit of the model the plan is checked against (the
mission's; one minute for planning files): :meth:`PlanDocument.time_unit` is that rule.

**Text**: one action per line, the IPC / unified-planning temporal format::

    0.1: explore_air(uav1, L1, L5) [4]
    4.2: (walk H L1 L5) [12.0]

``START: CALL [DURATION]`` where CALL is ``name(a, b)`` or ``(name a b)``; a missing duration
is 0; blank lines and lines starting with ``;`` or ``#`` are skipped.
"""

from toolchain.document.lines import read_plan, read_text
from toolchain.document.positions import JsonPath, Locator, json_positions, limited, path_text
from toolchain.document.read import (
    HINT,
    TEXT_HINT,
    Need,
    PlanDocument,
    Timeline,
    ViewStep,
    read_data,
    read_json,
    read_json_file,
)
from toolchain.document.write import (
    SCHEMA_VERSION,
    json_text,
    plan_from_json,
    plan_to_json,
    to_json,
)

__all__ = [
    "HINT",
    "SCHEMA_VERSION",
    "TEXT_HINT",
    "JsonPath",
    "Locator",
    "Need",
    "PlanDocument",
    "Timeline",
    "ViewStep",
    "json_positions",
    "json_text",
    "limited",
    "path_text",
    "plan_from_json",
    "plan_to_json",
    "read_data",
    "read_json",
    "read_json_file",
    "read_plan",
    "read_text",
    "to_json",
]
