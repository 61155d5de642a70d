"""RobotModel: an arm with a hand, from a URDF: joints, limits, numpy forward kinematics, tool
frames, the geometric Jacobian, inverse kinematics, and collision/visual geometry.

pybullet (DIRECT mode, the model's own client id) loads the same URDF once, to check that it loads
and that both agree on the movable joints, and serves as the kinematic reference
(:meth:`RobotModel.pybullet_link_transforms`). Per-call kinematics are numpy only.
"""

from __future__ import annotations

import functools
import logging
import weakref
from collections.abc import Callable
from pathlib import Path

import numpy as np

from graspplan.errors import RobotError
from graspplan.robot.geometry import LinkShape, VisualShape, collision_shape, visual_from_collision, visual_shape
from graspplan.robot.hand import Hand
from graspplan.robot.kinematics import KinematicTree
from graspplan.robot.spec import RobotSpec
from graspplan.robot.urdf import MOVABLE_JOINT_TYPES, UrdfRobot, transform_from_xyz_rpy

log = logging.getLogger(__name__)


# np.allclose(R @ R.T, eye(3), atol=1e-6) and np.allclose(T[3], [0, 0, 0, 1]) as their tolerances
# (atol + rtol |expected|, rtol 1e-5; atol 1e-8 for the last row), without allclose's per-call cost
_EYE3 = np.eye(3)
_ORTHONORMAL_TOL = 1e-6 + 1e-5 * _EYE3
_LAST_ROW = np.array([0.0, 0.0, 0.0, 1.0])
_LAST_ROW_TOL = 1e-8 + 1e-5 * _LAST_ROW


def check_transform(T: np.ndarray, field: str) -> np.ndarray:
    """Validate a (4, 4) rigid transform and return it as float64."""
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise RobotError(f"expected a finite (4, 4) transform, got shape {T.shape}", field=field)
    R = T[:3, :3]
    if (not (np.abs(R @ R.T - _EYE3) <= _ORTHONORMAL_TOL).all() or np.linalg.det(R) < 0
            or not (np.abs(T[3] - _LAST_ROW) <= _LAST_ROW_TOL).all()):
        raise RobotError("not a rigid transform (rotation must be orthonormal, last row 0 0 0 1)", field=field)
    return T


