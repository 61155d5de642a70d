"""Forward kinematics of a URDF link tree: the hot path of collision checking.

Rigid chains are collapsed once at construction: every link hangs off the frame of its nearest
movable ancestor joint (or the root) by a constant offset. A query then multiplies only one 4x4
per movable joint. It runs compiled (numba): one configuration at a time is what IK and a
planner's validity checks ask for, and numpy's per-call overhead on 4x4 arrays would cost more
than the arithmetic. A batch runs the same compiled code per configuration, so a configuration's
link poses do not depend on whether it was asked for alone or in a batch.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
from numba import njit

from graspplan.errors import RobotError
from graspplan.robot.urdf import UrdfJoint, UrdfRobot


class ChainTables(NamedTuple):
    """What the compiled forward kinematics reads (:func:`frames_into`), n movable joints.

    Attributes:
        q_cols: (n,) column of q driving each joint frame (frames in tree order).
        static: (n, 4, 4) constant offset of each joint frame from its parent frame, z = joint axis.
        revolute: (n,) bool, False for prismatic joints.
        frame_parent: (n,) parent frame of each joint frame (0 is the root).
    """

    q_cols: np.ndarray
    static: np.ndarray
    revolute: np.ndarray
    frame_parent: np.ndarray


def kernel_array(a, dtype=float) -> np.ndarray:
    """``a`` as the one kind of array the compiled kernels are built for: C-contiguous, writable,
    aligned, of ``dtype`` (copied only when it is not that already).

    numba compiles a kernel once per combination of argument types, and a read-only, strided or
    Fortran-ordered array is another type: each would cost seconds of compilation on first use."""
    return np.require(a, dtype=dtype, requirements=("C", "W", "A"))


@njit(cache=True)
def frames_into(q, T_world_root, q_cols, static, revolute, frame_parent, out):
    """Joint frames of one configuration q (n_dof,) into out (n + 1, 4, 4); frame 0 is T_world_root
    (4, 4). A revolute joint turns its frame about z (columns 0 and 1), a prismatic one moves it
    along z (column 3 by column 2)."""
    for r in range(4):  # element by element: an array assignment would compile numba's shape checks
        for c in range(4):
            out[0, r, c] = T_world_root[r, c]
    local = np.empty((4, 4))
    for k in range(q_cols.shape[0]):
        theta = q[q_cols[k]]
        S = static[k]
        if revolute[k]:
            c, s = np.cos(theta), np.sin(theta)
            for r in range(4):
                local[r, 0] = c * S[r, 0] + s * S[r, 1]
                local[r, 1] = c * S[r, 1] - s * S[r, 0]
                local[r, 2] = S[r, 2]
                local[r, 3] = S[r, 3]
        else:
            for r in range(4):
                local[r, 0] = S[r, 0]
                local[r, 1] = S[r, 1]
                local[r, 2] = S[r, 2]
                local[r, 3] = S[r, 3] + theta * S[r, 2]
        matmul4_into(out[frame_parent[k]], local, out[k + 1])


@njit(cache=True)
def forward_kinematics_into(Q, T_world_root, q_cols, static, revolute, frame_parent, link_frame, link_offset,
                            frames_out, links_out):
    """Forward kinematics of configurations Q (m, n_dof), root poses T_world_root (m, 4, 4): the
    joint frames (:func:`frames_into`) into frames_out (m, n + 1, 4, 4), or into its one row when
    it has one (scratch, for callers that want the links only), and each link placed on its frame
    by its offset into links_out (m, n_links, 4, 4)."""
    last = frames_out.shape[0] - 1
    for c in range(Q.shape[0]):
        frames = frames_out[min(c, last)]
        frames_into(Q[c], T_world_root[c], q_cols, static, revolute, frame_parent, frames)
        offsets_into(frames, link_frame, link_offset, links_out[c])


@njit(cache=True)
def matmul4_into(A, B, out):
    """out = A @ B for (4, 4) arrays (out must not alias A or B)."""
    for r in range(4):
        for c in range(4):
            out[r, c] = A[r, 0] * B[0, c] + A[r, 1] * B[1, c] + A[r, 2] * B[2, c] + A[r, 3] * B[3, c]


@njit(cache=True)
def offsets_into(frames, frame_index, offsets, out):
    """out[i] = frames[frame_index[i]] @ offsets[i]: links (or shapes) placed on their frames."""
    for i in range(frame_index.shape[0]):
        matmul4_into(frames[frame_index[i]], offsets[i], out[i])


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
        joint_static = np.array([R_frame[p].T @ T @ R for p, T, R in zip(frame_parent, static, R_axis)])
        revolute = np.array([k != "prismatic" for k in kinds], dtype=bool)
        self.tables = ChainTables(np.array(q_cols, dtype=np.int64), joint_static.reshape(-1, 4, 4), revolute,
                                  np.array(frame_parent, dtype=np.int64))
        self.link_frame = np.array([frame_of_link[n] for n in link_names], dtype=np.int64)
        self.link_offset = np.array([R_frame[frame_of_link[n]].T @ offset_of_link[n] for n in link_names])
        # For the Jacobian: the frame whose z axis and origin are the axis and a point of each joint.
        self.joint_frame = np.empty(self.n_dof, dtype=int)
        self.joint_frame[self.tables.q_cols] = np.arange(1, len(static) + 1)
        self.joint_revolute = np.empty(self.n_dof, dtype=bool)
        self.joint_revolute[self.tables.q_cols] = revolute

    @staticmethod
    def subtree_links(urdf: UrdfRobot, root: str) -> set[str]:
        """Names of ``root`` and every link below it."""
        out, stack = set(), [root]
        while stack:
            name = stack.pop()
            out.add(name)
            stack.extend(j.child for j in urdf.joints if j.parent == name)
        return out

    def _forward(self, Q: np.ndarray, T_world_root: np.ndarray, *, frames: bool) -> tuple[np.ndarray, np.ndarray]:
        """Joint frames (m, n_movable + 1, 4, 4) (only if ``frames``; else one row of scratch) and
        link transforms (m, n_links, 4, 4) of Q (m, n_dof), T_world_root (4, 4) or (m, 4, 4)."""
        Q = kernel_array(np.atleast_2d(Q))
        T = kernel_array(np.broadcast_to(np.asarray(T_world_root, dtype=float), (len(Q), 4, 4)))
        frames_out = np.empty((len(Q) if frames else 1, len(self.tables.q_cols) + 1, 4, 4))
        links_out = np.empty((len(Q), len(self.link_names), 4, 4))
        forward_kinematics_into(Q, T, *self.tables, self.link_frame, self.link_offset, frames_out, links_out)
        return frames_out, links_out

    def link_transforms_batch(self, Q: np.ndarray, T_world_root: np.ndarray) -> np.ndarray:
        """T_world_link of every link. Q (m, n_dof), T_world_root (4, 4) or (m, 4, 4) -> (m, n_links, 4, 4).

        Each configuration exactly as :meth:`link_transforms` computes it (the same compiled
        code), so one configuration and a batch never differ in a bit."""
        return self._forward(Q, T_world_root, frames=False)[1]

    def frames(self, q: np.ndarray, T_world_root: np.ndarray) -> np.ndarray:
        """Joint frames (z = joint axis; frame 0 the root at T_world_root (4, 4)) for one q (n_dof,)
        -> (n_movable + 1, 4, 4).

        Compiled: one configuration at a time is what a sampling planner's validity checker and IK
        ask for, and numpy's per-call overhead on 4x4 arrays would dominate."""
        return self._forward(np.asarray(q, dtype=float)[None], T_world_root, frames=True)[0][0]

    def link_transforms(self, q: np.ndarray, T_world_root: np.ndarray) -> np.ndarray:
        """T_world_link of every link for one q (n_dof,) -> (n_links, 4, 4)."""
        return self._forward(np.asarray(q, dtype=float)[None], T_world_root, frames=False)[1][0]

    def link_transforms_at(self, T_world_root: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
        """For a root held at T_world_root (4, 4): a function q (n_dof,) -> T_world_link
        (n_links, 4, 4), the poses :meth:`link_transforms` gives (the same compiled code), without
        its per-call array conversions, for loops that pose one tree many times (closing a hand).

        The function reuses its buffers: the array it returns is overwritten by its next call."""
        T = np.array(T_world_root, dtype=float).reshape(1, 4, 4)  # a copy: later edits of the caller's do not count
        Q = np.empty((1, self.n_dof))
        frames_out = np.empty((1, len(self.tables.q_cols) + 1, 4, 4))
        links_out = np.empty((1, len(self.link_names), 4, 4))
        tables, link_frame, link_offset = self.tables, self.link_frame, self.link_offset

        def link_transforms(q: np.ndarray) -> np.ndarray:
            Q[0] = q
            forward_kinematics_into(Q, T, *tables, link_frame, link_offset, frames_out, links_out)
            return links_out[0]

        return link_transforms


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
