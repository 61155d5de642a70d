from dataclasses import replace

import numpy as np
import pytest

from graspplan.errors import PlanningError
from graspplan.grasps import RankingParams, RankingWeights, SynthesisParams, get_grasp_set, rank_grasps
from graspplan.grasps.ranking import LazyRanking, _surface_samples, combine_scores, quality_scores
from graspplan.grasps.synthesis import ObjectModel

WALL_SCENE = """
name: wall_test
robot: panda_gripper
base: {xyz: [0.0, 0.0, 0.0]}
target:
  name: box
  primitive: {type: box, extents: [0.04, 0.04, 0.2]}
  pose: {xyz: [0.5, 0.0, 0.101]}
  mass: 0.2
  friction: 0.8
obstacles:
  - name: table
    primitive: {type: box, extents: [0.8, 1.2, 0.04]}
    pose: {xyz: [0.6, 0.0, -0.02]}
  - name: wall
    primitive: {type: box, extents: [0.4, 0.02, 0.4]}
    pose: {xyz: [0.5, 0.08, 0.2]}
"""

MESH_OBSTACLES = """
  - name: duck
    mesh: {path: "pybullet_data:duck_vhacd.obj", scale: 0.045}
    pose: {xyz: [0.5, -0.11, 0.03]}
  - name: ball
    primitive: {type: sphere, radius: 0.03}
    pose: {xyz: [0.58, 0.0, 0.05]}
"""


def test_combined_score_is_the_weighted_mean_and_invalid_grasps_rank_last():
    quality = np.array([1.0, 0.5, 0.9, 0.2])
    clearance = np.array([0.0, 0.5, 1.0, 0.2])
    reach = np.array([0.0, 1.0, 0.0, 0.7])
    valid = np.array([False, True, False, True])
    weights = RankingWeights(quality=2, clearance=1, reachability=1)
    combined, order = combine_scores(quality, clearance, reach, valid, weights)
    assert np.allclose(combined, [(2 * 1.0 + 0) / 4, (1 + 0.5 + 1) / 4, (1.8 + 1) / 4, (0.4 + 0.2 + 0.7) / 4])
    assert order.tolist() == [1, 3, 2, 0]  # valid by score, then invalid by score


def test_ties_keep_the_set_order():
    ones = np.ones(4)
    _, order = combine_scores(ones, ones, ones, np.ones(4, bool), RankingWeights())
    assert order.tolist() == [0, 1, 2, 3]


def test_quality_score_is_epsilon_over_the_best_grasp_in_force_closure(make_grasp_set):
    # grasp 1 has the largest epsilon but is not in force closure: it scores 0 and is no reference
    grasp_set = replace(make_grasp_set(n=4), force_closure=np.array([True, False, True, True]),
                        epsilon_l1=np.array([0.2, 0.5, 0.1, 0.4]))
    np.testing.assert_allclose(quality_scores(grasp_set), [0.5, 0.0, 0.25, 1.0], rtol=0, atol=1e-15)
    none = replace(grasp_set, force_closure=np.zeros(4, dtype=bool))
    np.testing.assert_array_equal(quality_scores(none), np.zeros(4))


def test_all_zero_weights_are_rejected():
    with pytest.raises(ValueError, match="at least one"):
        RankingWeights(quality=0, clearance=0, reachability=0)


@pytest.fixture(scope="module")
def wall_scene(tmp_path_factory):
    from graspplan.scene import load_scene

    path = tmp_path_factory.mktemp("scene") / "wall.yaml"
    path.write_text(WALL_SCENE)
    return load_scene(path)


@pytest.fixture(scope="module")
def wall_set(wall_scene, tmp_path_factory):
    params = SynthesisParams(seed=0, n_normal=64, box_step=0.02, max_hypotheses=200)
    cached = get_grasp_set(
        wall_scene.robot, ObjectModel.from_scene_object(wall_scene.target), params,
        cache_dir=tmp_path_factory.mktemp("cache"),
    )
    return cached.grasp_set


@pytest.fixture(scope="module")
def wall_set_mixed(wall_scene, tmp_path_factory):
    """Grasps of the walled box kept whether or not they are in force closure."""
    params = SynthesisParams(seed=1, n_normal=64, box_step=0.02, max_hypotheses=200, require_force_closure=False)
    cached = get_grasp_set(
        wall_scene.robot, ObjectModel.from_scene_object(wall_scene.target), params,
        cache_dir=tmp_path_factory.mktemp("cache_mixed"),
    )
    return cached.grasp_set


@pytest.fixture(scope="module")
def wall_ranking(wall_set, wall_scene):
    return rank_grasps(wall_set, wall_scene, RankingParams(seed=0))


def _from_wall_side(g) -> bool:
    """The hand comes from +y (where the wall is): its approach direction points along -y."""
    return g.T_world_tcp[1, 2] < -0.7


