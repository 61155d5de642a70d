import numpy as np
import pytest
import trimesh

from graspplan.grasps.hand_object import HandObjectChecker



@pytest.fixture(scope="module")
def checker(barrett, box_mesh):
    return HandObjectChecker(barrett, box_mesh)


def _palm_above(height):
    """Palm frame looking down (-z) at the box from ``height`` above its centre."""
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[2, 3] = height
    return T


def test_distance_agrees_with_sampled_hand_points_and_bounds_it(checker, barrett, box_mesh, hand_points):
    u = barrett.hand.preshapes["wide"]
    for height in (0.35, 0.3, 0.28):
        T = _palm_above(height)
        checker.place(u, T)
        d = checker.distance()
        # independent: closest distance of dense hand surface samples to the box (a sample can
        # only be farther than the true closest point, by at most the sample spacing)
        _, sampled, _ = trimesh.proximity.closest_point(box_mesh, hand_points(barrett, u, T, samples=2000))
        assert d <= sampled.min() + 1e-9 and sampled.min() - d < 3e-3
        # a lower bound to fcl's GJK tolerance, and equal here since the box is its own hull
        assert checker.distance_lower_bound() == pytest.approx(d, abs=1e-6)


def test_touching_and_distance_zero_once_the_hand_overlaps(checker, barrett):
    u = barrett.hand.preshapes["wide"]
    checker.place(u, _palm_above(0.1))  # the palm cylinder reaches 7 cm down, past the top at 6 cm
    assert checker.touching() and checker.distance() == 0.0


def test_separation_gives_the_normal_a_finger_pushes_along_at_an_edge(barrett):
    # a capsule finger link beside a box's vertical edge, off both faces: the push direction is
    # diagonal (from the link towards the edge), not the normal of either face
    box = trimesh.creation.box(extents=(0.04, 0.04, 0.12))
    checker = HandObjectChecker(barrett, box)
    hand = barrett.hand
    u = hand.preshapes["wide"]
    T = np.eye(4)
    T_palm_link = hand.link_transforms(u, np.eye(4))[hand.link_names.index("bh_f3_prox")]
    # put the f3 proximal link's axis 1 cm out from the (+x, +y) edge along the diagonal
    target = np.array([0.02, 0.02, 0.0]) + 0.01 * np.array([1.0, 1.0, 0.0]) / np.sqrt(2) + np.array(
        [0.0095, 0.0095, 0.0]) / np.sqrt(2)
    T[:3, 3] = target - (T_palm_link[:3, 3] + 0.035 * T_palm_link[:3, 2])
    checker.place(u, T)
    p_link, p_obj, gap = checker.separation("bh_f3_prox")
    assert np.allclose(p_obj[:2], [0.02, 0.02], atol=1e-6)  # the object point is on the edge
    normal = (p_obj - p_link) / gap
    assert np.allclose(normal, [-1 / np.sqrt(2), -1 / np.sqrt(2), 0.0], atol=2e-2)  # not a face normal
    assert gap == pytest.approx(0.01, abs=1e-4)


def test_separation_of_a_sphere_link_is_in_the_object_frame():
    # python-fcl gives a sphere's nearest point to a mesh in the sphere's own frame: the Salisbury
    # hand's knuckle (a 9.5 mm sphere) 1 cm off a box face must give the face's point, the sphere's
    # point on the line between them, and the face's inward normal
    from graspplan.robot import load_robot

    robot = load_robot("panda_salisbury")
    box = trimesh.creation.box(extents=(0.04, 0.04, 0.12))
    checker = HandObjectChecker(robot, box)
    hand = robot.hand
    u = np.asarray(hand.preshapes["wide"], float)
    T_palm_link = hand.link_transforms(u, np.eye(4))[hand.link_names.index("sal_f1_knuckle")]
    centre = np.array([0.02 + 0.01 + 0.0095, 0.003, 0.01])
    T = np.eye(4)
    T[:3, 3] = centre - T_palm_link[:3, 3]
    checker.place(u, T)
    p_link, p_obj, gap = checker.separation("sal_f1_knuckle")
    assert gap == pytest.approx(0.01, abs=1e-5)
    np.testing.assert_allclose(p_obj, [0.02, 0.003, 0.01], atol=1e-5)
    np.testing.assert_allclose(p_link, [0.03, 0.003, 0.01], atol=1e-5)  # centre less the radius
    np.testing.assert_allclose((p_obj - p_link) / gap, [-1.0, 0.0, 0.0], atol=1e-3)


def test_nearest_distances_equal_asking_every_shape(barrett, monkeypatch):
    """distance_lower_bound and support_distance skip shapes whose bounding spheres are far; the
    smallest distance is still the one every shape's fcl query gives, to the bit, on seeded poses
    of the hand around an object standing on a table."""
    import fcl
    from scipy.spatial.transform import Rotation

    from graspplan.geometry.plane import SupportPlane

    box = trimesh.creation.box(extents=(0.05, 0.06, 0.12))
    table = SupportPlane.from_point_and_normal([0.0, 0.0, -0.06], [0.0, 0.0, 1.0])
    checker = HandObjectChecker(barrett, box, table)
    rng = np.random.default_rng(0)
    request = fcl.DistanceRequest()
    asked = []
    distance = fcl.distance
    monkeypatch.setattr(fcl, "distance", lambda *args: asked.append(1) or distance(*args))
    for _ in range(40):
        T = np.eye(4)
        T[:3, :3] = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
        T[:3, 3] = rng.uniform([-0.2, -0.2, 0.0], [0.2, 0.2, 0.3])
        checker.place(barrett.hand.preshapes["wide"], T)
        to_hull = [max(distance(s, checker._hull, request, fcl.DistanceResult()), 0.0) for s in checker._shapes]
        (support,) = checker.support_obstacles
        to_support = [max(distance(s, support, request, fcl.DistanceResult()), 0.0) for s in checker._shapes]
        assert checker.distance_lower_bound() == min(to_hull)
        assert checker.support_distance() == min(to_support)
    assert len(asked) < 0.5 * 2 * 40 * len(checker._shapes)  # the bounds spared most of the queries
