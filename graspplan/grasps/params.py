"""Parameters of grasp synthesis and of ranking, validated (also as YAML sections).

Both are frozen strict models: unknown keys and wrong types are errors naming the key, and a
parameter set serialises to canonical JSON for the cache key.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from graspplan.schema import StrictModel


class SynthesisParams(StrictModel):
    """How to generate and evaluate grasp hypotheses.

    Attributes:
        seed: seeds the one Generator all sampling draws from.
        n_normal: approach rays from area-weighted surface samples.
        box_step: grid spacing [m] of the bounding-box rays; None for no box rays.
        n_rolls: roll angles about each approach direction (evenly spaced over a turn).
        standoffs: back-offs [m] after the first touch, before closing.
        preshapes: pre-shape names to try; None for every pre-shape of the hand except "open".
        max_hypotheses: evaluate at most this many (a seeded subsample), None for all.
        contact_model: "auto" (soft finger for two-finger hands, whose pads resist torsion, point
            contact with friction otherwise), "point_friction" or "soft_finger".
        friction: Coulomb coefficient; None takes the object's (the target's in a scene) or 0.5.
        torsional_friction: soft-finger torsional coefficient [m]; None takes the object's or 0.005.
        cone_edges: friction cone discretisation for the quality measures.
        approach_tol: the approach stops this close to the object [m].
        closing_steps: coarse steps over a finger's range when closing (bisection refines the
            contact); an object part thinner than one step can be missed.
        centring_steps: palm shifts that centre a coupled (parallel-jaw) hand on the object.
        relax: finger opening, as a fraction of each actuated coordinate's range, that must clear
            the object after closing; a hand that still touches then is penetrating, not touching.
        require_force_closure: keep only grasps in force closure.
        chunk_size: hypotheses per task sent to a worker (results never depend on it).
    """

    seed: int = 0
    n_normal: int = Field(default=64, ge=0)
    box_step: float | None = Field(default=0.02, gt=0)
    n_rolls: int = Field(default=4, ge=1)
    standoffs: list[float] = Field(default_factory=lambda: [0.0, 0.01], min_length=1)
    preshapes: list[str] | None = None
    max_hypotheses: int | None = Field(default=None, ge=1)
    contact_model: Literal["auto", "point_friction", "soft_finger"] = "auto"
    friction: float | None = Field(default=None, ge=0)
    torsional_friction: float | None = Field(default=None, ge=0)
    cone_edges: int = Field(default=8, ge=3)
    approach_tol: float = Field(default=5e-4, gt=0)
    closing_steps: int = Field(default=25, ge=1)
    centring_steps: int = Field(default=3, ge=0)
    relax: float = Field(default=0.02, gt=0, lt=1)
    require_force_closure: bool = True
    chunk_size: int = Field(default=32, ge=1, exclude=True)

    @model_validator(mode="after")
    def _some_rays(self):
        if self.n_normal == 0 and self.box_step is None:
            raise ValueError("no approach rays: set n_normal > 0 or a box_step")
        if any(s < 0 for s in self.standoffs):
            raise ValueError("standoffs must be >= 0 m")
        return self

    def cache_dict(self) -> dict:
        """The parameters that change the result (chunk_size does not), JSON-ready."""
        return self.model_dump(mode="json")


class RankingWeights(StrictModel):
    """Weights of the three ranking scores (each in [0, 1]); the combined score is their weighted mean."""

    quality: float = Field(default=1.0, ge=0)
    clearance: float = Field(default=1.0, ge=0)
    reachability: float = Field(default=1.0, ge=0)

    @model_validator(mode="after")
    def _not_all_zero(self):
        if self.quality + self.clearance + self.reachability <= 0:
            raise ValueError("at least one ranking weight must be > 0")
        return self


class RankingParams(StrictModel):
    """How to rank a grasp set in a scene.

    Attributes:
        weights: score weights.
        seed: seeds the IK restarts.
        clearance_scale: clearance [m] at which the clearance score saturates at 1.
        approach_distance: how far back along the approach [m] the pre-grasp pose lies (the
            straight-line approach is checked from there to the grasp).
        approach_samples: hand poses checked along the approach, pre-grasp included.
        surface_points: object surface samples for the object-to-obstacle clearance.
        surface_cone_deg: the surface points counted for a grasp are those whose outward normal is
            within this angle of the direction the hand comes from.
        reachability: "ik" (collision-free IK and manipulability for every grasp) or "reach" (the
            shoulder-distance pre-check only, no IK: a cheap ordering to test grasps in).
        ik_restarts: random restarts per IK after the seeded attempts.
        reach_margin: slack [m] on the sampled reach radius of the shoulder-distance pre-check.
    """

    weights: RankingWeights = Field(default_factory=RankingWeights)
    seed: int = 0
    clearance_scale: float = Field(default=0.05, gt=0)
    approach_distance: float = Field(default=0.10, ge=0)
    approach_samples: int = Field(default=3, ge=1)
    surface_points: int = Field(default=256, ge=1)
    surface_cone_deg: float = Field(default=60.0, gt=0, le=180)
    reachability: Literal["ik", "reach"] = "ik"
    ik_restarts: int = Field(default=2, ge=0)
    reach_margin: float = Field(default=0.02, ge=0)


class GraspsConfig(StrictModel):
    """A ``graspplan grasps`` config file (configs/grasps/*.yaml).

    Attributes:
        scene: the scene file, relative to the config file.
        robot: a registered robot overriding the scene's (None: the scene's).
        synthesis: grasp-set parameters.
        ranking: ranking parameters (weights: quality, clearance, reachability).
        workers: processes for building the set (at most 2 are used).
    """

    scene: str
    robot: str | None = None
    synthesis: SynthesisParams = Field(default_factory=SynthesisParams)
    ranking: RankingParams = Field(default_factory=RankingParams)
    workers: int = Field(default=2, ge=1)
