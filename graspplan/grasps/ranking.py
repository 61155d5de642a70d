"""Ranking a grasp set in a scene by quality, environment clearance and reachability (Berenson 2007).

Scores, each in [0, 1]:

* quality: the grasp's epsilon_l1 over the best epsilon_l1 of the set (0 without force closure);
* clearance: the mean of a hand term and an object term. The hand term is the smallest distance
  from the hand to an obstacle at the grasp (closed fingers) and at the pre-grasp pose
  ``approach_distance`` back along the approach (pre-shape), over ``clearance_scale``, capped at
  1; a hand colliding at the grasp or at any of ``approach_samples`` poses along the approach
  marks the grasp "hand_in_collision". The object term is
  the mean capped clearance of the object's surface points that face the side the hand comes from
  (outward normal within ``surface_cone_deg`` of the reversed approach direction): a grasp whose
  side of the object is crowded by obstacles scores low even if the hand itself fits;
* reachability: 0 when no collision-free arm configuration reaches the grasp; otherwise
  0.5 + 0.5 * manipulability / reference manipulability (capped at 1).

The combined score is the weighted mean; grasps in collision or unreachable rank after all others
(by combined score among themselves). Ties keep the grasp set's order, so the ranking is a
deterministic function of the set, the scene and the seed.

Making reachability cheap (inverse kinematics is the expensive part), in this order:

1. grasps whose hand collides with an obstacle at the grasp or on the approach get no IK at all;
2. a reach pre-check: a grasp centre farther from the shoulder than the arm ever reaches (radius
   sampled once per robot, plus ``reach_margin``) is unreachable without IK;
3. IK runs in order of the other scores, each seeded with the solution of the nearest grasp solved
   so far (position and orientation), with few random restarts (``ik_restarts``).

With ``reachability="reach"`` no IK runs at all: a grasp within reach scores 0.5 to 1 by how
near the shoulder it is, and "ok" then means collision-free hand and within reach (IK unverified),
the cheap ordering Berenson et al. test grasps in.
"""

from __future__ import annotations

import functools
import heapq
import logging
import time
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from graspplan.errors import KinematicsError, PlanningError
from graspplan.grasps.grasp_set import GraspSet
from graspplan.grasps.params import RankingParams, RankingWeights

log = logging.getLogger(__name__)

STATUSES = ("ok", "hand_in_collision", "out_of_reach", "no_ik")
# Random configurations sampled once per robot for its reach radius and reference manipulability.
_REACH_SAMPLES = 4000
# The hand clearance's upper bounds (HandClearanceBounds): mesh vertices (at most) and surface
# samples per hand collision shape, the spacing [m] of the samples on an obstacle that is not a box
# (at most _MAX_OBSTACLE_SAMPLES of them), and the slack [m] added for fcl's own rounding of the
# distance the bound is a bound of (it reports up to 5e-6 m more than the bound on the shipped scenes).
_HAND_SAMPLES_PER_SHAPE = 64
_OBSTACLE_SPACING_M = 0.002
_MAX_OBSTACLE_SAMPLES = 20_000
_BOUND_MARGIN_M = 1e-4


@dataclass(frozen=True)
class RankedGrasp:
    """One grasp of the set, scored in the scene.

    Attributes:
        rank: 0 is best.
        index: row in the grasp set.
        quality, clearance, reachability, combined: scores in [0, 1].
        status: one of :data:`STATUSES` ("ok" = collision-free and reachable).
        T_world_tcp: (4, 4) the grasp centre in the world (z axis = approach direction).
        T_world_palm: (4, 4) the palm pose in the world.
        hand_clearance: smallest hand-obstacle distance at the grasp and at the pre-grasp [m]
            (0 when the hand collides at the grasp or anywhere along the approach).
        surface_clearance: mean clearance of the object surface points facing the hand [m].
        manipulability: Yoshikawa's measure at the IK solution (0 when unreachable).
        q: (n_dof,) arm + hand (pre-shape) configuration at the grasp; shape (0,) when unreachable.
    """

    rank: int
    index: int
    quality: float
    clearance: float
    reachability: float
    combined: float
    status: str
    T_world_tcp: np.ndarray
    T_world_palm: np.ndarray
    hand_clearance: float
    surface_clearance: float
    manipulability: float
    q: np.ndarray

    @property
    def valid(self) -> bool:
        """Collision-free and reachable."""
        return self.status == "ok"

    def to_dict(self) -> dict:
        """JSON-ready scores and poses (no grasp-set data)."""
        return {
            "rank": self.rank,
            "index": self.index,
            "status": self.status,
            "quality": self.quality,
            "clearance": self.clearance,
            "reachability": self.reachability,
            "combined": self.combined,
            "hand_clearance_m": self.hand_clearance,
            "surface_clearance_m": self.surface_clearance,
            "manipulability": self.manipulability,
            "T_world_tcp": self.T_world_tcp.tolist(),
            "q": self.q.tolist(),
        }


