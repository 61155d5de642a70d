"""``graspplan grasps SCENE_OR_CONFIG.yaml --out DIR``: build (or load) a grasp set and rank it."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

_TABLE_ROWS = 10


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "grasps",
        help="build or load the target's grasp set and rank it in the scene",
        description="Synthesise the grasp set of the scene's target (cached on disk under a content hash), "
        "rank it by quality, environment clearance and reachability, write DIR/grasps.json and "
        "DIR/grasps.csv and print the best grasps. FILE is a scene (envs/scenes/*.yaml, default "
        "parameters) or a grasps config (configs/grasps/*.yaml). The two files land in DIR together; DIR may "
        "hold nothing but an earlier grasps run's files. Exit status: 0 done, 2 bad input, 130 / 143 "
        "interrupted.",
    )
    parser.add_argument("file", metavar="SCENE_OR_CONFIG.yaml", help="scene file or grasps config")
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    parser.add_argument("--robot", help="registered robot overriding the scene's (e.g. panda_gripper)")
    parser.add_argument("--workers", type=int, help="processes for building the set (at most 2)")
    parser.add_argument(
        "--cache-dir", metavar="DIR", help="grasp-set cache (default $GRASPPLAN_CACHE or ~/.cache/graspplan)"
    )
    parser.add_argument(
        "--progress", action=argparse.BooleanOptionalAction, default=None,
        help="show a progress bar while building (default: when stderr is a terminal)",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from graspplan.atomic import check_cache_dir, output_dir
    from graspplan.experiment.quiet import fd_silenced
    from graspplan.grasps.cache import resolve_cache_dir
    from graspplan.grasps.params import GraspsConfig
    from graspplan.grasps.pipeline import OUTPUTS, load_job, run_grasps_job, write_outputs
    from graspplan.robot.registry import check_robot_name
    from graspplan.schema import check_value

    workers = None if args.workers is None else check_value(GraspsConfig, "workers", args.workers, "--workers")
    check_robot_name(args.robot, source=None, field="--robot")
    cache_dir = check_cache_dir(resolve_cache_dir(args.cache_dir))
    with output_dir(args.out, own=OUTPUTS, command="graspplan grasps", inputs=[args.file]) as tmp:
        job = load_job(args.file, robot=args.robot, workers=workers)
        show_progress = sys.stderr.isatty() if args.progress is None else args.progress
        with fd_silenced(1):
            if show_progress:
                outcome = _run_with_progress_bar(job, cache_dir, run_grasps_job)
            else:
                outcome = run_grasps_job(job, cache_dir=cache_dir)
            written = write_outputs(outcome, tmp)
    json_path, csv_path = (Path(args.out) / path.name for path in written)

    from rich.console import Console
    from rich.table import Table

    grasp_set, ranking = outcome.cached.grasp_set, outcome.ranking
    console = Console(highlight=False, soft_wrap=True)  # paths must not wrap
    origin = "loaded from cache" if outcome.cached.hit else "built"
    console.print(
        f"{outcome.scene.target.name} / {grasp_set.hand_name}: {len(grasp_set)} grasps from "
        f"{grasp_set.n_hypotheses} hypotheses ({origin}), {len(ranking.valid)} collision-free and reachable"
    )
    if ranking.reason:
        console.print(f"no ranking: {ranking.reason}")
    else:
        table = Table("rank", "grasp", "status", "combined", "quality", "clearance", "reach", "pre-shape")
        for r in ranking.grasps[:_TABLE_ROWS]:
            table.add_row(
                str(r.rank), str(r.index), r.status, f"{r.combined:.3f}", f"{r.quality:.3f}",
                f"{r.clearance:.3f}", f"{r.reachability:.3f}", grasp_set.preshape_names[grasp_set.preshape[r.index]],
            )
        console.print(table)
    console.print(f"wrote {json_path} and {csv_path}")
    return 0


def _run_with_progress_bar(job, cache_dir, run_grasps_job):
    """Run the job with a progress bar on stderr, started on the first report: worker processes are
    forked before it, so they inherit no live display (and no refresh thread, auto-refresh is off)."""
    from rich.console import Console
    from rich.progress import Progress

    bar = Progress(console=Console(stderr=True), auto_refresh=False, transient=True)
    task = None

    def progress(done: int, total: int) -> None:
        nonlocal task
        if task is None:
            bar.start()
            task = bar.add_task("grasp hypotheses", total=total)
        bar.update(task, completed=done, refresh=True)

    try:
        return run_grasps_job(job, cache_dir=cache_dir, progress=progress)
    finally:
        if task is not None:
            bar.stop()
