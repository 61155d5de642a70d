"""The pybullet engine of the physics verdict: a :class:`~graspplan.sim.world.PhysicsWorld` in its
own DIRECT client.

Every pybullet call names the world's own client id (``physicsClientId``), so several worlds, and
other pybullet users in the same process, never see each other. The world is a context manager: the
client is disconnected on exit, also when an exception escapes, so nothing leaks across a sweep.

Two pybullet conventions are hidden here. ``getBasePositionAndOrientation`` and ``getLinkState``'s
first pose report the centre-of-mass (inertial) frame, not the link frame; :meth:`BulletWorld.object_pose`
and :meth:`BulletWorld.link_pose` return link frames (``T_world_obj``, ``T_world_link``). And Bullet
combines the friction of two touching bodies by multiplying them, so the hand links get friction 1:
a hand-object contact then has exactly the object's friction (lateral and spinning).

The hand is actuated as the hardware is: one motor per actuated coordinate u_k of the hand spec.
pybullet ignores URDF mimic tags, so the joints an actuator moves are tied to its leading joint (the
one with the largest ratio) by gear constraints, and only the leading joint has a motor; the other
joints are passive (their default velocity motors are switched off). Under the convention of
:func:`~graspplan.sim.world.actuator_effort_limits` (joint j receives r_j tau_u), an actuator with
effort tau_u exerts the generalised force sum_j r_j^2 tau_u on u, so the leading motor is bounded by
sum_j r_j^2 tau_u / |r_lead|; the gear passes r_j tau_u on to each other joint.

Link inertias come from the URDF's inertial tags (not from pybullet's estimate from the collision
shapes), as any other engine reads them. Self-collision is on for pairs of hand links only (a finger
hitting another finger or the palm), without the links joined by a joint
(``robot.adjacent_links``); the arm's links never collide with each other here (the planner keeps
them apart, and their meshes touch at their joints).
"""

from __future__ import annotations

import functools
import hashlib
import logging
import tempfile
from itertools import combinations
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import pybullet as pb
from scipy.spatial.transform import Rotation

from graspplan.errors import InputError, RobotError
from graspplan.geometry import convex_parts
from graspplan.sim.world import Penetration, PhysicsWorld, WorldParams, actuator_effort_limits
from graspplan.tolerances import TOL

log = logging.getLogger(__name__)

# Force [N] or torque [N m] bound of the gears coupling hand joints: far above any finger motor, so
# the coupling is rigid.
GEAR_MAX_FORCE = 1000.0
# Share of a gear's position error corrected per step.
GEAR_ERP = 0.2
# Closest-point queries look this far [m] beyond contact; only overlaps deeper than the tolerance count.
_QUERY_DISTANCE_M = 0.0


def pose_from_transform(T: np.ndarray) -> tuple[list[float], list[float]]:
    """(position (3,), quaternion [x, y, z, w]) of a (4, 4) transform, as pybullet wants them."""
    return T[:3, 3].tolist(), Rotation.from_matrix(T[:3, :3]).as_quat().tolist()


