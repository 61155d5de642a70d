"""Benchmark GraspRRT against the ranked-grasp baseline, and graspplan's RRTConnect against MPlib.

Grasp planning: for every shipped scene (envs/scenes/*.yaml) and both hands (panda_gripper,
panda_barrett), each planner runs once per seed with the same time limit through graspplan's
pipeline (:func:`graspplan.experiment.pipeline.prepare` / ``run_planner``: plan, time, re-check the
timed samples) with the project's default experiment settings (configs/base.yaml; the three-finger
hand travels in its spherical pre-shape). Per scene and hand: success rate, median and 90th
percentile of the planner's time over all seeds (a failure counts with the time it spent, about the
limit), and over the solved seeds the medians of arm path length (rad), duration of the timed plan
(s) and grasp quality (Ferrari-Canny epsilon of the grasp as closed in the scene). The baseline's
grasp set comes from graspplan's grasp cache (built on first use) and is ranked, IK included, once
per scene and hand; that one-off time is ``ranking_s``, beside the planner's own time.

Motion only: from the scene's start configuration to seeded, collision-free goal configurations
near the target that the straight joint-space line does not reach (no grasping, gripper open),
planned in the 7 arm joints by graspplan's :func:`graspplan.planning.motion.plan_motion` (OMPL
RRTConnect, the baseline's resolution, graspplan's collision world) and by MPlib's OMPL RRTConnect
for the Panda, in the same run, with the same robot geometry (the convex hulls graspplan collides,
written to a URDF for MPlib), the same self-collision exclusions (an SRDF from graspplan's
allowed-collision matrix), the same obstacles (primitives as fcl primitives, meshes as fcl BVHs, at
the same poses), the same queries and the same time limit. MPlib pins numpy < 2, so it runs in its
own virtual environment (``experiments/results/mplib-venv``, created on first use with
``pip install mplib``) through ``experiments/mplib_driver.py``; each process measures the time of
its planner call alone (solve, simplification and, for graspplan, its dense re-check). Every path
of either planner is re-checked at 0.005 rad in graspplan's collision world; one that collides
counts as a failure.

Time parameterisation: for each solved grasp plan, ``toppra_ms`` is the wall time of toppra on its
transit (:func:`graspplan.timing.time_optimal`) and ``timing_step_ms`` that of the pipeline's whole
timing step (toppra transit, ruckig approach/close/lift), both run again on their own.

    python experiments/bench_planners.py --quick   # tabletop_clutter, three-finger hand, 3 seeds

The last stdout line is one JSON object; per-run records go to experiments/results/bench_planners.json
(and, as each run ends, one JSON line each to bench_planners.runs.jsonl beside it).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import math
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

EXPERIMENTS = Path(__file__).resolve().parent
REPO = EXPERIMENTS.parent
SCENES_DIR = REPO / "envs" / "scenes"
RESULTS = EXPERIMENTS / "results"
MPLIB_VENV = RESULTS / "mplib-venv"
MPLIB_DRIVER = EXPERIMENTS / "mplib_driver.py"
HANDS = ("panda_gripper", "panda_barrett")
MPLIB_ROBOT = "panda_gripper"  # MPlib's Panda: the arm with its own gripper
MOVE_GROUP = "panda_hand"
CHECK_RESOLUTION = 0.005  # rad, joint-space step of the independent dense re-check of every path
GOAL_NEAR_TARGET = 0.3  # m, motion-only goals put the tcp within this distance of the target centre
BASE_CONFIG = REPO / "configs" / "base.yaml"
# The pre-shape each hand travels in (configs/tabletop_barrett.yaml's for the three-finger hand;
# the gripper keeps the scene's open start).
PRESHAPES = {"panda_gripper": None, "panda_barrett": "spherical"}
PLANNERS = ("grasp_rrt", "ranked_rrtconnect")

log = logging.getLogger("bench_planners")


@dataclass(frozen=True)
class Settings:
    """What one benchmark run covers."""

    scenes: tuple[str, ...]
    hands: tuple[str, ...]
    seeds: int
    time_limit: float  # s, per grasp-planning query
    motion_scenes: tuple[str, ...]
    motion_queries: int
    motion_time_limit: float  # s, per motion-only query
    probes: int  # random configurations per scene whose collision verdicts MPlib and graspplan compare
    synthesis_hypotheses: int | None  # grasp-set size cap for the baseline (None: graspplan's default)


def settings_for(quick: bool, scenes: tuple[str, ...]) -> Settings:
    """The quick run covers tabletop_clutter with the three-finger hand (3 seeds, 2 s, a grasp set
    of at most 150 hypotheses) and 2 motion-only queries (0.5 s); the full run every scene, both
    hands, 20 seeds, 5 s, and 20 motion-only queries per scene (5 s)."""
    if quick:
        return Settings(scenes=("tabletop_clutter",), hands=("panda_barrett",), seeds=3, time_limit=2.0,
                        motion_scenes=("tabletop_clutter",), motion_queries=2, motion_time_limit=0.5,
                        probes=200, synthesis_hypotheses=150)
    return Settings(scenes=scenes, hands=HANDS, seeds=20, time_limit=5.0, motion_scenes=scenes,
                    motion_queries=20, motion_time_limit=5.0, probes=1000, synthesis_hypotheses=None)


class RunLog:
    """Every run's record as one JSON line, written as it happens (a crash keeps what ran)."""

    def __init__(self, path: Path | None):
        self.path = path
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text("")

    def write(self, record: dict) -> None:
        if self.path is not None:
            with self.path.open("a") as stream:
                stream.write(json.dumps(record) + "\n")


