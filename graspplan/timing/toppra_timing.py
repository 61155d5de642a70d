"""Time-optimal timing of a waypoint path under joint velocity and acceleration limits (toppra).

The path is the :class:`~graspplan.timing.blended_path.BlendedPath` through the waypoints: the
straight segments the planner collision-checked, with corners rounded within ``max_deviation``.
toppra's reachability analysis (TOPP-RA) finds the fastest rest-to-rest path velocity profile
``sd(s)`` on a grid of path positions, with the acceleration constraint in toppra's
"interpolation" discretisation: it holds at both ends of every grid interval. Between gridpoints
the path acceleration is constant (toppra's ``ParametrizeConstAccel`` model), which on this
piecewise-quadratic path keeps joint accelerations linear within each interval and so within the
limits. Joint velocities are bounded at each gridpoint with the largest tangent of the grid
intervals on either side, which (the squared path velocity being linear in s on an interval, the
tangent linear on a blend) keeps them within the limits between gridpoints too; toppra's plain
JointVelocityConstraint checks gridpoints only, and through a reversing blend, whose tangent
vanishes at one gridpoint, lets speeds beyond the limit through between them. Finally the
duration is rounded up to whole control periods; the result is sampled at the control rate,
checked, and, should rounding still leave an excess, uniformly slowed down by it.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from graspplan.errors import InputError, SolverError
from graspplan.timing.blended_path import BlendedPath
from graspplan.timing.polyline import merge_duplicates
from graspplan.timing.limits import limit_ratios
from graspplan.timing.sampling import periods_to_cover, time_grid
from graspplan.timing.toppra_import import (JVEL_MAXSD, TOPPRA, JointAccelerationConstraint,
                                             JointVelocityConstraint)
from graspplan.timing.trajectory import Segment, Trajectory
from graspplan.timing.validation import check_joint_path, check_limit_vector, check_positive
from graspplan.tolerances import TOL

logger = logging.getLogger(__name__)

_MAX_SLOWDOWNS = 8
"""Uniform slow-downs tried before giving up; one is nearly always enough."""


@dataclass(frozen=True)
class PathVelocityProfile:
    """A path velocity profile with constant path acceleration between gridpoints.

    Attributes:
        s: gridpoints (path positions), shape (N+1,), strictly increasing.
        sd: path velocity ds/dt at each gridpoint, shape (N+1,), >= 0.
        t: time at each gridpoint in s, shape (N+1,), t[0] == 0.
        sdd: constant path acceleration on each grid interval, shape (N,).
    """

    s: np.ndarray
    sd: np.ndarray
    t: np.ndarray
    sdd: np.ndarray

    @classmethod
    def from_velocities(cls, s: np.ndarray, sd: np.ndarray) -> PathVelocityProfile:
        """Integrate gridpoint velocities: each interval is crossed at constant acceleration."""
        ds = np.diff(s)
        mean_speed = 0.5 * (sd[:-1] + sd[1:])
        if np.any(mean_speed <= 0.0):
            raise SolverError(f"toppra stalled: path velocity is zero on interval {np.argmin(mean_speed)}")
        t = np.concatenate([[0.0], np.cumsum(ds / mean_speed)])
        sdd = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * ds)
        return cls(s=s, sd=sd, t=t, sdd=sdd)

    @property
    def duration(self) -> float:
        """Time to traverse the whole path in s."""
        return float(self.t[-1])

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Path position, velocity and acceleration at ``times`` (shape (m,), within [0, duration])."""
        index = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, len(self.sdd) - 1)
        dt = times - self.t[index]
        sdd = self.sdd[index]
        sd = np.maximum(self.sd[index] + sdd * dt, 0.0)
        s = np.clip(self.s[index] + self.sd[index] * dt + 0.5 * sdd * dt**2, self.s[index], self.s[index + 1])
        return s, sd, sdd


