"""Grasp synthesis for an object resting on a support: no hand below the support, the support in the key.

The checks are independent of synthesis' own fcl queries: the hand's collision shapes are sampled
with trimesh (surface samples and vertices, :func:`hand_points_obj`) and their heights measured
against the plane.
"""

import numpy as np
import pytest
import trimesh

from graspplan.geometry import SupportPlane
from graspplan.grasps import ObjectModel, SynthesisParams, build_grasp_set, get_grasp_set
from graspplan.grasps.synthesis import make_hypotheses

from .conftest import hand_points_obj

# A low box (3 cm tall) on a table: the open jaws of the Panda's gripper reach 5 cm past its palm,
# so a hand that comes down on it from above without knowing the table has its fingertips in it.
LOW_BOX = trimesh.creation.box(extents=(0.05, 0.04, 0.03))
TABLE = SupportPlane([0.0, 0.0, 1.0], -0.015)  # the box's bottom face, object frame
PARAMS = SynthesisParams(n_normal=24, box_step=0.02, n_rolls=4, standoffs=[0.0, 0.01], max_hypotheses=240,
                         friction=0.8)
TOL_M = 5e-4  # the fingers stop 1 mm short of the support; sampling misses no more than this


def _lowest_hand_point(robot, grasp_set) -> np.ndarray:
    """(n,) the lowest height above TABLE [m] any hand surface point of each grasp reaches."""
    return np.array([TABLE.height(hand_points_obj(robot, grasp_set.u[i], grasp_set.T_obj_palm[i], samples=200)).min()
                     for i in range(len(grasp_set))])


@pytest.fixture(scope="module")
def sets(gripper):
    on_table = build_grasp_set(gripper, ObjectModel.from_mesh(LOW_BOX, support=TABLE), PARAMS)
    free = build_grasp_set(gripper, ObjectModel.from_mesh(LOW_BOX), PARAMS)
    return on_table, free


def test_no_grasp_of_an_object_on_a_table_has_its_hand_below_the_table(gripper, sets):
    on_table, free = sets
    assert np.sum(on_table.force_closure) >= 5  # grasps remain: fingertips on the sides, from above
    assert _lowest_hand_point(gripper, on_table).min() >= -TOL_M
    contacts = TABLE.height(on_table.contact_p_obj)
    assert contacts.min() > 0.0  # no finger presses where the table touches the box


def test_without_the_support_the_same_hypotheses_put_hands_below_it(gripper, sets):
    _, free = sets
    below = _lowest_hand_point(gripper, free) < -TOL_M
    assert below.sum() >= 5  # the check above could fail: unaware synthesis puts fingers in the table


def test_the_support_rejects_hypotheses_early_and_says_why(sets):
    on_table, _ = sets
    rejections = dict(on_table.rejections)
    assert rejections.get("below_support", 0) > 0
    assert on_table.n_hypotheses <= PARAMS.max_hypotheses


def test_no_hypothesis_aims_at_a_point_on_the_support(gripper):
    params = PARAMS.model_copy(update={"max_hypotheses": None})
    with_support = make_hypotheses(LOW_BOX, gripper.hand, params, TABLE)
    without = make_hypotheses(LOW_BOX, gripper.hand, params)
    assert TABLE.height(with_support.p_obj).min() > 1e-3
    assert TABLE.height(without.p_obj).min() < 1e-6  # the bottom face is sampled when there is no table
    assert len(with_support) < len(without)


def test_the_cache_key_changes_with_the_support_plane(gripper, tmp_path):
    params = PARAMS.model_copy(update={"max_hypotheses": 8})
    keys = {}
    for name, support in [("none", None), ("table", TABLE), ("raised", SupportPlane([0.0, 0.0, 1.0], -0.014)),
                          ("tilted", SupportPlane.from_point_and_normal([0, 0, -0.015], [0.0, 0.1, 1.0]))]:
        cached = get_grasp_set(gripper, ObjectModel.from_mesh(LOW_BOX, support=support), params, cache_dir=tmp_path)
        assert not cached.hit
        keys[name] = cached.grasp_set.key
    assert len(set(keys.values())) == 4
    again = get_grasp_set(gripper, ObjectModel.from_mesh(LOW_BOX, support=SupportPlane([0.0, 0.0, 1.0], -0.015)),
                          params, cache_dir=tmp_path)
    assert again.hit and again.grasp_set.key == keys["table"]


# A box standing on a table, as the oracle's test scene has it: the Barrett hand's three fingers,
# spread a third of a turn apart, land two fingertips on its vertical edges when it comes from above
# square with the box. Those grasps are in force closure on paper and drop the box in physics.
TALL_BOX = trimesh.creation.box(extents=(0.05, 0.05, 0.10))
TALL_BOX_TABLE = SupportPlane([0.0, 0.0, 1.0], -0.05)
BOX_RAYS = SynthesisParams(n_normal=0, box_step=0.03, n_rolls=4, friction=0.8)


def _on_a_face(p_obj: np.ndarray, n_obj: np.ndarray, max_deg: float) -> bool:
    """Whether the inward push n_obj at p_obj on TALL_BOX is within max_deg of an inward face normal
    of a face p_obj lies on (computed from the box's half extents, not from its mesh)."""
    half = TALL_BOX.extents / 2
    on = np.flatnonzero(np.abs(np.abs(p_obj) - half) <= 5e-4)
    cosines = [-np.sign(p_obj[i]) * n_obj[i] for i in on]
    return bool(on.size) and max(cosines) >= np.cos(np.radians(max_deg)) - 1e-9


def test_grasps_that_push_on_the_edges_of_a_box_are_rejected(barrett):
    obj = ObjectModel.from_mesh(TALL_BOX, support=TALL_BOX_TABLE)
    strict = build_grasp_set(barrett, obj, BOX_RAYS)
    loose = build_grasp_set(barrett, obj, BOX_RAYS.model_copy(update={"edge_contact_angle": None}))
    angle = BOX_RAYS.edge_contact_angle

    def square(grasp_set, i):
        p, n, _ = grasp_set.contacts_of(i)
        return all(_on_a_face(a, b, angle) for a, b in zip(p, n))

    assert len(strict) > 0 and all(square(strict, i) for i in range(len(strict)))
    on_edges = [i for i in range(len(loose)) if not square(loose, i)]
    assert on_edges  # without the check, the set has edge grasps
    assert dict(strict.rejections)["edge_contact"] >= len(on_edges)
    # the same hypotheses otherwise: the strict set is the loose one without its edge grasps
    kept = [i for i in range(len(loose)) if square(loose, i)]
    np.testing.assert_array_equal(strict.hypothesis_index, loose.hypothesis_index[kept])
