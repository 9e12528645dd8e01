"""The on-disk SPIR-V cache: entries checksummed on read and capped in total size.

Takes a cache key, the SPIR-V bytes and the compile's dependency list (from
renderer/vulkan/spirv.py); hands them back on a later run. Each entry is two files,
`KEY.spv` and `KEY.json` ({"sha256", "size", "deps"}); the SPIR-V is checked
against its checksum on every read, so a truncated or overwritten file is never
handed to the driver (a truncated module crashed lavapipe, random bytes gave
VkErrorUnknown on every run): such an entry is removed and recompiled, and the
first one of a process is reported on stderr. Reads touch the entry, and a write
that takes the folder over its cap (RENDERER_CACHE_MAX_BYTES, default 32 MiB)
removes the least recently used entries until it is under 3/4 of the cap.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import sys
from pathlib import Path

from ..atomic import write_bytes_atomic

DEFAULT_MAX_BYTES = 32 << 20  # ~1,500 variants of the built-in shaders at ~20 KiB each
_warned = False


def max_bytes() -> int:
    raw = os.environ.get("RENDERER_CACHE_MAX_BYTES", "")
    try:
        return max(int(raw), 0) if raw else DEFAULT_MAX_BYTES
    except ValueError:
        return DEFAULT_MAX_BYTES


def _say_once(message: str):
    global _warned
    if not _warned:
        _warned = True
        print(f"warning: {message}", file=sys.stderr, flush=True)


def read(directory: Path, key: str) -> tuple[bytes, list] | None:
    """(spv, deps) of a sound entry, else None (missing, unreadable or corrupted: recompile)."""
    spv_path, meta_path = directory / f"{key}.spv", directory / f"{key}.json"
    try:
        meta = json.loads(meta_path.read_bytes())
        spv = spv_path.read_bytes()
    except FileNotFoundError:
        return None
    except (OSError, ValueError):
        meta, spv = None, b""
    sound = (isinstance(meta, dict) and isinstance(meta.get("deps"), list) and meta.get("size") == len(spv)
             and meta.get("sha256") == hashlib.sha256(spv).hexdigest())
    if not sound:
        _say_once(f"the SPIR-V cache entry {spv_path} is corrupted (checksum mismatch); recompiling it")
        remove(directory, key)
        return None
    with contextlib.suppress(OSError):
        os.utime(meta_path)  # recency, for eviction
    return spv, [tuple(d) for d in meta["deps"]]


def write(directory: Path, key: str, spv: bytes, deps: list):
    """Store an entry (SPIR-V first, then the record that vouches for it), then keep under the cap."""
    meta = {"sha256": hashlib.sha256(spv).hexdigest(), "size": len(spv), "deps": [list(d) for d in deps]}
    try:
        directory.mkdir(parents=True, exist_ok=True)
        write_bytes_atomic(directory / f"{key}.spv", spv)
        write_bytes_atomic(directory / f"{key}.json", json.dumps(meta).encode())
    except OSError:
        return  # an unwritable cache costs speed, never correctness
    evict(directory, max_bytes())


def remove(directory: Path, key: str):
    for suffix in (".spv", ".json"):
        with contextlib.suppress(OSError):
            (directory / f"{key}{suffix}").unlink()


def evict(directory: Path, cap: int) -> int:
    """Remove least recently used entries while the folder holds more than `cap` bytes; returns how many."""
    entries: dict[str, list] = {}  # key -> [bytes, last use, paths]
    total = 0
    try:
        listing = list(os.scandir(directory))
    except OSError:
        return 0
    for entry in listing:
        if entry.name.startswith("."):
            continue  # another writer's temporary (renderer/atomic.py)
        try:
            st = entry.stat(follow_symlinks=False)
        except OSError:
            continue
        record = entries.setdefault(entry.name.partition(".")[0], [0, 0.0, []])
        record[0] += st.st_size
        record[1] = max(record[1], st.st_mtime)
        record[2].append(entry.path)
        total += st.st_size
    if total <= cap:
        return 0
    removed = 0
    for size, _, paths in sorted(entries.values(), key=lambda record: record[1]):
        if total <= cap * 3 // 4:
            break
        for path in paths:
            with contextlib.suppress(OSError):
                os.unlink(path)
        total -= size
        removed += 1
    return removed
