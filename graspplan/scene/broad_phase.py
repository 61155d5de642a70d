"""The broad phase of collision queries, compiled with numba: the shape pairs fcl has to decide.

Per configuration, each pair a query checks goes through cheap tests, each exact-conservative (a
pair it drops cannot touch, so the verdicts are fcl's own):

1. bounding spheres of the moving shapes against the oriented bounding boxes of the static
   objects, and against each other;
2. for moving shape pairs, their enclosing capsules; a pair of two shapes that are exactly
   capsules or spheres is decided there;
3. a separating-axis test on the exact shapes, through their extents along an axis (primitives
   in closed form, convex hulls and meshes by their vertices: a mesh lies inside its hull), along
   the axes most likely to separate two shapes that are near but apart: the line between their
   centres, the line between the nearest points of their bounds, and the axes of either shape's
   frame.

numba compiles each kernel on first use and caches it on disk, so one configuration costs a few
microseconds where the same tests in numpy would take tens of calls of a microsecond each. The
kernels take flat arrays (numba unpacks a tuple argument far slower than an array); the tables
below group them on the Python side. The caller runs fcl on the pairs that remain
(:class:`graspplan.scene.collision.CollisionWorld`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from graspplan.robot.kinematics import ChainTables, frames_into, kernel_array, offsets_into
from graspplan.scene.geometry import object_shape
from graspplan.scene.shapes import SPHERE_PAD_M, RobotShapes

# Extent kinds: a shape is the hull of its vertices (robot convex hulls, mesh objects: a mesh
# lies inside its hull), or a primitive centred on its frame, axis along z.
KIND_CODES = {"convex": 0, "mesh": 0, "box": 1, "sphere": 2, "cylinder": 3, "capsule": 4}
_VERTICES, _BOX, _SPHERE, _CYLINDER, _CAPSULE = 0, 1, 2, 3, 4
# Two shapes count as apart along an axis only when a gap of at least this much [m] separates
# them, far above rounding and fcl's own tolerance: nearer pairs go to fcl.
SEPARATION_M = 1e-5
# A pair of exact capsules is decided as colliding when they overlap by more than this [m] (the
# two capsule radii are padded by SPHERE_PAD_M each).
_EXACT_MARGIN_M = 2 * SPHERE_PAD_M

# Candidate kinds written by the kernels. numpy integers: numba types a Python int constant as a
# literal, and compiles a kernel it is passed to once per value.
ENV, SELF, SELF_HIT = np.int64(0), np.int64(1), np.int64(2)
_NO_OBJECT = np.int64(-1)  # the y of a self-pair row


class ExactShapes(NamedTuple):
    """Exact shapes for the separating-axis test, k shapes.

    Attributes:
        kind: (k,) one of the codes in :data:`KIND_CODES`.
        params: (k, 3) box half extents; sphere (r, 0, 0); cylinder and capsule (r, half length
            along z, 0) [m] (a capsule's length without its caps).
        vertex_start: (k + 1,) rows of ``vertices`` of shape i: vertex_start[i]:vertex_start[i + 1].
        vertices: (v, 3) hull vertices in each shape's frame [m] (kind 0 only).
    """

    kind: np.ndarray
    params: np.ndarray
    vertex_start: np.ndarray
    vertices: np.ndarray


def exact_shapes(kinds, params, vertices) -> ExactShapes:
    """ExactShapes of shapes given by kind names, their params (LinkShape / Primitive convention:
    box full extents, sphere (r,), cylinder and capsule (r, length)) and vertices (n_i, 3) in the
    shape frame (used by the hull kinds only)."""
    codes, table, verts, start = [], [], [], [0]
    for kind, p, v in zip(kinds, params, vertices):
        code = KIND_CODES[kind]
        row = np.zeros(3)
        if code == _BOX:
            row[:] = 0.5 * np.asarray(p, dtype=float)
        elif code == _SPHERE:
            row[0] = p[0]
        elif code in (_CYLINDER, _CAPSULE):
            row[:2] = p[0], 0.5 * p[1]
        v = np.asarray(v, dtype=float).reshape(-1, 3) if code == _VERTICES else np.zeros((0, 3))
        codes.append(code)
        table.append(row)
        verts.append(v)
        start.append(start[-1] + len(v))
    return ExactShapes(
        kind=np.array(codes, dtype=np.int64),
        params=np.array(table, dtype=float).reshape(-1, 3),
        vertex_start=np.array(start, dtype=np.int64),
        vertices=np.ascontiguousarray(np.vstack(verts) if verts else np.zeros((0, 3))),
    )


class MovingTable(NamedTuple):
    """The moving shapes of one query, r shapes (bounds padded, shape frame).

    Attributes:
        centre: (r, 3), radius: (r,) bounding spheres.
        capsule_a, capsule_b: (r, 3) enclosing-capsule segment ends.
        exact: the shapes themselves.
        frame: (r,) forward-kinematics frame each shape hangs from (robot queries; else empty).
        T_frame_shape: (r, 4, 4) each shape's pose on that frame (robot queries; else empty).
    """

    centre: np.ndarray
    radius: np.ndarray
    capsule_a: np.ndarray
    capsule_b: np.ndarray
    exact: ExactShapes
    frame: np.ndarray
    T_frame_shape: np.ndarray

    def flat(self) -> tuple[np.ndarray, ...]:
        """The arrays in the order the kernels take them."""
        return (self.centre, self.radius, self.capsule_a, self.capsule_b, *self.exact, self.frame, self.T_frame_shape)


def moving_table(shapes: RobotShapes, rows, frame=None, T_frame_shape=None) -> MovingTable:
    """The MovingTable of shapes ``rows`` (r,) of ``shapes``; for robot queries, ``frame`` (r,) and
    ``T_frame_shape`` (r, 4, 4) place them on the forward-kinematics frames."""
    rows = np.asarray(rows, dtype=np.int64)
    return MovingTable(
        centre=np.ascontiguousarray(shapes.centre_shape[rows]),
        radius=np.ascontiguousarray(shapes.radius[rows]),
        capsule_a=np.ascontiguousarray(shapes.capsule_a[rows]),
        capsule_b=np.ascontiguousarray(shapes.capsule_b[rows]),
        exact=exact_shapes([shapes.kinds[i] for i in rows], [shapes.params[i] for i in rows],
                           [shapes.vertices[i] for i in rows]),
        frame=np.zeros(0, dtype=np.int64) if frame is None else np.asarray(frame, dtype=np.int64),
        T_frame_shape=np.zeros((0, 4, 4)) if T_frame_shape is None else np.ascontiguousarray(T_frame_shape, dtype=float),
    )


class StaticTable(NamedTuple):
    """The static objects, n objects.

    Attributes:
        T_obj_world: (n, 4, 4) world -> object frame; T_world_obj: (n, 4, 4) object -> world.
        box_centre: (n, 3), box_half: (n, 3) bounding box in the object frame (padded) [m].
        exact: the objects themselves (object frame).
    """

    T_obj_world: np.ndarray
    T_world_obj: np.ndarray
    box_centre: np.ndarray
    box_half: np.ndarray
    exact: ExactShapes

    def flat(self) -> tuple[np.ndarray, ...]:
        """The arrays in the order the kernels take them."""
        return (self.T_obj_world, self.T_world_obj, self.box_centre, self.box_half, *self.exact)


def static_table(objects) -> StaticTable:
    """The StaticTable of scene objects (:class:`graspplan.scene.objects.SceneObject`)."""
    T_world_obj = np.array([o.T_world_obj for o in objects], dtype=float).reshape(-1, 4, 4)
    T_obj_world = np.linalg.inv(T_world_obj) if len(objects) else np.zeros((0, 4, 4))
    lo = np.array([o.mesh.bounds[0] for o in objects], dtype=float).reshape(-1, 3)
    hi = np.array([o.mesh.bounds[1] for o in objects], dtype=float).reshape(-1, 3)
    shapes = [object_shape(o) for o in objects]
    return StaticTable(
        T_obj_world=np.ascontiguousarray(T_obj_world),
        T_world_obj=T_world_obj,
        box_centre=0.5 * (lo + hi),
        box_half=0.5 * (hi - lo) + SPHERE_PAD_M,
        exact=exact_shapes([k for k, _ in shapes], [p for _, p in shapes], [o.mesh.vertices for o in objects]),
    )


class PairTable(NamedTuple):
    """What one query checks.

    Attributes:
        env_mask: (r, n) moving-shape / static-object pairs checked.
        a, b: (p,) positions (in the query's moving shapes) of the self pairs checked.
        sphere_reach, capsule_reach: (p,) sums of the pair's (padded) sphere and capsule radii [m].
        exact: (p,) both shapes are exactly their capsules.
    """

    env_mask: np.ndarray
    a: np.ndarray
    b: np.ndarray
    sphere_reach: np.ndarray
    capsule_reach: np.ndarray
    exact: np.ndarray


def pair_table(shapes: RobotShapes, rows, pairs, env_mask) -> PairTable:
    """The PairTable of a query over shapes ``rows`` (r,) of ``shapes``: ``pairs`` (p, 2) indices
    into ``shapes`` (both in rows), ``env_mask`` (r, n) the static pairs checked."""
    rows = np.asarray(rows, dtype=np.int64)
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    position = {int(r): n for n, r in enumerate(rows)}
    i, j = pairs[:, 0], pairs[:, 1]
    return PairTable(
        env_mask=np.ascontiguousarray(env_mask, dtype=np.bool_).reshape(len(rows), -1),
        a=np.array([position[int(x)] for x in i], dtype=np.int64),
        b=np.array([position[int(x)] for x in j], dtype=np.int64),
        sphere_reach=shapes.radius[i] + shapes.radius[j],
        capsule_reach=shapes.capsule_radius[i] + shapes.capsule_radius[j],
        exact=shapes.capsule_exact[i] & shapes.capsule_exact[j],
    )


class Candidates(NamedTuple):
    """What the broad phase leaves to fcl, in configuration order.

    Attributes:
        pairs: (N, 4) int rows (configuration, kind, x, y): kind ENV: moving shape x against
            static object y; SELF: self pair x (fcl decides); SELF_HIT: self pair x, two exact
            capsules that overlap (decided).
        poses: (N, 2, 4, 4) world poses of the moving shapes of each row (ENV: the second is the
            first again).
        decided: (m,) configurations already known to collide (a SELF_HIT).
    """

    pairs: np.ndarray
    poses: np.ndarray
    decided: np.ndarray


def robot_candidates(Q: np.ndarray, T_world_base: np.ndarray, chain: ChainTables, moving: MovingTable,
                     static: StaticTable, query: PairTable, first_only: bool) -> Candidates:
    """Broad phase of robot configurations Q (m, n_dof): forward kinematics of the robot's
    ``chain`` from T_world_base (4, 4), the shapes placed on their frames (``moving.frame``,
    ``moving.T_frame_shape``), then the tests of the module docstring. ``first_only``: a
    configuration decided as colliding needs no other candidate."""
    Q = kernel_array(Q)
    if len(Q) == 0:
        return _no_candidates()
    return Candidates(*_candidates_kernel(Q, kernel_array(T_world_base), *chain, _NO_POSES, *moving.flat(),
                                          *static.flat(), *query, first_only))


def pose_candidates(T_shapes: np.ndarray, moving: MovingTable, static: StaticTable, query: PairTable,
                    first_only: bool) -> Candidates:
    """Broad phase of m configurations given the moving shapes' world poses T_shapes (m, r, 4, 4),
    as :func:`robot_candidates`."""
    T_shapes = kernel_array(T_shapes)
    if len(T_shapes) == 0:
        return _no_candidates()
    return Candidates(*_candidates_kernel(_NO_CONFIGURATIONS, _IDENTITY, *_NO_CHAIN, T_shapes, *moving.flat(),
                                          *static.flat(), *query, first_only))


def _no_candidates() -> Candidates:
    return Candidates(np.zeros((0, 4), dtype=np.int64), np.zeros((0, 2, 4, 4)), np.zeros(0, dtype=bool))


# What the kernel reads in place of the query kind it is not running (never written to).
_NO_CONFIGURATIONS = np.zeros((0, 0))
_IDENTITY = np.eye(4)
_NO_CHAIN = ChainTables(np.zeros(0, dtype=np.int64), np.zeros((0, 4, 4)), np.zeros(0, dtype=bool),
                        np.zeros(0, dtype=np.int64))
_NO_POSES = np.zeros((0, 0, 4, 4))


# ----- compiled geometry -------------------------------------------------------------------------


@njit(cache=True)
def _box_distance(px, py, pz, T_obj_world, e, box_centre, box_half):
    """Distance [m] from the world point (px, py, pz) to the bounding box of static object e."""
    total = 0.0
    for d in range(3):
        x = T_obj_world[e, d, 0] * px + T_obj_world[e, d, 1] * py + T_obj_world[e, d, 2] * pz + T_obj_world[e, d, 3]
        out = abs(x - box_centre[e, d]) - box_half[e, d]
        if out > 0.0:
            total += out * out
    return np.sqrt(total)


@njit(cache=True)
def box_distances(points, T_obj_world, box_centre, box_half):
    """Distance [m] from each point (m, 3) to each static object's bounding box -> (m, n); 0 inside."""
    out = np.empty((points.shape[0], T_obj_world.shape[0]))
    for k in range(points.shape[0]):
        for e in range(T_obj_world.shape[0]):
            out[k, e] = _box_distance(points[k, 0], points[k, 1], points[k, 2], T_obj_world, e, box_centre, box_half)
    return out


@njit(cache=True)
def extent(kind, params, vertex_start, vertices, i, T, k, nx, ny, nz):
    """(min, max) of n . x over the points x of shape i (of an :class:`ExactShapes`) placed at pose
    T[k] (4, 4 of a stack of poses), for the unit direction n = (nx, ny, nz) [m]."""
    m0 = T[k, 0, 0] * nx + T[k, 1, 0] * ny + T[k, 2, 0] * nz  # n in the shape frame
    m1 = T[k, 0, 1] * nx + T[k, 1, 1] * ny + T[k, 2, 1] * nz
    m2 = T[k, 0, 2] * nx + T[k, 1, 2] * ny + T[k, 2, 2] * nz
    base = nx * T[k, 0, 3] + ny * T[k, 1, 3] + nz * T[k, 2, 3]
    code = kind[i]
    if code == _VERTICES:
        lo, hi = np.inf, -np.inf
        for v in range(vertex_start[i], vertex_start[i + 1]):
            d = m0 * vertices[v, 0] + m1 * vertices[v, 1] + m2 * vertices[v, 2]
            lo = min(lo, d)
            hi = max(hi, d)
        return base + lo, base + hi
    if code == _BOX:
        half = params[i, 0] * abs(m0) + params[i, 1] * abs(m1) + params[i, 2] * abs(m2)
    elif code == _SPHERE:
        half = params[i, 0]
    elif code == _CYLINDER:
        half = params[i, 0] * np.sqrt(m0 * m0 + m1 * m1) + params[i, 1] * abs(m2)
    else:  # capsule
        half = params[i, 1] * abs(m2) + params[i, 0]
    return base - half, base + half


@njit(cache=True)
def _apart_along(a, ia, Ta, ka, b, ib, Tb, kb, x, y, z):
    """Whether the axis (x, y, z) separates shape ia of ``a`` at Ta[ka] from shape ib of ``b`` at
    Tb[kb] (``a``, ``b``: ExactShapes arrays as tuples) by more than SEPARATION_M."""
    norm = np.sqrt(x * x + y * y + z * z)
    if norm < 1e-12:
        return False
    x, y, z = x / norm, y / norm, z / norm
    lo_a, hi_a = extent(a[0], a[1], a[2], a[3], ia, Ta, ka, x, y, z)
    lo_b, hi_b = extent(b[0], b[1], b[2], b[3], ib, Tb, kb, x, y, z)
    return hi_a < lo_b - SEPARATION_M or hi_b < lo_a - SEPARATION_M


@njit(cache=True)
def _apart(a, ia, Ta, ka, b, ib, Tb, kb, axes):
    """Separating-axis test of two exact shapes (see :func:`_apart_along`): along the axes
    ``axes[0]`` and ``axes[1]`` (zero-length ones are skipped), then the axes of either shape's
    frame."""
    for k in range(2):
        if _apart_along(a, ia, Ta, ka, b, ib, Tb, kb, axes[k, 0], axes[k, 1], axes[k, 2]):
            return True
    for k in range(3):
        if _apart_along(a, ia, Ta, ka, b, ib, Tb, kb, Ta[ka, 0, k], Ta[ka, 1, k], Ta[ka, 2, k]):
            return True
    for k in range(3):
        if _apart_along(a, ia, Ta, ka, b, ib, Tb, kb, Tb[kb, 0, k], Tb[kb, 1, k], Tb[kb, 2, k]):
            return True
    return False


@njit(cache=True)
def segment_distance(a0, a1, b0, b1):
    """Distance [m] between segments a0-a1 and b0-b1 (3,) each, and the nearest points (3,) on each."""
    ends = np.empty((2, 3, 3))
    for d in range(3):
        ends[0, 1, d], ends[0, 2, d], ends[1, 1, d], ends[1, 2, d] = a0[d], a1[d], b0[d], b1[d]
    nearest = np.empty((2, 3))
    gap = _segment_distance_into(ends, np.int64(0), np.int64(1), nearest)  # not literals: one compilation
    return gap, nearest[0].copy(), nearest[1].copy()


@njit(cache=True)
def _segment_distance_into(P, i, j, nearest):
    """Distance [m] between the segments P[i, 1]-P[i, 2] and P[j, 1]-P[j, 2] (P: (k, 3, 3) points),
    their nearest points written to nearest[0] and nearest[1] (no allocation).

    Closest points of two segments (Ericson, Real-Time Collision Detection, 5.1.9); degenerate
    segments (points) are handled by the clamping.
    """
    tiny = 1e-18
    d1x, d1y, d1z = P[i, 2, 0] - P[i, 1, 0], P[i, 2, 1] - P[i, 1, 1], P[i, 2, 2] - P[i, 1, 2]
    d2x, d2y, d2z = P[j, 2, 0] - P[j, 1, 0], P[j, 2, 1] - P[j, 1, 1], P[j, 2, 2] - P[j, 1, 2]
    rx, ry, rz = P[i, 1, 0] - P[j, 1, 0], P[i, 1, 1] - P[j, 1, 1], P[i, 1, 2] - P[j, 1, 2]
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    c = d1x * rx + d1y * ry + d1z * rz
    b = d1x * d2x + d1y * d2y + d1z * d2z
    s_on_a = min(max(-c / a, 0.0), 1.0) if a > tiny else 0.0  # nearest to the second segment's start
    if e > tiny:
        denom = a * e - b * b
        s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > tiny else 0.0
        t = (b * s + f) / e
        if t < 0.0:  # clamp t and recompute s for the clamped t
            s, t = s_on_a, 0.0
        elif t > 1.0:
            s, t = (min(max((b - c) / a, 0.0), 1.0) if a > tiny else 0.0), 1.0
    else:  # the second segment is a point
        s, t = s_on_a, 0.0
    nearest[0, 0], nearest[0, 1], nearest[0, 2] = P[i, 1, 0] + s * d1x, P[i, 1, 1] + s * d1y, P[i, 1, 2] + s * d1z
    nearest[1, 0], nearest[1, 1], nearest[1, 2] = P[j, 1, 0] + t * d2x, P[j, 1, 1] + t * d2y, P[j, 1, 2] + t * d2z
    gx, gy, gz = nearest[0, 0] - nearest[1, 0], nearest[0, 1] - nearest[1, 1], nearest[0, 2] - nearest[1, 2]
    return np.sqrt(gx * gx + gy * gy + gz * gz)


# ----- the per-configuration broad phase ---------------------------------------------------------


@njit(cache=True)
def _write_row(pairs, poses, n, c, kind, x, y, T, ia, ib):
    """Write candidate row n: (c, kind, x, y) with the poses T[ia], T[ib] (element by element: an
    array assignment would compile numba's shape checks and their error messages)."""
    pairs[n, 0] = c
    pairs[n, 1] = kind
    pairs[n, 2] = x
    pairs[n, 3] = y
    for r in range(4):
        for col in range(4):
            poses[n, 0, r, col] = T[ia, r, col]
            poses[n, 1, r, col] = T[ib, r, col]


@njit(cache=True)
def _grown(pairs, poses, n, need):
    """Buffers of at least ``need`` rows holding the first n rows of ``pairs`` and ``poses``."""
    size = max(2 * pairs.shape[0], need)
    grown_pairs = np.empty((size, 4), dtype=np.int64)
    grown_poses = np.empty((size, 2, 4, 4))
    for k in range(n):
        for d in range(4):
            grown_pairs[k, d] = pairs[k, d]
        for s in range(2):
            for r in range(4):
                for col in range(4):
                    grown_poses[k, s, r, col] = poses[k, s, r, col]
    return grown_pairs, grown_poses


@njit(cache=True)
def _config_candidates(c, T, centre, radius, capsule_a, capsule_b, moving_exact, T_obj_world, T_world_obj,
                       box_centre, box_half, static_exact, env_mask, a, b, sphere_reach, capsule_reach, exact,
                       first_only, pairs, poses, n, scratch):
    """Broad phase of one configuration c, shape poses T (r, 4, 4), its candidate rows written
    from row n on (the buffers hold every row it can write). ``scratch`` holds the world bound
    points (r, 3, 3): sphere centre, capsule ends. Returns the new count and whether an exact pair
    collides."""
    r = T.shape[0]
    for i in range(r):
        for d in range(3):
            scratch[i, 0, d] = T[i, d, 0] * centre[i, 0] + T[i, d, 1] * centre[i, 1] + T[i, d, 2] * centre[i, 2] + T[i, d, 3]
            scratch[i, 1, d] = (T[i, d, 0] * capsule_a[i, 0] + T[i, d, 1] * capsule_a[i, 1] + T[i, d, 2] * capsule_a[i, 2]
                                + T[i, d, 3])
            scratch[i, 2, d] = (T[i, d, 0] * capsule_b[i, 0] + T[i, d, 1] * capsule_b[i, 1] + T[i, d, 2] * capsule_b[i, 2]
                                + T[i, d, 3])
    start = n
    hit = False
    nearest = np.empty((2, 3))  # nearest points of two capsule axes
    axes = np.empty((2, 3))  # candidate separating axes
    # self pairs first: an exact pair may decide the configuration before any fcl work
    for k in range(a.shape[0]):
        i, j = a[k], b[k]
        d2 = 0.0
        for d in range(3):
            axes[0, d] = scratch[j, 0, d] - scratch[i, 0, d]  # centre to centre
            d2 += axes[0, d] * axes[0, d]
        if d2 > sphere_reach[k] * sphere_reach[k]:
            continue
        gap = _segment_distance_into(scratch, i, j, nearest)
        if gap > capsule_reach[k]:
            continue
        if exact[k]:
            if gap <= capsule_reach[k] - _EXACT_MARGIN_M:
                hit = True
                if first_only:
                    return start, True  # nothing else needs checking
                _write_row(pairs, poses, n, c, SELF_HIT, k, _NO_OBJECT, T, i, j)
                n += 1
            continue
        for d in range(3):
            axes[1, d] = nearest[1, d] - nearest[0, d]
        if _apart(moving_exact, i, T, i, moving_exact, j, T, j, axes):
            continue
        _write_row(pairs, poses, n, c, SELF, k, _NO_OBJECT, T, i, j)
        n += 1
    for i in range(r):
        px, py, pz = scratch[i, 0, 0], scratch[i, 0, 1], scratch[i, 0, 2]
        for e in range(box_centre.shape[0]):
            if not env_mask[i, e] or _box_distance(px, py, pz, T_obj_world, e, box_centre, box_half) > radius[i]:
                continue
            # candidate axes: towards the box centre, and towards the box point nearest the centre
            for d in range(3):
                x = T_obj_world[e, d, 0] * px + T_obj_world[e, d, 1] * py + T_obj_world[e, d, 2] * pz + T_obj_world[e, d, 3]
                nearest[0, d] = min(max(x, box_centre[e, d] - box_half[e, d]), box_centre[e, d] + box_half[e, d])
            for d in range(3):
                axes[0, d] = (T_world_obj[e, d, 0] * box_centre[e, 0] + T_world_obj[e, d, 1] * box_centre[e, 1]
                              + T_world_obj[e, d, 2] * box_centre[e, 2] + T_world_obj[e, d, 3] - scratch[i, 0, d])
                axes[1, d] = (T_world_obj[e, d, 0] * nearest[0, 0] + T_world_obj[e, d, 1] * nearest[0, 1]
                              + T_world_obj[e, d, 2] * nearest[0, 2] + T_world_obj[e, d, 3] - scratch[i, 0, d])
            if _apart(moving_exact, i, T, i, static_exact, e, T_world_obj, e, axes):
                continue
            _write_row(pairs, poses, n, c, ENV, i, e, T, i, i)
            n += 1
    return n, hit


@njit(cache=True)
def _candidates_kernel(Q, T_world_base, q_cols, joint_static, revolute, frame_parent, T_shapes, centre, radius,
                       capsule_a, capsule_b, kind, params, vertex_start, vertices, frame, T_frame_shape, T_obj_world,
                       T_world_obj, box_centre, box_half, s_kind, s_params, s_vertex_start, s_vertices, env_mask, a,
                       b, sphere_reach, capsule_reach, exact, first_only):
    """The broad phase of m configurations: robot configurations Q (m, n_dof), the shapes placed
    by forward kinematics, or (when Q has no rows) the shapes' world poses T_shapes (m, r, 4, 4).
    One kernel for both, so that numba compiles the tests once. Returns the candidate rows, their
    poses and the configurations decided (:class:`Candidates`)."""
    from_poses = Q.shape[0] == 0
    m = T_shapes.shape[0] if from_poses else Q.shape[0]
    r = centre.shape[0]
    per_config = a.shape[0] + r * box_centre.shape[0]  # the most rows one configuration writes
    frames = np.empty((q_cols.shape[0] + 1, 4, 4))
    T = np.empty((r, 4, 4))
    pairs = np.empty((m + per_config, 4), dtype=np.int64)
    poses = np.empty((m + per_config, 2, 4, 4))
    decided = np.zeros(m, dtype=np.bool_)
    scratch = np.empty((r, 3, 3))
    moving_exact = (kind, params, vertex_start, vertices)
    static_exact = (s_kind, s_params, s_vertex_start, s_vertices)
    n = np.int64(0)
    for c in range(m):
        if from_poses:
            T = T_shapes[c]
        else:
            frames_into(Q[c], T_world_base, q_cols, joint_static, revolute, frame_parent, frames)
            offsets_into(frames, frame, T_frame_shape, T)
        if n + per_config > pairs.shape[0]:
            pairs, poses = _grown(pairs, poses, n, n + per_config)
        n, hit = _config_candidates(
            c, T, centre, radius, capsule_a, capsule_b, moving_exact, T_obj_world, T_world_obj, box_centre,
            box_half, static_exact, env_mask, a, b, sphere_reach, capsule_reach, exact, first_only, pairs, poses,
            n, scratch)
        decided[c] = hit
    return pairs[:n], poses[:n], decided
