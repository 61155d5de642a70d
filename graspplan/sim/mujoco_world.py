"""A MuJoCo world holding the robot, the target and the obstacles: the second, independent judge.

The model is the one :func:`graspplan.sim.mjcf.build_mjcf` writes: the same geometry, masses,
friction and effort limits as :class:`~graspplan.sim.bullet_world.BulletWorld`, stepped with
MuJoCo's ``implicitfast`` integrator, elliptic friction cones (Coulomb's circle rather than a
pyramid) and several contact points between convex meshes (MuJoCo's default: a pad lying flat on a
face touches it over an area, not at one point).

The motors are pybullet's ``POSITION_CONTROL`` motors: before each step every motor's reference
velocity is set to ``qd* + kp (q* - q) / dt`` (kp = 0.1, pybullet's default position gain; no
velocity feed-forward for the hand, as in pybullet), and MuJoCo's constraint solver drives the
motor's coordinate at that velocity with a force within the motor's bound (see
:mod:`graspplan.sim.mjcf`). A motor that cannot reach its target pushes with exactly its bound.

Observations (poses, penetrations) are of the current positions: MuJoCo's step advances the
positions after computing their kinematics, so kinematics are recomputed before the first
observation after a step.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import mujoco
import numpy as np

from graspplan.errors import InputError, RobotError, SceneError
from graspplan.sim.mjcf import TARGET_BODY, build_mjcf, robot_body
from graspplan.sim.world import Penetration, PhysicsWorld, WorldParams, actuator_effort_limits

log = logging.getLogger(__name__)

# Relative excess of a commanded hand effort over the motor's limit accepted as rounding.
EFFORT_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class MujocoState:
    """A snapshot of a :class:`MujocoWorld` (see :meth:`MujocoWorld.save_state`).

    Attributes:
        world_id: ``id`` of the world that took it.
        integration: MuJoCo's integration state (time, positions, velocities, applied forces, the
            solver's warm start).
        gravity: (3,) [m/s^2]; hand_effort: (n_actuated,) the hand motors' force bounds [N m or N];
        targets: the motor targets (:meth:`MujocoWorld.command`); pending_force: (3,) [N] the force
            waiting for the next step.
    """

    world_id: int
    integration: np.ndarray
    gravity: np.ndarray
    hand_effort: np.ndarray
    targets: tuple[np.ndarray, np.ndarray]
    pending_force: np.ndarray


class MujocoWorld(PhysicsWorld):
    """The robot (fixed base), the target (free) and the obstacles (static) in MuJoCo.

    Args:
        robot: a :class:`graspplan.robot.RobotModel`.
        target: a :class:`graspplan.scene.SceneObject` with positive mass.
        obstacles: scene objects held fixed in the world.
        params: physics settings (step, gravity, solver iterations).

    Raises:
        SceneError: the target has no positive mass, or MuJoCo cannot compile the scene.
        RobotError: the URDF lacks a joint the robot model names, or has a malformed inertial.

    Attributes:
        robot, params, time_step_s: as given.
        model, data: MuJoCo's ``MjModel`` and ``MjData`` (None once closed).
    """

    def __init__(self, robot, target, obstacles=(), *, params: WorldParams = WorldParams()):
        super().__init__(robot, target, params)
        scene = build_mjcf(robot, target, obstacles, params)
        try:
            self.model = mujoco.MjModel.from_xml_string(scene.xml)
        except ValueError as exc:
            raise SceneError(f"MuJoCo cannot compile the scene: {exc}", field="mujoco") from None
        self.data = mujoco.MjData(self.model)
        m = self.model
        joint_ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) for name in robot.joint_names]
        self._qpos = np.array([m.jnt_qposadr[j] for j in joint_ids], dtype=int)
        self._dof = np.array([m.jnt_dofadr[j] for j in joint_ids], dtype=int)
        motors = (*scene.arm_motors, *scene.hand_motors, *scene.gears)
        self._motor_tendons = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, mo.name) for mo in motors],
                                       dtype=int)
        reference_joints = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, mo.name) for mo in motors]
        self._reference_qpos = np.array([m.jnt_qposadr[j] for j in reference_joints], dtype=int)
        self._reference_dof = np.array([m.jnt_dofadr[j] for j in reference_joints], dtype=int)
        n_arm, n_u = len(scene.arm_motors), len(scene.hand_motors)
        self._hand_tendons = self._motor_tendons[n_arm:n_arm + n_u]
        # MuJoCo scales its solver's tolerance by the mean inertia of all coordinates; the motors'
        # heavy reference coordinates would loosen it by orders of magnitude (the solver then stops
        # early and the fingers jitter), so they are left out of the mean.
        physical = np.setdiff1d(np.arange(m.nv), self._reference_dof)
        m.stat.meaninertia = float(np.mean(m.dof_M0[physical]))
        # the coordinate each motor drives, s = S @ q, and its position gain per second
        column = {name: i for i, name in enumerate(robot.joint_names)}
        self._S = np.zeros((len(motors), robot.n_dof))
        for row, motor in enumerate(motors):
            for joint, coefficient in zip(motor.joints, motor.coefficients):
                self._S[row, column[joint]] = coefficient
        self._rate = np.array([motor.position_gain for motor in motors]) / self.time_step_s
        coupling = np.asarray(robot.hand.coupling, dtype=float)
        self._tendon_per_u = np.sum(coupling * coupling, axis=0)
        self._effort_limits = actuator_effort_limits(robot)
        self._target = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, TARGET_BODY)
        self._links = {name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, robot_body(name))
                       for name in robot.link_names}
        self._labels = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(b)) for b in m.geom_bodyid]
        hand_bodies = {self._links[name] for name in robot.hand.link_names}
        self._hand_link_of_body = {b: name for name, b in self._links.items() if b in hand_bodies}
        self._penetration_pairs = np.array(
            [[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in pair] for pair in scene.penetration_pairs],
            dtype=int).reshape(-1, 2)
        self._pending_force = np.zeros(3)
        self._stale = False
        self._state_size = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_INTEGRATION)
        self._s_target = np.zeros(len(motors))  # gears keep 0
        self._sd_target = np.zeros(len(motors))
        self.reset(robot.q_home)

    # -- lifetime ---------------------------------------------------------------------------------
    def close(self) -> None:
        """Release the model and data (idempotent)."""
        self.model = None
        self.data = None

    # -- robot ------------------------------------------------------------------------------------
    def reset(self, q: np.ndarray) -> None:
        """Teleport the robot to joint values q (n_dof,) [rad or m] at rest; the motors then hold q
        (the arm at its effort limits, the hand actuators at theirs)."""
        q = self.robot.check_q(q)
        robot, d = self.robot, self.data
        d.qpos[self._qpos] = q
        d.qvel[self._dof] = 0.0
        self.command(q[robot.arm_indices], np.zeros(len(robot.arm_indices)),
                     robot.hand.contract(q[robot.hand_indices]), self._effort_limits)
        mujoco.mj_forward(self.model, d)
        self._stale = False

    def command(self, q_arm: np.ndarray, qd_arm: np.ndarray, u_hand: np.ndarray, u_effort: np.ndarray) -> None:
        """Motor targets until the next call (see :meth:`PhysicsWorld.command`).

        Raises:
            InputError: a wrong shape, a value that is not finite, or a hand effort below 0 or above
                :func:`~graspplan.sim.world.actuator_effort_limits`.
        """
        n_arm, n_u = len(self.robot.arm_indices), self.robot.hand.n_actuated
        q_arm = _check_vector(q_arm, n_arm, "q_arm")
        qd_arm = _check_vector(qd_arm, n_arm, "qd_arm")
        u_hand = _check_vector(u_hand, n_u, "u_hand")
        u_effort = _check_vector(u_effort, n_u, "u_effort")
        limit = self._effort_limits
        if np.any(u_effort < 0.0) or np.any(u_effort > limit * (1.0 + EFFORT_RTOL)):
            raise InputError(f"expected hand efforts within [0, {limit.tolist()}], got {u_effort.tolist()}",
                             source="MujocoWorld.command", field="u_effort")
        self._s_target[:n_arm] = q_arm
        self._s_target[n_arm:n_arm + n_u] = self._tendon_per_u * u_hand
        self._sd_target[:n_arm] = qd_arm
        self.model.tendon_frictionloss[self._hand_tendons] = np.minimum(u_effort, limit)

    def joint_positions(self) -> np.ndarray:
        """Current joint values (n_dof,) in ``robot.joint_names`` order."""
        return self.data.qpos[self._qpos].copy()

    # -- stepping and disturbances -----------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """Advance the simulation by n time steps."""
        m, d = self.model, self.data
        for _ in range(int(n)):
            # pybullet's motor: target velocity qd* + kp (q* - q) / dt for the coordinate s = S q
            s = self._S @ d.qpos[self._qpos]
            d.qvel[self._reference_dof] = self._sd_target + self._rate * (self._s_target - s)
            d.qpos[self._reference_qpos] = 0.0
            d.xfrc_applied[self._target, :3] = self._pending_force
            mujoco.mj_step(m, d)
            if self._pending_force.any():
                self._pending_force = np.zeros(3)
                d.xfrc_applied[self._target, :3] = 0.0
            self._stale = True

    def set_gravity(self, g_world: np.ndarray) -> None:
        """Gravity (3,) [m/s^2] in the world frame, for every body."""
        self.model.opt.gravity[:] = _check_vector(g_world, 3, "g_world")

    def apply_object_force(self, f_world: np.ndarray) -> None:
        """A force (3,) [N] through the target's centre of mass during the next step only."""
        self._pending_force = _check_vector(f_world, 3, "f_world").copy()

    def save_state(self) -> MujocoState:
        """A snapshot of the whole simulation (state, motor targets and bounds, gravity, a pending
        force)."""
        integration = np.empty(self._state_size)
        mujoco.mj_getState(self.model, self.data, integration, mujoco.mjtState.mjSTATE_INTEGRATION)
        return MujocoState(id(self), integration, self.model.opt.gravity.copy(),
                           self.model.tendon_frictionloss[self._hand_tendons].copy(),
                           (self._s_target.copy(), self._sd_target.copy()), self._pending_force.copy())

    def restore_state(self, state: MujocoState) -> None:
        """Return to a snapshot taken by :meth:`save_state` of this world."""
        if not isinstance(state, MujocoState) or state.world_id != id(self):
            raise InputError("not a snapshot of this world", source="MujocoWorld.restore_state", field="state")
        m, d = self.model, self.data
        mujoco.mj_setState(m, d, state.integration, mujoco.mjtState.mjSTATE_INTEGRATION)
        m.opt.gravity[:] = state.gravity
        m.tendon_frictionloss[self._hand_tendons] = state.hand_effort
        self._s_target, self._sd_target = (target.copy() for target in state.targets)
        self._pending_force = state.pending_force.copy()
        mujoco.mj_forward(m, d)
        self._stale = False

    # -- observations -----------------------------------------------------------------------------
    def _sync(self) -> None:
        if self._stale:
            mujoco.mj_kinematics(self.model, self.data)
            self._stale = False

    def _body_pose(self, body: int) -> np.ndarray:
        self._sync()
        T = np.eye(4)
        T[:3, :3] = self.data.xmat[body].reshape(3, 3)
        T[:3, 3] = self.data.xpos[body]
        return T

    def object_pose(self) -> np.ndarray:
        """T_world_obj (4, 4) of the target's object frame."""
        return self._body_pose(self._target)

    def link_pose(self, link: str) -> np.ndarray:
        """T_world_link (4, 4) of a robot link's URDF frame.

        Raises:
            RobotError: an unknown link (the message lists the links).
        """
        if link not in self._links:
            raise RobotError(f"unknown link {link!r}; links: {', '.join(self._links)}", field="link")
        return self._body_pose(self._links[link])

    def hand_object_contacts(self) -> tuple[int, frozenset[str]]:
        """(number of contact points between hand links and the target, names of the touching hand
        links), from the contacts of the last step."""
        d, m = self.data, self.model
        n = d.ncon
        bodies = m.geom_bodyid[np.stack([d.contact.geom1[:n], d.contact.geom2[:n]], axis=1)].reshape(-1, 2)
        links = []
        for a, b in bodies:
            if b == self._target and a in self._hand_link_of_body:
                links.append(self._hand_link_of_body[a])
            elif a == self._target and b in self._hand_link_of_body:
                links.append(self._hand_link_of_body[b])
        return len(links), frozenset(links)

    def penetrations(self, tolerance_m: float) -> tuple[Penetration, ...]:
        """Pairs closer than ``-tolerance_m`` [m] (see :meth:`PhysicsWorld.penetrations`), each body
        pair once with its deepest signed distance, the deepest pair first."""
        if not tolerance_m >= 0.0:
            raise InputError(f"expected a tolerance >= 0 m, got {tolerance_m!r}", source="MujocoWorld.penetrations",
                             field="tolerance_m")
        self._sync()
        m, d = self.model, self.data
        deepest: dict[tuple[str, str], float] = {}
        for g1, g2 in self._penetration_pairs:
            distance = mujoco.mj_geomDistance(m, d, int(g1), int(g2), 0.0, None)
            if distance < -tolerance_m:
                key = (self._labels[g1], self._labels[g2])
                deepest[key] = min(distance, deepest.get(key, np.inf))
        found = [Penetration(a, b, float(distance)) for (a, b), distance in deepest.items()]
        return tuple(sorted(found, key=lambda p: p.distance_m))


def _check_vector(values, n: int, field: str) -> np.ndarray:
    """A finite float vector of n entries; InputError naming the field otherwise."""
    v = np.asarray(values, dtype=float)
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise InputError(f"expected {n} finite values, got shape {v.shape}", source="MujocoWorld", field=field)
    return v
