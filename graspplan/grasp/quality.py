"""Grasp quality: Ferrari-Canny epsilon (L1 and L-infinity), wrench-space volume, singular values.

All measures are unit-free (moments divided by the torque scale) and 0 for a grasp that is not in
force closure. Hulls come from qhull through :class:`scipy.spatial.ConvexHull`; a flat (degenerate)
wrench set, where qhull cannot build a full-dimensional hull, means "not in force closure".
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from graspplan.grasp.grasp_matrix import numerical_rank
from graspplan.tolerances import TOL

log = logging.getLogger(__name__)


def wrench_hull(points: np.ndarray) -> ConvexHull | None:
    """Convex hull of ``points`` (shape (N, d)), or None when it is not full-dimensional.

    qhull first runs without pre-merging facets (option ``Q0``), which is two to three times faster
    on cone-edge wrenches and exact when it succeeds; qhull reports any precision problem as an
    error, and then it runs again with its default merging options.
    """
    points = np.asarray(points, dtype=np.float64)
    if points.shape[0] <= points.shape[1]:
        return None
    try:
        return ConvexHull(points, qhull_options="Q0")
    except QhullError:
        pass
    try:
        return ConvexHull(points)
    except QhullError as exc:
        log.debug("wrench set is degenerate: %s", str(exc).splitlines()[0])
        return None


def epsilon_of_hull(hull: ConvexHull | None) -> float:
    """Distance from the origin to the nearest facet of ``hull``; 0 unless the origin is strictly inside."""
    if hull is None:
        return 0.0
    # facet equations are (unit outward normal, offset): inside means normal . x + offset <= 0
    nearest = -float(np.max(hull.equations[:, -1]))
    return nearest if nearest > TOL.closure else 0.0


def epsilon_l1(wrenches: np.ndarray) -> float:
    """Ferrari-Canny epsilon over the L1 grasp wrench space (total normal force at most 1).

    Args:
        wrenches: primitive wrenches, shape (N, d).

    Returns:
        radius of the largest origin-centred ball inside ``conv(wrenches)``, unit-free; 0 when the
        origin is not strictly inside or the hull is degenerate.
    """
    return epsilon_of_hull(wrench_hull(wrenches))


def volume_l1(wrenches: np.ndarray) -> float:
    """Volume of the L1 grasp wrench space (``conv(wrenches)``), 0 if degenerate or not in force closure."""
    hull = wrench_hull(wrenches)
    return float(hull.volume) if epsilon_of_hull(hull) > 0.0 else 0.0


def _vertices(points: np.ndarray) -> np.ndarray:
    """The rows of ``points`` that are vertices of their convex hull, in any affine dimension."""
    centre = points.mean(axis=0)
    u, s, _ = np.linalg.svd(points - centre, full_matrices=False)
    rank = numerical_rank(s) if s[0] > TOL.zero else 0
    if rank == 0:
        return points[:1]
    coordinates = u[:, :rank] * s[:rank]  # coordinates in the affine span
    if rank == 1:
        return points[[np.argmin(coordinates[:, 0]), np.argmax(coordinates[:, 0])]]
    hull = wrench_hull(coordinates)
    return points if hull is None else points[hull.vertices]


def linf_vertices(groups: Sequence[np.ndarray]) -> np.ndarray:
    """Vertex candidates of the L-infinity grasp wrench space.

    The space is the Minkowski sum over contacts of ``conv({0} U primitives_i)`` (each normal force at
    most 1). It is built one contact at a time, keeping only hull vertices after each sum.

    Args:
        groups: primitive wrenches per contact, each shape (k_i, d).

    Returns:
        shape (M, d), points whose convex hull is the L-infinity wrench space.
    """
    dim = groups[0].shape[1]
    points = np.zeros((1, dim))
    for group in groups:
        summand = np.vstack([np.zeros((1, dim)), group])
        points = _vertices((points[:, None, :] + summand[None, :, :]).reshape(-1, dim))
    return points


def epsilon_linf(groups: Sequence[np.ndarray]) -> float:
    """Ferrari-Canny epsilon over the L-infinity grasp wrench space (each normal force at most 1).

    Exact, but the cost grows steeply with the contact count, because the Minkowski sum has very many
    facets in 6D: milliseconds in 2D, seconds for 3 hard fingers with 8 cone edges in 3D, about a
    minute for 4 (measured on the 2-core development machine). It is meant for analysis on request,
    not for scoring in a loop; use :func:`epsilon_l1` there.

    Args:
        groups: primitive wrenches per contact, each shape (k_i, d).
    """
    return epsilon_of_hull(wrench_hull(linf_vertices(groups)))


def singular_value_measures(G: np.ndarray) -> tuple[float, float]:
    """Smallest singular value of ``G`` and isotropy (smallest / largest), both unit-free.

    Args:
        G: grasp matrix, shape (d, m).

    Returns:
        ``(sigma_min, sigma_min / sigma_max)``; sigma_min is the d-th singular value, 0 if m < d.
    """
    singular_values = np.linalg.svd(G, compute_uv=False)
    if G.shape[1] < G.shape[0] or singular_values[0] <= TOL.zero:
        return 0.0, 0.0
    smallest = float(singular_values[G.shape[0] - 1])
    return smallest, smallest / float(singular_values[0])
