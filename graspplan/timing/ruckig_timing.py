"""Jerk-limited straight-line motion between two configurations (ruckig), for short segments.

Used for the final approach, the lift and stopping, where the hand is close to the object or the
table and a smooth, jerk-limited profile matters more than the last bit of speed. The motion must
stay on the straight joint-space line from start to goal, the line the planner collision-checked.

ruckig's own phase synchronisation is meant to do that, but it silently falls back to time
synchronisation (joints finishing together on a curved path) whenever its choice of limiting joint
does not scale to the others; on random 7-joint problems that happens for about one in six
rest-to-rest moves. So the problem is solved on the line itself: the arc length ``r`` along the unit
direction ``u`` is one degree of freedom whose limits are the tightest joint limits projected on
the line (``V = min_j v_j / |u_j|``, likewise for acceleration and jerk). ruckig computes that
one-dimensional motion offline (``Ruckig.calculate`` into a ``Trajectory``, sampled with
``Trajectory.at_time``), and ``q = q_start + r u`` lies on the line by construction. This is also
the exact time optimum of the straight-line problem, never slower than phase synchronisation.
"""

from __future__ import annotations

import logging

import numpy as np
import ruckig
from numpy.typing import ArrayLike

from graspplan.errors import InputError, SolverError
from graspplan.timing.sampling import time_grid
from graspplan.timing.trajectory import Segment, Trajectory
from graspplan.timing.validation import check_configuration, check_joint_vector, check_limit_vector, check_positive
from graspplan.tolerances import TOL

logger = logging.getLogger(__name__)


def jerk_limited(q_start: ArrayLike, q_goal: ArrayLike, velocity_limits: ArrayLike, acceleration_limits: ArrayLike,
                 jerk_limits: ArrayLike, *, control_rate_hz: float = 1000.0, qd_start: ArrayLike | None = None,
                 qdd_start: ArrayLike | None = None, label: str = "motion") -> Trajectory:
    """Time-optimal jerk-limited motion from ``q_start`` to rest at ``q_goal`` on the line between them.

    Args:
        q_start: start configuration in rad/m, shape (n,).
        q_goal: goal configuration in rad/m, shape (n,).
        velocity_limits: symmetric limits in rad/s or m/s, shape (n,), > 0.
        acceleration_limits: symmetric limits in rad/s^2 or m/s^2, shape (n,), > 0.
        jerk_limits: symmetric limits in rad/s^3 or m/s^3, shape (n,), > 0.
        control_rate_hz: sampling rate in Hz; ruckig stretches the duration to whole periods.
        qd_start: start velocity, shape (n,), default zero; must point along ``q_goal - q_start``
            (either way) and be within the velocity limits.
        qdd_start: start acceleration, shape (n,), default zero; same conditions.
        label: the label of the single segment of the result.

    Returns:
        A trajectory from ``q_start`` to ``q_goal`` (exactly, at rest), every sample on the line
        between them. Its ``max_deviation`` bounds how far the motion runs along the line past an
        end of the segment q_start..q_goal: 0 unless a start velocity away from the goal, or too
        fast to stop in time, makes it turn.

    Raises:
        InputError: a malformed argument, or a start state off the line (named in the message).
        SolverError: ruckig found no motion.
    """
    source = "jerk_limited"
    start = check_configuration(q_start, "q_start", source)
    n = start.size
    goal = check_joint_vector(q_goal, n, "q_goal", source)
    vel = check_limit_vector(velocity_limits, n, "velocity_limits", source)
    acc = check_limit_vector(acceleration_limits, n, "acceleration_limits", source)
    jerk = check_limit_vector(jerk_limits, n, "jerk_limits", source)
    period = 1.0 / check_positive(control_rate_hz, "control_rate_hz", source)
    qd0 = np.zeros(n) if qd_start is None else check_joint_vector(qd_start, n, "qd_start", source)
    qdd0 = np.zeros(n) if qdd_start is None else check_joint_vector(qdd_start, n, "qdd_start", source)
    _check_within(qd0, vel, "qd_start", source)
    _check_within(qdd0, acc, "qdd_start", source)

    length = float(np.linalg.norm(goal - start))
    if length <= TOL.joint_equal:
        for name, state in (("qd_start", qd0), ("qdd_start", qdd0)):
            if np.any(state):
                raise InputError("must be zero when q_goal equals q_start: a moving start cannot stop on the spot",
                                 source=source, field=name)
        return Trajectory.at_rest(goal, label)
    unit = (goal - start) / length
    rd0 = _along(qd0, unit, "qd_start", source)
    rdd0 = _along(qdd0, unit, "qdd_start", source)

    t, r, rd, rdd = _line_motion(length, rd0, rdd0, _on_line(vel, unit), _on_line(acc, unit),
                                 _on_line(jerk, unit), period)
    q = start + np.outer(r, unit)
    q[-1] = goal
    trajectory = Trajectory(t=t, q=q, qd=np.outer(rd, unit), qdd=np.outer(rdd, unit),
                            segments=(Segment(label, 0, len(r) - 1),),
                            max_deviation=_overshoot(r, rd, rdd, length, period))
    logger.debug("jerk-limited %s: %.4f s over %.4g, %d samples", label, trajectory.duration, length, len(t))
    return trajectory


