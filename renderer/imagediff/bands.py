"""Two images in one channel layout and one unit, a band of rows at a time.

Takes two `Image`s of the same size, in any of the layouts a PNG tool may
write (grey, grey+alpha, RGB, RGBA; palettes arrive as RGB/RGBA from io.py).
Hands on a `Common` description — which channels are compared, in which
integer or float unit — and, per band of rows, one 2-D plane per compared
channel of each image, so the differ never builds a float64 copy of a whole
image and never runs numpy along a short channel axis (slow: ~5x). In integer
units each image's planes are made once, whole and contiguous (`Planar`), and
handed out band by band to every pass that reads them.

Layouts are compared by value: grey is RGB with three equal channels, and an
image without alpha is opaque. Alpha is handled as the caller says: `premultiplied`
(colour weighted by alpha, plus alpha: a fully transparent pixel's colour never
counts), `straight` (the stored colour and alpha as they are) or `ignore` (colour
only). Units: two 8-bit images stay uint8 (premultiplied: uint16 products c*a,
exact, full scale 255*255); 8-bit against 16-bit goes to uint16 with the 8-bit
side times 257 (v*257/65535 = v/255 exactly); floats, 16-bit images with an
unusual sBIT scale, and premultiplied colour of anything but two 8-bit images go
to float64 levels band by band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from renderer.imagediff.io import Image

# Samples per band: a few MB per plane keeps the temporaries in cache-sized pieces
# and the peak memory of a 4096x4096 pair far below one image's float64 copy.
BAND_SAMPLES = 1 << 20
ALPHA_MODES = ("premultiplied", "straight", "ignore")


@dataclass(frozen=True)
class Common:
    """The layout and unit two images are compared in."""

    colour: int  # 1 (both grey) or 3
    alpha: bool  # either image has alpha
    dtype: np.dtype  # uint8, uint16 or float64
    levels_per_unit: float
    full: float  # full scale (opaque alpha) in the unit
    premultiplied: bool = False  # colour planes are colour * alpha

    @property
    def names(self) -> tuple[str, ...]:
        colour = ("grey",) if self.colour == 1 else ("R", "G", "B")
        return colour + (("A",) if self.alpha else ())

    def rows_per_band(self, width: int) -> int:
        return max(1, BAND_SAMPLES // max(1, width))


def common(a: Image, b: Image, alpha: str = "premultiplied") -> Common:
    """The layout and unit of a pair under an alpha mode (ALPHA_MODES)."""
    colour = 3 if max(a.channels, b.channels) >= 3 else 1
    has_alpha = (a.has_alpha or b.has_alpha) and alpha != "ignore"
    if has_alpha and alpha == "premultiplied" and not (_opaque(a) and _opaque(b)):
        if a.is_integer and b.is_integer and a.maxval == b.maxval == 255.0:
            return Common(colour, True, np.dtype(np.uint16), 1.0 / 255.0, 65025.0, premultiplied=True)
        return Common(colour, True, np.dtype(np.float64), 1.0, 255.0, premultiplied=True)
    if a.is_integer and b.is_integer:
        if a.maxval == b.maxval:
            dtype = np.uint8 if a.maxval <= 255 else np.uint16
            return Common(colour, has_alpha, np.dtype(dtype), 255.0 / a.maxval, a.maxval)
        if {a.maxval, b.maxval} == {255.0, 65535.0}:
            return Common(colour, has_alpha, np.dtype(np.uint16), 255.0 / 65535.0, 65535.0)
    return Common(colour, has_alpha, np.dtype(np.float64), 1.0, 255.0)


def _opaque(img: Image) -> bool:
    """Every stored alpha at full scale (or no alpha): then premultiplied colour is the stored colour,
    and the alpha plane is the constant full scale. Computed once per image."""
    if not img.has_alpha:
        return True
    if img._opaque is None:
        alpha = img.data[:, :, -1]
        full = img.data.dtype.type(img.maxval) if img.is_integer else img.maxval
        img._opaque = bool((alpha == full).all())
    return img._opaque


class Planar:
    """An image's compared planes, whole and contiguous, in an integer common unit: worked out once for
    the passes that read them (the plain differences, the window range, the net change), where `planes`
    on the `Image` would convert each band again for each pass from samples four bytes apart (numpy runs
    elementwise loops on such strided planes several times slower than on contiguous ones). Stands in for
    the `Image` wherever those passes read it."""

    def __init__(self, img: Image, c: Common):
        self.height, self.width = img.height, img.width
        self.levels_per_unit = img.levels_per_unit
        self.is_integer = img.is_integer
        if c.premultiplied and img.has_alpha and not _opaque(img):
            self.planes = _premultiplied_planes(img, c)
            return
        # One copy into channel-major order; a plane in the image's own unit is then a view of it.
        channels = np.ascontiguousarray(np.moveaxis(img.data, 2, 0))
        self.planes = _convert(img, c, lambda k: channels[k])

    def rows(self, y0: int, y1: int) -> list[np.ndarray | float]:
        return [p if np.isscalar(p) else p[y0:y1] for p in self.planes]


def _premultiplied_planes(img: Image, c: Common) -> list[np.ndarray]:
    """_convert's premultiplied planes of an 8-bit image with alpha (c*a and a*255, uint16), written into
    one channel-major array a few rows at a time through a small buffer: the same values without the
    whole-image temporaries (a channel-major copy, each plane widened, then multiplied), whose fresh
    memory cost more than the arithmetic."""
    data = img.data
    height, width = img.height, img.width
    ncolour = 3 if img.channels >= 3 else 1
    out = np.empty((ncolour + 1, height, width), np.uint16)
    rows = max(1, (BAND_SAMPLES >> 4) // max(1, width))  # a buffer of a few cache lines' rows
    part = np.empty((img.channels, rows, width), data.dtype)
    for y0 in range(0, height, rows):
        y1 = min(height, y0 + rows)
        stored = part[:, :y1 - y0]
        np.copyto(stored, np.moveaxis(data[y0:y1], 2, 0))
        alpha = out[ncolour, y0:y1]
        np.copyto(alpha, stored[-1])
        for k in range(ncolour):
            plane = out[k, y0:y1]
            np.copyto(plane, stored[k])
            plane *= alpha
        alpha *= np.uint16(255)
    colour = list(out[:ncolour])
    return (colour if ncolour == 3 else colour * c.colour) + [out[ncolour]]


def planar(img: Image, c: Common) -> Image | Planar:
    """What the passes of one comparison read: a `Planar` in integer units, the `Image` itself in float
    units (whose planes are float64, 8 bytes a sample: converted band by band, never whole)."""
    return Planar(img, c) if c.dtype.kind == "u" else img


def planes(img: Image | Planar, c: Common, y0: int, y1: int) -> list[np.ndarray | float]:
    """One (rows, W) plane per compared channel of `img`, rows y0:y1, in the common unit.

    A grey image gives its one plane three times; a missing alpha is the scalar
    `c.full` (opaque), which numpy broadcasts without building a plane.
    """
    if isinstance(img, Planar):
        return img.rows(y0, y1)
    band = img.data[y0:y1]
    return _convert(img, c, lambda k: band[:, :, k])


def _convert(img: Image, c: Common, channel) -> list[np.ndarray | float]:
    """The compared planes of `img` in the common unit, from `channel(k)` (its k-th stored channel, as a
    2-D array of some rows)."""
    ncolour = 3 if img.channels >= 3 else 1
    # An alpha that is full scale everywhere is handed on as the scalar: no plane to build or compare.
    has_alpha = img.has_alpha and not _opaque(img)
    if c.premultiplied:
        if c.dtype == np.uint16:  # two 8-bit images: c*a and a*255, both exact in uint16
            # Widened once, then multiplied in one type (a mixed-type ufunc casts block by block: slower).
            alpha = channel(img.channels - 1).astype(np.uint16) if has_alpha else np.uint16(255)

            def get(k):
                plane = channel(k).astype(np.uint16)
                plane *= alpha
                return plane
            alpha_plane = alpha * np.uint16(255) if has_alpha else c.full
        else:
            scale = img.levels_per_unit
            alpha_lv = channel(img.channels - 1).astype(np.float64) * scale if has_alpha else None
            weight = alpha_lv / 255.0 if alpha_lv is not None else 1.0

            def get(k):
                return channel(k).astype(np.float64) * (scale * weight)
            alpha_plane = alpha_lv if alpha_lv is not None else c.full
        colour = [get(k) for k in range(ncolour)]
        out: list[np.ndarray | float] = colour if ncolour == 3 else colour * c.colour
        out.append(alpha_plane)
        return out
    if c.dtype == np.float64:
        scale = img.levels_per_unit

        def get(k):
            return channel(k).astype(np.float64) * scale
    elif img.data.dtype != c.dtype:
        factor = int(round(c.full / img.maxval))  # 257: 8-bit into 16-bit

        def get(k):
            return channel(k).astype(c.dtype) * c.dtype.type(factor)
    else:
        get = channel

    if ncolour == 3:
        out = [get(0), get(1), get(2)]
    else:
        grey = get(0)
        out = [grey] * c.colour
    if c.alpha:
        out.append(get(img.channels - 1) if has_alpha else c.full)
    return out


def absdiff(x, y, dtype: np.dtype) -> np.ndarray:
    """|x - y| of two planes (or a plane and a scalar) in the unit's dtype.

    Integers: max - min, exact without widening. Floats: equal values (even
    infinite) give 0, a NaN on one side only gives inf.
    """
    if dtype.kind == "u":
        x, y = np.broadcast_arrays(np.asarray(x, dtype=dtype), np.asarray(y, dtype=dtype))
        d = np.maximum(x, y)
        d -= np.minimum(x, y)
        return d
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    with np.errstate(invalid="ignore", over="ignore"):
        d = np.abs(x - y)
    d = np.broadcast_to(d, np.broadcast_shapes(x.shape, y.shape)).copy()
    same = (x == y) | (np.isnan(x) & np.isnan(y))
    d[np.broadcast_to(same, d.shape)] = 0.0
    d[np.isnan(d)] = np.inf
    return d


def pixel_max(a_planes, b_planes, dtype: np.dtype) -> tuple[np.ndarray, list[np.ndarray]]:
    """(per-pixel largest channel difference, the per-channel difference planes)."""
    shape = np.broadcast_shapes(*(np.shape(p) for p in (*a_planes, *b_planes)))
    # Two constant planes (both alphas opaque) give a constant: broadcast, never built.
    diffs = [np.broadcast_to(absdiff(x, y, dtype), shape) for x, y in zip(a_planes, b_planes, strict=True)]
    out = diffs[0].copy()
    for d in diffs[1:]:
        np.maximum(out, d, out=out)
    return out, diffs
