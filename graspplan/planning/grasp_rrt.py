"""Grasp-RRT: one tree searching for an approach path and a force-closure grasp together.

After Vahrenkamp, Asfour and Dillmann, "Simultaneous grasp and motion planning: humanoid robot
ARMAR-III", IEEE Robotics & Automation Magazine 19(2), 2012. An RRT grows from the start
configuration. With probability ``p_grasp`` an iteration is a grasp step instead of an exploration
step: a tree node whose grasp centre point (tcp) is near the object is chosen so that approach
directions spread evenly (nodes binned by the direction from the object centre to their tcp on a
sphere; the least-used bin first), the grasp hypothesis is the closest point of the object with the
hand turned toward it, and the tcp moves there by Jacobian pseudo-inverse steps (at most 10 mm and
10 degrees each) that stop when trapped by a joint limit, a collision or a growing distance; every
collision-free step joins the tree. At the object the hand closes until contact and the grasp is
scored: enough contacts, force closure, epsilon at least a threshold. The planner stops at the first
grasp that passes, or in anytime mode keeps the best by combined score for the whole budget.

In confined places (a bin, a shelf compartment) most such approaches run into the walls. A share
of the grasp steps therefore enters along a free side: rays from the object centre, tested once
against the obstacles, tell the open directions; the approach axis is the middle of the opening
nearest the node; the tcp moves to a pre-grasp point out on that axis, then straight in. The share
follows the rate at which each kind of step closes in force closure, and direction bins whose
approaches were trapped are used less.

Closest-point and centre hypotheses rarely close in force closure on concave or blob-like objects.
When the problem carries a grasp prior (a precomputed grasp set of the object placed in the scene,
as later work on integrated grasp and motion planning uses such sets), a share of the grasp steps takes one of its grasps instead
(the better ones more often, and those whose approach comes in along a free side of the target, by
the same rays, far more often than the others): the hand switches to that grasp's pre-shape at the tree node nearest
its pre-grasp pose (back along the grasp's approach axis, as far as the prior found the hand free),
the tcp moves to the pre-grasp pose (position and
orientation), then straight along the approach to the grasp pose, and the hand closes there (only
there: an approach stopped more than 1 cm short, by anything but the target, is blocked). That share too follows the rate
at which its closings end in force closure, so the closest-point steps remain a fallback where the
set's grasps do not fit the scene.

A problem may bring grasp poses of its own (``GraspProblem.grasp_hypotheses``, e.g. the grasps a
grasp database transferred to the target): the first grasp steps use them, one each, through their
pre-grasp points with their exact orientation, before the planner makes hypotheses itself.

:class:`GraspRRT` is an ``ompl.base.Planner``; :func:`plan_grasp_rrt` runs one query and returns a
:class:`~graspplan.planning.result.PlanResult`.
"""

from __future__ import annotations

import logging
import math
import time
import weakref
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og

from graspplan import signals
from graspplan.planning.cartesian import (RESOLUTION_WHY, STEPS_WHY, StepLimits, cartesian_path, cartesian_step,
                                         check_direction)
from graspplan.planning.motion import DENSE_FACTOR, simplify_path
from graspplan.planning.ompl_setup import seed_ompl
from graspplan.planning.problem import GraspOutcome, GraspProblem, PlanningModel
from graspplan.planning.result import (GraspChoice, PathSegment, PlanResult, PlanStats, PlanStatus,
                                       grasp_force_fields)
