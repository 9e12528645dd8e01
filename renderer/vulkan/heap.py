"""Host heap policy for resubmitted frames: freed memory stays mapped, so the next frame does not fault it in.

Takes nothing; `keep_freed_memory()` is called once when a VulkanContext opens and hands on a dict of what it
set (the context's `heap` attribute, shown by `renderer info`).

Why: lavapipe executes a command buffer on its own queue thread, so its per-draw work buffers (the draw module's
vertex buffers: ~23 MB in five blocks for the 100k-triangle sphere) come from that thread's malloc arena. glibc
trims a thread arena's free top with madvise(MADV_DONTNEED) as soon as it exceeds the trim threshold, and
whether those blocks come from the arena or from mmap depends on glibc's sliding mmap threshold, i.e. on what
the process freed before. Measured on the 100k frame at 1024x1024 (Mesa 22.3.6): in some processes every
resubmission took ~6,000 page faults (the memory freed by the previous frame, zeroed and mapped again by the
kernel), about 15% of the frame's CPU time, in others none. With both thresholds fixed, blocks under 32 MiB
(glibc's largest mmap threshold) come from the arenas and an arena keeps up to 128 MiB of free top: a whole 100k
draw then faulted 0-520 pages per frame in fresh processes, and a whole 40k draw 0 or ~830 in pytest's process
(from lavapipe's queue thread; not traced further), against ~5,700 and ~2,250. The cost is that a process keeps
up to that much freed heap mapped instead of returning it; blocks of 32 MiB and more (4096x4096 images, big
meshes) are mapped and unmapped as before. RENDERER_MALLOPT=0 leaves glibc's defaults alone (the policy is
process-wide: an application that embeds the renderer may want its own).
"""

from __future__ import annotations

import os

# glibc's mallopt parameter numbers (malloc.h).
M_TRIM_THRESHOLD = -1
M_MMAP_THRESHOLD = -3

MMAP_THRESHOLD = 32 * 1024 * 1024  # glibc's DEFAULT_MMAP_THRESHOLD_MAX on 64-bit: where its sliding one stops
TRIM_THRESHOLD = 128 * 1024 * 1024  # above a thread heap's 64 MiB: thread arenas are never trimmed

_applied: dict | None = None


def keep_freed_memory() -> dict:
    """Fix glibc's mmap and trim thresholds once per process (see the module docstring); returns what was set,
    or why nothing was: {"policy": "kept"|"default", "reason": ...}."""
    global _applied
    if _applied is not None:
        return _applied
    if os.environ.get("RENDERER_MALLOPT", "1").strip() == "0":
        _applied = {"policy": "default", "reason": "RENDERER_MALLOPT=0"}
        return _applied
    import ctypes

    try:
        libc = os.confstr("CS_GNU_LIBC_VERSION") or ""
    except (ValueError, OSError):
        libc = ""
    if not libc.startswith("glibc"):
        _applied = {"policy": "default", "reason": "not glibc"}
        return _applied
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        _applied = {"policy": "default", "reason": "no mallopt"}
        return _applied
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    # mallopt returns 1 on success, 0 when glibc refuses the value.
    if mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD) != 1 or mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD) != 1:
        _applied = {"policy": "default", "reason": "mallopt refused"}
        return _applied
    _applied = {"policy": "kept", "mmap_threshold": MMAP_THRESHOLD, "trim_threshold": TRIM_THRESHOLD}
    return _applied
