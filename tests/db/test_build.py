"""Building: folders of meshes, failures recorded, resuming (also after a killed build), engines agree."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from graspplan.db import GraspStore, build_database, folder_sources
from graspplan.errors import InputError, RobotError

from .conftest import FAST, HAND, write_meshes

TINY = FAST.model_copy(update={"max_hypotheses": 4})


def _by_source(path) -> dict:
    """source -> its grasp set for HAND, every grasp, best first."""
    with GraspStore(path, readonly=True) as store:
        return {source: store.best_grasps(ids[0], HAND) for source, ids in store.objects_by_source().items()}


def test_a_folder_without_meshes_is_refused(tmp_path):
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "notes.txt").write_text("no meshes here")
    with pytest.raises(InputError, match="no mesh files") as info:
        folder_sources(tmp_path / "empty")
    assert str(tmp_path / "empty") in str(info.value) and "--pool" in str(info.value)
    with pytest.raises(InputError, match="not a folder"):
        folder_sources(tmp_path / "missing")


def test_unknown_hand_is_refused_before_anything_is_written(tmp_path, mesh_folder):
    with pytest.raises(RobotError, match="unknown robot 'three_finger_thing'"):
        build_database(tmp_path / "g.db", folder_sources(mesh_folder), [HAND, "three_finger_thing"], TINY,
                       engine="pool", workers=1)
    assert not (tmp_path / "g.db").exists()


def test_bad_meshes_are_recorded_and_the_build_goes_on_then_resumes(tmp_path):
    folder = tmp_path / "meshes"
    write_meshes(folder, {"cyl_b", "caps_b"})
    (folder / "garbage.obj").write_text("this is not a mesh\n")
    # two triangles folded open like a book: not watertight, and its convex hull is no stand-in
    (folder / "vee.obj").write_text("v 0 0 0\nv 0.1 0 0\nv 0.05 0.1 0.1\nv 0.05 -0.1 0.1\nf 1 2 3\nf 2 1 4\n")
    (folder / "same_as_cyl_b.stl").write_bytes((folder / "cyl_b.stl").read_bytes())  # built once
    sources = folder_sources(folder)
    assert len(sources) == 5
    db = tmp_path / "g.db"
    first = build_database(db, sources, [HAND], TINY, engine="pool", workers=1)
    assert (first.jobs, first.built, first.failed, first.skipped, first.errors) == (4, 2, 2, 0, ())
    reasons = {source.rsplit("/", 1)[-1]: reason for source, _, reason in first.failures}
    assert set(reasons) == {"garbage.obj", "vee.obj"}
    assert "no triangles" in reasons["garbage.obj"]
    assert "not watertight and its convex hull departs from it" in reasons["vee.obj"]
    with GraspStore(db, readonly=True) as store:
        assert sorted(s.rsplit("/", 1)[-1] for s, _, _ in store.failures()) == ["garbage.obj", "vee.obj"]
        assert store.counts().objects == 2
    again = build_database(db, sources, [HAND], TINY, engine="pool", workers=1)
    assert (again.built, again.failed, again.skipped) == (0, 0, 4)


def test_the_pool_engine_builds_what_one_process_builds(tmp_path):
    folder = tmp_path / "meshes"
    write_meshes(folder, {"cyl_a", "cyl_b", "caps_a"})
    sources = folder_sources(folder)
    serial = build_database(tmp_path / "serial.db", sources, [HAND], TINY, engine="pool", workers=1)
    pooled = build_database(tmp_path / "pool.db", sources, [HAND], TINY, engine="pool", workers=2)
    assert serial.built == pooled.built == 3
    a, b = _by_source(tmp_path / "serial.db"), _by_source(tmp_path / "pool.db")
    assert a.keys() == b.keys()
    for source in a:
        assert a[source].equals(b[source])
    with GraspStore(tmp_path / "pool.db", readonly=True) as store:
        workers = {row[0] for row in store._conn.execute("SELECT worker FROM grasp_sets")}
    assert all(":" in w and not w.startswith("ray:") for w in workers)


def _grasp_set_rows(path) -> int:
    try:
        conn = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=1.0)
        try:
            return conn.execute("SELECT COUNT(*) FROM grasp_sets").fetchone()[0]
        finally:
            conn.close()
    except sqlite3.Error:
        return 0  # not created yet


def test_a_killed_build_resumes_with_nothing_lost_and_nothing_twice(tmp_path):
    folder = tmp_path / "meshes"
    names = ["cyl_a", "cyl_b", "cyl_c", "caps_a", "caps_b", "cone"]
    write_meshes(folder, set(names))
    db = tmp_path / "killed.db"
    command = [sys.executable, "-m", "graspplan.cli", "db", "build", "--pool", str(folder), "--hands", HAND,
               "--db", str(db), "--engine", "pool", "--workers", "1", "--hypotheses", "4", "--no-progress"]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 600
        while _grasp_set_rows(db) < 2 and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert process.poll() is None, "the build finished before it could be killed"
        os.kill(process.pid, signal.SIGKILL)  # mid-build: between or inside transactions
        process.wait(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    done_before = _grasp_set_rows(db)
    assert 2 <= done_before < len(names)
    resumed = subprocess.run(command, capture_output=True, text=True, timeout=900)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{len(names) - done_before} object/hand grasp sets built" in resumed.stdout
    assert f"{done_before} already there" in resumed.stdout

    conn = sqlite3.connect(db)
    rows = conn.execute("SELECT o.source, COUNT(*), SUM(s.n_grasps) FROM grasp_sets s JOIN objects o "
                        "ON o.id = s.object_id GROUP BY o.source").fetchall()
    per_set = conn.execute("SELECT s.n_grasps, (SELECT COUNT(*) FROM grasps g WHERE g.set_id = s.id) "
                           "FROM grasp_sets s").fetchall()
    conn.close()
    assert sorted(r[0].rsplit("/", 1)[-1] for r in rows) == sorted(f"{n}.stl" for n in names)
    assert all(count == 1 for _, count, _ in rows)  # every object once
    assert all(n == stored for n, stored in per_set)  # every set complete
    # and the same grasps as a build nobody interrupted
    reference = tmp_path / "reference.db"
    from graspplan.db.build import DATABASE_SYNTHESIS

    params = DATABASE_SYNTHESIS.model_copy(update={"max_hypotheses": 4})  # what --hypotheses 4 asks for
    build_database(reference, folder_sources(folder), [HAND], params, engine="pool", workers=1)
    killed, uninterrupted = _by_source(db), _by_source(reference)
    assert killed.keys() == uninterrupted.keys()
    for source in killed:
        assert killed[source].equals(uninterrupted[source])
