import base64
import re
import socket
from urllib.parse import urlparse

import meshcat.visualizer
import numpy as np
import pytest
import trimesh
import umsgpack
from .harness import make_demo_scene, processes_in_session

from graspplan.errors import InputError, ReplayError
from graspplan.viz import PoseTrack, ReplayBody, ReplayScene, ReplayVisual, friction_cone_mesh, replay_html
from graspplan.viz import write_replay_html
from graspplan.viz.replay import (
    FRAMING_MARGIN,
    VIEWER_FOV_DEG,
    check_transforms,
    default_camera,
    framing_camera,
    visible_fraction,
)


def commands(html: str) -> list[dict]:
    """The meshcat drawing commands inlined in a static page, decoded."""
    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([^"]+)"\)', html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def rot_z(angle, xyz=(0.0, 0.0, 0.0)):
    T = trimesh.transformations.rotation_matrix(angle, [0, 0, 1])
    T[:3, 3] = xyz
    return T


@pytest.fixture
def server_spy(monkeypatch):
    """Records the meshcat server processes started and the URLs they serve."""
    started = []
    real = meshcat.visualizer.start_zmq_server_as_subprocess

    def spy(*args, **kwargs):
        proc, zmq_url, web_url = real(*args, **kwargs)
        started.append((proc, zmq_url, web_url))
        return proc, zmq_url, web_url

    monkeypatch.setattr(meshcat.visualizer, "start_zmq_server_as_subprocess", spy)
    return started


def assert_server_gone(proc, zmq_url, web_url):
    assert proc.poll() is not None
    assert processes_in_session(proc.pid) == []
    for url in (zmq_url, web_url):
        parsed = urlparse(url)
        with socket.socket() as s:
            assert s.connect_ex((parsed.hostname, parsed.port)) != 0, f"{url} still accepts connections"


# -- pose tracks -----------------------------------------------------------------------------------

def test_track_interpolates_translation_linearly_and_rotation_by_slerp():
    track = PoseTrack([0.0, 2.0], [rot_z(0.2, (0, 0, 0)), rot_z(1.0, (1.0, -2.0, 0.5))])
    T = track.sample([0.0, 0.5, 2.0])
    np.testing.assert_allclose(T[0], rot_z(0.2), atol=1e-12)
    np.testing.assert_allclose(T[1], rot_z(0.4, (0.25, -0.5, 0.125)), atol=1e-12)
    np.testing.assert_allclose(T[2], rot_z(1.0, (1.0, -2.0, 0.5)), atol=1e-12)


def test_track_holds_its_end_poses_outside_its_times():
    track = PoseTrack([1.0, 2.0], [rot_z(0.0), rot_z(1.0, (1, 0, 0))])
    T = track.sample([0.0, 5.0])
    np.testing.assert_allclose(T[0], rot_z(0.0), atol=1e-12)
    np.testing.assert_allclose(T[1], rot_z(1.0, (1, 0, 0)), atol=1e-12)


def test_fixed_track_is_the_same_pose_at_every_time():
    T_world_body = rot_z(0.3, (0.1, 0.2, 0.3))
    np.testing.assert_allclose(PoseTrack.fixed(T_world_body).sample([0.0, 7.0]), [T_world_body] * 2)


@pytest.mark.parametrize("t, T, field", [
    ([0.0, 0.0], [np.eye(4)] * 2, "t"),
    ([0.0, 1.0], [np.eye(4)], "T_world_body"),
    ([0.0], [np.diag([1.0, 1.0, -1.0, 1.0])], "T_world_body"),
    ([0.0], [np.diag([2.0, 1.0, 1.0, 1.0])], "T_world_body"),
])
def test_track_rejects_bad_input_naming_the_field(t, T, field):
    with pytest.raises(InputError, match=field):
        PoseTrack(t, T)


def test_check_transforms_rejects_a_bad_last_row():
    T = np.eye(4)
    T[3, 0] = 1.0
    with pytest.raises(InputError, match=r"T_x: last row"):
        check_transforms(T, "T_x")


# -- contacts --------------------------------------------------------------------------------------

def test_friction_cone_has_apex_at_the_contact_and_half_angle_atan_mu():
    p = np.array([0.1, -0.2, 0.3])
    n = np.array([1.0, 2.0, -2.0]) / 3.0
    mu, height, sections = 0.4, 0.05, 32
    cone = friction_cone_mesh(p, n, mu, height=height, sections=sections)
    assert cone.is_watertight
    rel = cone.vertices - p
    lengths = np.linalg.norm(rel, axis=1)
    apex = lengths < 1e-12
    assert apex.sum() == 1
    axial = rel[~apex] @ -n  # the cone opens outward, along -n
    np.testing.assert_allclose(axial, height, atol=1e-12)
    half_angle = np.arctan2(np.linalg.norm(np.cross(rel[~apex], -n), axis=1), axial)
    np.testing.assert_allclose(half_angle[half_angle > 1e-9], np.arctan(mu), atol=1e-12)
    # Volume of a pyramid on a regular polygon inscribed in the circle of radius mu * height.
    r = mu * height
    expected = height * (sections / 2.0) * r**2 * np.sin(2 * np.pi / sections) / 3.0
    assert cone.volume == pytest.approx(expected, rel=1e-9)


def test_force_arrow_ends_at_the_contact_and_is_as_long_as_the_force():
    from graspplan.viz.replay import FORCE_SCALE_M_PER_N, contact_visuals, force_arrow_mesh

    p, f = np.array([0.1, -0.2, 0.3]), np.array([0.0, 3.0, -4.0])  # 5 N
    arrow = force_arrow_mesh(p, f)
    along = (arrow.vertices - p) @ (f / 5.0)
    assert along.max() == pytest.approx(0.0, abs=1e-9)  # the head at the contact
    assert along.min() == pytest.approx(-5.0 * FORCE_SCALE_M_PER_N, abs=1e-9)  # the tail 1 cm per newton back
    radial = np.linalg.norm((arrow.vertices - p) - np.outer(along, f / 5.0), axis=1)
    assert radial.max() < 0.005
    visuals = contact_visuals([p, -p], [[0, 0, 1.0], [0, 0, -1.0]], 0.5, f_body=[f, [0.0, 0.0, 0.0]])
    assert len(visuals) == 2 + 2 + 1  # a dot and a cone per contact, an arrow for the non-zero force
    with pytest.raises(InputError, match="replay: contacts: 2 contact points but 2 normals and 1 forces"):
        contact_visuals([p, -p], [[0, 0, 1.0], [0, 0, -1.0]], 0.5, f_body=[f])


def test_friction_cone_rejects_negative_friction():
    with pytest.raises(InputError, match="mu"):
        friction_cone_mesh([0, 0, 0], [0, 0, 1], -0.1)


# -- scene -----------------------------------------------------------------------------------------

def body(name, track=None):
    return ReplayBody(name, (ReplayVisual.from_mesh(trimesh.creation.box((0.1, 0.1, 0.1))),),
                      track or PoseTrack.fixed(np.eye(4)))


@pytest.mark.parametrize("make, match", [
    (lambda: ReplayScene((body("a"), body("a"))), "duplicate body names: a"),
    (lambda: ReplayScene((body("a/b"),)), "name"),
    (lambda: ReplayScene((body("a"),), fps=0.0), "fps"),
    (lambda: ReplayScene(()), "at least one body"),
])
def test_scene_rejects_bad_input(make, match):
    with pytest.raises(InputError, match=match):
        make()


def test_frame_times_cover_the_whole_duration_at_the_frame_rate():
    scene = ReplayScene((body("a", PoseTrack([0.0, 2.0], [np.eye(4)] * 2)),), fps=30.0)
    t = scene.frame_times()
    assert len(t) == 61 and t[-1] == 2.0
    np.testing.assert_allclose(np.diff(t), 1 / 30)
    odd = ReplayScene((body("a", PoseTrack([0.0, 1.01], [np.eye(4)] * 2)),), fps=10.0).frame_times()
    np.testing.assert_allclose(odd[-2:], [1.0, 1.01])


def test_visual_from_mesh_applies_scale_then_placement():
    mesh = trimesh.creation.box((1.0, 1.0, 1.0))
    visual = ReplayVisual.from_mesh(mesh, scale=(2.0, 1.0, 0.5), T_body_mesh=rot_z(np.pi / 2, (1.0, 0.0, 0.0)))
    np.testing.assert_allclose(visual.mesh.bounds, [[0.5, -1.0, -0.25], [1.5, 1.0, 0.25]], atol=1e-12)
    np.testing.assert_allclose(mesh.bounds, [[-0.5] * 3, [0.5] * 3])  # the input is left alone


def test_visual_from_file_reports_a_missing_file(tmp_path):
    with pytest.raises(InputError, match="mesh file not found"):
        ReplayVisual.from_file(tmp_path / "nope.obj")


def test_visual_from_file_reads_the_mesh(tmp_path):
    path = tmp_path / "box.stl"
    trimesh.creation.box((0.2, 0.4, 0.6)).export(path)
    visual = ReplayVisual.from_file(path, scale=0.5)
    np.testing.assert_allclose(visual.mesh.extents, [0.1, 0.2, 0.3], atol=1e-6)


def test_visual_from_file_converts_a_declared_unit_to_metres(tmp_path):
    text = trimesh.creation.box((100.0, 200.0, 300.0)).export(file_type="dae").decode()  # mm
    (tmp_path / "mm.dae").write_text(text.replace("<asset>", '<asset><unit name="millimeter" meter="0.001"/>', 1))
    np.testing.assert_allclose(ReplayVisual.from_file(tmp_path / "mm.dae").mesh.extents, [0.1, 0.2, 0.3], atol=1e-6)
    (tmp_path / "bad.obj").write_text("v 0 0 0\nf 1 2\n")
    with pytest.raises(InputError, match="bad.obj"):
        ReplayVisual.from_file(tmp_path / "bad.obj")


def in_view(camera, points, fov_deg=VIEWER_FOV_DEG):
    """Each point's larger offset across the view axis over its depth, as a pinhole camera with
    world z up sees it from ``camera``, (m,); a point is in the vertical field of view at <= tan(fov / 2)."""
    forward = camera.target - camera.position
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rel = np.asarray(points) - camera.position
    depth = rel @ forward
    assert np.all(depth > 0), "a point is behind the camera"
    return np.maximum(np.abs(rel @ right), np.abs(rel @ up)) / depth / np.tan(np.radians(fov_deg / 2))


def test_default_camera_sees_the_whole_scene():
    scene = make_demo_scene()
    lo, hi = scene.world_bounds()
    camera = default_camera(scene)
    np.testing.assert_allclose(camera.target, 0.5 * (lo + hi))
    view = camera.position - camera.target
    np.testing.assert_allclose(view / np.linalg.norm(view), np.array([1.0, 0.6, 0.7]) / np.linalg.norm([1.0, 0.6, 0.7]))
    corners = trimesh.bounds.corners(np.stack([lo, hi]))
    assert np.max(in_view(camera, corners)) == pytest.approx(1 / FRAMING_MARGIN)  # in view, and no farther than that


def test_framing_camera_is_as_close_as_the_points_allow():
    rng = np.random.default_rng(3)
    for _ in range(20):
        points = rng.normal(size=(30, 3)) * rng.uniform(0.05, 1.0, size=3)
        direction = rng.normal(size=3)
        target = points.mean(axis=0)
        camera = framing_camera(target, direction, points)
        np.testing.assert_allclose(camera.target, target)
        np.testing.assert_allclose(np.cross(camera.position - target, direction), 0.0, atol=1e-9)
        assert (camera.position - target) @ direction > 0
        assert np.max(in_view(camera, points)) == pytest.approx(1 / FRAMING_MARGIN)


def test_framing_camera_refuses_a_vertical_view():
    with pytest.raises(InputError, match="within 5 degrees of the vertical"):
        framing_camera(np.zeros(3), [0.0, 0.01, 1.0], np.ones((1, 3)))


def cube_behind_a_wall():
    """A 0.2 m cube at the origin and a 1 m wall 0.5 m from it on the +x side."""
    cube = ReplayBody("cube", (ReplayVisual.from_mesh(trimesh.creation.box((0.2, 0.2, 0.2))),), PoseTrack.fixed(np.eye(4)))
    wall = ReplayBody("wall", (ReplayVisual.from_mesh(trimesh.creation.box((0.02, 1.0, 1.0))),),
                      PoseTrack.fixed(trimesh.transformations.translation_matrix([0.5, 0.0, 0.0])))
    return ReplayScene((cube, wall))


def test_visible_fraction_of_a_cube_behind_a_wall():
    corner = np.array([-1.0, -1.0, 1.0]) / np.sqrt(3.0)
    seen = visible_fraction(cube_behind_a_wall(), "cube", 0.0, [[1, 0, 0], [-1, 0, 0], [0, 0, 1], corner], samples=600)
    assert seen[0] == 0.0  # its +x face looks at the wall
    # one face of six faces a camera along an axis, three a camera on a diagonal
    np.testing.assert_allclose(seen[1:], [1 / 6, 1 / 6, 1 / 2], atol=0.05)
    # the same points every time
    np.testing.assert_array_equal(visible_fraction(cube_behind_a_wall(), "cube", 0.0, [corner], samples=600),
                                  seen[3:])


def test_a_ray_enters_a_convex_hull_exactly_when_it_crosses_it():
    from graspplan.viz.replay import _hull_planes, _rays_hit

    planes = _hull_planes(trimesh.creation.box((2.0, 2.0, 2.0)).vertices)
    assert len(planes) == 6  # one plane per face, not per triangle
    origins = np.array([[-3.0, 0.0, 0.0], [-3.0, 1.5, 0.0], [3.0, 0.0, 0.0], [0.0, 0.0, 0.0], [-3.0, 1.0, 0.0]])
    # towards +x: through the box, beside it, away from it (behind), from inside it, along its face
    np.testing.assert_array_equal(_rays_hit(planes, origins, np.array([1.0, 0.0, 0.0])),
                                  [True, False, False, True, True])
    assert _hull_planes(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]])) is None  # flat


