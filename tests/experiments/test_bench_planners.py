"""The planner benchmark's own logic: statistics, dense path checks, and what MPlib is handed.

MPlib itself is not needed here (it lives in its own venv, used by the benchmark run): the driver's
geometry translation is checked against a stand-in fcl module, the generated URDF/SRDF against
graspplan's robot model.
"""

import importlib.util
import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, EXPERIMENTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


bench = _load("bench_planners")
driver = _load("mplib_driver")


def test_summary_medians_and_percentile_over_all_runs_quality_over_solved_ones():
    runs = [{"time_s": t, "solved": ok, "quality": q, "path_length": 1.0, "duration": 2.0}
            for t, ok, q in [(1.0, True, 0.1), (2.0, True, 0.3), (3.0, False, None), (4.0, True, 0.2),
                             (10.0, False, None)]]
    summary = bench.summarize(runs)
    assert summary["success_rate"] == pytest.approx(0.6)
    assert summary["median_s"] == pytest.approx(3.0)
    assert summary["p90_s"] == pytest.approx(4.0 + 0.6 * (10.0 - 4.0))  # linear interpolation
    assert summary["quality"] == pytest.approx(0.2)
    assert bench.summarize([{"time_s": 5.0, "solved": False}])["quality"] is None


def test_path_length_of_a_right_angle():
    assert bench.path_length(np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]])) == pytest.approx(7.0)
    assert bench.path_length(np.zeros((1, 2))) == 0.0


class _SlabWorld:
    """Configurations whose first coordinate lies in [lo, hi] collide."""

    def __init__(self, lo, hi):
        self.lo, self.hi = lo, hi

    def in_collision_batch(self, Q):
        return (Q[:, 0] >= self.lo) & (Q[:, 0] <= self.hi)


def test_dense_check_finds_a_slab_thinner_than_the_waypoint_spacing():
    world = _SlabWorld(0.5, 0.504)
    path = np.array([[0.0, 0.0], [1.0, 0.0]])
    assert not bench.densely_free(world, lambda x: x, path, resolution=0.003)
    assert bench.densely_free(world, lambda x: x, np.array([[0.0, 0.0], [0.49, 0.3], [0.0, 1.0]]), resolution=0.003)
    # Too coarse a check can step over it: the resolution is what makes the verdict trustworthy.
    assert bench.densely_free(world, lambda x: x, path, resolution=0.4)  # samples at 1/3, 2/3


def test_motion_summary_counts_a_colliding_mplib_path_as_a_failure():
    records = [
        {"graspplan_s": 1.0, "mplib_s": 0.5, "graspplan_ok": True, "mplib_ok": False,
         "mplib_solved_but_colliding": True, "mplib_start_colliding": False, "mplib_goal_colliding": False,
         "graspplan_length": 2.0, "mplib_length": None, "mplib_topp_ms": 3.0},
        {"graspplan_s": 3.0, "mplib_s": 1.5, "graspplan_ok": True, "mplib_ok": True,
         "mplib_solved_but_colliding": False, "mplib_start_colliding": False, "mplib_goal_colliding": True,
         "graspplan_length": 3.0, "mplib_length": 2.0, "mplib_topp_ms": None},
    ]
    summary = bench.motion_summary(records)
    assert summary["graspplan_median_s"] == pytest.approx(2.0)
    assert summary["mplib_median_s"] == pytest.approx(1.0)
    assert summary["speed_ratio_mplib_over_graspplan"] == pytest.approx(0.5)
    assert summary["graspplan_success"] == 1.0 and summary["mplib_success"] == 0.5
    assert summary["mplib_colliding_paths"] == 1 and summary["start_goal_disagreements"] == 1
    assert summary["median_length_ratio_graspplan_over_mplib"] == pytest.approx(1.5)
    assert summary["mplib_topp_median_ms"] == pytest.approx(3.0)


def test_full_run_covers_every_scene_both_hands_and_twenty_seeds():
    scenes = bench.shipped_scenes()
    assert {"tabletop_clutter", "narrow_bin", "shelf"} <= set(scenes)
    full = bench.settings_for(False, scenes)
    assert full.scenes == full.motion_scenes == scenes
    assert set(full.hands) == {"panda_gripper", "panda_barrett"} and full.seeds >= 20
    quick = bench.settings_for(True, scenes)
    assert quick.scenes == ("tabletop_clutter",) and "panda_barrett" in quick.hands
    assert quick.time_limit < full.time_limit


class _FakeFcl:
    """Records the fcl constructors the driver calls."""

    class _Made:
        def __init__(self, kind, *args):
            self.kind, self.args, self.calls = kind, args, []

    def Box(self, *a):  # noqa: N802 (fcl's names)
        return self._Made("box", *a)

    def Sphere(self, *a):  # noqa: N802
        return self._Made("sphere", *a)

    def Cylinder(self, *a):  # noqa: N802
        return self._Made("cylinder", *a)

    def Capsule(self, *a):  # noqa: N802
        return self._Made("capsule", *a)

    def BVHModel(self):  # noqa: N802
        made = self._Made("bvh")
        made.begin_model = lambda *a: made.calls.append(("begin", a))
        made.add_sub_model = lambda v, f: made.calls.append(("add", np.array(v), np.array(f)))
        made.end_model = lambda: made.calls.append(("end",))
        return made


