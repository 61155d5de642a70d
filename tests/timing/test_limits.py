import numpy as np
import pytest

from graspplan.errors import InputError
from graspplan.timing import Segment, Trajectory, check_limits, limit_ratios


def example():
    t = np.array([0.0, 0.5, 1.0])
    qd = np.array([[0.0, 0.0], [1.0, -3.0], [0.0, 0.0]])
    qdd = np.array([[2.0, 0.0], [0.0, -1.0], [-2.0, 0.0]])
    return Trajectory(t=t, q=np.zeros((3, 2)), qd=qd, qdd=qdd, segments=(Segment("m", 0, 2),))


def test_worked_example_ratios():
    ratios = limit_ratios(example(), [2.0, 2.0], [4.0, 0.5], [1.0, 8.0])
    assert ratios.velocity == pytest.approx(1.5)       # |-3| / 2
    assert ratios.acceleration == pytest.approx(2.0)   # |-1| / 0.5
    assert ratios.jerk == pytest.approx(4.0)           # |0 - 2| / 0.5 / 1
    assert check_limits(example(), [2.0, 2.0], [4.0, 0.5], [1.0, 8.0]) == pytest.approx(4.0)
    assert limit_ratios(example(), [2.0, 4.0], [4.0, 4.0]).jerk == 0.0


@pytest.mark.parametrize("field", ["velocity_limits", "acceleration_limits", "jerk_limits"])
def test_bad_limits_are_named(field):
    limits = {"velocity_limits": [1.0, 1.0], "acceleration_limits": [1.0, 1.0], "jerk_limits": [1.0, 1.0]}
    limits[field] = [1.0, -1.0]
    with pytest.raises(InputError, match=f"check_limits: {field}: entry 1 is -1.0"):
        check_limits(example(), **limits)
