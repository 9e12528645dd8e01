"""Output stage: depth test, color write in the attachment's format, and the multisample resolve.

Takes, per draw and framebuffer tile, the fragments' per-sample depths (interpolate.py) in API order;
`resolve_samples` says which fragment each sample ends up with, `encode` converts shader colors to the
stored format, `resolve` averages samples. Hands on the final (H, W, 4) image in the Vulkan image's
dtype: uint8 (rgba8), float16 (rgba16f), float32 (rgba32f).

Vulkan spec (fragops.adoc): with the depth test on (D32_SFLOAT, compare LESS, writes on, cleared to 1.0)
fragments are tested and written in primitive order, so the sample keeps the *first* fragment with the
smallest depth below the stored one (a later equal depth fails LESS); with the test off (no depth
attachment) the *last* fragment wins. No blending: the color is the winner's. The D32 buffer stores
float32, so the comparison is exactly float32's. Resolve mode AVERAGE (the only one for color).

Format conversion (fundamentals.adoc, "Conversion from Floating-Point to Normalized Fixed-Point"):
UNORM8 = round(clamp(c, 0, 1) * 255); lavapipe's fast path is np.rint(np.clip(c, 0, 1) * 255) in float32
(round half to even). rgba16f: lavapipe rounds float32 to half toward zero (its choice; the spec allows
either rounding); rgba32f stores the value. lavapipe resolves a 4x image by decoding each sample (UNORM8: k * (1/255)),
summing them in sample order in float32, multiplying by 1/4 and re-encoding (lavapipe's choice, fitted
to its output: 9544 of 9545 mixed UNORM8 pixels agree; the spec only says "average").
"""

from __future__ import annotations

import numpy as np

from renderer.errors import InputError

STORAGE = {"rgba8": np.uint8, "rgba16f": np.float16, "rgba32f": np.float32}


def storage_dtype(fmt: str):
    if fmt not in STORAGE:
        raise InputError(f"the reference does not model output format '{fmt}'")
    return STORAGE[fmt]


def encode(color: np.ndarray, fmt: str) -> np.ndarray:
    """Shader output (N, 4) -> stored values (N, 4) in the attachment's format."""
    c = np.asarray(color, np.float32)
    if fmt == "rgba8":
        return np.rint(np.clip(c, np.float32(0), np.float32(1)) * np.float32(255)).astype(np.uint8)
    if fmt == "rgba16f":
        return to_half_toward_zero(c)
    return c


def to_half_toward_zero(c: np.ndarray) -> np.ndarray:
    """float32 -> float16 rounding toward zero (lavapipe's color write; measured: 0.3 -> 0x34CC, not 0x34CD).

    numpy rounds to nearest even; where that rounded away from zero, step one half-ulp back towards it.
    Finite values beyond 65504 become 65504 (round toward zero never overflows to infinity)."""
    with np.errstate(over="ignore", invalid="ignore"):
        h = c.astype(np.float16)
        away = np.isfinite(c) & (np.abs(h.astype(np.float32)) > np.abs(c))
    return np.where(away, np.nextafter(h, np.float16(0)), h)


def decode(stored: np.ndarray, fmt: str) -> np.ndarray:
    if fmt == "rgba8":
        # lavapipe decodes UNORM8 as k * (1/255) in float32 (measured against its resolve: a division
        # k / 255 rounds differently in 4% of mixed pixels).
        return stored.astype(np.float32) * np.float32(1.0 / 255.0)
    return stored.astype(np.float32)


def resolve(samples: np.ndarray, fmt: str) -> np.ndarray:
    """(..., S, 4) stored samples -> (..., 4) stored pixel: AVERAGE in float32, re-encoded."""
    n = samples.shape[-2]
    if n == 1:
        return samples[..., 0, :]
    values = decode(samples, fmt)
    total = values[..., 0, :]
    for s in range(1, n):  # summed in sample order, in float32
        total = total + values[..., s, :]
    return encode(total * np.float32(1.0 / n), fmt)


def resolve_samples(sample_id: np.ndarray, depth: np.ndarray, order: np.ndarray, stored: np.ndarray | None,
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
