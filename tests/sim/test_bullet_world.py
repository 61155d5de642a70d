"""BulletWorld: frames agree with the numpy model, bodies are built as specified, the hand is driven by
one motor per actuator, penetrations and self-collision agree with fcl and trimesh, snapshots
restore exactly, clients never leak."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pybullet as pb
import pytest
import trimesh

from graspplan.errors import RobotError, SceneError
from graspplan.robot import load_robot
from graspplan.scene.objects import Primitive, SceneObject, transform_from_xyz_rpy
from graspplan.sim import BulletWorld, actuator_effort_limits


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
            world.reset(q)
            np.testing.assert_allclose(world.joint_positions(), q, atol=1e-12)
            T_model = robot.link_transforms(q)
            for name in ("panda_link0", "panda_link4", "panda_hand", "panda_leftfinger", "panda_rightfinger"):
                np.testing.assert_allclose(world.link_pose(name), T_model[robot.link_names.index(name)], atol=1e-6)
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


def test_every_robot_link_with_mass_has_rotational_inertia(table):
    """The Allegro URDF's distal links carry inertia tensors no body can have (principal moments
    2.3, 3.5 and 7.3e-6 kg m^2: the two smaller sum to less than the largest); pybullet, told to
    read the file's inertias, zeroes them. The world gives those links their collision geometry's
    inertia instead, as pybullet computes it when not told to read the file's; the other links keep
    the file's."""
    robot = load_robot("panda_allegro")
    obj = mesh_object(transform_from_xyz_rpy([0.6, 0.0, 0.05], [0.0, 0.0, 0.0]))
    client = pb.connect(pb.DIRECT)
    try:
        from_file = pb.loadURDF(str(robot.urdf_path), useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE,
                                physicsClientId=client)
        from_shapes = pb.loadURDF(str(robot.urdf_path), useFixedBase=True, physicsClientId=client)
        n = pb.getNumJoints(from_file, physicsClientId=client)
        file_inertia = [np.array(pb.getDynamicsInfo(from_file, k, physicsClientId=client)[2]) for k in range(n)]
        shape_inertia = [np.array(pb.getDynamicsInfo(from_shapes, k, physicsClientId=client)[2]) for k in range(n)]
        masses = [pb.getDynamicsInfo(from_file, k, physicsClientId=client)[0] for k in range(n)]
        names = [pb.getJointInfo(from_file, k, physicsClientId=client)[12].decode() for k in range(n)]
    finally:
        pb.disconnect(client)
    zeroed = {k for k in range(n) if masses[k] > 0 and not np.any(file_inertia[k])}
    assert {names[k] for k in zeroed} == {"link_3.0", "link_7.0", "link_11.0", "link_15.0"}
    with BulletWorld(robot, obj, [table]) as world:
        assert pb.getNumJoints(world.robot_id, physicsClientId=world.client) == n
        for k in range(n):
            inertia = np.array(pb.getDynamicsInfo(world.robot_id, k, physicsClientId=world.client)[2])
            np.testing.assert_allclose(inertia, shape_inertia[k] if k in zeroed else file_inertia[k], rtol=1e-9)
            if masses[k] > 0:
                assert np.all(inertia > 0)


def test_dropped_mesh_object_comes_to_rest_on_the_table(robot, table):
    # the offset box stands on its 4 x 6 cm face, object origin 5 mm above the table top (z = 0)
    T_world_obj = transform_from_xyz_rpy([0.6, 0.0, 0.005], [0.0, 0.0, 0.0])
    with BulletWorld(robot, mesh_object(T_world_obj), [table]) as world:
        world.reset(robot.q_home)
        world.step(240)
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


