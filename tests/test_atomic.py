import os
import subprocess
import sys
import textwrap

import pytest

from graspplan import atomic, signals
from graspplan.atomic import atomic_path, check_cache_dir, output_dir, output_file, output_lock, write_text_atomic
from graspplan.errors import InputError

OWN = ("plan.json", "trajectory.csv", "replay.html")


def test_atomic_write_replaces_file(tmp_path):
    target = tmp_path / "out" / "plan.json"
    write_text_atomic(target, "{}")
    assert target.read_text() == "{}"
    assert [p.name for p in target.parent.iterdir()] == ["plan.json"]


def test_failed_write_leaves_nothing(tmp_path):
    target = tmp_path / "plan.json"
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_written_file_gets_umask_permissions(tmp_path):
    umask = os.umask(0o022)
    try:
        target = tmp_path / "replay.html"
        write_text_atomic(target, "<html></html>")
        with output_dir(tmp_path / "run", own=OWN, command="test") as tmp:
            (tmp / "plan.json").write_text("{}")
    finally:
        os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "run").stat().st_mode & 0o777 == 0o755


def write_run(directory, text):
    for name in OWN:
        (directory / name).write_text(text)


@pytest.mark.parametrize("exists", [False, True])
def test_outputs_land_together_and_replace_the_earlier_ones(tmp_path, exists):
    out = tmp_path / "out"
    if exists:
        out.mkdir()
        write_run(out, "old")
    with output_dir(out, own=OWN, command="test") as tmp:
        assert tmp.parent == tmp_path and tmp != out and list(tmp.iterdir()) == []
        (tmp / "plan.json").write_text("new")
        assert not (out / "plan.json").exists() or (out / "plan.json").read_text() == "old"  # not landed yet
    assert sorted(p.name for p in out.iterdir()) == ["plan.json"]  # the old set is gone as a whole
    assert (out / "plan.json").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no temporary directory, no lock file


def test_landing_without_an_atomic_exchange_gives_the_same_result(tmp_path, monkeypatch):
    monkeypatch.setattr(atomic, "_exchange", lambda a, b: False)
    out = tmp_path / "out"
    out.mkdir()
    write_run(out, "old")
    with output_dir(out, own=OWN, command="test") as tmp:
        (tmp / "trajectory.csv").write_text("new")
    assert [p.name for p in out.iterdir()] == ["trajectory.csv"] and (out / "trajectory.csv").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_failed_command_leaves_none_of_its_outputs(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    write_run(out, "old")
    with pytest.raises(ValueError, match="boom"):
        with output_dir(out, own=OWN, command="test") as tmp:
            (tmp / "plan.json").write_text("half")
            raise ValueError("boom")
    assert out.is_dir() and list(out.iterdir()) == []  # neither the new files nor the earlier run's
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_signal_whose_exception_was_swallowed_still_stops_the_landing(tmp_path, monkeypatch):
    monkeypatch.setattr(signals, "_received", [2])
    with pytest.raises(signals.Interrupted) as info:
        with output_dir(tmp_path / "out", own=OWN, command="test") as tmp:
            (tmp / "plan.json").write_text("complete, but the user asked to stop")
    assert info.value.exit_code == 130
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("make, expected", [
    (lambda d: "", "--out: expected a directory name, got ''"),
    (lambda d: (d / "f.txt").write_text("x") and d / "f.txt", "f.txt: --out: is a file; expected a directory"),
    (lambda d: (d / "f.txt").write_text("x") and d / "f.txt" / "sub", "f.txt is a file, not a directory"),
    (lambda d: d / ("n" * 300), "is 300 bytes, longer than the file system allows (255)"),
    (lambda d: "/proc/graspplan-out", "/proc/graspplan-out: --out: cannot write in /proc: "),
])
def test_unusable_output_paths_are_refused_before_any_work(tmp_path, make, expected):
    path = make(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    with pytest.raises(InputError, match=expected.replace("(", r"\(").replace(")", r"\)")):
        with output_dir(path, own=OWN, command="test"):
            raise AssertionError("the block must not run")
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_foreign_files_and_inputs_inside_the_output_are_refused(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "plan.json").write_text("an earlier plan")
    with pytest.raises(InputError, match=r"holds files graspplan run does not write \(notes.txt\)"):
        with output_dir(out, own=OWN, command="graspplan run"):
            pass
    (out / "notes.txt").unlink()
    config = out / "plan.json"  # an input that happens to have an output's name
    with pytest.raises(InputError, match="is inside the output"):
        with output_dir(out, own=OWN, command="graspplan run", inputs=[config]):
            pass
    assert config.read_text() == "an earlier plan"


def test_without_replace_a_non_empty_directory_is_refused(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.csv").write_text("earlier")
    with pytest.raises(InputError, match="holds the outputs of an earlier graspplan bench; --force replaces them"):
        with output_dir(out, own=("results.csv",), command="graspplan bench", replace=False):
            pass
    assert (out / "results.csv").read_text() == "earlier"
    with output_dir(out.parent / "empty", own=("results.csv",), command="graspplan bench", replace=False) as tmp:
        (tmp / "results.csv").write_text("new")
    assert (out.parent / "empty" / "results.csv").read_text() == "new"


def test_a_second_writer_to_the_same_output_is_refused(tmp_path):
    out = tmp_path / "out"
    with output_dir(out, own=OWN, command="test") as tmp:
        with pytest.raises(InputError, match=rf"another graspplan command \(pid {os.getpid()}\) is writing to it"):
            with output_dir(out, own=OWN, command="test"):
                pass
        (tmp / "plan.json").write_text("first")
    assert (out / "plan.json").read_text() == "first"
    with output_dir(out, own=OWN, command="test") as tmp:  # free again afterwards
        (tmp / "plan.json").write_text("second")
    assert (out / "plan.json").read_text() == "second"


def test_a_lock_left_by_a_killed_process_does_not_block(tmp_path):
    out = tmp_path / "out"
    code = textwrap.dedent(f"""
        import os
        from pathlib import Path
        from graspplan.atomic import output_lock
        with output_lock(Path({str(out)!r}), "--out"):
            os._exit(9)  # dies holding the lock: the file stays, the kernel frees the flock
    """)
    assert subprocess.run([sys.executable, "-c", code]).returncode == 9
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".graspplan-lock-")]
    with output_lock(out, "--out"):
        pass
    assert list(tmp_path.iterdir()) == []


def test_output_file_replaces_the_file_or_leaves_it(tmp_path):
    target = tmp_path / "replay.html"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with output_file(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("boom")
    assert target.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["replay.html"]
    with output_file(target) as tmp:
        tmp.write_text("new")
    assert target.read_text() == "new" and sorted(p.name for p in tmp_path.iterdir()) == ["replay.html"]


def test_output_file_refuses_a_directory_and_its_own_input(tmp_path):
    with pytest.raises(InputError, match="is a directory; expected a file"):
        with output_file(tmp_path):
            pass
    plan = tmp_path / "plan.json"
    plan.write_text("{}")
    with pytest.raises(InputError, match="the input file .*plan.json is the output"):
        with output_file(plan, inputs=[plan]):
            pass
    assert plan.read_text() == "{}"


def test_cache_dir_is_made_or_refused(tmp_path):
    assert check_cache_dir(tmp_path / "a" / "cache").is_dir()
    (tmp_path / "f.txt").write_text("x")
    with pytest.raises(InputError, match=r"f\.txt: --cache-dir: is a file; expected a directory"):
        check_cache_dir(tmp_path / "f.txt")
