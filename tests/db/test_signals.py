"""``graspplan db build`` on Ray or on the process pool stopped by SIGINT (Ctrl-C: the whole process
group) or SIGTERM mid-build: exit 130 / 143 with the one line, every grasp set in the file complete,
no process of the build left (Ray's cluster and its actors, or the pool's workers), and a rerun
finishes the rest, each object once.

The moment is found from what the command does: objects landing in the database."""

from __future__ import annotations

import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from tests.commands.test_signals import Command, tagged_processes

from .conftest import HAND, write_meshes

NAMES = ["cyl_a", "cyl_b", "cyl_c", "caps_a", "caps_b", "cone", "box_a", "box_b"]


def _rows(db) -> tuple[int, list[tuple[int, int]]]:
    """Grasp sets stored, and (n_grasps, grasps stored) per set; (0, []) before the file exists."""
    try:
        conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=1.0)
    except sqlite3.Error:
        return 0, []
    try:
        per_set = conn.execute("SELECT s.n_grasps, (SELECT COUNT(*) FROM grasps g WHERE g.set_id = s.id) "
                               "FROM grasp_sets s").fetchall()
        return len(per_set), per_set
    except sqlite3.Error:
        return 0, []  # not created yet
    finally:
        conn.close()


@pytest.mark.parametrize("engine", ["ray", "pool"])
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=lambda s: signal.Signals(s).name)
def test_a_build_stops_cleanly_and_resumes(tmp_path, signum, engine):
    folder = tmp_path / "meshes"
    write_meshes(folder, set(NAMES))
    db = tmp_path / "g.db"
    args = ["db", "build", "--pool", folder, "--hands", HAND, "--db", db, "--engine", engine, "--workers", "2",
            "--hypotheses", "6", "--no-progress"]
    command = Command(*args)
    command.wait_for(lambda: _rows(db)[0] >= 1)  # mid-build: some objects in, the others being built
    command.send(signum)
    code, stdout, lines = command.finish()
    assert code == 128 + signum, lines
    assert not any("Traceback" in line for line in lines), lines
    assert lines[-1] == f"graspplan db: interrupted by {signal.Signals(signum).name}", lines
    deadline = time.monotonic() + 30
    while tagged_processes(command.tag) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert tagged_processes(command.tag) == []  # no raylet, GCS, actor or pool worker left behind
    done, per_set = _rows(db)
    assert 1 <= done < len(NAMES), "the build finished before it was stopped"
    assert all(n == stored for n, stored in per_set)  # nothing half-written
    resumed = subprocess.run([sys.executable, "-m", "graspplan.cli", *map(str, args)], capture_output=True,
                             text=True, timeout=900)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{len(NAMES) - done} object/hand grasp sets built" in resumed.stdout
    conn = sqlite3.connect(db)
    counts = conn.execute("SELECT o.source, COUNT(*) FROM grasp_sets s JOIN objects o ON o.id = s.object_id "
                          "GROUP BY o.source").fetchall()
    conn.close()
    assert sorted(source.rsplit("/", 1)[-1] for source, _ in counts) == sorted(f"{n}.stl" for n in NAMES)
    assert all(count == 1 for _, count in counts)
