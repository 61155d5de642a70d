"""Hand: couplings, pre-shapes, floating-hand kinematics, and closing on objects until contact."""

import fcl
import numpy as np
import pytest
import scipy.optimize
import trimesh
from scipy.spatial.transform import Rotation

from graspplan.grasp import analyze
from graspplan.robot.geometry import fcl_geometry, fcl_transform

DISTAL_RATIO = 0.342857  # 48/140, the BH8 outer/inner link ranges


def pose(xyz, rotvec=(0.0, 0.0, 0.0)):
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    T[:3, 3] = xyz
    return T


def link_distance(robot, link, u, T_world_palm, point):
    """Distance (m) from ``point`` (world) to the collision geometry of a hand link."""
    poses = robot.hand.link_transforms(u, T_world_palm)
    index = robot.hand.link_names.index(link)
    shapes = [s for s in robot.collision_shapes if s.link == link]
    probe = fcl.CollisionObject(fcl.Sphere(1e-9), fcl.Transform(point))
    return min(fcl.distance(fcl.CollisionObject(fcl_geometry(s), fcl_transform(poses[index] @ s.T_link_shape)), probe,
                            fcl.DistanceRequest(), fcl.DistanceResult()) for s in shapes)


def test_couplings(panda_gripper, panda_barrett):
    hand = panda_barrett.hand
    assert hand.actuated_names == ("spread", "f1_flex", "f2_flex", "f3_flex")
    q = dict(zip(hand.joint_names, hand.expand([0.5, 1.0, 2.0, 0.3])))
    assert q["bh_f1_spread_joint"] == q["bh_f2_spread_joint"] == 0.5
    assert q["bh_f2_prox_joint"] == 2.0 and q["bh_f2_dist_joint"] == pytest.approx(2.0 * DISTAL_RATIO)
    assert q["bh_f3_dist_joint"] == pytest.approx(0.3 * DISTAL_RATIO)
    np.testing.assert_allclose(hand.contract(hand.expand([0.5, 1.0, 2.0, 0.3])), [0.5, 1.0, 2.0, 0.3])
    # panda_finger_joint2 mimics joint1
    np.testing.assert_array_equal(panda_gripper.hand.expand([0.03]), [0.03, 0.03])


def test_preshapes(panda_gripper, panda_barrett):
    for robot in (panda_gripper, panda_barrett):
        hand = robot.hand
        assert {"open", "wide", "pinch"} <= set(hand.preshapes)
        for u in hand.preshapes.values():
            assert np.all(u >= hand.u_lower) and np.all(u <= hand.u_upper)
    assert "spherical" in panda_barrett.hand.preshapes
    assert panda_gripper.hand.preshapes["wide"][0] == 0.04


def test_floating_hand_matches_arm_kinematics(robot):
    hand = robot.hand
    rng = np.random.default_rng(21)
    palm = robot.link_index(hand.palm_link)
    rows = [robot.link_index(n) for n in hand.link_names]
    for _ in range(5):
        u = rng.uniform(hand.u_lower, hand.u_upper)
        q = rng.uniform(robot.lower, robot.upper)
        q[robot.hand_indices] = hand.expand(u)
        Ts = robot.link_transforms(q)
        np.testing.assert_allclose(hand.link_transforms(u, Ts[palm]), Ts[rows], atol=1e-12)
        np.testing.assert_allclose(hand.link_transforms_batch(u[None], Ts[palm])[0], Ts[rows], atol=1e-12)


def test_spherical_spread_puts_fingers_120_degrees_apart(panda_barrett):
    hand = panda_barrett.hand
    spread = hand.preshapes["spherical"][0]
    tips = [hand.link_names.index(f"bh_f{k}_dist") for k in (1, 2, 3)]
    straight = hand.link_transforms([spread, 0, 0, 0], np.eye(4))[tips, :2, 3]
    bent = hand.link_transforms([spread, 1, 1, 1], np.eye(4))[tips, :2, 3]
    directions = (bent - straight) / np.linalg.norm(bent - straight, axis=1, keepdims=True)
    for a, b in ((0, 1), (1, 2), (0, 2)):
        assert np.degrees(np.arccos(directions[a] @ directions[b])) == pytest.approx(120.0, abs=0.01)


