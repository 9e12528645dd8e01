"""Temporary files and folders named after the process that owns them, so stale ones can be removed.

A process killed with SIGKILL cannot clean up. Every temporary the renderer makes (an
output being written, a SPIR-V compile folder) therefore carries
`renderer-<machine>-<pid>-` in its name; `sweep` removes those of this machine whose
pid no longer runs (another machine's, or another container's sharing the folder, are
left alone). Takes a folder (and the kind of temporary to look for); hands on nothing
but a cleaner folder. Each folder is swept at most once per process, so writing a 1,000-frame
sequence lists its folder once, not 1,000 times.
"""

from __future__ import annotations

import contextlib
import os
import platform
import re

TAG = "renderer"
# platform.node() rather than socket.gethostname() (the same name; platform is loaded anyway, by numpy and
# renderer/vulkan/context.py) and os.urandom rather than secrets: importing socket and secrets (hmac,
# random) cost every start ~5 ms.
HOST = re.sub(r"[^A-Za-z0-9]", "", platform.node())[:16] or "host"
# What each kind of temporary looks like; group 1 is the owner's machine, group 2 its pid.
OUTPUT_TEMP = re.compile(rf"^\..+\.{TAG}-([A-Za-z0-9]+)-(\d+)-[0-9a-f]{{8}}\.tmp(\.[^.]*)?$")  # atomic.py
COMPILE_DIR = re.compile(rf"^{TAG}-spv-([A-Za-z0-9]+)-(\d+)-")  # renderer/vulkan/spirv.py, in the temp folder
_swept: set[tuple[str, str]] = set()


def tag() -> str:
    """The owner part of a temporary's name: `renderer-<machine>-<pid>-<8 hex digits>`."""
    return f"{TAG}-{HOST}-{os.getpid()}-{os.urandom(4).hex()}"


def compile_prefix() -> str:
    """The prefix of a SPIR-V compile folder (tempfile adds the random part)."""
    return f"{TAG}-spv-{HOST}-{os.getpid()}-"


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        return True  # another user's process, or not ours to judge: leave its files alone
    return True


def stale_owner(name: str, pattern: re.Pattern) -> int | None:
    """The dead pid that owned the temporary `name` of the kind `pattern`, else None."""
    match = pattern.match(name)
    if match is None or match.group(1) != HOST:
        return None
    pid = int(match.group(2))
    return None if _alive(pid) else pid


def sweep(folder: str | os.PathLike[str], pattern: re.Pattern, force: bool = False) -> int:
    """Remove the temporaries of kind `pattern` in `folder` whose owner no longer runs.

    Returns how many were removed. Failures (a racing sweeper, permissions) are ignored: a
    leftover costs disk space, never correctness."""
    key = (os.path.abspath(folder), pattern.pattern)
    if key in _swept and not force:
        return 0
    _swept.add(key)
    removed = 0
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return 0
    for entry in entries:
        if stale_owner(entry.name, pattern) is None:
            continue
        with contextlib.suppress(OSError):
            if entry.is_dir(follow_symlinks=False):
                import shutil

                shutil.rmtree(entry.path)
            else:
                os.unlink(entry.path)
            removed += 1
    return removed
