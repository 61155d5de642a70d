"""Benchmark collision checking: configurations checked per second, graspplan (fcl) vs pybullet.

For each robot (Panda + parallel gripper, Panda + three-finger hand) in each shipped scene, two
sets of seeded configurations (arm uniform within its limits, hand coordinates uniform, couplings
kept): ``random`` ones, and ``free`` ones (random ones that are collision-free, where a sampling
planner spends most of its checks). Each is checked completely (robot against the scene and the
target, plus self-collision under the allowed-collision matrix), on the same configurations and
the same geometry, in the same process:

- graspplan: ``CollisionWorld.in_collision_batch`` (compiled forward kinematics and broad phase,
  fcl narrow phase, early exit per configuration), and ``in_collision`` one configuration at a
  time in a loop (the call IK filters, goal checks and OMPL's own validity checks make);
- pybullet, the way its users check a robot (:class:`PybulletScene`): the robot's assembled URDF
  loaded once with the scene's objects in a DIRECT client, the allowed link pairs switched off
  once with ``setCollisionFilterPair``; per configuration ``resetJointState`` for every joint,
  one ``performCollisionDetection`` and ``getContactPoints``;
- pybullet on graspplan's own shapes and pairs (:class:`graspplan.scene.pybullet_mirror.PybulletMirror`,
  one body per shape moved one by one, ``getClosestPoints`` pair by pair): slow (timed once, on
  fewer configurations), but the same geometry and pairs decided by another engine, for the
  agreement figure.

Rates are per second of this process's CPU time on one thread (single-threaded BLAS), so the
figures are for one core even on a shared machine; medians over repeats. Last stdout line: one
JSON object with ``graspplan_single_cfg_per_s``, ``graspplan_cfg_per_s`` (batch),
``pybullet_cfg_per_s`` (the ordinary way) and ``pybullet_mirror_cfg_per_s``, each per
robot/scene with ``free`` and ``random`` figures, and ``agreement``: the smallest fraction of
configurations on which graspplan's verdict equals the mirror's and the ordinary check's, and the
largest gap (by the mirror, no margins) between the shapes of a configuration where the ordinary
check disagrees; ``startup_cold_cpu_s`` and ``startup_warm_cpu_s``: the CPU seconds (user +
system, the child process) of the README's main command run with a fresh numba cache directory
(``NUMBA_CACHE_DIR``: every kernel compiled) and then again with that cache (kernels loaded), the
other caches (``GRASPPLAN_CACHE``: URDFs, collision matrices, grasp sets) as the environment has
them. Details go to experiments/results/bench_collision.json.

    python experiments/bench_collision.py --quick
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core, set before numpy loads

import argparse  # noqa: E402
import json  # noqa: E402
import logging  # noqa: E402
import resource  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import graspplan  # noqa: E402
from graspplan.scene.acm import random_configurations  # noqa: E402
from graspplan.scene.geometry import object_shape  # noqa: E402
from graspplan.scene.pybullet_mirror import PybulletMirror, collision_shape, pybullet_pose  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENES = ("tabletop_clutter", "shelf", "narrow_bin")
ROBOTS = ("panda_gripper", "panda_barrett")
RESULTS = ROOT / "experiments" / "results"
SETS = ("free", "random")
MAIN_COMMAND = ("run", "configs/tabletop_barrett.yaml")  # the README's main command (its --out a temporary one)


class PybulletScene:
    """The ordinary pybullet collision check of a robot in a scene (see the module docstring).

    The robot is loaded from ``robot.urdf_path`` at its base pose (fixed base, self-collision on),
    the obstacles and the target as static bodies of the scene's geometry. Link pairs the
    allowed-collision matrix allows (adjacent links included) are filtered out once. Bullet keeps
    its collision margin on the links it loads from a URDF (``changeDynamics`` does not reach
    them), so it reports contacts between shapes up to about 2 mm apart that fcl finds free.
    """

    def __init__(self, scene):
        import pybullet

        self._p = pybullet
        self.client = pybullet.connect(pybullet.DIRECT)
        robot, cid = scene.robot, self.client
        position, orientation = pybullet_pose(robot.T_world_base)
        self.body = pybullet.loadURDF(str(robot.urdf_path), position, orientation, useFixedBase=True,
                                      flags=pybullet.URDF_USE_SELF_COLLISION, physicsClientId=cid)
        link_of = {pybullet.getBodyInfo(self.body, physicsClientId=cid)[0].decode(): -1}
        joint_of = {}
        for i in range(pybullet.getNumJoints(self.body, physicsClientId=cid)):
            info = pybullet.getJointInfo(self.body, i, physicsClientId=cid)
            link_of[info[12].decode()] = i
            joint_of[info[1].decode()] = i
        self.joints = [joint_of[name] for name in robot.joint_names]
        for pair in scene.collision.acm.reasons:
            a, b = sorted(pair)
            if a in link_of and b in link_of:
                pybullet.setCollisionFilterPair(self.body, self.body, link_of[a], link_of[b], 0, physicsClientId=cid)
        for obj in (*scene.obstacles, scene.target):
            kind, params = object_shape(obj)
            shape = collision_shape(pybullet, cid, kind, params, obj.mesh)
            position, orientation = pybullet_pose(obj.T_world_obj)
            pybullet.createMultiBody(0.0, shape, -1, position, orientation, physicsClientId=cid)

    def in_collision(self, q: np.ndarray) -> bool:
        """pybullet's verdict at q (n_dof,): any contact at negative distance."""
        p, body, cid = self._p, self.body, self.client
        for joint, value in zip(self.joints, q.tolist()):
            p.resetJointState(body, joint, value, physicsClientId=cid)
        p.performCollisionDetection(physicsClientId=cid)
        return any(point[8] < 0.0 for point in p.getContactPoints(physicsClientId=cid))

    def close(self) -> None:
        self._p.disconnect(physicsClientId=self.client)

    def __enter__(self) -> PybulletScene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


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