from graspplan.planning.space import ConfigSpace, check_configuration
from graspplan.ranges import check_ranges, ranged

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class GraspRRTParams:
    """Parameters of Grasp-RRT.

    Attributes:
        p_grasp: probability that an iteration is a grasp step, in [0, 1].
        step_size: largest joint-space extension of an exploration step, rad.
        resolution: joint-space resolution of collision checking along motions, rad.
        limits: per-step limits of the approach and lift motions.
        approach_steps: most Jacobian steps of one approach.
        near_radius: nodes whose tcp is within this distance of the object centre are candidates
            for a grasp step, m; with none that close, the node nearest the object is used.
        grasp_distance: the hand closes when the approach ends with the tcp at most this far from
            the object surface, m.
        approach_depth: the approach aims this far beyond the closest surface point (into the
            object, along the approach), m; a parallel-jaw gripper needs its tcp inside the object.
        aim: "surface": the hypothesis is the closest surface point (Vahrenkamp et al.); "center":
            the object centre, so the hand closes around the object.
        random_roll: turn the hand to a random roll about its approach axis on each hypothesis
            (False keeps the roll of the tree node the approach starts from; a planar arm, which
            cannot roll, needs False).
        position_tolerance: the approach has reached its target within this distance, m.
        direction_bins: number of approach-direction bins on the sphere around the object.
        min_epsilon: smallest epsilon a grasp may have (unit-free, >= 0).
        anytime: keep searching for the time budget and return the best grasp by score.
        lift_height: height of the lift after closing, m (0: no lift).
        lift_direction: lift direction in the world frame, shape (3,) (normalised here).
        p_pregrasp: share of grasp steps, in [0, 1], that enter along a free side: the approach
            axis is the direction from the node to the object centre (turned to the nearest open
            side when the target gives ``clearance``, see ``open_fraction``); the tcp moves to the
            pre-grasp point ``pregrasp_distance`` before the centre on that axis, then straight
            along it, so that a bin or a shelf compartment is entered through its opening. The other
            grasp steps move straight from the node toward the hypothesis, turning toward it
            (Vahrenkamp et al.), which is faster in the open (a tabletop). This is the share at the
            start; then each kind is chosen in proportion to its (Laplace-smoothed) rate of
            closings in force closure, so the kind that works in the scene takes over.
        pregrasp_distance: m, > 0.
        open_fraction: a direction is open when the ray from the object centre along it keeps at
            least this fraction of the best ray's clearance to the obstacles (in (0, 1]); the
            pre-grasp axis is the mean of the open directions around the one nearest the node's.
        roll_retries: after a failed entry from a pre-grasp point, enter again from it this many
            times, each with a new random roll (with ``random_roll``).
        blocked_penalty: a direction bin whose approaches were trapped before reaching the object
            counts as used this many extra times per failure, so grasp steps move on to free
            directions (0: bins are chosen by use alone).
        p_prior: share of grasp steps, in [0, 1], that approach a grasp of the problem's grasp
            prior (when it has one) at first; then it follows the rate of closings in force closure
            of those steps against the others'.
        prior_temperature: prior grasps are drawn with weight exp((score - best score) /
            temperature) among those not tried yet (> 0; smaller favours the best more).
        transit_clearance: least distance [m] the simplified transit keeps between the hand and
            the target where the tree's own path does (the target stands free: a link that grazes
            it on the way pushes it before the hand closes). OMPL's shortcuts pull a path tight
            around what it avoids; measured on tabletop_clutter with panda_allegro, seed 2: the
            shortcut ran the thumb tip 0.09 mm past the mug (fcl), the simulated link met it and
            shoved it 27 mm. A simplified transit closer than this, or than the tree path comes,
            is replaced by the tree path (0: keep every simplified transit).
        max_iterations: stop after this many iterations (exploration and grasp steps), >= 1, or
            None for the time limit alone. A run that stops here, not at the time limit, depends
            on the seed only, never on how fast the machine is (anytime mode included).

    The defaults (aim at the centre, random roll, candidates within 25 cm, closing within 6 cm,
    0.04 rad resolution, half the grasp steps entering from a pre-grasp point 15 cm out on an open
    side at first) are the ones that worked for the Panda in the shipped scenes (tabletop, shelf
    compartment, narrow bin) with both hands; figures in the commit log, measured on a shared
    2-core machine. Every number has the range its field declares (:mod:`graspplan.ranges`), which
    the experiment config's ``planner.grasp_rrt`` section enforces at load.
    """

    p_grasp: float = ranged(0.1, ge=0.0, le=1.0)
    step_size: float = ranged(0.3, gt=0.0, le=math.pi)
    resolution: float = ranged(0.04, ge=1e-3, le=0.5, why=RESOLUTION_WHY)
    limits: StepLimits = StepLimits()
    approach_steps: int = ranged(150, ge=1, le=10_000, why=STEPS_WHY)
    near_radius: float = ranged(0.25, gt=0.0, le=2.0)
    grasp_distance: float = ranged(0.06, gt=0.0, le=0.5)
    approach_depth: float = ranged(0.0, ge=0.0, le=0.5)
    aim: str = "center"
    random_roll: bool = True
    position_tolerance: float = ranged(1e-3, ge=1e-5, le=0.05)
    direction_bins: int = ranged(32, ge=1, le=4096, why="one table entry per bin on the sphere of directions; "
                                 "thousands are already finer than a tree fills")
    min_epsilon: float = ranged(0.0, ge=0.0, le=10.0)
    anytime: bool = False
    lift_height: float = ranged(0.1, ge=0.0, le=1.0)
    lift_direction: tuple[float, float, float] = (0.0, 0.0, 1.0)
    p_pregrasp: float = ranged(0.5, ge=0.0, le=1.0)
    pregrasp_distance: float = ranged(0.15, gt=0.0, le=1.0)
    open_fraction: float = ranged(0.5, gt=0.0, le=1.0)
    roll_retries: int = ranged(2, ge=0, le=100, why="each retry is another approach of up to approach_steps steps")
    blocked_penalty: float = ranged(3.0, ge=0.0, le=1000.0)
    p_prior: float = ranged(0.7, ge=0.0, le=1.0)
    prior_temperature: float = ranged(0.05, gt=0.0, le=10.0)
    transit_clearance: float = ranged(0.005, ge=0.0, le=0.1)
    max_iterations: int | None = ranged(None, ge=1, le=100_000_000, integer=True,
                                        why="the time limit ends a search anyway; this bounds a typo")

    def __post_init__(self) -> None:
        check_ranges(self)
        if self.aim not in ("surface", "center"):
            raise ValueError(f"aim: expected 'surface' or 'center', got {self.aim!r}")
        check_direction(self.lift_direction, "lift_direction")


def transit_path(cspace: ConfigSpace, tree_path: np.ndarray, target_distance, clearance: float,
                 resolution: float) -> np.ndarray:
    """The transit (m, n) from the tree's path (k, n) to the approach's start: simplified
    (:func:`~graspplan.planning.motion.simplify_path`), unless the simplified path comes closer to
    the target than ``clearance`` [m] where the tree path does not; then the tree path.

    Args:
        cspace: the planning space.
        tree_path: (k, n) valid waypoints.
        target_distance: ``target_distance(x (n,), cap) -> float`` [m], at most ``cap``
            (:attr:`~graspplan.planning.problem.GraspProblem.target_distance`), or None (no
            clearance kept).
        clearance: m, >= 0 (0: keep every simplified path).
        resolution: both paths' distances are sampled this far apart along straight motions
            between their waypoints, rad.
    """
    simplified = simplify_path(cspace, tree_path)
    if target_distance is None or clearance == 0.0 or simplified is tree_path:
        return simplified

    def samples(path: np.ndarray):
        yield path[0]
        for a, b in zip(path[:-1], path[1:]):
            yield from cspace.interpolate(a, b, resolution)

    # distances capped at the clearance: only how far below it a path comes matters
    closest = min(float(target_distance(x, clearance)) for x in samples(simplified))
    if closest >= clearance or any(float(target_distance(x, clearance)) <= closest for x in samples(tree_path)):
        return simplified
    log.debug("the simplified transit passes %.2f mm from the target (clearance %.1f mm), the tree path farther; "
              "keeping the tree path", closest * 1000, clearance * 1000)
    return tree_path


