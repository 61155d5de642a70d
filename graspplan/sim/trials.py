"""Perturbed trials of the verdict (rule 12 of :mod:`graspplan.sim.validate`): the same plan run
again on an object placed, weighed and surfaced slightly differently, as a real one would be.

A perturbation shifts the object horizontally, turns it about the vertical through its centre of
mass (so it still rests on its support as placed: a tilt or a vertical shift would sink it into
the support or drop it), scales its friction (lateral and torsional) and its mass. Every draw
comes from a generator seeded by the caller; a draw that would sink the object into an obstacle
(deeper than scenes allow at their start) is drawn again.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from graspplan.errors import InputError
from graspplan.scene.geometry import penetration_depth
from graspplan.scene.scene import START_PENETRATION_TOL_M

MAX_DRAWS = 50
"""Draws per trial before giving up on finding a placement clear of the obstacles."""


@dataclass(frozen=True)
class PerturbationRanges:
    """How far a trial may differ from the scene.

    Attributes:
        max_shift_m: each horizontal coordinate of the object shifted uniformly in +-this [m].
        max_turn_deg: the object turned uniformly in +-this about the vertical [deg].
        friction_scale: (low, high) uniform factor on the object's friction.
        mass_scale: (low, high) uniform factor on the object's mass.
    """

    max_shift_m: float = 0.005
    max_turn_deg: float = 5.0
    friction_scale: tuple[float, float] = (0.7, 1.0)
    mass_scale: tuple[float, float] = (1.0, 1.5)

    def __post_init__(self):
        source = "PerturbationRanges"
        for name in ("max_shift_m", "max_turn_deg"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise InputError(f"expected a finite number >= 0, got {value!r}", source=source, field=name)
        for name in ("friction_scale", "mass_scale"):
            low, high = getattr(self, name)
            if not (math.isfinite(low) and math.isfinite(high) and 0.0 < low <= high):
                raise InputError(f"expected 0 < low <= high, got {(low, high)!r}", source=source, field=name)


@dataclass(frozen=True)
class Perturbation:
    """One draw: shift_m (dx, dy) [m], turn_deg [deg], friction_scale, mass_scale."""

    shift_m: tuple[float, float]
    turn_deg: float
    friction_scale: float
    mass_scale: float


def perturbed_target(target, perturbation: Perturbation):
    """A copy of the scene object ``target`` moved, turned and rescaled by ``perturbation``."""
    T_world_obj = np.asarray(target.T_world_obj, dtype=float)
    p_world_com = T_world_obj[:3, :3] @ np.asarray(target.center_of_mass, dtype=float) + T_world_obj[:3, 3]
    turn = math.radians(perturbation.turn_deg)
    R = np.array([[math.cos(turn), -math.sin(turn), 0.0], [math.sin(turn), math.cos(turn), 0.0], [0.0, 0.0, 1.0]])
    T_turn = np.eye(4)
    T_turn[:3, :3] = R
    T_turn[:3, 3] = p_world_com - R @ p_world_com + [*perturbation.shift_m, 0.0]
    return dataclasses.replace(target, T_world_obj=T_turn @ T_world_obj,
                               friction=target.friction * perturbation.friction_scale,
                               torsional_friction=target.torsional_friction * perturbation.friction_scale,
                               mass=target.mass * perturbation.mass_scale)


def draw_trials(scene, n: int, rng: np.random.Generator, ranges: PerturbationRanges) -> list[tuple[Perturbation, object]]:
    """n (perturbation, perturbed target) pairs whose targets are clear of the scene's obstacles.

    Raises:
        InputError: no clear placement within :data:`MAX_DRAWS` draws for some trial.
    """
    out = []
    for _ in range(n):
        for _ in range(MAX_DRAWS):
            perturbation = Perturbation(
                shift_m=tuple(float(v) for v in rng.uniform(-ranges.max_shift_m, ranges.max_shift_m, 2)),
                turn_deg=float(rng.uniform(-ranges.max_turn_deg, ranges.max_turn_deg)),
                friction_scale=float(rng.uniform(*ranges.friction_scale)),
                mass_scale=float(rng.uniform(*ranges.mass_scale)),
            )
            target = perturbed_target(scene.target, perturbation)
            if all(penetration_depth(target, obstacle) <= START_PENETRATION_TOL_M for obstacle in scene.obstacles):
                out.append((perturbation, target))
                break
        else:
            raise InputError(f"no perturbed placement of '{scene.target.name}' clear of the obstacles in "
                             f"{MAX_DRAWS} draws", field="trials")
    return out
