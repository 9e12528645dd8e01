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

widened by four allowances worked out for the tile:

* curvature: near a move where the sum peaks (a tile holding a bright or
  dark region whole, its sum largest at no whole-pixel offset) a move
  between whole pixels passes every whole-pixel sum; by how much, for a sum
  quadratic in the move, is at most an eighth of its second difference along
  each axis (the sum leaves the bilinear interpolation of its whole-pixel
  values, which stays within them, by u (1 - u) / 2 of that difference, u the
  fraction of a pixel); the largest second differences of the tile's own
  moved sums are taken, and each end of the interval is widened by them;

* aliasing: a feature narrower than a pixel (a crack, a thin line, a dot)
  is sampled at some pixels and missed at others, so moving it can add or
  remove a whole sample; the allowance is the sum over T of how far each
  pixel of A and of B lies outside the range of its eight neighbours (what an
  isolated sample carries; 0 on smooth shading and on edges);
* steps: the sum over T, for A's slopes and for B's, of how much more each
  pixel changed than N x its slope (|v(x+1) - v(x-1)|/2 + |v(y+1) - v(y-1)|/2,
  one-sided on the border) gives: an edge crossing a row of sample centres
  at once flips a whole row where the whole-pixel offsets' sums, each with
  other parts of the tile moving the other way, do not bracket it;
* rounding, noise and lattice: each stored sample is the picture rounded to
  its own step (one stored level: s_A and s_B in the common unit, 0 for
  floats; error within +-s/2) plus what the threshold t tolerates (within
  +-t); and a whole-pixel move carries the sample grid with the picture, so
  a region whole in the tile has the same sum at every whole-pixel move,
  while a sub-pixel move carries its silhouette across sample centres
  wherever they fall, what the crossed samples add on one side and take on
  the other cancelling only on average. Smooth shading moved by d changes
  by d.g (g the gradient), which one least-squares move of the whole tile
  takes out; what that move leaves, L_T = min_d sum_T (B - A - d.g)^2, is
  taken as of either sign at each pixel. All taken as independent, the sum
  has standard deviation sqrt(|T| ((s_A^2 + s_B^2)/12 + t^2/3) + L_T), and
  the allowance is SIGMAS of those (a change of c levels all one way over k
  pixels leaves about k c^2 and moves the sum by k c, against SIGMAS
  sqrt(k) c).

