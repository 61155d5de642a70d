"""The scene generator, the object pools and the hands' apertures."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

from graspplan.errors import InputError, RobotError
from graspplan.robot import load_robot
from graspplan.robot.aperture import hand_aperture, widest_aperture
from graspplan.scene import load_scene
from graspplan.scene.generate import (
    FAMILIES, MIN_GAP_M, MIN_HEIGHT_FRACTION, MIN_HEIGHT_M, MIN_WIDTH_M, RESTING_CLEARANCE_M, WALL_GAP_RANGE_M,
    WIDTH_FRACTION, generate_scene, scene_name, write_scene)
from graspplan.scene.pools import SPLITS, get_entry, min_width, pool_entries, pool_summary
from graspplan.sim.bullet_world import BulletWorld
from graspplan.sim.validate import ValidationParams

REPO = Path(__file__).resolve().parents[2]
STRUCTURE = ("table", "wall", "box")  # names of static structure (plus shelf_* and bin_*)


def _is_structure(name: str) -> bool:
    return name in STRUCTURE or name.startswith(("shelf_", "bin_"))


@lru_cache(maxsize=None)
def _generated(family: str, seed: int, robot: str, split: str, directory: str):
    scene = generate_scene(family, seed, robot=robot, split=split)
    path = write_scene(scene, Path(directory) / f"{scene.name}.yaml")
    return scene, load_scene(path)


@pytest.fixture(scope="module")
def scenes_dir(tmp_path_factory):
    return str(tmp_path_factory.mktemp("generated"))


CASES = [(family, 0, "panda_gripper", "development") for family in FAMILIES] + [
    ("tabletop", 1, "panda_barrett", "evaluation"), ("bin", 2, "panda_allegro", "evaluation")]


@pytest.fixture(scope="module", params=CASES, ids=lambda c: f"{c[0]}-{c[1]}-{c[2]}-{c[3]}")
def generated(request, scenes_dir):
    """(GeneratedScene, the scene file loaded back)."""
    return _generated(*request.param, scenes_dir)


# -- the pools and the splits --------------------------------------------------------------------

def test_splits_share_no_object_and_hold_the_pools_the_issue_names():
    development = {e.id for e in pool_entries("development")}
    evaluation = {e.id for e in pool_entries("evaluation")}
    assert not development & evaluation
    dev_paths = {e.mesh_path for e in pool_entries("development") if e.mesh_path}
    eval_paths = {e.mesh_path for e in pool_entries("evaluation") if e.mesh_path}
    assert not dev_paths & eval_paths  # no mesh file is in both, under another id either
    counts = pool_summary()
    assert counts["development"]["random_urdfs"] == 500 and counts["evaluation"]["random_urdfs"] == 500
    assert counts["evaluation"]["named"] == 7 and "named" not in counts["development"]
    assert counts["development"]["primitives"] > 0 and "primitives" not in counts["evaluation"]
    assert get_entry("random_urdfs/499").split == "development" and get_entry("random_urdfs/500").split == "evaluation"
    for entry in pool_entries("evaluation", "named"):  # every named mesh is a file of pybullet_data
        import pybullet_data

        assert (Path(pybullet_data.getDataPath()) / entry.mesh_path.split(":", 1)[1]).is_file()


def test_primitive_proportions_are_fixed_per_entry():
    box = get_entry("primitives/box_03")
    again = dataclasses.replace(box)
    assert box.primitive == again.primitive
    assert box.primitive.params[0] == 1.0 and all(1.0 <= v <= 2.5 for v in box.primitive.params[1:])
    assert get_entry("primitives/box_04").primitive != box.primitive


def test_scale_rule_gives_the_width_asked_for():
    box = get_entry("primitives/box_05")
    extents = np.array(box.primitive.params)
    s = box.scale_for_width(0.05)  # any axis: the smallest extent becomes 5 cm
    assert np.min(extents) * s == pytest.approx(0.05)
    R = trimesh.transformations.rotation_matrix(math.radians(30), [0, 0, 1])[:3, :3]
    s_flat = box.scale_for_width(0.05, R)  # on its large face: the narrower horizontal side
    assert sorted(extents[:2])[0] * s_flat == pytest.approx(0.05)
    blob = get_entry("random_urdfs/010")
    scaled = blob.mesh().apply_scale(blob.scale_for_width(0.04))
    # brute force over directions: the narrowest projection of the hull; the face-normal width is
    # exact or a slight overestimate (an edge-edge pair of supporting planes), as documented
    v = scaled.convex_hull.vertices
    directions = trimesh.sample.sample_surface_sphere(4000, seed=0)
    widths = np.ptp(v @ directions.T, axis=0)
    assert 0.04 * 0.97 <= widths.min() <= 0.04 * 1.005


def test_horizontal_min_width_matches_brute_force():
    entry = get_entry("random_urdfs/123")
    mesh = entry.mesh()
    R = trimesh.transformations.euler_matrix(0.3, -0.7, 1.1)[:3, :3]
    xy = (mesh.convex_hull.vertices @ R.T)[:, :2]
    angles = np.linspace(0, np.pi, 20000)
    widths = np.ptp(xy @ np.stack([np.cos(angles), np.sin(angles)]), axis=0)
    assert min_width(mesh, R) == pytest.approx(widths.min(), rel=1e-4)


def test_bad_pool_entries_are_refused():
    with pytest.raises(InputError, match="no pool entry 'random_urdfs/1000'"):
        get_entry("random_urdfs/1000")
    with pytest.raises(InputError, match="belongs to the evaluation split"):
        get_entry("named/duck", "development")
    with pytest.raises(InputError, match="unknown split"):
        pool_entries("test")


# -- apertures ----------------------------------------------------------------------------------

def test_gripper_aperture_is_its_jaw_opening():
    robot = load_robot("panda_gripper")
    # the spec's jaw opening per finger, from the centre: 4 cm open, 1.5 cm in the pinch pre-shape
    for preshape, opening in (("open", 0.04), ("pinch", 0.015)):
        assert hand_aperture(robot, preshape).width_m == pytest.approx(2 * opening, rel=0.04)


def test_three_finger_hand_holds_less_with_curled_fingers():
    robot = load_robot("panda_barrett")
    assert hand_aperture(robot, "pinch").width_m < hand_aperture(robot, "wide").width_m
    assert 0.05 < widest_aperture(robot).width_m < 0.1
    with pytest.raises(RobotError, match="unknown pre-shape"):
        hand_aperture(robot, "fist")


# -- generated scenes ---------------------------------------------------------------------------

def test_generator_is_deterministic(scenes_dir):
    a = generate_scene("tabletop", 5, robot="panda_gripper", split="development")
    b = generate_scene("tabletop", 5, robot="panda_gripper", split="development")
    assert a.to_yaml() == b.to_yaml()
    assert generate_scene("tabletop", 6, robot="panda_gripper", split="development").to_yaml() != a.to_yaml()
    # and in a fresh process, through the CLI (nothing cached)
    out = Path(scenes_dir) / "cli"
    done = subprocess.run([sys.executable, "-m", "graspplan.cli", "generate", "tabletop", "--seed", "5", "--out",
                           str(out)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (out / "tabletop_development_0005.yaml").read_text() == a.to_yaml()


def test_scene_file_is_an_ordinary_scene(generated):
    scene, loaded = generated
    data = yaml.safe_load(scene.to_yaml())
    assert data["name"] == scene_name(scene.family, scene.split, scene.seed) == loaded.name
    assert loaded.target.name == scene.target.name and loaded.target.mass > 0
    assert [o.name for o in loaded.obstacles] == [o.name for o in scene.obstacles]


def test_objects_come_from_the_split_asked_for(generated):
    scene, loaded = generated
    allowed = {e.mesh_path for e in pool_entries(scene.split) if e.mesh_path}
    data = yaml.safe_load(scene.to_yaml())
    for obj in [data["target"], *data["obstacles"]]:
        if "mesh" in obj:
            assert obj["mesh"]["path"] in allowed
        elif not _is_structure(obj["name"]):
            assert scene.split == "development"  # primitives are development objects only
    assert all(get_entry(o.entry).split == scene.split for o in scene.objects if o.entry)


SUPPORT_OF = {"tabletop": "table", "wall": "table", "shelf": "shelf_floor", "bin": "bin_floor"}


@pytest.mark.parametrize("family", FAMILIES)
def test_targets_start_clear_of_their_support_in_physics(family, scenes_dir):
    """Seeds 0-4 of every family: the target, loaded as the physics verdict loads it (its simulated
    geometry), lies RESTING_CLEARANCE_M above its support (its lowest vertex against the support's
    top, independently of the generator's fcl), the scene loader finds that support, and pybullet
    reports no penetration beyond the verdict's tolerance with the robot at its start (the
    verdict's "before anything moves"). Generator version 2 rested targets exactly on their
    supports, and pybullet's 1 mm margin on a mesh's hulls read 1.0003-1.0006 mm for the mesh
    targets of wall, shelf and bin seed 2 and tabletop seed 4."""
    tol = ValidationParams().penetration_tol_m
    for seed in range(5):
        _, loaded = _generated(family, seed, "panda_gripper", "development", scenes_dir)
        target = loaded.target
        support = next(o for o in loaded.obstacles if o.name == SUPPORT_OF[family])
        lowest = float(target.mesh_world.vertices[:, 2].min())
        top = float(support.mesh_world.vertices[:, 2].max())
        assert lowest - top == pytest.approx(RESTING_CLEARANCE_M, abs=2e-6), (family, seed, target.name)
        assert target.support is not None, (family, seed)
        with BulletWorld(loaded.robot, target, loaded.obstacles) as world:
            world.reset(loaded.q_start)
            found = world.penetrations(tol)
        assert found == (), (family, seed, target.name, found)


def test_objects_rest_stably(generated):
    """Each pool object, simulated alone (everything else static), moves less than 5 mm in 1 s."""
    _, loaded = generated
    robot, q = loaded.robot, loaded.q_start
    objects = (loaded.target, *loaded.obstacles)
    for obj in objects:
        if _is_structure(obj.name):
            continue
        dynamic = dataclasses.replace(obj, mass=obj.mass if obj.mass > 0 else 0.1)
        with BulletWorld(robot, dynamic, [o for o in objects if o is not obj]) as world:
            world.reset(q)  # the motors then hold the robot at its start
            p0 = world.object_pose()[:3, 3]
            world.step(int(round(1.0 / world.time_step_s)))
            moved = float(np.linalg.norm(world.object_pose()[:3, 3] - p0))
        assert moved < 0.005, (obj.name, moved)


def test_nothing_overlaps(generated):
    """Pool objects keep the gap from each other and from all structure but their support
    (measured with trimesh, independently of the generator's fcl); nothing touches the robot at
    its start with any pre-shape."""
    _, loaded = generated
    objects = (loaded.target, *loaded.obstacles)
    rng = np.random.default_rng(1)
    for a in objects:
        if _is_structure(a.name):
            continue
        points, _ = trimesh.sample.sample_surface(a.mesh_world, 1500, seed=rng)
        points = np.vstack([points, a.mesh_world.vertices])
        for b in objects:
            if b is a:
                continue
            lo, hi = b.mesh_world.bounds
            if np.max(np.maximum(lo - points.max(axis=0), points.min(axis=0) - hi)) >= MIN_GAP_M:
                continue  # their bounding boxes are the gap apart already
            T = np.linalg.inv(b.T_world_obj)
            p_b = points @ T[:3, :3].T + T[:3, 3]
            inside = b.mesh.contains(p_b)
            if _is_structure(b.name) and b.name in ("table", "shelf_floor", "bin_floor"):
                # its support: resting on it, not in it (within the scene loader's 1 mm)
                depth = trimesh.proximity.signed_distance(b.mesh, p_b[inside]) if inside.any() else [0.0]
                assert np.max(depth) <= 1e-3, (a.name, b.name)
                continue
            assert not inside.any(), (a.name, b.name)
            gap = float(np.min(np.abs(trimesh.proximity.signed_distance(b.mesh, p_b))))
            assert gap >= MIN_GAP_M - 1e-4, (a.name, b.name, gap)
    robot = loaded.robot
    for u in robot.hand.preshapes.values():
        q = loaded.q_start.copy()
        q[robot.hand_indices] = robot.hand.expand(u)
        assert not loaded.collision.in_collision(q)


def test_every_object_is_reachable(generated):
    """IK (its own seed, not the generator's) puts the tcp at every pool object's centre, checked
    by forward kinematics."""
    from graspplan.scene.generate import reach_orientations

    _, loaded = generated
    robot = loaded.robot
    rng = np.random.default_rng(7)
    for obj in (loaded.target, *loaded.obstacles):
        if _is_structure(obj.name):
            continue
        centre = obj.T_world_obj[:3, :3] @ obj.center_of_mass + obj.T_world_obj[:3, 3]
        solved = False
        for R in reach_orientations(robot, centre):
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = R, centre
            try:
                q = robot.ik(T, rng=rng, restarts=10)
            except Exception:
                continue
            solved = np.linalg.norm(robot.tool_pose(q)[:3, 3] - centre) < 2e-3
            if solved:
                break
        assert solved, obj.name


def test_objects_fit_the_hand(generated):
    """Every pool object's narrowest horizontal width (brute force over directions) is a fraction
    of the hand's widest aperture in the generator's range, never below its floor, and its height
    at least the generator's minimum for that hand."""
    scene, loaded = generated
    aperture = widest_aperture(loaded.robot).width_m
    assert scene.aperture_m == pytest.approx(aperture)
    angles = np.linspace(0, np.pi, 3600)
    directions = np.stack([np.cos(angles), np.sin(angles)])
    for obj in (loaded.target, *loaded.obstacles):
        if _is_structure(obj.name):
            continue
        xy = obj.mesh_world.convex_hull.vertices[:, :2]
        width = float(np.ptp(xy @ directions, axis=0).min())
        assert max(MIN_WIDTH_M, WIDTH_FRACTION[0] * aperture) * 0.999 <= width <= WIDTH_FRACTION[1] * aperture * 1.001
        height = float(np.ptp(obj.mesh_world.vertices[:, 2]))
        assert height >= max(MIN_HEIGHT_M, MIN_HEIGHT_FRACTION * aperture) * 0.999, (obj.name, height)


def test_family_layouts_keep_to_their_ranges(generated):
    scene, loaded = generated
    others = sum(o.role == "object" for o in scene.obstacles)
    names = {o.name: o for o in loaded.obstacles}
    if scene.family == "tabletop":
        assert 3 <= others <= 8
        p = loaded.target.T_world_obj[:3, 3]
        for o in scene.obstacles:
            if o.role == "object":
                assert np.linalg.norm(o.obj.T_world_obj[:2, 3] - p[:2]) <= 0.25 + 1e-9
    elif scene.family == "shelf":
        assert 0 <= others <= 3
        height = names["shelf_top"].T_world_obj[2, 3] - names["shelf_floor"].T_world_obj[2, 3] - 0.02
        assert 0.18 <= height <= 0.35
        assert 0.25 <= names["shelf_floor"].primitive.params[0] <= 0.40
    elif scene.family == "bin":
        assert 0 <= others <= 5
        assert 0.06 <= names["bin_wall_front"].primitive.params[2] <= 0.15
    else:
        assert 0 <= others <= 2
        wall = names.get("wall") or names["box"]
        gap = _mesh_gap(loaded.target, wall)
        assert WALL_GAP_RANGE_M[0] - 1e-4 <= gap <= WALL_GAP_RANGE_M[1] + 1e-4


def _mesh_gap(a, b) -> float:
    """Smallest distance between two objects' surfaces, from a dense sample of a against b."""
    points, _ = trimesh.sample.sample_surface_even(a.mesh_world, 20000, seed=0)
    points = np.vstack([points, a.mesh_world.vertices])
    _, d, _ = trimesh.proximity.closest_point(b.mesh_world, points)
    return float(d.min())


def test_every_family_makes_scenes_for_every_split():
    for family in FAMILIES:
        for split in SPLITS:
            scene = generate_scene(family, 11, robot="panda_barrett", split=split)
            assert scene.family == family and all(get_entry(o.entry).split == split for o in scene.objects if o.entry)


# -- bad input ----------------------------------------------------------------------------------

def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "graspplan.cli", "generate", *args], capture_output=True, text=True,
                          timeout=300, cwd=cwd)


@pytest.mark.parametrize("args, message", [
    (("kitchen", "--seed", "1"), "unknown family 'kitchen'; families: tabletop, shelf, bin, wall"),
    (("tabletop", "--seed", "x"), "--seed: expected an integer >= 0, got 'x'"),
    (("tabletop", "--seed", "2.5"), "--seed: expected an integer >= 0, got '2.5'"),
    (("tabletop", "--seed", "1", "--target", "random_urdfs/1234"), "no pool entry 'random_urdfs/1234'"),
    (("tabletop", "--seed", "1", "--target", "named/duck"), "belongs to the evaluation split"),
    (("tabletop", "--seed", "1", "--target", "random_urdfs/168"), "has no triangles"),
    (("tabletop", "--seed", "1", "--split", "test"), "unknown split 'test'"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, args, message):
    done = _cli(*args, "--out", str(tmp_path / "out"))
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], done.stderr
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_a_hand_no_object_fits_exits_2(tmp_path):
    spec = yaml.safe_load((REPO / "envs" / "robots" / "panda_gripper.yaml").read_text())
    spec["name"] = "panda_tiny_gripper"
    spec["hand"]["actuators"][0]["upper"] = 0.006  # jaws opening 6 mm each: 1.2 cm between them
    spec["hand"]["preshapes"] = {"open": [0.006], "wide": [0.006], "pinch": [0.003]}
    path = tmp_path / "panda_tiny_gripper.yaml"
    path.write_text(yaml.safe_dump(spec))
    done = _cli("tabletop", "--seed", "0", "--robot", str(path), "--out", str(tmp_path / "out"))
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "so none fits" in lines[0], done.stderr
