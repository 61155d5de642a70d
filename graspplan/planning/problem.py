"""What the planners need to know about the robot, the object and grasping, as small Protocols.

The planners work in planning coordinates ``x`` = (arm joints, hand actuated coordinates), shape
(n,) with n = n_arm + n_hand. Anything that provides these methods can be planned for: the real
robot and scene (through an adapter over :mod:`graspplan.robot`, :mod:`graspplan.scene` and
:mod:`graspplan.grasp`) or the planar toy arm of the tests.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from graspplan.planning.space import BatchValidityFn, ValidityFn


class PlanningModel(Protocol):
    """Kinematics of the arm and hand in planning coordinates.

    Attributes:
        coordinate_names: names of the n planning coordinates (arm joints first).
        lower, upper: bounds of the planning coordinates, shape (n,).
        n_arm: number of arm joints (the first n_arm coordinates).
        joint_names: names of the full robot joint vector q that plans are reported in.
    """

    coordinate_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    n_arm: int
    joint_names: tuple[str, ...]

    def full_q(self, x: np.ndarray) -> np.ndarray:
        """Full robot joint vector for planning configuration x (couplings expanded)."""
        ...

    def tcp_pose(self, x: np.ndarray) -> np.ndarray:
        """T_world_tcp, shape (4, 4): the grasp centre point; its z axis is the approach direction."""
        ...

    def tcp_jacobian(self, x: np.ndarray) -> np.ndarray:
        """Geometric Jacobian [v; w] of the tcp in the world frame w.r.t. the arm joints, (6, n_arm)."""
        ...


class GraspTarget(Protocol):
    """The object to grasp, as seen by the approach motion."""

    center: np.ndarray
    """A point inside the object (its centre of mass), world frame, shape (3,), m."""

    def closest_point(self, p_world: np.ndarray) -> np.ndarray:
        """The point of the object's surface closest to p_world (3,), world frame, shape (3,)."""
        ...


@dataclass(frozen=True)
class GraspOutcome:
    """What closing the hand at a configuration gave.

    Attributes:
        x_closed: planning configuration with the fingers closed on the object, shape (n,).
        n_contacts: finger-object contacts.
        force_closure: whether the contacts are in force closure.
        epsilon: Ferrari-Canny epsilon (unit-free, >= 0; 0 without force closure).
        score: combined score ranking grasps (higher is better).
        scores: the named parts of the score.
        adjustment: configurations (k, n) the arm moved through after the given x to centre the
            hand before closing (a parallel-jaw gripper); the fingers closed from the last one.
            None or empty (0, n) when the hand closed where it was.
        close_path: the closing motion (m, n), m >= 2: from the configuration the fingers closed
            from to ``x_closed``, straight between rows (the plan's "close" segment); None: the
            straight line between the two.
        forces: what holding the object takes of the hand (a
            :class:`graspplan.grasps.finger_forces.FingerForces`), None when not computed.
    """

    x_closed: np.ndarray
    n_contacts: int
    force_closure: bool
    epsilon: float
    score: float
    scores: dict[str, float] = field(default_factory=dict)
    adjustment: np.ndarray | None = None
    close_path: np.ndarray | None = None
    forces: Any = None


class GraspEvaluator(Protocol):
    """Closes the hand and scores the grasp (hand.close_until_contact + grasp analysis)."""

    required_contacts: int
    """Contacts a grasp needs: 3 for the three-finger hand, 2 per jaw pair for the gripper."""

    def close_and_score(self, x: np.ndarray) -> GraspOutcome:
        """Close the fingers from the pre-shape in x and score the resulting contacts."""
        ...


@dataclass(frozen=True)
class GraspPrior:
    """Grasps known to hold the isolated object (a precomputed grasp set), placed in the scene: the
    hypotheses Grasp-RRT approaches besides the closest point or the centre of the object.

    Attributes:
        T_world_tcp: (m, 4, 4) tcp poses of the grasps; z is the approach direction.
        u_preshape: (m, n_hand) the hand coordinates each grasp closes from (its pre-shape).
        score: (m,) how good each grasp is in the scene (higher is better, unit-free).
        approach_distance: how far back along the approach the pre-grasp lies, m (> 0); the hand
            is free along that line in the pre-shape.
    """

    T_world_tcp: np.ndarray
    u_preshape: np.ndarray
    score: np.ndarray
    approach_distance: float

    def __post_init__(self) -> None:
        m = len(self.score)
        if np.shape(self.T_world_tcp) != (m, 4, 4) or len(self.u_preshape) != m:
            raise ValueError(f"expected T_world_tcp (m, 4, 4), u_preshape (m, n_hand) and score (m,) with one m, got "
                             f"{np.shape(self.T_world_tcp)}, {np.shape(self.u_preshape)}, {np.shape(self.score)}")
        if not self.approach_distance > 0:
            raise ValueError(f"approach_distance: expected a value > 0 m, got {self.approach_distance}")

    def __len__(self) -> int:
        return len(self.score)


@dataclass(frozen=True)
class GraspProblem:
    """One grasp-planning query.

    Attributes:
        model: arm and hand kinematics.
        is_valid: collision test of a planning configuration with the object as an obstacle.
        target: the object to grasp.
        evaluator: closes the hand and scores the grasp.
        x_start: start configuration, shape (n,); its hand coordinates are the pre-shape the arm
            moves with until the hand closes.
        is_valid_batch: ``is_valid`` for many configurations at once, (m, n) -> bool (m,), or None.
        touches_target: True if a configuration collides with nothing but the target, and only
            with the hand: an approach that runs into it has arrived (Vahrenkamp et al. close the
            hand there). None: an approach arrives only within ``grasp_distance`` of the surface.
        held_validity: given the closed configuration x_closed (n,), the collision test with the
            object held as the hand grasps it there (for the lift); None plans no lift. The test
            it returns is used right away, before the next call (it may share state).
        grasp_prior: grasps of a precomputed set placed in the scene (Grasp-RRT approaches them as
            hypotheses), or None.
        ik: ``ik(T_world_tcp (4, 4), x_seed (n,), rng) -> x (n,) | None``: a collision-free planning
            configuration with the tcp at T_world_tcp and the hand coordinates of x_seed, searched
            from x_seed (random restarts drawn from the numpy Generator rng), None when there is
            none; or None (Grasp-RRT then reaches a prior grasp's pre-grasp by Jacobian steps).
        grasp_hypotheses: grasp poses T_world_tcp (k, 4, 4) to try first, best first (e.g. grasps
            a grasp database transferred to the target; z axis the approach); None: the planner
            makes all of its hypotheses itself.
        target_distance: ``target_distance(x (n,), cap) -> float``: the distance [m] between the
            hand at planning configuration x and the target (<= 0 touching), at most ``cap`` [m]
            (pairs farther apart are not measured); or None: the planner keeps no clearance to the
            target beyond not colliding with it.
    """

    model: PlanningModel
    is_valid: ValidityFn
    target: GraspTarget
    evaluator: GraspEvaluator
    x_start: np.ndarray
    held_validity: Callable[[np.ndarray], ValidityFn] | None = None
    touches_target: ValidityFn | None = None
    is_valid_batch: BatchValidityFn | None = None
    grasp_prior: GraspPrior | None = None
    ik: Callable[[np.ndarray, np.ndarray, np.random.Generator], np.ndarray | None] | None = None
    grasp_hypotheses: np.ndarray | None = None
    target_distance: Callable[[np.ndarray, float], float] | None = None
