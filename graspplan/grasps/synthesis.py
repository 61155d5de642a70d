"""Grasp synthesis: approach, close, test (Allen et al.), over a process pool.

For each hypothesis (see :mod:`graspplan.grasps.hypotheses`), in the object frame:

1. place the hand in its pre-shape well behind the aimed-at surface point and move it along the
   approach direction until it touches the object or its support (conservative advancement: a
   translation no longer than the current distance cannot penetrate; the distance to the object's
   convex hull, a cheap lower bound, drives the steps until the hull is reached), then back off by
   the standoff;
2. close every finger until contact (``Hand.close_until_contact``); a coupled parallel-jaw hand is
   first centred on the object like a compliant wrist, and a finger that touched nothing is left at
   its pre-shape; fingers stop short of the support;
3. reject the grasp if the palm touches the object, if the hand hits itself or reaches into the
   support, or if opening the fingers by ``relax`` does not clear the object (the fingers penetrate
   rather than touch);
4. turn the contacts into grasp-analysis contacts with the object's friction and evaluate them
   (force closure, epsilon_l1, volume, smallest singular value, isotropy), one torque scale for
   the whole set. Contact normals come from the separation of the slightly opened finger and the
   object, so edge and vertex contacts get the normal a finger can push along; two-finger hands
   use soft-finger contacts at the centroid of each pad's contact patch (:mod:`.pads`).

An object resting on a support (``ObjectModel.support``: a scene's table, bin floor or shelf board,
:mod:`graspplan.scene.support`) can only be grasped from above it: the bounding-box rays come from a box standing on the support
(straight down from above, level from the sides), rays aimed at points on the support are not sampled, a hypothesis whose hand starts its approach inside the support (it would
come from under the table) is rejected before it is evaluated, the approach stops 2 mm above the
support (or at the object, whichever comes first), the fingers stop short of it, and a closed hand that reaches into it is rejected.
The support is part of the set's cache key.

Everything is geometric (python-fcl), no physics. Hypotheses are generated once in the calling
process from the seed; workers only evaluate them, in chunks whose results are reassembled in
hypothesis order, so the set is the same for any number of workers. The workers keep out of the
command's signal handling and are stopped when it is interrupted
(:func:`graspplan.signals.worker_pool`); a worker whose process dies mid-chunk is a
:class:`~graspplan.errors.WorkerDied` (:func:`graspplan.distributed.task_runner`).
"""

from __future__ import annotations

import logging
import multiprocessing
import os
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import trimesh

from graspplan import signals
from graspplan.distributed import task_runner
from graspplan.errors import InputError, WorkerDied
from graspplan.grasps.cache import CachedGraspSet, content_key, hand_fingerprint, load_or_build
from graspplan.grasps.grasp_set import GraspSet
from graspplan.grasps.hand_object import HandObjectChecker
from graspplan.geometry.plane import SupportPlane
from graspplan.geometry.surface import pushes_off_edge
from graspplan.grasps.hypotheses import (Hypotheses, expand, frames_from_approach, off_support, sample_rays,
                                        support_rolls)
from graspplan.grasps.pads import PadPatches
from graspplan.grasps.params import SynthesisParams
from graspplan.tolerances import TOL

log = logging.getLogger(__name__)

DEFAULT_FRICTION = 0.5
DEFAULT_TORSIONAL_FRICTION = 0.005  # [m], a soft pad's contact patch radius times mu, roughly
MAX_WORKERS = 2
# Part of the cache key: bump it whenever a change here changes the grasps a set would hold,
# so stale cached sets are rebuilt rather than served.
SYNTHESIS_VERSION = 8  # 2: fingers stop at one another and the palm; pre-shape synergies; 3: the support;
# 4: surface samples above the support, rolls square with the support and the footprint; 6: face normals on
# faces, edge contacts rejected; 7: sphere links' nearest points read in the right frame; 8: a contact's
# normal on an edge is the link's push there at the contact (Hand.close_until_contact's, as in a scene)
# Conservative advancement stops after this many steps (grazing approaches converge slowly).
_MAX_ADVANCE_STEPS = 60
_GJK_TOL = 1e-6  # [m] accuracy of fcl distances (GJK)
# The approach stops this far [m] above the support: closing stops a finger that comes within 1 mm
# of an obstacle (Hand.close_until_contact's clearance), so a hand stopped closer could not close.
SUPPORT_CLEARANCE_M = 2e-3

