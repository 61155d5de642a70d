"""Benchmark the physics verdict: its cost per part, the cost of perturbed trials, the hold rates
it gives the shipped sweep's plans, and how often two engines agree.

Plans come from ``configs/bench_scenes.yaml``'s scenes and hands (Grasp-RRT, seeds 0..n-1). For each
solved plan the verdict runs with ``--trials`` runs (the nominal one and the rest perturbed), giving
per scene/hand the nominal hold rate (share of plans held) and the robust one (mean share of the
perturbed runs held). On the first solved plan it measures the wall-clock seconds of the verdict's
parts (the run up to the lift, each hold test; medians over ``--repeats``) and of a 10-run verdict
(``trials10_s``). ``engine_agreement`` is the share of plans on which pybullet and MuJoCo give the
same verdict (null when the MuJoCo world is not available). Figures are wall-clock seconds on the
machine it runs on; the last stdout line is one JSON object.

    python experiments/bench_physics.py --quick
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).resolve().parent / "results"


def plans(config, entries, seeds: int):
    """(scene/hand key, scene, result) of every solved Grasp-RRT plan of the entries."""
    from graspplan.experiment.config import scene_path
    from graspplan.experiment.pipeline import prepare, run_planner

    for entry in entries:
        planner = config.planner.model_copy(update={"preshape": entry.preshape})
        prepared = prepare(config.model_copy(update={"planner": planner}), robot=entry.robot,
                           scene_file=str(scene_path(entry.scene, config.source)), planner="grasp_rrt")
        for seed in range(seeds):
            result = run_planner(prepared, "grasp_rrt", seed=seed)
            if result.solved:
                yield f"{prepared.scene.name}/{prepared.scene.robot.name}", prepared.scene, result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one scene/hand, one seed, three runs (under a minute on two idle cores)")
    parser.add_argument("--config", default=str(REPO / "configs" / "bench_scenes.yaml"))
    parser.add_argument("--seeds", type=int, help="seeds per scene/hand (default 1 quick, 5)")
    parser.add_argument("--trials", type=int, help="runs per plan for the robust rate (default 3 quick, 10)")
    parser.add_argument("--repeats", type=int, help="timed repeats of the profiled verdict (default 1 quick, 3)")
    args = parser.parse_args(argv)
    seeds = args.seeds or (1 if args.quick else 5)
    trials = args.trials or (3 if args.quick else 10)
    repeats = args.repeats or (1 if args.quick else 3)

    from graspplan.errors import InputError
    from graspplan.experiment.config import load_config
    from graspplan.experiment.outputs import validate_plan
    from graspplan.experiment.quiet import quiet_cli
    from graspplan.sim import world_class
    from graspplan.sim.validate import ValidationParams, profile_grasp

    quiet_cli()
    config = load_config(args.config)
    entries = config.bench.scenes[:1] if args.quick else config.bench.scenes
    try:
        world_class("mujoco")
        engines = ("pybullet", "mujoco")
    except InputError:
        engines = ("pybullet",)

    rates: dict[str, dict[str, list]] = {}
    agree: list[bool] = []
    parts: dict[str, list[float]] = {}
    trials10_s = None
    t_start = time.perf_counter()
    for key, scene, result in plans(config, entries, seeds):
        timing = config.timing
        if not parts:  # profile the first plan
            params = ValidationParams(velocity_scale=timing.velocity_scale, acceleration_scale=timing.acceleration_scale)
            for _ in range(repeats):
                t0 = time.perf_counter()
                _, wall = profile_grasp(scene, result.trajectory, params=params)
                wall["verdict"] = time.perf_counter() - t0
                for name, seconds in wall.items():
                    parts.setdefault(name, []).append(seconds)
            t0 = time.perf_counter()
            validate_plan(scene, result, trials=10, timing=timing)
            trials10_s = time.perf_counter() - t0
        verdict = validate_plan(scene, result, trials=trials, timing=timing)
        group = rates.setdefault(key, {"nominal": [], "robust": []})
        group["nominal"].append(verdict.success)
        if verdict.robust_hold_rate is not None:
            group["robust"].append(verdict.robust_hold_rate)
        if len(engines) > 1:
            agree.append(validate_plan(scene, result, engine=engines[1], timing=timing).success == verdict.success)

    hold_rates = {key: {"nominal": sum(g["nominal"]) / len(g["nominal"]),
                        "robust": statistics.mean(g["robust"]) if g["robust"] else None,
                        "plans": len(g["nominal"])} for key, g in rates.items()}
    figures = {
        "verdict_s": {name: statistics.median(values) for name, values in parts.items()},
        "trials10_s": trials10_s,
        "engine_agreement": sum(agree) / len(agree) if agree else None,
        "hold_rates": hold_rates,
        "engines": list(engines),
        "seeds": seeds,
        "trials": trials,
        "wall_s": time.perf_counter() - t_start,
        "quick": args.quick,
    }
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "bench_physics.json").write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")
    print(json.dumps(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