def _scene_object(name, T, primitive=None, mesh=None):
    return SimpleNamespace(name=name, T_world_obj=T, primitive=primitive, mesh=mesh)


def test_obstacles_reach_the_driver_as_the_same_fcl_primitives_and_meshes_at_the_same_poses():
    T_box = np.eye(4)
    T_box[:3, 3] = [0.5, -0.1, 0.2]
    T_mesh = np.eye(4)
    T_mesh[:3, :3] = Rotation.from_euler("xyz", [0.3, 0.0, 1.0]).as_matrix()
    mesh = trimesh.creation.icosphere(subdivisions=1, radius=0.03)
    scene = SimpleNamespace(
        obstacles=(_scene_object("table", T_box, primitive=SimpleNamespace(kind="box", params=(0.8, 1.2, 0.04))),
                   _scene_object("blob", T_mesh, mesh=mesh)),
        target=_scene_object("can", np.eye(4), primitive=SimpleNamespace(kind="cylinder", params=(0.03, 0.12))))
    specs = json.loads(json.dumps(bench.mplib_objects(scene)))  # what crosses the process boundary
    assert [s["name"] for s in specs] == ["table", "blob", "can"]
    np.testing.assert_allclose(specs[0]["T_world_obj"], T_box)
    np.testing.assert_allclose(specs[1]["T_world_obj"], T_mesh)
    fcl = _FakeFcl()
    box, bvh, cylinder = (driver._geometry(fcl, s) for s in specs)
    assert (box.kind, box.args) == ("box", (0.8, 1.2, 0.04))
    assert (cylinder.kind, cylinder.args) == ("cylinder", (0.03, 0.12))  # radius, length along z
    assert bvh.kind == "bvh" and bvh.calls[0] == ("begin", (len(mesh.faces), len(mesh.vertices)))
    np.testing.assert_allclose(bvh.calls[1][1], mesh.vertices)
    np.testing.assert_array_equal(bvh.calls[1][2], mesh.faces)
    assert bvh.calls[-1] == ("end",)
    with pytest.raises(ValueError, match="unknown kind 'cone'"):
        driver._geometry(fcl, {"name": "x", "kind": "cone"})


def test_mplib_robot_has_graspplan_collision_hulls_at_their_poses_and_the_acm_as_srdf(tmp_path):
    from graspplan.robot import load_robot

    robot = load_robot("panda_gripper")
    allowed = {frozenset(("panda_link0", "panda_link1")): "adjacent", frozenset(("panda_link5", "panda_hand")): "never"}
    urdf, srdf = bench.write_mplib_robot(robot, SimpleNamespace(reasons=allowed), tmp_path)
    root = ET.parse(urdf).getroot()
    assert not list(root.iter("visual"))
    written = [(link.get("name"), c) for link in root.iter("link") for c in link.findall("collision")]
    assert len(written) == len(robot.collision_shapes)
    for (link_name, element), shape in zip(written, robot.collision_shapes):
        assert link_name == shape.link
        origin = element.find("origin")
        T = np.eye(4)
        T[:3, :3] = Rotation.from_euler("xyz", [float(v) for v in origin.get("rpy").split()]).as_matrix()
        T[:3, 3] = [float(v) for v in origin.get("xyz").split()]
        np.testing.assert_allclose(T, shape.T_link_shape, atol=1e-7)
        filename = element.find("geometry/mesh").get("filename")
        hull = trimesh.load(tmp_path / filename, force="mesh")
        assert hull.is_convex
        assert hull.volume == pytest.approx(shape.mesh.convex_hull.volume, rel=1e-6)
        assert (tmp_path / f"{filename}.convex.stl").is_file()
    pairs = {frozenset((d.get("link1"), d.get("link2"))): d.get("reason")
             for d in ET.parse(srdf).getroot().iter("disable_collisions")}
    assert pairs == allowed


def test_driver_failure_is_reported_with_its_stderr(tmp_path, monkeypatch):
    script = tmp_path / "driver.py"
    script.write_text("import sys, json\nreq = json.load(sys.stdin)\n"
                      "if req.get('fail'): sys.exit('no robot here')\n"
                      "print('noise'); print(json.dumps({'echo': req['x']}))\n")
    monkeypatch.setattr(bench, "MPLIB_DRIVER", script)
    assert bench.run_mplib(Path(sys.executable), {"x": 3}) == {"echo": 3}
    with pytest.raises(RuntimeError, match="no robot here"):
        bench.run_mplib(Path(sys.executable), {"fail": True})


def test_arm_only_space_holds_every_other_joint_at_its_fixed_value():
    arm = bench.ArmOnly(SimpleNamespace(arm_indices=np.array([0, 2])), q_fixed=np.array([9.0, 0.5, 9.0, 0.7]))
    X = np.array([[1.0, 2.0], [3.0, 4.0]])
    np.testing.assert_array_equal(arm.q_batch(X), [[1.0, 0.5, 2.0, 0.7], [3.0, 0.5, 4.0, 0.7]])
    np.testing.assert_array_equal(arm.q(X[1]), arm.q_batch(X)[1])
