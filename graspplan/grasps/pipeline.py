"""Scene (or grasps config) in, ranked grasps out: the glue behind ``graspplan grasps``.

:func:`run_grasps_job` loads the scene, builds or loads the target's grasp set and ranks it;
:func:`write_outputs` writes ``grasps.json`` (ranked, with the scores and every grasp's contacts and
quality) and ``grasps.csv`` (one row per ranked grasp).
"""

from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import dataclass
from pathlib import Path

from graspplan.atomic import write_text_atomic
from graspplan.grasps.cache import CachedGraspSet
from graspplan.grasps.params import GraspsConfig, RankingParams, SynthesisParams
from graspplan.grasps.ranking import Ranking, rank_grasps
from graspplan.grasps.synthesis import ObjectModel, ProgressCallback, get_grasp_set
from graspplan.schema import parse_model, read_yaml

JSON_FILE, CSV_FILE = "grasps.json", "grasps.csv"
OUTPUTS = (JSON_FILE, CSV_FILE)
CSV_COLUMNS = (
    "rank", "index", "status", "combined", "quality", "clearance", "reachability", "force_closure",
    "epsilon_l1", "preshape", "n_contacts", "hand_clearance_m", "manipulability",
    "tcp_x", "tcp_y", "tcp_z", "approach_x", "approach_y", "approach_z",
)


@dataclass(frozen=True)
class GraspsJob:
    """What to do: the scene file, a robot override, parameters, worker count."""

    scene_path: Path
    robot: str | None
    synthesis: SynthesisParams
    ranking: RankingParams
    workers: int


@dataclass(frozen=True)
class GraspsOutcome:
    """The loaded scene, the grasp set (and whether it came from the cache) and its ranking."""

    job: GraspsJob
    scene: object
    cached: CachedGraspSet
    ranking: Ranking


def load_job(path: str | os.PathLike, *, robot: str | None = None, workers: int | None = None) -> GraspsJob:
    """A job from a grasps config (a file with a ``scene`` key) or from a scene file (defaults)."""
    path = Path(path)
    data = read_yaml(path)
    if isinstance(data, dict) and "scene" in data and isinstance(data["scene"], str):
        from graspplan.robot.registry import check_robot_name

        config = parse_model(GraspsConfig, data, source=path)
        scene_path = (path.parent / config.scene).resolve()
        check_robot_name(config.robot, source=path, field="robot")
        job = GraspsJob(scene_path, config.robot, config.synthesis, config.ranking, config.workers)
    else:
        job = GraspsJob(path, None, SynthesisParams(), RankingParams(), 2)
    return GraspsJob(
        job.scene_path,
        robot if robot is not None else job.robot,
        job.synthesis,
        job.ranking,
        workers if workers is not None else job.workers,
    )


def run_grasps_job(
    job: GraspsJob, *, cache_dir: str | os.PathLike | None = None, progress: ProgressCallback | None = None
) -> GraspsOutcome:
    """Load the scene, get the target's grasp set (cache or build), rank it in the scene."""
    from graspplan.scene import load_scene

    scene = load_scene(job.scene_path, robot=job.robot)  # a scene without a target is a ConfigError
    cached = get_grasp_set(
        scene.robot,
        ObjectModel.from_scene_object(scene.target),
        job.synthesis,
        cache_dir=cache_dir,
        workers=job.workers,
        progress=progress,
    )
    ranking = rank_grasps(cached.grasp_set, scene, job.ranking)
    return GraspsOutcome(job, scene, cached, ranking)


def outcome_dict(outcome: GraspsOutcome) -> dict:
    """Everything ``grasps.json`` holds, JSON-ready; grasps in ranked order."""
    grasp_set, ranking = outcome.cached.grasp_set, outcome.ranking
    return {
        "scene": str(outcome.job.scene_path),
        "robot": outcome.scene.robot.name,
        "target": outcome.scene.target.name,
        "grasp_frame": "T_obj_tcp (grasp centre, z = approach direction); T_obj_palm also given",
        "cache": {"key": grasp_set.key, "path": str(outcome.cached.path), "hit": outcome.cached.hit},
        "grasp_set": grasp_set.summary_dict(),
        "ranking": {
            "weights": ranking.weights.model_dump(),
            "reason": ranking.reason,
            "n_ranked": len(ranking),
            "n_valid": len(ranking.valid),
            "ik_calls": ranking.ik_calls,
            "clearance_s": ranking.clearance_s,
            "reachability_s": ranking.reachability_s,
        },
        "grasps": [{**r.to_dict(), "grasp": grasp_set.grasp_dict(r.index)} for r in ranking.grasps],
    }


def csv_text(outcome: GraspsOutcome) -> str:
    """``grasps.csv``: one row per ranked grasp (:data:`CSV_COLUMNS`)."""
    grasp_set = outcome.cached.grasp_set
    stream = io.StringIO()
    writer = csv.writer(stream, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for r in outcome.ranking.grasps:
        i = r.index
        n_contacts = int(grasp_set.contact_offsets[i + 1] - grasp_set.contact_offsets[i])
        approach = r.T_world_tcp[:3, 2]
        writer.writerow([
            r.rank, i, r.status, f"{r.combined:.6f}", f"{r.quality:.6f}", f"{r.clearance:.6f}",
            f"{r.reachability:.6f}", int(grasp_set.force_closure[i]), f"{grasp_set.epsilon_l1[i]:.6g}",
            grasp_set.preshape_names[grasp_set.preshape[i]], n_contacts, f"{r.hand_clearance:.6f}",
            f"{r.manipulability:.6g}", *(f"{v:.6f}" for v in r.T_world_tcp[:3, 3]),
            *(f"{v:.6f}" for v in approach),
        ])
    return stream.getvalue()


def write_outputs(outcome: GraspsOutcome, out_dir: str | os.PathLike) -> tuple[Path, Path]:
    """Write ``grasps.json`` and ``grasps.csv`` into ``out_dir`` (atomically); return their paths."""
    out_dir = Path(out_dir)
    json_path, csv_path = out_dir / JSON_FILE, out_dir / CSV_FILE
    write_text_atomic(json_path, json.dumps(outcome_dict(outcome), indent=1) + "\n")
    write_text_atomic(csv_path, csv_text(outcome))
    return json_path, csv_path