def free_configurations(scene, rng: np.random.Generator, m: int) -> np.ndarray:
    """(m, n_dof) random configurations that the world finds collision-free (drawn in batches)."""
    found = []
    while sum(len(f) for f in found) < m:
        Q = random_configurations(scene.robot, rng, 4 * m)
        found.append(Q[~scene.collision.in_collision_batch(Q)])
    return np.vstack(found)[:m]


def bench_set(scene, Q: np.ndarray, mirror, ordinary, *, n_single: int, n_pybullet: int, n_mirror: int,
              repeats: int) -> dict:
    world = scene.collision
    batch_rate, batch_wall, verdict = _rate(len(Q), lambda: world.in_collision_batch(Q), repeats)
    single_rate, single_wall, _ = _rate(n_single, lambda: [world.in_collision(q) for q in Q[:n_single]], repeats)
    Qp, Qm = Q[:n_pybullet], Q[:n_mirror]
    ordinary_rate, ordinary_wall, ordinary_verdict = _rate(
        n_pybullet, lambda: np.array([ordinary.in_collision(q) for q in Qp]), repeats)
    mirror_rate, mirror_wall, mirror_verdict = _rate(
        n_mirror, lambda: np.array([mirror.in_collision(q) for q in Qm]), 1)
    # how far apart (pybullet on the same shapes, no margin) the shapes are where the ordinary
    # check disagrees: within Bullet's margins, or a real difference
    disagree = np.flatnonzero(verdict[:n_pybullet] != ordinary_verdict)
    gaps = [abs(mirror.min_distance(Qp[i], 0.01)) for i in disagree]
    return {
        "graspplan_cfg_per_s": batch_rate,
        "graspplan_single_cfg_per_s": single_rate,
        "pybullet_cfg_per_s": ordinary_rate,
        "pybullet_mirror_cfg_per_s": mirror_rate,
        "wall_clock": {
            "graspplan_cfg_per_s": batch_wall,
            "graspplan_single_cfg_per_s": single_wall,
            "pybullet_cfg_per_s": ordinary_wall,
            "pybullet_mirror_cfg_per_s": mirror_wall,
        },
        "agreement_pybullet": float(np.mean(verdict[:n_pybullet] == ordinary_verdict)),
        "agreement_pybullet_mirror": float(np.mean(verdict[:n_mirror] == mirror_verdict)),
        "pybullet_disagreement_max_gap_mm": 1000.0 * max(gaps, default=0.0),
        "colliding_fraction": float(np.mean(verdict)),
        "n_configurations": len(Q),
        "n_single": n_single,
        "n_pybullet": n_pybullet,
        "n_mirror": n_mirror,
    }


