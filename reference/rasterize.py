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
  A draw that goes through the draw module's pipeline (a vertex outside a clip plane: the clipper runs)
  is culled a second time before that, by draw_pipe_cull.c on the float window coordinates: det =
  ex fy - ey fx (e = v0 - v2, f = v1 - v2, float32), det < 0 front-facing, det == 0 dropped. On a sliver
  of sub-pixel size the float determinant and the snapped area can disagree in sign; such a triangle is
  then dropped by one of the two (`float_determinant_cull`). Measured: a draw that needs no clipping is
  not culled by the determinant (its slivers follow the fixed-point area alone). The draw module splits
  a draw into segments (341 triangles of an indexed list, 1365 of a plain one:
  renderer.scene.geometry.draw_segment_triangles) and decides per segment, and so does the reference.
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

Vectorization: no per-pixel test. For each pixel row of a primitive's bounding box (clipped to the
requested region) and each sample, the covered pixels are one run [lo, hi): a sample is inside edge e
iff A i > N (i the pixel column, A = ONE a, N linear in the row), so each edge bounds the run on one
side at N / A, floored or ceiled (`_spans`); a horizontal edge (a == 0) accepts or rejects the whole
row. The division is done in float64 where it is provably exact (|N| < 2^50 over the box: then the
correctly rounded quotient floors like the exact one) and in int64 otherwise. Primitives are grouped
by their row count rounded up to a power of two, and each group is one (rows, primitives) array per
edge and sample; the runs then expand to fragments with one repeat. No Python loop runs over pixels or
primitives, only over row-count classes, edges and samples. Same coverage as evaluating every
sample (tests/test_reference_stages.py checks it against that brute force).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from renderer.errors import InputError

SUBPIXEL_BITS = 8
ONE = 1 << SUBPIXEL_BITS
SAMPLE_LOCATIONS = {
    1: np.array([[0.5, 0.5]]),
    4: np.array([[0.375, 0.125], [0.875, 0.375], [0.125, 0.625], [0.625, 0.875]]),
}
SPAN_CHUNK = 1 << 16  # (row, primitive) pairs per numpy operation: bounds the temporaries' memory (0.5 MiB
# each); fewer, longer calls (1 << 14 measured 5-20% slower on the 100k sphere: ~4x the calls)
_FIXED_LIMIT = float(1 << 30)  # |snapped| must stay inside int32 (cvtps overflow = 0x80000000)


def sample_offsets(samples: int) -> np.ndarray:
    """(S, 2) int64 fixed-point offsets of the samples from the pixel center."""
    if samples not in SAMPLE_LOCATIONS:
        raise InputError(f"the reference models 1 or 4 samples, not {samples}")
    return np.rint((SAMPLE_LOCATIONS[samples] - 0.5) * ONE).astype(np.int64)


def snap(v: np.ndarray) -> np.ndarray:
    """round((v - 0.5) * 256) in float32 with round-half-even, as int64."""
    s = (np.asarray(v, np.float32) - np.float32(0.5)) * np.float32(ONE)
    if not (np.abs(s) < _FIXED_LIMIT).all():  # also false for NaN and inf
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
    if not (np.abs(a) < _FIXED_LIMIT).all():  # also false for NaN and inf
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
    runs: Runs | None = None  # the edges rearranged for `cover` (made by _edges)


@dataclass
class Runs:
    """`cover`'s view of the edges, made once per draw: per primitive its edges in run-bound order (the
    left bounds first, see _slots) as float64 rows of (slots, P) arrays, exact where `exact`."""

    n_left: int
    samples: int
    cols: np.ndarray  # (P, slots) edge number of each slot
    # (P, slots (2 + S)) float64, per slot: ONE a, -ONE b, then per sample s a ox + b oy + c (- 1/2 on
    # horizontal edges, see _spans). Rows: one gather per group of primitives.
    table: np.ndarray
    exact: np.ndarray  # (P,) bool: every |E| over the primitive's box < 2^50, so float64 is exact


