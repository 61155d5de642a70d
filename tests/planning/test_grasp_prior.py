"""Grasp-RRT with a grasp prior (a precomputed grasp set placed in the scene) on the planar toy.

The toy's jaws close along the tcp y axis on a line REACH ahead of the tcp: a tcp 0.05 m from the
disc centre facing it puts that line 5 mm from the centre, in force closure; a tcp 0.13 m out puts it
beyond the disc (no contact). Searches end at their iteration budget, never at the clock.
"""

import math

import numpy as np
import pytest

from graspplan.planning.grasp_rrt import GraspRRTParams, plan_grasp_rrt
from graspplan.planning.problem import GraspPrior
from graspplan.planning.result import PlanStatus

from .planar_toy import OBSTACLES, REACH, TARGET, PlanarArm, ik, make_problem

PARAMS = GraspRRTParams(lift_direction=(0.0, 1.0, 0.0), lift_height=0.08, aim="surface", random_roll=False,
                        grasp_distance=0.02, resolution=0.02, max_iterations=2000, p_prior=1.0)
NO_CLOCK = 300.0
GOOD_STANDOFF = REACH + 0.005  # m from the disc centre: the jaws' line passes 5 mm from it


def toy_pose(phi: float, standoff: float) -> np.ndarray:
    """T_world_tcp of the toy hand at angle phi around the disc, standoff m from its centre, facing it."""
    outward = np.array([math.cos(phi), math.sin(phi), 0.0])
    z = -outward
    T = np.eye(4)
    T[:3, 0] = (0.0, 0.0, 1.0)
    T[:3, 1] = (z[1], -z[0], 0.0)  # as PlanarArm.tcp_pose: y = (sin, -cos) of the tcp heading
    T[:3, 2] = z
    T[:3, 3] = TARGET.center + standoff * outward
    return T


def prior_of(poses, u: float = 0.8, scores=None) -> GraspPrior:
    scores = np.linspace(1.0, 0.5, len(poses)) if scores is None else np.asarray(scores, float)
    return GraspPrior(T_world_tcp=np.array(poses), u_preshape=np.full((len(poses), 1), u), score=scores,
                      approach_distance=0.06)


def with_prior(prior: GraspPrior, *, with_ik: bool = False):
    import dataclasses

    problem = make_problem()
    return dataclasses.replace(problem, grasp_prior=prior, ik=toy_ik(problem) if with_ik else None)


def toy_ik(problem):
    """The GraspProblem ik of the toy: the planar arm's closed form (either elbow), collision-checked."""
    def solve(T_world_tcp, x_seed, rng):
        for elbow in (1.0, -1.0):
            x = ik(T_world_tcp[:3, 3], T_world_tcp[:3, 2], elbow)
            if x is not None:
                x[3] = x_seed[3]
                if problem.is_valid(x):
                    return x
        return None
    return solve


# angles around the disc whose pre-grasp the arm reaches between the two obstacles
ANGLES = np.radians([-150.0, -120.0, -90.0, 180.0, 150.0])


def test_the_grasp_is_one_of_the_prior_closed_from_its_preshape():
    prior = prior_of([toy_pose(phi, GOOD_STANDOFF) for phi in ANGLES])
    result = plan_grasp_rrt(with_prior(prior), time_limit=NO_CLOCK, seed=0, params=PARAMS)
    assert result.status is PlanStatus.SOLVED
    T = result.grasp.T_world_tcp
    position_error = np.linalg.norm(prior.T_world_tcp[:, :3, 3] - T[:3, 3], axis=1)
    j = int(np.argmin(position_error))
    assert position_error[j] < 2e-3  # the approach ends at that grasp's pose ...
    turn = math.acos(np.clip((np.trace(prior.T_world_tcp[j, :3, :3].T @ T[:3, :3]) - 1) / 2, -1, 1))
    assert turn < math.radians(2.0)  # ... turned as it is
    assert result.grasp.q_grasp[3] == pytest.approx(0.8)  # the hand closed from the prior's pre-shape
    transit, approach = result.segments[0].waypoints, result.segments[1].waypoints
    assert transit[0, 3] == pytest.approx(1.0)  # the start's pre-shape ...
    assert approach[-1, 3] == pytest.approx(0.8)  # ... switched on the way
    assert result.stats.grasp_hypotheses <= len(prior)


