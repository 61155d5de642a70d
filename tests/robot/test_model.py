"""RobotModel: joints, limits, FK against pybullet, Jacobian against finite differences, geometry."""

import fcl
import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from graspplan.robot import load_robot
from graspplan.robot.geometry import fcl_geometry


def random_q(robot, rng, n):
    return rng.uniform(robot.lower, robot.upper, size=(n, robot.n_dof))


def test_joint_groups_and_limits(panda_gripper, panda_barrett):
    assert panda_gripper.joint_names[-2:] == ("panda_finger_joint1", "panda_finger_joint2")
    assert panda_gripper.n_dof == 9 and panda_barrett.n_dof == 15
    for robot in (panda_gripper, panda_barrett):
        assert list(robot.arm_indices) == list(range(7))
        assert list(robot.hand_indices) == list(range(7, robot.n_dof))
        # Panda joint 4 range from the URDF, and the Franka datasheet acceleration of joint 2
        j4 = robot.joint_names.index("panda_joint4")
        assert robot.lower[j4] == pytest.approx(-3.1416) and robot.upper[j4] == 0.0
        assert robot.acceleration_limits[1] == 7.5
        assert np.all(robot.lower <= robot.q_home) and np.all(robot.q_home <= robot.upper)
    assert panda_gripper.velocity_limits[-1] == pytest.approx(0.2)
    assert panda_barrett.urdf_path.is_file() and panda_barrett.urdf_path.suffix == ".urdf"


def test_fk_agrees_with_pybullet(robot):
    rng = np.random.default_rng(1)
    for q in random_q(robot, rng, 20):
        np.testing.assert_allclose(robot.link_transforms(q), robot.pybullet_link_transforms(q), atol=1e-6)


def test_fk_with_base_pose_agrees_with_pybullet():
    T_world_base = np.eye(4)
    T_world_base[:3, :3] = Rotation.from_euler("xyz", [0.1, -0.2, 0.7]).as_matrix()
    T_world_base[:3, 3] = [0.4, -0.3, 0.8]
    robot = load_robot("panda_barrett", T_world_base=T_world_base)
    q = random_q(robot, np.random.default_rng(2), 1)[0]
    np.testing.assert_allclose(robot.link_transforms(q), robot.pybullet_link_transforms(q), atol=1e-6)
    np.testing.assert_allclose(robot.link_transforms(q)[0], T_world_base)


def test_batch_matches_single(robot):
    Q = random_q(robot, np.random.default_rng(3), 7)
    batch = robot.link_transforms_batch(Q)
    assert batch.shape == (7, len(robot.link_names), 4, 4)
    for q, Ts in zip(Q, batch):
        np.testing.assert_allclose(Ts, robot.link_transforms(q), atol=1e-12)


def test_tool_frames(panda_gripper, panda_barrett):
    q = panda_gripper.q_home
    T_flange = panda_gripper.tool_pose(q, "flange")
    T_tcp = panda_gripper.tool_pose(q, "tcp")
    # the Panda TCP is 0.105 m beyond the flange along the approach axis (flange z)
    np.testing.assert_allclose(T_tcp[:3, 3], T_flange[:3, 3] + 0.105 * T_flange[:3, 2], atol=1e-12)
    grasptarget = panda_gripper.link_transforms(q)[panda_gripper.link_index("panda_grasptarget")]
    np.testing.assert_allclose(T_tcp, grasptarget, atol=1e-12)
    hand = panda_barrett.hand
    T_palm = panda_barrett.link_transforms(panda_barrett.q_home)[panda_barrett.link_index(hand.palm_link)]
    np.testing.assert_allclose(T_palm @ hand.T_palm_tcp, panda_barrett.tool_pose(panda_barrett.q_home), atol=1e-12)


