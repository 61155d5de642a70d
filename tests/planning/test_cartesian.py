"""Cartesian tcp moves by damped pseudo-inverse steps, on the planar toy arm."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from graspplan.planning.cartesian import StepLimits, cartesian_path, cartesian_step, damped_pinv_step, rotation_between
from graspplan.planning.space import ConfigSpace

from .planar_toy import OBSTACLES, TCP_OFFSET, PlanarArm, make_problem

X = np.array([1.0, 0.5, 0.3, 0.7])  # the tcp at about (0.2, 1.15), clear of the toy's obstacles; jaws 0.7 open


def toy_space(problem=None) -> ConfigSpace:
    problem = problem or make_problem()
    arm = problem.model
    return ConfigSpace(arm.coordinate_names, arm.lower, arm.upper, problem.is_valid, resolution=0.01)


def test_rotation_between_turns_one_unit_vector_onto_the_other_by_the_smallest_angle():
    np.testing.assert_allclose(rotation_between(np.array([1.0, 0, 0]), np.array([0, 1.0, 0])), [0, 0, math.pi / 2])
    rng = np.random.default_rng(4)
    for _ in range(20):
        a, b = rng.normal(size=(2, 3))
        a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
        r = rotation_between(a, b)
        np.testing.assert_allclose(Rotation.from_rotvec(r).apply(a), b, atol=1e-12)
        assert np.linalg.norm(r) == pytest.approx(math.acos(a @ b))  # the smallest angle
        assert abs(r @ a) < 1e-12  # about an axis normal to both
    np.testing.assert_array_equal(rotation_between(np.array([0, 0, 1.0]), np.array([0, 0, 1.0])), np.zeros(3))
    np.testing.assert_array_equal(rotation_between(np.array([0, 0, 1.0]), np.array([0, 0, -1.0])), np.zeros(3))


def test_damped_pinv_step_is_the_damped_least_squares_solution():
    rng = np.random.default_rng(5)
    J, twist = rng.normal(size=(6, 7)), rng.normal(size=6)
    # undamped on a wide full-rank J: the minimum-norm exact solution
    np.testing.assert_allclose(damped_pinv_step(J, twist, 0.0), np.linalg.pinv(J) @ twist, atol=1e-10)
    # damped: the minimiser of |J dq - twist|^2 + d^2 |dq|^2, i.e. (J^T J + d^2 I)^-1 J^T twist
    d = 0.3
    np.testing.assert_allclose(damped_pinv_step(J, twist, d), np.linalg.solve(J.T @ J + d**2 * np.eye(7), J.T @ twist),
                               atol=1e-10)


def test_a_step_moves_the_tcp_toward_the_target_within_the_limits_and_keeps_the_hand():
    arm, limits = PlanarArm(), StepLimits(max_translation=0.01, max_rotation=math.radians(10.0))
    p0 = arm.tcp_pose(X)[:3, 3]
    for target in (p0 + [0.2, 0.0, 0.0], p0 + [0.0, -0.004, 0.0]):
        x_new = cartesian_step(arm, X, target, None, limits)
        assert x_new[3] == X[3]
        moved = arm.tcp_pose(x_new)[:3, 3] - p0
        wanted = target - p0
        expected = min(np.linalg.norm(wanted), limits.max_translation)
        assert np.linalg.norm(moved) == pytest.approx(expected, rel=0.05)  # linearised: a few % off
        assert moved @ wanted / (np.linalg.norm(moved) * np.linalg.norm(wanted)) > 0.99
    # turning the approach axis by 30 degrees: the step turns it by the 10 degree limit
    theta = float(np.sum(X[:3]))
    axis = np.array([math.cos(theta + math.radians(30)), math.sin(theta + math.radians(30)), 0.0])
    x_new = cartesian_step(arm, X, p0, axis, limits)
    assert float(np.sum(x_new[:3])) - theta == pytest.approx(math.radians(10.0), rel=0.05)


def test_a_path_reaches_the_goal_in_a_straight_line_of_valid_limited_steps():
    arm, space, limits = PlanarArm(), toy_space(), StepLimits()
    assert space.is_valid(X)
    p0 = arm.tcp_pose(X)[:3, 3]
    goal = p0 + np.array([-0.06, -0.03, 0.0])
    path = cartesian_path(arm, space, X, goal, None, limits, tolerance=1e-3)
    assert path is not None
    np.testing.assert_array_equal(path[0], X)
    p = np.array([arm.tcp_pose(x)[:3, 3] for x in path])
    assert np.linalg.norm(p[-1] - goal) <= 1e-3
    assert np.linalg.norm(p[-2] - goal) > 1e-3  # it stopped once within the tolerance
    steps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    assert np.all(steps <= 1.05 * limits.max_translation)
    direction = (goal - p0) / np.linalg.norm(goal - p0)
    off_line = np.linalg.norm((p - p0) - np.outer((p - p0) @ direction, direction), axis=1)
    assert off_line.max() < 2e-3
    assert all(space.motion_valid(a, b) for a, b in zip(path[:-1], path[1:]))


def test_a_path_into_an_obstacle_out_of_reach_or_too_long_is_none():
    arm, limits = PlanarArm(), StepLimits()
    p0 = arm.tcp_pose(X)[:3, 3]
    goal = p0 + np.array([-0.1, 0.0, 0.0])
    assert cartesian_path(arm, toy_space(), X, goal, None, limits) is not None
    # a post on the way of the palm (TCP_OFFSET behind the tcp, along its z axis) blocks it
    palm = p0 - TCP_OFFSET * arm.tcp_pose(X)[:3, 2]
    blocked = make_problem(obstacles=[*OBSTACLES, (palm + np.array([-0.05, 0.0, 0.0]), 0.01)])
    assert cartesian_path(arm, toy_space(blocked), X, goal, None, limits) is None
    # out of reach (the arm is 1.2 m long, plus the tcp offset): the distance stops shrinking
    assert cartesian_path(arm, toy_space(), X, np.array([2.0, 2.0, 0.0]), None, limits, max_steps=400) is None
    # a reachable goal with too few steps allowed
    assert cartesian_path(arm, toy_space(), X, goal, None, limits, max_steps=3) is None


@pytest.mark.parametrize("field, value", [("max_translation", 0.0), ("max_rotation", float("inf")), ("damping", -1.0)])
def test_step_limits_are_validated(field, value):
    with pytest.raises(ValueError, match=field):
        StepLimits(**{field: value})
