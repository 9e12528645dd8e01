"""Interpolation stage: per-primitive plane equations, evaluated at fragments.

Takes a primitive's *unsnapped* window coordinates (x_f, y_f, z_f, 1/w) and its per-vertex varyings;
`setup_*` build float32 planes a(X, Y) = a0 + dadx X + dady Y once per primitive, `at_samples` /
`at_centers` evaluate them for fragments from rasterize.py, and hand on depth per sample and
perspective-correct varyings per fragment to depth.py and the fragment-shader twin.

Vulkan spec (primsrast.adoc, "Barycentric Interpolation"; fragops.adoc, "Depth Test"): smooth varyings
are perspective-correct, i.e. a/w and 1/w vary linearly in screen space and a = (a/w) / (1/w); flat
varyings take the provoking vertex's value; depth z_f varies linearly in screen space (no
perspective correction - that is why it behaves like 1/z of the view depth) and is clamped to the
viewport's [minDepth, maxDepth] before the test. Where a fragment is evaluated is the implementation's
choice within the pixel; lavapipe's (llvmpipe lp_setup_tri.c / lp_state_setup.c / lp_setup_line.c /
lp_bld_interp.c):

* Plane equations are float32, built from the unsnapped vertices in the vertex order the rasterizer used
  (v1/v2 swapped for negative areas), by lp_state_setup.c's generated setup function (init_args,
  calc_coef4), each step a separately rounded float32 LLVM fsub/fmul/fdiv (gallivm sets no fast-math
  or contract flags, and LLVM's default fusion contracts only llvm.fmuladd):
  ooa = 1 / (dx01 dy20 - dy01 dx20); the four edge terms are scaled by ooa *first*
  (dy20_ooa = dy20 ooa, ...); dadx = da01 dy20_ooa - da20 dy01_ooa, dady = da20 dx01_ooa - da01
  dx20_ooa; a0 = a_v0 - (dadx x0_center + dady y0_center) with x0_center = x0 - pixel_center, where
  pixel_center is 0.5 at 1x and 0 with multisampling (the origin is then the framebuffer corner).
* Fragments (lp_bld_interp.c interp_attrib_linear, attribs_update_simple): a = fmuladd(dady, Y,
  fmuladd(dadx, X, a0)), two fused multiply-adds on this FMA3 host, with X, Y the pixel's integer
  coordinates at 1x; with multisampling X = x + 0.5 for varyings (pixel center) and x + the sample
  position for depth (lp_state_fs.c re-interpolates z at each sample for the test).
* Perspective: each vertex value is premultiplied by its 1/w in the setup; the fragment computes
  w = 1 / (1/w)(X, Y) (lp_build_rcp is an IEEE division, not rcpps) and multiplies.
* Without sample shading the fragment shader runs once per pixel; depth is evaluated at every covered
  sample's location. The renderer's shaders read their smooth varyings (but uv) at the centroid with
  multisampling, each divided by a constant 1.0 read there too (`at_centroids`, renderer/interfaces.py
  CENTROID_ONE); others, and everything at 1x, at the pixel center (`at_centers`).
* Lines (lp_setup_line.c, plain C): a = a1 + (da21 dx (x - x1) + da21 dy (y - y1)) / |d|^2 (projection
  on the segment), a0 at the first pixel's center even with multisampling, where the fragment code
  still adds 0.5 (lavapipe's half-pixel slip, see setup_lines). Fragments evaluate as for triangles.
* Points: every value is constant (the vertex's).

Measured against lavapipe's captures (renderer compare) on all 12 demo scenes, 1x and 4x, clipped
triangles included: depth bit-identical at every pixel both sides cover, and every perspective-correct
varying too wherever the vertex values agree (all but some Gouraud vertex colors, whose per-vertex
lighting is not bit-exact: see shaders.py). The float64 emulation of the fused multiply-add (_fma)
rounds twice; see there why that cannot be told from one rounding here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .rasterize import SAMPLE_LOCATIONS


@dataclass
class Planes:
    """a = a0 + dadx X + dady Y per primitive, (P, K) each, in llvmpipe's coordinates: at 1x X, Y are the
    pixel's integer coordinates (the planes' origin is pixel (0, 0)'s center); with multisampling X is
    x + the sample's position, or x + 0.5 for the pixel center (the triangle planes' origin is then
    the framebuffer corner; a line's stays at the first pixel's center: lavapipe's half-pixel slip)."""

    a0: np.ndarray
    dadx: np.ndarray
    dady: np.ndarray
    samples: int = 1
    _columns: tuple | None = field(default=None, repr=False, compare=False)

    def columns(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(K, P) contiguous copies: a fragment gathers one column at a time with a 1-D take, which is
        several times faster than gathering (F, K) rows."""
        if self._columns is None:
            self._columns = tuple(_rows(v) for v in (self.a0, self.dadx, self.dady))
        return self._columns


def _rows(a: np.ndarray, block: int = 1024) -> np.ndarray:
    """(P, ...) -> (..., P) contiguous: one row per quantity. Copied a block of P at a time, whose source
    stays in cache while each of its rows is written (a few times faster than one strided copy)."""
    n = a.shape[0]
    moved = np.moveaxis(a, 0, -1)
    if moved.flags.c_contiguous:
        return moved
    out = np.empty(moved.shape, a.dtype)
    for p0 in range(0, n, block):
        out[..., p0:p0 + block] = moved[..., p0:p0 + block]
    return out


def _values(window, varyings):
    """Per-vertex quantities to interpolate: [z_f, 1/w, varyings * 1/w] -> (P, k, 2 + C) float32/64."""
    dt = varyings.dtype if varyings.size else np.float32
    oow = window[..., 3:4].astype(dt)
    with np.errstate(invalid="ignore", over="ignore"):
        return np.concatenate([window[..., 2:3].astype(dt), oow, varyings * oow], axis=-1)


def setup_triangles(window: np.ndarray, varyings: np.ndarray, flipped: np.ndarray, samples: int = 1) -> Planes:
    """lp_state_setup.c init_args + calc_coef4, operation for operation (each a separately rounded
    float32 LLVM fsub / fmul / fdiv; nothing here is fused: gallivm emits no contract flags, and LLVM's
    default fusion only contracts llvm.fmuladd).

    Computed per quantity: the values are transposed once to (vertex, K, P) rows, v1 and v2 swapped by a
    select where `flipped`, and the planes come out as (K, P) rows (Planes holds their (P, K) transposes),
    which columns() then hands on without a copy."""
    # The inputs as (P, 3, .) views of (3, ., P) rows (one blocked transpose each): _values' products and
    # its concatenation then run along P (numpy keeps its inputs' memory order), and hand on (3, K, P) rows.
    window_rows = _rows(window)  # (3, 4, P)
    a = _values(np.moveaxis(window_rows, -1, 0), np.moveaxis(_rows(varyings), -1, 0))
    dt = a.dtype
    rows = _rows(a)  # (3, K, P), no copy
    a_v0, a_v2 = rows[0], rows[2]
    a_v1 = np.where(flipped, rows[2], rows[1])
    np.copyto(a_v2, rows[1], where=flipped)  # v2 := v1 where flipped; rows[1] is scratch from here on
    scratch = rows[1]
    xy = window_rows[:, :2].astype(dt)  # (3, 2, P)
    x0, y0 = xy[0, 0], xy[0, 1]
    x1 = np.where(flipped, xy[2, 0], xy[1, 0])
    y1 = np.where(flipped, xy[2, 1], xy[1, 1])
    x2 = np.where(flipped, xy[1, 0], xy[2, 0])
    y2 = np.where(flipped, xy[1, 1], xy[2, 1])
    # pixel_center: 0.5 without multisampling (half-pixel centers), else 0 (the plane's origin is then
    # the framebuffer corner and the fragment code adds the sample or center position).
    origin = dt.type(0.5 if samples == 1 else 0.0)
    # In place where an input is not needed again: each (K, P) temporary is fresh memory from the OS.
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        x0_center, y0_center = x0 - origin, y0 - origin
        dx01, dy01 = x0 - x1, y0 - y1
        dx20, dy20 = x2 - x0, y2 - y0
        ooa = dt.type(1.0) / (dx01 * dy20 - dy01 * dx20)  # e - f, e = dx01 dy20, f = dy01 dx20
        dy20_ooa, dy01_ooa = dy20 * ooa, dy01 * ooa
        dx20_ooa, dx01_ooa = dx20 * ooa, dx01 * ooa
        da01 = np.subtract(a_v0, a_v1, out=scratch)
        da20 = np.subtract(a_v2, a_v0, out=a_v2)
        product = a_v1  # scratch too
        dadx = da01 * dy20_ooa
        dadx -= np.multiply(da20, dy01_ooa, out=product)
        dady = da20 * dx01_ooa
        dady -= np.multiply(da01, dx20_ooa, out=product)
        a0 = dadx * x0_center
        a0 += np.multiply(dady, y0_center, out=product)
        a0 = np.subtract(a_v0, a0, out=a0)
    return Planes(a0.T, dadx.T, dady.T, samples)


def setup_lines(window: np.ndarray, varyings: np.ndarray, samples: int = 1, slip: bool = True) -> Planes:
    """lp_setup_line.c linear_coef / perspective_coef (plain C float arithmetic): dadx = da21 dx / |d|^2,
    a0 = a1 - (dadx (x1 - 0.5) + dady (y1 - 0.5)). The 0.5 is setup->pixel_offset, which 22.3 and 25.0
    subtract even with multisampling, where the fragment code then evaluates at x + 0.5 (the triangle
    setup uses an origin of 0 there): at 4x a line's varyings and depth are those of the point half a
    pixel right and down of where they are asked for (`slip`, rules.RuleSet.msaa_line_plane_slip).
    Measured: a red ramp along a line at 4x reads exactly dadx * 0.5 high on 22.3 and 25.0; on 26.1
    the multisampled planes have origin 0 (no slip), every 4x sweep line exact that way."""
    a = _values(window, varyings)
    dt = a.dtype
    half = dt.type(0.5) if samples == 1 or slip else dt.type(0.0)
    x1, y1 = window[:, 0, 0:1].astype(dt), window[:, 0, 1:2].astype(dt)
    dx = x1 - window[:, 1, 0:1].astype(dt)
    dy = y1 - window[:, 1, 1:2].astype(dt)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        oneoverarea = dt.type(1.0) / (dx * dx + dy * dy)
        da21 = a[:, 0] - a[:, 1]
        dadx = da21 * dx * oneoverarea
        dady = da21 * dy * oneoverarea
        a0 = a[:, 0] - (dadx * (x1 - half) + dady * (y1 - half))
    return Planes(a0, dadx, dady, samples)


def setup_points(window: np.ndarray, varyings: np.ndarray, samples: int = 1) -> Planes:
    a = _values(window, varyings)[:, 0]
    zero = np.zeros_like(a)
    return Planes(a, zero, zero, samples)


def _fma(a, b, c):
    """float32 fma(a, b, c) for float32 a, b, c: the product is exact in float64, the float64 sum rounds
    once more before the float32 rounding. That double rounding differs from one true FMA rounding only
    when the float64 sum lands exactly on a float32 halfway point while the exact sum does not - with
    29 extra bits, roughly once in 2^28 evaluations (not observed in any measured scene)."""
    return (a.astype(np.float64) * b + c).astype(np.float32)


def _evaluate(a0, dadx, dady, xs, ys):
    """lp_bld_interp.c interp_attrib_linear: a = fmuladd(dady, Y, fmuladd(dadx, X, a0)); llvm.fmuladd is
    one fused multiply-add on this host (FMA3)."""
    if a0.dtype == np.float32:
        with np.errstate(invalid="ignore", over="ignore"):
            return _fma(dady, ys, _fma(dadx, xs, a0))
    return a0 + dadx * xs + dady * ys  # fp64 twins: plain float64 arithmetic


class _Gather:
    """The planes at the fragments (`prim`: their rows, as rasterize hands them on), column by column:
    _evaluate's fmuladd(dady, Y, fmuladd(dadx, X, a0)) with the same roundings (float32) or the same
    float64 sum (fp64 twins). Each column is gathered with a 1-D take (mode "clip" for valid rows: "raise"
    would buffer the output) into scratch reused across columns - arrays this large would each be fresh
    pages from the OS, a good part of the arithmetic's cost."""

    def __init__(self, planes: Planes, prim, xs, ys):
        self.columns, self.prim, self.xs, self.ys = planes.columns(), prim, xs, ys
        self.dt = planes.a0.dtype
        self.g = np.empty(len(prim), self.dt)
        self.t = np.empty(len(prim), np.float64)
        self.inner = np.empty(len(prim), np.float32) if self.dt == np.float32 else None

    def __call__(self, k: int, out: np.ndarray | None = None) -> np.ndarray:
        """The column's values, in `out` (a new array if None; else g, the scratch, when out is g)."""
        a0, dadx, dady = self.columns
        g, t, prim = self.g, self.t, self.prim
        with np.errstate(invalid="ignore", over="ignore"):
            np.multiply(dadx[k].take(prim, out=g, mode="clip"), self.xs, out=t)
            t += a0[k].take(prim, out=g, mode="clip")
            if self.inner is not None:
                np.copyto(self.inner, t, casting="same_kind")  # the first fused multiply-add's rounding
                np.multiply(dady[k].take(prim, out=g, mode="clip"), self.ys, out=t)
                t += self.inner
            else:  # fp64 twins: plain float64 arithmetic, a0 + dadx X + dady Y
                t += np.multiply(dady[k].take(prim, out=g, mode="clip"), self.ys)
        out = np.empty(len(prim), self.dt) if out is None else out
        np.copyto(out, t, casting="same_kind")
        return out


def _offsets(planes: Planes, samples: int) -> np.ndarray:
    """(S, 2) positions added to the integer pixel for depth: the sample positions with multisampling."""
    if planes.samples == 1:
        return np.zeros((samples, 2))
    return SAMPLE_LOCATIONS[samples]


def at_samples(planes: Planes, prim, x, y, samples: int) -> np.ndarray:
    """(F, S) float32 depth z_f at each sample location of each fragment, clamped to [0, 1]
    (lp_state_fs.c: with multisampling depth is interpolated at each sample position for the test)."""
    out = np.empty((len(prim), samples), np.float32)
    # x + ox in float64 is exact (pixel + k/8), as is its use in the fused product.
    xf, yf = np.asarray(x, np.float64), np.asarray(y, np.float64)
    if samples == 1 and planes.samples == 1:
        gather = _Gather(planes, prim, xf, yf)
        z = gather(0, gather.g)
        np.clip(z.astype(np.float32, copy=False), 0.0, 1.0, out=out[:, 0])
        return out
    a0, dadx, dady = (c[0].take(prim) for c in planes.columns())  # gathered once for all samples
    for s, (ox, oy) in enumerate(_offsets(planes, samples)):
        z = _evaluate(a0, dadx, dady, xf + ox, yf + oy)
        out[:, s] = np.clip(z.astype(np.float32, copy=False), 0.0, 1.0)
    return out


def at_centers(planes: Planes, prim, x, y) -> np.ndarray:
    """(F, C) perspective-correct varyings at the pixel centers: (a/w)(x, y) * (1 / (1/w)(x, y))
    (lp_bld_interp.c: lp_build_rcp is an IEEE division, then one multiply). The result is a transposed
    (C, F) array: each varying component is contiguous, as the fragment twin reads them."""
    dt = planes.a0.dtype
    xs, ys = np.asarray(x, np.float64), np.asarray(y, np.float64)
    if planes.samples > 1 or np.asarray(x).dtype.kind not in "iu" or np.asarray(y).dtype.kind not in "iu":
        center = 0.5 if planes.samples > 1 else 0.0  # + 0.0 changes no integer pixel's value: skipped then
        xs, ys = xs + center, ys + center
    k = planes.a0.shape[1]
    out = np.empty((k - 2, len(prim)), dt)
    gather = _Gather(planes, prim, xs, ys)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = gather(1)
        np.divide(dt.type(1.0), w, out=w)
        for c in range(2, k):
            np.multiply(gather(c, gather.g), w, out=out[c - 2])
    return out.T


def centroid_offsets(passed: np.ndarray, samples: int) -> np.ndarray:
    """(F, 2) float64 positions in the pixel where each fragment's centroid varyings are read, from its
    (F,) bit mask of samples that passed the early depth test (lp_bld_interp.c calc_centroid_offsets):
    the pixel centre where every sample passed, else the position of the lowest-numbered one that did."""
    return _centroid_table(samples)[np.asarray(passed, np.int64)]


def _centroid_table(samples: int) -> np.ndarray:
    """(2^samples, 2): centroid_offsets of every mask."""
    table = np.full((1 << samples, 2), 0.5)
    for mask in range(1, (1 << samples) - 1):
        lowest = (mask & -mask).bit_length() - 1
        table[mask] = SAMPLE_LOCATIONS[samples][lowest]
    return table


def at_centroids(planes: Planes, prim, x, y, offsets: np.ndarray, w_at_center: bool = True) -> np.ndarray:
    """(F, C) smooth varyings read at each fragment's centroid (`offsets`, centroid_offsets) as the shaders
    read them (renderer/interfaces.py CENTROID_ONE): lavapipe reads the numerator (a/w)(X, Y) at the
    centroid and multiplies by w = 1 / (1/w) read at the pixel centre (`w_at_center`; rules.RuleSet
    centroid_w_at_center), so does the constant 1.0, whose plane is the 1/w plane itself; the fragment
    stage divides the one by the other (an IEEE float32 division), which cancels that w up to rounding."""
    dt = planes.a0.dtype
    xs = np.asarray(x, np.float64) + offsets[:, 0]
    ys = np.asarray(y, np.float64) + offsets[:, 1]
    k = planes.a0.shape[1]
    out = np.empty((k - 2, len(prim)), dt)
    gather = _Gather(planes, prim, xs, ys)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        one = gather(1)  # (1/w) at the centroid: the numerator of the constant 1.0
        if w_at_center:
            w = _Gather(planes, prim, np.asarray(x, np.float64) + 0.5, np.asarray(y, np.float64) + 0.5)(1)
        else:
            w = one.copy()
        np.divide(dt.type(1.0), w, out=w)
        np.multiply(one, w, out=one)
        for c in range(2, k):
            np.multiply(gather(c, gather.g), w, out=out[c - 2])
            np.divide(out[c - 2], one, out=out[c - 2])
    return out.T
