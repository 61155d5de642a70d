"""Joining timed segments (transit, approach, close, lift) into one trajectory."""

from __future__ import annotations

from collections.abc import Sequence
from itertools import accumulate

import numpy as np

from graspplan.errors import InputError
from graspplan.timing.trajectory import Segment, Trajectory
from graspplan.tolerances import TOL


def concatenate(trajectories: Sequence[Trajectory], labels: Sequence[str] | None = None) -> Trajectory:
    """Play ``trajectories`` one after another, each starting where and when the previous one ends.

    Every junction must be at rest in the same configuration (within ``TOL.joint_equal``, rad/m and
    rad/s, m/s). The junction sample is the next trajectory's first sample, so its acceleration is
    the one the next segment starts with; time runs on continuously.

    Args:
        trajectories: at least one, all with the same number of joints.
        labels: one label per trajectory, making each a single segment; None keeps each
            trajectory's own segments.

    Returns:
        The joined trajectory; its ``max_deviation`` is the largest of the parts'.
    """
    source = "concatenate"
    parts = list(trajectories)
    if not parts or not all(isinstance(part, Trajectory) for part in parts):
        raise InputError("expected a non-empty sequence of Trajectory", source=source, field="trajectories")
    if labels is not None and (isinstance(labels, str) or len(labels) != len(parts)):
        raise InputError(f"expected {len(parts)} labels, one per trajectory, got {labels!r}", source=source,
                         field="labels")
    n = parts[0].dof
    for i, part in enumerate(parts):
        if part.dof != n:
            raise InputError(f"has {part.dof} joints, trajectories[0] has {n}", source=source,
                             field=f"trajectories[{i}]")
        if i == 0:
            continue
        gap = np.linalg.norm(part.q[0] - parts[i - 1].q[-1])
        speeds = np.linalg.norm(parts[i - 1].qd[-1]), np.linalg.norm(part.qd[0])
        if gap > TOL.joint_equal or max(speeds) > TOL.joint_equal:
            raise InputError(f"does not start at rest where trajectories[{i - 1}] ends at rest: start gap "
                             f"{gap:.3g}, speeds {speeds[0]:.3g} and {speeds[1]:.3g}", source=source,
                             field=f"trajectories[{i}]")

    # Every part but the last drops its final sample: the next part's first sample replaces it.
    keep = [slice(0, len(part.t) - 1) for part in parts[:-1]] + [slice(0, len(parts[-1].t))]
    offsets = np.concatenate([[0.0], np.cumsum([part.duration for part in parts[:-1]])])
    first_index = list(accumulate((len(part.t) - 1 for part in parts[:-1]), initial=0))  # ints, also for one part
    segments = []
    for i, part in enumerate(parts):
        own = part.segments if labels is None else (Segment(labels[i], 0, len(part.t) - 1),)
        segments.extend(Segment(s.label, s.start + first_index[i], s.end + first_index[i]) for s in own)
    return Trajectory(
        t=np.concatenate([part.t[k] + offset for part, k, offset in zip(parts, keep, offsets)]),
        q=np.concatenate([part.q[k] for part, k in zip(parts, keep)]),
        qd=np.concatenate([part.qd[k] for part, k in zip(parts, keep)]),
        qdd=np.concatenate([part.qdd[k] for part, k in zip(parts, keep)]),
        segments=tuple(segments),
        max_deviation=max(part.max_deviation for part in parts),
    )
