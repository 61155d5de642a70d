"""MujocoWorld: frames, masses, inertias and friction as specified (against the URDF, trimesh and
analytic values), motors and couplings as the hardware, penetrations against fcl, disturbances,
snapshots, determinism, and the same outcome as pybullet on the same scripted grasps."""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET

import fcl
import mujoco
import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from graspplan.errors import InputError, RobotError, SceneError
from graspplan.robot import load_robot
from graspplan.robot.geometry import fcl_geometry, fcl_transform
from graspplan.scene.geometry import fcl_object_geometry
from graspplan.scene.objects import SceneObject, transform_from_xyz_rpy
from graspplan.sim.bullet_world import BulletWorld
from graspplan.sim.mjcf import TARGET_BODY, hand_motor, robot_body
from graspplan.sim.mujoco_world import MujocoWorld
from graspplan.sim.world import PhysicsWorld, actuator_effort_limits

from .conftest import LIFT_M, R_TOP, grasp_trajectory, side_grasp_trajectory
from .test_bullet_world import mesh_object  # the 4 x 6 x 10 cm box mesh, its centre off the object origin

DT = 1.0 / 240.0


def away(z=0.5):
    """The offset box floating 1 m in front of the robot, touching nothing."""
    return mesh_object(transform_from_xyz_rpy([1.0, 0.0, z], [0.0, 0.0, 0.0]))


@pytest.fixture(scope="module")
def table(box_scene):
    return box_scene.obstacles[0]


@pytest.fixture(scope="module")
def top_grasp(box_scene_barrett):
    """The three-finger hand over the box, finger 3 opposite fingers 1 and 2, the flexion targets
    well past the box so the fingers squeeze at their effort limits."""
    T_world_grasp = np.eye(4)
    T_world_grasp[:3, :3] = R_TOP
    T_world_grasp[:3, 3] = [0.5, 0.0, 0.10]
    return grasp_trajectory(box_scene_barrett, T_world_grasp, u_closed=np.array([0.0, 1.5, 1.5, 1.5]))


@pytest.fixture(scope="module")
def side_grasp(box_scene):
    return side_grasp_trajectory(box_scene)


def replay(world: PhysicsWorld, trajectory, *, settle_s=0.25, hold_s=1.0, effort=None, on_step=None):
    """Follow a timed trajectory through the PhysicsWorld interface: settle, track every sample
    (arm with velocity feed-forward, hand by its actuated coordinates, at ``effort``), hold.
    ``on_step(world)`` runs after every step. Returns the object and palm positions (k, 3) and the
    joint values (k, n_dof) after each step of the trajectory and the hold."""
    robot = world.robot
    hand, arm, hand_joints = robot.hand, robot.arm_indices, robot.hand_indices
    effort = actuator_effort_limits(robot) if effort is None else effort
    world.reset(trajectory.q[0])
    q0 = trajectory.q[0]
    for _ in range(round(settle_s / DT)):
        world.command(q0[arm], np.zeros(arm.size), hand.contract(q0[hand_joints]), effort)
        world.step()
    t = np.append(np.arange(0.0, trajectory.duration, DT), trajectory.duration)
    n_hold = round(hold_s / DT)
    q, qd, _ = trajectory.sample(np.concatenate([t, np.full(n_hold, trajectory.duration)]))
    qd[len(t):] = 0.0
    objects, palms, joints = [], [], []
    for i in range(len(q)):
        world.command(q[i, arm], qd[i, arm], hand.contract(q[i, hand_joints]), effort)
        world.step()
        if on_step is not None:
            on_step(world)
        objects.append(world.object_pose()[:3, 3])
        palms.append(world.palm_pose()[:3, 3])
        joints.append(world.joint_positions())
    return np.array(objects), np.array(palms), np.array(joints)


def body_id(world, name):
    return mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_BODY, name)


