"""The shipped UR5 with the three-finger hand: made by graspplan robot setup, kinematics against
pybullet, inverse kinematics, and a plan on the shipped tabletop."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from graspplan.robot import load_robot
from graspplan.robot.registry import ROBOTS_DIR
from graspplan.robot.spec import RobotSpec
from graspplan.scene.acm import random_configurations
from graspplan.schema import load_yaml_model

HERE = Path(__file__).resolve().parent
UR5 = "example-robot-data:cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur5_joint_limited_robot.urdf"


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5_barrett")


def test_the_shipped_spec_is_what_robot_setup_writes():
    from graspplan.assistant import propose_spec

    path = ROBOTS_DIR / "ur5_barrett.yaml"
    proposal = propose_spec(UR5, "tool0", path, hand=str(ROBOTS_DIR / "barrett_hand.urdf"))
    assert proposal.spec == load_yaml_model(RobotSpec, path)


def test_fk_agrees_with_pybullet(ur5):
    for q in random_configurations(ur5, np.random.default_rng(5), 20):
        np.testing.assert_allclose(ur5.link_transforms(q), ur5.pybullet_link_transforms(q), atol=1e-6)


def test_fk_with_a_base_pose_agrees_with_pybullet():
    T_world_base = np.eye(4)
    T_world_base[:3, :3] = Rotation.from_euler("xyz", [0.0, 0.3, 1.2]).as_matrix()
    T_world_base[:3, 3] = [0.2, -0.4, 0.75]
    robot = load_robot("ur5_barrett", T_world_base=T_world_base)
    q = random_configurations(robot, np.random.default_rng(6), 1)[0]
    np.testing.assert_allclose(robot.link_transforms(q), robot.pybullet_link_transforms(q), atol=1e-6)


def test_ik_reaches_poses_of_random_configurations(ur5):
    rng = np.random.default_rng(7)
    for q in random_configurations(ur5, rng, 10):
        q[ur5.hand_indices] = ur5.q_home[ur5.hand_indices]
        T_target = ur5.tool_pose(q)
        T = ur5.tool_pose(ur5.ik(T_target, rng=rng))
        assert np.linalg.norm(T[:3, 3] - T_target[:3, 3]) <= 1e-3
        assert Rotation.from_matrix(T[:3, :3] @ T_target[:3, :3].T).magnitude() <= 1e-2


def test_a_tabletop_plan_is_timed_within_the_limits_and_collision_free():
    from graspplan.experiment.config import load_config
    from graspplan.experiment.pipeline import prepare, run_planner
    from graspplan.timing import limit_ratios

    prepared = prepare(load_config(HERE / "ur5_tabletop.yaml"))
    result = run_planner(prepared)
    assert result.solved, result.message
    assert prepared.scene.robot.name == "ur5_barrett"
    trajectory = result.trajectory
    ratios = limit_ratios(trajectory, prepared.limits.velocity, prepared.limits.acceleration)
    assert ratios.velocity <= 1 + 1e-9 and ratios.acceleration <= 1 + 1e-9
    approach = trajectory.segment("approach")
    assert not any(prepared.scene.collision.in_collision(q) for q in trajectory.q[: approach.end + 1])
    assert result.grasp.force_closure and result.grasp.n_contacts >= 3
