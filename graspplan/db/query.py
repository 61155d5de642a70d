"""Querying the grasp database by shape: similar objects, their best grasps, carried over and re-checked.

>>> db = GraspDatabase("grasps.db")
>>> result = db.query(mesh, "panda_barrett", k=5)
>>> result.grasp_set            # the query's own GraspSet: transferred grasps in force closure, best first

A query computes the mesh's shape descriptor (:mod:`graspplan.db.descriptor`), finds the ``k``
stored objects nearest to it that have grasps for the hand (one vectorised pass over the
descriptors, loaded once per database and hand), takes the ``grasps_per_object`` best grasps of
each (by stored epsilon, through the index on (object, hand, epsilon)), carries each over to the
query (:mod:`graspplan.db.transfer`) and refines and re-scores it there by approach-and-close. The
candidates are tried rank-major, round robin over the neighbours (the best grasp of the nearest
object, then the best of the second nearest, ..., then every neighbour's second best), so a good
grasp tends to come early; :attr:`QueryResult.first_fc_s` says when the first one in force
closure did. The result is ranked by epsilon on the query (ties: the earlier candidate first).

Everything is deterministic: the descriptor samples from a fixed seed, the search and the
refinement involve no randomness, so the same database and mesh always give the same grasps.
"""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from graspplan.db.descriptor import DESCRIPTOR_VERSION, PrincipalFrame, ShapeDescriptor, descriptor_distance, shape_descriptor
from graspplan.db.store import GraspStore
from graspplan.db.transfer import concat_hypotheses, transfer_hypotheses
from graspplan.errors import InputError
from graspplan.grasps.grasp_set import GraspSet
from graspplan.grasps.params import SynthesisParams

log = logging.getLogger(__name__)

DEFAULT_K = 5
DEFAULT_GRASPS_PER_OBJECT = 4


@dataclass(frozen=True)
class Neighbour:
    """A stored object found similar to the query.

    Attributes:
        object_id: its row in the database; source, scale: where it came from.
        distance: descriptor distance to the query (unit-free, see :func:`descriptor_distance`).
        extents: (3,) its principal extents [m].
        n_candidates: how many of its grasps were carried over.
    """

    object_id: int
    source: str
    scale: float
    distance: float
    extents: np.ndarray
    n_candidates: int


@dataclass(frozen=True)
class QueryResult:
    """What a query found.

    Attributes:
        hand: the robot name asked for.
        descriptor: the query's shape descriptor.
        neighbours: the k nearest stored objects, nearest first.
        grasp_set: the transferred grasps that passed on the query (force closure), epsilon
            descending; a GraspSet in the query mesh's frame (``source`` "transfer",
            ``hypothesis_index`` the candidate's position in the order tried).
        candidate_origin: (n_candidates, 2) int: for each candidate tried, in order, the index of
            its neighbour and its rank among that neighbour's stored grasps.
        n_candidates: grasps carried over and refined; n_force_closure: of them, in force closure.
        first_fc_s: seconds from the start of the query to the first candidate in force closure
            (None if none was).
        descriptor_s, search_s, refine_s, total_s: where the query's time went [s].
    """

    hand: str
    descriptor: ShapeDescriptor
    neighbours: tuple[Neighbour, ...]
    grasp_set: GraspSet
    candidate_origin: np.ndarray
    n_candidates: int
    n_force_closure: int
    first_fc_s: float | None
    descriptor_s: float
    search_s: float
    refine_s: float
    total_s: float

    @property
    def fc_fraction(self) -> float:
        """Share of the candidates in force closure after refinement (0 without candidates)."""
        return self.n_force_closure / self.n_candidates if self.n_candidates else 0.0


