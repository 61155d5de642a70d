"""Numerical tolerances, in one place for code and tests alike."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerances:
    """Tolerances used across graspplan.

    Attributes:
        zero: absolute threshold below which a float is treated as zero.
        rank: relative threshold on singular values (times the largest) for numerical rank.
        closure: margin by which the origin must lie inside a wrench space to count as strictly
            inside (unit-free, wrench space is normalised by ``torque_scale``).
        unit_normal: how far a normal's norm may be from 1 before it is renormalised silently.
        surface_m: distance in metres within which a point counts as on a surface.
        rotation: largest entry of |R^T R - I| for a 3x3 block to count as a rotation matrix.
        joint_equal: joint-space distance (rad or m) below which two configurations are the same
            (duplicate waypoints, trajectory junctions, straight-line checks).
        limit_ratio: relative excess over a velocity, acceleration or jerk limit accepted as
            rounding when a timed trajectory is checked.
    """

    zero: float = 1e-12
    rank: float = 1e-9
    closure: float = 1e-9
    unit_normal: float = 1e-6
    surface_m: float = 1e-3
    rotation: float = 1e-6
    joint_equal: float = 1e-9
    limit_ratio: float = 1e-9


TOL = Tolerances()
