"""Blend stage (the per-sample color operation of a transparent object): its color meets the stored sample.

Takes, per draw and framebuffer tile, the fragments of a transparent object that pass the depth test at a
sample (depth.passing: all of them, in primitive order; the object writes no depth) with their shader
colors, and the tile's stored RGBA8 samples; `blend` hands on the new stored samples. The opaque objects
write their color as it is (depth.winners, output.encode); the resolve (resolve.py) then averages the
samples as before.

What lavapipe computes (llvmpipe's lp_state_fs.c generate_unswizzled_blend, gallivm lp_bld_blend_aos.c,
lp_bld_arit.c lp_build_mul_norm; docs/transparency.md has the measurement): the fragment's color and
alpha are first converted to UNORM8 (output.encode), then each channel is blended in 8-bit integers,
out = min(255, M(s, Fs) + M(d, Fd)), a saturating add, where ONE and ZERO skip the multiply and
ONE_MINUS_SRC_ALPHA is 255 - a. M(a, b) with t = a * b is (t + (t >> 8) + 128) >> 8 on Mesa 22.3 and 25.0,
which is one below round(t / 255) for 24 ordered pairs ((152, 229) -> 136, exact 137), and the exact
round(t / 255), as (t + 128 + ((t + 128) >> 8)) >> 8, on Mesa 26.1 (`exact_multiply`).

Modes (renderer/vulkan/pipelines.py BLEND_FACTORS):
- "alpha": rgb SRC_ALPHA, ONE_MINUS_SRC_ALPHA; alpha ONE, ONE_MINUS_SRC_ALPHA ("over": the stored alpha
  of an opaque background stays 255).
- "add": rgb SRC_ALPHA, ONE; alpha ZERO, ONE (the stored alpha is kept).
"""

from __future__ import annotations

import numpy as np

from . import rules


def exact_multiply() -> bool:
    """Whether the active generation's 8-bit multiply rounds t / 255 exactly (measured: docs/transparency.md);
    else Mesa 22.3's and 25.0's (t + (t >> 8) + 128) >> 8. Read from the active rule set's Mesa series."""
    return rules.active().series >= (26, 1)


def multiply(a: np.ndarray, b: np.ndarray, exact: bool | None = None) -> np.ndarray:
    """M(a, b): the product of two UNORM8 values as UNORM8, lavapipe's lp_build_mul_norm (uint8 arrays)."""
    if exact is None:
        exact = exact_multiply()
    t = a.astype(np.int32) * b.astype(np.int32)
    if exact:
        t += 128
        return ((t + (t >> 8)) >> 8).astype(np.uint8)
    return ((t + (t >> 8) + 128) >> 8).astype(np.uint8)


def blend(source: np.ndarray, stored: np.ndarray, mode: str, exact: bool | None = None) -> np.ndarray:
    """(N, 4) UNORM8 source colors (the fragments' colors, already encoded) over (N, 4) stored samples ->
    the (N, 4) new stored samples."""
    if exact is None:
        exact = exact_multiply()
    alpha = source[:, 3:4]
    out = np.empty_like(stored)
    src_rgb = multiply(source[:, :3], np.broadcast_to(alpha, (len(source), 3)), exact).astype(np.int32)
    if mode == "alpha":
        inverse = 255 - alpha
        dst_rgb = multiply(stored[:, :3], np.broadcast_to(inverse, (len(source), 3)), exact)
        out[:, :3] = np.minimum(255, src_rgb + dst_rgb)
        out[:, 3] = np.minimum(255, alpha[:, 0].astype(np.int32) + multiply(stored[:, 3], inverse[:, 0], exact))
    elif mode == "add":
        out[:, :3] = np.minimum(255, src_rgb + stored[:, :3])
        out[:, 3] = stored[:, 3]
    else:
        raise ValueError(f"no blend mode '{mode}'")
    return out


def in_order(sample_id: np.ndarray, order: np.ndarray) -> list[np.ndarray]:
    """The candidates (indices into sample_id) in rounds: round k holds each sample's (k+1)-th fragment in
    primitive order, so blending round after round is blending every sample's fragments in order."""
    if not len(sample_id):
        return []
    ranked = np.lexsort((np.asarray(order, np.int64), sample_id))
    sorted_ids = sample_id[ranked]
    first = np.flatnonzero(np.diff(sorted_ids, prepend=-1))
    run_start = np.repeat(first, np.diff(np.append(first, len(sorted_ids))))
    rank = np.arange(len(sorted_ids)) - run_start
    return [ranked[rank == k] for k in range(int(rank.max()) + 1)]