def _edges(xs: list, ys: list, prim, flipped, area2, samples, bins=None, box_job=None, parallel=None):
    """Edge functions of convex polygons, given as V columns (P,) of vertex x and y (1-D arrays keep
    numpy's loops long), already oriented so the inside is E > 0. With `box_job`: (Edges, box_job(boxes)),
    that job run beside the run table's set-up by `parallel` (a list of jobs -> their results)."""
    n, v = len(prim), len(xs)
    a, b, c = (np.empty((n, v), np.int64) for _ in range(3))
    box = np.empty((n, 4), np.int64)
    exact = np.empty(n, bool)
    reach = int(np.max(np.abs(sample_offsets(samples)))) if samples > 1 else 0
    # In chunks: small temporaries are reused from the allocator's cache instead of fresh pages.
    for lo in range(0, n, _SETUP_CHUNK):
        part = slice(lo, min(n, lo + _SETUP_CHUNK))
        cx, cy = [x[part] for x in xs], [y[part] for y in ys]
        for i in range(v):
            j = (i + 1) % v
            dcdx = cy[i] - cy[j]
            dcdy = cx[i] - cx[j]
            # E(p) = dcdx (x_i - px) - dcdy (y_i - py) = -dcdx px + dcdy py + (dcdx x_i - dcdy y_i)
            np.negative(dcdx, out=a[part, i])
            b[part, i] = dcdy
            top_left = (dcdx < 0) | ((dcdx == 0) & (dcdy > 0))
            # E > 0 or (E == 0 on a top/left edge)  <=>  E + 1 > 0
            c[part, i] = dcdx * cx[i] - dcdy * cy[i] + top_left
        lo_x, hi_x = functools.reduce(np.minimum, cx), functools.reduce(np.maximum, cx)
        lo_y, hi_y = functools.reduce(np.minimum, cy), functools.reduce(np.maximum, cy)
        # floor / ceil of v / ONE as shifts (ONE = 2^8; >> floors negative values too)
        bx = box[part]
        bx[:, 0] = (lo_x - reach) >> SUBPIXEL_BITS
        bx[:, 1] = (lo_y - reach) >> SUBPIXEL_BITS
        bx[:, 2] = -((-(hi_x + reach)) >> SUBPIXEL_BITS) + 1
        bx[:, 3] = -((-(hi_y + reach)) >> SUBPIXEL_BITS) + 1
        if bins is not None:  # (P, 4) pixel range the primitive is binned to (see _line_bins)
            bn = bins[part]
            bx[:, :2] = np.maximum(bx[:, :2], bn[:, :2])
            bx[:, 2:] = np.minimum(bx[:, 2:], bn[:, 2:])
        # |E| < 2^50 at every sample of the box (so `cover` may evaluate it in float64): |a| <= the
        # vertices' y extent, |b| <= their x extent, |c| <= |a| max|x_i| + |b| max|y_i| + 1 and |p| <= the
        # box's farthest pixel plus one. In float64, which cannot overflow.
        px = np.maximum(np.abs(bx[:, 0]), np.abs(bx[:, 2])) * float(ONE) + ONE
        py = np.maximum(np.abs(bx[:, 1]), np.abs(bx[:, 3])) * float(ONE) + ONE
        vx = np.maximum(np.abs(lo_x), np.abs(hi_x))
        vy = np.maximum(np.abs(lo_y), np.abs(hi_y))
        bound = (hi_y - lo_y).astype(np.float64) * (px + vx) + (hi_x - lo_x).astype(np.float64) * (py + vy)
        np.less(bound, _EXACT * 0.5, out=exact[part])
    if box_job is None:
        return Edges(a, b, c, box, prim, flipped, area2, _runs(a, b, c, samples, exact))
    runs, result = parallel([lambda: _runs(a, b, c, samples, exact), lambda: box_job(box)])
    return Edges(a, b, c, box, prim, flipped, area2, runs), result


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
    return triangle_edges(orient_triangles(window, cull), samples)


def triangle_edges(oriented: tuple, samples: int, box_job=None, parallel=None):
    """The edge functions of orient_triangles' result (the costly half of the set-up: reference/pipeline.py
    runs it beside the interpolation set-up, which needs only the orientation). With `box_job` (a function
    of the (P, 4) boxes: the pipeline's tile binning): (Edges, its result), see _edges."""
    return _edges(*oriented, samples, box_job=box_job, parallel=parallel)


def float_determinant_cull(window: np.ndarray, cull: str) -> np.ndarray:
    """Which triangles draw_pipe_cull.c keeps (a draw that runs the clipper, with culling on): the float32
    determinant of the window x, y; det < 0 is front-facing (frontFace counter-clockwise), 0 is dropped."""
    w = window[:, :, :2].astype(np.float32, copy=False)
    with np.errstate(invalid="ignore", over="ignore"):
        ex, ey = w[:, 0, 0] - w[:, 2, 0], w[:, 0, 1] - w[:, 2, 1]
        fx, fy = w[:, 1, 0] - w[:, 2, 0], w[:, 1, 1] - w[:, 2, 1]
        det = ex * fy - ey * fx
    if cull == "back":
        return det < 0
    if cull == "front":
        return det > 0
    return np.ones(len(w), bool)


