"""``graspplan run CONFIG.yaml --out DIR``: plan once, write plan.json, trajectory.csv, replay.html."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

log = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "run",
        help="plan a grasp once and write the plan, its timed trajectory and a replay",
        description="Load the experiment config (configs/*.yaml), plan a collision-free, time-parameterised "
        "motion to a force-closure grasp of the scene's target and the lift, and write DIR/plan.json (the "
        "PlanResult, with the physics verdict when validated), DIR/trajectory.csv and DIR/replay.html (open it "
        "in a browser; no server needed). The files land in DIR together when the run succeeds; DIR may hold "
        "nothing but an earlier run's files, which this run replaces (or removes, when it fails). Exit status: 0 "
        "planned, 1 no plan found (the reason on stderr), 2 bad input, 130 / 143 interrupted (SIGINT / SIGTERM).",
    )
    parser.add_argument("config", metavar="CONFIG.yaml", help="experiment config")
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    parser.add_argument("--planner", help="planner overriding the config's (grasp_rrt or ranked_rrtconnect)")
    parser.add_argument("--seed", type=int, help="seed overriding the config's (integer >= 0)")
    parser.add_argument("--time-limit", type=float, metavar="S", help="planning time budget [s] overriding the config's")
    parser.add_argument("--replay", action=argparse.BooleanOptionalAction, default=None,
                        help="write replay.html (default: the config's outputs.replay)")
    parser.add_argument("--validate", action=argparse.BooleanOptionalAction, default=None,
                        help="check the grasp in pybullet physics (default: the config's outputs.validate)")
    parser.add_argument("--cache-dir", metavar="DIR", help="grasp-set cache (default $GRASPPLAN_CACHE or ~/.cache/graspplan)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from graspplan.atomic import check_cache_dir, output_dir
    from graspplan.errors import InputError, PlanningError
    from graspplan.experiment.config import PLANNERS, ExperimentConfig, load_config
    from graspplan.experiment.outputs import (
        PLAN_FILE, REPLAY_FILE, RUN_OUTPUTS, TRAJECTORY_FILE, PlanFile, validate_plan, write_plan, write_replay)
    from graspplan.experiment.quiet import fd_silenced
    from graspplan.grasps.cache import resolve_cache_dir
    from graspplan.schema import check_value

    if args.planner is not None and args.planner not in PLANNERS:
        raise InputError(f"unknown planner {args.planner!r}; available planners: {', '.join(PLANNERS)}",
                         field="--planner")
    seed = None if args.seed is None else check_value(ExperimentConfig, "seed", args.seed, "--seed")
    time_limit = None if args.time_limit is None else check_value(ExperimentConfig, "time_limit", args.time_limit,
                                                                  "--time-limit")
    cache_dir = check_cache_dir(resolve_cache_dir(args.cache_dir))
    with output_dir(args.out, own=RUN_OUTPUTS, command="graspplan run", inputs=[args.config]) as tmp:
        config = load_config(args.config)
        planner = args.planner or config.planner.name
        replay = config.outputs.replay if args.replay is None else args.replay
        validate = config.outputs.validate_physics if args.validate is None else args.validate
        from graspplan.experiment.pipeline import prepare, run_planner

        with fd_silenced(1):
            prepared = prepare(config, planner=planner, cache_dir=cache_dir)
            result = run_planner(prepared, planner, seed=seed, time_limit=time_limit)
            if not result.solved:
                raise PlanningError(f"no plan found ({result.status.value}): {result.message}")
            scene = prepared.scene
            result.trajectory.to_csv(tmp / TRAJECTORY_FILE)
            if validate:
                log.info("validating the grasp in physics")
            physics = validate_plan(scene, result, engine=config.physics.engine, trials=config.physics.trials,
                                    timing=config.timing, squeeze=config.physics.squeeze) if validate else None
            if replay:
                log.info("writing the replay")
                write_replay(scene, result, tmp / REPLAY_FILE, physics)
            write_plan(PlanFile.of(result, scene, config.source, physics), tmp / PLAN_FILE)
    out = Path(args.out)

    from rich.console import Console

    console = Console(highlight=False, soft_wrap=True)
    grasp, stats = result.grasp, result.stats
    console.print(f"{result.planner} on {scene.name} / {scene.robot.name}, seed {result.seed}: {result.status.value}")
    console.print(f"  planning time {stats.planning_time_s:.3f} s, tree {stats.tree_size} states, "
                  f"{stats.grasp_hypotheses} grasp hypotheses, {stats.grasps_evaluated} closed")
    if grasp is not None:
        parts = ", ".join(f"{k} {v:.3f}" for k, v in grasp.scores.items())
        console.print(f"  grasp: {grasp.n_contacts} contacts, force closure {'yes' if grasp.force_closure else 'no'}, "
                      f"epsilon {grasp.epsilon:.4f}, score {grasp.score:.3f} ({parts})")
    segments = ", ".join(f"{s.label} {result.trajectory.t[s.end] - result.trajectory.t[s.start]:.2f} s"
                         for s in result.trajectory.segments)
    console.print(f"  trajectory {result.trajectory.duration:.2f} s ({segments})")
    if physics is not None:
        from graspplan.commands.validate import verdict_lines

        for line in verdict_lines(physics):
            console.print(f"  {line}")
    written = [PLAN_FILE, TRAJECTORY_FILE] + ([REPLAY_FILE] if replay else [])
    console.print(f"wrote {', '.join(str(out / name) for name in written)}")
    return 0
