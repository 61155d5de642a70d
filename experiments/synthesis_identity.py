"""Check that grasp synthesis gives the same grasp sets as a reference version of the code, bit for bit.

A speed-up of synthesis must not change a single grasp: this script synthesises grasp sets for every
shipped hand on the mug of the tabletop scene and on the targets of the scene files given with
``--scene`` (e.g. a generated development-split scene), writes each set to ``--out`` (GraspSet .npz)
with the CPU seconds it took, and, with ``--against DIR`` (the output of a run of the reference
code, e.g. main's interpreter running this same file), compares every field of every set with the
reference's exactly (``GraspSet.equals``: same grasps in the same order, same contacts, epsilons and
rejection counts) and reports the CPU-time ratio reference / this run per set.

Two parameter sets per (hand, object): ``default``, the planners' default grasp set (force-closure
grasps only), and ``all``, the first 256 seeded hypotheses keeping grasps not in force closure too
(``experiments/bench_hands.py``'s), so grasps outside force closure are compared as well.
``--quick``: the ``all`` parameters with 48 hypotheses, mug only.

Last stdout line: one JSON object ``{"identical": bool or null (nothing compared), "compared": n,
"mismatches": [names], "cpu_s": {name: s}, "cpu_ratio_reference_over_this": {name: r}}``.

    python experiments/synthesis_identity.py --out /tmp/ref            # with the reference code
    python experiments/synthesis_identity.py --out /tmp/new --against /tmp/ref
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from graspplan.grasps import GraspSet, ObjectModel, SynthesisParams, build_grasp_set
from graspplan.robot import load_robot
from graspplan.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
HANDS = ("panda_gripper", "panda_barrett", "panda_allegro", "panda_salisbury", "ur5_barrett")


def parameter_sets(quick: bool) -> dict[str, SynthesisParams]:
    if quick:
        return {"all48": SynthesisParams(seed=0, max_hypotheses=48, require_force_closure=False)}
    return {"default": SynthesisParams(), "all": SynthesisParams(seed=0, max_hypotheses=256,
                                                                 require_force_closure=False)}


def objects(scenes: list[Path]) -> dict[str, ObjectModel]:
    """The mug of the tabletop scene and each given scene's target, on their supports."""
    out = {"mug": ObjectModel.from_scene_object(load_scene(ROOT / "envs" / "scenes" / "tabletop_clutter.yaml").target)}
    for path in scenes:
        out[Path(path).stem] = ObjectModel.from_scene_object(load_scene(path).target)
    return out


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="folder for this run's grasp sets")
    parser.add_argument("--against", type=Path, help="folder of a reference run to compare with")
    parser.add_argument("--scene", type=Path, action="append", default=[], help="a scene whose target to add")
    parser.add_argument("--hand", action="append", choices=HANDS, help="only these robots (default: all)")
    parser.add_argument("--params", action="append", choices=("default", "all"),
                        help="only these parameter sets (default: both)")
    parser.add_argument("--quick", action="store_true", help="48 hypotheses on the mug only")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    objs = objects([] if args.quick else args.scene)
    cpu_s: dict[str, float] = {}
    for robot_name in args.hand or HANDS:
        robot = load_robot(robot_name)
        for label, obj in objs.items():
            for params_name, params in parameter_sets(args.quick).items():
                if args.params and not args.quick and params_name not in args.params:
                    continue
                name = f"{robot_name}__{label}__{params_name}"
                start = time.process_time()
                grasps = build_grasp_set(robot, obj, params, workers=1)
                cpu_s[name] = time.process_time() - start
                grasps.save_npz(args.out / f"{name}.npz")
                (args.out / "cpu_s.json").write_text(json.dumps(cpu_s, indent=1))  # so far
                print(f"{name}: {len(grasps)} grasps of {grasps.n_hypotheses} in {cpu_s[name]:.1f} s CPU",
                      file=sys.stderr)
    figures: dict = {"identical": None, "compared": 0, "mismatches": [], "cpu_s": cpu_s,
                     "cpu_ratio_reference_over_this": {}}
    if args.against is not None:
        timed = args.against / "cpu_s.json"
        reference_cpu = json.loads(timed.read_text()) if timed.exists() else {}
        for name in cpu_s:  # what this run made; the reference may hold more
            reference = GraspSet.load_npz(args.against / f"{name}.npz")
            if not GraspSet.load_npz(args.out / f"{name}.npz").equals(reference):
                figures["mismatches"].append(name)
            figures["compared"] += 1
            if name in reference_cpu:
                figures["cpu_ratio_reference_over_this"][name] = reference_cpu[name] / cpu_s[name]
        figures["identical"] = not figures["mismatches"]
    print(json.dumps(figures))
    return figures


if __name__ == "__main__":
    main()
