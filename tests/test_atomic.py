"""renderer/atomic.py: what a reader of the destination can see, with spies on the write's flush, fsync and
rename, and crashes simulated between the write and the rename (tier: unit)."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from renderer import atomic, tempfiles
from renderer.atomic import atomic_path, write_bytes_atomic, write_text_atomic

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)


class SpyFile:
    """A real file whose write and flush are recorded in `events` (the order the durability needs)."""

    def __init__(self, fh, events):
        self._fh, self._events = fh, events

    def write(self, data):
        self._events.append(("write", len(data)))
        return self._fh.write(data)

    def flush(self):
        self._events.append(("flush",))
        return self._fh.flush()

    def fileno(self):
        return self._fh.fileno()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._events.append(("close",))
        return self._fh.__exit__(*exc)


@pytest.fixture
def spied(monkeypatch):
    """Every open, flush, fsync and replace write_bytes_atomic does, in order, with what the disk holds at the
    fsync (the bytes must have left Python's buffer by then) and at the rename."""
    events = []
    real_open, real_fsync, real_replace = open, os.fsync, os.replace

    def spy_open(path, mode="r", *args, **kwargs):
        events.append(("open", os.path.basename(path), mode))
        return SpyFile(real_open(path, mode, *args, **kwargs), events)

    def spy_fsync(fd):
        events.append(("fsync", os.fstat(fd).st_size, os.fstat(fd).st_ino))
        return real_fsync(fd)

    def spy_replace(src, dst):
        events.append(("replace", os.path.basename(src), os.path.basename(dst), os.stat(src).st_ino))
        return real_replace(src, dst)

    monkeypatch.setattr(atomic, "open", spy_open, raising=False)
    monkeypatch.setattr(os, "fsync", spy_fsync)
    monkeypatch.setattr(os, "replace", spy_replace)
    return events


def test_the_bytes_are_flushed_and_fsynced_in_the_temporary_before_the_rename(tmp_path, spied):
    data = b"\x89PNG" + bytes(range(256)) * 40  # beyond one small buffer, so a missing flush shows
    write_bytes_atomic(tmp_path / "out.png", data)
    names = [e[0] for e in spied]
    assert names == ["open", "write", "flush", "fsync", "close", "replace"]
    opened, fsync, replace = spied[0], spied[3], spied[5]
    assert opened[1].startswith(".out.png.renderer-") and opened[1].endswith(".tmp.png") and opened[2] == "wb"
    assert fsync[1] == len(data)  # the disk had every byte when fsync ran: flushed first
    assert fsync[2] == replace[3]  # the file synced is the file renamed into place
    assert replace[1] == opened[1] and replace[2] == "out.png"
    assert (tmp_path / "out.png").read_bytes() == data
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png"]


def test_text_is_written_as_utf8(tmp_path):
    write_text_atomic(tmp_path / "t.md", "été ✓\n")
    assert (tmp_path / "t.md").read_bytes() == "été ✓\n".encode()


@pytest.mark.parametrize("crash", [OSError(28, "No space left on device"), KeyboardInterrupt()])
def test_a_crash_between_the_write_and_the_rename_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch,
                                                                                          crash):
    target = tmp_path / "out.png"
    target.write_bytes(b"old")

    def crashing_replace(src, dst):
        assert Path(src).read_bytes() == b"new bytes"  # written and closed: the crash is right before the rename
        raise crash

    monkeypatch.setattr(os, "replace", crashing_replace)
    with pytest.raises(type(crash)):
        write_bytes_atomic(target, b"new bytes")
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png"]


def test_a_process_killed_between_the_write_and_the_rename_leaves_the_old_file_and_the_next_write_sweeps(tmp_path):
    target = tmp_path / "out.png"
    target.write_bytes(b"old")
    killed = subprocess.run([sys.executable, "-c", f"""
import os, signal
from renderer.atomic import write_bytes_atomic
os.replace = lambda src, dst: os.kill(os.getpid(), signal.SIGKILL)
write_bytes_atomic({str(target)!r}, b"new bytes")
"""], capture_output=True)
    assert killed.returncode == -signal.SIGKILL
    left = sorted(p.name for p in tmp_path.iterdir() if p.name != "out.png")
    assert len(left) == 1 and tempfiles.OUTPUT_TEMP.match(left[0])
    assert (tmp_path / left[0]).read_bytes() == b"new bytes" and target.read_bytes() == b"old"
    tempfiles._swept.clear()
    write_bytes_atomic(tmp_path / "other.png", b"x")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.png", "out.png"]


def test_the_temporary_sits_beside_the_destination_hidden_with_its_suffix_and_plain_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        with atomic_path(tmp_path / "img.tiff") as tmp:
            assert tmp.parent == tmp_path and tmp.suffix == ".tiff" and tmp.name.startswith(".img.tiff.")
            assert tempfiles.OUTPUT_TEMP.match(tmp.name)
            assert tmp.exists() and tmp.stat().st_size == 0  # made empty before the block runs
            tmp.write_bytes(b"t")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "img.tiff").stat().st_mode) == 0o644  # 0666 less the umask, as open() does


def test_a_relative_destination_is_written_in_the_current_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write_bytes_atomic("here.bin", b"1")
    assert (tmp_path / "here.bin").read_bytes() == b"1"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["here.bin"]


def test_a_taken_temporary_name_is_skipped_not_overwritten(tmp_path, monkeypatch):
    tags = iter(["renderer-h-1-00000000", "renderer-h-1-00000000", "renderer-h-1-11111111"])
    monkeypatch.setattr(tempfiles, "tag", lambda: next(tags))
    with atomic_path(tmp_path / "a.png") as first:
        taken = first
        with atomic_path(tmp_path / "a.png") as second:
            assert second != first and second.name == ".a.png.renderer-h-1-11111111.tmp.png"
            second.write_bytes(b"second")
        first.write_bytes(b"first")
    assert taken.name == ".a.png.renderer-h-1-00000000.tmp.png"
    assert (tmp_path / "a.png").read_bytes() == b"first"


def test_a_block_that_removes_its_temporary_is_an_error_and_leaves_the_destination(tmp_path):
    target = tmp_path / "out.png"
    target.write_bytes(b"old")
    with pytest.raises(FileNotFoundError) as raised:
        with atomic_path(target) as tmp:
            tmp.unlink()
    assert str(raised.value) == f"{tmp}: nothing was written to the temporary file"
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png"]


def test_an_interrupt_inside_the_block_removes_the_temporary(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(tmp_path / "out.png") as tmp:
            tmp.write_bytes(b"half")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []
