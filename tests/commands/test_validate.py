"""``graspplan validate``: the physics verdict of a plan.json, stored back in it; bad input."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from graspplan.cli import main

REPO = Path(__file__).resolve().parents[2]
BOX = REPO / "tests" / "experiment" / "box_barrett.yaml"


def cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "graspplan.cli", *args], capture_output=True, text=True,
                          timeout=timeout)


def test_validate_matches_the_run_verdict_and_stores_it(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(BOX), "--out", str(out), "--no-replay", "--validate"]) == 0
    plan = out / "plan.json"
    from_run = json.loads(plan.read_text())["physics"]
    data = json.loads(plan.read_text())
    data["physics"] = None
    plan.write_text(json.dumps(data))
    capsys.readouterr()
    code = main(["validate", str(plan)])
    captured = capsys.readouterr()
    stored = json.loads(plan.read_text())["physics"]
    assert stored == from_run  # deterministic: the same verdict as during the run
    assert code == (0 if stored["success"] else 1)
    assert f"physics: {stored['reason']}" in captured.out
    assert captured.err == "" if stored["success"] else len(captured.err.splitlines()) == 1


@pytest.mark.parametrize("name, text, expected", [
    ("missing.json", None, "missing.json: file not found"),
    ("bad.json", "[1, 2]", "not a graspplan plan file"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, name, text, expected):
    path = tmp_path / name
    if text is not None:
        path.write_text(text)
    done = cli("validate", str(path))
    lines = done.stderr.splitlines()
    assert done.returncode == 2 and len(lines) == 1 and expected in lines[0], done.stderr
    assert lines[0].startswith("graspplan validate: error: ")


def test_help():
    done = cli("validate", "--help", timeout=60)
    assert done.returncode == 0 and "240 Hz" in " ".join(done.stdout.split())


def test_no_write_prints_the_verdict_and_leaves_the_plan_file_as_it_was(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(BOX), "--out", str(out), "--no-replay", "--no-validate"]) == 0
    plan = out / "plan.json"
    before = plan.read_bytes()
    assert json.loads(before)["physics"] is None
    capsys.readouterr()
    code = main(["validate", str(plan), "--no-write"])
    printed = capsys.readouterr().out
    assert code in (0, 1) and printed.startswith("physics: ")
    assert plan.read_bytes() == before  # not a byte changed
    assert main(["validate", str(plan)]) == code  # while --write (the default) stores the same verdict
    assert json.loads(plan.read_text())["physics"]["reason"] in printed