def motor_forces(world, tendon_names):
    """The force [N or N m] each named motor's friction-loss row carries in the last step."""
    m, d = world.model, world.data
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, name) for name in tendon_names]
    rows = d.efc_type[:d.nefc] == mujoco.mjtConstraint.mjCNSTR_FRICTION_TENDON
    force = dict(zip(d.efc_id[:d.nefc][rows], d.efc_force[:d.nefc][rows]))
    return np.array([force.get(i, 0.0) for i in ids])


def urdf_inertials(path):
    """{link: (mass, com (3,), inertia tensor (3, 3) in the link frame)} read straight from the URDF."""
    out = {}
    for link in ET.parse(path).getroot().findall("link"):
        inertial = link.find("inertial")
        if inertial is None or float(inertial.find("mass").get("value")) == 0.0:
            continue
        origin = inertial.find("origin")
        xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
        rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
        i = {k: float(v) for k, v in inertial.find("inertia").attrib.items()}
        tensor = np.array([[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]], [i["ixz"], i["iyz"], i["izz"]]])
        R = Rotation.from_euler("xyz", rpy).as_matrix()  # URDF rpy: fixed axes x, y, z
        out[link.get("name")] = (float(inertial.find("mass").get("value")), np.array(xyz), R @ tensor @ R.T)
    return out


# -- the model is the robot spec ----------------------------------------------------------------------
@pytest.mark.parametrize("robot_name", ["panda_gripper", "panda_barrett"])
def test_link_frames_match_numpy_forward_kinematics(robot_name, table):
    robot = load_robot(robot_name, T_world_base=transform_from_xyz_rpy([0.1, -0.2, 0.3], [0.0, 0.0, 0.7]))
    rng = np.random.default_rng(3)
    with MujocoWorld(robot, away(), [table]) as world:
        for _ in range(5):
            q = rng.uniform(robot.lower, robot.upper)
            world.reset(q)
            np.testing.assert_allclose(world.joint_positions(), q, atol=1e-12)
            T_model = robot.link_transforms(q)
            for row, link in enumerate(robot.link_names):
                np.testing.assert_allclose(world.link_pose(link), T_model[row], atol=1e-6, err_msg=link)
            np.testing.assert_allclose(world.palm_pose(), T_model[robot.link_index(robot.hand.palm_link)], atol=1e-6)


@pytest.mark.parametrize("robot_name", ["panda_gripper", "panda_barrett"])
def test_link_masses_and_inertias_are_the_urdf_inertials(robot_name, table):
    robot = load_robot(robot_name)
    inertials = urdf_inertials(robot.urdf_path)
    with MujocoWorld(robot, away(), [table]) as world:
        m = world.model
        total = 0.0
        for link in robot.link_names:
            b = body_id(world, robot_body(link))
            total += m.body_mass[b]
            if link not in inertials:
                assert m.body_mass[b] == 0.0, link
                continue
            mass, com, inertia = inertials[link]
            assert m.body_mass[b] == pytest.approx(mass, rel=1e-12), link
            np.testing.assert_allclose(m.body_ipos[b], com, atol=1e-12, err_msg=link)
            R = np.empty(9)
            mujoco.mju_quat2Mat(R, m.body_iquat[b])
            R = R.reshape(3, 3)
            np.testing.assert_allclose(R @ np.diag(m.body_inertia[b]) @ R.T, inertia, atol=1e-9, err_msg=link)
    assert total == pytest.approx(sum(mass for mass, _, _ in inertials.values()), rel=1e-12)


def test_target_mass_centre_and_inertia_from_its_mesh(robot, table):
    T_world_obj = transform_from_xyz_rpy([0.6, 0.1, 0.4], [0.3, -0.4, 1.1])
    obj = mesh_object(T_world_obj)
    with MujocoWorld(robot, obj, [table]) as world:
        m = world.model
        b = body_id(world, TARGET_BODY)
        np.testing.assert_allclose(world.object_pose(), T_world_obj, atol=1e-9)  # the object frame, not the COM's
        assert m.body_mass[b] == pytest.approx(0.3)
        np.testing.assert_allclose(m.body_ipos[b], [0.02, -0.01, 0.05], atol=1e-9)
        np.testing.assert_allclose(m.body_ipos[b], obj.mesh.center_mass, atol=1e-9)
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, m.body_iquat[b])
        R = R.reshape(3, 3)
        inertia_obj = R @ np.diag(m.body_inertia[b]) @ R.T
        a, b_, c = 0.04, 0.06, 0.10  # solid box: I = m (b^2 + c^2) / 12 about x, ...
        np.testing.assert_allclose(inertia_obj, 0.3 / 12 * np.diag([b_ * b_ + c * c, a * a + c * c, a * a + b_ * b_]),
                                   atol=1e-12)
        np.testing.assert_allclose(inertia_obj, obj.mesh.moment_inertia * 0.3 / obj.mesh.mass, atol=1e-12)