@dataclass(frozen=True)
class Ranking:
    """A ranked grasp set.

    Attributes:
        grasps: best first.
        weights: the weights used.
        reason: why the ranking is empty ("" when it is not).
        ik_calls: IK solves run (grasps decided by the pre-checks need none).
        clearance_s, reachability_s: time spent on each score [s].
    """

    grasps: tuple[RankedGrasp, ...]
    weights: RankingWeights
    reason: str
    ik_calls: int
    clearance_s: float
    reachability_s: float

    def __len__(self) -> int:
        return len(self.grasps)

    @property
    def valid(self) -> tuple[RankedGrasp, ...]:
        """The collision-free, reachable grasps, best first."""
        return tuple(g for g in self.grasps if g.valid)

    def status_counts(self) -> dict[str, int]:
        """Grasps per status ("ok", "hand_in_collision", "out_of_reach", "no_ik")."""
        return dict(Counter(g.status for g in self.grasps))


def combine_scores(
    quality: np.ndarray, clearance: np.ndarray, reachability: np.ndarray, valid: np.ndarray, weights: RankingWeights
) -> tuple[np.ndarray, np.ndarray]:
    """Combined scores (n,) and the ranking order (n,) (indices, best first).

    The combined score is the weighted mean of the three scores. Valid grasps come first, each
    group by descending combined score; ties keep index order (stable sort).
    """
    w = np.array([weights.quality, weights.clearance, weights.reachability], float)
    combined = (w[0] * quality + w[1] * clearance + w[2] * reachability) / w.sum()
    # lexsort: last key is primary; invalid (False) must sort after valid, so sort on ~valid.
    order = np.lexsort((np.arange(len(combined)), -combined, ~np.asarray(valid, bool)))
    return combined, order


def quality_scores(grasp_set: GraspSet) -> np.ndarray:
    """epsilon_l1 over the set's best, 0 for grasps not in force closure, shape (n,)."""
    eps = np.where(grasp_set.force_closure, grasp_set.epsilon_l1, 0.0)
    best = float(eps.max(initial=0.0))
    return eps / best if best > 0 else np.zeros(len(grasp_set))


@dataclass(frozen=True)
class ReachModel:
    """A robot's reach, sampled once: shoulder point (base frame) [m], reach radius [m], reference
    manipulability (the 95th percentile over random configurations)."""

    p_base_shoulder: np.ndarray
    radius: float
    manipulability_ref: float


def reach_model(robot) -> ReachModel:
    """Sample the arm's workspace once (fixed seed, so the model is a property of the robot).

    The shoulder is the link origin (at the home pose) around which the sampled tool positions
    fit in the smallest sphere; the radius is the largest distance reached from it.
    """
    return _reach_model_cached(robot.name, robot)


@functools.lru_cache(maxsize=8)
def _reach_model_cached(name: str, robot) -> ReachModel:
    rng = np.random.default_rng(0)
    Q = np.tile(robot.q_home, (_REACH_SAMPLES, 1))
    arm = robot.arm_indices
    Q[:, arm] = rng.uniform(robot.lower[arm], robot.upper[arm], size=(_REACH_SAMPLES, len(arm)))
    T_base_world = np.linalg.inv(robot.T_world_base)
    T_links = T_base_world @ robot.link_transforms_batch(Q)  # base frame
    tcp_link = robot.link_names.index(robot.hand.palm_link)
    p_tool = (T_links[:, tcp_link] @ robot.hand.T_palm_tcp)[:, :3, 3]
    origins = (T_base_world @ robot.link_transforms(robot.q_home))[:, :3, 3]
    spread = np.array([np.max(np.linalg.norm(p_tool - o, axis=1)) for o in origins])
    best = int(np.argmin(spread))
    m = np.array([robot.manipulability(q) for q in Q[:400]])
    return ReachModel(origins[best], float(spread[best]), float(np.percentile(m, 95)))


def _rotation_distance(R_a: np.ndarray, R_b: np.ndarray) -> np.ndarray:
    """Angle [rad] between rotation R_a (3, 3) and each of R_b (k, 3, 3)."""
    cos = (np.einsum("ij,kij->k", R_a, R_b) - 1.0) / 2.0
    return np.arccos(np.clip(cos, -1.0, 1.0))


class _IkSeeds:
    """Solutions found so far; the seed for a new pose is the nearest one (1 rad counts as 0.1 m)."""

    def __init__(self, q_default: np.ndarray):
        self.q_default = q_default
        self.T: list[np.ndarray] = []
        self.q: list[np.ndarray] = []

    def nearest(self, T_world_tcp: np.ndarray) -> np.ndarray:
        if not self.T:
            return self.q_default
        T = np.array(self.T)
        cost = np.linalg.norm(T[:, :3, 3] - T_world_tcp[:3, 3], axis=1) + 0.1 * _rotation_distance(
            T_world_tcp[:3, :3], T[:, :3, :3]
        )
        return self.q[int(np.argmin(cost))]

    def add(self, T_world_tcp: np.ndarray, q: np.ndarray) -> None:
        self.T.append(T_world_tcp)
        self.q.append(q)