# -- the page --------------------------------------------------------------------------------------

def test_page_holds_every_mesh_and_the_sampled_animation(demo_scene, server_spy):
    html = replay_html(demo_scene)
    cmds = commands(html)
    # meshcat's grid is hidden (it floated above the scene)
    assert {"type": "set_property", "path": "/Grid", "property": "visible", "value": False} in cmds
    objects = sorted(c["path"] for c in cmds if c["type"] == "set_object")
    expected = sorted(f"/meshcat/replay/{b.name}/visual_{i}" for b in demo_scene.bodies for i in range(len(b.visuals)))
    assert objects == expected
    (animation,) = [c for c in cmds if c["type"] == "set_animation"]
    assert animation["options"] == {"play": True, "repetitions": 1}
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    assert set(clips) == {"/meshcat/replay/box", "/meshcat/replay/bar", "/meshcat/replay/contacts"}
    times = demo_scene.frame_times()
    box = {t["name"]: t["keys"] for t in clips["/meshcat/replay/box"]["tracks"]}
    assert clips["/meshcat/replay/box"]["fps"] == 30.0
    np.testing.assert_allclose([k["time"] for k in box[".position"]], times * 30.0)
    np.testing.assert_allclose([k["value"] for k in box[".position"]],
                               demo_scene.bodies[1].track.sample(times)[:, :3, 3])
    bar = {t["name"]: t["keys"] for t in clips["/meshcat/replay/bar"]["tracks"]}
    # Half a turn about z over 2 s: at frame k the quaternion is (0, 0, sin(a/2), cos(a/2)), a = pi k / 60.
    angle = np.pi * times / 2.0
    np.testing.assert_allclose([k["value"] for k in bar[".quaternion"]],
                               np.stack([0 * angle, 0 * angle, np.sin(angle / 2), np.cos(angle / 2)], axis=1),
                               atol=1e-12)
    visible = {t["name"]: t for t in clips["/meshcat/replay/contacts"]["tracks"]}[".visible"]
    assert visible["type"] == "bool"
    assert [(k["time"], k["value"]) for k in visible["keys"]] == [(0.0, False), (30.0, True)]


