import numpy as np
from scipy.spatial import ConvexHull, QhullError

from graspplan.grasp import Contact, is_force_closure, is_form_closure, primitive_wrenches
from graspplan.grasp.closure import _positive_combination_lp

from .builders import box_contacts, moved, pair_3d, planar_grasp, planar_pair, random_rotation, sphere_grasp


def qhull_says_inside(points):
    """Independent check: the origin is strictly inside a full-dimensional qhull hull."""
    try:
        hull = ConvexHull(points)
    except QhullError:
        return False
    return bool(np.all(hull.equations[:, -1] < -1e-9))


def test_worked_examples():
    assert is_force_closure(primitive_wrenches(planar_pair()))
    assert is_force_closure(primitive_wrenches(pair_3d("soft_finger", "soft_finger")))
    assert is_force_closure(primitive_wrenches(pair_3d("point_friction", "soft_finger")))
    assert not is_force_closure(primitive_wrenches(pair_3d("point_friction", "point_friction")))
    angles = 2 * np.pi * np.arange(3) / 3
    sphere = [np.array([np.cos(a), np.sin(a), 0.0]) * 0.05 for a in angles]
    three = [Contact(position=p, normal=-p, model="point_friction", friction=0.5) for p in sphere]
    assert is_force_closure(primitive_wrenches(three))
    frictionless = [Contact(position=p, normal=-p, model="frictionless") for p in sphere]
    assert not is_force_closure(primitive_wrenches(frictionless))


def test_agrees_with_qhull_on_random_grasps():
    rng = np.random.default_rng(6)
    outcomes = []
    for count in (2, 3, 4):
        for _ in range(60):
            wrenches = primitive_wrenches(sphere_grasp(rng, count, mu=rng.uniform(0.05, 0.8)), cone_edges=6)
            decided = is_force_closure(wrenches)
            assert decided == qhull_says_inside(wrenches)
            outcomes.append(decided)
    for _ in range(100):
        wrenches = primitive_wrenches(planar_grasp(rng, 3, mu=rng.uniform(0.05, 0.6)))
        decided = is_force_closure(wrenches)
        assert decided == qhull_says_inside(wrenches)
        outcomes.append(decided)
    assert 0.2 < np.mean(outcomes) < 0.8  # both verdicts were exercised


def test_lp_fallback_agrees_with_nnls():
    rng = np.random.default_rng(7)
    for _ in range(30):
        wrenches = primitive_wrenches(sphere_grasp(rng, 3, mu=rng.uniform(0.1, 0.8)), cone_edges=4)
        assert _positive_combination_lp(wrenches.T) == is_force_closure(wrenches)


def test_invariant_under_rigid_transform():
    rng = np.random.default_rng(8)
    for _ in range(40):
        contacts = sphere_grasp(rng, 3, mu=0.4)
        R, t = random_rotation(rng, 3), rng.normal(size=3)
        # a finely discretised cone keeps the decision away from the discretisation boundary
        before = is_force_closure(primitive_wrenches(contacts, cone_edges=32))
        after = is_force_closure(primitive_wrenches(moved(contacts, R, t), center_of_mass=t, cone_edges=32))
        assert before == after


def test_form_closure_square_four_yes_three_never():
    half = 0.05
    pinwheel = [
        Contact(position=[-half, half / 2], normal=[1, 0]), Contact(position=[half, -half / 2], normal=[-1, 0]),
        Contact(position=[half / 2, -half], normal=[0, 1]), Contact(position=[-half / 2, half], normal=[0, -1]),
    ]
    assert is_form_closure(pinwheel)
    assert not is_form_closure(pinwheel[:3])
    rng = np.random.default_rng(9)
    assert not any(is_form_closure(box_contacts(rng, 3, 2)) for _ in range(500))
    assert any(is_form_closure(box_contacts(rng, 4, 2)) for _ in range(500))


def test_form_closure_cube_seven_yes_six_never():
    rng = np.random.default_rng(10)
    assert not any(is_form_closure(box_contacts(rng, 6, 3)) for _ in range(500))
    assert any(is_form_closure(box_contacts(rng, 7, 3)) for _ in range(2000))


def test_form_closure_ignores_friction():
    assert not is_form_closure(pair_3d("soft_finger", "soft_finger"))