@functools.lru_cache(maxsize=4)
def obstacle_world(scene):
    """A collision world over the scene's obstacles only (for hand-obstacle distances).

    The scene's own world counts the target as an obstacle, which makes every hand touching it
    look like a collision. Until the world offers distances without the target, the target is
    moved far out of the way in a second world built from the same robot and obstacles (built
    once per scene object and kept).
    """
    from graspplan.scene.collision import CollisionWorld

    far = np.eye(4)
    far[:3, 3] = scene.robot.T_world_base[:3, 3] + np.array([0.0, 0.0, -1.0e3])
    return CollisionWorld(scene.robot, scene.obstacles, replace(scene.target, T_world_obj=far))


def rank_grasps(
    grasp_set: GraspSet,
    scene,
    params: RankingParams | None = None,
    *,
    T_world_obj: np.ndarray | None = None,
) -> Ranking:
    """Rank ``grasp_set`` for the target of ``scene`` (deterministic under ``params.seed``): every
    grasp scored, as :class:`LazyRanking` ranks them when consumed to the end.

    Args:
        grasp_set: grasps of the scene's target (object frame).
        scene: a :class:`graspplan.scene.Scene` whose robot carries the set's hand.
        params: ranking parameters (defaults if None).
        T_world_obj: (4, 4) the target's pose; default the scene's. The clearances use it; the
            arm's IK collision check uses the scene's collision world, whose target stays where
            the scene puts it, so pass another pose only for what-if checks away from it.

    Returns:
        The ranking; empty, with the reason, for an empty grasp set.

    Raises:
        PlanningError: the set belongs to another hand than the scene's robot carries.
    """
    return LazyRanking(grasp_set, scene, params, T_world_obj=T_world_obj).complete()


