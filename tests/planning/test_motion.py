import itertools
import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from graspplan.planning.motion import GoalConfigurations, plan_motion
from graspplan.planning.result import PlanStatus
from graspplan.planning.space import ConfigSpace

from .planar_toy import PlanarArm, make_problem

# A goal on the far side of both obstacles from the start (see planar_toy).
GOAL = np.array([0.1, 2.3, -1.9, 1.0])
# Searches that must give the same answer end at a solution or after an iteration budget (the
# seeds used here solve the toy in under 200 iterations), never at the clock: NO_CLOCK is a time
# limit no run reaches.
BUDGET = {"time_limit": 300.0, "max_iterations": 20000}
NO_CLOCK = BUDGET["time_limit"]


def toy_space(resolution=0.02) -> ConfigSpace:
    problem = make_problem()
    arm = problem.model
    return ConfigSpace(arm.coordinate_names, arm.lower, arm.upper, problem.is_valid, resolution=resolution)


def start_config() -> np.ndarray:
    return make_problem().x_start


def test_rrtconnect_solves_the_toy_and_the_path_is_densely_valid():
    space = toy_space()
    plan = plan_motion(space, start_config(), GOAL, seed=1, **BUDGET)
    assert plan.status is PlanStatus.SOLVED, plan.message
    np.testing.assert_array_equal(plan.waypoints[0], start_config())
    np.testing.assert_allclose(plan.waypoints[-1], GOAL, atol=1e-9)
    # Independent re-check at a tenth of the planning resolution.
    assert space.path_valid(plan.waypoints, resolution=0.002)
    assert plan.stats.tree_size >= 2 and plan.stats.collision_checks > 0


def test_the_straight_line_is_blocked_so_the_planner_did_work():
    space = toy_space()
    assert not space.motion_valid(start_config(), GOAL)


def test_same_seed_same_path_in_one_process():
    space = toy_space()
    a = plan_motion(space, start_config(), GOAL, seed=11, **BUDGET)
    b = plan_motion(space, start_config(), GOAL, seed=11, **BUDGET)
    c = plan_motion(space, start_config(), GOAL, seed=12, **BUDGET)
    assert a.solved and b.solved and c.solved
    np.testing.assert_array_equal(a.waypoints, b.waypoints)
    assert a.waypoints.shape != c.waypoints.shape or not np.array_equal(a.waypoints, c.waypoints)