def transform_from_pose(position: Sequence[float], quaternion_xyzw: Sequence[float]) -> np.ndarray:
    """(4, 4) transform from a position [m] and a pybullet quaternion [x, y, z, w]."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(quaternion_xyzw).as_matrix()
    T[:3, 3] = position
    return T


@dataclass(frozen=True)
class HandActuator:
    """How one hand actuator u_k drives its joints in pybullet.

    Attributes:
        joints: indices into ``robot.hand_indices`` of the joints it moves (q_j = ratios_j u_k).
        ratios: (len(joints),) the coupling ratios r_j.
        lead: index into ``robot.hand_indices`` of the joint with the motor.
        lead_force_per_effort: bound of the lead motor per unit of actuator effort,
            sum_j r_j^2 / |r_lead| (see the module docstring).
    """

    joints: tuple[int, ...]
    ratios: tuple[float, ...]
    lead: int
    lead_force_per_effort: float


def hand_actuators(hand) -> tuple[HandActuator, ...]:
    """The actuators of a hand (``hand.coupling``, (n_hand_joints, n_actuated)), in u order."""
    coupling = np.asarray(hand.coupling, dtype=float)
    actuators = []
    for column in coupling.T:
        joints = np.flatnonzero(np.abs(column) > TOL.zero)
        lead = int(joints[np.argmax(np.abs(column[joints]))])
        actuators.append(HandActuator(tuple(int(j) for j in joints), tuple(float(column[j]) for j in joints), lead,
                                      float(np.sum(column[joints] ** 2) / abs(column[lead]))))
    return tuple(actuators)


class BulletWorld(PhysicsWorld):
    """The robot (fixed base), the target (dynamic) and the obstacles (static) in a DIRECT client.

    Args:
        robot: a :class:`graspplan.robot.RobotModel` (uses ``urdf_path``, ``T_world_base``,
            ``joint_names``, ``hand``, ``effort_limits``, ``adjacent_links``).
        target: a :class:`graspplan.scene.SceneObject` with positive mass (``mesh`` in the object
            frame, ``T_world_obj``, ``mass``, ``friction``, ``torsional_friction``,
            ``center_of_mass``, ``primitive``).
        obstacles: scene objects held fixed in the world.
        params: physics settings.

    Raises:
        RobotError: the URDF cannot be loaded or lacks a joint or link the robot model names.
        SceneError: the target has no positive mass.

    Attributes:
        client: the pybullet client id.
        robot_id, object_id: pybullet body ids; obstacle_ids: one per obstacle.
        joint_ids: (n_dof,) pybullet joint index of each entry of ``robot.joint_names``.
        link_ids: pybullet link index of every URDF link by name (-1: the root link).
        hand_link_ids: pybullet link indices of the hand links.
        actuators: how each hand actuator drives its joints.
        coupling_ids: pybullet constraint ids of the gears that couple the hand joints.
        self_collision_pairs: the hand link pairs (names) that may collide with each other.
    """

    def __init__(self, robot, target, obstacles=(), *, params: WorldParams = WorldParams()):
        super().__init__(robot, target, params)
        self.client = pb.connect(pb.DIRECT)
        try:
            self._configure()
            self.robot_id = self._load_robot(robot)
            self.joint_ids, self.link_ids = self._index_robot(robot)
            self._link_names = {index: name for name, index in self.link_ids.items()}
            self.hand_link_ids = tuple(self.link_ids[name] for name in robot.hand.link_names)
            for link in self.hand_link_ids:
                # Bullet multiplies the two bodies' coefficients: 1 here leaves the object's own.
                pb.changeDynamics(
                    self.robot_id, link, lateralFriction=1.0, spinningFriction=1.0, rollingFriction=0.0,
                    physicsClientId=self.client,
                )
            self.actuators = hand_actuators(robot.hand)
            self._effort_limits = actuator_effort_limits(robot)
            self.coupling_ids = self._couple_hand_joints()
            self.self_collision_pairs = self._filter_self_collision(robot)
            self.object_id = self._add_object(target, dynamic=True)
            self._obstacle_names = tuple(obstacle.name for obstacle in obstacles)
            self.obstacle_ids = tuple(self._add_object(obstacle, dynamic=False) for obstacle in obstacles)
            self._com_obj = np.asarray(target.center_of_mass, dtype=float)
            self._gravity = np.array([0.0, 0.0, -params.gravity_mps2])
            self._command: tuple | None = None
        except BaseException:
            self.close()
            raise

    # -- lifetime ---------------------------------------------------------------------------------
    def close(self) -> None:
        """Disconnect the client (idempotent)."""
        if self.client is not None and pb.isConnected(physicsClientId=self.client):
            pb.disconnect(physicsClientId=self.client)
        self.client = None

    # -- building ---------------------------------------------------------------------------------
    def _configure(self) -> None:
        c = self.client
        pb.resetSimulation(physicsClientId=c)
        pb.setGravity(0.0, 0.0, -self.params.gravity_mps2, physicsClientId=c)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=self.params.time_step_s,
            numSolverIterations=self.params.solver_iterations,
            numSubSteps=0,
            deterministicOverlappingPairs=1,  # same inputs, same contact order, same numbers
            physicsClientId=c,
        )

    def _load_robot(self, robot) -> int:
        position, quaternion = pose_from_transform(np.asarray(robot.T_world_base, dtype=float))
        try:
            body = pb.loadURDF(
                str(robot.urdf_path), position, quaternion, useFixedBase=True,
                flags=pb.URDF_USE_INERTIA_FROM_FILE | pb.URDF_USE_SELF_COLLISION, physicsClientId=self.client,
            )
        except pb.error as exc:
            raise RobotError(f"pybullet cannot load the URDF: {exc}", source=robot.urdf_path) from None
        _repair_inertias(body, robot.urdf_path, self.client)
        return body

    def _index_robot(self, robot) -> tuple[np.ndarray, dict[str, int]]:
        """Map the model's joint names to pybullet joint indices and link names to link indices."""
        c = self.client
        joints: dict[str, int] = {}
        links: dict[str, int] = {pb.getBodyInfo(self.robot_id, physicsClientId=c)[0].decode(): -1}
        for index in range(pb.getNumJoints(self.robot_id, physicsClientId=c)):
            info = pb.getJointInfo(self.robot_id, index, physicsClientId=c)
            joints[info[1].decode()] = index
            links[info[12].decode()] = index
        missing = [name for name in robot.joint_names if name not in joints]
        if missing:
            raise RobotError(
                f"joints {missing} not in the URDF; it has {sorted(joints)}", source=robot.urdf_path
            )
        missing = [name for name in (robot.hand.palm_link, *robot.hand.link_names) if name not in links]
        if missing:
            raise RobotError(f"links {missing} not in the URDF; it has {sorted(links)}", source=robot.urdf_path)
        return np.array([joints[name] for name in robot.joint_names], dtype=int), links

    def _couple_hand_joints(self) -> tuple[int, ...]:
        """Gear every joint of an actuator to its lead joint (follower speed = r_follower / r_lead x
        the lead's speed) and switch the followers' own motors off. Without the gears, the two jaws
        of a parallel gripper let a held object slide freely between them."""
        c = self.client
        hand_joint_ids = self.joint_ids[np.asarray(self.robot.hand_indices)]
        constraints = []
        for actuator in self.actuators:
            lead_ratio = actuator.ratios[actuator.joints.index(actuator.lead)]
            for joint, ratio in zip(actuator.joints, actuator.ratios):
                if joint == actuator.lead:
                    continue
                follower = int(hand_joint_ids[joint])
                pb.setJointMotorControl2(self.robot_id, follower, pb.VELOCITY_CONTROL, force=0.0, physicsClientId=c)
                gear = pb.createConstraint(
                    self.robot_id, int(hand_joint_ids[actuator.lead]), self.robot_id, follower,
                    jointType=pb.JOINT_GEAR, jointAxis=[1.0, 0.0, 0.0], parentFramePosition=[0.0, 0.0, 0.0],
                    childFramePosition=[0.0, 0.0, 0.0], physicsClientId=c,
                )
                # pybullet's gear holds qd_lead + gear_ratio * qd_follower = 0 and, with erp > 0, pulls
                # q_lead + gear_ratio * q_follower back to its target (0: both are r_j u); velocity
                # alone lets the joints drift apart under load.
                pb.changeConstraint(gear, gearRatio=-lead_ratio / ratio, relativePositionTarget=0.0, erp=GEAR_ERP,
                                    maxForce=GEAR_MAX_FORCE, physicsClientId=c)
                constraints.append(gear)
        return tuple(constraints)

    def _filter_self_collision(self, robot) -> tuple[tuple[str, str], ...]:
        """Keep self-collision between hand links not joined by a joint; switch every other robot
        link pair off. Returns the pairs kept."""
        c = self.client
        hand = set(robot.hand.link_names)
        kept = []
        for (name_a, a), (name_b, b) in combinations(sorted(self.link_ids.items(), key=lambda item: item[1]), 2):
            keep = name_a in hand and name_b in hand and frozenset((name_a, name_b)) not in robot.adjacent_links
            pb.setCollisionFilterPair(self.robot_id, self.robot_id, a, b, int(keep), physicsClientId=c)
            if keep:
                kept.append((name_a, name_b))
        return tuple(kept)

    def _collision_shape(self, obj, *, dynamic: bool) -> int:
        """A pybullet collision shape in the object frame: the exact primitive, else from the mesh.

        Bullet simulates only convex shapes robustly in motion, so a dynamic body gets the convex
        parts of :func:`graspplan.geometry.convex_parts` (a hull per convex connected part, a convex
        decomposition of a concave one: the parts MuJoCo's world is built from too); a static
        obstacle keeps its exact triangles when it is not convex.
        """
        c = self.client
        primitive = obj.primitive
        if primitive is not None:
            kind, p = primitive.kind, primitive.params
            if kind == "box":
                return pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.5 * e for e in p], physicsClientId=c)
            if kind == "sphere":
                return pb.createCollisionShape(pb.GEOM_SPHERE, radius=p[0], physicsClientId=c)
            if kind in ("cylinder", "capsule"):
                geometry = pb.GEOM_CYLINDER if kind == "cylinder" else pb.GEOM_CAPSULE
                return pb.createCollisionShape(geometry, radius=p[0], height=p[1], physicsClientId=c)
        mesh = obj.mesh
        if dynamic:
            parts = convex_parts(mesh)
            if len(parts) > 1:
                return self._convex_compound(parts)
            return pb.createCollisionShape(pb.GEOM_MESH, vertices=parts[0].vertices.tolist(), physicsClientId=c)
        if mesh.is_convex:
            return pb.createCollisionShape(pb.GEOM_MESH, vertices=mesh.vertices.tolist(), physicsClientId=c)
        return pb.createCollisionShape(
            pb.GEOM_MESH,
            vertices=mesh.vertices.tolist(),
            indices=mesh.faces.reshape(-1).tolist(),
            flags=pb.GEOM_FORCE_CONCAVE_TRIMESH,
            physicsClientId=c,
        )

    def _convex_compound(self, hulls) -> int:
        """One shape made of several convex hulls (each a trimesh.Trimesh in the object frame).

        pybullet builds a compound of convex hulls only from an OBJ file with one object per
        part, so the parts go through a temporary file. Its name is the content's hash: pybullet
        may cache meshes by file name, and equal content must give the equal shape.
        """
        lines, first = [], 1
        for i, hull in enumerate(hulls):
            lines.append(f"o part{i}")
            lines.extend("v %.17g %.17g %.17g" % tuple(v) for v in hull.vertices)
            lines.extend("f %d %d %d" % tuple(f + first) for f in hull.faces)
            first += len(hull.vertices)
        text = "\n".join(lines) + "\n"
        with tempfile.TemporaryDirectory(prefix="graspplan-sim-") as directory:
            path = Path(directory) / f"{hashlib.sha1(text.encode()).hexdigest()}.obj"
            path.write_text(text, encoding="ascii")
            return pb.createCollisionShape(pb.GEOM_MESH, fileName=str(path), physicsClientId=self.client)

    def _add_object(self, obj, *, dynamic: bool) -> int:
        c = self.client
        shape = self._collision_shape(obj, dynamic=dynamic)
        position, quaternion = pose_from_transform(np.asarray(obj.T_world_obj, dtype=float))
        if not dynamic:
            body = pb.createMultiBody(0.0, shape, -1, position, quaternion, physicsClientId=c)
            pb.changeDynamics(body, -1, lateralFriction=obj.friction, physicsClientId=c)
            return body
        # Inertia from the mesh (uniform density) in its principal frame at the centre of mass;
        # Bullet would otherwise use the inertia of the shape's bounding box.
        inertia_obj = np.asarray(obj.mesh.moment_inertia, dtype=float) * (obj.mass / obj.mesh.mass)
        principal, axes = np.linalg.eigh(inertia_obj)
        if np.linalg.det(axes) < 0.0:
            axes[:, 2] *= -1.0
        body = pb.createMultiBody(
            obj.mass, shape, -1, position, quaternion,
            baseInertialFramePosition=np.asarray(obj.center_of_mass, dtype=float).tolist(),
            baseInertialFrameOrientation=Rotation.from_matrix(axes).as_quat().tolist(),
            physicsClientId=c,
        )
        pb.changeDynamics(
            body, -1,
            localInertiaDiagonal=np.maximum(principal, 1e-9).tolist(),
            lateralFriction=obj.friction,
            spinningFriction=obj.torsional_friction,
            rollingFriction=0.0,
            frictionAnchor=True,  # static friction holds without slow drift under a steady load
            physicsClientId=c,
        )
        return body

    # -- robot ------------------------------------------------------------------------------------
    def reset(self, q: np.ndarray) -> None:
        """Teleport the robot to joint values q (n_dof,) [rad or m] at rest; the motors then hold q
        (arm at its effort limits, hand actuators at theirs)."""
        robot = self.robot
        q = np.asarray(q, dtype=float)
        for joint, value in zip(self.joint_ids, q):
            pb.resetJointState(self.robot_id, int(joint), float(value), 0.0, physicsClientId=self.client)
        arm = np.asarray(robot.arm_indices)
        self.command(q[arm], np.zeros(arm.size), robot.hand.contract(q[np.asarray(robot.hand_indices)]),
                     self._effort_limits)

    def command(self, q_arm: np.ndarray, qd_arm: np.ndarray, u_hand: np.ndarray, u_effort: np.ndarray) -> None:
        """Motor targets until the next call (see :meth:`PhysicsWorld.command`).

        Raises:
            InputError: a hand effort is negative or above the actuator's limit.
        """
        robot = self.robot
        u_hand = np.asarray(u_hand, dtype=float)
        u_effort = np.asarray(u_effort, dtype=float)
        if np.any(u_effort < 0.0) or np.any(u_effort > self._effort_limits * (1.0 + 1e-9)):
            raise InputError(f"expected efforts within [0, {self._effort_limits.tolist()}], got {u_effort.tolist()}",
                             source="BulletWorld.command", field="u_effort")
        c = self.client
        arm = np.asarray(robot.arm_indices)
        pb.setJointMotorControlArray(
            self.robot_id, self.joint_ids[arm].tolist(), pb.POSITION_CONTROL,
            targetPositions=np.asarray(q_arm, dtype=float).tolist(),
            targetVelocities=np.asarray(qd_arm, dtype=float).tolist(),
            forces=np.asarray(robot.effort_limits, dtype=float)[arm].tolist(), physicsClientId=c,
        )
        hand_joint_ids = self.joint_ids[np.asarray(robot.hand_indices)]
        leads = [int(hand_joint_ids[a.lead]) for a in self.actuators]
        targets = [a.ratios[a.joints.index(a.lead)] * u for a, u in zip(self.actuators, u_hand)]
        forces = [a.lead_force_per_effort * e for a, e in zip(self.actuators, u_effort)]
        pb.setJointMotorControlArray(self.robot_id, leads, pb.POSITION_CONTROL, targetPositions=targets,
                                     targetVelocities=[0.0] * len(leads), forces=forces, physicsClientId=c)
        self._command = (np.array(q_arm, dtype=float), np.array(qd_arm, dtype=float), u_hand.copy(), u_effort.copy())

    def joint_positions(self) -> np.ndarray:
        """Current joint values (n_dof,) in ``robot.joint_names`` order."""
        states = pb.getJointStates(self.robot_id, self.joint_ids.tolist(), physicsClientId=self.client)
        return np.array([state[0] for state in states])

    # -- stepping and disturbances -----------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """Advance the simulation by n time steps."""
        for _ in range(n):
            pb.stepSimulation(physicsClientId=self.client)

    def set_gravity(self, g_world: np.ndarray) -> None:
        """Gravity (3,) [m/s^2] in the world frame, for every body."""
        self._gravity = np.array(g_world, dtype=float)
        pb.setGravity(*self._gravity.tolist(), physicsClientId=self.client)

    def apply_object_force(self, f_world: np.ndarray) -> None:
        """A force (3,) [N] through the target's centre of mass during the next step only (pybullet
        clears external forces after each step)."""
        c = self.client
        p_world_com = pb.getBasePositionAndOrientation(self.object_id, physicsClientId=c)[0]
        pb.applyExternalForce(self.object_id, -1, np.asarray(f_world, dtype=float).tolist(), list(p_world_com),
                              pb.WORLD_FRAME, physicsClientId=c)

    def save_state(self) -> object:
        """A snapshot: pybullet's saved state (positions, velocities, contacts) plus the motor
        command and gravity, which pybullet's own snapshot does not hold."""
        return pb.saveState(physicsClientId=self.client), self._command, self._gravity.copy()

    def restore_state(self, state: object) -> None:
        """Return to a snapshot of :meth:`save_state`."""
        state_id, command, gravity = state
        pb.restoreState(stateId=state_id, physicsClientId=self.client)
        self.set_gravity(gravity)
        if command is not None:
            self.command(*command)

    # -- observations -----------------------------------------------------------------------------
    def object_pose(self) -> np.ndarray:
        """T_world_obj (4, 4) of the target's object frame."""
        c = self.client
        position, quaternion = pb.getBasePositionAndOrientation(self.object_id, physicsClientId=c)
        T_world_com = transform_from_pose(position, quaternion)
        info = pb.getDynamicsInfo(self.object_id, -1, physicsClientId=c)
        return T_world_com @ np.linalg.inv(transform_from_pose(info[3], info[4]))

    def link_pose(self, link: str) -> np.ndarray:
        """T_world_link (4, 4) of a robot link's URDF frame.

        Raises:
            RobotError: no such link.
        """
        c = self.client
        if link not in self.link_ids:
            raise RobotError(f"unknown link {link!r}; links: {', '.join(sorted(self.link_ids))}", field="link")
        link_id = self.link_ids[link]
        if link_id == -1:
            position, quaternion = pb.getBasePositionAndOrientation(self.robot_id, physicsClientId=c)
            info = pb.getDynamicsInfo(self.robot_id, -1, physicsClientId=c)
            return transform_from_pose(position, quaternion) @ np.linalg.inv(transform_from_pose(info[3], info[4]))
        state = pb.getLinkState(self.robot_id, link_id, computeForwardKinematics=True, physicsClientId=c)
        return transform_from_pose(state[4], state[5])  # entries 4, 5: the URDF link frame

    def hand_object_contacts(self) -> tuple[int, frozenset[str]]:
        """(number of contact points between hand links and the target, the hand links touching it)."""
        points = pb.getContactPoints(bodyA=self.robot_id, bodyB=self.object_id, physicsClientId=self.client)
        hand = set(self.hand_link_ids)
        touching = [point[3] for point in points if point[3] in hand]
        return len(touching), frozenset(self._link_names[link] for link in touching)

    def penetrations(self, tolerance_m: float) -> tuple[Penetration, ...]:
        """Pairs closer than ``-tolerance_m`` [m] by pybullet's closest points, the deepest point of
        each pair, deepest pair first: robot link-target, robot link-obstacle, target-obstacle and
        the hand link pairs of :attr:`self_collision_pairs`."""
        c = self.client
        found: dict[tuple[str, str], float] = {}

        def collect(points, name_a, name_b) -> None:
            for point in points:
                distance = float(point[8])
                if distance < -tolerance_m:
                    key = (name_a(point[3]), name_b(point[4]))
                    found[key] = min(found.get(key, np.inf), distance)

        def robot_link(index: int) -> str:
            return f"robot:{self._link_names[index]}"

        bodies = [(self.object_id, "target")] + [(body, f"obstacle:{name}")
                                                  for body, name in zip(self.obstacle_ids, self._obstacle_names)]
        for body, name in bodies:
            points = pb.getClosestPoints(self.robot_id, body, _QUERY_DISTANCE_M, physicsClientId=c)
            collect(points, robot_link, lambda _, name=name: name)
        for body, name in bodies[1:]:
            points = pb.getClosestPoints(self.object_id, body, _QUERY_DISTANCE_M, physicsClientId=c)
            collect(points, lambda _: "target", lambda _, name=name: name)
        for name_a, name_b in self.self_collision_pairs:
            points = pb.getClosestPoints(self.robot_id, self.robot_id, _QUERY_DISTANCE_M,
                                         linkIndexA=self.link_ids[name_a], linkIndexB=self.link_ids[name_b],
                                         physicsClientId=c)
            collect(points, robot_link, robot_link)
        return tuple(sorted((Penetration(a, b, d) for (a, b), d in found.items()), key=lambda p: p.distance_m))