def check_contacts_on(robot, result, T_world_palm, on_surface, inward_normal, fingers):
    assert result.finger_stopped_by_contact == (True,) * len(fingers)
    assert sorted(c.finger for c in result.contacts) == sorted(fingers)
    for c in result.contacts:
        assert on_surface(c.position) < 1e-3  # on the object's surface
        assert link_distance(robot, c.link, result.u, T_world_palm, c.position) < 1e-3  # and touching the finger
        assert np.linalg.norm(c.normal) == pytest.approx(1.0)
        assert c.normal @ inward_normal(c.position) > 0.99


@pytest.mark.parametrize("T_world_palm", [np.eye(4), pose([0.3, -0.2, 0.5], [0.4, -1.0, 2.0])])
def test_barrett_closes_on_a_cylinder_in_force_closure(panda_barrett, T_world_palm):
    hand = panda_barrett.hand
    radius, axis_len = 0.03, 0.2
    cylinder = trimesh.creation.cylinder(radius=radius, height=axis_len, sections=64)
    T_palm_obj = pose([0.0, 0.0, 0.175])  # upright, its side facing the three fingers
    T_world_obj = T_world_palm @ T_palm_obj
    result = hand.close_until_contact(T_world_palm, hand.preshapes["spherical"], cylinder, T_world_obj)

    def local(p):
        return np.linalg.inv(T_world_obj)[:3] @ np.r_[p, 1.0]

    def on_surface(p):
        x, y, z = local(p)
        return abs(np.hypot(x, y) - radius) if abs(z) < axis_len / 2 - 1e-3 else np.inf

    def inward(p):
        x, y, _ = local(p)
        return T_world_obj[:3, :3] @ (-np.array([x, y, 0.0]) / np.hypot(x, y))

    check_contacts_on(panda_barrett, result, T_world_palm, on_surface, inward, ("f1", "f2", "f3"))
    grasp = analyze([c.to_grasp_contact(friction=0.5) for c in result.contacts], center_of_mass=T_world_obj[:3, 3])
    assert grasp.force_closure
    np.testing.assert_allclose(result.q_hand, hand.expand(result.u))


def test_barrett_closes_on_a_box_in_force_closure(panda_barrett):
    hand = panda_barrett.hand
    extents = np.array([0.05, 0.1, 0.2])
    box = trimesh.creation.box(extents=extents)
    T_world_obj = pose([0.0, 0.0, 0.175])
    result = hand.close_until_contact(np.eye(4), hand.preshapes["open"], box, T_world_obj)

    def on_surface(p):  # distance to the nearest x face, for points within the face
        local = p - T_world_obj[:3, 3]
        inside = np.all(np.abs(local[1:]) <= extents[1:] / 2)
        return abs(abs(local[0]) - extents[0] / 2) if inside else np.inf

    def inward(p):  # fingers 1 and 2 push on the +x face, finger 3 on the -x face
        return np.array([-np.sign(p[0] - T_world_obj[0, 3]), 0.0, 0.0])

    check_contacts_on(panda_barrett, result, np.eye(4), on_surface, inward, ("f1", "f2", "f3"))
    assert analyze([c.to_grasp_contact(friction=0.5) for c in result.contacts]).force_closure
    # without friction three contacts cannot hold a box
    assert not analyze([c.to_grasp_contact(model="frictionless") for c in result.contacts]).force_closure


def test_panda_gripper_closes_on_a_box(panda_gripper):
    hand = panda_gripper.hand
    width = 0.04
    box = trimesh.creation.box(extents=[width, width, width])
    T_world_palm = pose([0.1, 0.2, 0.3], [0.0, 0.5, 0.0])
    T_world_obj = T_world_palm @ hand.T_palm_tcp @ pose([0.0, 0.0, -0.005])
    result = hand.close_until_contact(T_world_palm, hand.preshapes["open"], box, T_world_obj)
    assert result.finger_stopped_by_contact == (True, True)
    assert len(result.contacts) == 2
    a, b = result.contacts
    assert a.normal @ b.normal == pytest.approx(-1.0, abs=1e-9)
    # the jaws close along the hand's y axis and stop at the box faces, half a width from the centre
    assert abs(a.normal @ T_world_palm[:3, 1]) == pytest.approx(1.0)
    assert result.u[0] == pytest.approx(width / 2, abs=3e-4)
    for c in result.contacts:
        assert link_distance(panda_gripper, c.link, result.u, T_world_palm, c.position) < 1e-3


