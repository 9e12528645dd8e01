"""The on-disk SPIR-V cache: entries checksummed on read and capped in total size.

Takes a cache key, the SPIR-V bytes and the compile's dependency list (from
renderer/vulkan/spirv.py); hands them back on a later run. Each entry is two files,
`KEY.spv` and `KEY.json` ({"key", "sha256", "size", "deps"}); the record is
parsed against a schema (deps: [path, sha256 or null] pairs) and names its own
key, and the SPIR-V is checked against its checksum on every read, so a truncated,
overwritten or swapped file is never handed to the driver (a truncated module
crashed lavapipe, random bytes gave VkErrorUnknown on every run, two swapped
entries drew the wrong shader): such an entry is removed and recompiled, and the
first one of a process is reported on stderr. Both files are opened non-blocking
and must be regular (a FIFO in their place is refused at once). A cache folder
that cannot be used (a file, /dev/null, read-only) is one warning per process and
compiling goes on without it. Reads touch the entry, and a write
that takes the folder over its cap (RENDERER_CACHE_MAX_BYTES, default 32 MiB)
removes the least recently used entries until it is under 3/4 of the cap.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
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


_SHA256 = re.compile(r"[0-9a-f]{64}")
_unusable: dict[str, str | None] = {}  # directory -> why it cannot be used (None: usable), once per process


def usable(directory: Path) -> bool:
    """Whether the cache folder can hold entries (made if missing); the first refusal is one warning."""
    name = str(directory)
    if name not in _unusable:
        reason = None
        try:
            directory.mkdir(parents=True, exist_ok=True)
            if not directory.is_dir():
                reason = "not a directory"
            elif not os.access(directory, os.W_OK | os.X_OK):
                reason = "not writable"
        except OSError as exc:
            reason = exc.strerror or str(exc)
        _unusable[name] = reason
        if reason is not None:
            print(f"warning: the SPIR-V cache folder {directory} cannot be used ({reason}; set RENDERER_CACHE_DIR); "
                  "shaders are compiled without it", file=sys.stderr, flush=True)
    return _unusable[name] is None


def _record(meta, key: str) -> list[tuple[str, str | None]] | None:
    """The deps of a record that has the schema and names `key`, else None."""
    if not (isinstance(meta, dict) and meta.get("key") == key and isinstance(meta.get("size"), int)
            and isinstance(meta.get("sha256"), str) and isinstance(meta.get("deps"), list)):
        return None
    deps = []
    for dep in meta["deps"]:
        if not (isinstance(dep, list) and len(dep) == 2 and isinstance(dep[0], str) and dep[0]
                and (dep[1] is None or (isinstance(dep[1], str) and _SHA256.fullmatch(dep[1])))):
            return None
        deps.append((dep[0], dep[1]))
    return deps


def read(directory: Path, key: str) -> tuple[bytes, list] | None:
    """(spv, deps) of a sound entry, else None (missing, unreadable or corrupted: recompile)."""
    from .. import files

    if not usable(directory):
        return None
    spv_path, meta_path = directory / f"{key}.spv", directory / f"{key}.json"
    try:
        meta = json.loads(files.read_regular(meta_path, "record"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError, RecursionError):
        meta = None
    try:
        spv = files.read_regular(spv_path, "record")
    except FileNotFoundError:
        return None
    except OSError as exc:
        spv = None
        why = f"the SPIR-V file: {files.refusal(exc)}"
    if isinstance(meta, dict) and "key" not in meta and "sha256" in meta:
        remove(directory, key)  # written before records named their key: stale, not corrupted
        return None
    deps = _record(meta, key)
    if deps is None:
        why = "a record of another entry" if isinstance(meta, dict) and meta.get("key") not in (None, key) \
            else "a malformed record"
    elif spv is None:
        pass
    elif meta["size"] != len(spv) or meta["sha256"] != hashlib.sha256(spv).hexdigest():
        why = "checksum mismatch"
    else:
        why = None
    if why is not None:
        _say_once(f"the SPIR-V cache entry {spv_path} is corrupted ({why}); recompiling it")
        remove(directory, key)
        return None
    with contextlib.suppress(OSError):
        os.utime(meta_path)  # recency, for eviction
    return spv, deps


def write(directory: Path, key: str, spv: bytes, deps: list):
    """Store an entry (SPIR-V first, then the record that vouches for it), then keep under the cap."""
    if not usable(directory):
        return
    meta = {"key": key, "sha256": hashlib.sha256(spv).hexdigest(), "size": len(spv),
            "deps": [list(d) for d in deps]}
    try:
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