@pytest.fixture(scope="module")
def robot():
    return load_robot("panda_gripper")


def test_contacts_have_pybullets_product_friction(robot, table):
    obj = mesh_object(transform_from_xyz_rpy([0.6, 0.0, 0.0], [0.0, 0.0, 0.0]), friction=0.6)
    with MujocoWorld(robot, obj, [table]) as world:
        m = world.model
        label = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(b)) for b in m.geom_bodyid]
        seen = set()
        for g1, g2, dim, friction in zip(m.pair_geom1, m.pair_geom2, m.pair_dim, m.pair_friction):
            a, b = label[g1], label[g2]
            seen.add((a.split(":")[0] + (":hand" if a.removeprefix("robot:") in robot.hand.link_names else ""), b))
            if a.removeprefix("robot:") in robot.hand.link_names and b == TARGET_BODY:
                # hand friction 1 x the object's: its own friction and torsional friction (soft finger)
                assert dim == 4
                np.testing.assert_allclose(friction, [0.6, 0.6, 0.003, 0.0, 0.0])
            elif a.startswith("robot:") and b == TARGET_BODY:
                assert dim == 3  # pybullet's arm links: friction 0.5, no spinning friction
                np.testing.assert_allclose(friction[:3], [0.5 * 0.6, 0.5 * 0.6, 0.0])
            elif a == TARGET_BODY and b == "obstacle:table":
                np.testing.assert_allclose(friction[:2], [0.6 * table.friction] * 2)
        # every kind of pair is there: arm and hand against target and table, target against table
        assert {("robot", TARGET_BODY), ("robot:hand", TARGET_BODY), ("robot", "obstacle:table"),
                ("robot:hand", "obstacle:table"), (TARGET_BODY, "obstacle:table")} <= seen


def test_a_mesh_of_separate_parts_keeps_its_gap(robot, table):
    # two 4 cm cubes 4 cm apart: one convex hull would fill the gap, one hull per part does not
    left, right = trimesh.creation.box(extents=(0.04,) * 3), trimesh.creation.box(extents=(0.04,) * 3)
    left.apply_translation([-0.04, 0.0, 0.0])
    right.apply_translation([0.04, 0.0, 0.0])
    mesh = trimesh.util.concatenate([left, right])
    obj = SceneObject(name="pair", mesh=mesh, T_world_obj=transform_from_xyz_rpy([0.6, 0.0, 0.5], [0.0, 0.0, 0.0]),
                      mass=0.2, friction=0.5, torsional_friction=0.0, center_of_mass=np.asarray(mesh.center_mass),
                      source="test")
    with MujocoWorld(robot, obj, [table]) as world:
        m, d = world.model, world.data
        assert np.sum(m.geom_bodyid == body_id(world, TARGET_BODY)) == 2
        down = np.array([0.0, 0.0, -1.0])
        geom = np.zeros(1, dtype=np.int32)
        gap = mujoco.mj_ray(m, d, np.array([0.6, 0.0, 0.6]), down, None, True, -1, geom)
        assert m.geom_bodyid[geom[0]] != body_id(world, TARGET_BODY)  # through the gap onto the table
        assert gap == pytest.approx(0.6, abs=1e-6)
        part = mujoco.mj_ray(m, d, np.array([0.64, 0.0, 0.6]), down, None, True, -1, geom)
        assert m.geom_bodyid[geom[0]] == body_id(world, TARGET_BODY)
        assert part == pytest.approx(0.08, abs=1e-6)  # the cube's top face at z = 0.52


