"""Viewport stage: clip-space positions -> window coordinates (x_f, y_f, z_f) and 1/w.

Takes the clip stage's `Clipped` set (clip.py), or any (..., 4) clip-space positions; hands on
(..., 4) float32 [x_f, y_f, z_f, 1/w], the layout lavapipe's setup reads (its vertex position slot holds
1/w in w), to the rasterize and interpolate stages.

Vulkan spec (vertexpostproc.adoc, "Controlling the Viewport"): x_f = (p_x/2) x_d + o_x with o_x = x + p_x/2,
y likewise (y grows downwards), z_f = p_z z_d + o_z with p_z = maxDepth - minDepth, o_z = minDepth. The
backend's viewport is (0, 0, W, H), depth [0, 1], so scale = (W/2, H/2, 1) and translate = (W/2, H/2, 0).

lavapipe's choice of arithmetic (draw_llvm.c generate_viewport): oow = 1/w (an IEEE division), then
x_d = x * oow and x_f = fmuladd(x_d, scale, translate). `llvm.fmuladd` becomes one fused multiply-add on
a CPU with FMA (this host has it), so `fused=True` rounds once, emulated exactly enough in float64 (the
float32 product is exact in float64; the sum rounds twice, which differs from a true FMA only when the
float64 sum lands exactly on a float32 tie: not observed). Vertices *made* by the clipper go through
draw_pipe_clip.c `interp()` instead: plain C `x * oow * scale + trans`, unfused: `fused=False`.
(lavapipe runs the first inside its vertex stage and the second inside its clipper; the spec's order,
clip then viewport, gives the same values because clipping reads clip coordinates only.)

This is the project's one window transform: with `dtype=np.float64` it is the exact one the measurements
use as their yardstick (renderer compare's pixel positions, renderer/accuracy), x_f = (x/w + 1) W/2 in
float64, the same spec formula without lavapipe's float32 rounding.
"""

from __future__ import annotations

import dataclasses

import numpy as np


def viewport_transform(width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    scale = np.array([width / 2, height / 2, 1.0], dtype=np.float32)
    translate = np.array([width / 2, height / 2, 0.0], dtype=np.float32)
    return scale, translate


def to_window(clip: np.ndarray, width: int, height: int, fused: bool = True, dtype=np.float32) -> np.ndarray:
    """Perspective divide and viewport transform of (..., 4) clip positions: window [x_f, y_f, z_f, 1/w].
    float32 (the default): lavapipe's arithmetic, bit for bit; float64: the exact transform."""
    if np.dtype(dtype) == np.float64:
        return _exact_window(np.asarray(clip, np.float64), width, height)
    clip = np.asarray(clip, dtype=np.float32)
    scale, translate = viewport_transform(width, height)
    out = np.empty(clip.shape, np.float32)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        oow = np.float32(1.0) / clip[..., 3]
        ndc = clip[..., :3] * oow[..., None]
        if fused:
            out[..., :3] = (ndc.astype(np.float64) * scale + translate.astype(np.float64)).astype(np.float32)
        else:
            out[..., :3] = ndc * scale + translate
    out[..., 3] = oow
    return out


def transform(clipped, width: int, height: int, vertex_clip: np.ndarray | None = None,
              primitives: np.ndarray | None = None):
    """The clip stage's `Clipped` with its window coordinates: fused for the vertex stage's own vertices,
    unfused for the ones the clipper made (`clipped.made`).

    With `vertex_clip` (the vertex stage's (N, 4) float32 positions) and `primitives` (the (P, k) vertex
    numbers the clip stage's input rows were assembled from), the untouched primitives' window coordinates
    are computed once per vertex and gathered: the transform is a function of the vertex alone, so this
    is the same value for a fraction of the work (a mesh's vertex is a corner of ~6 triangles)."""
    made = clipped.made.any(axis=-1)
    if vertex_clip is None:
        window = to_window(clipped.clip, width, height, fused=True)
    else:
        source = clipped.source
        identity = len(source) == len(primitives) and np.array_equal(source, np.arange(len(source)))
        corners = primitives if identity else primitives.take(source, axis=0)
        window = to_window(vertex_clip, width, height, fused=True).take(corners, axis=0)
        # Fan pieces of clipped triangles hold the polygon's vertices in fan order: computed from their rows.
        redo = np.flatnonzero(made | clipped.fanned) if clipped.fanned is not None else np.flatnonzero(made)
        if len(redo):
            window[redo] = to_window(clipped.clip[redo], width, height, fused=True)
    rows = np.flatnonzero(made)
    if len(rows):
        window[rows] = np.where(clipped.made[rows, :, None], to_window(clipped.clip[rows], width, height, fused=False),
                                window[rows])
    return dataclasses.replace(clipped, window=window)


def _exact_window(clip: np.ndarray, width: int, height: int) -> np.ndarray:
    out = np.empty(clip.shape, np.float64)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ndc = clip[..., :3] / clip[..., 3:4]
        out[..., 0] = (ndc[..., 0] + 1) * width / 2
        out[..., 1] = (ndc[..., 1] + 1) * height / 2
        out[..., 2] = ndc[..., 2]
        out[..., 3] = 1 / clip[..., 3]
    return out