@pytest.mark.parametrize("frame", ["tcp", "flange"])
def test_jacobian_matches_finite_differences(robot, frame):
    rng = np.random.default_rng(4)
    h = 1e-6
    for q in random_q(robot, rng, 5):
        J = robot.jacobian(q, frame)
        T0 = robot.tool_pose(q, frame)
        for col, k in enumerate(robot.arm_indices):
            dq = np.zeros(robot.n_dof)
            dq[k] = h
            Tp, Tm = robot.tool_pose(q + dq, frame), robot.tool_pose(q - dq, frame)
            v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            w = Rotation.from_matrix(Tp[:3, :3] @ Tm[:3, :3].T).as_rotvec() / (2 * h)
            np.testing.assert_allclose(J[:3, col], v, atol=1e-6)
            np.testing.assert_allclose(J[3:, col], w, atol=1e-6)
        assert T0.shape == (4, 4)


def test_manipulability_is_zero_at_a_singularity(panda_gripper):
    q = panda_gripper.q_home.copy()
    assert panda_gripper.manipulability(q) > 1e-3
    q[:7] = 0.0  # stretched straight up: joints 1, 3, 5, 7 share one axis
    assert panda_gripper.manipulability(q) < 1e-9


def test_collision_shapes_are_valid_and_fcl_agrees_with_the_mesh(robot):
    """fcl's geometry of each shape and the shape's trimesh agree on the distance to outside points."""
    links = set(robot.link_names)
    rng = np.random.default_rng(5)
    request = fcl.DistanceRequest()
    for shape in robot.collision_shapes:
        assert shape.link in links and robot.link_names[shape.link_index] == shape.link
        assert shape.kind in ("box", "sphere", "cylinder", "capsule", "convex")
        assert isinstance(shape.mesh, trimesh.Trimesh) and shape.mesh.is_watertight
        geometry = fcl.CollisionObject(fcl_geometry(shape), fcl.Transform())
        directions = rng.normal(size=(3, 3))
        points = shape.mesh.centroid + 0.2 * directions / np.linalg.norm(directions, axis=1, keepdims=True)
        _, expected, _ = trimesh.proximity.closest_point(shape.mesh, points)
        for point, d in zip(points, expected):
            probe = fcl.CollisionObject(fcl.Sphere(1e-6), fcl.Transform(point))
            assert fcl.distance(geometry, probe, request, fcl.DistanceResult()) == pytest.approx(d, abs=5e-4)


def test_barrett_geometry_is_realistic(panda_barrett):
    shapes = {s.link: s for s in panda_barrett.collision_shapes}
    assert shapes["bh_palm"].kind == "cylinder" and 0.08 <= 2 * shapes["bh_palm"].params[0] <= 0.09
    assert shapes["bh_f1_prox"].params[1] == pytest.approx(0.07)
    assert shapes["bh_f1_dist"].params[1] == pytest.approx(0.055)


def test_adjacent_links(panda_gripper, panda_barrett):
    adjacent = panda_gripper.adjacent_links
    assert frozenset(("panda_link3", "panda_link4")) in adjacent
    assert frozenset(("panda_link3", "panda_link5")) not in adjacent
    # link7, link8 and the hand are one rigid body, so the fingers are adjacent to link7 too
    assert frozenset(("panda_link7", "panda_hand")) in adjacent
    assert frozenset(("panda_link7", "panda_leftfinger")) in adjacent
    assert frozenset(("panda_leftfinger", "panda_rightfinger")) not in adjacent
    b = panda_barrett.adjacent_links
    assert frozenset(("panda_link7", "bh_palm")) in b and frozenset(("bh_f3_knuckle", "bh_palm")) in b
    assert frozenset(("bh_f1_prox", "bh_f1_dist")) in b and frozenset(("bh_f1_dist", "bh_palm")) not in b


def test_visual_shapes(panda_gripper):
    visuals = panda_gripper.visual_shapes
    assert {v.link for v in visuals} >= {"panda_link1", "panda_hand", "panda_leftfinger"}
    for v in visuals:
        assert v.mesh_path is not None and v.mesh_path.is_file() and len(v.mesh.vertices) > 0
        assert v.rgba.shape == (4,) and v.T_link_visual.shape == (4, 4)


