"""``graspplan validate plan.json``: does the planned grasp hold in physics (pybullet)?"""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "validate",
        help="replay a plan.json in pybullet physics and judge whether the grasp holds",
        description="Replay the plan's timed trajectory with torque-bounded position control at 240 Hz, close "
        "the hand, lift and hold for 2 s; the grasp holds when the object rises with the hand and slips less than "
        "1 cm. The verdict is printed and stored in the plan file (its 'physics' key), which is checked in full "
        "first: its numbers, and that its scene and robot are the ones it was made with (content hashes); a plan "
        "that fails the checks is left as it is. Exit status: 0 the grasp holds, 1 it does not (the reason on "
        "stderr), 2 bad input, 130 / 143 interrupted.",
    )
    parser.add_argument("plan", metavar="plan.json", help="a plan written by graspplan run")
    parser.add_argument("--write", action=argparse.BooleanOptionalAction, default=True,
                        help="store the verdict in plan.json (default: yes)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import dataclasses

    from graspplan.atomic import output_file, output_lock
    from graspplan.errors import PlanningError
    from graspplan.experiment.outputs import load_plan_scene, plan_json, read_plan, validate_plan
    from graspplan.experiment.quiet import fd_silenced
    from graspplan.schema import check_input_file

    path = check_input_file(args.plan).resolve()
    with output_lock(path.parent, "plan.json"):  # the lock a `graspplan run` into the plan's directory holds
        plan = read_plan(path)
        with fd_silenced(1):
            scene = load_plan_scene(plan)  # the whole plan is checked before anything is simulated
            verdict = validate_plan(scene, plan.result)
        if args.write:
            with output_file(path, field="plan.json") as tmp:
                tmp.write_text(plan_json(dataclasses.replace(plan, physics=verdict)), encoding="utf-8")
    print(f"physics: {verdict.reason}: slip {verdict.slip_m * 1000:.1f} mm, object lifted "
          f"{verdict.lift_height_m * 1000:.0f} mm with the palm rising {verdict.palm_lift_m * 1000:.0f} mm, "
          f"{verdict.n_contacts} contacts on {verdict.n_touching_links} links")
    if not verdict.success:
        raise PlanningError(f"the grasp does not hold: {verdict.reason}")
    return 0
