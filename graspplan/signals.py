"""SIGINT and SIGTERM: a command stops cleanly at any moment and exits 130 / 143.

The convention every ``graspplan`` command follows; :func:`graspplan.cli.main` sets it up around
the whole command, and a command needs nothing more than to write its outputs through
:func:`graspplan.atomic.output_dir` or :func:`graspplan.atomic.output_file` (and to start process
pools with :func:`worker_pool`):

- :func:`handled` installs handlers that record the signal and raise :class:`Interrupted`, a
  ``KeyboardInterrupt``: ``except Exception`` in a library does not catch it, and ``finally``
  blocks and context managers clean up on the way out. After the first signal further ones are
  ignored, so that clean-up runs to its end.
- A library may still swallow the exception (some catch ``BaseException`` around their optional
  imports). The signal stays recorded: :func:`check` raises :class:`Interrupted` again, the output
  helpers call it before they land anything, and the CLI reports the interruption whatever
  exception the command ended with.
- :func:`deferred` holds both signals back during a short section that must not be cut in two
  (the renames that land outputs, the clean-up after a failure); a signal that arrives meanwhile
  is acted on at its end.
- :func:`worker_pool` starts its workers with both signals blocked; they ignore SIGINT (a Ctrl-C
  at the terminal reaches the whole process group, and only the command itself reacts), die
  quietly on SIGTERM, and are terminated (not waited for) when the command is interrupted.
- Once the command is over (:func:`finish`), a signal ends the CLI process at once with the same
  exit status, never with a traceback from interpreter shutdown.

Signals can only be handled in the main thread; elsewhere :func:`handled` does nothing.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import multiprocessing.pool
import os
import signal
import threading
from collections.abc import Callable, Iterator
from typing import Any

SIGNALS = (signal.SIGINT, signal.SIGTERM)

_received: list[int] = []  # the signal that interrupted the running command (at most one)
_session = {"finished": False, "exit_when_finished": False}


class Interrupted(KeyboardInterrupt):
    """The command was stopped by a signal; ``exit_code`` is 128 + the signal number."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(signal.Signals(signum).name)

    @property
    def exit_code(self) -> int:
        return 128 + self.signum

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name


def _interrupt(signum: int, frame: Any) -> None:
    if _session["finished"]:
        if _session["exit_when_finished"]:
            os._exit(128 + signum)
        return
    if not _received:
        _received.append(signum)
    for other in SIGNALS:  # the clean-up must not be cut short by a second Ctrl-C
        signal.signal(other, signal.SIG_IGN)
    raise Interrupted(signum)


def received() -> Interrupted | None:
    """The interruption recorded since :func:`handled` began, or None."""
    return Interrupted(_received[0]) if _received else None


def check() -> None:
    """Raise :class:`Interrupted` if a signal arrived (even if its exception was swallowed)."""
    if _received:
        raise Interrupted(_received[0])


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def handled(*, exit_when_finished: bool = False) -> Iterator[None]:
    """SIGINT and SIGTERM raise :class:`Interrupted` inside the block until :func:`finish` is
    called; the previous handlers are back afterwards, unless ``exit_when_finished``: then a
    signal after :func:`finish` ends the process at once with status 128 + signal (for the CLI
    process, whose command is over: no traceback from interpreter shutdown)."""
    if not _in_main_thread():
        yield
        return
    _received.clear()
    _session.update(finished=False, exit_when_finished=exit_when_finished)
    previous = {signum: signal.getsignal(signum) for signum in SIGNALS}
    for signum in SIGNALS:
        signal.signal(signum, _interrupt)
    try:
        yield
    finally:
        if not exit_when_finished:
            for signum, handler in previous.items():
                signal.signal(signum, handler)
        elif _received:  # ignored since the interruption: now it ends the process too
            for signum in SIGNALS:
                signal.signal(signum, _interrupt)


def finish() -> None:
    """The command is over (its outputs landed or were removed): from now on a signal no longer
    interrupts anything (see :func:`handled`)."""
    _session["finished"] = True


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Block SIGINT and SIGTERM inside the block; one that arrives meanwhile is delivered (and
    raises :class:`Interrupted`, when handled) as the block ends."""
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _start_worker(initializer: Callable[..., None] | None, initargs: tuple) -> None:
    """Worker start-up: ignore SIGINT, die quietly on SIGTERM, then unblock both (they were blocked
    when the worker was started, so none could arrive before this ran)."""
    _received.clear()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, SIGNALS)
    if initializer is not None:
        initializer(*initargs)


@contextlib.contextmanager
def worker_pool(processes: int, initializer: Callable[..., None] | None = None, initargs: tuple = (),
                context: Any = None) -> Iterator[multiprocessing.pool.Pool]:
    """A ``multiprocessing`` pool whose workers keep out of the command's signal handling (see the
    module docstring). Leaving the block normally closes the pool and waits for its workers;
    leaving it by an exception (an interruption included) terminates them.

    Args:
        processes: number of worker processes.
        initializer, initargs: run in each worker after its signal set-up.
        context: a multiprocessing context (default: the platform's).
    """
    context = multiprocessing.get_context() if context is None else context
    with deferred():  # the workers (and the pool's threads) start with both signals blocked
        pool = context.Pool(processes, _start_worker, (initializer, initargs))
    try:
        yield pool
        pool.close()
        pool.join()
    except BaseException:
        with deferred():
            pool.terminate()
            pool.join()
        raise
