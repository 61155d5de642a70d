"""One geometry for planning, analysis and physics: a concave target's planned contacts lie on the
convex parts the physics world simulates it as (pybullet measures, not fcl)."""

from pathlib import Path

import numpy as np
import pybullet as pb
import pytest
import yaml

import graspplan
from graspplan.geometry import convex_parts
from graspplan.sim.bullet_world import BulletWorld

from .test_decomposition import u_mesh

ROOT = Path(__file__).resolve().parents[2]
CONFIGS, SCENES = ROOT / "configs", ROOT / "envs" / "scenes"
ON_SURFACE_M = 1e-3  # the brief's bound: contacts within 1 mm of the simulated geometry


@pytest.fixture(scope="module")
def u_scene(tmp_path_factory):
    """A U-shaped block (a slot 4 cm wide between two 2 cm walls, in one concave piece, so physics
    decomposes it) standing on a table."""
    root = tmp_path_factory.mktemp("one_geometry")
    u_mesh().export(root / "u.obj")
    scene = {
        "name": "u_on_table", "robot": "panda_gripper",
        "target": {"name": "u", "mesh": {"path": "u.obj", "scale": 1.0},
                   "pose": {"xyz": [0.5, 0.05, 0.0005], "rpy": [1.5707963, 0.0, 0.0]}, "mass": 0.1, "friction": 0.8},
        "obstacles": [{"name": "table", "primitive": {"type": "box", "extents": [0.6, 0.8, 0.04]},
                       "pose": {"xyz": [0.6, 0.0, -0.02]}}],
    }
    (root / "scene.yaml").write_text(yaml.safe_dump(scene))
    return root


def _offsets_from_body(world, scene, points_world: np.ndarray) -> np.ndarray:
    """(m,) distance [m] of each world point from the surface of the target's pybullet body, less
    Bullet's collision margin (its convex shapes answer distances to the shape grown by a margin,
    with rounded edges): the margin is the median distance of points sampled on the convex parts
    the target is simulated as."""
    import trimesh

    T = scene.target.T_world_obj
    parts = convex_parts(scene.target.mesh)
    samples = np.concatenate([trimesh.sample.sample_surface(p, 20, seed=np.random.default_rng(k))[0]
                              for k, p in enumerate(parts)])
    on_surface = _distance_to_body(world.client, world.object_id, samples @ T[:3, :3].T + T[:3, 3])
    margin = float(np.median(on_surface))
    assert np.mean(np.abs(on_surface - margin) <= 1e-4) >= 0.8  # pybullet's body is these parts
    return _distance_to_body(world.client, world.object_id, points_world) - margin


def _distance_to_body(client: int, body: int, points: np.ndarray) -> np.ndarray:
    """(m,) signed distance [m] of each world point to a pybullet body (negative inside), from a
    tiny probe sphere's closest points."""
    radius = 1e-4
    shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=radius, physicsClientId=client)
    out = []
    for p in points:
        probe = pb.createMultiBody(0.0, shape, basePosition=p.tolist(), physicsClientId=client)
        found = pb.getClosestPoints(body, probe, 0.05, physicsClientId=client)
        out.append(min(c[8] for c in found) + radius if found else np.inf)
        pb.removeBody(probe, physicsClientId=client)
    return np.array(out)


def test_planned_contacts_lie_on_the_geometry_physics_simulates(tmp_path):
    # the shipped mug (its file is a decomposition in six pieces, simulated as their hulls), planned
    # as a user runs it
    config = {"extends": str(CONFIGS / "tabletop_gripper.yaml"), "scene": str(SCENES / "tabletop_clutter.yaml"),
              "planner": {"name": "ranked_rrtconnect"}, "outputs": {"replay": False, "validate": False}}
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config))
    result = graspplan.plan(str(tmp_path / "config.yaml"), seed=0)
    assert result.solved, result.message
    points = result.grasp.contact_points
    assert points is not None and len(points) >= 2
    scene = graspplan.load_scene(SCENES / "tabletop_clutter.yaml", robot="panda_gripper")
    with BulletWorld(scene.robot, scene.target, scene.obstacles) as world:
        d = _offsets_from_body(world, scene, points)
    assert np.all(np.abs(d) <= ON_SURFACE_M), d


def test_synthesised_contacts_on_a_decomposed_target_lie_on_the_geometry_physics_simulates(u_scene):
    from graspplan.grasps import ObjectModel, SynthesisParams, build_grasp_set

    scene = graspplan.load_scene(u_scene / "scene.yaml")
    assert len(scene.target.mesh.split(only_watertight=False)) >= 2  # decomposed: the slot is kept
    params = SynthesisParams(n_normal=32, box_step=0.02, n_rolls=4, max_hypotheses=800)
    grasp_set = build_grasp_set(scene.robot, ObjectModel.from_scene_object(scene.target), params)
    assert len(grasp_set) > 0
    T = scene.target.T_world_obj
    points = grasp_set.contact_p_obj @ T[:3, :3].T + T[:3, 3]
    with BulletWorld(scene.robot, scene.target, scene.obstacles) as world:
        d = _offsets_from_body(world, scene, points)
    assert np.all(np.abs(d) <= ON_SURFACE_M), np.abs(d).max()
