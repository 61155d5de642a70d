"""Benchmark grasp-set synthesis and show that ranking pays off in clutter (Berenson et al. 2007).

1. Synthesis speed, three-finger hand on the mug of the tabletop scene: hypotheses evaluated per
   second on one core (in-process, CPU time, so other load on the machine does not count), and the
   wall time of a fresh 1,000-hypothesis grasp set on 2 worker processes.
2. Ranking time: the full ranking (quality, clearance, collision-free IK and manipulability) in
   the scene (median of repeats after a warm-up): of that set with --quick (also scaled to 1,000
   grasps, linear in the number of grasps), of 1,000 grasps of a larger set otherwise; wall and
   CPU time (the machine is shared, CPU time is what the ranking itself costs).
3. Tests to the first valid grasp, on the cluttered scenes (tabletop clutter, shelf, narrow bin):
   per seed a random half of the scene's grasp set is taken, then grasps are tested completely
   (force closure, closed hand against the obstacles, collision-free IK: ``check_grasp``) one by
   one until one is valid, in ranked order (the cheap ranking without IK, consumed lazily as the
   tests go: ``LazyRanking``) and in random order; the ranked order's time includes the ranking.
   For reference, the same ranked order from the whole ranking computed first (``rank_grasps``).
   Medians over scenes x seeds of the number of tests and of the CPU time (wall-clock times are
   reported beside them; the machine may be shared), the ranked time split into the ranking's part
   and the tests' part, the ratio of the two medians, and the means (a random order's rare grasps
   without an IK solution cost the most and show in the mean, not the median).

Last stdout line: one JSON object with ``ranked_tests_to_first_valid``,
``random_tests_to_first_valid``, ``ranked_time_to_first_valid_s``,
``random_time_to_first_valid_s``, ``hypotheses_per_s``, ``grasp_set_build_s``, ``ranking_s`` and
more; details go to experiments/results/bench_ranking.json.

    python experiments/bench_ranking.py --quick
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from graspplan.grasps import ObjectModel, RankingParams, SynthesisParams, build_grasp_set, get_grasp_set, rank_grasps
from graspplan.grasps.ranking import LazyRanking, check_grasp, obstacle_world, reach_model
from graspplan.grasps.synthesis import HypothesisEvaluator, make_hypotheses
from graspplan.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).resolve().parent / "results"
SCENES = ("tabletop_clutter", "shelf", "narrow_bin")
SYNTHESIS_ROBOT = "panda_barrett"  # the three-finger hand the synthesis speed target is about
RANKING_ROBOT = "panda_gripper"  # its compact jaws find valid grasps in all three scenes' clutter
RANKING_REPEATS = 3


def synthesis_rate(scene, count: int, chunk: int = 50) -> tuple[float, float]:
    """Median hypotheses per CPU second and per wall second over chunks of ``chunk``, one core."""
    obj = ObjectModel.from_scene_object(scene.target)
    params = SynthesisParams(seed=1, max_hypotheses=count)
    hyps = make_hypotheses(obj.mesh, scene.hand, params)
    evaluator = HypothesisEvaluator(scene.robot, obj, params)
    cpu_rates, wall_rates = [], []
    for start in range(0, len(hyps), chunk):
        part = hyps.take(slice(start, start + chunk))
        wall, cpu = time.perf_counter(), time.process_time()
        evaluator.evaluate(part)
        cpu_rates.append(len(part) / (time.process_time() - cpu))
        wall_rates.append(len(part) / (time.perf_counter() - wall))
    return statistics.median(cpu_rates), statistics.median(wall_rates)


def first_valid(order, grasp_set, scene, world, rng) -> tuple[int, bool, float]:
    """Tests until the first valid grasp in ``order`` (an iterable; all of them if none is valid):
    their number, whether one was valid and the CPU seconds the tests themselves took (the rest of
    the time is the order's: a lazy ranking runs as it is iterated)."""
    k, tests_s = 0, 0.0
    for k, i in enumerate(order, start=1):
        c0 = time.process_time()
        valid = check_grasp(grasp_set, int(i), scene, rng=rng, world=world).valid
        tests_s += time.process_time() - c0
        if valid:
            return k, True, tests_s
    return k, False, tests_s


def _timed(run) -> tuple[object, float, float]:
    """run()'s result, CPU seconds and wall seconds."""
    c0, w0 = time.process_time(), time.perf_counter()
    result = run()
    return result, time.process_time() - c0, time.perf_counter() - w0


def compare_orders(scene, grasp_set, seeds: int) -> list[dict]:
    """Per seed: tests and seconds to the first valid grasp, ranked (lazily, and the whole ranking
    first) vs random order."""
    world = obstacle_world(scene)
    reach_model(scene.robot)  # sampled once per robot: not part of any one ranking
    rows = []
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        half = np.sort(rng.choice(len(grasp_set), size=max(1, len(grasp_set) // 2), replace=False))
        subset = grasp_set.subset(half)
        params = RankingParams(seed=seed, reachability="reach")

        def ranked():
            ranking = LazyRanking(subset, scene, params)
            return first_valid((g.index for g in ranking), subset, scene, world, np.random.default_rng(seed))

        def ranked_eager():
            ranking = rank_grasps(subset, scene, params)
            return first_valid([g.index for g in ranking.grasps], subset, scene, world, np.random.default_rng(seed))

        def random_order():
            return first_valid(rng.permutation(len(subset)), subset, scene, world, np.random.default_rng(seed))

        (ranked_tests, ranked_found, ranked_tests_s), ranked_cpu, ranked_wall = _timed(ranked)
        (eager_tests, _, _), eager_cpu, eager_wall = _timed(ranked_eager)
        (random_tests, random_found, _), random_cpu, random_wall = _timed(random_order)
        if eager_tests != ranked_tests:
            raise AssertionError(f"lazy and whole ranking disagree ({ranked_tests} vs {eager_tests} tests)")
        rows.append({
            "scene": scene.name, "seed": seed, "grasps": len(subset),
            "ranked_tests": ranked_tests, "ranked_found": ranked_found, "ranked_s": ranked_cpu,
            "ranked_wall_s": ranked_wall, "ranked_ranking_s": ranked_cpu - ranked_tests_s,
            "ranked_tests_s": ranked_tests_s, "ranked_eager_s": eager_cpu, "ranked_eager_wall_s": eager_wall,
            "random_tests": random_tests, "random_found": random_found, "random_s": random_cpu,
            "random_wall_s": random_wall,
        })
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller sets, 20 seeds (under a minute)")
    parser.add_argument("--seeds", type=int, default=None, help="seeds per scene (default 20 quick, 30 full)")
    parser.add_argument(
        "--cache-dir", default=str(RESULTS / "cache"),
        help="grasp-set cache for the cluttered scenes (the timed 1,000-hypothesis set is always built fresh)",
    )
    args = parser.parse_args(argv)
    seeds = args.seeds or (20 if args.quick else 30)
    rate_count = 100 if args.quick else 400
    set_size = 1000
    scene_hypotheses = 600 if args.quick else 2000

    scenes = {name: load_scene(ROOT / "envs" / "scenes" / f"{name}.yaml", robot=RANKING_ROBOT) for name in SCENES}
    mug_scene = load_scene(ROOT / "envs" / "scenes" / "tabletop_clutter.yaml", robot=SYNTHESIS_ROBOT)
    per_core, per_core_wall = synthesis_rate(mug_scene, rate_count)

    t0 = time.perf_counter()
    mug_set = build_grasp_set(
        mug_scene.robot, ObjectModel.from_scene_object(mug_scene.target),
        SynthesisParams(seed=0, n_normal=120, box_step=0.02, max_hypotheses=set_size), workers=2,
    )
    build_s = time.perf_counter() - t0

    ranking_set = mug_set
    if not args.quick:
        # time the ranking on 1,000 real grasps: a larger set that keeps non-closure grasps too
        big = get_grasp_set(
            mug_scene.robot, ObjectModel.from_scene_object(mug_scene.target),
            SynthesisParams(seed=2, n_normal=400, require_force_closure=False, max_hypotheses=5000),
            cache_dir=args.cache_dir, workers=2,
        ).grasp_set
        ranking_set = big.subset(np.arange(min(1000, len(big))))
    rank_grasps(ranking_set, mug_scene, RankingParams(seed=0))  # warm-up: reach model, obstacle world
    times, cpu_times = [], []
    for _ in range(RANKING_REPEATS):
        t0, c0 = time.perf_counter(), time.process_time()
        full = rank_grasps(ranking_set, mug_scene, RankingParams(seed=0))
        times.append(time.perf_counter() - t0)
        cpu_times.append(time.process_time() - c0)
    ranking_s = statistics.median(times)

    rows = []
    for name, scene in scenes.items():
        cached = get_grasp_set(
            scene.robot, ObjectModel.from_scene_object(scene.target),
            SynthesisParams(seed=0, max_hypotheses=scene_hypotheses), cache_dir=args.cache_dir, workers=2,
        )
        if len(cached.grasp_set) == 0:
            print(f"{name}: empty grasp set ({cached.grasp_set.reason})", file=sys.stderr)
            continue
        rows += compare_orders(scene, cached.grasp_set, seeds)
    per_scene = {
        name: {
            "ranked_tests": statistics.median(r["ranked_tests"] for r in rows if r["scene"] == name),
            "random_tests": statistics.median(r["random_tests"] for r in rows if r["scene"] == name),
            "found_fraction": statistics.mean(r["ranked_found"] for r in rows if r["scene"] == name),
            "ranked_s": statistics.median(r["ranked_s"] for r in rows if r["scene"] == name),
            "random_s": statistics.median(r["random_s"] for r in rows if r["scene"] == name),
        }
        for name in sorted({r["scene"] for r in rows})
    }

    figures = {
        "ranked_tests_to_first_valid": statistics.median(r["ranked_tests"] for r in rows),
        "random_tests_to_first_valid": statistics.median(r["random_tests"] for r in rows),
        "hypotheses_per_s": round(per_core, 1),
        "grasp_set_build_s": round(build_s, 3),
        "ranking_s": round(ranking_s, 3),
        "ranked_time_to_first_valid_s": round(statistics.median(r["ranked_s"] for r in rows), 4),
        "random_time_to_first_valid_s": round(statistics.median(r["random_s"] for r in rows), 4),
        "ranked_faster_fraction": sum(r["ranked_s"] < r["random_s"] for r in rows) / len(rows),
        "ranked_over_random_time_ratio": round(
            statistics.median(r["ranked_s"] for r in rows) / statistics.median(r["random_s"] for r in rows), 3),
        "ranked_ranking_part_s": round(statistics.median(r["ranked_ranking_s"] for r in rows), 4),
        "ranked_tests_part_s": round(statistics.median(r["ranked_tests_s"] for r in rows), 4),
        "ranked_time_to_first_valid_mean_s": round(statistics.mean(r["ranked_s"] for r in rows), 4),
        "random_time_to_first_valid_mean_s": round(statistics.mean(r["random_s"] for r in rows), 4),
        "ranked_whole_ranking_first_time_to_first_valid_s": round(
            statistics.median(r["ranked_eager_s"] for r in rows), 4),
        "ranked_time_to_first_valid_wall_s": round(statistics.median(r["ranked_wall_s"] for r in rows), 4),
        "random_time_to_first_valid_wall_s": round(statistics.median(r["random_wall_s"] for r in rows), 4),
        "time_to_first_valid_timer": "process CPU time (wall-clock in the *_wall_s keys)",
        "ranked_found_fraction": sum(r["ranked_found"] for r in rows) / len(rows),
        "random_found_fraction": sum(r["random_found"] for r in rows) / len(rows),
        "hypotheses_per_wall_s_one_process": round(per_core_wall, 1),
        "grasp_set_size": len(mug_set),
        "grasp_set_hypotheses": mug_set.n_hypotheses,
        "ranking_grasps": len(full),
        "ranking_ik_calls": full.ik_calls,
        "ranking_s_per_1000_grasps": round(ranking_s * 1000 / max(len(full), 1), 3),
        "ranking_cpu_s": round(statistics.median(cpu_times), 3),
        "runs": len(rows),
        "per_scene": per_scene,
        "synthesis_robot": SYNTHESIS_ROBOT,
        "ranking_robot": RANKING_ROBOT,
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_ranking.json").write_text(json.dumps({"figures": figures, "runs": rows}, indent=1))
    print(json.dumps(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
