"""``graspplan validate plan.json``: does the planned grasp hold in physics?"""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "validate",
        help="run a plan.json in physics (pybullet or MuJoCo) and judge strictly whether the grasp holds",
        description="Run the plan's timed trajectory in physics at 240 Hz: the arm with torque-limited position "
        "control, the hand following the plan's own finger motion and squeezing once its fingers meet the "
        "object with the efforts the plan's finger forces take (its grasp's actuator_efforts; --squeeze limits: "
        "with its actuators' effort limits). The plan fails on a penetration (deeper than 1 mm) before "
        "anything moves or at the grasp, on a push of the object (over 5 mm or 5 deg) before the hand closes, "
        "or when the object leaves its pose in the palm by more than 1 cm / 10 deg while lifted and held for 2 "
        "s (lift_hold) or by more than 2 cm / 15 deg under gravity along each of the six world directions "
        "(gravity_6dir); shake and transport are reported beside. --trials N reruns it N - 1 times with the "
        "object perturbed (pose +-5 mm / +-5 deg, friction x0.7-1.0, mass x1.0-1.5) for a robust hold rate. "
        "The verdict is printed and stored in the plan file (its 'physics' key), which is checked in full "
        "first: its numbers, and that its scene and robot are the ones it was made with (content hashes); a plan "
        "that fails the checks is left as it is. Exit status: 0 the grasp holds, 1 it does not (the reason on "
        "stderr), 2 bad input, 130 / 143 interrupted.",
    )
    parser.add_argument("plan", metavar="plan.json", help="a plan written by graspplan run")
    parser.add_argument("--engine", default="pybullet", help="physics engine: pybullet (default) or mujoco")
    parser.add_argument("--trials", type=int, default=1, metavar="N",
                        help="runs: the nominal one and N - 1 perturbed, drawn from --seed (default 1)")
    parser.add_argument("--squeeze", choices=("plan", "limits"), default="plan",
                        help="hand squeeze effort: the plan's finger-force efforts (default; the limits for a plan "
                        "without them) or the actuators' effort limits")
    parser.add_argument("--seed", type=int, metavar="S", help="seed of the perturbations (default: the plan's seed)")
    parser.add_argument("--write", action=argparse.BooleanOptionalAction, default=True,
                        help="store the verdict in plan.json (default: yes)")
    parser.set_defaults(func=run)


def verdict_lines(verdict) -> list[str]:
    """The verdict as the CLI prints it: a summary line, then one line per hold test and the trials."""
    lines = [f"physics ({verdict.engine}): {verdict.reason}"]
    lines.append(f"  push before closing {verdict.push_m * 1000:.1f} mm / {verdict.push_deg:.1f} deg, penetration "
                 + (f"{verdict.penetration_m * 1000:.1f} mm ({verdict.penetration})" if verdict.penetration else "none")
                 + f", object lifted {verdict.lift_height_m * 1000:.0f} mm with the palm rising "
                 f"{verdict.palm_lift_m * 1000:.0f} mm")
    for test in verdict.tests:
        status = "held" if test.held else ("not run" if not test.ran else "FAILED")
        parts = f" ({test.parts_held}/{test.parts})" if test.parts > 1 else ""
        worst = (f": worst slip {test.worst_slip_m * 1000:.1f} mm, rotation {test.worst_rotation_deg:.1f} deg"
                 if test.ran else "")
        why = "" if test.held else f" - {test.reason}"
        lines.append(f"  {test.name} {status}{parts}{worst}{why}")
    if verdict.trials:
        lines.append(f"  robust: {sum(t.held for t in verdict.trials)} of {len(verdict.trials)} perturbed trials held "
                     f"({verdict.robust_hold_rate:.0%})")
    return lines


def run(args: argparse.Namespace) -> int:
    import dataclasses

    from graspplan.atomic import output_file, output_lock
    from graspplan.errors import InputError, PlanningError
    from graspplan.experiment.config import ExperimentConfig, PhysicsConfig
    from graspplan.experiment.outputs import load_plan_scene, plan_json, read_plan, validate_plan
    from graspplan.experiment.quiet import fd_silenced
    from graspplan.schema import check_input_file, check_value
    from graspplan.sim.engines import check_engine

    check_engine(args.engine, field="--engine")
    if args.trials < 1:
        raise InputError(f"must be >= 1 (got {args.trials})", field="--trials")
    check_value(PhysicsConfig, "trials", args.trials, "--trials")  # and at most MAX_TRIALS
    if args.seed is not None and args.seed < 0:
        raise InputError(f"must be >= 0 (got {args.seed})", field="--seed")
    if args.seed is not None:
        check_value(ExperimentConfig, "seed", args.seed, "--seed")  # and within 32 bits
    path = check_input_file(args.plan).resolve()
    with output_lock(path.parent, "plan.json"):  # the lock a `graspplan run` into the plan's directory holds
        plan = read_plan(path)
        timing = _plan_timing(plan)
        result = plan.result if args.seed is None else dataclasses.replace(plan.result, seed=args.seed)
        with fd_silenced(1):
            scene = load_plan_scene(plan)  # the whole plan is checked before anything is simulated
            verdict = validate_plan(scene, result, engine=args.engine, trials=args.trials, timing=timing,
                                    squeeze=args.squeeze, source=plan.path)
        if args.write:
            with output_file(path, field="plan.json") as tmp:
                tmp.write_text(plan_json(dataclasses.replace(plan, physics=verdict)), encoding="utf-8")
    print("\n".join(verdict_lines(verdict)))
    if not verdict.success:
        raise PlanningError(f"the grasp does not hold: {verdict.reason}")
    return 0


def _plan_timing(plan):
    """The timing settings the plan was timed with (its config's), or None without a config file."""
    from graspplan.experiment.config import load_config

    if plan.config is None or not plan.config.is_file():
        return None
    return load_config(plan.config).timing
