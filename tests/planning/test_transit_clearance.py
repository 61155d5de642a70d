"""The transit keeps its clearance to the target when OMPL's simplification would shave it off."""

import numpy as np
import pytest

from graspplan.planning.grasp_rrt import GraspRRTParams, transit_path
from graspplan.planning.ompl_setup import seed_ompl
from graspplan.planning.space import ConfigSpace, interpolate

RADIUS = 0.3  # a disc "target" at the origin of a 2-D configuration space


def disc_distance(x: np.ndarray, cap: float = np.inf) -> float:
    return min(float(np.linalg.norm(x)) - RADIUS, cap)


def closest(path: np.ndarray, step: float) -> float:
    samples = np.vstack([path[:1]] + [interpolate(a, b, step) for a, b in zip(path[:-1], path[1:])])
    return min(disc_distance(x) for x in samples)


@pytest.fixture
def detour():
    """A space whose only obstacle is the disc and a valid path around it 0.2 m clear of it."""
    space = ConfigSpace(("x", "y"), [-2.0, -2.0], [2.0, 2.0], lambda x: disc_distance(x) > 0.0, resolution=0.01)
    angles = np.linspace(np.pi, 0.0, 9)
    path = np.column_stack([0.5 * np.cos(angles), 0.5 * np.sin(angles)])
    path = np.vstack([[-1.0, 0.0], path, [1.0, 0.0]])
    return space, path


def test_simplification_alone_hugs_the_disc(detour):
    # the premise: without a clearance the shortcut runs the path past the disc within 5 mm
    space, path = detour
    seed_ompl(3)
    simplified = transit_path(space, path, disc_distance, 0.0, 0.0025)
    assert closest(path, 0.0025) > 0.19
    assert closest(simplified, 0.0025) < 0.005


def test_the_tree_path_is_kept_when_the_simplified_one_comes_too_close(detour):
    space, path = detour
    seed_ompl(3)
    kept = transit_path(space, path, disc_distance, 0.05, 0.0025)
    np.testing.assert_array_equal(kept, path)
    assert closest(kept, 0.0025) >= 0.05


def test_a_clear_simplification_is_kept(detour):
    # a disc the simplified path passes far from: the shorter path stays (its length below the detour's)
    space, path = detour
    far = lambda x, cap: min(disc_distance(x) + 1.0, cap)  # noqa: E731 (the same geometry, 1 m further away)
    seed_ompl(3)
    kept = transit_path(space, path, far, 0.05, 0.0025)
    length = lambda p: float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))  # noqa: E731
    assert length(kept) < length(path) - 0.1


def test_the_default_clearance_is_5_mm():
    assert GraspRRTParams().transit_clearance == pytest.approx(0.005)
    with pytest.raises(ValueError):
        GraspRRTParams(transit_clearance=-0.001)
