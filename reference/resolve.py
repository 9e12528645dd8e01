"""Resolve stage: a multisampled color attachment -> one stored value per pixel.

Takes a tile's (..., S, 4) stored samples in the attachment's format (what the per-sample operations
left); hands on (..., 4) stored pixels in the same format (output.py) - the image at 1x, unchanged.

Vulkan spec (renderpass.adoc, resolve modes): AVERAGE, the only mode for color; the spec only says
"average". lavapipe resolves a 4x image by decoding each sample (UNORM8: k * (1/255)), summing them in
sample order in float32, multiplying by 1/4 and re-encoding (lavapipe's choice, fitted to its output: 9544
of 9545 mixed UNORM8 pixels agree).
"""

from __future__ import annotations

import numpy as np

from . import output


def decode(stored: np.ndarray, fmt: str) -> np.ndarray:
    """Stored samples -> float32 values, as lavapipe reads them for the resolve."""
    if fmt == "rgba8":
        # lavapipe decodes UNORM8 as k * (1/255) in float32 (measured against its resolve: a division
        # k / 255 rounds differently in 4% of mixed pixels).
        return stored.astype(np.float32) * np.float32(1.0 / 255.0)
    return stored.astype(np.float32)


def average(samples: np.ndarray, fmt: str) -> np.ndarray:
    """(..., S, 4) stored samples -> (..., 4) stored pixel: AVERAGE in float32, re-encoded."""
    n = samples.shape[-2]
    if n == 1:
        return samples[..., 0, :]
    values = decode(samples, fmt)
    total = values[..., 0, :]
    for s in range(1, n):  # summed in sample order, in float32
        total = total + values[..., s, :]
    return output.encode(total * np.float32(1.0 / n), fmt)
