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


def normal_rays(mesh: trimesh.Trimesh, count: int, rng: np.random.Generator) -> ApproachRays:
    """``count`` area-weighted surface samples approached against their outward face normal."""
    if count <= 0:
        return _empty_rays()
    p_obj, faces = trimesh.sample.sample_surface(mesh, count, seed=rng)
    return ApproachRays(p_obj, -mesh.face_normals[faces], np.zeros(count, dtype=np.int64))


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
    ``support``, the box stands on it (its axes those of :meth:`SupportPlane.rotation`) and its rays
    approach along their own direction: a resting object is then approached straight down from
    above and level from its sides, the approaches that the support and walls around it leave free,
    whatever the slope of its surface where they aim."""
    parts = [normal_rays(mesh, n_normal, rng)]
    if box_step is not None:
        if support is None:
            parts.append(box_rays(mesh, box_step))
        else:
            parts.append(box_rays(mesh, box_step, R_obj_box=support.rotation(), along_ray=True))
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


def expand(
    rays: ApproachRays,
    n_rolls: int,
    standoffs: tuple[float, ...] | list[float],
    preshape_names: tuple[str, ...] | list[str],
) -> Hypotheses:
    """Every ray x ``n_rolls`` roll angles x standoff x pre-shape, ray-major order.

    Rolls are evenly spaced over a full turn from 0 (as OpenRAVE's grasp database does): with the
    fixed unrolled frame of :func:`frames_from_approach`, an axis-aligned approach then has rolls
    aligned with the object's axes, which is what box-like objects need.
    """
    if n_rolls < 1:
        raise InputError(f"must be >= 1 (got {n_rolls})", field="n_rolls")
    if not standoffs or not preshape_names:
        raise InputError("need at least one standoff and one pre-shape", field="standoffs/preshapes")
    n_rays = len(rays)
    roll = np.broadcast_to(np.arange(n_rolls) * (2 * np.pi / n_rolls), (n_rays, n_rolls))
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
