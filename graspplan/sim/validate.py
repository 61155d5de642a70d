"""Physics validation: replay a timed grasp trajectory in pybullet, close, lift, hold, judge.

The arm follows the trajectory with torque-bounded position control at the simulation rate (the
trajectory is resampled to the time step). From the start of the "close" segment the fingers no
longer follow the planned hand values, which stop at the object's surface and would not squeeze:
every closing joint is driven towards its closing limit at its velocity limit, its torque bound
ramping up from a fraction of its effort limit to the full limit at the grasp moment, and keeps
squeezing through the lift and the hold. pybullet ignores URDF mimic
joints, so each coupled joint gets its own target consistent with the coupling (``hand.expand``),
and :class:`~graspplan.sim.bullet_world.BulletWorld` gears the coupled joints together.

The replay has four phases: settle (the object comes to rest on its support, robot at the first
trajectory point), the trajectory up to the end of "close", a grip dwell (the arm waits while the
fingers build up force), the rest of the trajectory (the lift), then a hold. The grasp is judged
between the end of the dwell (the grasp moment) and the end of the hold:

- the object must rise with the hand: at least ``min_lift_fraction`` of the palm's rise;
- it must not slip relative to the palm by more than ``max_slip_m``;
- the hand must still touch it.
"""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass, field, fields

import numpy as np

from graspplan.errors import InputError, RobotError
from graspplan.sim.bullet_world import BulletWorld, WorldParams
from graspplan.tolerances import TOL

log = logging.getLogger(__name__)

CLOSE_SEGMENT = "close"


@dataclass(frozen=True)
class ValidationParams:
    """Settings of :func:`validate_grasp`.

    Attributes:
        world: physics settings (time step, gravity, solver).
        settle_s: time the object gets to come to rest before the robot moves [s].
        grip_dwell_s: pause of the arm after the "close" segment while the fingers squeeze [s].
        hold_s: time the lifted object is held still at the end [s].
        max_slip_m: largest allowed displacement of the object relative to the palm between the
            grasp moment and the end of the hold [m].
        min_lift_fraction: the object must rise by at least this fraction of the palm's rise.
        min_palm_lift_m: a trajectory whose palm rises less than this [m] lifts nothing to judge.
        grip_effort_fraction: finger torque bound as a fraction of the joints' effort limits.
        grip_start_fraction: the finger torque bound starts at this fraction of its full value when
            the "close" segment begins and rises linearly to full at the grasp moment (a squeeze
            ramp): fingers that touch first push the free-standing object only gently until the
            others arrive, instead of tipping it over at full torque.
    """

    world: WorldParams = field(default_factory=WorldParams)
    settle_s: float = 0.25
    grip_dwell_s: float = 0.5
    hold_s: float = 2.0
    max_slip_m: float = 0.01
    min_lift_fraction: float = 0.5
    min_palm_lift_m: float = 0.01
    grip_effort_fraction: float = 1.0
    grip_start_fraction: float = 0.3

    def __post_init__(self):
        source = "ValidationParams"
        for name in ("settle_s", "grip_dwell_s", "hold_s"):
            if not getattr(self, name) >= 0.0:
                raise InputError(f"expected a duration >= 0 s, got {getattr(self, name)!r}", source=source, field=name)
        for name in ("max_slip_m", "min_palm_lift_m", "grip_effort_fraction"):
            if not getattr(self, name) > 0.0:
                raise InputError(f"expected a number > 0, got {getattr(self, name)!r}", source=source, field=name)
        if not 0.0 < self.grip_start_fraction <= 1.0:
            raise InputError(f"expected a fraction in (0, 1], got {self.grip_start_fraction!r}", source=source,
                             field="grip_start_fraction")
        if not 0.0 < self.min_lift_fraction <= 1.0:
            raise InputError(f"expected a fraction in (0, 1], got {self.min_lift_fraction!r}", source=source,
                             field="min_lift_fraction")


