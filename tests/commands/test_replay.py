"""``graspplan replay``: a replay page from a written plan.json; bad input."""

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


@pytest.fixture(scope="module")
def plan_json(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan")
    assert main(["run", str(BOX), "--out", str(out), "--no-replay", "--no-validate"]) == 0
    return out / "plan.json"


def test_replay_writes_a_self_contained_page(plan_json, tmp_path, capsys):
    page = tmp_path / "page.html"
    assert main(["replay", str(plan_json), "--out", str(page)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {page}"
    html = page.read_text()
    assert "meshcat" in html and len(html) > 100_000


def unsolved(plan_json: Path, tmp_path: Path) -> Path:
    data = json.loads(plan_json.read_text())
    data.update(status="timeout", segments=[], grasp=None, trajectory=None, message="no grasp")
    path = tmp_path / "unsolved.json"
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize("make, expected", [
    (lambda p, d: d / "missing.json", "missing.json: file not found"),
    (lambda p, d: (d / "x.json").write_text("{") and d / "x.json", "invalid JSON"),
    (lambda p, d: (d / "y.json").write_text("{}") and d / "y.json", "not a graspplan plan file"),
    (unsolved, "plan status timeout: there is no timed trajectory to replay"),
])
def test_bad_input_exits_2_with_one_line_and_no_page(plan_json, tmp_path, make, expected):
    page = tmp_path / "page.html"
    done = cli("replay", str(make(plan_json, tmp_path)), "--out", str(page))
    lines = done.stderr.splitlines()
    assert done.returncode == 2 and len(lines) == 1 and expected in lines[0], done.stderr
    assert lines[0].startswith("graspplan replay: error: ") and not page.exists()


def test_help():
    done = cli("replay", "--help", timeout=60)
    assert done.returncode == 0 and "--out replay.html" in done.stdout
