"""The physics verdict: run a timed grasp plan in a physics engine and judge, strictly, whether the
grasp holds.

The protocol talks to the engine only through :class:`~graspplan.sim.world.PhysicsWorld`, so the
same rules judge in pybullet (the default) and in MuJoCo. The rules, in the order they apply:

1. **The plan matches the scene** (bad input otherwise, :class:`InputError` naming the field): the
   trajectory has the robot's joints, every sample lies within the joint limits, its hand joints
   follow the hand's coupling (q_hand = coupling u), and its first sample is the scene's start
   configuration (the arm exactly, the hand in the start's values or in one of the hand's
   pre-shapes, which the planner may put it in before it moves). A plan that starts elsewhere
   would be judged from a state the robot is not in.
2. **No penetration before anything moves**: with the robot at the first sample and the object as
   placed, the engine's closest points between robot and object, robot and obstacles, object and
   obstacles, and between hand links not joined by a joint, must be above ``-penetration_tol_m``
   (1 mm: resting contact and mesh tessellation stay well inside it; a finger inside the object
   does not, and the engine would fling the object out at the first step, so the rest of the run
   would judge nothing the plan did).
3. **No push before closing**: from the end of the settle phase to the start of "close", the
   object's centre of mass must move no more than ``max_push_m`` (5 mm) and the object turn no
   more than ``max_push_deg`` (5 deg). A hand that shoves the object while approaching grasps it
   somewhere the plan did not compute; a grasp that then holds anyway is luck, not a plan.
4. **The plan is what runs** (:mod:`graspplan.sim.schedule`): the arm follows the samples with
   torque-limited position control; the hand follows the plan's own actuated coordinates, one motor
   per actuator, holding the pre-shape at the motors' effort limits until "close" and from then on
   bounded by the squeeze effort (default: ``squeeze_effort_fraction`` of
   :func:`~graspplan.sim.world.actuator_effort_limits`; or the efforts the caller passes, e.g. the
   torques J^T f a grasp needs), its target a bounded overshoot past the plan's closed values,
   until its fingers meet the object at or after the end of "close", if the plan closes it: from
   then on each finger squeezes with one actuator (closes on at its effort bound) and its other
   closing actuators hold the plan's closed values at their limits; actuators the plan does not
   close hold their values at their limits. A plan whose "close" closes no finger never squeezes
   the object.
5. **No penetration at the grasp moment** (the end of the grip dwell), as in rule 2 but for what the
   arm forces: the palm or an arm link in the object, any robot link in an obstacle, the object
   pressed into an obstacle. Those mean the plan's grasp is not where it says (the engine resolves
   the overlap with forces the hand cannot really apply). Fingers on the object and fingers on
   each other are left out: there the engine's contact gives a little under the squeeze, a
   finger's bounded effort cannot drive it deep, and a plan's finger inside the object shows at
   rule 2 or pushes the object (rule 3).
6. **The hand lifts**: the palm must rise at least ``min_palm_lift_m`` (1 cm) from the grasp moment
   to the end of the trajectory, or there is no lift to judge.
7. **lift_hold**: from the grasp moment through the lift and a hold of ``hold_s`` (2 s) with the arm
   still, at every step the object stays within ``lift_limits`` of its pose in the palm frame at
   the grasp moment (1 cm, 10 deg: about a fingertip's width; 10 deg turns a point 5 cm from the
   centre of mass by about 1 cm, so neither allows the contacts to wander off the planned ones),
   and the hand still touches it at the end.
8. **gravity_6dir** (the protocol of DexGraspNet and BODex): from the state after the lift, with
   gravity off and the arm holding still, a force m g through the object's centre of mass along
   each of -z, +z, +x, -x, +y, -y of the world in turn, ``gravity_s`` (1 s) each, each direction from
   the same state; held when the object stays within ``disturbed_limits`` (2 cm, 15 deg: looser
   than lift_hold, because these loads, as large as the weight, come from directions the grasp was
   not planned against, and some settling in the hand before it holds is no failure) of its
   in-hand pose at the test's start in every direction.
9. **held** = rules 2-8 pass: lift_hold and gravity_6dir hold. shake and transport are reported
   beside it.
10. **shake**: from the state after the lift, the palm moved +-``shake_amplitude_m`` (5 cm) along each
    world axis at ``shake_frequency_hz`` (2 Hz) for ``shake_s`` (1 s) through the arm's inverse
    kinematics and torque-limited motors, each axis from the same state; judged as rule 8.
11. **transport**: from the state after the lift, the tcp moved ``transport_distance_m`` (30 cm) in a
    straight line back along the grasp's approach direction (the way the hand came in, free of
    obstacles at least over the approach), or straight up when the arm cannot follow that line
    (a side grasp close to the robot's base), timed within the plan's velocity and acceleration
    limits, then held for ``transport_settle_s``; judged as rule 8.
12. **Robustness** (:mod:`graspplan.sim.trials`): ``trials`` N >= 1 runs: the nominal one and N - 1 with
    the object shifted +-5 mm, turned +-5 deg, its friction scaled by 0.7..1.0 and its mass by
    1.0..1.5, drawn from the seed; the robust hold rate is the share of the perturbed runs held (rules
    2-9; shake and transport do not decide ``held`` and are not rerun).

Hold tests 8, 10 and 11 run only when the object is still in the hand after the lift (rule 7 has
not failed during the lift; otherwise they are reported as not run); an earlier failure (rules 2,
3, 5, 6) ends the run.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np

from graspplan.errors import InputError
from graspplan.scene.geometry import MESH_COLLISION_MARGIN_M
from graspplan.sim.engines import DEFAULT_ENGINE, check_engine, world_class
from graspplan.sim.hold_tests import (
    HeldState,
    InHandLimits,
    InHandTracker,
    gravity_6dir,
    pose_change,
    shake,
    transport,
)
from graspplan.sim.drive import ScheduleDriver
from graspplan.sim.schedule import ReplaySchedule, build_schedule, n_steps
from graspplan.sim.trials import PerturbationRanges, draw_trials
from graspplan.sim.verdict import (
    GRAVITY_6DIR,
    HELD,
    LIFT_HOLD,
    SHAKE,
    TRANSPORT,
    HoldTest,
    PhysicsVerdict,
    Trial,
    penetration_summary,
)
from graspplan.sim.world import WorldParams, actuator_effort_limits

log = logging.getLogger(__name__)

UP = np.array([0.0, 0.0, 1.0])
# A sample may exceed a joint limit by this much [rad or m] (timing rounding), or the coupling.
JOINT_TOL = 1e-6


@dataclass(frozen=True)
class ValidationParams:
    """Settings of :func:`validate_grasp` (the rule numbers are the module docstring's).

    Attributes:
        world: physics settings (time step, gravity, solver).
        engine: "pybullet" or "mujoco".
        settle_s: time the object gets to come to rest before the robot moves [s].
        grip_dwell_s: pause of the arm after the "close" segment while the fingers squeeze [s].
        squeeze_effort_fraction: default squeeze effort as a fraction of the actuators' effort limits.
        squeeze_start_fraction: the hand effort at the start of "close" as a fraction of the
            squeeze effort, rising linearly to 1 at the grasp moment (the squeeze ramp).
        overshoot_fraction: how far past the plan's closed values each closing actuator's target
            runs, as a fraction of its range (rule 4): 0.5% is 0.012 rad of a Barrett flexion (about
            1.5 mm at its fingertip) and 0.2 mm of a Panda jaw, past the contact the plan computed
            (so the motor squeezes at its effort bound), never enough to reach an object the plan's
            fingers stopped short of (the three-finger hand's pre-shapes often stop 0.02-0.08 rad
            from the object: a 5% overshoot let a plan that never closed its fingers hold the mug).
        penetration_tol_m: rules 2 and 5 [m].
        max_push_m, max_push_deg: rule 3 [m], [deg].
        min_palm_lift_m: rule 6 [m].
        hold_s: rule 7's hold [s].
        lift_limits: rule 7.
        gravity_s: rule 8, per direction [s].
        disturbed_limits: rules 8, 10, 11.
        shake_amplitude_m, shake_frequency_hz, shake_s: rule 10 [m], [Hz], [s].
        transport_distance_m, transport_settle_s: rule 11 [m], [s].
        velocity_scale, acceleration_scale: the plan's fractions of the robot's joint velocity and
            acceleration limits (rule 11 moves at them), in (0, 1].
        perturbations: rule 12's ranges.
    """

    world: WorldParams = field(default_factory=WorldParams)
    engine: str = DEFAULT_ENGINE
    settle_s: float = 0.25
    grip_dwell_s: float = 0.5
    squeeze_effort_fraction: float = 1.0
    squeeze_start_fraction: float = 0.3
    overshoot_fraction: float = 0.005
    penetration_tol_m: float = 0.001
    max_push_m: float = 0.005
    max_push_deg: float = 5.0
    min_palm_lift_m: float = 0.01
    hold_s: float = 2.0
    lift_limits: InHandLimits = InHandLimits(0.01, 10.0)
    gravity_s: float = 1.0
    disturbed_limits: InHandLimits = InHandLimits(0.02, 15.0)
    shake_amplitude_m: float = 0.05
    shake_frequency_hz: float = 2.0
    shake_s: float = 1.0
    transport_distance_m: float = 0.3
    transport_settle_s: float = 0.5
    velocity_scale: float = 1.0
    acceleration_scale: float = 1.0
    perturbations: PerturbationRanges = field(default_factory=PerturbationRanges)

    def __post_init__(self):
        source = "ValidationParams"
        check_engine(self.engine, source=source)
        for name in ("settle_s", "grip_dwell_s", "hold_s", "transport_settle_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise InputError(f"expected a duration >= 0 s, got {value!r}", source=source, field=name)
        for name in ("penetration_tol_m", "max_push_m", "max_push_deg", "min_palm_lift_m", "gravity_s",
                     "shake_amplitude_m", "shake_frequency_hz", "shake_s", "transport_distance_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise InputError(f"expected a finite number > 0, got {value!r}", source=source, field=name)
        for name in ("squeeze_effort_fraction", "squeeze_start_fraction", "velocity_scale", "acceleration_scale"):
            value = getattr(self, name)
            if not 0.0 < value <= 1.0:
                raise InputError(f"expected a fraction in (0, 1], got {value!r}", source=source, field=name)
        if not 0.0 <= self.overshoot_fraction <= 1.0:
            raise InputError(f"expected a fraction in [0, 1], got {self.overshoot_fraction!r}", source=source,
                             field="overshoot_fraction")


# -- rule 1 -------------------------------------------------------------------------------------------

def check_plan(scene, trajectory, source=None) -> None:
    """Rule 1: InputError (naming ``source``, the plan's file, and the field ``trajectory.q[i]``)
    when the trajectory does not belong to the scene's robot and start, leaves the joint limits or
    breaks the hand's coupling."""
    robot = scene.robot
    source = source or "validate_grasp"
    if trajectory.dof != robot.n_dof:
        raise InputError(f"has {trajectory.dof} joints, robot '{robot.name}' has {robot.n_dof}", source=source,
                         field="trajectory.q")
    q = trajectory.q
    lower, upper = np.asarray(robot.lower), np.asarray(robot.upper)
    outside = (q < lower - JOINT_TOL) | (q > upper + JOINT_TOL)
    if np.any(outside):
        i, j = (int(v) for v in np.argwhere(outside)[0])
        raise InputError(f"joint {robot.joint_names[j]} = {q[i, j]:.6g} is outside its limits "
                         f"[{lower[j]:.6g}, {upper[j]:.6g}] at t = {trajectory.t[i]:.3f} s", source=source,
                         field=f"trajectory.q[{i}]")
    hand = robot.hand
    coupling = np.asarray(hand.coupling, dtype=float)
    q_hand = q[:, np.asarray(robot.hand_indices)]
    residual = np.abs(q_hand - np.linalg.lstsq(coupling, q_hand.T, rcond=None)[0].T @ coupling.T).max(axis=1)
    if np.any(residual > JOINT_TOL):
        i = int(np.argmax(residual > JOINT_TOL))
        raise InputError(f"the hand joints break the hand's coupling by {residual[i]:.3g} at t = "
                         f"{trajectory.t[i]:.3f} s (q_hand must be coupling @ u)", source=source,
                         field=f"trajectory.q[{i}]")
    start = np.asarray(scene.q_start, dtype=float)
    arm = np.asarray(robot.arm_indices)
    arm_error = np.abs(q[0, arm] - start[arm])
    if np.any(arm_error > JOINT_TOL):
        j = int(np.argmax(arm_error))
        raise InputError(f"the trajectory does not start at the scene's start configuration: joint "
                         f"{robot.joint_names[arm[j]]} is {q[0, arm[j]]:.6g}, the scene starts at {start[arm[j]]:.6g} "
                         f"(a plan for another scene or robot?)", source=source, field="trajectory.q[0]")
    allowed = [start[np.asarray(robot.hand_indices)]] + [hand.expand(u) for u in hand.preshapes.values()]
    if not any(np.all(np.abs(q_hand[0] - q_allowed) <= JOINT_TOL) for q_allowed in allowed):
        raise InputError("the trajectory does not start at the scene's start configuration: the hand is neither "
                         f"as in the scene's start nor in a pre-shape ({', '.join(hand.preshapes)})", source=source,
                         field="trajectory.q[0]")


def squeeze_efforts(robot, params: ValidationParams, squeeze_effort=None) -> np.ndarray:
    """(n_actuated,) the squeeze effort of each hand actuator [N m or N] (rule 4): the caller's,
    or ``params.squeeze_effort_fraction`` of the actuators' effort limits."""
    limits = actuator_effort_limits(robot)
    if squeeze_effort is None:
        return params.squeeze_effort_fraction * limits
    effort = np.asarray(squeeze_effort, dtype=float)
    if effort.shape != limits.shape or not np.all(np.isfinite(effort)) or np.any(effort <= 0.0) \
            or np.any(effort > limits * (1.0 + 1e-9)):
        raise InputError(f"expected {limits.size} efforts in (0, {np.round(limits, 4).tolist()}], got "
                         f"{np.asarray(squeeze_effort).tolist()}", source="validate_grasp", field="squeeze_effort")
    return effort


# -- one run --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _RunSetup:
    """Everything a run needs that does not depend on the trial."""

    scene: object
    trajectory: object
    schedule: ReplaySchedule
    params: ValidationParams
    effort: np.ndarray
    approach_world: np.ndarray  # (3,) the tcp approach axis at the grasp moment


def _verdict(setup: _RunSetup, reason: str, *, penetration=(), push=(0.0, 0.0), lift=(0.0, 0.0), contacts=(0, 0),
             tests=(), moments=(), simulated_s=0.0, success=False) -> PhysicsVerdict:
    depth, pair = penetration_summary(tuple(penetration))
    return PhysicsVerdict(success=success, reason=reason, engine=setup.params.engine, penetration_m=depth,
                          penetration=pair, push_m=push[0], push_deg=push[1], lift_height_m=lift[0],
                          palm_lift_m=lift[1], n_contacts=contacts[0], n_touching_links=contacts[1],
                          tests=tuple(tests), moments=tuple(moments), simulated_s=simulated_s)


def _penetration_reason(found, when: str, tol: float, hint: str = "") -> str:
    deepest = found[0]
    return (f"penetration {when}: {deepest.body_a} / {deepest.body_b} overlap by {-deepest.distance_m * 1000:.1f} mm "
            f"(tolerance {tol * 1000:.1f} mm){hint}")


def _margin_hint(found, target, engine: str) -> str:
    """For a mesh target overlapping an obstacle before anything moves: why (the scene's fault, not
    the plan's; the scene loader warns about it too, :mod:`graspplan.scene.scene`)."""
    deepest = found[0]
    if engine != "pybullet" or target.primitive is not None or deepest.body_a != "target" \
            or not deepest.body_b.startswith("obstacle:"):
        return ""
    margin_mm = MESH_COLLISION_MARGIN_M * 1000
    return (f"; pybullet grows a mesh by its {margin_mm:.0f} mm collision margin, so a mesh target must stand "
            f"{margin_mm:.0f} mm clear of its support")


def _finger_contact(penetration, fingers: frozenset[str]) -> bool:
    """A finger link on the object or on another robot link (left out of rule 5)."""
    a, b = penetration.body_a, penetration.body_b
    on_finger = a in fingers or b in fingers
    return on_finger and (b == "target" or a == "target" or (a.startswith("robot:") and b.startswith("robot:")))


def _run(setup: _RunSetup, target, *, full: bool, wall: dict[str, float] | None = None) -> PhysicsVerdict:
    """One run of the protocol (rules 2-11) with ``target`` as the object; ``wall`` (if given)
    receives the wall-clock seconds of the run up to the lift ("plan") and of each hold test."""
    wall = {} if wall is None else wall
    clock = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        wall[name] = now - clock
        clock = now

    scene, schedule, params = setup.scene, setup.schedule, setup.params
    robot = scene.robot
    fingers = frozenset(f"robot:{link}" for finger in robot.hand.fingers for link in finger.link_names)
    dt = params.world.time_step_s
    p_obj_com = np.asarray(target.center_of_mass, dtype=float)
    tol = params.penetration_tol_m
    moments = [("settle", 0.0), ("trajectory", schedule.start_step * dt), ("close", schedule.close_step * dt),
               ("grasp", (schedule.grasp_step + 1) * dt)]
    with world_class(params.engine)(robot, target, scene.obstacles, params=params.world) as world:
        world.reset(setup.trajectory.q[0])
        found = world.penetrations(tol)  # rule 2
        if found:
            hint = _margin_hint(found, target, params.engine)
            reason = _penetration_reason(found, "before anything moves", tol, hint)
            return _verdict(setup, reason, penetration=found,
                            moments=moments[:1])
        push = (0.0, 0.0)
        driver = ScheduleDriver(world, robot, schedule, setup.effort)
        for step in range(schedule.grasp_step + 1):
            if step == schedule.start_step:
                T_world_obj_settled = world.object_pose()
            driver.command(step)
            world.step()
            if schedule.start_step <= step < schedule.close_step:
                change = pose_change(T_world_obj_settled, world.object_pose(), p_obj_com)
                push = (max(push[0], change[0]), max(push[1], change[1]))
            if step == schedule.close_step - 1 and (push[0] > params.max_push_m or push[1] > params.max_push_deg):
                return _verdict(setup, f"pushed before closing: the object moved {push[0] * 1000:.1f} mm / "
                                f"{push[1]:.1f} deg before the fingers closed (limits {params.max_push_m * 1000:.0f} mm "
                                f"/ {params.max_push_deg:.0f} deg)", push=push, moments=moments[:3],
                                simulated_s=(step + 1) * dt)
        found = tuple(p for p in world.penetrations(tol) if not _finger_contact(p, fingers))  # rule 5
        if found:
            return _verdict(setup, _penetration_reason(found, "at the grasp moment", tol), penetration=found,
                            push=push, moments=moments, simulated_s=(schedule.grasp_step + 1) * dt)
        T_world_palm_grasp = world.palm_pose()
        lift_tracker = InHandTracker(world, p_obj_com, params.lift_limits)
        for step in range(schedule.grasp_step + 1, schedule.n_steps):
            driver.command(step)
            world.step()
            lift_tracker.observe()
        t_lifted = schedule.n_steps * dt
        palm_lift = float(world.palm_pose()[2, 3] - T_world_palm_grasp[2, 3])
        lift = (float(world.object_pose()[2, 3] - T_world_obj_settled[2, 3]), palm_lift)
        if palm_lift < params.min_palm_lift_m:  # rule 6
            return _verdict(setup, f"no lift: the palm rose {palm_lift * 1000:.1f} mm (at least "
                            f"{params.min_palm_lift_m * 1000:.0f} mm needed)", push=push, lift=lift, moments=moments,
                            simulated_s=t_lifted)
        state = HeldState(world.save_state(), t_lifted, setup.trajectory.q[-1], *driver.held_hand(), p_obj_com,
                          float(target.mass))
        in_hand_after_lift = lift_tracker.within()
        lap("plan")
        tests = [_lift_hold(world, state, lift_tracker, params)]  # rule 7
        lap(LIFT_HOLD)
        contacts = world.hand_object_contacts()
        contacts = (contacts[0], len(contacts[1]))
        if in_hand_after_lift:
            tests.append(gravity_6dir(world, state, g_mps2=params.world.gravity_mps2, duration_s=params.gravity_s,
                                      limits=params.disturbed_limits))  # rule 8
            lap(GRAVITY_6DIR)
            if full:
                tests.append(shake(world, state, robot, amplitude_m=params.shake_amplitude_m,
                                   frequency_hz=params.shake_frequency_hz, duration_s=params.shake_s,
                                   limits=params.disturbed_limits))  # rule 10
                lap(SHAKE)
                velocity = np.asarray(robot.velocity_limits, dtype=float) * params.velocity_scale
                acceleration = np.asarray(robot.acceleration_limits, dtype=float) * params.acceleration_scale
                tests.append(transport(world, state, robot, directions_world=(-setup.approach_world, UP),
                                       distance_m=params.transport_distance_m, velocity_limits=velocity,
                                       acceleration_limits=acceleration, settle_s=params.transport_settle_s,
                                       limits=params.disturbed_limits))  # rule 11
                lap(TRANSPORT)
        else:
            why = f"not run: the object was not held through the lift ({lift_tracker.describe()})"
            tests += [HoldTest(name=name, ran=False, held=False, reason=why, t_start_s=t_lifted, simulated_s=0.0,
                               worst_slip_m=0.0, worst_rotation_deg=0.0, parts=0, parts_held=0)
                      for name in ((GRAVITY_6DIR, SHAKE, TRANSPORT) if full else (GRAVITY_6DIR,))]
    clock, timed = t_lifted, []
    for test in tests:  # one after the other on the verdict's clock, each from the state after the lift
        timed.append(dataclasses.replace(test, t_start_s=clock))
        clock += test.simulated_s
    failed = [t for t in timed if t.name in (LIFT_HOLD, GRAVITY_6DIR) and not t.held]  # rule 9
    reason = HELD if not failed else f"{failed[0].name}: {failed[0].reason}"
    moments += [(t.name, t.t_start_s) for t in timed]
    return _verdict(setup, reason, push=push, lift=lift, contacts=contacts, tests=timed, moments=moments,
                    simulated_s=clock, success=not failed)


def _lift_hold(world, state: HeldState, tracker: InHandTracker, params: ValidationParams) -> HoldTest:
    """Rule 7: the lift's tracker, continued through the hold with the arm still."""
    n_hold = n_steps(params.hold_s, world.time_step_s)
    held = tracker.within()
    n_lift = tracker.steps
    for _ in range(n_hold):
        if not held:
            break
        world.step()
        held = tracker.observe()
    n_contacts, _ = world.hand_object_contacts()
    if not held:
        reason = tracker.describe()
    elif n_contacts == 0:
        reason, held = "the hand no longer touches the object at the end of the hold", False
    else:
        reason = HELD
    return HoldTest(name=LIFT_HOLD, ran=True, held=held, reason=reason, t_start_s=state.t_s,
                    simulated_s=(tracker.steps - n_lift) * world.time_step_s, worst_slip_m=tracker.worst_slip_m,
                    worst_rotation_deg=tracker.worst_rotation_deg, parts=1, parts_held=int(held),
                    failed_parts=() if held else (LIFT_HOLD,))


# -- the verdict --------------------------------------------------------------------------------------

def replay_schedule(robot, trajectory, params: ValidationParams) -> ReplaySchedule:
    """The per-step targets the verdict replays ``trajectory`` with (:func:`build_schedule` at the
    params' time step, settle, grip dwell, overshoot and squeeze ramp)."""
    return build_schedule(robot, trajectory, dt=params.world.time_step_s, settle_s=params.settle_s,
                          grip_dwell_s=params.grip_dwell_s, overshoot_fraction=params.overshoot_fraction,
                          squeeze_start_fraction=params.squeeze_start_fraction)


def _setup(scene, trajectory, params: ValidationParams, squeeze_effort, source) -> _RunSetup:
    check_plan(scene, trajectory, source)
    robot = scene.robot
    schedule = replay_schedule(robot, trajectory, params)
    q_grasp = trajectory.q[trajectory.segment("close").end]
    return _RunSetup(scene, trajectory, schedule, params, squeeze_efforts(robot, params, squeeze_effort),
                     robot.tool_pose(q_grasp)[:3, 2])


def profile_grasp(scene, trajectory, *, params: ValidationParams = ValidationParams()) -> tuple[PhysicsVerdict, dict]:
    """The nominal verdict of :func:`validate_grasp` and the wall-clock seconds of its parts: the
    run up to the lift ("plan", the engine's set-up included) and each hold test run (by name).
    For benchmarks (experiments/bench_physics.py)."""
    wall: dict[str, float] = {}
    verdict = _run(_setup(scene, trajectory, params, None, None), scene.target, full=True, wall=wall)
    return verdict, wall


def validate_grasp(scene, trajectory, *, params: ValidationParams = ValidationParams(), squeeze_effort=None,
                   trials: int = 1, seed: int = 0, source=None) -> PhysicsVerdict:
    """Run a timed grasp plan in physics and judge whether the grasp holds (the module's rules).

    Args:
        scene: a :class:`graspplan.scene.Scene` (``robot`` at its base pose, ``target``: the
            object to grasp, ``obstacles``: static objects, ``q_start``).
        trajectory: a :class:`graspplan.timing.Trajectory` over ``robot.joint_names`` with a
            "close" segment (the lift follows it).
        params: protocol settings and limits.
        squeeze_effort: (n_actuated,) the effort each hand actuator squeezes with [N m or N], at
            most :func:`~graspplan.sim.world.actuator_effort_limits`; None: the params' fraction of
            those limits.
        trials: N >= 1 runs, the nominal one and N - 1 perturbed (rule 12).
        seed: seeds the perturbations.
        source: where the trajectory came from (e.g. its plan.json), for rule 1's messages.

    Returns:
        The nominal run's verdict with the perturbed trials; the same inputs always give the same
        verdict and numbers.

    Raises:
        InputError: rule 1, a malformed squeeze effort, ``trials`` < 1, an unknown engine.
    """
    if isinstance(trials, bool) or not isinstance(trials, (int, np.integer)) or trials < 1:
        raise InputError(f"expected an integer >= 1, got {trials!r}", source="validate_grasp", field="trials")
    setup = _setup(scene, trajectory, params, squeeze_effort, source)
    verdict = _run(setup, scene.target, full=True)
    runs = []
    for perturbation, target in draw_trials(scene, trials - 1, np.random.default_rng(seed), params.perturbations):
        outcome = _run(setup, target, full=False)
        runs.append(Trial(outcome.success, outcome.reason, perturbation.shift_m, perturbation.turn_deg,
                          perturbation.friction_scale, perturbation.mass_scale))
    verdict = dataclasses.replace(verdict, trials=tuple(runs))
    log.info("physics verdict (%s): %s; robust %s", params.engine, verdict.reason,
             "n/a" if verdict.robust_hold_rate is None else f"{verdict.robust_hold_rate:.0%}")
    return verdict
