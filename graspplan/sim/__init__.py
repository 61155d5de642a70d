"""Physics validation in pybullet: replay a timed grasp, close, lift, hold, and judge the grasp."""

from graspplan.sim.bullet_world import BulletWorld, WorldParams
from graspplan.sim.validate import PhysicsVerdict, ValidationParams, validate_grasp

__all__ = ["BulletWorld", "PhysicsVerdict", "ValidationParams", "WorldParams", "validate_grasp"]
