"""The robot's collision shapes as fcl objects, with enclosing spheres and capsules for a numpy
broad phase.

Built once per robot: one fcl object per :class:`graspplan.robot.LinkShape` (the geometry comes
from :func:`graspplan.robot.geometry.fcl_geometry`), plus, per shape, a sphere and a capsule that
enclose it. Two shapes whose bounds are apart cannot touch, so fcl only sees the pairs whose bounds
overlap; a pair of spheres or capsules is decided by the capsule test alone.
"""

from __future__ import annotations

from dataclasses import dataclass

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


def segment_distances(a0: np.ndarray, a1: np.ndarray, b0: np.ndarray, b1: np.ndarray) -> np.ndarray:
    """Distances [m] between segments a0-a1 and b0-b1, all (..., 3); result (...,).

    Closest points of two segments (Ericson, Real-Time Collision Detection, 5.1.9), vectorised;
    degenerate segments (points) are handled by the clamping.
    """
    d1, d2, r = a1 - a0, b1 - b0, a0 - b0
    a = np.einsum("...i,...i->...", d1, d1)
    e = np.einsum("...i,...i->...", d2, d2)
    f = np.einsum("...i,...i->...", d2, r)
    c = np.einsum("...i,...i->...", d1, r)
    b = np.einsum("...i,...i->...", d1, d2)
    tiny = 1e-18
    denom = a * e - b * b
    s_on_a = np.where(a > tiny, np.clip(-c / np.maximum(a, tiny), 0.0, 1.0), 0.0)  # nearest to b0
    s = np.where(denom > tiny, np.clip((b * f - c * e) / np.maximum(denom, tiny), 0.0, 1.0), 0.0)
    s = np.where(e > tiny, s, s_on_a)  # second segment a point: t = 0
    t = np.where(e > tiny, (b * s + f) / np.maximum(e, tiny), 0.0)
    # t outside [0, 1]: clamp it and recompute s for the clamped t
    s = np.where(t < 0.0, s_on_a, s)
    s = np.where(t > 1.0, np.where(a > tiny, np.clip((b - c) / np.maximum(a, tiny), 0.0, 1.0), 0.0), s)
    t = np.clip(t, 0.0, 1.0)
    gap = (a0 + s[..., None] * d1) - (b0 + t[..., None] * d2)
    return np.linalg.norm(gap, axis=-1)


def bound_points(T_world_shapes, centre, capsule_a, capsule_b) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World positions (..., k, 3) of shape-frame points (k, 3) each: sphere centres and capsule
    ends, from shape poses (..., k, 4, 4), in one batched product."""
    local = np.stack([centre, capsule_a, capsule_b], axis=-1)  # (k, 3, 3): points as columns
    world = T_world_shapes[..., :3, :3] @ local + T_world_shapes[..., :3, 3:]
    return world[..., 0], world[..., 1], world[..., 2]


def pair_broad_phase(
    centres: np.ndarray,
    ends_a: np.ndarray,
    ends_b: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    sphere_reach: np.ndarray,
    capsule_reach: np.ndarray,
    exact: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Broad phase of p shape pairs in m configurations: spheres first, capsules where they overlap.

    Args:
        centres, ends_a, ends_b: (m, k, 3) world bounding-sphere centres and capsule segment ends.
        a, b: (p,) indices into k of each pair's shapes.
        sphere_reach, capsule_reach: (p,) sums of the pair's (padded) sphere and capsule radii [m].
        exact: (p,) both shapes are exactly their capsules.

    Returns:
        need_fcl (m, p): bounds overlap and fcl must decide; hit (m, p): an exact pair that touches.
    """
    m, p = centres.shape[0], len(a)
    need_fcl = np.zeros((m, p), dtype=bool)
    hit = np.zeros((m, p), dtype=bool)
    if p == 0:
        return need_fcl, hit
    d2 = np.sum((centres[:, a] - centres[:, b]) ** 2, axis=-1)
    near_c, near_p = np.nonzero(d2 <= sphere_reach**2)
    ia, ib = a[near_p], b[near_p]
    gap = segment_distances(ends_a[near_c, ia], ends_b[near_c, ia], ends_a[near_c, ib], ends_b[near_c, ib])
    reach, is_exact = capsule_reach[near_p], exact[near_p]
    overlap = gap <= reach
    need_fcl[near_c, near_p] = overlap & ~is_exact
    hit[near_c, near_p] = overlap & is_exact & (gap <= reach - 2 * SPHERE_PAD_M)
    return need_fcl, hit


@dataclass(frozen=True, eq=False)
class RobotShapes:
    """fcl objects and bounding spheres of a robot's collision shapes (k shapes).

    Attributes:
        links: (k,) link name of each shape.
        link_index: (k,) row of each shape's link in ``robot.link_transforms``.
        T_link_shape: (k, 4, 4).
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
    centre_shape: np.ndarray
    radius: np.ndarray
    capsule_a: np.ndarray
    capsule_b: np.ndarray
    capsule_radius: np.ndarray
    capsule_exact: np.ndarray
    objects: tuple[fcl.CollisionObject, ...]

    @classmethod
    def from_robot(cls, robot) -> RobotShapes:
        from graspplan.robot.geometry import fcl_geometry

        shapes = robot.collision_shapes
        spheres = [enclosing_sphere(s.kind, s.params, s.mesh.vertices) for s in shapes]
        capsules = [enclosing_capsule(s.kind, s.params, s.mesh.vertices) for s in shapes]
        return cls(
            links=tuple(s.link for s in shapes),
            link_index=np.array([s.link_index for s in shapes], dtype=int),
            T_link_shape=np.array([s.T_link_shape for s in shapes], dtype=float).reshape(-1, 4, 4),
            centre_shape=np.array([c for c, _ in spheres], dtype=float).reshape(-1, 3),
            radius=np.array([r for _, r in spheres], dtype=float) + SPHERE_PAD_M,
            capsule_a=np.array([a for a, _, _ in capsules], dtype=float).reshape(-1, 3),
            capsule_b=np.array([b for _, b, _ in capsules], dtype=float).reshape(-1, 3),
            capsule_radius=np.array([r for _, _, r in capsules], dtype=float) + SPHERE_PAD_M,
            capsule_exact=np.array([s.kind in CAPSULE_KINDS for s in shapes], dtype=bool),
            objects=tuple(fcl.CollisionObject(fcl_geometry(s)) for s in shapes),
        )

    def __len__(self) -> int:
        return len(self.links)

    def world_poses(self, T_world_links: np.ndarray) -> np.ndarray:
        """Shape poses (..., k, 4, 4) from link poses (..., n_links, 4, 4)."""
        return T_world_links[..., self.link_index, :, :] @ self.T_link_shape

    def bound_points(self, T_world_shapes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World bounding-sphere centres and capsule ends, each (..., k, 3), from shape poses
        (..., k, 4, 4)."""
        return bound_points(T_world_shapes, self.centre_shape, self.capsule_a, self.capsule_b)

    def place(self, i: int, T_world_shape: np.ndarray) -> fcl.CollisionObject:
        """Move shape i's fcl object to a (4, 4) pose and return it."""
        return set_pose(self.objects[i], T_world_shape)