class GraspDatabase:
    """A grasp database opened for queries (read-only).

    Args:
        path: the .db file written by ``graspplan db build``.
        params: synthesis parameters of the refinement (approach, closing, analysis); the build's
            defaults if None. Friction comes from the query object (the parameters' friction
            values are not used).

    Raises:
        InputError: a missing, foreign, corrupted or newer-schema file.
    """

    def __init__(self, path: str | os.PathLike, params: SynthesisParams | None = None):
        from graspplan.db.build import DATABASE_SYNTHESIS

        self.path = Path(path)
        self.params = DATABASE_SYNTHESIS if params is None else params
        self._store = GraspStore(self.path, readonly=True)
        self._index: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def close(self) -> None:
        self._store.close()

    def __enter__(self) -> GraspDatabase:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def store(self) -> GraspStore:
        return self._store

    def hands(self) -> tuple[str, ...]:
        return self._store.hands()

    def _searchable(self, hand: str) -> tuple[np.ndarray, np.ndarray]:
        if hand not in self._index:
            ids, vectors = self._store.searchable(hand, DESCRIPTOR_VERSION)
            if len(ids) == 0:
                hands = ", ".join(self.hands()) or "none"
                raise InputError(f"no grasps for hand {hand!r} in the database (hands with grasps: {hands})",
                                 source=self.path, field="hand")
            self._index[hand] = (ids, vectors)
        return self._index[hand]

    def nearest(self, descriptor: ShapeDescriptor, hand: str, k: int) -> list[tuple[int, float]]:
        """(object id, distance) of the ``k`` stored objects with grasps for ``hand`` nearest to
        ``descriptor``, nearest first (ties: lower id first)."""
        ids, vectors = self._searchable(hand)
        distances = descriptor_distance(descriptor.vector(), vectors)
        order = np.lexsort((ids, distances))[:k]
        return [(int(ids[i]), float(distances[i])) for i in order]

    def query(self, obj, hand: str, k: int = DEFAULT_K, *,
              grasps_per_object: int = DEFAULT_GRASPS_PER_OBJECT) -> QueryResult:
        """Grasps for ``obj`` transferred from its ``k`` most similar stored objects.

        Args:
            obj: the query: a watertight trimesh (object frame [m], default friction) or a
                :class:`~graspplan.grasps.synthesis.ObjectModel` (its friction and centre of mass).
            hand: a robot name (its hand), e.g. "panda_barrett".
            k: neighbours (>= 1).
            grasps_per_object: best stored grasps taken from each neighbour (>= 1).

        Raises:
            InputError: k or grasps_per_object < 1, a mesh grasping cannot use, a hand without
                grasps in the database; RobotError: an unknown robot.
        """
        from graspplan.grasps.synthesis import HypothesisEvaluator, ObjectModel, assemble_grasp_set, check_mesh
        from graspplan.robot import load_robot

        for name, value in (("k", k), ("grasps_per_object", grasps_per_object)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise InputError(f"expected an integer >= 1, got {value!r}", field=name)
        t0 = time.perf_counter()
        if isinstance(obj, trimesh.Trimesh):
            obj = ObjectModel.from_mesh(obj)
        elif not isinstance(obj, ObjectModel):
            raise InputError(f"expected a trimesh.Trimesh or an ObjectModel, got {type(obj).__name__}", field="mesh")
        check_mesh(obj.mesh)
        robot = load_robot(hand)
        descriptor = shape_descriptor(obj.mesh)
        t_descriptor = time.perf_counter()
        found = self.nearest(descriptor, hand, int(k))
        names = tuple(robot.hand.preshapes)
        per_neighbour, neighbours = [], []
        for object_id, distance in found:
            stored = self._store.object(object_id)
            grasps = self._store.best_grasps(object_id, hand, int(grasps_per_object))
            frame = PrincipalFrame(stored.record.T_obj_principal, stored.record.extents)
            per_neighbour.append(transfer_hypotheses(grasps, frame, descriptor.frame, names))
            neighbours.append(Neighbour(object_id, stored.record.source, stored.record.scale, distance,
                                        stored.record.extents, len(grasps)))
        order = _round_robin([len(h) for h in per_neighbour])
        hyps = concat_hypotheses(per_neighbour, names)
        offsets = np.concatenate([[0], np.cumsum([len(h) for h in per_neighbour])]).astype(np.int64)
        hyps = hyps.take(np.array([offsets[n] + r for n, r in order], dtype=np.int64))
        t_search = time.perf_counter()
        evaluator = HypothesisEvaluator(robot, obj, self.params)
        outcomes, first_fc = [], None
        for i in range(len(hyps)):
            outcome = evaluator.evaluate(hyps.take(slice(i, i + 1)))[0]
            outcomes.append(outcome)
            if first_fc is None and not outcome.reason and outcome.force_closure:
                first_fc = time.perf_counter() - t0
        grasp_set = assemble_grasp_set(robot, obj, self.params, hyps, outcomes, key="")
        grasp_set = grasp_set.subset(np.argsort(-grasp_set.epsilon_l1, kind="stable"))
        t_end = time.perf_counter()
        n_fc = int(np.count_nonzero(grasp_set.force_closure))
        log.info("db query: %d neighbours, %d candidates, %d in force closure, %.3f s", len(neighbours), len(hyps),
                 n_fc, t_end - t0)
        return QueryResult(
            hand=hand, descriptor=descriptor, neighbours=tuple(neighbours), grasp_set=grasp_set,
            candidate_origin=np.array(order, dtype=np.int64).reshape(-1, 2), n_candidates=len(hyps),
            n_force_closure=n_fc, first_fc_s=first_fc, descriptor_s=t_descriptor - t0,
            search_s=t_search - t_descriptor, refine_s=t_end - t_search, total_s=t_end - t0)


def _round_robin(counts: list[int]) -> list[tuple[int, int]]:
    """(neighbour, rank) pairs rank-major: every neighbour's best, then every second best, ..."""
    return [(n, r) for r in range(max(counts, default=0)) for n, c in enumerate(counts) if r < c]


def query_dict(result: QueryResult) -> dict:
    """A query result, JSON-ready: neighbours, counts, timings [s] and the grasps (query mesh frame)."""
    return {
        "hand": result.hand,
        "grasp_frame": "T_obj_tcp (grasp centre, z = approach direction) in the query mesh's frame; T_obj_palm also given",
        "extents": result.descriptor.extents.tolist(),
        "neighbours": [{"object_id": n.object_id, "source": n.source, "scale": n.scale, "distance": n.distance,
                        "extents": n.extents.tolist(), "n_candidates": n.n_candidates} for n in result.neighbours],
        "n_candidates": result.n_candidates,
        "n_force_closure": result.n_force_closure,
        "first_fc_s": result.first_fc_s,
        "timing_s": {"descriptor": result.descriptor_s, "search": result.search_s, "refine": result.refine_s,
                     "total": result.total_s},
        "grasp_set": result.grasp_set.to_dict(),
    }
