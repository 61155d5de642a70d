"""``graspplan replay plan.json --out replay.html``: the browser replay of a written plan."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "replay",
        help="write the browser replay (static meshcat HTML) of a plan.json",
        description="Rebuild the scene a plan.json was planned in and write a self-contained HTML page that "
        "animates the robot along the timed trajectory (the object follows the hand once grasped) with the "
        "contacts and friction cones at the grasp, and, when the plan has a physics verdict, the start of each "
        "hold test marked; it opens offline, no server needed. Exit status: 0 written, "
        "2 bad input (missing or malformed plan, a plan without a trajectory).",
    )
    parser.add_argument("plan", metavar="plan.json", help="a plan written by graspplan run")
    parser.add_argument("--out", required=True, metavar="replay.html", help="HTML file to write")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from graspplan.experiment.quiet import fd_silenced, quiet_cli

    quiet_cli()
    from graspplan.experiment.outputs import load_plan_scene, read_plan, write_replay

    plan = read_plan(args.plan)
    with fd_silenced(1):
        scene = load_plan_scene(plan)
        path = write_replay(scene, plan.result, args.out, plan.physics)
    print(f"wrote {path}")
    return 0
