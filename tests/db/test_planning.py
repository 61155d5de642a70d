"""``grasps: {source: database}``: the ranked baseline plans to the database's transferred grasps and
Grasp-RRT tries them as its first grasp hypotheses."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from graspplan.errors import ConfigError

from .conftest import FAST, HAND

BOX_CONFIG = Path(__file__).resolve().parents[1] / "experiment" / "box_barrett.yaml"
SCENE = """\
name: cylinder_on_table
robot: panda_gripper
target:
  name: can
  primitive: {type: cylinder, radius: 0.022, height: 0.09}
  pose: {xyz: [0.5, 0.0, 0.045], rpy: [0.0, 0.0, 0.4]}
  mass: 0.2
  friction: 0.8
  torsional_friction: 0.004
obstacles:
  - name: table
    primitive: {type: box, extents: [0.6, 0.8, 0.04]}
    pose: {xyz: [0.55, 0.0, -0.02]}
"""


@pytest.fixture(scope="module")
def planning_db(tmp_path_factory):
    """A scene with a can on a table, and a database holding a slightly larger can, a capsule and a
    box for the gripper (the scene's can itself is not in it)."""
    from graspplan.db import build_database, folder_sources

    root = tmp_path_factory.mktemp("planning")
    (root / "scene.yaml").write_text(SCENE)
    meshes = root / "meshes"
    meshes.mkdir()
    trimesh.creation.cylinder(radius=0.024, height=0.10, sections=32).export(meshes / "can.stl")
    trimesh.creation.capsule(radius=0.02, height=0.05, count=[10, 10]).export(meshes / "capsule.stl")
    trimesh.creation.box(extents=(0.05, 0.05, 0.10)).export(meshes / "box.stl")
    # enough approach directions that some of them suit an arm reaching over a table
    params = FAST.model_copy(update={"n_normal": 24})
    build_database(root / "grasps.db", folder_sources(meshes), [HAND], params, engine="pool", workers=1)
    return root


def _config(root: Path, planner: str, **grasps):
    from graspplan.experiment.config import load_config

    grasps_yaml = ", ".join(f"{k}: {v}" for k, v in {"source": "database", "db": "grasps.db", **grasps}.items())
    path = root / f"{planner}.yaml"
    path.write_text(f"extends: {BOX_CONFIG}\nscene: scene.yaml\nrobot: {HAND}\n"
                    f"planner: {{name: {planner}, preshape: wide}}\ngrasps: {{{grasps_yaml}}}\nseed: 0\n")
    return load_config(path)


def _angle(R_a: np.ndarray, R_b: np.ndarray) -> float:
    return float(Rotation.from_matrix(R_a.T @ R_b).magnitude())


def test_the_baseline_plans_to_a_transferred_grasp(planning_db):
    from graspplan.experiment.pipeline import prepare, run_planner

    config = _config(planning_db, "ranked_rrtconnect", k=2, grasps_per_object=12)
    assert config.grasps.db == str(planning_db / "grasps.db")  # relative to the config file
    prepared = prepare(config, planner="ranked_rrtconnect")
    grasps = prepared.grasp_set
    assert grasps is not None and len(grasps) >= 1 and set(grasps.source) == {2}  # "transfer"
    ranked = prepared.ranking.complete()  # the ranking is of the transferred grasps
    assert len(ranked) == len(grasps)
    T_world_obj = prepared.scene.target.T_world_obj
    for r in ranked.grasps:
        np.testing.assert_allclose(r.T_world_tcp, T_world_obj @ grasps.T_obj_tcp[r.index], atol=1e-12)
    result = run_planner(prepared)
    assert result.solved, result.message
    planned = result.grasp.T_world_tcp
    poses = T_world_obj @ grasps.T_obj_tcp
    errors = [(np.linalg.norm(T[:3, 3] - planned[:3, 3]), _angle(T[:3, :3], planned[:3, :3])) for T in poses]
    assert min(errors) < (2e-3, 2e-2)  # IK reached one of the transferred poses


def test_grasp_rrt_starts_from_the_transferred_grasps(planning_db):
    from graspplan.experiment.pipeline import prepare, run_planner

    config = _config(planning_db, "grasp_rrt", k=2, grasps_per_object=12)
    prepared = prepare(config, planner="grasp_rrt")
    hypotheses = prepared.problem.grasp_hypotheses
    assert hypotheses is not None and len(hypotheses) == len(prepared.grasp_set) >= 1
    np.testing.assert_allclose(hypotheses, prepared.scene.target.T_world_obj @ prepared.grasp_set.T_obj_tcp)
    result = run_planner(prepared)
    assert result.solved, result.message
    # the grasp was entered with a transferred grasp's orientation, held fixed along its approach axis
    R = result.grasp.T_world_tcp[:3, :3]
    assert min(_angle(T[:3, :3], R) for T in hypotheses) < 2e-2
    assert result.stats.grasp_hypotheses <= len(hypotheses)  # found before the planner made its own


def test_database_source_needs_a_database(planning_db):
    from graspplan.experiment.config import load_config

    path = planning_db / "nodb.yaml"
    path.write_text(f"extends: {BOX_CONFIG}\ngrasps: {{source: database}}\n")
    with pytest.raises(ConfigError, match="grasps.*needs db"):
        load_config(path)