def approach_frame(z: np.ndarray, roll_ref: np.ndarray | None):
    """Target orientation of an approach along unit z (3,): z itself (smallest turn, roll kept) if
    roll_ref is None, else the frame R_world_tcp (3, 3) whose x axis is roll_ref made normal to z."""
    if roll_ref is None:
        return z
    x_axis = roll_ref - float(np.dot(roll_ref, z)) * z
    norm = float(np.linalg.norm(x_axis))
    if norm < 1e-6:  # roll_ref along z: any normal will do
        x_axis = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
        norm = float(np.linalg.norm(x_axis))
    x_axis = x_axis / norm
    return np.column_stack([x_axis, np.cross(z, x_axis), z])


OPEN_DIRECTIONS = 200  # candidate approach axes when rays are tested
RAY_RANGE_M = (0.02, 0.25)  # the part of each ray (from the object centre) whose clearance counts
RAY_SAMPLES = 8
# Ray clearances per target (they depend on the scene only): repeated queries on one problem, as in
# a benchmark over seeds, test the rays once.
_RAY_CLEARANCE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def open_directions(target, fraction: float) -> tuple[np.ndarray, np.ndarray] | None:
    """The open directions from the object centre: unit vectors (k, 3) along which the ray keeps
    at least ``fraction`` of the best ray's clearance to the obstacles (the free sides of a bin or
    a shelf compartment), and by how much each exceeds that threshold, m (k,). None when the target
    gives no ``clearance(points (m, 3)) -> (m,)``."""
    clearance = getattr(target, "clearance", None)
    if clearance is None:
        return None
    directions = sphere_directions(OPEN_DIRECTIONS)
    openness = _RAY_CLEARANCE.get(target)
    if openness is None:
        t = np.linspace(*RAY_RANGE_M, RAY_SAMPLES)
        points = np.asarray(target.center)[None, None, :] + t[None, :, None] * directions[:, None, :]
        openness = clearance(points.reshape(-1, 3)).reshape(len(directions), len(t)).min(axis=1)
        _RAY_CLEARANCE[target] = openness
    margin = openness - fraction * openness.max()
    keep = margin >= 0
    return directions[keep], margin[keep]


OPEN_CONE_COS = math.cos(math.radians(30.0))


