import math

import numpy as np
import pytest
from ompl import base as ob

from graspplan.planning.grasp_rrt import GraspRRT, GraspRRTParams, plan_grasp_rrt, sphere_directions
from graspplan.planning.result import PlanStatus
from graspplan.planning.space import ConfigSpace

from .planar_toy import REACH, TARGET, make_problem

# The planar arm cannot roll, and its toy hand closes on the disc from the surface (Vahrenkamp's
# closest-point hypothesis). Searches end at the first grasp or after their iteration budget (the
# seeds used here find a grasp within 260 iterations), never at the clock: NO_CLOCK is a time limit
# no run reaches, so results depend on the seed only, however loaded the machine is.
PARAMS = GraspRRTParams(lift_direction=(0.0, 1.0, 0.0), lift_height=0.08, aim="surface", random_roll=False,
                        grasp_distance=0.02, resolution=0.02, max_iterations=2000)
NO_CLOCK = 300.0


def solve(seed=0, **changes):
    problem = make_problem()
    params = GraspRRTParams(**{**PARAMS.__dict__, **changes})
    return problem, plan_grasp_rrt(problem, time_limit=NO_CLOCK, seed=seed, params=params)


@pytest.fixture(scope="module")
def solved():
    return solve(seed=0)


def test_toy_grasp_is_found_with_all_segments(solved):
    problem, result = solved
    assert result.status is PlanStatus.SOLVED, result.message
    assert [s.name for s in result.segments] == ["transit", "approach", "close", "lift"]
    np.testing.assert_array_equal(result.path[0], problem.x_start)
    grasp = result.grasp
    assert grasp.n_contacts >= 2 and grasp.force_closure
    # The toy jaws close along the tcp y axis on a line REACH ahead of the tcp; at a distance d from
    # the disc's centre that line meets the rim at asin(d / r) off the normals, inside the
    # friction cone of half-angle atan(0.5) by the share epsilon.
    T = grasp.T_world_tcp
    offset = T[:3, 3] + REACH * T[:3, 2] - TARGET.center
    d = np.linalg.norm(offset - (offset @ T[:3, 1]) * T[:3, 1])
    assert grasp.epsilon == pytest.approx(1.0 - math.asin(d / TARGET.radius) / math.atan(0.5), abs=1e-9)
    np.testing.assert_array_equal(result.segment("approach").waypoints[-1], grasp.q_grasp)
    np.testing.assert_array_equal(result.segment("close").waypoints[-1], grasp.q_closed)
    stats = result.stats
    assert stats.grasp_hypotheses >= 1 and stats.grasps_evaluated >= 1
    assert stats.tree_size >= len(result.segment("approach").waypoints)
    assert stats.collision_checks > stats.tree_size


def test_every_segment_is_collision_free_when_rechecked_densely(solved):
    problem, result = solved
    model = problem.model
    space = ConfigSpace(model.coordinate_names, model.lower, model.upper, problem.is_valid, resolution=0.02)
    fine = 0.002
    assert space.path_valid(result.segment("transit").waypoints, fine)
    assert space.path_valid(result.segment("approach").waypoints, fine)
    held = ConfigSpace(model.coordinate_names, model.lower, model.upper, problem.held_validity(result.grasp.q_closed),
                       resolution=0.02)
    assert held.path_valid(result.segment("lift").waypoints, fine)
    assert result.segment("lift").attached


def test_hand_ends_at_the_object_turned_toward_it(solved):
    problem, result = solved
    T = result.grasp.T_world_tcp
    p_tcp = T[:3, 3]
    surface_gap = np.linalg.norm(TARGET.closest_point(p_tcp) - p_tcp)
    assert surface_gap <= PARAMS.grasp_distance
    to_center = (TARGET.center - p_tcp) / np.linalg.norm(TARGET.center - p_tcp)
    assert np.dot(T[:3, 2], to_center) > math.cos(math.radians(5))


