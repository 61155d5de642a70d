"""Running independent tasks on Ray or on a local process pool, results streamed back as they finish.

The grasp-database build and the bench sweep both map one function over many inputs and want each
result as soon as it exists (one writer stores it, a progress bar moves). :func:`task_runner`
gives them one interface for two engines, and both engines the same shape: long-lived workers,
each set up once by an initializer (robots loaded, configs read) and then running one task after
the other, all of them started and set up before the first task is handed out, so that a build's
task time is comparable between engines and their start-up is measured apart (``startup_s``).

- ``"ray"``: Ray (``ray`` on PyPI). Without an address a new local cluster is started on this
  machine (``ray.init(address="local")``, never somebody else's cluster found by autodetection);
  ``address`` or the ``RAY_ADDRESS`` environment variable joins an existing cluster, so the same
  command scales from a laptop to a cluster. An address that does not answer is an
  :class:`~graspplan.errors.InputError` within :data:`CONNECT_TIMEOUT_S` (Ray itself would retry
  for minutes). The workers are actors, one per CPU of the cluster, each holding its CPU; calls
  are queued on them and collected with a ``ray.wait`` loop; Ray's object store is kept small
  (results are small).
- ``"pool"``: a local process pool, :func:`graspplan.signals.worker_pool` (spawned workers unless
  told otherwise: no forked OMPL, pybullet or thread state; they treat signals as every graspplan
  pool does), its
  workers limited to one BLAS/OpenMP thread each as Ray's are; with one worker, the calling
  process runs the tasks itself, one after the other.

Either way, ``run(fn, items)`` yields ``(index, result)`` pairs in completion order; an exception
raised by ``fn`` (or a worker that died: on the pool a :class:`~graspplan.errors.WorkerDied` within
a fraction of a second, where a bare ``multiprocessing`` pool would wait for the lost result
forever) is yielded as the result, so the caller decides what a failed task means. ``fn`` and the
initializer must be module-level functions of an importable module. Leaving the block stops the
workers; when it is left by an exception (an interruption included) they are stopped at once,
mid-task: the caller is the only writer of any result. (A caller that stops reading a pool's
results without an exception leaves its queued tasks to run to their end before the block is left.)
"""

from __future__ import annotations

import abc
import collections
import contextlib
import itertools
import logging
import multiprocessing
import multiprocessing.pool
import os
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any
from urllib.parse import urlsplit

from graspplan.errors import InputError, WorkerDied
from graspplan.signals import worker_pool

log = logging.getLogger(__name__)

ENGINES = ("ray", "pool")
ADDRESS_ENV = "RAY_ADDRESS"
# A cluster address that has not answered by then is refused: 20 s, so that the refusal comes
# within 30 s of the command's start (its imports, on a loaded machine, included); a GCS that is
# up answers in well under a second.
CONNECT_TIMEOUT_S = 20.0
_PROBE_TIMEOUT_S = 5.0
_GCS_PROBE = "import sys\nfrom ray._raylet import GcsClient\nGcsClient(address=sys.argv[1]).cluster_id\n"
OBJECT_STORE_BYTES = 128 * 1024**2  # a local cluster's object store: results are small
# Environment variables a joined cluster's workers must see as the driver does (the graspplan
# cache: assembled URDFs, collision matrices, grasp sets).
_FORWARDED_ENV = ("GRASPPLAN_CACHE",)

# What BLAS and OpenMP read for their thread count (see _thread_limits).
_THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
_CALLS_PER_ACTOR = 2  # queued on each Ray actor: the next call is there when one ends


def check_engine(engine: str, field: str = "engine") -> str:
    if engine not in ENGINES:
        raise InputError(f"unknown engine {engine!r}; engines: {', '.join(ENGINES)}", field=field)
    return engine