ProgressCallback = Callable[[int, int], None]


@dataclass(frozen=True)
class ObjectModel:
    """What synthesis needs of an object: mesh (object frame [m]), friction (unit-free), torsional
    friction [m], centre of mass (3,) object frame [m], and the plane it rests on (object frame;
    None for an object in free space)."""

    mesh: trimesh.Trimesh
    friction: float
    torsional_friction: float
    center_of_mass: np.ndarray
    support: SupportPlane | None = None

    @classmethod
    def from_mesh(
        cls, mesh: trimesh.Trimesh, friction: float = DEFAULT_FRICTION,
        torsional_friction: float = DEFAULT_TORSIONAL_FRICTION, support: SupportPlane | None = None,
    ) -> ObjectModel:
        """A mesh of uniform density (centre of mass from the mesh) with the given friction."""
        return cls(check_mesh(mesh), friction, torsional_friction, np.asarray(mesh.center_mass, float), support)

    @classmethod
    def from_scene_object(cls, obj) -> ObjectModel:
        """From a :class:`graspplan.scene.SceneObject` (its geometry, friction, centre of mass and
        support plane: a scene's target has the geometry physics simulates and the plane it rests on).

        Scenes default the torsional friction to 0, which would make every pad a hard point
        contact; an object that leaves it at 0 gets :data:`DEFAULT_TORSIONAL_FRICTION`.
        """
        torsion = obj.torsional_friction if obj.torsional_friction > 0 else DEFAULT_TORSIONAL_FRICTION
        return cls(obj.mesh, obj.friction, torsion, np.asarray(obj.center_of_mass, float), obj.support)


def check_mesh(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Reject meshes grasp synthesis cannot work on: empty, not watertight, or without volume."""
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError("object mesh has no triangles", field="mesh")
    if not mesh.is_watertight:
        raise InputError(
            "object mesh is not watertight (it has no inside, so contacts and penetration are "
            "undefined); repair it or use its convex hull",
            field="mesh",
        )
    if not mesh.volume > TOL.zero:
        raise InputError(f"object mesh has no volume ({mesh.volume:.3g} m^3)", field="mesh")
    return mesh


def torque_scale_of(obj: ObjectModel) -> float:
    """The set's torque scale [m]: largest distance of a mesh vertex from the centre of mass."""
    return float(np.max(np.linalg.norm(obj.mesh.vertices - obj.center_of_mass, axis=1)))


def make_hypotheses(mesh: trimesh.Trimesh, hand, params: SynthesisParams,
                    support: SupportPlane | None = None) -> Hypotheses:
    """The hypotheses ``params`` describes for ``mesh`` and ``hand``, drawn from ``params.seed``;
    with a ``support`` (object frame), none aimed at a point on it."""
    names = _preshape_names(hand, params)
    rng = np.random.default_rng(params.seed)
    rays = off_support(sample_rays(mesh, params.n_normal, params.box_step, rng, support), support)
    offsets = None
    if support is not None:
        rays, offsets = support_rolls(rays, support, support.footprint_rotation(mesh.convex_hull.vertices))
    hyps = expand(rays, params.n_rolls, params.standoffs, names, offsets)
    if params.max_hypotheses is not None and len(hyps) > params.max_hypotheses:
        keep = np.sort(rng.choice(len(hyps), size=params.max_hypotheses, replace=False))
        hyps = hyps.take(keep)
    return hyps


def _preshape_names(hand, params: SynthesisParams) -> tuple[str, ...]:
    available = tuple(hand.preshapes)
    if params.preshapes is None:
        return tuple(n for n in available if n != "open") or available
    unknown = [n for n in params.preshapes if n not in hand.preshapes]
    if unknown:
        raise InputError(
            f"unknown pre-shape {unknown[0]!r} for hand '{hand.name}'; available: {', '.join(available)}",
            field="preshapes",
        )
    return tuple(params.preshapes)


def contact_model_for(hand, params: SynthesisParams) -> str:
    """The contact model of ``params``; "auto" means soft finger for a two-finger (parallel-jaw) hand."""
    if params.contact_model != "auto":
        return params.contact_model
    return "soft_finger" if len(hand.fingers) == 2 else "point_friction"


@dataclass(frozen=True)
class _Outcome:
    """Result of one hypothesis: a grasp row, or a rejection reason."""

    reason: str  # "" for a grasp
    T_obj_palm: np.ndarray | None = None
    u: np.ndarray | None = None
    p_obj: np.ndarray | None = None
    n_obj: np.ndarray | None = None
    link: np.ndarray | None = None
    force_closure: bool = False
    quality: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)


