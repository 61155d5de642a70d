"""The shape descriptor the grasp database is searched by: D2 shape distribution plus principal extents.

Why this descriptor. The Columbia Grasp Database matched shapes by 3D Zernike moments, which need a
voxelisation of every mesh and a few hundred moments, expensive to compute for a query and
sensitive to the voxel grid. What grasp transfer needs is cheaper: objects of the same overall
build (long and thin, flat, round, boxy; with or without a handle) and of a similar size, because a
hand's grasps depend on both. So the descriptor has three parts:

- the **D2 shape distribution** (Osada, Funkhouser, Chazelle and Dobkin, "Shape distributions",
  ACM TOG 21(4), 2002): the histogram of distances between random pairs of surface points,
  distances divided by their mean. It is invariant to rotation and translation by construction
  (it only uses distances), invariant to scale by the normalisation, robust to the triangulation
  (it samples the surface by area) and costs one sample of the surface;
- the **aspect ratios** of the principal extents (the sides of the solid box with the object's
  volume and principal moments of inertia, largest first), ``log(e2 / e1)`` and ``log(e3 / e1)``:
  pose and scale invariant, they separate shapes D2 confuses (a thin plate and a bar with similar
  distance histograms);
- the **size**, ``log(e1)`` with e1 the largest principal extent [m]: the only part that changes
  with scale.

Behaviour under scale (documented, and tested): scaling a mesh by ``s`` leaves the D2 histogram and
the aspect ratios unchanged and shifts the size by ``log(s)``, so the distance between a mesh and its
scaled copy is exactly ``SIZE_WEIGHT * |log(s)|``; under any rigid motion the descriptor is
unchanged (to float rounding: the surface samples are drawn from a fixed seed and follow the mesh).

The distance between two descriptors is the total-variation distance of the D2 histograms (in
[0, 1]) plus ``ASPECT_WEIGHT`` times the L1 distance of the log aspect ratios plus ``SIZE_WEIGHT``
times the absolute log size ratio. A database of N objects is searched by one vectorised pass over
an (N, DESCRIPTOR_LENGTH) array, microseconds per object.

The principal frame (:class:`PrincipalFrame`) is also what aligns a stored grasp with a query
object: its origin is the centre of mass, its axes the principal axes of inertia ordered by extent
(largest first), each of the first two pointing to the side where the surface's third moment
(skewness) along it is positive, the third completing a right-handed frame. For a shape symmetric
about an axis the skewness is zero and that axis's sign is whatever the eigen-solver gave: the two
choices are then equivalent for grasping.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.spatial.distance import pdist

DESCRIPTOR_VERSION = 1
D2_BINS = 32
D2_MAX = 3.0  # histogram range: [0, D2_MAX) times the mean pair distance (the last bin takes the rest)
SAMPLES = 1024  # surface samples; 523,776 pair distances
SAMPLE_SEED = 0  # fixed: the descriptor is a property of the mesh, not of a run
ASPECT_WEIGHT = 1.0
SIZE_WEIGHT = 0.5
DESCRIPTOR_LENGTH = D2_BINS + 3
# A third moment smaller than this fraction of the extent cubed counts as symmetric (sign kept).
_SKEW_TOL = 1e-6


@dataclass(frozen=True)
class PrincipalFrame:
    """An object's principal frame and extents.

    Attributes:
        T_obj_principal: (4, 4) the frame in the object frame: origin at the centre of mass [m],
            columns the principal axes, largest extent first (right-handed).
        extents: (3,) [m] the object's extents along those axes, descending: the sides of the solid
            box with its volume and principal moments of inertia (see :func:`principal_frame`).
    """

    T_obj_principal: np.ndarray
    extents: np.ndarray


@dataclass(frozen=True)
class ShapeDescriptor:
    """A mesh's shape descriptor (see the module docstring).

    Attributes:
        d2: (D2_BINS,) D2 histogram of pair distances over their mean, summing to 1.
        frame: the principal frame and extents.
    """

    d2: np.ndarray
    frame: PrincipalFrame

    @property
    def extents(self) -> np.ndarray:
        """(3,) principal extents [m], descending."""
        return self.frame.extents

    def vector(self) -> np.ndarray:
        """(DESCRIPTOR_LENGTH,) float64: the D2 histogram, the two log aspect ratios, the log size
        (log of the largest extent in metres): what the database stores and searches."""
        e = self.frame.extents
        return np.concatenate([self.d2, [np.log(e[1] / e[0]), np.log(e[2] / e[0]), np.log(e[0])]])


def principal_frame(mesh: trimesh.Trimesh, points: np.ndarray | None = None) -> PrincipalFrame:
    """The principal frame of a watertight mesh (object frame [m]).

    The extents are those of the solid box with the mesh's volume and principal moments of inertia
    (sides ``sqrt(6 (I_j + I_k - I_i) / V)``): exactly pose invariant (eigenvalues are), linear in
    scale, the true sides for a box, and insensitive to how a round shape is faceted, which the spans
    of the vertices along axes chosen within a symmetric shape's degenerate eigenspace are not.

    Args:
        mesh: the object.
        points: (m, 3) surface samples used for the sign of the axes (default: drawn here).
    """
    if points is None:
        points = surface_samples(mesh)
    com = np.asarray(mesh.center_mass, dtype=float)
    moments, vectors = np.linalg.eigh(np.asarray(mesh.moment_inertia, dtype=float))
    squares = 6.0 * (moments.sum() - 2.0 * moments) / float(mesh.volume)
    extents = np.sqrt(np.maximum(squares, 0.0))
    order = np.argsort(-extents, kind="stable")
    axes, extents = vectors[:, order], extents[order]
    rel = (points - com) @ axes
    for i in range(2):
        skew = float(np.mean(rel[:, i] ** 3))
        if skew < -_SKEW_TOL * extents[0] ** 3:
            axes[:, i] = -axes[:, i]
    axes[:, 2] = np.cross(axes[:, 0], axes[:, 1])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = axes, com
    return PrincipalFrame(T, extents)


def surface_samples(mesh: trimesh.Trimesh, count: int = SAMPLES) -> np.ndarray:
    """(count, 3) area-weighted surface samples from the fixed seed: the same mesh always gives the
    same points, and a moved or scaled copy (same triangles) the moved or scaled points."""
    points, _ = trimesh.sample.sample_surface(mesh, count, seed=np.random.default_rng(SAMPLE_SEED))
    return np.asarray(points, dtype=float)


def d2_histogram(points: np.ndarray) -> np.ndarray:
    """(D2_BINS,) histogram of all pair distances of ``points`` (m, 3) divided by their mean; sums to 1."""
    distances = pdist(points)
    ratio = np.minimum(distances / distances.mean(), np.nextafter(D2_MAX, 0.0))
    counts = np.bincount((ratio * (D2_BINS / D2_MAX)).astype(np.int64), minlength=D2_BINS)
    return counts / counts.sum()


def shape_descriptor(mesh: trimesh.Trimesh) -> ShapeDescriptor:
    """The descriptor of a watertight mesh (object frame [m]); deterministic."""
    points = surface_samples(mesh)
    return ShapeDescriptor(d2_histogram(points), principal_frame(mesh, points))


def descriptor_distance(query: np.ndarray, stored: np.ndarray) -> np.ndarray:
    """Distances (n,) from a descriptor vector (DESCRIPTOR_LENGTH,) to stored ones (n, DESCRIPTOR_LENGTH)."""
    stored = np.atleast_2d(stored)
    shape = 0.5 * np.abs(stored[:, :D2_BINS] - query[:D2_BINS]).sum(axis=1)
    aspect = np.abs(stored[:, D2_BINS : D2_BINS + 2] - query[D2_BINS : D2_BINS + 2]).sum(axis=1)
    size = np.abs(stored[:, D2_BINS + 2] - query[D2_BINS + 2])
    return shape + ASPECT_WEIGHT * aspect + SIZE_WEIGHT * size
