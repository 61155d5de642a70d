"""The written replay renders in headless Chromium: meshes drawn, animation wired, no console errors."""

import dataclasses
import io
import json

import numpy as np
import pytest
from PIL import Image

from graspplan.viz import write_replay_html

MESH_COUNT = """(() => {
    const root = viewer.scene.getObjectByName("replay");
    let n = 0;
    if (root) root.traverse(o => { if (o.isMesh) n++; });
    return n;
})()"""


def node_state(name: str) -> str:
    return f"""(() => {{
        const o = viewer.scene.getObjectByName("replay").getObjectByName("{name}");
        return {{position: o.position.toArray(), quaternion: o.quaternion.toArray(), visible: o.visible}};
    }})()"""


def pixels(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


@pytest.fixture
def page(chromium, demo_scene, tmp_path):
    path = write_replay_html(demo_scene, tmp_path / "replay.html")
    page = chromium.open(path)
    n_visuals = sum(len(b.visuals) for b in demo_scene.bodies)
    assert page.wait_for(f"{MESH_COUNT} === {n_visuals} && viewer.animator.actions.length > 0")
    yield page
    page.close()


def test_replay_renders_the_scene_without_console_errors(page, tmp_path):
    image = pixels(page.screenshot())
    (tmp_path / "replay.png").write_bytes(page.screenshot())
    assert image.shape == (600, 800, 3)
    assert image.std() > 20.0
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 50
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    # The sky gradient is blue-dominant everywhere: green-dominant and brown pixels are the bar and table.
    assert np.count_nonzero((g > r + 60) & (g > b + 60)) > 300
    assert np.count_nonzero((r > b + 40) & (r > g)) > 5000
    assert page.problems() == []


def test_replay_plays_its_animation_on_load(page, demo_scene):
    assert page.evaluate("viewer.animator.playing") is True
    assert page.evaluate("viewer.animator.duration") == pytest.approx(demo_scene.duration)


@pytest.mark.parametrize("t", [0.0, 0.55, 1.3, 2.0])
def test_seeking_the_page_shows_the_poses_of_the_tracks(page, demo_scene, t):
    page.evaluate(f"viewer.animator.pause(); viewer.animator.seek({t}); 0")
    for body in demo_scene.bodies[1:3]:
        state = page.evaluate(node_state(body.name))
        T = body.track.sample([t])[0]
        np.testing.assert_allclose(state["position"], T[:3, 3], atol=1e-6)
        # Compare rotations, not quaternion signs: q and -q are the same rotation.
        x, y, z, w = state["quaternion"]
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        np.testing.assert_allclose(R, T[:3, :3], atol=1e-6)
    contacts_visible = page.evaluate(node_state("contacts"))["visible"]
    assert contacts_visible == (t >= demo_scene.bodies[3].visible_from)


def test_the_picture_changes_along_the_animation(page):
    page.evaluate("viewer.animator.pause(); viewer.animator.seek(0); 0")
    start = pixels(page.screenshot())
    page.evaluate("viewer.animator.seek(2); 0")
    end = pixels(page.screenshot())
    changed = np.any(np.abs(start - end) > 30, axis=2)
    assert np.count_nonzero(changed) > 1000
    assert page.problems() == []


@pytest.fixture(scope="module")
def robot_plan():
    """The Panda with the three-finger hand moving two arm joints, closing and lifting a box held at its TCP."""
    from types import SimpleNamespace

    import trimesh

    from graspplan.robot import load_robot
    from graspplan.timing import Segment, Trajectory
    from graspplan.viz import GraspReplay, grasp_time

    robot = load_robot("panda_barrett")
    t = np.linspace(0.0, 3.0, 31)
    q = np.tile(robot.q_home, (len(t), 1))
    j0, j1 = robot.arm_indices[:2]
    q[:, j0] += np.interp(t, [0.0, 2.0], [0.0, 0.6])
    q[:, j1] += np.interp(t, [0.0, 2.0, 3.0], [0.0, 0.3, 0.0])
    trajectory = Trajectory(t=t, q=q, qd=np.gradient(q, t, axis=0), qdd=np.zeros_like(q),
                            segments=(Segment("transit", 0, 15), Segment("close", 15, 20), Segment("lift", 20, 30)))
    t_grasp = grasp_time(trajectory)
    T_world_tcp = robot.tool_pose(trajectory.sample(t_grasp)[0])
    target = SimpleNamespace(name="target", mesh=trimesh.creation.box((0.05, 0.05, 0.08)), T_world_obj=T_world_tcp)
    p_tcp = np.array([[0.025, 0.0, 0.0], [-0.025, 0.0, 0.0]])
    grasp = GraspReplay("target", t_grasp, p_tcp @ T_world_tcp[:3, :3].T + T_world_tcp[:3, 3],
                        np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]) @ T_world_tcp[:3, :3].T, mu=0.5)
    return robot, trajectory, target, grasp


