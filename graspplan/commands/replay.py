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
        "hold test marked; it opens offline, no server needed. The plan is checked first: its numbers, and that "
        "its scene and robot are still the ones it was made with (content hashes). Exit status: 0 written, 2 bad "
        "input (a missing, malformed or edited plan, one of another or a changed scene, a plan without a "
        "trajectory, an unusable --out), 130 / 143 interrupted.",
    )
    parser.add_argument("plan", metavar="plan.json", help="a plan written by graspplan run")
    parser.add_argument("--out", required=True, metavar="replay.html", help="HTML file to write")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from graspplan.atomic import output_file
    from graspplan.experiment.outputs import load_plan_scene, read_plan, write_replay
    from graspplan.experiment.quiet import fd_silenced

    with output_file(args.out, inputs=[args.plan]) as tmp:
        plan = read_plan(args.plan)
        with fd_silenced(1):
            scene = load_plan_scene(plan)
            write_replay(scene, plan.result, tmp, plan.physics)
    print(f"wrote {args.out}")
    return 0