class RobotModel:
    """An arm with a hand. Build it with :func:`graspplan.robot.load_robot`.

    Attributes:
        name, urdf_path: the robot's name and the (assembled) URDF loaded.
        joint_names: every movable joint, arm joints first, then hand joints (coupled ones too).
        n_dof; arm_indices, hand_indices: index arrays into q.
        lower, upper, velocity_limits, acceleration_limits, effort_limits: (n_dof,), SI units (hand
            efforts from the spec's actuator ``effort`` where given, else from the URDF).
        q_home: (n_dof,) a ready pose with the hand in its home pre-shape.
        link_names: row i of ``link_transforms`` is link i. T_world_base: (4, 4).
        hand: the :class:`Hand`.
    """

    def __init__(self, spec: RobotSpec, spec_path: Path, urdf: UrdfRobot, T_world_base: np.ndarray):
        self.name = spec.name
        self.urdf_path = urdf.path
        self.spec_path = spec_path
        self.T_world_base = check_transform(T_world_base, "T_world_base")
        joints = {j.name: j for j in urdf.joints}
        for i, name in enumerate(spec.arm_joints):
            if name not in joints or joints[name].kind not in MOVABLE_JOINT_TYPES:
                raise RobotError(f"{name!r} is not a movable joint of {urdf.path}", source=spec_path,
                                 field=f"arm_joints[{i}]")
        palm = spec.hand.palm_link
        if palm not in {link.name for link in urdf.links}:
            raise RobotError(f"palm link {palm!r} is not a link of {urdf.path}", source=spec_path,
                             field="hand.palm_link")
        hand_tree_links = KinematicTree.subtree_links(urdf, palm)
        hand_joints = [j.name for j in urdf.joints if j.child in hand_tree_links and j.kind != "fixed"]
        self.joint_names = tuple(spec.arm_joints) + tuple(hand_joints)
        self._tree = KinematicTree(urdf, urdf.root, self.joint_names)
        self.link_names = self._tree.link_names
        self.n_dof = len(self.joint_names)
        self.arm_indices = np.arange(len(spec.arm_joints))
        self.hand_indices = np.arange(len(spec.arm_joints), self.n_dof)
        limits = [joints[n] for n in self.joint_names]
        # Continuous joints get one turn either way so that sampling and IK have finite bounds.
        self.lower = np.array([-np.pi if j.kind == "continuous" else j.lower for j in limits])
        self.upper = np.array([np.pi if j.kind == "continuous" else j.upper for j in limits])
        self.velocity_limits = np.array([j.velocity for j in limits])
        self.effort_limits = np.array([j.effort for j in limits])
        missing = [n for n in self.joint_names if n not in spec.acceleration_limits]
        unknown = [n for n in spec.acceleration_limits if n not in self.joint_names]
        if missing or unknown:
            raise RobotError(f"need one entry per joint; missing {missing}, unknown {unknown}",
                             source=spec_path, field="acceleration_limits")
        self.acceleration_limits = np.array([spec.acceleration_limits[n] for n in self.joint_names])
        for field, values in (("acceleration_limits", self.acceleration_limits),
                              ("velocity (URDF limit)", self.velocity_limits)):
            if not np.all(values > 0):
                raise RobotError("limits must be positive", source=spec_path, field=field)
        self._link_index = {n: i for i, n in enumerate(self.link_names)}
        self._tool_frames = {}
        for frame_name, frame in spec.tool_frames.items():
            if frame.link not in self._link_index:
                raise RobotError(f"unknown link {frame.link!r}; links: {', '.join(self.link_names)}",
                                 source=spec_path, field=f"tool_frames.{frame_name}.link")
            self._tool_frames[frame_name] = (self._link_index[frame.link],
                                             transform_from_xyz_rpy(np.array(frame.xyz), np.array(frame.rpy)))
        for required in ("tcp", "flange"):
            if required not in self._tool_frames:
                raise RobotError(f"tool frame {required!r} is required", source=spec_path, field="tool_frames")
        self._tool_joint_mask = {name: self._ancestor_arm_joints(index)
                                 for name, (index, _) in self._tool_frames.items()}
        self.collision_shapes: tuple[LinkShape, ...] = tuple(
            collision_shape(geom, link.name, self._link_index[link.name])
            for link in urdf.links for geom in link.collisions)
        self._urdf = urdf
        self.adjacent_links = _adjacent_links(urdf)
        self.hand = Hand(spec.hand, spec_path, urdf, self, self._rigid_tcp(palm, spec_path))
        for k, actuator in enumerate(spec.hand.actuators):
            if actuator.effort is not None:  # the motor's limit replaces the URDF's for the joints it drives
                rows = np.flatnonzero(self.hand.coupling[:, k])
                self.effort_limits[self.hand_indices[rows]] = np.abs(self.hand.coupling[rows, k]) * actuator.effort
        if len(spec.arm_home) != len(self.arm_indices):
            raise RobotError(f"expected {len(self.arm_indices)} values, got {len(spec.arm_home)}",
                             source=spec_path, field="arm_home")
        if spec.home_preshape not in self.hand.preshapes:
            raise RobotError(f"unknown pre-shape {spec.home_preshape!r}; pre-shapes: "
                             f"{', '.join(self.hand.preshapes)}", source=spec_path, field="home_preshape")
        self.q_home = np.concatenate([spec.arm_home, self.hand.expand(self.hand.preshapes[spec.home_preshape])])
        if np.any(self.q_home < self.lower - 1e-9) or np.any(self.q_home > self.upper + 1e-9):
            raise RobotError("home pose outside the joint limits", source=spec_path, field="arm_home")
        self._pybullet = _PybulletReference(self)
        for array in (self.T_world_base, self.arm_indices, self.hand_indices, self.lower, self.upper,
                      self.velocity_limits, self.acceleration_limits, self.effort_limits, self.q_home):
            array.setflags(write=False)  # shared by every user of a cached model
        log.debug("loaded robot %s: %d joints, %d links, %d collision shapes, from %s", self.name, self.n_dof,
                  len(self.link_names), len(self.collision_shapes), self.urdf_path)

    def _rigid_tcp(self, palm: str, spec_path: Path) -> np.ndarray:
        """T_palm_tcp (4, 4); the tcp frame must be rigidly attached to the palm."""
        tcp_index, T_link_tcp = self._tool_frames["tcp"]
        palm_index = self._link_index[palm]
        tree = self._tree
        if tree.link_frame[tcp_index] != tree.link_frame[palm_index]:
            raise RobotError("the tcp frame must be rigidly attached to the palm", source=spec_path,
                             field="tool_frames.tcp.link")
        return np.linalg.inv(tree.link_offset[palm_index]) @ tree.link_offset[tcp_index] @ T_link_tcp

    # ---- kinematics -------------------------------------------------------------------------------
    def check_q(self, q: np.ndarray, field: str = "q") -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n_dof,) or not np.all(np.isfinite(q)):
            raise RobotError(f"expected {self.n_dof} finite joint values ({', '.join(self.joint_names)}), "
                             f"got shape {q.shape}", field=field)
        return q

    def link_index(self, link: str) -> int:
        """Row of ``link`` in link_transforms; RobotError listing the links if unknown."""
        try:
            return self._link_index[link]
        except KeyError:
            raise RobotError(f"unknown link {link!r}; links: {', '.join(self.link_names)}") from None

    @property
    def kinematics(self) -> KinematicTree:
        """The kinematic tree behind :meth:`link_transforms` (rows: ``link_names``), for compiled
        kernels that run the forward kinematics inline (the collision broad phase)."""
        return self._tree

    def link_transforms(self, q: np.ndarray) -> np.ndarray:
        """T_world_link of every link, (n_links, 4, 4), for q (n_dof,)."""
        return self._tree.link_transforms(self.check_q(q), self.T_world_base)

    def link_transforms_batch(self, Q: np.ndarray) -> np.ndarray:
        """T_world_link of every link for many configurations: Q (m, n_dof) -> (m, n_links, 4, 4)."""
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.n_dof:
            raise RobotError(f"expected shape (m, {self.n_dof}), got {Q.shape}", field="Q")
        return self._tree.link_transforms_batch(Q, self.T_world_base)

    def _tool(self, frame: str) -> tuple[int, np.ndarray]:
        try:
            return self._tool_frames[frame]
        except KeyError:
            raise RobotError(f"unknown tool frame {frame!r}; frames: {', '.join(self._tool_frames)}") from None

    @property
    def tool_frames(self) -> tuple[str, ...]:
        return tuple(self._tool_frames)

    def tool_frame_link(self, frame: str) -> str:
        """The link a tool frame is attached to."""
        return self.link_names[self._tool(frame)[0]]

    @property
    def urdf(self) -> UrdfRobot:
        """The parsed URDF the model was built from."""
        return self._urdf

    def tool_pose(self, q: np.ndarray, frame: str = "tcp") -> np.ndarray:
        """T_world_tool (4, 4). "tcp": grasp centre, z = approach direction; "flange": arm flange."""
        index, T_link_tool = self._tool(frame)
        return self.link_transforms(q)[index] @ T_link_tool

    def _ancestor_arm_joints(self, link_index: int) -> np.ndarray:
        """Mask over arm_indices of the arm joints that move ``link_index``."""
        names = set()
        i = link_index
        while i >= 0:
            if self._tree.parent_joint[i] is not None:
                names.add(self._tree.parent_joint[i])
            i = self._tree.parent_link[i]
        return np.array([self.joint_names[k] in names for k in self.arm_indices])

    def _tool_and_jacobian(self, q: np.ndarray, frame: str) -> tuple[np.ndarray, np.ndarray]:
        index, T_link_tool = self._tool(frame)
        tree = self._tree
        frames = tree.frames(q, self.T_world_base)
        T_world_tool = frames[tree.link_frame[index]] @ tree.link_offset[index] @ T_link_tool
        arm = self.arm_indices
        F = frames[tree.joint_frame[arm]]  # (n_arm, 4, 4): z axis = joint axis, origin on it
        axes = F[:, :3, 2]
        rev = tree.joint_revolute[arm]
        J = np.zeros((6, len(arm)))
        lever = T_world_tool[:3, 3] - F[:, :3, 3]
        # row-wise axes x lever, written out: np.cross costs more than the rest of this method
        moment = np.column_stack([axes[:, 1] * lever[:, 2] - axes[:, 2] * lever[:, 1],
                                  axes[:, 2] * lever[:, 0] - axes[:, 0] * lever[:, 2],
                                  axes[:, 0] * lever[:, 1] - axes[:, 1] * lever[:, 0]])
        J[:3] = np.where(rev[:, None], moment, axes).T
        J[3:] = np.where(rev[:, None], axes, 0.0).T
        J[:, ~self._tool_joint_mask[frame]] = 0.0
        return T_world_tool, J

    def jacobian(self, q: np.ndarray, frame: str = "tcp") -> np.ndarray:
        """Geometric Jacobian (6, n_arm) of the tool frame: rows [v; w] in the world frame, columns the
        arm joints (hand joints do not move the tool)."""
        return self._tool_and_jacobian(self.check_q(q), frame)[1]

    def manipulability(self, q: np.ndarray, frame: str = "tcp") -> float:
        """Yoshikawa's measure sqrt(det(J J^T)) of the tool frame (0 at a singularity)."""
        J = self.jacobian(q, frame)
        return float(np.sqrt(max(np.linalg.det(J @ J.T), 0.0)))

    def ik(self, T_world_tool: np.ndarray, *, rng: np.random.Generator, frame: str = "tcp",
           q_seed: np.ndarray | None = None, q_hand: np.ndarray | None = None,
           is_valid: Callable[[np.ndarray], bool] | None = None, restarts: int = 20,
           pos_tol: float = 1e-3, rot_tol: float = 1e-2, max_iterations: int = 150) -> np.ndarray:
        """Joint values (n_dof,) placing the tool frame at T_world_tool (4, 4): damped least squares
        within the joint limits from q_seed (default q_home), then from random configurations.
        Hand joints are held at q_hand (default the home pre-shape). ``is_valid(q) -> bool`` rejects
        solutions (e.g. colliding ones). KinematicsError when no valid solution is found."""
        from graspplan.robot.ik import solve_ik

        T_world_tool = check_transform(T_world_tool, "T_world_tool")
        q_seed = self.q_home if q_seed is None else self.check_q(q_seed, "q_seed")
        if q_hand is None:
            q_hand = self.q_home[self.hand_indices]
        q_hand = np.asarray(q_hand, dtype=float)
        if q_hand.shape != self.hand_indices.shape:
            raise RobotError(f"expected {len(self.hand_indices)} hand joint values, got shape {q_hand.shape}",
                             field="q_hand")
        return solve_ik(self, T_world_tool, rng=rng, frame=frame, q_seed=q_seed, q_hand=q_hand,
                        is_valid=is_valid, restarts=restarts, pos_tol=pos_tol, rot_tol=rot_tol,
                        max_iterations=max_iterations)

    # ---- geometry ---------------------------------------------------------------------------------
    @functools.cached_property
    def visual_shapes(self) -> tuple[VisualShape, ...]:
        """Visual meshes of every link, loaded on first use (only drawing needs them). A link with a
        visual mesh that cannot be read (a broken file, a format trimesh cannot parse) is drawn
        with its collision geometry instead; one warning names every such link."""
        shapes, unreadable = [], []
        for link in self._urdf.links:
            index = self._link_index[link.name]
            try:
                shapes += [visual_shape(geom, link.name, index) for geom in link.visuals]
            except RobotError as exc:
                unreadable.append(f"{link.name} ({exc})")
                shapes += [visual_from_collision(s) for s in self.collision_shapes if s.link_index == index]
        if unreadable:
            log.warning("robot %s: %d link(s) drawn with their collision geometry, their visual mesh cannot be "
                        "read: %s", self.name, len(unreadable), "; ".join(unreadable))
        return tuple(shapes)

    # ---- reference --------------------------------------------------------------------------------
    def pybullet_link_transforms(self, q: np.ndarray) -> np.ndarray:
        """T_world_link (n_links, 4, 4) computed by pybullet (reference for tests; slow)."""
        return self._pybullet.link_transforms(self.check_q(q))

    def __repr__(self) -> str:
        return f"RobotModel({self.name!r}, n_dof={self.n_dof}, urdf={str(self.urdf_path)!r})"


