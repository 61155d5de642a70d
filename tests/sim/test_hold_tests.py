"""In-hand pose changes and the tcp paths of shake and transport."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from graspplan.robot import load_robot
from graspplan.sim.hold_tests import pose_change, tcp_path_targets


def test_pose_change_measures_the_centre_of_mass_and_the_angle():
    rng = np.random.default_rng(0)
    for angle in [*rng.uniform(0.0, np.pi, size=5), 1e-9, np.pi - 1e-7]:  # up to a half turn, both ends
        T_ref = np.eye(4)
        T_ref[:3, :3] = Rotation.random(random_state=1).as_matrix()
        T_ref[:3, 3] = rng.normal(size=3)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        p_com = rng.normal(size=3) * 0.05
        # turn about the centre of mass: it stays put, the angle is the turn
        T_turn = np.eye(4)
        T_turn[:3, :3] = Rotation.from_rotvec(angle * axis).as_matrix()
        T = T_ref @ np.linalg.inv(_at(p_com)) @ T_turn @ _at(p_com)
        slip, degrees = pose_change(T_ref, T, p_com)
        assert slip == pytest.approx(0.0, abs=1e-12)
        assert degrees == pytest.approx(np.degrees(angle))
        # turn about the origin: the centre of mass moves on a chord 2 r sin(angle / 2)
        slip, degrees = pose_change(T_ref, T_ref @ T_turn, p_com)
        r = np.linalg.norm(p_com - axis * (axis @ p_com))
        assert slip == pytest.approx(2 * r * np.sin(angle / 2))


def _at(p):
    T = np.eye(4)
    T[:3, 3] = -p
    return T


def test_tcp_path_targets_move_the_tcp_along_the_offsets():
    robot = load_robot("panda_barrett")
    q0 = robot.q_home
    offsets = np.linspace(0.0, 0.1, 11)[:, None] * np.array([0.0, 0.6, 0.8])
    q_arm = tcp_path_targets(robot, q0, offsets)
    T0 = robot.tool_pose(q0)
    for q, offset in zip(q_arm, offsets):
        q_full = q0.copy()
        q_full[robot.arm_indices] = q
        T = robot.tool_pose(q_full)
        np.testing.assert_allclose(T[:3, 3], T0[:3, 3] + offset, atol=1e-3)
        assert pose_change(T0, T, np.zeros(3))[1] < 1.0  # orientation kept (IK tolerance 0.01 rad)
    assert np.max(np.abs(np.diff(q_arm, axis=0))) < 0.2  # one branch, no jumps
