"""Running independent tasks on Ray or on a local process pool, results streamed back as they finish.

The grasp-database build and the bench sweep both map one function over many inputs and want each
result as soon as it exists (one writer stores it, a progress bar moves). :func:`task_runner`
gives them one interface for two engines:

- ``"ray"``: Ray (``ray`` on PyPI). Without an address a new local cluster is started on this
  machine (``ray.init(address="local")``, never somebody else's cluster found by autodetection);
  ``address`` or the ``RAY_ADDRESS`` environment variable joins an existing cluster, so the same
  command scales from a laptop to a cluster. An address that does not answer is an
  :class:`~graspplan.errors.InputError` within :data:`CONNECT_TIMEOUT_S` (Ray itself would retry
  for minutes). Tasks are submitted in a window of at most ``max_in_flight`` and collected with a
  ``ray.wait`` loop; Ray's object store is kept small (results are small).
- ``"pool"``: a local :class:`concurrent.futures.ProcessPoolExecutor` (spawned workers: no forked
  OMPL, pybullet or thread state), collected as they complete; with one worker, the calling
  process runs the tasks itself, one after the other.

Either way, ``run(fn, items)`` yields ``(index, result)`` pairs in completion order; an exception
raised by ``fn`` (or a worker that died) is yielded as the result, so the caller decides what a
failed task means. ``fn`` must be a module-level function of an importable module.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import logging
import multiprocessing
import os
import socket
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any
from urllib.parse import urlsplit

from graspplan.errors import InputError

log = logging.getLogger(__name__)

ENGINES = ("ray", "pool")
ADDRESS_ENV = "RAY_ADDRESS"
CONNECT_TIMEOUT_S = 30.0  # a cluster address that has not answered by then is refused
_PROBE_TIMEOUT_S = 5.0
OBJECT_STORE_BYTES = 128 * 1024**2  # a local cluster's object store: results are small
# Environment variables a Ray worker must see as the driver does (the graspplan cache: assembled
# URDFs, collision matrices, grasp sets).
_FORWARDED_ENV = ("GRASPPLAN_CACHE",)

Runner = Callable[[Callable[[Any], Any], Sequence[Any]], Iterator[tuple[int, Any]]]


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


def _probe(address: str, timeout: float) -> None:
    """InputError unless a Ray cluster answers at ``address`` within ``timeout`` s: something must
    accept a TCP connection at its host and port and, for a GCS address (not ray://), Ray's GCS
    client must get the cluster's id from it. The GCS check runs in a daemon thread, because Ray's
    client blocks in C++ for about 35 s per attempt at an address that accepts connections but does
    not answer; ray.init itself must then run in the main thread (it breaks when run elsewhere)."""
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
    from ray._raylet import GcsClient

    box: dict[str, Any] = {}

    def ask() -> None:
        try:
            box["cluster_id"] = GcsClient(address=f"{host}:{port}").cluster_id
        except Exception as exc:  # handed to the caller
            box["error"] = exc

    thread = threading.Thread(target=ask, name="ray-gcs-probe", daemon=True)
    thread.start()
    thread.join(max(timeout - (time.monotonic() - t0), 1.0))
    if thread.is_alive():
        raise InputError(f"Ray cluster at {address} did not answer within {timeout:.0f} s (something listens "
                         "there, but not a Ray head node)", field="--address")
    if "error" in box:
        first = str(box["error"]).splitlines()[0] if str(box["error"]) else type(box["error"]).__name__
        raise InputError(f"Ray cluster at {address} does not answer ({first})", field="--address")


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
    address = address or os.environ.get(ADDRESS_ENV) or None
    env = {k: os.environ[k] for k in _FORWARDED_ENV if k in os.environ}
    kwargs: dict[str, Any] = dict(include_dashboard=False, log_to_driver=log_to_driver, configure_logging=False,
                                  runtime_env={"env_vars": env} if env else None)
    if address is None:
        # Ray starts its workers at niceness 15 by default, so on a shared machine its tasks yield
        # the CPU to everything else while a process pool's workers do not: a local cluster's
        # workers run at the caller's priority, like the pool's (Ray's own job runner does the same).
        kwargs.update(address="local", num_cpus=num_cpus, object_store_memory=object_store_memory,
                      _system_config={"worker_niceness": 0})
    else:
        _probe(address, CONNECT_TIMEOUT_S)
        kwargs.update(address=address)
    t0 = time.monotonic()
    try:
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


def ray_runner(max_in_flight: int | None = None, num_cpus: float = 1.0) -> Runner:
    """A runner for the connected Ray cluster: each item one task of ``num_cpus`` CPUs; at most
    ``max_in_flight`` submitted at once (default twice the cluster's CPUs)."""
    import ray

    def run(fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        remote = ray.remote(num_cpus=num_cpus, max_retries=0)(fn)
        window = max_in_flight or max(2, 2 * int(ray.cluster_resources().get("CPU", 1)))
        pending: dict[Any, int] = {}
        following = iter(range(len(items)))
        try:
            for i in following:
                pending[remote.remote(items[i])] = i
                if len(pending) >= window:
                    break
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1)
                ref = ready[0]
                i = pending.pop(ref)
                try:
                    result = ray.get(ref)
                except Exception as exc:  # the task raised, or its worker died
                    result = getattr(exc, "cause", None) or exc
                next_i = next(following, None)
                if next_i is not None:
                    pending[remote.remote(items[next_i])] = next_i
                yield i, result
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)

    return run


def pool_runner(workers: int) -> Runner:
    """A runner on ``workers`` local processes (spawned); with one worker, in this process."""

    def serial(fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        for i, item in enumerate(items):
            try:
                result = fn(item)
            except Exception as exc:  # as a pool would hand it back
                result = exc
            yield i, result

    def run(fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context) as pool:
            futures = {pool.submit(fn, item): i for i, item in enumerate(items)}
            try:
                for future in concurrent.futures.as_completed(futures):
                    try:
                        result = future.result()
                    except Exception as exc:  # the task raised, or the pool broke
                        result = exc
                    yield futures[future], result
            finally:  # stopped early (an error, an interrupt): drop what has not started
                pool.shutdown(wait=False, cancel_futures=True)

    return serial if workers <= 1 else run


@contextlib.contextmanager
def task_runner(engine: str, *, address: str | None = None, workers: int = 2,
                log_to_driver: bool = False) -> Iterator[Runner]:
    """The runner of ``engine`` for the block ("ray": a session joined or started with ``workers``
    CPUs when local; "pool": ``workers`` processes)."""
    check_engine(engine)
    if engine == "pool":
        yield pool_runner(workers)
        return
    with ray_session(address, num_cpus=workers, log_to_driver=log_to_driver):
        yield ray_runner()
