"""``graspplan robot setup`` (a robot spec proposed from URDFs) and ``graspplan robot check SPEC``."""

from __future__ import annotations

import argparse
import math


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "robot",
        help="set up a robot spec from your own URDFs, or check one",
        description="Robot specs (envs/robots/*.yaml) say which URDF joints form the arm and the hand, the tool "
        "frames, acceleration limits, hand actuators, fingers and pre-shapes. 'setup' proposes one from an arm URDF "
        "(and a hand URDF); 'check' reports what to know about one before planning with it.",
    )
    actions = parser.add_subparsers(dest="action", required=True, metavar="ACTION")

    setup = actions.add_parser(
        "setup",
        help="write a commented robot spec proposed from an arm URDF and a hand URDF",
        description="Propose every field of a robot spec from the URDFs, the way MoveIt's Setup Assistant proposes "
        "a MoveIt configuration: the arm joints from the root to the tip link, joint and velocity limits from the "
        "URDF, acceleration limits from a datasheet table of common arms (Panda, UR3/5/10 and e-series, Kinova "
        "Gen3, KUKA iiwa) or a conservative default, hand actuators from the hand's joints and <mimic> tags, "
        "fingers and their closing senses, pre-shapes from the joint ranges, a tcp between the fingertips, a free "
        "home pose; the allowed-collision matrix is computed and cached. Each value carries a comment; edit the "
        "file, then run 'graspplan robot check' on it. A URDF is a file, PACKAGE:PATH inside an installed Python "
        "package (pybullet_data:franka_panda/panda.urdf) or DISTRIBUTION:PATH among an installed distribution's "
        "files (example-robot-data:cmeel.prefix/share/example-robot-data/robots/...). Exit status: 0 written, 2 bad "
        "input (a URDF that does not parse, an unknown tip or mount link, no movable joint, an existing file "
        "without --force).",
    )
    setup.add_argument("arm", metavar="ARM_URDF", help="the arm URDF (file, PACKAGE:PATH or DISTRIBUTION:PATH)")
    setup.add_argument("--tip", required=True, metavar="LINK", help="the arm's last link (its flange)")
    setup.add_argument("--out", required=True, metavar="SPEC.yaml", help="the robot spec to write")
    setup.add_argument("--hand", metavar="HAND_URDF",
                       help="a hand URDF to mount (default: the arm URDF's own hand below the tip)")
    setup.add_argument("--mount-link", metavar="LINK", help="the arm link the hand is mounted on (default: the tip)")
    setup.add_argument("--mount-xyz", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("X", "Y", "Z"),
                       help="the hand's root link in the mount link [m]")
    setup.add_argument("--mount-rpy", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("R", "P", "Y"),
                       help="the hand's root link orientation in the mount link (URDF roll, pitch, yaw) [rad]")
    setup.add_argument("--remove-links", nargs="+", metavar="LINK",
                       help="arm links to remove with the mount (default: the arm's own end effector below the "
                       "mount link)")
    setup.add_argument("--name", help="the robot's name (default: the spec file's name)")
    setup.add_argument("--arm-model", help="take the acceleration limits of this datasheet entry (default: recognised "
                       "from the URDF's robot name)")
    setup.add_argument("--seed", type=int, default=0, help="seed of the home pose search (integer >= 0)")
    setup.add_argument("--force", action="store_true", help="overwrite an existing spec file")
    setup.set_defaults(func=run_setup)

    check = actions.add_parser(
        "check",
        help="report what to know about a robot spec, and draw it at home",
        description="Load a robot spec and report its degrees of freedom, forward kinematics against pybullet over "
        "random configurations, the share of random arm configurations in self-collision and the link pairs behind "
        "it (and of random hand configurations), "
        "whether the home configuration is free, inverse kinematics over reachable poses in front of the robot, "
        "the hand's aperture per pre-shape; write a page showing the robot at home with its tool frames. "
        "Exit status: 0 no problem found, 1 problems found (listed), 2 a spec that does not load.",
    )
    check.add_argument("spec", metavar="SPEC", help="a robot spec .yaml file or a shipped robot's name")
    check.add_argument("--out", metavar="PAGE.html", help="the page to write (default: <robot name>_check.html)")
    check.add_argument("--seed", type=int, default=0, help="seed of the random configurations (integer >= 0)")
    check.set_defaults(func=run_check)


def _command_line(args: argparse.Namespace) -> str:
    import shlex

    parts = ["graspplan robot setup", shlex.quote(args.arm), "--tip", shlex.quote(args.tip)]
    if args.hand:
        parts += ["--hand", shlex.quote(args.hand)]
    for option, value in (("--mount-link", args.mount_link), ("--name", args.name), ("--arm-model", args.arm_model)):
        if value:
            parts += [option, shlex.quote(value)]
    for option, values in (("--mount-xyz", args.mount_xyz), ("--mount-rpy", args.mount_rpy)):
        if any(values):
            parts += [option, *(repr(float(v)) for v in values)]
    if args.remove_links is not None:
        parts += ["--remove-links", *map(shlex.quote, args.remove_links)]
    if args.seed:
        parts += ["--seed", str(args.seed)]
    return " ".join(parts + ["--out", shlex.quote(args.out)])


