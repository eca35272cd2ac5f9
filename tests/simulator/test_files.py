"""atomic_write: the final name holds either the old file or the whole new one."""

import pytest

from simulator.files import atomic_write


def test_writes_in_place_and_a_failure_leaves_the_old_file(tmp_path):
    path = tmp_path / "sub" / "f.bin"
    atomic_write(path, lambda f: f.write(b"first"))
    assert path.read_bytes() == b"first" and oct(path.stat().st_mode & 0o777) == "0o644"

    def broken(f):
        f.write(b"half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic_write(path, broken)
    assert path.read_bytes() == b"first"
    assert [p.name for p in path.parent.iterdir()] == ["f.bin"]  # no temporary left behind
