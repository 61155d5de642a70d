"""The planners' Protocols implemented for a real robot in a loaded scene.

:func:`problem_from_scene` builds a :class:`~graspplan.planning.problem.GraspProblem` from a
:class:`graspplan.scene.Scene`: planning coordinates are the arm joints plus the hand's actuated
coordinates, collision tests go through the scene's :class:`~graspplan.scene.CollisionWorld`,
closing uses ``hand.close_until_contact`` and scoring :func:`graspplan.grasp.analyze` with the
ranking's combined score (quality, clearance, reachability). :func:`ranked_goals` turns a ranking
of a grasp set into the baseline's :class:`~graspplan.planning.baseline.GraspGoal` sequence, and
:func:`grasp_prior` its best collision-free grasps into Grasp-RRT's
:class:`~graspplan.planning.problem.GraspPrior`.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Iterator

import numpy as np
import trimesh

from graspplan.errors import ContactError, InputError, KinematicsError
from graspplan.geometry.surface import EDGE_CONTACT_ANGLE_DEG, pushes_off_edge
from graspplan.planning.baseline import GraspGoal
from graspplan.planning.cartesian import StepLimits, cartesian_path
from graspplan.planning.problem import GraspOutcome, GraspPrior, GraspProblem
from graspplan.planning.space import ConfigSpace, ValidityFn
from graspplan.ranges import FRICTION_MARGIN, check_value

log = logging.getLogger(__name__)


class RobotPlanningModel:
    """:class:`~graspplan.planning.problem.PlanningModel` of a RobotModel: x = (q_arm, u_hand)."""

    def __init__(self, robot):
        self.robot = robot
        self.hand = robot.hand
        self.arm_indices = np.asarray(robot.arm_indices)
        self.hand_indices = np.asarray(robot.hand_indices)
        self.n_arm = len(self.arm_indices)
        self.coordinate_names = tuple(robot.joint_names[i] for i in self.arm_indices) + tuple(self.hand.actuated_names)
        self.lower = np.concatenate([robot.lower[self.arm_indices], self.hand.u_lower])
        self.upper = np.concatenate([robot.upper[self.arm_indices], self.hand.u_upper])
        self.joint_names = tuple(robot.joint_names)
        self._q_template = np.array(robot.q_home, dtype=float)
        self._palm_index = robot.link_names.index(self.hand.palm_link)

    def full_q(self, x: np.ndarray) -> np.ndarray:
        q = self._q_template.copy()
        q[self.arm_indices] = x[: self.n_arm]
        q[self.hand_indices] = self.hand.expand(x[self.n_arm :])
        return q

    def full_q_batch(self, X: np.ndarray) -> np.ndarray:
        """Full joint vectors (m, n_dof) of planning configurations X (m, n)."""
        Q = np.tile(self._q_template, (len(X), 1))
        Q[:, self.arm_indices] = X[:, : self.n_arm]
        Q[:, self.hand_indices] = X[:, self.n_arm :] @ self.hand.coupling.T
        return Q

    def x_of(self, q: np.ndarray) -> np.ndarray:
        """Planning coordinates (n,) of a full joint vector (hand coordinates by least squares)."""
        q = np.asarray(q, dtype=float)
        return np.concatenate([q[self.arm_indices], self.hand.contract(q[self.hand_indices])])

    def tcp_pose(self, x: np.ndarray) -> np.ndarray:
        return self.robot.tool_pose(self.full_q(x), frame="tcp")

    def tcp_jacobian(self, x: np.ndarray) -> np.ndarray:
        return self.robot.jacobian(self.full_q(x), frame="tcp")

    def palm_pose(self, x: np.ndarray) -> np.ndarray:
        """T_world_palm (4, 4)."""
        return self.robot.link_transforms(self.full_q(x))[self._palm_index]


class MeshTarget:
    """:class:`~graspplan.planning.problem.GraspTarget` of a scene object (surface from its mesh).

    ``clearance(points (m, 3)) -> (m,)``: distance of world points to the nearest obstacle (the
    target excluded), m; Grasp-RRT aims its approaches along the free sides with it.
    """

    def __init__(self, obj, clearance=None):
        self.clearance = clearance
        T = np.asarray(obj.T_world_obj, dtype=float)
        self.center = T[:3, :3] @ obj.center_of_mass + T[:3, 3]
        self._query = trimesh.proximity.ProximityQuery(obj.mesh_world)

    def closest_point(self, p_world: np.ndarray) -> np.ndarray:
        points, _, _ = self._query.on_surface(np.asarray(p_world, dtype=float)[None, :])
        return points[0]


_SIX = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0],
                 [0.0, -1.0, 0.0]])
_GRAVITY = _SIX[:1]
LOAD_DIRECTIONS = {
    "gravity": (_GRAVITY,),
    "six": (_SIX,),
    "six_or_gravity": (_SIX, _GRAVITY),
}
"""Per mode, the sets of unit directions of the weight in the evaluator's load cases (world frame, each
set's first straight down), tried in turn until the actuators can hold one (the last set decides otherwise)."""