# ----- statistics --------------------------------------------------------------------------------


def summarize(runs: list[dict]) -> dict:
    """success_rate, median_s, p90_s (over all runs, failures at the time they spent), and the
    medians of path_length, duration and quality over the solved runs (None if none solved)."""
    times = np.array([r["time_s"] for r in runs], dtype=float)
    solved = [r for r in runs if r["solved"]]

    def solved_median(key: str) -> float | None:
        values = [r[key] for r in solved if r.get(key) is not None]
        return float(np.median(values)) if values else None

    return {
        "success_rate": len(solved) / len(runs) if runs else 0.0,
        "median_s": float(np.median(times)) if runs else None,
        "p90_s": float(np.percentile(times, 90)) if runs else None,
        "quality": solved_median("quality"),
        "path_length": solved_median("path_length"),
        "duration": solved_median("duration"),
        "runs": len(runs),
    }


def path_length(waypoints: np.ndarray) -> float:
    """Sum of joint-space distances between consecutive waypoints (m, n)."""
    return float(np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum()) if len(waypoints) > 1 else 0.0


def densely_free(world, to_q, waypoints: np.ndarray, resolution: float = CHECK_RESOLUTION) -> bool:
    """Whether every configuration along the polyline (m, k) is collision-free in ``world``, checked
    at most ``resolution`` apart; ``to_q`` maps a row to the full joint vector."""
    waypoints = np.asarray(waypoints, dtype=float)
    points = [waypoints[:1]]
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        k = max(1, math.ceil(float(np.linalg.norm(b - a)) / resolution))
        points.append(a + (np.arange(1, k + 1)[:, None] / k) * (b - a))
    Q = np.array([to_q(x) for x in np.vstack(points)])
    return not bool(np.any(world.in_collision_batch(Q)))


# ----- grasp planning ----------------------------------------------------------------------------


def experiment_config(settings: Settings, hand: str):
    """configs/base.yaml (the project's default experiment) with the hand's pre-shape and, in
    quick mode, a smaller grasp set for the baseline."""
    from graspplan.experiment.config import load_config

    config = load_config(BASE_CONFIG)
    update = {"planner": config.planner.model_copy(update={"preshape": PRESHAPES[hand]})}
    if settings.synthesis_hypotheses is not None:
        update["synthesis"] = config.synthesis.model_copy(update={"max_hypotheses": settings.synthesis_hypotheses})
    return config.model_copy(update=update)


