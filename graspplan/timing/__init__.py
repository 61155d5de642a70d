"""Time parameterisation: time-optimal transit (toppra), jerk-limited short segments (ruckig).

The result of either, and of joining them, is a :class:`Trajectory` sampled at a control rate.
A grasp plan is typically ``concatenate([time_optimal(transit_waypoints, ...), jerk_limited(pregrasp,
grasp, ...), jerk_limited(open_hand, closed_hand, ...), jerk_limited(grasp, lifted, ...)],
["transit", "approach", "close", "lift"])``.
"""

import importlib

from graspplan.timing.compose import concatenate
from graspplan.timing.limits import LimitRatios, check_limits, limit_ratios
from graspplan.timing.polyline import polyline_distance
from graspplan.timing.ruckig_timing import jerk_limited, stop
from graspplan.timing.trajectory import Segment, Trajectory

# toppra imports matplotlib.pyplot when it is imported (seconds on a busy machine), so the names
# that need it load on first use: reading or replaying a Trajectory does not pay for it.
_TOPPRA_NAMES = {"BlendedPath": "graspplan.timing.blended_path", "time_optimal": "graspplan.timing.toppra_timing"}


def __getattr__(name: str):
    if name in _TOPPRA_NAMES:
        return getattr(importlib.import_module(_TOPPRA_NAMES[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "BlendedPath",
    "LimitRatios",
    "Segment",
    "Trajectory",
    "check_limits",
    "concatenate",
    "jerk_limited",
    "limit_ratios",
    "polyline_distance",
    "stop",
    "time_optimal",
]