def required_contacts(hand) -> int:
    """Contacts a grasp needs: 3 for a hand of three or more fingers, 2 (one jaw pair) otherwise."""
    return 3 if len(hand.fingers) >= 3 else 2


class HandGraspEvaluator:
    """:class:`~graspplan.planning.problem.GraspEvaluator`: close the hand on the scene's target and
    score it.

    The fingers close until they touch the target; the obstacles (the table, walls) stop them too,
    so no finger ends in or passes through one. The closing motion is returned with the outcome
    (``close_path``), the plan's "close" segment.

    The grasp must hold ``load_factor`` times the object's weight with every normal force at least
    ``squeeze``: the grasp-force problem gives the contact forces, the hand Jacobian's transpose
    the joint torques and the coupling the actuator efforts
    (:func:`graspplan.grasps.finger_forces.finger_forces`), which must stay within the actuators'
    limits (:func:`graspplan.sim.world.actuator_effort_limits`). The forces come with the outcome.

    The combined score is the weighted mean of quality (epsilon_l1 over ``epsilon_ref``, capped at
    1), clearance (smallest robot-obstacle distance at the closed configuration over
    ``clearance_scale``, capped), reachability (0.5 + 0.5 * manipulability over the robot's
    reference manipulability, capped), with the ranking's weights, and the effort margin
    (1 - the largest actuator effort over its limit) with weight ``effort_weight``.

    Args:
        scene: the loaded scene.
        model: its planning model.
        contact_model: contact model for analysis ("point_friction", "soft_finger", ...).
        epsilon_ref: epsilon_l1 at which the quality score saturates (unit-free).
        clearance_scale: m.
        weights: :class:`graspplan.grasps.params.RankingWeights` (default weights if None).
        centring_range, centring_tolerance: when only one jaw of a parallel-jaw hand touches, the
            palm shift (m) along the jaw axis that makes both touch is searched within +-range to
            the tolerance; the arm moves there (collision-checked) and closes again.
        load_factor: the safety factor on the object's weight (lift accelerations, squeeze
            imbalance); 0 checks only the squeeze.
        load_directions: "gravity": the load is the weight (times the factor) straight down;
            "six": the weight along each of -z, +z, +x, -x, +y, -y of the world in turn, all of
            which the grasp must hold (the hand carries the object through turns and jolts; the
            physics verdict's gravity test applies m g along these six). The forces reported are
            those for the weight straight down. The cases are solved together with the fingers'
            squeezing actuators (:func:`graspplan.sim.schedule.squeezing_actuators`) at one
            effort each, the squeeze the verdict applies: it balances the weight straight down
            exactly and is at least what each other case needs (the largest over independently
            solved cases balanced none of them: on shelf with panda_salisbury, seed 4, the duck
            turned 14.8 deg in the hand during the lift; solved together, it held).
            "six_or_gravity" (the default): the six cases where the actuators can hold them, else
            the weight straight down. The physics verdict squeezes with the reported efforts, so
            this squeezes for the six loads the verdict applies whenever the hand can (measured
            on tabletop_clutter with panda_allegro, seed 2: the same grasp squeezing for the
            weight alone slipped 21 mm under m g along +y, for all six it held), without
            rejecting grasps that hold only the weight (which rejected 22 of 22 closings on seed 4).
        squeeze: least normal force of every contact [N] (the internal force that holds the
            object against what the load factor does not cover).
        friction_margin: in [0, 1): the forces are solved with the object's friction times
            1 - margin, so no planned contact force lies closer than that to its friction cone's
            edge (the default 0.3 plans at the least friction the physics verdict's perturbed
            trials draw, 0.7 of the object's; force closure is judged with the full friction).
            When the actuators cannot apply those forces, the grasp is judged by the forces at
            the full friction (which the 0.7 N m Allegro needs on most tabletop grasps: with the
            margin alone it solved 1 of 5 seeds instead of 5 of 5).
        effort_weight: weight of the effort margin in the combined score (>= 0).
        synergy: the hand synergy the fingers close along (``hand.synergies``; None: each
            finger's own closing direction).
        edge_contact_angle: [deg] a finger pushing on an edge or a vertex (faces meeting at more
            than this) more than this off every face there is rejected, as in synthesis
            (:class:`graspplan.grasps.params.SynthesisParams`).

    Grasps whose contacts lie on fewer distinct fingers than ``required_contacts`` (two links of
    one finger do not oppose each other), that push on an edge off its faces, or that need more
    than the actuators can give are
    returned like grasps without force closure (``force_closure=False``, score 0), so planners
    drop them.
    """

    def __init__(self, scene, model: RobotPlanningModel, *, contact_model: str | None = None,
                 epsilon_ref: float = 0.1, clearance_scale: float = 0.05, weights=None,
                 centring_range: float = 0.02, centring_tolerance: float = 1e-4, load_factor: float = 2.0,
                 squeeze: float = 1.0, effort_weight: float = 1.0, load_directions: str = "six_or_gravity",
                 synergy: str | None = None, friction_margin: float = 0.3,
                 edge_contact_angle: float = EDGE_CONTACT_ANGLE_DEG):
        from graspplan.grasps.params import RankingWeights
        from graspplan.grasps.ranking import obstacle_world, reach_model
        from graspplan.sim.schedule import squeezing_actuators
        from graspplan.sim.world import actuator_effort_limits

        self.scene, self.model = scene, model
        self.hand = scene.robot.hand
        self.required_contacts = required_contacts(self.hand)
        self.contact_model = contact_model or ("soft_finger" if len(self.hand.fingers) == 2 else "point_friction")
        self.epsilon_ref, self.clearance_scale = epsilon_ref, clearance_scale
        self.weights = weights or RankingWeights()
        target = scene.target
        self._T_world_obj = np.asarray(target.T_world_obj, dtype=float)
        self._com_world = self._T_world_obj[:3, :3] @ target.center_of_mass + self._T_world_obj[:3, 3]
        self._torque_scale = float(np.max(np.linalg.norm(target.mesh.vertices - target.center_of_mass, axis=1)))
        self._obstacles = obstacle_world(scene)
        self._closing_obstacles = ClosingObstacles(scene.obstacles, self.hand)
        self.centring_range, self.centring_tolerance = centring_range, centring_tolerance
        world = scene.collision
        self._space = ConfigSpace(model.coordinate_names, model.lower, model.upper,
                                  lambda x: not world.in_collision(model.full_q(x)), resolution=0.01)
        self._manipulability_ref = reach_model(scene.robot).manipulability_ref
        for name, value in (("load_factor", load_factor), ("squeeze", squeeze), ("effort_weight", effort_weight)):
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value >= 0.0):
                raise InputError(f"expected a finite number >= 0, got {value!r}", source="HandGraspEvaluator",
                                 field=name)
        self.load_factor, self.squeeze, self.effort_weight = float(load_factor), float(squeeze), float(effort_weight)
        self.friction_margin = check_value(friction_margin, FRICTION_MARGIN, field="friction_margin",
                                           source="HandGraspEvaluator")
        if load_directions not in LOAD_DIRECTIONS:
            raise InputError(f"expected one of {', '.join(LOAD_DIRECTIONS)}, got {load_directions!r}",
                             source="HandGraspEvaluator", field="load_directions")
        # sets of load cases [N, N m about the com], each with the weight straight down first
        self._load_sets = tuple(np.column_stack([9.81 * target.mass * d, np.zeros((len(d), 3))])
                                for d in LOAD_DIRECTIONS[load_directions])
        self.effort_limits = actuator_effort_limits(scene.robot)
        self._squeezing = squeezing_actuators(self.hand)
        if synergy is not None and synergy not in self.hand.synergies:
            raise InputError(f"unknown synergy {synergy!r}; synergies: {', '.join(self.hand.synergies) or 'none'}",
                             source="HandGraspEvaluator", field="synergy")
        self.synergy = synergy
        self.edge_contact_angle = float(edge_contact_angle)

    def close(self, T_world_palm: np.ndarray, u0: np.ndarray):
        """Close the hand at T_world_palm (4, 4) from u0 on the target, the obstacles near the hand
        stopping fingers too (a :class:`graspplan.robot.hand.ClosingResult`)."""
        obstacles, bounds = self._closing_obstacles.near(T_world_palm)
        return self.hand.close_until_contact(T_world_palm, u0, self.scene.target.mesh, self._T_world_obj,
                                             obstacles=obstacles, obstacle_bounds=bounds, synergy=self.synergy)

    def finger_forces(self, contacts, grasp_contacts, u: np.ndarray, T_world_palm: np.ndarray):
        """The :class:`~graspplan.grasps.finger_forces.FingerForces` of holding ``load_factor``
        times the object's weight (in the load directions) with every normal force at least
        ``squeeze`` and ``friction_margin`` inside the friction cones (if the actuators can;
        else at the cones' edges), for the first set of load cases of ``load_directions`` the
        actuators can hold this way (else the last set's forces at the cones' edges), hand at u
        and T_world_palm (4, 4); ``contacts`` the closing's HandContacts, ``grasp_contacts`` them
        for analysis."""
        from graspplan.grasps.finger_forces import finger_forces

        scales = (1.0 - self.friction_margin, 1.0) if self.friction_margin > 0.0 else (1.0,)
        for loads in self._load_sets:
            for friction_scale in scales:
                forces = finger_forces(self.hand, u, T_world_palm, contacts, grasp_contacts,
                                       self.load_factor * loads, center_of_mass=self._com_world,
                                       torque_scale=self._torque_scale, squeeze=self.squeeze,
                                       effort_limits=self.effort_limits, friction_scale=friction_scale,
                                       squeezing=self._squeezing)
                if forces.within_limits:
                    return forces
        return forces

    def _jaw_axis(self, u0: np.ndarray) -> np.ndarray | None:
        """Unit axis (3,), palm frame, from the second jaw to the first, for a two-finger hand; else
        None. Centring shifts the palm along it."""
        if len(self.hand.fingers) != 2:
            return None
        T_palm_link = self.hand.link_transforms(u0, np.eye(4))
        names = self.hand.link_names
        first, second = (names.index(f.link_names[-1]) for f in self.hand.fingers)
        axis = T_palm_link[first, :3, 3] - T_palm_link[second, :3, 3]
        norm = float(np.linalg.norm(axis))
        return axis / norm if norm > 1e-9 else None

    def _centre(self, x: np.ndarray, u0: np.ndarray):
        """For a parallel-jaw hand that touched with one jaw: the arm motion (k, n) shifting the
        palm along the jaw axis so both jaws touch, and the closing from there; None if none works.

        Which jaw touches first changes sign across the centred shift, so it is bracketed within
        +-``centring_range`` and bisected to ``centring_tolerance``.
        """
        model = self.model
        axis = self._jaw_axis(u0)
        if axis is None:
            return None
        T_palm = model.palm_pose(x)
        axis_world = T_palm[:3, :3] @ axis
        first_finger = self.hand.fingers[0].name

        def close(shift: float):
            T = T_palm.copy()
            T[:3, 3] += shift * axis_world
            return self.close(T, u0)

        def side(closing) -> int:
            """0: enough contacts; +1 / -1: only the first / second jaw touches; None: neither."""
            if len(closing.contacts) >= self.required_contacts:
                return 0
            if not closing.contacts:
                return None
            return 1 if closing.contacts[0].finger == first_finger else -1

        s0 = side(close(0.0))
        if s0 is None:
            return None
        best = best_closing = None
        for end in (self.centring_range, -self.centring_range):
            s_end = side(close(end))
            if s_end is None or s_end == s0:
                continue
            lo, hi = 0.0, end  # side(lo) == s0, side(hi) != s0
            for _ in range(40):
                if abs(hi - lo) <= self.centring_tolerance:
                    break
                mid = 0.5 * (lo + hi)
                closing = close(mid)
                s_mid = side(closing)
                if s_mid == 0:
                    best, best_closing = mid, closing
                    break
                if s_mid == s0:
                    lo = mid
                else:
                    hi = mid
            if best is not None:
                break
        if best is None:
            return None
        T_tcp = model.tcp_pose(x)
        path = cartesian_path(model, self._space, x, T_tcp[:3, 3] + best * axis_world, T_tcp[:3, :3],
                              StepLimits(max_translation=0.005), tolerance=0.1 * self.centring_tolerance, max_steps=20)
        if path is None:
            return None  # the shifted hand would collide
        closing = self.close(model.palm_pose(path[-1]), u0)
        if len(closing.contacts) < self.required_contacts:
            # both jaws touch only within the contact resolution (1e-4 m) of each other, and the arm
            # ends up to 0.1 x the tolerance off the centred pose: keep the closing found there
            closing = best_closing
        return path[1:], closing

    def close_and_score(self, x: np.ndarray) -> GraspOutcome:
        from graspplan.grasp import analyze

        model, target = self.model, self.scene.target
        u0 = np.clip(x[model.n_arm :], self.hand.u_lower, self.hand.u_upper)
        closing = self.close(model.palm_pose(x), u0)
        adjustment = np.zeros((0, len(x)))
        if 0 < len(closing.contacts) < self.required_contacts:
            centred = self._centre(x, u0)
            if centred is not None:
                adjustment, closing = centred
        x_from = adjustment[-1] if len(adjustment) else x
        close_path = np.column_stack([np.tile(x_from[: model.n_arm], (len(closing.path), 1)), closing.path])
        x_closed = close_path[-1]
        contacts = closing.contacts
        rejected = GraspOutcome(x_closed=x_closed, n_contacts=len(contacts), force_closure=False, epsilon=0.0,
                                score=0.0, adjustment=adjustment, close_path=close_path)
        if len(contacts) < self.required_contacts:
            return rejected
        if len({c.finger for c in contacts}) < min(self.required_contacts, len(self.hand.fingers)):
            log.debug("grasp rejected: the contacts are on too few fingers")
            return rejected  # two links of one finger do not oppose each other
        if pushes_off_edge([c.face_normals for c in contacts], [c.normal for c in contacts], self.edge_contact_angle):
            log.debug("grasp rejected: a finger pushes on an edge, off every face there")
            return rejected  # as synthesis rejects it (SynthesisParams.edge_contact_angle)
        grasp_contacts = [c.to_grasp_contact(self.contact_model, friction=target.friction,
                                             torsional_friction=target.torsional_friction) for c in contacts]
        try:
            analysis = analyze(grasp_contacts, center_of_mass=self._com_world, torque_scale=self._torque_scale,
                               metrics={"epsilon_l1"})
            if not analysis.force_closure:
                return rejected
            forces = self.finger_forces(contacts, grasp_contacts, closing.u, model.palm_pose(x_from))
        except (ContactError, InputError) as exc:  # e.g. coincident contacts
            log.debug("grasp analysis rejected the contacts: %s", exc)
            return rejected
        if not forces.within_limits:
            log.debug("grasp rejected: holding %.1f x the object's weight needs efforts beyond the actuators' "
                      "(margin %.3g)", self.load_factor, forces.effort_margin)
            return rejected
        epsilon = float(analysis.epsilon_l1 or 0.0)
        q_closed = model.full_q(x_closed)
        quality = min(epsilon / self.epsilon_ref, 1.0)
        clearance = float(np.clip(self._obstacles.distance(q_closed) / self.clearance_scale, 0.0, 1.0))
        reach = 0.5 + 0.5 * min(self.scene.robot.manipulability(q_closed) / self._manipulability_ref, 1.0)
        margin = forces.effort_margin
        w = self.weights
        score = (w.quality * quality + w.clearance * clearance + w.reachability * reach
                 + self.effort_weight * margin) / (w.quality + w.clearance + w.reachability + self.effort_weight)
        return GraspOutcome(x_closed=x_closed, n_contacts=len(contacts), force_closure=analysis.force_closure,
                            epsilon=epsilon, score=float(score),
                            scores={"quality": quality, "clearance": clearance, "reachability": reach,
                                    "effort_margin": margin},
                            adjustment=adjustment, close_path=close_path, forces=forces)