def stop(q: ArrayLike, qd: ArrayLike, velocity_limits: ArrayLike, acceleration_limits: ArrayLike,
         jerk_limits: ArrayLike, *, qdd: ArrayLike | None = None, control_rate_hz: float = 1000.0,
         label: str = "stop") -> Trajectory:
    """Brake from a moving state to rest as fast as the jerk-limited profile allows, on a straight line.

    The arm keeps moving along the direction of ``qd`` until it stops, so the motion covers the
    straight segment from ``q`` to the returned trajectory's last configuration.

    Args:
        q: current configuration in rad/m, shape (n,).
        qd: current velocity in rad/s or m/s, shape (n,), within the velocity limits.
        velocity_limits, acceleration_limits, jerk_limits: as for :func:`jerk_limited`.
        qdd: current acceleration, shape (n,), default zero; must be parallel to ``qd``.
        control_rate_hz: sampling rate in Hz.
        label: the label of the single segment of the result.

    Returns:
        A trajectory from (q, qd, qdd) to rest; ``max_deviation`` bounds how far it runs back past
        its end point (only a start acceleration that speeds it up further can make it turn).
    """
    source = "stop"
    start = check_configuration(q, "q", source)
    n = start.size
    vel = check_limit_vector(velocity_limits, n, "velocity_limits", source)
    acc = check_limit_vector(acceleration_limits, n, "acceleration_limits", source)
    jerk = check_limit_vector(jerk_limits, n, "jerk_limits", source)
    period = 1.0 / check_positive(control_rate_hz, "control_rate_hz", source)
    qd0 = check_joint_vector(qd, n, "qd", source)
    qdd0 = np.zeros(n) if qdd is None else check_joint_vector(qdd, n, "qdd", source)
    _check_within(qd0, vel, "qd", source)
    _check_within(qdd0, acc, "qdd", source)
    speed = float(np.linalg.norm(qd0))
    if speed == 0.0:
        if np.any(qdd0):
            raise InputError("must be zero when qd is zero: the braking direction comes from qd", source=source,
                             field="qdd")
        return Trajectory.at_rest(start, label)
    unit = qd0 / speed
    rdd0 = _along(qdd0, unit, "qdd", source)
    t, r, rd, rdd = _line_motion(None, speed, rdd0, _on_line(vel, unit), _on_line(acc, unit), _on_line(jerk, unit),
                                 period)
    return Trajectory(t=t, q=start + np.outer(r, unit), qd=np.outer(rd, unit), qdd=np.outer(rdd, unit),
                      segments=(Segment(label, 0, len(r) - 1),),
                      max_deviation=_overshoot(r, rd, rdd, float(r[-1]), period))


def _line_motion(length: float | None, rd0: float, rdd0: float, vel: float, acc: float, jerk: float,
                 period: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The 1-DoF ruckig motion from arc length 0 to rest, sampled every ``period`` s.

    Args:
        length: where to come to rest; None to stop as soon as possible wherever that is.

    Returns:
        Times, arc length, speed and acceleration, each shape (k,); the last sample is exactly at
        rest (at ``length`` if given).
    """
    generator = ruckig.Ruckig(1, period)
    request = ruckig.InputParameter(1)
    request.current_position = [0.0]
    request.current_velocity = [rd0]
    request.current_acceleration = [rdd0]
    if length is None:
        request.control_interface = ruckig.ControlInterface.Velocity
        request.target_velocity = [0.0]
    else:
        request.target_position = [length]
    request.max_velocity = [vel]
    request.max_acceleration = [acc]
    request.max_jerk = [jerk]
    request.duration_discretization = ruckig.DurationDiscretization.Discrete
    motion = ruckig.Trajectory(1)
    result = generator.calculate(request, motion)
    if result != ruckig.Result.Working:
        raise SolverError(f"ruckig could not plan the motion: {result.name}")
    # Discrete duration discretisation makes the duration a whole number of periods.
    t = time_grid(max(1, round(motion.duration / period)), period)
    states = np.array([motion.at_time(min(time, motion.duration)) for time in t])[:, :, 0]  # (k, 3)
    states[-1] = (states[-1, 0] if length is None else length, 0.0, 0.0)
    return t, states[:, 0], states[:, 1], states[:, 2]


def _on_line(limits: np.ndarray, unit: np.ndarray) -> float:
    """The tightest joint limit projected on the line: |rate along it| <= this keeps every joint within."""
    moving = np.abs(unit) > 0.0
    return float(np.min(limits[moving] / np.abs(unit[moving])))


def _along(state: np.ndarray, unit: np.ndarray, name: str, source: str) -> float:
    """The component of a start velocity/acceleration along the line; InputError if it has any other."""
    component = float(state @ unit)
    if np.linalg.norm(state - component * unit) > TOL.joint_equal * max(1.0, float(np.linalg.norm(state))):
        raise InputError("must be parallel to q_goal - q_start so the motion can stay on the straight line",
                         source=source, field=name)
    return component


def _check_within(state: np.ndarray, limits: np.ndarray, name: str, source: str) -> None:
    over = np.flatnonzero(np.abs(state) > limits)
    if over.size:
        raise InputError(f"entry {over[0]} is {float(state[over[0]])!r}, beyond its limit {float(limits[over[0]])!r}",
                         source=source, field=name)


def _overshoot(r: np.ndarray, rd: np.ndarray, rdd: np.ndarray, length: float, period: float) -> float:
    """How far the motion runs along the line past either end of the segment [0, length].

    A motion that never moves backward goes monotonically from start to goal and stays on the
    segment. Otherwise it turns somewhere: the farthest sample, plus what the turn can add between
    samples, at most |acceleration| * period^2 / 8 (zero speed at the turn).
    """
    if np.all(rd >= 0.0):
        return 0.0
    beyond = max(0.0, -float(np.min(r)), float(np.max(r)) - length)
    return beyond + 0.125 * period**2 * float(np.max(np.abs(rdd)))