def open_axis(open_dirs: np.ndarray, margins: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """The open side (unit (3,), from the object outward) nearest ``direction`` (3,): the mean of
    the open directions (k, 3) within 30 degrees of the open direction nearest it, weighted by
    their margins (k,) (see :func:`open_directions`), so that the axis points into the middle of
    an opening rather than along its rim."""
    nearest = open_dirs[int(np.argmax(open_dirs @ direction))]
    cone = open_dirs @ nearest >= OPEN_CONE_COS
    mean = (margins[cone] + 1e-9) @ open_dirs[cone]
    return mean / np.linalg.norm(mean)


def sphere_directions(n: int) -> np.ndarray:
    """n nearly evenly spread unit vectors (Fibonacci sphere), shape (n, 3)."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(1.0 - z * z)
    phi = math.pi * (3.0 - math.sqrt(5.0)) * i
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


class HeldChecks:
    """Configuration spaces with the object held, one per grasp, and the checks made in them."""

    def __init__(self, cspace: ConfigSpace, problem: GraspProblem):
        self._cspace, self._problem = cspace, problem
        self.checks = 0
        self._last: ConfigSpace | None = None

    def space_for(self, x_closed: np.ndarray) -> ConfigSpace | None:
        """The space with the object held as grasped at x_closed; None without held_validity."""
        if self._problem.held_validity is None:
            return None
        if self._last is not None:
            self.checks += self._last.checks
        c = self._cspace
        self._last = ConfigSpace(c.names, c.lower, c.upper, self._problem.held_validity(x_closed),
                                 resolution=c.resolution)
        return self._last

    @property
    def total(self) -> int:
        return self.checks + (0 if self._last is None else self._last.checks)


def lift_path(model: PlanningModel, space: ConfigSpace, x_closed: np.ndarray, *, height: float,
              direction, limits: StepLimits, tolerance: float, max_steps: int) -> np.ndarray | None:
    """Lift the closed hand by ``height`` (m) along ``direction`` (3,) keeping its approach axis:
    configurations (k, n) from x_closed, or None if blocked."""
    direction = np.asarray(direction, dtype=float)
    T0 = model.tcp_pose(x_closed)
    p_goal = T0[:3, 3] + height * direction / np.linalg.norm(direction)
    return cartesian_path(model, space, x_closed, p_goal, T0[:3, 2], limits, tolerance=tolerance,
                          max_steps=max_steps)


def close_waypoints(x_grasp: np.ndarray, outcome: GraspOutcome) -> np.ndarray:
    """Planning configurations (m, n) of the "close" segment from x_grasp: the evaluator's closing
    motion when it gives one (fingers stopping one by one), else the straight line to x_closed."""
    if outcome.close_path is None:
        return np.array([x_grasp, outcome.x_closed])
    path = np.array(outcome.close_path, dtype=float)
    path[0] = x_grasp  # the same configuration (the approach ends where the closing starts)
    return path


@dataclass(frozen=True)
class _Candidate:
    node: int  # tree index of the grasp configuration (hand in pre-shape)
    approach_start: int  # tree index where the approach that reached it began
    outcome: GraspOutcome
    lift: np.ndarray  # (k, n) lift configurations after closing, k >= 1 (first = x_closed)


class _Tree:
    """Tree nodes with parents and cached tcp positions, in growable numpy arrays."""

    def __init__(self, n: int, capacity: int = 1024):
        self.X = np.zeros((capacity, n))
        self.p_tcp = np.zeros((capacity, 3))
        self.parent = np.full(capacity, -1, dtype=int)
        self.size = 0

    def add(self, x: np.ndarray, p_tcp: np.ndarray, parent: int) -> int:
        if self.size == len(self.X):
            self.X = np.vstack([self.X, np.zeros_like(self.X)])
            self.p_tcp = np.vstack([self.p_tcp, np.zeros_like(self.p_tcp)])
            self.parent = np.concatenate([self.parent, np.full(len(self.parent), -1, dtype=int)])
        i = self.size
        self.X[i], self.p_tcp[i], self.parent[i] = x, p_tcp, parent
        self.size += 1
        return i

    def path_to(self, i: int) -> list[int]:
        """Node indices from the root to node i."""
        out = []
        while i >= 0:
            out.append(i)
            i = int(self.parent[i])
        return out[::-1]


PRIOR = 2  # the kind of grasp step that approaches a grasp of the prior (0: direct, 1: pre-grasp)
PRIOR_ARRIVAL_M = 0.01  # a prior grasp closes only when its approach ends this near its tcp position (or touches)
PRIOR_MIN_RETREAT_M = 0.03  # the shortest straight way into a prior grasp that is used
PRIOR_RAY_RANGE_M = (0.05, 0.45)  # the ray back along a prior grasp's approach: the hand and the wrist behind it
PRIOR_CLOSED_SIDE_WEIGHT = 0.02  # draw weight of a prior grasp entering from a side the rays found closed
PRIOR_CONNECTS = 3  # tree extensions toward one prior grasp's pre-grasp before it is dropped


class GraspRRT(ob.Planner):
    """Grasp-RRT as an OMPL planner.

    Args:
        cspace: the planning configuration space (its validity checker is ``problem.is_valid``).
        problem: the query; the start state comes from the problem definition set on the planner.
        params: planner parameters.
        rng: the source of every random choice the planner makes.

    ``solve`` takes a termination condition (or a time in s), reads the start from the problem
    definition, adds the transit-plus-approach path to it on success and returns an OMPL
    ``PlannerStatus``; :meth:`result` gives the full plan (segments, grasp, statistics).
    """

    def __init__(self, cspace: ConfigSpace, problem: GraspProblem, params: GraspRRTParams,
                 rng: np.random.Generator):
        super().__init__(cspace.si, "GraspRRT")
        self._cspace = cspace
        self._problem = problem
        self._params = params
        self._rng = rng
        self._bins = sphere_directions(params.direction_bins)
        self.clear()

    # -- OMPL interface ---------------------------------------------------------------------------

    def clear(self) -> None:
        self._tree = _Tree(self._cspace.dim)
        self._bin_of = np.zeros(1024, dtype=int)
        self._bin_uses = np.zeros(len(self._bins), dtype=int)
        self._bin_blocked = np.zeros(len(self._bins), dtype=int)
        self._tried = np.zeros(1024, dtype=bool)
        self._candidates: list[_Candidate] = []
        self._hypotheses = 0
        self._evaluated = 0
        # where grasp attempts ended (PlanStats' failure counters)
        self._ends = dict.fromkeys(("approaches_unreachable", "approaches_blocked", "closings_failed", "closings_weak",
                                    "lifts_blocked", "grasp_goals"), 0)
        self._iterations = 0
        self._checks_before = self._cspace.checks
        self._held = HeldChecks(self._cspace, self._problem)
        self._elapsed = 0.0
        self._start_valid = True
        # grasp steps and force-closure closings per kind of approach: [direct, pre-grasp, prior]
        self._kind_tries = np.zeros(3)
        self._kind_closures = np.zeros(3)
        prior = self._problem.grasp_prior
        self._prior_tried = np.zeros(0 if prior is None else len(prior), dtype=bool)  # done with
        self._prior_connects = np.zeros(len(self._prior_tried), dtype=int)
        self._prior_x: dict[int, np.ndarray | None] = {}  # pre-grasp configurations solved so far
        self._open = None
        if self._params.p_pregrasp > 0:
            self._open = open_directions(self._problem.target, self._params.open_fraction)
        self._prior_weight = np.ones(len(self._prior_tried))
        clearance = getattr(self._problem.target, "clearance", None)
        if prior is not None and len(prior) and clearance is not None:
            # grasps entering along a free side of the target first (out of a shelf's front, a bin's
            # top): the ray back along the approach keeps at least open_fraction of the best such
            # ray's clearance to the obstacles, as far as the arm behind the hand reaches
            t = np.linspace(*PRIOR_RAY_RANGE_M, RAY_SAMPLES)
            points = prior.T_world_tcp[:, None, :3, 3] - t[None, :, None] * prior.T_world_tcp[:, None, :3, 2]
            ray_clearance = clearance(points.reshape(-1, 3)).reshape(len(prior), len(t)).min(axis=1)
            free = ray_clearance >= self._params.open_fraction * ray_clearance.max()
            self._prior_weight = np.where(free, 1.0, PRIOR_CLOSED_SIDE_WEIGHT)
        given = self._problem.grasp_hypotheses
        self._given_left = [] if given is None else list(range(len(given)))

    def solve(self, ptc) -> ob.PlannerStatus:
        if isinstance(ptc, (int, float)):
            ptc = ob.timedPlannerTerminationCondition(float(ptc))
        t0 = time.perf_counter()
        self.clear()
        start = self.getPlannerInputStates().nextStart()
        if start is None:
            self._start_valid = False
            return ob.PlannerStatus(ob.PlannerStatus.INVALID_START)
        x0 = self._cspace.to_array(start)
        if not self._cspace.is_valid(x0):
            self._start_valid = False
            return ob.PlannerStatus(ob.PlannerStatus.INVALID_START)
        self._add(x0, -1)
        budget = self._params.max_iterations
        while not ptc() and (budget is None or self._iterations < budget):
            signals.check()  # a Ctrl-C that a library swallowed on the way (see graspplan.signals)
            self._iterations += 1
            if self._rng.random() < self._params.p_grasp:
                self._grasp_step()
            else:
                self._explore_step()
            if self._candidates and not self._params.anytime:
                break
        self._elapsed = time.perf_counter() - t0
        if not self._candidates:
            return ob.PlannerStatus(ob.PlannerStatus.TIMEOUT)
        best = self._best()
        path = og.PathGeometric(self._cspace.si, [self._cspace.to_state(self._tree.X[i])
                                                  for i in self._tree.path_to(best.node)])
        self.getProblemDefinition().addSolutionPath(path, False, 0.0, self.getName())
        return ob.PlannerStatus(ob.PlannerStatus.EXACT_SOLUTION)

    # -- tree growth ------------------------------------------------------------------------------

    def _add(self, x: np.ndarray, parent: int) -> int:
        p_tcp = self._problem.model.tcp_pose(x)[:3, 3]
        i = self._tree.add(x, p_tcp, parent)
        if i >= len(self._bin_of):
            self._bin_of = np.concatenate([self._bin_of, np.zeros_like(self._bin_of)])
            self._tried = np.concatenate([self._tried, np.zeros_like(self._tried)])
        direction = p_tcp - self._problem.target.center
        self._bin_of[i] = int(np.argmax(self._bins @ direction))
        return i

    def _explore_step(self) -> None:
        n_arm = self._problem.model.n_arm
        tree = self._tree
        x_rand = tree.X[0].copy()  # hand coordinates stay in the start's pre-shape
        x_rand[:n_arm] = self._rng.uniform(self._cspace.lower[:n_arm], self._cspace.upper[:n_arm])
        d = np.linalg.norm(tree.X[: tree.size, :n_arm] - x_rand[:n_arm], axis=1)
        i_near = int(np.argmin(d))
        x_near = tree.X[i_near]
        if d[i_near] > self._params.step_size:
            x_rand = x_near + (x_rand - x_near) * (self._params.step_size / d[i_near])
        if self._cspace.motion_valid(x_near, x_rand):
            self._add(x_rand, i_near)

    def _select_grasp_node(self) -> int | None:
        """An untried node near the object from the least-used direction bin, or the untried node
        nearest the object; None if every node has been tried."""
        size = self._tree.size
        untried = ~self._tried[:size]
        if not untried.any():
            return None
        dist = np.linalg.norm(self._tree.p_tcp[:size] - self._problem.target.center, axis=1)
        near = np.flatnonzero(untried & (dist <= self._params.near_radius))
        if len(near) == 0:
            candidates = np.flatnonzero(untried)
            return int(candidates[np.argmin(dist[candidates])])
        bins = self._bin_of[near]
        used = np.unique(bins)
        load = self._bin_uses[used] + self._params.blocked_penalty * self._bin_blocked[used]
        least = used[load == load.min()]
        chosen_bin = int(self._rng.choice(least))
        self._bin_uses[chosen_bin] += 1
        return int(self._rng.choice(near[bins == chosen_bin]))

    def _grasp_step(self) -> None:
        if not self._prior_tried.all() and self._rng.random() < self._prior_share():
            self._prior_step()
            return
        i = self._select_grasp_node()
        if i is None:
            return
        self._tried[i] = True
        params = self._params
        x = self._tree.X[i].copy()
        T_given = self._given_hypothesis(self._tree.p_tcp[i])
        if T_given is not None:
            self._enter_given(i, x, T_given)
            return
        p_target = self._hypothesis(self._tree.p_tcp[i])
        # A random roll about the approach axis (as a reference direction the hand's x axis follows).
        roll_ref = self._rng.normal(size=3) if params.random_roll else None
        self._hypotheses += 1
        node, axis = i, None
        kind = int(self._rng.random() < self._pregrasp_share())
        self._kind_tries[kind] += 1
        if kind:
            offset = self._tree.p_tcp[i] - p_target
            axis = -offset / max(float(np.linalg.norm(offset)), 1e-12)
            if self._open is not None:
                axis = -open_axis(*self._open, -axis)
            p_pre = p_target - params.pregrasp_distance * axis
            node, x, stop = self._approach(node, x, p_pre, approach_frame(axis, roll_ref), roll_ref)
            if np.linalg.norm(self._tree.p_tcp[node] - p_pre) > params.grasp_distance:
                self._bin_blocked[self._bin_of[i]] += 1
                self._count_stopped(stop)
                return
            # Another roll at the same pre-grasp is cheap and often fits where the last did not
            # (a finger toward a wall or toward a corner).
            for attempt in range(1 + (params.roll_retries if params.random_roll else 0)):
                if attempt:
                    roll_ref = self._rng.normal(size=3)
                    self._kind_tries[kind] += 1
                if self._enter(i, kind, node, x, p_target, approach_frame(axis, roll_ref), roll_ref):
                    return
            return
        self._enter(i, kind, node, x, p_target, None, roll_ref)

    def _given_hypothesis(self, p_tcp: np.ndarray) -> np.ndarray | None:
        """The next of the problem's own grasp poses (``grasp_hypotheses``) for a node with its tcp
        at p_tcp (3,): of those not tried yet, the one whose approach axis points most nearly from the
        node to its grasp centre (the hand comes from the node's side); None once all were tried."""
        if not self._given_left:
            return None
        poses = self._problem.grasp_hypotheses
        left = np.array(self._given_left)
        toward = poses[left, :3, 3] - p_tcp
        toward /= np.maximum(np.linalg.norm(toward, axis=1, keepdims=True), 1e-12)
        k = int(left[np.argmax(np.sum(poses[left, :3, 2] * toward, axis=1))])  # first one wins ties
        self._given_left.remove(k)
        return poses[k]

    def _enter_given(self, i: int, x: np.ndarray, T_world_tcp: np.ndarray) -> bool:
        """A grasp step to a given grasp pose (4, 4) from node i: to its pre-grasp point out on its
        approach axis, turned to its orientation, then straight in; True if it became a candidate."""
        params = self._params
        self._hypotheses += 1
        self._kind_tries[1] += 1
        p_target, axis, R = T_world_tcp[:3, 3], T_world_tcp[:3, 2], T_world_tcp[:3, :3]
        p_pre = p_target - params.pregrasp_distance * axis
        node, x, _ = self._approach(i, x, p_pre, R, None)
        if np.linalg.norm(self._tree.p_tcp[node] - p_pre) > params.grasp_distance:
            self._bin_blocked[self._bin_of[i]] += 1
            return False
        return self._enter(i, 1, node, x, p_target, R, None)

    def _enter(self, i: int, kind: int, node: int, x: np.ndarray, p_target: np.ndarray, orientation,
               roll_ref) -> bool:
        """Approach p_target from tree node ``node`` (configuration x; the grasp step began at node
        i), close the hand, score the grasp and plan the lift; True if it became a candidate."""
        problem, params = self._problem, self._params
        node, x, stop = self._approach(node, x, p_target, orientation, roll_ref)
        p_tcp = self._tree.p_tcp[node]
        if kind == PRIOR:  # a grasp of the set closes where the set has it, not anywhere near
            short = np.linalg.norm(p_tcp - p_target) > PRIOR_ARRIVAL_M
        else:
            short = np.linalg.norm(problem.target.closest_point(p_tcp) - p_tcp) > params.grasp_distance
        if stop != "target" and short:
            self._bin_blocked[self._bin_of[i]] += 1
            self._count_stopped(stop)
            return False
        self._tried[node] = True
        self._evaluated += 1
        outcome = problem.evaluator.close_and_score(x)
        if not (outcome.n_contacts >= problem.evaluator.required_contacts and outcome.force_closure):
            self._ends["closings_failed"] += 1
            return False
        self._kind_closures[kind] += 1
        if outcome.epsilon < params.min_epsilon:
            self._ends["closings_weak"] += 1
            return False
        lift = self._lift(outcome.x_closed)
        if lift is None:
            self._ends["lifts_blocked"] += 1
            return False
        if outcome.adjustment is not None:
            for x_adjusted in outcome.adjustment:  # collision-free (the evaluator checked them)
                node = self._add(x_adjusted, node)
                self._tried[node] = True
        log.debug("grasp found at node %d: %d contacts, epsilon %.4f, score %.4f",
                  node, outcome.n_contacts, outcome.epsilon, outcome.score)
        self._candidates.append(_Candidate(node=node, approach_start=i, outcome=outcome, lift=lift))
        self._ends["grasp_goals"] += 1
        return True

    def _count_stopped(self, stop: str) -> None:
        """Count an approach that stopped short of its target: blocked by an obstacle, or out of
        the arm's reach (a joint limit, no progress)."""
        self._ends["approaches_blocked" if stop == "collision" else "approaches_unreachable"] += 1

    def _prior_share(self) -> float:
        """Probability that the next grasp step approaches a grasp of the prior (see ``p_prior``)."""
        p = self._params.p_prior
        tries, closures = self._kind_tries, self._kind_closures
        if p in (0.0, 1.0) or tries[2] == 0 or tries[:2].sum() == 0:
            return p
        rate_prior = (closures[2] + 1.0) / (tries[2] + 2.0)
        rate_other = (closures[:2].sum() + 1.0) / (tries[:2].sum() + 2.0)
        return float(p * rate_prior / (p * rate_prior + (1.0 - p) * rate_other))

    def _prior_step(self) -> None:
        """A grasp step toward a grasp of the prior: its pre-shape and pre-grasp pose, then straight
        along its approach to it. With the problem's ``ik``, the pre-grasp configuration is solved
        once (seeded from the tree node whose tcp is nearest) and the tree is extended toward it in
        joint space (RRT-Connect's connect); a grasp whose pre-grasp the tree did not reach is drawn
        again later, up to ``PRIOR_CONNECTS`` times, each time from the tree grown closer. Without
        ``ik``, the tcp moves to the pre-grasp by Jacobian steps from that nearest node."""
        prior, params, n_arm = self._problem.grasp_prior, self._params, self._problem.model.n_arm
        open_grasps = np.flatnonzero(~self._prior_tried)
        weight = self._prior_weight[open_grasps] * np.exp(
            (prior.score[open_grasps] - prior.score[open_grasps].max()) / params.prior_temperature)
        j = int(self._rng.choice(open_grasps, p=weight / weight.sum()))
        self._prior_connects[j] += 1
        self._prior_tried[j] = self._problem.ik is None or self._prior_connects[j] >= PRIOR_CONNECTS
        self._hypotheses += 1
        self._kind_tries[PRIOR] += 1
        T_world_tcp = prior.T_world_tcp[j]
        R_world_tcp, p_grasp = T_world_tcp[:3, :3], T_world_tcp[:3, 3]
        # back along the grasp's axis as far as the hand was found free in its pre-shape
        p_pre = p_grasp - prior.approach_distance * R_world_tcp[:, 2]
        size = self._tree.size
        i = int(np.argmin(np.linalg.norm(self._tree.p_tcp[:size] - p_pre, axis=1)))
        if self._problem.ik is not None:
            x_pre = self._prior_pregrasp(j, i, p_pre, R_world_tcp)
            if x_pre is None:
                self._prior_tried[j] = True
                self._ends["approaches_unreachable"] += 1
                return
            node = self._connect(x_pre)
            if node is None:
                self._ends["approaches_blocked"] += 1
                return
            self._prior_tried[j] = True
            i, x = node, self._tree.X[node].copy()  # the approach starts at the pre-grasp
        else:
            node, x = i, self._tree.X[i].copy()
            u = prior.u_preshape[j]
            if not np.allclose(x[n_arm:], u):
                x_shaped = x.copy()
                x_shaped[n_arm:] = u
                if not (self._cspace.within_bounds(x_shaped) and self._cspace.motion_valid(x, x_shaped)):
                    self._bin_blocked[self._bin_of[i]] += 1
                    self._ends["approaches_blocked"] += 1
                    return
                node, x = self._add(x_shaped, i), x_shaped
            node, x, stop = self._approach(node, x, p_pre, R_world_tcp, None)
            if np.linalg.norm(self._tree.p_tcp[node] - p_pre) > params.grasp_distance:
                self._bin_blocked[self._bin_of[i]] += 1
                self._count_stopped(stop)
                return
        self._enter(i, PRIOR, node, x, p_grasp, R_world_tcp, None)

    def _prior_pregrasp(self, j: int, i: int, p_pre: np.ndarray, R_world_tcp: np.ndarray) -> np.ndarray | None:
        """The pre-grasp configuration of prior grasp j, or None: the grasp's IK (seeded from tree
        node i, in the grasp's pre-shape), then the tcp backed out straight along the approach to
        p_pre (3,) by Jacobian steps, every motion collision-free (so that the arm's way in is the
        one it backed out along). Solved once per grasp."""
        if j not in self._prior_x:
            prior, params = self._problem.grasp_prior, self._params
            x_seed = self._tree.X[i].copy()
            x_seed[self._problem.model.n_arm:] = prior.u_preshape[j]
            x_grasp = self._problem.ik(prior.T_world_tcp[j], x_seed, self._rng)
            x_pre = None
            if x_grasp is not None and self._cspace.within_bounds(x_grasp):
                x_pre = self._retreat(x_grasp, p_pre, R_world_tcp)
            self._prior_x[j] = x_pre
        return self._prior_x[j]

    def _retreat(self, x_grasp: np.ndarray, p_pre: np.ndarray, R_world_tcp: np.ndarray) -> np.ndarray | None:
        """Back the tcp out of x_grasp (n,) straight toward p_pre (3,) keeping R_world_tcp (3, 3),
        by collision-free Jacobian steps, as far as it goes: the configuration where it stopped,
        or None if that is less than ``PRIOR_MIN_RETREAT_M`` out (in a shelf compartment or a bin
        the arm may meet a wall before the full distance)."""
        model, params = self._problem.model, self._params
        p_grasp, x = model.tcp_pose(x_grasp)[:3, 3], x_grasp
        for _ in range(params.approach_steps):
            if np.linalg.norm(p_pre - model.tcp_pose(x)[:3, 3]) <= params.position_tolerance:
                break
            x_new = cartesian_step(model, x, p_pre, R_world_tcp, params.limits)
            if not (self._cspace.within_bounds(x_new) and self._cspace.motion_valid(x, x_new)):
                break
            x = x_new
        return x if np.linalg.norm(model.tcp_pose(x)[:3, 3] - p_grasp) >= PRIOR_MIN_RETREAT_M else None

    def _connect(self, x_goal: np.ndarray) -> int | None:
        """Extend the tree from its node nearest x_goal (n,) (arm joints) toward it by valid
        motions of at most ``step_size``, each joining the tree; the node at x_goal, or None when
        a motion is blocked first."""
        n_arm, tree, step = self._problem.model.n_arm, self._tree, self._params.step_size
        d = np.linalg.norm(tree.X[: tree.size, :n_arm] - x_goal[:n_arm], axis=1)
        node = int(np.argmin(d))
        x = tree.X[node]
        while True:
            gap = float(np.linalg.norm(x_goal[:n_arm] - x[:n_arm]))
            x_next = x_goal if gap <= step else x + (x_goal - x) * (step / gap)
            if not self._cspace.motion_valid(x, x_next):
                return None
            node, x = self._add(x_next, node), x_next
            if x_next is x_goal:
                return node

    def _pregrasp_share(self) -> float:
        """Probability that the next grasp step enters along a free side (see ``p_pregrasp``)."""
        p = self._params.p_pregrasp
        if p in (0.0, 1.0) or not self._kind_tries[:2].all():
            return p
        rate = (self._kind_closures[:2] + 1.0) / (self._kind_tries[:2] + 2.0)
        weighted = np.array([1.0 - p, p]) * rate
        return float(weighted[1] / weighted.sum())

    def _approach(self, node: int, x: np.ndarray, p_target: np.ndarray, orientation, roll_ref):
        """Jacobian steps of the tcp from tree node ``node`` (configuration x) toward p_target (3,),
        each collision-free step joining the tree. ``orientation`` (a fixed target frame, see
        :func:`approach_frame`) or None: turn the hand toward the target on the way. Stops at the
        target, at a joint limit, at a collision or when the distance grows. Returns the last
        node, its configuration and why it stopped: "target" (the step that stopped it touched only
        the target), "collision" (it touched something else), "limit" (a joint limit) or
        "stopped" (arrived, the distance grew, or the steps ran out)."""
        problem, params = self._problem, self._params
        previous = math.inf
        for _ in range(params.approach_steps):
            error = p_target - problem.model.tcp_pose(x)[:3, 3]
            dist = float(np.linalg.norm(error))
            if dist <= params.position_tolerance or dist > previous:
                break  # reached, or the distance grows: trapped
            previous = dist
            target_frame = orientation
            # Near the target the direction to it is ill-defined: keep the axis.
            if target_frame is None and dist > 5 * params.position_tolerance:
                target_frame = approach_frame(error / dist, roll_ref)
            x_new = cartesian_step(problem.model, x, p_target, target_frame, params.limits)
            if not self._cspace.within_bounds(x_new):
                return node, x, "limit"  # trapped by a joint limit
            if not self._cspace.motion_valid(x, x_new):
                # The hand reaching the object is the arrival; anything else traps the approach.
                touched = problem.touches_target is not None and bool(problem.touches_target(x_new))
                return node, x, "target" if touched else "collision"
            node = self._add(x_new, node)
            x = x_new
        return node, x, "stopped"

    def _hypothesis(self, p_tcp: np.ndarray) -> np.ndarray:
        """The point (3,) the tcp approaches from p_tcp (3,): the closest surface point (pushed
        ``approach_depth`` further along the approach), or the object centre."""
        target, params = self._problem.target, self._params
        if params.aim == "center":
            return np.array(target.center, dtype=float)
        p_surface = target.closest_point(p_tcp)
        inward = p_surface - p_tcp
        return p_surface + params.approach_depth * inward / max(float(np.linalg.norm(inward)), 1e-12)

    def _lift(self, x_closed: np.ndarray) -> np.ndarray | None:
        """Configurations lifting the closed hand by lift_height, (k, n); None if it is blocked."""
        problem, params = self._problem, self._params
        space = None if params.lift_height == 0 else self._held.space_for(x_closed)
        if space is None:
            return x_closed[None, :]
        return lift_path(problem.model, space, x_closed, height=params.lift_height,
                         direction=params.lift_direction, limits=params.limits,
                         tolerance=params.position_tolerance, max_steps=params.approach_steps)

    # -- results ----------------------------------------------------------------------------------

    def _best(self) -> _Candidate:
        return max(self._candidates, key=lambda c: c.outcome.score)  # first one wins ties

    def stats(self) -> PlanStats:
        return PlanStats(
            planning_time_s=self._elapsed,
            tree_size=self._tree.size,
            collision_checks=self._cspace.checks - self._checks_before + self._held.total,
            grasp_hypotheses=self._hypotheses,
            grasps_evaluated=self._evaluated,
            iterations=self._iterations,
            **self._ends,
        )

    def result(self, seed: int | None = None) -> PlanResult:
        """The plan of the last ``solve``: segments transit, approach, close (and lift)."""
        model = self._problem.model
        names = tuple(model.joint_names)
        if not self._start_valid:
            return PlanResult(status=PlanStatus.START_INVALID, planner="grasp_rrt", joint_names=names,
                              stats=self.stats(), seed=seed,
                              message="start configuration is outside the limits or in collision")
        if not self._candidates:
            status = PlanStatus.NO_GRASP_FOUND if self._evaluated or self._hypotheses else PlanStatus.TIMEOUT
            return PlanResult(status=status, planner="grasp_rrt", joint_names=names, stats=self.stats(),
                              seed=seed, message=f"no grasp passed within {self._elapsed:.3g} s and "
                              f"{self._iterations} iterations ({self._hypotheses} hypotheses, {self._evaluated} closed)")
        best = self._best()
        nodes = self._tree.path_to(best.node)
        k = nodes.index(best.approach_start)
        fine = self._cspace.resolution / DENSE_FACTOR
        transit = transit_path(self._cspace, self._tree.X[nodes[: k + 1]], self._problem.target_distance,
                               self._params.transit_clearance, fine)
        approach = self._tree.X[nodes[k:]]
        if not (self._cspace.path_valid(transit, fine) and self._cspace.path_valid(approach, fine)):
            return PlanResult(status=PlanStatus.PATH_INVALID, planner="grasp_rrt", joint_names=names,
                              stats=self.stats(), seed=seed, message="the plan failed the dense collision re-check")
        x_grasp = approach[-1]
        segments = [
            PathSegment("transit", np.array([model.full_q(x) for x in transit])),
            PathSegment("approach", np.array([model.full_q(x) for x in approach])),
            PathSegment("close", np.array([model.full_q(x) for x in close_waypoints(x_grasp, best.outcome)])),
        ]
        if len(best.lift) > 1:
            segments.append(PathSegment("lift", np.array([model.full_q(x) for x in best.lift]), attached=True))
        outcome = best.outcome
        grasp = GraspChoice(
            q_grasp=model.full_q(x_grasp),
            q_closed=model.full_q(outcome.x_closed),
            T_world_tcp=model.tcp_pose(x_grasp),
            n_contacts=outcome.n_contacts,
            force_closure=outcome.force_closure,
            epsilon=outcome.epsilon,
            score=outcome.score,
            scores=outcome.scores,
            **grasp_force_fields(outcome.forces),
        )
        return PlanResult(status=PlanStatus.SOLVED, planner="grasp_rrt", joint_names=names,
                          segments=tuple(segments), grasp=grasp, stats=self.stats(), seed=seed)


def plan_grasp_rrt(problem: GraspProblem, *, time_limit: float, seed: int,
                   params: GraspRRTParams | None = None) -> PlanResult:
    """Run Grasp-RRT on one query; deterministic under ``seed`` unless the time limit cuts it short
    (``params.max_iterations`` gives a budget that does not depend on the machine's speed).

    Bad input (a time limit <= 0, a start of the wrong shape) gives status INVALID_INPUT, a start
    outside the limits or in collision START_INVALID; neither raises.
    """
    params = params or GraspRRTParams()
    model = problem.model
    names = tuple(model.joint_names)
    if not (isinstance(time_limit, (int, float)) and math.isfinite(time_limit) and time_limit > 0):
        return PlanResult(status=PlanStatus.INVALID_INPUT, planner="grasp_rrt", joint_names=names, seed=seed,
                          message=f"time_limit: expected a finite number > 0 s, got {time_limit!r}")
    try:
        x_start = check_configuration(problem.x_start, len(model.coordinate_names), "x_start")
    except ValueError as exc:
        return PlanResult(status=PlanStatus.INVALID_INPUT, planner="grasp_rrt", joint_names=names, seed=seed,
                          message=str(exc))
    cspace = ConfigSpace(model.coordinate_names, model.lower, model.upper, problem.is_valid,
                         resolution=params.resolution, is_valid_batch=problem.is_valid_batch)
    seed_ompl(seed)
    planner = GraspRRT(cspace, problem, params, np.random.default_rng(seed))
    pdef = ob.ProblemDefinition(cspace.si)
    pdef.addStartState(cspace.to_state(x_start))
    planner.setProblemDefinition(pdef)
    planner.solve(ob.timedPlannerTerminationCondition(float(time_limit)))
    return planner.result(seed=seed)