def _check_seed(seed: int) -> None:
    from graspplan.experiment.config import ExperimentConfig
    from graspplan.schema import check_value

    check_value(ExperimentConfig, "seed", seed, "--seed")


def _check_mount(xyz, rpy) -> None:
    """The mount offset as the spec's schema will want it: finite, within the ranges of positions and angles."""
    from graspplan.errors import InputError
    from graspplan.ranges import MAX_ANGLE_RAD, MAX_COORDINATE_M

    for flag, values, bound in (("--mount-xyz", xyz, MAX_COORDINATE_M), ("--mount-rpy", rpy, MAX_ANGLE_RAD)):
        if not all(math.isfinite(v) and abs(v) <= bound for v in values):
            raise InputError(f"expected three finite numbers in [-{bound:g}, {bound:g}], got {list(values)}",
                             field=flag)


def run_setup(args: argparse.Namespace) -> int:
    from pathlib import Path

    from graspplan.assistant import propose_spec, write_spec
    from graspplan.atomic import check_output_file, output_lock
    from graspplan.errors import InputError
    from graspplan.experiment.quiet import fd_silenced

    _check_seed(args.seed)
    _check_mount(args.mount_xyz, args.mount_rpy)
    out = Path(args.out)
    # before the minutes of work, not only after: a usable path, not one of the URDFs, no file without --force
    target = check_output_file(out, inputs=[p for p in (args.arm, args.hand) if p and Path(p).is_file()])
    if out.exists() and not args.force:
        raise InputError("file exists; give --force to overwrite it", source=out, field="--out")
    with fd_silenced(1), output_lock(target, "--out"):
        proposal = propose_spec(args.arm, args.tip, out, hand=args.hand, mount_link=args.mount_link,
                                mount_xyz=args.mount_xyz, mount_rpy=args.mount_rpy,
                                remove_links=None if args.remove_links is None else tuple(args.remove_links),
                                name=args.name, arm_model=args.arm_model, seed=args.seed)
        path = write_spec(proposal, force=args.force, command=_command_line(args))
    spec = proposal.spec
    print(f"{spec.name}: arm {len(spec.arm_joints)} joints ({spec.arm_joints[0]} .. {spec.arm_joints[-1]}), hand "
          f"{spec.hand.name}: {len(spec.hand.actuators)} actuators, {len(spec.hand.fingers)} fingers")
    print(f"  accelerations: {proposal.datasheet.model + ' datasheet' if proposal.datasheet else 'default'}; "
          f"tcp on {spec.tool_frames['tcp'].link} at {spec.tool_frames['tcp'].xyz} m")
    for warning in proposal.warnings:
        print(f"  look: {warning}")
    print(f"wrote {path}; check it with: graspplan robot check {path}")
    return 0


def run_check(args: argparse.Namespace) -> int:
    from graspplan.assistant import check_robot, write_check_page
    from graspplan.atomic import check_output_file, output_file
    from graspplan.experiment.quiet import fd_silenced
    from graspplan.robot.registry import spec_path_of

    _check_seed(args.seed)
    if args.out is not None:  # before the work; the default name needs the robot's name
        check_output_file(args.out, inputs=[spec_path_of(args.spec)])
    with fd_silenced(1):
        report = check_robot(args.spec, seed=args.seed)
        page = args.out or f"{report.name}_check.html"
        with output_file(page, inputs=[spec_path_of(args.spec)]) as tmp:
            write_check_page(args.spec, tmp)
    pairs = ", ".join(f"{a}-{b} {share:.0%}" for a, b, share in report.dominant_pairs) or "none"
    print(f"{report.name} ({spec_path_of(args.spec)}): {report.n_dof} joints: arm {report.n_arm}, hand "
          f"{report.n_dof - report.n_arm} driven by {report.n_actuated} actuators, {report.n_fingers} fingers")
    print(f"  FK vs pybullet: largest difference {report.fk_max_error:.1e} over {report.fk_samples} random configurations")
    print(f"  self-collision: {report.self_collision_share:.0%} of {report.collision_samples} random arm configurations "
          f"(hand at home), most often {pairs}; {report.hand_collision_share:.0%} of random hand configurations")
    home = "free" if report.home_free else "IN COLLISION: " + ", ".join(f"{a}-{b}" for a, b in report.home_collisions)
    print(f"  home: {home}")
    print(f"  IK: {report.ik_solved} of {report.ik_poses} reachable tcp poses in front of the robot solved")
    print("  aperture: " + ", ".join(f"{name} {gap * 1000:.0f} mm" for name, gap in report.apertures))
    print("  tool frames: " + ", ".join(f"{name} on {link}" for name, link in report.tool_frames))
    for problem in report.problems:
        print(f"  PROBLEM: {problem}")
    print(f"wrote {page}")
    return 1 if report.problems else 0
