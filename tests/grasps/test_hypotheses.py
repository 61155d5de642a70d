import numpy as np
import pytest
import trimesh

from graspplan.errors import InputError
from graspplan.geometry import SupportPlane
from graspplan.grasps.hypotheses import box_rays, expand, frames_from_approach, normal_rays, sample_rays, support_rolls
from graspplan.tolerances import TOL


@pytest.fixture
def box():
    return trimesh.creation.box(extents=(0.1, 0.06, 0.04))


def test_normal_rays_lie_on_the_surface_and_point_inward(box):
    rays = normal_rays(box, 200, np.random.default_rng(1))
    _, dist, face = trimesh.proximity.closest_point(box, rays.p_obj)
    assert np.max(dist) < 1e-9
    # inward: a small step along the approach from the surface point is inside the box
    assert box.contains(rays.p_obj + 1e-3 * rays.approach_obj).all()
    assert np.allclose(np.linalg.norm(rays.approach_obj, axis=1), 1.0)


def test_normal_rays_are_area_weighted(box):
    rays = normal_rays(box, 6000, np.random.default_rng(2))
    # share of samples on the two large (x-y) faces = their share of the area
    on_top_bottom = np.isclose(np.abs(rays.p_obj[:, 2]), 0.02)
    area_share = 2 * 0.1 * 0.06 / box.area
    assert abs(on_top_bottom.mean() - area_share) < 0.02


def test_box_rays_of_a_box_approach_each_face_head_on(box):
    rays = box_rays(box, step=0.02)
    assert len(rays) > 0 and (rays.source == 1).all()
    # every approach is an axis direction against the face normal at the hit point
    axis = np.argmax(np.abs(rays.approach_obj), axis=1)
    assert np.allclose(np.abs(rays.approach_obj[np.arange(len(rays)), axis]), 1.0)
    half = np.array([0.05, 0.03, 0.02])
    sign = np.sign(rays.approach_obj[np.arange(len(rays)), axis])
    assert np.allclose(rays.p_obj[np.arange(len(rays)), axis], -sign * half[axis])
    # all six faces are covered
    assert len({(a, s) for a, s in zip(axis, sign)}) == 6


def test_box_rays_hit_the_first_surface_of_a_mug_like_ring():
    ring = trimesh.creation.annulus(r_min=0.03, r_max=0.04, height=0.05)
    rays = box_rays(ring, step=0.01)
    # rays down the axis of the ring hit nothing or the wall, never a point inside the hole
    r = np.linalg.norm(rays.p_obj[:, :2], axis=1)
    assert (r > 0.03 - 1e-6).all()
    _, dist, _ = trimesh.proximity.closest_point(ring, rays.p_obj)
    assert np.max(dist) < 1e-9


def test_sample_rays_are_deterministic_under_a_seed(box):
    a = sample_rays(box, 30, 0.02, np.random.default_rng(5))
    b = sample_rays(box, 30, 0.02, np.random.default_rng(5))
    c = sample_rays(box, 30, 0.02, np.random.default_rng(6))
    assert np.array_equal(a.p_obj, b.p_obj) and np.array_equal(a.source, b.source)
    assert not np.array_equal(a.p_obj, c.p_obj)


def test_expand_is_the_full_product_in_ray_major_order(box):
    rays = normal_rays(box, 5, np.random.default_rng(0))
    hyps = expand(rays, 3, [0.0, 0.01], ("wide", "pinch"))
    assert len(hyps) == 5 * 3 * 2 * 2
    assert np.array_equal(hyps.p_obj[:12], np.repeat(rays.p_obj[:1], 12, axis=0))
    # the three rolls of one ray are a third of a turn apart
    assert np.allclose(hyps.roll[:12:4], [0.0, 2 * np.pi / 3, 4 * np.pi / 3])
    assert set(hyps.standoff) == {0.0, 0.01} and set(hyps.preshape) == {0, 1}
    assert hyps.preshape_names == ("wide", "pinch")


