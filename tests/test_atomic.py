"""atomic_open / write_atomic: a reader sees the old file or the new one, never half of one."""

import pytest

from sb3_ar4e.atomic import atomic_open, write_atomic


def test_write_replaces_the_whole_file_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "sub" / "file.txt"
    write_atomic(path, "old")
    write_atomic(path, "new content")
    assert path.read_text() == "new content"
    write_atomic(path, b"\x00bytes")
    assert path.read_bytes() == b"\x00bytes"
    assert [p.name for p in path.parent.iterdir()] == ["file.txt"]


def test_an_error_while_writing_keeps_the_old_file(tmp_path):
    path = tmp_path / "file.txt"
    write_atomic(path, "old")
    with pytest.raises(RuntimeError, match="disk on fire"), atomic_open(path) as file:
        file.write("half of the new")
        raise RuntimeError("disk on fire")
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["file.txt"]
    with pytest.raises(ValueError, match="mode"), atomic_open(path, "a"):
        pass
