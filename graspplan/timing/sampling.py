"""The control-rate time grid that trajectories are sampled on."""

from __future__ import annotations

import math

import numpy as np


def periods_to_cover(duration: float, period: float) -> int:
    """Smallest number (>= 1) of control periods of ``period`` s lasting at least ``duration`` s."""
    return max(1, math.ceil(duration / period))


def time_grid(periods: int, period: float) -> np.ndarray:
    """Sample times 0, period, ..., periods * period in s, shape (periods + 1,)."""
    return np.arange(periods + 1) * period
