"""``graspplan db build | query | info``: the grasp database across objects (SQLite, built on Ray)."""

from __future__ import annotations

import argparse
import sys

_TABLE_ROWS = 10


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "db",
        help="build a grasp database over a pool of objects, or query it with a new mesh",
        description="A grasp database across objects, in one SQLite file: `db build` synthesises the grasp set of "
        "every object of a pool for every hand (tasks on Ray, or the local process pool) and stores them; a rerun "
        "resumes where a killed build stopped. `db query` finds the objects most similar in shape to a new mesh "
        "and carries their best grasps over to it, re-checked on the mesh. `db info` counts what a database holds.",
    )
    commands = parser.add_subparsers(dest="db_command", required=True, metavar="SUBCOMMAND")

    build = commands.add_parser(
        "build", help="build (or resume building) a grasp database",
        description="Compute the grasp set of every object of POOL for every hand and store it in FILE (created "
        "if missing). Objects already in FILE, and those recorded as failed, are skipped, so a rerun resumes. "
        "POOL is a pool of the generated benchmark (random_urdfs, named, primitives) or a folder of mesh files "
        "(.obj, .stl, .ply, .off, .glb, .gltf, .dae, taken at --scale). Exit status: 0 done (objects whose mesh "
        "cannot be used are recorded with the reason), 1 some tasks failed unexpectedly (rerun to retry them), "
        "2 bad input.")
    build.add_argument("--pool", required=True, help="pool name or folder of meshes")
    build.add_argument("--hands", required=True, metavar="H1,H2",
                       help="robots whose hands to build for, comma-separated (e.g. panda_barrett,panda_gripper)")
    build.add_argument("--db", required=True, metavar="FILE", help="the database file")
    build.add_argument("--split", choices=("development", "evaluation", "all"), default="all",
                       help="the pool split to take (default all; folders have none)")
    build.add_argument("--limit", type=int, metavar="N", help="only the first N objects of the pool")
    build.add_argument("--scale", type=float, default=1.0, help="scale of a folder's meshes (default 1)")
    build.add_argument("--engine", default="ray", help="ray (default) or pool (local processes)")
    build.add_argument("--address", help="Ray cluster to join (default $RAY_ADDRESS, else a new local cluster)")
    build.add_argument("--workers", type=int, default=2,
                       help="CPUs of a local Ray cluster, or pool processes (default 2)")
    build.add_argument("--hypotheses", type=int, metavar="N",
                       help="evaluate at most N grasp hypotheses per object and hand (a seeded subsample)")
    build.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                       help="show a progress bar (default: when stderr is a terminal)")
    build.set_defaults(func=run_build)

    query = commands.add_parser(
        "query", help="grasps for a new mesh, transferred from the most similar objects",
        description="Compute MESH's shape descriptor, find the K most similar objects with grasps for HAND in FILE, "
        "carry their best grasps over (principal-axes alignment, then approach-and-close on MESH), re-score them "
        "on MESH and print them ranked. Exit status: 0 grasps found, 1 none in force closure, 2 bad input.")
    query.add_argument("mesh", metavar="MESH", help="a mesh file (watertight, or with a faithful convex hull)")
    query.add_argument("--hand", required=True, help="the robot whose hand to grasp with (e.g. panda_barrett)")
    query.add_argument("--db", required=True, metavar="FILE", help="the database file")
    query.add_argument("--k", type=int, default=5, help="similar objects to take grasps from (default 5)")
    query.add_argument("--per-object", type=int, default=4, metavar="N",
                       help="best grasps taken from each similar object (default 4)")
    query.add_argument("--scale", type=float, default=1.0, help="scale applied to MESH (default 1)")
    query.add_argument("--json", metavar="OUT.json", help="also write the result (grasps in MESH's frame) as JSON")
    query.set_defaults(func=run_query)

    info = commands.add_parser("info", help="what a grasp database holds",
                               description="Count the objects, grasp sets, grasps and failures of FILE.")
    info.add_argument("--db", required=True, metavar="FILE", help="the database file")
    info.set_defaults(func=run_info)


def _sources(args: argparse.Namespace):
    from pathlib import Path

    from graspplan.db.sources import folder_sources, pool_sources
    from graspplan.errors import InputError

    if args.limit is not None and args.limit < 1:
        raise InputError(f"must be >= 1 (got {args.limit})", field="--limit")
    if Path(args.pool).is_dir():
        sources = folder_sources(args.pool, args.scale)
        return sources if args.limit is None else sources[: args.limit]
    return pool_sources(args.pool, None if args.split == "all" else args.split, args.hands.split(","), args.limit)


