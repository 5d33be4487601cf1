"""The one atomic write: whole files or none, nothing left behind, the usual permissions."""

import os

import pytest

from parkzero.atomic import atomic_write, atomic_write_text


def test_writes_the_whole_file_and_leaves_no_temporary(tmp_path):
    path = atomic_write_text(tmp_path / "sub" / "a.json", "{}\n")
    assert path.read_text() == "{}\n"
    assert os.listdir(path.parent) == ["a.json"]
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask


def test_a_failed_write_keeps_the_old_file_and_leaves_nothing(tmp_path):
    path = atomic_write_text(tmp_path / "a.txt", "old")

    def half(fh):
        fh.write(b"new, but")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        atomic_write(path, half)
    assert path.read_text() == "old"
    assert os.listdir(tmp_path) == ["a.txt"]


def test_the_temporary_name_is_hidden_while_writing(tmp_path):
    seen = []
    atomic_write(tmp_path / "shard.parquet", lambda fh: seen.append(os.listdir(tmp_path)))
    assert len(seen[0]) == 1 and seen[0][0].startswith(".tmp-shard-")
    assert seen[0][0].endswith(".parquet")
