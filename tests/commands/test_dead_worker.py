"""``graspplan bench`` on a generated config whose oracle worker dies mid-check (SIGKILL): exit
status 1, one stderr line naming what died and what it was doing, nothing in ``--out``, no process
of the command left (the worker asleep on another seed included).

The command is the graspplan program (``graspplan.cli.main``, as the console script calls it), run
from a script that first replaces the oracle's job with one that kills its worker on seed 1 and
sleeps on the others; the spawned workers import that script as their main module, so they run the
replacement too.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

from tests.commands.test_signals import tagged_processes, temporaries

REPO = Path(__file__).resolve().parents[2]
BOX_CONFIG = REPO / "tests" / "experiment" / "box_barrett.yaml"
GUARD_S = 180  # far beyond what the command takes; had it waited for the lost seed, it would hang

DRIVER = '''\
import os, signal, sys, time

from graspplan.cli import main
from graspplan.experiment import bench


def dies_on_seed_one(job):
    if job[4] == 1:
        os.kill(os.getpid(), signal.SIGKILL)
    time.sleep(3600)


bench._oracle_job = dies_on_seed_one  # here and in the spawned workers (this is their main module)

if __name__ == "__main__":
    sys.exit(main())
'''


def test_bench_exits_1_with_one_line_when_an_oracle_worker_dies(tmp_path):
    driver = tmp_path / "graspplan_dies.py"
    driver.write_text(DRIVER)
    config = tmp_path / "bench.yaml"
    config.write_text(f"extends: {BOX_CONFIG}\nbench: {{planners: [grasp_rrt], seeds: 1, workers: 2, scenes: [\n"
                      "  {generate: tabletop, split: development, count: 2, robot: panda_gripper}]}\n")
    out = tmp_path / "out"
    tag = f"graspplan-dead-worker-test-{uuid.uuid4()}"
    command = subprocess.Popen([sys.executable, str(driver), "bench", str(config), "--out", str(out), "--no-progress"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                               env={**os.environ, "GRASPPLAN_TEST": tag})
    try:
        stdout, stderr = command.communicate(timeout=GUARD_S)
    except subprocess.TimeoutExpired:
        os.killpg(command.pid, signal.SIGKILL)  # the command and its workers
        command.communicate()
        pytest.fail(f"graspplan bench still running {GUARD_S} s after its worker died: it hangs")
    lines = stderr.splitlines()
    assert command.returncode == 1, stderr
    assert len(lines) == 1 and re.fullmatch(
        r"graspplan bench: error: a worker process \(pid \d+\) died \(signal 9, SIGKILL\) while checking tabletop "
        r"\(development\) seed 1 for panda_gripper", lines[0]), lines
    assert stdout == ""
    assert not out.exists() and temporaries(tmp_path) == []  # the scenes generated meanwhile did not land
    stop = time.monotonic() + 30
    while tagged_processes(tag) and time.monotonic() < stop:
        time.sleep(0.1)
    assert tagged_processes(tag) == []  # the worker asleep on seed 0 was stopped
