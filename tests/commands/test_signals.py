"""SIGINT and SIGTERM at several moments of ``graspplan run`` (and of a bench's process pool).

Each run is the real command in a fresh process group. SIGINT goes to the whole group, as Ctrl-C at
a terminal sends it; SIGTERM goes to the command's process, as ``kill`` or a supervisor sends it.
The moment is found from what the command does, not from a clock: its temporary output directory
appearing (before planning), or its ``-v`` progress records (the plan being timed, the replay being
written, the bench's pool started). Afterwards: exit status 130 / 143, no traceback, the
interruption as the last stderr line (the only one without ``-v``), nothing of the run in or
beside ``--out`` (an earlier run's files there are removed too), and no process of the run left
(the meshcat server and the pool's workers included).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
import uuid
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BOX_CONFIG = REPO / "tests" / "experiment" / "box_barrett.yaml"
TIMEOUT_S = 600


def tagged_processes(tag: str) -> list[int]:
    """Live processes started with ``tag`` in their environment (zombies excluded)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if tag.encode() in (entry / "environ").read_bytes() and (entry / "stat").read_text().split()[2] != "Z":
                found.append(int(entry.name))
        except OSError:  # gone meanwhile, or not ours to read
            continue
    return found


class Command:
    """A graspplan command in its own process group, its stderr read line by line as it comes."""

    def __init__(self, *args: str | Path):
        self.tag = f"graspplan-signal-test-{uuid.uuid4()}"
        env = {**os.environ, "GRASPPLAN_SIGNAL_TEST": self.tag}
        self.proc = subprocess.Popen([sys.executable, "-m", "graspplan.cli", *map(str, args)], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, start_new_session=True, env=env)
        self.lines: list[str] = []
        self.seen = threading.Condition()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self) -> None:
        for line in self.proc.stderr:
            with self.seen:
                self.lines.append(line.rstrip("\n"))
                self.seen.notify_all()

    def wait_for_line(self, text: str) -> None:
        with self.seen:
            ok = self.seen.wait_for(lambda: any(text in line for line in self.lines) or self.proc.poll() is not None,
                                    timeout=TIMEOUT_S)
        assert ok and self.proc.poll() is None, f"the command ended before {text!r}: {self.lines}"

    def wait_for(self, condition) -> None:
        deadline = time.monotonic() + TIMEOUT_S
        while not condition():
            assert self.proc.poll() is None and time.monotonic() < deadline, self.lines
            time.sleep(0.01)

    def send(self, signum: int) -> None:
        if signum == signal.SIGINT:
            os.killpg(self.proc.pid, signum)  # Ctrl-C: the whole process group
        else:
            self.proc.send_signal(signum)

    def finish(self) -> tuple[int, str, list[str]]:
        stdout = self.proc.stdout.read()  # stderr is the reader thread's alone
        self.proc.wait(timeout=TIMEOUT_S)
        self.reader.join(timeout=TIMEOUT_S)
        return self.proc.returncode, stdout, self.lines


def temporaries(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if p.name.startswith(".graspplan-"))


def earlier_run(out: Path) -> None:
    out.mkdir()
    for name in ("plan.json", "trajectory.csv", "replay.html"):
        (out / name).write_text(f"an earlier run's {name}\n")


def assert_stopped(command: Command, signum: int, out: Path, *, earlier: bool, verbose: bool) -> None:
    code, stdout, lines = command.finish()
    name = signal.Signals(signum).name
    assert code == 128 + signum, lines
    assert not any("Traceback" in line for line in lines), lines
    assert lines and lines[-1] == f"graspplan run: interrupted by {name}", lines
    if not verbose:
        assert len(lines) == 1
    assert stdout == ""  # the summary is printed only after the outputs landed
    if earlier:
        assert out.is_dir() and list(out.iterdir()) == []  # the earlier run's files are gone too
    else:
        assert not out.exists()
    assert temporaries(out.parent) == []
    deadline = time.monotonic() + 30
    while tagged_processes(command.tag) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert tagged_processes(command.tag) == []  # no meshcat server, no worker left behind


SIGNALS = [signal.SIGINT, signal.SIGTERM]


@pytest.mark.parametrize("signum", SIGNALS, ids=lambda s: signal.Signals(s).name)
def test_before_planning(tmp_path, signum):
    out = tmp_path / "out"
    earlier_run(out)
    command = Command("run", BOX_CONFIG, "--out", out, "--replay", "--no-validate")
    command.wait_for(lambda: any(name.startswith(".graspplan-tmp-") for name in temporaries(tmp_path)))
    command.send(signum)  # its output directory is made: it is loading the config and the scene
    assert_stopped(command, signum, out, earlier=True, verbose=False)


@pytest.mark.parametrize("signum", SIGNALS, ids=lambda s: signal.Signals(s).name)
def test_while_the_plan_is_timed(tmp_path, signum):
    out = tmp_path / "out"
    earlier_run(out)
    command = Command("-v", "run", BOX_CONFIG, "--out", out, "--replay", "--no-validate")
    command.wait_for_line("timing the plan")
    command.send(signum)
    assert_stopped(command, signum, out, earlier=True, verbose=True)


@pytest.mark.parametrize("signum", SIGNALS, ids=lambda s: signal.Signals(s).name)
def test_while_the_replay_is_written(tmp_path, signum):
    out = tmp_path / "out"
    command = Command("-v", "run", BOX_CONFIG, "--out", out, "--replay", "--no-validate")
    command.wait_for_line("writing the replay")
    command.wait_for(lambda: len(tagged_processes(command.tag)) > 1)  # the meshcat server is up
    command.send(signum)
    assert_stopped(command, signum, out, earlier=False, verbose=True)


def test_ctrl_c_stops_a_bench_and_its_workers(tmp_path):
    config = tmp_path / "bench.yaml"
    config.write_text(f"extends: {BOX_CONFIG}\nbench: {{planners: [grasp_rrt], seeds: 4, workers: 2}}\n")
    out = tmp_path / "out"
    command = Command("-v", "bench", config, "--out", out, "--no-progress")
    command.wait_for_line("bench: 4 runs on 2 worker processes")
    command.wait_for(lambda: len(tagged_processes(command.tag)) >= 3)  # the command and its two workers
    command.send(signal.SIGINT)
    code, stdout, lines = command.finish()
    assert code == 130 and lines[-1] == "graspplan bench: interrupted by SIGINT", lines
    assert not any("Traceback" in line for line in lines), lines
    assert not out.exists() and temporaries(tmp_path) == []
    deadline = time.monotonic() + 30
    while tagged_processes(command.tag) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert tagged_processes(command.tag) == []