class LazyRanking:
    """The ranking of :func:`rank_grasps`, computed as it is consumed.

    Iterating yields the ranked grasps best first, exactly as :func:`rank_grasps` orders and
    scores them, but computes the expensive parts of a grasp's score only when its place in the
    order has to be known: a best-first search over upper bounds of the combined score. Up front
    every grasp gets its quality, the reach pre-check, the hand collision checks at the grasp and
    along the approach (one batch; they decide the status but for IK, and a grasp in collision or
    out of reach ranks after every valid one) and, in "reach" mode, its reachability; an unknown
    clearance or IK reachability counts as 1. A grasp whose bound comes first is refined in steps,
    cheap ones first, each tightening its bound: the object-surface clearance (kept per scene), an
    upper bound of the hand's clearance to the box obstacles, then to the others
    (:class:`HandClearanceBounds`: points of the hand against the obstacles, no fcl), then the
    hand's clearance itself (fcl) and the IK. A grasp is yielded once its exact score is at least
    every other grasp's bound, so the first grasps cost a few refinements instead of the whole
    set's, and few grasps but the yielded ones need fcl's distances.

    Clearances are scored capped at ``clearance_scale`` (all the score uses); the hand clearance
    a yielded grasp reports is the exact distance, measured then if it exceeds the cap. In "ik"
    mode IK runs in the order of the quality-and-clearance score, each seeded with the nearest
    solution so far and drawing from one seeded stream, as the full ranking runs it: reaching a
    grasp's IK first solves (and keeps) the IK of the grasps before it in that order.

    Iterating again replays what was computed and goes on from there. Errors (a set for another
    hand) are raised on construction.

    Attributes:
        weights: the weights used.
        reason: why the ranking is empty ("" when it is not).
        ik_calls: IK solves run so far.
        clearance_s, reachability_s: time spent on each score so far [s] (the collision checks
            count as clearance).
    """

    def __init__(self, grasp_set: GraspSet, scene, params: RankingParams | None = None, *,
                 T_world_obj: np.ndarray | None = None):
        params = RankingParams() if params is None else params
        self.weights = params.weights
        self.reason = "" if len(grasp_set) else f"empty grasp set: {grasp_set.reason or 'no grasps'}"
        self.ik_calls = 0
        self.clearance_s = 0.0
        self.reachability_s = 0.0
        self._ranked: list[RankedGrasp] = []
        self._heap: list[tuple[float, int]] = []
        self._invalid: list[int] = []
        self._clearance = np.full(len(grasp_set), np.nan)
        if len(grasp_set) == 0:
            return
        robot = scene.robot
        if grasp_set.hand_name != robot.hand.name:
            raise PlanningError(
                f"grasp set is for hand '{grasp_set.hand_name}' but the scene's robot carries '{robot.hand.name}'"
            )
        self._grasp_set, self._scene, self._params = grasp_set, scene, params
        T_world_obj = np.asarray(scene.target.T_world_obj if T_world_obj is None else T_world_obj, float)
        n = len(grasp_set)
        self._T_world_palm = T_world_obj @ grasp_set.T_obj_palm
        self._T_world_tcp = self._T_world_palm @ grasp_set.T_palm_tcp
        self._approach_world = grasp_set.approach_obj @ T_world_obj[:3, :3].T
        self._quality = quality_scores(grasp_set)
        self._w = np.array([self.weights.quality, self.weights.clearance, self.weights.reachability], float)
        self._reach = reach_model(robot)
        p_base_tcp = (np.linalg.inv(robot.T_world_base) @ self._T_world_tcp)[:, :3, 3]
        shoulder_distance = np.linalg.norm(p_base_tcp - self._reach.p_base_shoulder, axis=1)
        self._too_far = shoulder_distance > self._reach.radius + params.reach_margin
        self._surface = _SurfaceClearance(scene, T_world_obj, self._approach_world, params)
        self._hand_world = obstacle_world(scene)
        self._hand_bounds = hand_clearance_bounds(scene)
        t0 = time.perf_counter()
        collides = _hands_collide(grasp_set, self._hand_world, self._T_world_palm, self._approach_world, params)
        self.clearance_s += time.perf_counter() - t0
        self._status = np.where(collides, "hand_in_collision", np.where(self._too_far, "out_of_reach", "ok"))
        self._status = self._status.astype(object)
        # filled in as grasps are refined (NaN: not yet)
        self._hand_clear = np.where(collides, 0.0, np.nan)  # capped at clearance_scale until reported
        self._hand_bound = np.full(n, np.nan)  # upper bounds of the hand clearance [m] (NaN: unknown)
        self._surface_clear = np.full(n, np.nan)
        self._reachability = np.zeros(n)
        self._manipulability = np.zeros(n)
        self._q: list[np.ndarray] = [np.zeros(0)] * n
        self._step = np.zeros(n, dtype=np.int64)  # what the grasp's place in the heap is based on
        ok = np.flatnonzero(self._status == "ok")
        self._invalid = [int(i) for i in np.flatnonzero(self._status != "ok")]  # rank after every valid grasp
        if params.reachability == "reach":  # no IK: nearer the shoulder scores higher (Berenson-style)
            self._reach_score = 0.5 + 0.5 * np.clip(1.0 - shoulder_distance / self._reach.radius, 0.0, 1.0)
            self._ik_done = np.ones(n, dtype=bool)
            reach_bound = self._reach_score
        else:
            self._reach_score = None
            self._ik_done = np.zeros(n, dtype=bool)
            self._ik_queued = np.zeros(n, dtype=bool)  # queued in IK order at its exact score
            self._rng = np.random.default_rng(params.seed)
            self._seeds = _IkSeeds(np.asarray(scene.q_start, float))
            cheap_bound = self._cheap(self._quality, 1.0)
            self._ik_heap = [(-float(cheap_bound[i]), int(i)) for i in ok]
            heapq.heapify(self._ik_heap)
            reach_bound = np.ones(n)
        self._reach_bound = reach_bound
        bound = self._combined(self._quality, 1.0, reach_bound)
        self._heap = [(-float(bound[i]), int(i)) for i in ok]
        heapq.heapify(self._heap)

    # ----- consuming -----

    def __iter__(self) -> Iterator[RankedGrasp]:
        k = 0
        while k < len(self._ranked) or self._advance():
            yield self._ranked[k]
            k += 1

    @property
    def valid(self) -> Iterator[RankedGrasp]:
        """The collision-free, reachable grasps, best first (lazily; they come before all others)."""
        for grasp in self:
            if not grasp.valid:
                return
            yield grasp

    def status_counts(self) -> dict[str, int]:
        """Grasps per status known so far: every grasp's collision and reach pre-checks (decided on
        construction) and the IK failures ("no_ik") of the grasps refined so far; the others count
        as "ok" (a grasp not yet refined may still turn out to have no IK solution)."""
        if not len(self._clearance):
            return {}
        return dict(Counter(str(status) for status in self._status))

    @property
    def n_scored(self) -> int:
        """Grasps whose clearance has been scored so far."""
        return int(np.sum(~np.isnan(self._clearance)))

    def complete(self) -> Ranking:
        """The whole ranking (scores every grasp not scored yet)."""
        grasps = tuple(self)
        log.info("ranked %d grasps: %d valid, %d IK solves (clearance %.2f s, reachability %.2f s)",
                 len(grasps), sum(g.valid for g in grasps), self.ik_calls, self.clearance_s, self.reachability_s)
        return Ranking(grasps, self.weights, self.reason, self.ik_calls, self.clearance_s, self.reachability_s)

    def _advance(self) -> bool:
        """Rank one more grasp; False when every grasp is ranked."""
        while self._heap:
            _, i = heapq.heappop(self._heap)
            step = self._step[i]
            if step == 0:  # at its first bound: the surface clearance
                self._score_surface(i)
                bound = self._combined(self._quality[i], self._clearance_bound(i), self._reach_bound[i])
            elif step in (1, 2):  # the hand clearance's bound: to the boxes, then (at that) to the others
                self._bound_hand(i, boxes=step == 1)
                bound = self._combined(self._quality[i], self._clearance_bound(i), self._reach_bound[i])
                if not self._hand_bounds.has_others:  # the box bound is the whole bound
                    step = 2
            elif step == 3:  # at its hand bound: the hand clearance, then the reachability
                self._score_clearance(i)
                if self._reach_score is not None:
                    self._reachability[i] = self._reach_score[i]
                while not self._ik_done[i]:
                    self._next_ik()
                if self._status[i] != "ok":  # no IK solution
                    self._invalid.append(i)
                    continue
                bound = self._exact(i)
            else:  # at its exact score, at least every other grasp's bound
                self._emit(i)
                return True
            self._step[i] = step + 1
            heapq.heappush(self._heap, (-float(bound), i))
        if self._invalid:  # the valid grasps are exhausted: the others, by score
            for i in self._invalid:
                self._score_clearance(i)
            for i in sorted(self._invalid, key=lambda i: (-self._exact(i), i)):
                self._emit(i)
            self._invalid = []
            return True
        return False

    def _emit(self, i: int) -> None:
        if self._hand_clear[i] >= self._params.clearance_scale:  # capped: measure the exact distance
            t0 = time.perf_counter()
            self._hand_clear[i] = _hand_distance(self._grasp_set, self._hand_world, i, self._T_world_palm[i],
                                                 self._approach_world[i], self._params, np.inf)
            self.clearance_s += time.perf_counter() - t0
        self._ranked.append(RankedGrasp(
            rank=len(self._ranked),
            index=int(i),
            quality=float(self._quality[i]),
            clearance=float(self._clearance[i]),
            reachability=float(self._reachability[i]),
            combined=self._exact(i),
            status=str(self._status[i]),
            T_world_tcp=self._T_world_tcp[i],
            T_world_palm=self._T_world_palm[i],
            hand_clearance=float(self._hand_clear[i]),
            surface_clearance=float(self._surface_clear[i]),
            manipulability=float(self._manipulability[i]),
            q=self._q[i],
        ))

    # ----- scores -----

    def _combined(self, quality, clearance, reachability):
        """The weighted mean (as :func:`combine_scores`)."""
        w = self._w
        return (w[0] * quality + w[1] * clearance + w[2] * reachability) / w.sum()

    def _cheap(self, quality, clearance):
        """The score IK runs in the order of: quality and clearance only."""
        w = self._w
        return (w[0] * quality + w[1] * clearance) / max(w[0] + w[1], 1e-12)

    def _exact(self, i: int) -> float:
        return float(self._combined(self._quality[i], self._clearance[i], self._reachability[i]))

    def _clearance_bound(self, i: int) -> float:
        """Clearance score of grasp i with its surface term scored and its hand term bounded (1
        while the hand clearance's bound is unknown)."""
        scale = self._params.clearance_scale
        hand = 1.0 if np.isnan(self._hand_bound[i]) else min(self._hand_bound[i] / scale, 1.0)
        return 0.5 * (hand + np.clip(self._surface_clear[i] / scale, 0.0, 1.0))

    def _bound_hand(self, i: int, *, boxes: bool) -> None:
        """Tighten the upper bound of grasp i's hand clearance (capped) by its bound to the box
        obstacles (``boxes``) or to the others (:class:`HandClearanceBounds`)."""
        t0 = time.perf_counter()
        T_pre = _pregrasp_poses(self._T_world_palm[i], self._approach_world[i], self._params)[-1]
        U = np.array([self._grasp_set.u[i], grasp_set_preshape_u(self._grasp_set, self._hand_world.hand, i)])
        cap = self._params.clearance_scale if np.isnan(self._hand_bound[i]) else self._hand_bound[i]
        self._hand_bound[i] = self._hand_bounds.bound(np.array([self._T_world_palm[i], T_pre]), U, cap=cap,
                                                      boxes=boxes)
        self.clearance_s += time.perf_counter() - t0

    def _score_surface(self, i: int) -> None:
        if np.isnan(self._surface_clear[i]):
            t0 = time.perf_counter()
            self._surface_clear[i] = self._surface.of(i)
            self.clearance_s += time.perf_counter() - t0

    def _score_clearance(self, i: int) -> None:
        """Grasp i's clearance score."""
        if not np.isnan(self._clearance[i]):
            return
        self._score_surface(i)
        params = self._params
        scale = params.clearance_scale
        if np.isnan(self._hand_clear[i]):  # collision-free: the distances, capped
            t0 = time.perf_counter()
            self._hand_clear[i] = _hand_distance(self._grasp_set, self._hand_world, i, self._T_world_palm[i],
                                                 self._approach_world[i], params, scale)
            self.clearance_s += time.perf_counter() - t0
        self._clearance[i] = 0.5 * (np.clip(self._hand_clear[i] / scale, 0.0, 1.0)
                                    + np.clip(self._surface_clear[i] / scale, 0.0, 1.0))

    def _next_ik(self) -> None:
        """Solve the IK of the next grasp in IK order (quality and clearance, best first, among the
        grasps whose hand is free and within reach)."""
        while self._ik_heap:
            _, j = heapq.heappop(self._ik_heap)
            if not self._ik_queued[j]:  # popped at its bound: queue it at its score
                self._score_clearance(j)
                self._ik_queued[j] = True
                heapq.heappush(self._ik_heap, (-float(self._cheap(self._quality[j], self._clearance[j])), j))
                continue
            self._solve_ik(j)
            return
        raise AssertionError("no grasp left in IK order")  # cannot happen: the caller's grasp is queued

    def _solve_ik(self, i: int) -> None:
        """Collision-free IK of grasp i (status "no_ik" when none is found)."""
        t0 = time.perf_counter()
        scene, grasp_set, robot = self._scene, self._grasp_set, self._scene.robot
        self.ik_calls += 1
        self._ik_done[i] = True
        T = self._T_world_tcp[i]
        try:
            q = robot.ik(
                T,
                rng=self._rng,
                frame="tcp",
                q_seed=self._seeds.nearest(T),
                q_hand=robot.hand.expand(grasp_set_preshape_u(grasp_set, robot.hand, i)),
                is_valid=lambda q: not scene.collision.in_collision(q),
                restarts=self._params.ik_restarts,
            )
        except KinematicsError:
            self._status[i] = "no_ik"
        else:
            self._seeds.add(T, q)
            self._q[i] = q
            self._manipulability[i] = robot.manipulability(q)
            self._reachability[i] = 0.5 + 0.5 * min(self._manipulability[i] / self._reach.manipulability_ref, 1.0)
        self.reachability_s += time.perf_counter() - t0