SUBPROCESS = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    from graspplan.planning.motion import plan_motion
    from graspplan.planning.space import ConfigSpace
    from tests.planning.planar_toy import make_problem
    from tests.planning.test_motion import BUDGET, GOAL

    def main():
        problem = make_problem()
        arm = problem.model
        space = ConfigSpace(arm.coordinate_names, arm.lower, arm.upper, problem.is_valid, resolution=0.02)
        plan = plan_motion(space, problem.x_start, GOAL, seed=11, **BUDGET)
        print(json.dumps(plan.waypoints.tolist()))

    main()
    """
)


def test_same_seed_same_path_in_a_fresh_process_without_leak_warnings():
    space = toy_space()
    here = plan_motion(space, start_config(), GOAL, seed=11, **BUDGET)
    root = __file__.rsplit("/tests/", 1)[0]
    done = subprocess.run([sys.executable, "-c", SUBPROCESS], capture_output=True, text=True, cwd=root,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    np.testing.assert_array_equal(np.array(json.loads(done.stdout.strip().splitlines()[-1])), here.waypoints)
    assert "leaked" not in done.stderr
    assert "Info:" not in done.stdout + done.stderr


def test_start_in_collision_gives_start_invalid_and_no_path():
    space = toy_space()
    colliding = np.array([0.6, 0.0, 0.0, 1.0])  # the first link runs through the lower obstacle
    assert not make_problem().is_valid(colliding)
    plan = plan_motion(space, colliding, GOAL, time_limit=1.0, seed=0)
    assert plan.status is PlanStatus.START_INVALID
    assert plan.waypoints.shape == (0, 4)
    assert "collision" in plan.message


def test_start_outside_limits_and_goal_in_collision():
    space = toy_space()
    outside = start_config() + np.array([10.0, 0.0, 0.0, 0.0])
    plan = plan_motion(space, outside, GOAL, time_limit=1.0, seed=0)
    assert plan.status is PlanStatus.START_INVALID and "limits" in plan.message
    plan = plan_motion(space, start_config(), np.array([0.6, 0.0, 0.0, 1.0]), time_limit=1.0, seed=0)
    assert plan.status is PlanStatus.GOAL_INVALID


@pytest.mark.parametrize("time_limit", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_time_limit_is_invalid_input(time_limit):
    plan = plan_motion(toy_space(), start_config(), GOAL, time_limit=time_limit, seed=0)
    assert plan.status is PlanStatus.INVALID_INPUT and "time_limit" in plan.message


def test_wrong_shape_start_is_invalid_input():
    plan = plan_motion(toy_space(), np.zeros(3), GOAL, time_limit=1.0, seed=0)
    assert plan.status is PlanStatus.INVALID_INPUT and "start: expected shape (4,)" in plan.message


def test_lazy_goal_region_skips_a_colliding_goal_and_pulls_goals_lazily():
    space = toy_space()
    pulled = []

    def goals():
        for i in itertools.count():
            pulled.append(i)
            yield np.array([0.6, 0.0, 0.0, 1.0]) if i == 0 else GOAL + np.array([0.0, 0.0, 0.01 * i, 0.0])

    region = GoalConfigurations(space, goals())
    plan = plan_motion(space, start_config(), region, seed=3, **BUDGET)
    assert plan.status is PlanStatus.SOLVED, plan.message
    assert plan.goal_index >= 1  # goal 0 collides
    np.testing.assert_allclose(plan.waypoints[-1], region.goals[plan.goal_index], atol=1e-9)
    assert space.path_valid(plan.waypoints, resolution=0.002)
    assert len(pulled) < 50  # an infinite producer: only what the planner asked for


def test_exhausted_goal_source_with_only_invalid_goals_times_out():
    space = toy_space()
    region = GoalConfigurations(space, [np.array([0.6, 0.0, 0.0, 1.0])])
    plan = plan_motion(space, start_config(), region, time_limit=NO_CLOCK, seed=3, max_iterations=200)
    assert plan.status is PlanStatus.TIMEOUT and "200 iterations" in plan.message
    assert plan.waypoints.shape == (0, 4)


def test_the_iteration_budget_ends_the_search():
    space = toy_space()
    solved = plan_motion(space, start_config(), GOAL, seed=12, **BUDGET)
    assert solved.solved and solved.stats.tree_size > 20  # seed 12 grows its trees to over 100 states
    cut = plan_motion(space, start_config(), GOAL, seed=12, time_limit=NO_CLOCK, max_iterations=10)
    assert cut.status is PlanStatus.TIMEOUT and "10 iterations" in cut.message
    assert cut.stats.tree_size < solved.stats.tree_size
    for bad in (0, -3, 2.5):
        plan = plan_motion(space, start_config(), GOAL, seed=12, time_limit=NO_CLOCK, max_iterations=bad)
        assert plan.status is PlanStatus.INVALID_INPUT and "max_iterations" in plan.message


def test_a_ctrl_c_a_library_swallowed_stops_the_search():
    from graspplan import signals
    from tests.test_signals import swallow_a_ctrl_c

    space = toy_space()
    region = GoalConfigurations(space, [np.array([0.6, 0.0, 0.0, 1.0])])  # no valid goal: it would search on
    with pytest.raises(signals.Interrupted), signals.handled():
        swallow_a_ctrl_c()
        plan_motion(space, start_config(), region, time_limit=NO_CLOCK, seed=3)


def test_planar_arm_jacobian_matches_finite_differences():
    arm = PlanarArm()
    x = np.array([0.3, -0.4, 0.9, 0.5])
    J = arm.tcp_jacobian(x)
    eps = 1e-6
    for i in range(3):
        dx = np.zeros(4)
        dx[i] = eps
        dp = (arm.tcp_pose(x + dx)[:3, 3] - arm.tcp_pose(x - dx)[:3, 3]) / (2 * eps)
        np.testing.assert_allclose(J[:3, i], dp, atol=1e-8)
