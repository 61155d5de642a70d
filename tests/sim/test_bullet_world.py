"""BulletWorld: frames agree with the numpy model, bodies are built as specified, clients never leak."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pybullet as pb
import pytest
import trimesh

from graspplan.errors import RobotError, SceneError
from graspplan.robot import load_robot
from graspplan.scene.objects import SceneObject, transform_from_xyz_rpy
from graspplan.sim import BulletWorld


def mesh_object(T_world_obj, *, mass=0.3, friction=0.6):
    """A 4 x 6 x 10 cm box given as a mesh (not a primitive) whose centre sits off the object origin."""
    mesh = trimesh.creation.box(extents=(0.04, 0.06, 0.10))
    mesh.apply_translation([0.02, -0.01, 0.05])  # the object frame is at a bottom corner region
    return SceneObject(
        name="offset_box", mesh=mesh, T_world_obj=T_world_obj, mass=mass, friction=friction,
        torsional_friction=0.003, center_of_mass=np.asarray(mesh.center_mass), source="test",
    )


@pytest.fixture(scope="module")
def robot():
    return load_robot("panda_gripper", T_world_base=transform_from_xyz_rpy([0.1, -0.2, 0.3], [0.0, 0.0, 0.7]))


@pytest.fixture(scope="module")
def table(box_scene):
    return box_scene.obstacles[0]


def test_link_frames_match_numpy_forward_kinematics(robot, table):
    rng = np.random.default_rng(3)
    T_world_obj = transform_from_xyz_rpy([0.6, 0.0, 0.0], [0.0, 0.0, 0.0])
    with BulletWorld(robot, mesh_object(T_world_obj), [table]) as world:
        for _ in range(3):
            q = rng.uniform(robot.lower, robot.upper)
            world.reset_joints(q)
            np.testing.assert_allclose(world.joint_positions(), q, atol=1e-12)
            T_model = robot.link_transforms(q)
            for name in ("panda_link0", "panda_link4", "panda_hand", "panda_leftfinger", "panda_rightfinger"):
                link_id = world.link_ids[name]
                np.testing.assert_allclose(world.link_pose(link_id), T_model[robot.link_names.index(name)], atol=1e-6)
            np.testing.assert_allclose(world.palm_pose(), T_model[robot.link_names.index("panda_hand")], atol=1e-6)


def test_object_frame_inertia_and_friction_as_specified(robot, table):
    T_world_obj = transform_from_xyz_rpy([0.6, 0.1, 0.2], [0.3, -0.4, 1.1])
    obj = mesh_object(T_world_obj)
    with BulletWorld(robot, obj, [table]) as world:
        # the object frame, not pybullet's centre-of-mass frame, comes back
        np.testing.assert_allclose(world.object_pose(), T_world_obj, atol=1e-9)
        info = pb.getDynamicsInfo(world.object_id, -1, physicsClientId=world.client)
        mass, friction, inertia_diagonal, com = info[0], info[1], np.array(info[2]), np.array(info[3])
        assert mass == pytest.approx(0.3)
        assert friction == pytest.approx(0.6)
        np.testing.assert_allclose(com, [0.02, -0.01, 0.05], atol=1e-9)
        # solid box: I = m (b^2 + c^2) / 12 about each axis
        a, b, c = 0.04, 0.06, 0.10
        expected = 0.3 / 12 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
        np.testing.assert_allclose(np.sort(inertia_diagonal), np.sort(expected), rtol=1e-6)
        for link in world.hand_link_ids:  # friction 1 on the hand: the object's own coefficient rules
            assert pb.getDynamicsInfo(world.robot_id, link, physicsClientId=world.client)[1] == pytest.approx(1.0)


def test_dropped_mesh_object_comes_to_rest_on_the_table(robot, table):
    # the offset box stands on its 4 x 6 cm face, object origin 5 mm above the table top (z = 0)
    T_world_obj = transform_from_xyz_rpy([0.6, 0.0, 0.005], [0.0, 0.0, 0.0])
    with BulletWorld(robot, mesh_object(T_world_obj), [table]) as world:
        world.reset_joints(robot.q_home)
        for _ in range(240):
            world.command(robot.q_home, np.zeros(robot.n_dof), robot.effort_limits)
            world.step()
        T_rest = world.object_pose()
    assert T_rest[2, 3] == pytest.approx(0.0, abs=2e-3)  # fell 5 mm onto the top, no sinking
    np.testing.assert_allclose(T_rest[:3, :3], np.eye(3), atol=1e-3)  # still upright
    np.testing.assert_allclose(T_rest[:2, 3], [0.6, 0.0], atol=1e-3)


def test_client_is_disconnected_on_exit_and_on_error(robot, table):
    obj = mesh_object(np.eye(4))
    with BulletWorld(robot, obj, [table]) as world:
        client = world.client
        assert pb.isConnected(physicsClientId=client)
    assert not pb.isConnected(physicsClientId=client)
    with pytest.raises(ZeroDivisionError):
        with BulletWorld(robot, obj, [table]) as world:
            client = world.client
            1 / 0
    assert not pb.isConnected(physicsClientId=client)


def test_bad_inputs_are_named(robot, table):
    obj = mesh_object(np.eye(4))
    with pytest.raises(SceneError, match="positive mass"):
        BulletWorld(robot, dataclasses.replace(obj, mass=0.0), [table])
    renamed = SimpleNamespace(
        urdf_path=robot.urdf_path, T_world_base=robot.T_world_base, hand=robot.hand,
        joint_names=(*robot.joint_names[:-1], "no_such_joint"),
    )
    with pytest.raises(RobotError, match="no_such_joint"):
        BulletWorld(renamed, obj, [table])


def test_mesh_of_separate_parts_keeps_its_gap(robot, table):
    # two 4 cm cubes 4 cm apart: one convex hull would fill the gap, the per-part compound does not
    left, right = trimesh.creation.box(extents=(0.04,) * 3), trimesh.creation.box(extents=(0.04,) * 3)
    left.apply_translation([-0.04, 0.0, 0.0])
    right.apply_translation([0.04, 0.0, 0.0])
    mesh = trimesh.util.concatenate([left, right])
    T_world_obj = transform_from_xyz_rpy([0.6, 0.0, 0.5], [0.0, 0.0, 0.0])
    obj = SceneObject(
        name="pair", mesh=mesh, T_world_obj=T_world_obj, mass=0.2, friction=0.5, torsional_friction=0.0,
        center_of_mass=np.asarray(mesh.center_mass), source="test",
    )
    with BulletWorld(robot, obj, [table]) as world:
        c = world.client
        assert len(pb.getCollisionShapeData(world.object_id, -1, physicsClientId=c)) == 2
        hit_gap = pb.rayTest([0.6, 0.0, 0.6], [0.6, 0.0, 0.4], physicsClientId=c)[0]
        hit_part = pb.rayTest([0.64, 0.0, 0.6], [0.64, 0.0, 0.4], physicsClientId=c)[0]
    assert hit_gap[0] != world.object_id
    assert hit_part[0] == world.object_id
    assert hit_part[3][2] == pytest.approx(0.52, abs=2e-3)  # the cube's top face (plus Bullet's margin)


@pytest.mark.parametrize("robot_name", ["panda_gripper", "panda_barrett"])
def test_coupled_hand_joints_move_together(robot_name, table):
    # drive only the first joint of each actuator; geared followers must track hand.expand
    robot = load_robot(robot_name)
    hand = robot.hand
    u_start = 0.25 * (hand.u_lower + hand.u_upper)
    u_goal = 0.6 * (hand.u_lower + hand.u_upper)
    q = robot.q_home.copy()
    q[robot.hand_indices] = hand.expand(u_start)
    q_goal = q.copy()
    q_goal[robot.hand_indices] = hand.expand(u_goal)
    effort = robot.effort_limits.copy()
    leaders = {int(np.flatnonzero(np.abs(hand.expand(u_start + np.eye(hand.n_actuated)[k]) - hand.expand(u_start)) > 0)[0])
               for k in range(hand.n_actuated)}
    followers = [i for i in range(len(robot.hand_indices)) if i not in leaders]
    assert followers  # both hands have coupled joints
    effort[robot.hand_indices[followers]] = 0.0  # passive: moved by the gears only
    with BulletWorld(robot, mesh_object(transform_from_xyz_rpy([0.6, 0.4, 0.0], [0.0, 0.0, 0.0])), [table]) as world:
        world.reset_joints(q)
        for _ in range(480):
            world.command(q_goal, np.zeros(robot.n_dof), effort)
            world.step()
        q_hand = world.joint_positions()[robot.hand_indices]
    np.testing.assert_allclose(q_hand, hand.expand(u_goal), atol=2e-3)


def test_coupled_hand_joints_do_not_drift_apart_while_the_arm_moves(table):
    robot = load_robot("panda_barrett")
    hand = robot.hand
    u = np.array([1.047, 1.0, 0.5, 0.0])  # spread, three flexions
    q = robot.q_home.copy()
    q[robot.hand_indices] = hand.expand(u)
    with BulletWorld(robot, mesh_object(transform_from_xyz_rpy([0.6, 0.4, 0.0], [0.0, 0.0, 0.0])), [table]) as world:
        world.reset_joints(q)
        q_target = q.copy()
        for step in range(720):  # wave the arm for 3 s: the fingers feel changing inertial loads
            q_target[robot.arm_indices] = robot.q_home[robot.arm_indices] + 0.5 * np.sin(3.0 * step / 240.0)
            world.command(q_target, np.zeros(robot.n_dof), robot.effort_limits)
            world.step()
        q_hand = world.joint_positions()[robot.hand_indices]
    np.testing.assert_allclose(q_hand, hand.expand(u), atol=2e-3)
