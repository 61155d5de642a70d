import csv
import json
from pathlib import Path

import pytest

from graspplan.cli import main

REPO = Path(__file__).resolve().parents[2]
SCENE = REPO / "envs" / "scenes" / "tabletop_clutter.yaml"


@pytest.fixture
def config(tmp_path):
    path = tmp_path / "grasps.yaml"
    path.write_text(
        f"scene: {SCENE}\n"
        "robot: panda_gripper\n"
        "synthesis: {n_normal: 24, box_step: 0.03, n_rolls: 2, standoffs: [0.0], max_hypotheses: 48}\n"
        "ranking: {weights: {quality: 1.0, clearance: 0.5, reachability: 1.0}}\n"
        "workers: 1\n"
    )
    return path


def test_grasps_writes_ranked_json_and_csv_and_reuses_the_cache(config, tmp_path, capsys):
    out, cache = tmp_path / "out", tmp_path / "cache"
    assert main(["grasps", str(config), "--out", str(out), "--cache-dir", str(cache), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "mug / panda_gripper" in printed and "built" in printed and "grasps.json" in printed
    data = json.loads((out / "grasps.json").read_text())
    assert data["robot"] == "panda_gripper" and data["cache"]["hit"] is False
    assert data["ranking"]["weights"] == {"quality": 1.0, "clearance": 0.5, "reachability": 1.0}
    grasps = data["grasps"]
    assert len(grasps) == data["grasp_set"]["n_grasps"] > 0
    assert [g["rank"] for g in grasps] == list(range(len(grasps)))
    valid = [g for g in grasps if g["status"] == "ok"]
    assert grasps[: len(valid)] == valid  # valid grasps first
    assert all(g["reachability"] == 0.0 for g in grasps[len(valid):])
    assert [g["combined"] for g in valid] == sorted((g["combined"] for g in valid), reverse=True)
    assert all(g["grasp"]["contacts"] and len(g["grasp"]["T_obj_tcp"]) == 4 for g in grasps)
    rows = list(csv.DictReader((out / "grasps.csv").open()))
    assert [int(r["index"]) for r in rows] == [g["index"] for g in grasps]

    assert main(["grasps", str(config), "--out", str(out), "--cache-dir", str(cache), "--no-progress"]) == 0
    assert "loaded from cache" in capsys.readouterr().out
    assert json.loads((out / "grasps.json").read_text())["cache"]["hit"] is True


def test_a_scene_file_alone_uses_default_parameters(tmp_path):
    from graspplan.grasps.pipeline import load_job

    job = load_job(SCENE, robot="panda_barrett", workers=1)
    assert job.scene_path == SCENE and job.robot == "panda_barrett" and job.synthesis.n_rolls == 4


def test_bad_input_is_one_line_on_stderr(tmp_path, capsys):
    out = tmp_path / "out"  # not tmp_path itself: an --out holding the input file is refused
    assert main(["grasps", str(tmp_path / "missing.yaml"), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.yaml" in err[0] and "file not found" in err[0]
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"scene: {SCENE}\nsynthesis: {{n_rolls: 0}}\n")
    assert main(["grasps", str(bad), "--out", str(out)]) == 2
    assert "synthesis.n_rolls" in capsys.readouterr().err
    assert not out.exists()


def test_a_scene_without_a_target_is_an_error(tmp_path, capsys):
    scene = tmp_path / "empty.yaml"
    scene.write_text("name: empty\nrobot: panda_gripper\nobstacles: []\n")
    assert main(["grasps", str(scene), "--out", str(tmp_path / "o")]) == 2
    assert "target" in capsys.readouterr().err