# -- dynamics -----------------------------------------------------------------------------------------
def test_dropped_mesh_object_comes_to_rest_on_the_table(robot, table):
    # the offset box stands on its 4 x 6 cm face, object origin 5 mm above the table top (z = 0)
    with MujocoWorld(robot, mesh_object(transform_from_xyz_rpy([0.6, 0.0, 0.005], [0.0, 0.0, 0.0])), [table]) as world:
        world.step(240)
        T_rest = world.object_pose()
        assert not world.penetrations(1e-3)
    assert T_rest[2, 3] == pytest.approx(0.0, abs=1e-3)  # fell 5 mm onto the top, no sinking
    np.testing.assert_allclose(T_rest[:3, :3], np.eye(3), atol=1e-3)  # still upright
    np.testing.assert_allclose(T_rest[:2, 3], [0.6, 0.0], atol=1e-3)


def test_position_control_removes_a_tenth_of_the_error_per_step_as_pybullet(robot, table):
    # pybullet's POSITION_CONTROL aims at qd = qd* + 0.1 (q* - q) / dt: without gravity and far from
    # the effort bound, a joint's error shrinks by 10% a step
    with MujocoWorld(robot, away(), [table]) as world:
        world.set_gravity(np.zeros(3))
        q = robot.q_home.copy()
        world.reset(q)
        target = q[robot.arm_indices] + 0.01
        u = robot.hand.contract(q[robot.hand_indices])
        errors = []
        for _ in range(12):
            world.command(target, np.zeros(7), u, actuator_effort_limits(robot))
            world.step()
            errors.append(target - world.joint_positions()[robot.arm_indices])
    errors = np.array(errors)
    np.testing.assert_allclose(errors[5:] / errors[4:-1], 0.9, atol=0.01)


def test_position_control_tracks_a_timed_motion(robot, table):
    from graspplan.timing import time_optimal

    q_goal = robot.q_home.copy()
    q_goal[robot.arm_indices] += [0.6, -0.4, 0.5, 0.5, -0.6, 0.4, 0.8]
    # half the joint limits: with the URDF's inertias (0.1 kg m^2 per link) the wrist's 12 N m do not
    # give joint 6 its full acceleration limit, in pybullet as here
    trajectory = time_optimal([robot.q_home, q_goal], 0.5 * robot.velocity_limits, 0.5 * robot.acceleration_limits,
                              control_rate_hz=100.0, label="transit")
    with MujocoWorld(robot, away(), [table]) as world:
        _, _, joints = replay(world, trajectory, hold_s=0.5)
    t = np.append(np.arange(0.0, trajectory.duration, DT), trajectory.duration)
    q_planned, _, _ = trajectory.sample(t)
    arm = robot.arm_indices
    assert np.max(np.abs(joints[:len(t), arm] - q_planned[:, arm])) < 0.01  # rad, while moving
    np.testing.assert_allclose(joints[-1, arm], q_goal[arm], atol=1e-3)  # at rest


def coupling_residual(robot, q):
    """|q_hand - coupling @ u| for the u that fits q_hand best, (k,) [rad or m]."""
    hand = robot.hand
    q_hand = q[:, robot.hand_indices]
    u = np.linalg.lstsq(hand.coupling, q_hand.T, rcond=None)[0].T
    return np.max(np.abs(q_hand - u @ hand.coupling.T), axis=1)


def test_coupled_joints_follow_the_coupling_while_squeezing(box_scene_barrett, top_grasp):
    scene = box_scene_barrett
    robot = scene.robot
    with MujocoWorld(robot, scene.target, scene.obstacles) as world:
        objects, palms, joints = replay(world, top_grasp)
        _, touching = world.hand_object_contacts()
    u = robot.hand.contract(joints[-1, robot.hand_indices])
    assert np.all(u[1:] < 0.5)  # the fingers stopped on the box, far from their 1.5 rad targets
    assert {"bh_f1_dist", "bh_f2_dist", "bh_f3_dist"} <= touching
    assert np.max(coupling_residual(robot, joints)) < 1e-3  # rad, the whole way: distal = 48/140 proximal
    assert objects[-1, 2] - objects[0, 2] == pytest.approx(LIFT_M, abs=0.01)  # and it holds the box


