"""renderer/files.py: the size limits as docs/reliability.md lists them, each exactly at its limit and one byte
over, the refusals' words, the include walk before glslang, the output folder's checks (tier: unit)."""

from __future__ import annotations

import errno
import hashlib
import os
import re
import socket
import stat
from pathlib import Path

import pytest

from renderer import files
from renderer.errors import InputError

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
UNITS = {"KiB": 1 << 10, "MiB": 1 << 20, "GiB": 1 << 30}


def documented_limits() -> dict[str, int]:
    """environment variable -> default bytes, from docs/reliability.md's table."""
    rows = re.findall(r"^\| [^|]+ \| `(RENDERER_MAX_\w+)` \| (\d+) (KiB|MiB|GiB) \|$",
                      (ROOT / "docs" / "reliability.md").read_text(), re.MULTILINE)
    return {name: int(n) * UNITS[unit] for name, n, unit in rows}


@pytest.fixture(autouse=True)
def _no_limits_set(monkeypatch):
    for name, _ in files.LIMITS.values():
        monkeypatch.delenv(name, raising=False)


def test_the_limits_are_the_documented_ones():
    assert documented_limits() == dict(files.LIMITS.values())
    for kind, (name, default) in files.LIMITS.items():
        assert files.limit(kind) == default
        os.environ[name] = ""
        try:
            assert files.limit(kind) == default  # set but empty: the default
        finally:
            del os.environ[name]


@pytest.mark.parametrize("kind", sorted(files.LIMITS))
def test_a_file_exactly_at_its_limit_is_read_and_one_byte_more_is_refused(tmp_path, monkeypatch, kind):
    name = files.LIMITS[kind][0]
    monkeypatch.setenv(name, "100")
    assert files.limit(kind) == 100
    at, over = tmp_path / "at", tmp_path / "over"
    at.write_bytes(b"a" * 100)
    over.write_bytes(b"a" * 101)
    assert files.read_regular(at, kind) == b"a" * 100 and files.problem(at, kind) is None
    reason = f"the file is 101 bytes, over the {kind} size limit of 100 bytes (raise it with {name})"
    assert files.problem(over, kind) == reason
    with pytest.raises(OSError) as info:
        files.read_regular(over, kind)
    assert files.refusal(info.value) == reason


@pytest.mark.parametrize("raw, message", [
    ("lots", "must be a number of bytes, got 'lots'"),
    ("0", "must be a positive number of bytes, got 0"),
    ("-5", "must be a positive number of bytes, got -5"),
])
def test_a_limit_that_is_not_a_positive_number_is_refused(monkeypatch, raw, message):
    monkeypatch.setenv("RENDERER_MAX_SCENE_BYTES", raw)
    with pytest.raises(InputError) as info:
        files.limit("scene")
    assert str(info.value) == f"environment: RENDERER_MAX_SCENE_BYTES: {message}"
    monkeypatch.setenv("RENDERER_MAX_SCENE_BYTES", "1")
    assert files.limit("scene") == 1


@pytest.mark.parametrize("n, text", [(0, "0 bytes"), (1023, "1023 bytes"), (1024, "1.0 KiB"),
                                     ((1 << 20) - 1, "1024.0 KiB"), (1 << 20, "1.0 MiB"), (3 << 29, "1.5 GiB")])
def test_sizes_are_said_in_the_largest_unit_they_reach(n, text):
    assert files.size_text(n) == text


def test_what_is_not_a_regular_file_is_named(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    sock_path = tmp_path / "sock"
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(sock_path))
    try:
        assert files.problem(tmp_path, "scene") == "a directory, not a regular file"
        assert files.problem(fifo, "scene") == "a FIFO (named pipe), not a regular file"
        assert files.problem("/dev/null", "scene") == "a device, not a regular file"
        assert files.problem(sock_path, "scene") == "a socket, not a regular file"
        assert files.problem(tmp_path / "missing", "scene") == "file not found"
        assert files._type_name(stat.S_IFLNK) == "not a regular file"  # a kind stat never shows: the fallback
        with pytest.raises(InputError) as info:
            files.read_text(fifo, "shader", "shader")  # returns at once: opened without blocking
        assert str(info.value) == f"{fifo}: cannot read shader: a FIFO (named pipe), not a regular file"
        assert files.regular_sha256(fifo) is None and files.regular_sha256(tmp_path / "missing") is None
    finally:
        sock.close()