def orient_triangles(window: np.ndarray, cull: str, clipped_draw=False) -> tuple:
    """Snap, cull by the fixed-point area, orient: (xs, ys, keep, flipped, area2) with xs, ys the three
    vertex columns of the kept triangles (v1/v2 swapped where `flipped`: the area is negative) and
    `keep` the input rows they came from. `clipped_draw` (a bool, or one per row): the triangle's segment
    of the draw went through the clipper, so culling also applies the float determinant first
    (float_determinant_cull)."""
    x, y = snap(window[:, :, 0]), snap(window[:, :, 1])
    area2 = signed_area_fixed(x, y)
    survive = cull_mask(area2, cull)
    if np.any(clipped_draw) and cull != "none":
        survive &= float_determinant_cull(window, cull) | ~np.asarray(clipped_draw, bool)
    if survive.all():
        keep = np.arange(len(area2))
    else:
        keep = np.flatnonzero(survive)
        x, y, area2 = x[keep], y[keep], area2[keep]
    flipped = area2 < 0
    xs = [x[:, 0], np.where(flipped, x[:, 2], x[:, 1]), np.where(flipped, x[:, 1], x[:, 2])]
    ys = [y[:, 0], np.where(flipped, y[:, 2], y[:, 1]), np.where(flipped, y[:, 1], y[:, 2])]
    return xs, ys, keep, flipped, area2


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
    return _edges([x[:, i] for i in range(x.shape[1])], [y[:, i] for i in range(y.shape[1])], prim,
                  np.zeros(len(prim), bool), np.zeros(len(prim), np.int64), samples, bins)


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


_SETUP_CHUNK = 16384  # primitives per numpy operation in _edges and _runs (4096 measured 6-20% slower in
# prepare_draw on two threads, where the set-up jobs run side by side: fewer, longer calls; equal on one)
_EXACT = float(1 << 51)  # |numerator| bound under which float64 floor(N / A) is exact (see _spans)


def _slots(a: np.ndarray):
    """Which edge of each primitive bounds its runs on the left and on the right: (slots, P) edge numbers,
    the n_left left ones first. A pixel row crosses an edge with a > 0 (E grows with x) at its run's left
    end, one with a < 0 at its right end; an edge with a == 0 (horizontal) bounds no x, it accepts or
    rejects the whole row and is evaluated with the left ones (see _spans). A primitive with fewer edges
    of a side than the widest repeats its first one (max / min of a value twice is the value). Every
    primitive has edges of both sides: the setups drop zero-area ones."""
    n, e = a.shape
    code = functools.reduce(np.add, [(a[:, j] < 0) << j for j in range(e)])  # bit j: edge j is a right bound
    present = np.flatnonzero(np.bincount(code, minlength=1 << e))
    sides = [([j for j in range(e) if not (c >> j) & 1], [j for j in range(e) if (c >> j) & 1]) for c in present]
    n_left = max(len(lo) for lo, _ in sides)
    n_right = max(len(hi) for _, hi in sides)
    lut = np.zeros((1 << e, n_left + n_right), np.int64)
    for c, (lo, hi) in zip(present, sides, strict=True):
        hi = hi or lo[:1]  # unreachable (no right edge means zero area); keeps the table defined
        lut[c] = lo + lo[:1] * (n_left - len(lo)) + hi + hi[:1] * (n_right - len(hi))
    return n_left, lut[code]


def _runs(a, b, c, samples, exact) -> Runs:
    """The Runs table of (P, E) edges for `samples` samples; `exact` from _edges' bound."""
    if not len(a):
        return Runs(1, samples, np.zeros((0, 2), np.int64), np.zeros((0, 2 * (2 + samples))), exact)
    n_left, cols = _slots(a)
    n, ns = cols.shape
    offsets = sample_offsets(samples)
    table = np.empty((n, ns * (2 + samples)))
    # In chunks: small temporaries are reused from the allocator's cache instead of fresh pages.
    for lo in range(0, n, _SETUP_CHUNK):
        hi = min(n, lo + _SETUP_CHUNK)
        flat = cols[lo:hi] + (np.arange(lo, hi) * a.shape[1])[:, None]
        # float64 holds a and b exactly, c and the constants where `exact` (elsewhere _int_table redoes
        # them in int64). Contiguous (P, slots) arrays: numpy runs them as one long loop.
        sa, sb, sc = (v.ravel().take(flat).astype(np.float64) for v in (a, b, c))  # take: ~3x faster than []
        sc -= (sa == 0) * 0.5
        rows = table[lo:hi]
        np.multiply(sa, ONE, out=rows[:, :ns])
        np.multiply(sb, -ONE, out=rows[:, ns:2 * ns])
        for s, (ox, oy) in enumerate(offsets):
            rows[:, (2 + s) * ns:(3 + s) * ns] = sa * float(ox) + sb * float(oy) + sc if ox or oy else sc
    return Runs(n_left, samples, cols, table, exact)