def test_gripper_jaws_move_as_one(box_scene, side_grasp):
    with MujocoWorld(box_scene.robot, box_scene.target, box_scene.obstacles) as world:
        _, _, joints = replay(world, side_grasp)
    fingers = joints[:, box_scene.robot.hand_indices]
    assert np.max(np.abs(fingers[:, 0] - fingers[:, 1])) < 1e-4  # m
    assert fingers[-1, 0] == pytest.approx(0.025, abs=5e-4)  # each jaw at the 5 cm box's face


@pytest.mark.parametrize("fraction", [1.0, 0.5])
def test_a_hand_motor_never_pushes_harder_than_its_bound(box_scene_barrett, top_grasp, fraction):
    robot = box_scene_barrett.robot
    effort = fraction * actuator_effort_limits(robot)
    names = [hand_motor(a) for a in robot.hand.actuated_names]
    forces = []
    with MujocoWorld(robot, box_scene_barrett.target, box_scene_barrett.obstacles) as world:
        replay(world, top_grasp, effort=effort, on_step=lambda w: forces.append(motor_forces(w, names)))
    forces = np.abs(np.array(forces))
    assert np.all(forces <= effort * (1.0 + 1e-6))
    # squeezing the box, the flexion motors push at their bound
    np.testing.assert_allclose(forces[-1, 1:], effort[1:], rtol=1e-3)


def test_the_jaws_squeeze_with_the_motor_force(box_scene, side_grasp):
    # one motor, force f on the opening coordinate, puts f on each jaw (coupling 1 and 1): the box
    # held at rest feels f from each side
    robot = box_scene.robot
    effort = np.array([8.0])
    with MujocoWorld(robot, box_scene.target, box_scene.obstacles) as world:
        replay(world, side_grasp, effort=effort)
        m, d = world.model, world.data
        normal = {"panda_leftfinger": 0.0, "panda_rightfinger": 0.0}
        force = np.zeros(6)
        for i in range(d.ncon):
            bodies = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g]))
                      for g in (d.contact.geom1[i], d.contact.geom2[i])}
            for link in normal:
                if bodies == {robot_body(link), TARGET_BODY}:
                    mujoco.mj_contactForce(m, d, i, force)
                    normal[link] += force[0]
    for link, f in normal.items():
        assert f == pytest.approx(8.0, rel=0.05), link


@pytest.mark.parametrize("factor, lifted", [(0.8, False), (1.5, True)])
def test_the_box_slips_below_coulombs_squeeze_and_holds_above(box_scene, side_grasp, factor, lifted):
    # two jaws squeezing with force F each hold a box of mass m when 2 mu F >= m g (Coulomb)
    box = box_scene.target
    squeeze = box.mass * 9.81 / (2.0 * box.friction)
    with MujocoWorld(box_scene.robot, box, box_scene.obstacles) as world:
        objects, _, _ = replay(world, side_grasp, effort=np.array([factor * squeeze]))
    rise = objects[-1, 2] - objects[0, 2]
    if lifted:
        assert rise == pytest.approx(LIFT_M, abs=0.005)
    else:
        assert rise < 0.005


# -- penetrations -------------------------------------------------------------------------------------
def fcl_signed_distance(a: fcl.CollisionObject, b: fcl.CollisionObject) -> float:
    """fcl's signed distance [m] of two placed objects (minus the penetration depth when they overlap)."""
    return fcl.distance(a, b, fcl.DistanceRequest(enable_signed_distance=True), fcl.DistanceResult())


def link_objects(robot, q, link):
    T_links = robot.link_transforms(q)
    return [fcl.CollisionObject(fcl_geometry(s), fcl_transform(T_links[s.link_index] @ s.T_link_shape))
            for s in robot.collision_shapes if s.link == link]