class HypothesisEvaluator:
    """Evaluates hypotheses for one hand and one object (the per-process state of a worker)."""

    def __init__(self, robot, obj: ObjectModel, params: SynthesisParams):
        self.robot = robot
        self.hand = robot.hand
        self.obj = obj
        self.params = params
        self.checker = HandObjectChecker(robot, obj.mesh, obj.support)
        self.model = contact_model_for(self.hand, params)
        self.pads = PadPatches(robot, obj.mesh) if self.model == "soft_finger" else None
        self.T_tcp_palm = np.linalg.inv(np.asarray(self.hand.T_palm_tcp, float))
        self.link_index = {name: i for i, name in enumerate(self.hand.link_names)}
        self.center_of_mass = np.asarray(obj.center_of_mass, float)
        self.torque_scale = torque_scale_of(obj)
        directions = [tuple(np.asarray(f.closing_direction, float)) for f in self.hand.fingers]
        self.coupled = len(set(directions)) < len(directions)
        # Start far enough back that the hand (any pre-shape) cannot overlap the object.
        self.start_back = 2.0 * float(np.max(obj.mesh.extents)) + self._hand_reach()
        # Opening step per actuated coordinate: against the fingers' closing directions, a fixed
        # fraction of the coordinate's range (so rad and m coordinates are treated alike).
        closing = np.sum([np.asarray(f.closing_direction, float) for f in self.hand.fingers], axis=0)
        u_range = np.asarray(self.hand.u_upper, float) - np.asarray(self.hand.u_lower, float)
        self.opening = -np.sign(closing) * params.relax * u_range

    def _hand_reach(self) -> float:
        """Largest distance of a hand link origin from the TCP over the pre-shapes, plus 0.1 m."""
        reach = 0.0
        for u in self.hand.preshapes.values():
            T = self.hand.link_transforms(np.asarray(u, float), self.T_tcp_palm)
            reach = max(reach, float(np.max(np.linalg.norm(T[:, :3, 3], axis=1))))
        return reach + 0.1

    def evaluate(self, hyps: Hypotheses) -> list[_Outcome]:
        R = frames_from_approach(hyps.approach_obj, hyps.roll)
        return [self._one(hyps, i, R[i]) for i in range(len(hyps))]

    def _one(self, hyps: Hypotheses, i: int, R_obj_tcp: np.ndarray) -> _Outcome:
        u0 = np.asarray(self.hand.preshapes[hyps.preshape_names[hyps.preshape[i]]], float)
        approach = hyps.approach_obj[i]
        T_obj_tcp = np.eye(4)
        T_obj_tcp[:3, :3] = R_obj_tcp
        T_obj_tcp[:3, 3] = hyps.p_obj[i] - self.start_back * approach
        if self.checker.support_obstacles:
            self.checker.place(u0, T_obj_tcp @ self.T_tcp_palm)
            if self.checker.touching_support():
                return _Outcome("below_support")  # it would come in from under the support
        travel = self._advance(u0, T_obj_tcp, approach)
        if travel is None:
            return _Outcome("approach_missed")
        T_obj_tcp[:3, 3] += (travel - hyps.standoff[i]) * approach
        T_obj_palm = T_obj_tcp @ self.T_tcp_palm
        synergy = self.hand.preshape_synergies.get(hyps.preshape_names[hyps.preshape[i]])
        try:
            closing = self._close(T_obj_palm, u0, synergy)
        except ValueError:
            # Hand.close_until_contact can fail to find a contact point on a link fcl reported as
            # touching (an empty max()); count it rather than lose the whole set.
            return _Outcome("closing_error")
        if len(closing.contacts) == 0:
            return _Outcome("no_contact")
        u = self._retract_missed(closing, u0)
        self.checker.place(u, T_obj_palm)
        if self.checker.touching(~self.checker.is_finger_shape):
            return _Outcome("palm_penetration")
        if self.checker.self_collision():
            return _Outcome("self_collision")
        if self.checker.touching_support():
            return _Outcome("support_collision")
        relaxed = np.clip(u + self.opening, self.hand.u_lower, self.hand.u_upper)
        self.checker.place(relaxed, T_obj_palm)
        if self.checker.touching():
            return _Outcome("finger_not_released")
        return self._analyse(closing, T_obj_palm, u)

    def _retract_missed(self, closing, u0: np.ndarray) -> np.ndarray:
        """Closed hand coordinates with every finger that touched nothing back at its pre-shape.

        Such a finger closes to its limit and may curl into the palm; it adds no contact, so
        leaving it open keeps the hand free of self-collision without changing the grasp. Coupled
        fingers share coordinates and are left as they are.
        """
        u = np.asarray(closing.u, float).copy()
        if self.coupled:
            return u
        for finger, stopped in zip(self.hand.fingers, closing.finger_stopped_by_contact):
            if not stopped:
                moving = np.asarray(finger.closing_direction, float) != 0
                u[moving] = u0[moving]
        return u

    def _close(self, T_obj_palm: np.ndarray, u0: np.ndarray, synergy: str | None = None):
        """Close from ``u0`` (along ``synergy``, the pre-shape's, if any); a coupled (parallel-jaw)
        hand is first centred on the object.

        Coupled fingers stop together when the first one touches, so an off-centre jaw would
        never get two contacts. Like a compliant wrist, the palm is shifted (in place, in
        ``T_obj_palm``) by half the gap of a finger left in the air, towards the object, and the
        hand closes again, up to ``centring_steps`` times.
        """
        closing = self.hand.close_until_contact(
            T_obj_palm, u0, self.obj.mesh, np.eye(4), obstacles=self.checker.support_obstacles,
            max_steps=self.params.closing_steps, synergy=synergy
        )
        if not self.coupled:
            return closing
        for _ in range(self.params.centring_steps):
            stopped = closing.finger_stopped_by_contact
            if all(stopped) or not any(stopped):
                break
            finger = self.hand.fingers[stopped.index(False)]
            self.checker.place(closing.u, T_obj_palm)
            gap = self.checker.distance(self.checker.finger_shapes[finger.name])
            T_obj_palm[:3, 3] += 0.5 * gap * self._finger_motion(finger, closing.u, T_obj_palm)
            closing = self.hand.close_until_contact(
                T_obj_palm, u0, self.obj.mesh, np.eye(4), obstacles=self.checker.support_obstacles,
                max_steps=self.params.closing_steps, synergy=synergy
            )
        return closing

    def _finger_motion(self, finger, u: np.ndarray, T_obj_palm: np.ndarray) -> np.ndarray:
        """Unit direction (object frame) the finger's first link moves in as the hand closes."""
        row = self.link_index[finger.link_names[0]]
        step = 1e-3 * np.asarray(finger.closing_direction, float)
        a = self.hand.link_transforms(u, T_obj_palm)[row, :3, 3]
        b = self.hand.link_transforms(u + step, T_obj_palm)[row, :3, 3]
        return (b - a) / max(np.linalg.norm(b - a), TOL.zero)

    def _advance(self, u0: np.ndarray, T_obj_tcp: np.ndarray, approach: np.ndarray) -> float | None:
        """Distance the hand can move along ``approach`` before touching the object or its support,
        None if it never does."""
        limit = self.start_back + float(np.max(self.obj.mesh.extents))
        travel = 0.0
        T = T_obj_tcp.copy()
        for _ in range(_MAX_ADVANCE_STEPS):
            T[:3, 3] = T_obj_tcp[:3, 3] + travel * approach
            self.checker.place(u0, T @ self.T_tcp_palm)
            d = self.checker.distance_lower_bound()  # safe step while the convex hull is far
            if d < self.params.approach_tol:
                d = self.checker.distance()
            d = min(d, self.checker.support_distance() - SUPPORT_CLEARANCE_M)
            if d < self.params.approach_tol:
                return travel
            travel += d - _GJK_TOL  # the distances hold to the GJK tolerance: never overshoot
            if travel > limit:
                return None
        return travel  # still approaching slowly (grazing): close from here

    def _analyse(self, closing, T_obj_palm: np.ndarray, u: np.ndarray) -> _Outcome:
        from graspplan.grasp import Contact, analyze

        p_obj = np.array([c.position for c in closing.contacts], float).reshape(-1, 3)
        n_obj = np.array([c.normal for c in closing.contacts], float).reshape(-1, 3)
        limit = self.params.edge_contact_angle
        # the faces met at each contact, as closing found them (the object frame is its world frame)
        if limit is not None and len(n_obj) and pushes_off_edge([c.face_normals for c in closing.contacts], n_obj,
                                                                limit):
            return _Outcome("edge_contact")
        torsion = 0.0
        if self.model == "soft_finger":
            # pads push at the centre of their contact patch (see graspplan.grasps.pads)
            torsion = self.obj.torsional_friction
            for k, c in enumerate(closing.contacts):
                pad = self.pads.centre(c.link, self.pads.link_pose(u, T_obj_palm, c.link), p_obj[k], n_obj[k])
                p_obj[k], n_obj[k] = pad.position, pad.normal
        contacts = [
            Contact(position=p, normal=n, model=self.model, friction=self.obj.friction, torsional_friction=torsion)
            for p, n in zip(p_obj, n_obj)
        ]
        result = analyze(
            contacts,
            center_of_mass=self.center_of_mass,
            torque_scale=self.torque_scale,
            cone_edges=self.params.cone_edges,
        )
        if self.params.require_force_closure and not result.force_closure:
            return _Outcome("no_force_closure")
        return _Outcome(
            reason="",
            T_obj_palm=T_obj_palm,
            u=u,
            p_obj=p_obj,
            n_obj=n_obj,
            link=np.array([self.link_index[c.link] for c in closing.contacts], dtype=np.int64),
            force_closure=bool(result.force_closure),
            quality=(
                float(result.epsilon_l1),
                float(result.volume),
                float(result.min_singular_value),
                float(result.isotropy),
            ),
        )


