"""How close a sampled trajectory comes to its joint velocity, acceleration and jerk limits."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from graspplan.timing.trajectory import Trajectory
from graspplan.timing.validation import check_limit_vector


@dataclass(frozen=True)
class LimitRatios:
    """Largest |value| / limit over all samples and joints, per kind (1.0 = exactly at the limit).

    Attributes:
        velocity: of qd against the velocity limits.
        acceleration: of qdd against the acceleration limits.
        jerk: of the finite-difference jerk (qdd[i+1] - qdd[i]) / (t[i+1] - t[i]) against the jerk
            limits; 0 when no jerk limits were given or there is a single sample.
    """

    velocity: float
    acceleration: float
    jerk: float

    @property
    def worst(self) -> float:
        """The largest of the three ratios."""
        return max(self.velocity, self.acceleration, self.jerk)


def limit_ratios(trajectory: Trajectory, velocity_limits: ArrayLike, acceleration_limits: ArrayLike,
                 jerk_limits: ArrayLike | None = None) -> LimitRatios:
    """Per-kind worst ratios of ``trajectory``'s samples to the limits (each shape (n,), > 0).

    The jerk is the mean jerk between consecutive samples: a trajectory whose acceleration is
    continuous and within the jerk limit everywhere can never exceed it, whatever the sampling.
    """
    n = trajectory.dof
    source = "check_limits"
    vel = check_limit_vector(velocity_limits, n, "velocity_limits", source)
    acc = check_limit_vector(acceleration_limits, n, "acceleration_limits", source)
    jerk_ratio = 0.0
    if jerk_limits is not None:
        jerk = check_limit_vector(jerk_limits, n, "jerk_limits", source)
        if trajectory.t.size > 1:
            mean_jerk = np.diff(trajectory.qdd, axis=0) / np.diff(trajectory.t)[:, None]
            jerk_ratio = float(np.max(np.abs(mean_jerk) / jerk))
    return LimitRatios(
        velocity=float(np.max(np.abs(trajectory.qd) / vel)),
        acceleration=float(np.max(np.abs(trajectory.qdd) / acc)),
        jerk=jerk_ratio,
    )


def check_limits(trajectory: Trajectory, velocity_limits: ArrayLike, acceleration_limits: ArrayLike,
                 jerk_limits: ArrayLike | None = None) -> float:
    """The worst ratio of any sample to its limit; <= 1 means every sample respects every limit."""
    return limit_ratios(trajectory, velocity_limits, acceleration_limits, jerk_limits).worst
