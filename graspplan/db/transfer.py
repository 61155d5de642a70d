"""Carrying a stored grasp over to a new object: principal-axes alignment, then approach-and-close.

A grasp of a database object is a hand pose ``T_obj_tcp`` in that object's frame. To try it on a
query object of similar shape:

1. **align**: express the pose in the stored object's principal frame (centre of mass, principal
   axes largest extent first, see :class:`~graspplan.db.descriptor.PrincipalFrame`), stretch its
   position along each principal axis by the ratio of the two objects' extents along it (a grasp
   near the end of a long object lands near the end of the query, a grasp across the middle stays
   across the middle), keep its orientation in that frame, and put it in the query's principal
   frame;
2. **refine**: the aligned pose becomes an approach hypothesis on the query (aim point the aligned
   tcp, approach direction and roll its z and x axes, the stored standoff and pre-shape), which
   synthesis evaluates as any other (:class:`~graspplan.grasps.synthesis.HypothesisEvaluator`):
   the hand starts well back along the approach, moves in until it touches the query mesh, backs
   off by the standoff, closes until contact and is analysed on the query (force closure,
   epsilon). The refined grasp is the query's own, so nothing about the stored object's quality is
   assumed to carry over: every transferred grasp is re-scored.
"""

from __future__ import annotations

import numpy as np

from graspplan.db.descriptor import PrincipalFrame
from graspplan.grasps.grasp_set import GraspSet
from graspplan.grasps.hypotheses import SOURCES, Hypotheses, frames_from_approach


def align_tcp_poses(T_src_tcp: np.ndarray, frame_src: PrincipalFrame, frame_dst: PrincipalFrame) -> np.ndarray:
    """Grasp-centre poses (n, 4, 4) in a source object's frame carried to a destination object's frame
    by principal-axes alignment (positions stretched by the extent ratios along the axes)."""
    T_src_tcp = np.asarray(T_src_tcp, dtype=float).reshape(-1, 4, 4)
    T_principal_tcp = np.linalg.inv(frame_src.T_obj_principal) @ T_src_tcp
    stretch = np.asarray(frame_dst.extents, float) / np.asarray(frame_src.extents, float)
    T_principal_tcp[:, :3, 3] *= stretch
    return frame_dst.T_obj_principal @ T_principal_tcp


def roll_of(R_obj_tcp: np.ndarray) -> np.ndarray:
    """Roll angles (n,) [rad] that make :func:`~graspplan.grasps.hypotheses.frames_from_approach`
    give back the rotations R_obj_tcp (n, 3, 3) from their z axes."""
    R = np.asarray(R_obj_tcp, dtype=float).reshape(-1, 3, 3)
    R0 = frames_from_approach(R[:, :, 2], np.zeros(len(R)))
    x = R[:, :, 0]
    return np.arctan2(np.sum(x * R0[:, :, 1], axis=1), np.sum(x * R0[:, :, 0], axis=1))


def transfer_hypotheses(grasps: GraspSet, frame_src: PrincipalFrame, frame_dst: PrincipalFrame,
                        preshape_names: tuple[str, ...]) -> Hypotheses:
    """The stored ``grasps`` (source object frame) as approach hypotheses on the destination object.

    Args:
        grasps: grasps of the source object.
        frame_src, frame_dst: the two objects' principal frames.
        preshape_names: the pre-shape names the hypotheses index (must contain the grasps' own).
    """
    T_dst_tcp = align_tcp_poses(grasps.T_obj_tcp, frame_src, frame_dst)
    names = [grasps.preshape_names[i] for i in grasps.preshape]
    return Hypotheses(
        p_obj=T_dst_tcp[:, :3, 3].copy(),
        approach_obj=T_dst_tcp[:, :3, 2].copy(),
        roll=roll_of(T_dst_tcp[:, :3, :3]),
        standoff=np.asarray(grasps.standoff, float).copy(),
        preshape=np.array([preshape_names.index(n) for n in names], dtype=np.int64),
        preshape_names=tuple(preshape_names),
        source=np.full(len(grasps), SOURCES.index("transfer"), dtype=np.int64),
    )


def concat_hypotheses(parts: list[Hypotheses], preshape_names: tuple[str, ...]) -> Hypotheses:
    """Hypotheses sharing ``preshape_names``, one after the other."""
    if not parts:
        empty = np.zeros(0)
        return Hypotheses(np.zeros((0, 3)), np.zeros((0, 3)), empty, empty.copy(), np.zeros(0, dtype=np.int64),
                          tuple(preshape_names), np.zeros(0, dtype=np.int64))
    return Hypotheses(
        p_obj=np.concatenate([h.p_obj for h in parts]),
        approach_obj=np.concatenate([h.approach_obj for h in parts]),
        roll=np.concatenate([h.roll for h in parts]),
        standoff=np.concatenate([h.standoff for h in parts]),
        preshape=np.concatenate([h.preshape for h in parts]),
        preshape_names=tuple(preshape_names),
        source=np.concatenate([h.source for h in parts]),
    )
