"""The build on Ray: a two-node local cluster builds a database, every object arriving once; Ray
and the process pool build the same grasps, on workers set up once; a worker that dies costs its
task only; an address that does not answer is refused within 30 s."""

from __future__ import annotations

import os
import socket
import time

import pytest

from graspplan.db import GraspStore, build_database, folder_sources
from graspplan.db.build import load_build_robots
from graspplan.distributed import CONNECT_TIMEOUT_S, task_runner
from graspplan.errors import InputError, WorkerDied
from graspplan.robot.registry import _load_robot

from .conftest import FAST, HAND, test_meshes, write_meshes

SMALL_STORE = 80 * 1024**2  # bytes of object store per node: results are small


@pytest.fixture
def ten_meshes(tmp_path):
    """Ten distinct meshes: the eight test meshes and two of them scaled (other content)."""
    folder = tmp_path / "meshes"
    folder.mkdir()
    meshes = test_meshes()
    for name, mesh in meshes.items():
        mesh.export(folder / f"{name}.stl")
    for name, scale in (("cyl_a", 0.9), ("caps_a", 1.1)):
        scaled = meshes[name].copy()
        scaled.apply_scale(scale)
        scaled.export(folder / f"{name}_x{scale}.stl")
    return folder


def test_a_two_node_cluster_builds_every_object_once(tmp_path, ten_meshes):
    import ray
    from ray.cluster_utils import Cluster

    cluster = Cluster(initialize_head=True, head_node_args={
        "num_cpus": 1, "object_store_memory": SMALL_STORE, "include_dashboard": False})
    try:
        cluster.add_node(num_cpus=1, object_store_memory=SMALL_STORE)
        cluster.wait_for_nodes()
        ray.init(address=cluster.address, include_dashboard=False, log_to_driver=False)
        assert len([n for n in ray.nodes() if n["Alive"]]) == 2
        sources = folder_sources(ten_meshes)
        assert len(sources) == 10
        params = FAST.model_copy(update={"max_hypotheses": 3})
        summary = build_database(tmp_path / "g.db", sources, [HAND], params, engine="ray")
        nodes = {n["NodeID"] for n in ray.nodes() if n["Alive"]}
    finally:
        ray.shutdown()
        cluster.shutdown()
    assert (summary.jobs, summary.built, summary.failed, summary.errors) == (10, 10, 0, ())
    with GraspStore(tmp_path / "g.db", readonly=True) as store:
        rows = store._conn.execute("SELECT o.source, COUNT(*), s.worker FROM grasp_sets s JOIN objects o "
                                   "ON o.id = s.object_id GROUP BY o.source").fetchall()
    assert sorted(r[0] for r in rows) == sorted(s.source for s in sources)  # every object...
    assert all(r[1] == 1 for r in rows)  # ...once
    workers = {r[2] for r in rows}
    assert {w.removeprefix("ray:") for w in workers} == nodes  # built on both nodes


def _by_source(path) -> dict:
    """source -> (its grasp set for HAND, times it was built)."""
    with GraspStore(path, readonly=True) as store:
        sets = store.grasp_sets()
        return {source: (store.best_grasps(object_id, hand), sum(s[1] == source for s in sets))
                for object_id, source, hand in sets}


def test_ray_and_the_pool_build_the_same_grasps_every_object_once(tmp_path):
    folder = tmp_path / "meshes"
    write_meshes(folder, {"cyl_a", "cyl_b", "caps_a", "box_b", "cone"})
    sources = folder_sources(folder)
    params = FAST.model_copy(update={"max_hypotheses": 4})
    summaries = {engine: build_database(tmp_path / f"{engine}.db", sources, [HAND], params, engine=engine, workers=2)
                 for engine in ("pool", "ray")}
    for engine, summary in summaries.items():
        assert (summary.built + summary.failed, summary.errors, summary.workers) == (5, (), 2), engine
        assert len(summary.task_s) == 5 and all(w > 0 and c > 0 for w, c in summary.task_s)
    assert summaries["ray"].connect_s > 0 and summaries["pool"].connect_s == 0
    pool, ray_ = _by_source(tmp_path / "pool.db"), _by_source(tmp_path / "ray.db")
    assert pool.keys() == ray_.keys() == {s.source for s in sources} - {f for f, _, _ in summaries["pool"].failures}
    for source in pool:
        assert pool[source][1] == ray_[source][1] == 1  # every object once
        assert pool[source][0].equals(ray_[source][0])  # grasp for grasp
    with GraspStore(tmp_path / "ray.db", readonly=True) as store:
        workers = {row[0] for row in store._conn.execute("SELECT worker FROM grasp_sets")}
    assert all(w.startswith("ray:") for w in workers)