def grasp_set_preshape_u(grasp_set: GraspSet, hand, index: int) -> np.ndarray:
    """Pre-shape hand coordinates (n_actuated,) of grasp ``index``."""
    return np.asarray(hand.preshapes[grasp_set.preshape_names[grasp_set.preshape[index]]], float)


def _pregrasp_poses(T_world_palm, approach_world, params: RankingParams) -> np.ndarray:
    """Palm poses (approach_samples, 4, 4) along the approach, up to ``approach_distance`` back
    from the grasp pose T_world_palm (4, 4) along approach_world (3,); the last is the pre-grasp."""
    steps = np.linspace(0.0, params.approach_distance, params.approach_samples + 1)[1:]
    poses = np.repeat(T_world_palm[None], len(steps), axis=0)
    poses[:, :3, 3] -= steps[:, None] * approach_world
    return poses


def _hands_collide(grasp_set, world, T_world_palm, approach_world, params: RankingParams) -> np.ndarray:
    """(n,) whether each grasp's hand collides with an obstacle at the grasp (closed, palms at
    T_world_palm (n, 4, 4)) or at any approach sample back to the pre-grasp (pre-shape, along
    approach_world (n, 3)): the grasps, then the approaches of those free at the grasp, each in
    one batch (a fraction of the cost of the distances, and in clutter most grasps collide)."""
    collides = world.hand_in_collision_batch(T_world_palm, grasp_set.u)
    free = np.flatnonzero(~collides)
    if len(free):
        poses = np.concatenate([_pregrasp_poses(T_world_palm[i], approach_world[i], params) for i in free])
        U_pre = np.repeat([grasp_set_preshape_u(grasp_set, world.hand, i) for i in free], params.approach_samples,
                          axis=0)
        collides[free] = world.hand_in_collision_batch(poses, U_pre).reshape(len(free), -1).any(axis=1)
    return collides