def test_approach_steps_respect_translation_and_rotation_limits(solved):
    problem, result = solved
    poses = [problem.model.tcp_pose(x) for x in result.segment("approach").waypoints]
    for a, b in zip(poses[:-1], poses[1:]):
        # the step is computed on the linearised kinematics: allow 5% overshoot
        assert np.linalg.norm(b[:3, 3] - a[:3, 3]) <= 1.05 * PARAMS.limits.max_translation
        angle = math.acos(np.clip((np.trace(a[:3, :3].T @ b[:3, :3]) - 1) / 2, -1, 1))
        assert angle <= 1.05 * PARAMS.limits.max_rotation


def test_lift_raises_the_tcp_by_the_lift_height(solved):
    problem, result = solved
    lift = result.segment("lift").waypoints
    dp = problem.model.tcp_pose(lift[-1])[:3, 3] - problem.model.tcp_pose(lift[0])[:3, 3]
    np.testing.assert_allclose(dp, [0.0, 0.08, 0.0], atol=2e-3)


def test_same_seed_same_result():
    _, a = solve(seed=4)
    _, b = solve(seed=4)
    assert a.solved and b.solved
    for sa, sb in zip(a.segments, b.segments, strict=True):
        np.testing.assert_array_equal(sa.waypoints, sb.waypoints)
    assert a.stats.tree_size == b.stats.tree_size
    assert a.stats.grasp_hypotheses == b.stats.grasp_hypotheses


def test_start_in_collision_gives_start_invalid_and_no_path():
    problem = make_problem(start=np.array([0.6, 0.0, 0.0, 1.0]))
    assert not problem.is_valid(problem.x_start)
    result = plan_grasp_rrt(problem, time_limit=NO_CLOCK, seed=0, params=PARAMS)
    assert result.status is PlanStatus.START_INVALID
    assert result.segments == () and result.grasp is None


def test_start_outside_the_limits_gives_start_invalid():
    problem = make_problem(start=np.array([0.0, 3.0, 0.0, 1.0]))
    result = plan_grasp_rrt(problem, time_limit=NO_CLOCK, seed=0, params=PARAMS)
    assert result.status is PlanStatus.START_INVALID


@pytest.mark.parametrize("time_limit", [0.0, -2.0, float("nan")])
def test_bad_time_limit_is_invalid_input(time_limit):
    result = plan_grasp_rrt(make_problem(), time_limit=time_limit, seed=0, params=PARAMS)
    assert result.status is PlanStatus.INVALID_INPUT and "time_limit" in result.message


def test_unreachable_object_gives_no_grasp_within_the_budget():
    far = type(TARGET)(center=np.array([2.5, 0.0, 0.0]), radius=0.06)
    problem = make_problem(target=far)
    params = GraspRRTParams(**{**PARAMS.__dict__, "max_iterations": 300})
    result = plan_grasp_rrt(problem, time_limit=NO_CLOCK, seed=0, params=params)
    assert result.status is PlanStatus.NO_GRASP_FOUND
    assert result.segments == ()
    assert result.stats.iterations == 300 and "300 iterations" in result.message
    assert result.stats.grasp_hypotheses > 0 and result.stats.grasps_evaluated == 0


def test_a_ctrl_c_a_library_swallowed_stops_the_search():
    from graspplan import signals
    from tests.test_signals import swallow_a_ctrl_c

    params = GraspRRTParams(**{**PARAMS.__dict__, "min_epsilon": 1.01, "max_iterations": None})  # never done
    with pytest.raises(signals.Interrupted), signals.handled():
        swallow_a_ctrl_c()
        plan_grasp_rrt(make_problem(), time_limit=NO_CLOCK, seed=0, params=params)


def test_epsilon_threshold_above_any_toy_grasp_rejects_all():
    problem = make_problem()
    params = GraspRRTParams(**{**PARAMS.__dict__, "min_epsilon": 1.01, "max_iterations": 300})
    result = plan_grasp_rrt(problem, time_limit=NO_CLOCK, seed=0, params=params)
    assert result.status is PlanStatus.NO_GRASP_FOUND
    assert result.stats.iterations == 300
    assert result.stats.grasps_evaluated > 0