def test_no_top_ten_grasp_approaches_from_the_walled_side(wall_set, wall_scene, wall_ranking, tmp_path):
    from graspplan.scene import load_scene

    # without the wall, grasps from that side are among the best ten ...
    open_path = tmp_path / "open.yaml"
    open_path.write_text(WALL_SCENE.split("  - name: wall")[0])
    open_ranking = rank_grasps(wall_set, load_scene(open_path), RankingParams(seed=0))
    assert any(_from_wall_side(g) and g.valid for g in open_ranking.grasps[:10])
    # ... with it, none is, and every grasp from that side is in collision
    assert not any(_from_wall_side(g) for g in wall_ranking.grasps[:10])
    assert all(not g.valid and g.reachability == 0 for g in wall_ranking.grasps if _from_wall_side(g))
    assert sum(g.valid for g in wall_ranking.grasps[:10]) >= 5


def test_valid_grasps_have_a_collision_free_ik_solution_at_the_grasp(wall_ranking, wall_scene):
    robot = wall_scene.robot
    for g in wall_ranking.valid[:5]:
        assert g.reachability >= 0.5 and g.manipulability > 0
        assert np.allclose(robot.tool_pose(g.q, "tcp")[:3, 3], g.T_world_tcp[:3, 3], atol=1.5e-3)
        assert not wall_scene.collision.in_collision(g.q)


def test_ranking_is_deterministic_under_the_seed(wall_set, wall_scene, wall_ranking):
    again = rank_grasps(wall_set, wall_scene, RankingParams(seed=0))
    assert [g.index for g in again.grasps] == [g.index for g in wall_ranking.grasps]
    assert [g.combined for g in again.grasps] == [g.combined for g in wall_ranking.grasps]


def test_a_pose_no_arm_configuration_reaches_gets_reachability_zero(wall_set, wall_scene):
    T_far = np.eye(4)
    T_far[:3, 3] = [2.5, 0.0, 0.06]  # 2.5 m from the base, far beyond the Panda's reach
    ranking = rank_grasps(wall_set, wall_scene, RankingParams(), T_world_obj=T_far)
    assert all(g.reachability == 0.0 and not g.valid for g in ranking.grasps)
    assert {g.status for g in ranking.grasps} <= {"out_of_reach", "hand_in_collision"}
    assert ranking.ik_calls == 0  # decided by the reach pre-check, no IK


def test_an_empty_set_gives_an_empty_ranking_with_the_reason(make_grasp_set, wall_scene):
    ranking = rank_grasps(make_grasp_set(n=0), wall_scene)
    assert len(ranking) == 0 and "empty grasp set: nothing" in ranking.reason


def test_a_set_for_another_hand_is_refused(make_grasp_set, wall_scene):
    with pytest.raises(PlanningError, match="hand 'hand'"):
        rank_grasps(make_grasp_set(n=2), wall_scene)


def test_reach_mode_runs_no_ik_and_flags_the_same_collisions(wall_set, wall_scene, wall_ranking):
    cheap = rank_grasps(wall_set, wall_scene, RankingParams(reachability="reach"))
    assert cheap.ik_calls == 0 and all(g.q.shape == (0,) for g in cheap.grasps)
    in_collision = {g.index for g in wall_ranking.grasps if g.status == "hand_in_collision"}
    assert {g.index for g in cheap.grasps if g.status == "hand_in_collision"} == in_collision


def test_check_grasp_agrees_with_the_ranking(wall_set, wall_scene, wall_ranking):
    from graspplan.grasps.ranking import check_grasp, obstacle_world

    world = obstacle_world(wall_scene)
    rng = np.random.default_rng(0)
    best = wall_ranking.valid[0]
    assert check_grasp(wall_set, best.index, wall_scene, rng=rng, world=world).valid
    blocked = next(g for g in wall_ranking.grasps if g.status == "hand_in_collision")
    assert check_grasp(wall_set, blocked.index, wall_scene, rng=rng, world=world).status == "hand_in_collision"


@pytest.mark.parametrize("mode", ["ik", "reach"])
@pytest.mark.parametrize("grasps", ["closure", "mixed"])
def test_lazy_ranking_yields_the_whole_ranking_s_prefix_scoring_less(wall_set, wall_set_mixed, wall_scene, mode,
                                                                     grasps):
    wall_set = {"closure": wall_set, "mixed": wall_set_mixed}[grasps]
    if grasps == "mixed":  # grasps in force closure and grasps not (those score quality 0)
        assert wall_set.force_closure.any() and not wall_set.force_closure.all()
    params = RankingParams(seed=0, reachability=mode)
    whole = rank_grasps(wall_set, wall_scene, params)
    # the whole ranking is the global order of its own scores (valid first, then by combined score)
    combined, order = combine_scores(
        np.array([g.quality for g in whole.grasps]), np.array([g.clearance for g in whole.grasps]),
        np.array([g.reachability for g in whole.grasps]), np.array([g.valid for g in whole.grasps]), whole.weights)
    assert order.tolist() == list(range(len(whole)))
    np.testing.assert_array_equal(combined, [g.combined for g in whole.grasps])
    lazy = LazyRanking(wall_set, wall_scene, params)
    prefix = [g for _, g in zip(range(3), lazy.valid)]
    assert len(prefix) == 3
    for got, expected in zip(prefix, whole.valid):
        assert got.index == expected.index and got.rank == expected.rank and got.status == expected.status
        for field in ("quality", "clearance", "reachability", "combined", "hand_clearance", "surface_clearance",
                      "manipulability"):
            assert getattr(got, field) == getattr(expected, field), field
        np.testing.assert_array_equal(got.q, expected.q)
    assert lazy.n_scored < len(whole)
    if mode == "ik":
        assert lazy.ik_calls < whole.ik_calls
    # consumed again, then to the end, it is the whole ranking
    assert [g.index for g in lazy] == [g.index for g in whole.grasps]
    assert [g.to_dict() for g in lazy.complete().grasps] == [g.to_dict() for g in whole.grasps]
    assert lazy.complete().ik_calls == whole.ik_calls
    if grasps == "mixed":
        assert all(g.quality == 0.0 for g in whole.grasps if not wall_set.force_closure[g.index])
        assert any(g.valid and not wall_set.force_closure[g.index] for g in whole.grasps)