def _hand_distance(grasp_set, world, i: int, T_world_palm, approach_world, params: RankingParams,
                   cap: float) -> float:
    """Smallest hand-obstacle distance [m] of a collision-free grasp i at the grasp (closed) and at
    the pre-grasp (pre-shape, ``approach_distance`` back), at most ``cap``.

    Both poses are among those :func:`_hands_collide` found free (the pre-grasp is the last
    approach sample), so no collision tests are needed; the pre-grasp is measured only up to the
    grasp's distance (the minimum is the same)."""
    u_pre = grasp_set_preshape_u(grasp_set, world.hand, i)
    T_pre = _pregrasp_poses(T_world_palm, approach_world, params)[-1]
    at_grasp = world.hand_distance(T_world_palm, grasp_set.u[i], cap=cap, free=True)
    return min(at_grasp, world.hand_distance(T_pre, u_pre, cap=at_grasp, free=True))


class _SurfaceClearance:
    """Per grasp: mean clearance [m] of the target's surface points facing the approaching hand.

    The surface points are fixed samples of the scene's target at its pose (:func:`_surface_samples`,
    shared by every ranking of the scene); a grasp selects the points whose outward normal lies
    within ``surface_cone_deg`` of -approach.
    """

    def __init__(self, scene, T_world_obj, approach_world, params: RankingParams):
        self._samples = _surface_samples(scene, np.asarray(T_world_obj, float).tobytes(), params.surface_points,
                                         params.clearance_scale)
        cone = np.cos(np.radians(params.surface_cone_deg))
        self._facing = (self._samples.n_world @ -approach_world.T) >= cone  # (points, n)

    def of(self, i: int) -> float:
        return self._samples.mean_capped(np.flatnonzero(self._facing[:, i]))


