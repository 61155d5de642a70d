"""``graspplan bench CONFIG.yaml --out DIR``: sweep planners x scenes x seeds, tabulate and plot."""

from __future__ import annotations

import argparse
import sys


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "bench",
        help="sweep planners x scenes x seeds and write tables, plots and OMPL benchmark logs",
        description="Run every planner of the config's bench section on every scene for every seed, on a local "
        "process pool (or as Ray tasks with bench: {engine: ray}; $RAY_ADDRESS joins a cluster), and write "
        "DIR/results.csv (one row per run), DIR/summary.json (success rate, median and 90th-percentile planning "
        "time, trajectory duration, grasp quality, the physics verdict's nominal and robust hold rates, each hold "
        "test's rate, the engines' agreement), PNG plots (success_rate, planning_time, grasp_quality) and "
        "DIR/ompl/<scene>_<robot>.log in OMPL's benchmark "
        "format (`ompl_benchmark_statistics DIR/ompl/*.log -d bench.db` makes a Planner Arena database). "
        "Entries `{generate: FAMILY, split: S, count: N, robot: R}` first generate scenes into DIR/scenes/ and keep "
        "the first N the feasibility oracle finds feasible (answers cached under $GRASPPLAN_CACHE/oracle). The "
        "report groups runs by family (a scene file's family is its name) and robot: success, planning time, "
        "physics hold and why runs failed. "
        "The files land in DIR together when the sweep is done. DIR must be new or empty; with --force it may hold "
        "an earlier bench's files (and nothing else), which are replaced. Exit status: 0 done (whatever the success "
        "rate), 1 a worker process died (the line names the seed or run it was on; the other workers are stopped), "
        "2 bad input, 130 / 143 interrupted (SIGINT / SIGTERM; the workers are stopped).",
    )
    parser.add_argument("config", metavar="CONFIG.yaml", help="experiment config with a bench section")
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    parser.add_argument("--workers", type=int, help="worker processes overriding the config's (1: no pool)")
    parser.add_argument("--seeds", type=int, metavar="N", help="run seeds 0..N-1 instead of the config's")
    parser.add_argument("--cache-dir", metavar="DIR", help="grasp-set cache (default $GRASPPLAN_CACHE or ~/.cache/graspplan)")
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="show a progress bar (default: when stderr is a terminal)")
    parser.add_argument("--force", action="store_true", help="replace an earlier bench's files in DIR")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from graspplan.atomic import check_cache_dir, output_dir
    from graspplan.experiment.bench import (OUTPUTS, feasibility_summary, run_bench, summarize_families,
                                            write_bench_outputs)
    from graspplan.experiment.config import BenchConfig, load_config
    from graspplan.experiment.quiet import fd_silenced
    from graspplan.grasps.cache import resolve_cache_dir
    from graspplan.schema import check_value

    workers = None if args.workers is None else check_value(BenchConfig, "workers", args.workers, "--workers")
    seeds = None if args.seeds is None else check_value(BenchConfig, "seeds", args.seeds, "--seeds")
    cache_dir = check_cache_dir(resolve_cache_dir(args.cache_dir))
    with output_dir(args.out, own=OUTPUTS, command="graspplan bench", inputs=[args.config],
                    replace=args.force) as tmp:
        config = load_config(args.config)
        if seeds is not None:
            config = config.model_copy(update={"bench": config.bench.model_copy(update={"seeds": seeds})})
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        show = sys.stderr.isatty() if args.progress is None else args.progress
        with fd_silenced(1):
            if show:
                columns = (TextColumn("bench"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
                with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
                    task = bar.add_task("bench", total=None)

                    def progress(done: int, total: int) -> None:
                        bar.update(task, completed=done, total=total)

                    outcome = run_bench(config, workers=workers, progress=progress, cache_dir=cache_dir,
                                        scenes_dir=Path(tmp) / "scenes", oracle_progress=progress)
            else:
                outcome = run_bench(config, workers=workers, cache_dir=cache_dir, scenes_dir=Path(tmp) / "scenes")
            paths = write_bench_outputs(outcome, tmp, setup=f"graspplan bench {args.config}")

    console = Console(highlight=False, soft_wrap=True)
    generated = feasibility_summary(outcome.generated)
    if generated is not None:
        for g in outcome.generated:
            console.print(f"generated {g.family} ({g.split}) for {g.robot}: {len(g.feasible)} feasible of {g.tried} "
                          "scenes checked by the oracle")
    for planner, by_group in summarize_families(outcome.runs).items():
        for key, s in by_group.items():
            held = "" if s["hold_rate"] is None else f", {s['hold_rate']:.0%} of them held in physics"
            if s["robust_hold_rate"] is not None:
                held += f" (robust {s['robust_hold_rate']:.0%})"
            if s["engine_agreement"] is not None:
                held += f", engines agree {s['engine_agreement']:.0%}"
            failures = ", ".join(f"{n} {name}" for name, n in s["failures"].items())
            console.print(f"{planner} on {key}: {s['success_rate']:.0%} of {s['runs']} solved{held}, planning "
                          f"time median {s['median_s']:.3f} s" + (f"; failed: {failures}" if failures else ""))
    console.print(f"{len(outcome.runs)} runs in {outcome.wall_s:.1f} s" +
                  (f" (after {outcome.expand_s:.1f} s generating and checking scenes)" if generated else "") +
                  f"; wrote {len(paths)} files to {args.out}")
    return 0
