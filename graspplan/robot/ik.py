"""Inverse kinematics of a tool frame: damped least squares within joint limits, random restarts."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation

from graspplan.errors import KinematicsError

if TYPE_CHECKING:
    from graspplan.robot.model import RobotModel

DAMPING = 0.02
"""Damping lambda of the least-squares step (m or rad): bounds the step near singularities."""
MAX_STEP = 0.6
"""Largest change of any joint in one iteration (rad or m), so steps stay in the linear regime."""
STALL_ITERATIONS = 15
"""Give up on a start when the error has not dropped by 1% over this many iterations."""


def rotation_error(R_target: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of R_target R^T in the world frame: the axis-angle that turns R to R_target."""
    R_err = R_target @ R.T
    cos_angle = np.clip((np.trace(R_err) - 1.0) / 2.0, -1.0, 1.0)
    v = np.array([R_err[2, 1] - R_err[1, 2], R_err[0, 2] - R_err[2, 0], R_err[1, 0] - R_err[0, 1]])
    if cos_angle > 1.0 - 1e-12:
        return 0.5 * v
    if cos_angle < -1.0 + 1e-6:  # near pi the antisymmetric part vanishes: use the robust routine
        return Rotation.from_matrix(R_err).as_rotvec()
    angle = np.arccos(cos_angle)
    return angle / (2.0 * np.sin(angle)) * v


def solve_ik(robot: RobotModel, T_world_tool: np.ndarray, *, rng: np.random.Generator, frame: str,
             q_seed: np.ndarray, q_hand: np.ndarray, is_valid: Callable[[np.ndarray], bool] | None,
             restarts: int, pos_tol: float, rot_tol: float, max_iterations: int) -> np.ndarray:
    """See :meth:`RobotModel.ik`. Starts from q_seed, then from ``restarts`` uniform random arm
    configurations; returns the first converged solution that ``is_valid`` accepts."""
    arm = robot.arm_indices
    lower, upper = robot.lower[arm], robot.upper[arm]
    p_target, R_target = T_world_tool[:3, 3], T_world_tool[:3, :3]
    best = (np.inf, np.inf)
    rejected = 0
    damping = DAMPING**2 * np.eye(6)
    for attempt in range(restarts + 1):
        q = np.empty(robot.n_dof)
        q[robot.hand_indices] = q_hand
        q[arm] = np.clip(q_seed[arm], lower, upper) if attempt == 0 else rng.uniform(lower, upper)
        history = []
        for _ in range(max_iterations):
            T, J = robot._tool_and_jacobian(q, frame)
            error = np.concatenate([p_target - T[:3, 3], rotation_error(R_target, T[:3, :3])])
            pos_err, rot_err = np.linalg.norm(error[:3]), np.linalg.norm(error[3:])
            if pos_err + rot_err < sum(best):
                best = (pos_err, rot_err)
            if pos_err <= pos_tol and rot_err <= rot_tol:
                if is_valid is None or is_valid(q.copy()):
                    return q
                rejected += 1
                break
            total = pos_err + rot_err
            history.append(total)
            if len(history) > STALL_ITERATIONS and total > 0.99 * history[-STALL_ITERATIONS]:
                break
            dq = J.T @ np.linalg.solve(J @ J.T + damping, error)
            largest = np.max(np.abs(dq))
            if largest > MAX_STEP:
                dq *= MAX_STEP / largest
            q[arm] = np.clip(q[arm] + dq, lower, upper)
    why = f"; {rejected} converged solutions rejected by is_valid" if rejected else ""
    raise KinematicsError(
        f"no inverse kinematics solution for tool frame {frame!r} at position "
        f"{np.array2string(p_target, precision=3)} after {restarts + 1} starts (closest: "
        f"{best[0]:.3g} m, {best[1]:.3g} rad; tolerance {pos_tol:g} m, {rot_tol:g} rad){why}")
