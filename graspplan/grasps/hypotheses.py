"""Approach hypotheses: where and how the hand comes at the object, before any contact is tested.

A hypothesis is an approach ray on the object (a surface point and the direction the palm moves in,
palm -> object), a roll angle of the hand about that direction, a standoff (how far the hand backs
off after its first touch before closing) and a pre-shape name. Rays come from two sources, as in
OpenRAVE's grasp database:

* ``"normal"``: surface points sampled uniformly by area, approached against their outward normal;
* ``"box"``: a regular grid on every face of the object's (slightly enlarged) bounding box, cast
  inward (for an object on a support, the box standing on the support, approached along the rays); the first hit on the mesh gives the point, and the approach runs against the outward
  normal there (OpenRAVE's ``computeBoxApproachRays``);
* ``"transfer"``: a grasp of a similar object carried over from the grasp database
  (:mod:`graspplan.db.transfer`).

An object resting on a support is touched there by the support, not by any finger: rays aimed at
points on the support plane are dropped (:func:`off_support`).

Everything is in the object frame. The only randomness, the surface samples (and the subsample
synthesis may take), comes from the Generator passed in.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import trimesh

from graspplan.errors import InputError
from graspplan.geometry.plane import SupportPlane
from graspplan.tolerances import TOL

SOURCES = ("normal", "box", "transfer")
# Rounds of drawing surface samples above a support before giving up on the rest of the count
# (each round draws the missing ones again; only faces straddling the support's patch lose any).
_MAX_SAMPLING_ROUNDS = 8
# An approach within this angle [deg] of the support's normal counts as from straight above (or
# below): its rolls are counted from the object's footprint rather than from the up direction.
_VERTICAL_DEG = 10.0
# Two in-plane axes closer than this [deg] to each other or to a quarter turn apart give the same rolls.
_SAME_AXIS_DEG = 1.0


@dataclass(frozen=True)
class ApproachRays:
    """Approach rays on an object, object frame.

    Attributes:
        p_obj: (n, 3) points on the object surface the approach aims at [m].
        approach_obj: (n, 3) unit approach directions, palm -> object (= -outward normal).
        source: (n,) index into :data:`SOURCES` saying where each ray came from.
    """

    p_obj: np.ndarray
    approach_obj: np.ndarray
    source: np.ndarray

    def __len__(self) -> int:
        return len(self.p_obj)


@dataclass(frozen=True)
class Hypotheses:
    """Grasp hypotheses (one row each), object frame.

    Attributes:
        p_obj: (n, 3) aimed-at surface point [m].
        approach_obj: (n, 3) unit approach direction (the TCP z axis of the grasp).
        roll: (n,) hand rotation about the approach direction [rad].
        standoff: (n,) back-off after first contact, before closing [m].
        preshape: (n,) index into ``preshape_names``.
        preshape_names: the pre-shape names used.
        source: (n,) index into :data:`SOURCES`.
    """

    p_obj: np.ndarray
    approach_obj: np.ndarray
    roll: np.ndarray
    standoff: np.ndarray
    preshape: np.ndarray
    preshape_names: tuple[str, ...]
    source: np.ndarray

    def __len__(self) -> int:
        return len(self.p_obj)

    def take(self, index: np.ndarray | slice) -> Hypotheses:
        """The hypotheses at ``index`` (same pre-shape names)."""
        return Hypotheses(
            p_obj=self.p_obj[index],
            approach_obj=self.approach_obj[index],
            roll=self.roll[index],
            standoff=self.standoff[index],
            preshape=self.preshape[index],
            preshape_names=self.preshape_names,
            source=self.source[index],
        )


def normal_rays(mesh: trimesh.Trimesh, count: int, rng: np.random.Generator,
                support: SupportPlane | None = None) -> ApproachRays:
    """``count`` area-weighted surface samples approached against their outward face normal.

    With a ``support`` (object frame) the samples are drawn from the surface more than
    ``TOL.surface_m`` above it, area-weighted there: the patch the support covers takes none of the
    ``count`` (a mug's base is a fifth of its surface). Fewer come back only when that surface is
    too small to draw them from in :data:`_MAX_SAMPLING_ROUNDS` rounds (none when there is none).
    """
    if count <= 0:
        return _empty_rays()
    if support is None:
        p_obj, faces = trimesh.sample.sample_surface(mesh, count, seed=rng)
        return ApproachRays(p_obj, -mesh.face_normals[faces], np.zeros(count, dtype=np.int64))
    above = support.height(mesh.triangles.reshape(-1, 3)).reshape(-1, 3).max(axis=1) > TOL.surface_m
    weight = np.where(above, mesh.area_faces, 0.0)
    points, face_index, missing = [], [], count
    for _ in range(_MAX_SAMPLING_ROUNDS):
        if missing == 0 or weight.sum() <= 0:
            break
        p_obj, faces = trimesh.sample.sample_surface(mesh, missing, face_weight=weight, seed=rng)
        keep = support.height(p_obj) > TOL.surface_m  # faces that straddle the support's patch
        points.append(p_obj[keep][:missing])
        face_index.append(faces[keep][:missing])
        missing -= len(points[-1])
    if not points:
        return _empty_rays()
    p_obj, faces = np.concatenate(points), np.concatenate(face_index)
    return ApproachRays(p_obj, -mesh.face_normals[faces], np.zeros(len(faces), dtype=np.int64))


def box_rays(mesh: trimesh.Trimesh, step: float, margin: float = 0.01,
             R_obj_box: np.ndarray | None = None, along_ray: bool = False) -> ApproachRays:
    """Rays from a grid of spacing ``step`` [m] on each face of the enlarged bounding box, the box
    aligned with the axes of ``R_obj_box`` (3, 3) (default: the object frame's).

    Rays that miss the mesh are dropped; each hit gives the first surface point along the ray and
    the approach direction: against the outward normal there, or with ``along_ray`` the ray's own
    direction (the box's inward face normal). Deterministic (no randomness).
    """
    if step <= 0:
        raise InputError(f"must be > 0 (got {step})", field="box_step")
    R = np.eye(3) if R_obj_box is None else np.asarray(R_obj_box, dtype=float)
    p_box = mesh.vertices @ R  # vertices in the box frame
    lo, hi = p_box.min(axis=0) - margin, p_box.max(axis=0) + margin
    origins, directions = [], []
    for axis, sign in itertools.product(range(3), (-1.0, 1.0)):
        u, v = [a for a in range(3) if a != axis]
        grid_u = _centred_grid(lo[u], hi[u], step)
        grid_v = _centred_grid(lo[v], hi[v], step)
        gu, gv = np.meshgrid(grid_u, grid_v, indexing="ij")
        origin = np.empty((gu.size, 3))
        origin[:, u], origin[:, v] = gu.ravel(), gv.ravel()
        origin[:, axis] = hi[axis] if sign > 0 else lo[axis]
        direction = np.zeros((gu.size, 3))
        direction[:, axis] = -sign
        origins.append(origin)
        directions.append(direction)
    origins, directions = np.concatenate(origins) @ R.T, np.concatenate(directions) @ R.T
    locations, ray_index, tri_index = mesh.ray.intersects_location(origins, directions, multiple_hits=False)
    if len(ray_index) == 0:
        return _empty_rays()
    # The intersector does not promise an order: sort by ray so the result is reproducible.
    order = np.argsort(ray_index, kind="stable")
    locations, tri_index = locations[order], tri_index[order]
    approach = directions[ray_index[order]] if along_ray else -mesh.face_normals[tri_index]
    return ApproachRays(locations, approach, np.ones(len(order), dtype=np.int64))


def sample_rays(
    mesh: trimesh.Trimesh, n_normal: int, box_step: float | None, rng: np.random.Generator,
    support: SupportPlane | None = None,
) -> ApproachRays:
    """Normal-sampled rays followed by bounding-box rays (none when ``box_step`` is None). With a
    ``support``, the box stands on it (its sides along the object's footprint,
    :meth:`SupportPlane.footprint_rotation`) and its rays
    approach along their own direction: a resting object is then approached straight down from
    above and level from its sides, the approaches that the support and walls around it leave free,
    whatever the slope of its surface where they aim."""
    parts = [normal_rays(mesh, n_normal, rng, support)]
    if box_step is not None:
        if support is None:
            parts.append(box_rays(mesh, box_step))
        else:
            parts.append(box_rays(mesh, box_step, R_obj_box=support.footprint_rotation(mesh.convex_hull.vertices),
                                  along_ray=True))
    return ApproachRays(
        np.concatenate([p.p_obj for p in parts]),
        np.concatenate([p.approach_obj for p in parts]),
        np.concatenate([p.source for p in parts]),
    )


def off_support(rays: ApproachRays, support: SupportPlane | None, tol: float = TOL.surface_m) -> ApproachRays:
    """The rays whose aimed point lies more than ``tol`` [m] above the support plane (all without one)."""
    if support is None:
        return rays
    keep = support.height(rays.p_obj) > tol
    return ApproachRays(rays.p_obj[keep], rays.approach_obj[keep], rays.source[keep])


def support_rolls(rays: ApproachRays, support: SupportPlane, R_obj_footprint: np.ndarray
                  ) -> tuple[ApproachRays, np.ndarray]:
    """The rays with the roll [rad] each is to be rolled from ((n,), for :func:`expand`): the roll
    that turns the hand's x axis (:func:`frames_from_approach`) onto the support's up direction,
    seen along the approach; for an approach within :data:`_VERTICAL_DEG` of the support's normal,
    onto the support's side (:meth:`SupportPlane.rotation`'s x axis) and, as a second copy of the
    ray, onto the footprint's x axis (``R_obj_footprint`` (3, 3), object frame) when that is
    another direction.

    Rolls counted from these keep a hand square with the support and with what stands on it
    (walls, boards, neighbours): approached level, the fingers close level or straight up and down;
    from above, the hand fits between the walls of a bin and closes across a box's faces, whatever
    the object's own frame (a resting object's is tilted) and however it is turned on the floor.
    """
    z = rays.approach_obj / np.linalg.norm(rays.approach_obj, axis=1, keepdims=True)
    up = support.normal
    vertical = np.abs(z @ up) > np.cos(np.radians(_VERTICAL_DEG))
    side, along = support.rotation()[:, 0], np.asarray(R_obj_footprint, float)[:, 0]
    # the footprint gives other rolls unless its axis is the side's, up to a quarter turn
    square = min(abs(side @ along), abs(np.cross(side, along) @ up)) < np.sin(np.radians(_SAME_AXIS_DEG))
    extra = np.flatnonzero(vertical) if not square else np.zeros(0, dtype=np.int64)
    index = np.concatenate([np.arange(len(z)), extra])
    ref = np.where(vertical[:, None], side[None], up[None])
    ref = np.concatenate([ref, np.repeat(along[None], len(extra), axis=0)])
    z = z[index]
    ref = ref - np.sum(ref * z, axis=1, keepdims=True) * z
    x0 = frames_from_approach(z, np.zeros(len(z)))[:, :, 0]
    roll = np.arctan2(np.sum(np.cross(x0, ref) * z, axis=1), np.sum(x0 * ref, axis=1))
    return ApproachRays(rays.p_obj[index], rays.approach_obj[index], rays.source[index]), roll


def expand(
    rays: ApproachRays,
    n_rolls: int,
    standoffs: tuple[float, ...] | list[float],
    preshape_names: tuple[str, ...] | list[str],
    roll_offset: np.ndarray | None = None,
) -> Hypotheses:
    """Every ray x ``n_rolls`` roll angles x standoff x pre-shape, ray-major order.

    Rolls are evenly spaced over a full turn from 0 (as OpenRAVE's grasp database does), or from
    each ray's ``roll_offset`` (n_rays,) [rad] (:func:`support_rolls`): with the fixed
    unrolled frame of :func:`frames_from_approach`, an axis-aligned approach then has rolls
    aligned with the object's axes, which is what box-like objects need.
    """
    if n_rolls < 1:
        raise InputError(f"must be >= 1 (got {n_rolls})", field="n_rolls")
    if not standoffs or not preshape_names:
        raise InputError("need at least one standoff and one pre-shape", field="standoffs/preshapes")
    n_rays = len(rays)
    offset = np.zeros(n_rays) if roll_offset is None else np.asarray(roll_offset, float).reshape(n_rays)
    roll = np.mod(offset[:, None] + np.arange(n_rolls)[None] * (2 * np.pi / n_rolls), 2 * np.pi)
    shape = (n_rays, n_rolls, len(standoffs), len(preshape_names))

    ray_index = np.broadcast_to(np.arange(n_rays)[:, None, None, None], shape).ravel()
    return Hypotheses(
        p_obj=rays.p_obj[ray_index],
        approach_obj=rays.approach_obj[ray_index],
        roll=np.broadcast_to(roll[:, :, None, None], shape).ravel().copy(),
        standoff=np.broadcast_to(np.asarray(standoffs, float)[None, None, :, None], shape).ravel().copy(),
        preshape=np.broadcast_to(np.arange(len(preshape_names))[None, None, None, :], shape).ravel().copy(),
        preshape_names=tuple(preshape_names),
        source=rays.source[ray_index],
    )


def frames_from_approach(approach: np.ndarray, roll: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) whose z axis is ``approach`` (n, 3), rolled by ``roll`` (n,) [rad].

    The unrolled x axis is the unit vector perpendicular to z closest to the coordinate axis z is
    least aligned with, a fixed choice so that a roll angle means the same for every grasp.
    """
    z = approach / np.linalg.norm(approach, axis=1, keepdims=True)
    helper = np.eye(3)[np.argmin(np.abs(z), axis=1)]
    x0 = helper - np.sum(helper * z, axis=1, keepdims=True) * z
    x0 /= np.linalg.norm(x0, axis=1, keepdims=True)
    y0 = np.cross(z, x0)
    c, s = np.cos(roll)[:, None], np.sin(roll)[:, None]
    x = c * x0 + s * y0
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=2)


def _centred_grid(lo: float, hi: float, step: float) -> np.ndarray:
    count = max(1, int(np.floor((hi - lo) / step)) + 1)
    return (lo + hi) / 2 + (np.arange(count) - (count - 1) / 2) * step


def _empty_rays() -> ApproachRays:
    return ApproachRays(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, dtype=np.int64))
