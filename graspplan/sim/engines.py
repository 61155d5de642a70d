"""The physics engines the verdict can run in, by name, imported on first use."""

from __future__ import annotations

import importlib

from graspplan.errors import InputError

ENGINES = {
    "pybullet": ("graspplan.sim.bullet_world", "BulletWorld"),
    "mujoco": ("graspplan.sim.mujoco_world", "MujocoWorld"),
}
"""Engine name -> (module, class) of its :class:`~graspplan.sim.world.PhysicsWorld`."""
DEFAULT_ENGINE = "pybullet"


def check_engine(engine: str, *, source: str | None = None, field: str = "engine") -> str:
    """``engine`` if it is a known engine name; InputError listing the engines otherwise."""
    if engine not in ENGINES:
        raise InputError(f"unknown engine {engine!r}; engines: {', '.join(ENGINES)}", source=source, field=field)
    return engine


def world_class(engine: str):
    """The PhysicsWorld class of ``engine``.

    Raises:
        InputError: an unknown engine, or one whose module (or its engine package) is not installed.
    """
    module_name, class_name = ENGINES[check_engine(engine)]
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        raise InputError(f"engine {engine!r} cannot be loaded: there is no module {exc.name!r}",
                         field="engine") from None
    return getattr(module, class_name)
