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