class ClosingObstacles:
    """The scene's obstacles as fcl objects for closing (:meth:`Hand.close_until_contact`), those
    the hand can reach from a palm pose picked by their bounding boxes.

    Args:
        obstacles: :class:`graspplan.scene.SceneObject` obstacles.
        hand: the hand (its ``reach_radius`` bounds how far from the palm origin it reaches).
    """

    def __init__(self, obstacles, hand):
        import fcl

        from graspplan.robot.geometry import fcl_transform
        from graspplan.scene.geometry import fcl_object_geometry

        self._objects = [fcl.CollisionObject(fcl_object_geometry(o), fcl_transform(np.asarray(o.T_world_obj)))
                         for o in obstacles]
        bounds = np.array([o.mesh_world.bounds for o in obstacles]).reshape(-1, 2, 3)
        self._lower, self._upper = bounds[:, 0], bounds[:, 1]
        self.reach = hand.reach_radius

    def near(self, T_world_palm: np.ndarray) -> tuple[list, np.ndarray]:
        """The fcl objects of the obstacles whose bounding box is within reach of the palm, and
        those boxes (k, 2, 3) [m] (lower, upper corners, world)."""
        p = np.asarray(T_world_palm, dtype=float)[:3, 3]
        gap = np.linalg.norm(np.maximum(np.maximum(self._lower - p, p - self._upper), 0.0), axis=1)
        near = np.flatnonzero(gap <= self.reach)
        return [self._objects[i] for i in near], np.stack([self._lower[near], self._upper[near]], axis=1)


