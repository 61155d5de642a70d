"""Grasp-RRT's grasp prior built from a grasp set in a shipped scene (tabletop clutter, Barrett hand)."""

from pathlib import Path

import numpy as np
import pytest

import graspplan
from graspplan.grasps import ObjectModel, SynthesisParams, build_grasp_set
from graspplan.grasps.ranking import obstacle_world
from graspplan.planning.grasp_rrt import PRIOR_ARRIVAL_M, GraspRRTParams, plan_grasp_rrt
from graspplan.planning.result import PlanStatus
from graspplan.planning.scene_problem import grasp_prior, problem_from_scene

SCENE = Path(__file__).resolve().parents[2] / "envs" / "scenes" / "tabletop_clutter.yaml"
SMALL_SET = SynthesisParams(n_normal=24, box_step=None, n_rolls=4, max_hypotheses=96)


@pytest.fixture(scope="module")
def scene():
    return graspplan.load_scene(SCENE, robot="panda_barrett")


@pytest.fixture(scope="module")
def grasp_set(scene):
    return build_grasp_set(scene.robot, ObjectModel.from_scene_object(scene.target), SMALL_SET)


def test_prior_grasps_are_placed_on_the_target_collision_free_and_best_first(scene, grasp_set):
    prior = grasp_prior(grasp_set, scene, limit=10)
    assert 0 < len(prior) <= 10
    assert np.all(np.diff(prior.score) <= 1e-12)  # best first
    T_world_obj = np.asarray(scene.target.T_world_obj)
    placed = T_world_obj @ grasp_set.T_obj_palm @ grasp_set.T_palm_tcp  # every grasp of the set, world frame
    hand = scene.robot.hand
    T_palm_tcp_inv = np.linalg.inv(grasp_set.T_palm_tcp)
    for T, u in zip(prior.T_world_tcp, prior.u_preshape):
        assert np.abs(placed - T).max(axis=(1, 2)).min() < 1e-9  # one of the set's grasps
        assert any(np.allclose(u, shape) for shape in hand.preshapes.values())
        # the pre-shaped hand is free of the obstacles at the pre-grasp
        T_pre = T.copy()
        T_pre[:3, 3] -= prior.approach_distance * T[:3, 2]
        assert not obstacle_world(scene).hand_in_collision_batch((T_pre @ T_palm_tcp_inv)[None], u[None])[0]


def test_the_limit_keeps_the_best_prefix(scene, grasp_set):
    short, longer = grasp_prior(grasp_set, scene, limit=3), grasp_prior(grasp_set, scene, limit=8)
    np.testing.assert_allclose(short.T_world_tcp, longer.T_world_tcp[:3])
    np.testing.assert_allclose(short.score, longer.score[:3])


def test_grasp_rrt_with_a_prior_grasps_the_mug(scene, grasp_set):
    prior = grasp_prior(grasp_set, scene)
    problem = problem_from_scene(scene, preshape="spherical", grasp_prior=prior)
    params = GraspRRTParams(p_grasp=0.3, p_prior=1.0, min_epsilon=0.02, max_iterations=400)
    result = plan_grasp_rrt(problem, time_limit=300.0, seed=0, params=params)
    assert result.status is PlanStatus.SOLVED
    assert result.grasp.force_closure and result.grasp.epsilon >= 0.02
    # with p_prior 1 every grasp step approaches a prior grasp until all were tried: a plan found
    # in fewer steps closes at one of the prior's grasps (it closes within PRIOR_ARRIVAL_M of its tcp)
    assert result.stats.grasp_hypotheses >= 1
    if result.stats.grasp_hypotheses <= len(prior):
        T = np.asarray(result.grasp.T_world_tcp)
        offsets = np.linalg.norm(prior.T_world_tcp[:, :3, 3] - T[:3, 3], axis=1)
        k = int(np.argmin(offsets))
        assert offsets[k] <= PRIOR_ARRIVAL_M + 1e-6
        assert prior.T_world_tcp[k, :3, 2] @ T[:3, 2] > np.cos(np.radians(1.0))  # along its approach