A shading change of a few levels, all one way over a region (a material, a
light, a highlight's width) moves the sum by far more; a move of a
highlight brightens one side and darkens the other, and its net change is
what crosses the border. Tiles are square, TILE pixels and every doubling of
that up to the image's smaller side (less N on each side), each size in four
tilings offset by half a tile and flush with the far ends, and the whole
image (less N) when it is not square, so that every region lies whole in
some tile whose border runs through background (a tile whose border cuts
an object's silhouette has a wide interval: a whole-pixel move carries a
row of the silhouette across it); a tile that
reaches past the image (by N) or holds an ignored pixel is not tested.
Sums are read from summed-area tables kept only at the tiles' corners, one
channel at a time; the per-pixel allowances are worked out (band by band)
only when some tile's sum lies beyond its rounding and noise allowance. For
integer samples the steps come first, only in the columns where the images
differ (elsewhere they are 0); a tile they cover passes whatever its aliasing
(which is never negative, nor is the lattice term), and the aliasing and the
lattice term's sums are worked out only over the tiles left. The sums are
exact integers, so the verdicts are those of the whole allowance.
"""

from __future__ import annotations

import math

import numpy as np

from renderer.imagediff import bands
from renderer.imagediff.io import Image

TILE = 32
SIGMAS = 6.0


def unexplained(a: Image | bands.Planar, b: Image | bands.Planar, c: bands.Common, n: int, threshold: float,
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
        # One stored level of each image in the common unit (8-bit in a 16-bit unit: 257), 0 for floats.
        steps = [img.levels_per_unit / c.levels_per_unit if img.is_integer else 0.0 for img in (a, b)]
        per_pixel = (steps[0] ** 2 + steps[1] ** 2) / 12.0 + threshold * threshold / 3.0
        _channel(xs, ys, n, per_pixel, blocked, out)
    return out


def _tiles(height: int, width: int, n: int):
    """((tile height, tile width), row starts, column starts) of every tiling: squares of TILE, 2 TILE, ...
    up to the image (its smaller side less the margin n on each side), each at offsets 0 and size/2 along
    each axis, and the tiles flush with the far ends (the last column and row of tiles, less the margin:
    without them a region near the right or bottom end lies whole only in tiles smaller than the ones that
    hold it elsewhere); and, when the image is not square, the whole image less the margin."""
    size, largest = TILE, min(height, width) - 2 * n
    sizes = []
    while size < largest:
        sizes.append(size)
        size *= 2
    sizes.append(largest)
    for size in sizes:
        ends = np.array([height - n - size]), np.array([width - n - size])
        grids = []
        for half_y in {0, size // 2}:
            for half_x in {0, size // 2}:
                grids.append((np.arange(n + half_y, height - n - size + 1, size),
                              np.arange(n + half_x, width - n - size + 1, size)))
        rows = np.unique(np.concatenate([ys for ys, _ in grids]))
        cols = np.unique(np.concatenate([xs for _, xs in grids]))
        # The far column and row, unless a grid already ends there.
        if not (cols == ends[1][0]).any():
            grids.append((rows, ends[1]))
        if not (rows == ends[0][0]).any():
            grids.append((ends[0], cols))
            if not (cols == ends[1][0]).any():
                grids.append(ends)
        for ys, xs in grids:
            if ys.size and xs.size:
                yield (size, size), ys, xs
    if min(height, width) - 2 * n < max(height, width) - 2 * n:
        # The whole image less the margin: the one tile whose border runs through background when objects
        # touch one another across the image (no square holds them whole).
        yield (height - 2 * n, width - 2 * n), np.array([n]), np.array([n])


def _channel(xs, ys, n, per_pixel, blocked, out) -> None:
    """Marks in `out` the tiles of one channel that fail; `per_pixel`: the rounding and noise variance."""
    height, width = xs.shape
    tilings = list(_tiles(height, width, n))
    # Sums are needed only at the tiles' corners moved by up to n: a table at those rows and columns.
    rows = _corners([(ty, shape[0]) for shape, ty, _ in tilings], n, height)
    cols = _corners([(tx, shape[1]) for shape, _, tx in tilings], n, width)
    floats = xs.dtype.kind == "f"
    if floats:
        table_a, table_b = _sparse_table(xs, rows, cols, True), _sparse_table(ys, rows, cols, True)
    else:  # band by band: a few calls per band where strip by strip is a few calls per strip
        table_a, table_b = (_sparse_table.from_bands(_whole_bands(p), rows, cols, height, width) for p in (xs, ys))
    moves = np.arange(-n, n + 1)
    first = None  # the allowance summed first (all of it for floats, the steps for integers): when needed
    lattice = None  # floats: the tables of the lattice term's sums, with the first allowance
    undecided = []  # integers: (shape, tile rows, tile columns, 2 outside, rounding) the steps do not cover
    for shape, y_starts, x_starts in tilings:
        ty, tx = np.meshgrid(y_starts, x_starts, indexing="ij")
        a0, b0 = table_a.box(ty, tx, shape), table_b.box(ty, tx, shape)
        # Every tile at every move, one gather for all of them.
        moved_a = table_a.grid(y_starts, x_starts, shape, moves)
        moved_b = table_b.grid(y_starts, x_starts, shape, moves)
        outside = np.maximum(_beyond(b0, moved_a, moves.size), _beyond(a0, moved_b, moves.size))
        rounding = shape[0] * shape[1] * per_pixel
        suspect = outside > SIGMAS * math.sqrt(rounding)  # the noise allowance is at least this
        if blocked is not None:
            suspect &= _box(blocked, ty - n, tx - n, (shape[0] + 2 * n, shape[1] + 2 * n)) == 0
        if not suspect.any():
            continue
        if floats:
            if first is None:
                first = _sparse_table(_allowance2(xs, ys, n), rows, cols, True)
                lattice = [_sparse_table(v, rows, cols, True) for v in _lattice_part(xs, ys, True, True, np.float64)]
            noise = SIGMAS * np.sqrt(rounding + _lattice(lattice, ty, tx, shape))
            _mark(out, shape, *(v[suspect & (2 * outside > 2 * noise + first.box(ty, tx, shape))] for v in (ty, tx)))
            continue
        if first is None:
            first = _sparse_table.from_bands(_steps2_bands(xs, ys, n), rows, cols, height, width)
        failed = suspect & (2 * outside > 2 * SIGMAS * math.sqrt(rounding) + first.box(ty, tx, shape))
        if failed.any():
            undecided.append((shape, ty[failed], tx[failed], 2 * outside[failed], rounding))
    if undecided:
        # The aliasing allowance and the lattice term are >= 0, so a tile the steps and the rounding alone
        # cover passes; the rest need them too, and only over themselves. Integer sums are exact: steps +
        # aliasing is the whole allowance's sum, and the lattice term's sums are exact too.
        aliasing = _sparse_table.from_bands(_aliasing2_bands(xs, ys, undecided), rows, cols, height, width)
        lattice = _sparse_table.many_from_bands(_lattice_bands(xs, ys, undecided), 6, rows, cols, height, width)
        for shape, ty, tx, outside2, rounding in undecided:
            total = first.box(ty, tx, shape) + aliasing.box(ty, tx, shape)
            noise2 = 2 * SIGMAS * np.sqrt(rounding + _lattice(lattice, ty, tx, shape))
            failed = outside2 > noise2 + total
            _mark(out, shape, ty[failed], tx[failed])


def _mark(out: np.ndarray, shape: tuple[int, int], ty: np.ndarray, tx: np.ndarray) -> None:
    for y0, x0 in zip(ty, tx, strict=True):
        out[y0:y0 + shape[0], x0:x0 + shape[1]] = True


def _corners(starts, n: int, limit: int) -> np.ndarray:
    """Sorted coordinates s + d and s + size + d (|d| <= n) of every tile start s, within [0, limit]."""
    spread = np.arange(-n, n + 1)
    parts = [(s[:, None] + spread).ravel() for s, _ in starts] + [(s[:, None] + size + spread).ravel()
                                                                    for s, size in starts]
    coords = np.unique(np.concatenate(parts))
    return coords[(coords >= 0) & (coords <= limit)]


class _sparse_table:
    """The summed-area table of a plane, t[y, x] = sum of p[:y, :x], at the given rows and columns only."""

    def __init__(self, p: np.ndarray, rows: np.ndarray, cols: np.ndarray, floats: bool):
        acc = np.float64 if floats else np.int64
        height, width = p.shape
        row_ends, col_ends = self._ends(rows, cols, height, width)
        # Sums of the blocks between consecutive wanted rows and columns (a row strip is a few rows: summed
        # in int32 when no column of it can overflow that, three times faster than int64), then running
        # sums of the blocks.
        longest = int(np.diff(np.concatenate([[0], row_ends])).max())
        narrow = not floats and longest * float(np.iinfo(p.dtype).max) < 2**31
        strip = np.empty(width, np.int32 if narrow else acc)
        blocks = np.empty((row_ends.size, col_ends.size), acc)
        col_starts = np.concatenate([[0], col_ends[:-1]])
        start = 0
        for k, end in enumerate(row_ends):
            p[start:end].sum(axis=0, dtype=strip.dtype, out=strip)
            blocks[k] = np.add.reduceat(strip, col_starts, dtype=acc)
            start = end
        self._finish(blocks, row_ends, col_ends, height, width)

    @classmethod
    def from_bands(cls, parts, rows: np.ndarray, cols: np.ndarray, height: int, width: int) -> _sparse_table:
        """The table of an integer plane handed on as bands (y0, y1, s0, s1, values): `values` the plane's
        rows y0:y1 and columns s0:s1, 0 elsewhere. The same exact sums as from the whole plane, which is
        never in memory: each band's pieces of the strips of rows between wanted rows are summed (in int32
        when no column of a piece can overflow it), then all of them into the blocks at once."""
        parts = ((y0, y1, s0, s1, (values,)) for y0, y1, s0, s1, values in parts)
        return cls.many_from_bands(parts, 1, rows, cols, height, width)[0]

    @classmethod
    def many_from_bands(cls, parts, count: int, rows: np.ndarray, cols: np.ndarray, height: int,
                        width: int) -> list[_sparse_table]:
        """from_bands of `count` planes handed on together, (y0, y1, s0, s1, (values, ...)) a band: one pass
        over bands that are worked out together."""
        row_ends, col_ends = cls._ends(rows, cols, height, width)
        blocks = [np.zeros((row_ends.size, col_ends.size), np.int64) for _ in range(count)]
        col_starts = np.concatenate([[0], col_ends[:-1]])
        for y0, y1, s0, s1, planes in parts:
            # The pieces: cut where a strip ends inside the band, and at the band's end.
            cuts = np.concatenate([row_ends[(row_ends > y0) & (row_ends < y1)], [y1]])
            longest = int(np.diff(cuts, prepend=y0).max())
            strips = np.searchsorted(row_ends, cuts - 1, side="right")
            for values, into in zip(planes, blocks, strict=True):
                top = np.iinfo(values.dtype).max
                pieces = np.zeros((cuts.size, width), np.int32 if longest * float(top) < 2**31 else np.int64)
                start = y0
                for k, end in enumerate(cuts):
                    values[start - y0:end - y0].sum(axis=0, dtype=pieces.dtype, out=pieces[k, s0:s1])
                    start = end
                into[strips] += np.add.reduceat(pieces, col_starts, axis=1, dtype=np.int64)
        tables = []
        for into in blocks:
            table = cls.__new__(cls)
            table._finish(into, row_ends, col_ends, height, width)
            tables.append(table)
        return tables

    @staticmethod
    def _ends(rows: np.ndarray, cols: np.ndarray, height: int, width: int) -> tuple[np.ndarray, np.ndarray]:
        return np.union1d(rows[rows > 0], [height]), np.union1d(cols[cols > 0], [width])

    def _finish(self, blocks: np.ndarray, row_ends: np.ndarray, col_ends: np.ndarray, height: int,
                width: int) -> None:
        table = np.zeros((row_ends.size + 1, col_ends.size + 1), blocks.dtype)
        np.cumsum(np.cumsum(blocks, axis=0), axis=1, out=table[1:, 1:])
        self.values = table
        self.row_at = np.full(height + 1, -1, np.int64)
        self.row_at[np.concatenate([[0], row_ends])] = np.arange(row_ends.size + 1)
        self.col_at = np.full(width + 1, -1, np.int64)
        self.col_at[np.concatenate([[0], col_ends])] = np.arange(col_ends.size + 1)

    def at(self, y, x):
        return self.values[self.row_at[y], self.col_at[x]]

    def box(self, y0, x0, shape: tuple[int, int]):
        y1, x1 = y0 + shape[0], x0 + shape[1]
        return self.at(y1, x1) - self.at(y0, x1) - self.at(y1, x0) + self.at(y0, x0)

    def grid(self, y_starts: np.ndarray, x_starts: np.ndarray, shape: tuple[int, int],
             moves: np.ndarray) -> np.ndarray:
        """box() of the tiles at y_starts x x_starts moved by each (dy, dx) of moves x moves, as
        (moves.size ** 2, rows, columns), dy the slower index: the table's rows and columns are looked up
        for the short lists of starts, not for every tile (the same sums, a third of the gathers)."""
        m = moves.size
        rows0 = self.row_at[y_starts[None, :] + moves[:, None]][:, None, :, None]
        rows1 = self.row_at[y_starts[None, :] + moves[:, None] + shape[0]][:, None, :, None]
        cols0 = self.col_at[x_starts[None, :] + moves[:, None]][None, :, None, :]
        cols1 = self.col_at[x_starts[None, :] + moves[:, None] + shape[1]][None, :, None, :]
        v = self.values
        out = v[rows1, cols1] - v[rows0, cols1] - v[rows1, cols0] + v[rows0, cols0]
        return out.reshape(m * m, y_starts.size, x_starts.size)


def _table(p: np.ndarray, acc=np.int64) -> np.ndarray:
    """Summed-area table: t[y, x] = sum of p[:y, :x]."""
    t = np.zeros((p.shape[0] + 1, p.shape[1] + 1), dtype=acc)
    np.cumsum(p, axis=0, dtype=acc, out=t[1:, 1:])
    np.cumsum(t[1:, 1:], axis=1, out=t[1:, 1:])
    return t


def _box(t: np.ndarray, y0, x0, shape: tuple[int, int]):
    """Sums over the boxes [y0, y0 + height) x [x0, x0 + width) (arrays of corners, inside the table)."""
    y1, x1 = y0 + shape[0], x0 + shape[1]
    return t[y1, x1] - t[y0, x1] - t[y1, x0] + t[y0, x0]


def _beyond(value: np.ndarray, moved: np.ndarray, m: int) -> np.ndarray:
    """How far each tile's `value` lies outside [min, max] of its moved sums, each end widened by their
    curvature (0 inside), float64; `moved` holds the m x m moves, dy the slower index."""
    lo, hi = moved.min(axis=0), moved.max(axis=0)
    bend = _curvature(moved, m)
    return np.maximum(np.maximum(lo - bend - value, value - hi - bend), 0.0)


def _curvature(moved: np.ndarray, m: int) -> np.ndarray:
    """How far a tile's sum at a move between whole pixels can pass the largest (or smallest) of its sums
    at whole-pixel moves: an eighth of the largest second difference of those sums along each axis, the
    two added. Between its samples a quadratic leaves their bilinear interpolation (which stays within
    them; the cross term it follows exactly) by u (1 - u) / 2 <= 1/8 of its second difference per axis."""
    g = moved.reshape(m, m, *moved.shape[1:]).astype(np.float64)
    along_y = np.abs(g[2:] - 2 * g[1:-1] + g[:-2]).max(axis=(0, 1))
    along_x = np.abs(g[:, 2:] - 2 * g[:, 1:-1] + g[:, :-2]).max(axis=(0, 1))
    return (along_y + along_x) / 8.0


def _allowance2(xs: np.ndarray, ys: np.ndarray, n: int) -> np.ndarray:
    """Twice (aliasing of A and of B + steps for A's slopes and for B's) at every pixel: integers for integer
    planes (exact: the slopes' halves are whole), float64 for float ones; worked out band by band."""
    height, width = xs.shape
    # Integer planes: exact in int16 for 8-bit samples (at most 4 x 510), int32 for 16-bit ones. Neighbour
    # ranges and absolute differences are taken in the planes' own type (unsigned: max - min, never
    # wrapping), half the memory traffic of the signed one.
    work = np.float64 if xs.dtype.kind == "f" else np.int16 if xs.dtype == np.uint8 else np.int32

    def part(p, q, top, bottom):
        return _step_part(p, q, n, top, bottom, work, _aliasing_part(p, q, work))
    return _by_bands(xs, ys, lambda y0, y1: (0, width), part, work)


def _steps2(xs: np.ndarray, ys: np.ndarray, n: int) -> np.ndarray:
    """The step part of _allowance2 of integer planes, as a plane (_steps2_bands put together)."""
    return _plane(_steps2_bands(xs, ys, n), xs.shape, _int_work(xs))


def _steps2_bands(xs: np.ndarray, ys: np.ndarray, n: int):
    """The step part of _allowance2 of integer planes, as _banded's bands. It is 0 where A and B are equal,
    so it is worked out only in the columns where some pixel of the band changed."""
    work = _int_work(xs)
    return _banded(xs, ys, _changed_columns(xs, ys),
                   lambda p, q, top, bottom: _step_part(p, q, n, top, bottom, work))


def _aliasing2_bands(xs: np.ndarray, ys: np.ndarray, tiles):
    """The aliasing part of _allowance2 of integer planes inside the given tiles ((shape, rows, columns, ...)
    groups), as _banded's bands (0 elsewhere)."""
    work = _int_work(xs)
    return _banded(xs, ys, _tiles_columns(tiles, xs.shape[1]),
                   lambda p, q, top, bottom: _aliasing_part(p, q, work))


def _lattice(tables, ty, tx, shape) -> np.ndarray:
    """The lattice term of each tile, from the tables of c^2, c gx, c gy, gx^2, gx gy, gy^2 (c = B - A, g the
    gradient, _lattice_part): what is left of sum_T c^2 by the one move d that explains most of it to first
    order, min over d of sum_T (c - d.g)^2 = sum c^2 - b' M^-1 b with b = sum c g, M = sum g g'. Where M is
    singular (the gradients all along one line, or none) the better of the moves along x and along y alone
    (exact for a line, and never more than the best move explains otherwise)."""
    cc, cx, cy, xx, xy, yy = (t.box(ty, tx, shape).astype(np.float64) for t in tables)
    det = xx * yy - xy * xy
    with np.errstate(divide="ignore", invalid="ignore"):
        both = np.where(det > 1e-9 * xx * yy, (yy * cx * cx - 2 * xy * cx * cy + xx * cy * cy) / det, np.nan)
        along = np.maximum(np.where(xx > 0, cx * cx / xx, 0.0), np.where(yy > 0, cy * cy / yy, 0.0))
    explained = np.where(np.isnan(both), along, both)
    return np.maximum(cc - explained, 0.0)


def _lattice_part(p: np.ndarray, q: np.ndarray, top: bool, bottom: bool, work) -> tuple[np.ndarray, ...]:
    """c^2, c gx, c gy, gx^2, gx gy, gy^2 at each pixel, in `work`: c = B - A, g = twice the sum of A's and B's
    central differences (a multiple of their mean gradient: the fit does not depend on the scale; one-sided
    on the plane's border, `top`/`bottom` as _slope2)."""
    c = np.subtract(q, p, dtype=work)
    gx, gy = _gradient2(p, top, bottom, work)
    for g, h in zip((gx, gy), _gradient2(q, top, bottom, work), strict=True):
        g += h
    return c * c, c * gx, c * gy, gx * gx, gx * gy, gy * gy


def _lattice_bands(xs: np.ndarray, ys: np.ndarray, tiles):
    """_lattice_part of integer planes inside the given tiles (as _aliasing2_bands), exact: int32 for 8-bit
    samples (|c g| <= 255 x 1020), int64 for 16-bit ones."""
    work = np.int32 if xs.dtype == np.uint8 else np.int64
    return _banded(xs, ys, _tiles_columns(tiles, xs.shape[1]),
                   lambda p, q, top, bottom: _lattice_part(p, q, top, bottom, work))


def _gradient2(p: np.ndarray, top: bool, bottom: bool, work) -> tuple[np.ndarray, np.ndarray]:
    """Twice the central differences v(x+1) - v(x-1) and v(y+1) - v(y-1), signed (2 (v1 - v0) one-sided on
    the plane's border, as _slope2), in `work`."""
    v = p.astype(work)
    gx, gy = np.zeros(v.shape, work), np.zeros(v.shape, work)
    if v.shape[1] >= 2:
        gx[:, 1:-1] = v[:, 2:] - v[:, :-2]
        gx[:, 0], gx[:, -1] = 2 * (v[:, 1] - v[:, 0]), 2 * (v[:, -1] - v[:, -2])
    if v.shape[0] >= 2:
        gy[1:-1] = v[2:] - v[:-2]
        if top:
            gy[0] = 2 * (v[1] - v[0])
        if bottom:
            gy[-1] = 2 * (v[-1] - v[-2])
    return gx, gy


def _tiles_columns(tiles, width: int):
    """A _banded span: in each band, the columns the given tiles ((shape, rows, columns, ...) groups) that
    meet it span."""
    def span(y0, y1):
        s0, s1 = width, 0
        for (tile_height, tile_width), ty, tx, *_ in tiles:
            meet = (ty < y1) & (ty + tile_height > y0)
            if meet.any():
                s0, s1 = min(s0, int(tx[meet].min())), max(s1, int(tx[meet].max()) + tile_width)
        return (s0, s1) if s0 < s1 else None
    return span


def _changed_columns(xs: np.ndarray, ys: np.ndarray):
    """A _banded span: the columns from the first to the last where some pixel of the band changed."""
    def span(y0, y1):
        cols = np.flatnonzero(np.not_equal(xs[y0:y1], ys[y0:y1]).any(axis=0))
        return (int(cols[0]), int(cols[-1]) + 1) if cols.size else None
    return span


def _int_work(xs: np.ndarray):
    """The signed type that holds twice the allowances of integer planes exactly (see _allowance2)."""
    return np.int16 if xs.dtype == np.uint8 else np.int32


def _whole_bands(p: np.ndarray):
    """A plane as _banded's bands: every row, every column."""
    height, width = p.shape
    rows = max(1, bands.BAND_SAMPLES // max(1, width))
    for y0 in range(0, height, rows):
        yield y0, min(height, y0 + rows), 0, width, p[y0:y0 + rows]


def _plane(parts, shape, work) -> np.ndarray:
    """_banded's bands put together into an (H, W) plane, 0 outside them."""
    out = np.zeros(shape, work)
    for y0, y1, s0, s1, values in parts:
        out[y0:y1, s0:s1] = values
    return out


def _by_bands(xs: np.ndarray, ys: np.ndarray, span, part, work) -> np.ndarray:
    """An (H, W) plane, 0 but in the columns span(y0, y1) -> (s0, s1) or None of each band of rows, where it
    is part(A's, B's samples there with one row and column of halo each side, band starts the plane,
    band ends it)."""
    return _plane(_banded(xs, ys, span, part), xs.shape, work)


def _banded(xs: np.ndarray, ys: np.ndarray, span, part):
    """(y0, y1, s0, s1, values) of each band of rows that span(y0, y1) gives columns: part's result (a plane,
    or a tuple of planes) on the band with its halo, the halo dropped (the halo rows and columns, not the
    plane's border ones, see fewer neighbours and a one-sided slope)."""
    height, width = xs.shape
    rows = max(1, bands.BAND_SAMPLES // max(1, width))
    for y0 in range(0, height, rows):
        y1 = min(height, y0 + rows)
        cols = span(y0, y1)
        if cols is None:
            continue
        s0, s1 = cols
        h0, h1 = max(0, s0 - 1), min(width, s1 + 1)
        e0, e1 = max(0, y0 - 1), min(height, y1 + 1)
        band = part(xs[e0:e1, h0:h1], ys[e0:e1, h0:h1], e0 == 0, e1 == height)
        kept = np.s_[y0 - e0:y1 - e0, s0 - h0:s1 - h0]
        yield y0, y1, s0, s1, tuple(v[kept] for v in band) if isinstance(band, tuple) else band[kept]


def _aliasing_part(p: np.ndarray, q: np.ndarray, work) -> np.ndarray:
    """Twice A's and B's isolation, in `work`."""
    band = np.add(_isolated(p), _isolated(q), dtype=work)
    band *= 2
    return band


def _step_part(p: np.ndarray, q: np.ndarray, n: int, top: bool, bottom: bool, work, band=None) -> np.ndarray:
    """Twice how much more each pixel changed than n x A's slope gives, plus the same for B's, in `work`,
    added to `band` when given (in that order: float sums round as they always did)."""
    change2 = _absdiff(q, p).astype(work)
    change2 *= 2
    band = np.zeros(p.shape, work) if band is None else band
    for slope2 in (_slope2(p, top, bottom, work), _slope2(q, top, bottom, work)):
        slope2 *= n
        np.subtract(change2, slope2, out=slope2)
        np.maximum(slope2, 0, out=slope2)
        band += slope2
    return band


def _absdiff(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """|u - v| in their own type (unsigned: max - min, never wrapping)."""
    d = np.maximum(u, v)
    d -= np.minimum(u, v)
    return d


def _isolated(p: np.ndarray) -> np.ndarray:
    """How far each pixel lies outside the range of its eight neighbours (those inside the plane), in p's
    own type."""
    lo, hi = _ring(p, np.minimum), _ring(p, np.maximum)
    below = np.minimum(lo, p)
    np.subtract(lo, below, out=below)
    np.maximum(p, hi, out=lo)
    lo -= hi
    np.maximum(below, lo, out=below)
    return below


def _ring(p: np.ndarray, fn) -> np.ndarray:
    """fn over the eight neighbours of each pixel (those inside the plane, at least 2 x 2): the pixel's
    left and right neighbours and the three-wide lines above and below, separably."""
    out = np.empty_like(p)
    out[:, 1:-1] = fn(p[:, :-2], p[:, 2:])
    out[:, 0], out[:, -1] = p[:, 1], p[:, -2]
    line = p.copy()  # fn over each pixel and its left and right neighbours
    fn(line[:, 1:], p[:, :-1], out=line[:, 1:])
    fn(line[:, :-1], p[:, 1:], out=line[:, :-1])
    fn(out[1:], line[:-1], out=out[1:])
    fn(out[:-1], line[1:], out=out[:-1])
    return out


def _slope2(p: np.ndarray, top: bool, bottom: bool, work) -> np.ndarray:
    """Twice the local slope |v(x+1) - v(x-1)|/2 + |v(y+1) - v(y-1)|/2 (one-sided, 2|v1 - v0|, on the
    plane's border; `top`/`bottom`: the band's first/last row is the image's), in `work`: the absolute
    values of _gradient2's differences, added."""
    along_x, along_y = _gradient2(p, top, bottom, work)
    np.abs(along_x, out=along_x)
    along_x += np.abs(along_y, out=along_y)
    return along_x
