"""``graspplan run``: outputs, determinism, exit codes and exactly one stderr line on bad input."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from graspplan.cli import main

REPO = Path(__file__).resolve().parents[2]
BOX = REPO / "tests" / "experiment" / "box_barrett.yaml"
BOX_SCENE = REPO / "tests" / "experiment" / "box_on_table.yaml"


def cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """The real command in a fresh interpreter (so C libraries' prints and exit-time warnings count)."""
    return subprocess.run([sys.executable, "-m", "graspplan.cli", *args], capture_output=True, text=True,
                          timeout=timeout)


def without_wall_clock(path: Path) -> dict:
    data = json.loads(path.read_text())
    data["stats"].pop("planning_time_s")
    return data


@pytest.fixture(scope="module")
def subprocess_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    return out, cli("run", str(BOX), "--out", str(out), "--replay", "--validate")


def test_run_writes_the_plan_its_trajectory_and_a_replay_and_prints_nothing_else(subprocess_run):
    from graspplan.experiment.outputs import read_plan
    from graspplan.timing import Trajectory

    out, done = subprocess_run
    assert done.returncode == 0 and done.stderr == ""
    assert "grasp_rrt on box_on_table / panda_barrett, seed 1: solved" in done.stdout
    assert "physics (pybullet): " in done.stdout and "wrote" in done.stdout
    plan = read_plan(out / "plan.json")
    assert plan.result.solved and plan.robot == "panda_barrett" and plan.scene == BOX_SCENE
    assert plan.config == BOX and plan.physics is not None
    timed = Trajectory.from_csv(out / "trajectory.csv")
    for name in ("t", "q", "qd", "qdd"):
        np.testing.assert_array_equal(getattr(timed, name), getattr(plan.result.trajectory, name))
    assert timed.segments == plan.result.trajectory.segments
    html = (out / "replay.html").read_text()
    assert "meshcat" in html and len(html) > 100_000
    assert sorted(p.name for p in out.iterdir()) == ["plan.json", "replay.html", "trajectory.csv"]


def test_the_same_config_and_seed_give_the_same_plan_json(subprocess_run, tmp_path, capsys):
    out, _ = subprocess_run
    assert main(["run", str(BOX), "--out", str(tmp_path), "--no-replay", "--validate"]) == 0
    assert capsys.readouterr().err == ""
    assert without_wall_clock(tmp_path / "plan.json") == without_wall_clock(out / "plan.json")


def config(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "exp.yaml"
    path.write_text(f"extends: {BOX}\n{text}")
    return path


def scene_with_unknown_key(tmp_path: Path) -> Path:
    scene = tmp_path / "s.yaml"
    scene.write_text(BOX_SCENE.read_text() + "lights: 2\n")
    return config(tmp_path, f"scene: {scene}\n")


BAD_INPUT = {
    "missing file": (lambda d: d / "missing.yaml", (), "missing.yaml: file not found"),
    "broken YAML": (lambda d: config(d, "seed: [1,\n"), (), "invalid YAML at line"),
    "unknown planner": (lambda d: config(d, "planner: {name: rrt_star}\n"), (), "planner.name: Input should be"),
    "planner flag": (lambda d: BOX, ("--planner", "rrt_star"), "planner: unknown planner 'rrt_star'"),
    "unknown scene": (lambda d: config(d, "scene: nowhere\n"), (), "scene: unknown scene 'nowhere'"),
    "unknown key": (lambda d: config(d, "timing: {velocity: 1}\n"), (), "timing.velocity: unknown key"),
    "wrong type": (lambda d: config(d, "time_limit: soon\n"), (), "time_limit: Input should be a valid number"),
    "unknown scene key": (scene_with_unknown_key, (), "s.yaml: lights: unknown key"),
}


@pytest.mark.parametrize("case", BAD_INPUT, ids=str)
def test_bad_input_exits_2_with_one_stderr_line_and_no_output(tmp_path, case):
    make, extra, expected = BAD_INPUT[case]
    out = tmp_path / "out"
    done = cli("run", str(make(tmp_path)), "--out", str(out), *extra)
    lines = done.stderr.splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert lines[0].startswith("graspplan run: error: ") and expected in lines[0]
    assert done.stdout == "" and not (out.exists() and any(out.iterdir()))


def scene_with(tmp_path: Path, *, obstacle_at=None, target_at=None) -> Path:
    text = BOX_SCENE.read_text()
    if target_at is not None:
        text = text.replace("pose: {xyz: [0.5, 0.0, 0.05]}", f"pose: {{xyz: {target_at}}}")
    if obstacle_at is not None:
        text += f"  - name: post\n    primitive: {{type: box, extents: [0.1, 0.1, 0.1]}}\n    pose: {{xyz: {obstacle_at}}}\n"
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    return path


def home_tcp() -> list[float]:
    from graspplan.robot import load_robot

    robot = load_robot("panda_barrett")
    q = np.array(robot.q_home, dtype=float)
    q[robot.hand_indices] = robot.hand.expand(robot.hand.preshapes["spherical"])
    return robot.tool_pose(q, frame="tcp")[:3, 3].tolist()


@pytest.mark.parametrize("case, expected", [("collision", "q_start: start configuration (with the hand pre-shape) "
                                             "is in collision"), ("reach", "target.pose: object 'box' is out of reach")])
def test_start_in_collision_and_object_out_of_reach_exit_2(tmp_path, capsys, case, expected):
    scene = scene_with(tmp_path, obstacle_at=home_tcp()) if case == "collision" else \
        scene_with(tmp_path, target_at=[0.5, 1.6, 0.05])
    out = tmp_path / "out"
    out.mkdir()
    (out / "plan.json").write_text("{}")  # a stale file from an earlier run must not survive
    assert main(["run", str(config(tmp_path, f"scene: {scene}\n")), "--out", str(out)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and expected in lines[0] and str(scene) in lines[0]
    assert not any(out.iterdir())


def test_no_plan_found_exits_1_with_the_reason(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(BOX), "--out", str(out), "--time-limit", "0.001"]) == 1
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("graspplan run: error: no plan found (")
    assert not (out.exists() and any(out.iterdir()))


def test_the_baseline_plans_through_run_with_the_seed_and_grasp_cache_asked_for(tmp_path, capsys):
    from graspplan.experiment.outputs import read_plan

    out, cache = tmp_path / "out", tmp_path / "cache"
    small_set = config(tmp_path, "synthesis: {max_hypotheses: 200}\n")  # a grasp set built in seconds
    args = ["run", str(small_set), "--out", str(out), "--planner", "ranked_rrtconnect", "--seed", "3",
            "--cache-dir", str(cache), "--no-replay", "--no-validate"]
    assert main(args) == 0
    printed = capsys.readouterr()
    assert printed.err == ""
    assert "ranked_rrtconnect on box_on_table / panda_barrett, seed 3: solved" in printed.out
    plan = read_plan(out / "plan.json")
    assert plan.result.planner == "ranked_rrtconnect" and plan.result.seed == 3  # not the config's seed 1
    assert [s.name for s in plan.result.segments] == ["transit", "approach", "close", "lift"]
    assert plan.result.grasp.force_closure and plan.result.grasp.n_contacts >= 3
    # the grasp set was built into --cache-dir, not $GRASPPLAN_CACHE
    from graspplan.grasps.cache import resolve_cache_dir

    assert len(list((cache / "grasp_sets").glob("*.npz"))) == 1
    before = set(resolve_cache_dir().rglob("*.npz"))
    # the same seed again: the same plan, the grasp set read back from the cache
    assert main([*args[:2], "--out", str(tmp_path / "again"), *args[4:]]) == 0
    capsys.readouterr()
    assert without_wall_clock(tmp_path / "again" / "plan.json") == without_wall_clock(out / "plan.json")
    assert set(resolve_cache_dir().rglob("*.npz")) == before


def test_the_seed_flag_changes_the_plan(subprocess_run, tmp_path, capsys):
    out, _ = subprocess_run  # the config's seed, 1
    assert main(["run", str(BOX), "--out", str(tmp_path), "--seed", "4", "--no-replay", "--no-validate"]) == 0
    assert "seed 4: solved" in capsys.readouterr().out
    mine, theirs = without_wall_clock(tmp_path / "plan.json"), without_wall_clock(out / "plan.json")
    assert mine["seed"] == 4 and theirs["seed"] == 1
    assert mine["segments"] != theirs["segments"]


def test_ctrl_c_exits_130_with_one_line_and_no_traceback(tmp_path):
    import os
    import select
    import signal
    import time

    # a search that cannot succeed (no grasp has epsilon 0.9) and would run for two minutes
    endless = config(tmp_path, "planner: {grasp_rrt: {min_epsilon: 0.9, max_iterations: null}}\ntime_limit: 120\n")
    proc = subprocess.Popen([sys.executable, "-m", "graspplan.cli", "-vv", "run", str(endless), "--out",
                             str(tmp_path / "out")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        # wait until the command is at work (the robot loaded: past the imports, inside the command)
        lines, deadline = [], time.monotonic() + 120
        while not any("loaded robot" in line for line in lines):
            assert time.monotonic() < deadline and proc.poll() is None, "".join(lines)
            if select.select([proc.stderr], [], [], 1.0)[0]:
                lines.append(proc.stderr.readline())
        time.sleep(1.0)
        os.kill(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130
    assert stderr.splitlines()[-1] == "graspplan run: interrupted by SIGINT"
    assert "Traceback" not in "".join(lines) + stderr and stdout == ""
    assert not (tmp_path / "out").exists()


def test_help():
    done = cli("run", "--help", timeout=60)
    assert done.returncode == 0 and "--out DIR" in done.stdout and "Exit status" in done.stdout
