"""The same collision geometry in pybullet, as an independent reference for the fcl world.

Every static object and every robot (or attached-object) shape of a :class:`CollisionWorld`
becomes one pybullet body of the same geometry in an explicit DIRECT client: primitives as
pybullet primitives, robot convex shapes as pybullet convex hulls of the same vertices, mesh
objects as static triangle meshes. :meth:`PybulletMirror.in_collision` places the shapes where
the world's forward kinematics puts them and asks pybullet's ``getClosestPoints`` about exactly
the pairs the world checks: the same geometry and pairs decided by another engine, for the
agreement tests and the collision benchmark (which also times pybullet the way its users check a
robot, on the robot's URDF).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from graspplan.scene.geometry import object_shape

# pybullet reports a contact distance for pairs closer than this query threshold [m].
_QUERY_DISTANCE_M = 0.0


def collision_shape(pybullet, client: int, kind: str, params, mesh) -> int:
    """A pybullet collision shape in client ``client``: a primitive (kind and params as
    :class:`graspplan.robot.LinkShape`), a convex hull of ``mesh`` ("convex") or a static triangle
    mesh ("mesh")."""
    if kind == "box":
        return pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[0.5 * e for e in params], physicsClientId=client)
    if kind == "sphere":
        return pybullet.createCollisionShape(pybullet.GEOM_SPHERE, radius=params[0], physicsClientId=client)
    if kind == "cylinder":
        return pybullet.createCollisionShape(
            pybullet.GEOM_CYLINDER, radius=params[0], height=params[1], physicsClientId=client
        )
    if kind == "capsule":
        return pybullet.createCollisionShape(
            pybullet.GEOM_CAPSULE, radius=params[0], height=params[1], physicsClientId=client
        )
    vertices = np.asarray(mesh.vertices, dtype=float).tolist()
    if kind == "mesh":
        # a concave triangle mesh (pybullet allows it for static bodies only)
        indices = np.asarray(mesh.faces, dtype=int).ravel().tolist()
        return pybullet.createCollisionShape(
            pybullet.GEOM_MESH, vertices=vertices, indices=indices, physicsClientId=client
        )
    return pybullet.createCollisionShape(pybullet.GEOM_MESH, vertices=vertices, physicsClientId=client)


class PybulletMirror:
    """pybullet bodies mirroring a collision world's geometry (its current state).

    Args:
        world: the :class:`CollisionWorld` to mirror; rebuild the mirror after attach/detach or
            inside ``closing()`` to mirror those states.
    """

    def __init__(self, world):
        import pybullet

        self._p = pybullet
        self._world = world
        self.client = pybullet.connect(pybullet.DIRECT)
        static = world._static
        self._static_ids = []
        for obj in static.objects:
            kind, params = object_shape(obj)
            shape = collision_shape(pybullet, self.client, kind, params, obj.mesh)
            position, orientation = pybullet_pose(obj.T_world_obj)
            self._static_ids.append(
                pybullet.createMultiBody(0.0, shape, -1, position, orientation, physicsClientId=self.client)
            )
        moving = world._moving
        robot_shapes = world.robot.collision_shapes
        self._moving_ids = []
        for i in range(len(moving)):
            if i < len(robot_shapes):
                s = robot_shapes[i]
                kind, params, mesh = s.kind, s.params, s.mesh
            else:  # the attached target: a convex hull of it, as a moving body must be convex
                kind, params = object_shape(world.target)
                kind = "convex" if kind == "mesh" else kind
                mesh = world.target.mesh
            shape = collision_shape(pybullet, self.client, kind, params, mesh)
            # a dynamic body (mass 1), as the robot's links are; nothing is ever stepped
            self._moving_ids.append(pybullet.createMultiBody(1.0, shape, -1, physicsClientId=self.client))
        for body in self._static_ids + self._moving_ids:
            # pybullet inflates convex hulls by a 1 mm collision margin; fcl's geometry has none
            pybullet.changeDynamics(body, -1, collisionMargin=0.0, physicsClientId=self.client)
        env_s, env_e = np.nonzero(world._env_mask)
        n_moving = len(self._moving_ids)
        # pairs as indices into moving + static bodies (statics numbered after the moving ones)
        self._env_pairs = np.column_stack([env_s, n_moving + env_e]).astype(int).reshape(-1, 2)
        self._self_pairs = np.asarray(world._self_pairs, dtype=int).reshape(-1, 2)
        self._bodies = self._moving_ids + self._static_ids
        self._static_aabbs = np.array(
            [np.ravel(pybullet.getAABB(b, physicsClientId=self.client)) for b in self._static_ids]
        ).reshape(-1, 6)

    def close(self) -> None:
        """Disconnect the pybullet client."""
        if self.client is not None:
            self._p.disconnect(physicsClientId=self.client)
            self.client = None

    def __enter__(self) -> PybulletMirror:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _place(self, T_shapes: np.ndarray) -> None:
        for body, T in zip(self._moving_ids, T_shapes):
            position, orientation = pybullet_pose(T)
            self._p.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=self.client)

    def _shape_poses(self, q: np.ndarray) -> np.ndarray:
        world = self._world
        return world._moving_poses(world.robot.link_transforms(np.asarray(q, dtype=float))[None])[0]

    def _near_pairs(self, q: np.ndarray, margin: float, include_self: bool) -> np.ndarray:
        """Checked pairs (as body indices) whose pybullet AABBs, grown by margin [m], overlap."""
        self._place(self._shape_poses(q))
        moving = np.array([np.ravel(self._p.getAABB(b, physicsClientId=self.client)) for b in self._moving_ids])
        boxes = np.vstack([moving.reshape(-1, 6), self._static_aabbs])
        pairs = np.vstack([self._env_pairs, self._self_pairs]) if include_self else self._env_pairs
        lo, hi = boxes[:, :3] - margin, boxes[:, 3:] + margin
        overlap = np.all((lo[pairs[:, 0]] <= hi[pairs[:, 1]]) & (lo[pairs[:, 1]] <= hi[pairs[:, 0]]), axis=1)
        return pairs[overlap]

    def in_collision(self, q: np.ndarray) -> bool:
        """pybullet's verdict at configuration q (n_dof,): any checked pair at negative distance."""
        for a, b in self._near_pairs(q, 0.0, include_self=True):
            points = self._p.getClosestPoints(
                self._bodies[a], self._bodies[b], _QUERY_DISTANCE_M, physicsClientId=self.client
            )
            if any(point[8] < 0.0 for point in points):
                return True
        return False

    def min_distance(self, q: np.ndarray, max_distance: float, *, include_self: bool = True) -> float:
        """Smallest signed distance [m] over the checked pairs at q (robot-scene, and robot-self
        unless ``include_self`` is False), capped at ``max_distance``."""
        best = max_distance
        for a, b in self._near_pairs(q, max_distance, include_self):
            for point in self._p.getClosestPoints(
                self._bodies[a], self._bodies[b], max_distance, physicsClientId=self.client
            ):
                best = min(best, point[8])
        return float(best)


def pybullet_pose(T: np.ndarray) -> tuple[list[float], list[float]]:
    """pybullet position and (x, y, z, w) quaternion of a (4, 4) transform."""
    return T[:3, 3].tolist(), Rotation.from_matrix(T[:3, :3]).as_quat().tolist()
