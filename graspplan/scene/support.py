"""The support a scene's target rests on: the table top, bin floor or shelf board under it.

Scenes place their targets resting under gravity (world -z): the generator on one of the object's
stable poses, the shipped scenes by hand. The support is then the horizontal plane through the
target's lowest point, when an obstacle lies right under that point; grasp synthesis keeps every
hand out of the half-space below it (:mod:`graspplan.grasps.synthesis`).
"""

from __future__ import annotations

from collections.abc import Sequence

import fcl
import numpy as np

from graspplan.geometry.plane import SupportPlane
from graspplan.scene.geometry import fcl_object_geometry
from graspplan.scene.objects import SceneObject
from graspplan.robot.geometry import fcl_transform
from graspplan.tolerances import TOL

UP_WORLD = np.array([0.0, 0.0, 1.0])  # against gravity
# An obstacle this close [m] under the target's lowest point supports it (the shipped mug stands
# 1 mm above its table, and the generator's objects 1 mm above their supports; the generator keeps
# neighbours 5 mm away, so none is mistaken for one).
SUPPORT_GAP_M = 2e-3
# An obstacle axis closer than this [deg] to vertical gives no edge direction (the next axis does).
_MIN_TILT_DEG = 10.0


def support_plane(target: SceneObject, obstacles: Sequence[SceneObject]) -> SupportPlane | None:
    """The plane the target rests on, in the target's frame, or None when nothing is under it.

    The plane is horizontal (normal: world up, in the target frame) through the target's lowest
    point, its side the supporting obstacle's edge direction; it counts when an obstacle comes
    within :data:`SUPPORT_GAP_M` of one of the target's lowest points (those within
    ``TOL.surface_m`` of the lowest).
    """
    T = np.asarray(target.T_world_obj, dtype=float)
    hull = target.mesh.convex_hull
    p_world = hull.vertices @ T[:3, :3].T + T[:3, 3]
    height = p_world @ UP_WORLD
    lowest = p_world[height <= height.min() + TOL.surface_m]
    probe = fcl.CollisionObject(fcl.Sphere(1e-9), fcl.Transform())
    request = fcl.DistanceRequest()
    for obstacle in obstacles:
        geometry = fcl.CollisionObject(fcl_object_geometry(obstacle), fcl_transform(obstacle.T_world_obj))
        for p in lowest:
            probe.setTranslation(p)
            if fcl.distance(probe, geometry, request, fcl.DistanceResult()) <= SUPPORT_GAP_M:
                plane_world = SupportPlane(UP_WORLD, float(height.min()), _side_world(obstacle))
                return plane_world.transformed(np.linalg.inv(T))
    return None


def _side_world(obstacle: SceneObject) -> np.ndarray:
    """(3,) the supporting obstacle's x axis (its y axis if x is near vertical) made horizontal,
    world frame: a table's, bin floor's or board's edge direction, which walls standing on it follow."""
    R = np.asarray(obstacle.T_world_obj, dtype=float)[:3, :3]
    x = R[:, 0] - (R[:, 0] @ UP_WORLD) * UP_WORLD
    return x if np.linalg.norm(x) > np.sin(np.radians(_MIN_TILT_DEG)) else R[:, 1]
