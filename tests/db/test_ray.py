"""The build on Ray: a two-node local cluster builds a database, every object arriving once; an
address that does not answer is refused within 30 s."""

from __future__ import annotations

import socket
import time

import pytest

from graspplan.db import GraspStore, build_database, folder_sources
from graspplan.distributed import CONNECT_TIMEOUT_S, task_runner
from graspplan.errors import InputError

from .conftest import FAST, HAND, test_meshes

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
def test_an_address_that_accepts_but_is_not_ray_is_refused_within_30_s():
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen(8)
        t0 = time.monotonic()
        with pytest.raises(InputError, match="did not answer within 30 s"):
            with task_runner("ray", address=f"127.0.0.1:{server.getsockname()[1]}"):
                pass
        # a bound on the wait, not a speed claim: Ray on its own blocks here for minutes
        assert time.monotonic() - t0 < 2 * CONNECT_TIMEOUT_S


def test_a_malformed_address_is_refused():
    with pytest.raises(InputError, match="expected a Ray address HOST:PORT"):
        with task_runner("ray", address="no-port-here"):
            pass


def test_a_local_clusters_tasks_run_at_the_callers_priority():
    import os

    # Ray's default worker niceness (15) would let every other process on a shared machine go first
    with task_runner("ray", workers=1) as run:
        [(index, niceness)] = list(run(lambda _: os.nice(0), [None]))
    assert (index, niceness) == (0, os.nice(0))
