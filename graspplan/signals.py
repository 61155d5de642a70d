"""SIGINT and SIGTERM: a command stops cleanly at any moment and exits 130 / 143.

The convention every ``graspplan`` command follows; :func:`graspplan.cli.main` sets it up around
the whole command, and a command needs nothing more than to write its outputs through
:func:`graspplan.atomic.output_dir` or :func:`graspplan.atomic.output_file` (and to start process
pools with :func:`worker_pool`, or through :func:`graspplan.distributed.task_runner`, which also
reports a worker that died):

- :func:`handled` installs handlers that record the signal and raise :class:`Interrupted`, a
  ``KeyboardInterrupt``: ``except Exception`` in a library does not catch it, and ``finally``
  blocks and context managers clean up on the way out. After the first signal further ones do
  nothing, so that clean-up runs to its end (the handler stays installed: a signal set to be
  ignored would stay ignored in every process started later).
- A library may still swallow the exception (some catch ``BaseException`` around their optional
  imports; an exception in a ctypes callback, such as rtree's bulk loading inside trimesh, is
  printed and dropped). The signal stays recorded: :func:`check` raises :class:`Interrupted` again,
  the planners' loops and termination conditions stop on it, the output helpers call it before they
  land anything, and the CLI reports the interruption whatever exception the command ended with.
  Inside the block, an :class:`Interrupted` that Python could not raise (it reports it as
  "unraisable") is not printed: it is the recorded signal, not an error.
- :func:`deferred` holds both signals back during a short section that must not be cut in two
  (the renames that land outputs, the clean-up after a failure, starting a server process and
  registering its shutdown); a signal that arrives meanwhile is acted on at its end.
- :func:`worker_pool` starts workers that ignore SIGINT (a Ctrl-C at the terminal reaches the whole
  process group, and only the command itself reacts), die quietly on SIGTERM, and are terminated
  (not waited for) when the command is interrupted.
- Once the command is over (:func:`finish`), a signal ends the CLI process at once with the same
  exit status, never with a traceback from interpreter shutdown.

Signals can only be handled in the main thread; elsewhere :func:`handled` does nothing.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import multiprocessing.pool
import os
import pickle
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from multiprocessing.reduction import ForkingPickler
from typing import Any

SIGNALS = (signal.SIGINT, signal.SIGTERM)

_received: list[int] = []  # the signal that interrupted the running command (at most one)
_session = {"finished": False, "exit_when_finished": False, "deferring": 0}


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
    if _received:  # a second Ctrl-C while cleaning up: the clean-up must not be cut short
        return
    _received.append(signum)
    if not _session["deferring"]:  # else raised as the deferred section ends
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
    called; the previous handlers are back afterwards and the signal is forgotten (read
    :func:`received` inside the block), unless ``exit_when_finished``: then a
    signal after :func:`finish` ends the process at once with status 128 + signal (for the CLI
    process, whose command is over: no traceback from interpreter shutdown)."""
    if not _in_main_thread():
        yield
        return
    _received.clear()
    _session.update(finished=False, exit_when_finished=exit_when_finished, deferring=0)
    previous = {signum: signal.getsignal(signum) for signum in SIGNALS}
    for signum in SIGNALS:
        signal.signal(signum, _interrupt)
    previous_unraisable = sys.unraisablehook

    def unraisable(report: Any) -> None:
        if not isinstance(report.exc_value, Interrupted):
            previous_unraisable(report)

    sys.unraisablehook = unraisable
    try:
        yield
    finally:
        sys.unraisablehook = previous_unraisable
        if not exit_when_finished:
            for signum, handler in previous.items():
                signal.signal(signum, handler)
            _received.clear()  # a later search outside the block must not stop on this block's signal
        elif _received:  # ignored since the interruption: now it ends the process too
            for signum in SIGNALS:
                signal.signal(signum, _interrupt)


