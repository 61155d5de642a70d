"""Benchmark collision checking: configurations checked per second, graspplan (fcl) vs pybullet.

For each robot (Panda + parallel gripper, Panda + three-finger hand) in each shipped scene, draws
seeded random configurations (arm uniform within its limits, hand coordinates uniform, couplings
kept) and times a full verdict for each (robot against the scene and the target, plus
self-collision under the allowed-collision matrix):

- graspplan: ``CollisionWorld.in_collision_batch`` (batched forward kinematics, numpy bounding
  sphere / capsule / box broad phase, fcl narrow phase, early exit per configuration), and, for
  planners that ask one configuration at a time, ``in_collision`` in a loop;
- pybullet, in the same run on the same configurations and the same geometry and pairs
  (:class:`graspplan.scene.pybullet_mirror.PybulletMirror`, DIRECT client): pair by pair with
  ``getClosestPoints`` and in one ``performCollisionDetection`` pass; the faster of the two is
  the reference.

The same arm configurations with the hand held open (as in transit) are timed too: a random hand
mostly collides with itself, which ends those checks early.

Single-threaded BLAS, and rates are per second of this process's CPU time, so the figures are
for one core even when the machine is shared (wall-clock rates are in the results file). Figures
are medians over repeats; ratios are measured back to back in the same run. The last stdout line is one JSON object; details go to experiments/results/.

    python experiments/bench_collision.py --quick
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core, set before numpy loads

import argparse  # noqa: E402
import json  # noqa: E402
import logging  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import graspplan  # noqa: E402
from graspplan.scene.acm import random_configurations  # noqa: E402
from graspplan.scene.pybullet_mirror import PybulletMirror  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENES = ("tabletop_clutter", "shelf", "narrow_bin")
ROBOTS = ("panda_gripper", "panda_barrett")
RESULTS = ROOT / "experiments" / "results"


def _rate(count: int, run, repeats: int) -> tuple[float, float, object]:
    """Median configurations per second of ``run()`` over repeats, by CPU time of this process and
    by wall-clock time, and the last result."""
    cpu, wall = [], []
    result = None
    for _ in range(repeats):
        start_cpu, start_wall = time.process_time(), time.perf_counter()
        result = run()
        cpu.append(time.process_time() - start_cpu)
        wall.append(time.perf_counter() - start_wall)
    return count / statistics.median(cpu), count / statistics.median(wall), result


def bench_one(robot: str, scene_name: str, *, n_batch: int, n_single: int, n_pybullet: int, repeats: int, seed: int) -> dict:
    scene = graspplan.load_scene(ROOT / "envs" / "scenes" / f"{scene_name}.yaml", robot=robot)
    world = scene.collision
    Q = random_configurations(scene.robot, np.random.default_rng(seed), n_batch)
    world.in_collision_batch(Q[:100])  # warm-up (first-call allocations)
    batch_rate, batch_wall, verdict = _rate(n_batch, lambda: world.in_collision_batch(Q), repeats)
    single_rate, single_wall, _ = _rate(n_single, lambda: [world.in_collision(q) for q in Q[:n_single]], repeats)
    Qp = Q[:n_pybullet]
    with PybulletMirror(world) as mirror:
        pair_rate, pair_wall, pair_verdict = _rate(
            n_pybullet, lambda: np.array([mirror.in_collision(q) for q in Qp]), repeats
        )
        engine_rate, engine_wall, engine_verdict = _rate(
            n_pybullet, lambda: np.array([mirror.in_collision_engine(q) for q in Qp]), repeats
        )
    ours = verdict[:n_pybullet]
    # transit-like: random arm, hand held open (a random hand mostly collides with itself)
    Q_open = Q.copy()
    Q_open[:, scene.robot.hand_indices] = scene.hand.expand(scene.hand.preshapes["open"])
    open_rate, _, open_verdict = _rate(n_batch, lambda: world.in_collision_batch(Q_open), repeats)
    return {
        "graspplan_hand_open_cfg_per_s": open_rate,
        "hand_open_colliding_fraction": float(np.mean(open_verdict)),
        "graspplan_batch_cfg_per_s": batch_rate,
        "graspplan_single_cfg_per_s": single_rate,
        "pybullet_pairwise_cfg_per_s": pair_rate,
        "pybullet_engine_cfg_per_s": engine_rate,
        "pybullet_cfg_per_s": max(pair_rate, engine_rate),
        "wall_clock": {
            "graspplan_batch_cfg_per_s": batch_wall,
            "graspplan_single_cfg_per_s": single_wall,
            "pybullet_pairwise_cfg_per_s": pair_wall,
            "pybullet_engine_cfg_per_s": engine_wall,
        },
        "agreement_pairwise": float(np.mean(ours == pair_verdict)),
        "agreement_engine": float(np.mean(ours == engine_verdict)),
        "colliding_fraction": float(np.mean(verdict)),
        "n_configurations": n_batch,
        "n_pybullet": n_pybullet,
    }


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer configurations and repeats (< 60 s)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.ERROR)  # mesh hull warnings are expected here
    if args.quick:
        sizes = dict(n_batch=3000, n_single=300, n_pybullet=200, repeats=3)
    else:
        sizes = dict(n_batch=20000, n_single=2000, n_pybullet=2000, repeats=5)
    rows = {}
    for robot in ROBOTS:
        for scene_name in SCENES:
            key = f"{robot}/{scene_name}"
            rows[key] = bench_one(robot, scene_name, seed=args.seed, **sizes)
            r = rows[key]
            print(
                f"{key:32s} graspplan {r['graspplan_batch_cfg_per_s']:9.0f} cfg/s "
                f"(one at a time {r['graspplan_single_cfg_per_s']:7.0f})  pybullet {r['pybullet_cfg_per_s']:6.0f} "
                f"cfg/s  x{r['graspplan_batch_cfg_per_s'] / r['pybullet_cfg_per_s']:.0f}  "
                f"agreement {min(r['agreement_pairwise'], r['agreement_engine']):.4f}  "
                f"colliding {r['colliding_fraction']:.2f}  hand open {r['graspplan_hand_open_cfg_per_s']:7.0f} cfg/s "
                f"(colliding {r['hand_open_colliding_fraction']:.2f})",
                flush=True,
            )
    summary = {
        "graspplan_cfg_per_s": {k: round(r["graspplan_batch_cfg_per_s"]) for k, r in rows.items()},
        "graspplan_single_cfg_per_s": {k: round(r["graspplan_single_cfg_per_s"]) for k, r in rows.items()},
        "graspplan_hand_open_cfg_per_s": {k: round(r["graspplan_hand_open_cfg_per_s"]) for k, r in rows.items()},
        "pybullet_cfg_per_s": {k: round(r["pybullet_cfg_per_s"]) for k, r in rows.items()},
        "speedup": {k: round(r["graspplan_batch_cfg_per_s"] / r["pybullet_cfg_per_s"], 1) for k, r in rows.items()},
        "agreement": min(min(r["agreement_pairwise"], r["agreement_engine"]) for r in rows.values()),
        "timer": "process CPU time, one thread",
        "quick": args.quick,
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_collision.json").write_text(json.dumps({"summary": summary, "rows": rows}, indent=2))
    print(json.dumps(summary))
    return summary


if __name__ == "__main__":
    main()