# Per-process evaluator of a pool worker, set once by _init_worker (fork or spawn alike).
_WORKER: HypothesisEvaluator | None = None


def _init_worker(robot_name: str, obj: ObjectModel, params: SynthesisParams) -> None:
    global _WORKER
    from graspplan.robot import load_robot

    _WORKER = HypothesisEvaluator(load_robot(robot_name), obj, params)


def _evaluate_in_worker(hyps: Hypotheses) -> list[_Outcome]:
    assert _WORKER is not None, "worker not initialised"
    return _WORKER.evaluate(hyps)


def evaluate_hypotheses(
    robot,
    obj: ObjectModel,
    hyps: Hypotheses,
    params: SynthesisParams,
    *,
    workers: int = 1,
    progress: ProgressCallback | None = None,
) -> list[_Outcome]:
    """Evaluate ``hyps`` in order on ``workers`` processes (1: in this process)."""
    chunks = [hyps.take(slice(s, s + params.chunk_size)) for s in range(0, len(hyps), params.chunk_size)]
    done = 0
    outcomes: list[_Outcome] = []
    if workers <= 1 or len(chunks) <= 1:
        evaluator = HypothesisEvaluator(robot, obj, params)
        for chunk in chunks:
            signals.check()  # a Ctrl-C that trimesh's rtree callbacks swallowed (see graspplan.signals)
            outcomes.extend(evaluator.evaluate(chunk))
            done += len(chunk)
            if progress:
                progress(done, len(hyps))
        return outcomes
    results: list[list[_Outcome]] = [[] for _ in chunks]
    # the platform's start method, as before (fork on Linux: the workers start at once)
    with task_runner("pool", workers=min(workers, MAX_WORKERS), initializer=_init_worker,
                     initargs=(robot.name, obj, params), context=multiprocessing.get_context()) as run:
        for i, result in run(_evaluate_in_worker, chunks):
            if isinstance(result, WorkerDied):
                first = i * params.chunk_size
                raise result.during(f"evaluating grasp hypotheses {first}-{first + len(chunks[i]) - 1} of "
                                    f"{len(hyps)} for hand '{robot.hand.name}'") from None
            if isinstance(result, BaseException):
                raise result
            results[i] = result
            done += len(chunks[i])
            if progress:
                progress(done, len(hyps))
    return [outcome for result in results for outcome in result]  # in hypothesis order: deterministic


