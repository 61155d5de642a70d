"""Forward kinematics of a URDF link tree in numpy: the hot path of collision checking.

Rigid chains are collapsed once at construction: every link hangs off the frame of its nearest
movable ancestor joint (or the root) by a constant offset. A query then multiplies only one 4x4
per movable joint, and places all links with a single batched matrix product.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from graspplan.errors import RobotError
from graspplan.robot.urdf import UrdfJoint, UrdfRobot


class KinematicTree:
    """FK of the subtree of ``urdf`` below ``root``.

    Args:
        urdf: the parsed URDF.
        root: the link whose pose is given at query time (the robot base, or a hand's palm).
        joint_names: the movable joints of the subtree in the order of the q vectors passed in.
            Every movable joint of the subtree must be listed exactly once.

    Attributes:
        link_names: links of the subtree, root first, parents before children.
        parent_link: for each link, the index of its parent link (-1 for the root).
        parent_joint: for each link, the name of the joint that carries it (None for the root).
    """

    def __init__(self, urdf: UrdfRobot, root: str, joint_names: Sequence[str]):
        by_parent: dict[str, list[UrdfJoint]] = {}
        for joint in urdf.joints:
            by_parent.setdefault(joint.parent, []).append(joint)
        urdf.link(root)  # raises for an unknown root
        link_names, parent_link, parent_joint, order = [root], [-1], [None], []
        stack = [root]
        while stack:  # breadth-first, children in file order
            name = stack.pop(0)
            for joint in by_parent.get(name, []):
                link_names.append(joint.child)
                parent_link.append(link_names.index(name))
                parent_joint.append(joint)
                order.append(joint)
                stack.append(joint.child)
        movable = [j for j in order if j.kind != "fixed"]
        q_index = {name: i for i, name in enumerate(joint_names)}
        if sorted(q_index) != sorted(j.name for j in movable) or len(q_index) != len(joint_names):
            raise RobotError(f"joint list {list(joint_names)} does not match the movable joints below {root!r}: "
                             f"{[j.name for j in movable]}", source=urdf.path, field="joints")
        self.link_names = tuple(link_names)
        self.parent_link = np.array(parent_link)
        self.parent_joint = tuple(j.name if j is not None else None for j in parent_joint)
        self.n_dof = len(joint_names)

        # Frame 0 is the root; frame k+1 is the child frame of the k-th movable joint (tree order).
        frame_of_link = {root: 0}
        offset_of_link = {root: np.eye(4)}  # T_frame_link
        static, frame_parent, kinds, axes, q_cols = [], [], [], [], []
        for joint in order:
            T_frame_joint = offset_of_link[joint.parent] @ joint.T_parent_joint
            if joint.kind == "fixed":
                frame_of_link[joint.child] = frame_of_link[joint.parent]
                offset_of_link[joint.child] = T_frame_joint
                continue
            static.append(T_frame_joint)
            frame_parent.append(frame_of_link[joint.parent])
            kinds.append(joint.kind)
            axes.append(joint.axis)
            q_cols.append(q_index[joint.name])
            frame_of_link[joint.child] = len(static)
            offset_of_link[joint.child] = np.eye(4)
        # Each movable-joint frame is turned so that its z axis is the joint axis (R_axis); a joint
        # then only rotates about / slides along z, which costs a few multiply-adds per query.
        R_axis = np.array([_rotation_z_to(a) for a in axes]).reshape(-1, 4, 4)
        R_frame = np.concatenate([np.eye(4)[None], R_axis])  # frame 0 is the root itself
        self._static = np.array([R_frame[p].T @ T @ R
                                 for p, T, R in zip(frame_parent, static, R_axis)]).reshape(-1, 4, 4)
        self._frame_parent = tuple(frame_parent)
        self._revolute = np.array([k != "prismatic" for k in kinds], dtype=bool)
        self._q_cols = np.array(q_cols, dtype=int)
        self.link_frame = np.array([frame_of_link[n] for n in link_names])
        self.link_offset = np.array([R_frame[frame_of_link[n]].T @ offset_of_link[n] for n in link_names])
        self._identity_offset = [bool(np.array_equal(T, np.eye(4))) for T in self.link_offset]
        # For the Jacobian: the frame whose z axis and origin are the axis and a point of each joint.
        self.joint_frame = np.empty(self.n_dof, dtype=int)
        self.joint_frame[self._q_cols] = np.arange(1, len(static) + 1)
        self.joint_revolute = np.empty(self.n_dof, dtype=bool)
        self.joint_revolute[self._q_cols] = self._revolute

    @staticmethod
    def subtree_links(urdf: UrdfRobot, root: str) -> set[str]:
        """Names of ``root`` and every link below it."""
        out, stack = set(), [root]
        while stack:
            name = stack.pop()
            out.add(name)
            stack.extend(j.child for j in urdf.joints if j.parent == name)
        return out

    def frames_batch(self, Q: np.ndarray, T_world_root: np.ndarray) -> np.ndarray:
        """Joint frames (z = joint axis), frame 0 the root, joint-major: Q (m, n_dof); T_world_root
        (4, 4) or (m, 4, 4) -> (n_movable + 1, m, 4, 4).

        Per joint, the parent frames times the joint's constant offset is one (4m x 4) @ (4 x 4)
        product, and the joint motion is applied column-wise (Rz turns columns 0 and 1, Tz moves
        column 3 along column 2): far cheaper than m small 4x4 products."""
        m = Q.shape[0]
        theta = Q[:, self._q_cols]
        cos, sin = np.cos(theta), np.sin(theta)
        frames = np.empty((len(self._q_cols) + 1, m, 4, 4))
        frames[0] = T_world_root
        for k, parent in enumerate(self._frame_parent):
            P = (frames[parent].reshape(4 * m, 4) @ self._static[k]).reshape(m, 4, 4)
            out = frames[k + 1]
            if self._revolute[k]:
                c, s = cos[:, k, None], sin[:, k, None]
                out[..., 0] = c * P[..., 0] + s * P[..., 1]
                out[..., 1] = c * P[..., 1] - s * P[..., 0]
                out[..., 2:] = P[..., 2:]
            else:
                out[..., :3] = P[..., :3]
                out[..., 3] = P[..., 3] + theta[:, k, None] * P[..., 2]
        return frames

    def link_transforms_batch(self, Q: np.ndarray, T_world_root: np.ndarray) -> np.ndarray:
        """T_world_link of every link. Q (m, n_dof) -> (m, n_links, 4, 4)."""
        if Q.shape[0] == 1 and np.ndim(T_world_root) == 2:  # the one-configuration path is cheaper
            return self.link_transforms(Q[0], T_world_root)[None]
        frames = self.frames_batch(Q, T_world_root)
        m = Q.shape[0]
        out = np.empty((m, len(self.link_names), 4, 4))
        for i, (frame, offset) in enumerate(zip(self.link_frame, self.link_offset)):
            if self._identity_offset[i]:
                out[:, i] = frames[frame]
            else:
                out[:, i] = (frames[frame].reshape(4 * m, 4) @ offset).reshape(m, 4, 4)
        return out

    def frames(self, q: np.ndarray, T_world_root: np.ndarray) -> np.ndarray:
        """Joint frames for one q (n_dof,) -> (n_movable + 1, 4, 4), as :meth:`frames_batch`.

        The same computation without the batch axis: one configuration at a time is what a sampling
        planner's validity checker asks for, and small arrays are cheaper."""
        theta = q[self._q_cols]
        c = np.where(self._revolute, np.cos(theta), 1.0)[:, None]
        s = np.where(self._revolute, np.sin(theta), 0.0)[:, None]
        d = np.where(self._revolute, 0.0, theta)[:, None]
        static = self._static
        local = static.copy()
        local[..., 0] = c * static[..., 0] + s * static[..., 1]
        local[..., 1] = c * static[..., 1] - s * static[..., 0]
        local[..., 3] += d * static[..., 2]
        frames = np.empty((len(local) + 1, 4, 4))
        frames[0] = T_world_root
        for k, parent in enumerate(self._frame_parent):
            np.matmul(frames[parent], local[k], out=frames[k + 1])
        return frames

    def link_transforms(self, q: np.ndarray, T_world_root: np.ndarray) -> np.ndarray:
        """T_world_link of every link for one q (n_dof,) -> (n_links, 4, 4)."""
        return self.frames(q, T_world_root)[self.link_frame] @ self.link_offset


def _rotation_z_to(axis: np.ndarray) -> np.ndarray:
    """A (4, 4) rotation whose z axis is the unit vector ``axis`` (the identity for +z)."""
    z = np.asarray(axis, dtype=float)
    if np.allclose(z, [0.0, 0.0, 1.0], rtol=0.0, atol=1e-12):
        return np.eye(4)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    return T
