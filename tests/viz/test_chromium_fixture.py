"""Without chromium the render tests are skipped with the way to enable them, unless CI requires them."""

import subprocess
import sys
from pathlib import Path

import pytest

from .harness import REQUIRE_ENV

ROOT = Path(__file__).resolve().parents[2]
ONE_RENDER_TEST = "tests/viz/test_replay_render.py::test_replay_plays_its_animation_on_load"


def run_without_chromium(tmp_path, **env) -> subprocess.CompletedProcess:
    empty = tmp_path / "bin"  # a PATH on which no chromium can be found
    empty.mkdir()
    environment = {"PATH": str(empty), "HOME": str(tmp_path), **env}
    return subprocess.run([sys.executable, "-m", "pytest", ONE_RENDER_TEST, "-q", "-p", "no:cacheprovider",
                           f"--basetemp={tmp_path / 'inner'}"],
                          capture_output=True, text=True, cwd=ROOT, env=environment, timeout=300)


@pytest.mark.parametrize("required", [False, True])
def test_a_missing_chromium_skips_the_render_tests_unless_required(tmp_path, required):
    done = run_without_chromium(tmp_path, **({REQUIRE_ENV: "1"} if required else {}))
    lines = done.stdout.splitlines()
    if required:
        assert done.returncode == 1, done.stdout
        assert f"{REQUIRE_ENV}=1 but no chromium on the PATH" in done.stdout
        assert "1 error" in lines[-1]
    else:
        assert done.returncode == 0, done.stdout + done.stderr
        skipped = [line for line in lines if line.startswith("SKIPPED")]
        assert len(skipped) == 1 and "apt-get install -y chromium" in skipped[0], done.stdout
        assert "1 skipped" in lines[-1]