def build_grasp_set(
    robot,
    obj: ObjectModel | trimesh.Trimesh,
    params: SynthesisParams | None = None,
    *,
    workers: int = 1,
    progress: ProgressCallback | None = None,
    key: str = "",
) -> GraspSet:
    """Synthesise the grasp set of ``obj`` for ``robot.hand`` (deterministic under ``params.seed``).

    Args:
        robot: a :class:`graspplan.robot.RobotModel` (its hand is used floating; workers reload the
            robot by ``robot.name``).
        obj: the object (or just its mesh, with default friction), object frame [m].
        params: synthesis parameters (defaults if None).
        workers: processes to evaluate on (at most 2 here); the result does not depend on it.
        progress: called as ``progress(done, total)`` after each chunk.
        key: the cache key to record in the set.

    Returns:
        The grasp set; when no hypothesis became a grasp it is empty and ``reason`` says why.

    Raises:
        InputError: a mesh without inside or volume, an unknown pre-shape.
    """
    params = SynthesisParams() if params is None else params
    obj = obj if isinstance(obj, ObjectModel) else ObjectModel.from_mesh(obj)
    check_mesh(obj.mesh)
    obj = _with_param_friction(obj, params)
    hand = robot.hand
    hyps = make_hypotheses(obj.mesh, hand, params, obj.support)
    log.info("evaluating %d grasp hypotheses for hand '%s' on %d workers", len(hyps), hand.name, workers)
    outcomes = evaluate_hypotheses(robot, obj, hyps, params, workers=workers, progress=progress)
    return assemble_grasp_set(robot, obj, params, hyps, outcomes, key)