class _SurfaceSamples:
    """Surface points of a scene's target (world frame) and their capped clearances, each computed
    when a ranking first needs it and kept for the later rankings of the scene."""

    def __init__(self, scene, T_world_obj: np.ndarray, n_points: int, scale: float):
        mesh = scene.target.mesh
        rng = np.random.default_rng(0)  # fixed: the same points for every ranking of this scene
        p_obj, face = trimesh.sample.sample_surface(mesh, n_points, seed=rng)
        self.p_world = p_obj @ T_world_obj[:3, :3].T + T_world_obj[:3, 3]
        self.n_world = mesh.face_normals[face] @ T_world_obj[:3, :3].T
        self._capped = np.full(len(p_obj), np.nan)
        self._world = scene.collision
        self._scale = scale

    def mean_capped(self, points: np.ndarray) -> float:
        """Mean clearance [m], capped at the scale, of the points (indices); the scale if none."""
        if len(points) == 0:
            return float(self._scale)
        missing = points[np.isnan(self._capped[points])]
        if len(missing):
            self._capped[missing] = self._world.clearance(self.p_world[missing], cap=self._scale)
        return float(self._capped[points].sum() / len(points))


@functools.lru_cache(maxsize=8)
def _surface_samples(scene, T_world_obj: bytes, n_points: int, scale: float) -> _SurfaceSamples:
    """The surface samples of ``scene``'s target at the pose T_world_obj ((4, 4) float64 as bytes)."""
    return _SurfaceSamples(scene, np.frombuffer(T_world_obj).reshape(4, 4), n_points, scale)


