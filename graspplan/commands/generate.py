"""``graspplan generate FAMILY --seed S --out DIR``: write generated scene files."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "generate",
        help="generate scenes of a family (tabletop, shelf, bin, wall) from the object pools",
        description="Generate scenes of FAMILY (tabletop, shelf, bin or wall) from a seed, with objects drawn from "
        "one split of the object pools (development: pybullet_data's random shapes 000-499 and primitives; "
        "evaluation: random shapes 500-999 and the named meshes) and scaled so that the robot's hand can grasp "
        "them, and write each as an ordinary scene file DIR/<family>_<split>_<seed>.yaml (see "
        "graspplan/scene/schema.py; open and edit it freely). The same family, seed, split and robot always give "
        "the same scene. Exit status: 0 written, 2 bad input (unknown family, split, robot or pool entry, a seed "
        "that is not an integer, a hand no object fits).",
    )
    parser.add_argument("family", metavar="FAMILY", help="tabletop, shelf, bin or wall")
    parser.add_argument("--seed", required=True, metavar="S", help="seed of the first scene (integer >= 0)")
    parser.add_argument("--count", default="1", metavar="N", help="scenes to write, seeds S .. S+N-1 (default 1)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    parser.add_argument("--robot", default="panda_gripper",
                        help="robot whose hand the objects are scaled for, named in the scene (default panda_gripper)")
    parser.add_argument("--split", default="development", help="development (default) or evaluation")
    parser.add_argument("--target", metavar="ENTRY", help="pool entry id of the target, e.g. random_urdfs/042")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from graspplan.experiment.quiet import quiet_cli

    quiet_cli()
    from rich.console import Console

    from graspplan.errors import InputError, RobotError
    from graspplan.robot import load_robot
    from graspplan.scene.generate import check_family, check_seed, generate_scene, write_scene
    from graspplan.scene.pools import check_split, get_entry

    family = check_family(args.family, field="FAMILY")
    first = check_seed(args.seed, field="--seed")
    count = check_seed(args.count, field="--count")
    if count < 1:
        raise InputError(f"expected an integer >= 1, got {args.count!r}", field="--count")
    split = check_split(args.split, field="--split")
    if args.target is not None:
        get_entry(args.target, split, field="--target")
    try:
        load_robot(args.robot)
    except RobotError as exc:
        raise RobotError(exc.message, source=exc.source, field=exc.field or "--robot") from None
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a directory", source=out, field="--out")
    console = Console(highlight=False, soft_wrap=True)
    for seed in range(first, first + count):
        scene = generate_scene(family, seed, robot=args.robot, split=split, target=args.target)
        path = write_scene(scene, out / f"{scene.name}.yaml")
        others = sum(o.role == "object" for o in scene.obstacles)
        console.print(f"{path}: target {scene.target.name} ({scene.target.entry}), {others} other objects")
    return 0
