"""What a planner returns: a status, the path in named segments, the chosen grasp and statistics.

All types are frozen dataclasses with ``to_dict`` / ``from_dict`` (plain JSON-able values: lists of
floats, strings, ints), so a result can be written to disk and read back unchanged.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from graspplan.timing.trajectory import Trajectory


class PlanStatus(str, enum.Enum):
    """Outcome of a planning query (the value is what ``to_dict`` writes)."""

    SOLVED = "solved"
    NO_GRASP_FOUND = "no_grasp_found"
    TIMEOUT = "timeout"
    START_INVALID = "start_invalid"
    GOAL_INVALID = "goal_invalid"
    INVALID_INPUT = "invalid_input"
    PATH_INVALID = "path_invalid"  # a path was found but failed the dense re-check; it is not returned


SEGMENT_NAMES = ("transit", "approach", "close", "lift")
"""Segment names in the order they occur in a grasp plan (a motion-only plan has just "transit")."""


def _array(values: Any, ndim: int, what: str) -> np.ndarray:
    out = np.array(values, dtype=float)
    if out.ndim != ndim:
        raise ValueError(f"{what}: expected a {ndim}-d array, got shape {out.shape}")
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class PathSegment:
    """One part of a plan, as waypoints joined by straight lines in joint space.

    Attributes:
        name: one of :data:`SEGMENT_NAMES`.
        waypoints: joint values, shape (m, n_joints), rad / m; m >= 1. Consecutive segments share
            their boundary waypoint.
        attached: True when the object moves with the hand along this segment (the lift).
    """

    name: str
    waypoints: np.ndarray
    attached: bool = False

    def __post_init__(self) -> None:
        if self.name not in SEGMENT_NAMES:
            raise ValueError(f"segment name {self.name!r}: expected one of {', '.join(SEGMENT_NAMES)}")
        waypoints = _array(self.waypoints, 2, f"segment {self.name!r} waypoints")
        if waypoints.shape[0] < 1:
            raise ValueError(f"segment {self.name!r} has no waypoints")
        object.__setattr__(self, "waypoints", waypoints)

    @property
    def length(self) -> float:
        """Sum of Euclidean joint-space distances between consecutive waypoints (rad)."""
        return float(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1).sum())

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "waypoints": self.waypoints.tolist(), "attached": self.attached}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PathSegment:
        return cls(name=data["name"], waypoints=data["waypoints"], attached=bool(data["attached"]))


@dataclass(frozen=True)
class GraspChoice:
    """The grasp a plan ends in.

    Attributes:
        q_grasp: joint values with the hand in its pre-shape at the grasp pose, shape (n_joints,).
        q_closed: joint values with the fingers closed on the object, shape (n_joints,).
        T_world_tcp: grasp centre frame at the grasp pose, shape (4, 4); z is the approach direction.
        n_contacts: number of finger-object contacts after closing.
        force_closure: whether the contacts are in force closure.
        epsilon: Ferrari-Canny epsilon quality (unit-free, >= 0).
        score: the combined score the planner ranked grasps by (higher is better).
        scores: the named parts of ``score`` (e.g. quality, clearance, reachability).
        contact_points: (k, 3) world contact points after closing [m], or None (not computed).
        contact_normals: (k, 3) their unit inward normals, or None.
        contact_forces: (k, 3) world force each finger applies to the object to hold it [N] (the
            grasp-force solution for the safety factor times the weight plus the squeeze), or None.
        joint_torques: (n_hand_joints,) hand joint efforts those forces take, tau_q = sum J^T f
            [N m, or N for a prismatic joint], in the order of the robot's hand joints, or None.
        actuator_efforts: (n_actuated,) >= 0, the effort each hand actuator's motor must exert to
            hold the grasp [N m or N], in the convention of :mod:`graspplan.sim.world` (motor k at
            effort e drives each joint j it moves with r_jk e): e_k = |tau_u_k| / sum_j r_jk^2 with
            tau_u = coupling^T tau_q, i.e. |tau_u_k| on a fully actuated hand; at most
            :func:`graspplan.sim.world.actuator_effort_limits`. None when not computed.
    """

    q_grasp: np.ndarray
    q_closed: np.ndarray
    T_world_tcp: np.ndarray
    n_contacts: int
    force_closure: bool
    epsilon: float
    score: float
    scores: dict[str, float] = field(default_factory=dict)
    contact_points: np.ndarray | None = None
    contact_normals: np.ndarray | None = None
    contact_forces: np.ndarray | None = None
    joint_torques: np.ndarray | None = None
    actuator_efforts: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "q_grasp", _array(self.q_grasp, 1, "q_grasp"))
        object.__setattr__(self, "q_closed", _array(self.q_closed, 1, "q_closed"))
        T = _array(self.T_world_tcp, 2, "T_world_tcp")
        if T.shape != (4, 4):
            raise ValueError(f"T_world_tcp: expected shape (4, 4), got {T.shape}")
        object.__setattr__(self, "T_world_tcp", T)
        object.__setattr__(self, "scores", {str(k): float(v) for k, v in self.scores.items()})
        for name, ndim in _FORCE_FIELDS.items():
            value = getattr(self, name)
            if value is not None:
                value = _array(value, ndim, name)
                if ndim == 2 and value.shape[1:] != (3,):
                    raise ValueError(f"{name}: expected shape (k, 3), got {value.shape}")
                object.__setattr__(self, name, value)
        rows = {getattr(self, n).shape[0] for n in ("contact_points", "contact_normals", "contact_forces")
                if getattr(self, n) is not None}
        if len(rows) > 1:
            raise ValueError(f"contact_points, contact_normals, contact_forces: row counts differ ({sorted(rows)})")

    def to_dict(self) -> dict[str, Any]:
        return {
            "q_grasp": self.q_grasp.tolist(),
            "q_closed": self.q_closed.tolist(),
            "T_world_tcp": self.T_world_tcp.tolist(),
            "n_contacts": self.n_contacts,
            "force_closure": self.force_closure,
            "epsilon": self.epsilon,
            "score": self.score,
            "scores": dict(self.scores),
            **{name: None if getattr(self, name) is None else getattr(self, name).tolist() for name in _FORCE_FIELDS},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> GraspChoice:
        return cls(
            q_grasp=data["q_grasp"],
            q_closed=data["q_closed"],
            T_world_tcp=data["T_world_tcp"],
            n_contacts=int(data["n_contacts"]),
            force_closure=bool(data["force_closure"]),
            epsilon=float(data["epsilon"]),
            score=float(data["score"]),
            scores=dict(data["scores"]),
            **{name: data.get(name) for name in _FORCE_FIELDS},  # absent in plans written before them
        )


_FORCE_FIELDS = {"contact_points": 2, "contact_normals": 2, "contact_forces": 2, "joint_torques": 1,
                 "actuator_efforts": 1}
"""GraspChoice's optional force fields and their array dimensions."""


