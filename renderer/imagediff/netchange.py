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
what crosses the border. Tiles are square, TILE pixels and every doubling of
that up to the image's size, each size in four tilings offset by half a tile, so that
every region lies whole in some tile whose border runs through background
(a tile whose border cuts an object's silhouette has a wide interval: a
whole-pixel move carries a row of the silhouette across it); a tile that
reaches past the image (by N) or holds an ignored pixel is not tested.
Sums are read from summed-area tables, one channel at a time.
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
    blocked = None
    if ignored is not None and ignored.any():
        blocked = _table(ignored.astype(np.int64))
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
        _channel(xs, ys, n, threshold, blocked, out)
    return out


def _tiles(height: int, width: int, n: int):
    """(size, row starts, column starts) of every tiling: sizes TILE, 2 TILE, ... up to the image (its
    smaller side less the margin n on each side), each at offsets 0 and size/2 along each axis."""
    size, largest = TILE, min(height, width) - 2 * n
    sizes = []
    while size < largest:
        sizes.append(size)
        size *= 2
    sizes.append(largest)
    for size in sizes:
        for half_y in {0, size // 2}:
            for half_x in {0, size // 2}:
                ys = np.arange(n + half_y, height - n - size + 1, size)
                xs = np.arange(n + half_x, width - n - size + 1, size)
                if ys.size and xs.size:
                    yield size, ys, xs


def _channel(xs, ys, n, threshold, blocked, out) -> None:
    height, width = xs.shape
    acc = np.float64 if xs.dtype.kind == "f" else np.int64
    table_a, table_b = _table(xs, acc), _table(ys, acc)
    allowance = None  # the per-pixel aliasing and step allowances, summed: made when first needed
    for size, y_starts, x_starts in _tiles(height, width, n):
        ty, tx = np.meshgrid(y_starts, x_starts, indexing="ij")
        a0, b0 = _box(table_a, ty, tx, size), _box(table_b, ty, tx, size)
        moved_a = np.stack([_box(table_a, ty + dy, tx + dx, size) for dy in range(-n, n + 1)
                            for dx in range(-n, n + 1)])
        moved_b = np.stack([_box(table_b, ty + dy, tx + dx, size) for dy in range(-n, n + 1)
                            for dx in range(-n, n + 1)])
        outside = np.maximum(_beyond(b0, moved_a), _beyond(a0, moved_b))
        noise = SIGMAS * math.sqrt(size * size * (1.0 / 6.0 + threshold * threshold / 3.0))
        suspect = outside > noise
        if blocked is not None:
            suspect &= _box(blocked, ty - n, tx - n, size + 2 * n) == 0
        if not suspect.any():
            continue
        if allowance is None:
            allowance = _table(_isolated(xs) + _isolated(ys) + _steps(xs, ys, n) + _steps(ys, xs, n), np.float64)
        failed = suspect & (outside > noise + _box(allowance, ty, tx, size))
        for y0, x0 in zip(ty[failed], tx[failed], strict=True):
            out[y0:y0 + size, x0:x0 + size] = True


def _table(p: np.ndarray, acc=np.int64) -> np.ndarray:
    """Summed-area table: t[y, x] = sum of p[:y, :x]."""
    t = np.zeros((p.shape[0] + 1, p.shape[1] + 1), dtype=acc)
    np.cumsum(p, axis=0, dtype=acc, out=t[1:, 1:])
    np.cumsum(t[1:, 1:], axis=1, out=t[1:, 1:])
    return t


def _box(t: np.ndarray, y0, x0, size: int):
    """Sums over the squares [y0, y0 + size) x [x0, x0 + size) (arrays of corners, inside the table)."""
    return t[y0 + size, x0 + size] - t[y0, x0 + size] - t[y0 + size, x0] + t[y0, x0]


def _beyond(value: np.ndarray, moved: np.ndarray) -> np.ndarray:
    """How far each tile's `value` lies outside [min, max] of its moved sums (0 inside), float64."""
    lo, hi = moved.min(axis=0), moved.max(axis=0)
    return np.maximum(np.maximum(lo - value, value - hi), 0).astype(np.float64)


def _isolated(p: np.ndarray) -> np.ndarray:
    """How far each pixel lies outside the range of its eight neighbours (those inside the plane), float32."""
    height, width = p.shape
    q = p.astype(np.float32)
    lo = np.full(q.shape, np.inf, np.float32)
    hi = np.full(q.shape, -np.inf, np.float32)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            if not (dy or dx):
                continue
            dst = (slice(max(0, -dy), height - max(0, dy)), slice(max(0, -dx), width - max(0, dx)))
            src = (slice(max(0, dy), height - max(0, -dy)), slice(max(0, dx), width - max(0, -dx)))
            np.minimum(lo[dst], q[src], out=lo[dst])
            np.maximum(hi[dst], q[src], out=hi[dst])
    lo -= q
    q -= hi
    np.maximum(lo, q, out=lo)
    np.maximum(lo, 0, out=lo)
    return lo


def _steps(p: np.ndarray, q: np.ndarray, n: int) -> np.ndarray:
    """How much more each pixel changed from p to q than a move of n pixels of p's local slope gives:
    n x (|central difference along x| + |along y|) / 2 (a one-sided difference on the border), float32."""
    f = p.astype(np.float32)
    slope = np.zeros(f.shape, np.float32)
    for axis in (0, 1):
        if f.shape[axis] >= 2:
            slope += np.abs(np.gradient(f, axis=axis))
    change = np.abs(q.astype(np.float32) - f)
    change -= slope * np.float32(n)
    np.maximum(change, 0, out=change)
    return change
