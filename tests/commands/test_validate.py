"""``graspplan validate``: the verdict of a plan.json, printed and stored back in it; engines and
trials; bad input exits 2 with one line naming the field and writes nothing."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from graspplan.cli import main

REPO = Path(__file__).resolve().parents[2]
BOX = REPO / "tests" / "experiment" / "box_barrett.yaml"
BOX_SCENE = REPO / "tests" / "experiment" / "box_on_table.yaml"


def cli(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "graspplan.cli", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    """A run's plan.json with its verdict (the box, the three-finger hand, seed 1)."""
    out = tmp_path_factory.mktemp("validate")
    assert main(["run", str(BOX), "--out", str(out), "--no-replay", "--validate"]) == 0
    return out / "plan.json"


def test_validate_matches_the_run_verdict_and_stores_it(planned, tmp_path, capsys):
    plan = tmp_path / "plan.json"
    data = json.loads(planned.read_text())
    from_run = data["physics"]
    data["physics"] = None
    plan.write_text(json.dumps(data))
    capsys.readouterr()
    code = main(["validate", str(plan)])
    captured = capsys.readouterr()
    stored = json.loads(plan.read_text())["physics"]
    assert stored == from_run  # deterministic: the same verdict as during the run
    assert code == (0 if stored["success"] else 1)
    lines = captured.out.splitlines()
    assert lines[0] == f"physics (pybullet): {stored['reason']}"
    assert lines[1].startswith("  push before closing ")
    assert [line.split()[0] for line in lines[2:]] == [t["name"] for t in stored["tests"]]
    assert captured.err == "" if stored["success"] else len(captured.err.splitlines()) == 1


def test_trials_rerun_the_verdict_perturbed(planned, tmp_path, capsys):
    plan = tmp_path / "plan.json"
    plan.write_text(planned.read_text())
    main(["validate", str(plan), "--trials", "3", "--seed", "4"])
    out = capsys.readouterr().out
    stored = json.loads(plan.read_text())["physics"]
    assert len(stored["trials"]) == 2
    held = sum(t["held"] for t in stored["trials"])
    assert f"  robust: {held} of 2 perturbed trials held" in out
    nominal = {k: v for k, v in stored.items() if k != "trials"}
    assert nominal == {k: v for k, v in json.loads(planned.read_text())["physics"].items() if k != "trials"}


def edited(planned: Path, tmp_path: Path, edit) -> Path:
    data = json.loads(planned.read_text())
    edit(data)
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(data))
    return path


def _beyond_limits(data):
    data["trajectory"]["q"][5][3] = 10.0


def _nan(data):
    data["trajectory"]["q"][7][0] = float("nan")


def _other_robot(data):
    data["robot"] = "panda_gripper"


@pytest.mark.parametrize("edit, args, expected", [
    (None, ("--trials", "0"), "--trials: must be >= 1 (got 0)"),
    (None, ("--trials", "-2"), "--trials: must be >= 1 (got -2)"),
    (None, ("--engine", "bullet"), "--engine: unknown engine 'bullet'; engines: pybullet, mujoco"),
    (_beyond_limits, (), "trajectory.q[5]: joint panda_joint4 = 10 is outside its limits"),
    (_nan, (), "plan.json: trajectory.q[7][0]: Input should be a finite number (got nan)"),
    (_other_robot, (), "joint_names: the plan's joints do not match robot 'panda_gripper'"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(planned, tmp_path, edit, args, expected):
    path = edited(planned, tmp_path, edit or (lambda data: None))
    before = path.read_bytes()
    done = cli("validate", str(path), *args)
    lines = done.stderr.splitlines()
    assert done.returncode == 2 and len(lines) == 1 and expected in lines[0], done.stderr
    assert lines[0].startswith("graspplan validate: error: ")
    assert path.read_bytes() == before


def test_a_plan_from_another_scene_start_is_bad_input(planned, tmp_path):
    # the same scene with another start configuration: the plan does not start there
    scene = tmp_path / "moved_start.yaml"
    q_start = [0.3, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398] + [0.0] * 8
    scene.write_text(BOX_SCENE.read_text() + f"q_start: {q_start}\n")
    path = edited(planned, tmp_path, lambda data: data.update(scene=str(scene)))
    done = cli("validate", str(path))
    lines = done.stderr.splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert f"{path}: trajectory.q[0]: the trajectory does not start at the scene's start configuration" in lines[0]


@pytest.mark.parametrize("name, text, expected", [
    ("missing.json", None, "missing.json: file not found"),
    ("bad.json", "[1, 2]", "not a graspplan plan file"),
])
def test_files_that_are_not_plans(tmp_path, name, text, expected):
    path = tmp_path / name
    if text is not None:
        path.write_text(text)
    done = cli("validate", str(path))
    lines = done.stderr.splitlines()
    assert done.returncode == 2 and len(lines) == 1 and expected in lines[0], done.stderr


def test_help():
    done = cli("validate", "--help", timeout=60)
    text = " ".join(done.stdout.split())
    assert done.returncode == 0 and "240 Hz" in text and "--trials" in text and "--engine" in text


def test_no_write_prints_the_verdict_and_leaves_the_plan_file_as_it_was(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(BOX), "--out", str(out), "--no-replay", "--no-validate"]) == 0
    plan = out / "plan.json"
    before = plan.read_bytes()
    assert json.loads(before)["physics"] is None
    capsys.readouterr()
    code = main(["validate", str(plan), "--no-write"])
    printed = capsys.readouterr().out
    assert code in (0, 1) and printed.startswith("physics (pybullet): ")
    assert plan.read_bytes() == before  # not a byte changed
    assert main(["validate", str(plan)]) == code  # while --write (the default) stores the same verdict
    assert json.loads(plan.read_text())["physics"]["reason"] in printed
