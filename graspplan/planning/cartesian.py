"""Small Cartesian moves of the tcp by Jacobian pseudo-inverse steps (approach and lift motions)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from graspplan.planning.problem import PlanningModel
from graspplan.planning.space import ConfigSpace
from graspplan.ranges import check_ranges, ranged
from graspplan.tolerances import TOL


STEPS_WHY = ("each step is a Jacobian solve and a collision check, and an approach or a lift takes at most "
             "this many of them")
RESOLUTION_WHY = "motions are collision-checked every `resolution` rad: at 1 mrad a 1 rad motion takes 1000 checks"


def check_direction(direction, name: str) -> None:
    """ValueError unless ``direction`` is a finite, non-zero 3-vector."""
    vector = np.asarray(direction, dtype=float)
    if vector.shape != (3,) or not np.all(np.isfinite(vector)) or np.linalg.norm(vector) == 0:
        raise ValueError(f"{name}: expected a finite non-zero 3-vector, got {direction!r}")


@dataclass(frozen=True)
class StepLimits:
    """Limits of one Cartesian step.

    Attributes:
        max_translation: largest tcp translation per step, m (Vahrenkamp et al.: 10 mm).
        max_rotation: largest tcp rotation per step, rad (10 degrees).
        damping: damping of the least-squares inverse (unit-free; 0 = plain pseudo-inverse).

    The ranges are the fields' declarations (:mod:`graspplan.ranges`).
    """

    max_translation: float = ranged(0.01, ge=1e-4, le=0.1)
    max_rotation: float = ranged(math.radians(10.0), ge=1e-3, le=math.pi / 2)
    damping: float = ranged(1e-3, ge=0.0, le=1.0)

    def __post_init__(self) -> None:
        check_ranges(self)


def rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation vector (axis * angle, rad, shape (3,)) turning unit vector a onto unit vector b by the
    smallest angle; zero if they are parallel (an anti-parallel pair also gives zero: no unique axis)."""
    axis = np.cross(a, b)
    s = float(np.linalg.norm(axis))
    if s < TOL.unit_normal:
        return np.zeros(3)
    return axis / s * math.atan2(s, float(np.dot(a, b)))


def damped_pinv_step(J: np.ndarray, twist: np.ndarray, damping: float) -> np.ndarray:
    """Joint step dq (n_arm,) that best produces twist (6,) [v; w]: J^T (J J^T + d^2 I)^-1 twist."""
    JJt = J @ J.T + damping**2 * np.eye(J.shape[0])
    return J.T @ np.linalg.solve(JJt, twist)


def cartesian_step(
    model: PlanningModel,
    x: np.ndarray,
    p_target: np.ndarray,
    orientation: np.ndarray | None,
    limits: StepLimits,
) -> np.ndarray:
    """One step of the tcp toward position p_target (3,) and, if given, an orientation: an approach
    axis (3,) (turned onto by the smallest rotation) or a full rotation R_world_tcp (3, 3).

    The whole twist is scaled down so that neither its translation nor its rotation exceeds the
    limits; the hand coordinates of x are kept. Returns the new configuration (n,).
    """
    T = model.tcp_pose(x)
    v = p_target - T[:3, 3]
    if orientation is None:
        w = np.zeros(3)
    elif np.shape(orientation) == (3, 3):
        w = Rotation.from_matrix(orientation @ T[:3, :3].T).as_rotvec()
    else:
        w = rotation_between(T[:3, 2], orientation)
    scale = 1.0
    nv, nw = float(np.linalg.norm(v)), float(np.linalg.norm(w))
    if nv > limits.max_translation:
        scale = min(scale, limits.max_translation / nv)
    if nw > limits.max_rotation:
        scale = min(scale, limits.max_rotation / nw)
    J = model.tcp_jacobian(x)
    x_new = np.array(x, dtype=float)
    x_new[: model.n_arm] += damped_pinv_step(J, scale * np.concatenate([v, w]), limits.damping)
    return x_new


def cartesian_path(
    model: PlanningModel,
    space: ConfigSpace,
    x0: np.ndarray,
    p_goal: np.ndarray,
    orientation: np.ndarray | None,
    limits: StepLimits,
    *,
    tolerance: float = 1e-3,
    max_steps: int = 200,
) -> np.ndarray | None:
    """Move the tcp from configuration x0 to position p_goal (3,) (and an orientation as in
    :func:`cartesian_step`, if given) by :func:`cartesian_step` steps, every motion checked in
    ``space``.

    Returns the configurations from x0 to the end, shape (k, n), or None if a joint limit or a
    collision blocks the way, the distance grows, or ``max_steps`` do not get within ``tolerance`` (m).
    """
    states, x, previous = [np.asarray(x0, dtype=float)], np.asarray(x0, dtype=float), np.inf
    for _ in range(max_steps):
        dist = float(np.linalg.norm(p_goal - model.tcp_pose(x)[:3, 3]))
        if dist <= tolerance:
            return np.array(states)
        if dist > previous:
            return None
        previous = dist
        x_new = cartesian_step(model, x, p_goal, orientation, limits)
        if not space.within_bounds(x_new) or not space.motion_valid(x, x_new):
            return None
        states.append(x_new)
        x = x_new
    return None