def with_ranking(prepared):
    """The prepared experiment with its target's grasp set (graspplan's cache) ranked in the scene,
    and the time the ranking (IK included) took, s."""
    from graspplan.grasps import ObjectModel, get_grasp_set, rank_grasps

    config, scene = prepared.config, prepared.scene
    t0 = time.perf_counter()
    cached = get_grasp_set(scene.robot, ObjectModel.from_scene_object(scene.target), config.synthesis, workers=2)
    build_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    ranking = rank_grasps(cached.grasp_set, scene, config.ranking)
    ranking_s = time.perf_counter() - t0
    log.info("%s/%s: %d grasps (%s, %.1f s), %d valid after ranking (%.2f s)", scene.name, scene.robot.name,
             len(cached.grasp_set), "cached" if cached.hit else "built", build_s, len(ranking.valid), ranking_s)
    return dataclasses.replace(prepared, ranking=ranking), ranking_s, len(cached.grasp_set)


def timing_ms(prepared, result) -> dict:
    """Milliseconds (wall and CPU) of time-parameterising a solved plan, run again on their own:
    toppra on the transit alone, and the pipeline's whole timing step (toppra transit plus ruckig
    approach, closing and lift, whose waypoints it first merges into collision-checked straight
    pieces)."""
    from graspplan.experiment.pipeline import segment_validity
    from graspplan.experiment.timed_plan import time_plan
    from graspplan.timing import time_optimal

    limits = prepared.limits

    def clocked(function, *args, **kwargs) -> tuple[float, float]:
        wall, cpu = time.perf_counter(), time.process_time()
        function(*args, **kwargs)
        return (time.perf_counter() - wall) * 1e3, (time.process_time() - cpu) * 1e3

    toppra = clocked(time_optimal, result.segment("transit").waypoints, limits.velocity, limits.acceleration,
                     control_rate_hz=limits.control_rate_hz, max_deviation=limits.max_deviation)
    pipeline = clocked(time_plan, result, segment_validity(prepared, result), limits)
    return {"toppra_ms": toppra[0], "toppra_cpu_ms": toppra[1], "timing_step_ms": pipeline[0],
            "timing_step_cpu_ms": pipeline[1]}


def grasp_record(prepared, result, call_s: float) -> dict:
    """One query's figures: status, planner time, and for a solved plan its arm path length (rad),
    timed duration (s), time-parameterisation cost (ms) and grasp quality (epsilon in the scene)."""
    stats = result.stats
    record = {"status": result.status.value, "solved": result.solved, "time_s": stats.planning_time_s,
              "call_s": call_s, "tree_size": stats.tree_size, "collision_checks": stats.collision_checks,
              "grasp_hypotheses": stats.grasp_hypotheses, "grasps_evaluated": stats.grasps_evaluated,
              "message": result.message}
    if result.solved:
        arm = np.asarray(prepared.scene.robot.arm_indices)
        record.update(path_length=path_length(result.path[:, arm]), duration=result.trajectory.duration,
                      quality=result.grasp.epsilon, score=result.grasp.score, n_contacts=result.grasp.n_contacts,
                      **timing_ms(prepared, result))
    return record


def run_grasp_planners(settings: Settings, run_log: RunLog) -> tuple[dict, list[dict]]:
    """Both planners through graspplan's pipeline on every scene x hand x seed: summaries per
    planner ({"scene/hand": summary}, or {"error": message} for a scene and hand that could not be
    set up) and the raw records."""
    from graspplan.errors import GraspPlanError
    from graspplan.experiment.pipeline import prepare, run_planner

    summaries: dict[str, dict] = {planner: {} for planner in PLANNERS}
    records = []
    for scene_name in settings.scenes:
        for hand in settings.hands:
            key = f"{scene_name}/{hand}"
            try:
                prepared = prepare(experiment_config(settings, hand), robot=hand, scene_file=scene_name)
                prepared, ranking_s, set_size = with_ranking(prepared)
            except GraspPlanError as exc:
                log.warning("%s: cannot set up: %s", key, exc)
                for planner in PLANNERS:
                    summaries[planner][key] = {"error": str(exc)}
                continue
            runs: dict[str, list[dict]] = {planner: [] for planner in PLANNERS}
            for seed in range(settings.seeds):
                for planner in PLANNERS:
                    t0 = time.perf_counter()
                    result = run_planner(prepared, planner, seed=seed, time_limit=settings.time_limit)
                    record = {"scene": scene_name, "hand": hand, "planner": planner, "seed": seed,
                              **grasp_record(prepared, result, time.perf_counter() - t0)}
                    runs[planner].append(record)
                    records.append(record)
                    run_log.write(record)
                    log.info("%s %s seed %d: %s in %.2f s", key, planner, seed, result.status.value,
                             result.stats.planning_time_s)
            for planner in PLANNERS:
                summaries[planner][key] = summarize(runs[planner])
            summaries["ranked_rrtconnect"][key].update(ranking_s=ranking_s, grasp_set_size=set_size,
                                                       valid_ranked_grasps=len(prepared.ranking.valid))
    return summaries, records