def test_read_text_words_each_failure_at_the_path(tmp_path):
    with pytest.raises(InputError) as info:
        files.read_text(tmp_path / "gone.toml", "scene", "scene")
    assert str(info.value) == f"{tmp_path / 'gone.toml'}: scene not found"
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"a = 1\nb = 2\nc = '\xff'\n")
    with pytest.raises(InputError) as info:
        files.read_text(bad, "scene", "scene")
    assert info.value.line == 3
    assert str(info.value) == f"{bad}:3: cannot read scene: not UTF-8 text (invalid start byte at byte 17)"
    with pytest.raises(InputError) as info:
        files.read_text(str(tmp_path / "nul\0.toml"), "scene", "scene")
    assert str(info.value).endswith(": cannot read scene: the path holds a NUL byte")
    (tmp_path / "ok.toml").write_text("é")
    assert files.read_text(tmp_path / "ok.toml", "scene", "scene") == "é"


def test_the_digest_of_a_file_larger_than_one_read(tmp_path):
    data = os.urandom((1 << 20) * 2 + 17)
    (tmp_path / "big").write_bytes(data)
    assert files.regular_sha256(tmp_path / "big") == hashlib.sha256(data).hexdigest()
    assert files.regular_sha256(tmp_path) is None


def test_os_reasons_and_write_failures_in_words():
    assert files.os_reason(OSError(errno.ENAMETOOLONG, "File name too long")).startswith(
        "the path is too long for the file system")
    assert files.os_reason(OSError(errno.EACCES, "Permission denied")) == "Permission denied"
    assert files.refusal(FileNotFoundError(errno.ENOENT, "x")) == "file not found"
    assert str(files.write_failure("o.png", OSError(errno.ENOSPC, "x"))) == \
        "o.png: the disk is full (no space left on device); nothing was written"
    assert str(files.write_failure("o.png", OSError(errno.EDQUOT, "x"))) == \
        "o.png: disk quota exceeded; nothing was written"
    assert str(files.write_failure("o.png", OSError(errno.EACCES, "Permission denied"))) == \
        "o.png: cannot write: Permission denied; nothing was written"


def test_comments_are_blanked_with_their_newlines_kept():
    text = "a // one\nb /* two\nthree */ c\n/* open"
    assert files.without_comments(text) == "a  \nb \n c\n "
    assert files.without_comments(text).count("\n") == text.count("\n")


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_includes_are_found_as_glslang_finds_them_and_checked(tmp_path):
    main = write(tmp_path / "s" / "main.frag", '#include "near.glsl"\n  # include <far.glsl>\n#include "absent"\n')
    write(tmp_path / "s" / "near.glsl", "// beside the includer\n")
    write(tmp_path / "inc" / "far.glsl", '#include "deeper.glsl"\n')
    write(tmp_path / "inc" / "deeper.glsl", "float x;\n")
    seen: set = set()
    files.check_includes(main, [tmp_path / "inc"], seen)
    assert seen == {os.path.realpath(p) for p in (main, tmp_path / "s" / "near.glsl", tmp_path / "inc" / "far.glsl",
                                                  tmp_path / "inc" / "deeper.glsl")}
    files.check_includes(main, [tmp_path / "inc"], roots=[tmp_path])
    with pytest.raises(InputError) as info:
        files.check_includes(main, [tmp_path / "inc"], roots=[tmp_path / "s"])
    assert info.value.line == 2 and "is outside the folders shaders may include from" in str(info.value)


def test_an_include_that_is_not_a_regular_file_is_named_at_its_line(tmp_path):
    main = write(tmp_path / "main.frag", "\n\n#include \"pipe.glsl\"\n")
    os.mkfifo(tmp_path / "pipe.glsl")
    with pytest.raises(InputError) as info:
        files.check_includes(main, [])
    assert (info.value.line, info.value.message) == (
        3, f'#include "pipe.glsl": {tmp_path / "pipe.glsl"}: a FIFO (named pipe), not a regular file')


