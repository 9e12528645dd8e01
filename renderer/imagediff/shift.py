"""Tolerating motion: how far each pixel is from what the other image has within N pixels of it.

Takes two images in a common layout and unit (bands.py) and N. Hands on the
(H, W) map the differ judges under `--shift N` or `--offset-match N`, checked
both ways (A against B and B against A), so that an edge that moved passes while
a line or dot that vanished (or appeared) does not:

* range (`--shift`): per channel, how far A_c(p) lies outside
  [min - s, max + s] of B_c over the (2N+1)^2 window around p (clipped to the
  image), the largest over channels and both directions. A sub-pixel move
  samples the picture between the other image's samples: bilinear interpolation
  of the four around the new position stays within their range, and the
  picture itself differs from that interpolation by at most (|f_xx| + |f_yy|)/8
  (the linear-interpolation error over a unit cell), so s is that bound with
  the second derivatives taken as the largest second differences of B_c in the
  window. A moved edge, gradient or highlight lies inside; a changed shade, or
  a dot or line missing from the other image (where the other image is smooth,
  s is small), lies outside.
* `offset_map` (`--offset-match`): the larger of
    min over |o| <= N of  max_c |A_c(p) - B_c(p + o)|   and the same B against A,
  a match at one whole-pixel offset for all channels at once: the conformance
  suite's position deviation, strict (a sub-pixel move of a gradient leaves no
  offset that matches).

Bands of rows carry N rows of halo so the result is the same as on the whole image.
"""

from __future__ import annotations

import numpy as np

from renderer.imagediff import bands
from renderer.imagediff.io import Image

MAX_SHIFT = 16
SHIFT_MODES = ("range", "offset")


