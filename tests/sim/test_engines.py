"""Engines by name: the default one, and bad names refused with the list of engines."""

import pytest

from graspplan.errors import InputError
from graspplan.sim import BulletWorld, PhysicsWorld, world_class
from graspplan.sim.engines import DEFAULT_ENGINE, ENGINES


def test_pybullet_is_the_default_engine_and_a_physics_world():
    assert DEFAULT_ENGINE == "pybullet"
    assert world_class("pybullet") is BulletWorld
    assert issubclass(BulletWorld, PhysicsWorld)
    assert set(ENGINES) == {"pybullet", "mujoco"}


def test_an_unknown_engine_is_refused_with_the_engines():
    with pytest.raises(InputError, match="engine: unknown engine 'ode'; engines: pybullet, mujoco"):
        world_class("ode")
