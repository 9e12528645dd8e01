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
  window. The range also holds, for each of the eight neighbours q = p + u,
  the picture continued one pixel past q with its slope from q + u to q,
  2 B_c(q) - B_c(q + u), and p's own continued one pixel towards q,
  2 B_c(p) - B_c(p - u): where a surface ends between p and q (a silhouette
  moved) the moved image samples one of the two surfaces nearer its end than
  any sample of B. A moved edge, gradient or highlight lies inside; a changed
  shade, or a dot or line missing from the other image (where the other image
  is smooth, s is small), lies outside. A change that keeps every pixel inside
  but moves a region's sum is netchange.py's to find.
* `offset_map` (`--offset-match`): the larger of
    min over |o| <= N of  max_c |A_c(p) - B_c(p + o)|   and the same B against A,
  a match at one whole-pixel offset for all channels at once: the conformance
  suite's position deviation, strict (a sub-pixel move of a gradient leaves no
  offset that matches).

Bands of rows carry N rows of halo so the result is the same as on the whole image.
"""

from __future__ import annotations

import threading

import numpy as np

from renderer.imagediff import bands
from renderer.imagediff.io import Image

MAX_SHIFT = 16
SHIFT_MODES = ("range", "offset")


def shifted_map(a: Image | bands.Planar, b: Image | bands.Planar, c: bands.Common, n: int, mode: str = "range",
                cut=None, pool=None) -> np.ndarray:
    """(H, W) difference map in the common unit under motion tolerance `mode` (SHIFT_MODES); `cut` (the
    smallest tolerance in the unit, for the range test's shortcut) may be None. With `pool` (an executor)
    a task there takes bands too, each thread the next band no thread has taken: the bands are
    independent, and a pool still busy with other work (the net change) joins in when that is done."""
    out = np.empty((a.height, a.width), dtype=map_dtype(c, mode))
    listed = band_starts(a, c, n, mode)
    starts = iter(listed)
    taking = threading.Lock()

    def take():
        with taking:
            return next(starts, None)

    def run():
        fill_bands(a, b, c, n, mode, cut, take, out)
    there = pool.submit(run) if pool is not None and len(listed) > 1 else None
    run()
    if there is not None:
        there.result()
    return out


def map_dtype(c: bands.Common, mode: str) -> np.dtype:
    """The map's type: float32 eighths of an integer unit for the range test, else the unit's own."""
    return np.dtype(np.float32 if mode == "range" and c.dtype.kind == "u" else c.dtype)


def _shape(mode: str, n: int, c: bands.Common, width: int) -> tuple:
    """(band function, halo rows, rows per band) of a mode."""
    band_fn, cost = (_range_band, 8) if mode == "range" else (_offset_band, (2 * n + 1) ** 2 // 4 + 1)
    # The range's curvature allowance needs second differences at the window's rows: one row more of halo.
    halo = n + 1 if mode == "range" else n
    return band_fn, halo, max(c.rows_per_band(width) // cost, 4 * halo + 1)


def band_starts(a: Image | bands.Planar, c: bands.Common, n: int, mode: str) -> list[int]:
    """The first row of each band of the map, in order."""
    return list(range(0, a.height, _shape(mode, n, c, a.width)[2]))


def fill_bands(a: Image | bands.Planar, b: Image | bands.Planar, c: bands.Common, n: int, mode: str, cut, take,
               out: np.ndarray, finished=None) -> None:
    """Writes into `out` the bands whose first rows `take()` hands out (one of band_starts), until it hands
    None: threads of one process, or processes sharing `out`, each take the next band no other has.
    `finished(y0)`, when given, is told of each band once its rows are all written."""
    band_fn, halo, rows = _shape(mode, n, c, a.width)
    while (y0 := take()) is not None:
        _band(a, b, c, n, mode, cut, band_fn, halo, rows, y0, out)
        if finished is not None:
            finished(y0)


def _band(a: Image | bands.Planar, b: Image | bands.Planar, c: bands.Common, n: int, mode: str, cut, band_fn,
          halo: int, rows: int, y0: int, out: np.ndarray) -> None:
    """The map's rows y0 .. y0 + rows, written into `out`."""
    height, width = a.height, a.width
    y1 = min(height, y0 + rows)
    e0, e1 = max(0, y0 - halo), min(height, y1 + halo)
    extra = {"cut": cut} if mode == "range" else {}
    pa, pb = bands.planes(a, c, e0, e1), bands.planes(b, c, e0, e1)
    s0, s1 = 0, width
    if mode == "range" and c.dtype.kind == "u":
        s0, s1 = _changed_columns(pa, pb, width, n + 2)
        out[y0:y1, :s0] = 0
        out[y0:y1, s1:] = 0
        if s0 >= s1:
            return
        pa = [p if np.isscalar(p) else p[:, s0:s1] for p in pa]
        pb = [p if np.isscalar(p) else p[:, s0:s1] for p in pb]
    out[y0:y1, s0:s1] = band_fn(pa, pb, c, n, e1 - e0, s1 - s0, **extra)[y0 - e0:y1 - e0]


def _changed_columns(pa, pb, width: int, margin: int) -> tuple[int, int]:
    """The columns [s0, s1) of a band (with its halo) that the range test must see: those where A and B
    differ, widened by `margin`. Elsewhere the map is exactly 0 (a pixel equal to the other image's lies
    within every range that holds that image's own sample), and `margin` (the window n, the second
    differences' reach n + 1 and the continued slope's 2 columns) keeps every differing pixel's window,
    allowance box and continuation as they are on the whole band."""
    changed = np.zeros(width, bool)
    for x, y in zip(pa, pb, strict=True):
        if np.isscalar(x) and np.isscalar(y):
            if x != y:
                return 0, width
            continue
        changed |= np.not_equal(x, y).any(axis=0)
    cols = np.flatnonzero(changed)
    if not cols.size:
        return 0, 0
    return max(0, int(cols[0]) - margin), min(width, int(cols[-1]) + 1 + margin)


def _window(p: np.ndarray, n: int, fn) -> np.ndarray:
    """fn (np.minimum or np.maximum) over the (2n+1)^2 window around each pixel, clipped to the plane:
    n passes of the 3x3 window, each separable, each line of three as two overlapping pairs."""
    out = p
    for _ in range(n):
        out = _lines3(_lines3(out, fn, 0), fn, 1)
    return out


def _lines3(p: np.ndarray, fn, axis: int) -> np.ndarray:
    """fn over each sample and its two neighbours along `axis` (one at the ends)."""
    if p.shape[axis] < 2:
        return p.copy()
    out = np.empty_like(p)
    if axis == 0:
        pairs = fn(p[:-1], p[1:])
        fn(pairs[:-1], pairs[1:], out=out[1:-1])
        out[0], out[-1] = pairs[0], pairs[-1]
    else:
        pairs = fn(p[:, :-1], p[:, 1:])
        fn(pairs[:, :-1], pairs[:, 1:], out=out[:, 1:-1])
        out[:, 0], out[:, -1] = pairs[:, 0], pairs[:, -1]
    return out


def _curvature8(p: np.ndarray, n: int, dtype) -> np.ndarray:
    """8 x the interpolation allowance of plane p around each pixel: max |second difference along x| +
    max |along y| over the window (0 on the plane's border), in `dtype` (unsigned with room for 4x p's
    range, or float64)."""
    dtype = np.dtype(dtype)
    if dtype.kind == "u":
        # Signed, of the unsigned dtype's width (room for 4x p's range): one conversion, then ufuncs on one
        # type (mixed types cost numpy a cast per block); the magnitude is read back as `dtype`.
        signed = np.dtype(dtype.str.replace("u", "i"))
        p = p.astype(signed)
    total = None
    for axis in (0, 1):
        d2 = np.zeros(p.shape, dtype)
        if p.shape[axis] >= 3:
            if axis == 0:
                lo_, mid_, hi_, inner = p[:-2], p[1:-1], p[2:], d2[1:-1]
            else:
                lo_, mid_, hi_, inner = p[:, :-2], p[:, 1:-1], p[:, 2:], d2[:, 1:-1]
            if dtype.kind == "u":
                inner = inner.view(signed)
                np.add(lo_, hi_, out=inner)
                inner -= mid_
                inner -= mid_
                np.abs(inner, out=inner)
            else:
                ends = np.add(lo_, hi_, dtype=dtype)
                mid = np.multiply(mid_, 2, dtype=dtype)
                np.maximum(ends, mid, out=inner)
                inner -= np.minimum(ends, mid)
        d2 = _window(d2, n, np.maximum)
        total = d2 if total is None else np.add(total, d2, out=total)
    return total


def _excess(v, lo, hi, dtype: np.dtype) -> np.ndarray:
    """How far v lies outside [lo, hi] (0 inside), unsigned, without wrapping."""
    v, lo = np.broadcast_arrays(np.asarray(v, dtype=dtype), lo)
    below = lo - np.minimum(lo, v)
    above = np.maximum(v, hi)
    above -= hi
    np.maximum(below, above, out=below)
    return below


def _float_outside(v, other, n: int, shape) -> np.ndarray:
    """Float planes: how far v lies outside the widened window range of `other` (0 inside), float64."""
    if np.isscalar(other):
        return np.broadcast_to(bands.absdiff(v, other, np.dtype(np.float64)), shape)
    v = np.broadcast_to(np.asarray(v, dtype=np.float64), shape)
    lo = _window(other, n, np.fmin)  # NaNs in the window do not widen or void the range
    hi = _window(other, n, np.fmax)
    # An infinity matches only the same infinity in the window: near the top of float64 the continued
    # slopes overflow to one, and the curvature allowance too, and neither may excuse it.
    unmatched = ((v == np.inf) & (hi < np.inf)) | ((v == -np.inf) & (lo > -np.inf))
    ext_lo, ext_hi = _extrapolated_plane(other)
    lo3, hi3 = (lo, hi) if n == 1 else (_window(other, 1, np.fmin), _window(other, 1, np.fmax))
    own_lo, own_hi = _own_continued(other, lo3, hi3, None)
    lo, hi = np.fmin(np.fmin(lo, ext_lo), own_lo), np.fmax(np.fmax(hi, ext_hi), own_hi)
    finite = np.where(np.isfinite(other), other, 0.0)
    with np.errstate(invalid="ignore", over="ignore"):
        d = np.where(v < lo, lo - v, 0.0)
        d = np.maximum(d, np.where(v > hi, v - hi, 0.0))
        slack = _curvature8(finite, n, np.float64) * 0.125
        d = np.where(d > slack, d - slack, 0.0)
    # A NaN matches only a NaN at the same pixel; a window of NaNs matches nothing finite.
    d[unmatched] = np.inf
    d[np.isnan(v) & ~np.isnan(other)] = np.inf
    d[np.isnan(lo) & ~np.isnan(v)] = np.inf
    return d


def _own_continued(v, w_lo, w_hi, full) -> tuple[np.ndarray, np.ndarray]:
    """The least and greatest of 2 v(p) - v(p + u) over the neighbours p + u in the plane, from the 3x3
    window's min and max around p (which hold v(p): the window's own term gives v(p), inside the range
    anyway), clipped to [0, full] (full None: a float plane, unclipped): p's picture continued one pixel
    past p with the slope it has from each neighbour."""
    if full is None:
        with np.errstate(invalid="ignore", over="ignore"):
            return 2 * v - w_hi, 2 * v - w_lo
    # Unsigned and without wrapping: w_lo <= v <= w_hi, so v - min(v, w_hi - v) and v + min(full - v, v - w_lo).
    v = np.asarray(v)
    lo = v - np.minimum(v, w_hi - v)
    hi = v + np.minimum(v.dtype.type(full) - v, v - w_lo)
    return lo, hi


def _extrapolated(p: np.ndarray, ry: np.ndarray, rx: np.ndarray, full) -> tuple[np.ndarray, np.ndarray]:
    """At pixels (ry, rx): the least and greatest of 2 p(q) - p(q + u) over the eight neighbours q = r + u
    whose next sample q + u along the same line is in the plane (p's own value where none is), clipped to
    [0, full]: the picture continued one pixel past q with the slope it has from q + u to q."""
    height, width = p.shape
    # 2 v - w fits in int16 for 8-bit samples, in int32 for 16-bit ones (less memory traffic than int64).
    work = np.int16 if p.dtype == np.uint8 else np.int32 if p.dtype == np.uint16 else np.int64
    flat = np.ascontiguousarray(p).ravel().astype(work)
    at = ry * width + rx
    own = flat[at]
    lo, hi = own.copy(), own.copy()
    inside = (ry.min() >= 2 and ry.max() < height - 2 and rx.min() >= 2 and rx.max() < width - 2)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            if not (dy or dx):
                continue
            step = dy * width + dx
            ext = np.take(flat, at + step, mode="clip")
            ext *= 2
            ext -= np.take(flat, at + 2 * step, mode="clip")
            if not inside:
                ok = (ry + 2 * dy >= 0) & (ry + 2 * dy < height) & (rx + 2 * dx >= 0) & (rx + 2 * dx < width)
                ext[~ok] = own[~ok]
            np.minimum(lo, ext, out=lo)
            np.maximum(hi, ext, out=hi)
    top = int(full)
    return np.clip(lo, 0, top).astype(p.dtype), np.clip(hi, 0, top).astype(p.dtype)


def _continuations(height: int, width: int):
    """Per neighbour direction u: slices of the pixels r whose r + 2u is in the plane, of r + u and of
    r + 2u (as (rows, cols) pairs)."""
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            ry = slice(max(0, -2 * dy), height - max(0, 2 * dy))
            rx = slice(max(0, -2 * dx), width - max(0, 2 * dx))
            if not (dy or dx) or ry.start >= ry.stop or rx.start >= rx.stop:
                continue
            yield ((ry, rx), (slice(ry.start + dy, ry.stop + dy), slice(rx.start + dx, rx.stop + dx)),
                   (slice(ry.start + 2 * dy, ry.stop + 2 * dy), slice(rx.start + 2 * dx, rx.stop + 2 * dx)))


def _extrapolated_dense(p: np.ndarray, full) -> tuple[np.ndarray, np.ndarray]:
    """_extrapolated at every pixel of an integer plane, by slices: the same values."""
    work = np.int16 if p.dtype == np.uint8 else np.int32 if p.dtype == np.uint16 else np.int64
    q = p.astype(work)
    lo, hi = q.copy(), q.copy()
    twice = q + q  # 2 v(q), shared by the eight directions
    ext = np.empty_like(q)
    for r, r1, r2 in _continuations(*p.shape):
        part = ext[r]
        np.subtract(twice[r1], q[r2], out=part)
        np.minimum(lo[r], part, out=lo[r])
        np.maximum(hi[r], part, out=hi[r])
    top = int(full)
    np.clip(lo, 0, top, out=lo)
    np.clip(hi, 0, top, out=hi)
    return lo.astype(p.dtype), hi.astype(p.dtype)


def _extrapolated_plane(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """_extrapolated at every pixel of a float plane, unclipped (NaNs do not count)."""
    lo, hi = p.copy(), p.copy()
    with np.errstate(invalid="ignore", over="ignore"):
        for r, r1, r2 in _continuations(*p.shape):
            ext = 2 * p[r1] - p[r2]
            np.fmin(lo[r], ext, out=lo[r])
            np.fmax(hi[r], ext, out=hi[r])
    return lo, hi


def _range_band(pa, pb, c: bands.Common, n: int, rows: int, width: int, cut=None) -> np.ndarray:
    """The range map of one band: float32 in eighths of an integer unit, or float64 for float units.
    `cut`: the largest integer excess that is within every tolerance; at or below it the curvature
    allowance cannot change the verdict, so it is computed only in the box around the pixels above it
    (elsewhere the map holds the plain excess, which is within tolerance too)."""
    shape = (rows, width)
    if c.dtype.kind == "f":
        worst = np.zeros(shape, np.float64)
        for x, y in zip(pa, pb, strict=True):
            np.maximum(worst, _float_outside(x, y, n, shape), out=worst)
            np.maximum(worst, _float_outside(y, x, n, shape), out=worst)
        return worst
    wide = np.dtype(np.uint16) if c.dtype == np.uint8 else np.dtype(np.uint32)
    worst8 = np.zeros(shape, wide)  # 8 x the excess beyond the widened range
    stats = {}

    def window_stats(p, m=n):
        key = (id(p), m)
        if key not in stats:  # a grey image hands the same plane three times
            stats[key] = (_window(p, m, np.minimum), _window(p, m, np.maximum))
        return stats[key]

    curv = {}
    for x, y in zip(pa, pb, strict=True):
        if np.isscalar(x) and np.isscalar(y):
            np.maximum(worst8, wide.type(int(bands.absdiff(x, y, c.dtype).max()) * 8), out=worst8)
            continue
        for v, other in ((x, y), (y, x)):
            if np.isscalar(other):  # a constant window: its range is itself, its curvature 0
                e = np.left_shift(bands.absdiff(v, other, c.dtype), 3, dtype=wide)
                np.maximum(worst8, e, out=worst8)
                continue
            lo, hi = window_stats(other)
            e = np.left_shift(_excess(v, lo, hi, c.dtype), 3, dtype=wide)  # widened and x8 in one pass
            over = e > (0 if cut is None else cut * 8)
            rows_over, cols_over = np.flatnonzero(over.any(axis=1)), np.flatnonzero(over.any(axis=0))
            if rows_over.size:
                # The allowance only where it can change the verdict: the box around those pixels, with the
                # window and the second differences' reach (n + 1) around it.
                r0, r1 = max(0, rows_over[0] - n - 1), min(rows, rows_over[-1] + n + 2)
                c0, c1 = max(0, cols_over[0] - n - 1), min(width, cols_over[-1] + n + 2)
                key = (id(other), r0, r1, c0, c1)
                if key not in curv:
                    curv[key] = _curvature8(other[r0:r1, c0:c1], n, wide)
                s8 = curv[key]
                box = e[r0:r1, c0:c1]
                np.maximum(box, s8, out=box)
                box -= s8
                # (Pixels near the box's edge see a clipped allowance; none of them is over the tolerance,
                # so they stay within it either way.)
                # Beyond the window's samples the picture goes on with its slope: the range that holds it
                # is wider, so it is worked out only where the pixel is still over the tolerance.
                still = box > (0 if cut is None else cut * 8)
                count = int(np.count_nonzero(still))
                if count * 8 > still.size:
                    # Many pixels: slices over the band cost less than gathering each one's neighbours.
                    ext_lo, ext_hi = _extrapolated_dense(other, c.full)
                    lo3, hi3 = window_stats(other, 1)
                    at = (slice(r0, r1), slice(c0, c1))
                    own_lo, own_hi = _own_continued(other[at], lo3[at], hi3[at], c.full)
                    vv = v if np.isscalar(v) else v[at]
                    ext = np.left_shift(_excess(vv, np.minimum(np.minimum(lo[at], ext_lo[at]), own_lo),
                                                np.maximum(np.maximum(hi[at], ext_hi[at]), own_hi),
                                                c.dtype), 3, dtype=wide)
                    np.maximum(ext, s8, out=ext)
                    ext -= s8
                    np.copyto(box, ext, where=still)
                    count = 0
                ry, rx = np.nonzero(still) if count else (None, None)
                if count:
                    ry += r0
                    rx += c0
                    ext_lo, ext_hi = _extrapolated(other, ry, rx, c.full)
                    lo3, hi3 = window_stats(other, 1)
                    own_lo, own_hi = _own_continued(other[ry, rx], lo3[ry, rx], hi3[ry, rx], c.full)
                    vv = v if np.isscalar(v) else v[ry, rx]
                    ext = np.left_shift(_excess(vv, np.minimum(np.minimum(lo[ry, rx], ext_lo), own_lo),
                                                np.maximum(np.maximum(hi[ry, rx], ext_hi), own_hi), c.dtype),
                                        3, dtype=wide)
                    s_at = s8[ry - r0, rx - c0]
                    np.maximum(ext, s_at, out=ext)
                    ext -= s_at
                    e[ry, rx] = ext
            np.maximum(worst8, e, out=worst8)
    out = worst8.astype(np.float32)
    out *= np.float32(0.125)
    return out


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
