"""Benchmark the hands' grasp synthesis: approach-and-close for every shipped hand, and contact-first
fingertip grasps for the Salisbury-style hand, on the same objects.

Objects: the mug of the tabletop scene, a 6 cm x 10 cm cylinder and a 5 x 6 x 12 cm box (--quick:
the mug only). Per hand (panda_gripper, panda_barrett, panda_allegro, panda_salisbury), a grasp set
is synthesised from the same seeded hypotheses (every pre-shape of the hand but "open"),
keeping grasps that are not in force closure too, in this process on one core; per object:

- ``hypotheses_per_s``: hypotheses evaluated per CPU second (the machine is shared, CPU time is what
  the synthesis itself costs);
- ``fc_fraction``: the share of the hypotheses that became grasps in force closure;
- ``median_epsilon``: the median epsilon_l1 of those grasps.

The same figures for the Salisbury hand's fingertip grasps (:mod:`graspplan.grasps.fingertip`,
contact sets chosen by epsilon, finger IK, collision checks): a hypothesis is a contact set given to
the IK. Figures across objects are pooled: rates are the median over objects, fractions and
epsilons over all hypotheses and grasps together.

Last stdout line: one JSON object ``{"hands": {name: {hypotheses_per_s, fc_fraction,
median_epsilon}}, "fingertip": {fc_fraction, median_epsilon, hypotheses_per_s}, ...}``; per object
details go to experiments/results/bench_hands.json.

    python experiments/bench_hands.py --quick
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import trimesh

from graspplan.grasps import ObjectModel, SynthesisParams, build_grasp_set
from graspplan.grasps.fingertip import FingertipParams, fingertip_grasp_set
from graspplan.robot import load_robot
from graspplan.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).resolve().parent / "results"
HANDS = ("panda_gripper", "panda_barrett", "panda_allegro", "panda_salisbury")
FINGERTIP_HAND = "panda_salisbury"


def objects(quick: bool) -> dict[str, ObjectModel]:
    """The benchmark objects, object frame, with the mug's friction."""
    mug = load_scene(ROOT / "envs" / "scenes" / "tabletop_clutter.yaml").target
    out = {"mug": ObjectModel.from_scene_object(mug)}
    if not quick:
        for name, mesh in (("cylinder", trimesh.creation.cylinder(radius=0.03, height=0.1, sections=48)),
                           ("box", trimesh.creation.box(extents=[0.05, 0.06, 0.12]))):
            out[name] = ObjectModel.from_mesh(mesh, friction=mug.friction, torsional_friction=mug.torsional_friction)
    return out


def summary(rows: list[dict]) -> dict:
    """Pooled figures of per-object rows (hypotheses, fc, epsilons, rate)."""
    hypotheses = sum(r["hypotheses"] for r in rows)
    epsilons = [e for r in rows for e in r["epsilons"]]
    return {
        "hypotheses_per_s": statistics.median(r["hypotheses_per_s"] for r in rows),
        "fc_fraction": sum(r["fc"] for r in rows) / hypotheses if hypotheses else 0.0,
        "median_epsilon": float(np.median(epsilons)) if epsilons else 0.0,
    }


def approach_and_close(robot, obj: ObjectModel, hypotheses: int) -> dict:
    params = SynthesisParams(seed=0, max_hypotheses=hypotheses, require_force_closure=False)
    cpu = time.process_time()
    grasps = build_grasp_set(robot, obj, params, workers=1)
    seconds = time.process_time() - cpu
    fc = grasps.force_closure
    return {"hypotheses": grasps.n_hypotheses, "grasps": len(grasps), "fc": int(fc.sum()),
            "epsilons": grasps.epsilon_l1[fc].tolist(), "hypotheses_per_s": grasps.n_hypotheses / seconds,
            "rejections": dict(grasps.rejections)}


def fingertip(robot, obj: ObjectModel, contact_sets: int) -> dict:
    params = FingertipParams(seed=0, keep=contact_sets, friction=obj.friction)
    cpu = time.process_time()
    grasps = fingertip_grasp_set(robot, obj, params)
    seconds = time.process_time() - cpu
    fc = grasps.force_closure
    return {"hypotheses": grasps.n_hypotheses, "grasps": len(grasps), "fc": int(fc.sum()),
            "epsilons": grasps.epsilon_l1[fc].tolist(), "hypotheses_per_s": grasps.n_hypotheses / seconds,
            "rejections": dict(grasps.rejections)}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the mug only, fewer hypotheses (under a minute)")
    args = parser.parse_args(argv)
    hypotheses = 24 if args.quick else 256
    contact_sets = 12 if args.quick else 40
    objs = objects(args.quick)
    details: dict = {"hands": {}, "fingertip": {}}
    for name in HANDS:
        robot = load_robot(name)
        details["hands"][name] = {label: approach_and_close(robot, obj, hypotheses) for label, obj in objs.items()}
        print(f"{name}: " + ", ".join(f"{label} {r['fc']}/{r['hypotheses']} in force closure, "
                                      f"{r['hypotheses_per_s']:.1f} hyp/s" for label, r in details["hands"][name].items()),
              file=sys.stderr)
    robot = load_robot(FINGERTIP_HAND)
    details["fingertip"] = {label: fingertip(robot, obj, contact_sets) for label, obj in objs.items()}
    figures = {
        "hands": {name: summary(list(rows.values())) for name, rows in details["hands"].items()},
        "fingertip": summary(list(details["fingertip"].values())),
        "fingertip_hand": FINGERTIP_HAND,
        "objects": list(objs),
        "hypotheses_per_object": hypotheses,
        "contact_sets_per_object": contact_sets,
        "quick": args.quick,
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_hands.json").write_text(json.dumps({"figures": figures, "details": details}, indent=1))
    print(json.dumps(figures))
    return figures


if __name__ == "__main__":
    main()