class HandClearanceBounds:
    """Upper bounds [m] of the floating hand's distance to a scene's obstacles, at a fraction of
    the cost of the distance itself.

    The distance between two sets is at most the distance between any point of one and any point
    of the other. The hand side is a fixed set of points of the hand's collision shapes (some of
    their mesh vertices and surface samples: on or inside each solid fcl checks); the obstacle side
    is exact for box obstacles (point-to-box distances) and, for every other obstacle, points on or
    inside it (its mesh vertices and surface samples, about one every ``_OBSTACLE_SPACING_M``) in a
    k-d tree per obstacle, searched only when the obstacle's bounding sphere comes nearer the hand
    points than the bound so far. Built once per scene and kept (:func:`hand_clearance_bounds`).
    """

    def __init__(self, scene):
        hand = scene.robot.hand
        self._hand = hand
        link_row = {name: k for k, name in enumerate(hand.link_names)}
        rng = np.random.default_rng(0)  # fixed: the same points for every ranking of this scene
        p_link: dict[int, list[np.ndarray]] = {}
        for shape in scene.robot.collision_shapes:
            if shape.link not in link_row:
                continue
            vertices = shape.mesh.vertices
            if len(vertices) > _HAND_SAMPLES_PER_SHAPE:
                vertices = vertices[np.sort(rng.choice(len(vertices), _HAND_SAMPLES_PER_SHAPE, replace=False))]
            samples, _ = trimesh.sample.sample_surface(shape.mesh, _HAND_SAMPLES_PER_SHAPE, seed=rng)
            p_shape = np.concatenate([vertices, samples])
            p_link.setdefault(link_row[shape.link], []).append(p_shape @ shape.T_link_shape[:3, :3].T
                                                               + shape.T_link_shape[:3, 3])
        # per hand link with collision shapes: its row in hand.link_names and its points (link frame)
        self._links = tuple((row, np.concatenate(points)) for row, points in sorted(p_link.items()))
        boxes = [o for o in scene.obstacles if o.primitive is not None and o.primitive.kind == "box"]
        T_obj_world = np.array([np.linalg.inv(o.T_world_obj) for o in boxes]).reshape(-1, 4, 4)
        self._box_R_obj_world, self._box_t_obj_world = T_obj_world[:, :3, :3], T_obj_world[:, :3, 3]
        self._box_half = np.array([0.5 * np.asarray(o.primitive.params) for o in boxes]).reshape(-1, 3)
        self._others = []  # (centre (3,), radius, k-d tree) per obstacle that is not a box
        for o in scene.obstacles:
            if o.primitive is not None and o.primitive.kind == "box":
                continue
            count = int(np.clip(o.mesh.area / _OBSTACLE_SPACING_M**2, 1, _MAX_OBSTACLE_SAMPLES))
            samples, _ = trimesh.sample.sample_surface(o.mesh, count, seed=rng)
            p_world = np.concatenate([o.mesh.vertices, samples]) @ o.T_world_obj[:3, :3].T + o.T_world_obj[:3, 3]
            centre = 0.5 * (p_world.min(axis=0) + p_world.max(axis=0))
            self._others.append((centre, float(np.linalg.norm(p_world - centre, axis=1).max()), cKDTree(p_world)))

    @property
    def has_others(self) -> bool:
        """Whether the scene has obstacles that are not boxes."""
        return bool(self._others)

    def bound(self, T_world_palm: np.ndarray, U: np.ndarray, *, cap: float, boxes: bool = True) -> float:
        """At least the smallest distance [m] from the hand, palm at each of T_world_palm (m, 4, 4)
        with hand coordinates U (m, n_actuated), to a box obstacle (``boxes``) or to any other
        obstacle (not ``boxes``), and at most ``cap`` [m] (the min of both is the bound to all)."""
        T_links = self._hand.link_transforms_batch(U, T_world_palm)
        p_world = np.concatenate([points @ T[:3, :3].T + T[:3, 3] for row, points in self._links
                                  for T in T_links[:, row]])
        best = float(cap)
        if boxes and len(self._box_half):  # exact point-to-box distances, (boxes, points)
            p_box = p_world @ self._box_R_obj_world.transpose(0, 2, 1) + self._box_t_obj_world[:, None]
            excess = np.maximum(np.abs(p_box) - self._box_half[:, None], 0.0)
            best = min(best, float(np.sqrt(np.min(np.sum(excess * excess, axis=2)))))
        for centre, radius, tree in () if boxes else self._others:
            near = np.linalg.norm(p_world - centre, axis=1) < radius + best
            if near.any():
                d, _ = tree.query(p_world[near], k=1, distance_upper_bound=best)
                best = min(best, float(d.min()))
        return min(best + _BOUND_MARGIN_M, float(cap))


@functools.lru_cache(maxsize=4)
def hand_clearance_bounds(scene) -> HandClearanceBounds:
    """The :class:`HandClearanceBounds` of ``scene`` (built once per scene object and kept)."""
    return HandClearanceBounds(scene)


@dataclass(frozen=True)
class GraspCheck:
    """Full test of one grasp in a scene.

    Attributes:
        valid: in force closure, hand free of obstacles at the grasp, and a collision-free IK
            solution exists.
        status: "ok", "no_force_closure", "hand_in_collision" or "no_ik".
        q: (n_dof,) the IK solution (pre-shape hand), shape (0,) unless valid.
    """

    valid: bool
    status: str
    q: np.ndarray


def check_grasp(
    grasp_set: GraspSet,
    index: int,
    scene,
    *,
    rng: np.random.Generator,
    world=None,
    restarts: int = 5,
    T_world_obj: np.ndarray | None = None,
) -> GraspCheck:
    """Test grasp ``index`` of the set in ``scene`` completely (what a planner must know before
    planning to it): force closure, the closed hand against the obstacles, collision-free IK.

    Args:
        world: an obstacle-only collision world (:func:`obstacle_world`), built if None; pass it
            when checking many grasps.
        restarts: IK random restarts after the seeded attempt (seed: the scene's start).
    """
    if not grasp_set.force_closure[index]:
        return GraspCheck(False, "no_force_closure", np.zeros(0))
    world = obstacle_world(scene) if world is None else world
    T_world_obj = np.asarray(scene.target.T_world_obj if T_world_obj is None else T_world_obj, float)
    T_world_palm = T_world_obj @ grasp_set.T_obj_palm[index]
    if world.hand_in_collision(T_world_palm, grasp_set.u[index]):
        return GraspCheck(False, "hand_in_collision", np.zeros(0))
    robot = scene.robot
    try:
        q = robot.ik(
            T_world_palm @ grasp_set.T_palm_tcp,
            rng=rng,
            frame="tcp",
            q_seed=np.asarray(scene.q_start, float),
            q_hand=robot.hand.expand(grasp_set_preshape_u(grasp_set, robot.hand, index)),
            is_valid=lambda q: not scene.collision.in_collision(q),
            restarts=restarts,
        )
    except KinematicsError:
        return GraspCheck(False, "no_ik", np.zeros(0))
    return GraspCheck(True, "ok", q)