def finger_gap(robot, u, link_a, link_b):
    """Smallest fcl distance (m) between the collision shapes of two hand links at u (palm at identity)."""
    poses = robot.hand.link_transforms(u, np.eye(4))
    names = robot.hand.link_names

    def objects(link):
        return [fcl.CollisionObject(fcl_geometry(s), fcl_transform(poses[names.index(link)] @ s.T_link_shape))
                for s in robot.collision_shapes if s.link == link]

    return min(fcl.distance(a, b, fcl.DistanceRequest(), fcl.DistanceResult())
               for a in objects(link_a) for b in objects(link_b))


def test_fingers_without_an_object_close_until_they_meet(panda_barrett):
    """Nothing to grasp: the fingers close until they meet the palm or one another, never through them."""
    hand = panda_barrett.hand
    far = pose([1.0, 1.0, 1.0])
    result = hand.close_until_contact(np.eye(4), hand.preshapes["open"], trimesh.creation.icosphere(radius=0.05), far)
    assert result.contacts == () and result.finger_stopped_by_contact == (False, False, False)
    assert result.u[0] == hand.preshapes["open"][0]
    assert np.all(result.u[1:] > 1.0) and np.all(result.u[1:] < hand.u_upper[1:])  # well closed, short of the limit
    others = {f"bh_f{k}_dist": ["bh_palm"] + [f"bh_f{j}_{part}" for j in (1, 2, 3) if j != k for part in ("prox", "dist")]
              for k in (1, 2, 3)}
    # each distal link ends touching the palm or another finger, not inside it
    for link, obstacles in others.items():
        assert 0.0 <= min(finger_gap(panda_barrett, result.u, link, other) for other in obstacles) < 1e-3
    # the closing motion starts at the pre-shape, ends at u and never lets a finger overlap them
    np.testing.assert_array_equal(result.path[0], hand.preshapes["open"])
    np.testing.assert_array_equal(result.path[-1], result.u)
    for a, b in zip(result.path[:-1], result.path[1:]):
        for f in np.linspace(0.0, 1.0, 11):
            u = a + f * (b - a)
            for link, obstacles in others.items():
                assert min(finger_gap(panda_barrett, u, link, other) for other in obstacles) >= 0.0


def test_finger_touching_at_the_preshape_does_not_move(panda_barrett):
    hand = panda_barrett.hand
    # a small ball overlapping finger 3's proximal link at the open pre-shape, away from fingers 1, 2
    T_world_obj = pose([-0.045, 0.0, 0.12])
    result = hand.close_until_contact(np.eye(4), hand.preshapes["open"], trimesh.creation.icosphere(radius=0.012),
                                      T_world_obj)
    assert result.finger_stopped_by_contact == (False, False, True)
    assert result.u[3] == 0.0 and result.u[1] > 1.0  # finger 3 stays, finger 1 closes (until it meets finger 2)
    (contact,) = result.contacts
    assert contact.link == "bh_f3_prox"
    assert np.linalg.norm(contact.position - T_world_obj[:3, 3]) == pytest.approx(0.012, abs=1e-3)


def test_gripper_does_not_pass_through_a_thin_plate(panda_gripper):
    hand = panda_gripper.hand
    plate = trimesh.creation.box(extents=[0.04, 0.001, 0.04])  # 1 mm thick, across the jaws
    T_world_obj = hand.T_palm_tcp @ pose([0.0, 0.0, -0.01])
    result = hand.close_until_contact(np.eye(4), hand.preshapes["wide"], plate, T_world_obj)
    assert result.finger_stopped_by_contact == (True, True)
    assert result.u[0] == pytest.approx(0.0005, abs=2e-4)