@pytest.mark.parametrize("robot_name, u_start, u_goal", [
    ("panda_gripper", [0.01], [0.024]),
    # no finger meets another on the way (Barrett fingers meet easily: they are long)
    ("panda_barrett", [0.0, 0.2, 0.2, 0.2], [0.0, 0.8, 0.6, 0.3]),
    ("panda_barrett", [0.2, 0.2, 0.2, 0.2], [1.047, 0.2, 0.2, 0.2]),
])
def test_coupled_hand_joints_follow_their_actuator(robot_name, u_start, u_goal, box_scene):
    # one motor per actuator drives the lead joint; the geared joints must track hand.expand
    robot = load_robot(robot_name)
    hand = robot.hand
    table = box_scene.obstacles[0]
    u_start, u_goal = np.array(u_start), np.array(u_goal)
    from graspplan.scene.collision import CollisionWorld

    T_world_palm = robot.link_transforms(robot.q_home)[robot.link_index(hand.palm_link)]
    free = CollisionWorld(robot, [table], box_scene.target)
    assert not any(free.hand_colliding_pairs(T_world_palm, u_start + s * (u_goal - u_start))
                   for s in np.linspace(0.0, 1.0, 11))
    q = robot.q_home.copy()
    q[robot.hand_indices] = hand.expand(u_start)
    arm = robot.arm_indices
    with BulletWorld(robot, mesh_object(transform_from_xyz_rpy([0.6, 0.4, 0.0], [0.0, 0.0, 0.0])), [table]) as world:
        world.reset(q)
        for _ in range(480):
            world.command(q[arm], np.zeros(arm.size), u_goal, actuator_effort_limits(robot))
            world.step()
        q_hand = world.joint_positions()[robot.hand_indices]
        c = world.client
        hand_joint_ids = world.joint_ids[robot.hand_indices]
        followers = [int(hand_joint_ids[j]) for a in world.actuators for j in a.joints if j != a.lead]
        assert followers  # both hands have coupled joints
        for joint in followers:  # no motor of their own: only the gears move them
            assert pb.getJointState(world.robot_id, joint, physicsClientId=c)[3] == 0.0
    np.testing.assert_allclose(q_hand, hand.expand(u_goal), atol=2e-3)


def test_coupled_hand_joints_do_not_drift_apart_while_the_arm_moves(table):
    robot = load_robot("panda_barrett")
    hand = robot.hand
    u = np.array([1.047, 1.0, 0.5, 0.0])  # spread, three flexions
    q = robot.q_home.copy()
    q[robot.hand_indices] = hand.expand(u)
    arm = robot.arm_indices
    with BulletWorld(robot, mesh_object(transform_from_xyz_rpy([0.6, 0.4, 0.0], [0.0, 0.0, 0.0])), [table]) as world:
        world.reset(q)
        for step in range(720):  # wave the arm for 3 s: the fingers feel changing inertial loads
            q_arm = robot.q_home[arm] + 0.5 * np.sin(3.0 * step / 240.0)
            world.command(q_arm, np.zeros(arm.size), u, actuator_effort_limits(robot))
            world.step()
        q_hand = world.joint_positions()[robot.hand_indices]
    np.testing.assert_allclose(q_hand, hand.expand(u), atol=2e-3)


def test_actuator_effort_limits_follow_the_coupling():
    barrett = load_robot("panda_barrett")
    # flexion: proximal effort 2 N m at ratio 1, distal 1 N m at ratio 0.342857: the proximal limits
    np.testing.assert_allclose(actuator_effort_limits(barrett), [2.0, 2.0, 2.0, 2.0])
    gripper = load_robot("panda_gripper")
    np.testing.assert_allclose(actuator_effort_limits(gripper), gripper.effort_limits[gripper.hand_indices[:1]])


@pytest.mark.parametrize("fraction", [1.0, 0.4])
def test_jaw_squeeze_force_is_the_actuator_effort(table, fraction):
    """The gripper's one actuator squeezes a free block (gravity off) with effort tau: each jaw
    pushes with r_j tau = tau (pybullet's contact normal forces, summed per jaw), as
    actuator_effort_limits says, not twice that or half."""
    robot = load_robot("panda_gripper")
    hand = robot.hand
    q = robot.q_home.copy()
    block = SceneObject(
        name="block", mesh=trimesh.creation.box(extents=(0.02, 0.03, 0.02)), T_world_obj=robot.tool_pose(q),
        mass=0.1, friction=0.5, torsional_friction=0.0, center_of_mass=np.zeros(3), source="test",
        primitive=Primitive("box", (0.02, 0.03, 0.02)))
    effort = fraction * actuator_effort_limits(robot)
    arm = robot.arm_indices
    with BulletWorld(robot, block, [table]) as world:
        world.reset(q)
        world.set_gravity(np.zeros(3))
        for _ in range(240):
            world.command(q[arm], np.zeros(arm.size), hand.u_lower, effort)
            world.step()
        c = world.client
        for finger in ("panda_leftfinger", "panda_rightfinger"):
            points = pb.getContactPoints(world.robot_id, world.object_id, world.link_ids[finger], -1, physicsClientId=c)
            assert sum(p[9] for p in points) == pytest.approx(effort[0], rel=0.03)


