"""The written replay renders in headless Chromium: meshes drawn, animation wired, no console errors."""

import io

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