def test_allegro_power_grasp_of_a_ball_at_the_tcp():
    from graspplan.robot import load_robot

    robot = load_robot("panda_allegro")
    hand = robot.hand
    radius = 0.035  # the four fingers' inner edges span 6.2 cm: a smaller ball slips between index and ring
    ball = trimesh.creation.icosphere(radius=radius, subdivisions=3)
    T_world_palm = pose([0.2, 0.1, 0.4], [0.3, 0.2, -0.5])
    T_world_obj = T_world_palm @ hand.T_palm_tcp
    result = hand.close_until_contact(T_world_palm, hand.preshapes["open"], ball, T_world_obj)
    assert sum(result.finger_stopped_by_contact) >= 3
    for c in result.contacts:
        offset = c.position - T_world_obj[:3, 3]
        assert abs(np.linalg.norm(offset) - radius) < 1e-3
        assert c.normal @ (-offset / np.linalg.norm(offset)) > 0.99
        assert link_distance(robot, c.link, result.u, T_world_palm, c.position) < 1e-3
    grasp = analyze([c.to_grasp_contact(friction=0.5) for c in result.contacts], center_of_mass=T_world_obj[:3, 3])
    assert grasp.force_closure


def test_allegro_finger_wraps_after_its_proximal_link_touches():
    """GraspIt!-style closing: the actuator moving a touching link stops, the distal ones go on."""
    from graspplan.robot import load_robot

    hand = load_robot("panda_allegro").hand
    rod = trimesh.creation.cylinder(radius=0.008, height=0.2, sections=32)
    T_world_rod = pose([0.03, 0.0, 0.045], [np.pi / 2, 0.0, 0.0])  # across the fingers, near the knuckles
    result = hand.close_until_contact(np.eye(4), hand.preshapes["open"], rod, T_world_rod)
    flex1, flex2, flex3 = (hand.actuated_names.index(f"index_flex{k}") for k in (1, 2, 3))
    index_links = {c.link for c in result.contacts if c.finger == "index"}
    assert "link_1.0" in index_links and len(index_links) >= 2
    # the proximal joint stopped early, the middle one went on until its link touched too
    assert result.u[flex1] < 0.5 < result.u[flex2]
    assert result.u[flex3] == pytest.approx(hand.u_upper[flex3])  # nothing stopped the last joint


def test_closing_rejects_bad_input(panda_barrett):
    from graspplan.errors import RobotError

    hand = panda_barrett.hand
    ball = trimesh.creation.icosphere(radius=0.02)
    with pytest.raises(RobotError, match="u_preshape: pre-shape outside the actuator limits"):
        hand.close_until_contact(np.eye(4), [0.0, 3.0, 0.0, 0.0], ball, np.eye(4))
    with pytest.raises(RobotError, match=r"u_preshape: expected 4 finite values \(spread, f1_flex, f2_flex, f3_flex\)"):
        hand.close_until_contact(np.eye(4), [0.0, 0.0], ball, np.eye(4))
    with pytest.raises(RobotError, match="T_world_obj: not a rigid transform"):
        hand.close_until_contact(np.eye(4), hand.preshapes["open"], ball, 2.0 * np.eye(4))
    with pytest.raises(RobotError, match="obj_mesh: expected a non-empty trimesh.Trimesh"):
        hand.close_until_contact(np.eye(4), hand.preshapes["open"], ball.vertices, np.eye(4))


TABLE = fcl.CollisionObject(fcl.Box(0.6, 0.6, 0.04), fcl.Transform(np.array([0.0, 0.0, -0.02])))  # top at z = 0


def table_gap(robot, u, T_world_palm):
    """Smallest fcl distance (m) between the hand's collision shapes and TABLE (< 0: overlapping)."""
    hand = robot.hand
    poses = hand.link_transforms(u, T_world_palm)
    return min(fcl.distance(fcl.CollisionObject(fcl_geometry(s), fcl_transform(poses[hand.link_names.index(s.link)]
                                                                              @ s.T_link_shape)),
                            TABLE, fcl.DistanceRequest(), fcl.DistanceResult())
               for s in robot.collision_shapes if s.link in hand.link_names)


