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
        "physics hold and why runs failed. Exit status: 0 done (whatever the success rate), 2 bad input.",
    )
    parser.add_argument("config", metavar="CONFIG.yaml", help="experiment config with a bench section")
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    parser.add_argument("--workers", type=int, help="worker processes overriding the config's (1: no pool)")
    parser.add_argument("--seeds", type=int, metavar="N", help="run seeds 0..N-1 instead of the config's")
    parser.add_argument("--cache-dir", metavar="DIR", help="grasp-set cache (default $GRASPPLAN_CACHE or ~/.cache/graspplan)")
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="show a progress bar (default: when stderr is a terminal)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from graspplan.experiment.quiet import fd_silenced, quiet_cli

    quiet_cli()
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from graspplan.errors import InputError
    from graspplan.experiment.bench import run_bench, write_bench_outputs
    from graspplan.experiment.config import load_config

    for name in ("workers", "seeds"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise InputError(f"must be >= 1 (got {value})", field=f"--{name}")
    config = load_config(args.config)
    if args.seeds is not None:
        config = config.model_copy(update={"bench": config.bench.model_copy(update={"seeds": args.seeds})})
    show = sys.stderr.isatty() if args.progress is None else args.progress
    with fd_silenced(1):
        if show:
            columns = (TextColumn("bench"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
            with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
                task = bar.add_task("bench", total=None)

                def progress(done: int, total: int) -> None:
                    bar.update(task, completed=done, total=total)

                outcome = run_bench(config, workers=args.workers, progress=progress, cache_dir=args.cache_dir,
                                    scenes_dir=Path(args.out) / "scenes", oracle_progress=progress)
        else:
            outcome = run_bench(config, workers=args.workers, cache_dir=args.cache_dir,
                                scenes_dir=Path(args.out) / "scenes")
        paths = write_bench_outputs(outcome, args.out, setup=f"graspplan bench {args.config}")

    from graspplan.experiment.bench import feasibility_summary, summarize_families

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