def time_optimal(waypoints: ArrayLike, velocity_limits: ArrayLike, acceleration_limits: ArrayLike, *,
                 control_rate_hz: float = 1000.0, max_deviation: float = 0.01, grid_intervals: int = 100,
                 label: str = "motion") -> Trajectory:
    """Fastest rest-to-rest motion along the waypoints within joint velocity and acceleration limits.

    Args:
        waypoints: configurations in rad/m, shape (N, n), N >= 1; consecutive duplicates (within
            ``TOL.joint_equal``) are merged, and a single distinct point gives a one-sample
            trajectory at rest.
        velocity_limits: symmetric joint velocity limits in rad/s or m/s, shape (n,), > 0.
        acceleration_limits: symmetric joint acceleration limits in rad/s^2 or m/s^2, shape (n,), > 0.
        control_rate_hz: sampling rate of the result in Hz; the duration is rounded up to whole
            periods.
        max_deviation: how far (joint-space Euclidean, rad/m) the rounded corners may stray from the
            straight segments, > 0. The result's ``max_deviation`` holds the bound actually used;
            re-check collisions on the samples if the segments' clearance is smaller.
        grid_intervals: about how many toppra grid intervals to spread over the path (plus a few
            per corner); more is slightly faster motion and slower planning.
        label: the label of the single segment of the result.

    Returns:
        A trajectory starting at ``waypoints[0]`` and ending at ``waypoints[-1]`` exactly, at rest,
        with every sample within the limits.

    Raises:
        InputError: a malformed argument (named in the message).
        SolverError: toppra found no parameterisation.
    """
    source = "time_optimal"
    points = check_joint_path(waypoints, "waypoints", source)
    n = points.shape[1]
    vel = check_limit_vector(velocity_limits, n, "velocity_limits", source)
    acc = check_limit_vector(acceleration_limits, n, "acceleration_limits", source)
    period = 1.0 / check_positive(control_rate_hz, "control_rate_hz", source)
    deviation = check_positive(max_deviation, "max_deviation", source)
    if not isinstance(grid_intervals, int) or isinstance(grid_intervals, bool) or grid_intervals < 1:
        raise InputError(f"expected an integer >= 1, got {grid_intervals!r}", source=source, field="grid_intervals")

    points = merge_duplicates(points)
    if len(points) == 1:
        return Trajectory.at_rest(points[0], label)
    # toppra's tolerances are absolute (it shrinks each next squared path velocity by up to 1e-8)
    # and it fails on paths shorter than about 1e-3. So it times the path scaled to unit length, in
    # time units that make the smallest acceleration limit 1; time-optimal timing is covariant
    # under both scalings, and _sample scales back.
    length = float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))
    time_unit = math.sqrt(length / float(np.min(acc)))
    path = BlendedPath((points - points[0]) / length, deviation / length)
    profile = _optimal_profile(path, vel * time_unit / length, acc * time_unit**2 / length, grid_intervals)

    scale = time_unit  # wall time per profile time; growing it slows the motion down uniformly
    for _ in range(_MAX_SLOWDOWNS):
        periods = periods_to_cover(profile.duration * scale, period)
        scale = periods * period / profile.duration
        trajectory = _sample(path, profile, time_grid(periods, period), scale, points, length, label)
        ratios = limit_ratios(trajectory, vel, acc)
        if ratios.worst <= 1.0 + TOL.limit_ratio:
            logger.debug("timed %d waypoints: %.4f s (toppra %.4f s, slowed x%.6f), %d samples",
                         len(points), trajectory.duration, profile.duration, scale, len(trajectory.t))
            return trajectory
        # Velocities scale with 1/scale and accelerations with 1/scale^2.
        scale *= max(ratios.velocity, math.sqrt(ratios.acceleration))
    raise SolverError(f"sampled trajectory still exceeds its limits after {_MAX_SLOWDOWNS} slow-downs "
                      f"(worst ratio {ratios.worst:.6g})")


def _optimal_profile(path: BlendedPath, vel: np.ndarray, acc: np.ndarray, grid_intervals: int) -> PathVelocityProfile:
    gridpoints = path.gridpoints(grid_intervals)
    instance = TOPPRA(list(_constraints(tuple(vel), tuple(acc))), path, gridpoints=gridpoints,
                      solver_wrapper="seidel")
    _, sd, _ = instance.compute_parameterization(0.0, 0.0)
    if sd is None or not np.all(np.isfinite(sd)):
        raise SolverError(f"toppra found no parameterisation: {instance.problem_data.return_code.value}")
    # The LP solver can return -1e-17 for a zero squared velocity.
    return PathVelocityProfile.from_velocities(gridpoints, np.maximum(sd, 0.0))


class IntervalVelocityConstraint(JointVelocityConstraint):
    """Symmetric joint velocity limits that hold on the grid intervals, not only at the gridpoints.

    At gridpoint i the bound on the squared path velocity x is ``min_j (v_j / T_ij)^2`` with
    ``T_ij`` the largest |dq_j/ds| at gridpoints i-1, i, i+1. On an interval where x is linear
    (constant path acceleration) and |dq_j/ds| is at most its value at an end, |qd_j|^2 = x (dq_j/ds)^2
    is then at most v_j^2 throughout.
    """

    def compute_constraint_params(self, path, gridpoints):
        """toppra's LinearConstraint parameters: only ``xbound`` (shape (N+1, 2)) is set."""
        tangent = np.abs(path(gridpoints, 1))
        envelope = tangent.copy()
        envelope[1:] = np.maximum(envelope[1:], tangent[:-1])
        envelope[:-1] = np.maximum(envelope[:-1], tangent[1:])
        with np.errstate(divide="ignore"):
            upper = np.min((self.vlim[:, 1] / envelope) ** 2, axis=1)
        xbound = np.column_stack([np.zeros(len(gridpoints)), np.minimum(upper, JVEL_MAXSD**2)])
        return None, None, None, None, None, None, xbound


@lru_cache(maxsize=8)
def _constraints(vel: tuple[float, ...],
                 acc: tuple[float, ...]) -> tuple[IntervalVelocityConstraint, JointAccelerationConstraint]:
    """toppra's joint limit constraints, reused across calls: building one formats its limits into
    a description string, which costs more than a short toppra solve. They hold no per-path state."""
    return IntervalVelocityConstraint(np.array(vel)), JointAccelerationConstraint(np.array(acc))


def _sample(path: BlendedPath, profile: PathVelocityProfile, times: np.ndarray, scale: float,
            waypoints: np.ndarray, length: float, label: str) -> Trajectory:
    """Sample the motion at wall-clock ``times`` (s), running the profile ``scale`` times slower.

    ``path`` is ``waypoints`` (shape (N, n)) moved to start at the origin and shrunk by ``length``.
    """
    s, sd, sdd = profile.evaluate(times / scale)
    sd, sdd = sd / scale, sdd / scale**2
    tangent, curvature = length * path(s, 1), length * path(s, 2)
    q = waypoints[0] + length * path(s)
    qd = tangent * sd[:, None]
    qdd = curvature * (sd**2)[:, None] + tangent * sdd[:, None]
    # Rest-to-rest at the exact waypoints, free of rounding in s and t.
    q[0], q[-1] = waypoints[0], waypoints[-1]
    qd[0] = qd[-1] = 0.0
    return Trajectory(t=times, q=q, qd=qd, qdd=qdd, segments=(Segment(label, 0, len(times) - 1),),
                      max_deviation=length * path.deviation_bound)
