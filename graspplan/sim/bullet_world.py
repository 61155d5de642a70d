"""A pybullet world holding the robot, the target object and the static obstacles.

Every pybullet call names the world's own client id (``physicsClientId``), so several worlds, and
other pybullet users in the same process, never see each other. The world is a context manager: the
client is disconnected on exit, also when an exception escapes, so nothing leaks across a sweep.

Two pybullet conventions are hidden here. ``getBasePositionAndOrientation`` and ``getLinkState``'s
first pose report the centre-of-mass (inertial) frame, not the link frame; :meth:`BulletWorld.object_pose`
and :meth:`BulletWorld.link_pose` return link frames (``T_world_obj``, ``T_world_link``). And Bullet
combines the friction of two touching bodies by multiplying them, so the hand links get friction 1:
a hand-object contact then has exactly the object's friction (lateral and spinning).

pybullet also ignores URDF mimic tags: the joints one hand actuator moves together (``hand.expand``)
are coupled with gear constraints here.
"""

from __future__ import annotations

import hashlib
import logging
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import pybullet as pb
from scipy.spatial.transform import Rotation

from graspplan.errors import InputError, RobotError, SceneError
from graspplan.tolerances import TOL

log = logging.getLogger(__name__)

# Force [N] or torque [N m] bound of the gears coupling hand joints: far above any finger motor, so
# the coupling is rigid.
GEAR_MAX_FORCE = 1000.0
# Share of a gear's position error corrected per step.
GEAR_ERP = 0.2


@dataclass(frozen=True)
class WorldParams:
    """Physics settings of a :class:`BulletWorld`.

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


def pose_from_transform(T: np.ndarray) -> tuple[list[float], list[float]]:
    """(position (3,), quaternion [x, y, z, w]) of a (4, 4) transform, as pybullet wants them."""
    return T[:3, 3].tolist(), Rotation.from_matrix(T[:3, :3]).as_quat().tolist()


def transform_from_pose(position: Sequence[float], quaternion_xyzw: Sequence[float]) -> np.ndarray:
    """(4, 4) transform from a position [m] and a pybullet quaternion [x, y, z, w]."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(quaternion_xyzw).as_matrix()
    T[:3, 3] = position
    return T


