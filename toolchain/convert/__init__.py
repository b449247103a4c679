"""Conversion of the chronicle model to unified-planning, and the reverse map back to it.

Entry point: :func:`convert` (a :class:`Converter` run), giving a :class:`Conversion`:
the UP problem (``up.model.htn.HierarchicalProblem`` for a hierarchical model, a flat
``up.model.Problem`` otherwise) and a :class:`ReverseMap` from UP names to the chronicles,
objects and labels the user wrote. unified-planning is imported only in this package and in
:mod:`toolchain.solve`.
"""

# isort: off
from toolchain.convert import light  # first, before UP: no ConfigSpace (scipy) until used
from toolchain.convert.converter import (
    AUX_MAX_DURATION,
    Conversion,
    Converter,
    Objective,
    convert,
)
from toolchain.convert.reverse import ActionOrigin, MethodOrigin, ReverseMap

# isort: on

__all__ = [
    "AUX_MAX_DURATION",
    "ActionOrigin",
    "Conversion",
    "Converter",
    "MethodOrigin",
    "Objective",
    "ReverseMap",
    "convert",
    "light",
]