def standing(kind):
    """A cylinder (radius 3 cm) or a box (6 cm along x, 5 cm along y), 12 cm tall, standing on
    TABLE at the origin: (mesh, T_world_obj).

    The Allegro hand's power closing from the side wraps the box's vertical edges, where each
    phalanx pushes from where it is, across the edge. Turned the other way (5 x 6 cm) every one of
    its contacts is on an edge, and those pushes are not in force closure at mu 0.5."""
    height = 0.12
    if kind == "cylinder":
        mesh = trimesh.creation.cylinder(radius=0.03, height=height, sections=64)
    else:
        mesh = trimesh.creation.box(extents=[0.06, 0.05, height])
    return mesh, pose([0.0, 0.0, height / 2])


def surface_distance_and_normals(mesh, T_world_obj, p_world):
    """(distance (m) of a world point to the posed mesh's surface, world inward normals (k, 3) of
    the faces within 1 mm of the point: one on a face, more at an edge)."""
    p_obj = np.linalg.inv(T_world_obj)[:3] @ np.r_[p_world, 1.0]
    _, distance, _ = trimesh.proximity.closest_point(mesh, p_obj[None])
    on = trimesh.triangles.closest_point(mesh.triangles, np.repeat(p_obj[None], len(mesh.faces), axis=0))
    near = np.linalg.norm(on - p_obj, axis=1) <= 1e-3
    return float(distance[0]), -(T_world_obj[:3, :3] @ mesh.face_normals[near].T).T


# Allegro from the side (palm normal along world +x, its y axis down), the tcp 2 cm above the
# object's centre; the Salisbury hand from above, palm face 2.5 cm above the top (knuckles 3.5 cm).
SIDE_GRASPS = {
    "panda_allegro": ("power", np.column_stack([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]), [0.0, 0.0, 0.02]),
    "panda_salisbury": ("wide", np.diag([1.0, -1.0, -1.0]), None),
}


@pytest.mark.parametrize("kind", ["cylinder", "box"])
@pytest.mark.parametrize("name", ["panda_allegro", "panda_salisbury"])
def test_multi_finger_hands_close_on_objects_standing_on_a_table(name, kind):
    """Closing from a pre-shape gives contacts of at least three fingers on the object's surface
    (within 1 mm, touching the finger), in force closure at mu 0.5, and no finger in the table,
    neither at the end nor anywhere on the closing motion."""
    from graspplan.robot import load_robot

    robot = load_robot(name)
    hand = robot.hand
    mesh, T_world_obj = standing(kind)
    preshape, R_world_palm, tcp_offset = SIDE_GRASPS[name]
    T_world_palm = np.eye(4)
    T_world_palm[:3, :3] = R_world_palm
    if tcp_offset is None:  # from above: the palm frame 0.145 m above the table (knuckles 3.5 cm over the top)
        T_world_palm[:3, 3] = [0.0, 0.0, 0.145]
    else:
        T_world_palm[:3, 3] = T_world_obj[:3, 3] + tcp_offset - (T_world_palm @ hand.T_palm_tcp)[:3, 3]
    assert table_gap(robot, hand.preshapes[preshape], T_world_palm) > 0.0
    result = hand.close_until_contact(T_world_palm, hand.preshapes[preshape], mesh, T_world_obj, obstacles=[TABLE])
    assert len({c.finger for c in result.contacts}) >= 3
    for c in result.contacts:
        distance, inward = surface_distance_and_normals(mesh, T_world_obj, c.position)
        assert distance < 1e-3
        assert link_distance(robot, c.link, result.u, T_world_palm, c.position) < 1e-3
        if len(inward) == 1:
            assert inward[0] @ c.normal > 0.99  # inside a face: its inward normal
        else:  # on an edge the link pushes from where it is: into the edge, between its faces' normals
            _, residual = scipy.optimize.nnls(inward.T, c.normal)
            assert residual < 1e-3
    grasp = analyze([c.to_grasp_contact(friction=0.5) for c in result.contacts], center_of_mass=T_world_obj[:3, 3])
    assert grasp.force_closure
    for a, b in zip(result.path[:-1], result.path[1:]):
        for f in np.linspace(0.0, 1.0, 6):
            assert table_gap(robot, a + f * (b - a), T_world_palm) >= 0.0


