"""The independent plan validator: checks plans against the chronicle model, not the planner.

``validate(model, plan)`` lists every :class:`Violation` (empty: valid); ``check_plan`` also
says what was not checked. Reading plan files is :mod:`toolchain.document`. The
semantics (epsilon convention, method timepoints) are in docs/validate.md.
"""

from toolchain.validate.checker import Report, Violation, ViolationKind, check_plan, validate

EXIT_INVALID_PLAN = 8
"""``hanml plan``: the planner's plan did not validate (a planner or encoding bug)."""

__all__ = [
    "EXIT_INVALID_PLAN",
    "Report",
    "Violation",
    "ViolationKind",
    "check_plan",
    "validate",
]
