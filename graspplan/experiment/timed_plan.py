"""Time-parameterise a solved plan and re-check the timed motion for collisions.

The transit is timed time-optimally by toppra along the planned waypoints (corners rounded within
``max_deviation``). The approach, closing and lift are short motions near the object and are timed
by ruckig, jerk-limited and rest-to-rest on straight joint-space lines: a segment's waypoints (the
planner's small Jacobian steps) are first reduced to the fewest of them whose straight
connections stay collision-free, so the hand does not stop at every step. The timed samples are
then checked again, each segment against its own collision test: transit and approach with the
object as an obstacle, closing allowing hand-object contact only, the lift with the object held.

Joint coupling of the hand is linear (``q_hand = coupling @ u``), so straight lines in the full
joint vector q are straight lines in planning coordinates and the planners' tests apply to q.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from graspplan.errors import ConfigError
from graspplan.planning.result import PlanResult
from graspplan.timing import Trajectory, concatenate, jerk_limited, time_optimal

log = logging.getLogger(__name__)

QValidity = Callable[[np.ndarray], np.ndarray]
"""Collision test of full joint vectors Q (m, n_dof): (m,) bool, True where the configuration is allowed."""

CHECK_RESOLUTION = 0.005
"""Joint-space spacing of collision checks along a straight connection [rad]."""


@dataclass(frozen=True)
class JointLimits:
    """Symmetric joint limits over the robot's full joint vector, each shape (n_dof,).

    Attributes:
        velocity: rad/s (m/s for prismatic joints).
        acceleration: rad/s^2.
        jerk: rad/s^3.
        control_rate_hz: sampling rate of timed trajectories [Hz].
        max_deviation: toppra corner rounding bound [rad].
    """

    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    control_rate_hz: float
    max_deviation: float


def joint_limits(robot, timing, source=None) -> JointLimits:
    """The limits of ``robot`` (URDF velocities, spec accelerations) scaled and overridden by a
    :class:`~graspplan.experiment.config.TimingConfig`; ConfigError names an unknown joint."""
    velocity = np.asarray(robot.velocity_limits, dtype=float) * timing.velocity_scale
    acceleration = np.asarray(robot.acceleration_limits, dtype=float) * timing.acceleration_scale
    jerk = acceleration * timing.jerk_per_acceleration
    names = list(robot.joint_names)
    for key, values in (("velocity_limits", velocity), ("acceleration_limits", acceleration),
                        ("jerk_limits", jerk)):
        for joint, value in getattr(timing, key).items():
            if joint not in names:
                raise ConfigError(f"robot '{robot.name}' has no joint {joint!r}; its joints: {', '.join(names)}",
                                  source=source, field=f"timing.{key}.{joint}")
            values[names.index(joint)] = value
    return JointLimits(velocity, acceleration, jerk, float(timing.control_rate_hz), float(timing.max_deviation))


def line_valid(q0: np.ndarray, q1: np.ndarray, valid: QValidity, resolution: float = CHECK_RESOLUTION) -> bool:
    """Whether every configuration on the straight line q0 -> q1 (checked every ``resolution``;
    q0 excluded, as the planners do: it is where the motion starts from) is valid."""
    steps = max(int(np.ceil(np.linalg.norm(q1 - q0) / resolution)), 1)
    fractions = np.arange(1, steps + 1)[:, None] / steps
    return bool(np.all(valid(q0 + fractions * (q1 - q0))))


def straight_pieces(waypoints: np.ndarray, valid: QValidity) -> list[int]:
    """Indices of the fewest waypoints (first and last always) whose straight connections are valid,
    found by splitting at the middle waypoint until each connection passes (the planner's own
    consecutive waypoints are valid connections)."""
    def split(i: int, j: int) -> list[int]:
        if j - i <= 1 or line_valid(waypoints[i], waypoints[j], valid):
            return [i, j]
        m = (i + j) // 2
        return split(i, m)[:-1] + split(m, j)

    return split(0, len(waypoints) - 1)


def _jerk_limited_path(waypoints: np.ndarray, valid: QValidity, limits: JointLimits, label: str) -> Trajectory:
    keep = straight_pieces(waypoints, valid)
    parts = [jerk_limited(waypoints[a], waypoints[b], limits.velocity, limits.acceleration, limits.jerk,
                          control_rate_hz=limits.control_rate_hz, label=label)
             for a, b in zip(keep[:-1], keep[1:])]
    return concatenate(parts)


def time_plan(result: PlanResult, validity: dict[str, QValidity], limits: JointLimits) -> Trajectory:
    """The timed trajectory of a solved plan, one segment per plan segment (same labels).

    Args:
        result: a solved PlanResult (segments over the robot's full joint vector).
        validity: collision test per segment name.
        limits: joint limits and sampling.
    """
    parts = []
    for segment in result.segments:
        if segment.name == "transit":
            part = time_optimal(segment.waypoints, limits.velocity, limits.acceleration,
                                control_rate_hz=limits.control_rate_hz, max_deviation=limits.max_deviation,
                                label=segment.name)
        else:
            part = _jerk_limited_path(segment.waypoints, validity[segment.name], limits, segment.name)
        parts.append(part)
    return concatenate(parts, labels=[segment.name for segment in result.segments])


def first_collision(trajectory: Trajectory, validity: dict[str, QValidity]) -> tuple[str, float] | None:
    """(segment label, time [s]) of the first timed sample its segment's test rejects, or None.

    A junction sample belongs to the segment that ends there: e.g. the lift's first sample is the
    closed grasp, with the held object still resting on its support, which the held-object test
    would count as a collision (the planners do not check it in that test either).
    """
    for i, (label, start, end) in enumerate(trajectory.segments):
        first = start + (i > 0)
        rejected = np.flatnonzero(~validity[label](trajectory.q[first:end + 1]))
        if rejected.size:
            return label, float(trajectory.t[first + rejected[0]])
    return None
