"""Why a plan failed: the planners' failure counters and the taxonomy read from them."""

import dataclasses

import numpy as np
import pytest

from graspplan.planning.baseline import BaselineParams, GraspGoal, plan_ranked_rrtconnect
from graspplan.planning.grasp_rrt import GraspRRTParams, plan_grasp_rrt
from graspplan.planning.problem import GraspOutcome
from graspplan.planning.result import FAILURES, PlanResult, PlanStats, PlanStatus, failure_of

from .planar_toy import TARGET, Disc, grasp_configurations, make_problem

RRT = GraspRRTParams(lift_direction=(0.0, 1.0, 0.0), lift_height=0.08, aim="surface", random_roll=False,
                     grasp_distance=0.02, resolution=0.02)
BASELINE = BaselineParams(lift_direction=(0.0, 1.0, 0.0), lift_height=0.08, approach_distance=0.06)


def goals(configs):
    return [GraspGoal(x_grasp=x, score=1.0 - 0.01 * i) for i, x in enumerate(configs)]


class NeverClosure:
    """An evaluator whose closings never reach force closure (two contacts, no closure)."""

    required_contacts = 2

    def close_and_score(self, x):
        return GraspOutcome(x_closed=np.asarray(x, float), n_contacts=2, force_closure=False, epsilon=0.0, score=0.0)


def test_the_furthest_stage_reached_names_the_failure():
    stats = PlanStats(approaches_blocked=40, approaches_unreachable=9, closings_failed=1)
    assert failure_of(PlanStatus.NO_GRASP_FOUND, stats) == "not_force_closure"
    assert failure_of(PlanStatus.NO_GRASP_FOUND, dataclasses.replace(stats, closings_weak=1)) == "grasp_too_weak"
    assert failure_of(PlanStatus.TIMEOUT, dataclasses.replace(stats, lifts_blocked=2)) == "lift_blocked"
    assert failure_of(PlanStatus.TIMEOUT, PlanStats(approaches_blocked=3, approaches_unreachable=8)) == \
        "no_collision_free_approach"
    assert failure_of(PlanStatus.TIMEOUT, PlanStats(approaches_unreachable=8)) == "no_reachable_grasp"
    assert failure_of(PlanStatus.TIMEOUT, PlanStats(grasp_goals=3, closings_failed=5)) == "timeout"
    assert failure_of(PlanStatus.TIMEOUT, PlanStats()) == "timeout"
    assert failure_of(PlanStatus.NO_GRASP_FOUND, PlanStats()) == "no_reachable_grasp"
    assert failure_of(PlanStatus.PATH_INVALID, stats) == "path_invalid"
    assert failure_of(PlanStatus.SOLVED, stats) == ""
    assert {failure_of(s, PlanStats()) for s in PlanStatus} - {""} <= set(FAILURES)


def test_counters_survive_a_round_trip_through_to_dict():
    stats = PlanStats(approaches_blocked=4, closings_failed=2, grasp_goals=1)
    assert PlanStats.from_dict(stats.to_dict()) == stats
    stats = dataclasses.replace(stats, grasp_goals=0)
    result = PlanResult(status=PlanStatus.NO_GRASP_FOUND, planner="grasp_rrt", joint_names=("a",), stats=stats)
    assert PlanResult.from_dict(result.to_dict()).failure == "not_force_closure"


def test_grasp_rrt_out_of_reach_is_no_reachable_grasp():
    far = Disc(center=np.array([2.5, 0.0, 0.0]), radius=0.06)
    result = plan_grasp_rrt(make_problem(target=far), time_limit=0.5, seed=0, params=RRT)
    s = result.stats
    assert result.failure == "no_reachable_grasp"
    assert s.approaches_unreachable > 0 and s.grasps_evaluated == 0 and s.approaches_blocked == 0


def test_grasp_rrt_with_the_disc_walled_in_is_no_collision_free_approach():
    ring = [(TARGET.center + 0.13 * np.array([np.cos(a), np.sin(a), 0.0]), 0.05)
            for a in np.linspace(0, 2 * np.pi, 10, endpoint=False)]
    result = plan_grasp_rrt(make_problem(obstacles=ring), time_limit=1.0, seed=0, params=RRT)
    assert not result.solved
    assert result.failure == "no_collision_free_approach"
    assert result.stats.approaches_blocked > 0 and result.stats.grasps_evaluated == 0


def test_grasp_rrt_closings_without_force_closure_are_counted():
    problem = dataclasses.replace(make_problem(), evaluator=NeverClosure())
    result = plan_grasp_rrt(problem, time_limit=1.0, seed=0, params=RRT)
    s = result.stats
    assert result.failure == "not_force_closure"
    assert s.closings_failed == s.grasps_evaluated > 0 and s.grasp_goals == 0


def test_grasp_rrt_weak_grasps_are_counted():
    result = plan_grasp_rrt(make_problem(), time_limit=0.5, seed=0, params=dataclasses.replace(RRT, min_epsilon=1.01))
    assert result.failure == "grasp_too_weak"
    assert result.stats.closings_weak > 0 and result.stats.closings_weak <= result.stats.grasps_evaluated


def test_grasp_rrt_solved_counts_its_candidate():
    result = plan_grasp_rrt(make_problem(), time_limit=10.0, seed=0, params=RRT)
    assert result.solved and result.failure == "" and result.stats.grasp_goals == 1


def test_baseline_counts_each_ranked_grasp_where_it_ended():
    colliding = np.array([0.6, 0.0, 0.0, 1.0])
    result = plan_ranked_rrtconnect(make_problem(), goals([colliding, colliding]), time_limit=2.0, seed=0,
                                    params=BASELINE)
    assert result.failure == "no_collision_free_approach" and result.stats.approaches_blocked == 2
    problem = dataclasses.replace(make_problem(), evaluator=NeverClosure())
    result = plan_ranked_rrtconnect(problem, goals(grasp_configurations()), time_limit=2.0, seed=0, params=BASELINE)
    s = result.stats
    assert result.failure == "not_force_closure"
    assert s.closings_failed == s.grasps_evaluated > 0
    assert s.approaches_blocked + s.closings_failed == s.grasp_hypotheses  # every grasp counted once
    result = plan_ranked_rrtconnect(make_problem(), goals([]), time_limit=2.0, seed=0, params=BASELINE)
    assert result.failure == "no_reachable_grasp"


@pytest.mark.parametrize("planner", ["grasp_rrt", "ranked_rrtconnect"])
def test_a_solved_plan_has_no_failure(planner):
    problem = make_problem()
    if planner == "grasp_rrt":
        result = plan_grasp_rrt(problem, time_limit=10.0, seed=1, params=RRT)
    else:
        result = plan_ranked_rrtconnect(problem, goals(grasp_configurations()), time_limit=10.0, seed=1,
                                        params=BASELINE)
    assert result.solved and result.failure == "" and result.stats.grasp_goals >= 1
