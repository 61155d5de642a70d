"""Keep C libraries' own prints off the terminal while the CLI runs library code.

pybullet prints its build date to the process's stderr (file descriptor 2, bypassing
``sys.stderr``) when first imported, and its loaders can print to stdout (descriptor 1); the CLI's
stdout is for its summary and its stderr for one error line. OMPL logs through its own handler to
stderr: the CLI turns it off (graspplan reports the planners' outcomes itself, as statuses).
:func:`graspplan.cli.main` calls :func:`quiet_cli` before every command; commands wrap library
code that may print to stdout in :func:`fd_silenced`.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator


@contextlib.contextmanager
def fd_silenced(fd: int = 1) -> Iterator[None]:
    """Send everything written to file descriptor ``fd`` (1 stdout, 2 stderr) inside the block to
    /dev/null, C libraries' writes included."""
    stream = sys.stdout if fd == 1 else sys.stderr
    stream.flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), fd)
        yield
    finally:
        stream.flush()
        os.dup2(saved, fd)
        os.close(saved)


def quiet_cli() -> None:
    """Turn OMPL's own log off and import pybullet without its banner."""
    from graspplan.planning.ompl_setup import quiet_ompl

    quiet_ompl("none")
    with fd_silenced(2):
        import pybullet  # noqa: F401  (the banner is printed once, on the first import)