def _adjacent_links(urdf: UrdfRobot) -> frozenset[frozenset[str]]:
    """Link pairs that touch by construction: links of one rigid body (joined by fixed joints), and
    links of two rigid bodies joined by a movable joint."""
    body = {link.name: link.name for link in urdf.links}

    def find(name: str) -> str:
        while body[name] != name:
            name = body[name]
        return name

    for joint in urdf.joints:
        if joint.kind == "fixed":
            body[find(joint.child)] = find(joint.parent)
    members: dict[str, list[str]] = {}
    for link in urdf.links:
        members.setdefault(find(link.name), []).append(link.name)
    pairs = set()
    for group in members.values():
        pairs |= {frozenset((a, b)) for a in group for b in group if a != b}
    for joint in urdf.joints:
        if joint.kind != "fixed":
            pairs |= {frozenset((a, b)) for a in members[find(joint.parent)] for b in members[find(joint.child)]}
    return frozenset(pairs)


class _PybulletReference:
    """The robot loaded in its own pybullet DIRECT client (never the default client)."""

    def __init__(self, robot: RobotModel):
        import pybullet

        self._p = pybullet
        self._client = pybullet.connect(pybullet.DIRECT)
        weakref.finalize(self, _disconnect, pybullet, self._client)
        try:
            self._body = pybullet.loadURDF(str(robot.urdf_path), useFixedBase=True, physicsClientId=self._client)
        except pybullet.error as exc:
            raise RobotError(f"pybullet cannot load the URDF: {exc}", source=robot.urdf_path) from None
        p, cid = pybullet, self._client
        self._joint_of = {}
        link_of = {p.getBodyInfo(self._body, physicsClientId=cid)[0].decode(): -1}
        for i in range(p.getNumJoints(self._body, physicsClientId=cid)):
            info = p.getJointInfo(self._body, i, physicsClientId=cid)
            link_of[info[12].decode()] = i
            if info[2] != p.JOINT_FIXED:
                self._joint_of[info[1].decode()] = i
        if sorted(self._joint_of) != sorted(robot.joint_names):
            raise RobotError(f"pybullet sees movable joints {sorted(self._joint_of)}, the model "
                             f"{sorted(robot.joint_names)}", source=robot.urdf_path)
        self._links = [link_of[name] for name in robot.link_names]
        self._joint_names = robot.joint_names
        self._T_world_base = robot.T_world_base

    def link_transforms(self, q: np.ndarray) -> np.ndarray:
        p, cid = self._p, self._client
        for name, value in zip(self._joint_names, q):
            p.resetJointState(self._body, self._joint_of[name], float(value), physicsClientId=cid)
        out = np.empty((len(self._links), 4, 4))
        for row, index in enumerate(self._links):
            if index < 0:
                out[row] = np.eye(4)
                continue
            state = p.getLinkState(self._body, index, computeForwardKinematics=True, physicsClientId=cid)
            T = np.eye(4)
            T[:3, :3] = np.reshape(p.getMatrixFromQuaternion(state[5]), (3, 3))
            T[:3, 3] = state[4]
            out[row] = T
        return self._T_world_base @ out


def _disconnect(pybullet, client: int) -> None:
    try:
        pybullet.disconnect(physicsClientId=client)
    except pybullet.error:  # already gone at interpreter exit
        pass