def test_page_opens_offline():
    html = replay_html(make_demo_scene())
    assert not re.search(r"<(script|link|img|iframe)[^>]+(src|href)\s*=", html, re.IGNORECASE)
    urls = set(re.findall(r"(?:https?|wss?|ftp):\/\/[^\s\"'`)]*", html))
    # The XHTML namespace is an identifier, never fetched; a ws:// template is only used on connect().
    assert urls <= {"http://www.w3.org/1999/xhtml", "ws://${location.host}"}, urls


def test_writing_shuts_the_meshcat_server_down(tmp_path, demo_scene, server_spy):
    out = write_replay_html(demo_scene, tmp_path / "replay.html")
    assert out.read_text(encoding="utf-8").lstrip().startswith("<!DOCTYPE html>")
    assert [p.name for p in tmp_path.iterdir()] == ["replay.html"]
    assert len(server_spy) == 1
    assert_server_gone(*server_spy[0])


def test_a_failed_write_keeps_the_old_file_and_stops_the_server(tmp_path, demo_scene, server_spy, monkeypatch):
    import zmq

    def broken(self):
        raise zmq.Again("Resource temporarily unavailable")

    monkeypatch.setattr(meshcat.visualizer.Visualizer, "static_html", broken)
    target = tmp_path / "replay.html"
    target.write_text("old")
    with pytest.raises(ReplayError, match="did not answer"):
        write_replay_html(demo_scene, target)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["replay.html"]
    assert_server_gone(*server_spy[0])


