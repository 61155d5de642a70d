"""Jerk-limited straight-line motion between two configurations (ruckig), for short segments.

Used for the final approach, the lift and stopping, where the hand is close to the object or the
table and the smoother, jerk-limited profile matters more than the last bit of speed. ruckig plans
the motion offline (``Ruckig.calculate`` into a ``Trajectory``, then ``Trajectory.at_time``) with
phase synchronisation: every joint follows the same normalised profile, so the arm moves along the
straight joint-space line from start to goal, the line the planner collision-checked. ruckig falls
back to mere time synchronisation when phase synchronisation is impossible; the samples are
therefore checked against the line, and the start state is required to point along it.
"""

from __future__ import annotations

import logging

import numpy as np
import ruckig
from numpy.typing import ArrayLike

from graspplan.errors import InputError, SolverError
from graspplan.timing.limits import limit_ratios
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
        between them (within ``TOL.joint_equal``). Its ``max_deviation`` bounds how far the motion
        runs along the line past an end of the segment q_start..q_goal: 0 unless a start velocity
        away from the goal, or too fast to stop in time, makes it turn.

    Raises:
        InputError: a malformed argument, or a start state off the line (named in the message).
        SolverError: ruckig failed or left the straight line.
    """
    source = "jerk_limited"
    start = check_configuration(q_start, "q_start", source)
    n = start.size
    goal = check_joint_vector(q_goal, n, "q_goal", source)
    vel = check_limit_vector(velocity_limits, n, "velocity_limits", source)
    acc = check_limit_vector(acceleration_limits, n, "acceleration_limits", source)
    jerk = check_limit_vector(jerk_limits, n, "jerk_limits", source)
    period = 1.0 / check_positive(control_rate_hz, "control_rate_hz", source)
    direction = goal - start
    start_state = {}
    for name, value, limit in (("qd_start", qd_start, vel), ("qdd_start", qdd_start, acc)):
        state = np.zeros(n) if value is None else check_joint_vector(value, n, name, source)
        _check_start_state(state, direction, limit, name, source)
        start_state[name] = state
    if np.linalg.norm(direction) <= TOL.joint_equal and not any(np.any(s) for s in start_state.values()):
        return Trajectory.at_rest(goal, label)

    generator = ruckig.Ruckig(n, period)
    request = ruckig.InputParameter(n)
    request.current_position = start
    request.current_velocity = start_state["qd_start"]
    request.current_acceleration = start_state["qdd_start"]
    request.target_position = goal
    request.max_velocity = vel
    request.max_acceleration = acc
    request.max_jerk = jerk
    request.synchronization = ruckig.Synchronization.Phase
    request.duration_discretization = ruckig.DurationDiscretization.Discrete
    motion = ruckig.Trajectory(n)
    result = generator.calculate(request, motion)
    if result != ruckig.Result.Working:
        raise SolverError(f"ruckig could not plan the motion: {result.name}")

    periods = max(1, round(motion.duration / period))
    t = np.arange(periods + 1) * period
    states = np.array([motion.at_time(min(time, motion.duration)) for time in t])  # (k, 3, n)
    q, qd, qdd = (np.array(states[:, i, :]) for i in range(3))
    q[-1], qd[-1], qdd[-1] = goal, 0.0, 0.0
    q[0] = start

    off_line = _distance_from_line(q, start, direction)
    if off_line > TOL.joint_equal * max(1.0, float(np.linalg.norm(direction))):
        raise SolverError(f"ruckig left the straight line by {off_line:.3g} (phase synchronisation failed)")
    trajectory = Trajectory(t=t, q=q, qd=qd, qdd=qdd, segments=(Segment(label, 0, periods),),
                            max_deviation=_overshoot(q, qd, qdd, start, direction, period))
    ratios = limit_ratios(trajectory, vel, acc, jerk)
    if ratios.worst > 1.0 + TOL.limit_ratio:
        raise SolverError(f"ruckig's samples exceed the limits (worst ratio {ratios.worst:.9g})")
    logger.debug("jerk-limited %s: %.4f s, %d samples", label, trajectory.duration, len(t))
    return trajectory


def _check_start_state(state: np.ndarray, direction: np.ndarray, limit: np.ndarray, name: str, source: str) -> None:
    """A start velocity/acceleration must lie on the motion's line (or the motion cannot) and within limits."""
    over = np.flatnonzero(np.abs(state) > limit)
    if over.size:
        raise InputError(f"entry {over[0]} is {float(state[over[0]])!r}, beyond its limit {float(limit[over[0]])!r}",
                         source=source, field=name)
    if not np.any(state):
        return
    length = np.linalg.norm(direction)
    if length <= TOL.joint_equal:
        raise InputError("must be zero when q_goal equals q_start: a moving start cannot stop on the spot",
                         source=source, field=name)
    if _distance_from_line(state[None, :], np.zeros_like(state), direction) > TOL.joint_equal * max(
            1.0, float(np.linalg.norm(state))):
        raise InputError("must be parallel to q_goal - q_start so the motion can stay on the straight line",
                         source=source, field=name)


def _overshoot(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, start: np.ndarray, direction: np.ndarray,
               period: float) -> float:
    """How far (joint-space distance) a motion on the line runs past either end of the segment.

    A motion that never moves backward along the line goes monotonically from start to goal and
    stays on the segment. Otherwise it turns somewhere: the farthest sample, plus what the turn
    can add between samples, at most |acceleration| * period^2 / 8 (zero speed at the turn).
    """
    if np.all(qd @ direction >= -TOL.zero):
        return 0.0
    length = float(np.linalg.norm(direction))
    r = (q - start) @ direction / length**2  # line parameter: 0 at the start, 1 at the goal
    beyond = length * max(0.0, -float(np.min(r)), float(np.max(r)) - 1.0)
    return beyond + 0.125 * period**2 * float(np.max(np.linalg.norm(qdd, axis=1)))


def _distance_from_line(points: np.ndarray, origin: np.ndarray, direction: np.ndarray) -> float:
    """Largest distance of ``points`` (shape (k, n)) from the infinite line origin + r * direction."""
    unit = direction / np.linalg.norm(direction)
    relative = points - origin
    return float(np.max(np.linalg.norm(relative - np.outer(relative @ unit, unit), axis=1)))
