"""A geometric path that follows the straight segments between waypoints, rounding each corner.

The planner collision-checks its path as straight joint-space segments, so the timed motion must
not swing out the way a global spline through the waypoints does. This path keeps every segment
straight and replaces only a short stretch of length ``l`` on either side of each interior waypoint
by a parabolic blend (a quadratic Bezier curve with the waypoint as control point). The blend is
tangent to both segments, so the path is C1 and toppra need not stop at the waypoint, and its
distance from the two segments is at most ``l * sin(theta) / 4`` for a turn by ``theta``; ``l`` is
chosen so that this bound stays within the requested deviation. A blend lies in the triangle of
its control points, so the path never leaves the convex hull of the waypoints: joint position
limits that the waypoints respect hold on the whole path.

The path parameter ``s`` (unit: that of the joints, rad/m mixed) is arc length on the straight
pieces; on a blend ``dq/ds`` turns linearly from one segment direction to the next.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import PPoly

from graspplan.errors import InputError
from graspplan.timing.polyline import merge_duplicates
from graspplan.timing.toppra_import import AbstractGeometricPath

_BOUNDARY_OFFSET = 1e-7
"""Gridpoints sit this fraction of a piece's length inside it, on both sides of every boundary
between pieces, so toppra sees each piece's own second derivative (it jumps at the boundary).
Larger offsets leave more of the interval across the boundary unconstrained; smaller ones magnify
toppra's deliberate shrinking of each next squared velocity (by up to 1e-8) into path acceleration
errors of 1e-8 / (2 * interval). 1e-7 needed no corrective slow-down on 600 random paths."""

_MIN_STRAIGHT = 1e-9
"""A straight piece shorter than this fraction of its segment (left over by rounding when the blends
at both ends take half the segment each) is dropped; the path jumps by at most that much."""
_MIN_GRID_STEP = 1e-12
"""Smallest gridpoint spacing as a fraction of the path length."""


class BlendedPath(AbstractGeometricPath):
    """Straight segments through waypoints with a parabolic blend at each interior corner.

    Args:
        waypoints: shape (N, n), finite; consecutive duplicates are merged, at least two distinct
            points must remain.
        max_deviation: largest allowed distance (joint-space Euclidean, rad/m) of the path from the
            straight segments, > 0.

    A blend takes at most half of each adjacent segment, so the blends at both ends of a segment
    may meet in its middle but never overlap.
    """

    def __init__(self, waypoints: np.ndarray, max_deviation: float):
        points = merge_duplicates(np.asarray(waypoints, dtype=np.float64))
        if len(points) < 2:
            raise InputError("all waypoints coincide; a blended path needs two distinct points",
                             source="BlendedPath", field="waypoints")
        deltas = np.diff(points, axis=0)
        lengths = np.linalg.norm(deltas, axis=1)
        directions = deltas / lengths[:, None]
        incoming, outgoing = directions[:-1], directions[1:]
        cos_turn = np.einsum("ij,ij->i", incoming, outgoing)
        sin_turn = np.linalg.norm(outgoing - cos_turn[:, None] * incoming, axis=1)
        half = 0.5 * np.minimum(lengths[:-1], lengths[1:])
        with np.errstate(divide="ignore"):
            # Corners with sin_turn == 0 (straight on, or reversing) keep to the line whatever the
            # blend, so they take the largest.
            blend = np.minimum(half, np.where(sin_turn > 0.0, 4.0 * max_deviation / sin_turn, np.inf))
        self._waypoints = points
        self._deviation_bound = float(np.max(blend * sin_turn / 4.0, initial=0.0))
        self._polynomial, self._is_blend = _pieces(points, directions, lengths, blend)
        self._derivatives = (self._polynomial, self._polynomial.derivative(1), self._polynomial.derivative(2))

    @property
    def dof(self) -> int:
        """Number of joints n."""
        return int(self._waypoints.shape[1])

    @property
    def path_interval(self) -> np.ndarray:
        """[0, path length], shape (2,)."""
        return np.array([self._polynomial.x[0], self._polynomial.x[-1]])

    @property
    def waypoints(self) -> np.ndarray:
        """The merged waypoints, shape (M, n)."""
        return self._waypoints

    @property
    def deviation_bound(self) -> float:
        """Largest distance of the path from the straight segments (analytic, <= max_deviation)."""
        return self._deviation_bound

    @property
    def breakpoints(self) -> np.ndarray:
        """Path parameters where one piece (straight or blend) ends and the next starts, shape (P+1,)."""
        return self._polynomial.x

    def __call__(self, path_positions, order: int = 0) -> np.ndarray:
        """Path position (order 0), tangent (1) or curvature vector (2) at ``s``: shape (m, n) or (n,)."""
        return self._derivatives[order](path_positions)

    def gridpoints(self, intervals: int, min_blend_intervals: int = 2) -> np.ndarray:
        """A toppra discretisation of about ``intervals`` equal steps that respects the pieces.

        Every piece gets at least one step (blends ``min_blend_intervals``), and each boundary
        between pieces is replaced by two points just inside the pieces on either side of it.
        """
        x = self.breakpoints
        step = (x[-1] - x[0]) / intervals
        points = [np.array([x[0]])]
        for i, (start, end) in enumerate(zip(x[:-1], x[1:])):
            length = end - start
            minimum = min_blend_intervals if self._is_blend[i] else 1
            count = max(minimum, int(np.ceil(length / step)))
            inner = start + length * np.arange(1, count) / count
            offset = _BOUNDARY_OFFSET * length
            first = [start + offset] if i > 0 else []
            last = [end - offset] if i < len(x) - 2 else []
            points.append(np.concatenate([first, inner, last]))
        grid = np.concatenate(points)
        # On tiny pieces rounding can make neighbours coincide; toppra needs a strictly increasing
        # grid that ends exactly at the path's end (a dropped end point moves its neighbour there).
        grid = grid[np.diff(grid, prepend=-np.inf) > _MIN_GRID_STEP * x[-1]]
        grid[-1] = x[-1]
        return grid


def _pieces(points: np.ndarray, directions: np.ndarray, lengths: np.ndarray,
            blend: np.ndarray) -> tuple[PPoly, np.ndarray]:
    """Alternate straight and blend pieces as one vector-valued quadratic PPoly in s.

    Pieces are straight, blend, straight, ..., blend, straight, except that a straight piece that
    two meeting blends leave at zero length (up to ``_MIN_STRAIGHT``) is omitted. Returns the PPoly
    and, per piece, whether it is a blend (shape (P,), bool).
    """
    n = points.shape[1]
    lead_in = np.concatenate([[0.0], blend])   # blend length taken at the start of segment i
    lead_out = np.concatenate([blend, [0.0]])  # ... and at its end
    coefficients, widths, is_blend = [], [], []
    for i in range(len(lengths)):
        straight = lengths[i] - lead_in[i] - lead_out[i]
        if straight > _MIN_STRAIGHT * lengths[i]:
            coefficients.append([np.zeros(n), directions[i], points[i] + lead_in[i] * directions[i]])
            widths.append(straight)
            is_blend.append(False)
        if i < len(blend):
            d_in, d_out = directions[i], directions[i + 1]
            # q(σ) = A + d_in σ + (d_out - d_in) σ² / (4 l), σ in [0, 2l]: tangent d_in -> d_out.
            coefficients.append([(d_out - d_in) / (4.0 * blend[i]), d_in, points[i + 1] - blend[i] * d_in])
            widths.append(2.0 * blend[i])
            is_blend.append(True)
    breakpoints = np.concatenate([[0.0], np.cumsum(widths)])
    return PPoly(np.array(coefficients).transpose(1, 0, 2), breakpoints), np.array(is_blend)