@dataclass(frozen=True)
class PhysicsVerdict:
    """The outcome of a physics validation.

    Attributes:
        success: the object rose with the hand, slipped no more than allowed and is still touched.
        reason: why it failed, or "held" on success.
        slip_m: displacement of the object origin in the palm frame from the grasp moment to the
            end of the hold [m].
        lift_height_m: rise of the object origin from its settled pose to the end of the hold [m].
        palm_lift_m: rise of the palm from the grasp moment to the end of the hold [m].
        n_contacts: hand-object contact points at the end of the hold.
        n_touching_links: hand links touching the object at the end of the hold.
        disturbance_m: how far the object moved before the fingers started closing [m] (a
            large value means the approach pushed it).
        simulated_s: simulated time of the whole replay [s].
    """

    success: bool
    reason: str
    slip_m: float
    lift_height_m: float
    palm_lift_m: float
    n_contacts: int
    n_touching_links: int
    disturbance_m: float
    simulated_s: float

    def to_dict(self) -> dict:
        """Plain JSON-ready values (for plan.json and bench tables)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict, *, source=None) -> PhysicsVerdict:
        """Inverse of :meth:`to_dict`; a missing or unknown key raises :class:`InputError`
        naming ``source`` (e.g. the plan.json file)."""
        names = {f.name for f in fields(cls)}
        if not isinstance(data, dict) or set(data) != names:
            got = sorted(data) if isinstance(data, dict) else type(data).__name__
            raise InputError(f"expected keys {sorted(names)}, got {got}", source=source, field="physics")
        return cls(**data)


@dataclass(frozen=True)
class ReplaySchedule:
    """Per-step targets of a replay, one row per simulation step.

    Attributes:
        q_target: (m, n_dof) joint targets [rad or m] (hand joints already squeezing).
        qd_target: (m, n_dof) velocity feed-forward [rad/s or m/s]; 0 while the arm waits.
        start_step: index of the first step after the settle phase (the robot starts moving).
        close_step: index of the first step of the "close" segment.
        grasp_step: index of the last step of the grip dwell (the grasp moment).
        grip_scale: (m,) factor on the finger torque bounds per step (the squeeze ramp): 1 before
            the "close" segment, ``grip_start_fraction`` at its start, rising linearly to 1 at the
            grasp moment.
    """

    q_target: np.ndarray
    qd_target: np.ndarray
    start_step: int
    close_step: int
    grasp_step: int
    grip_scale: np.ndarray


def closing_targets(robot) -> tuple[np.ndarray, np.ndarray]:
    """Which way each hand joint closes, and the limit it closes towards.

    Returns:
        (direction (len(hand_indices),) in {-1, 0, +1}, limit (len(hand_indices),) [rad or m]);
        joints with direction 0 (e.g. a spread) keep their planned value.
    """
    hand = robot.hand
    u_mid = 0.5 * (np.asarray(hand.u_lower, dtype=float) + np.asarray(hand.u_upper, dtype=float))
    u_step = 1e-3 * (np.asarray(hand.u_upper, dtype=float) - np.asarray(hand.u_lower, dtype=float))
    u_close = np.sum([np.asarray(f.closing_direction, dtype=float) for f in hand.fingers], axis=0)
    dq = np.asarray(hand.expand(u_mid + u_step * np.sign(u_close))) - np.asarray(hand.expand(u_mid))
    direction = np.sign(np.where(np.abs(dq) > TOL.zero, dq, 0.0))
    hand_indices = np.asarray(robot.hand_indices)
    lower = np.asarray(robot.lower, dtype=float)[hand_indices]
    upper = np.asarray(robot.upper, dtype=float)[hand_indices]
    return direction, np.where(direction > 0, upper, lower)


def _n_steps(duration_s: float, dt: float) -> int:
    return int(round(duration_s / dt))


def build_schedule(robot, trajectory, params: ValidationParams) -> ReplaySchedule:
    """Resample a timed trajectory to the simulation step and add settle, dwell and hold.

    Args:
        robot: the robot model (``hand_indices``, ``velocity_limits``, limits, ``hand``).
        trajectory: a :class:`graspplan.timing.Trajectory` over ``robot.joint_names`` with a
            "close" segment; it is sampled with its own (cubic Hermite) interpolation.
        params: replay settings.

    Raises:
        InputError: the trajectory has the wrong number of joints or no "close" segment.
    """
    if trajectory.dof != robot.n_dof:
        raise InputError(
            f"has {trajectory.dof} joints, robot '{robot.name}' has {robot.n_dof}", source="validate_grasp",
            field="trajectory.q",
        )
    close = trajectory.segment(CLOSE_SEGMENT)
    t_close_start, t_close_end = float(trajectory.t[close.start]), float(trajectory.t[close.end])
    dt = params.world.time_step_s
    t_end = trajectory.duration
    n_settle = _n_steps(params.settle_s, dt)
    n_dwell = max(_n_steps(params.grip_dwell_s, dt), 1)
    n_hold = _n_steps(params.hold_s, dt)
    before_dwell = np.arange(0.0, t_close_end, dt)
    after_dwell = np.append(np.arange(t_close_end, t_end, dt)[1:], t_end)
    # The trajectory time each step tracks; the arm stands still while settling, dwelling, holding.
    tau = np.concatenate([
        np.zeros(n_settle), before_dwell, np.full(n_dwell, t_close_end), after_dwell, np.full(n_hold, t_end)
    ])
    start_step = n_settle
    close_step = n_settle + int(np.searchsorted(before_dwell, t_close_start))
    grasp_step = n_settle + before_dwell.size + n_dwell - 1
    moving = np.zeros(tau.size, dtype=bool)
    moving[start_step : start_step + before_dwell.size] = True
    moving[grasp_step + 1 : grasp_step + after_dwell.size] = True  # the last sample is at rest
    q_target, qd_target, _ = trajectory.sample(np.minimum(tau, t_end))
    qd_target[~moving] = 0.0

    # Fingers: from the start of "close", ramp each closing joint to its limit at its speed limit.
    hand = np.asarray(robot.hand_indices)
    direction, limit = closing_targets(robot)
    speed = np.asarray(robot.velocity_limits, dtype=float)[hand]
    elapsed = dt * np.arange(tau.size - close_step)[:, None]
    ramp = q_target[close_step, hand] + direction * speed * elapsed
    ramp = np.where(direction > 0, np.minimum(ramp, limit), np.where(direction < 0, np.maximum(ramp, limit), ramp))
    q_target[close_step:, hand] = ramp
    qd_target[close_step:, hand] = 0.0
    grip_scale = np.ones(tau.size)
    n_ramp = grasp_step - close_step
    grip_scale[close_step:grasp_step] = np.linspace(params.grip_start_fraction, 1.0, n_ramp, endpoint=False)
    return ReplaySchedule(q_target, qd_target, start_step, close_step, grasp_step, grip_scale)


def _run(world: BulletWorld, robot, schedule: ReplaySchedule, params: ValidationParams) -> PhysicsVerdict:
    """Run a schedule in a freshly built world and judge the grasp."""
    effort = np.asarray(robot.effort_limits, dtype=float).copy()
    weak = [name for name, limit in zip(robot.joint_names, effort) if not limit > 0.0]
    if weak:
        # a motor with no effort limit would not move its joint at all
        raise RobotError(f"joints {weak} have no positive effort limit to drive them with", field="effort_limits")
    hand = np.asarray(robot.hand_indices)
    effort[hand] *= params.grip_effort_fraction
    world.reset_joints(schedule.q_target[0])
    step_effort = effort.copy()
    for step, (q_target, qd_target) in enumerate(zip(schedule.q_target, schedule.qd_target)):
        step_effort[hand] = effort[hand] * schedule.grip_scale[step]
        if step == schedule.start_step:
            T_world_obj_start = world.object_pose()
        if step == schedule.close_step:
            p_world_obj_close = world.object_pose()[:3, 3]
        world.command(q_target, qd_target, step_effort)
        world.step()
        if step == schedule.grasp_step:
            T_world_palm_grasp = world.palm_pose()
            T_palm_obj_grasp = np.linalg.inv(T_world_palm_grasp) @ world.object_pose()
    T_world_palm_end = world.palm_pose()
    T_world_obj_end = world.object_pose()
    T_palm_obj_end = np.linalg.inv(T_world_palm_end) @ T_world_obj_end
    n_contacts, touching = world.hand_object_contacts()

    slip = float(np.linalg.norm(T_palm_obj_end[:3, 3] - T_palm_obj_grasp[:3, 3]))
    lift = float(T_world_obj_end[2, 3] - T_world_obj_start[2, 3])
    palm_lift = float(T_world_palm_end[2, 3] - T_world_palm_grasp[2, 3])
    disturbance = float(np.linalg.norm(p_world_obj_close - T_world_obj_start[:3, 3]))
    if palm_lift < params.min_palm_lift_m:
        reason = f"the trajectory does not lift the hand (the palm rose {palm_lift:.3f} m)"
    elif lift < params.min_lift_fraction * palm_lift:
        reason = f"object not lifted: its height changed by {lift:+.3f} m while the palm rose {palm_lift:.3f} m"
    elif slip > params.max_slip_m:
        reason = f"object slipped {slip:.3f} m relative to the palm (limit {params.max_slip_m:.3f} m)"
    elif n_contacts == 0:
        reason = "the hand no longer touches the object at the end of the hold"
    else:
        reason = "held"
    success = reason == "held"
    if not success and disturbance > params.max_slip_m:
        reason += f"; the object was pushed {disturbance:.3f} m before the hand closed"
    return PhysicsVerdict(
        success=success,
        reason=reason,
        slip_m=slip,
        lift_height_m=lift,
        palm_lift_m=palm_lift,
        n_contacts=n_contacts,
        n_touching_links=len(touching),
        disturbance_m=disturbance,
        simulated_s=schedule.q_target.shape[0] * params.world.time_step_s,
    )


def validate_grasp(scene, trajectory, *, params: ValidationParams = ValidationParams()) -> PhysicsVerdict:
    """Replay a timed grasp trajectory in pybullet and judge whether the grasp holds.

    Args:
        scene: a :class:`graspplan.scene.Scene` (``robot`` at its base pose, ``target``: the
            object to grasp, ``obstacles``: static objects).
        trajectory: a :class:`graspplan.timing.Trajectory` over ``robot.joint_names`` with a
            "close" segment (the lift follows it).
        params: replay settings and success criteria.

    Returns:
        The verdict; the same inputs always give the same verdict and numbers.

    Raises:
        InputError: the trajectory does not match the robot or has no "close" segment.
    """
    robot = scene.robot
    schedule = build_schedule(robot, trajectory, params)
    with BulletWorld(robot, scene.target, scene.obstacles, params=params.world) as world:
        verdict = _run(world, robot, schedule, params)
    log.info("physics validation: %s (slip %.4f m, lift %.4f m)", verdict.reason, verdict.slip_m, verdict.lift_height_m)
    return verdict