def anytime_planner(seed: int, max_iterations: int):
    problem = make_problem()
    params = GraspRRTParams(**{**PARAMS.__dict__, "anytime": True, "max_iterations": max_iterations})
    space = ConfigSpace(problem.model.coordinate_names, problem.model.lower, problem.model.upper,
                        problem.is_valid, resolution=params.resolution)
    planner = GraspRRT(space, problem, params, np.random.default_rng(seed))
    pdef = ob.ProblemDefinition(space.si)
    pdef.addStartState(space.to_state(problem.x_start))
    planner.setProblemDefinition(pdef)
    return planner


def test_anytime_mode_returns_the_best_candidate_it_found():
    planner = anytime_planner(seed=1, max_iterations=200)
    status = planner.solve(NO_CLOCK)
    assert status.getStatus() == ob.PlannerStatus.EXACT_SOLUTION
    assert planner.stats().iterations == 200  # it used the whole budget
    scores = [c.outcome.score for c in planner._candidates]
    assert len(scores) >= 2  # it kept going after the first grasp
    assert planner.result().grasp.score == max(scores)
    assert max(scores) > scores[0]  # and found a better one than the first
    # and the same seed and budget give the same candidates
    again = anytime_planner(seed=1, max_iterations=200)
    again.solve(NO_CLOCK)
    assert [c.outcome.score for c in again._candidates] == scores


def test_the_iteration_budget_ends_a_search_before_its_first_grasp():
    _, found = solve(seed=2)  # seed 2 needs 256 iterations (see above)
    assert found.solved and found.stats.iterations > 100
    _, cut = solve(seed=2, max_iterations=100)
    assert cut.status is PlanStatus.NO_GRASP_FOUND and cut.stats.iterations == 100
    # a budget is >= 1 (or None)
    with pytest.raises(ValueError, match=r"max_iterations: expected an integer in \[1, 1e\+08\] or None"):
        GraspRRTParams(max_iterations=0)


def test_planner_runs_through_the_ompl_base_solve_and_reports_a_path():
    problem = make_problem()
    space = ConfigSpace(problem.model.coordinate_names, problem.model.lower, problem.model.upper,
                        problem.is_valid, resolution=PARAMS.resolution)
    planner = GraspRRT(space, problem, PARAMS, np.random.default_rng(0))
    pdef = ob.ProblemDefinition(space.si)
    pdef.addStartState(space.to_state(problem.x_start))
    planner.setProblemDefinition(pdef)
    status = ob.Planner.solve(planner, NO_CLOCK)  # the C++ entry point calls the Python solve
    assert status.getStatus() == ob.PlannerStatus.EXACT_SOLUTION
    assert pdef.hasExactSolution()
    path = space.path_array(pdef.getSolutionPath())
    np.testing.assert_array_equal(path[0], problem.x_start)
    np.testing.assert_array_equal(path[-1], planner.result().grasp.q_grasp)
    assert planner.getName() == "GraspRRT"


def test_grasp_node_selection_visits_the_least_used_direction_first():
    problem = make_problem()
    space = ConfigSpace(problem.model.coordinate_names, problem.model.lower, problem.model.upper,
                        problem.is_valid, resolution=PARAMS.resolution)
    planner = GraspRRT(space, problem, PARAMS, np.random.default_rng(0))
    # Nine nodes with the tcp left of the object (one direction bin), one right of it, all near.
    c = TARGET.center
    positions = [c + [-0.1 - 0.01 * k, 0.0, 0.0] for k in range(9)] + [c + [0.2, 0.0, 0.0]]
    for p in positions:
        i = planner._tree.add(np.zeros(4), p, -1)
        planner._bin_of[i] = int(np.argmax(planner._bins @ (p - c)))
    first, second = planner._select_grasp_node(), None
    planner._tried[first] = True
    second = planner._select_grasp_node()
    sides = {np.sign(planner._tree.p_tcp[i][0] - c[0]) for i in (first, second)}
    assert sides == {-1.0, 1.0}


