"""A guard for tests of calls that must not hang: past the deadline the call is interrupted by
SIGALRM and the test fails (a regression that waits forever fails instead of stalling the suite)."""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator


class Hung(AssertionError):
    """The guarded call was still running at its deadline."""


@contextlib.contextmanager
def deadline(seconds: float, what: str) -> Iterator[None]:
    """Fail with :class:`Hung` if the block runs for longer than ``seconds`` (main thread only)."""

    def expired(signum, frame):
        raise Hung(f"{what} still running after {seconds:.0f} s: it hangs")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
