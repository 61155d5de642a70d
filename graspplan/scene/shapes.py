"""The robot's collision shapes as fcl objects, with the enclosing spheres and capsules of the
broad phase (:mod:`graspplan.scene.broad_phase`).

Built once per robot: one fcl object per :class:`graspplan.robot.LinkShape` (the geometry comes
from :func:`graspplan.robot.geometry.fcl_geometry`), plus, per shape, a sphere and a capsule that
enclose it. Two shapes whose bounds are apart cannot touch, so fcl only sees the pairs whose bounds
overlap; a pair of spheres or capsules is decided by the capsule test alone.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import fcl
import numpy as np

# Bounding spheres are padded by this much [m] so rounding can never make the prefilter unsafe.
SPHERE_PAD_M = 1e-6
CAPSULE_KINDS = ("sphere", "capsule")  # shapes that are exactly their bounding capsule


def set_pose(obj: fcl.CollisionObject, T: np.ndarray) -> fcl.CollisionObject:
    """Move an fcl object to a (4, 4) pose (cheaper than building an fcl.Transform) and return it."""
    obj.setRotation(T[:3, :3])
    obj.setTranslation(T[:3, 3])
    return obj


def enclosing_sphere(kind: str, p: tuple[float, ...], vertices: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre (3,) in the shape frame and radius [m] of a sphere enclosing a shape.

    Args:
        kind, p: "box" | "sphere" | "cylinder" | "capsule" with LinkShape params, or any other kind
            for the hull of ``vertices`` (n, 3).
    """
    if kind == "box":
        return np.zeros(3), 0.5 * float(np.linalg.norm(p))
    if kind == "sphere":
        return np.zeros(3), float(p[0])
    if kind == "cylinder":
        return np.zeros(3), float(np.hypot(p[0], 0.5 * p[1]))
    if kind == "capsule":
        return np.zeros(3), float(p[0] + 0.5 * p[1])
    vertices = np.asarray(vertices, dtype=float)
    centre = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    return centre, float(np.max(np.linalg.norm(vertices - centre, axis=1)))


def point_segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance [m] from points (n, 3) to the segment a-b (3,)."""
    ab = b - a
    t = np.clip((points - a) @ ab / max(float(ab @ ab), 1e-300), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


def enclosing_capsule(kind: str, p: tuple[float, ...], vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Segment ends (3,), (3,) in the shape frame and radius [m] of a capsule enclosing a shape
    (arguments as :func:`enclosing_sphere`).

    Primitives are bounded exactly; a convex shape is the hull of its vertices, so a capsule (a
    convex set) holding every vertex holds the shape. Its axis is the vertices' principal axis and
    its length is chosen, among a few, to give the smallest capsule.
    """
    if kind == "sphere":
        return np.zeros(3), np.zeros(3), float(p[0])
    if kind in ("cylinder", "capsule"):
        half = np.array([0.0, 0.0, 0.5 * p[1]])
        return -half, half, float(p[0])
    if kind == "box":
        vertices = 0.5 * np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T * np.asarray(p)
    vertices = np.asarray(vertices, dtype=float)
    centre = vertices.mean(axis=0)
    axis = np.linalg.svd(vertices - centre, full_matrices=False)[2][0]
    t = (vertices - centre) @ axis
    best = None
    for shrink in np.linspace(0.0, 0.5, 11):
        cut = shrink * (t.max() - t.min())
        a, b = centre + (t.min() + cut) * axis, centre + (t.max() - cut) * axis
        r = float(np.max(point_segment_distance(vertices, a, b)))
        volume = np.pi * r**2 * np.linalg.norm(b - a) + 4.0 / 3.0 * np.pi * r**3
        if best is None or volume < best[0]:
            best = (volume, a, b, r)
    return best[1], best[2], best[3]


