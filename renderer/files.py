"""Input and output files, checked before any work: regular files only, sizes within named limits.

Takes paths the user named (a scene, a mesh, a shader and what it #includes, an
output); hands on the bytes read, or the path approved for writing, or one
`InputError` that names the path and the limit hit. Opening is non-blocking and
the type is checked on the open descriptor, so a FIFO or a device (/dev/zero) is
refused at once instead of blocking forever or filling memory. Each limit can be
raised through its environment variable (see LIMITS).
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import stat
from pathlib import Path

from .errors import InputError

# kind -> (environment variable, default bytes). A scene is text a person writes; meshes are big by nature.
LIMITS = {
    "scene": ("RENDERER_MAX_SCENE_BYTES", 64 << 20),
    "mesh": ("RENDERER_MAX_MESH_BYTES", 512 << 20),  # a 5-million-face OBJ is ~200 MiB; trimesh peaks ~2x
    "shader": ("RENDERER_MAX_SHADER_BYTES", 4 << 20),
}


def limit(kind: str) -> int:
    name, default = LIMITS[kind]
    raw = os.environ.get(name, "")
    if not raw:
        return default
    try:
        value = int(raw)
    except ValueError:
        raise InputError(f"{name}: must be a number of bytes, got '{raw}'", file="environment") from None
    if value <= 0:
        raise InputError(f"{name}: must be a positive number of bytes, got {value}", file="environment")
    return value


def _size_text(n: int) -> str:
    for unit, scale in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{n} bytes"


def os_reason(exc: OSError) -> str:
    if exc.errno == errno.ENAMETOOLONG:
        return "the path is too long for the file system (a name over 255 bytes, or the whole path over 4,095)"
    return exc.strerror or str(exc)


def _type_name(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def problem(path: str | os.PathLike[str], kind: str) -> str | None:
    """Why `path` cannot be read as a `kind` file (missing, not regular, over the limit), else None."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return "file not found"
    except OSError as exc:
        return os_reason(exc)
    return _refusal_of(st, kind)


def _refusal_of(st: os.stat_result, kind: str) -> str | None:
    if not stat.S_ISREG(st.st_mode):
        return f"{_type_name(st.st_mode)}, not a regular file"
    cap = limit(kind)
    if st.st_size > cap:
        return (f"the file is {_size_text(st.st_size)}, over the {kind} size limit of {_size_text(cap)} "
                f"(raise it with {LIMITS[kind][0]})")
    return None


class _Refused(OSError):
    """A file that exists but must not be read; its text is the reason."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


def read_regular(path: str | os.PathLike[str], kind: str) -> bytes:
    """The bytes of a regular file no larger than the `kind` limit. Raises OSError: FileNotFoundError and the
    like from the system, or a refusal (not a regular file, too big); `refusal(exc)` words either for the user."""
    cap = limit(kind)
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)  # a FIFO opens at once instead of waiting for a writer
    try:
        reason = _refusal_of(os.fstat(fd), kind)
        if reason is not None:
            raise _Refused(reason)
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(cap + 1)
        if len(data) > cap:  # grew while we read
            raise _Refused(f"the file grew beyond the {kind} size limit of {_size_text(cap)} while being read")
        return data
    finally:
        os.close(fd)


def refusal(exc: OSError) -> str:
    """The user-facing reason for an OSError from read_regular."""
    if isinstance(exc, _Refused):
        return exc.reason
    if isinstance(exc, FileNotFoundError):
        return "file not found"
    return os_reason(exc)


_INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]', re.MULTILINE)


def check_includes(source: Path, include_dirs: list[Path], seen: set | None = None):
    """Every file `source` #includes (found as glslang finds it: beside the includer, then in the include
    folders), recursively, must be a regular file within the shader limit. glslang itself would block
    forever on a FIFO."""
    seen = set() if seen is None else seen
    if source in seen:
        return
    seen.add(source)
    try:
        text = read_regular(source, "shader").decode("utf-8", errors="replace")
    except OSError as exc:
        raise InputError(f"cannot read shader: {refusal(exc)}", file=str(source)) from None
    for match in _INCLUDE.finditer(text):
        name = match.group(1)
        line = text.count("\n", 0, match.start()) + 1
        for folder in [source.parent, *include_dirs]:
            candidate = folder / name
            try:
                exists = os.path.lexists(candidate)
            except (OSError, ValueError):
                exists = False
            if not exists:
                continue
            reason = problem(candidate, "shader")
            if reason is not None:
                raise InputError(f'#include "{name}": {candidate}: {reason}', file=str(source), line=line)
            check_includes(Path(os.path.realpath(candidate)), include_dirs, seen)
            break


def same_file(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> bool:
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        try:
            return os.path.realpath(a) == os.path.realpath(b)
        except (OSError, ValueError):
            return False


def check_writable(path: Path, option: str):
    """Before rendering: `path` is not a directory, and its folder takes a new file and has space left."""
    from . import tempfiles

    parent = path.parent if str(path.parent) else Path(".")
    try:
        if path.is_dir():
            raise InputError(f"{option} {path}: is a directory; name a file in it", file="command line")
        probe = parent / f".{path.name}.{tempfiles.tag()}.tmp"
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        os.close(fd)
        with contextlib.suppress(OSError):
            os.unlink(probe)
        fs = os.statvfs(parent)
    except InputError:
        raise
    except OSError as exc:
        if exc.errno == errno.ENAMETOOLONG:
            raise InputError(f"{option} {path}: {os_reason(exc)}", file="command line") from None
        if exc.errno == errno.ENOSPC:
            raise InputError(f"{option} {path}: the disk is full (no space left on device)",
                             file="command line") from None
        raise InputError(f"{option} {path}: cannot write in {parent}: {os_reason(exc)}",
                         file="command line") from None
    free = (fs.f_bfree if os.geteuid() == 0 else fs.f_bavail) * fs.f_frsize  # root may use reserved blocks
    if free < 4096:
        raise InputError(f"{option} {path}: the disk is full (no space left on device)", file="command line")


def write_failure(path, exc: OSError) -> InputError:
    """An OSError while writing an output, as the one line the user sees."""
    if exc.errno == errno.ENOSPC:
        return InputError(f"{path}: the disk is full (no space left on device); nothing was written")
    if exc.errno == errno.EDQUOT:
        return InputError(f"{path}: disk quota exceeded; nothing was written")
    return InputError(f"{path}: cannot write: {os_reason(exc)}; nothing was written")