def test_sphere_directions_are_unit_and_spread_evenly():
    d = sphere_directions(64)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    assert np.linalg.norm(d.mean(axis=0)) < 0.05
    cos = d @ d.T - 2 * np.eye(64)
    nearest = np.arccos(np.clip(cos.max(axis=1), -1, 1))
    assert nearest.max() < 2.0 * nearest.min()


def test_params_are_validated():
    with pytest.raises(ValueError, match=r"p_grasp: expected a finite number in \[0, 1\], got 1.5"):
        GraspRRTParams(p_grasp=1.5)
    with pytest.raises(ValueError, match=r"step_size: expected a finite number in \(0, 3.14159\]"):
        GraspRRTParams(step_size=0.0)
    with pytest.raises(ValueError, match=r"resolution: expected a finite number in \[0.001, 0.5\], got nan"):
        GraspRRTParams(resolution=float("nan"))
    with pytest.raises(ValueError, match=r"approach_steps: expected an integer in \[1, 10000\], got 1.5"):
        GraspRRTParams(approach_steps=1.5)
    with pytest.raises(ValueError, match="lift_direction: expected a finite non-zero 3-vector"):
        GraspRRTParams(lift_direction=(0.0, float("inf"), 1.0))


FRESH_PROCESS = """
import json
from graspplan.planning.grasp_rrt import GraspRRTParams, plan_grasp_rrt
from tests.planning.planar_toy import make_problem

def main():
    from tests.planning.test_grasp_rrt import NO_CLOCK, PARAMS
    result = plan_grasp_rrt(make_problem(), time_limit=NO_CLOCK, seed=4, params=PARAMS)
    print(json.dumps(result.path.tolist()))

main()
"""


def test_same_seed_same_result_in_a_fresh_process_without_leak_warnings():
    import json
    import subprocess
    import sys

    _, here = solve(seed=4)
    root = __file__.rsplit("/tests/", 1)[0]
    done = subprocess.run([sys.executable, "-c", FRESH_PROCESS], capture_output=True, text=True, cwd=root,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    np.testing.assert_array_equal(np.array(json.loads(done.stdout.strip().splitlines()[-1])), here.path)
    assert "leaked" not in done.stderr


def test_approach_frame_is_a_rotation_with_the_approach_axis_and_the_roll_reference():
    from graspplan.planning.grasp_rrt import approach_frame

    rng = np.random.default_rng(5)
    for _ in range(20):
        z = rng.normal(size=3)
        z /= np.linalg.norm(z)
        ref = rng.normal(size=3)
        R = approach_frame(z, ref)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        np.testing.assert_allclose(R[:, 2], z)
        assert np.dot(R[:, 0], ref) > 0 and abs(np.dot(np.cross(z, ref), R[:, 0])) < 1e-12
    np.testing.assert_array_equal(approach_frame(np.array([0.0, 0.0, 1.0]), None), [0.0, 0.0, 1.0])


def test_unknown_aim_is_rejected():
    with pytest.raises(ValueError, match="aim: expected 'surface' or 'center'"):
        GraspRRTParams(aim="middle")


def test_planner_runs_inside_ompl_simple_setup():
    from ompl import geometric as og

    problem = make_problem()
    model = problem.model
    space = ConfigSpace(model.coordinate_names, model.lower, model.upper, problem.is_valid,
                        resolution=PARAMS.resolution)
    planner = GraspRRT(space, problem, PARAMS, np.random.default_rng(0))
    setup = og.SimpleSetup(space.si)
    setup.setStartState(space.to_state(problem.x_start))
    setup.setPlanner(planner)
    status = setup.solve(10.0)
    assert status.getStatus() == ob.PlannerStatus.EXACT_SOLUTION
    path = space.path_array(setup.getSolutionPath())
    np.testing.assert_array_equal(path[-1], planner.result().grasp.q_grasp)
