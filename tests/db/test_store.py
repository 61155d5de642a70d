"""The SQLite store: exact round trip, one transaction per object, refusal of files that are not ours."""

from __future__ import annotations

import sqlite3

import numpy as np
import pytest

from graspplan.db.build import object_record
from graspplan.db.sources import ObjectSource
from graspplan.db.store import APPLICATION_ID, SCHEMA_VERSION, GraspStore, SetInfo
from graspplan.errors import InputError
from graspplan.grasps import build_grasp_set
from graspplan.robot import load_robot

from .conftest import FAST, HAND, test_meshes


@pytest.fixture(scope="module")
def built():
    """(record, grasp set) of one cylinder, synthesised here."""
    mesh = test_meshes()["cyl_a"]
    grasp_set = build_grasp_set(load_robot(HAND), mesh, FAST, key="job-1")  # a build keys it so
    assert len(grasp_set) >= 3
    return object_record(ObjectSource("cyl_a.stl", 1.0, mesh_path="cyl_a.stl", digest="d"), mesh), grasp_set


def _store(path, built, job="job-1") -> GraspStore:
    store = GraspStore(path, create=True)
    record, grasp_set = built
    store.add_grasp_set(record, grasp_set, SetInfo(job, HAND, 1.5, "here"))
    return store


def test_round_trip_is_exact_and_ordered_by_epsilon(tmp_path, built):
    record, grasp_set = built
    with _store(tmp_path / "g.db", built):
        pass
    with GraspStore(tmp_path / "g.db", readonly=True) as store:
        ids, vectors = store.searchable(HAND, record.descriptor_version)
        assert len(ids) == 1
        np.testing.assert_array_equal(vectors[0], record.descriptor)
        stored = store.object(int(ids[0])).record
        np.testing.assert_array_equal(stored.T_obj_principal, record.T_obj_principal)
        np.testing.assert_array_equal(stored.inertia, record.inertia)
        assert stored.mesh_sha256 == record.mesh_sha256 and stored.volume == record.volume
        best = store.best_grasps(int(ids[0]), HAND)
        order = np.lexsort((np.arange(len(grasp_set)), -grasp_set.epsilon_l1))
        expected = grasp_set.subset(order)
        # the same set, best first; everything the set records survives exactly
        assert best.equals(expected)
        top = store.best_grasps(int(ids[0]), HAND, limit=2)
        assert top.equals(expected.subset(np.arange(2)))
        assert store.done_jobs() == {"job-1"}
        counts = store.counts()
        assert (counts.objects, counts.grasp_sets, counts.grasps) == (1, {HAND: 1}, {HAND: len(grasp_set)})


def test_file_is_in_wal_mode_with_our_header(tmp_path, built):
    _store(tmp_path / "g.db", built).close()
    conn = sqlite3.connect(tmp_path / "g.db")
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert conn.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    assert conn.execute("SELECT version FROM schema_version").fetchall() == [(SCHEMA_VERSION,)]
    plan = conn.execute("EXPLAIN QUERY PLAN SELECT id FROM grasps WHERE object_id = 1 AND hand = 'h' "
                        "ORDER BY epsilon_l1 DESC").fetchall()
    assert any("grasps_by_object" in row[-1] for row in plan)
    conn.close()


def test_a_failing_insert_leaves_nothing_behind(tmp_path, built):
    record, grasp_set = built
    store = _store(tmp_path / "g.db", built)
    broken = object_record(ObjectSource("other", 2.0, digest="e"), test_meshes()["cyl_b"])
    with pytest.raises(InputError):  # the job key is taken: the whole transaction rolls back
        store.add_grasp_set(broken, grasp_set, SetInfo("job-1", HAND, 1.0, "here"))
    counts = store.counts()
    assert counts.objects == 1 and counts.grasps[HAND] == len(grasp_set)
    store.add_failure("job-2", "bad.obj", HAND, "no triangles")
    assert store.done_jobs() == {"job-1", "job-2"}
    assert store.failures() == [("bad.obj", HAND, "no triangles")]
    store.close()


def _refused(path) -> str:
    with pytest.raises(InputError) as info:
        GraspStore(path, readonly=True)
    message = str(info.value)
    assert "\n" not in message and str(path) in message
    return message


def test_refuses_a_missing_text_or_foreign_file(tmp_path):
    assert "no such file" in _refused(tmp_path / "none.db")
    (tmp_path / "text.db").write_text("id,x\n1,2\n")
    assert "not an SQLite file" in _refused(tmp_path / "text.db")
    foreign = sqlite3.connect(tmp_path / "foreign.db")
    foreign.execute("CREATE TABLE objects (id INTEGER PRIMARY KEY, name TEXT)")
    foreign.commit()
    foreign.close()
    assert "foreign SQLite database" in _refused(tmp_path / "foreign.db")
    # create=True does not take over somebody else's database either
    with pytest.raises(InputError, match="foreign"):
        GraspStore(tmp_path / "foreign.db", create=True)


def test_refuses_a_newer_or_older_schema(tmp_path, built):
    for version, word in ((SCHEMA_VERSION + 1, "newer"), (SCHEMA_VERSION - 1, "older")):
        path = tmp_path / f"v{version}.db"
        _store(path, built).close()
        conn = sqlite3.connect(path)
        conn.execute("UPDATE schema_version SET version = ?", (version,))
        conn.commit()
        conn.close()
        assert word in _refused(path)


def test_refuses_a_corrupted_file(tmp_path, built):
    path = tmp_path / "g.db"
    _store(path, built).close()
    conn = sqlite3.connect(path)
    conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")  # everything into the main file
    conn.close()
    data = bytearray(path.read_bytes())
    page = 4096
    assert len(data) > 3 * page
    data[2 * page : 3 * page] = bytes(range(256)) * (page // 256)  # garbage over a whole page
    path.write_bytes(bytes(data))
    assert "corrupted" in _refused(path)
    truncated = tmp_path / "t.db"
    truncated.write_bytes(bytes(data[: page + 100]))
    assert "corrupted" in _refused(truncated)