def grasp_force_fields(forces) -> dict[str, Any]:
    """GraspChoice's force fields from a :class:`graspplan.grasps.finger_forces.FingerForces`
    (none of them when ``forces`` is None)."""
    if forces is None:
        return {}
    return {"contact_points": forces.positions, "contact_normals": forces.normals,
            "contact_forces": forces.contact_forces, "joint_torques": forces.joint_torques,
            "actuator_efforts": forces.actuator_efforts}


@dataclass(frozen=True)
class PlanStats:
    """Statistics of one planning query.

    Attributes:
        planning_time_s: wall-clock time spent in the planner, s.
        tree_size: number of states in the search tree(s) at the end.
        collision_checks: number of state validity checks made.
        grasp_hypotheses: number of grasp hypotheses (approach targets) tried.
        grasps_evaluated: number of times the hand was closed and the grasp scored.
        iterations: planner iterations (exploration plus grasp steps).

    Where the grasp attempts ended (each attempt counts once, at the stage that stopped it; see
    :func:`failure_of`):

    Attributes:
        approaches_unreachable: approaches stopped short of the object by a joint limit or because
            the arm could not get closer (Grasp-RRT); for the baseline, grasps of the set the
            ranking found out of reach or without IK (the pipeline adds them: the planner only sees
            the grasps that passed).
        approaches_blocked: approaches that ran into an obstacle before reaching the object
            (Grasp-RRT), or grasps whose hand collides at the grasp or on its approach (ranking,
            added by the pipeline), whose arm configuration collides or whose straight approach
            from the pre-grasp is blocked (baseline).
        closings_failed: closings with too few contacts, on too few fingers, not in force
            closure, or unable to hold the load.
        closings_weak: closings in force closure with an epsilon below the planner's minimum.
        lifts_blocked: grasps that passed but whose lift was blocked.
        grasp_goals: grasps that passed every test and became candidates or goals.
    """

    planning_time_s: float = 0.0
    tree_size: int = 0
    collision_checks: int = 0
    grasp_hypotheses: int = 0
    grasps_evaluated: int = 0
    iterations: int = 0
    approaches_unreachable: int = 0
    approaches_blocked: int = 0
    closings_failed: int = 0
    closings_weak: int = 0
    lifts_blocked: int = 0
    grasp_goals: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PlanStats:
        # every field is a float or an int, as its default says: convert each by that type
        return cls(**{f.name: type(f.default)(data[f.name]) for f in fields(cls)})


FAILURES = ("no_reachable_grasp", "no_collision_free_approach", "not_force_closure", "grasp_too_weak",
            "lift_blocked", "timeout", "path_invalid", "start_invalid", "invalid_input", "goal_invalid")
"""The failure taxonomy of unsolved plans (see :func:`failure_of`)."""


