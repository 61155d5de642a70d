"""Benchmark time parameterisation: toppra on the blended straight-segment path vs a cubic spline.

For seeded random 7-DoF joint paths of 10-30 waypoints with Panda-like limits, measures the wall
time of :func:`graspplan.timing.time_optimal` (toppra solve plus sampling at the control rate) and,
in the same run as a reference, of a plain ``scipy.interpolate.CubicSpline`` through the waypoints
(chord-length parameter, fitted and sampled at as many points). The spline is no substitute: it is
not timed against any limit and swings out of the straight segments the planner collision-checked;
its deviation is reported beside toppra's to show by how much. Also times ruckig's jerk-limited
short segment and a whole plan (transit, approach and lift, concatenated). Figures are medians
over paths and repeats; the last stdout line is one JSON object.

    python experiments/bench_timing.py --quick
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from graspplan.timing import check_limits, concatenate, jerk_limited, polyline_distance, time_optimal

PANDA_VEL = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])  # rad/s
PANDA_ACC = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])  # rad/s^2
PANDA_JERK = 10.0 * PANDA_ACC  # rad/s^3
STEP_RAD = 0.3  # standard deviation of one joint's change between waypoints
RESULTS = Path(__file__).resolve().parent / "results"


def random_paths(rng: np.random.Generator, count: int) -> list[np.ndarray]:
    """``count`` random walks of 10-30 waypoints in 7 joints, each shape (N, 7), rad."""
    return [np.cumsum(rng.normal(scale=STEP_RAD, size=(rng.integers(10, 31), 7)), axis=0) for _ in range(count)]


def spline_reference(waypoints: np.ndarray, samples: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fit a cubic spline through the waypoints by chord length and sample q, q', q'' at ``samples`` points."""
    chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))])
    spline = CubicSpline(chord, waypoints, axis=0)
    s = np.linspace(0.0, chord[-1], samples)
    return spline(s), spline(s, 1), spline(s, 2)


def time_plan(waypoints: np.ndarray, grasp: np.ndarray, lifted: np.ndarray, rate: float):
    """Time a whole arm plan: toppra transit, then ruckig final approach and lift, joined."""
    return concatenate([
        time_optimal(waypoints, PANDA_VEL, PANDA_ACC, control_rate_hz=rate),
        jerk_limited(waypoints[-1], grasp, PANDA_VEL, PANDA_ACC, PANDA_JERK, control_rate_hz=rate),
        jerk_limited(grasp, lifted, PANDA_VEL, PANDA_ACC, PANDA_JERK, control_rate_hz=rate),
    ], ["transit", "approach", "lift"])


def timed(function, *args, **kwargs) -> tuple[float, float, object]:
    """Wall and CPU (this process) milliseconds of one call, and its result."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = function(*args, **kwargs)
    return (time.perf_counter() - wall) * 1e3, (time.process_time() - cpu) * 1e3, result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer paths and repeats (under a minute)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rate", type=float, default=1000.0, help="control rate in Hz")
    args = parser.parse_args(argv)
    paths_count, repeats = (20, 5) if args.quick else (100, 10)

    rng = np.random.default_rng(args.seed)
    paths = random_paths(rng, paths_count)
    time_optimal(paths[0], PANDA_VEL, PANDA_ACC, control_rate_hz=args.rate)  # warm up imports and caches

    toppra_ms, toppra_cpu_ms, spline_ms, ruckig_ms, plan_ms = [], [], [], [], []
    durations, worst_ratio, toppra_deviation, spline_deviation = [], 0.0, 0.0, 0.0
    for waypoints in paths:
        for _ in range(repeats):
            elapsed, cpu, trajectory = timed(time_optimal, waypoints, PANDA_VEL, PANDA_ACC,
                                             control_rate_hz=args.rate)
            toppra_ms.append(elapsed)
            toppra_cpu_ms.append(cpu)
            elapsed, _, _ = timed(spline_reference, waypoints, len(trajectory.t))
            spline_ms.append(elapsed)
            grasp = waypoints[-1] + rng.normal(scale=0.05, size=7)  # a short final approach
            elapsed, _, _ = timed(jerk_limited, waypoints[-1], grasp, PANDA_VEL, PANDA_ACC, PANDA_JERK,
                                  control_rate_hz=args.rate)
            ruckig_ms.append(elapsed)
            lifted = grasp + rng.normal(scale=0.05, size=7)
            elapsed, _, _ = timed(time_plan, waypoints, grasp, lifted, args.rate)
            plan_ms.append(elapsed)
        durations.append(trajectory.duration)
        worst_ratio = max(worst_ratio, check_limits(trajectory, PANDA_VEL, PANDA_ACC))
        toppra_deviation = max(toppra_deviation, float(polyline_distance(trajectory.q, waypoints).max()))
        q_spline, _, _ = spline_reference(waypoints, 20 * len(waypoints))
        spline_deviation = max(spline_deviation, float(polyline_distance(q_spline, waypoints).max()))

    figures = {
        "toppra_ms": statistics.median(toppra_ms),
        "reference_spline_ms": statistics.median(spline_ms),
        "toppra_vs_spline_time_ratio": statistics.median(toppra_ms) / statistics.median(spline_ms),
        "toppra_p90_ms": float(np.percentile(toppra_ms, 90)),
        # CPU time of this process: less inflated than wall time when other jobs share the cores.
        "toppra_cpu_ms": statistics.median(toppra_cpu_ms),
        "ruckig_segment_ms": statistics.median(ruckig_ms),
        "plan_ms": statistics.median(plan_ms),  # transit + approach + lift, concatenated
        "median_duration_s": statistics.median(durations),
        "worst_limit_ratio": worst_ratio,
        "toppra_max_deviation_rad": toppra_deviation,
        "spline_max_deviation_rad": spline_deviation,
        "paths": paths_count,
        "repeats": repeats,
        "control_rate_hz": args.rate,
        "quick": args.quick,
    }
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "bench_timing.json").write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")
    print(json.dumps(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
