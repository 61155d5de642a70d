import trimesh

from graspplan.grasps.cache import CACHE_ENV, content_key, load_or_build, mesh_digest, resolve_cache_dir



def test_cache_dir_precedence(tmp_path, monkeypatch):
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "env"))
    assert resolve_cache_dir(tmp_path / "arg") == tmp_path / "arg"
    assert resolve_cache_dir() == tmp_path / "env"
    monkeypatch.delenv(CACHE_ENV)
    assert resolve_cache_dir().parts[-2:] == (".cache", "graspplan")


def test_key_changes_with_mesh_scale_hand_and_parameters():
    box = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    bigger = box.copy().apply_scale(1.01)
    hand = {"hand": "h", "urdf_sha256": "0"}
    params = {"seed": 0, "n_rolls": 4}
    base = content_key(box, hand, params)
    assert base == content_key(box.copy(), dict(hand), dict(params))
    assert mesh_digest(box) != mesh_digest(bigger)
    assert base != content_key(bigger, hand, params)
    assert base != content_key(box, {**hand, "urdf_sha256": "1"}, params)
    assert base != content_key(box, hand, {**params, "n_rolls": 5})


def test_load_or_build_reuses_then_rebuilds_on_a_new_key(tmp_path, make_grasp_set):
    calls = []

    def build(key):
        def _build():
            calls.append(key)
            return make_grasp_set(key=key)
        return _build

    first = load_or_build("a" * 64, build("a" * 64), tmp_path)
    second = load_or_build("a" * 64, build("a" * 64), tmp_path)
    assert (first.hit, second.hit) == (False, True)
    assert second.grasp_set.equals(first.grasp_set)
    third = load_or_build("b" * 64, build("b" * 64), tmp_path)
    assert not third.hit and calls == ["a" * 64, "b" * 64]


def test_a_corrupt_cache_file_is_rebuilt(tmp_path, make_grasp_set):
    key = "c" * 64
    first = load_or_build(key, lambda: make_grasp_set(key=key), tmp_path)
    first.path.write_bytes(b"truncated")
    again = load_or_build(key, lambda: make_grasp_set(key=key), tmp_path)
    assert not again.hit and again.grasp_set.equals(first.grasp_set)


def test_get_grasp_set_reuses_the_cache_and_rebuilds_when_mesh_or_parameters_change(tmp_path, gripper, box_mesh):
    from graspplan.grasps import SynthesisParams, get_grasp_set

    params = SynthesisParams(n_normal=6, box_step=None, n_rolls=2, max_hypotheses=8)
    first = get_grasp_set(gripper, box_mesh, params, cache_dir=tmp_path)
    again = get_grasp_set(gripper, box_mesh.copy(), params, cache_dir=tmp_path)
    assert not first.hit and again.hit and again.path == first.path
    assert again.grasp_set.equals(first.grasp_set) and first.grasp_set.key in first.path.name
    scaled = get_grasp_set(gripper, box_mesh.copy().apply_scale(1.1), params, cache_dir=tmp_path)
    other_seed = get_grasp_set(gripper, box_mesh, params.model_copy(update={"seed": 1}), cache_dir=tmp_path)
    other_friction = get_grasp_set(gripper, box_mesh, params.model_copy(update={"friction": 0.3}), cache_dir=tmp_path)
    assert not (scaled.hit or other_seed.hit or other_friction.hit)
    assert len({first.path, scaled.path, other_seed.path, other_friction.path}) == 4
    # worker count and chunk size do not change the result, so they do not change the key
    chunked = get_grasp_set(gripper, box_mesh, params.model_copy(update={"chunk_size": 3}), cache_dir=tmp_path)
    assert chunked.hit
