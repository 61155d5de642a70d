"""Piecewise-linear joint-space paths: the form in which the planner hands over its collision-checked path."""

from __future__ import annotations

import numpy as np

from graspplan.tolerances import TOL


def merge_duplicates(waypoints: np.ndarray) -> np.ndarray:
    """Drop waypoints within ``TOL.joint_equal`` of the previous kept one; keep the last exactly.

    Args:
        waypoints: shape (N, n), validated.

    Returns:
        shape (M, n), 1 <= M <= N, no two consecutive rows closer than ``TOL.joint_equal``.
    """
    kept = [waypoints[0]]
    for point in waypoints[1:]:
        if np.linalg.norm(point - kept[-1]) > TOL.joint_equal:
            kept.append(point)
    # A goal merged into its predecessor replaces it, so the path still ends exactly at the goal.
    if len(kept) > 1:
        kept[-1] = waypoints[-1]
    return np.array(kept)


def polyline_distance(q: np.ndarray, waypoints: np.ndarray) -> np.ndarray:
    """Euclidean joint-space distance of each configuration from the piecewise-linear path.

    Args:
        q: configurations, shape (k, n).
        waypoints: the path's vertices, shape (N, n), N >= 1.

    Returns:
        shape (k,), distance to the nearest point of any segment (or of the single waypoint).
    """
    if len(waypoints) == 1:
        return np.linalg.norm(q - waypoints[0], axis=1)
    starts, deltas = waypoints[:-1], np.diff(waypoints, axis=0)
    lengths_sq = np.maximum(np.einsum("ij,ij->i", deltas, deltas), TOL.zero)
    relative = q[:, None, :] - starts[None, :, :]  # (k, N-1, n)
    fraction = np.clip(np.einsum("kij,ij->ki", relative, deltas) / lengths_sq, 0.0, 1.0)
    offsets = relative - fraction[:, :, None] * deltas[None, :, :]
    return np.sqrt(np.min(np.einsum("kij,kij->ki", offsets, offsets), axis=1))