def test_snapshot_restores_the_same_motion(robot, table):
    T_world_obj = transform_from_xyz_rpy([0.6, 0.0, 0.05], [0.2, 0.0, 0.0])  # tilted: it falls and rolls
    with BulletWorld(robot, mesh_object(T_world_obj), [table]) as world:
        world.reset(robot.q_home)
        world.step(10)
        state = world.save_state()
        world.step(120)
        first = world.object_pose()
        world.set_gravity([0.0, 0.0, 5.0])  # restored too
        world.restore_state(state)
        world.step(120)
        np.testing.assert_allclose(world.object_pose(), first, atol=1e-9)


def test_object_force_accelerates_the_free_object_as_newton_says(robot, table):
    # gravity off, F = 0.6 N along +y through the centre of mass of 0.3 kg: y = F t^2 / (2 m)
    T_world_obj = transform_from_xyz_rpy([0.6, 0.0, 0.5], [0.0, 0.0, 0.0])
    with BulletWorld(robot, mesh_object(T_world_obj), [table]) as world:
        world.reset(robot.q_home)
        world.set_gravity(np.zeros(3))
        for _ in range(120):
            world.apply_object_force([0.0, 0.6, 0.0])
            world.step()
        T = world.object_pose()
    t = 120 / 240.0
    assert T[1, 3] == pytest.approx(0.6 * t**2 / (2 * 0.3), rel=0.02)
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-6)  # through the centre: no turn


def test_penetrations_agree_with_fcl_on_hand_self_collision_and_obstacles(table):
    """Hand configurations where fcl finds two hand links (not joined by a joint) overlapping are
    exactly those where pybullet's closest points report a self-penetration."""
    robot = load_robot("panda_barrett")
    hand = robot.hand
    rng = np.random.default_rng(5)
    obj = mesh_object(transform_from_xyz_rpy([0.6, 0.4, 0.0], [0.0, 0.0, 0.0]))
    from graspplan.scene.collision import CollisionWorld

    fcl_world = CollisionWorld(robot, [table], obj)
    T_world_palm = robot.link_transforms(robot.q_home)[robot.link_index(hand.palm_link)]
    agree = seen = 0
    with BulletWorld(robot, obj, [table]) as world:
        pairs = {frozenset(p) for p in world.self_collision_pairs}
        for _ in range(40):
            u = rng.uniform(hand.u_lower, hand.u_upper)
            q = robot.q_home.copy()
            q[robot.hand_indices] = hand.expand(u)
            world.reset(q)
            deep = {frozenset((p.body_a.removeprefix("robot:"), p.body_b.removeprefix("robot:")))
                    for p in world.penetrations(0.002) if p.body_b.startswith("robot:")}
            shallow = {frozenset((p.body_a.removeprefix("robot:"), p.body_b.removeprefix("robot:")))
                       for p in world.penetrations(0.0) if p.body_b.startswith("robot:")}
            hits = {frozenset(p) for p in fcl_world.hand_colliding_pairs(T_world_palm, u)} & pairs
            seen += bool(hits)
            # fcl's overlaps are pybullet's, up to contacts within 2 mm of touching
            agree += deep <= hits <= shallow
    assert seen >= 3  # the draw does reach self-collisions
    assert agree == 40
    assert frozenset(("bh_f1_prox", "bh_f1_dist")) not in pairs  # joined by a joint: excluded


def test_penetrations_report_robot_target_and_target_obstacle_pairs(robot, table):
    # the box sunk 1 cm into the table
    T_world_obj = transform_from_xyz_rpy([0.6, 0.0, -0.01], [0.0, 0.0, 0.0])
    obj = mesh_object(T_world_obj)
    q = robot.q_home.copy()
    with BulletWorld(robot, obj, [table]) as world:
        world.reset(q)
        found = world.penetrations(0.001)
    assert [(p.body_a, p.body_b) for p in found] == [("target", "obstacle:table")]
    # Bullet pads convex meshes with a collision margin of about 1 mm, so the overlap reads up to 1 mm deeper
    assert -0.0115 <= found[0].distance_m <= -0.0099
    # the jaws closed to 2 cm inside a 6 cm wide flat box: both fingers overlap it, nothing else does
    q[robot.hand_indices] = robot.hand.expand([0.01])
    flat = SceneObject(
        name="flat", mesh=trimesh.creation.box(extents=(0.03, 0.06, 0.02)), T_world_obj=robot.tool_pose(q), mass=0.1,
        friction=0.5, torsional_friction=0.0, center_of_mass=np.zeros(3), source="test",
        primitive=Primitive("box", (0.03, 0.06, 0.02)))
    with BulletWorld(robot, flat, [table]) as world:
        world.reset(q)
        found = world.penetrations(0.001)
    assert {(p.body_a, p.body_b) for p in found} == {("robot:panda_leftfinger", "target"),
                                                      ("robot:panda_rightfinger", "target")}