def test_a_non_ascii_character_outside_comments_is_refused_at_its_line(tmp_path):
    main = write(tmp_path / "main.frag", "// é in a comment is fine\nfloat a;\nfloat b = 1.0; \u00b5\n")
    with pytest.raises(InputError) as info:
        files.check_includes(main, [])
    assert info.value.line == 3 and "a non-ASCII character 'µ' (U+00B5)" in info.value.message


def test_an_include_cycle_needs_its_guards(tmp_path):
    write(tmp_path / "a.glsl", '#include "b.glsl"\n')
    write(tmp_path / "b.glsl", '\n#include "a.glsl"\n')
    with pytest.raises(InputError) as info:
        files.check_includes(tmp_path / "a.glsl", [])
    assert info.value.line == 2 and info.value.message == (
        '#include "a.glsl": an include cycle (a.glsl -> b.glsl -> a.glsl) with no include guard; glslang would '
        "expand it forever (guard the file: #ifndef NAME / #define NAME ... #endif)")
    write(tmp_path / "a.glsl", '#ifndef A\n#define A\n#include "b.glsl"\n#endif\n')
    write(tmp_path / "b.glsl", '#ifndef B\n#define B\n#include "a.glsl"\n#endif\n')
    files.check_includes(tmp_path / "a.glsl", [])  # guarded both ways: glslang stops the loop itself
    write(tmp_path / "b.glsl", '#include "a.glsl"\n')  # one file of the loop unguarded
    with pytest.raises(InputError):
        files.check_includes(tmp_path / "a.glsl", [])


def test_same_file_by_inode_or_by_path(tmp_path):
    a = write(tmp_path / "a", "x")
    (tmp_path / "link").symlink_to(a)
    assert files.same_file(a, tmp_path / "link") and not files.same_file(a, write(tmp_path / "b", "x"))
    assert files.same_file(tmp_path / "missing", tmp_path / "." / "missing")  # neither exists: the paths agree
    assert not files.same_file(tmp_path / "missing", tmp_path / "other")
    assert not files.same_file("nul\0", "nul\0x")


def test_an_output_is_checked_before_any_work(tmp_path, monkeypatch):
    files.check_writable(tmp_path / "o.png", "-o")
    assert list(tmp_path.iterdir()) == []  # the probe is gone
    monkeypatch.chdir(tmp_path)
    files.check_writable(Path("o.png"), "-o")
    with pytest.raises(InputError) as info:
        files.check_writable(tmp_path, "-o")
    assert str(info.value) == f"command line: -o {tmp_path}: is a directory; name a file in it"
    with pytest.raises(InputError) as info:
        files.check_writable(tmp_path / "no" / "o.png", "--npy")
    assert str(info.value).startswith(f"command line: --npy {tmp_path / 'no' / 'o.png'}: cannot write in "
                                      f"{tmp_path / 'no'}: ")
    with pytest.raises(InputError) as info:
        files.check_writable(tmp_path / ("x" * 300 + ".png"), "-o")
    assert "the path is too long for the file system" in str(info.value)


def test_an_output_folder_without_space_is_refused(tmp_path, monkeypatch):
    full = os.statvfs_result((4096, 4096, 100, 0, 0, 100, 0, 0, 0, 255))
    monkeypatch.setattr(os, "statvfs", lambda path: full)
    with pytest.raises(InputError) as info:
        files.check_writable(tmp_path / "o.png", "-o")
    assert str(info.value) == f"command line: -o {tmp_path / 'o.png'}: the disk is full (no space left on device)"
    room = os.statvfs_result((4096, 4096, 100, 1, 1, 100, 0, 0, 0, 255))  # one block: exactly 4096 bytes
    monkeypatch.setattr(os, "statvfs", lambda path: room)
    files.check_writable(tmp_path / "o.png", "-o")


def test_a_file_that_grows_while_it_is_read_is_refused(tmp_path, monkeypatch):
    monkeypatch.setenv("RENDERER_MAX_SCENE_BYTES", "100")
    path = tmp_path / "s.toml"
    path.write_bytes(b"x" * 150)
    real_fstat = os.fstat

    def small_at_first(fd):  # the size when it was opened: within the limit
        st = real_fstat(fd)
        return os.stat_result((st.st_mode, st.st_ino, st.st_dev, st.st_nlink, st.st_uid, st.st_gid, 50,
                               st.st_atime, st.st_mtime, st.st_ctime))

    monkeypatch.setattr(os, "fstat", small_at_first)
    with pytest.raises(OSError) as info:
        files.read_regular(path, "scene")
    assert files.refusal(info.value) == "the file grew beyond the scene size limit of 100 bytes while being read"


