"""Inverse kinematics: reaches sampled reachable poses, respects limits and filters, fails clearly."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from graspplan.errors import KinematicsError, RobotError
from graspplan.robot.ik import rotation_error


def pose_error(T_a, T_b):
    rotation = Rotation.from_matrix(T_a[:3, :3] @ T_b[:3, :3].T)
    return np.linalg.norm(T_a[:3, 3] - T_b[:3, 3]), np.linalg.norm(rotation.as_rotvec())


def test_rotation_error_is_the_signed_rotation_vector_that_turns_r_to_the_target():
    rng = np.random.default_rng(0)
    for angle in (1e-7, 0.3, 2.0, 3.0, np.pi - 1e-7):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = Rotation.random(random_state=1).as_matrix()
        R_target = Rotation.from_rotvec(angle * axis).as_matrix() @ R
        error = rotation_error(R_target, R)
        # turning R by the error (world frame) gives the target: a sign error turns it the other way
        np.testing.assert_allclose(Rotation.from_rotvec(error).as_matrix() @ R, R_target, atol=1e-6)
        if angle < 3.1:  # below pi the rotation vector is unique: sign and size
            np.testing.assert_allclose(error, angle * axis, atol=1e-6)


def test_ik_reaches_random_reachable_poses(robot):
    rng = np.random.default_rng(11)
    trials, reached = 100, 0
    for _ in range(trials):
        T_target = robot.tool_pose(rng.uniform(robot.lower, robot.upper))
        try:
            q = robot.ik(T_target, rng=rng)
        except KinematicsError:
            continue
        pos, rot = pose_error(robot.tool_pose(q), T_target)
        assert pos <= 1e-3 and rot <= 1e-2
        assert np.all(q >= robot.lower) and np.all(q <= robot.upper)
        reached += 1
    assert reached >= 0.95 * trials


def test_ik_holds_the_hand_and_honours_is_valid(panda_barrett):
    robot = panda_barrett
    q_goal = robot.q_home.copy()
    q_goal[:7] += [0.4, 0.2, -0.3, 0.3, 0.2, -0.2, 0.5]
    T_goal = robot.tool_pose(q_goal)
    q_hand = robot.hand.expand(robot.hand.preshapes["spherical"])
    first = robot.ik(T_goal, rng=np.random.default_rng(12), q_hand=q_hand)  # unfiltered, from q_home
    asked = []

    def not_near_the_first(q):  # refuse the solution found without a filter
        asked.append(q)
        return bool(np.linalg.norm(q - first) > 0.2)

    q = robot.ik(T_goal, rng=np.random.default_rng(12), q_hand=q_hand, is_valid=not_near_the_first)
    np.testing.assert_array_equal(q[robot.hand_indices], q_hand)
    # The filter saw the first solution again and refused it; the answer is the one it accepted.
    assert len(asked) >= 2 and np.linalg.norm(asked[0] - first) <= 0.2
    np.testing.assert_array_equal(q, asked[-1])
    # A different arm configuration that still reaches the goal, measured with pybullet's kinematics.
    assert np.linalg.norm(q - first) > 0.2
    palm = robot.link_index("bh_palm")
    T_world_palm = robot.pybullet_link_transforms(q)[palm]
    p_tcp = T_world_palm[:3, :3] @ [0.0, 0.0, 0.12] + T_world_palm[:3, 3]  # the spec's tcp: 12 cm along palm z
    pos, rot = pose_error(np.block([[T_world_palm[:3, :3], p_tcp[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]]),
                          T_goal)
    assert pos <= 1e-3 and rot <= 1e-2


def test_ik_reports_rejections_by_is_valid(panda_gripper):
    rng = np.random.default_rng(13)
    T = panda_gripper.tool_pose(panda_gripper.q_home)
    with pytest.raises(KinematicsError, match="rejected by is_valid"):
        panda_gripper.ik(T, rng=rng, restarts=2, is_valid=lambda q: False)


def test_unreachable_pose_raises_a_clear_error(panda_gripper):
    T = np.eye(4)
    T[:3, 3] = [2.0, 0.0, 0.5]  # the Panda reaches about 0.85 m
    with pytest.raises(KinematicsError, match=r"no inverse kinematics solution for tool frame 'tcp' at position \[2"):
        panda_gripper.ik(T, rng=np.random.default_rng(14), restarts=3)


def test_ik_rejects_bad_input(panda_gripper):
    with pytest.raises(RobotError, match="T_world_tool"):
        panda_gripper.ik(np.eye(3), rng=np.random.default_rng(0))
    with pytest.raises(RobotError, match="unknown tool frame 'wrist'; frames: tcp, flange"):
        panda_gripper.ik(np.eye(4), rng=np.random.default_rng(0), frame="wrist")
