"""unified-planning without ConfigSpace: a stand-in for the module until something uses it.

``unified_planning.engines.engine`` does ``from ConfigSpace import ConfigurationSpace``,
only for ``Engine.get_configuration_space`` (engine tuning, which hanml never calls).
ConfigSpace imports scipy.stats, which costs 1.2–1.5 s of every ``hanml plan``, while
``unified_planning.environment`` and up-aries import that module on their way.

:func:`install` (run when this module is imported, which ``toolchain.convert`` does
before it imports UP) puts a stand-in module named ``ConfigSpace`` in ``sys.modules`` (unless
ConfigSpace is loaded already). Nothing is lost: the first use of the stand-in, an instance
of ``ConfigurationSpace`` or any other attribute, imports the real ConfigSpace, puts it in
``sys.modules`` in the stand-in's place and hands over the real object; a submodule
(``import ConfigSpace.api``) is found where the real package lies.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
import types
from typing import Any

__all__ = ["install"]

NAME = "ConfigSpace"


def _real() -> types.ModuleType:
    """The real ConfigSpace, imported now in the stand-in's place."""
    current = sys.modules.get(NAME)
    if isinstance(current, _StandIn):
        del sys.modules[NAME]
    try:
        return importlib.import_module(NAME)
    except BaseException:
        if current is not None and NAME not in sys.modules:
            sys.modules[NAME] = current
        raise


class _StandIn(types.ModuleType):
    """``ConfigSpace`` until it is used."""

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__") and name.endswith("__"):
            raise AttributeError(name)
        return getattr(_real(), name)


class _ConfigurationSpace:
    """Stands for ``ConfigSpace.ConfigurationSpace``: building one builds the real one."""

    def __new__(cls, *args: Any, **kwargs: Any) -> Any:
        return _real().ConfigurationSpace(*args, **kwargs)


def install() -> None:
    """Put the stand-in in place, unless ConfigSpace is imported already or missing."""
    if NAME in sys.modules:
        return
    spec = importlib.util.find_spec(NAME)
    if spec is None:  # not installed: UP's own import error is the right message
        return
    stand_in = _StandIn(NAME, __doc__)
    stand_in.__spec__ = spec
    if spec.submodule_search_locations is not None:
        stand_in.__path__ = list(spec.submodule_search_locations)
    stand_in.ConfigurationSpace = _ConfigurationSpace  # type: ignore[attr-defined]
    sys.modules[NAME] = stand_in


install()  # on import: toolchain.convert imports this module before UP