class BulletWorld:
    """The robot (fixed base), the target (dynamic) and the obstacles (static) in a DIRECT client.

    Args:
        robot: a :class:`graspplan.robot.RobotModel` (uses ``urdf_path``, ``T_world_base``,
            ``joint_names``, ``hand.link_names``, ``hand.palm_link``).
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
        robot_id, object_id: pybullet body ids.
        joint_ids: (n_dof,) pybullet joint index of each entry of ``robot.joint_names``.
        link_ids: pybullet link index of every URDF link by name (-1: the root link).
        palm_link_id: pybullet link index of the palm.
        hand_link_ids: pybullet link indices of the hand links.
        coupling_ids: pybullet constraint ids of the gears that couple the hand joints.
    """

    def __init__(self, robot, target, obstacles=(), *, params: WorldParams = WorldParams()):
        if not target.mass > 0.0:
            raise SceneError(f"the target needs a positive mass to be simulated, got {target.mass}", field=target.name)
        self.params = params
        self.client = pb.connect(pb.DIRECT)
        try:
            self._configure()
            self.robot_id = self._load_robot(robot)
            self.joint_ids, self.link_ids = self._index_robot(robot)
            self.palm_link_id = self.link_ids[robot.hand.palm_link]
            self.hand_link_ids = tuple(self.link_ids[name] for name in robot.hand.link_names)
            for link in self.hand_link_ids:
                # Bullet multiplies the two bodies' coefficients: 1 here leaves the object's own.
                pb.changeDynamics(
                    self.robot_id, link, lateralFriction=1.0, spinningFriction=1.0, rollingFriction=0.0,
                    physicsClientId=self.client,
                )
            self.coupling_ids = self._couple_hand_joints(robot)
            self.object_id = self._add_object(target, dynamic=True)
            self.obstacle_ids = tuple(self._add_object(obstacle, dynamic=False) for obstacle in obstacles)
        except BaseException:
            self.close()
            raise

    # -- lifetime ---------------------------------------------------------------------------------
    def close(self) -> None:
        """Disconnect the client (idempotent)."""
        if self.client is not None and pb.isConnected(physicsClientId=self.client):
            pb.disconnect(physicsClientId=self.client)
        self.client = None

    def __enter__(self) -> BulletWorld:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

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
            return pb.loadURDF(
                str(robot.urdf_path), position, quaternion, useFixedBase=True, physicsClientId=self.client
            )
        except pb.error as exc:
            raise RobotError(f"pybullet cannot load the URDF: {exc}", source=robot.urdf_path) from None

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

    def _couple_hand_joints(self, robot) -> tuple[int, ...]:
        """Gear the joints each hand actuator moves together, as the URDF mimic tags (which pybullet
        ignores) and ``hand.expand`` say: follower speed = (its coefficient / the leader's) x the
        leader's speed. Without the gears, the two jaws of a parallel gripper, each squeezing with
        its own motor, let a held object slide freely between them."""
        hand = robot.hand
        u_lower, u_upper = np.asarray(hand.u_lower, dtype=float), np.asarray(hand.u_upper, dtype=float)
        u_mid = 0.5 * (u_lower + u_upper)
        q_mid = np.asarray(hand.expand(u_mid), dtype=float)
        coefficients = np.array([  # (n_actuated, n_hand_joints): d q_hand / d u, expand is linear
            (np.asarray(hand.expand(u_mid + np.eye(len(u_mid))[k]), dtype=float) - q_mid)
            for k in range(len(u_mid))
        ])
        moved_by = np.count_nonzero(np.abs(coefficients) > TOL.zero, axis=0)
        pybullet_joint = self.joint_ids[np.asarray(robot.hand_indices)]
        constraints = []
        for row in coefficients:
            # a joint moved by several actuators has no single gear; it keeps only its motor
            joints = np.flatnonzero((np.abs(row) > TOL.zero) & (moved_by == 1))
            if joints.size < 2:
                continue
            leader = joints[np.argmax(np.abs(row[joints]))]
            for follower in joints[joints != leader]:
                gear = pb.createConstraint(
                    self.robot_id, int(pybullet_joint[leader]), self.robot_id, int(pybullet_joint[follower]),
                    jointType=pb.JOINT_GEAR, jointAxis=[1.0, 0.0, 0.0], parentFramePosition=[0.0, 0.0, 0.0],
                    childFramePosition=[0.0, 0.0, 0.0], physicsClientId=self.client,
                )
                # pybullet's gear holds qd_leader + ratio * qd_follower = 0 and, with erp > 0, pulls
                # q_leader + ratio * q_follower back to its target; velocity alone lets the joints
                # drift apart, and the motors cannot pull them back against the gear.
                ratio = -float(row[leader] / row[follower])
                pb.changeConstraint(
                    gear, gearRatio=ratio, relativePositionTarget=float(q_mid[leader] + ratio * q_mid[follower]),
                    erp=GEAR_ERP, maxForce=GEAR_MAX_FORCE, physicsClientId=self.client,
                )
                constraints.append(gear)
        return tuple(constraints)

    def _collision_shape(self, obj, *, dynamic: bool) -> int:
        """A pybullet collision shape in the object frame: the exact primitive, else from the mesh.

        Bullet simulates only convex shapes robustly in motion, so a dynamic body gets the convex
        hull of each connected part of its mesh (meshes shipped as convex decompositions, like
        pybullet_data's ``*_vhacd.obj``, keep their parts and concavities); a static obstacle keeps
        its exact triangles when it is not convex.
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
            parts = mesh.split(only_watertight=False)
            if len(parts) > 1:
                return self._convex_compound([part.convex_hull for part in parts])
            return pb.createCollisionShape(pb.GEOM_MESH, vertices=mesh.convex_hull.vertices.tolist(), physicsClientId=c)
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

    # -- state ------------------------------------------------------------------------------------
    def reset_joints(self, q: np.ndarray) -> None:
        """Teleport the robot to joint values q (n_dof,) [rad or m] at rest."""
        for joint, value in zip(self.joint_ids, np.asarray(q, dtype=float)):
            pb.resetJointState(self.robot_id, int(joint), float(value), 0.0, physicsClientId=self.client)

    def joint_positions(self) -> np.ndarray:
        """Current joint values (n_dof,) in ``robot.joint_names`` order."""
        states = pb.getJointStates(self.robot_id, self.joint_ids.tolist(), physicsClientId=self.client)
        return np.array([state[0] for state in states])

    def command(self, q_target: np.ndarray, qd_target: np.ndarray, max_effort: np.ndarray) -> None:
        """Position control towards q_target (n_dof,) with velocity feed-forward qd_target (n_dof,),
        each joint's torque [N m] (or force [N]) bounded by max_effort (n_dof,)."""
        pb.setJointMotorControlArray(
            self.robot_id,
            self.joint_ids.tolist(),
            pb.POSITION_CONTROL,
            targetPositions=np.asarray(q_target, dtype=float).tolist(),
            targetVelocities=np.asarray(qd_target, dtype=float).tolist(),
            forces=np.asarray(max_effort, dtype=float).tolist(),
            physicsClientId=self.client,
        )

    def step(self) -> None:
        """Advance the simulation by one time step."""
        pb.stepSimulation(physicsClientId=self.client)

    def object_pose(self) -> np.ndarray:
        """T_world_obj (4, 4) of the target's object frame."""
        c = self.client
        position, quaternion = pb.getBasePositionAndOrientation(self.object_id, physicsClientId=c)
        T_world_com = transform_from_pose(position, quaternion)
        info = pb.getDynamicsInfo(self.object_id, -1, physicsClientId=c)
        return T_world_com @ np.linalg.inv(transform_from_pose(info[3], info[4]))

    def link_pose(self, link_id: int) -> np.ndarray:
        """T_world_link (4, 4) of a robot link's URDF frame (-1: the root link)."""
        c = self.client
        if link_id == -1:
            position, quaternion = pb.getBasePositionAndOrientation(self.robot_id, physicsClientId=c)
            info = pb.getDynamicsInfo(self.robot_id, -1, physicsClientId=c)
            return transform_from_pose(position, quaternion) @ np.linalg.inv(transform_from_pose(info[3], info[4]))
        state = pb.getLinkState(self.robot_id, link_id, computeForwardKinematics=True, physicsClientId=c)
        return transform_from_pose(state[4], state[5])  # entries 4, 5: the URDF link frame

    def palm_pose(self) -> np.ndarray:
        """T_world_palm (4, 4)."""
        return self.link_pose(self.palm_link_id)

    def hand_object_contacts(self) -> tuple[int, frozenset[int]]:
        """(number of contact points between hand links and the target, the hand links touching it)."""
        points = pb.getContactPoints(bodyA=self.robot_id, bodyB=self.object_id, physicsClientId=self.client)
        hand = set(self.hand_link_ids)
        touching = [point[3] for point in points if point[3] in hand]
        return len(touching), frozenset(touching)