def test_writing_prints_nothing(tmp_path, capfd):
    write_replay_html(ReplayScene((body("a"),)), tmp_path / "r.html")
    out, err = capfd.readouterr()
    assert (out, err) == ("", "")


def test_a_still_scene_has_no_animation():
    assert not [c for c in commands(replay_html(ReplayScene((body("a"),)))) if c["type"] == "set_animation"]


def test_markers_are_listed_on_the_page_and_the_animation_runs_up_to_the_last(demo_scene):
    import dataclasses

    from graspplan.viz import ReplayMarker

    end = demo_scene.duration
    scene = dataclasses.replace(demo_scene, markers=(ReplayMarker(0.5, "close"), ReplayMarker(end + 2.0, "x <y>")))
    assert scene.duration == end + 2.0 and scene.frame_times()[-1] == end + 2.0
    html = replay_html(scene)
    assert '<li data-t="0.5">0.50 s close</li>' in html
    assert f'<li data-t="{end + 2.0!r}">{end + 2.0:.2f} s x &lt;y&gt;</li>' in html  # labels are escaped
    assert "viewer.animator.time" in html
    assert "graspplan-markers" not in replay_html(demo_scene)
    with pytest.raises(InputError, match="markers.t_s"):
        ReplayMarker(-1.0, "before")
