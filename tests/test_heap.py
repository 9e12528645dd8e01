"""Unit and behavior tests of renderer/vulkan/heap.py: freed memory stays mapped across resubmitted frames."""

import subprocess
import sys
import textwrap

import pytest

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

# A thread that does what lavapipe's queue thread does per frame (five ~4.6 MB work blocks, written, freed),
# four times; prints the page faults of its last round.
_THREAD_ROUNDS = textwrap.dedent("""
    import ctypes, os, resource, sys, threading
    from renderer.vulkan.heap import keep_freed_memory
    print(keep_freed_memory()["policy"])
    libc = ctypes.CDLL(None)
    libc.malloc.restype, libc.malloc.argtypes = ctypes.c_void_p, (ctypes.c_size_t,)
    libc.free.argtypes = (ctypes.c_void_p,)
    SIZE = 4_653_056
    faults = []
    def rounds():
        for _ in range(4):
            before = resource.getrusage(resource.RUSAGE_THREAD).ru_minflt
            blocks = [libc.malloc(SIZE) for _ in range(5)]
            for b in blocks:
                ctypes.memset(b, 1, SIZE)
            for b in blocks:
                libc.free(b)
            faults.append(resource.getrusage(resource.RUSAGE_THREAD).ru_minflt - before)
    t = threading.Thread(target=rounds)
    t.start(); t.join()
    print(faults[-1])
""")


def _last_round_faults(env_policy: str) -> tuple[str, int]:
    import os

    env = dict(os.environ, RENDERER_MALLOPT=env_policy)
    for name in ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_", "MALLOC_TOP_PAD_", "GLIBC_TUNABLES"):
        env.pop(name, None)
    out = subprocess.run([sys.executable, "-c", _THREAD_ROUNDS], env=env, capture_output=True, text=True,
                         timeout=60, check=True).stdout.split()
    return out[0], int(out[1])


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's allocator")
def test_kept_policy_stops_the_per_frame_refaults_that_glibc_defaults_cause():
    policy, faults = _last_round_faults("1")
    assert policy == "kept"
    assert faults < 200, faults  # 23 MB written again: no fresh pages
    # The same rounds under glibc's defaults: the thread arena is trimmed each round and faulted in again
    # (5 x 4.6 MB = 5,680 pages); this is what makes the test able to fail.
    policy, faults = _last_round_faults("0")
    assert policy == "default"
    assert faults > 4000, faults


def test_policy_is_applied_once_and_reported(monkeypatch):
    from renderer.vulkan import heap

    monkeypatch.setattr(heap, "_applied", None)
    monkeypatch.setenv("RENDERER_MALLOPT", "0")
    assert heap.keep_freed_memory() == {"policy": "default", "reason": "RENDERER_MALLOPT=0"}
    monkeypatch.setenv("RENDERER_MALLOPT", "1")
    assert heap.keep_freed_memory()["policy"] == "default"  # decided once per process


# What glibc does with each threshold, read back from its own accounting (mallinfo2, glibc 2.33+): a block
# just under the mmap threshold comes from an arena and one just over it is mapped (hblkhd); freed arena top
# up to the trim threshold is kept (keepcost) and more is returned. Prints policy, then the four figures.
_THRESHOLDS = textwrap.dedent("""
    import ctypes, sys
    from renderer.vulkan.heap import keep_freed_memory, MMAP_THRESHOLD, TRIM_THRESHOLD
    class Info(ctypes.Structure):
        _fields_ = [(n, ctypes.c_size_t) for n in ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks",
                                                     "fsmblks", "uordblks", "fordblks", "keepcost")]
    libc = ctypes.CDLL(None)
    libc.mallinfo2.restype = Info
    libc.malloc.restype, libc.malloc.argtypes = ctypes.c_void_p, (ctypes.c_size_t,)
    libc.free.argtypes = (ctypes.c_void_p,)
    print(keep_freed_memory()["policy"])
    MiB = 1 << 20
    def mapped_by(size):
        before = libc.mallinfo2().hblkhd
        block = libc.malloc(size)
        grown = libc.mallinfo2().hblkhd - before
        libc.free(block)
        return grown
    def kept_after_freeing(total):
        blocks = [libc.malloc(4 * MiB) for _ in range(total // (4 * MiB))]
        for b in reversed(blocks):
            libc.free(b)
        return libc.mallinfo2().keepcost
    print(mapped_by(MMAP_THRESHOLD - MiB), mapped_by(MMAP_THRESHOLD + MiB),
          kept_after_freeing(TRIM_THRESHOLD - 8 * MiB), kept_after_freeing(TRIM_THRESHOLD + 64 * MiB))
""")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's allocator")
def test_each_threshold_is_the_documented_one_as_glibc_applies_it():
    """docs/performance.md: mmap threshold 32 MiB, trim threshold 128 MiB. Each figure is checked on both
    sides of its threshold, so the two values swapped (or either another size) are seen."""
    import os

    from renderer.vulkan.heap import MMAP_THRESHOLD, TRIM_THRESHOLD

    assert (MMAP_THRESHOLD, TRIM_THRESHOLD) == (32 << 20, 128 << 20)
    env = dict(os.environ, RENDERER_MALLOPT="1")
    for name in ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_", "MALLOC_TOP_PAD_", "GLIBC_TUNABLES"):
        env.pop(name, None)
    out = subprocess.run([sys.executable, "-c", _THRESHOLDS], env=env, capture_output=True, text=True,
                         timeout=60, check=True).stdout.split()
    policy, under_mmap, over_mmap, under_trim, over_trim = out[0], *map(int, out[1:])
    assert policy == "kept"
    assert under_mmap == 0, "a block under the mmap threshold was mapped, not taken from the arena"
    assert over_mmap >= MMAP_THRESHOLD + (1 << 20), "a block over the mmap threshold came from the arena"
    assert under_trim >= TRIM_THRESHOLD - (16 << 20), f"freed top under the trim threshold returned: {under_trim}"
    assert over_trim < TRIM_THRESHOLD, f"freed top over the trim threshold kept: {over_trim}"