def worker_identity() -> str:
    """Where this code runs: the Ray node id inside a Ray worker, else host:pid."""
    try:
        import ray

        if ray.is_initialized():
            return f"ray:{ray.get_runtime_context().get_node_id()}"
    except ImportError:  # pragma: no cover - ray is a dependency
        pass
    return f"{socket.gethostname()}:{os.getpid()}"


def check_address(address: str | None = None) -> str | None:
    """The Ray cluster address a runner would join (``address``, else ``$RAY_ADDRESS``, else None:
    a new local cluster), probed now so that one that does not answer is refused before any other
    work (:func:`_probe`).

    Raises:
        InputError: an address that is malformed or does not answer within CONNECT_TIMEOUT_S.
    """
    address = address or os.environ.get(ADDRESS_ENV) or None
    if address is not None:
        _probe(address, CONNECT_TIMEOUT_S)
    return address


def _probe(address: str, timeout: float) -> None:
    """InputError unless a Ray cluster answers at ``address`` within ``timeout`` s: something must
    accept a TCP connection at its host and port and, for a GCS address (not ray://), Ray's GCS
    client must get the cluster's id from it. The GCS check runs in a child process: Ray's client
    blocks in C++ for about 35 s per attempt at an address that accepts connections but does not
    answer, and logs to stderr meanwhile; a child can be killed at the deadline and its log dropped."""
    parts = urlsplit(address if "://" in address else f"//{address}")
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        host, port = None, None
    if not host or port is None:
        raise InputError(f"expected a Ray address HOST:PORT (or ray://HOST:PORT), got {address!r}",
                         field="--address")
    t0 = time.monotonic()
    try:
        with socket.create_connection((host, port), timeout=min(_PROBE_TIMEOUT_S, timeout)):
            pass
    except OSError as exc:
        raise InputError(f"Ray cluster at {address} does not answer ({exc.strerror or exc})",
                         field="--address") from None
    if parts.scheme == "ray":
        return
    try:
        answer = subprocess.run([sys.executable, "-c", _GCS_PROBE, f"{host}:{port}"], stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                timeout=max(timeout - (time.monotonic() - t0), 1.0))
    except subprocess.TimeoutExpired:
        raise InputError(f"Ray cluster at {address} did not answer within {timeout:.0f} s (something listens "
                         "there, but not a Ray head node)", field="--address") from None
    if answer.returncode != 0:
        lines = [line for line in answer.stderr.splitlines() if line.strip() and not line.startswith((" ", "["))]
        raise InputError(f"Ray cluster at {address} does not answer ({lines[-1] if lines else 'no cluster id'})",
                         field="--address")


