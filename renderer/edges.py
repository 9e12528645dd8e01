"""Edge masks for CI diffing: the pixels where two correct rasterizers may legitimately differ.

Takes a scene or a prepared scene (renderer/scene/prepared.py: the render's own, not prepared again); runs
the reference pipeline to get every rasterized primitive's window coordinates (after clipping) and the
depth buffer; hands on a boolean (H, W) mask. A pixel is marked when an edge of a
primitive passes within `subpixels` sub-pixel steps (1/256 px each, lavapipe's 8 bits) of the pixel
center — the conformance suite's PARTIAL class, where the spec lets coverage go either way — unless the
primitive is hidden there: its depth at the center (from its plane) lies behind what the depth buffer
holds. Lines and points mark their whole footprint grown by a pixel. `renderer render --edges EDGES.png`
writes it; `renderer diff --mask EDGES.png` relaxes the tolerance there.
"""

from __future__ import annotations

import numpy as np

from .scene import Scene
from .scene.prepared import PreparedScene


def edge_mask(scene: Scene | PreparedScene, subpixels: float = 3.0, stages=None) -> np.ndarray:
    import reference

    source = scene
    scene = scene.scene if isinstance(scene, PreparedScene) else scene
    stages = stages if stages is not None else reference.render_stages(source, scene.render.precision)
    out = scene.output
    height, width = out.height, out.width
    tolerance = subpixels / 256.0
    depth_test = scene.render.depth_test
    if depth_test:
        stored = stages.depth.max(axis=-1) if not scene.render.reversed_z else stages.depth.min(axis=-1)
    mask = np.zeros((height, width), bool)
    for index, vertex in enumerate(stages.vertex):
        if vertex["kind"] != "triangle":
            covered = (stages.object == index).any(axis=-1)
            mask |= _grow(covered)
            continue
        window = np.asarray(vertex["window"], np.float64)  # (P, 3, 4) clipped pieces: x, y, z, 1/w
        if not len(window):
            continue
        a = window[..., :2].reshape(-1, 2)
        b = np.roll(window[..., :2], -1, axis=1).reshape(-1, 2)
        piece = np.repeat(np.arange(len(window)), 3)
        for transpose in (False, True):
            xs, ys, pieces = _near_centers(a, b, piece, tolerance, transpose, width, height)
            if depth_test:
                z = _plane_depth(window[pieces], xs + 0.5, ys + 0.5, scene.render.reversed_z)
                # Hidden behind the stored depth (with a margin for the plane's own rounding): not a tie.
                margin = 1e-5
                visible = (z >= stored[ys, xs] - margin) if scene.render.reversed_z else (
                    z <= stored[ys, xs] + margin)
                xs, ys = xs[visible], ys[visible]
            mask[ys, xs] = True
    return mask


def _plane_depth(tri: np.ndarray, x: np.ndarray, y: np.ndarray, reversed_z: bool = False) -> np.ndarray:
    """Window depth of each triangle's plane at (x, y); degenerate pieces count as in front (nearest: -inf,
    with reversed Z +inf)."""
    v0, v1, v2 = tri[:, 0], tri[:, 1], tri[:, 2]
    e1, e2 = v1[:, :2] - v0[:, :2], v2[:, :2] - v0[:, :2]
    area2 = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    dx, dy = x - v0[:, 0], y - v0[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        b1 = (dx * e2[:, 1] - dy * e2[:, 0]) / area2
        b2 = (e1[:, 0] * dy - e1[:, 1] * dx) / area2
        # A degenerate piece's infinite weights make inf - inf here: not finite, so nearest below.
        z = v0[:, 2] + b1 * (v1[:, 2] - v0[:, 2]) + b2 * (v2[:, 2] - v0[:, 2])
    return np.where(np.isfinite(z), z, np.inf if reversed_z else -np.inf)


def _near_centers(a, b, piece, tolerance, transpose, width, height):
    """Pixel centers within `tolerance` of segments a-b: walk each x-major (or, transposed, y-major)
    segment one center column at a time; at a column only the nearest center row can be close enough."""
    if transpose:
        a, b = a[:, ::-1], b[:, ::-1]
        width, height = height, width
    d = b - a
    major = np.abs(d[:, 0]) >= np.abs(d[:, 1])
    a, b, d, piece = a[major], b[major], d[major], piece[major]
    lo = np.minimum(a[:, 0], b[:, 0]) - tolerance
    hi = np.maximum(a[:, 0], b[:, 0]) + tolerance
    first = np.clip(np.ceil(lo - 0.5), 0, width).astype(np.int64)
    last = np.clip(np.floor(hi - 0.5), -1, width - 1).astype(np.int64)
    count = np.maximum(last - first + 1, 0)
    seg = np.repeat(np.arange(len(a)), count)
    column = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count) + first[seg]
    cx = column + 0.5
    dx, dy = d[seg, 0], d[seg, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(dx != 0, (cx - a[seg, 0]) / dx, 0.0)
    y = a[seg, 1] + np.clip(t, 0, 1) * dy
    row = np.floor(y).astype(np.int64)  # the center row nearest to y is floor(y) (centers at +0.5)
    keep = (row >= 0) & (row < height)
    seg, column, row = seg[keep], column[keep], row[keep]
    # Exact distance from the center to the segment (clamped to its ends).
    px, py = column + 0.5 - a[seg, 0], row + 0.5 - a[seg, 1]
    length2 = (d[seg] ** 2).sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.clip(np.where(length2 > 0, (px * d[seg, 0] + py * d[seg, 1]) / length2, 0.0), 0, 1)
    distance = np.hypot(px - t * d[seg, 0], py - t * d[seg, 1])
    near = distance <= tolerance
    xs, ys = column[near], row[near]
    if transpose:
        xs, ys = ys, xs
    return xs, ys, piece[seg[near]]


def _grow(mask: np.ndarray) -> np.ndarray:
    grown = mask.copy()
    grown[1:] |= mask[:-1]
    grown[:-1] |= mask[1:]
    grown[:, 1:] |= grown[:, :-1].copy()
    grown[:, :-1] |= grown[:, 1:].copy()
    return grown
