"""Benchmark the grasp database: build throughput (Ray against the local pool), query time, transfer quality.

1. Build: the same development-split objects of the generated benchmark's pools
   (:mod:`graspplan.scene.pools`: random_urdfs 000-499 and the primitives, alternating, at the
   database's scale rule :func:`graspplan.db.sources.pool_width`) with the same hypotheses are built
   into fresh databases, on the local process pool and on Ray (a new local cluster), with
   ``--workers`` CPUs each, ``--repeats`` times per engine, interleaved (pool, ray, pool, ray).
   Both engines run long-lived workers that load the robots once and are all up before the first
   task (:mod:`graspplan.distributed`), so the figures come both ways: objects (object-hand jobs)
   per minute of the tasks alone (``build_objects_per_min``) and of the whole build, Ray's cluster
   start and the workers' start included (``build_objects_per_min_with_startup``); beside them the
   start-up itself, and the median wall and CPU time of one task as each engine ran it (the CPU
   time is the same work on either engine: its ratio is the engines' overhead per task, while the
   wall time also shows how much of the shared machine each engine's workers got). Every database
   must hold the same grasps, grasp for grasp (``build_same_grasps``).
2. Query: evaluation-split objects (random_urdfs 500-999 and the named meshes, never in the
   database), each at a graspable width drawn (seeded) from the scene generator's range of the
   hand's widest aperture, are queried (k nearest objects, their best grasps transferred and
   refined): ``query_median_s`` on this database, opened once, after a warm-up query (the first
   query of a process, ``cold_query_s``, also loads the robot and compiles). For the 1,000-object figure the
   database is copied and its objects replicated (each replica a new object row with a copy of the
   original's grasp set, written through the store's writer) until every hand has grasps on 1,000
   objects, and the same queries are timed on the copy, each opening the database afresh as the
   CLI does (``query_median_1000_s``): the two parts of a query that grow with the database, the
   descriptor load and the nearest-neighbour pass, run over 1,000 rows; the replicas are exact
   copies, so the neighbours and the refinement are the small database's. ``--db FILE`` times the
   queries on an existing database instead (the one the full build made; no build, no scratch),
   opened read-only: a database that a build is still writing can be timed (SQLite WAL readers).
3. Transfer against synthesis from scratch, on the same query objects in the same run. The query's
   time to its first force-closure grasp (descriptor, search, transfer and refinement included) is
   set against synthesising on the object from scratch with the database's synthesis parameters,
   hypotheses evaluated in synthesis order in this process (hypothesis generation included), until
   scratch synthesis finds a force-closure grasp at least as good (epsilon) as the transfer's first
   one: ``speedup`` is the median of the per-object ratios of these times ("sooner, at no lower
   epsilon"); where scratch synthesis never gets there, the time of all its hypotheses is taken (a
   lower bound of that object's ratio; ``scratch_never_matched`` counts them). Beside it:
   ``speedup_any_fc`` against scratch synthesis's first force-closure grasp whatever its epsilon,
   the epsilon of each side's first grasp (medians, and the share of objects where the transfer's
   is not lower), the share of transferred grasps in force closure after refinement
   (``fc_fraction``), and the query's best epsilon against the best of scratch synthesis after as
   many hypotheses as the query refined (the same effort). Without --quick, also the whole grasp
   set synthesised from scratch as ``graspplan grasps`` makes it
   (:func:`graspplan.grasps.build_grasp_set`, one process): its time and best epsilon. Objects
   where the query finds no force-closure grasp are misses (``objects_with_fc`` counts the others)
   and are left out of the ratios.

Times are wall-clock seconds on a shared machine (other sessions' load counts): noisy. A query runs
in one thread, so its CPU time (``*_cpu_s``) is what it would take on an idle machine.

Last stdout line: one JSON object with ``query_median_s``, ``objects``, ``build_objects_per_min
{ray, pool}``, ``transfer {fc_fraction, first_fc_s, scratch_first_fc_s, speedup}`` and more;
details go to experiments/results/bench_db.json.

    python experiments/bench_db.py --quick
    python experiments/bench_db.py --db results/random_1000.db   # query timings on the full build
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import hashlib
import json
import shutil
import sqlite3
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from graspplan.db import DATABASE_SYNTHESIS, GraspDatabase, GraspStore, build_database
from graspplan.db.descriptor import DESCRIPTOR_VERSION
from graspplan.db.sources import pool_sources
from graspplan.db.store import SetInfo
from graspplan.errors import SceneError
from graspplan.grasps import ObjectModel, build_grasp_set
from graspplan.grasps.synthesis import HypothesisEvaluator, make_hypotheses
from graspplan.robot import load_robot
from graspplan.robot.aperture import widest_aperture
from graspplan.scene.generate import WIDTH_FRACTION
from graspplan.scene.pools import pool_entries

RESULTS = Path(__file__).resolve().parent / "results"
TARGET_OBJECTS = 1000
SEED = 12


def development_sources(n: int, hands: list[str]):
    """``n`` development objects: random shapes and primitives alternating (the database's scale rule)."""
    half = (n + 1) // 2
    random = pool_sources("random_urdfs", "development", hands, limit=half)
    primitives = pool_sources("primitives", "development", hands, limit=half)
    return [s for pair in zip(random, primitives) for s in pair][:n]


def evaluation_objects(n: int, hand: str, rng: np.random.Generator) -> list[tuple[str, ObjectModel]]:
    """``n`` usable evaluation objects (random shapes and named meshes alternating), each at a
    graspable width drawn from the generator's range of the hand's widest aperture."""
    aperture = widest_aperture(load_robot(hand)).width_m
    random = list(pool_entries("evaluation", "random_urdfs"))
    named = list(pool_entries("evaluation", "named"))
    order = []
    for i, entry in enumerate(random):
        order += [entry, named[i]] if i < len(named) else [entry]
    out = []
    for entry in order:
        if len(out) == n:
            break
        width = float(rng.uniform(*WIDTH_FRACTION)) * aperture
        try:
            mesh = entry.mesh()
            mesh.apply_scale(entry.scale_for_width(width))
            out.append((entry.id, ObjectModel.from_mesh(mesh)))
        except SceneError:
            continue  # a mesh the pools document as unusable
    return out


def stored_grasps(path: Path) -> tuple[dict, list]:
    """Every grasp set of a database by (source, hand), and its failures (sorted)."""
    with GraspStore(path, readonly=True) as store:
        sets = {(source, hand): store.best_grasps(object_id, hand) for object_id, source, hand in store.grasp_sets()}
        return sets, sorted(store.failures())


def same_grasps(a: Path, b: Path) -> bool:
    """True if both databases hold the same grasp sets, grasp for grasp, and the same failures."""
    (sets_a, failed_a), (sets_b, failed_b) = stored_grasps(a), stored_grasps(b)
    return failed_a == failed_b and sets_a.keys() == sets_b.keys() and all(sets_a[k].equals(sets_b[k]) for k in sets_a)


def build_throughput(sources, hands, params, workers: int, folder: Path, repeats: int) -> dict:
    """Build the same objects into fresh databases on the pool and on Ray, ``repeats`` times each,
    interleaved (pool, ray, pool, ray, ...: a background load that drifts weighs on both alike).
    Per engine the medians over its runs of: objects per minute of the tasks alone (every worker up
    and set up) and of the whole build (Ray's cluster start, the workers' start and set-up
    included), the start-up itself, and each task's wall and CPU time (the task's process, all its
    threads: the same work on either engine, so a ratio of CPU times shows an engine's overhead
    per task and a ratio of wall times the machine's load as each engine's workers met it)."""
    runs: dict[str, list[dict]] = {"pool": [], "ray": []}
    for r in range(repeats):
        for engine in ("pool", "ray"):
            path = folder / f"{engine}_{r}.db"
            summary = build_database(path, sources, hands, params, engine=engine, workers=workers)
            if summary.errors:
                raise RuntimeError(f"{engine} build: {summary.errors[0]}")
            runs[engine].append({
                "path": str(path), "jobs": summary.jobs, "built": summary.built, "failed": summary.failed,
                "grasps": summary.grasps, "workers": summary.workers, "wall_s": summary.wall_s,
                "connect_s": summary.connect_s, "startup_s": summary.startup_s,
                "objects_per_min": summary.objects_per_min,
                "objects_per_min_with_startup": summary.objects_per_min_with_startup,
                "task_median_s": median(w for w, _ in summary.task_s),
                "task_cpu_median_s": median(c for _, c in summary.task_s),
                "task_cpu_s": sum(c for _, c in summary.task_s)})
    keys = ("objects_per_min", "objects_per_min_with_startup", "task_median_s", "task_cpu_median_s", "task_cpu_s",
            "connect_s", "startup_s")
    out: dict = {engine: {**{k: median(x[k] for x in rs) for k in keys}, "jobs": rs[0]["jobs"], "runs": rs}
                 for engine, rs in runs.items()}
    first, *others = [Path(x["path"]) for rs in runs.values() for x in rs]
    out["same_grasps"] = all(same_grasps(first, other) for other in others)
    return out


def replicate(db_path: Path, out_path: Path, hands: list[str], target: int) -> int:
    """Copy the database to ``out_path`` and add replicas of its objects (new object rows, each with
    a copy of the original's grasp set for the hand) until every hand has grasps on ``target``
    objects; returns the number of object rows."""
    for suffix in ("", "-wal"):
        if Path(f"{db_path}{suffix}").exists():
            shutil.copyfile(f"{db_path}{suffix}", f"{out_path}{suffix}")
    with GraspStore(out_path) as store:
        for hand in hands:
            base = [int(i) for i in store.searchable(hand, DESCRIPTOR_VERSION)[0]]
            have, replica = len(base), 0
            while have < target:
                replica += 1
                for object_id in base[: target - have]:
                    record = store.object(object_id).record
                    tag = f"replica {replica} of object {object_id} for {hand}"
                    copy = dataclasses.replace(record, mesh_sha256=hashlib.sha256(
                        f"{record.mesh_sha256} {tag}".encode()).hexdigest(), source=f"{record.source} ({tag})")
                    store.add_grasp_set(copy, store.best_grasps(object_id, hand),
                                        SetInfo(hashlib.sha256(tag.encode()).hexdigest(), hand, 0.0, "replica"))
                    have += 1
        return store.counts().objects


def scratch_synthesis(robot, obj: ObjectModel, params, budget: int, target_eps: float | None) -> dict:
    """Synthesis from scratch in synthesis order, one hypothesis at a time: when it finds its first
    force-closure grasp, when it first finds one with epsilon >= ``target_eps`` (the transfer's
    first; None: not asked), and its best epsilon within ``budget`` hypotheses. Stops when all three
    are known, or with the hypotheses."""
    t0 = time.perf_counter()
    hyps = make_hypotheses(obj.mesh, robot.hand, params)
    evaluator = HypothesisEvaluator(robot, obj, params)
    first_s = first_eps = matched_s = None
    best = 0.0
    for i in range(len(hyps)):
        if first_s is not None and i >= budget and (target_eps is None or matched_s is not None):
            break
        outcome = evaluator.evaluate(hyps.take(slice(i, i + 1)))[0]
        if not outcome.reason and outcome.force_closure:
            eps, now = float(outcome.quality[0]), time.perf_counter() - t0
            if i < budget:
                best = max(best, eps)
            if first_s is None:
                first_s, first_eps = now, eps
            if target_eps is not None and matched_s is None and eps >= target_eps:
                matched_s = now
    return {"first_fc_s": first_s, "first_eps": first_eps, "matched_s": matched_s,
            "exhausted_s": time.perf_counter() - t0 if matched_s is None else None,
            "best_eps_same_effort": best, "hypotheses": len(hyps)}


def full_synthesis(robot, obj: ObjectModel, params) -> dict:
    """The whole grasp set from scratch, as ``graspplan grasps`` makes it (one process)."""
    t0 = time.perf_counter()
    gs = build_grasp_set(robot, obj, params)
    return {"s": time.perf_counter() - t0, "grasps": len(gs),
            "best_eps": float(gs.epsilon_l1.max()) if len(gs) else None}


def query_objects(db_path: Path, hand: str, objects, k: int, per_object: int, *, scratch: bool,
                  full: bool) -> list[dict]:
    """Query every object on the database opened once, after one warm-up query (timed as
    ``cold_query_s``), and synthesise from scratch on it (``full``: also the whole set)."""
    robot = load_robot(hand)
    rows = []
    with GraspDatabase(db_path) as db:
        t0 = time.perf_counter()  # the process's first query: loads, compiles, fills caches
        db.query(objects[0][1], hand, k=k, grasps_per_object=per_object)
        cold_s = time.perf_counter() - t0
        for name, obj in objects:
            cpu = time.process_time()
            result = db.query(obj, hand, k=k, grasps_per_object=per_object)
            cpu = time.process_time() - cpu
            gs = result.grasp_set
            row = {"object": name, "hand": hand, "cold_query_s": cold_s, "total_s": result.total_s, "cpu_s": cpu, "descriptor_s": result.descriptor_s,
                   "search_s": result.search_s, "refine_s": result.refine_s, "n_candidates": result.n_candidates,
                   "n_force_closure": result.n_force_closure, "first_fc_s": result.first_fc_s,
                   "first_eps": float(gs.epsilon_l1[np.argmin(gs.hypothesis_index)]) if len(gs) else None,
                   "best_eps": float(gs.epsilon_l1.max()) if len(gs) else None,
                   "neighbours": [n.source for n in result.neighbours]}
            if scratch:
                row["scratch"] = scratch_synthesis(robot, obj, db.params, max(1, result.n_candidates), row["first_eps"])
            if full:
                row["full_synthesis"] = full_synthesis(robot, obj, db.params)
            rows.append(row)
    return rows


def fresh_query_s(db_path: Path, hand: str, objects, k: int, per_object: int) -> list[tuple[float, float]]:
    """Each query's (wall, CPU) time with the database opened afresh (descriptor load included) [s]."""
    times = []
    for _, obj in objects:
        t0, cpu = time.perf_counter(), time.process_time()
        with GraspDatabase(db_path) as db:
            db.query(obj, hand, k=k, grasps_per_object=per_object)
        times.append((time.perf_counter() - t0, time.process_time() - cpu))
    return times


def median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def transfer_summary(rows: list[dict]) -> dict:
    """The transfer figures over the queried objects (see the module docstring, 3)."""
    candidates = sum(r["n_candidates"] for r in rows)
    found = [r for r in rows if r["first_fc_s"] is not None]
    both = [r for r in found if r["scratch"]["first_fc_s"] is not None]
    full = [r for r in rows if "full_synthesis" in r]

    def matched_ratio(r):  # scratch never matching: all its hypotheses' time, a lower bound of the ratio
        s = r["scratch"]
        return (s["matched_s"] if s["matched_s"] is not None else s["exhausted_s"]) / r["first_fc_s"]

    return {
        "objects": len(rows),
        "fc_fraction": sum(r["n_force_closure"] for r in rows) / candidates if candidates else 0.0,
        "first_fc_s": median(r["first_fc_s"] for r in rows),
        "first_eps": median(r["first_eps"] for r in rows),
        "scratch_first_fc_s": median(r["scratch"]["first_fc_s"] for r in rows),
        "scratch_first_eps": median(r["scratch"]["first_eps"] for r in rows),
        "scratch_matched_s": median(r["scratch"]["matched_s"] for r in found),
        "speedup": median(matched_ratio(r) for r in found),
        "speedup_any_fc": median(r["scratch"]["first_fc_s"] / r["first_fc_s"] for r in both),
        "objects_with_fc": len(found),
        "scratch_objects_with_fc": sum(r["scratch"]["first_fc_s"] is not None for r in rows),
        "scratch_never_matched": sum(r["scratch"]["matched_s"] is None for r in found),
        "first_eps_not_lower_share": (sum(r["first_eps"] >= r["scratch"]["first_eps"] for r in both) / len(both)
                                      if both else None),
        "best_eps": median(r["best_eps"] for r in rows),
        "scratch_best_eps_same_effort": median(r["scratch"]["best_eps_same_effort"] for r in rows),
        "full_synthesis_s": median(r["full_synthesis"]["s"] for r in full),
        "full_synthesis_best_eps": median(r["full_synthesis"]["best_eps"] for r in full),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a small database and few queries")
    parser.add_argument("--db", type=Path, help="time queries on this existing database (no build, no scratch)")
    parser.add_argument("--hands", help="comma-separated robots (default: panda_gripper with --quick, else "
                        "panda_barrett,panda_gripper)")
    parser.add_argument("--objects", type=int, help="development objects in the database (default 6 / 24)")
    parser.add_argument("--queries", type=int, help="evaluation objects queried per hand (default 3 / 12)")
    parser.add_argument("--workers", type=int, default=2, help="CPUs of each build engine (default 2)")
    parser.add_argument("--repeats", type=int, help="builds per engine, interleaved (default 1 / 2)")
    parser.add_argument("--k", type=int, default=5, help="neighbours per query (default 5)")
    parser.add_argument("--per-object", type=int, default=4, help="grasps taken from each neighbour (default 4)")
    args = parser.parse_args(argv)
    from graspplan.experiment.quiet import quiet_cli

    quiet_cli()
    hands = (args.hands or ("panda_gripper" if args.quick else "panda_barrett,panda_gripper")).split(",")
    n_objects = args.objects or (6 if args.quick else 24)
    n_queries = args.queries or (3 if args.quick else 12)
    # A seeded subsample of hypotheses per object keeps the build to seconds per object.
    params = DATABASE_SYNTHESIS.model_copy(update={"max_hypotheses": 32 if args.quick else 96})
    rng = np.random.default_rng(SEED)
    report: dict = {"quick": args.quick, "hands": hands, "k": args.k, "grasps_per_object": args.per_object,
                    "build_hypotheses": params.max_hypotheses}
    t_start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        if args.db is None:
            report["build"] = build_throughput(development_sources(n_objects, hands), hands, params, args.workers,
                                               Path(tmp), args.repeats or (1 if args.quick else 2))
            db_path = Path(report["build"]["ray"]["runs"][0]["path"])
            big = Path(tmp) / "replicated.db"
            report["replicated_objects"] = replicate(db_path, big, hands, TARGET_OBJECTS)
        else:
            db_path = big = args.db
        rows, fresh = [], {}
        for hand in hands:
            objects = evaluation_objects(n_queries, hand, rng)
            rows += query_objects(db_path, hand, objects, args.k, args.per_object, scratch=args.db is None,
                                  full=args.db is None and not args.quick)
            fresh[hand] = fresh_query_s(big, hand, objects, args.k, args.per_object)
        with GraspStore(db_path, readonly=True) as store:
            n_db = min(len(store.searchable(h, DESCRIPTOR_VERSION)[0]) for h in hands)
    report["queries"] = rows
    report["fresh_query_s"] = fresh
    out = {
        "query_median_s": median(r["total_s"] for r in rows),
        "objects": n_db,
        "query_median_cpu_s": median(r["cpu_s"] for r in rows),
        "query_median_1000_s": median(t for ts in fresh.values() for t, _ in ts) if args.db is None else None,
        "query_median_1000_cpu_s": median(c for ts in fresh.values() for _, c in ts) if args.db is None else None,
        "query_median_fresh_s": median(t for ts in fresh.values() for t, _ in ts),
        "cold_query_s": median(r["cold_query_s"] for r in rows),
        "queries": len(rows),
    }
    if args.db is None:
        b = report["build"]

        def both(key):
            return {engine: b[engine][key] for engine in ("ray", "pool")}

        out["build_objects_per_min"] = both("objects_per_min")
        out["build_ray_over_pool"] = b["ray"]["objects_per_min"] / b["pool"]["objects_per_min"]
        out["build_objects_per_min_with_startup"] = both("objects_per_min_with_startup")
        out["build_ray_over_pool_with_startup"] = (b["ray"]["objects_per_min_with_startup"]
                                                   / b["pool"]["objects_per_min_with_startup"])
        out["build_startup_s"] = {e: b[e]["connect_s"] + b[e]["startup_s"] for e in ("ray", "pool")}
        out["ray_connect_s"] = b["ray"]["connect_s"]
        out["build_task_median_s"] = both("task_median_s")
        out["build_task_cpu_median_s"] = both("task_cpu_median_s")
        out["build_task_cpu_ray_over_pool"] = b["ray"]["task_cpu_s"] / b["pool"]["task_cpu_s"]
        out["build_jobs"] = b["ray"]["jobs"]
        out["build_repeats"] = len(b["ray"]["runs"])
        out["build_same_grasps"] = b["same_grasps"]
        out["transfer"] = transfer_summary(rows)
    out["wall_s"] = time.perf_counter() - t_start
    report["summary"] = out
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "bench_db.json").write_text(json.dumps(report, indent=1, default=str) + "\n")
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
