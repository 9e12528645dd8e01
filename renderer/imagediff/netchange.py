"""Tolerating motion, the second test: a move carries the picture across a tile, it does not add to it.

Takes two images in a common layout and unit (bands.py), N (`--shift N`), the
threshold in the unit and the ignored pixels. Hands on an (H, W) boolean map of
the pixels that lie in a tile whose net change no move of at most N pixels
explains; the differ counts those of them whose plain difference is over the
threshold as bad, whatever the window range test (shift.py) says.

Why: the range test lets every pixel find its own move, so a change that
keeps each pixel between its neighbours passes — a highlight made a little
wider brightens every pixel of its flanks by a few levels, each of which a
small move would give. A move is one displacement for the whole
neighbourhood, and it conserves what it moves: over a tile T, the sum of B
is the sum of A over T moved by the displacement d, which differs from the
sum over T only by what crosses T's border. For a whole-pixel d that is
exactly the sum over T + d; a sub-pixel d samples between, and an edge (a
half-plane) moved by d covers a set of samples between those covered at the
whole-pixel offsets around d, so its sum lies between theirs. So, per
channel and both ways:

    sum_T B - sum_T A  must lie within  [min, max] over |o| <= N of (sum_{T+o} A - sum_T A)

widened by two allowances worked out for the tile:

* aliasing: a feature narrower than a pixel (a crack, a thin line, a dot)
  is sampled at some pixels and missed at others, so moving it can add or
  remove a whole sample; the allowance is the sum over T of how far each
  pixel of A and of B lies outside the range of its eight neighbours (what an
  isolated sample carries; 0 on smooth shading and on edges);
* rounding and noise: each stored sample is the picture rounded to the unit
  (error within +-1/2) plus what the threshold t tolerates (within +-t);
  taken as independent and uniform over the 2|T| samples of the sum, their
  sum has standard deviation sqrt(|T| (1/6 + t^2/3)), and the allowance is
  SIGMAS of those.

A shading change of a few levels, all one way over a region (a material, a
light, a highlight's width) moves the sum by far more; a move of a
highlight brightens one side and darkens the other, and its net change is
what crosses the border. Tiles are TILE x TILE pixels in four tilings offset
by half a tile, so every region lies whole in some tile; a tile that reaches
past the image (by N) or holds an ignored pixel is not tested.
"""

from __future__ import annotations

import math

import numpy as np

from renderer.imagediff import bands
from renderer.imagediff.io import Image

TILE = 32
SIGMAS = 6.0