class HeldObjectValidity:
    """held_validity for a scene: a second collision world with the target attached to the palm."""

    def __init__(self, scene, model: RobotPlanningModel):
        from graspplan.scene.collision import CollisionWorld

        self.model = model
        self._world = CollisionWorld(scene.robot, scene.obstacles, scene.target, acm=scene.collision.acm)
        self._T_world_obj = np.asarray(scene.target.T_world_obj, dtype=float)

    def __call__(self, x_closed: np.ndarray) -> ValidityFn:
        if self._world.attached:
            self._world.detach()
        self._world.attach(np.linalg.inv(self.model.palm_pose(x_closed)) @ self._T_world_obj)
        world, full_q = self._world, self.model.full_q
        return lambda x: not world.in_collision(full_q(x))


def problem_from_scene(scene, *, preshape: str | None = None, lift: bool = True, grasp_prior: GraspPrior | None = None,
                       grasp_hypotheses: np.ndarray | None = None, **evaluator_options) -> GraspProblem:
    """The grasp-planning query of a scene: from ``scene.q_start`` to grasping ``scene.target``.

    Args:
        scene: a loaded :class:`graspplan.scene.Scene`.
        preshape: name of a hand pre-shape (``hand.preshapes``) the hand holds while the arm moves;
            None keeps the hand as in ``q_start``. The fingers close along the pre-shape's synergy
            (``hand.preshape_synergies``) unless ``evaluator_options`` name one.
        lift: plan the lift with the object held.
        grasp_prior: grasps Grasp-RRT approaches as hypotheses (see :func:`grasp_prior`), or None.
        grasp_hypotheses: T_world_tcp (k, 4, 4) grasp poses Grasp-RRT tries first (see GraspProblem).
        evaluator_options: passed to :class:`HandGraspEvaluator`.
    """
    model = RobotPlanningModel(scene.robot)
    x_start = model.x_of(scene.q_start)
    if preshape is not None:
        if preshape not in model.hand.preshapes:
            raise InputError(f"unknown pre-shape {preshape!r}; available: {', '.join(model.hand.preshapes)}",
                             field="preshape")
        x_start[model.n_arm :] = model.hand.preshapes[preshape]
    world = scene.collision
    full_q = model.full_q
    hand_links = frozenset(model.hand.link_names)
    target_name = scene.target.name

    def touches_target(x: np.ndarray) -> bool:
        pairs = world.colliding_pairs(full_q(x))
        return bool(pairs) and all(target_name in pair and (set(pair) - {target_name}) <= hand_links
                                   for pair in pairs)

    if preshape is not None:
        evaluator_options.setdefault("synergy", model.hand.preshape_synergies.get(preshape))
    @functools.cache
    def target_only():  # built at the first query (Grasp-RRT's transit check), not for every problem
        from graspplan.scene.collision import CollisionWorld

        return CollisionWorld(scene.robot, (), scene.target, acm=world.acm)

    return GraspProblem(
        model=model,
        is_valid=lambda x: not world.in_collision(full_q(x)),
        is_valid_batch=lambda X: ~world.in_collision_batch(model.full_q_batch(X)),
        target=MeshTarget(scene.target, clearance=world.clearance),
        evaluator=HandGraspEvaluator(scene, model, **evaluator_options),
        x_start=x_start,
        held_validity=HeldObjectValidity(scene, model) if lift else None,
        touches_target=touches_target,
        grasp_prior=grasp_prior,
        ik=_scene_ik(scene, model),
        grasp_hypotheses=None if grasp_hypotheses is None else np.asarray(grasp_hypotheses, float).reshape(-1, 4, 4),
        target_distance=lambda x, cap: target_only().hand_distance(model.palm_pose(x), x[model.n_arm:], cap=cap),
    )


