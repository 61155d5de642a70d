"""Fingertip grasps with chosen contacts: contact sets first, then the finger IK putting the tips there."""

import numpy as np
import pytest
import trimesh

from graspplan.errors import InputError
from graspplan.grasps.fingertip import FINGERTIP_SOURCE, FingertipParams, FingertipPlanner, fingertip_grasp_set, fingertips
from graspplan.grasps.hand_object import HandObjectChecker
from graspplan.robot import load_robot

CYLINDER = trimesh.creation.cylinder(radius=0.03, height=0.1, sections=48)


@pytest.fixture(scope="module")
def salisbury():
    return load_robot("panda_salisbury")


@pytest.fixture(scope="module")
def cylinder_set(salisbury):
    return fingertip_grasp_set(salisbury, CYLINDER, FingertipParams(seed=3))


def test_fingertips_are_the_round_ends_of_fingers_of_three_actuated_joints(salisbury):
    tips = fingertips(salisbury)
    assert [t.link for t in tips] == ["sal_f1_tip", "sal_f2_tip", "sal_f3_tip"]
    assert all(t.radius == pytest.approx(0.01) and len(t.actuators) == 3 for t in tips)
    allegro = fingertips(load_robot("panda_allegro"))
    assert [len(t.actuators) for t in allegro] == [4, 4, 4, 4]


def test_a_hand_whose_fingers_have_two_joints_is_refused():
    with pytest.raises(InputError, match=r"fingers: fingertip grasps need fingers moved by at least 3 actuated "
                                         r"coordinates; finger 'f1' of hand 'barrett_bh8' has 2"):
        fingertip_grasp_set(load_robot("panda_barrett"), CYLINDER)


def test_fingertip_grasps_touch_the_chosen_points_with_the_tips_only(salisbury, cylinder_set):
    grasps = cylinder_set
    assert len(grasps) >= 3 and grasps.n_hypotheses == FingertipParams().keep
    assert np.all(grasps.source == FINGERTIP_SOURCE) and np.all(grasps.force_closure)
    hand = salisbury.hand
    checker = HandObjectChecker(salisbury, CYLINDER)
    tip_rows = [hand.link_names.index(t.link) for t in fingertips(salisbury)]
    for i in range(len(grasps)):
        g = grasps.grasp(i)
        assert np.all(g.u >= hand.u_lower) and np.all(g.u <= hand.u_upper)
        T = hand.link_transforms(g.u, g.T_obj_palm)
        assert [c.link for c in g.contacts] == [hand.link_names[r] for r in tip_rows]
        for c, row in zip(g.contacts, tip_rows):
            _, distance, _ = trimesh.proximity.closest_point(CYLINDER, c.p_obj[None])
            assert distance[0] < 1e-6  # on the surface
            centre = T[row, :3, 3]
            gap = np.linalg.norm(centre - c.p_obj) - 0.01
            assert abs(gap) < 1.5e-3  # the tip sphere touches there (IK tolerance 1 mm)
            assert c.n_obj @ (c.p_obj - centre) > 0.0  # pushing into the object
        checker.place(g.u, g.T_obj_palm)
        others = np.array([s.link not in {hand.link_names[r] for r in tip_rows}
                           for s in salisbury.collision_shapes if s.link in hand.link_names])
        assert not checker.touching(others) and not checker.self_collision()
    assert np.median(grasps.epsilon_l1) > 0.0


def test_fingertip_grasps_are_deterministic_under_the_seed(salisbury, cylinder_set):
    again = fingertip_grasp_set(salisbury, CYLINDER, FingertipParams(seed=3))
    assert again.equals(cylinder_set)


def test_contact_sets_come_best_first_by_the_objective(salisbury):
    from graspplan.grasp import Contact, analyze, grasp_forces

    for objective in ("epsilon", "force"):
        planner = FingertipPlanner(salisbury, CYLINDER, FingertipParams(objective=objective, keep=10))
        points, normals, scores = planner.contact_sets(np.random.default_rng(0))
        assert points.shape == (10, 3, 3) and np.all(np.diff(scores) <= 0)
        contacts = [Contact(position=p, normal=n, model="point_friction", friction=0.5) for p, n in
                    zip(points[0], normals[0])]
        if objective == "epsilon":
            result = analyze(contacts, center_of_mass=planner.obj.center_of_mass, torque_scale=planner.torque_scale)
            assert result.force_closure and result.epsilon_l1 == pytest.approx(scores[0])
        else:
            solution = grasp_forces(contacts, [0.0, 0.0, -9.81 * 0.25, 0.0, 0.0, 0.0],
                                    center_of_mass=planner.obj.center_of_mass, torque_scale=planner.torque_scale)
            assert solution.feasible and -solution.max_normal_force == pytest.approx(scores[0])


def test_bad_parameters_name_the_field():
    with pytest.raises(InputError, match="FingertipParams: objective: expected one of epsilon, force"):
        FingertipParams(objective="volume")
    with pytest.raises(InputError, match="FingertipParams: keep: expected an integer >= 1"):
        FingertipParams(keep=0)
