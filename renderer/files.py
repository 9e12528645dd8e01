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

from .errors import InputError, shown_path

# kind -> (environment variable, default bytes). A scene is text a person writes; meshes are big by nature.
LIMITS = {
    "scene": ("RENDERER_MAX_SCENE_BYTES", 64 << 20),
    "mesh": ("RENDERER_MAX_MESH_BYTES", 512 << 20),  # a 5-million-face OBJ is ~200 MiB; trimesh peaks ~2x
    "shader": ("RENDERER_MAX_SHADER_BYTES", 4 << 20),  # also a twin (.py) and every #included file
    "spec": ("RENDERER_MAX_SPEC_BYTES", 16 << 20),  # a batch SPEC
    "record": ("RENDERER_MAX_RECORD_BYTES", 256 << 20),  # a batch.json, a SPIR-V cache entry
    "texture": ("RENDERER_MAX_TEXTURE_BYTES", 256 << 20),  # a PNG; an 8192^2 RGBA8 image decodes to 256 MiB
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


def size_text(n: int) -> str:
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
        return (f"the file is {size_text(st.st_size)}, over the {kind} size limit of {size_text(cap)} "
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
    if "\0" in os.fspath(path):  # os.open's ValueError, worded here (Python's words vary by version)
        raise _Refused("the path holds a NUL byte")
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)  # a FIFO opens at once instead of waiting for a writer
    try:
        reason = _refusal_of(os.fstat(fd), kind)
        if reason is not None:
            raise _Refused(reason)
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(cap + 1)
        if len(data) > cap:  # grew while we read
            raise _Refused(f"the file grew beyond the {kind} size limit of {size_text(cap)} while being read")
        return data
    finally:
        os.close(fd)


def read_text(path: str | os.PathLike[str], kind: str, what: str) -> str:
    """The UTF-8 text of a regular file within the `kind` limit, or one InputError at `path`:
    'cannot read WHAT: REASON' (missing, a FIFO or device, too big, not UTF-8)."""
    shown = str(path)
    try:
        data = read_regular(path, kind)
    except FileNotFoundError:
        raise InputError(f"{what} not found", file=shown) from None
    except OSError as exc:
        raise InputError(f"cannot read {what}: {refusal(exc)}", file=shown) from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise InputError(f"cannot read {what}: not UTF-8 text ({exc.reason} at byte {exc.start})",
                         file=shown, line=line) from None


def regular_sha256(path: str | os.PathLike[str]) -> str | None:
    """SHA-256 of a regular file of any size, read in chunks; None for anything else (missing, a FIFO:
    opened without blocking and never read)."""
    import hashlib

    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except (OSError, ValueError):
        return None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return None
        digest = hashlib.sha256()
        with os.fdopen(fd, "rb", closefd=False) as fh:
            while chunk := fh.read(1 << 20):
                digest.update(chunk)
        return digest.hexdigest()
    except OSError:
        return None
    finally:
        os.close(fd)


def refusal(exc: OSError) -> str:
    """The user-facing reason for an OSError from read_regular."""
    if isinstance(exc, _Refused):
        return exc.reason
    if isinstance(exc, FileNotFoundError):
        return "file not found"
    return os_reason(exc)


_INCLUDE = re.compile(r'^[ \t]*#[ \t]*include[ \t]*[<"]([^>"\n]+)[>"]', re.MULTILINE)
_COMMENT = re.compile(r"//[^\n]*|/\*.*?(?:\*/|\Z)", re.DOTALL)
_GUARD = re.compile(r"\A\s*#[ \t]*ifndef[ \t]+(\w+)[ \t]*\n\s*#[ \t]*define[ \t]+\1\b")


def without_comments(text: str) -> str:
    """`text` with its comments blanked (their newlines kept, so line numbers still hold)."""
    return _COMMENT.sub(lambda m: "\n" * m.group(0).count("\n") or " ", text)


def _within(real: str, roots: list[str]) -> bool:
    return any(real == root or real.startswith(root.rstrip(os.sep) + os.sep) for root in roots)


def check_includes(source: Path, include_dirs: list[Path], seen: set | None = None,
                   roots: list[Path] | None = None):
    """Before glslang runs: `source` and every file it #includes (found as glslang finds it: beside the
    includer and each file that included it, innermost first, then the include folders), recursively, is
    a regular UTF-8 file within the shader limit, ASCII outside comments, inside one of `roots` (when
    given; a file outside is named, never read), and no include cycle lacks an include guard (glslang
    would expand it until the timeout; it has no `#pragma once`). glslang itself would block forever on
    a FIFO."""
    seen = set() if seen is None else seen
    real_roots = None if roots is None else [os.path.realpath(r) for r in roots]
    _check_shader(Path(source), [Path(d) for d in include_dirs], seen, real_roots, [])


def _check_shader(source: Path, include_dirs: list[Path], seen: set, roots, chain: list):
    real = os.path.realpath(source)
    if real in seen:
        return
    text = read_text(shown_path(source), "shader", "shader")
    code = without_comments(text)
    for number, line in enumerate(code.split("\n"), 1):  # not splitlines(): U+2028 is a character here
        if not line.isascii():
            ch = next(c for c in line if not c.isascii())
            raise InputError(f"a non-ASCII character '{ch}' (U+{ord(ch):04X}): GLSL source is ASCII outside "
                             "comments", file=shown_path(source), line=number)
    chain.append((real, source, bool(_GUARD.match(code))))
    for match in _INCLUDE.finditer(code):
        name = match.group(1)
        line = code.count("\n", 0, match.start()) + 1
        search = [Path(shown).parent for _, shown, _ in reversed(chain)] + include_dirs
        for folder in search:
            candidate = folder / name
            try:
                exists = os.path.lexists(candidate)
            except (OSError, ValueError):
                exists = False
            if not exists:
                continue
            target = os.path.realpath(candidate)
            if roots is not None and not _within(target, roots):
                raise InputError(f'#include "{name}": {shown_path(candidate)} is outside the folders shaders may '
                                 "include from (the scene's folder, the shaders' folders, [shaders] include, -I)",
                                 file=shown_path(source), line=line)
            reason = problem(candidate, "shader")
            if reason is not None:
                raise InputError(f'#include "{name}": {shown_path(candidate)}: {reason}', file=shown_path(source),
                                 line=line)
            cycle = [i for i, (r, _, _) in enumerate(chain) if r == target]
            if cycle:
                loop = chain[cycle[0]:]
                if not all(guarded for _, _, guarded in loop):
                    path = " -> ".join(os.path.basename(s) for _, s, _ in loop) + f" -> {Path(candidate).name}"
                    raise InputError(f'#include "{name}": an include cycle ({path}) with no include guard; '
                                     "glslang would expand it forever (guard the file: #ifndef NAME / "
                                     "#define NAME ... #endif)", file=shown_path(source), line=line)
                break
            _check_shader(candidate, include_dirs, seen, roots, chain)
            break
    chain.pop()
    seen.add(real)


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
