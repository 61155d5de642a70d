"""Time parameterisation: time-optimal transit (toppra), jerk-limited short segments (ruckig).

The result of either, and of joining them, is a :class:`Trajectory` sampled at a control rate.
"""

from graspplan.timing.blended_path import BlendedPath, polyline_distance
from graspplan.timing.compose import concatenate
from graspplan.timing.limits import LimitRatios, check_limits, limit_ratios
from graspplan.timing.ruckig_timing import jerk_limited, stop
from graspplan.timing.toppra_timing import time_optimal
from graspplan.timing.trajectory import Segment, Trajectory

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