def finish() -> None:
    """The command is over (its outputs landed or were removed): from now on a signal no longer
    interrupts anything (see :func:`handled`)."""
    _session["finished"] = True


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Inside the block SIGINT and SIGTERM are only recorded; if one arrived, :class:`Interrupted`
    is raised as the block ends (unless the block raised already).

    This is done by the handler, not by blocking the signals: a signal can be delivered to any
    thread of the process, and processes started meanwhile would inherit a blocked signal."""
    _session["deferring"] += 1
    try:
        yield
    finally:
        _session["deferring"] -= 1
    if not _session["deferring"]:
        check()


class _PickledLater:
    """A spawned worker's initializer and its arguments, pickled as the worker is spawned (so that
    they may hold what multiprocessing only shares with a process it starts: a ``Barrier``, a
    ``SimpleQueue``) and unpickled by :func:`_start_worker` only after its signal set-up (unpickling
    may import much)."""

    def __init__(self, initializer: Callable[..., None] | None, initargs: tuple):
        self.payload: Any = (initializer, initargs)

    def __getstate__(self) -> bytes:
        return bytes(ForkingPickler.dumps(self.payload))

    def __setstate__(self, state: bytes) -> None:
        self.payload = state

    def load(self) -> tuple[Callable[..., None] | None, tuple]:
        return pickle.loads(self.payload)


def _start_worker(initializer: Callable[..., None] | _PickledLater | None, initargs: tuple) -> None:
    """Worker start-up: ignore SIGINT and die quietly on SIGTERM, unblock both (a forked worker
    starts with them blocked), then run the pool's own initializer (a spawned worker's unpickled
    only now, see :class:`_PickledLater`)."""
    _received.clear()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, SIGNALS)
    if isinstance(initializer, _PickledLater):
        initializer, initargs = initializer.load()
    if initializer is not None:
        initializer(*initargs)


def ignore_interrupts_if_spawned() -> None:
    """In a process that multiprocessing's spawn is starting (it imports the parent's main module
    first, so the CLI calls this as it is imported), ignore SIGINT from then on: a Ctrl-C at the
    terminal reaches every process of the group, and only the command reacts to it."""
    if getattr(multiprocessing.current_process(), "_inheriting", False):
        signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def worker_pool(processes: int, initializer: Callable[..., None] | None = None, initargs: tuple = (),
                context: Any = None) -> Iterator[multiprocessing.pool.Pool]:
    """A ``multiprocessing`` pool whose workers keep out of the command's signal handling (see the
    module docstring). Leaving the block normally closes the pool and waits for its workers;
    leaving it by an exception (an interruption included) terminates them.

    The pool replaces a worker whose process dies (a signal, a crash in a C library) and the task
    it was running never returns: a caller that waits for results runs its tasks through
    :func:`graspplan.distributed.task_runner` (``"pool"``, built on this pool), which reports such
    a task as a :class:`~graspplan.errors.WorkerDied` instead.

    A forked worker starts with both signals blocked (it inherits the signal mask of the thread
    that forks it) until its set-up has run. A spawned one starts afresh: it ignores SIGINT from the
    moment the CLI module is imported in it (:func:`ignore_interrupts_if_spawned`), a moment after
    the interpreter starts; a Ctrl-C within that moment stops it before it does anything.

    Args:
        processes: number of worker processes.
        initializer, initargs: run in each worker after its signal set-up; the arguments may hold
            the context's synchronisation objects (``context.Barrier(...)``, ``context.SimpleQueue()``).
        context: a multiprocessing context (default: the platform's).
    """
    context = multiprocessing.get_context() if context is None else context
    if context.get_start_method() != "fork":  # spawned workers unpickle their arguments: after set-up
        initializer, initargs = _PickledLater(initializer, initargs), ()
    pool = None
    try:
        with deferred():
            previous = signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)
            try:
                pool = context.Pool(processes, _start_worker, (initializer, initargs))
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, previous)
        yield pool
        pool.close()
        pool.join()
    except BaseException:
        if pool is not None:
            with deferred():
                pool.terminate()
                pool.join()
        raise