@contextlib.contextmanager
def _keeping_signal_handlers() -> Iterator[None]:
    """SIGINT's and SIGTERM's handlers as they were before the block: ``ray.init`` installs a C++
    handler for SIGTERM that prints a stack trace and aborts the process, which would take the
    place of the command's clean stop (:mod:`graspplan.signals`)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {signum: signal.getsignal(signum) for signum in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            if handler is not None:  # None: set outside Python, nothing to restore
                signal.signal(signum, handler)


@contextlib.contextmanager
def ray_session(address: str | None = None, *, num_cpus: int | None = None,
                object_store_memory: int = OBJECT_STORE_BYTES, log_to_driver: bool = False) -> Iterator[str]:
    """Connect to Ray for the block: join ``address`` (or ``$RAY_ADDRESS``), else start a local
    cluster with ``num_cpus`` CPUs (None: all of them). Yields the address connected to; shuts the
    connection (and a cluster started here) down afterwards. Inside an already connected process
    (a test's cluster) the existing connection is used and left as it is.

    Raises:
        InputError: an address that is malformed or does not answer within CONNECT_TIMEOUT_S.
    """
    import ray

    if ray.is_initialized():
        yield ray.get_runtime_context().gcs_address
        return
    address = check_address(address)
    kwargs: dict[str, Any] = dict(include_dashboard=False, log_to_driver=log_to_driver, configure_logging=False)
    if address is None:
        # Ray starts its workers at niceness 15 by default, so on a shared machine its tasks yield
        # the CPU to everything else while a process pool's workers do not: a local cluster's
        # workers run at the caller's priority, like the pool's (Ray's own job runner does the same).
        # They inherit this process's environment (the raylet is its child), so they need no
        # runtime environment, which would keep them off the workers Ray starts with the cluster.
        kwargs.update(address="local", num_cpus=num_cpus, object_store_memory=object_store_memory,
                      _system_config={"worker_niceness": 0})
    else:
        env = {k: os.environ[k] for k in _FORWARDED_ENV if k in os.environ}
        kwargs.update(address=address, runtime_env={"env_vars": env} if env else None)
    t0 = time.monotonic()
    try:
        with _keeping_signal_handlers():
            context = ray.init(**kwargs)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"cannot connect to Ray at {address or 'a new local cluster'}: {first}",
                         field="--address") from None
    gcs = context.address_info.get("gcs_address", address or "local")
    log.info("ray: connected to %s in %.1f s", gcs, time.monotonic() - t0)
    try:
        yield gcs
    finally:
        ray.shutdown()


class Runner(abc.ABC):
    """Workers started and set up for a :func:`task_runner` block; ``run(fn, items)`` maps ``fn``
    over ``items`` on them, yielding ``(index, result)`` pairs in completion order, as often as the
    block likes (the workers, and whatever their initializer loaded, stay up between calls).

    Attributes:
        engine: "ray" or "pool".
        workers: worker processes (Ray actors, pool processes; 1 for the calling process alone).
        connect_s: seconds to connect to (or start) the Ray cluster; 0 for the pool.
        startup_s: seconds to start the workers and run their initializer in each.
    """

    engine: str = ""
    workers: int = 1
    connect_s: float = 0.0
    startup_s: float = 0.0

    @abc.abstractmethod
    def __call__(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Run ``fn(item)`` for every item on the workers; yields (index, result or exception)."""


class _SerialRunner(Runner):
    """The calling process alone, one task after the other (the initializer run in it)."""

    def __init__(self, initializer: Callable[..., None] | None, initargs: tuple):
        self.engine = "pool"
        t0 = time.perf_counter()
        if initializer is not None:
            initializer(*initargs)
        self.startup_s = time.perf_counter() - t0
        self._tickets = itertools.count()
        self._done: collections.deque[tuple[int, Any]] = collections.deque()

    @staticmethod
    def _result(fn: Callable[[Any], Any], item: Any) -> Any:
        try:
            return fn(item)
        except Exception as exc:  # as a pool would hand it back
            return exc

    def submit(self, fn: Callable[[Any], Any], item: Any) -> int:
        """Run ``fn(item)`` now; returns the ticket :meth:`next_done` gives its result by."""
        ticket = next(self._tickets)
        self._done.append((ticket, self._result(fn, item)))
        return ticket

    def next_done(self) -> tuple[int, Any]:
        """The earliest submitted task not yet taken: its ticket and its result (or exception)."""
        if not self._done:
            raise ValueError("next_done: no task is pending")
        return self._done.popleft()

    def __call__(self, fn, items):
        for i, item in enumerate(items):
            yield i, self._result(fn, item)


# A pool worker's state, set by _start_pool_worker: the start-up barrier, the queue on which it
# announces each task it takes (index, pid), and its initializer's error, if any.
_pool_worker: dict[str, Any] = {}
_WATCH_S = 0.2  # how often a pool's caller looks for workers that died while it waits


def _start_pool_worker(barrier: Any, notices: Any, initializer: Callable[..., None] | None,
                       initargs: tuple) -> None:
    _pool_worker.update(barrier=barrier, notices=notices, error=None)
    if initializer is not None:
        try:
            initializer(*initargs)
        except Exception as exc:  # handed to the caller by _all_started (a Pool would restart the worker forever)
            _pool_worker["error"] = exc


def _all_started(_: int) -> None:
    """Wait in a pool worker until every worker has been set up: while it waits it takes no other
    call, so ``workers`` of these calls reach ``workers`` distinct processes. Raises the worker's
    initializer's error, if it had one."""
    _pool_worker["barrier"].wait()
    if _pool_worker["error"] is not None:
        raise _pool_worker["error"]


def _pool_call(task: tuple[Callable[[Any], Any], int, Any]) -> tuple[int, Any]:
    """The task with this ticket in a pool worker: announced first (so that the caller knows whose
    it was if this process dies), its exception returned as its result."""
    fn, ticket, item = task
    _pool_worker["notices"].put((ticket, os.getpid()))
    try:
        if _pool_worker["error"] is not None:  # a worker started in place of a dead one, not set up
            raise _pool_worker["error"]
        return ticket, fn(item)
    except Exception as exc:
        return ticket, exc


@contextlib.contextmanager
def _thread_limits() -> Iterator[None]:
    """The variables BLAS and OpenMP read for their thread count set to 1 (where the user has not
    set them) for the block, so that processes started in it use one thread each, as Ray's workers
    do (Ray sets OMP_NUM_THREADS to a task's CPUs): N processes on N CPUs, no oversubscription."""
    added = [name for name in _THREAD_ENV if name not in os.environ]
    os.environ.update({name: "1" for name in added})
    try:
        yield
    finally:
        for name in added:
            os.environ.pop(name, None)


class _PoolRunner(Runner):
    """``workers`` local processes of a :func:`graspplan.signals.worker_pool` (spawned by default:
    no forked OMPL, pybullet or thread state; SIGINT ignored, SIGTERM ends them quietly, terminated
    when the block is left by an exception), every one started and set up before the first task:
    ``startup_s`` covers the same work as Ray's actors'.

    A worker whose process dies mid-task (a signal, a crash in a C library) yields a
    :class:`~graspplan.errors.WorkerDied` for that task within about :data:`_WATCH_S` of the death,
    where a ``multiprocessing`` pool would wait for its result forever; the pool starts another
    worker in its place. (Each task announces itself and its worker's pid before it runs; a worker
    killed between taking a task and announcing it, a few instructions, is not seen.)"""

    def __init__(self, workers: int, initializer: Callable[..., None] | None, initargs: tuple,
                 context: Any = None):
        self.engine, self.workers = "pool", workers
        self._initializer = (initializer, initargs)
        self._context = multiprocessing.get_context("spawn") if context is None else context
        self._tickets = itertools.count()
        self._pending: set[int] = set()  # tickets handed out whose result has not been taken
        self._running: dict[int, int] = {}  # ticket -> pid of the worker that announced it
        self._processes: dict[int, multiprocessing.process.BaseProcess] = {}  # pid -> every worker seen alive
        self._lost = 0  # tasks whose worker died
        self._watched = 0.0  # when the workers were last looked at (time.monotonic)

    @contextlib.contextmanager
    def started(self) -> Iterator[Runner]:
        """The runner with its workers up for the block (see :func:`task_runner`)."""
        self._notices = self._context.SimpleQueue()
        self._results: queue.SimpleQueue = queue.SimpleQueue()
        initargs = (self._context.Barrier(self.workers), self._notices, *self._initializer)
        t0 = time.perf_counter()
        before = set(self._alive())
        with contextlib.ExitStack() as stack:
            with _thread_limits():
                self._pool = stack.enter_context(worker_pool(self.workers, _start_pool_worker, initargs,
                                                             self._context))
            self._wait_started(self._pool.map_async(_all_started, range(self.workers), chunksize=1),
                               set(self._alive()) - before)
            self.startup_s = time.perf_counter() - t0
            yield self
            if self._lost:  # their results never come: the pool would wait for them as it closes
                self._pool.terminate()

    def _alive(self) -> dict[int, multiprocessing.process.BaseProcess]:
        """This process's live children by pid, remembered (a dead one's exit code is read later)."""
        alive = {process.pid: process for process in multiprocessing.active_children()}
        self._processes.update(alive)
        return alive

    def _died(self, pid: int) -> WorkerDied:
        process = self._processes.get(pid)
        return WorkerDied(pid, None if process is None else process.exitcode)

    def _wait_started(self, result: multiprocessing.pool.AsyncResult, workers: set[int]) -> None:
        """``result.get()``, but a worker that dies meanwhile is an error rather than a wait forever."""
        while not result.ready():
            result.wait(_WATCH_S)
            if not result.ready() and (dead := workers - set(self._alive())):
                raise self._died(min(dead)).during("the pool's workers were being set up")
        result.get()

    def submit(self, fn: Callable[[Any], Any], item: Any) -> int:
        """Queue ``fn(item)`` on the workers; returns the ticket :meth:`next_done` gives its result by."""
        ticket = next(self._tickets)
        self._pool.apply_async(_pool_call, ((fn, ticket, item),), callback=self._results.put,
                               error_callback=lambda exc, ticket=ticket: self._results.put((ticket, exc)))
        self._pending.add(ticket)  # after: an error above is a task that does not pickle
        return ticket

    def next_done(self) -> tuple[int, Any]:
        """The next submitted task to finish: its ticket and its result, the exception it raised, or
        a :class:`~graspplan.errors.WorkerDied` if its worker's process died."""
        if not self._pending:
            raise ValueError("next_done: no task is pending")
        while True:
            try:
                ticket, result = self._results.get(timeout=_WATCH_S)
            except queue.Empty:  # nothing came meanwhile
                ticket = result = None
            while not self._notices.empty():  # read as they come: a full pipe would stop the workers
                announced, pid = self._notices.get()
                if announced in self._pending:
                    self._running[announced] = pid
            if ticket in self._pending:
                self._pending.discard(ticket)
                self._running.pop(ticket, None)
                return ticket, result
            if ticket is None or time.monotonic() - self._watched >= _WATCH_S:  # has a worker died?
                self._watched = time.monotonic()  # (also while other results stream in)
                alive = self._alive()
                dead = next(((lost, pid) for lost, pid in self._running.items() if pid not in alive), None)
                if dead is not None:
                    lost, pid = dead
                    del self._running[lost]
                    self._pending.discard(lost)
                    self._lost += 1
                    return lost, self._died(pid)

    def __call__(self, fn, items):
        tickets = {self.submit(fn, item): i for i, item in enumerate(items)}
        try:
            for _ in range(len(tickets)):
                ticket, result = self.next_done()
                yield tickets[ticket], result
        finally:  # stopped early: a result still to come is dropped (see task_runner)
            self._pending.difference_update(tickets)
            for ticket in tickets:
                self._running.pop(ticket, None)


class _TaskActor:
    """A Ray actor holding one worker's state: the initializer runs once as it starts, then it
    runs one call after the other, like a pool worker."""

    def __init__(self, initializer: Callable[..., None] | None, initargs: tuple):
        if initializer is not None:
            initializer(*initargs)

    def ready(self) -> str:
        return worker_identity()

    def call(self, fn: Callable[[Any], Any], item: Any) -> Any:
        return fn(item)


class _RayRunner(Runner):
    """One actor (:class:`_TaskActor`, one CPU held for its lifetime) per CPU of the connected
    cluster, at most ``limit``, all set up before the first task; each actor has
    :data:`_CALLS_PER_ACTOR` calls queued so that it never waits for the driver. An actor whose
    process dies is replaced by a new one (its queued calls come back as errors)."""

    def __init__(self, limit: int | None, initializer: Callable[..., None] | None, initargs: tuple,
                 connect_s: float):
        import ray

        self.engine, self.connect_s = "ray", connect_s
        cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        self.workers = min(cpus, limit) if limit else cpus
        self._actor_class = ray.remote(num_cpus=1, max_restarts=0, max_task_retries=0)(_TaskActor)
        self._init = (initializer, initargs)
        t0 = time.perf_counter()
        self._actors = [self._actor_class.remote(*self._init) for _ in range(self.workers)]
        try:
            ray.get([actor.ready.remote() for actor in self._actors])
        except ray.exceptions.RayActorError as exc:  # the initializer raised
            self.close()
            raise (getattr(exc, "cause", None) or exc) from None
        except BaseException:
            self.close()
            raise
        self.startup_s = time.perf_counter() - t0

    def __call__(self, fn, items):
        import ray

        following = iter(range(len(items)))
        pending: dict[Any, tuple[int, Any]] = {}
        replaced: dict[Any, Any] = {}  # a dead actor -> the one started in its place

        def submit(actor: Any) -> None:
            i = next(following, None)
            if i is not None:
                pending[actor.call.remote(fn, items[i])] = (i, actor)

        for actor in self._actors:
            for _ in range(_CALLS_PER_ACTOR):
                submit(actor)
        try:
            while pending:
                [ref], _ = ray.wait(list(pending), num_returns=1)
                i, actor = pending.pop(ref)
                try:
                    result = ray.get(ref)
                except ray.exceptions.RayActorError as exc:  # its process died
                    result = exc
                    if actor not in replaced:
                        log.warning("ray: a worker died (%s); starting another", str(exc).splitlines()[0])
                        replaced[actor] = self._actor_class.remote(*self._init)
                        self._actors[self._actors.index(actor)] = replaced[actor]
                    actor = replaced[actor]
                except Exception as exc:  # the task raised
                    result = getattr(exc, "cause", None) or exc
                submit(actor)
                yield i, result
        finally:
            for ref in pending:
                ray.cancel(ref)

    def close(self) -> None:
        import ray

        for actor in self._actors:
            ray.kill(actor)  # at once, mid-task if need be: the driver is the only writer
        self._actors = []


@contextlib.contextmanager
def task_runner(engine: str, *, address: str | None = None, workers: int = 2, limit: int | None = None,
                initializer: Callable[..., None] | None = None, initargs: tuple = (),
                log_to_driver: bool = False, context: Any = None) -> Iterator[Runner]:
    """The :class:`Runner` of ``engine`` for the block, its workers started and set up.

    Args:
        engine: "ray" (a session joined at ``address`` / ``$RAY_ADDRESS``, or a new local cluster
            of ``workers`` CPUs) or "pool" (``workers`` processes; 1: this process).
        workers: CPUs of a local Ray cluster, or pool processes.
        limit: at most this many workers (e.g. the number of tasks; a joined cluster gets one actor
            per CPU otherwise).
        initializer, initargs: run once in every worker before its first task (what a task would
            otherwise load each time: robots, configs); must be importable module-level functions.
        log_to_driver: Ray workers' output on the driver's stderr.
        context: the pool's multiprocessing context (default: spawn).

    Leaving the block stops the workers (at once when it is left by an exception, an interruption
    included) and, for a cluster started here, the cluster.

    The pool engine's runners also take tasks one at a time, for a caller that chooses its next
    task from the answers so far: ``submit(fn, item)`` returns a ticket, ``next_done()`` the next
    finished task's ``(ticket, result)`` (with one worker: in submission order, each task run as it
    is submitted). A task whose worker died has a :class:`~graspplan.errors.WorkerDied` as its
    result. Use either these or ``run(fn, items)`` at a time, not both.
    """
    check_engine(engine)
    if engine == "pool":
        n = min(workers, limit) if limit else workers
        if n <= 1:
            yield _SerialRunner(initializer, initargs)
            return
        with _PoolRunner(n, initializer, initargs, context).started() as runner:
            yield runner
        return
    t0 = time.perf_counter()
    with ray_session(address, num_cpus=workers, log_to_driver=log_to_driver):
        ray_runner = _RayRunner(limit, initializer, initargs, time.perf_counter() - t0)
        try:
            yield ray_runner
        finally:
            ray_runner.close()