def test_allegro_hand_from_example_robot_data():
    robot = load_robot("panda_allegro")
    assert robot.n_dof == 7 + 16 and robot.hand.n_actuated == 16
    assert [f.name for f in robot.hand.fingers] == ["index", "middle", "ring", "thumb"]
    # its collision geometry is the URDF's boxes (links) and spheres (fingertips)
    kinds = {s.link: s.kind for s in robot.collision_shapes}
    assert kinds["link_3.0_tip"] == "sphere" and kinds["palm_link"] == "box"


def colliding_pairs(robot, T_links, link_names):
    """Non-adjacent link pairs whose collision shapes overlap, with links posed at T_links."""
    placed = [(s.link, fcl.CollisionObject(fcl_geometry(s), fcl.Transform(T[:3, :3], T[:3, 3])))
              for s in robot.collision_shapes if s.link in link_names
              for T in [T_links[link_names.index(s.link)] @ s.T_link_shape]]
    pairs = set()
    for i, (a, oa) in enumerate(placed):
        for b, ob in placed[i + 1:]:
            if a != b and frozenset((a, b)) not in robot.adjacent_links and \
                    fcl.collide(oa, ob, fcl.CollisionRequest(), fcl.CollisionResult()):
                pairs.add((a, b))
    return pairs


def test_home_pose_and_preshapes_are_free_of_self_collision(robot):
    assert colliding_pairs(robot, robot.link_transforms(robot.q_home), list(robot.link_names)) == set()
    hand = robot.hand
    for name, u in hand.preshapes.items():
        assert colliding_pairs(robot, hand.link_transforms(u, np.eye(4)), list(hand.link_names)) == set(), name


def test_primitive_shapes_agree_with_pybullet(panda_barrett):
    """fcl distances from points to the Barrett hand's primitives match pybullet's on the same URDF
    (capsules exactly; boxes and cylinders within pybullet's collision margin, about 1 mm)."""
    import pybullet

    robot = panda_barrett
    rng = np.random.default_rng(6)
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(robot.urdf_path), useFixedBase=True, physicsClientId=client)
        infos = [pybullet.getJointInfo(body, i, physicsClientId=client)
                 for i in range(pybullet.getNumJoints(body, physicsClientId=client))]
        link_index = {info[12].decode(): info[0] for info in infos}
        joint_index = {info[1].decode(): info[0] for info in infos}
        radius = 1e-4
        probe = pybullet.createMultiBody(baseCollisionShapeIndex=pybullet.createCollisionShape(
            pybullet.GEOM_SPHERE, radius=radius, physicsClientId=client), physicsClientId=client)
        q = rng.uniform(robot.lower, robot.upper)
        for name, value in zip(robot.joint_names, q):
            pybullet.resetJointState(body, joint_index[name], value, physicsClientId=client)
        T_links = robot.link_transforms(q)
        checked = 0
        for shape in robot.collision_shapes:
            if shape.kind == "convex":
                continue
            T = T_links[shape.link_index] @ shape.T_link_shape
            geometry = fcl.CollisionObject(fcl_geometry(shape), fcl.Transform(T[:3, :3], T[:3, 3]))
            for point in T[:3, 3] + 0.05 * rng.normal(size=(4, 3)):
                expected = fcl.distance(geometry, fcl.CollisionObject(fcl.Sphere(1e-9), fcl.Transform(point)),
                                        fcl.DistanceRequest(), fcl.DistanceResult())
                if expected <= 0:
                    continue
                pybullet.resetBasePositionAndOrientation(probe, point, [0, 0, 0, 1], physicsClientId=client)
                closest = pybullet.getClosestPoints(body, probe, 1.0, linkIndexA=link_index[shape.link],
                                                    physicsClientId=client)
                got = min(c[8] for c in closest) + radius
                assert got == pytest.approx(expected, abs=1e-6 if shape.kind == "capsule" else 1.5e-3)
                checked += 1
        assert checked >= 40
    finally:
        pybullet.disconnect(client)
