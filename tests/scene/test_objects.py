import logging

import numpy as np
import pytest
import trimesh

from graspplan.errors import SceneError
from graspplan.scene.objects import build_object, load_mesh, resolve_mesh_path, transform_from_xyz_rpy
from graspplan.scene.schema import MeshSpec, ObjectSpec


def _raw(path: str) -> trimesh.Trimesh:
    return trimesh.load(resolve_mesh_path(path, None), force="mesh")


@pytest.mark.parametrize(
    "path, scale",
    [
        ("pybullet_data:random_urdfs/000/000.obj", 0.015),
        ("pybullet_data:objects/mug_col.obj", 0.75),
        ("pybullet_data:soccerball.obj", 0.06),
        ("pybullet_data:duck_vhacd.obj", 0.045),
    ],
)
def test_mesh_scale_scales_the_extents(path, scale):
    mesh, source = load_mesh(MeshSpec(path=path, scale=scale))
    np.testing.assert_allclose(mesh.extents, _raw(path).extents * scale, rtol=1e-9)
    assert mesh.is_watertight and mesh.volume > 0
    assert path in source


def test_per_axis_scale():
    mesh, _ = load_mesh(MeshSpec(path="pybullet_data:jenga/jenga.obj", scale=[0.15, 0.05, 0.03]))
    np.testing.assert_allclose(mesh.extents, [0.15, 0.05, 0.03], atol=1e-9)
    assert mesh.volume == pytest.approx(0.15 * 0.05 * 0.03, rel=1e-9)


def test_non_watertight_mesh_warns_and_uses_its_hull(caplog):
    with caplog.at_level(logging.WARNING, logger="graspplan.scene.objects"):
        mesh, source = load_mesh(MeshSpec(path="pybullet_data:lego/lego.obj", scale=0.1), source="s.yaml")
    assert "not watertight" in caplog.text and "s.yaml" in caplog.text
    assert "convex hull" in source
    assert mesh.is_watertight and mesh.is_convex
    raw = _raw("pybullet_data:lego/lego.obj")
    np.testing.assert_allclose(mesh.extents, raw.extents * 0.1, rtol=1e-9)


def test_asking_for_the_convex_hull_uses_it_without_a_warning(caplog):
    with caplog.at_level(logging.WARNING, logger="graspplan.scene.objects"):
        mesh, source = load_mesh(MeshSpec(path="pybullet_data:lego/lego.obj", scale=0.1, convex_hull=True))
    assert caplog.text == ""
    assert "convex hull" in source and mesh.is_convex and mesh.is_watertight
    np.testing.assert_allclose(mesh.extents, _raw("pybullet_data:lego/lego.obj").extents * 0.1, rtol=1e-9)


def test_non_watertight_mesh_whose_hull_would_lie_is_rejected(tmp_path):
    # two perpendicular open sheets (an "L" in section): the hull adds a big slanted face
    sheet = trimesh.creation.box(extents=[1.0, 1.0, 0.001])
    floor = sheet.copy().apply_translation([0.5, 0.5, 0.0])
    wall = sheet.copy().apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    wall.apply_translation([0.0, 0.5, 0.5])
    open_l = trimesh.util.concatenate([floor, wall])
    open_l.update_faces(np.arange(len(open_l.faces)) % 12 != 0)  # punch holes: not watertight
    path = tmp_path / "open_l.obj"
    open_l.export(path)
    with pytest.raises(SceneError, match=r"s\.yaml: target\.mesh\.path: .*not watertight.*convex hull departs"):
        load_mesh(MeshSpec(path=str(path)), source="s.yaml", field="target.mesh")


def test_missing_mesh_names_file_and_field(tmp_path):
    with pytest.raises(SceneError, match=r"s\.yaml: obstacles\[2\]\.mesh\.path: mesh file .*nope\.obj not found"):
        load_mesh(MeshSpec(path="nope.obj"), base_dir=tmp_path, source="s.yaml", field="obstacles[2].mesh")


def test_relative_mesh_path_resolves_against_the_scene_folder(tmp_path):
    trimesh.creation.box(extents=[0.1, 0.2, 0.3]).export(tmp_path / "box.stl")
    mesh, _ = load_mesh(MeshSpec(path="box.stl", scale=0.5), base_dir=tmp_path)
    np.testing.assert_allclose(mesh.extents, [0.05, 0.1, 0.15], atol=1e-12)


def test_primitive_object_and_pose():
    spec = ObjectSpec.model_validate(
        {
            "name": "can",
            "primitive": {"type": "cylinder", "radius": 0.03, "height": 0.1},
            "pose": {"xyz": [0.5, 0.1, 0.05], "rpy": [0.0, 0.0, np.pi / 2]},
            "mass": 0.2,
            "friction": 0.7,
        }
    )
    obj = build_object(spec)
    assert obj.primitive.kind == "cylinder" and obj.primitive.params == (0.03, 0.1)
    assert obj.mesh.volume == pytest.approx(np.pi * 0.03**2 * 0.1, rel=0.01)  # 32-gon
    np.testing.assert_allclose(obj.T_world_obj[:3, 3], [0.5, 0.1, 0.05])
    np.testing.assert_allclose(obj.T_world_obj[:3, 0], [0.0, 1.0, 0.0], atol=1e-12)  # yaw 90 deg
    np.testing.assert_allclose(obj.center_of_mass, 0.0)
    assert (obj.mass, obj.friction, obj.torsional_friction) == (0.2, 0.7, 0.0)


def test_rpy_is_fixed_axis_xyz():
    roll, pitch, yaw = 0.3, -0.2, 1.1
    T = transform_from_xyz_rpy([1, 2, 3], [roll, pitch, yaw])

    def rot(axis, a):
        return trimesh.transformations.rotation_matrix(a, axis)[:3, :3]

    np.testing.assert_allclose(T[:3, :3], rot([0, 0, 1], yaw) @ rot([0, 1, 0], pitch) @ rot([1, 0, 0], roll), atol=1e-12)


def test_mesh_centre_of_mass_is_the_mesh_centroid():
    spec = ObjectSpec.model_validate(
        {"name": "duck", "mesh": {"path": "pybullet_data:duck_vhacd.obj", "scale": 0.045}, "mass": 0.1}
    )
    obj = build_object(spec)
    # independent: volume-weighted centroid of tetrahedra from the origin
    tri = obj.mesh.triangles
    volumes = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) / 6.0
    centroid = (volumes[:, None] * tri.sum(axis=1) / 4.0).sum(axis=0) / volumes.sum()
    np.testing.assert_allclose(obj.center_of_mass, centroid, atol=1e-9)
