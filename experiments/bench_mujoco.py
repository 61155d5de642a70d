"""Benchmark the MuJoCo world against the pybullet world on a verdict-like replay of real plans.

For the shipped tabletop plans (the three-finger hand and the parallel gripper, seed 0), each
engine's world is built from the same scene and the plan is replayed the way the physics verdict
replays it (:func:`graspplan.sim.validate.replay_schedule` with the verdict's default settings:
settle, the timed trajectory at 240 Hz with velocity feed-forward, the grip dwell, the lift; each
step commanded by the verdict's own :class:`~graspplan.sim.drive.ScheduleDriver`, the hand's
targets and effort bounds included), then held for 2 s, through the
:class:`~graspplan.sim.world.PhysicsWorld` interface only. Reported per
plan and engine: the medians over repeats of the world's construction time and of the replay's
wall time, steps per second, and the ratio pybullet / MuJoCo of the replay time measured in the
same run; beside them, how far apart the two engines leave the object (its final position, and its
position in the palm frame), and whether each lifted it with the palm (the object rose with the
palm from the grasp moment to the end, within 1 cm).

    python experiments/bench_mujoco.py --quick
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from graspplan.experiment.pipeline import config_of, prepare, run_planner
from graspplan.sim.engines import world_class
from graspplan.sim.drive import ScheduleDriver
from graspplan.sim.schedule import n_steps
from graspplan.sim.validate import ValidationParams, replay_schedule, squeeze_efforts

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).resolve().parent / "results"
PLANS = {"tabletop/panda_barrett": "configs/tabletop_barrett.yaml", "tabletop/panda_gripper": "configs/tabletop_gripper.yaml"}
ENGINES = ("pybullet", "mujoco")
HOLD_S = 2.0


def replay(engine: str, scene, trajectory, params: ValidationParams) -> dict:
    """Build the engine's world and replay the plan; wall times [s] and the object's end state."""
    robot = scene.robot
    dt = params.world.time_step_s
    schedule = replay_schedule(robot, trajectory, params)
    n_hold = n_steps(HOLD_S, dt)
    start = time.perf_counter()
    with world_class(engine)(robot, scene.target, scene.obstacles, params=params.world) as world:
        built = time.perf_counter()
        world.reset(trajectory.q[0])
        driver = ScheduleDriver(world, robot, schedule, squeeze_efforts(robot, params))
        for step in range(schedule.n_steps):
            driver.command(step)
            world.step()
            if step == schedule.grasp_step:
                z_grasp = world.object_pose()[2, 3], world.palm_pose()[2, 3]
        world.step(n_hold)  # the hold keeps the last commands (the arm at rest), as the verdict's lift hold does
        done = time.perf_counter()
        T_world_obj, T_world_palm = world.object_pose(), world.palm_pose()
    lifted, palm_lifted = T_world_obj[2, 3] - z_grasp[0], T_world_palm[2, 3] - z_grasp[1]
    return {
        "build_s": built - start,
        "replay_s": done - built,
        "steps": schedule.n_steps + n_hold,
        "p_world_obj": T_world_obj[:3, 3],
        "p_palm_obj": (np.linalg.inv(T_world_palm) @ T_world_obj)[:3, 3],
        "lifted_with_palm": bool(palm_lifted > 0.05 and abs(lifted - palm_lifted) < 0.01),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats (under a minute)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    repeats = 2 if args.quick else 5
    params = ValidationParams()
    figures = {key: {} for key in ("replay_s", "build_s", "steps_per_s", "pybullet_over_mujoco",
                                   "object_gap_m", "in_palm_gap_m", "lifted_with_palm", "steps")}
    for name, config_path in PLANS.items():
        config, scene = config_of(ROOT / config_path)
        prepared = prepare(config, scene)
        result = run_planner(prepared, seed=args.seed)
        if result.trajectory is None:
            raise SystemExit(f"{name}: no plan for seed {args.seed} ({result.status.value})")
        runs = {engine: [replay(engine, prepared.scene, result.trajectory, params) for _ in range(repeats)]
                for engine in ENGINES}
        median = {engine: {key: statistics.median(run[key] for run in runs[engine]) for key in ("build_s", "replay_s")}
                  for engine in ENGINES}
        last = {engine: runs[engine][-1] for engine in ENGINES}
        figures["replay_s"][name] = {e: round(median[e]["replay_s"], 3) for e in ENGINES}
        figures["build_s"][name] = {e: round(median[e]["build_s"], 3) for e in ENGINES}
        figures["steps"][name] = last["mujoco"]["steps"]
        figures["steps_per_s"][name] = {e: round(last[e]["steps"] / median[e]["replay_s"]) for e in ENGINES}
        figures["pybullet_over_mujoco"][name] = round(median["pybullet"]["replay_s"] / median["mujoco"]["replay_s"], 2)
        figures["object_gap_m"][name] = round(float(np.linalg.norm(
            last["pybullet"]["p_world_obj"] - last["mujoco"]["p_world_obj"])), 4)
        figures["in_palm_gap_m"][name] = round(float(np.linalg.norm(
            last["pybullet"]["p_palm_obj"] - last["mujoco"]["p_palm_obj"])), 4)
        figures["lifted_with_palm"][name] = {e: last[e]["lifted_with_palm"] for e in ENGINES}
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "bench_mujoco.json").write_text(json.dumps(figures, indent=2) + "\n")
    print(json.dumps(figures))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