def test_expand_rejects_empty_choices(box):
    rays = normal_rays(box, 2, np.random.default_rng(0))
    with pytest.raises(InputError, match="n_rolls"):
        expand(rays, 0, [0.0], ("wide",))
    with pytest.raises(InputError, match="standoff"):
        expand(rays, 1, [], ("wide",))


def test_frames_are_rotations_with_z_along_the_approach():
    rng = np.random.default_rng(3)
    z = rng.normal(size=(50, 3))
    z[0] = [0, 0, 1]
    z[1] = [0, 0, -1]
    roll = rng.uniform(-np.pi, np.pi, 50)
    R = frames_from_approach(z, roll)
    assert np.allclose(np.einsum("nji,njk->nik", R, R), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1.0)
    assert np.allclose(R[:, :, 2], z / np.linalg.norm(z, axis=1, keepdims=True))


def test_roll_rotates_about_the_approach_axis():
    z = np.array([[0.3, -0.2, 0.9]])
    R0 = frames_from_approach(z, np.array([0.0]))[0]
    R1 = frames_from_approach(z, np.array([0.7]))[0]
    rel = R0.T @ R1  # rotation in the unrolled frame: about its z axis by 0.7
    expected = np.array([[np.cos(0.7), -np.sin(0.7), 0], [np.sin(0.7), np.cos(0.7), 0], [0, 0, 1]])
    assert np.allclose(rel, expected)


def test_normal_rays_on_a_support_draw_the_whole_count_above_it(box):
    # the box stands on its bottom face (z = -0.02): that face is where the support touches it
    table = SupportPlane([0.0, 0.0, 1.0], -0.02)
    rays = normal_rays(box, 6000, np.random.default_rng(3), table)
    assert len(rays) == 6000
    assert table.height(rays.p_obj).min() > TOL.surface_m
    _, dist, _ = trimesh.proximity.closest_point(box, rays.p_obj)
    assert np.max(dist) < 1e-9
    # area-weighted over the surface above the table: the top's share of the area less the bottom's
    on_top = np.isclose(rays.p_obj[:, 2], 0.02)
    share = 0.1 * 0.06 / (box.area - 0.1 * 0.06)
    assert abs(on_top.mean() - share) < 0.02
    # a support above the whole object leaves nothing to draw from
    assert len(normal_rays(box, 10, np.random.default_rng(3), SupportPlane([0.0, 0.0, 1.0], 0.03))) == 0


def test_support_rolls_square_the_hand_with_the_support():
    from graspplan.grasps.hypotheses import ApproachRays

    side = np.array([np.cos(0.3), np.sin(0.3), 0.0])
    table = SupportPlane([0.0, 0.0, 1.0], -0.02, side=side)
    footprint = np.column_stack([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 1.27 rad from the side
    level = np.array([np.cos(1.0), np.sin(1.0), 0.0])
    approach = np.array([level, [0.0, 0.0, -1.0], -level * np.cos(0.5) + [0, 0, -np.sin(0.5)]])
    rays = ApproachRays(np.zeros((3, 3)), approach, np.array([0, 1, 0]))
    out, roll = support_rolls(rays, table, footprint)
    assert len(out) == 4 and out.source.tolist() == [0, 1, 0, 1]  # the ray from above twice
    x = frames_from_approach(out.approach_obj, roll)[:, :, 0]
    assert np.allclose(x[0], [0, 0, 1])  # level: the hand's x axis straight up
    assert np.allclose(x[1], side) and np.allclose(x[3], footprint[:, 0])  # from above: the side, the footprint
    up = np.array([0.0, 0.0, 1.0]) - (approach[2] @ [0, 0, 1.0]) * approach[2]
    assert np.allclose(x[2], up / np.linalg.norm(up))  # tilted: up, seen along the approach
    # a footprint square with the side adds no copy
    assert len(support_rolls(rays, table, table.rotation())[0]) == 3