def fcl_link_distance(robot, q, link, obj):
    """Signed distance [m] between a robot link's shapes at q and a scene object, by fcl."""
    target = fcl.CollisionObject(fcl_object_geometry(obj), fcl_transform(obj.T_world_obj))
    return min(fcl_signed_distance(o, target) for o in link_objects(robot, q, link))


def test_penetrations_agree_with_fcl(box_scene):
    robot, box = box_scene.robot, box_scene.target
    rng = np.random.default_rng(0)
    # the jaws closed to 2 cm around the middle of the 5 cm box: both fingers 1.5 cm inside it
    T_world_tcp = np.eye(4)
    T_world_tcp[:3, :3] = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    T_world_tcp[:3, 3] = box.T_world_obj[:3, 3]
    q_hand = robot.hand.expand(np.array([0.01]))
    q = robot.ik(T_world_tcp, rng=rng, q_hand=q_hand)
    pairs = set(box_scene.collision.colliding_pairs(q))
    assert {("panda_leftfinger", "box"), ("panda_rightfinger", "box")} <= pairs
    with MujocoWorld(robot, box, box_scene.obstacles) as world:
        world.reset(q)
        found = world.penetrations(1e-3)
        free_found = (world.reset(robot.q_home), world.penetrations(0.0))[1]
    assert {(p.body_a, p.body_b) for p in found} == {
        (robot_body(link), TARGET_BODY) for link, other in pairs if other == "box"
        if fcl_link_distance(robot, q, link, box) < -1e-3}
    for p in found:
        assert p.distance_m == pytest.approx(fcl_link_distance(robot, q, p.body_a.removeprefix("robot:"), box), abs=2e-4)
    assert [p.distance_m for p in found] == sorted(p.distance_m for p in found)  # deepest first
    assert not box_scene.collision.in_collision(robot.q_home)
    assert free_found == ()


def test_penetrations_into_the_table_agree_with_fcl(box_scene):
    robot, table = box_scene.robot, box_scene.obstacles[0]
    sunk = dataclasses.replace(box_scene.target, T_world_obj=transform_from_xyz_rpy([0.5, 0.0, 0.056], [0.0, 0.0, 0.0]))
    # the open jaws pointing down, 1.5 cm into the table top beside the box
    T_world_tcp = np.eye(4)
    T_world_tcp[:3, :3] = R_TOP
    T_world_tcp[:3, 3] = [0.45, 0.25, -0.015]
    q = robot.ik(T_world_tcp, rng=np.random.default_rng(0), q_hand=robot.hand.expand(robot.hand.preshapes["open"]))
    table_fcl = fcl.CollisionObject(fcl_object_geometry(table), fcl_transform(table.T_world_obj))
    sunk_fcl = fcl.CollisionObject(fcl_object_geometry(sunk), fcl_transform(sunk.T_world_obj))
    expected = {(TARGET_BODY, "obstacle:table"): fcl_signed_distance(sunk_fcl, table_fcl)}
    for link in robot.link_names:
        objects = link_objects(robot, q, link)
        if objects:
            distance = min(fcl_signed_distance(o, table_fcl) for o in objects)
            if distance < -1e-3:
                expected[(robot_body(link), "obstacle:table")] = distance
    assert expected[(TARGET_BODY, "obstacle:table")] == pytest.approx(-0.004, abs=1e-6)
    assert len(expected) >= 3  # the box and at least the two fingers
    with MujocoWorld(robot, sunk, [table]) as world:
        world.reset(q)
        found = {(p.body_a, p.body_b): p.distance_m for p in world.penetrations(1e-3)}
    assert found.keys() == expected.keys()
    for pair, distance in found.items():
        assert distance == pytest.approx(expected[pair], abs=2e-4), pair