def _with_param_friction(obj: ObjectModel, params: SynthesisParams) -> ObjectModel:
    return ObjectModel(
        obj.mesh,
        obj.friction if params.friction is None else params.friction,
        obj.torsional_friction if params.torsional_friction is None else params.torsional_friction,
        obj.center_of_mass,
        obj.support,
    )


def assemble_grasp_set(robot, obj: ObjectModel, params, hyps: Hypotheses, outcomes: list[_Outcome],
                       key: str) -> GraspSet:
    """The grasp set of ``hyps`` evaluated on ``obj`` (``outcomes`` in hypothesis order): the
    hypotheses that became grasps, in order, and the rejection counts of the others."""
    hand = robot.hand
    kept = [i for i, o in enumerate(outcomes) if not o.reason]
    rejections = tuple(sorted(Counter(o.reason for o in outcomes if o.reason).items()))
    reason = "" if kept else _empty_reason(len(hyps), dict(rejections))
    if reason:
        log.warning("empty grasp set for hand '%s': %s", hand.name, reason)
    rows = [outcomes[i] for i in kept]
    n_contacts = np.array([len(o.p_obj) for o in rows], dtype=np.int64)
    quality = np.array([o.quality for o in rows], float).reshape(-1, 4)
    index = np.array(kept, dtype=np.int64)
    return GraspSet(
        hand_name=hand.name,
        robot_name=robot.name,
        T_palm_tcp=np.asarray(hand.T_palm_tcp, float),
        preshape_names=hyps.preshape_names,
        link_names=tuple(hand.link_names),
        contact_model=contact_model_for(hand, params),
        friction=float(obj.friction),
        torsional_friction=float(obj.torsional_friction),
        center_of_mass=np.asarray(obj.center_of_mass, float),
        torque_scale=torque_scale_of(obj),
        key=key,
        params=params.cache_dict(),
        n_hypotheses=len(hyps),
        rejections=rejections,
        reason=reason,
        T_obj_palm=np.array([o.T_obj_palm for o in rows], float).reshape(-1, 4, 4),
        u=np.array([o.u for o in rows], float).reshape(-1, hand.n_actuated),
        preshape=hyps.preshape[index].astype(np.int64),
        approach_obj=hyps.approach_obj[index].reshape(-1, 3),
        roll=hyps.roll[index],
        standoff=hyps.standoff[index],
        source=hyps.source[index].astype(np.int64),
        hypothesis_index=index,
        force_closure=np.array([o.force_closure for o in rows], dtype=bool),
        epsilon_l1=quality[:, 0].copy(),
        volume=quality[:, 1].copy(),
        min_singular_value=quality[:, 2].copy(),
        isotropy=quality[:, 3].copy(),
        contact_offsets=np.concatenate([[0], np.cumsum(n_contacts)]).astype(np.int64),
        contact_p_obj=np.concatenate([o.p_obj for o in rows]) if rows else np.zeros((0, 3)),
        contact_n_obj=np.concatenate([o.n_obj for o in rows]) if rows else np.zeros((0, 3)),
        contact_link=np.concatenate([o.link for o in rows]) if rows else np.zeros(0, dtype=np.int64),
    )


