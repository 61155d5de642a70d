"""Shared data for the timing tests: Panda-like limits and seeded random joint paths."""

import numpy as np

PANDA_VEL = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])  # rad/s
PANDA_ACC = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])  # rad/s^2
PANDA_JERK = 10.0 * PANDA_ACC  # rad/s^3
SLACK = 1e-6  # relative excess over a limit the tests accept


def random_path(rng: np.random.Generator, count: int, step: float = 0.3, dof: int = 7) -> np.ndarray:
    """A random walk of ``count`` joint configurations, shape (count, dof), rad."""
    return np.cumsum(rng.normal(scale=step, size=(count, dof)), axis=0)
