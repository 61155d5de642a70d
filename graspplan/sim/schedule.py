"""The plan as it runs in simulation: per-step motor targets from the timed trajectory (rule 4).

The arm follows the trajectory's samples, resampled to the simulation step with the trajectory's
own (cubic Hermite) interpolation. The hand follows the plan's own actuated coordinates
u(t) = contract(q_hand(t)) through the hand's coupling, one target per actuator, so fingers the
plan never closes never close. A finger that meets the object before its target stops there while
its motor keeps pushing with its effort bound: that is the squeeze. So that the squeeze does not end
the moment a finger reaches the plan's closed value (placed at the geometric surface of the
object), each closing actuator's target runs on past the plan by a bounded overshoot, a fraction of
the actuator's range along its closing direction, ramped in over the close segment; a finger that
the plan stops short of the object by more than that never touches it.

The run has the phases settle (the object comes to rest, the robot at the first sample), the
trajectory up to the end of "close", a grip dwell (the arm waits while the fingers build up force;
its last step is the grasp moment), then the rest of the trajectory (the lift). The hand effort is
the squeeze effort, ramped during the close segment and the dwell from a fraction up to full at
the grasp moment: fingers that touch first push the free-standing object only gently until the
others arrive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspplan.errors import InputError

CLOSE_SEGMENT = "close"


@dataclass(frozen=True)
class ReplaySchedule:
    """Per-step motor targets of a run, one row per simulation step.

    Attributes:
        q_arm: (m, n_arm) arm joint targets [rad].
        qd_arm: (m, n_arm) arm velocity feed-forward [rad/s]; 0 while the arm waits.
        u_hand: (m, n_actuated) hand actuator targets [rad or m] (the plan's u plus the overshoot).
        effort_scale: (m,) factor on the squeeze effort per step (the squeeze ramp).
        start_step: index of the first step after the settle phase (the robot starts moving).
        close_step: index of the first step of the "close" segment.
        grasp_step: index of the last step of the grip dwell (the grasp moment).
    """

    q_arm: np.ndarray
    qd_arm: np.ndarray
    u_hand: np.ndarray
    effort_scale: np.ndarray
    start_step: int
    close_step: int
    grasp_step: int

    @property
    def n_steps(self) -> int:
        return int(self.q_arm.shape[0])


def closing_directions(hand) -> np.ndarray:
    """(n_actuated,) in {-1, 0, +1}: the way each actuator closes its fingers (0: it closes none,
    e.g. the Barrett spread)."""
    total = np.sum([np.asarray(f.closing_direction, dtype=float) for f in hand.fingers], axis=0)
    return np.sign(np.where(np.abs(total) > 0.0, total, 0.0))


def n_steps(duration_s: float, dt: float) -> int:
    """Whole simulation steps of ``duration_s`` [s] at step ``dt`` [s]."""
    return int(round(duration_s / dt))


def build_schedule(robot, trajectory, *, dt: float, settle_s: float, grip_dwell_s: float,
                   overshoot_fraction: float, squeeze_start_fraction: float) -> ReplaySchedule:
    """Resample a timed trajectory to the simulation step and add the settle and dwell phases.

    Args:
        robot: the robot model (``arm_indices``, ``hand_indices``, ``hand``).
        trajectory: a :class:`graspplan.timing.Trajectory` over ``robot.joint_names`` with a
            "close" segment (the lift follows it).
        dt: simulation step [s].
        settle_s, grip_dwell_s: durations of the settle and dwell phases [s].
        overshoot_fraction: how far past the plan each closing actuator's target runs, as a
            fraction of its range (u_upper - u_lower).
        squeeze_start_fraction: the hand effort at the start of "close", as a fraction of the
            squeeze effort (rising linearly to 1 at the grasp moment).

    Raises:
        InputError: the trajectory has the wrong number of joints or no "close" segment.
    """
    if trajectory.dof != robot.n_dof:
        raise InputError(f"has {trajectory.dof} joints, robot '{robot.name}' has {robot.n_dof}",
                         source="validate_grasp", field="trajectory.q")
    close = trajectory.segment(CLOSE_SEGMENT)
    t_close_start, t_close_end = float(trajectory.t[close.start]), float(trajectory.t[close.end])
    t_end = trajectory.duration
    n_settle = n_steps(settle_s, dt)
    n_dwell = max(n_steps(grip_dwell_s, dt), 1)
    before_dwell = np.arange(0.0, t_close_end, dt)
    after_dwell = np.append(np.arange(t_close_end, t_end, dt)[1:], t_end)
    # The trajectory time each step tracks; the arm stands still while settling and dwelling.
    tau = np.concatenate([np.zeros(n_settle), before_dwell, np.full(n_dwell, t_close_end), after_dwell])
    start_step = n_settle
    close_step = n_settle + int(np.searchsorted(before_dwell, t_close_start))
    grasp_step = n_settle + before_dwell.size + n_dwell - 1
    moving = np.zeros(tau.size, dtype=bool)
    moving[start_step : start_step + before_dwell.size] = True
    moving[grasp_step + 1 : grasp_step + after_dwell.size] = True  # the last sample is at rest
    q, qd, _ = trajectory.sample(np.minimum(tau, t_end))
    arm, hand_joints = np.asarray(robot.arm_indices), np.asarray(robot.hand_indices)
    qd_arm = np.where(moving[:, None], qd[:, arm], 0.0)

    hand = robot.hand
    u_plan = np.linalg.lstsq(np.asarray(hand.coupling, dtype=float), q[:, hand_joints].T, rcond=None)[0].T
    u_lower, u_upper = np.asarray(hand.u_lower, dtype=float), np.asarray(hand.u_upper, dtype=float)
    overshoot = overshoot_fraction * (u_upper - u_lower) * closing_directions(hand)
    close_span = t_close_end - t_close_start
    progress = np.clip((tau - t_close_start) / close_span, 0.0, 1.0) if close_span > 0.0 else \
        (tau >= t_close_start).astype(float)
    progress[:close_step] = 0.0  # the settle phase tracks tau = 0 too
    u_hand = np.clip(u_plan + progress[:, None] * overshoot, u_lower, u_upper)

    effort_scale = np.ones(tau.size)
    effort_scale[close_step:grasp_step] = np.linspace(squeeze_start_fraction, 1.0, grasp_step - close_step,
                                                      endpoint=False)
    return ReplaySchedule(q[:, arm], qd_arm, u_hand, effort_scale, start_step, close_step, grasp_step)