# ----- motion only: graspplan's RRTConnect vs MPlib ----------------------------------------------


class ArmOnly:
    """The arm's 7 joints as the planning space, the hand and everything else held at q_fixed."""

    def __init__(self, robot, q_fixed: np.ndarray):
        self.arm = np.asarray(robot.arm_indices)
        self.q_fixed = np.array(q_fixed, dtype=float)

    def q(self, x_arm: np.ndarray) -> np.ndarray:
        q = self.q_fixed.copy()
        q[self.arm] = x_arm
        return q

    def q_batch(self, X_arm: np.ndarray) -> np.ndarray:
        """Full joint vectors (m, n_dof) of arm configurations (m, 7)."""
        Q = np.tile(self.q_fixed, (len(X_arm), 1))
        Q[:, self.arm] = X_arm
        return Q


def motion_queries(scene, arm: ArmOnly, x_start: np.ndarray, count: int, rng: np.random.Generator,
                   max_draws: int = 200_000) -> np.ndarray:
    """``count`` arm goals (count, 7), drawn uniformly within the joint limits and kept when
    collision-free, with the tcp within GOAL_NEAR_TARGET of the target centre (into the clutter),
    and not reachable by the straight joint-space line from ``x_start`` (so a planner is needed)."""
    robot = scene.robot
    centre = scene.target.T_world_obj[:3, :3] @ scene.target.center_of_mass + scene.target.T_world_obj[:3, 3]
    lower, upper = robot.lower[arm.arm], robot.upper[arm.arm]
    goals = []
    for _ in range(max_draws):
        x = rng.uniform(lower, upper)
        q = arm.q(x)
        if np.linalg.norm(robot.tool_pose(q, frame="tcp")[:3, 3] - centre) > GOAL_NEAR_TARGET:
            continue
        if not scene.collision.in_collision(q) and not densely_free(scene.collision, arm.q, np.array([x_start, x]),
                                                                     resolution=0.02):
            goals.append(x)
            if len(goals) == count:
                return np.array(goals)
    raise RuntimeError(f"{scene.name}: found only {len(goals)} of {count} goals in {max_draws} draws")


