"""Boundary checks for the timing functions: arrays, limits and rates become float64 or InputError.

Each ``check_*`` names the offending argument (``field``) and the public function it was passed to
(``source``), so a bad call reads e.g. ``time_optimal: velocity_limits: entry 3 is -1.0, expected > 0``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from graspplan.errors import InputError


def check_joint_path(value: ArrayLike, name: str, source: str) -> np.ndarray:
    """Return ``value`` as a finite float64 array of shape (N, n) with N >= 1 and n >= 1."""
    array = as_float_array(value, name, source)
    if array.ndim != 2 or array.shape[0] < 1 or array.shape[1] < 1:
        raise InputError(
            f"expected shape (N, n) with N >= 1 points of n >= 1 joints, got shape {array.shape}",
            source=source,
            field=name,
        )
    _check_finite(array, name, source)
    return array


def check_configuration(value: ArrayLike, name: str, source: str) -> np.ndarray:
    """Return ``value`` as a finite float64 array of shape (n,) with n >= 1."""
    array = as_float_array(value, name, source)
    if array.ndim != 1 or array.size < 1:
        raise InputError(f"expected shape (n,) with n >= 1 joints, got shape {array.shape}", source=source,
                         field=name)
    _check_finite(array, name, source)
    return array


def check_joint_vector(value: ArrayLike, n: int, name: str, source: str) -> np.ndarray:
    """Return ``value`` as a finite float64 array of shape (n,)."""
    array = as_float_array(value, name, source)
    if array.shape != (n,):
        raise InputError(f"expected shape ({n},), got shape {array.shape}", source=source, field=name)
    _check_finite(array, name, source)
    return array


def check_limit_vector(value: ArrayLike, n: int, name: str, source: str) -> np.ndarray:
    """Return a per-joint limit as a float64 array of shape (n,), every entry finite and > 0."""
    array = check_joint_vector(value, n, name, source)
    bad = np.flatnonzero(array <= 0.0)
    if bad.size:
        raise InputError(
            f"entry {bad[0]} is {float(array[bad[0]])!r}, expected every limit > 0", source=source, field=name
        )
    return array


def check_positive(value: float, name: str, source: str) -> float:
    """Return ``value`` as a float that is finite and > 0 (rates, tolerances)."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"expected a number > 0, got {value!r}", source=source, field=name) from None
    if not math.isfinite(number) or number <= 0.0:
        raise InputError(f"expected a finite number > 0, got {value!r}", source=source, field=name)
    return number


def as_float_array(value: ArrayLike, name: str, source: str) -> np.ndarray:
    """Return ``value`` as a new float64 array of any shape; InputError if it is not numeric."""
    try:
        return np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"expected an array of numbers, got {value!r}", source=source, field=name) from None


def _check_finite(array: np.ndarray, name: str, source: str) -> None:
    bad = np.argwhere(~np.isfinite(array))
    if bad.size:
        index = tuple(int(i) for i in bad[0])
        where = index[0] if len(index) == 1 else index
        raise InputError(f"entry {where} is {float(array[index])!r}, expected finite values", source=source, field=name)
