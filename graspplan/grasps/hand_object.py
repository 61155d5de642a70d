"""A floating hand against one object, in the object frame, on python-fcl.

Grasp synthesis needs three geometric questions answered many times per hypothesis: how far is
the hand (at a pre-shape and pose) from the object, does it touch it, and does it hit itself. The
hand's collision shapes come from the robot model (``graspplan.robot.geometry.fcl_geometry`` is the
one place that turns them into fcl geometry); the object is a BVH over its mesh.
"""

from __future__ import annotations

import itertools

import fcl
import numpy as np
import trimesh

from graspplan.scene.geometry import bvh_from_mesh, fcl_transform


class HandObjectChecker:
    """fcl queries between a robot's floating hand and one object whose frame is the world frame.

    Args:
        robot: a :class:`graspplan.robot.RobotModel`; only ``robot.hand`` and the collision shapes of
            its links are used.
        mesh: the object, object frame [m], watertight.
    """

    def __init__(self, robot, mesh: trimesh.Trimesh):
        from graspplan.robot.geometry import fcl_geometry

        self.hand = robot.hand
        link_row = {name: i for i, name in enumerate(self.hand.link_names)}
        shapes = [s for s in robot.collision_shapes if s.link in link_row]
        self._shape_row = np.array([link_row[s.link] for s in shapes], dtype=int)
        self._T_link_shape = np.stack([np.asarray(s.T_link_shape, float) for s in shapes])
        self._shapes = [fcl.CollisionObject(fcl_geometry(s), fcl.Transform()) for s in shapes]
        self._object = fcl.CollisionObject(bvh_from_mesh(mesh), fcl.Transform())
        finger_links = {name for f in self.hand.fingers for name in f.link_names}
        self.is_finger_shape = np.array([s.link in finger_links for s in shapes])
        self.finger_shapes = {f.name: np.array([s.link in f.link_names for s in shapes]) for f in self.hand.fingers}
        self._self_pairs = self._self_check_pairs(robot, shapes)

    def _self_check_pairs(self, robot, shapes) -> list[tuple[int, int]]:
        """Shape pairs worth checking for self-collision.

        Skipped: shapes of one link, links joined by a joint, and pairs already touching in the
        open pre-shape (built to touch, like a knuckle resting in the palm).
        """
        pairs = []
        for i, j in itertools.combinations(range(len(shapes)), 2):
            a, b = shapes[i].link, shapes[j].link
            if a != b and frozenset((a, b)) not in robot.adjacent_links:
                pairs.append((i, j))
        self.place(self.hand.preshapes["open"], np.eye(4))
        return [(i, j) for i, j in pairs if not self._collide(self._shapes[i], self._shapes[j])]

    def place(self, u: np.ndarray, T_obj_palm: np.ndarray) -> None:
        """Pose every hand shape for hand coordinates ``u`` (n_actuated,) and palm pose (4, 4)."""
        T_obj_link = self.hand.link_transforms(u, T_obj_palm)
        T_obj_shape = T_obj_link[self._shape_row] @ self._T_link_shape
        for obj, T in zip(self._shapes, T_obj_shape):
            obj.setTransform(fcl_transform(T))

    def distance(self, which: np.ndarray | None = None) -> float:
        """Smallest distance [m] between the placed hand (or the shapes selected by the bool mask
        ``which``) and the object; 0 when they touch."""
        request = fcl.DistanceRequest()
        best = np.inf
        for k, obj in enumerate(self._shapes):
            if which is not None and not which[k]:
                continue
            d = fcl.distance(obj, self._object, request, fcl.DistanceResult())
            if d <= 0:
                return 0.0
            best = min(best, d)
        return float(best)

    def touching(self, which: np.ndarray | None = None) -> bool:
        """Whether any placed hand shape (or any selected by the bool mask ``which``) hits the object."""
        for k, obj in enumerate(self._shapes):
            if (which is None or which[k]) and self._collide(obj, self._object):
                return True
        return False

    def self_collision(self) -> bool:
        """Whether two placed hand shapes that may not touch do."""
        return any(self._collide(self._shapes[i], self._shapes[j]) for i, j in self._self_pairs)

    @staticmethod
    def _collide(a: fcl.CollisionObject, b: fcl.CollisionObject) -> bool:
        return fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult()) > 0
