"""``graspplan run CONFIG.yaml --out DIR``: plan once, write plan.json, trajectory.csv, replay.html."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "run",
        help="plan a grasp once and write the plan, its timed trajectory and a replay",
        description="Load the experiment config (configs/*.yaml), plan a collision-free, time-parameterised "
        "motion to a force-closure grasp of the scene's target and the lift, and write DIR/plan.json (the "
        "PlanResult, with the physics verdict when validated), DIR/trajectory.csv and DIR/replay.html (open it "
        "in a browser; no server needed). Earlier run files in DIR are removed first. Exit status: 0 planned, "
        "1 no plan found (the reason on stderr), 2 bad input.",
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
    from pathlib import Path

    from graspplan.experiment.quiet import fd_silenced, quiet_cli

    quiet_cli()
    from rich.console import Console

    from graspplan.errors import PlanningError
    from graspplan.experiment.config import load_config
    from graspplan.experiment.outputs import (
        PLAN_FILE, REPLAY_FILE, TRAJECTORY_FILE, PlanFile, remove_outputs, validate_plan, write_plan, write_replay)
    from graspplan.experiment.pipeline import prepare, run_planner

    config = load_config(args.config)
    planner = args.planner or config.planner.name
    replay = config.outputs.replay if args.replay is None else args.replay
    validate = config.outputs.validate_physics if args.validate is None else args.validate
    out = Path(args.out)
    remove_outputs(out)
    with fd_silenced(1):
        prepared = prepare(config, planner=planner, cache_dir=args.cache_dir)
        result = run_planner(prepared, planner, seed=args.seed, time_limit=args.time_limit)
        if not result.solved:
            raise PlanningError(f"no plan found ({result.status.value}): {result.message}")
        scene = prepared.scene
        try:  # plan.json last: it exists only when everything else was written
            result.trajectory.to_csv(out / TRAJECTORY_FILE)
            physics = validate_plan(scene, result, engine=config.physics.engine, trials=config.physics.trials,
                                    timing=config.timing) if validate else None
            if replay:
                write_replay(scene, result, out / REPLAY_FILE, physics)
            write_plan(PlanFile(result, scene.path.resolve(), scene.robot.name, config.source.resolve(), physics),
                       out / PLAN_FILE)
        except BaseException:
            remove_outputs(out)
            raise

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