@dataclass(frozen=True, eq=False)
class RobotShapes:
    """fcl objects and bounds of the shapes that move with a robot (k shapes): its collision
    shapes, and an attached object when one is held.

    Attributes:
        links: (k,) link name of each shape (an attached object's own name for it).
        link_index: (k,) row of each shape's link in ``robot.link_transforms``.
        T_link_shape: (k, 4, 4).
        kinds, params, vertices: (k,) each shape's kind ("box", "sphere", "cylinder", "capsule",
            "convex" or "mesh"), its primitive parameters (LinkShape convention) and its mesh
            vertices (n_i, 3) in the shape frame.
        centre_shape: (k, 3) bounding-sphere centre in the shape frame [m].
        radius: (k,) bounding-sphere radius [m] (padded).
        capsule_a, capsule_b: (k, 3) enclosing-capsule segment ends in the shape frame [m].
        capsule_radius: (k,) enclosing-capsule radius [m] (padded).
        capsule_exact: (k,) the shape is its capsule (kinds in CAPSULE_KINDS).
        objects: k fcl collision objects; their transforms are set per query.
    """

    links: tuple[str, ...]
    link_index: np.ndarray
    T_link_shape: np.ndarray
    kinds: tuple[str, ...]
    params: tuple[tuple[float, ...], ...]
    vertices: tuple[np.ndarray, ...]
    centre_shape: np.ndarray
    radius: np.ndarray
    capsule_a: np.ndarray
    capsule_b: np.ndarray
    capsule_radius: np.ndarray
    capsule_exact: np.ndarray
    objects: tuple[fcl.CollisionObject, ...]

    @classmethod
    def from_parts(cls, links, link_index, T_link_shape, kinds, params, vertices, objects) -> RobotShapes:
        """From per-shape sequences (attributes of the same names); the bounds are computed here."""
        vertices = tuple(np.asarray(v, dtype=float).reshape(-1, 3) for v in vertices)
        spheres = [enclosing_sphere(k, p, v) for k, p, v in zip(kinds, params, vertices)]
        capsules = [enclosing_capsule(k, p, v) for k, p, v in zip(kinds, params, vertices)]
        return cls(
            links=tuple(links),
            link_index=np.array(link_index, dtype=np.int64).reshape(-1),
            T_link_shape=np.array(T_link_shape, dtype=float).reshape(-1, 4, 4),
            kinds=tuple(kinds),
            params=tuple(tuple(float(x) for x in p) for p in params),
            vertices=vertices,
            centre_shape=np.array([c for c, _ in spheres], dtype=float).reshape(-1, 3),
            radius=np.array([r for _, r in spheres], dtype=float) + SPHERE_PAD_M,
            capsule_a=np.array([a for a, _, _ in capsules], dtype=float).reshape(-1, 3),
            capsule_b=np.array([b for _, b, _ in capsules], dtype=float).reshape(-1, 3),
            capsule_radius=np.array([r for _, _, r in capsules], dtype=float) + SPHERE_PAD_M,
            capsule_exact=np.array([k in CAPSULE_KINDS for k in kinds], dtype=bool),
            objects=tuple(objects),
        )

    @classmethod
    def from_robot(cls, robot) -> RobotShapes:
        from graspplan.robot.geometry import fcl_geometry

        shapes = robot.collision_shapes
        return cls.from_parts(
            [s.link for s in shapes], [s.link_index for s in shapes], [s.T_link_shape for s in shapes],
            [s.kind for s in shapes], [s.params for s in shapes], [s.mesh.vertices for s in shapes],
            [fcl.CollisionObject(fcl_geometry(s)) for s in shapes],
        )

    def __add__(self, other: RobotShapes) -> RobotShapes:
        """These shapes followed by ``other``'s (bounds are kept, not recomputed)."""
        return RobotShapes(*(
            getattr(self, f.name) + getattr(other, f.name) if isinstance(getattr(self, f.name), tuple)
            else np.concatenate([getattr(self, f.name), getattr(other, f.name)])
            for f in fields(self)
        ))

    def __len__(self) -> int:
        return len(self.links)

    def world_poses(self, T_world_links: np.ndarray) -> np.ndarray:
        """Shape poses (..., k, 4, 4) from link poses (..., n_links, 4, 4)."""
        return T_world_links[..., self.link_index, :, :] @ self.T_link_shape

    def place(self, i: int, T_world_shape: np.ndarray) -> fcl.CollisionObject:
        """Move shape i's fcl object to a (4, 4) pose and return it."""
        return set_pose(self.objects[i], T_world_shape)
