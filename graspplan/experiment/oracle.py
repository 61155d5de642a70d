"""The feasibility oracle of generated scenes: a slow, exhaustive search for a plan that holds.

A generated scene counts in the benchmark only if this search finds a grasp plan whose grasp holds
under the physics verdict (:func:`graspplan.experiment.outputs.validate_plan`, the project's
:func:`graspplan.sim.validate_grasp`). The search is the ranked baseline made exhaustive: a large
grasp set (:class:`OracleConfig` ``synthesis``, several times the default), ranked in the scene
with inverse kinematics for every grasp, then RRTConnect to the whole ranked set as one goal region
(:func:`graspplan.planning.baseline.plan_ranked_rrtconnect`, every grasp tried in rank order with
its approach, closing and lift), the plan timed and re-checked as any plan is
(:func:`graspplan.experiment.pipeline.run_planner`). A plan whose grasp fails in physics is set
aside, its grasp removed, and the search goes on over the others, until a plan holds, the planning
budget (``time_limit``, summed over the searches) is spent, ``max_validations`` plans have failed,
or no grasp is left.

A shortcut comes first (:class:`OracleConfig` ``shortcut_hypotheses``): the same search over a
seeded subsample of the large set's hypotheses, whose grasps are therefore grasps of the large
set, about a tenth as costly to synthesise (synthesis is nearly all of the oracle's cost). A plan
it finds that holds is the answer (a true one: that grasp of the large set holds); when it finds
none, the search over the whole large set runs as it would without the shortcut, with its whole
budget, so an infeasible answer always comes from the exhaustive search and a scene the large set
accepts is never rejected.

The answer is cached by content (:func:`feasibility_key`: the scene file's resolved content with
every mesh file's bytes, the robot, the experiment settings the search uses, the oracle's
parameters and the physics verdict's code), so each scene is paid for once: ``$GRASPPLAN_CACHE/oracle/<key>.json``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from graspplan.atomic import write_text_atomic
from graspplan.experiment.config import ExperimentConfig, OracleConfig

log = logging.getLogger(__name__)

ORACLE_VERSION = 3  # part of the cache key: raise it when the search changes (2: the shortcut search first;
# 3: scenes load their targets as the simulated geometry on a support; the grasp set's and the
# decomposition's versions are keyed too)
ORACLE_PLANNER = "ranked_rrtconnect"


@dataclass(frozen=True)
class FeasibilityVerdict:
    """The oracle's answer for one scene and robot.

    Attributes:
        feasible: a plan was found whose grasp held in physics.
        reason: "held", or why not (no reachable grasp, no plan within the budget, every plan
            found failed in physics, with the last physics reason).
        ranked_grasps: collision-free, reachable grasps of the large set in the scene.
        plans: plans found (each then judged in physics).
        validations: physics verdicts run.
        planning_s: planning time spent [s] (the budget counts this).
        wall_s: the whole search, grasp sets and rankings included [s] (when it ran; cached answers
            keep the time of the run that made them).
        key: the content key it is cached under.
        shortcut: the plan that held came from the shortcut search (ranked_grasps, plans and
            validations are then the shortcut's; otherwise they are the large set's search, and
            planning_s counts both searches).
    """

    feasible: bool
    reason: str
    ranked_grasps: int
    plans: int
    validations: int
    planning_s: float
    wall_s: float
    key: str
    shortcut: bool

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> FeasibilityVerdict:
        names = {f.name for f in dataclasses.fields(cls)}
        if not isinstance(data, dict) or set(data) != names:
            raise ValueError(f"expected keys {sorted(names)}")
        return cls(**data)


def _file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def feasibility_key(scene_file: str | os.PathLike, robot: str | None, config: ExperimentConfig,
                    oracle: OracleConfig) -> str:
    """The content key of an oracle question: SHA-256 over the scene file's content (parsed; each
    mesh path replaced by the SHA-256 of the file it resolves to; the scene's name left out), the
    robot (its description as the grasp-set cache fingerprints it, home configuration and base),
    the experiment settings the search uses (the baseline's parameters, the pre-shape, ranking,
    timing, lift; the config's own grasp set is replaced by the oracle's), the oracle's parameters,
    the versions of grasp synthesis and of the convex decomposition (the grasp set searched and
    the target's geometry), and the physics verdict's code (the sources of :mod:`graspplan.sim`,
    which has no version number of its own: a changed verdict asks again)."""
    from graspplan.geometry.decomposition import DECOMPOSITION_VERSION
    from graspplan.grasps.cache import hand_fingerprint
    from graspplan.grasps.synthesis import SYNTHESIS_VERSION
    from graspplan.robot import load_robot
    from graspplan.scene.objects import resolve_mesh_path, transform_from_pose
    from graspplan.scene.schema import SceneSpec
    from graspplan.schema import load_yaml_model

    path = Path(scene_file)
    spec = load_yaml_model(SceneSpec, path)
    data = spec.model_dump(mode="json", exclude={"name"})
    for obj in [data["target"], *data["obstacles"]]:
        if obj.get("mesh"):
            obj["mesh"]["path"] = _file_digest(resolve_mesh_path(obj["mesh"]["path"], path.parent))
    robot_name = spec.robot if robot is None else robot
    data["robot"] = robot_name
    model = load_robot(robot_name, T_world_base=transform_from_pose(spec.base))
    settings = {
        "preshape": config.planner.preshape,
        "ranked_rrtconnect": config.planner.ranked_rrtconnect.model_dump(mode="json"),
        "engine": config.physics.engine,
        **config.model_dump(mode="json", include={"ranking", "timing", "lift_height"}),
    }
    payload = {
        "oracle_version": ORACLE_VERSION,
        "synthesis_version": SYNTHESIS_VERSION,
        "decomposition_version": DECOMPOSITION_VERSION,
        "scene": data,
        "robot": {**hand_fingerprint(model), "q_home": np.asarray(model.q_home, float).round(12).tolist()},
        "settings": settings,
        "oracle": oracle.model_dump(mode="json"),
        "physics": _verdict_digest(),
    }
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _verdict_digest() -> str:
    """SHA-256 over the source files of graspplan.sim (the physics verdict and its worlds)."""
    import graspplan.sim

    h = hashlib.sha256()
    for path in sorted(Path(graspplan.sim.__file__).parent.glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def _cache_path(key: str, cache_dir) -> Path:
    from graspplan.grasps.cache import resolve_cache_dir

    return resolve_cache_dir(cache_dir) / "oracle" / f"{key}.json"


def check_feasible(scene_file: str | os.PathLike, config: ExperimentConfig, *, robot: str | None = None,
                   oracle: OracleConfig | None = None, cache_dir: str | os.PathLike | None = None) -> FeasibilityVerdict:
    """The oracle's verdict on a scene for a robot, from the cache or searched now (see the module
    docstring).

    Args:
        scene_file: the scene file.
        config: the experiment settings (planner parameters, pre-shape, timing, lift, ranking);
            its ``synthesis`` is replaced by the oracle's large grasp set.
        robot: the robot overriding the scene's (None: the scene's).
        oracle: the oracle's parameters (default: :class:`OracleConfig` defaults).
        cache_dir: the cache (default ``$GRASPPLAN_CACHE`` or ~/.cache/graspplan).
    """
    oracle = OracleConfig() if oracle is None else oracle
    key = feasibility_key(scene_file, robot, config, oracle)
    path = _cache_path(key, cache_dir)
    if path.is_file():
        try:
            verdict = FeasibilityVerdict.from_dict(json.loads(path.read_text(encoding="utf-8")))
            if verdict.key == key:
                return verdict
        except (ValueError, TypeError, json.JSONDecodeError) as exc:
            log.warning("ignoring unreadable oracle answer %s: %s", path, exc)
    verdict = _search(Path(scene_file), config, robot, oracle, key, cache_dir)
    write_text_atomic(path, json.dumps(verdict.to_dict(), indent=1) + "\n")
    return verdict


def shortcut_synthesis(oracle: OracleConfig):
    """The grasp set of the shortcut search: ``oracle.shortcut_hypotheses`` of the large set's
    hypotheses (the synthesis' seeded subsample, so each of its grasps is one of the large set's),
    or None when there is none: not asked for, or not fewer than the large set's surface-ray
    hypotheses alone (it might not be a strict subsample)."""
    large = oracle.synthesis
    rays = large.n_normal * large.n_rolls * len(large.standoffs)
    if oracle.shortcut_hypotheses is None or oracle.shortcut_hypotheses >= min(rays, large.max_hypotheses or rays):
        return None
    return oracle.synthesis.model_copy(update={"max_hypotheses": oracle.shortcut_hypotheses})


def _search(scene_file: Path, config: ExperimentConfig, robot: str | None, oracle: OracleConfig, key: str,
            cache_dir) -> FeasibilityVerdict:
    t0 = time.perf_counter()
    spent = 0.0
    shortcut = shortcut_synthesis(oracle)
    if shortcut is not None:
        found = _search_set(scene_file, config.model_copy(update={"synthesis": shortcut}), robot, oracle, key, cache_dir)
        if found.feasible:
            return dataclasses.replace(found, wall_s=time.perf_counter() - t0, shortcut=True)
        spent = found.planning_s
        log.info("oracle: %s: the shortcut's %d hypotheses gave no plan that held (%s); searching the large set",
                 scene_file, oracle.shortcut_hypotheses, found.reason)
    found = _search_set(scene_file, config.model_copy(update={"synthesis": oracle.synthesis}), robot, oracle, key,
                        cache_dir)
    if not found.feasible:
        log.info("oracle: %s: infeasible (%s)", scene_file, found.reason)
    return dataclasses.replace(found, planning_s=found.planning_s + spent, wall_s=time.perf_counter() - t0)


def _search_set(scene_file: Path, config: ExperimentConfig, robot: str | None, oracle: OracleConfig, key: str,
                cache_dir) -> FeasibilityVerdict:
    """The exhaustive search over the grasp set ``config.synthesis`` describes (module docstring),
    with the whole planning budget ``oracle.time_limit``; its wall_s (0) and shortcut (False) are
    the caller's to fill in."""
    from graspplan.experiment.outputs import validate_plan
    from graspplan.experiment.pipeline import prepare, run_planner

    prepared = prepare(config, robot=robot, scene_file=str(scene_file), planner=ORACLE_PLANNER, cache_dir=cache_dir)
    ranking = prepared.ranking.complete()  # exhaustive: every grasp scored, IK for each
    prepared = dataclasses.replace(prepared, ranking=ranking)
    remaining = list(ranking.valid)
    ranked = len(remaining)
    plans = validations = 0
    planning_s = 0.0
    planner_failure = "no collision-free, reachable grasp in the oracle's grasp set" if not remaining else ""
    physics_failure = ""
    seed = 0
    while remaining and planning_s < oracle.time_limit and validations < oracle.max_validations:
        attempt = dataclasses.replace(prepared, ranking=dataclasses.replace(ranking, grasps=tuple(remaining)))
        result = run_planner(attempt, ORACLE_PLANNER, seed=seed, time_limit=oracle.time_limit - planning_s)
        planning_s += result.stats.planning_time_s
        seed += 1
        if not result.solved:
            planner_failure = f"no plan within {oracle.time_limit:g} s ({result.failure}: {result.message})"
            if result.status.value in ("timeout", "no_grasp_found"):
                break  # the whole remaining set was tried, or the budget is spent
            continue  # path_invalid: try again with another seed
        plans += 1
        verdict = validate_plan(prepared.scene, result, engine=config.physics.engine, timing=config.timing)
        validations += 1
        if verdict.success:
            return FeasibilityVerdict(True, "held", ranked, plans, validations, planning_s, 0.0, key, False)
        physics_failure = verdict.reason
        planner_failure = ""
        # set the grasp of this plan aside: the ranked grasp whose configuration it started from
        q = np.asarray(result.grasp.q_grasp)
        nearest = int(np.argmin([np.linalg.norm(np.asarray(g.q) - q) for g in remaining]))
        del remaining[nearest]
    if plans:
        last = f"every plan failed in physics ({plans} plans; last: {physics_failure})"
        if planner_failure:
            last += f"; then {planner_failure}"
    else:
        last = planner_failure or f"no plan within {oracle.time_limit:g} s"
    return FeasibilityVerdict(False, last, ranked, plans, validations, planning_s, 0.0, key, False)
