"""Interpolation stage: per-primitive plane equations, evaluated at fragments.

Takes a primitive's *unsnapped* window coordinates (x_f, y_f, z_f, 1/w) and its per-vertex varyings;
`setup_*` build float32 planes a(x, y) = a0 + dadx x + dady y once per primitive, `at_samples` /
`at_centers` evaluate them for fragments from rasterize.py, and hand on depth per sample and
perspective-correct varyings per fragment to output.py and the fragment-shader twin.

Vulkan spec (primsrast.adoc, "Barycentric Interpolation"; fragops.adoc, "Depth Test"): smooth varyings
are perspective-correct, i.e. a/w and 1/w vary linearly in screen space and a = (a/w) / (1/w); flat
varyings take the provoking vertex's value; depth z_f varies linearly in screen space (no
perspective correction - that is why it behaves like 1/z of the view depth) and is clamped to the
viewport's [minDepth, maxDepth] before the test. Where a fragment is evaluated is the implementation's
choice within the pixel; lavapipe's (llvmpipe lp_setup_tri.c / lp_state_setup.c / lp_setup_line.c /
lp_bld_interp.c):

* Plane equations are float32, built from the unsnapped vertices in the coordinate system whose origin
  is the first pixel's center (x_f - 0.5): dadx = (da01 dy20 - dy01 da20) / area, dady = (dx01 da20 -
  da01 dx20) / area, a0 = a_v0 - (dadx (x0 - 0.5) + dady (y0 - 0.5)); the vertex order is the one the
  rasterizer used (v1/v2 swapped for negative areas).
* Perspective: each vertex value is premultiplied by its 1/w; the fragment computes w = 1 / (1/w)(x, y)
  and multiplies.
* Without sample shading the fragment shader runs once per pixel with varyings at the pixel center;
  depth is evaluated at every covered sample's location.
* Lines: a = a1 + (da21 dx (x - x1) + da21 dy (y - y1)) / |d|^2 (projection on the segment); with
  multisampling evaluated at (x + 1/2, y + 1/2) of the asked position (lavapipe's half-pixel slip, see
  setup_lines).
* Points: every value is constant (the vertex's).

The order of float operations in lavapipe's JIT code may differ (it may fuse a*b+c); that is a source
of last-bit differences in varyings, hence of at most one output level in the color.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .rasterize import SAMPLE_LOCATIONS


@dataclass
class Planes:
    """a(x, y) = a0 + dadx x + dady y with x, y relative to pixel (0, 0)'s center; (P, K) each."""

    a0: np.ndarray
    dadx: np.ndarray
    dady: np.ndarray
    _columns: tuple | None = field(default=None, repr=False, compare=False)

    def columns(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(K, P) contiguous copies: a fragment gathers one column at a time with a 1-D take, which is
        several times faster than gathering (F, K) rows."""
        if self._columns is None:
            self._columns = tuple(np.ascontiguousarray(v.T) for v in (self.a0, self.dadx, self.dady))
        return self._columns


def _values(window, varyings):
    """Per-vertex quantities to interpolate: [z_f, 1/w, varyings * 1/w] -> (P, k, 2 + C) float32/64."""
    dt = varyings.dtype if varyings.size else np.float32
    oow = window[..., 3:4].astype(dt)
    with np.errstate(invalid="ignore", over="ignore"):
        return np.concatenate([window[..., 2:3].astype(dt), oow, varyings * oow], axis=-1)


def setup_triangles(window: np.ndarray, varyings: np.ndarray, flipped: np.ndarray) -> Planes:
    window = window.copy()
    varyings = varyings.copy()
    window[flipped] = window[flipped][:, [0, 2, 1]]
    varyings[flipped] = varyings[flipped][:, [0, 2, 1]]
    a = _values(window, varyings)
    dt = a.dtype
    x = window[..., 0].astype(dt)
    y = window[..., 1].astype(dt)
    half = dt.type(0.5)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        dx01, dy01 = (x[:, 0] - x[:, 1])[:, None], (y[:, 0] - y[:, 1])[:, None]
        dx20, dy20 = (x[:, 2] - x[:, 0])[:, None], (y[:, 2] - y[:, 0])[:, None]
        oneoverarea = dt.type(1.0) / (dx01 * dy20 - dx20 * dy01)
        da01 = a[:, 0] - a[:, 1]
        da20 = a[:, 2] - a[:, 0]
        dadx = (da01 * dy20 - dy01 * da20) * oneoverarea
        dady = (dx01 * da20 - da01 * dx20) * oneoverarea
        a0 = a[:, 0] - (dadx * (x[:, 0:1] - half) + dady * (y[:, 0:1] - half))
    return Planes(a0, dadx, dady)


def setup_lines(window: np.ndarray, varyings: np.ndarray, samples: int = 1) -> Planes:
    a = _values(window, varyings)
    dt = a.dtype
    # lp_setup_line.c's linear_coef subtracts setup->pixel_offset (0.5) even with multisampling, where
    # llvmpipe's interpolation then adds 0.5 for the pixel center (the triangle setup uses 0 there):
    # at 4x a line's varyings and depth are those of the point half a pixel right and down of where
    # they are asked for. Measured: a red ramp along a line at 4x reads exactly dadx * 0.5 high.
    half = dt.type(0.5 if samples == 1 else 1.0)
    x1, y1 = window[:, 0, 0:1].astype(dt), window[:, 0, 1:2].astype(dt)
    dx = x1 - window[:, 1, 0:1].astype(dt)
    dy = y1 - window[:, 1, 1:2].astype(dt)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        oneoverarea = dt.type(1.0) / (dx * dx + dy * dy)
        da21 = a[:, 0] - a[:, 1]
        dadx = da21 * dx * oneoverarea
        dady = da21 * dy * oneoverarea
        a0 = a[:, 0] - (dadx * (x1 - half) + dady * (y1 - half))
    return Planes(a0, dadx, dady)


def setup_points(window: np.ndarray, varyings: np.ndarray) -> Planes:
    a = _values(window, varyings)[:, 0]
    zero = np.zeros_like(a)
    return Planes(a, zero, zero)


def _column(planes: Planes, k: int, prim, xs, ys):
    """a0 + dadx x + dady y for column k, in that order of float operations (left to right)."""
    a0, dadx, dady = planes.columns()
    return a0[k].take(prim) + dadx[k].take(prim) * xs + dady[k].take(prim) * ys


def at_samples(planes: Planes, prim, x, y, samples: int) -> np.ndarray:
    """(F, S) float32 depth z_f at each sample location of each fragment, clamped to [0, 1]."""
    dt = planes.a0.dtype
    loc = SAMPLE_LOCATIONS[samples] - 0.5
    a0, dadx, dady = (c[0].take(prim) for c in planes.columns())  # gathered once for all samples
    out = np.empty((len(prim), samples), np.float32)
    for s, (ox, oy) in enumerate(loc):
        # x + ox in float64 is exact, and so is its conversion (pixel + k/8); at 1x ox = 0.
        xs = np.asarray(x + ox if ox else x, dt)
        ys = np.asarray(y + oy if oy else y, dt)
        z = a0 + dadx * xs + dady * ys
        out[:, s] = np.clip(z.astype(np.float32, copy=False), 0.0, 1.0)
    return out


def at_centers(planes: Planes, prim, x, y) -> np.ndarray:
    """(F, C) perspective-correct varyings at the pixel centers: (a/w)(x, y) * (1 / (1/w)(x, y))."""
    dt = planes.a0.dtype
    xs = np.asarray(x, dt)
    ys = np.asarray(y, dt)
    k = planes.a0.shape[1]
    out = np.empty((len(prim), k - 2), dt)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = dt.type(1.0) / _column(planes, 1, prim, xs, ys)
        for c in range(2, k):
            out[:, c - 2] = _column(planes, c, prim, xs, ys) * w
    return out