def cover(edges: Edges, region: tuple[int, int, int, int], samples: int,
          rows: np.ndarray | None = None) -> Fragments:
    """Fragments of `edges` (optionally only `rows`) inside region (x0, y0, x1, y1).

    The fragments come grouped by row-count class, not in primitive order: downstream (depth.winners)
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
    if not ok.all():
        rows, x0, y0, x1, y1 = rows[ok], x0[ok], y0[ok], x1[ok], y1[ok]
    if not len(rows):
        return Fragments.empty()
    runs = edges.runs
    if runs is None or runs.samples != samples:
        runs = _runs(edges.a, edges.b, edges.c, samples, np.zeros(len(edges.a), bool))
    w, h = x1 - x0, y1 - y0
    # Row-count classes: a primitive's rows are padded to a power of two, so each class is one
    # (rows, primitives) array per slot.
    rh_of = _pow2(h)
    cls = rh_of * 2 + ~runs.exact[rows]
    order = np.argsort(cls, kind="stable")
    bounds = np.flatnonzero(np.diff(cls[order])) + 1
    parts = []
    with np.errstate(divide="ignore", invalid="ignore"):
        for group in np.split(order, bounds):
            rh, fast = int(rh_of[group[0]]), bool(runs.exact[rows[group[0]]])
            per = max(1, SPAN_CHUNK // rh)
            for start in range(0, len(group), per):
                g = group[start:start + per]
                gr = rows[g]
                if fast:
                    t = np.ascontiguousarray(runs.table[gr].T)  # (columns, primitives)
                    ns = t.shape[0] // (2 + samples)
                    big_a, neg_b = t[:ns], t[ns:2 * ns]
                    # N at row 0 of sample s: -(E at pixel (x0, y0)) = -(A x0 + B y0 + const_s)
                    at0 = big_a * x0[g].astype(np.float64)
                    at0 -= neg_b * y0[g].astype(np.float64)
                    num = [-(at0 + t[(2 + s) * ns:(3 + s) * ns]) for s in range(samples)]
                else:
                    big_a, neg_b, num = _int_table(edges, runs, gr, x0[g], y0[g], samples)
                parts.append(_spans(gr, x0[g], y0[g], w[g], h[g], big_a, neg_b, num, runs.n_left, rh, fast))
    return _expand(parts, samples)


def _int_table(edges, runs, rows, x0, y0, samples):
    """_spans' inputs in int64, for primitives too large for float64 to be exact."""
    e = edges.a.shape[1]
    flat = (runs.cols[rows] + (rows * e)[:, None]).T
    sa, sb, sc = (v.ravel()[flat] for v in (edges.a, edges.b, edges.c))  # (slots, n)
    num = [-(sa * (x0 * ONE + ox) + sb * (y0 * ONE + oy) + sc) for ox, oy in sample_offsets(samples)]
    return sa * ONE, sb * -ONE, num


