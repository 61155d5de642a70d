"""The hold tests after the lift (rules 7, 8, 10, 11 of :mod:`graspplan.sim.validate`).

Each test is judged by the object's pose in the palm frame, at every simulation step: the
displacement of the object's centre of mass and the rotation of the object from a reference
pose, against :class:`InHandLimits`. A test with several parts (gravity directions, shake axes)
runs each part from the same snapshot of the world, taken after the lift, so the parts do not
disturb each other; a part stops at the first step beyond the limits.

The arm moves only through its motor targets (torque-limited position control): the shake and the
transport follow a Cartesian path of the tcp, turned into joint targets by the robot's inverse
kinematics (seeded along the path, no restarts, so the arm never jumps to another branch).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from graspplan.errors import InputError, KinematicsError
from graspplan.robot.ik import rotation_error
from graspplan.sim.verdict import GRAVITY_6DIR, HELD, SHAKE, TRANSPORT, HoldTest
from graspplan.sim.world import PhysicsWorld

log = logging.getLogger(__name__)

# Gravity directions of gravity_6dir, in the order they run.
GRAVITY_DIRECTIONS = (("-z", (0, 0, -1)), ("+z", (0, 0, 1)), ("+x", (1, 0, 0)), ("-x", (-1, 0, 0)),
                      ("+y", (0, 1, 0)), ("-y", (0, -1, 0)))
SHAKE_AXES = (("x", (1, 0, 0)), ("y", (0, 1, 0)), ("z", (0, 0, 1)))
# Rate [Hz] at which the Cartesian paths of shake and transport are solved by inverse kinematics
# (linearly interpolated to the simulation step in between).
IK_RATE_HZ = 100.0
# Largest change of an arm joint between two inverse kinematics samples [rad]: more means the
# solver left the branch the arm is on, which the arm could not follow.
MAX_IK_JUMP_RAD = 0.2


@dataclass(frozen=True)
class InHandLimits:
    """How far the object may move in the hand and still count as held.

    Attributes:
        max_slip_m: displacement of its centre of mass in the palm frame [m].
        max_rotation_deg: rotation in the palm frame [deg].
    """

    max_slip_m: float
    max_rotation_deg: float

    def __post_init__(self):
        for name in ("max_slip_m", "max_rotation_deg"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise InputError(f"expected a finite number > 0, got {value!r}", source="InHandLimits", field=name)


def palm_object_pose(world: PhysicsWorld) -> np.ndarray:
    """T_palm_obj (4, 4): the object in the palm frame now."""
    return np.linalg.inv(world.palm_pose()) @ world.object_pose()


def pose_change(T_ref: np.ndarray, T: np.ndarray, p_obj_com: np.ndarray) -> tuple[float, float]:
    """(displacement of the centre of mass p_obj_com (3,) [m], rotation angle [deg]) from pose
    T_ref to pose T (both (4, 4) of the object in one frame)."""
    p_ref = T_ref[:3, :3] @ p_obj_com + T_ref[:3, 3]
    p = T[:3, :3] @ p_obj_com + T[:3, 3]
    angle = np.linalg.norm(rotation_error(T[:3, :3], T_ref[:3, :3]))  # per step: no scipy Rotation (its cost)
    return float(np.linalg.norm(p - p_ref)), float(np.degrees(angle))


class InHandTracker:
    """The object's pose in the palm frame against a reference, step after step.

    Attributes:
        worst_slip_m, worst_rotation_deg: the largest change seen so far.
        steps: how many times it measured (one per simulation step).
    """

    def __init__(self, world: PhysicsWorld, p_obj_com: np.ndarray, limits: InHandLimits):
        self.world = world
        self.p_obj_com = np.asarray(p_obj_com, dtype=float)
        self.limits = limits
        self.T_palm_obj_ref = palm_object_pose(world)
        self.worst_slip_m = 0.0
        self.worst_rotation_deg = 0.0
        self.steps = 0

    def observe(self) -> bool:
        """Measure now; True while both changes are within the limits."""
        slip, rotation = pose_change(self.T_palm_obj_ref, palm_object_pose(self.world), self.p_obj_com)
        self.steps += 1
        self.worst_slip_m = max(self.worst_slip_m, slip)
        self.worst_rotation_deg = max(self.worst_rotation_deg, rotation)
        return self.within()

    def within(self) -> bool:
        return self.worst_slip_m <= self.limits.max_slip_m and self.worst_rotation_deg <= self.limits.max_rotation_deg

    def describe(self) -> str:
        return (f"the object moved {self.worst_slip_m * 1000:.1f} mm / {self.worst_rotation_deg:.1f} deg in the hand "
                f"(limits {self.limits.max_slip_m * 1000:.0f} mm / {self.limits.max_rotation_deg:.0f} deg)")


def run_steps(world: PhysicsWorld, n: int, tracker: InHandTracker,
              before_step: Callable[[int], None] | None = None) -> bool:
    """Step n times (calling ``before_step(k)`` first each time), judging every step; stop at
    the first step beyond the limits. True when all n stayed within them."""
    for k in range(n):
        if before_step is not None:
            before_step(k)
        world.step()
        if not tracker.observe():
            return False
    return True


@dataclass(frozen=True)
class HeldState:
    """What the hold tests start from: the world's snapshot after the lift and the motor targets
    that hold the object there.

    Attributes:
        snapshot: :meth:`PhysicsWorld.save_state` after the lift.
        t_s: simulated time of the snapshot [s].
        q: (n_dof,) the planned configuration at the end of the lift (arm targets; the tcp path
            of shake and transport starts from its forward kinematics).
        u_hand: (n_actuated,) the hand targets (the plan's closed u plus the overshoot).
        u_effort: (n_actuated,) the squeeze effort [N m or N].
        p_obj_com: (3,) the object's centre of mass in its frame [m].
        mass_kg: the object's mass [kg].
    """

    snapshot: object
    t_s: float
    q: np.ndarray
    u_hand: np.ndarray
    u_effort: np.ndarray
    p_obj_com: np.ndarray
    mass_kg: float


def _result(name: str, state: HeldState, held_parts: list[str], failed: dict[str, str],
            trackers: list[InHandTracker], ran: bool = True, reason: str | None = None) -> HoldTest:
    """The HoldTest of parts ``held_parts`` and ``failed`` (part -> why)."""
    parts = len(held_parts) + len(failed)
    if reason is None:
        reason = HELD if not failed else "; ".join(failed.values())
    return HoldTest(name=name, ran=ran, held=ran and not failed, reason=reason, t_start_s=state.t_s,
                    simulated_s=sum(t.steps for t in trackers) * trackers[0].world.time_step_s if trackers else 0.0,
                    worst_slip_m=max((t.worst_slip_m for t in trackers), default=0.0),
                    worst_rotation_deg=max((t.worst_rotation_deg for t in trackers), default=0.0),
                    parts=parts, parts_held=len(held_parts), failed_parts=tuple(failed))


def gravity_6dir(world: PhysicsWorld, state: HeldState, *, g_mps2: float, duration_s: float,
                 limits: InHandLimits) -> HoldTest:
    """Rule 8: with gravity off and the arm holding still, the force m g along each of +-x, +-y,
    +-z of the world through the object's centre of mass, ``duration_s`` each, from the snapshot."""
    n = int(round(duration_s / world.time_step_s))
    held, failed, trackers = [], {}, []
    for label, direction in GRAVITY_DIRECTIONS:
        world.restore_state(state.snapshot)
        world.set_gravity(np.zeros(3))
        force = state.mass_kg * g_mps2 * np.asarray(direction, dtype=float)
        tracker = InHandTracker(world, state.p_obj_com, limits)
        trackers.append(tracker)
        if run_steps(world, n, tracker, lambda k: world.apply_object_force(force)):
            held.append(label)
        else:
            failed[label] = f"gravity {label}: {tracker.describe()}"
    return _result(GRAVITY_6DIR, state, held, failed, trackers)


def tcp_path_targets(robot, q_start: np.ndarray, offsets_world: np.ndarray) -> np.ndarray:
    """Arm joint targets (k, n_arm) moving the tcp by the translations offsets_world (k, 3) [m]
    from its pose at q_start (n_dof,), its orientation kept; inverse kinematics seeded with the
    previous sample.

    Raises:
        KinematicsError: a sample has no solution on the arm's branch.
    """
    T_world_tcp0 = robot.tool_pose(q_start)
    rng = np.random.default_rng(0)  # unused without restarts; the solver's signature needs one
    q_hand = np.asarray(q_start, dtype=float)[np.asarray(robot.hand_indices)]
    arm = np.asarray(robot.arm_indices)
    out, q = [], np.asarray(q_start, dtype=float)
    for offset in np.asarray(offsets_world, dtype=float):
        T = T_world_tcp0.copy()
        T[:3, 3] += offset
        q_next = robot.ik(T, rng=rng, q_seed=q, q_hand=q_hand, restarts=0)
        if np.max(np.abs(q_next[arm] - q[arm])) > MAX_IK_JUMP_RAD:
            raise KinematicsError(f"the tcp path leaves the arm's branch at offset {np.round(offset, 3).tolist()} m")
        out.append(q_next[arm])
        q = q_next
    return np.array(out)


def _follow(world: PhysicsWorld, state: HeldState, times_s: np.ndarray, q_arm: np.ndarray,
            tracker: InHandTracker, extra_steps: int = 0) -> bool:
    """Track arm targets q_arm (k, n_arm) given at times_s (k,) [s] (interpolated to the step,
    velocity feed-forward by finite differences), then hold the last one ``extra_steps`` steps."""
    dt = world.time_step_s
    t_steps = np.arange(0.0, times_s[-1], dt)
    q_steps = np.stack([np.interp(t_steps, times_s, column) for column in q_arm.T], axis=-1)
    qd_steps = np.gradient(q_steps, dt, axis=0) if len(t_steps) > 1 else np.zeros_like(q_steps)

    def command(k: int) -> None:
        if k < len(t_steps):
            world.command(q_steps[k], qd_steps[k], state.u_hand, state.u_effort)
        elif k == len(t_steps):
            world.command(q_arm[-1], np.zeros(q_arm.shape[1]), state.u_hand, state.u_effort)

    return run_steps(world, len(t_steps) + extra_steps, tracker, command)


def shake(world: PhysicsWorld, state: HeldState, robot, *, amplitude_m: float, frequency_hz: float,
          duration_s: float, limits: InHandLimits) -> HoldTest:
    """Rule 10: the palm moved +-amplitude along each world axis at frequency_hz for duration_s,
    one axis at a time from the snapshot. The sine's envelope rises over the first and falls over
    the last half period, so the motion starts and ends at rest, as a controller would command it."""
    times = np.arange(0.0, duration_s + 0.5 / IK_RATE_HZ, 1.0 / IK_RATE_HZ)
    ramp = 0.5 / frequency_hz
    envelope = np.clip(np.minimum(times, duration_s - times) / ramp, 0.0, 1.0)
    wave = amplitude_m * envelope * np.sin(2.0 * np.pi * frequency_hz * times)
    held, failed, trackers = [], {}, []
    for label, axis in SHAKE_AXES:
        try:
            q_arm = tcp_path_targets(robot, state.q, wave[:, None] * np.asarray(axis, dtype=float))
        except KinematicsError as exc:
            return _result(SHAKE, state, [], {}, trackers, ran=False, reason=f"not run: shake along {label}: {exc}")
        world.restore_state(state.snapshot)
        tracker = InHandTracker(world, state.p_obj_com, limits)
        trackers.append(tracker)
        if _follow(world, state, times, q_arm, tracker):
            held.append(label)
        else:
            failed[label] = f"shake along {label}: {tracker.describe()}"
    return _result(SHAKE, state, held, failed, trackers)


def transport(world: PhysicsWorld, state: HeldState, robot, *, directions_world: tuple[np.ndarray, ...],
              distance_m: float, velocity_limits: np.ndarray, acceleration_limits: np.ndarray, settle_s: float,
              limits: InHandLimits) -> HoldTest:
    """Rule 11: the tcp moved ``distance_m`` in a straight line along the first of
    ``directions_world`` (each (3,)) the arm can follow, timed time-optimally (toppra) within the
    given joint limits (n_dof,) (the plan's velocity scale), then held ``settle_s``."""
    from graspplan.timing import time_optimal

    n_points = max(int(np.ceil(distance_m / 0.01)), 1) + 1  # a waypoint every centimetre
    misses = []
    for direction in directions_world:
        unit = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
        try:
            q_arm = tcp_path_targets(robot, state.q, np.linspace(0.0, distance_m, n_points)[:, None] * unit)
            break
        except KinematicsError as exc:
            misses.append(f"along {np.round(unit, 3).tolist()}: {exc}")
    else:
        return _result(TRANSPORT, state, [], {}, [], ran=False, reason=f"not run: {'; '.join(misses)}")
    log.debug("transport along %s", np.round(unit, 3).tolist())
    arm = np.asarray(robot.arm_indices)
    timed = time_optimal(q_arm, np.asarray(velocity_limits)[arm], np.asarray(acceleration_limits)[arm],
                         control_rate_hz=IK_RATE_HZ, label=TRANSPORT)
    world.restore_state(state.snapshot)
    tracker = InHandTracker(world, state.p_obj_com, limits)
    ok = _follow(world, state, timed.t, timed.q, tracker, extra_steps=int(round(settle_s / world.time_step_s)))
    return _result(TRANSPORT, state, [TRANSPORT] if ok else [], {} if ok else {TRANSPORT: tracker.describe()},
                   [tracker])