@pytest.mark.parametrize("with_ik", [False, True])
def test_with_ik_the_tree_reaches_the_pregrasp_and_enters_to_a_prior_grasp(with_ik):
    prior = prior_of([toy_pose(phi, GOOD_STANDOFF) for phi in ANGLES])
    result = plan_grasp_rrt(with_prior(prior, with_ik=with_ik), time_limit=NO_CLOCK, seed=0, params=PARAMS)
    assert result.status is PlanStatus.SOLVED
    T = result.grasp.T_world_tcp
    error = np.linalg.norm(prior.T_world_tcp[:, :3, 3] - T[:3, 3], axis=1)
    assert error.min() < 2e-3 and result.grasp.q_grasp[3] == pytest.approx(0.8)
    # the approach begins at the pre-grasp: approach_distance back along the grasp's axis
    arm, j = PlanarArm(), int(np.argmin(error))
    p_pre = prior.T_world_tcp[j, :3, 3] - prior.approach_distance * prior.T_world_tcp[j, :3, 2]
    tcp = np.array([arm.tcp_pose(x)[:3, 3] for x in result.segments[1].waypoints])
    if with_ik:  # ... the tree's node at the pre-grasp configuration
        assert np.linalg.norm(tcp[0] - p_pre) < 2e-3
    else:  # ... or passes by it (Jacobian steps from the node nearest it)
        assert np.linalg.norm(tcp - p_pre, axis=1).min() < PARAMS.grasp_distance


@pytest.mark.parametrize("with_ik", [False, True])
def test_the_last_approach_is_straight_along_the_grasp_axis(with_ik):
    prior = prior_of([toy_pose(phi, GOOD_STANDOFF) for phi in ANGLES])
    problem = with_prior(prior, with_ik=with_ik)
    result = plan_grasp_rrt(problem, time_limit=NO_CLOCK, seed=0, params=PARAMS)
    arm = PlanarArm()
    z = result.grasp.T_world_tcp[:3, 2]
    p_grasp = result.grasp.T_world_tcp[:3, 3]
    tail = [arm.tcp_pose(x)[:3, 3] for x in result.segments[1].waypoints[-5:]]
    for p in tail:  # the tcp on the line back from the grasp along its approach axis
        offset = p - p_grasp
        assert np.linalg.norm(offset - np.dot(offset, z) * z) < 2e-3
        assert np.dot(offset, z) <= 1e-3


def test_a_prior_that_never_closes_is_used_up_and_the_closest_point_steps_take_over():
    bad = prior_of([toy_pose(phi, 0.13) for phi in ANGLES])  # the jaws' line misses the disc
    result = plan_grasp_rrt(with_prior(bad), time_limit=NO_CLOCK, seed=0, params=PARAMS)
    assert result.status is PlanStatus.SOLVED
    p_grasp = result.grasp.T_world_tcp[:3, 3]
    assert np.linalg.norm(bad.T_world_tcp[:, :3, 3] - p_grasp, axis=1).min() > 0.02  # not a prior pose
    assert result.stats.grasp_hypotheses > len(bad)  # every prior grasp tried first (p_prior = 1)


def test_without_a_prior_the_planner_is_unchanged_by_p_prior():
    problem = make_problem()
    a = plan_grasp_rrt(problem, time_limit=NO_CLOCK, seed=3, params=PARAMS)
    b = plan_grasp_rrt(problem, time_limit=NO_CLOCK, seed=3,
                       params=GraspRRTParams(**{**PARAMS.__dict__, "p_prior": 0.0}))
    assert a.status is b.status is PlanStatus.SOLVED
    np.testing.assert_array_equal(a.path, b.path)


def test_same_seed_same_plan_with_a_prior():
    prior = prior_of([toy_pose(phi, GOOD_STANDOFF) for phi in ANGLES])
    params = GraspRRTParams(**{**PARAMS.__dict__, "p_prior": 0.5})
    a = plan_grasp_rrt(with_prior(prior), time_limit=NO_CLOCK, seed=5, params=params)
    b = plan_grasp_rrt(with_prior(prior), time_limit=NO_CLOCK, seed=5, params=params)
    assert a.status is PlanStatus.SOLVED
    np.testing.assert_array_equal(a.path, b.path)