def _robot_loads(_item) -> tuple[int, int]:
    """(this process, robots loaded in it so far): a pool task (importable, pickled by reference)."""
    return os.getpid(), _load_robot.cache_info().misses


@pytest.mark.parametrize("engine", ["pool", "ray"])
def test_workers_load_the_robots_once_before_any_task(engine):
    # on Ray a lambda (pickled by value: this test module is not importable in Ray's workers)
    fn = _robot_loads if engine == "pool" else (lambda _item: (os.getpid(), _load_robot.cache_info().misses))
    with task_runner(engine, workers=2, initializer=load_build_robots, initargs=([HAND],)) as run:
        assert run.workers == 2 and run.startup_s > 0
        first = [result for _, result in run(fn, range(6))]
        again = [result for _, result in run(fn, range(4))]  # the same workers, still set up
    assert len({pid for pid, _ in first + again}) == 2 and os.getpid() not in {pid for pid, _ in first}
    assert {loads for _, loads in first + again} == {1}  # loaded by the initializer, never by a task


def test_a_ray_worker_that_dies_is_replaced_and_the_rest_goes_on():
    def task(item):  # a lambda-like closure: pickled by value for Ray's workers
        if item == 1:
            os._exit(1)  # as a crash in a C library would end the worker's process
        return item

    with task_runner("ray", workers=2) as run:
        results = dict(run(task, range(6)))
        again = dict(run(task, [0, 2, 3, 4]))  # on the actor that replaced the dead one, and the other
    assert sorted(results) == list(range(6))  # every item answered once, the crash among them
    assert isinstance(results[1], Exception)
    lost = [i for i, r in results.items() if isinstance(r, Exception)]
    assert len(lost) <= 1 + 1  # the crashed call, and at most the one queued behind it on that actor
    assert all(results[i] == i for i in results if i not in lost)
    assert again == {0: 0, 1: 2, 2: 3, 3: 4}  # (index, result)


def _exit_on_one(item: int) -> int:
    """A pool task (importable) whose process ends on item 1, as a crash in a C library would."""
    if item == 1:
        os._exit(1)
    return item


def test_a_pool_worker_that_dies_costs_its_task_only_and_the_pool_goes_on():
    with task_runner("pool", workers=2) as run:
        results = dict(run(_exit_on_one, range(6)))
        again = dict(run(_exit_on_one, [0, 2, 3, 4]))  # on the worker started in its place, and the other
    assert sorted(results) == list(range(6))  # every item answered once, the crash among them
    assert isinstance(results[1], WorkerDied) and results[1].exitcode == 1  # the status os._exit gave
    assert "died (exit status 1)" in str(results[1])
    assert all(results[i] == i for i in results if i != 1)  # the other worker's tasks, and the queued ones
    assert again == {0: 0, 1: 2, 2: 3, 3: 4}  # (index, result)


def _square_or_exit_on_one(item: int) -> int:
    if item == 1:
        os._exit(7)
    if item < 0:
        raise ValueError(f"negative: {item}")
    return item * item


def _answers(run, tickets: dict[int, int]) -> dict[int, object]:
    answers = {}
    while len(answers) < len(tickets):
        ticket, result = run.next_done()
        answers[tickets[ticket]] = result
    return answers


