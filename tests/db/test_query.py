"""Queries: nearest objects by descriptor, transferred grasps re-checked on the query, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from graspplan.db import GraspDatabase
from graspplan.db.descriptor import descriptor_distance, shape_descriptor
from graspplan.db.sources import load_query_mesh
from graspplan.errors import InputError, RobotError
from graspplan.grasp import Contact, analyze

from .conftest import HAND, random_transform, test_meshes


def test_neighbours_are_the_nearest_descriptors(small_db):
    query = test_meshes()["cone"]
    with GraspDatabase(small_db) as db:
        ids, vectors = db.store.searchable(HAND, 1)
        expected = np.argsort(descriptor_distance(shape_descriptor(query).vector(), vectors), kind="stable")[:3]
        found = db.nearest(shape_descriptor(query), HAND, 3)
    assert [object_id for object_id, _ in found] == [int(ids[i]) for i in expected]
    assert [d for _, d in found] == sorted(d for _, d in found)


def test_a_moved_copy_of_a_stored_object_finds_it_and_its_grasps(small_db, mesh_folder):
    rng = np.random.default_rng(0)
    mesh = load_query_mesh(mesh_folder / "cyl_a.stl")  # as the build loaded it
    T = random_transform(rng)
    moved = mesh.copy()
    moved.apply_transform(T)
    with GraspDatabase(small_db) as db:
        result = db.query(moved, HAND, k=3, grasps_per_object=3)
        stored_best = db.store.best_grasps(result.neighbours[0].object_id, HAND, 1).epsilon_l1[0]
    nearest = result.neighbours[0]
    assert nearest.source.endswith("cyl_a.stl") and nearest.distance < 1e-6
    assert result.n_candidates == sum(n.n_candidates for n in result.neighbours) == 9
    # the nearest object's grasps come back on its moved copy, in force closure, about as good
    from_nearest = result.candidate_origin[:, 0] == 0
    assert np.count_nonzero(from_nearest) == 3
    grasps = result.grasp_set
    assert len(grasps) == result.n_force_closure >= 3
    assert np.all(grasps.force_closure) and np.all(np.diff(grasps.epsilon_l1) <= 0)
    assert grasps.epsilon_l1[0] == pytest.approx(stored_best, rel=0.25)
    assert result.first_fc_s is not None and result.first_fc_s <= result.total_s


def test_transferred_grasps_are_analysed_on_the_query_mesh(small_db):
    query = test_meshes()["cone"]
    with GraspDatabase(small_db) as db:
        result = db.query(query, HAND, k=2, grasps_per_object=2)
    grasps = result.grasp_set
    assert len(grasps) >= 1
    for i in range(len(grasps)):
        p, n, _ = grasps.contacts_of(i)
        # contacts lie on the cone's surface...
        assert np.abs(query.nearest.signed_distance(p)).max() < 2e-3
        # ...and the stored epsilon is what the analysis core says of them on the cone
        contacts = [Contact(position=pk, normal=nk, model=grasps.contact_model, friction=grasps.friction,
                            torsional_friction=grasps.torsional_friction) for pk, nk in zip(p, n)]
        again = analyze(contacts, center_of_mass=grasps.center_of_mass, torque_scale=grasps.torque_scale,
                        cone_edges=8)
        assert again.force_closure and again.epsilon_l1 == pytest.approx(grasps.epsilon_l1[i], rel=1e-9)
    np.testing.assert_allclose(grasps.center_of_mass, query.center_mass, atol=1e-12)


def test_queries_are_deterministic(small_db):
    query = test_meshes()["cone"]
    with GraspDatabase(small_db) as first:
        a = first.query(query, HAND, k=3, grasps_per_object=2)
    with GraspDatabase(small_db) as second:
        b = second.query(query.copy(), HAND, k=3, grasps_per_object=2)
        c = second.query(query, HAND, k=3, grasps_per_object=2)
    assert a.grasp_set.equals(b.grasp_set) and a.grasp_set.equals(c.grasp_set)
    assert [n.object_id for n in a.neighbours] == [n.object_id for n in b.neighbours]
    np.testing.assert_array_equal(a.candidate_origin, b.candidate_origin)


def test_bad_queries_are_refused(small_db):
    with GraspDatabase(small_db) as db:
        with pytest.raises(InputError, match="no grasps for hand 'panda_barrett'.*panda_gripper"):
            db.query(test_meshes()["cone"], "panda_barrett")
        with pytest.raises(RobotError, match="unknown robot"):
            db.query(test_meshes()["cone"], "no_such_robot")
        with pytest.raises(InputError, match="k"):
            db.query(test_meshes()["cone"], HAND, k=0)
        open_mesh = test_meshes()["cone"].copy()
        open_mesh.update_faces(np.arange(len(open_mesh.faces)) > 0)  # one triangle missing: not watertight
        with pytest.raises(InputError, match="watertight"):
            db.query(open_mesh, HAND)


def test_a_database_being_built_by_another_process_is_queried_read_only(small_db, tmp_path):
    # the coordinator's case: query timings on a database a long build is still writing (WAL readers)
    import shutil
    import subprocess
    import sys

    from graspplan.db import GraspStore

    db = tmp_path / "growing.db"
    shutil.copyfile(small_db, db)  # checkpointed: one file
    folder = tmp_path / "more"
    folder.mkdir()
    for i, scale in enumerate((0.8, 0.85, 0.9, 0.95, 1.05, 1.1)):
        mesh = test_meshes()["cyl_b" if i % 2 else "caps_b"].copy()
        mesh.apply_scale(scale)
        mesh.export(folder / f"more_{i}.stl")
    with GraspStore(db, readonly=True) as store:
        before = store.counts().objects
    writer = subprocess.Popen([sys.executable, "-m", "graspplan.cli", "db", "build", "--pool", str(folder), "--hands",
                               HAND, "--db", str(db), "--engine", "pool", "--workers", "1", "--hypotheses", "4",
                               "--no-progress"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    seen = []
    try:
        while writer.poll() is None or not seen:
            with GraspDatabase(db) as reader:  # opened afresh each time, as the CLI and bench_db --db do
                result = reader.query(test_meshes()["cone"], HAND, k=3, grasps_per_object=2)
                seen.append(reader.store.counts().objects)
            assert len(result.neighbours) == 3
    finally:
        _, stderr = writer.communicate(timeout=900)
    assert writer.returncode == 0, stderr
    with GraspStore(db, readonly=True) as store:
        after = store.counts().objects
    assert after == before + 6
    assert seen == sorted(seen) and before <= seen[0] and seen[-1] <= after
    assert any(before < n < after for n in seen), seen  # read while the build was writing