def _empty_reason(n: int, rejections: dict[str, int]) -> str:
    if n == 0:
        return "no approach hypotheses (no ray hit the object)"
    counts = ", ".join(f"{k} {v}" for k, v in sorted(rejections.items()))
    if rejections.get("no_contact", 0) + rejections.get("approach_missed", 0) == n:
        return f"the hand closed on the object in none of {n} hypotheses ({counts})"
    return f"none of {n} hypotheses gave a valid grasp ({counts})"


def get_grasp_set(
    robot,
    obj: ObjectModel | trimesh.Trimesh,
    params: SynthesisParams | None = None,
    *,
    cache_dir: str | os.PathLike | None = None,
    workers: int = 1,
    progress: ProgressCallback | None = None,
) -> CachedGraspSet:
    """The grasp set from the cache if (mesh, hand, parameters) are unchanged, else built and cached.

    Friction, centre of mass and the support plane are part of the key, so a set built for one
    friction or support is never served for another.
    """
    params = SynthesisParams() if params is None else params
    obj = obj if isinstance(obj, ObjectModel) else ObjectModel.from_mesh(obj)
    check_mesh(obj.mesh)
    resolved = _with_param_friction(obj, params)
    key_params = {
        **params.cache_dict(),
        "synthesis_version": SYNTHESIS_VERSION,
        "friction": resolved.friction,
        "torsional_friction": resolved.torsional_friction,
        "center_of_mass": np.asarray(resolved.center_of_mass, float).round(12).tolist(),
        "support": None if resolved.support is None else resolved.support.key(),
    }
    key = content_key(obj.mesh, hand_fingerprint(robot), key_params)
    return load_or_build(
        key,
        lambda: build_grasp_set(robot, obj, params, workers=workers, progress=progress, key=key),
        cache_dir,
    )
