"""The physics verdict: a timed grasp plan run in a physics engine (pybullet, or MuJoCo) and judged
strictly: the plan's own hand motion, no penetration, no push before closing, lift and hold,
six-direction gravity, shake, transport, and perturbed trials.

Names load on first use, so that reading engine names (:mod:`graspplan.sim.engines`, e.g. for a
config schema) does not import an engine.
"""

import importlib

_NAMES = {
    "BulletWorld": "graspplan.sim.bullet_world",
    "ENGINES": "graspplan.sim.engines",
    "world_class": "graspplan.sim.engines",
    "ValidationParams": "graspplan.sim.validate",
    "validate_grasp": "graspplan.sim.validate",
    "HOLD_TESTS": "graspplan.sim.verdict",
    "HoldTest": "graspplan.sim.verdict",
    "PhysicsVerdict": "graspplan.sim.verdict",
    "Trial": "graspplan.sim.verdict",
    "Penetration": "graspplan.sim.world",
    "PhysicsWorld": "graspplan.sim.world",
    "WorldParams": "graspplan.sim.world",
    "actuator_effort_limits": "graspplan.sim.world",
}


def __getattr__(name: str):
    if name in _NAMES:
        return getattr(importlib.import_module(_NAMES[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = sorted(_NAMES)
