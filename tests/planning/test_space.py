import numpy as np
import pytest

from graspplan.planning.space import ConfigSpace


def wall(x) -> bool:
    """Free everywhere but a thin wall |x0| < 0.02 above x1 = -0.5."""
    return not (abs(x[0]) < 0.02 and x[1] > -0.5)


def make_space(resolution=0.01) -> ConfigSpace:
    return ConfigSpace(("a", "b"), [-1.0, -1.0], [1.0, 1.0], wall, resolution=resolution)


def test_state_round_trip_keeps_values():
    space = make_space()
    x = np.array([0.3, -0.7])
    np.testing.assert_array_equal(space.to_array(space.to_state(x)), x)
    assert space.space.getDimensionName(1) == "b"


def test_checks_are_counted_by_ompl_and_numpy_alike():
    space = make_space()
    before = space.checks
    assert space.is_valid(np.array([0.5, 0.5]))
    assert not space.is_valid(np.array([0.0, 0.5]))
    assert space.si.isValid(space.to_state([0.5, 0.0]))
    assert space.checks - before == 3


def test_out_of_bounds_is_invalid_without_calling_the_checker():
    space = make_space()
    before = space.checks
    assert not space.is_valid(np.array([1.5, 0.0]))
    assert space.checks == before


def test_motion_through_the_thin_wall_is_caught_by_numpy_and_ompl():
    space = make_space(resolution=0.01)
    a, b = np.array([-0.5, 0.0]), np.array([0.5, 0.0])
    assert space.is_valid(a) and space.is_valid(b)
    assert not space.motion_valid(a, b)
    assert not space.si.checkMotion(space.to_state(a), space.to_state(b))
    below = np.array([-0.5, -0.8]), np.array([0.5, -0.8])
    assert space.motion_valid(*below)
    assert space.si.checkMotion(space.to_state(below[0]), space.to_state(below[1]))


def test_a_coarse_resolution_misses_the_wall_so_resolution_is_used():
    coarse = make_space(resolution=0.5)
    assert coarse.motion_valid(np.array([-0.3, 0.0]), np.array([0.2, 0.0]))  # one step jumps over it
    assert not coarse.motion_valid(np.array([-0.3, 0.0]), np.array([0.2, 0.0]), resolution=0.01)


def test_interpolation_spacing_and_end_points():
    space = make_space(resolution=0.1)
    states = space.interpolate(np.array([0.0, 0.0]), np.array([0.35, 0.0]))
    assert len(states) == 4
    np.testing.assert_allclose(states[-1], [0.35, 0.0])
    assert np.max(np.linalg.norm(np.diff(np.vstack([[0.0, 0.0], states]), axis=0), axis=1)) <= 0.1


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"lower": [0.0, 1.0]}, "lower must be below upper for every coordinate; not for \\['b'\\]"),
        ({"upper": [1.0]}, "upper: expected shape \\(2,\\)"),
        ({"resolution": 0.0}, "resolution: expected a finite value > 0"),
    ],
)
def test_bad_construction_names_the_field(kwargs, message):
    args = {"names": ("a", "b"), "lower": [-1.0, -1.0], "upper": [1.0, 1.0], "is_valid": wall, "resolution": 0.01}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        ConfigSpace(**args)


def test_batched_motion_checks_agree_with_single_checks_in_numpy_and_ompl():
    def wall_batch(X):
        return ~((np.abs(X[:, 0]) < 0.02) & (X[:, 1] > -0.5))

    single = make_space()
    batched = ConfigSpace(("a", "b"), [-1.0, -1.0], [1.0, 1.0], wall, resolution=0.01, is_valid_batch=wall_batch)
    rng = np.random.default_rng(3)
    for _ in range(50):
        a, b = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
        expected = single.motion_valid(a, b)
        assert batched.motion_valid(a, b) == expected
        assert batched.si.checkMotion(batched.to_state(a), batched.to_state(b)) == expected
    before = batched.checks
    batched.motion_valid(np.array([-0.5, -0.9]), np.array([0.5, -0.9]))
    assert batched.checks - before == 100  # one per interpolated state
