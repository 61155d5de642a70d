"""toppra without its plotting: the toppra names graspplan uses, imported with matplotlib unloaded.

toppra's package imports ``matplotlib.pyplot`` when it is imported, for plotting helpers graspplan
never calls; loading matplotlib costs about as much CPU as the rest of a plan's timing. While
toppra is imported here, ``matplotlib`` and ``matplotlib.pyplot`` are stand-ins that load the real
modules when toppra first uses them (its plots still work); they leave ``sys.modules`` as soon as
toppra is in, so every other import of matplotlib gets the real one. When matplotlib is already
loaded, toppra gets it as it is.
"""

from __future__ import annotations

import importlib
import sys
import types


class _LoadedOnFirstUse(types.ModuleType):
    """Stands in for a module; an attribute read imports the real module and reads it there."""

    def __getattr__(self, name: str):
        if sys.modules.get(self.__name__) is self:  # still standing in: toppra is being imported
            raise AttributeError(f"module {self.__name__!r} is not loaded yet (attribute {name!r})")
        return getattr(importlib.import_module(self.__name__), name)


def _import_toppra() -> None:
    stand_ins: dict[str, types.ModuleType] = {}
    if "matplotlib" not in sys.modules:
        package, pyplot = _LoadedOnFirstUse("matplotlib"), _LoadedOnFirstUse("matplotlib.pyplot")
        package.pyplot = pyplot
        stand_ins = {"matplotlib": package, "matplotlib.pyplot": pyplot}
        sys.modules.update(stand_ins)
    try:
        importlib.import_module("toppra")
    finally:
        for name, module in stand_ins.items():
            if sys.modules.get(name) is module:
                del sys.modules[name]


_import_toppra()

from toppra.algorithm import TOPPRA  # noqa: E402  (after the stand-ins)
from toppra.constants import JVEL_MAXSD  # noqa: E402
from toppra.constraint import JointAccelerationConstraint, JointVelocityConstraint  # noqa: E402
from toppra.interpolator import AbstractGeometricPath  # noqa: E402

__all__ = ["JVEL_MAXSD", "TOPPRA", "AbstractGeometricPath", "JointAccelerationConstraint", "JointVelocityConstraint"]