def test_a_prior_grasp_whose_pregrasp_cannot_be_reached_counts_as_a_stopped_approach():
    # the pre-grasp inside an obstacle circle: the approach stops short of it
    center, radius = OBSTACLES[0]
    T = toy_pose(0.0, GOOD_STANDOFF)
    T[:3, 3] = center + 0.06 * T[:3, 2]  # pre-grasp (0.06 back along z) at the obstacle's centre
    params = GraspRRTParams(**{**PARAMS.__dict__, "max_iterations": 1, "p_grasp": 1.0})
    result = plan_grasp_rrt(with_prior(prior_of([T])), time_limit=NO_CLOCK, seed=0, params=params)
    assert result.status is not PlanStatus.SOLVED
    assert result.stats.grasp_hypotheses == 1 and result.stats.grasps_evaluated == 0
    stats = result.stats
    assert stats.approaches_blocked + stats.approaches_unreachable == 1 and stats.closings_failed == 0
    assert result.failure in ("no_collision_free_approach", "no_reachable_grasp")


def test_prior_shapes_and_distance_are_checked():
    T = np.repeat(np.eye(4)[None], 2, axis=0)
    with pytest.raises(ValueError, match="one m"):
        GraspPrior(T_world_tcp=T, u_preshape=np.zeros((3, 1)), score=np.ones(2), approach_distance=0.05)
    with pytest.raises(ValueError, match="approach_distance"):
        GraspPrior(T_world_tcp=T, u_preshape=np.zeros((2, 1)), score=np.ones(2), approach_distance=0.0)


@pytest.mark.parametrize("field,value", [("p_prior", 1.5), ("p_prior", -0.1), ("prior_temperature", 0.0)])
def test_prior_params_are_validated(field, value):
    with pytest.raises(ValueError, match=field):
        GraspRRTParams(**{field: value})


class DiscWithClearance:
    """The toy disc with the obstacles' clearance (what a scene target gives): Grasp-RRT then
    weighs prior grasps by the ray back along their approach."""

    def __init__(self, disc, obstacles):
        self.center, self.radius, self._disc, self._obstacles = disc.center, disc.radius, disc, obstacles

    def closest_point(self, p_world):
        return self._disc.closest_point(p_world)

    def clearance(self, points):
        points = np.asarray(points, float)
        return np.min([np.linalg.norm(points - c, axis=1) - r for c, r in self._obstacles], axis=0)


def test_a_prior_grasp_whose_way_back_is_blocked_is_drawn_after_one_along_a_free_side():
    import dataclasses

    center, _ = OBSTACLES[0]
    toward_obstacle = math.atan2(*(center - TARGET.center)[[1, 0]])  # its back ray runs into obstacle 0
    blocked, free = toy_pose(toward_obstacle, GOOD_STANDOFF), toy_pose(math.pi, GOOD_STANDOFF)
    prior = prior_of([blocked, free], scores=[1.0, 0.9])  # the blocked one scores better
    one_step = GraspRRTParams(**{**PARAMS.__dict__, "p_grasp": 1.0, "max_iterations": 1})  # one draw

    def blocked_first(target) -> int:
        """Of 6 seeds, how often the first draw was the blocked grasp (its way back out is blocked:
        no pre-grasp)."""
        problem = dataclasses.replace(make_problem(), target=target, grasp_prior=prior)
        problem = dataclasses.replace(problem, ik=toy_ik(problem))
        return sum(plan_grasp_rrt(problem, time_limit=NO_CLOCK, seed=seed, params=one_step).stats.approaches_unreachable
                   for seed in range(6))

    # draw odds 1 : exp(-0.1 / 0.05) = 0.88 : 0.12 by score alone; 0.02 : 0.14 with the free-side weight
    assert blocked_first(TARGET) >= 4
    assert blocked_first(DiscWithClearance(TARGET, OBSTACLES)) <= 2
