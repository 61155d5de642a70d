"""``graspplan bench``: a sweep on the local process pool, its files, and bad input."""

import csv
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BOX = REPO / "tests" / "experiment" / "box_barrett.yaml"


def cli(*args: str, timeout: float = 600, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "graspplan.cli", *args], capture_output=True, text=True,
                          timeout=timeout, env=None if env is None else {**os.environ, **env})


def test_bench_on_two_workers_matches_an_in_process_sweep(tmp_path):
    from graspplan.experiment.bench import run_bench
    from graspplan.experiment.config import load_config

    config = tmp_path / "bench.yaml"
    config.write_text(f"extends: {BOX}\nbench: {{planners: [grasp_rrt], seeds: [1, 3], workers: 2}}\n")
    out = tmp_path / "out"
    done = cli("bench", str(config), "--out", str(out))
    assert done.returncode == 0 and done.stderr == "", done.stderr
    assert "grasp_rrt on box_on_table/panda_barrett: " in done.stdout
    rows = list(csv.DictReader((out / "results.csv").open()))
    expected = run_bench(load_config(config), workers=1).runs
    assert [(r["seed"], r["status"], float(r["epsilon"]), int(r["tree_size"])) for r in rows] == [
        (str(r.seed), r.status, r.epsilon, r.tree_size) for r in expected]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"] == 2 and set(summary["planners"]) == {"grasp_rrt"}
    names = sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file())
    assert names == ["grasp_quality.png", "ompl/box_on_table_panda_barrett.log", "planning_time.png",
                     "results.csv", "success_rate.png", "summary.json"]


@pytest.mark.parametrize("args, expected", [
    (["missing.yaml"], "missing.yaml: file not found"),
    ([str(BOX), "--workers", "0"], "--workers: Input should be greater than or equal to 1"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, args, expected):
    done = cli("bench", *args, "--out", str(tmp_path / "out"), timeout=120)
    lines = done.stderr.splitlines()
    assert done.returncode == 2 and len(lines) == 1 and expected in lines[0], done.stderr
    assert not (tmp_path / "out").exists()


def test_seeds_override_the_config_and_progress_draws_a_bar_on_stderr(tmp_path):
    config = tmp_path / "bench.yaml"
    config.write_text(f"extends: {BOX}\nbench: {{planners: [grasp_rrt], seeds: [4, 5, 6], workers: 1}}\n")
    out = tmp_path / "out"
    # FORCE_COLOR makes rich draw as on a terminal although stderr is a pipe here (without
    # --progress a pipe gets no bar: the two-worker sweep above has an empty stderr)
    done = cli("bench", str(config), "--out", str(out), "--seeds", "2", "--progress", env={"FORCE_COLOR": "1"})
    assert done.returncode == 0, done.stderr
    assert [row["seed"] for row in csv.DictReader((out / "results.csv").open())] == ["0", "1"]
    assert "100% of 2 solved" in done.stdout and "2 runs in" in done.stdout
    text = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", done.stderr)  # without the terminal's control sequences
    assert "bench" in text and "1/2" in text and "2/2" in text


def test_a_bad_fourth_scene_exits_2_before_any_run(tmp_path):
    scene = REPO / "tests" / "experiment" / "box_on_table.yaml"
    sunk = tmp_path / "sunk_box.yaml"  # the box 2 cm down into the table
    sunk.write_text(scene.read_text().replace("pose: {xyz: [0.5, 0.0, 0.05]}", "pose: {xyz: [0.5, 0.0, 0.03]}"))
    config = tmp_path / "bench.yaml"
    config.write_text(f"extends: {BOX}\nbench: {{planners: [grasp_rrt], seeds: 20, workers: 2, scenes: [\n"
                      f"  {{scene: {scene}}}, {{scene: {scene}, robot: panda_gripper, preshape: open}},\n"
                      f"  {{scene: {scene}, preshape: wide}}, {{scene: {sunk}}}]}}\n")
    done = cli("bench", str(config), "--out", str(tmp_path / "out"), timeout=300)
    lines = done.stderr.splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert "sunk_box.yaml: target: object 'box' starts inside 'table' (obstacles[0]) by 20.0 mm" in lines[0]
    assert done.stdout == "" and not (tmp_path / "out").exists()


def test_help():
    done = cli("bench", "--help", timeout=60)
    assert done.returncode == 0 and "ompl_benchmark_statistics" in done.stdout
