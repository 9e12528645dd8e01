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
* Lines: a = a1 + (da21 dx (x - x1) + da21 dy (y - y1)) / |d|^2 (projection on the segment).
* Points: every value is constant (the vertex's).

The order of float operations in lavapipe's JIT code may differ (it may fuse a*b+c); that is a source
of last-bit differences in varyings, hence of at most one output level in the color.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .rasterize import SAMPLE_LOCATIONS


@dataclass
class Planes:
    """a(x, y) = a0 + dadx x + dady y with x, y relative to pixel (0, 0)'s center; (P, K) each."""

    a0: np.ndarray
    dadx: np.ndarray
    dady: np.ndarray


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


def setup_lines(window: np.ndarray, varyings: np.ndarray) -> Planes:
    a = _values(window, varyings)
    dt = a.dtype
    half = dt.type(0.5)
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


def _eval(planes: Planes, prim, x, y, cols=slice(None)):
    dt = planes.a0.dtype
    xs = np.asarray(x, dt)[:, None]
    ys = np.asarray(y, dt)[:, None]
    return planes.a0[prim, cols] + planes.dadx[prim, cols] * xs + planes.dady[prim, cols] * ys


def at_samples(planes: Planes, prim, x, y, samples: int) -> np.ndarray:
    """(F, S) float32 depth z_f at each sample location of each fragment, clamped to [0, 1]."""
    loc = SAMPLE_LOCATIONS[samples] - 0.5
    out = np.empty((len(prim), samples), np.float32)
    for s, (ox, oy) in enumerate(loc):
        z = _eval(planes, prim, x + ox, y + oy, slice(0, 1))[:, 0]
        out[:, s] = np.clip(z.astype(np.float32), 0.0, 1.0)
    return out


def at_centers(planes: Planes, prim, x, y) -> np.ndarray:
    """(F, C) perspective-correct varyings at the pixel centers: (a/w)(x, y) * (1 / (1/w)(x, y))."""
    v = _eval(planes, prim, x, y)
    dt = v.dtype
    with np.errstate(divide="ignore", invalid="ignore"):
        w = dt.type(1.0) / v[:, 1:2]
        return v[:, 2:] * w