def _spans(row, x0, y0, w, h, big_a, neg_b, nums, n_left, rh, fast):
    """Per primitive, pixel row k (< rh, padded) and sample: the covered run [lo, hi) of pixel columns.

    Sample s of pixel (x0 + i, y0 + k) is inside edge e iff E = A i + B k - nb > 0 (A = ONE a, B =
    ONE b), i.e. A i > N with N = nb - B k: i > N / A on a left edge (A > 0), i < N / A on a right one
    (A < 0), so lo = floor(max N / A) + 1 and hi = ceil(min N / A) (floor and ceil are monotone, so
    rounding once after the max is the same as per edge). A horizontal edge (A == 0) passes the row iff
    N < 0: with N + 1/2 (never 0) and A = +0.0 the quotient is -inf (no bound) or +inf (empty row).
    `fast`: in float64, exact because |N| < 2^51: a correctly rounded N / A lies strictly between the
    same integers as the exact quotient, which is at least 1 / |A| away from any integer it is not
    (1 / |A| > |N / A| 2^-53). Otherwise in int64 with floor division (huge coordinates).
    Arrays are (rows, primitives): the long primitive axis innermost keeps numpy's loops long.
    Returns row, y, lo, hi of the non-empty runs (lo, hi absolute pixel x, (m, S))."""
    k = np.arange(rh, dtype=np.float64 if fast else np.int64)[:, None]
    n_slots, n_samples = len(big_a), len(nums)
    wf = w.astype(big_a.dtype)
    los, his = [], []
    for num in nums:
        if fast:
            q = None
            for j in range(n_slots):
                t = k * neg_b[j]
                t += num[j]
                t /= big_a[j]
                if q is None:
                    q = t
                elif j < n_left:
                    np.maximum(q, t, out=q)
                elif j == n_left:
                    lo, q = q, t
                else:
                    np.minimum(q, t, out=q)
            np.floor(lo, out=lo)
            lo += 1
            hi = np.ceil(q, out=q)
        else:
            lo, hi = _spans_int(big_a, neg_b, num, k, n_left)
        np.maximum(lo, 0, out=lo)
        np.minimum(hi, wf, out=hi)
        if n_samples > 1:
            np.minimum(lo, wf, out=lo)
            np.maximum(hi, 0, out=hi)
        los.append(lo)
        his.append(hi)
    live = k < h.astype(k.dtype)  # padding rows beyond the primitive's own cover nothing
    if n_samples == 1:
        lo, hi = los[0], his[0]
        kk, rr = np.nonzero((hi > lo) & live)
        flat = kk * len(row) + rr
        xr = x0[rr]
        return (row[rr], y0[rr] + kk, (lo.ravel()[flat].astype(np.int64) + xr)[:, None],
                (hi.ravel()[flat].astype(np.int64) + xr)[:, None])
    some = functools.reduce(np.logical_or, [hi > lo for lo, hi in zip(los, his, strict=True)])
    kk, rr = np.nonzero(some & live)
    flat = kk * len(row) + rr
    xr = x0[rr]
    lo = np.stack([v.ravel()[flat].astype(np.int64) + xr for v in los], axis=1)
    hi = np.stack([v.ravel()[flat].astype(np.int64) + xr for v in his], axis=1)
    return row[rr], y0[rr] + kk, lo, hi


def _spans_int(big_a, neg_b, num, k, n_left):
    """_spans' bounds in int64 (exact for any coordinates the setup accepts); empty rows come out as
    lo >= hi after the caller's clamping."""
    huge = np.int64(1 << 62)
    lo = hi = None
    for j in range(len(big_a)):
        t = num[j] + neg_b[j] * k  # (rh, n)
        if j < n_left:
            flat = big_a[j] == 0
            t = np.where(flat, np.where(t < 0, -huge, huge), t // np.where(flat, 1, big_a[j]) + 1)
            lo = t if lo is None else np.maximum(lo, t)
        else:
            t = -((-t) // big_a[j])
            hi = t if hi is None else np.minimum(hi, t)
    return lo, hi


def _expand(parts, samples):
    """Runs -> fragments: one per pixel of each run, the sample mask from the per-sample runs."""
    if len(parts) == 1:
        row, y, lo, hi = parts[0]
    else:
        row, y, lo, hi = (np.concatenate([p[i] for p in parts]) for i in range(4))
    if samples == 1:
        start, count = lo[:, 0], hi[:, 0] - lo[:, 0]
    else:
        start = functools.reduce(np.minimum, [lo[:, s] for s in range(samples)])
        stop = functools.reduce(np.maximum, [hi[:, s] for s in range(samples)])
        count = stop - start
    if not len(count):
        return Fragments.empty()
    total = int(count.sum())
    run = np.repeat(np.arange(len(count)), count)  # one repeat, then gathers (each ~3x cheaper)
    x = np.arange(total, dtype=np.int64)
    x += (start - (np.cumsum(count) - count))[run]
    prim = row[run]
    yy = y[run]
    if samples == 1:
        return Fragments(prim, x, yy, np.ones(total, np.uint8))
    lo_f, hi_f = lo[run], hi[run]  # (F, S) rows: one gather each
    mask = np.zeros(total, np.uint8)
    for s in range(samples):
        mask |= ((x >= lo_f[:, s]) & (x < hi_f[:, s])).view(np.uint8) << np.uint8(s)
    keep = np.flatnonzero(mask)
    if len(keep) == total:
        return Fragments(prim, x, yy, mask)
    return Fragments(prim[keep], x[keep], yy[keep], mask[keep])
