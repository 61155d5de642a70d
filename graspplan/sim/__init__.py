"""The physics verdict: a timed grasp plan run in a physics engine (pybullet, or MuJoCo) and judged
strictly: the plan's own hand motion, no penetration, no push before closing, lift and hold,
six-direction gravity, shake, transport, and perturbed trials."""

from graspplan.sim.bullet_world import BulletWorld
from graspplan.sim.engines import ENGINES, world_class
from graspplan.sim.validate import ValidationParams, validate_grasp
from graspplan.sim.verdict import HOLD_TESTS, HoldTest, PhysicsVerdict, Trial
from graspplan.sim.world import Penetration, PhysicsWorld, WorldParams, actuator_effort_limits

__all__ = ["ENGINES", "HOLD_TESTS", "BulletWorld", "HoldTest", "Penetration", "PhysicsVerdict", "PhysicsWorld",
           "Trial", "ValidationParams", "WorldParams", "actuator_effort_limits", "validate_grasp", "world_class"]
