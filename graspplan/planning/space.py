"""The planning configuration space: arm joints plus the hand's actuated coordinates, in OMPL.

A planning configuration ``x`` is a float vector of shape (n,) with n = n_arm + n_hand_actuated
(rad for revolute joints, m for prismatic ones). :class:`ConfigSpace` wraps an OMPL
``RealVectorStateSpace`` with those bounds, a state validity checker that counts its calls, and
motion checking at a fixed joint-space resolution; it converts between numpy arrays and OMPL states
and offers the same checks on numpy arrays (used by GraspRRT and for the dense re-check of paths).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from ompl import base as ob

ValidityFn = Callable[[np.ndarray], bool]
"""is_valid(x) -> bool for a planning configuration x of shape (n,): True if collision-free."""

BatchValidityFn = Callable[[np.ndarray], np.ndarray]
"""is_valid_batch(X) -> bool array (m,) for configurations X of shape (m, n)."""


def check_configuration(x, n: int, what: str = "configuration") -> np.ndarray:
    """Return ``x`` as a finite float64 array of shape (n,), or raise ValueError naming ``what``."""
    out = np.asarray(x, dtype=float)
    if out.shape != (n,):
        raise ValueError(f"{what}: expected shape ({n},), got {out.shape}")
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{what}: contains non-finite values")
    return out


def interpolate(x0: np.ndarray, x1: np.ndarray, step: float) -> np.ndarray:
    """States from x0 (excluded) to x1 (included) at most ``step`` apart, shape (k, n)."""
    k = max(1, math.ceil(float(np.linalg.norm(x1 - x0)) / step))
    t = np.arange(1, k + 1)[:, None] / k
    return x0 + t * (x1 - x0)


class _CountingChecker:
    """The callable OMPL calls; holds no reference to OMPL objects, so no cycle through C++."""

    __slots__ = ("is_valid", "is_valid_batch", "dim", "count", "lower", "upper")

    def __init__(self, is_valid: ValidityFn, is_valid_batch: BatchValidityFn | None, dim: int,
                 lower: np.ndarray, upper: np.ndarray):
        self.is_valid = is_valid
        self.is_valid_batch = is_valid_batch
        self.dim = dim
        self.count = 0
        self.lower, self.upper = lower, upper

    def check(self, x: np.ndarray) -> bool:
        self.count += 1
        return bool(self.is_valid(x))

    def check_all(self, X: np.ndarray) -> bool:
        """Whether every configuration of X (m, n) is within bounds and valid (batched if possible)."""
        if not (np.all(X >= self.lower) and np.all(X <= self.upper)):
            return False
        if self.is_valid_batch is None:
            return all(self.check(x) for x in X)
        self.count += len(X)
        return bool(np.all(self.is_valid_batch(X)))

    def __call__(self, state: ob.State) -> bool:
        return self.check(np.array(state[0 : self.dim]))


class _BatchMotionValidator(ob.MotionValidator):
    """Checks a motion's intermediate states in one batch (like OMPL's discrete validator, which
    checks them one by one); holds the checker, not the space, so no cycle through C++."""

    def __init__(self, si: ob.SpaceInformation, checker: _CountingChecker, resolution: float):
        super().__init__(si)
        self._checker, self._resolution = checker, resolution

    def checkMotion(self, s1: ob.State, s2: ob.State) -> bool:  # noqa: N802 (OMPL's name)
        dim = self._checker.dim
        x0, x1 = np.array(s1[0:dim]), np.array(s2[0:dim])
        return self._checker.check_all(interpolate(x0, x1, self._resolution))


class ConfigSpace:
    """OMPL state space and validity checking over planning configurations.

    Args:
        names: one name per coordinate, shape (n,).
        lower, upper: coordinate bounds, shape (n,), lower < upper.
        is_valid: collision test of one configuration (bounds are checked here, not by it).
        resolution: largest joint-space step (Euclidean norm over all coordinates, rad) between two
            validity checks along a motion, > 0.
        is_valid_batch: the same test for many configurations at once (faster per configuration);
            if given, motions are checked with it, by OMPL and by :meth:`motion_valid` alike.
    """

    def __init__(self, names: Sequence[str], lower, upper, is_valid: ValidityFn, *, resolution: float,
                 is_valid_batch: BatchValidityFn | None = None):
        self.names = tuple(names)
        n = len(self.names)
        if n == 0:
            raise ValueError("names: a configuration space needs at least one coordinate")
        self.lower = check_configuration(lower, n, "lower").copy()
        self.upper = check_configuration(upper, n, "upper").copy()
        if not np.all(self.lower < self.upper):
            bad = [self.names[i] for i in np.flatnonzero(self.lower >= self.upper)]
            raise ValueError(f"bounds: lower must be below upper for every coordinate; not for {bad}")
        if not (resolution > 0 and math.isfinite(resolution)):
            raise ValueError(f"resolution: expected a finite value > 0 (rad), got {resolution}")
        self.resolution = float(resolution)
        self.lower.setflags(write=False)
        self.upper.setflags(write=False)

        self.space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        for i in range(n):
            bounds.setLow(i, float(self.lower[i]))
            bounds.setHigh(i, float(self.upper[i]))
            self.space.setDimensionName(i, self.names[i])
        self.space.setBounds(bounds)
        self.si = ob.SpaceInformation(self.space)
        self._checker = _CountingChecker(is_valid, is_valid_batch, n, self.lower, self.upper)
        self.si.setStateValidityChecker(self._checker)
        # OMPL's resolution is a fraction of the space's maximum extent.
        self.si.setStateValidityCheckingResolution(min(1.0, self.resolution / self.space.getMaximumExtent()))
        if is_valid_batch is not None:
            self.si.setMotionValidator(_BatchMotionValidator(self.si, self._checker, self.resolution))
        self.si.setup()

    @property
    def dim(self) -> int:
        return len(self.names)

    @property
    def checks(self) -> int:
        """Validity checks made so far (by OMPL and by the numpy methods alike)."""
        return self._checker.count

    def to_state(self, x, state: ob.State | None = None) -> ob.State:
        """Copy configuration ``x`` (n,) into ``state`` (allocated from the space if None)."""
        if state is None:
            state = self.si.allocState()
        state[0 : self.dim] = np.asarray(x, dtype=float).tolist()
        return state

    def to_array(self, state: ob.State) -> np.ndarray:
        """The configuration held by an OMPL state, shape (n,)."""
        return np.array(state[0 : self.dim], dtype=float)

    def path_array(self, path) -> np.ndarray:
        """The states of an OMPL ``PathGeometric`` as an array of shape (m, n)."""
        return np.array([self.to_array(s) for s in path.getStates()]).reshape(-1, self.dim)

    def within_bounds(self, x: np.ndarray) -> bool:
        return bool(np.all(x >= self.lower) and np.all(x <= self.upper))

    def is_valid(self, x: np.ndarray) -> bool:
        """Within bounds and collision-free (one counted check)."""
        return self.within_bounds(x) and self._checker.check(x)

    def interpolate(self, x0: np.ndarray, x1: np.ndarray, resolution: float | None = None) -> np.ndarray:
        """States from x0 (excluded) to x1 (included) at most ``resolution`` apart, shape (k, n)."""
        return interpolate(x0, x1, self.resolution if resolution is None else resolution)

    def motion_valid(self, x0: np.ndarray, x1: np.ndarray, resolution: float | None = None) -> bool:
        """Whether the straight joint-space motion x0 -> x1 is valid; x0 itself is not re-checked."""
        return self._checker.check_all(self.interpolate(x0, x1, resolution))

    def path_valid(self, waypoints: np.ndarray, resolution: float | None = None) -> bool:
        """Whether every waypoint (m, n) and every straight motion between them is valid."""
        waypoints = np.asarray(waypoints, dtype=float)
        if not self.is_valid(waypoints[0]):
            return False
        return all(self.motion_valid(a, b, resolution) for a, b in zip(waypoints[:-1], waypoints[1:]))
