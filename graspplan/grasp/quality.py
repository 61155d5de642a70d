"""Grasp quality: Ferrari-Canny epsilon over the L1 wrench space, its volume, singular values of G.

The L-infinity epsilon is in :mod:`graspplan.grasp.linf_wrench_space`.

All measures are unit-free (moments divided by the torque scale) and 0 for a grasp that is not in
force closure. Hulls come from qhull through :class:`scipy.spatial.ConvexHull`; a flat (degenerate)
wrench set, where qhull cannot build a full-dimensional hull, means "not in force closure".
"""

from __future__ import annotations

import logging

import numpy as np
from scipy.spatial import ConvexHull, QhullError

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