def test_a_pool_takes_tasks_one_at_a_time_and_names_the_one_whose_worker_died():
    """submit / next_done (the oracle's way): every task answered once by its ticket, the one whose
    worker ended with status 7 as a WorkerDied saying so, and a task submitted after the answers
    runs on the worker started in the dead one's place."""
    with task_runner("pool", workers=2) as run:
        answers = _answers(run, {run.submit(_square_or_exit_on_one, i): i for i in [0, 1, 2, 3, -4]})
        later = _answers(run, {run.submit(_square_or_exit_on_one, i): i for i in [5, 6]})
        with pytest.raises(ValueError, match="no task is pending"):
            run.next_done()
    assert isinstance(answers[1], WorkerDied) and answers[1].exitcode == 7
    assert isinstance(answers[-4], ValueError) and str(answers[-4]) == "negative: -4"
    assert {i: answers[i] for i in (0, 2, 3)} == {0: 0, 2: 4, 3: 9} and later == {5: 25, 6: 36}


def test_one_worker_answers_tasks_one_at_a_time_in_this_process_in_order():
    with task_runner("pool", workers=1) as run:
        tickets = [run.submit(_square_or_exit_on_one, i) for i in [2, -1, 3]]
        done = [run.next_done() for _ in tickets]
    assert [ticket for ticket, _ in done] == tickets
    assert done[0][1] == 4 and isinstance(done[1][1], ValueError) and done[2][1] == 9


def _refuse(_name: str) -> None:
    raise ValueError("no robots here")


def test_a_pool_initializer_that_fails_is_raised_as_the_block_starts():
    with pytest.raises(ValueError, match="no robots here"):
        with task_runner("pool", workers=2, initializer=_refuse, initargs=("x",)):
            pytest.fail("the block ran without its workers set up")


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_an_address_nobody_listens_at_is_refused_at_once():
    t0 = time.monotonic()
    with pytest.raises(InputError, match="does not answer") as info:
        with task_runner("ray", address=f"127.0.0.1:{_closed_port()}"):
            pass
    assert time.monotonic() - t0 < CONNECT_TIMEOUT_S  # refused, not retried (Ray alone retries for minutes)
    assert "--address" in str(info.value) and "\n" not in str(info.value)


@pytest.mark.slow
def test_an_address_that_accepts_but_is_not_ray_is_refused_in_time():
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen(8)
        t0 = time.monotonic()
        with pytest.raises(InputError, match=f"did not answer within {CONNECT_TIMEOUT_S:.0f} s"):
            with task_runner("ray", address=f"127.0.0.1:{server.getsockname()[1]}"):
                pass
        # a bound on the wait, not a speed claim: Ray on its own blocks here for minutes
        assert time.monotonic() - t0 < 2 * CONNECT_TIMEOUT_S


def test_the_cli_refuses_an_address_that_is_not_ray_in_one_line(tmp_path, mesh_folder):
    import subprocess
    import sys

    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen(8)
        address = f"127.0.0.1:{server.getsockname()[1]}"
        result = subprocess.run([sys.executable, "-m", "graspplan.cli", "db", "build", "--pool", str(mesh_folder),
                                 "--hands", HAND, "--db", str(tmp_path / "g.db"), "--address", address],
                                capture_output=True, text=True, timeout=300)
    assert result.returncode == 2
    assert result.stderr.splitlines() == [f"graspplan db: error: --address: Ray cluster at {address} did not answer "
                                          f"within {CONNECT_TIMEOUT_S:.0f} s (something listens there, but not a "
                                          "Ray head node)"]  # Ray's own log of its attempts is not shown
    assert not (tmp_path / "g.db").exists()  # refused before anything was written


def test_a_malformed_address_is_refused():
    with pytest.raises(InputError, match="expected a Ray address HOST:PORT"):
        with task_runner("ray", address="no-port-here"):
            pass


def test_a_local_clusters_tasks_run_at_the_callers_priority():
    # Ray's default worker niceness (15) would let every other process on a shared machine go first
    with task_runner("ray", workers=1) as run:
        [(index, niceness)] = list(run(lambda _: os.nice(0), [None]))
    assert (index, niceness) == (0, os.nice(0))
