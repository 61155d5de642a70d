"""The plan as it runs in simulation: per-step motor targets from the timed trajectory (rule 4).

The arm follows the trajectory's samples, resampled to the simulation step with the trajectory's
own (cubic Hermite) interpolation. The hand follows the plan's own actuated coordinates
u(t) = contract(q_hand(t)) through the hand's coupling, one target per actuator, so fingers the
plan never closes never close. Each closing actuator's target runs a small bounded overshoot past
the plan (a fraction of its range along its closing direction, ramped in over the close segment),
so that a finger the plan brings to the object's surface does touch it, and a finger the plan
stops short of the object by more than that never does.

Then the squeeze (:class:`SqueezeOnContact`): from the end of "close" (when the plan's fingers
have all arrived: one that touches early only holds its planned value until then, rather than
pushing the object away from the others), a closing actuator whose finger links meet the object
stops following the plan and closes on towards its limit, bounded by
its squeeze effort, as a hand controller closing until stall does, if the plan closes it: its u
moves along its closing direction during "close", or the plan closes the hand (some actuator
moves so) and this one's fingers already touch the object when "close" begins (the plan's
close-until-contact stopped them at once). Without that switch a finger would only push as hard
as it takes to hold the plan's closed value, which the object reaches as soon as it settles a
millimetre into the hand. A finger squeezes with one of its closing actuators; its others then
hold the plan's closed values (see :class:`SqueezeOnContact`). Any other actuator only holds the
plan's value (with its overshoot),
even when the object is pushed onto its fingers later: a hand closing every finger on contact
would let a plan that never closes its fingers grasp anyway (a finger resting on the object in
the pre-shape pushes it into the others, which, held in place by their motors, make a grasp of it).

The run has the phases settle (the object comes to rest, the robot at the first sample), the
trajectory up to the end of "close", a grip dwell (the arm waits while the fingers build up force;
its last step is the grasp moment), then the rest of the trajectory (the lift). The bound on each
hand motor (:meth:`ReplaySchedule.hand_effort`) follows what a hand controller does: until "close"
the fingers hold the pre-shape under position control at the motors' effort limits (the plan's
squeeze effort, down to 1.4% of the limit on the Salisbury-style hand, is what holding the object
takes, not what keeps a finger in its pre-shape while the arm accelerates or a finger brushes
something on the approach); from the
start of "close" the bound is the squeeze effort, ramped during the close segment and the dwell
from a fraction up to full at the grasp moment: fingers that touch first push the free-standing
object only gently until the others arrive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspplan.errors import InputError

CLOSE_SEGMENT = "close"
CLOSES_TOL = 1e-6
"""Closing motion [rad or m] of an actuator during "close" below which the plan does not close it."""


@dataclass(frozen=True)
class ReplaySchedule:
    """Per-step motor targets of a run, one row per simulation step.

    Attributes:
        q_arm: (m, n_arm) arm joint targets [rad].
        qd_arm: (m, n_arm) arm velocity feed-forward [rad/s]; 0 while the arm waits.
        u_hand: (m, n_actuated) hand actuator targets [rad or m] (the plan's u plus the overshoot).
        u_plan: (m, n_actuated) the plan's own actuator values [rad or m] (without the overshoot).
        effort_scale: (m,) factor on the squeeze effort per step from ``close_step`` on (the
            squeeze ramp; 1 before, where :meth:`hand_effort` bounds the motors by their limits).
        start_step: index of the first step after the settle phase (the robot starts moving).
        close_step: index of the first step of the "close" segment.
        closed_step: index of the first step of the grip dwell (the end of "close").
        grasp_step: index of the last step of the grip dwell (the grasp moment).
        closes: (n_actuated,) bool: the plan moves the actuator along its closing direction during
            "close" (by more than ``CLOSES_TOL``).
    """

    q_arm: np.ndarray
    qd_arm: np.ndarray
    u_hand: np.ndarray
    u_plan: np.ndarray
    effort_scale: np.ndarray
    start_step: int
    close_step: int
    closed_step: int
    grasp_step: int
    closes: np.ndarray

    @property
    def n_steps(self) -> int:
        return int(self.q_arm.shape[0])

    def hand_effort(self, step: int, squeeze_effort: np.ndarray, effort_limits: np.ndarray) -> np.ndarray:
        """(n_actuated,) the bound on each hand motor at ``step`` [N m or N]: the actuators'
        ``effort_limits`` before ``close_step`` (position control holding the pre-shape), the
        ``squeeze_effort`` times :attr:`effort_scale` from then on."""
        if step < self.close_step:
            return np.asarray(effort_limits, dtype=float)
        return np.asarray(squeeze_effort, dtype=float) * self.effort_scale[step]


class SqueezeOnContact:
    """Which hand actuators squeeze and which hold their finger's pose (see the module docstring),
    updated step by step.

    Each finger squeezes with one actuator, its squeezing actuator (:func:`squeezing_actuators`):
    the closing actuator that moves most of its links (the proximal flexion of a fully actuated
    finger; the one motor of a Barrett finger or of the gripper's jaws). The finger's other closing
    actuators, once it meets the object, hold the plan's closed value without the overshoot, at
    their effort limits: the finger pushes as one lever about its squeezing joint with the plan's
    effort there, the distal joints taking the torques J^T f of the planned forces as a position
    hold does. Every distal joint pushing on at its own planned torque instead left a finger of
    more joints than its contact force has components without an equilibrium: it curled until its
    joints met their limits and rolled the object off the planned contacts (the Allegro's, measured
    in pybullet: flexions running from 0.5-0.9 rad to their 1.6 rad limits during the grip dwell,
    the mug shifting 3 cm in the hand).

    Args:
        hand: the robot's hand.
        closes: (n_actuated,) bool, the actuators the plan moves closed (:attr:`ReplaySchedule.closes`).
        effort_limits: (n_actuated,) the actuators' effort limits [N m or N]
            (:func:`graspplan.sim.world.actuator_effort_limits`).

    Attributes:
        squeezing: (n_actuated,) bool, latched: the actuator squeezes (its fingers have met the object).
        holding: (n_actuated,) bool, latched: a closing actuator of a finger that met the object,
            not the finger's squeezing actuator: it holds the plan's closed value.
    """

    def __init__(self, hand, closes: np.ndarray, effort_limits: np.ndarray):
        self.directions = closing_directions(hand)
        self._closes = np.asarray(closes, dtype=bool)
        self._effort_limits = np.asarray(effort_limits, dtype=float)
        self.limits = np.where(self.directions > 0, hand.u_upper, hand.u_lower)
        # the links each actuator closes: those of every finger whose closing direction uses it
        self._links = [frozenset(link for f in hand.fingers if f.closing_direction[k] != 0.0 for link in f.link_names)
                       for k in range(hand.n_actuated)]
        self._squeezer = squeezing_actuators(hand)
        self.squeezing = np.zeros(hand.n_actuated, dtype=bool)
        self.holding = np.zeros(hand.n_actuated, dtype=bool)

    def _touched(self, links: frozenset[str]) -> np.ndarray:
        return np.array([bool(mine & links) for mine in self._links])

    def start(self, links: frozenset[str]) -> None:
        """The hand links touching the object when "close" begins: if the plan closes the hand,
        their actuators close with it."""
        if self._closes.any():
            self._closes = self._closes | (self._touched(links) & (self.directions != 0.0))

    def touch(self, links: frozenset[str]) -> None:
        """Hand links touching the object now (every step from the end of "close"): the actuators
        they belong to squeeze, or hold, from now on, if the plan closes them."""
        met = self._closes & self._touched(links)
        self.squeezing |= met & self._squeezer
        self.holding |= met & ~self._squeezer

    def targets(self, u_hand: np.ndarray, u_plan: np.ndarray) -> np.ndarray:
        """The actuator targets (n_actuated,) given the schedule's (the plan's with its overshoot,
        :attr:`ReplaySchedule.u_hand`) and the plan's own (:attr:`ReplaySchedule.u_plan`)."""
        return np.where(self.squeezing, self.limits, np.where(self.holding, u_plan, u_hand))

    def efforts(self, hand_effort: np.ndarray) -> np.ndarray:
        """The bound on each hand motor (n_actuated,) given the schedule's at this step
        (:meth:`ReplaySchedule.hand_effort`): that for the actuators that close (the plan closes
        them and they do not hold), the effort limit for those that hold a position (a joint the
        plan does not close, such as a spread or a finger's twist, or a holding one)."""
        pushes = self._closes & ~self.holding
        return np.where(pushes, np.asarray(hand_effort, dtype=float), self._effort_limits)


def squeezing_actuators(hand) -> np.ndarray:
    """(n_actuated,) bool: each finger's squeezing actuator, the one of its closing actuators that
    moves the most of its links (the first of them on a tie)."""
    out = np.zeros(hand.n_actuated, dtype=bool)
    for finger in hand.fingers:
        candidates = np.flatnonzero(finger.closing_direction != 0.0)
        moved = [len(hand.moved_links(int(k)) & set(finger.link_names)) for k in candidates]
        out[candidates[int(np.argmax(moved))]] = True
    return out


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
    directions = closing_directions(hand)
    overshoot = overshoot_fraction * (u_upper - u_lower) * directions
    u_close = np.linalg.lstsq(np.asarray(hand.coupling, dtype=float),
                              trajectory.q[[close.start, close.end]][:, hand_joints].T, rcond=None)[0].T
    closes = (u_close[1] - u_close[0]) * directions > CLOSES_TOL
    close_span = t_close_end - t_close_start
    progress = np.clip((tau - t_close_start) / close_span, 0.0, 1.0) if close_span > 0.0 else \
        (tau >= t_close_start).astype(float)
    progress[:close_step] = 0.0  # the settle phase tracks tau = 0 too
    u_hand = np.clip(u_plan + progress[:, None] * overshoot, u_lower, u_upper)

    effort_scale = np.ones(tau.size)
    effort_scale[close_step:grasp_step] = np.linspace(squeeze_start_fraction, 1.0, grasp_step - close_step,
                                                      endpoint=False)
    return ReplaySchedule(q[:, arm], qd_arm, u_hand, np.clip(u_plan, u_lower, u_upper), effort_scale, start_step, close_step,
                          n_settle + before_dwell.size, grasp_step, closes)
