import numpy as np
import pytest

from graspplan.planning.baseline import BaselineParams, GraspGoal, plan_ranked_rrtconnect
from graspplan.planning.result import PlanStatus
from graspplan.planning.space import ConfigSpace

from .planar_toy import PlanarArm, grasp_configurations, make_problem

# The transit search ends at a solution or after its iteration budget, never at the clock: NO_CLOCK
# is a time limit no run reaches, so the plans depend on the seed only.
PARAMS = BaselineParams(lift_direction=(0.0, 1.0, 0.0), lift_height=0.08, approach_distance=0.06,
                        max_iterations=20000)
NO_CLOCK = 300.0


def goals(configs):
    return [GraspGoal(x_grasp=x, score=1.0 - 0.01 * i, scores={"rank": float(i)}) for i, x in enumerate(configs)]


def test_toy_ik_puts_the_tcp_on_the_disc_facing_the_centre():
    arm = PlanarArm()
    configs = grasp_configurations()
    assert len(configs) >= 8
    from .planar_toy import TARGET

    for x in configs:
        T = arm.tcp_pose(x)
        np.testing.assert_allclose(np.linalg.norm(T[:3, 3] - TARGET.center), TARGET.radius, atol=1e-9)
        np.testing.assert_allclose(T[:3, 2], (TARGET.center - T[:3, 3]) / TARGET.radius, atol=1e-9)


def test_baseline_plans_to_a_ranked_grasp_and_the_plan_is_densely_valid():
    problem = make_problem()
    result = plan_ranked_rrtconnect(problem, goals(grasp_configurations()), time_limit=NO_CLOCK, seed=0, params=PARAMS)
    assert result.status is PlanStatus.SOLVED, result.message
    assert [s.name for s in result.segments] == ["transit", "approach", "close", "lift"]
    model = problem.model
    space = ConfigSpace(model.coordinate_names, model.lower, model.upper, problem.is_valid, resolution=0.02)
    assert space.path_valid(result.segment("transit").waypoints, 0.002)
    assert space.path_valid(result.segment("approach").waypoints, 0.002)
    np.testing.assert_array_equal(result.path[0], problem.x_start)
    # The approach is straight: the tcp moves along its approach axis by approach_distance.
    approach = result.segment("approach").waypoints
    p = np.array([model.tcp_pose(x)[:3, 3] for x in approach])
    z = model.tcp_pose(approach[-1])[:3, 2]
    np.testing.assert_allclose(p[-1] - p[0], PARAMS.approach_distance * z, atol=2e-3)
    assert result.grasp.force_closure and result.grasp.n_contacts == 2
    assert result.stats.grasp_hypotheses >= 1


def test_baseline_same_seed_same_plan():
    problem = make_problem()
    a = plan_ranked_rrtconnect(problem, goals(grasp_configurations()), time_limit=NO_CLOCK, seed=5, params=PARAMS)
    b = plan_ranked_rrtconnect(problem, goals(grasp_configurations()), time_limit=NO_CLOCK, seed=5, params=PARAMS)
    assert a.solved and b.solved
    np.testing.assert_array_equal(a.path, b.path)


def test_the_baseline_honours_its_iteration_budget():
    problem = make_problem()
    cut = BaselineParams(**{**PARAMS.__dict__, "max_iterations": 1})
    result = plan_ranked_rrtconnect(problem, goals(grasp_configurations()), time_limit=NO_CLOCK, seed=5, params=cut)
    assert result.status is PlanStatus.TIMEOUT and "1 iterations" in result.message
    assert result.stats.grasp_hypotheses >= 1  # it had a goal, but no iterations left to reach it
    with pytest.raises(ValueError, match=r"max_iterations: expected an integer in \[1, 1e\+08\] or None"):
        BaselineParams(max_iterations=0)


def test_grasps_in_collision_are_skipped_and_none_left_is_no_grasp_found():
    problem = make_problem()
    colliding = np.array([0.6, 0.0, 0.0, 1.0])
    result = plan_ranked_rrtconnect(problem, goals([colliding, colliding]), time_limit=NO_CLOCK, seed=0, params=PARAMS)
    assert result.status is PlanStatus.NO_GRASP_FOUND
    assert result.stats.grasp_hypotheses == 2 and result.segments == ()


def test_start_invalid_and_bad_time_limit():
    bad_start = make_problem(start=np.array([0.6, 0.0, 0.0, 1.0]))
    result = plan_ranked_rrtconnect(bad_start, goals(grasp_configurations()), time_limit=NO_CLOCK, seed=0, params=PARAMS)
    assert result.status is PlanStatus.START_INVALID and result.segments == ()
    result = plan_ranked_rrtconnect(make_problem(), goals(grasp_configurations()), time_limit=0.0, seed=0)
    assert result.status is PlanStatus.INVALID_INPUT


def test_params_are_validated():
    with pytest.raises(ValueError, match=r"approach_distance: expected a finite number in \(0, 0.5\]"):
        BaselineParams(approach_distance=0.0)
