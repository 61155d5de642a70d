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
import logging
import time
from dataclasses import dataclass, replace

import numpy as np
import trimesh

from graspplan.errors import KinematicsError, PlanningError
from graspplan.grasps.grasp_set import GraspSet
from graspplan.grasps.params import RankingParams, RankingWeights

log = logging.getLogger(__name__)

STATUSES = ("ok", "hand_in_collision", "out_of_reach", "no_ik")
# Random configurations sampled once per robot for its reach radius and reference manipulability.
_REACH_SAMPLES = 4000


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
    """Rank ``grasp_set`` for the target of ``scene`` (deterministic under ``params.seed``).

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
    params = RankingParams() if params is None else params
    if len(grasp_set) == 0:
        reason = f"empty grasp set: {grasp_set.reason or 'no grasps'}"
        return Ranking((), params.weights, reason, 0, 0.0, 0.0)
    robot = scene.robot
    if grasp_set.hand_name != robot.hand.name:
        raise PlanningError(
            f"grasp set is for hand '{grasp_set.hand_name}' but the scene's robot carries '{robot.hand.name}'"
        )
    T_world_obj = np.asarray(scene.target.T_world_obj if T_world_obj is None else T_world_obj, float)
    n = len(grasp_set)
    T_world_palm = T_world_obj @ grasp_set.T_obj_palm
    T_world_tcp = T_world_palm @ grasp_set.T_palm_tcp
    approach_world = grasp_set.approach_obj @ T_world_obj[:3, :3].T

    t0 = time.perf_counter()
    hand_clear = _hand_clearance(grasp_set, obstacle_world(scene), T_world_palm, approach_world, params)
    surface_clear = _surface_clearance(scene, T_world_obj, approach_world, params)
    clearance = 0.5 * (np.clip(hand_clear / params.clearance_scale, 0.0, 1.0) + np.clip(
        surface_clear / params.clearance_scale, 0.0, 1.0))
    t1 = time.perf_counter()

    quality = quality_scores(grasp_set)
    status = np.where(hand_clear > 0, "ok", "hand_in_collision").astype(object)
    reach = reach_model(robot)
    p_base_tcp = (np.linalg.inv(robot.T_world_base) @ T_world_tcp)[:, :3, 3]
    shoulder_distance = np.linalg.norm(p_base_tcp - reach.p_base_shoulder, axis=1)
    too_far = shoulder_distance > reach.radius + params.reach_margin
    status[(status == "ok") & too_far] = "out_of_reach"

    w = params.weights
    reachability = np.zeros(n)
    manipulability = np.zeros(n)
    Q: list[np.ndarray] = [np.zeros(0)] * n
    ik_calls = 0
    if params.reachability == "ik":
        cheap = (w.quality * quality + w.clearance * clearance) / max(w.quality + w.clearance, 1e-12)
        ik_calls = _solve_ik(
            scene, grasp_set, T_world_tcp, np.lexsort((np.arange(n), -cheap)), status, reach, params,
            reachability, manipulability, Q,
        )
    else:  # "reach": no IK; nearer the shoulder scores higher (a cheap proxy, Berenson-style)
        ok = status == "ok"
        reachability[ok] = 0.5 + 0.5 * np.clip(1.0 - shoulder_distance[ok] / reach.radius, 0.0, 1.0)
    t2 = time.perf_counter()

    valid = status == "ok"
    combined, order = combine_scores(quality, clearance, reachability, valid, w)
    ranked = tuple(
        RankedGrasp(
            rank=r,
            index=int(i),
            quality=float(quality[i]),
            clearance=float(clearance[i]),
            reachability=float(reachability[i]),
            combined=float(combined[i]),
            status=str(status[i]),
            T_world_tcp=T_world_tcp[i],
            T_world_palm=T_world_palm[i],
            hand_clearance=float(hand_clear[i]),
            surface_clearance=float(surface_clear[i]),
            manipulability=float(manipulability[i]),
            q=Q[i],
        )
        for r, i in enumerate(order)
    )
    log.info(
        "ranked %d grasps: %d valid, %d IK solves (clearance %.2f s, reachability %.2f s)",
        n, int(valid.sum()), ik_calls, t1 - t0, t2 - t1,
    )
    return Ranking(ranked, w, "", ik_calls, t1 - t0, t2 - t1)


def _solve_ik(scene, grasp_set, T_world_tcp, order, status, reach: ReachModel, params: RankingParams,
              reachability, manipulability, Q) -> int:
    """Collision-free IK for every grasp still "ok", in ``order``; fills the output arrays in place
    (status becomes "no_ik" on failure). Returns the number of IK solves."""
    robot = scene.robot
    rng = np.random.default_rng(params.seed)
    seeds = _IkSeeds(np.asarray(scene.q_start, float))
    calls = 0
    for i in order:
        if status[i] != "ok":
            continue
        calls += 1
        try:
            q = robot.ik(
                T_world_tcp[i],
                rng=rng,
                frame="tcp",
                q_seed=seeds.nearest(T_world_tcp[i]),
                q_hand=robot.hand.expand(grasp_set_preshape_u(grasp_set, robot.hand, i)),
                is_valid=lambda q: not scene.collision.in_collision(q),
                restarts=params.ik_restarts,
            )
        except KinematicsError:
            status[i] = "no_ik"
            continue
        seeds.add(T_world_tcp[i], q)
        Q[i] = q
        manipulability[i] = robot.manipulability(q)
        reachability[i] = 0.5 + 0.5 * min(manipulability[i] / reach.manipulability_ref, 1.0)
    return calls


def grasp_set_preshape_u(grasp_set: GraspSet, hand, index: int) -> np.ndarray:
    """Pre-shape hand coordinates (n_actuated,) of grasp ``index``."""
    return np.asarray(hand.preshapes[grasp_set.preshape_names[grasp_set.preshape[index]]], float)


def _hand_clearance(grasp_set, world, T_world_palm, approach_world, params: RankingParams) -> np.ndarray:
    """Smallest hand-obstacle distance [m] at the grasp (closed) and at the pre-grasp (pre-shape,
    ``approach_distance`` back), 0 when the hand collides there or at any approach sample between.

    Collision verdicts are a third of the cost of distances, and in clutter most grasps collide,
    so each grasp is first checked for collision (at the grasp, then along the approach) and only
    a free one gets the two distance queries.
    """
    hand = world.hand
    steps = np.linspace(0.0, params.approach_distance, params.approach_samples + 1)[1:]
    out = np.zeros(len(grasp_set))
    for i in range(len(grasp_set)):
        if world.hand_in_collision(T_world_palm[i], grasp_set.u[i]):
            continue
        u_pre = grasp_set_preshape_u(grasp_set, hand, i)
        poses = np.repeat(T_world_palm[i][None], len(steps), axis=0)
        poses[:, :3, 3] -= steps[:, None] * approach_world[i]
        if any(world.hand_in_collision(T, u_pre) for T in poses):
            continue
        out[i] = min(world.hand_distance(T_world_palm[i], grasp_set.u[i]), world.hand_distance(poses[-1], u_pre))
    return out


def _surface_clearance(scene, T_world_obj, approach_world, params: RankingParams) -> np.ndarray:
    """Per grasp: mean clearance [m] of the target's surface points facing the approaching hand.

    The surface points and their clearances are computed once (deterministic samples); a grasp
    only selects the points whose outward normal lies within the cone around -approach.
    """
    mesh = scene.target.mesh
    rng = np.random.default_rng(0)  # fixed: the same points for every ranking of this scene
    p_obj, face = trimesh.sample.sample_surface(mesh, params.surface_points, seed=rng)
    p_world = p_obj @ T_world_obj[:3, :3].T + T_world_obj[:3, 3]
    n_world = mesh.face_normals[face] @ T_world_obj[:3, :3].T
    capped = np.minimum(scene.collision.clearance(p_world), params.clearance_scale)
    facing = (n_world @ -approach_world.T) >= np.cos(np.radians(params.surface_cone_deg))  # (points, n)
    count = facing.sum(axis=0)
    total = capped @ facing
    return np.where(count > 0, total / np.maximum(count, 1), params.clearance_scale)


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