def test_a_finger_stops_at_an_obstacle_it_would_pass_through(panda_allegro):
    """A plate across the index finger's curl stops it there (no contact), where without the plate
    it curls through the plate's place; the other fingers close as before."""
    hand = panda_allegro.hand
    ball = trimesh.creation.icosphere(radius=0.01)
    far = pose([1.0, 1.0, 1.0])
    plate = fcl.Box(0.06, 0.03, 0.01)  # across the index finger's curl (palm y = 0.05), in front of it
    T_plate = pose([0.08, 0.05, 0.09])
    free = hand.close_until_contact(np.eye(4), hand.preshapes["power"], ball, far)
    blocked = hand.close_until_contact(np.eye(4), hand.preshapes["power"], ball, far,
                                       obstacles=[fcl.CollisionObject(plate, fcl_transform(T_plate))])

    def plate_gap(u, links):
        poses = hand.link_transforms(u, np.eye(4))
        obstacle = fcl.CollisionObject(plate, fcl_transform(T_plate))
        return min(fcl.distance(fcl.CollisionObject(fcl_geometry(s), fcl_transform(poses[hand.link_names.index(s.link)]
                                                                                   @ s.T_link_shape)),
                                obstacle, fcl.DistanceRequest(), fcl.DistanceResult())
                   for s in panda_allegro.collision_shapes if s.link in links)

    index = hand.fingers[0].link_names
    assert blocked.contacts == () and free.contacts == ()
    # unobstructed, the index finger curls through the plate's place
    assert min(plate_gap(a + f * (b - a), index) for a, b in zip(free.path[:-1], free.path[1:])
               for f in np.linspace(0.0, 1.0, 11)) < 0.0
    assert 0.0 <= plate_gap(blocked.u, index) <= 1e-3  # obstructed, it stops at it
    for a, b in zip(blocked.path[:-1], blocked.path[1:]):
        for f in np.linspace(0.0, 1.0, 11):
            assert plate_gap(a + f * (b - a), index) >= 0.0
    ring = [hand.actuated_names.index(f"ring_flex{k}") for k in (1, 2, 3)]
    np.testing.assert_allclose(blocked.u[ring], free.u[ring])


@pytest.mark.parametrize("kind", ["box_edge", "cylinder_rim"])
def test_contacts_carry_the_faces_a_fresh_query_finds_there(panda_barrett, kind):
    """Each contact's face normals (world, outward) are those of every face within FEATURE_TOL_M
    of its point, as a brute-force search over all triangles finds them; closing here puts a finger
    on an edge (a box turned 45 degrees: finger 3 meets its vertical edge) and on a rim (a short
    cylinder whose far cap the distal links reach), so some contact carries faces meeting at an edge."""
    from graspplan.geometry.surface import FEATURE_TOL_M, push_angles

    hand = panda_barrett.hand
    if kind == "box_edge":
        mesh, T_world_obj = trimesh.creation.box(extents=[0.05, 0.05, 0.2]), pose([0.0, 0.0, 0.175], [0.0, 0.0, np.pi / 4])
    else:
        mesh, T_world_obj = trimesh.creation.cylinder(radius=0.03, height=0.1, sections=64), pose([0.0, 0.0, 0.13])
    T_world_palm = pose([0.002, -0.001, 0.0], [0.0, 0.0, 0.05])  # a little off the objects' symmetry
    result = hand.close_until_contact(T_world_palm, hand.preshapes["spherical"], mesh, T_world_obj)
    assert len({c.finger for c in result.contacts}) == 3
    creases = []
    for c in result.contacts:
        p_obj = np.linalg.inv(T_world_obj)[:3] @ np.r_[c.position, 1.0]
        on = trimesh.triangles.closest_point(mesh.triangles, np.repeat(p_obj[None], len(mesh.faces), axis=0))
        near = np.linalg.norm(on - p_obj, axis=1) <= FEATURE_TOL_M
        expected = (T_world_obj[:3, :3] @ mesh.face_normals[near].T).T
        assert c.face_normals.shape == expected.shape
        np.testing.assert_allclose(np.array(sorted(map(tuple, c.face_normals))), np.array(sorted(map(tuple, expected))),
                                   atol=1e-12)
        creases.append(push_angles(c.face_normals, c.normal)[0])
    assert max(np.degrees(creases)) > 20.0  # a contact on an edge or a rim, not only on flat faces