def shifted_map(a: Image, b: Image, c: bands.Common, n: int, mode: str = "range") -> np.ndarray:
    """(H, W) difference map in the common unit under motion tolerance `mode` (SHIFT_MODES)."""
    band_fn, cost = (_range_band, 8) if mode == "range" else (_offset_band, (2 * n + 1) ** 2 // 4 + 1)
    # The range's curvature allowance needs second differences at the window's rows: one row more of halo.
    halo = n + 1 if mode == "range" else n
    height, width = a.height, a.width
    out = np.empty((height, width), dtype=np.float32 if mode == "range" and c.dtype.kind == "u" else c.dtype)
    rows = max(c.rows_per_band(width) // cost, 4 * halo + 1)
    for y0 in range(0, height, rows):
        y1 = min(height, y0 + rows)
        e0, e1 = max(0, y0 - halo), min(height, y1 + halo)
        out[y0:y1] = band_fn(bands.planes(a, c, e0, e1), bands.planes(b, c, e0, e1), c, n,
                             e1 - e0, width)[y0 - e0:y1 - e0]
    return out


def _window(p: np.ndarray, n: int, fn) -> np.ndarray:
    """fn (np.minimum or np.maximum) over the (2n+1)^2 window around each pixel, clipped to the plane."""
    rows = p.copy()
    for d in range(1, n + 1):
        fn(rows[d:], p[:-d], out=rows[d:])
        fn(rows[:-d], p[d:], out=rows[:-d])
    out = rows.copy()
    for d in range(1, n + 1):
        fn(out[:, d:], rows[:, :-d], out=out[:, d:])
        fn(out[:, :-d], rows[:, d:], out=out[:, :-d])
    return out


def _curvature(p: np.ndarray, n: int, wide) -> np.ndarray:
    """The interpolation allowance of plane p around each pixel: (max |second difference along x| + max
    |along y|) over the window, / 8; in `wide` (a signed dtype holding 4x p's range, or float64)."""
    q = p.astype(wide)
    dxx = np.zeros_like(q)
    dyy = np.zeros_like(q)
    dxx[:, 1:-1] = np.abs(q[:, 2:] - 2 * q[:, 1:-1] + q[:, :-2])
    dyy[1:-1] = np.abs(q[2:] - 2 * q[1:-1] + q[:-2])
    total = _window(dxx, n, np.maximum).astype(np.float64 if wide == np.float64 else np.float32)
    total += _window(dyy, n, np.maximum)
    total *= 0.125
    return total


def _outside(v, other, n: int, dtype: np.dtype, shape) -> np.ndarray:
    """How far plane `v` lies outside the window range of plane `other`, less the curvature allowance
    (0 inside), in the unit: float32 for integer units (eighths of a unit are exact), else float64."""
    if np.isscalar(other):
        d = bands.absdiff(v, other, dtype)
        return d.astype(np.float32) if dtype.kind == "u" else d
    if dtype.kind == "u":
        v = np.broadcast_to(np.asarray(v, dtype=dtype), shape)
        lo = _window(other, n, np.minimum)
        hi = _window(other, n, np.maximum)
        below = lo - np.minimum(lo, v)  # max(0, lo - v) without wrapping
        above = np.maximum(v, hi)
        above -= hi
        np.maximum(below, above, out=below)
        d = below.astype(np.float32)
        d -= _curvature(other, n, np.int16 if dtype == np.uint8 else np.int32)
        np.maximum(d, 0.0, out=d)
        return d
    v = np.broadcast_to(np.asarray(v, dtype=np.float64), shape)
    lo = _window(other, n, np.fmin)  # NaNs in the window do not widen or void the range
    hi = _window(other, n, np.fmax)
    with np.errstate(invalid="ignore", over="ignore"):
        d = np.where(v < lo, lo - v, 0.0)
        d = np.maximum(d, np.where(v > hi, v - hi, 0.0))
        slack = _curvature(np.where(np.isfinite(other), other, 0.0), n, np.float64)
        d = np.where(d > slack, d - slack, 0.0)
    # A NaN matches only a NaN at the same pixel; a window of NaNs matches nothing finite.
    d[np.isnan(v) & ~np.isnan(other)] = np.inf
    d[np.isnan(lo) & ~np.isnan(v)] = np.inf
    return d


def _range_band(pa, pb, c: bands.Common, n: int, rows: int, width: int) -> np.ndarray:
    worst = np.zeros((rows, width), dtype=np.float32 if c.dtype.kind == "u" else np.float64)
    for x, y in zip(pa, pb, strict=True):
        if np.isscalar(x) and np.isscalar(y):
            np.maximum(worst, float(bands.absdiff(x, y, c.dtype).max()), out=worst)
            continue
        np.maximum(worst, _outside(x, y, n, c.dtype, (rows, width)), out=worst)
        np.maximum(worst, _outside(y, x, n, c.dtype, (rows, width)), out=worst)
    return worst


def _offset_band(pa, pb, c: bands.Common, n: int, rows: int, width: int) -> np.ndarray:
    worst = np.inf if c.dtype.kind == "f" else np.iinfo(c.dtype).max
    m_ab = np.full((rows, width), worst, dtype=c.dtype)
    m_ba = np.full((rows, width), worst, dtype=c.dtype)
    for dy in range(-n, n + 1):
        for dx in range(-n, n + 1):
            # p runs over the rows/cols where p and p + o are both inside the band.
            py = slice(max(0, -dy), rows - max(0, dy))
            px = slice(max(0, -dx), width - max(0, dx))
            qy = slice(max(0, dy), rows - max(0, -dy))
            qx = slice(max(0, dx), width - max(0, -dx))
            if py.start >= py.stop or px.start >= px.stop:
                continue
            sa = [p if np.isscalar(p) else p[py, px] for p in pa]
            sb = [p if np.isscalar(p) else p[qy, qx] for p in pb]
            d, _ = bands.pixel_max(sa, sb, c.dtype)
            np.minimum(m_ab[py, px], d, out=m_ab[py, px])
            np.minimum(m_ba[qy, qx], d, out=m_ba[qy, qx])
    np.maximum(m_ab, m_ba, out=m_ab)
    return m_ab
