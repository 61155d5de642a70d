"""The ``graspplan`` command line.

Each subcommand lives in ``graspplan.commands.<name>`` with ``register(subparsers)`` (which sets
``func``) and keeps heavy imports inside its run function so ``--help`` stays fast. Errors from the
:class:`~graspplan.errors.GraspPlanError` hierarchy become one line on stderr and the error's exit
code; nothing else about them reaches the terminal.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence

from graspplan.errors import GraspPlanError

COMMANDS = ("analyze", "grasps", "run", "bench", "replay", "validate", "generate", "robot", "db")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="graspplan",
        description="Integrated grasp and motion planning for arms with multi-finger hands.",
    )
    parser.add_argument("-v", "--verbose", action="count", default=0, help="log more (-v info, -vv debug)")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"graspplan.commands.{name}").register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    level = {0: logging.WARNING, 1: logging.INFO}.get(args.verbose, logging.DEBUG)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s", stream=sys.stderr)
    try:
        return int(args.func(args) or 0)
    except GraspPlanError as exc:
        print(f"graspplan {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"graspplan {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
