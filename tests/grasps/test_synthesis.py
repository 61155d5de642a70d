import numpy as np
import pytest
import trimesh

from graspplan.errors import InputError
from graspplan.grasp import Contact, analyze
from graspplan.grasps import ObjectModel, SynthesisParams, build_grasp_set
from graspplan.grasps.synthesis import make_hypotheses


TOP = 5
PARAMS = SynthesisParams(seed=0, n_normal=48, box_step=0.02, max_hypotheses=160)


@pytest.fixture(scope="module")
def barrett_mug(barrett, mug_mesh):
    return build_grasp_set(barrett, ObjectModel.from_mesh(mug_mesh, friction=0.8), PARAMS)


@pytest.fixture(scope="module")
def barrett_box(barrett, box_mesh):
    # most three-finger closings on a narrow square box push on its edges, which synthesis rejects:
    # twice the hypotheses leave enough grasps to test
    return build_grasp_set(barrett, ObjectModel.from_mesh(box_mesh, friction=0.8),
                           PARAMS.model_copy(update={"max_hypotheses": 2 * PARAMS.max_hypotheses}))


@pytest.fixture(scope="module")
def gripper_box(gripper, box_mesh):
    return build_grasp_set(gripper, ObjectModel.from_mesh(box_mesh, friction=0.8), PARAMS)


def _top(grasp_set, k=TOP):
    return np.argsort(-grasp_set.epsilon_l1, kind="stable")[:k]


def _reanalyse(grasp_set, i):
    """Force closure of grasp i recomputed from its stored contacts (independent of synthesis)."""
    p, n, _ = grasp_set.contacts_of(i)
    torsion = grasp_set.torsional_friction if grasp_set.contact_model == "soft_finger" else 0.0
    contacts = [
        Contact(position=a, normal=b, model=grasp_set.contact_model, friction=grasp_set.friction,
                torsional_friction=torsion)
        for a, b in zip(p, n)
    ]
    return analyze(contacts, center_of_mass=grasp_set.center_of_mass, torque_scale=grasp_set.torque_scale)


@pytest.mark.parametrize("name", ["barrett_mug", "barrett_box", "gripper_box"])
def test_top_grasps_hold_touch_the_surface_and_do_not_penetrate(
    name, request, mug_mesh, box_mesh, hand_points, penetration
):
    grasp_set = request.getfixturevalue(name)
    robot = request.getfixturevalue(name.split("_")[0])
    mesh = mug_mesh if name.endswith("mug") else box_mesh
    assert len(grasp_set) >= TOP, grasp_set.rejections
    for i in _top(grasp_set):
        result = _reanalyse(grasp_set, i)
        assert result.force_closure and result.epsilon_l1 == pytest.approx(grasp_set.epsilon_l1[i], rel=1e-9)
        p, n, _ = grasp_set.contacts_of(i)
        _, dist, face = trimesh.proximity.closest_point(mesh, p)
        assert np.max(dist) <= 1e-3
        # the stored normal points into the object: a step against it leaves the object, a step
        # along it does not (it may run along a face when the contact is on an edge)
        assert not mesh.contains(p - 2e-3 * n).any()
        assert (trimesh.proximity.signed_distance(mesh, p + 2e-3 * n) >= -1e-6).all()
        depth = penetration(mesh, hand_points(robot, grasp_set.u[i], grasp_set.T_obj_palm[i]))
        assert depth <= 1e-3


def test_parallel_jaw_grasps_are_soft_finger_pad_contacts(gripper_box):
    assert gripper_box.contact_model == "soft_finger"
    counts = np.diff(gripper_box.contact_offsets)
    assert (counts == 2).all()  # one contact per pad, and two-contact grasps in force closure
    assert gripper_box.force_closure.all()
    # each pad pushes at the centroid of its patch: on a box the two contacts face each other on
    # opposite faces, the line between them along the normal (an arbitrary patch point would not be)
    for i in range(len(gripper_box)):
        p, n, _ = gripper_box.contacts_of(i)
        d = p[0] - p[1]
        assert n[0] @ n[1] == pytest.approx(-1.0, abs=1e-6)
        assert np.linalg.norm(d - (d @ n[0]) * n[0]) < 2e-3


def test_two_point_contacts_of_the_same_jaws_are_never_in_force_closure(gripper_box):
    # the reason pads are soft fingers: nothing resists the torque about the line between the points
    i = int(_top(gripper_box, 1)[0])
    p, n, _ = gripper_box.contacts_of(i)
    hard = [Contact(position=a, normal=b, model="point_friction", friction=0.8) for a, b in zip(p, n)]
    assert not analyze(hard, center_of_mass=gripper_box.center_of_mass).force_closure


def test_grasp_poses_put_the_tcp_z_axis_along_the_approach(barrett_mug):
    z = barrett_mug.T_obj_tcp[:, :3, 2]
    assert np.allclose(z, barrett_mug.approach_obj, atol=1e-9)


def test_same_seed_same_set_for_one_or_two_workers(barrett, box_mesh):
    params = SynthesisParams(seed=3, n_normal=24, box_step=None, max_hypotheses=48, chunk_size=8)
    one = build_grasp_set(barrett, box_mesh, params, workers=1)
    two = build_grasp_set(barrett, box_mesh, params, workers=2)
    assert one.equals(two)
    other = build_grasp_set(barrett, box_mesh, params.model_copy(update={"seed": 4}), workers=1)
    assert not np.array_equal(other.hypothesis_index, one.hypothesis_index) or not np.allclose(
        other.T_obj_palm, one.T_obj_palm
    )


def test_hypothesis_count_is_the_product_then_capped(barrett, box_mesh):
    params = SynthesisParams(n_normal=10, box_step=None, n_rolls=3, standoffs=[0.0, 0.01], preshapes=["wide"])
    assert len(make_hypotheses(box_mesh, barrett.hand, params)) == 10 * 3 * 2
    capped = params.model_copy(update={"max_hypotheses": 7})
    assert len(make_hypotheses(box_mesh, barrett.hand, capped)) == 7


def test_meshes_without_inside_or_volume_are_rejected(barrett):
    open_box = trimesh.creation.box(extents=(0.05, 0.05, 0.05))
    open_box.update_faces(np.arange(len(open_box.faces)) != 0)
    with pytest.raises(InputError, match="not watertight"):
        build_grasp_set(barrett, open_box, PARAMS)
    flat = trimesh.Trimesh(vertices=[[0, 0, 0], [1, 0, 0], [0, 1, 0]], faces=[[0, 1, 2], [0, 2, 1]])
    with pytest.raises(InputError, match="no volume"):
        build_grasp_set(barrett, flat, PARAMS)


def test_unknown_preshape_names_the_available_ones(barrett, box_mesh):
    with pytest.raises(InputError, match="available: open, wide"):
        build_grasp_set(barrett, box_mesh, SynthesisParams(preshapes=["fist"]))


def test_a_hand_that_cannot_close_on_the_object_gives_an_empty_set_with_the_reason(gripper):
    # a 40 cm cube: wider than the jaws open, every approach ends with a jaw resting on a face
    big = trimesh.creation.box(extents=(0.4, 0.4, 0.4))
    grasp_set = build_grasp_set(gripper, big, SynthesisParams(n_normal=12, box_step=None, max_hypotheses=12))
    assert len(grasp_set) == 0
    assert "none of 12 hypotheses" in grasp_set.reason
    assert sum(count for _, count in grasp_set.rejections) == 12
