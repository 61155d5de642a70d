"""Parameters of grasp synthesis and of ranking, validated (also as YAML sections).

Both are frozen strict models: unknown keys, wrong types and values outside their ranges are
errors naming the key, and a parameter set serialises to canonical JSON for the cache key.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from graspplan.geometry.surface import EDGE_CONTACT_ANGLE_DEG
from graspplan.ranges import MAX_CONE_EDGES, MAX_FRICTION, MAX_TORSIONAL_FRICTION_M
from graspplan.schema import StrictModel

MAX_SEED = 2**32 - 1
# Every hypothesis is a hand pose closed on the object (tens of milliseconds each): a million is
# hours of building already, and the set's arrays grow with it.
MAX_HYPOTHESES = 1_000_000
MAX_RAYS = 100_000
# The bounding-box grid has (size / step)^2 rays per side: 2 mm on a 30 cm object is 135,000 rays.
MIN_BOX_STEP_M = 2e-3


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
        edge_contact_angle: [deg] faces meeting at more than this angle form an edge or a vertex; a
            grasp is rejected if a contact there pushes (from the finger to the object, see
            :class:`graspplan.robot.hand.HandContact`) more than this angle from every face meeting
            there (it holds only while the object does not turn). None: no contact is rejected.
        require_force_closure: keep only grasps in force closure.
        chunk_size: hypotheses per task sent to a worker (results never depend on it).
    """

    seed: int = Field(default=0, ge=0, le=MAX_SEED)
    n_normal: int = Field(default=64, ge=0, le=MAX_RAYS)
    box_step: float | None = Field(default=0.02, ge=MIN_BOX_STEP_M, le=1.0)
    n_rolls: int = Field(default=4, ge=1, le=64)
    standoffs: list[Annotated[float, Field(ge=0.0, le=0.1)]] = Field(default_factory=lambda: [0.0, 0.01],
                                                                    min_length=1, max_length=16)
    preshapes: list[str] | None = Field(default=None, max_length=64)
    max_hypotheses: int | None = Field(default=None, ge=1, le=MAX_HYPOTHESES)
    contact_model: Literal["auto", "point_friction", "soft_finger"] = "auto"
    friction: float | None = Field(default=None, ge=0, le=MAX_FRICTION)
    torsional_friction: float | None = Field(default=None, ge=0, le=MAX_TORSIONAL_FRICTION_M)
    cone_edges: int = Field(default=8, ge=3, le=MAX_CONE_EDGES)
    approach_tol: float = Field(default=5e-4, ge=1e-6, le=0.01)
    closing_steps: int = Field(default=25, ge=1, le=1000)
    centring_steps: int = Field(default=3, ge=0, le=100)
    relax: float = Field(default=0.02, gt=0, lt=1)
    edge_contact_angle: float | None = Field(default=EDGE_CONTACT_ANGLE_DEG, gt=0, le=90)
    require_force_closure: bool = True
    chunk_size: int = Field(default=32, ge=1, le=10_000, exclude=True)

    @model_validator(mode="after")
    def _some_rays(self):
        if self.n_normal == 0 and self.box_step is None:
            raise ValueError("no approach rays: set n_normal > 0 or a box_step")
        return self

    def cache_dict(self) -> dict:
        """The parameters that change the result (chunk_size does not), JSON-ready."""
        return self.model_dump(mode="json")


class RankingWeights(StrictModel):
    """Weights of the three ranking scores (each in [0, 1]); the combined score is their weighted mean."""

    quality: float = Field(default=1.0, ge=0, le=1000)
    clearance: float = Field(default=1.0, ge=0, le=1000)
    reachability: float = Field(default=1.0, ge=0, le=1000)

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
    seed: int = Field(default=0, ge=0, le=MAX_SEED)
    clearance_scale: float = Field(default=0.05, ge=1e-4, le=1.0)
    approach_distance: float = Field(default=0.10, ge=0, le=0.5)
    approach_samples: int = Field(default=3, ge=1, le=100)
    surface_points: int = Field(default=256, ge=1, le=100_000)
    surface_cone_deg: float = Field(default=60.0, gt=0, le=180)
    reachability: Literal["ik", "reach"] = "ik"
    ik_restarts: int = Field(default=2, ge=0, le=100)
    reach_margin: float = Field(default=0.02, ge=0, le=1.0)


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
    workers: int = Field(default=2, ge=1, le=64)