def fcl_hand_self_distances(robot, q):
    """{pair of hand links, not adjacent: their signed distance [m] by fcl} at q."""
    links = [link for link in robot.hand.link_names if any(s.link == link for s in robot.collision_shapes)]
    objects = {link: link_objects(robot, q, link) for link in links}
    return {frozenset((a, b)): min(fcl_signed_distance(x, y) for x in objects[a] for y in objects[b])
            for i, a in enumerate(links) for b in links[i + 1:] if frozenset((a, b)) not in robot.adjacent_links}


def test_hand_self_collision_agrees_with_fcl_without_adjacent_links(box_scene_barrett):
    robot = box_scene_barrett.robot
    hand = robot.hand
    rng = np.random.default_rng(1)
    n_found = 0
    with MujocoWorld(robot, away(), []) as world:
        for _ in range(20):  # random hand shapes; many fold fingers into each other or the palm
            q = robot.q_home.copy()
            q[robot.hand_indices] = hand.expand(rng.uniform(hand.u_lower, hand.u_upper))
            world.reset(q)
            found = {frozenset((p.body_a.removeprefix("robot:"), p.body_b.removeprefix("robot:"))): p.distance_m
                     for p in world.penetrations(1e-3) if p.body_b.startswith("robot:")}
            expected = {pair: d for pair, d in fcl_hand_self_distances(robot, q).items() if d < -1e-3}
            assert found.keys() == expected.keys()
            for pair, distance in found.items():
                assert distance == pytest.approx(expected[pair], abs=2e-4), pair
            n_found += len(found)
    assert n_found >= 10, "too few self-collisions sampled: the test would check little"


# -- disturbances and snapshots -----------------------------------------------------------------------
def test_a_force_for_one_step_moves_the_object_by_f_over_m(robot, table):
    obj = away()  # centre of mass off the object origin: a force not through it would turn the box
    f = np.array([1.0, -2.0, 0.5])
    n = 100
    with MujocoWorld(robot, obj, [table]) as world:
        world.set_gravity(np.zeros(3))
        start = world.object_pose()
        world.apply_object_force(f)
        world.step()
        v = (world.object_pose()[:3, 3] - start[:3, 3]) / DT
        world.step(n - 1)
        end = world.object_pose()
    np.testing.assert_allclose(v, f / obj.mass * DT, rtol=1e-9)  # dv = F dt / m in the one step
    # then it coasts: the force acted for that step only
    np.testing.assert_allclose(end[:3, 3] - start[:3, 3], n * f / obj.mass * DT * DT, rtol=1e-9)
    np.testing.assert_allclose(end[:3, :3], start[:3, :3], atol=1e-12)


def test_gravity_can_point_anywhere(robot, table):
    g = np.array([2.0, 0.0, -1.0])
    n = 50
    with MujocoWorld(robot, away(), [table]) as world:
        world.set_gravity(g)
        start = world.object_pose()[:3, 3]
        world.step(n)
        moved = world.object_pose()[:3, 3] - start
    np.testing.assert_allclose(moved, g * DT * DT * n * (n + 1) / 2, rtol=1e-9)  # semi-implicit Euler


def test_restoring_a_snapshot_reproduces_the_run_exactly(box_scene_barrett, top_grasp):
    scene = box_scene_barrett
    robot = scene.robot
    arm, hand = robot.arm_indices, robot.hand
    q, qd, _ = top_grasp.sample(np.arange(0.0, top_grasp.duration, DT))
    effort = actuator_effort_limits(robot)
    start = top_grasp.segment("close").start * 4  # 100 Hz samples -> 240 Hz steps, roughly
    with MujocoWorld(robot, scene.target, scene.obstacles) as world:
        world.reset(q[0])

        def run(k0, k1):
            out = []
            for k in range(k0, k1):
                world.command(q[k, arm], qd[k, arm], hand.contract(q[k, robot.hand_indices]), 0.7 * effort)
                world.step()
                out.append(np.concatenate([world.joint_positions(), world.object_pose().ravel()]))
            return np.array(out)

        run(0, start)
        snapshot = world.save_state()
        first = run(start, len(q))
        world.set_gravity(np.array([0.0, 9.81, 0.0]))  # changed after the snapshot: restored too
        world.apply_object_force(np.array([5.0, 0.0, 0.0]))
        world.restore_state(snapshot)
        second = run(start, len(q))
    np.testing.assert_array_equal(first, second)


