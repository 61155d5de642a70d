"""Scenes: the target object, the obstacles, and the collision world of a robot among them."""

from graspplan.scene.acm import AllowedCollisionMatrix, compute_acm, random_configurations
from graspplan.scene.collision import CollisionWorld
from graspplan.scene.objects import Primitive, SceneObject
from graspplan.scene.scene import Scene, load_scene

__all__ = [
    "AllowedCollisionMatrix",
    "CollisionWorld",
    "Primitive",
    "Scene",
    "SceneObject",
    "compute_acm",
    "load_scene",
    "random_configurations",
]
