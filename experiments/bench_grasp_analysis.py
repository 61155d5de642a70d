"""Benchmark of the grasp-analysis hot path: force-closure decision and Ferrari-Canny epsilon.

For 3D grasps of 3, 4 and 6 hard fingers (mu 0.5, 8 cone edges) placed at random on a sphere and
kept when in force closure, it measures the median time of

* ``is_force_closure`` on the primitive wrenches (NNLS decision),
* ``epsilon_l1`` on the same wrenches,
* a plain ``scipy.spatial.ConvexHull`` over the same wrenches (the reference, default options),

all in the same run, interleaved per grasp. Per grasp the median of a few repeats of a timed loop
is taken, then the median over grasps is reported.
The last stdout line is one JSON object with ``force_closure_ms``, ``epsilon_l1_ms`` and
``reference_hull_ms`` (contact count -> median ms) and the ratios. Details go to
``experiments/results/bench_grasp_analysis.json``.

Run: ``python experiments/bench_grasp_analysis.py [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import timeit
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from graspplan.grasp import Contact, epsilon_l1, is_force_closure, primitive_wrenches

COUNTS = (3, 4, 6)
FRICTION = 0.5
CONE_EDGES = 8
RESULTS = Path(__file__).resolve().parent / "results"


def force_closure_grasps(rng: np.random.Generator, count: int, grasps: int) -> list[list[Contact]]:
    """Random hard-finger grasps on a 5 cm sphere, kept when in force closure."""
    kept = []
    while len(kept) < grasps:
        points = rng.normal(size=(count, 3))
        points *= 0.05 / np.linalg.norm(points, axis=1, keepdims=True)
        contacts = [Contact(position=p, normal=-p, model="point_friction", friction=FRICTION) for p in points]
        if is_force_closure(primitive_wrenches(contacts, cone_edges=CONE_EDGES)):
            kept.append(contacts)
    return kept


def time_ms(function, number: int, repeat: int) -> float:
    """Median of ``repeat`` loops of ``number`` calls, in milliseconds per call."""
    return 1e3 * float(np.median(timeit.Timer(function).repeat(repeat=repeat, number=number))) / number


def reference_hull(wrenches: np.ndarray) -> ConvexHull | None:
    try:
        return ConvexHull(wrenches)
    except QhullError:
        return None


def bench(count: int, grasps: int, repeat: int, rng: np.random.Generator) -> dict:
    closure, epsilon, reference, build, differences = [], [], [], [], []
    for contacts in force_closure_grasps(rng, count, grasps):
        wrenches = primitive_wrenches(contacts, cone_edges=CONE_EDGES)
        build.append(time_ms(lambda: primitive_wrenches(contacts, cone_edges=CONE_EDGES), 50, repeat))
        closure.append(time_ms(lambda: is_force_closure(wrenches), 50, repeat))
        epsilon.append(time_ms(lambda: epsilon_l1(wrenches), 3, repeat))
        reference.append(time_ms(lambda: reference_hull(wrenches), 3, repeat))
        hull = reference_hull(wrenches)
        differences.append(abs(epsilon_l1(wrenches) + float(np.max(hull.equations[:, -1]))))
    return {
        "force_closure_ms": float(np.median(closure)),
        "epsilon_l1_ms": float(np.median(epsilon)),
        "reference_hull_ms": float(np.median(reference)),
        "primitive_wrenches_ms": float(np.median(build)),
        "epsilon_speedup_vs_hull": float(np.median(np.array(reference) / np.array(epsilon))),
        "max_epsilon_difference": float(max(differences)),
        "grasps": grasps,
    }


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer grasps and repeats (< 60 s)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    grasps, repeat = (12, 3) if args.quick else (60, 5)
    rng = np.random.default_rng(args.seed)
    per_count = {count: bench(count, grasps, repeat, rng) for count in COUNTS}
    summary = {
        key: {str(count): round(per_count[count][key], 4) for count in COUNTS}
        for key in ("force_closure_ms", "epsilon_l1_ms", "reference_hull_ms", "primitive_wrenches_ms",
                    "epsilon_speedup_vs_hull")
    }
    summary["force_closure_target_met"] = per_count[4]["force_closure_ms"] <= 0.3
    summary["epsilon_not_slower_than_hull"] = all(
        per_count[c]["epsilon_l1_ms"] <= per_count[c]["reference_hull_ms"] for c in COUNTS
    )
    summary["max_epsilon_difference"] = max(per_count[c]["max_epsilon_difference"] for c in COUNTS)
    summary["quick"] = args.quick
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "bench_grasp_analysis.json").write_text(json.dumps({"summary": summary, "per_count": per_count},
                                                                  indent=2))
    print(json.dumps(summary))
    return summary


if __name__ == "__main__":
    main()
