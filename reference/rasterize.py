"""Rasterize stage (with culling): window-space primitives -> fragments (primitive, pixel, sample mask).

Takes window coordinates (P, k, 4) float32 from the viewport stage (k = 3 triangles, 2 lines, 1 point);
`setup_*` cull and turn them into fixed-point edge functions once per draw, `cover` evaluates those edges
over a framebuffer region and hands on fragments: primitive number, pixel x and y, and a bit mask of the
covered samples (bit s = sample s). Attribute interpolation is interpolate.py's; the depth test
depth.py's.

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
* Culling (primsrast.adoc, "Basic Polygon Rasterization"): a = -1/2 sum_i (x_i y_{i+1} - x_{i+1} y_i) in
  framebuffer coordinates; a > 0 is counter-clockwise, which is front-facing for the backend's
  frontFace = COUNTER_CLOCKWISE. lavapipe (llvmpipe lp_setup_tri.c) evaluates that sign on the *snapped*
  fixed-point vertices (its `position.area` equals 2a), per post-clip triangle, and drops area == 0:
  `signed_area_fixed` and `cull_mask`, called by `setup_triangles`. Measured while building the
  reference: culling applies to the triangles the clipper emits, not to the unclipped triangles.
* Lines (strictLines = true, lineWidth 1): lavapipe sets line_rectangular whenever the pipeline has no
  VkPipelineRasterizationLineStateCreateInfoEXT (lvp_pipeline.c), so lp_setup_line.c's rectangular
  branch runs, not its diamond-exit / x-major / y-major branch (that one is for Bresenham lines):
  a rectangle of width 1 around the segment, no end caps, corners v1 - t, v2 - t, v2 + t, v1 + t with
  t = snap(-dy, dx) * (width / 2) / |d|, ends and t snapped separately, rasterized with the same edge
  functions and fill rule as triangles. What makes it differ from a plain rectangle, each found by
  rendering single lines with lavapipe and confirmed in the source:
  - Lines are clipped to the view volume in x and y too (clip.py), so a line leaving the frame ends
    there with a square cut.
  - Snapping is util_iround (Mesa 22.3: round half away from zero, float32 (int)(f + 0.5)), not cvtps:
    at a half-sub-pixel tie lines round differently from triangles (10 of 120 tie lines differ
    otherwise). Mesa 23+ made util_iround lrintf: half to even, like triangles (rules.py).
  - With multisampling the ends are snapped from the pixel corner (pixel_offset 0), which matters only
    through that rounding, and the bounding box is computed with the pixel-center formula, one pixel
    too far right/down: a line whose box then misses the framebuffer is dropped, and it is rasterized
    only in the 64 x 64 tiles its box touches (_line_bins). So at 4x a line whose samples all lie in
    the last column (row) of the framebuffer or of a 64-pixel tile draws nothing.
  - With multisampling the interpolation planes are half a pixel off (interpolate.setup_lines).
  Measured on every parity scene, 128 random line scenes (1x/4x, 32 and 100 px, depth on/off) and 120
  single lines on sub-pixel ties: coverage identical, colors exact. Not modelled (never used by the
  backend): wide lines, Bresenham/smooth/stippled modes, the llvmpipe scissor planes of a smaller
  scissor rectangle.
* Points (gl_PointSize = 1, non-legacy): the 256 x 256 fixed-point square around subpixel_snap(center)
  (util_iround, half away from zero, like lines; measured at ties), with left/top edges inclusive and
  right/bottom exclusive.
* Scissor: the framebuffer rectangle (the backend sets a full-size viewport and scissor).

Vectorization: every primitive's bounding box (clipped to the requested region) becomes "items", the
cells of a global BLOCK x BLOCK grid it touches. Each item is first classified from its corners, as
llvmpipe's block hierarchy does: wholly inside every edge (trivial accept: all pixels, all samples, no
per-sample test), wholly outside one edge (trivial reject), or partial. Partial items are grouped by
their power-of-two size and each group is evaluated as one (n, h, w) comparison per edge and sample,
chunked to bound memory. No Python loop runs over pixels or primitives, only over size classes, edges
and samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from renderer.errors import InputError

SUBPIXEL_BITS = 8
ONE = 1 << SUBPIXEL_BITS
SAMPLE_LOCATIONS = {
    1: np.array([[0.5, 0.5]]),
    4: np.array([[0.375, 0.125], [0.875, 0.375], [0.125, 0.625], [0.625, 0.875]]),
}
BLOCK = 16  # item edge, pixels: the unit of trivial accept / reject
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


def _iround(f: np.ndarray, half_even: bool = False) -> np.ndarray:
    """Mesa 22.3's util_iround on x86-64 (the generic branch): (int)(f + 0.5f) for f >= 0, (int)(f - 0.5f)
    below, in float32 - round half away from zero, unlike the SSE cvtps of the triangle setup. Mesa 23+
    made util_iround lrintf (src/util/u_math.h), round half to even like cvtps: `half_even`
    (rules.iround_half_even)."""
    f = np.asarray(f, np.float32)
    if half_even:
        return np.rint(f).astype(np.int64)
    half = np.float32(0.5)
    return np.trunc(np.where(f >= 0, f + half, f - half)).astype(np.int64)


def subpixel_snap(v: np.ndarray, pixel_offset: float = 0.5, half_even: bool = False) -> np.ndarray:
    """lp_setup_line.c / lp_setup_point.c subpixel_snap(v - pixel_offset) = util_iround(256 (v - offset)),
    as int64 in the reference's coordinates (origin at pixel (0, 0)'s center: ours = theirs - 128 when
    llvmpipe snaps from the pixel corner, pixel_offset = 0)."""
    a = (np.asarray(v, np.float32) - np.float32(pixel_offset)) * np.float32(ONE)
    if np.any(~np.isfinite(a)) or np.any(np.abs(a) >= _FIXED_LIMIT):
        raise InputError("a primitive's window coordinates are non-finite or beyond lavapipe's fixed-point "
                         "range (|x| >= 2^22 pixels); the reference cannot model that")
    return _iround(a, half_even) - int(round((0.5 - pixel_offset) * ONE))


def _snap_one(v: np.ndarray, half_even: bool = False) -> np.ndarray:
    return _iround(np.asarray(v, np.float32) * np.float32(ONE), half_even)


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


def _edges(x: np.ndarray, y: np.ndarray, prim, flipped, area2, samples, bins=None) -> Edges:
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
    box = np.stack([x0, y0, x1, y1], axis=1)
    if bins is not None:  # (P, 4) pixel range the primitive is binned to (see _line_bins)
        box = np.concatenate([np.maximum(box[:, :2], bins[:, :2]), np.minimum(box[:, 2:], bins[:, 2:])], axis=1)
    return Edges(a, b, c, box, prim, flipped, area2)


def signed_area_fixed(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """2a (Vulkan's a times two) for (P, 3) int64 snapped framebuffer coordinates: > 0 is counter-clockwise.

    Exact in int64: coordinates are below 2^31 sub-pixels, so each product is below 2^63.
    """
    x0, x1, x2 = x[:, 0], x[:, 1], x[:, 2]
    y0, y1, y2 = y[:, 0], y[:, 1], y[:, 2]
    # -(sum x_i y_{i+1} - x_{i+1} y_i) == (x0-x1)(y2-y0) - (x2-x0)(y0-y1)  (llvmpipe's form)
    return (x0 - x1) * (y2 - y0) - (x2 - x0) * (y0 - y1)


def cull_mask(area2: np.ndarray, cull: str) -> np.ndarray:
    """Which triangles survive: area == 0 never; front = counter-clockwise (a > 0)."""
    if cull == "none":
        return area2 != 0
    if cull == "back":
        return area2 > 0
    if cull == "front":
        return area2 < 0
    raise InputError(f"the reference does not model cull mode '{cull}'")


def setup_triangles(window: np.ndarray, cull: str, samples: int) -> Edges:
    """Snap, cull by the fixed-point area, orient (swap v1/v2 when the area is negative)."""
    x, y = snap(window[:, :, 0]), snap(window[:, :, 1])
    area2 = signed_area_fixed(x, y)
    keep = np.flatnonzero(cull_mask(area2, cull))
    x, y, area2 = x[keep], y[keep], area2[keep]
    flipped = area2 < 0
    x[flipped] = x[flipped][:, [0, 2, 1]]
    y[flipped] = y[flipped][:, [0, 2, 1]]
    return _edges(x, y, keep, flipped, area2, samples)


def _oriented(x, y, prim, samples, bins=None):
    # Orient quads counter-clockwise in llvmpipe's sense (shoelace > 0), dropping degenerate ones.
    xs, ys = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
    area = -np.sum(x * ys - xs * y, axis=1)
    keep = area != 0
    x, y, prim, area = x[keep], y[keep], prim[keep], area[keep]
    if bins is not None:
        bins = bins[keep]
    neg = area < 0
    x[neg] = x[neg][:, ::-1]
    y[neg] = y[neg][:, ::-1]
    return _edges(x, y, prim, np.zeros(len(prim), bool), np.zeros(len(prim), np.int64), samples, bins)


LP_TILE = 64  # llvmpipe's binning tile, pixels


def _line_bins(x, y, framebuffer):
    """Multisampled lines: which primitives llvmpipe keeps, and the pixel range it bins each one to.

    With multisampling lp_setup_line.c snaps without the half-pixel offset (fixed coordinates from the
    pixel corner: ours + 128) but computes the bounding box with the pixel-center formula, x0 = (min +
    255) >> 8, x1 = ((max + 255) >> 8) - 1. So x0 is one pixel too far right (down) unless min lies on
    a pixel edge. The box decides two things: a line whose box misses the framebuffer is dropped
    (measured: a vertical line at x = W - 0.375 draws nothing at 4x, at 1x it fills the last column),
    and the line is rasterized only in the 64 x 64 tiles its box touches. Returns (P,) keep and (P, 4)
    pixel ranges [x0, y0, x1, y1) (x1, y1 exclusive) of the tiles the line is binned to.
    """
    half = ONE // 2
    bx0 = (x.min(axis=1) + half + ONE - 1) >> SUBPIXEL_BITS
    by0 = (y.min(axis=1) + half + ONE - 1) >> SUBPIXEL_BITS
    bx1 = ((x.max(axis=1) + half + ONE - 1) >> SUBPIXEL_BITS) - 1
    by1 = ((y.max(axis=1) + half + ONE - 1) >> SUBPIXEL_BITS) - 1
    width, height = framebuffer
    keep = (bx0 <= width - 1) & (by0 <= height - 1) & (bx1 >= 0) & (by1 >= 0) & (bx1 >= bx0) & (by1 >= by0)
    bx0, by0 = np.maximum(bx0, 0), np.maximum(by0, 0)  # bboxpos
    bins = np.stack([bx0 // LP_TILE * LP_TILE, by0 // LP_TILE * LP_TILE,
                     (bx1 // LP_TILE + 1) * LP_TILE, (by1 // LP_TILE + 1) * LP_TILE], axis=1)
    return keep, bins


def setup_lines(window: np.ndarray, samples: int, line_width: float = 1.0, framebuffer=None,
                half_even: bool = False) -> Edges:
    """lp_setup_line.c, rectangular lines: corners v1 -+ t, v2 -+ t with t = snap(half-width normal);
    `half_even`: the generation's util_iround (rules.iround_half_even)."""
    v1, v2 = window[:, 0].astype(np.float32), window[:, 1].astype(np.float32)
    dx = v1[:, 0] - v2[:, 0]
    dy = v1[:, 1] - v2[:, 1]
    area = dx * dx + dy * dy
    keep = np.flatnonzero(area != 0)
    v1, v2, dx, dy, area = v1[keep], v2[keep], dx[keep], dy[keep], area[keep]
    scale = (np.float32(line_width) * np.float32(0.5)) / np.sqrt(area)
    tx = _snap_one(-dy * scale, half_even)
    ty = _snap_one(dx * scale, half_even)
    # With multisampling lp_setup_line.c snaps from the pixel corner (pixel_offset 0); half-away rounding
    # makes that differ from snapping from the center at ties of negative coordinates.
    offset = 0.5 if samples == 1 else 0.0
    s1x, s1y = subpixel_snap(v1[:, 0], offset, half_even), subpixel_snap(v1[:, 1], offset, half_even)
    s2x, s2y = subpixel_snap(v2[:, 0], offset, half_even), subpixel_snap(v2[:, 1], offset, half_even)
    x = np.stack([s1x - tx, s2x - tx, s2x + tx, s1x + tx], axis=1)
    y = np.stack([s1y - ty, s2y - ty, s2y + ty, s1y + ty], axis=1)
    if samples == 1 or framebuffer is None:
        return _oriented(x, y, keep, samples)
    binned, bins = _line_bins(x, y, framebuffer)
    return _oriented(x[binned], y[binned], keep[binned], samples, bins[binned])


def setup_points(window: np.ndarray, samples: int, size: float = 1.0, half_even: bool = False) -> Edges:
    """lp_setup_point.c, non-legacy points: [x0, x0 + w) x [y0, y0 + w), x0 = snap(x) - w/2, w = 256;
    `half_even`: the generation's util_iround (rules.iround_half_even)."""
    fixed_width = max(ONE, int(_iround(np.float32(size) * ONE, half_even)))
    x0 = subpixel_snap(window[:, 0, 0], half_even=half_even) - fixed_width // 2
    y0 = subpixel_snap(window[:, 0, 1], half_even=half_even) - fixed_width // 2
    x1, y1 = x0 + fixed_width, y0 + fixed_width
    x = np.stack([x0, x1, x1, x0], axis=1)
    y = np.stack([y0, y0, y1, y1], axis=1)
    return _oriented(x, y, np.arange(len(window)), samples)


@dataclass
class Fragments:
    prim: np.ndarray  # (F,) int64 index into the Edges rows
    x: np.ndarray  # (F,) int64 pixel
    y: np.ndarray
    mask: np.ndarray  # (F,) uint8 covered-sample bits (bit s = sample s)

    @staticmethod
    def empty() -> Fragments:
        z = np.zeros(0, np.int64)
        return Fragments(z, z, z, np.zeros(0, np.uint8))


def _pow2(n: np.ndarray) -> np.ndarray:
    return (1 << np.ceil(np.log2(np.maximum(n, 1))).astype(np.int64)).astype(np.int64)


def _items(rows, x0, y0, x1, y1):
    """Split pixel boxes [x0, x1) x [y0, y1) into items on the global BLOCK grid (aligned like llvmpipe's
    blocks, so the interior items of a large primitive all have the full BLOCK x BLOCK size)."""
    gx0, gy0 = x0 // BLOCK, y0 // BLOCK
    nbx = -(-x1 // BLOCK) - gx0
    nby = -(-y1 // BLOCK) - gy0
    # A box that fits in one item stays one item wherever it lies: splitting it on the grid would only
    # add padding.
    small = (x1 - x0 <= BLOCK) & (y1 - y0 <= BLOCK)
    nbx[small] = 1
    nby[small] = 1
    counts = nbx * nby
    item = np.repeat(np.arange(len(rows)), counts)
    k = np.arange(len(item)) - np.repeat(np.cumsum(counts) - counts, counts)
    bx = np.where(small[item], x0[item], (gx0[item] + k % nbx[item]) * BLOCK)
    by = np.where(small[item], y0[item], (gy0[item] + k // nbx[item]) * BLOCK)
    ix0 = np.maximum(bx, x0[item])
    iy0 = np.maximum(by, y0[item])
    iw = np.minimum(bx + BLOCK, x1[item]) - ix0
    ih = np.minimum(by + BLOCK, y1[item]) - iy0
    return rows[item], ix0, iy0, iw, ih


def _classify(edges: Edges, row, x0, y0, w, h, offsets):
    """Per item: 2 = every sample inside every edge (trivial accept), 0 = some edge has every sample
    outside (trivial reject), 1 = partial. E is linear, so its extremes over the item's sample positions
    lie at the corners of their bounding rectangle."""
    a, b, c = edges.a[row], edges.b[row], edges.c[row]  # (n, E)
    px_lo = (x0 * ONE + offsets[:, 0].min())[:, None]
    px_hi = ((x0 + w - 1) * ONE + offsets[:, 0].max())[:, None]
    py_lo = (y0 * ONE + offsets[:, 1].min())[:, None]
    py_hi = ((y0 + h - 1) * ONE + offsets[:, 1].max())[:, None]
    ax_lo, ax_hi = a * px_lo, a * px_hi
    by_lo, by_hi = b * py_lo, b * py_hi
    e_min = c + np.minimum(ax_lo, ax_hi) + np.minimum(by_lo, by_hi)
    e_max = c + np.maximum(ax_lo, ax_hi) + np.maximum(by_lo, by_hi)
    full = np.all(e_min > 0, axis=1)
    empty = np.any(e_max <= 0, axis=1)
    return np.where(full, 2, np.where(empty, 0, 1))


def cover(edges: Edges, region: tuple[int, int, int, int], samples: int,
          rows: np.ndarray | None = None) -> Fragments:
    """Fragments of `edges` (optionally only `rows`) inside region (x0, y0, x1, y1).

    The fragments come grouped by item class, not in primitive order: downstream (depth.winners)
    orders by the primitive number explicitly, so no sort is needed here."""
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
    irow, ix0, iy0, iw, ih = _items(rows, x0, y0, x1, y1)
    offsets = sample_offsets(samples)
    kind = _classify(edges, irow, ix0, iy0, iw, ih, offsets)
    keep = np.flatnonzero(kind)
    irow, ix0, iy0, iw, ih, kind = irow[keep], ix0[keep], iy0[keep], iw[keep], ih[keep], kind[keep]
    if not len(irow):
        return Fragments.empty()
    # Size classes of at least 4 x 4: tiny items padded a little, in fewer groups (fewer numpy calls).
    cw, ch = np.maximum(_pow2(iw), 4), np.maximum(_pow2(ih), 4)
    exact = (cw == iw) & (ch == ih)
    # Groups: size class x (partial | accepted, padded | accepted, exact size).
    kind = np.where((kind == 2) & exact, 3, kind)
    classes = (cw * (BLOCK * 2) + ch) * 4 + kind
    order = np.argsort(classes, kind="stable")
    bounds = np.flatnonzero(np.diff(classes[order])) + 1
    out = []
    all_samples = np.uint8((1 << samples) - 1)
    for group in np.split(order, bounds):
        sw, sh, k = int(cw[group[0]]), int(ch[group[0]]), int(kind[group[0]])
        per = max(1, CHUNK // (sw * sh))
        for start in range(0, len(group), per):
            g = group[start:start + per]
            if k == 3:
                out.append(_accept_exact(irow[g], ix0[g], iy0[g], sw, sh, all_samples))
            else:
                out.append(_cover_group(edges, irow[g], ix0[g], iy0[g], iw[g], ih[g], sw, sh, offsets,
                                        test=k == 1))
    if len(out) == 1:
        return Fragments(*out[0])
    return Fragments(*(np.concatenate([f[i] for f in out]) for i in range(4)))


def _accept_exact(row, x0, y0, sw, sh, all_samples):
    """Items wholly inside their primitive and exactly sw x sh: every pixel, every sample."""
    n = len(row)
    x = np.broadcast_to(x0[:, None, None] + np.arange(sw), (n, sh, sw)).ravel()
    y = np.broadcast_to(y0[:, None, None] + np.arange(sh)[:, None], (n, sh, sw)).ravel()
    return np.repeat(row, sw * sh), x, y, np.full(len(x), all_samples, np.uint8)


def _cover_group(edges: Edges, row, x0, y0, w, h, sw, sh, offsets, test=True):
    """Items padded to sw x sh. With `test`, E(p) = base + a ONE gx + b ONE gy > 0 is evaluated as the
    broadcast comparison (base + b ONE gy) > -(a ONE gx) of an (sh, 1, n) and a (1, sw, n) term: one
    full-size pass per edge and sample instead of four. The item axis is the last (contiguous) one: with
    items of 4 x 4 pixels a per-item inner axis would make numpy loop 4 elements at a time (measured ~5x
    slower). Padding columns/rows are forced false in the first edge's terms. Without `test` (trivially
    accepted items) only the padding is masked."""
    gx = np.arange(sw, dtype=np.int64) * ONE
    gy = np.arange(sh, dtype=np.int64) * ONE
    pad_x = gx[:, None] >= (w * ONE)[None, :]  # (sw, n)
    pad_y = gy[:, None] >= (h * ONE)[None, :]  # (sh, n)
    if not test:
        flat = np.flatnonzero(~pad_y[:, None, :] & ~pad_x[None, :, :])
        return _unflatten(flat, row, x0, y0, sw) + (np.full(len(flat), (1 << len(offsets)) - 1, np.uint8),)
    a, b, c = edges.a[row].T, edges.b[row].T, edges.c[row].T  # (E, n)
    fx0 = x0 * ONE
    fy0 = y0 * ONE
    big = np.iinfo(np.int64).max
    mask = None
    for s, (ox, oy) in enumerate(offsets):
        inside = None
        for e in range(a.shape[0]):
            ae, be = a[e], b[e]
            base = ae * (fx0 + ox) + be * (fy0 + oy) + c[e]
            row_term = base[None, :] + gy[:, None] * be[None, :]  # (sh, n)
            col_term = -(gx[:, None] * ae[None, :])  # (sw, n)
            if inside is None:
                col_term[pad_x] = big
                row_term[pad_y] = -big
                inside = row_term[:, None, :] > col_term[None, :, :]
            else:
                inside &= row_term[:, None, :] > col_term[None, :, :]
        if len(offsets) == 1:
            mask = inside
        elif mask is None:
            mask = inside.view(np.uint8).copy()
        else:
            mask |= inside.view(np.uint8) << np.uint8(s)
    flat = np.flatnonzero(mask)
    bits = np.ones(len(flat), np.uint8) if len(offsets) == 1 else mask.ravel()[flat]
    return _unflatten(flat, row, x0, y0, sw) + (bits,)


def _unflatten(flat, row, x0, y0, sw):
    # A flat index into (sh, sw, n): the item is its remainder by n; sw is a power of two, so the pixel
    # inside the item splits with a shift and a mask.
    pixel, nn = np.divmod(flat, len(row))  # one pass for both (measured ~20% cheaper than // and %)
    return row[nn], x0[nn] + (pixel & (sw - 1)), y0[nn] + (pixel >> (sw.bit_length() - 1))