def _rpy_from_matrix(R: np.ndarray) -> list[float]:
    """URDF roll-pitch-yaw (fixed x, y, z axes) of a rotation matrix (3, 3)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_euler("xyz").tolist()


def write_mplib_robot(robot, acm, out_dir: Path) -> tuple[Path, Path]:
    """A URDF for MPlib whose collision geometry is graspplan's (every shape as its convex hull, at
    its pose in the link), without visuals, and an SRDF that disables exactly the link pairs
    graspplan's allowed-collision matrix allows. Returns (urdf, srdf) paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    tree = ET.parse(robot.urdf_path)
    shapes: dict[str, list] = {}
    for shape in robot.collision_shapes:
        shapes.setdefault(shape.link, []).append(shape)
    for link in tree.getroot().iter("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
        own = shapes.get(link.get("name"), [])
        collisions = link.findall("collision")
        if len(collisions) != len(own):
            raise RuntimeError(f"link {link.get('name')}: {len(collisions)} collision elements in the URDF, "
                               f"{len(own)} shapes in graspplan's model")
        for k, (element, shape) in enumerate(zip(collisions, own)):
            mesh_path = out_dir / f"{shape.link}_{k}.stl"
            hull = shape.mesh.convex_hull
            hull.export(mesh_path)
            # MPlib's convex loading reads '<file>.convex.stl' beside the file.
            hull.export(mesh_path.with_name(mesh_path.name + ".convex.stl"))
            for child in list(element):
                element.remove(child)
            T = np.asarray(shape.T_link_shape, dtype=float)
            ET.SubElement(element, "origin", xyz=" ".join(f"{v:.9g}" for v in T[:3, 3]),
                          rpy=" ".join(f"{v:.9g}" for v in _rpy_from_matrix(T[:3, :3])))
            geometry = ET.SubElement(element, "geometry")
            ET.SubElement(geometry, "mesh", filename=mesh_path.name)  # MPlib resolves it beside the URDF
    urdf = out_dir / f"{robot.name}.urdf"
    tree.write(urdf)
    srdf_root = ET.Element("robot", name=tree.getroot().get("name", robot.name))
    for pair, reason in sorted(acm.reasons.items(), key=lambda item: sorted(item[0])):
        a, b = sorted(pair)
        ET.SubElement(srdf_root, "disable_collisions", link1=a, link2=b, reason=reason)
    srdf = out_dir / f"{robot.name}.srdf"
    ET.ElementTree(srdf_root).write(srdf)
    return urdf, srdf


def mplib_objects(scene) -> list[dict]:
    """The scene's obstacles and target as the driver's object specs."""
    objects = []
    for obj in (*scene.obstacles, scene.target):
        spec = {"name": obj.name, "T_world_obj": np.asarray(obj.T_world_obj, dtype=float).tolist()}
        if obj.primitive is not None:
            spec.update(kind=obj.primitive.kind, params=list(obj.primitive.params))
        else:
            spec.update(kind="mesh", vertices=np.asarray(obj.mesh.vertices).tolist(),
                        faces=np.asarray(obj.mesh.faces).tolist())
        objects.append(spec)
    return objects


def mplib_request(scene, urdf: Path, srdf: Path, starts: np.ndarray, goals: np.ndarray, time_limit: float,
                  probes: np.ndarray) -> dict:
    """The driver request for full-joint start and goal vectors (k, n_dof), with configurations
    (p, n_dof) to probe for collision."""
    robot = scene.robot
    arm = np.asarray(robot.arm_indices)
    return {
        "urdf": str(urdf), "srdf": str(srdf), "move_group": MOVE_GROUP, "joint_names": list(robot.joint_names),
        "T_world_base": np.asarray(robot.T_world_base, dtype=float).tolist(), "objects": mplib_objects(scene),
        "queries": [{"start": s.tolist(), "goal": g.tolist()} for s, g in zip(starts, goals)],
        "probes": np.asarray(probes, dtype=float).tolist(),
        "time_limit": time_limit, "rrt_range": 0.0,
        "velocity_limits": robot.velocity_limits[arm].tolist(),
        "acceleration_limits": robot.acceleration_limits[arm].tolist(),
    }


def ensure_mplib_venv(venv: Path = MPLIB_VENV) -> Path:
    """The python of MPlib's own virtual environment, created (``pip install mplib``) if missing."""
    python = venv / "bin" / "python"
    if python.exists() and subprocess.run([str(python), "-c", "import mplib"], capture_output=True).returncode == 0:
        return python
    log.info("creating MPlib's virtual environment at %s (pip install mplib)", venv)
    subprocess.run([sys.executable, "-m", "venv", "--clear", str(venv)], check=True)
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", "mplib"], check=True)
    return python


def run_mplib(python: Path, request: dict) -> dict:
    """Run the driver on one request; its response (the last stdout line)."""
    proc = subprocess.run([str(python), str(MPLIB_DRIVER)], input=json.dumps(request), capture_output=True,
                          text=True)
    if proc.returncode != 0 or not proc.stdout.strip():
        raise RuntimeError(f"MPlib driver failed (exit {proc.returncode}):\n{proc.stderr[-4000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def run_motion_only(settings: Settings, python: Path, run_log: RunLog) -> tuple[dict, list[dict]]:
    """graspplan's RRTConnect and MPlib's on the same arm queries: summary and raw records."""
    import graspplan
    from graspplan.experiment.config import load_config
    from graspplan.planning.motion import plan_motion
    from graspplan.planning.space import ConfigSpace

    resolution = load_config(BASE_CONFIG).baseline_params().resolution  # the baseline's RRTConnect setting
    records, agreement = [], []
    for index, scene_name in enumerate(settings.motion_scenes):
        scene = graspplan.load_scene(SCENES_DIR / f"{scene_name}.yaml", robot=MPLIB_ROBOT)
        robot, world = scene.robot, scene.collision
        arm = ArmOnly(robot, scene.q_start)
        names = [robot.joint_names[i] for i in arm.arm]
        # Motions checked in batches, as the pipeline's planners do (scene_problem's is_valid_batch).
        cspace = ConfigSpace(names, robot.lower[arm.arm], robot.upper[arm.arm],
                             lambda x: not world.in_collision(arm.q(x)), resolution=resolution,
                             is_valid_batch=lambda X: ~world.in_collision_batch(arm.q_batch(X)))
        x_start = scene.q_start[arm.arm]
        goals = motion_queries(scene, arm, x_start, settings.motion_queries, np.random.default_rng(1000 + index))
        urdf, srdf = write_mplib_robot(robot, world.acm, RESULTS / "mplib-robot" / robot.name)
        # Random arm configurations both collision models judge, to show they model the same world.
        probe_rng = np.random.default_rng(2000 + index)
        probes = np.array([arm.q(probe_rng.uniform(robot.lower[arm.arm], robot.upper[arm.arm]))
                           for _ in range(settings.probes)])
        request = mplib_request(scene, urdf, srdf, np.tile(scene.q_start, (len(goals), 1)),
                                np.array([arm.q(g) for g in goals]), settings.motion_time_limit, probes)
        response = run_mplib(python, request)
        ours = world.in_collision_batch(probes)
        theirs = np.array(response["probe_colliding"], dtype=bool)
        agreement.append({"scene": scene_name, "probes": len(probes), "agree": int(np.sum(ours == theirs)),
                          "graspplan_colliding": int(ours.sum()), "mplib_colliding": int(theirs.sum()),
                          "only_mplib_colliding": int(np.sum(theirs & ~ours)),
                          "only_graspplan_colliding": int(np.sum(ours & ~theirs))})
        if response["move_group_joints"] != names:
            raise RuntimeError(f"MPlib plans {response['move_group_joints']}, graspplan {names}")
        for seed, (goal, mp) in enumerate(zip(goals, response["results"])):
            plan = plan_motion(cspace, x_start, goal, time_limit=settings.motion_time_limit, seed=seed)
            gp_free = plan.solved and densely_free(world, arm.q, plan.waypoints)
            mp_path = np.asarray(mp["path"], dtype=float).reshape(-1, len(names))
            mp_reaches = mp["status"] == "solved" and len(mp_path) > 0 and bool(
                np.allclose(mp_path[0], x_start, atol=1e-6) and np.allclose(mp_path[-1], goal, atol=1e-6))
            mp_free = mp_reaches and densely_free(world, arm.q, mp_path)
            records.append({
                "scene": scene_name, "seed": seed, "goal": goal.tolist(),
                "graspplan_status": plan.status.value, "graspplan_s": plan.stats.planning_time_s,
                "graspplan_ok": bool(gp_free), "graspplan_length": path_length(plan.waypoints) if gp_free else None,
                "mplib_status": mp["status"], "mplib_s": mp["plan_s"], "mplib_ok": bool(mp_free),
                "mplib_solved_but_colliding": bool(mp_reaches and not mp_free),
                "mplib_length": path_length(mp_path) if mp_free else None,
                "mplib_start_colliding": mp["start_colliding"], "mplib_goal_colliding": mp["goal_colliding"],
                "mplib_topp_ms": mp["topp_ms"],
            })
            run_log.write(records[-1])
            log.info("motion %s seed %d: graspplan %s %.3f s, MPlib %s %.3f s", scene_name, seed,
                     records[-1]["graspplan_ok"], plan.stats.planning_time_s, mp_free, mp["plan_s"])
    summary = motion_summary(records)
    probes = sum(a["probes"] for a in agreement)
    summary["collision_agreement"] = sum(a["agree"] for a in agreement) / probes if probes else None
    summary["collision_probes"] = agreement
    return summary, records


def motion_summary(records: list[dict]) -> dict:
    """Medians over all queries (a failure at the time it spent) and success rates; the speed
    ratio MPlib / graspplan of the median times (> 1: graspplan faster)."""
    gp = [r["graspplan_s"] for r in records]
    mp = [r["mplib_s"] for r in records]
    gp_median, mp_median = float(np.median(gp)), float(np.median(mp))
    lengths = [(r["graspplan_length"], r["mplib_length"]) for r in records
               if r["graspplan_length"] is not None and r["mplib_length"] is not None]
    topp = [r["mplib_topp_ms"] for r in records if r["mplib_topp_ms"] is not None]
    return {
        "graspplan_median_s": gp_median,
        "mplib_median_s": mp_median,
        "graspplan_success": float(np.mean([r["graspplan_ok"] for r in records])),
        "mplib_success": float(np.mean([r["mplib_ok"] for r in records])),
        "graspplan_p90_s": float(np.percentile(gp, 90)),
        "mplib_p90_s": float(np.percentile(mp, 90)),
        "speed_ratio_mplib_over_graspplan": mp_median / gp_median if gp_median > 0 else None,
        "mplib_colliding_paths": int(sum(r["mplib_solved_but_colliding"] for r in records)),
        "start_goal_disagreements": int(sum(r["mplib_start_colliding"] or r["mplib_goal_colliding"] for r in records)),
        "median_length_ratio_graspplan_over_mplib": (float(np.median([a / b for a, b in lengths if b > 0]))
                                                    if lengths else None),
        "mplib_topp_median_ms": float(np.median(topp)) if topp else None,
        "queries": len(records),
    }


# ----- main --------------------------------------------------------------------------------------


def shipped_scenes() -> tuple[str, ...]:
    return tuple(sorted(p.stem for p in SCENES_DIR.glob("*.yaml")))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="tabletop_clutter, three-finger hand, 3 seeds, short limits (under a minute "
                             "once MPlib's venv exists)")
    parser.add_argument("--seeds", type=int, help="seeds per scene and hand (default 20; quick 3)")
    parser.add_argument("--time-limit", type=float, help="s per grasp-planning query (default 5; quick 2)")
    parser.add_argument("--out", type=Path, default=RESULTS / "bench_planners.json")
    parser.add_argument("-v", "--verbose", action="store_true")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING, stream=sys.stderr,
                        format="%(asctime)s %(name)s %(message)s")
    settings = settings_for(args.quick, shipped_scenes())
    if args.seeds is not None:
        settings = dataclasses.replace(settings, seeds=args.seeds)
    if args.time_limit is not None:
        settings = dataclasses.replace(settings, time_limit=args.time_limit)

    t0 = time.perf_counter()
    python = ensure_mplib_venv()
    run_log = RunLog(args.out.with_suffix(".runs.jsonl"))
    grasp, grasp_records = run_grasp_planners(settings, run_log)
    motion, motion_records = run_motion_only(settings, python, run_log)

    def percentile_of(key: str, q: float = 50) -> float | None:
        values = [r[key] for r in grasp_records if r.get(key) is not None]
        return float(np.percentile(values, q)) if values else None

    figures = {
        "grasp_rrt": grasp["grasp_rrt"],
        "ranked_rrtconnect": grasp["ranked_rrtconnect"],
        "motion_only": motion,
        # per solved plan, wall ms: toppra on the transit; and the pipeline's whole timing step
        "toppra_ms": percentile_of("toppra_ms"),
        "toppra_p90_ms": percentile_of("toppra_ms", 90),
        "toppra_cpu_ms": percentile_of("toppra_cpu_ms"),
        "timing_step_ms": percentile_of("timing_step_ms"),
        "timing_step_cpu_ms": percentile_of("timing_step_cpu_ms"),
        "settings": {**settings.__dict__, "quick": args.quick, "config": str(BASE_CONFIG.relative_to(REPO)),
                     "preshapes": PRESHAPES, "check_resolution_rad": CHECK_RESOLUTION},
        "wall_s": time.perf_counter() - t0,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"figures": figures, "grasp_runs": grasp_records,
                                    "motion_runs": motion_records}, indent=1) + "\n")
    print(json.dumps(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