def test_robot_replay_renders_and_carries_the_object(chromium, robot_plan, tmp_path):
    from graspplan.viz import robot_replay_scene

    robot, trajectory, target, grasp = robot_plan
    scene = robot_replay_scene(robot, trajectory, [target], grasp)
    page = chromium.open(write_replay_html(scene, tmp_path / "robot.html"))
    try:
        n_visuals = sum(len(b.visuals) for b in scene.bodies)
        assert page.wait_for(f"{MESH_COUNT} === {n_visuals} && viewer.animator.actions.length > 0")
        page.evaluate(f"viewer.animator.pause(); viewer.animator.seek({trajectory.duration}); 0")
        q_end = trajectory.q[-1]
        T_world_palm = robot.link_transforms(q_end)[robot.link_index(robot.hand.palm_link)]
        palm = page.evaluate(node_state(f"{robot.name}.{robot.hand.palm_link}"))
        np.testing.assert_allclose(palm["position"], T_world_palm[:3, 3], atol=1e-6)
        # The box was at the TCP at the grasp and is carried along: at the end it is at the TCP again.
        box = page.evaluate(node_state("target"))
        np.testing.assert_allclose(box["position"], robot.tool_pose(q_end)[:3, 3], atol=1e-6)
        image = pixels(page.screenshot())
        (tmp_path / "robot.png").write_bytes(page.screenshot())
        r, g, b = image[..., 0], image[..., 1], image[..., 2]
        grey = (np.abs(r - g) < 12) & (np.abs(g - b) < 12) & (r > 90)  # the arm; the sky is saturated blue
        assert np.count_nonzero(grey) > 3000
        assert page.problems() == []
    finally:
        page.close()


# -- the default view of a real grasp -------------------------------------------------------------

MAGENTA = (1.0, 0.0, 1.0, 1.0)  # no other body, nor the sky, has this colour
PROJECTED = """(() => {{
    const root = viewer.scene.getObjectByName("replay");
    const p = new viewer.camera.position.constructor();
    return {names}.map(name => {{
        root.getObjectByName(name).updateMatrixWorld(true);
        return p.setFromMatrixPosition(root.getObjectByName(name).matrixWorld).project(viewer.camera).toArray();
    }});
}})()"""


def magenta_pixels(image: np.ndarray) -> int:
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return int(np.count_nonzero((r - g > 80) & (b - g > 80)))


@pytest.fixture(scope="module")
def shelf_plan():
    """A Grasp-RRT plan of the duck in the shelf compartment (three-finger hand), ended by an
    iteration budget, not the clock."""
    from pathlib import Path

    from graspplan.experiment.config import load_config
    from graspplan.experiment.outputs import grasp_contacts
    from graspplan.experiment.pipeline import prepare, run_planner
    from graspplan.viz import GraspReplay, grasp_time

    config = load_config(Path(__file__).resolve().parents[2] / "configs" / "shelf_barrett.yaml")
    planner = config.planner.model_copy(update={"grasp_rrt": config.planner.grasp_rrt.model_copy(
        update={"max_iterations": 2000})})
    config = config.model_copy(update={"planner": planner, "time_limit": 300.0})
    prepared = prepare(config)
    result = run_planner(prepared, seed=0)
    assert result.solved, result.message
    scene = prepared.scene
    grasp = GraspReplay.from_hand_contacts(scene.target.name, grasp_time(result.trajectory),
                                           grasp_contacts(scene, result), scene.target.friction)
    return scene, result, grasp


def rendered_at_grasp(chromium, scene, path):
    page = chromium.open(write_replay_html(scene, path))
    n_visuals = sum(len(b.visuals) for b in scene.bodies)
    assert page.wait_for(f"{MESH_COUNT} === {n_visuals} && viewer.animator.actions.length > 0")
    return page


def test_the_default_view_of_a_shelf_grasp_shows_the_object_the_hand_and_the_robot(chromium, shelf_plan, tmp_path):
    from graspplan.viz import default_camera, robot_replay_scene
    from graspplan.viz.replay import ReplayScene

    scene, result, grasp = shelf_plan
    objects = (scene.target, *scene.obstacles)
    replay = robot_replay_scene(scene.robot, result.trajectory, objects, grasp, target_rgba=MAGENTA)
    robot_bodies = [b.name for b in replay.bodies if b.name.startswith(f"{scene.robot.name}.")]
    # It looks from the side the hand came from: within 60 degrees of the reversed approach axis.
    view = replay.camera.position - replay.camera.target
    approach = result.grasp.T_world_tcp[:3, 2]
    assert np.degrees(np.arccos(-approach @ view / np.linalg.norm(view))) <= 60.0 + 1e-6
    page = rendered_at_grasp(chromium, replay, tmp_path / "shelf.html")
    try:
        page.evaluate(f"viewer.animator.pause(); viewer.animator.seek({grasp.t_grasp}); 0")
        png = page.screenshot()
        (tmp_path / "shelf.png").write_bytes(png)
        seen = magenta_pixels(pixels(png))
        # every link of the robot projects into the picture (normalised device coordinates in [-1, 1])
        ndc = np.array(page.evaluate(PROJECTED.format(names=json.dumps(robot_bodies))))
        assert np.all(np.abs(ndc[:, :2]) <= 1.0) and np.all(np.abs(ndc[:, 2]) < 1.0), ndc
        assert page.evaluate('viewer.scene_tree.find(["Grid"]).object.visible') is False
        assert page.problems() == []
    finally:
        page.close()
    # The front-right view of the robot and the duck (the default before) shows the shelf's wall.
    framed = [b for b in replay.bodies if b.name in robot_bodies or b.name == grasp.object_name]
    before = dataclasses.replace(replay, camera=default_camera(ReplayScene(tuple(framed))))
    page = rendered_at_grasp(chromium, before, tmp_path / "before.html")
    try:
        page.evaluate(f"viewer.animator.pause(); viewer.animator.seek({grasp.t_grasp}); 0")
        hidden = magenta_pixels(pixels(page.screenshot()))
    finally:
        page.close()
    print(f"duck pixels at the grasp: {seen} in the default view, {hidden} from the front right")
    assert seen >= 40 and hidden < seen / 4
