"""The exit-code promise of the README, past the schema (issue 14).

Bad input: exit status 2, one line on stderr naming the file, the key and what was expected, no
traceback, nothing half-written; no plan: exit status 1. Every cause of the issue's table is run
here as the real command in a fresh process, with its inputs built inside the test, and checked
for its exit status, its one stderr line (the file and the key it must name, what it must say)
and the state of ``--out`` (or of the plan file) afterwards.

Work is shared: most cases fail at load (cheap); the cases that need a plan use the one made by
the concurrent-runs scenario (a second run into the ``--out`` of a run at work), which runs once
per session even under pytest-xdist.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.plan_edits import set_at

REPO = Path(__file__).resolve().parents[2]
BOX_CONFIG = REPO / "tests" / "experiment" / "box_barrett.yaml"
BOX_SCENE = REPO / "tests" / "experiment" / "box_on_table.yaml"
BASE_CONFIG = REPO / "configs" / "base.yaml"
LONG = "n" * 300  # a file name longer than any file system's 255 bytes


def graspplan(*args: str | Path, timeout: float = 600) -> subprocess.CompletedProcess:
    """The real command in a fresh interpreter (so C libraries' prints and exit-time messages count)."""
    return subprocess.run([sys.executable, "-m", "graspplan.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


def snapshot(path: Path) -> dict | None:
    """What ``path`` holds: None if absent, the digest of a file, or a directory's entries (recursively)."""
    if not path.exists():
        return None
    if path.is_file():
        return {"": hashlib.sha256(path.read_bytes()).hexdigest()}
    return {str(p.relative_to(path)): hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "dir"
            for p in sorted(path.rglob("*"))}


def leftovers(directory: Path) -> list[str]:
    """Temporary directories or lock files of graspplan's output helpers left in ``directory``."""
    return sorted(p.name for p in directory.iterdir() if p.name.startswith(".graspplan-")) if directory.is_dir() else []


# -- building inputs ---------------------------------------------------------------------------------

def scene_file(tmp: Path, name: str = "scene.yaml", *, replace: tuple[tuple[str, str], ...] = (),
               append: str = "") -> Path:
    """The box scene with text replaced (each replacement must apply) and lines appended."""
    text = BOX_SCENE.read_text()
    for old, new in replace:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp / name
    path.write_text(text + append)
    return path


def config_file(tmp: Path, text: str = "", *, scene: Path | None = None, name: str = "exp.yaml") -> Path:
    """The box experiment config with more keys (and another scene file)."""
    path = tmp / name
    path.write_text(f"extends: {BOX_CONFIG}\n" + (f"scene: {scene}\n" if scene else "") + text)
    return path


def mesh_file(tmp: Path, name: str, vertices: list[tuple[float, float, float]], faces: list[tuple[int, int, int]]) -> Path:
    path = tmp / name
    path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in vertices)
                    + "".join(f"f {a} {b} {c}\n" for a, b, c in faces))
    return path


def flat_mesh(tmp: Path) -> Path:
    """Two triangles: a square without thickness."""
    return mesh_file(tmp, "flat.obj", [(0, 0, 0), (0.1, 0, 0), (0.1, 0.1, 0), (0, 0.1, 0)], [(1, 2, 3), (1, 3, 4)])


def collinear_mesh(tmp: Path) -> Path:
    return mesh_file(tmp, "line.obj", [(0, 0, 0), (0.1, 0, 0), (0.2, 0, 0), (0.3, 0, 0)], [(1, 2, 3), (2, 3, 4)])


def tetrahedron(tmp: Path) -> Path:
    return mesh_file(tmp, "tet.obj", [(0, 0, 0), (0.1, 0, 0), (0, 0.1, 0), (0, 0, 0.1)],
                     [(1, 3, 2), (1, 2, 4), (1, 4, 3), (2, 3, 4)])


TARGET_BOX = "  primitive: {type: box, extents: [0.05, 0.05, 0.10]}"
TABLE_BOX = "    primitive: {type: box, extents: [0.6, 0.8, 0.04]}"
TABLE_POSE = "pose: {xyz: [0.55, 0.0, -0.02]}"
TARGET_POSE = "pose: {xyz: [0.5, 0.0, 0.05]}"


def target_mesh(tmp: Path, mesh: Path, scale: str = "1.0") -> Path:
    return scene_file(tmp, replace=((TARGET_BOX, f"  mesh: {{path: {mesh}, scale: {scale}}}"),))


def contacts_file(tmp: Path, text: str, name: str = "grasp.yaml") -> Path:
    path = tmp / name
    path.write_text(text)
    return path


GOOD_CONTACT = "{position: [0.05, 0, 0], normal: [-1, 0, 0], model: point_friction, friction: 0.5}"


def unwritable_dir(tmp: Path) -> Path:
    """A directory nothing can be created in: immutable (chattr +i, which stops root too), else
    read-only by its mode (for a user other than root), else /proc (for anyone)."""
    directory = tmp / "locked"
    directory.mkdir()
    with contextlib.suppress(OSError):  # no chattr on this machine
        subprocess.run(["chattr", "+i", str(directory)], capture_output=True)
    if _writable(directory):
        directory.chmod(0o555)
    if _writable(directory):
        directory.chmod(0o755)
        return Path("/proc")
    return directory


def _writable(directory: Path) -> bool:
    probe = directory / "probe"
    try:
        probe.write_text("x")
    except OSError:
        return False
    probe.unlink()
    return True


def release(tmp: Path) -> None:
    locked = tmp / "locked"
    if locked.exists():
        subprocess.run(["chattr", "-i", str(locked)], capture_output=True)
        locked.chmod(0o755)


def earlier_run(out: Path) -> Path:
    """An --out holding the files of an earlier run (their content does not matter)."""
    out.mkdir(parents=True, exist_ok=True)
    for name in ("plan.json", "trajectory.csv", "replay.html"):
        (out / name).write_text(f"earlier {name}\n")
    return out


def earlier_bench(out: Path) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    for name in ("results.csv", "summary.json", "success_rate.png"):
        (out / name).write_text("earlier\n")
    (out / "ompl").mkdir()
    (out / "ompl" / "old_scene_panda_barrett.log").write_text("earlier\n")
    return out


# -- the plan every plan case edits: made by two runs into one --out at once --------------------------

@contextlib.contextmanager
def session_lock(path: Path):
    with open(path, "w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        yield


def run_concurrently(root: Path) -> dict:
    """Start a run; once it holds the lock of its --out, stop it there (SIGSTOP, so the overlap
    does not depend on the machine's speed), run a second command into the same --out, let the
    first go on (SIGCONT) and wait for it."""
    out = root / "run"
    first = subprocess.Popen([sys.executable, "-m", "graspplan.cli", "run", str(BOX_CONFIG), "--out", str(out),
                              "--no-replay", "--no-validate"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300  # its temporary directory is made once it holds the lock
    while not any(name.startswith(".graspplan-tmp-") for name in leftovers(root)) and first.poll() is None \
            and time.monotonic() < deadline:
        time.sleep(0.01)
    first.send_signal(signal.SIGSTOP)
    held = leftovers(root)
    try:
        second = graspplan("run", BOX_CONFIG, "--out", out, "--seed", "2", "--no-replay", "--no-validate")
    finally:
        first.send_signal(signal.SIGCONT)
    first_out, first_err = first.communicate(timeout=600)
    return {"held": held, "first": [first.returncode, first_out, first_err, first.pid],
            "second": [second.returncode, second.stdout, second.stderr], "out": str(out),
            "files": sorted(p.name for p in out.iterdir()) if out.is_dir() else None, "left": leftovers(root)}


@pytest.fixture(scope="module")
def concurrent(tmp_path_factory, worker_id) -> dict:
    """The concurrent-runs scenario, once per test session (xdist workers share it)."""
    root = tmp_path_factory.getbasetemp()
    if worker_id != "master":
        root = root.parent
    shared = root / "exit_codes_shared"
    with session_lock(root / "exit_codes_shared.lock"):
        outcome = shared / "outcome.json"
        if not outcome.exists():
            shutil.rmtree(shared, ignore_errors=True)
            shared.mkdir()
            outcome.write_text(json.dumps(run_concurrently(shared)))
    return json.loads(outcome.read_text())


def test_a_second_run_into_the_same_out_is_refused_while_the_first_lands_alone(concurrent):
    assert concurrent["held"], "the first run never took its lock"
    code, out, err, pid = concurrent["first"]
    assert code == 0 and err == "", err
    code, out, err = concurrent["second"]
    lines = err.splitlines()
    assert code == 2 and len(lines) == 1 and out == "", err
    assert lines[0] == (f"graspplan run: error: {concurrent['out']}: --out: another graspplan command (pid "
                        f"{concurrent['first'][3]}) is writing to it; wait for it to finish")
    assert concurrent["files"] == ["plan.json", "trajectory.csv"]  # the first run's, complete, nothing mixed in
    plan = json.loads((Path(concurrent["out"]) / "plan.json").read_text())
    assert plan["seed"] == 1 and plan["status"] == "solved"  # the config's seed, not the second run's 2
    assert concurrent["left"] == []


def plan_copy(concurrent: dict, tmp: Path, edit: Callable[[dict], None] | None = None) -> Path:
    """A copy of the shared plan (in tmp/run/plan.json), edited by hand."""
    run = tmp / "run"
    run.mkdir()
    data = json.loads((Path(concurrent["out"]) / "plan.json").read_text())
    if edit is not None:
        edit(data)
    path = run / "plan.json"
    path.write_text(json.dumps(data, indent=1))
    return path


# -- the cases ---------------------------------------------------------------------------------------

@dataclass
class Case:
    """One command line and what must come of it.

    Attributes:
        argv: the arguments after ``graspplan`` (the first is the command).
        code: the exit status.
        names: what the one stderr line must contain (the file and the key at fault), in order.
        says: what it must also say (what was expected).
        watch: the output (or plan file) whose state is checked afterwards.
        after: "untouched" (as before the command), "emptied" (the directory is left without the
            earlier outputs it held), "absent", or "written" (a successful command: changed, then
            ``check``-ed).
        not_named: what the line must not contain (the wrong file or an internal name).
        check: a further check of ``watch`` after a successful command.
    """

    argv: list
    code: int = 2
    names: tuple = ()
    says: str = ""
    watch: Path | None = None
    after: str = "untouched"
    not_named: tuple = ()
    check: Callable[[Path], None] | None = None


def run_case(case: Case, tmp: Path) -> None:
    command = case.argv[0]
    before = snapshot(case.watch) if case.watch is not None else None
    done = graspplan(*case.argv)
    assert "Traceback" not in done.stderr, done.stderr
    assert done.returncode == case.code, done.stderr
    if case.code == 0:
        assert done.stderr == ""
    else:
        lines = done.stderr.splitlines()
        assert len(lines) == 1 and done.stdout == "", done.stderr
        line = lines[0]
        assert line.startswith(f"graspplan {command}: error: "), line
        position = 0
        for name in case.names:
            found = line.find(str(name), position)
            assert found >= 0, f"{name!r} not named (in this order) in: {line}"
            position = found + len(str(name))
        assert case.says in line, line
        for wrong in case.not_named:
            assert str(wrong) not in line, line
    if case.watch is not None:
        after = snapshot(case.watch)
        if case.after == "untouched":
            assert after == before
        elif case.after == "emptied":
            assert before and after == {}
        elif case.after == "absent":
            assert after is None
        else:
            assert after is not None and after != before
            case.check(case.watch)
        assert leftovers(case.watch.parent) == []
    assert leftovers(tmp) == []


CASES: dict[str, Callable[[Path, dict], Case]] = {}


def case(name: str):
    def register(build):
        CASES[name] = build
        return build
    return register


# output or cache path unusable

@case("run --out a file")
def _(tmp, shared):
    (tmp / "f.txt").write_text("x")
    return Case(["run", BOX_CONFIG, "--out", tmp / "f.txt"], names=("f.txt", "--out"),
                says="is a file; expected a directory", watch=tmp / "f.txt")


@case("run --out inside a file")
def _(tmp, shared):
    (tmp / "f.txt").write_text("x")
    return Case(["run", BOX_CONFIG, "--out", tmp / "f.txt" / "out"], names=("f.txt/out", "--out"),
                says="f.txt is a file, not a directory", watch=tmp / "f.txt")


@case("run --out in a read-only directory")
def _(tmp, shared):
    locked = unwritable_dir(tmp)
    return Case(["run", BOX_CONFIG, "--out", locked / "out"], names=(locked / "out", "--out"),
                says=f"cannot write in {locked}:", watch=locked / "out", after="absent")


@case("run --out /proc/x")
def _(tmp, shared):
    return Case(["run", BOX_CONFIG, "--out", "/proc/graspplan-x"], names=("/proc/graspplan-x", "--out"),
                says="cannot write in /proc")


@case("run --out a name over 255 characters")
def _(tmp, shared):
    return Case(["run", BOX_CONFIG, "--out", tmp / LONG], names=("--out",),
                says="is 300 bytes, longer than the file system allows (255)", watch=tmp)  # nothing made in tmp


@case("run --out ''")
def _(tmp, shared):
    return Case(["run", BOX_CONFIG, "--out", ""], names=("--out",), says="expected a directory name, got ''")


@case("run --cache-dir a file, checked before any work")
def _(tmp, shared):
    (tmp / "cache").write_text("x")
    return Case(["run", BOX_CONFIG, "--out", tmp / "out", "--planner", "ranked_rrtconnect", "--cache-dir", tmp / "cache"],
                names=("cache", "--cache-dir"), says="is a file; expected a directory", watch=tmp / "out",
                after="absent")


@case("grasps --out a file")
def _(tmp, shared):
    (tmp / "f.txt").write_text("x")
    return Case(["grasps", BOX_SCENE, "--out", tmp / "f.txt"], names=("f.txt", "--out"), says="is a file",
                watch=tmp / "f.txt")


@case("bench --out a file")
def _(tmp, shared):
    (tmp / "f.txt").write_text("x")
    return Case(["bench", BOX_CONFIG, "--out", tmp / "f.txt"], names=("f.txt", "--out"), says="is a file",
                watch=tmp / "f.txt")


@case("replay --out an existing directory")
def _(tmp, shared):
    plan = plan_copy(shared, tmp)
    (tmp / "page").mkdir()
    return Case(["replay", plan, "--out", tmp / "page"], names=("page", "--out"),
                says="is a directory; expected a file", watch=tmp / "page")


@case("replay --out ''")
def _(tmp, shared):
    plan = plan_copy(shared, tmp)
    return Case(["replay", plan, "--out", ""], names=("--out",), says="expected a file name, got ''",
                watch=plan.parent)


# input path over 255 characters

@case("analyze a name over 255 characters")
def _(tmp, shared):
    return Case(["analyze", tmp / f"{LONG}.yaml"], names=(f"{LONG}.yaml",), says="File name too long")


@case("replay a name over 255 characters")
def _(tmp, shared):
    return Case(["replay", tmp / f"{LONG}.json", "--out", tmp / "page.html"], names=(f"{LONG}.json",),
                says="File name too long", watch=tmp / "page.html", after="absent")


@case("validate a name over 255 characters")
def _(tmp, shared):
    return Case(["validate", tmp / f"{LONG}.json"], names=(f"{LONG}.json",), says="File name too long")


# non-finite or degenerate geometry

@case("obstacle at xyz .inf")
def _(tmp, shared):
    scene = scene_file(tmp, replace=((TABLE_POSE, "pose: {xyz: [.inf, 0.0, -0.02]}"),))
    return Case(["run", config_file(tmp, scene=scene), "--out", tmp / "out"],
                names=(scene, "obstacles[0].pose.xyz[0]"), says="finite number", watch=tmp / "out", after="absent")


@case("box with an infinite extent")
def _(tmp, shared):
    scene = scene_file(tmp, replace=((TABLE_BOX, "    primitive: {type: box, extents: [0.6, .inf, 0.04]}"),))
    return Case(["run", config_file(tmp, scene=scene), "--out", tmp / "out"],
                names=(scene, "obstacles[0].primitive.extents[1]"), says="finite number")


@case("flat mesh as the target")
def _(tmp, shared):
    scene = target_mesh(tmp, flat_mesh(tmp))
    return Case(["run", config_file(tmp, scene=scene), "--out", tmp / "out"], names=(scene, "target.mesh.path"),
                says="is flat: its vertices lie in a plane", watch=tmp / "out", after="absent")


@case("flat mesh as an obstacle (grasps)")
def _(tmp, shared):
    scene = scene_file(tmp, replace=((TABLE_BOX, f"    mesh: {{path: {flat_mesh(tmp)}}}"),))
    return Case(["grasps", scene, "--out", tmp / "out"], names=(scene, "obstacles[0].mesh.path"), says="is flat",
                watch=tmp / "out", after="absent")


@case("collinear mesh")
def _(tmp, shared):
    scene = target_mesh(tmp, collinear_mesh(tmp))
    return Case(["run", config_file(tmp, scene=scene), "--out", tmp / "out"], names=(scene, "target.mesh.path"),
                says="its vertices lie on a line")


@case("mesh scaled to a point")
def _(tmp, shared):
    scene = target_mesh(tmp, tetrahedron(tmp), scale="1e-5")
    return Case(["run", config_file(tmp, scene=scene), "--out", tmp / "out"], names=(scene, "target.mesh.path"),
                says="its vertices coincide")


@case("mesh scale .inf")
def _(tmp, shared):
    scene = target_mesh(tmp, tetrahedron(tmp), scale=".inf")
    return Case(["run", config_file(tmp, scene=scene), "--out", tmp / "out"], names=(scene, "target.mesh.scale"),
                says="finite number")


@case("target at xyz .nan (run)")
def _(tmp, shared):
    scene = scene_file(tmp, replace=((TARGET_POSE, "pose: {xyz: [.nan, 0.0, 0.05]}"),))
    return Case(["run", config_file(tmp, scene=scene), "--out", tmp / "out"], names=(scene, "target.pose.xyz[0]"),
                says="finite number")


@case("target at xyz .nan (bench, two worker processes)")
def _(tmp, shared):
    scene = scene_file(tmp, replace=((TARGET_POSE, "pose: {xyz: [.nan, 0.0, 0.05]}"),))
    config = config_file(tmp, "bench: {planners: [grasp_rrt], seeds: 2, workers: 2}\n", scene=scene)
    return Case(["bench", config, "--out", tmp / "out"], names=(scene, "target.pose.xyz[0]"), says="finite number",
                watch=tmp / "out", after="absent")


# extreme numbers

@case("lift_height .inf")
def _(tmp, shared):
    config = config_file(tmp, "lift_height: .inf\n")
    return Case(["run", config, "--out", tmp / "out"], names=(config, "lift_height"), says="finite number")


@case("control_rate_hz 1.0e-9")
def _(tmp, shared):
    config = config_file(tmp, "timing: {control_rate_hz: 1.0e-9}\n")
    return Case(["run", config, "--out", tmp / "out"], names=(config, "timing.control_rate_hz"),
                says="greater than or equal to 10")


@case("control_rate_hz 1.0e+7")
def _(tmp, shared):
    config = config_file(tmp, "timing: {control_rate_hz: 1.0e+7}\n")
    return Case(["run", config, "--out", tmp / "out"], names=(config, "timing.control_rate_hz"),
                says="less than or equal to 10000")


@case("a velocity limit of 1e-12")
def _(tmp, shared):
    config = config_file(tmp, "timing: {velocity_limits: {panda_joint4: 1e-12}}\n")
    return Case(["run", config, "--out", tmp / "out"], names=(config, "timing.velocity_limits.panda_joint4"),
                says="greater than or equal to 0.001")


@case("a robot spec acceleration limit of 1e-12")
def _(tmp, shared):
    spec = tmp / "slow_panda.yaml"
    spec.write_text((REPO / "envs" / "robots" / "panda_gripper.yaml").read_text().replace(
        "panda_joint1: 15.0", "panda_joint1: 1e-12"))
    config = config_file(tmp, f"robot: {spec}\nplanner: {{preshape: open}}\n")
    return Case(["run", config, "--out", tmp / "out"], names=(spec, "acceleration_limits.panda_joint1"),
                says="greater than or equal to 0.001")


@case("contacts cone_edges 100000000")
def _(tmp, shared):
    path = contacts_file(tmp, f"cone_edges: 100000000\ncontacts:\n  - {GOOD_CONTACT}\n")
    return Case(["analyze", path], names=(path, "cone_edges"), says="less than or equal to 16")


@case("grasps box_step 1.0e-6")
def _(tmp, shared):
    path = tmp / "grasps.yaml"
    path.write_text(f"scene: {BOX_SCENE}\nsynthesis: {{box_step: 1.0e-6}}\n")
    return Case(["grasps", path, "--out", tmp / "out"], names=(path, "synthesis.box_step"),
                says="greater than or equal to 0.002", watch=tmp / "out", after="absent")


@case("analyze 2,000 contacts")
def _(tmp, shared):
    path = contacts_file(tmp, "contacts:\n" + f"  - {GOOD_CONTACT}\n" * 2000)
    return Case(["analyze", path], names=(path, "contacts"), says="List should have at most 64 items")


@case("epsilon_linf of 12 contacts")
def _(tmp, shared):
    path = contacts_file(tmp, "contacts:\n" + f"  - {GOOD_CONTACT}\n" * 12)
    return Case(["analyze", path, "--metrics", "epsilon_linf"], names=(path, "contacts"),
                says="epsilon_linf takes at most 4 contacts")


@case("YAML 1e5 is a number")
def _(tmp, shared):
    config = config_file(tmp, "time_limit: 1e5\n")
    return Case(["run", config, "--out", tmp / "out"], names=(config, "time_limit"),
                says="less than or equal to 3600 (got 100000.0)")


# hand-edited plan.json

@case("validate: NaN in a segment's waypoints")
def _(tmp, shared):
    plan = plan_copy(shared, tmp, set_at(("segments", 0, "waypoints", 1, 2), float("nan")))
    return Case(["validate", plan], names=(plan, "segments[0].waypoints[1][2]"), says="finite number", watch=plan)


@case("validate: NaN in grasp.q_grasp")
def _(tmp, shared):
    plan = plan_copy(shared, tmp, set_at(("grasp", "q_grasp", 3), float("nan")))
    return Case(["validate", plan], names=(plan, "grasp.q_grasp[3]"), says="finite number", watch=plan)


@case("validate: the plan's scene changed to another scene")
def _(tmp, shared):
    plan = plan_copy(shared, tmp, set_at(("scene",), str(REPO / "envs" / "scenes" / "tabletop_clutter.yaml")))
    return Case(["validate", plan], names=(plan, "scene_sha256"), says="is not the one this plan was made in",
                watch=plan)


@case("replay: the plan's scene changed to another scene")
def _(tmp, shared):
    plan = plan_copy(shared, tmp, set_at(("scene",), str(REPO / "envs" / "scenes" / "shelf.yaml")))
    return Case(["replay", plan, "--out", tmp / "page.html"], names=(plan, "scene_sha256"),
                says="is not the one this plan was made in", watch=tmp / "page.html", after="absent")


@case("replay: the plan's scene file was edited")
def _(tmp, shared):
    scene = scene_file(tmp, replace=((TABLE_POSE, "pose: {xyz: [0.56, 0.0, -0.02]}"),))
    plan = plan_copy(shared, tmp, set_at(("scene",), str(scene)))
    return Case(["replay", plan, "--out", tmp / "page.html"], names=(plan, "scene_sha256"),
                says="is not the one this plan was made in", watch=tmp / "page.html", after="absent")


@case("validate: 1e308 in q")
def _(tmp, shared):
    plan = plan_copy(shared, tmp, set_at(("trajectory", "q", 5, 1), 1e308))
    return Case(["validate", plan], names=(plan, "trajectory.q[5][1]"), says="less than or equal to", watch=plan)


@case("validate: a joint value outside its limits")
def _(tmp, shared):
    plan = plan_copy(shared, tmp, set_at(("segments", 0, "waypoints", 1, 1), 3.0))
    return Case(["validate", plan], names=(plan, "segments[0].waypoints[1][1]"),
                says="is outside the limits [-1.8326, 1.8326] of joint panda_joint2", watch=plan)


@case("replay: a string in q")
def _(tmp, shared):
    plan = plan_copy(shared, tmp, set_at(("grasp", "q_grasp", 1), "0.1"))
    return Case(["replay", plan, "--out", tmp / "page.html"], names=(plan, "grasp.q_grasp[1]"),
                says="valid number (got '0.1')", watch=tmp / "page.html", after="absent")


@case("replay --out the plan itself")
def _(tmp, shared):
    plan = plan_copy(shared, tmp)
    return Case(["replay", plan, "--out", plan], names=(plan, "--out"), says="would destroy its own input", watch=plan)


# exit 2 naming the right file and key

@case("robot kuka_iiwa in a config")
def _(tmp, shared):
    config = config_file(tmp, "robot: kuka_iiwa\n")
    return Case(["run", config, "--out", tmp / "out"], names=(config, "robot"), says="unknown robot 'kuka_iiwa'",
                not_named=(BOX_SCENE.name,))


@case("time_limit .inf")
def _(tmp, shared):
    config = config_file(tmp, "time_limit: .inf\n")
    return Case(["run", config, "--out", tmp / "out"], names=(config, "time_limit"), says="finite number",
                not_named=("control_rate_hz",))


@case("--time-limit inf")
def _(tmp, shared):
    return Case(["run", BOX_CONFIG, "--out", tmp / "out", "--time-limit", "inf"], names=("--time-limit",),
                says="finite number")


@case("friction .inf")
def _(tmp, shared):
    scene = scene_file(tmp, replace=(("friction: 0.8", "friction: .inf"),))
    return Case(["run", config_file(tmp, scene=scene), "--out", tmp / "out"], names=(scene, "target.friction"),
                says="finite number")


@case("NaN in q_start")
def _(tmp, shared):
    scene = scene_file(tmp, append="q_start: [0, .nan, 0, -2, 0, 1.5, 0.7, 0, 0, 0, 0, 0, 0, 0, 0]\n")
    return Case(["run", config_file(tmp, scene=scene), "--out", tmp / "out"], names=(scene, "q_start[1]"),
                says="finite number", not_named=("T_world_palm",))


@case("base rpy NaN")
def _(tmp, shared):
    scene = scene_file(tmp, append="base: {rpy: [0, .nan, 0]}\n")
    return Case(["run", config_file(tmp, scene=scene), "--out", tmp / "out"], names=(scene, "base.rpy[1]"),
                says="finite number")


# extra stderr lines

@case("a start configuration in collision")
def _(tmp, shared):
    scene = scene_file(tmp, append="  - name: post\n    primitive: {type: box, extents: [0.1, 0.1, 0.1]}\n"
                                   "    pose: {xyz: [0.307, 0.0, 0.47]}\n")
    return Case(["run", config_file(tmp, scene=scene), "--out", tmp / "out"], names=(scene, "q_start"),
                says="start configuration (with the hand pre-shape) is in collision", watch=tmp / "out", after="absent")


@case("1e300 in a contact position")
def _(tmp, shared):
    path = contacts_file(tmp, "contacts:\n  - {position: [1e300, 0, 0], normal: [-1, 0, 0], model: frictionless}\n")
    return Case(["analyze", path], names=(path, "contacts[0].position[0]"), says="magnitude of at most 100")


def _grasps_written(out: Path) -> None:
    data = json.loads((out / "grasps.json").read_text())
    assert data["target"] == "box" and (out / "grasps.csv").read_text().startswith("rank,")


@case("grasps prints nothing on stderr")
def _(tmp, shared):
    path = tmp / "grasps.yaml"
    path.write_text(f"scene: {BOX_SCENE}\nsynthesis: {{n_normal: 8, box_step: null, n_rolls: 1, standoffs: [0.0], "
                    "max_hypotheses: 8}\nworkers: 1\n")
    return Case(["grasps", path, "--out", tmp / "out", "--cache-dir", tmp / "cache", "--no-progress"], code=0,
                watch=tmp / "out", after="written", check=_grasps_written)


@case("robot check --out /proc/x, checked before any work")
def _(tmp, shared):
    return Case(["robot", "check", "panda_barrett", "--out", "/proc/graspplan-x.html"],
                names=("/proc/graspplan-x.html", "--out"), says="cannot write in /proc")


@case("robot setup --out its own URDF")
def _(tmp, shared):
    urdf = tmp / "hand.urdf"
    shutil.copy(REPO / "envs" / "robots" / "barrett_hand.urdf", urdf)
    return Case(["robot", "setup", urdf, "--tip", "bh_base_link", "--out", urdf, "--force"], names=(urdf, "--out"),
                says="is the output", watch=urdf)


@case("robot setup --mount-xyz nan")
def _(tmp, shared):
    return Case(["robot", "setup", REPO / "envs" / "robots" / "barrett_hand.urdf", "--tip", "bh_base_link",
                 "--out", tmp / "spec.yaml", "--mount-xyz", "nan", "0", "0"], names=("--mount-xyz",),
                says="three finite numbers", watch=tmp / "spec.yaml", after="absent")


# mass .inf

@case("mass .inf")
def _(tmp, shared):
    scene = scene_file(tmp, replace=(("mass: 0.2", "mass: .inf"),))
    return Case(["run", config_file(tmp, scene=scene), "--out", tmp / "out"], names=(scene, "target.mass"),
                says="finite number")


# stale, mixed or clobbered outputs

@case("a bad config into an --out holding an earlier run")
def _(tmp, shared):
    out = earlier_run(tmp / "out")
    config = config_file(tmp, "planner: {name: rrt}\n")
    return Case(["run", config, "--out", out], names=(config, "planner.name"), says="'grasp_rrt' or 'ranked_rrtconnect'",
                watch=out, after="emptied")


@case("no plan found into an --out holding an earlier run")
def _(tmp, shared):
    out = earlier_run(tmp / "out")
    return Case(["run", BOX_CONFIG, "--out", out, "--time-limit", "0.001", "--no-replay"], code=1,
                says="no plan found (", watch=out, after="emptied")


@case("a second bench into the same directory")
def _(tmp, shared):
    out = earlier_bench(tmp / "out")
    return Case(["bench", BOX_CONFIG, "--out", out], names=(out, "--out"),
                says="holds the outputs of an earlier graspplan bench; --force replaces them", watch=out)


def _only_the_new_bench(out: Path) -> None:
    files = sorted(str(p.relative_to(out)) for p in out.rglob("*"))
    assert files == ["grasp_quality.png", "ompl", "ompl/box_on_table_panda_barrett.log", "planning_time.png",
                     "results.csv", "success_rate.png", "summary.json"]
    assert json.loads((out / "summary.json").read_text())["runs"] == 1


@case("bench --force replaces only its own earlier outputs")
def _(tmp, shared):
    out = earlier_bench(tmp / "out")
    config = config_file(tmp, "time_limit: 2.0\nbench: {planners: [grasp_rrt], seeds: 1, workers: 1}\n")
    return Case(["bench", config, "--out", out, "--force"], code=0, watch=out, after="written",
                check=_only_the_new_bench)


@case("bench --force does not delete other files")
def _(tmp, shared):
    out = earlier_bench(tmp / "out")
    (out / "notes.txt").write_text("mine\n")
    return Case(["bench", BOX_CONFIG, "--out", out, "--force"], names=(out, "--out"),
                says="holds files graspplan bench does not write (notes.txt)", watch=out)


@case("a config file named plan.json inside --out")
def _(tmp, shared):
    out = tmp / "out"
    out.mkdir()
    config = config_file(out, name="plan.json")
    return Case(["run", config, "--out", out], names=(out, "--out"), says="is inside the output", watch=out)


# the command line itself

@case("argparse: a bad flag value is one line, not a usage block")
def _(tmp, shared):
    return Case(["run", BOX_CONFIG, "--out", tmp / "out", "--seed", "x"], names=("argument --seed",),
                says="invalid int value: 'x'")


@pytest.mark.parametrize("name", list(CASES))
def test_each_cause_keeps_the_promise(tmp_path, concurrent, name):
    built = CASES[name](tmp_path, concurrent)
    try:
        run_case(built, tmp_path)
    finally:
        release(tmp_path)
