import json

import numpy as np
import pytest

from graspplan.errors import InputError
from graspplan.grasps.grasp_set import GraspSet



def test_npz_round_trip_is_exact(tmp_path, grasp_set, make_grasp_set):
    path = tmp_path / "set.npz"
    grasp_set.save_npz(path)
    loaded = GraspSet.load_npz(path)
    assert loaded.equals(grasp_set)
    assert not loaded.equals(make_grasp_set(seed=1))


def test_empty_set_round_trips_with_its_reason(tmp_path, make_grasp_set):
    empty = make_grasp_set(n=0)
    empty.save_npz(tmp_path / "e.npz")
    loaded = GraspSet.load_npz(tmp_path / "e.npz")
    assert len(loaded) == 0 and loaded.reason == "nothing"
    assert loaded.to_dict()["grasps"] == []


def test_grasp_view_slices_the_flat_contacts(grasp_set):
    g = grasp_set.grasp(2)
    start = grasp_set.contact_offsets[2]
    assert len(g.contacts) == 4
    assert np.array_equal(g.contacts[0].p_obj, grasp_set.contact_p_obj[start])
    assert g.contacts[1].link == grasp_set.link_names[grasp_set.contact_link[start + 1]]
    assert g.preshape == "wide"
    with pytest.raises(IndexError):
        grasp_set.grasp(3)


def test_tcp_is_palm_times_palm_to_tcp(grasp_set):
    # the tcp lies 0.1 m along the palm's z axis and 0.02 m along its y axis, and its x axis is the
    # palm's y axis (a quarter turn about z), whatever the grasp's palm pose in the object
    R_obj_palm, p_obj_palm = grasp_set.T_obj_palm[:, :3, :3], grasp_set.T_obj_palm[:, :3, 3]
    assert not np.allclose(R_obj_palm, np.eye(3))  # turned palms, or a swapped product would pass
    expected = p_obj_palm + 0.1 * R_obj_palm[:, :, 2] + 0.02 * R_obj_palm[:, :, 1]
    np.testing.assert_allclose(grasp_set.T_obj_tcp[:, :3, 3], expected, atol=1e-12)
    np.testing.assert_allclose(grasp_set.T_obj_tcp[:, :3, 0], R_obj_palm[:, :, 1], atol=1e-12)
    np.testing.assert_allclose(grasp_set.T_obj_tcp[:, :3, 2], R_obj_palm[:, :, 2], atol=1e-12)
    for i in range(len(grasp_set)):
        np.testing.assert_allclose(grasp_set.grasp(i).T_obj_tcp, grasp_set.T_obj_tcp[i], atol=1e-15)


def test_to_dict_is_json_and_complete(grasp_set):
    data = json.loads(json.dumps(grasp_set.to_dict()))
    assert data["n_grasps"] == 3 and len(data["grasps"]) == 3
    assert data["rejections"] == {"no_contact": 5}
    assert sum(len(g["contacts"]) for g in data["grasps"]) == len(grasp_set.contact_p_obj)


def test_unreadable_or_foreign_files_are_input_errors(tmp_path, grasp_set):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(InputError, match="bad.npz"):
        GraspSet.load_npz(bad)
    other = tmp_path / "other.npz"
    np.savez(other, meta=np.array(json.dumps({"format_version": 99})))
    with pytest.raises(InputError):
        GraspSet.load_npz(other)


def test_subset_keeps_each_grasp_with_its_own_contacts(grasp_set):
    sub = grasp_set.subset(np.array([2, 0]))
    assert len(sub) == 2
    for new, old in ((0, 2), (1, 0)):
        a, b = sub.grasp(new), grasp_set.grasp(old)
        assert np.array_equal(a.T_obj_palm, b.T_obj_palm) and a.preshape == b.preshape
        assert [c.link for c in a.contacts] == [c.link for c in b.contacts]
        assert np.array_equal(np.array([c.p_obj for c in a.contacts]), np.array([c.p_obj for c in b.contacts]))
    assert len(grasp_set.subset(np.array([], dtype=int))) == 0
