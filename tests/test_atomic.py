import pytest

from graspplan.atomic import atomic_path, write_text_atomic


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
    import os

    umask = os.umask(0o022)
    try:
        target = tmp_path / "replay.html"
        write_text_atomic(target, "<html></html>")
    finally:
        os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o644
