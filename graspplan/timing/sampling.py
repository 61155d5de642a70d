"""The control-rate time grid that trajectories are sampled on."""

from __future__ import annotations

import math

import numpy as np

from graspplan.errors import InputError

MAX_SAMPLES = 100_000
"""Most samples of one timed motion: 1000 s at 100 Hz, 100 s at 1 kHz. Samples are duration x
rate, so very slow limits or a very high control rate would otherwise ask for arrays (and plan
files) of any size."""


def periods_to_cover(duration: float, period: float) -> int:
    """Smallest number (>= 1) of control periods of ``period`` s lasting at least ``duration`` s."""
    return max(1, math.ceil(duration / period))


def time_grid(periods: int, period: float) -> np.ndarray:
    """Sample times 0, period, ..., periods * period in s, shape (periods + 1,).

    Raises:
        InputError: (field ``control_rate_hz``) more than :data:`MAX_SAMPLES` samples.
    """
    if not periods + 1 <= MAX_SAMPLES:
        raise InputError(f"a motion of {periods * period:.4g} s at {1.0 / period:.4g} Hz would take {periods + 1:.4g} "
                         f"samples, more than {MAX_SAMPLES} (are the velocity or acceleration limits very low, or the "
                         "control rate very high?)", source="timing", field="control_rate_hz")
    return np.arange(periods + 1) * period