def unexplained(a: Image, b: Image, c: bands.Common, n: int, threshold: float,
                ignored: np.ndarray | None = None) -> np.ndarray:
    """(H, W) bool: pixels in a tile whose net change no move of at most n pixels explains.
    `threshold` is in the common unit."""
    height, width = a.height, a.width
    out = np.zeros((height, width), dtype=bool)
    if height < TILE + 2 * n or width < TILE + 2 * n:
        return out
    pa, pb = bands.planes(a, c, 0, height), bands.planes(b, c, 0, height)
    noise = SIGMAS * math.sqrt(TILE * TILE * (1.0 / 6.0 + threshold * threshold / 3.0))
    acc = np.float64 if c.dtype.kind == "f" else np.int64
    seen = set()
    for x, y in zip(pa, pb, strict=True):
        if np.isscalar(x) and np.isscalar(y):
            continue  # two constant planes (opaque alphas): nothing moves
        if (id(x), id(y)) in seen:  # a grey image hands the same plane three times
            continue
        seen.add((id(x), id(y)))
        xs = np.broadcast_to(np.asarray(x, dtype=c.dtype), (height, width))
        ys = np.broadcast_to(np.asarray(y, dtype=c.dtype), (height, width))
        if c.dtype.kind == "f" and not (np.isfinite(xs).all() and np.isfinite(ys).all()):
            continue  # sums of infinities say nothing; the range test judges those pixels
        for half_y in (0, TILE // 2):
            for half_x in (0, TILE // 2):
                _tiling(xs, ys, n, half_y, half_x, noise, acc, ignored, out)
    return out


def _tiling(xs, ys, n, half_y, half_x, noise, acc, ignored, out) -> None:
    height, width = xs.shape
    y_starts = np.arange(half_y, height - TILE + 1, TILE)
    x_starts = np.arange(half_x, width - TILE + 1, TILE)
    y_starts = y_starts[(y_starts >= n) & (y_starts + TILE + n <= height)]
    x_starts = x_starts[(x_starts >= n) & (x_starts + TILE + n <= width)]
    if not (y_starts.size and x_starts.size):
        return
    for ty in y_starts:
        rows = slice(ty - n, ty + TILE + n)
        sums_a = _moved_sums(xs[rows], n, x_starts, acc)  # (2n+1, 2n+1, tiles)
        sums_b = _moved_sums(ys[rows], n, x_starts, acc)
        a0, b0 = sums_a[n, n], sums_b[n, n]
        outside = np.maximum(_beyond(b0, sums_a), _beyond(a0, sums_b))
        suspect = outside > noise
        if not suspect.any():
            continue
        for k in np.flatnonzero(suspect):
            tx = x_starts[k]
            tile = (slice(ty, ty + TILE), slice(tx, tx + TILE))
            if ignored is not None and ignored[ty - n:ty + TILE + n, tx - n:tx + TILE + n].any():
                continue
            aliasing = (_isolated(xs, ty, tx, acc) + _isolated(ys, ty, tx, acc)
                        + _steps(xs, ys, ty, tx, n) + _steps(ys, xs, ty, tx, n))
            if outside[k] > noise + aliasing:
                out[tile] = True


def _moved_sums(rows: np.ndarray, n: int, x_starts: np.ndarray, acc) -> np.ndarray:
    """Sums over each tile (at x_starts, rows n:n+TILE of `rows`) moved by every offset |o| <= n."""
    col = np.zeros((rows.shape[0] + 1, rows.shape[1]), dtype=acc)
    np.cumsum(rows, axis=0, dtype=acc, out=col[1:])
    out = np.empty((2 * n + 1, 2 * n + 1, x_starts.size), dtype=acc)
    for dy in range(-n, n + 1):
        band = col[n + dy + TILE] - col[n + dy]  # each column summed over the moved tile's rows
        line = np.zeros(band.size + 1, dtype=acc)
        np.cumsum(band, out=line[1:])
        for dx in range(-n, n + 1):
            out[dy + n, dx + n] = line[x_starts + dx + TILE] - line[x_starts + dx]
    return out


def _beyond(value: np.ndarray, moved: np.ndarray) -> np.ndarray:
    """How far each tile's `value` lies outside [min, max] of its moved sums (0 inside), float64."""
    flat = moved.reshape(-1, moved.shape[-1])
    lo, hi = flat.min(axis=0), flat.max(axis=0)
    return np.maximum(np.maximum(lo - value, value - hi), 0).astype(np.float64)


def _isolated(p: np.ndarray, ty: int, tx: int, acc) -> float:
    """Sum over the tile at (ty, tx) of how far each pixel lies outside the range of its eight neighbours
    (neighbours outside the image left out)."""
    height, width = p.shape
    y0, y1, x0, x1 = max(0, ty - 1), min(height, ty + TILE + 1), max(0, tx - 1), min(width, tx + TILE + 1)
    q = p[y0:y1, x0:x1].astype(np.float64 if acc is np.float64 else np.int64)
    cy, cx = ty - y0, tx - x0
    centre = q[cy:cy + TILE, cx:cx + TILE]
    lo = np.full(centre.shape, np.inf)
    hi = np.full(centre.shape, -np.inf)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            if not (dy or dx):
                continue
            ys0, xs0 = cy + dy, cx + dx
            # Clip the neighbour view to q; pixels whose neighbour lies outside keep the others.
            r0, r1 = max(0, -ys0), TILE - max(0, ys0 + TILE - q.shape[0])
            c0, c1 = max(0, -xs0), TILE - max(0, xs0 + TILE - q.shape[1])
            nb = q[ys0 + r0:ys0 + r1, xs0 + c0:xs0 + c1]
            np.minimum(lo[r0:r1, c0:c1], nb, out=lo[r0:r1, c0:c1])
            np.maximum(hi[r0:r1, c0:c1], nb, out=hi[r0:r1, c0:c1])
    excess = np.maximum(np.maximum(centre - hi, lo - centre), 0)
    return float(excess.sum())


def _steps(p: np.ndarray, q: np.ndarray, ty: int, tx: int, n: int) -> float:
    """Sum over the tile at (ty, tx) of how much more each pixel changed from p to q than a move of n
    pixels of p's local slope gives: n x (|central difference along x| + |along y|) / 2 (0 on the border)."""
    height, width = p.shape
    y0, y1, x0, x1 = max(0, ty - 1), min(height, ty + TILE + 1), max(0, tx - 1), min(width, tx + TILE + 1)
    w = p[y0:y1, x0:x1].astype(np.float64)
    cy, cx = ty - y0, tx - x0
    centre = w[cy:cy + TILE, cx:cx + TILE]
    slope = np.zeros(centre.shape)
    if 0 < cy and cy + TILE < w.shape[0]:
        slope += np.abs(w[cy + 1:cy + TILE + 1, cx:cx + TILE] - w[cy - 1:cy + TILE - 1, cx:cx + TILE])
    if 0 < cx and cx + TILE < w.shape[1]:
        slope += np.abs(w[cy:cy + TILE, cx + 1:cx + TILE + 1] - w[cy:cy + TILE, cx - 1:cx + TILE - 1])
    change = np.abs(q[ty:ty + TILE, tx:tx + TILE].astype(np.float64) - centre)
    return float(np.maximum(change - slope * (n / 2.0), 0).sum())
