"""Output stage: the color attachment's format - what a fragment's color becomes when it is written, and
what the image hands on.

Takes shader colors (N, 4) float32 (the fragment twin's out_color); `encode` converts them to the stored
format for the per-sample color write (pipeline.py), `storage_dtype` is the Vulkan image's numpy dtype:
uint8 (rgba8), float16 (rgba16f), float32 (rgba32f). The multisample resolve (resolve.py) decodes and
re-encodes with these conversions; the final (H, W, 4) image is in this dtype.

Format conversion (fundamentals.adoc, "Conversion from Floating-Point to Normalized Fixed-Point"):
UNORM8 = round(clamp(c, 0, 1) * 255); lavapipe's fast path is np.rint(np.clip(c, 0, 1) * 255) in float32
(round half to even). rgba16f: lavapipe rounds float32 to half toward zero (its choice; the spec allows
either rounding); rgba32f stores the value.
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