def test_same_inputs_give_the_same_numbers(box_scene, side_grasp):
    runs = []
    for _ in range(2):
        with MujocoWorld(box_scene.robot, box_scene.target, box_scene.obstacles) as world:
            runs.append(replay(world, side_grasp, hold_s=0.2))
    for a, b in zip(*runs):
        np.testing.assert_array_equal(a, b)


# -- agreement with pybullet --------------------------------------------------------------------------
needs_bullet_interface = pytest.mark.skipif(
    not issubclass(BulletWorld, PhysicsWorld),
    reason="BulletWorld does not implement PhysicsWorld yet (it lands with the physics branch)")


@needs_bullet_interface
@pytest.mark.parametrize("grasp", ["side_gripper", "top_barrett"])
def test_pybullet_and_mujoco_lift_the_box_alike(grasp, box_scene, box_scene_barrett, side_grasp, top_grasp):
    scene, trajectory = (box_scene, side_grasp) if grasp == "side_gripper" else (box_scene_barrett, top_grasp)
    outcome = {}
    for engine in (BulletWorld, MujocoWorld):
        with engine(scene.robot, scene.target, scene.obstacles) as world:
            objects, palms, _ = replay(world, trajectory)
            T_palm_obj = np.linalg.inv(world.palm_pose()) @ world.object_pose()
            outcome[engine] = (objects, palms, T_palm_obj, world.hand_object_contacts()[1])
    for engine, (objects, palms, _, touching) in outcome.items():
        lifted = objects[-1, 2] - objects[0, 2]
        assert lifted == pytest.approx(LIFT_M, abs=0.01), engine.__name__  # rose with the palm
        assert len(touching) >= 2, engine.__name__
    (o_b, p_b, T_b, _), (o_m, p_m, T_m, _) = outcome[BulletWorld], outcome[MujocoWorld]
    np.testing.assert_allclose(p_m, p_b, atol=5e-3)  # the arm follows the plan alike, m
    np.testing.assert_allclose(o_m[-1], o_b[-1], atol=5e-3)
    np.testing.assert_allclose(T_m[:3, 3], T_b[:3, 3], atol=5e-3)  # the box sits alike in the hand
    angle = Rotation.from_matrix(T_m[:3, :3].T @ T_b[:3, :3]).magnitude()
    assert np.degrees(angle) < 3.0


# -- bad input and lifetime ---------------------------------------------------------------------------
def test_bad_inputs_are_named(robot, table):
    obj = away()
    with pytest.raises(SceneError, match="positive mass"):
        MujocoWorld(robot, dataclasses.replace(obj, mass=0.0), [table])
    with MujocoWorld(robot, obj, [table]) as world:
        u = robot.hand.contract(robot.q_home[robot.hand_indices])
        limit = actuator_effort_limits(robot)
        arm = robot.q_home[robot.arm_indices]
        with pytest.raises(InputError, match="u_effort"):
            world.command(arm, np.zeros(7), u, 1.5 * limit)
        with pytest.raises(InputError, match="u_effort"):
            world.command(arm, np.zeros(7), u, -limit)
        with pytest.raises(InputError, match="q_arm"):
            world.command(arm[:6], np.zeros(7), u, limit)
        with pytest.raises(InputError, match="qd_arm"):
            world.command(arm, np.full(7, np.nan), u, limit)
        with pytest.raises(RobotError, match="panda_hand"):  # the message lists the links
            world.link_pose("no_such_link")
        with pytest.raises(InputError, match="tolerance"):
            world.penetrations(-1.0)
        with MujocoWorld(robot, obj, [table]) as other:
            with pytest.raises(InputError, match="snapshot"):
                world.restore_state(other.save_state())


def test_close_is_idempotent_and_the_world_a_context_manager(robot, table):
    with MujocoWorld(robot, away(), [table]) as world:
        assert world.model is not None
    assert world.model is None and world.data is None
    world.close()
