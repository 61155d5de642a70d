"""The robot's collision shapes as fcl objects, with bounding spheres for a cheap numpy prefilter.

Built once per robot: one fcl object per :class:`graspplan.robot.LinkShape` (the geometry comes
from :func:`graspplan.robot.geometry.fcl_geometry`), plus, per shape, a sphere that encloses it.
Shape poses for many configurations at once come from batched forward kinematics.
"""

from __future__ import annotations

from dataclasses import dataclass

import fcl
import numpy as np

# Bounding spheres are padded by this much [m] so rounding can never make the prefilter unsafe.
SPHERE_PAD_M = 1e-6


def set_pose(obj: fcl.CollisionObject, T: np.ndarray) -> fcl.CollisionObject:
    """Move an fcl object to a (4, 4) pose (cheaper than building an fcl.Transform) and return it."""
    obj.setRotation(T[:3, :3])
    obj.setTranslation(T[:3, 3])
    return obj


def _enclosing_sphere(shape) -> tuple[np.ndarray, float]:
    """Centre (3,) in the shape frame and radius [m] of a sphere enclosing the shape."""
    kind, p = shape.kind, shape.params
    if kind == "box":
        return np.zeros(3), 0.5 * float(np.linalg.norm(p))
    if kind == "sphere":
        return np.zeros(3), float(p[0])
    if kind == "cylinder":
        return np.zeros(3), float(np.hypot(p[0], 0.5 * p[1]))
    if kind == "capsule":
        return np.zeros(3), float(p[0] + 0.5 * p[1])
    vertices = np.asarray(shape.mesh.vertices, dtype=float)
    centre = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    return centre, float(np.max(np.linalg.norm(vertices - centre, axis=1)))


@dataclass(frozen=True, eq=False)
class RobotShapes:
    """fcl objects and bounding spheres of a robot's collision shapes (k shapes).

    Attributes:
        links: (k,) link name of each shape.
        link_index: (k,) row of each shape's link in ``robot.link_transforms``.
        T_link_shape: (k, 4, 4).
        centre_shape: (k, 3) bounding-sphere centre in the shape frame [m].
        radius: (k,) bounding-sphere radius [m] (padded).
        objects: k fcl collision objects; their transforms are set per query.
    """

    links: tuple[str, ...]
    link_index: np.ndarray
    T_link_shape: np.ndarray
    centre_shape: np.ndarray
    radius: np.ndarray
    objects: tuple[fcl.CollisionObject, ...]

    @classmethod
    def from_robot(cls, robot) -> RobotShapes:
        from graspplan.robot.geometry import fcl_geometry

        shapes = robot.collision_shapes
        spheres = [_enclosing_sphere(s) for s in shapes]
        return cls(
            links=tuple(s.link for s in shapes),
            link_index=np.array([s.link_index for s in shapes], dtype=int),
            T_link_shape=np.array([s.T_link_shape for s in shapes], dtype=float).reshape(-1, 4, 4),
            centre_shape=np.array([c for c, _ in spheres], dtype=float).reshape(-1, 3),
            radius=np.array([r for _, r in spheres], dtype=float) + SPHERE_PAD_M,
            objects=tuple(fcl.CollisionObject(fcl_geometry(s)) for s in shapes),
        )

    def __len__(self) -> int:
        return len(self.links)

    def world_poses(self, T_world_links: np.ndarray) -> np.ndarray:
        """Shape poses (..., k, 4, 4) from link poses (..., n_links, 4, 4)."""
        return T_world_links[..., self.link_index, :, :] @ self.T_link_shape

    def sphere_centres(self, T_world_shapes: np.ndarray) -> np.ndarray:
        """World bounding-sphere centres (..., k, 3) from shape poses (..., k, 4, 4)."""
        return (
            np.einsum("...ij,...j->...i", T_world_shapes[..., :3, :3], self.centre_shape)
            + T_world_shapes[..., :3, 3]
        )

    def place(self, i: int, T_world_shape: np.ndarray) -> fcl.CollisionObject:
        """Move shape i's fcl object to a (4, 4) pose and return it."""
        return set_pose(self.objects[i], T_world_shape)