PRIOR_IK_RESTARTS = 2  # random restarts of a prior grasp's pre-grasp IK after the seeded attempt


def _scene_ik(scene, model: RobotPlanningModel):
    """The GraspProblem's ``ik``: the robot's IK, collision-checked in the scene."""
    world, robot = scene.collision, scene.robot

    def ik(T_world_tcp: np.ndarray, x_seed: np.ndarray, rng: np.random.Generator) -> np.ndarray | None:
        q_seed = model.full_q(x_seed)
        try:
            q = robot.ik(T_world_tcp, rng=rng, frame="tcp", q_seed=q_seed, q_hand=q_seed[model.hand_indices],
                         is_valid=lambda q: not world.in_collision(q), restarts=PRIOR_IK_RESTARTS)
        except KinematicsError:
            return None
        x = np.array(x_seed, dtype=float)
        x[: model.n_arm] = q[model.arm_indices]
        return x

    return ik


def ranked_goals(ranking, model: RobotPlanningModel) -> Iterator[GraspGoal]:
    """The collision-free, reachable grasps of a :class:`graspplan.grasps.ranking.Ranking` or a
    :class:`~graspplan.grasps.ranking.LazyRanking`, best first, as baseline goals (their IK
    solutions in planning coordinates). A lazy ranking scores grasps only as far as the planner
    pulls goals."""
    for grasp in ranking.valid:
        yield GraspGoal(x_grasp=model.x_of(grasp.q), score=grasp.combined,
                        scores={"quality": grasp.quality, "clearance": grasp.clearance,
                                "reachability": grasp.reachability})


