"""Rasterization stage: window-space primitives -> fragments (primitive, pixel, sample mask).

Takes window coordinates (P, k, 4) float32 from clipping/viewport (k = 3 triangles, 2 lines, 1 point);
`setup_*` turn them into fixed-point edge functions once per draw, `cover` evaluates those edges over a
framebuffer region and hands on fragments: primitive number, pixel x and y, and a bit mask of the
covered samples (bit s = sample s). Attribute interpolation is interpolate.py's; depth testing output.py's.

Vulkan spec (primsrast.adoc) decides: a sample is covered when it lies inside the primitive; the 1x
sample is the pixel center (0.5, 0.5); 4x uses the standard locations (0.375, 0.125), (0.875, 0.375),
(0.125, 0.625), (0.625, 0.875); subPixelPrecisionBits (8 on lavapipe) of snapping; zero-area polygons
produce nothing; a sample exactly on a shared edge belongs to exactly one of the two polygons.
lavapipe's choices (llvmpipe lp_setup_tri.c, lp_setup_line.c, lp_setup_point.c, lp_rast.h):

* Snap: x_fixed = round((x_f - 0.5) * 256) in float32 with SSE cvtps (round half to even), so a pixel
  center is an integer multiple of 256 and a 4x sample is a multiple of 32 away from it.
* Edge functions in 64-bit integers: E(p) = dcdx (x_i - p_x) - dcdy (y_i - p_y), dcdx = y_i - y_j,
  dcdy = x_i - x_j, on the polygon oriented so the inside is E > 0 (triangles with negative area have
  vertices 1 and 2 swapped, as llvmpipe's triangle_both does). Fill rule: top-left in y-down space, +1
  on the constant of left edges (dcdx < 0) and top edges (dcdx == 0, dcdy > 0), so E >= 0 counts there.
* Culling: by the sign of the fixed-point area (assembly.cull_mask), per post-clip triangle.
* Lines (strictLines = true, lineWidth 1, lavapipe sets line_rectangular): a rectangle of width 1 around
  the segment, no end caps; corners are snap(end) -+ snap(half-width normal), both snapped separately.
* Points (gl_PointSize = 1, non-legacy): the 256 x 256 fixed-point square around snap(center), with
  left/top edges inclusive and right/bottom exclusive.
* Scissor: the framebuffer rectangle (the backend sets a full-size viewport and scissor).

Vectorization: every primitive's bounding box (clipped to the requested region) becomes one or more
"items" of at most BLOCK x BLOCK pixels; items are grouped by their power-of-two size and each group is
evaluated as one (n, h, w) integer array per edge and sample, chunked to bound memory. No Python loop
runs over pixels or primitives, only over size classes, edges and samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from renderer.errors import InputError

from . import assembly

SUBPIXEL_BITS = 8
ONE = 1 << SUBPIXEL_BITS
SAMPLE_LOCATIONS = {
    1: np.array([[0.5, 0.5]]),
    4: np.array([[0.375, 0.125], [0.875, 0.375], [0.125, 0.625], [0.625, 0.875]]),
}
BLOCK = 64  # largest item edge, pixels
CHUNK = 1 << 20  # candidate samples evaluated per numpy operation
_FIXED_LIMIT = float(1 << 30)  # |snapped| must stay inside int32 (cvtps overflow = 0x80000000)


def sample_offsets(samples: int) -> np.ndarray:
    """(S, 2) int64 fixed-point offsets of the samples from the pixel center."""
    if samples not in SAMPLE_LOCATIONS:
        raise InputError(f"the reference models 1 or 4 samples, not {samples}")
    return np.rint((SAMPLE_LOCATIONS[samples] - 0.5) * ONE).astype(np.int64)


def snap(v: np.ndarray) -> np.ndarray:
    """round((v - 0.5) * 256) in float32 with round-half-even, as int64."""
    s = (np.asarray(v, np.float32) - np.float32(0.5)) * np.float32(ONE)
    if np.any(~np.isfinite(s)) or np.any(np.abs(s) >= _FIXED_LIMIT):
        raise InputError("a primitive's window coordinates are non-finite or beyond lavapipe's fixed-point "
                         "range (|x| >= 2^22 pixels); the reference cannot model that")
    return np.rint(s).astype(np.int64)


def _snap_one(v: np.ndarray) -> np.ndarray:
    return np.rint(np.asarray(v, np.float32) * np.float32(ONE)).astype(np.int64)


@dataclass
class Edges:
    """Fixed-point edge functions E_e(p) = a p_x + b p_y + c (bias folded in); inside: all E_e > 0."""

    a: np.ndarray  # (P, E) int64
    b: np.ndarray
    c: np.ndarray
    bbox: np.ndarray  # (P, 4) int64 pixel x0, y0, x1, y1 (exclusive), before scissoring
    prim: np.ndarray  # (P,) int64: the setup input each row came from
    flipped: np.ndarray  # (P,) bool: vertices 1 and 2 swapped (negative-area triangles)
    area2: np.ndarray  # (P,) int64 fixed-point area (triangles), 0 for lines and points


def _edges(x: np.ndarray, y: np.ndarray, prim, flipped, area2, samples) -> Edges:
    """Edge functions of convex polygons (P, V) already oriented so the inside is E > 0."""
    xj, yj = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
    dcdx = y - yj
    dcdy = x - xj
    # E(p) = dcdx (x_i - px) - dcdy (y_i - py) = -dcdx px + dcdy py + (dcdx x_i - dcdy y_i)
    a = -dcdx
    b = dcdy
    c = dcdx * x - dcdy * y
    top_left = (dcdx < 0) | ((dcdx == 0) & (dcdy > 0))
    c = c + top_left  # E > 0 or (E == 0 on a top/left edge)  <=>  E + 1 > 0
    reach = int(np.max(np.abs(sample_offsets(samples)))) if samples > 1 else 0
    x0 = (x.min(axis=1) - reach) // ONE
    y0 = (y.min(axis=1) - reach) // ONE
    x1 = -((-(x.max(axis=1) + reach)) // ONE) + 1
    y1 = -((-(y.max(axis=1) + reach)) // ONE) + 1
    return Edges(a, b, c, np.stack([x0, y0, x1, y1], axis=1), prim, flipped, area2)


def setup_triangles(window: np.ndarray, cull: str, samples: int) -> Edges:
    """Snap, cull by the fixed-point area, orient (swap v1/v2 when the area is negative)."""
    x, y = snap(window[:, :, 0]), snap(window[:, :, 1])
    area2 = assembly.signed_area_fixed(x, y)
    keep = np.flatnonzero(assembly.cull_mask(area2, cull))
    x, y, area2 = x[keep], y[keep], area2[keep]
    flipped = area2 < 0
    x[flipped] = x[flipped][:, [0, 2, 1]]
    y[flipped] = y[flipped][:, [0, 2, 1]]
    return _edges(x, y, keep, flipped, area2, samples)


def _oriented(x, y, prim, samples):
    # Orient quads counter-clockwise in llvmpipe's sense (shoelace > 0), dropping degenerate ones.
    xs, ys = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
    area = -np.sum(x * ys - xs * y, axis=1)
    keep = area != 0
    x, y, prim, area = x[keep], y[keep], prim[keep], area[keep]
    neg = area < 0
    x[neg] = x[neg][:, ::-1]
    y[neg] = y[neg][:, ::-1]
    return _edges(x, y, prim, np.zeros(len(prim), bool), np.zeros(len(prim), np.int64), samples)


def setup_lines(window: np.ndarray, samples: int, line_width: float = 1.0) -> Edges:
    """lp_setup_line.c, rectangular lines: corners v1 -+ t, v2 -+ t with t = snap(half-width normal)."""
    v1, v2 = window[:, 0].astype(np.float32), window[:, 1].astype(np.float32)
    dx = v1[:, 0] - v2[:, 0]
    dy = v1[:, 1] - v2[:, 1]
    area = dx * dx + dy * dy
    keep = np.flatnonzero(area != 0)
    v1, v2, dx, dy, area = v1[keep], v2[keep], dx[keep], dy[keep], area[keep]
    scale = (np.float32(line_width) * np.float32(0.5)) / np.sqrt(area)
    tx = _snap_one(-dy * scale)
    ty = _snap_one(dx * scale)
    s1x, s1y, s2x, s2y = snap(v1[:, 0]), snap(v1[:, 1]), snap(v2[:, 0]), snap(v2[:, 1])
    x = np.stack([s1x - tx, s2x - tx, s2x + tx, s1x + tx], axis=1)
    y = np.stack([s1y - ty, s2y - ty, s2y + ty, s1y + ty], axis=1)
    return _oriented(x, y, keep, samples)


def setup_points(window: np.ndarray, samples: int, size: float = 1.0) -> Edges:
    """lp_setup_point.c, non-legacy points: [x0, x0 + w) x [y0, y0 + w), x0 = snap(x) - w/2, w = 256."""
    fixed_width = max(ONE, int(np.rint(np.float32(size) * ONE)))
    x0 = snap(window[:, 0, 0]) - fixed_width // 2
    y0 = snap(window[:, 0, 1]) - fixed_width // 2
    x1, y1 = x0 + fixed_width, y0 + fixed_width
    x = np.stack([x0, x1, x1, x0], axis=1)
    y = np.stack([y0, y0, y1, y1], axis=1)
    return _oriented(x, y, np.arange(len(window)), samples)


@dataclass
class Fragments:
    prim: np.ndarray  # (F,) int64 index into the Edges rows
    x: np.ndarray  # (F,) int64 pixel
    y: np.ndarray
    mask: np.ndarray  # (F,) int64 covered-sample bits

    @staticmethod
    def empty() -> Fragments:
        z = np.zeros(0, np.int64)
        return Fragments(z, z, z, z)


def _pow2(n: np.ndarray) -> np.ndarray:
    return (1 << np.ceil(np.log2(np.maximum(n, 1))).astype(np.int64)).astype(np.int64)


def cover(edges: Edges, region: tuple[int, int, int, int], samples: int,
          rows: np.ndarray | None = None) -> Fragments:
    """Fragments of `edges` (optionally only `rows`) inside region (x0, y0, x1, y1), in row order."""
    rx0, ry0, rx1, ry1 = region
    if rows is None:
        rows = np.arange(len(edges.a))
    box = edges.bbox[rows]
    x0 = np.maximum(box[:, 0], rx0)
    y0 = np.maximum(box[:, 1], ry0)
    x1 = np.minimum(box[:, 2], rx1)
    y1 = np.minimum(box[:, 3], ry1)
    ok = (x1 > x0) & (y1 > y0)
    rows, x0, y0, x1, y1 = rows[ok], x0[ok], y0[ok], x1[ok], y1[ok]
    if not len(rows):
        return Fragments.empty()
    # Split boxes into items of at most BLOCK x BLOCK pixels.
    nbx = -(-(x1 - x0) // BLOCK)
    nby = -(-(y1 - y0) // BLOCK)
    counts = nbx * nby
    item = np.repeat(np.arange(len(rows)), counts)
    k = np.arange(len(item)) - np.repeat(np.cumsum(counts) - counts, counts)
    ix0 = x0[item] + (k % nbx[item]) * BLOCK
    iy0 = y0[item] + (k // nbx[item]) * BLOCK
    iw = np.minimum(BLOCK, x1[item] - ix0)
    ih = np.minimum(BLOCK, y1[item] - iy0)
    irow = rows[item]
    cw, ch = _pow2(iw), _pow2(ih)
    offsets = sample_offsets(samples)
    out = []
    classes = cw * (BLOCK * 2) + ch
    order = np.argsort(classes, kind="stable")
    bounds = np.flatnonzero(np.diff(classes[order])) + 1
    for group in np.split(order, bounds):
        sw, sh = int(cw[group[0]]), int(ch[group[0]])
        per = max(1, CHUNK // (sw * sh))
        for start in range(0, len(group), per):
            g = group[start:start + per]
            out.append(_cover_group(edges, irow[g], ix0[g], iy0[g], iw[g], ih[g], sw, sh, offsets))
    frags = Fragments(*(np.concatenate([f[i] for f in out]) for i in range(4)))
    # Restore primitive order (the rows' order) for the depth/ordering logic downstream.
    o = np.argsort(frags.prim, kind="stable")
    return Fragments(frags.prim[o], frags.x[o], frags.y[o], frags.mask[o])


def _cover_group(edges: Edges, row, x0, y0, w, h, sw, sh, offsets):
    gx = np.arange(sw, dtype=np.int64)
    gy = np.arange(sh, dtype=np.int64)
    in_box = (gx[None, None, :] < w[:, None, None]) & (gy[None, :, None] < h[:, None, None])
    a, b, c = edges.a[row], edges.b[row], edges.c[row]  # (n, E)
    fx0 = x0 * ONE
    fy0 = y0 * ONE
    mask = np.zeros((len(row), sh, sw), np.int64)
    for s, (ox, oy) in enumerate(offsets):
        inside = in_box.copy()
        for e in range(a.shape[1]):
            ae, be = a[:, e], b[:, e]
            base = ae * (fx0 + ox) + be * (fy0 + oy) + c[:, e]
            val = (base[:, None, None] + (ae * ONE)[:, None, None] * gx[None, None, :]
                   + (be * ONE)[:, None, None] * gy[None, :, None])
            inside &= val > 0
        mask |= inside.astype(np.int64) << s
    n, iy, ix = np.nonzero(mask)
    return row[n], x0[n] + ix, y0[n] + iy, mask[n, iy, ix]