def run_build(args: argparse.Namespace) -> int:
    from graspplan.experiment.quiet import quiet_cli

    quiet_cli()
    from rich.console import Console

    from graspplan.db.build import DATABASE_SYNTHESIS, build_database
    from graspplan.errors import InputError, PlanningError

    if args.workers < 1:
        raise InputError(f"must be >= 1 (got {args.workers})", field="--workers")
    if args.hypotheses is not None and args.hypotheses < 1:
        raise InputError(f"must be >= 1 (got {args.hypotheses})", field="--hypotheses")
    hands = [h for h in args.hands.split(",") if h]
    params = DATABASE_SYNTHESIS if args.hypotheses is None else DATABASE_SYNTHESIS.model_copy(
        update={"max_hypotheses": args.hypotheses})
    sources = _sources(args)
    show = sys.stderr.isatty() if args.progress is None else args.progress
    options = dict(engine=args.engine, address=args.address, workers=args.workers)
    if show:
        summary = _build_with_bar(args.db, sources, hands, params, options)
    else:
        summary = build_database(args.db, sources, hands, params, **options)

    console = Console(highlight=False, soft_wrap=True)
    rate = f", {summary.objects_per_min:.1f} objects/min" if summary.wall_s > 0 else ""
    start = summary.connect_s + summary.startup_s
    workers = f"{summary.workers} worker{'s' if summary.workers != 1 else ''}"
    start_up = f" (+ {start:.1f} s to start {workers})" if summary.workers else ""
    console.print(f"{args.db}: {summary.built} object/hand grasp sets built ({summary.grasps} grasps), "
                  f"{summary.failed} failed, {summary.skipped} already there; {summary.wall_s:.1f} s on "
                  f"{summary.engine}{start_up}{rate}")
    for source, hand, reason in summary.failures[:_TABLE_ROWS]:
        console.print(f"  failed: {source} / {hand}: {reason}")
    if len(summary.failures) > _TABLE_ROWS:
        console.print(f"  ... and {len(summary.failures) - _TABLE_ROWS} more failures (graspplan db info)")
    if summary.errors:
        raise PlanningError(f"{len(summary.errors)} tasks failed unexpectedly (rerun to retry them); first: "
                            f"{summary.errors[0]}")
    return 0


def _build_with_bar(db, sources, hands, params, options):
    """build_database with a progress bar on stderr: objects done, grasps per second, time left."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from graspplan.db.build import build_database

    columns = (TextColumn("objects"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[rate]}"),
               TimeRemainingColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task("build", total=None, rate="")

        def progress(p) -> None:
            rate = p.grasps / p.elapsed_s if p.elapsed_s > 0 else 0.0
            bar.update(task, completed=p.done, total=p.total, rate=f"{rate:.1f} grasps/s")

        return build_database(db, sources, hands, params, progress=progress, **options)


def run_query(args: argparse.Namespace) -> int:
    from graspplan.experiment.quiet import quiet_cli

    quiet_cli()
    import json

    from rich.console import Console
    from rich.table import Table

    from graspplan.atomic import write_text_atomic
    from graspplan.db.query import GraspDatabase, query_dict
    from graspplan.db.sources import load_query_mesh
    from graspplan.errors import PlanningError

    mesh = load_query_mesh(args.mesh, args.scale)
    with GraspDatabase(args.db) as db:
        result = db.query(mesh, args.hand, k=args.k, grasps_per_object=args.per_object)
    if args.json:
        write_text_atomic(args.json, json.dumps(query_dict(result), indent=1) + "\n")

    console = Console(highlight=False, soft_wrap=True)
    neighbours = Table("similar object", "scale", "distance", "extents [m]", "grasps tried")
    for n in result.neighbours:
        neighbours.add_row(n.source, f"{n.scale:.4g}", f"{n.distance:.3f}",
                           " x ".join(f"{e:.3f}" for e in n.extents), str(n.n_candidates))
    console.print(neighbours)
    grasps = result.grasp_set
    if len(grasps):
        table = Table("rank", "epsilon", "pre-shape", "contacts", "approach (mesh frame)")
        for i in range(min(len(grasps), _TABLE_ROWS)):
            p, _, _ = grasps.contacts_of(i)
            approach = " ".join(f"{v:+.2f}" for v in grasps.approach_obj[i])
            table.add_row(str(i + 1), f"{grasps.epsilon_l1[i]:.4f}", grasps.preshape_names[grasps.preshape[i]],
                          str(len(p)), approach)
        console.print(table)
    first = "-" if result.first_fc_s is None else f"{result.first_fc_s:.3f} s"
    console.print(f"{args.mesh} / {args.hand}: {result.n_force_closure} of {result.n_candidates} transferred grasps "
                  f"in force closure; first after {first}, query {result.total_s:.3f} s")
    if args.json:
        console.print(f"wrote {args.json}")
    if not len(grasps):
        raise PlanningError(f"none of the {result.n_candidates} grasps transferred from {len(result.neighbours)} "
                            "similar objects is in force closure on the mesh")
    return 0


def run_info(args: argparse.Namespace) -> int:
    from rich.console import Console

    from graspplan.db.store import GraspStore

    with GraspStore(args.db, readonly=True) as store:
        counts = store.counts()
    console = Console(highlight=False, soft_wrap=True)
    console.print(f"{args.db}: {counts.objects} objects, {counts.failures} failed jobs")
    for hand in sorted(counts.grasp_sets):
        console.print(f"  {hand}: {counts.grasp_sets[hand]} grasp sets, {counts.grasps.get(hand, 0)} grasps")
    return 0