PRIOR_GRASPS = 256
"""Most grasps of a set kept as Grasp-RRT's prior: the best by the ranking's score."""


def grasp_prior(grasp_set, scene, params=None, *, limit: int = PRIOR_GRASPS) -> GraspPrior:
    """The best ``limit`` grasps of ``grasp_set`` (object frame) whose hand is free of the
    obstacles at the grasp and along its approach and that are within the arm's reach, placed on
    the scene's target, as a :class:`~graspplan.planning.problem.GraspPrior`.

    They are ranked as the baseline ranks them (:class:`graspplan.grasps.ranking.LazyRanking`:
    quality, clearance) but without IK (``reachability: "reach"``, the shoulder-distance check):
    Grasp-RRT finds the arm configuration itself as its tree reaches the pre-grasp. Only the first
    ``limit`` grasps are scored (the lazy ranking stops there).

    Args:
        grasp_set: a :class:`graspplan.grasps.GraspSet` of the scene's target for the scene's hand.
        scene: the loaded scene.
        params: :class:`graspplan.grasps.params.RankingParams` (defaults if None); its
            ``approach_distance`` (m) is the prior's pre-grasp distance.
        limit: most grasps kept, >= 1.
    """
    from itertools import islice

    from graspplan.grasps.params import RankingParams
    from graspplan.grasps.ranking import LazyRanking, grasp_set_preshape_u

    params = (params or RankingParams()).model_copy(update={"reachability": "reach"})
    if limit < 1:
        raise InputError(f"expected an integer >= 1, got {limit!r}", field="limit")
    n_hand = len(scene.robot.hand.actuated_names)
    best = list(islice(LazyRanking(grasp_set, scene, params).valid, limit))
    log.info("grasp prior: %d of %d grasps", len(best), len(grasp_set))
    return GraspPrior(
        T_world_tcp=np.array([g.T_world_tcp for g in best]).reshape(-1, 4, 4),
        u_preshape=np.array([grasp_set_preshape_u(grasp_set, scene.robot.hand, g.index) for g in best]).reshape(-1, n_hand),
        score=np.array([g.combined for g in best], dtype=float),
        approach_distance=max(float(params.approach_distance), 1e-3),
    )
