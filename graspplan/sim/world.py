"""What a physics engine must offer the grasp verdict: one interface, two engines (pybullet, MuJoCo).

The verdict protocol (:mod:`graspplan.sim.validate`) talks to the world only through
:class:`PhysicsWorld`, so the same protocol runs in :class:`~graspplan.sim.bullet_world.BulletWorld`
and in :class:`~graspplan.sim.mujoco_world.MujocoWorld`, built from the same geometry, masses,
friction and effort limits. A world holds the robot (fixed base at ``robot.T_world_base``), the
target (dynamic, ``target.mass``) and the obstacles (static).

Actuation is the hardware's: the arm has one position-controlled motor per joint bounded by the
joint's effort limit; the hand has one motor per actuated coordinate u_k of the hand spec, and the
joints an actuator moves follow it through the coupling (``q_hand = hand.coupling @ u``), as a
BH8's single motor per finger drives both its links. :func:`actuator_effort_limits` says what each
hand motor can give.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np

from graspplan.errors import InputError, SceneError


@dataclass(frozen=True)
class WorldParams:
    """Physics settings of a world, the same for every engine.

    Attributes:
        time_step_s: simulation step [s] (240 Hz is pybullet's tuned default).
        gravity_mps2: magnitude of gravity along -z [m/s^2].
        solver_iterations: constraint solver iterations per step.
    """

    time_step_s: float = 1.0 / 240.0
    gravity_mps2: float = 9.81
    solver_iterations: int = 50

    def __post_init__(self):
        if not self.time_step_s > 0.0:
            raise InputError(f"expected a step > 0 s, got {self.time_step_s!r}", source="WorldParams",
                             field="time_step_s")
        if not self.solver_iterations >= 1:
            raise InputError(f"expected at least 1 iteration, got {self.solver_iterations!r}", source="WorldParams",
                             field="solver_iterations")


@dataclass(frozen=True)
class Penetration:
    """Two bodies closer than allowed.

    Attributes:
        body_a, body_b: what touches: ``"robot:<link>"``, ``"target"`` or ``"obstacle:<name>"``.
        distance_m: signed distance of the closest points [m]; negative when they overlap.
    """

    body_a: str
    body_b: str
    distance_m: float


def actuator_effort_limits(robot) -> np.ndarray:
    """(n_actuated,) the largest generalised force of each hand motor [N m or N].

    A motor driving joints j with ratios r_j (q_j = r_j u) exerts tau_j = r_j tau_u on each; it is
    as strong as the weakest of them allows: min_j effort_j / |r_j|.
    """
    hand = robot.hand
    effort = np.asarray(robot.effort_limits, dtype=float)[np.asarray(robot.hand_indices)]
    coupling = np.abs(np.asarray(hand.coupling, dtype=float))
    with np.errstate(divide="ignore"):
        per_joint = np.where(coupling > 0.0, effort[:, None] / coupling, np.inf)
    return per_joint.min(axis=0)


class PhysicsWorld(abc.ABC):
    """A simulated scene. A context manager: the engine's resources are released on exit.

    Constructed as ``World(robot, target, obstacles, params=...)``; see the module docstring.
    Every pose is a (4, 4) transform of the named frame (link frames, never inertial frames).

    Attributes:
        robot: the :class:`graspplan.robot.RobotModel` simulated.
        time_step_s: the simulation step [s].
    """

    robot: object
    time_step_s: float

    def __init__(self, robot, target, params: WorldParams) -> None:
        """The part of every engine's constructor that is not the engine's: the target must have
        a mass to be simulated (SceneError otherwise); robot, params and time step as given."""
        if not target.mass > 0.0:
            raise SceneError(f"the target needs a positive mass to be simulated, got {target.mass}", field=target.name)
        self.robot = robot
        self.params = params
        self.time_step_s = params.time_step_s

    # -- lifetime ---------------------------------------------------------------------------------
    @abc.abstractmethod
    def close(self) -> None:
        """Release the engine's resources (idempotent)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    # -- robot ------------------------------------------------------------------------------------
    @abc.abstractmethod
    def reset(self, q: np.ndarray) -> None:
        """Teleport the robot to joint values q (n_dof,) [rad or m] at rest; motor targets too."""

    @abc.abstractmethod
    def command(self, q_arm: np.ndarray, qd_arm: np.ndarray, u_hand: np.ndarray, u_effort: np.ndarray) -> None:
        """Motor targets until the next call.

        Args:
            q_arm, qd_arm: (n_arm,) arm joint position targets [rad] and velocity feed-forward
                [rad/s]; each arm motor is bounded by its joint's effort limit.
            u_hand: (n_actuated,) hand actuator position targets [rad or m].
            u_effort: (n_actuated,) bound on each hand motor's generalised force [N m or N], at
                most :func:`actuator_effort_limits`.
        """

    @abc.abstractmethod
    def joint_positions(self) -> np.ndarray:
        """Current joint values (n_dof,) in ``robot.joint_names`` order."""

    # -- stepping and disturbances -----------------------------------------------------------------
    @abc.abstractmethod
    def step(self, n: int = 1) -> None:
        """Advance the simulation by n time steps."""

    @abc.abstractmethod
    def set_gravity(self, g_world: np.ndarray) -> None:
        """Gravity (3,) [m/s^2] in the world frame, for every body."""

    @abc.abstractmethod
    def apply_object_force(self, f_world: np.ndarray) -> None:
        """A force (3,) [N] through the target's centre of mass during the next step only."""

    @abc.abstractmethod
    def save_state(self) -> object:
        """An opaque snapshot of the whole simulation state (for repeated tests from one state),
        the last :meth:`command` and the gravity included: a restored world steps on exactly as
        the saved one would have."""

    @abc.abstractmethod
    def restore_state(self, state: object) -> None:
        """Return to a snapshot taken by :meth:`save_state` of this world."""

    # -- observations -----------------------------------------------------------------------------
    @abc.abstractmethod
    def object_pose(self) -> np.ndarray:
        """T_world_obj of the target's object frame."""

    @abc.abstractmethod
    def link_pose(self, link: str) -> np.ndarray:
        """T_world_link of a robot link's URDF frame."""

    def palm_pose(self) -> np.ndarray:
        """T_world_palm."""
        return self.link_pose(self.robot.hand.palm_link)

    @abc.abstractmethod
    def hand_object_contacts(self) -> tuple[int, frozenset[str]]:
        """(number of contact points between hand links and the target, names of the touching
        hand links). The verdict's squeeze starts when a finger link shows up here, so a link
        counts as touching when the engine has a contact for it (within its contact margin)."""

    @abc.abstractmethod
    def penetrations(self, tolerance_m: float) -> tuple[Penetration, ...]:
        """Pairs closer than ``-tolerance_m`` [m]: robot-target, robot-obstacle, target-obstacle,
        and hand self-collision (adjacent links excluded)."""