def bench_one(robot: str, scene_name: str, *, n_batch: int, seed: int, **sizes) -> dict:
    scene = graspplan.load_scene(ROOT / "envs" / "scenes" / f"{scene_name}.yaml", robot=robot)
    world = scene.collision
    rng = np.random.default_rng(seed)
    configurations = {"random": random_configurations(scene.robot, rng, n_batch),
                      "free": free_configurations(scene, rng, n_batch)}
    world.in_collision_batch(configurations["random"][:100])  # warm-up (first-call allocations)
    with PybulletMirror(world) as mirror, PybulletScene(scene) as ordinary:
        return {name: bench_set(scene, configurations[name], mirror, ordinary, **sizes) for name in SETS}


def startup_cpu_s() -> tuple[float, float]:
    """CPU seconds of the main command with a fresh numba cache (cold), then with that cache (warm)."""
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba")}
        cpu = []
        for run in ("cold", "warm"):
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            subprocess.run([sys.executable, "-m", "graspplan.cli", *MAIN_COMMAND, "--out", str(Path(tmp) / run)],
                           cwd=ROOT, env=env, check=True, stdout=subprocess.DEVNULL)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return cpu[0], cpu[1]


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer configurations and repeats (< 60 s)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-startup", action="store_true", help="skip the main command's start-up cost")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.ERROR)  # mesh hull warnings are expected here
    if args.quick:
        sizes = dict(n_batch=3000, n_single=1000, n_pybullet=1000, n_mirror=100, repeats=3)
    else:
        sizes = dict(n_batch=20000, n_single=5000, n_pybullet=5000, n_mirror=2000, repeats=5)
    rows = {}
    for robot in ROBOTS:
        for scene_name in SCENES:
            key = f"{robot}/{scene_name}"
            rows[key] = bench_one(robot, scene_name, seed=args.seed, **sizes)
            for name in SETS:
                r = rows[key][name]
                print(
                    f"{key:32s} {name:6s} graspplan batch {r['graspplan_cfg_per_s']:8.0f} cfg/s, one at a time "
                    f"{r['graspplan_single_cfg_per_s']:7.0f}  pybullet {r['pybullet_cfg_per_s']:6.0f}  "
                    f"mirror {r['pybullet_mirror_cfg_per_s']:5.0f}  agreement {r['agreement_pybullet']:.4f} "
                    f"(gaps <= {r['pybullet_disagreement_max_gap_mm']:.1f} mm) / mirror {r['agreement_pybullet_mirror']:.4f}"
                    f"  colliding {r['colliding_fraction']:.2f}",
                    flush=True,
                )

    def figure(name: str) -> dict:
        return {k: {s: round(r[s][name]) for s in SETS} for k, r in rows.items()}

    summary = {
        "graspplan_single_cfg_per_s": figure("graspplan_single_cfg_per_s"),
        "graspplan_cfg_per_s": figure("graspplan_cfg_per_s"),
        "pybullet_cfg_per_s": figure("pybullet_cfg_per_s"),
        "pybullet_mirror_cfg_per_s": figure("pybullet_mirror_cfg_per_s"),
        "single_vs_pybullet": {
            k: {s: round(r[s]["graspplan_single_cfg_per_s"] / r[s]["pybullet_cfg_per_s"], 2) for s in SETS}
            for k, r in rows.items()
        },
        "batch_vs_pybullet": {
            k: {s: round(r[s]["graspplan_cfg_per_s"] / r[s]["pybullet_cfg_per_s"], 2) for s in SETS}
            for k, r in rows.items()
        },
        "agreement": {
            "pybullet_mirror": min(r[s]["agreement_pybullet_mirror"] for r in rows.values() for s in SETS),
            "pybullet": min(r[s]["agreement_pybullet"] for r in rows.values() for s in SETS),
            "pybullet_disagreement_max_gap_mm": round(
                max(r[s]["pybullet_disagreement_max_gap_mm"] for r in rows.values() for s in SETS), 2),
        },
        "timer": "process CPU time, one thread",
        "quick": args.quick,
    }
    if not args.no_startup:
        cold, warm = startup_cpu_s()
        summary["startup_cold_cpu_s"], summary["startup_warm_cpu_s"] = round(cold, 2), round(warm, 2)
        print(f"main command: {cold:.1f} s CPU with a fresh numba cache, {warm:.1f} s with it", flush=True)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_collision.json").write_text(json.dumps({"summary": summary, "rows": rows}, indent=2))
    print(json.dumps(summary))
    return summary


if __name__ == "__main__":
    main()