@pytest.mark.parametrize("obstacles", ["boxes", "meshes"])
def test_hand_clearance_bounds_are_at_least_fcl_s_distance_and_mostly_tight(wall_set_mixed, wall_scene, tmp_path,
                                                                           obstacles):
    """The bound the lazy ranking orders by, against fcl's distance (an independent computation):
    never below it (beyond fcl's rounding, the bound's slack), at the grasp and the pre-grasp; with
    the wall only, and with a mesh and a sphere beside the box (the points-to-points part)."""
    from graspplan.grasps.ranking import (_BOUND_MARGIN_M, _pregrasp_poses, grasp_set_preshape_u,
                                          hand_clearance_bounds, obstacle_world)
    from graspplan.scene import load_scene

    if obstacles == "meshes":
        path = tmp_path / "clutter.yaml"
        path.write_text(WALL_SCENE + MESH_OBSTACLES)
        wall_scene = load_scene(path)
        assert hand_clearance_bounds(wall_scene).has_others
    params = RankingParams()
    bounds, world = hand_clearance_bounds(wall_scene), obstacle_world(wall_scene)
    T_world_obj = wall_scene.target.T_world_obj
    gaps, others_nearer = [], 0
    for i in range(len(wall_set_mixed)):
        T_palm = T_world_obj @ wall_set_mixed.T_obj_palm[i]
        T_pre = _pregrasp_poses(T_palm, wall_set_mixed.approach_obj[i] @ T_world_obj[:3, :3].T, params)[-1]
        u_pre = grasp_set_preshape_u(wall_set_mixed, wall_scene.hand, i)
        exact = max(min(world.hand_distance(T_palm, wall_set_mixed.u[i]), world.hand_distance(T_pre, u_pre)), 0.0)
        poses, U = np.array([T_palm, T_pre]), np.array([wall_set_mixed.u[i], u_pre])
        to_boxes, to_others = bounds.bound(poses, U, cap=np.inf), bounds.bound(poses, U, cap=np.inf, boxes=False)
        bound = min(to_boxes, to_others)
        assert bound >= exact, (i, bound, exact)
        gaps.append(bound - _BOUND_MARGIN_M - exact)
        others_nearer += to_others < to_boxes
    assert np.median(gaps) < 2e-3  # the hand's points find the nearest obstacle to within a few mm
    assert (others_nearer > 0) == (obstacles == "meshes")


def test_lazy_status_counts_know_the_pre_checks_at_once_and_ik_failures_as_consumed(wall_set, wall_scene):
    """What the baseline's failure counters read: before anything is consumed the lazy ranking
    already counts every grasp the collision and reach pre-checks dropped, as the whole ranking
    does; once consumed to the end its counts are the whole ranking's, IK failures included."""
    params = RankingParams(seed=0)
    whole = rank_grasps(wall_set, wall_scene, params).status_counts()
    assert sum(whole.values()) == len(wall_set) and whole["hand_in_collision"] > 0  # the wall blocks a side
    lazy = LazyRanking(wall_set, wall_scene, params)
    before = lazy.status_counts()
    assert sum(before.values()) == len(wall_set) and before.get("no_ik", 0) == 0
    for status in ("hand_in_collision", "out_of_reach"):
        assert before.get(status, 0) == whole.get(status, 0), status
    lazy.complete()
    assert lazy.status_counts() == whole


def test_a_later_ranking_of_the_scene_reuses_the_surface_clearances_and_ranks_alike(wall_set, wall_scene,
                                                                                   monkeypatch):
    world = wall_scene.collision
    calls = []
    clearance = world.clearance

    def counted(points, **kwargs):
        calls.append(len(points))
        return clearance(points, **kwargs)

    monkeypatch.setattr(world, "clearance", counted)
    _surface_samples.cache_clear()
    params = RankingParams(seed=0, reachability="reach")
    first = rank_grasps(wall_set, wall_scene, params)
    assert sum(calls) > 0
    measured = len(calls)
    again = rank_grasps(wall_set, wall_scene, params)
    assert len(calls) == measured  # every point's clearance was kept
    assert [g.to_dict() for g in again.grasps] == [g.to_dict() for g in first.grasps]
