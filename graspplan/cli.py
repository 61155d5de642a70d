"""The ``graspplan`` command line.

Each subcommand lives in ``graspplan.commands.<name>`` with ``register(subparsers)`` (which sets
``func``) and keeps heavy imports inside its run function so ``--help`` stays fast.

What every command promises, and how (a new command follows the same conventions):

- Exit status 0 done, 1 valid input but no plan or grasp, or work that could not be done (a
  :class:`~graspplan.errors.GraspPlanError` with ``exit_code`` 1: a failed solver, a worker process
  that died mid-task), 2 bad input (an
  :class:`~graspplan.errors.InputError`, any OSError on an input or output, a bad argument), 130 /
  143 stopped by SIGINT / SIGTERM (:mod:`graspplan.signals`, set up here around the command).
- An error is one line on stderr: ``graspplan <command>: error: <file>: <key>: <what>``; argparse's
  own errors too (no usage block). Nothing else reaches stderr: the library's log records and
  Python warnings are shown only with ``-v`` (``-vv`` for debug records), C libraries' banners are
  muted (:mod:`graspplan.experiment.quiet`).
- Outputs are written through :func:`graspplan.atomic.output_dir` / ``output_file`` after their
  paths are checked, so they land together or not at all.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
import warnings
from collections.abc import Sequence

from graspplan import signals
from graspplan.errors import GraspPlanError

COMMANDS = ("analyze", "grasps", "run", "bench", "replay", "validate", "generate", "robot", "db")
signals.ignore_interrupts_if_spawned()  # in a pool worker of a command: Ctrl-C is the command's
_QUIET = logging.CRITICAL + 1  # no log record reaches the terminal without -v


class UsageError(Exception):
    """A command line argparse refuses (reported as one line, exit status 2)."""


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line naming the command, not a usage block."""

    def error(self, message: str):
        raise UsageError(f"{self.prog}: error: {message} (see {self.prog} --help)")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="graspplan",
        description="Integrated grasp and motion planning for arms with multi-finger hands.",
    )
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="show the library's warnings and progress (-v), and debug records (-vv)")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=OneLineParser)
    for name in COMMANDS:
        importlib.import_module(f"graspplan.commands.{name}").register(subparsers)
    return parser


def _os_error_line(exc: OSError) -> str:
    parts = [str(name) for name in (exc.filename, exc.filename2) if name]
    return ": ".join([*parts, exc.strerror or str(exc)])


def _run(argv: Sequence[str] | None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except UsageError as exc:
        signals.finish()
        print(exc, file=sys.stderr)
        return 2
    level = {0: _QUIET, 1: logging.INFO}.get(args.verbose, logging.DEBUG)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s", stream=sys.stderr)
    name = f"graspplan {args.command}"
    error: BaseException | None = None
    with warnings.catch_warnings():  # main() called in-process (tests) leaves Python's warnings as they were
        # Deprecations are for the developers of the libraries graspplan imports (Python hides them
        # outside __main__ too); numpy's RuntimeWarnings and the like become log records like the rest.
        warnings.simplefilter("ignore", DeprecationWarning)
        warnings.simplefilter("ignore", PendingDeprecationWarning)
        logging.captureWarnings(True)
        try:
            from graspplan.experiment.quiet import quiet_cli

            quiet_cli()  # before any command code can import pybullet (its banner) or start OMPL (its log)
            code = int(args.func(args) or 0)
        except BaseException as exc:  # noqa: BLE001 (each kind is reported or re-raised below)
            error = exc
        finally:
            signals.finish()
            logging.captureWarnings(False)
    interrupted = signals.received()  # also a signal whose exception a library swallowed
    if interrupted is None and isinstance(error, signals.Interrupted):
        interrupted = error
    if interrupted is not None:
        print(f"{name}: interrupted by {interrupted.name}", file=sys.stderr)
        return interrupted.exit_code
    if isinstance(error, GraspPlanError):
        print(f"{name}: error: {error}", file=sys.stderr)
        return error.exit_code
    if isinstance(error, OSError):
        print(f"{name}: error: {_os_error_line(error)}", file=sys.stderr)
        return 2
    if error is not None:
        raise error
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``) and return its exit status.

    Called without ``argv`` (the ``graspplan`` program), a signal that arrives after the command
    is over ends the process at once with status 128 + signal."""
    with signals.handled(exit_when_finished=argv is None):
        try:
            return _run(argv)
        finally:
            signals.finish()  # also after --help (argparse's SystemExit)


if __name__ == "__main__":
    sys.exit(main())