def test_an_include_beside_the_includer_wins_and_a_folder_sharing_a_prefix_is_outside(tmp_path):
    main = write(tmp_path / "s" / "main.frag", '#include "common.glsl"\n')
    beside = write(tmp_path / "s" / "common.glsl", "// beside\n")
    write(tmp_path / "inc" / "common.glsl", "// in the include folder\n")
    seen: set = set()
    files.check_includes(main, [tmp_path / "inc"], seen)
    assert os.path.realpath(beside) in seen and os.path.realpath(tmp_path / "inc" / "common.glsl") not in seen
    # Nested: a file included from a sub-folder finds its own neighbour before the main file's.
    write(tmp_path / "s" / "main.frag", '#include "sub/a.glsl"\n')
    write(tmp_path / "s" / "sub" / "a.glsl", '#include "common.glsl"\n')
    inner = write(tmp_path / "s" / "sub" / "common.glsl", "// the innermost\n")
    seen = set()
    files.check_includes(main, [tmp_path / "inc"], seen)
    assert os.path.realpath(inner) in seen and os.path.realpath(beside) not in seen
    # "/x/s" is not inside "/x/s2" nor "/x/s2" inside "/x/s": a root is a folder, not a prefix of a name.
    write(tmp_path / "s2" / "main.frag", '#include "../s/common.glsl"\n')
    with pytest.raises(InputError, match="is outside the folders shaders may include from"):
        files.check_includes(tmp_path / "s2" / "main.frag", [], roots=[tmp_path / "s2"])
    files.check_includes(tmp_path / "s2" / "main.frag", [], roots=[tmp_path / "s2", tmp_path / "s"])
    with pytest.raises(InputError, match="is outside"):
        files.check_includes(tmp_path / "s2" / "main.frag", [], roots=[tmp_path / "s2", tmp_path / "s" / "common"])


@pytest.mark.parametrize("kind, read", [
    ("scene", lambda path: __import__("renderer.scene", fromlist=["load_scene"]).load_scene(path)),
    ("spec", lambda path: __import__("renderer.batching.spec", fromlist=["load_spec"]).load_spec(path)),
])
def test_scenes_and_batch_specs_are_read_under_their_own_limits(tmp_path, monkeypatch, kind, read):
    name = files.LIMITS[kind][0]
    monkeypatch.setenv(name, "10")
    path = tmp_path / "input.toml"
    path.write_text("# eleven b\n")
    with pytest.raises(InputError) as info:
        read(path)
    assert str(info.value).endswith(f"the file is 11 bytes, over the {kind} size limit of 10 bytes (raise it with "
                                    f"{name})")


@pytest.mark.parametrize("euid, free_blocks, writable", [(0, 1, True), (1000, 1, False), (1000, 2, True)])
def test_root_may_fill_the_blocks_reserved_for_it_and_no_one_else(tmp_path, monkeypatch, euid, free_blocks,
                                                                   writable):
    # statvfs: 4096-byte blocks, f_bfree 2 (root's, the reserved ones too), f_bavail what others may use.
    fs = os.statvfs_result((4096, 4096, 100, 2, free_blocks - 1, 100, 0, 0, 0, 255))
    monkeypatch.setattr(os, "statvfs", lambda path: fs)
    monkeypatch.setattr(os, "geteuid", lambda: euid)
    if writable:
        files.check_writable(tmp_path / "o.png", "-o")
    else:
        with pytest.raises(InputError, match="the disk is full"):
            files.check_writable(tmp_path / "o.png", "-o")


def test_a_folder_with_no_room_for_the_probe_is_refused_at_the_command_line(tmp_path, monkeypatch):
    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "open", full)
    with pytest.raises(InputError) as info:
        files.check_writable(tmp_path / "o.png", "-o")
    assert info.value.file == "command line"
    assert str(info.value) == f"command line: -o {tmp_path / 'o.png'}: the disk is full (no space left on device)"
