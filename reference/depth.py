"""Depth stage (the per-sample operations): the depth test decides which fragment each sample keeps.

Takes, per draw and framebuffer tile, the candidate fragments' per-sample depths (interpolate.py) in API
order and the tile's depth buffer; `winners` hands on the candidates that are written, whose colors the
pipeline then shades (fragment stage) and writes in the attachment's format (output.encode).

Vulkan spec (fragops.adoc): with the depth test on (D32_SFLOAT, compare LESS, writes on, cleared to 1.0)
fragments are tested and written in primitive order, so the sample keeps the *first* fragment with the
smallest depth below the stored one (a later equal depth fails LESS); with the test off (no depth
attachment) the *last* fragment wins; the color is the winner's. A transparent object writes no depth:
every one of its fragments that passes the test against the stored depth is blended, in primitive order
(`passing`, then blend.py). The D32 buffer stores float32, so the comparison is exactly float32's.
Reversed Z: GREATER, cleared to 0.
"""

from __future__ import annotations

import numpy as np


def winners(sample_id: np.ndarray, depth: np.ndarray, order: np.ndarray, stored: np.ndarray | None,
            greater: bool = False):
    """Which candidate each sample keeps.

    sample_id (N,) sample index in the tile, depth (N,) float32, order (N,) API order of the fragment
    (ascending = earlier, < 2^31; one primitive covers a sample at most once, so (sample, order) is
    unique). `stored` is the tile's depth buffer, or None when the depth test is off. `greater` is the
    reversed-Z test (VK_COMPARE_OP_GREATER, buffer cleared to 0).
    Returns the indices of the winning candidates (one per written sample), in candidate order.

    No sort: the winner is the minimum (or maximum) of one int64 key per sample, found with a scattered
    np.minimum.at / np.maximum.at over the tile's samples, then every candidate equal to its sample's
    extreme key is the winner.
    """
    if not len(sample_id):
        return np.zeros(0, np.int64)
    order = np.asarray(order, np.int64)
    if stored is None:
        # Last fragment wins.
        best = np.full(int(sample_id.max()) + 1, -1, np.int64)
        np.maximum.at(best, sample_id, order)
        return np.flatnonzero(best[sample_id] == order)
    # The first fragment with the smallest depth: key = (depth, order), minimum per sample. Depth is a
    # float32 in [0, 1] here (clamped) or NaN, so once the sign bit is cleared (-0.0 -> +0.0, -NaN ->
    # NaN) its bit pattern orders like its value and NaN sorts above 1.0. The minimum's candidate wins
    # iff it passes LESS: every other candidate of its sample has a depth >= it (NaN never passes).
    key = np.abs(np.asarray(depth, np.float32)).view(np.int32).astype(np.int64)
    key <<= 32
    if greater:
        # The first fragment with the LARGEST depth: maximize depth, then minimize order. NaN never
        # passes GREATER either, so it must not be the maximum: its key goes below every real one.
        key |= (1 << 31) - 1 - order
        key[np.isnan(depth)] = -1
        best = np.full(len(stored), -2, np.int64)
        np.maximum.at(best, sample_id, key)
        return np.flatnonzero((best[sample_id] == key) & (depth > stored[sample_id]))
    key |= order
    best = np.full(len(stored), np.iinfo(np.int64).max, np.int64)
    np.minimum.at(best, sample_id, key)
    return np.flatnonzero((best[sample_id] == key) & (depth < stored[sample_id]))


def passing(sample_id: np.ndarray, depth: np.ndarray, stored: np.ndarray | None, greater: bool = False):
    """A transparent draw (depth writes off): the indices of every candidate that passes the test against the
    stored depth (all of them with the test off), in candidate order. NaN passes neither LESS nor GREATER."""
    if stored is None:
        return np.arange(len(sample_id))
    depth = np.asarray(depth, np.float32)
    held = stored[sample_id]
    return np.flatnonzero(depth > held if greater else depth < held)


def passed_in_order(sample_id: np.ndarray, depth: np.ndarray, order: np.ndarray, stored: np.ndarray | None,
                    greater: bool = False) -> np.ndarray:
    """(N,) bool: whether each candidate passed the test when its turn came (an opaque draw: LESS against
    the stored depth and every earlier candidate of its sample, each written as it passed; GREATER
    reversed), whether or not a later one then replaced it. lavapipe's early depth test leaves exactly
    these samples in the coverage that picks a fragment's centroid (lp_state_fs.c stores the post-test
    mask before the inputs are interpolated). Arguments as for `winners`; the test off: every one."""
    n = len(sample_id)
    if stored is None or not n:
        return np.ones(n, bool)
    depth = np.asarray(depth, np.float32)
    # Integer keys that order like the depths (non-negative float32 bits), so the running extreme is exact;
    # for GREATER the keys are negated. NaN never passes, never writes, so it never sets the running key.
    key = np.abs(depth).view(np.int32).astype(np.int64)
    held = np.abs(np.asarray(stored, np.float32)).view(np.int32).astype(np.int64)
    nan = np.isnan(depth)
    if greater:
        key, held = -key, -held
    key[nan] = np.iinfo(np.int32).max
    # By sample, then primitive order: one sort of (sample << 31 | order) (order < 2^31, as `winners` has it).
    by = np.argsort((np.asarray(sample_id, np.int64) << 31) | np.asarray(order, np.int64))
    s, k = sample_id[by], key[by]
    # The running minimum within each sample's run of candidates: each run's keys are lowered below every
    # earlier run's by a multiple of 2^33 (keys lie within +-2^31), so one accumulate never carries a
    # minimum across runs.
    start = np.ones(n, bool)
    start[1:] = s[1:] != s[:-1]
    run = np.cumsum(start) - 1
    shift = run.astype(np.int64) << 33
    running = np.minimum.accumulate(k - shift) + shift
    before = np.empty(n, np.int64)
    before[0] = np.iinfo(np.int64).max
    before[1:] = running[:-1]
    before[start] = np.iinfo(np.int64).max
    threshold = np.minimum(before, held[s])
    out = np.empty(n, bool)
    out[by] = (k < threshold) & ~nan[by]
    return out