def _repair_inertias(body: int, urdf_path, client: int) -> None:
    """Give every link that pybullet loaded with mass but no inertia the inertia of its collision
    geometry at that mass (what pybullet computes when not told to read the file's).

    pybullet zeroes an inertia tensor that no body can have (principal moments breaking the
    triangle inequality): the Allegro URDF's distal links, whose file tensors have principal
    moments 2.3, 3.5 and 7.3e-6 kg m^2, came out with none, and a link with mass but no rotational
    inertia is not a finger a controller can hold still.
    """
    dynamics = [pb.getDynamicsInfo(body, k, physicsClientId=client)
                for k in range(pb.getNumJoints(body, physicsClientId=client))]
    links = [k for k, info in enumerate(dynamics) if info[0] > 0.0 and not np.any(info[2])]
    if not links:
        return
    inertias = _collision_inertias(str(urdf_path))
    for k in links:
        pb.changeDynamics(body, k, localInertiaDiagonal=inertias[k], physicsClientId=client)
        log.debug("link %d of %s: the file's inertia is impossible; its collision geometry's %s used",
                  k, urdf_path, inertias[k])


@functools.lru_cache(maxsize=None)
def _collision_inertias(urdf_path: str) -> tuple[tuple[float, float, float], ...]:
    """Each link's inertia diagonal [kg m^2] as pybullet computes it from the link's collision
    geometry, read once per URDF (a world is built for every verdict run)."""
    probe = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(urdf_path, useFixedBase=True, physicsClientId=probe)
        return tuple(tuple(pb.getDynamicsInfo(body, k, physicsClientId=probe)[2])
                     for k in range(pb.getNumJoints(body, physicsClientId=probe)))
    finally:
        pb.disconnect(probe)