def failure_of(status: PlanStatus, stats: PlanStats) -> str:
    """Why a plan failed, as one of :data:`FAILURES` ("" when it is solved).

    A search that found no grasp is labelled by the furthest stage any of its attempts reached, so
    that one attempt closing not in force closure outweighs many that were blocked on the way:
    lift blocked > grasp too weak (force closure below the minimum epsilon) > not in force closure
    > no collision-free approach > no reachable grasp (every approach stopped short of the object
    by the arm's reach, or no grasp candidate at all). A search that had usable grasps but no
    collision-free transit to them in time, or never got to try one, timed out.
    """
    if status is PlanStatus.SOLVED:
        return ""
    if status in (PlanStatus.PATH_INVALID, PlanStatus.START_INVALID, PlanStatus.INVALID_INPUT,
                  PlanStatus.GOAL_INVALID):
        return status.value
    if stats.grasp_goals > 0:
        return "timeout"  # goals existed: the motion to them was not found in time
    for count, failure in ((stats.lifts_blocked, "lift_blocked"), (stats.closings_weak, "grasp_too_weak"),
                           (stats.closings_failed, "not_force_closure"),
                           (stats.approaches_blocked, "no_collision_free_approach"),
                           (stats.approaches_unreachable, "no_reachable_grasp")):
        if count > 0:
            return failure
    return "no_reachable_grasp" if status is PlanStatus.NO_GRASP_FOUND else "timeout"


@dataclass(frozen=True)
class PlanResult:
    """The answer to a planning query.

    Attributes:
        status: the outcome; ``segments`` is non-empty exactly when it is ``SOLVED``.
        planner: name of the planner that produced it.
        joint_names: names of the columns of every segment's waypoints.
        segments: the path, in the order of :data:`SEGMENT_NAMES` (a subset of them).
        grasp: the chosen grasp, None for motion-only plans and unsolved queries.
        stats: planning statistics.
        seed: the seed the query ran with.
        message: a human-readable reason for an unsolved status ('' when solved).
        trajectory: the path timed over ``joint_names`` (segments labelled like ``segments``), or
            None when it has not been time-parameterised.
    """

    status: PlanStatus
    planner: str
    joint_names: tuple[str, ...]
    segments: tuple[PathSegment, ...] = ()
    grasp: GraspChoice | None = None
    stats: PlanStats = field(default_factory=PlanStats)
    seed: int | None = None
    message: str = ""
    trajectory: Trajectory | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "status", PlanStatus(self.status))
        object.__setattr__(self, "joint_names", tuple(self.joint_names))
        object.__setattr__(self, "segments", tuple(self.segments))
        if (self.status is PlanStatus.SOLVED) != bool(self.segments):
            raise ValueError(f"status {self.status.value} with {len(self.segments)} segments: "
                             "a solved plan needs a path and an unsolved one must have none")
        n = len(self.joint_names)
        for segment in self.segments:
            if segment.waypoints.shape[1] != n:
                raise ValueError(f"segment {segment.name!r} has {segment.waypoints.shape[1]} columns, "
                                 f"expected {n} (one per joint name)")

    @property
    def solved(self) -> bool:
        return self.status is PlanStatus.SOLVED

    @property
    def failure(self) -> str:
        """Why it is unsolved (:func:`failure_of`), "" when solved."""
        return failure_of(self.status, self.stats)

    @property
    def path(self) -> np.ndarray:
        """All waypoints in order, shared segment boundaries once, shape (m, n_joints)."""
        if not self.segments:
            return np.zeros((0, len(self.joint_names)))
        parts = [self.segments[0].waypoints]
        parts += [segment.waypoints[1:] for segment in self.segments[1:]]
        return np.vstack(parts)

    def segment(self, name: str) -> PathSegment:
        """The segment called ``name``; KeyError naming the segments present if there is none."""
        for segment in self.segments:
            if segment.name == name:
                return segment
        present = ", ".join(s.name for s in self.segments) or "none"
        raise KeyError(f"no segment {name!r}; segments present: {present}")

    def to_dict(self) -> dict[str, Any]:
        return {
            "status": self.status.value,
            "planner": self.planner,
            "joint_names": list(self.joint_names),
            "segments": [segment.to_dict() for segment in self.segments],
            "grasp": None if self.grasp is None else self.grasp.to_dict(),
            "stats": self.stats.to_dict(),
            "seed": self.seed,
            "message": self.message,
            "trajectory": None if self.trajectory is None else self.trajectory.to_dict(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PlanResult:
        return cls(
            status=PlanStatus(data["status"]),
            planner=data["planner"],
            joint_names=tuple(data["joint_names"]),
            segments=tuple(PathSegment.from_dict(s) for s in data["segments"]),
            grasp=None if data["grasp"] is None else GraspChoice.from_dict(data["grasp"]),
            stats=PlanStats.from_dict(data["stats"]),
            seed=data["seed"],
            message=data["message"],
            trajectory=None if data.get("trajectory") is None else Trajectory.from_dict(data["trajectory"]),
        )
