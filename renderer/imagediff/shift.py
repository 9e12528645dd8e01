"""Position deviation: how far each pixel is from the best match within N pixels of the other image.

Takes two images in a common layout and unit (bands.py) and N. Hands on the
(H, W) map the differ judges under `--shift N`: at each pixel the larger of
  min over |o| <= N of  max_c |A_c(p) - B_c(p + o)|   (A against B) and
  min over |o| <= N of  max_c |B_c(p) - A_c(p + o)|   (B against A),
with o ranging over the (2N+1)^2 offsets of a square window clipped to the
image: the conformance suite's position-deviation comparison, checked both
ways so that an edge that moved passes while a line or dot that vanished (or
appeared) does not.

One difference plane per offset serves both directions: D_o(p) = |A(p) -
B(p+o)| is A's candidate at p and B's candidate at p+o. Bands of rows carry N
rows of halo so the result is the same as on the whole image.
"""

from __future__ import annotations

import numpy as np

from renderer.imagediff import bands
from renderer.imagediff.io import Image

MAX_SHIFT = 16


def shifted_map(a: Image, b: Image, c: bands.Common, n: int) -> np.ndarray:
    """(H, W) position-deviation difference map in the common unit (see the module docstring)."""
    height, width = a.height, a.width
    out = np.empty((height, width), dtype=c.dtype)
    rows = max(c.rows_per_band(width) // ((2 * n + 1) ** 2 // 4 + 1), 4 * n + 1)
    for y0 in range(0, height, rows):
        y1 = min(height, y0 + rows)
        e0, e1 = max(0, y0 - n), min(height, y1 + n)
        out[y0:y1] = _band(bands.planes(a, c, e0, e1), bands.planes(b, c, e0, e1), c, n,
                           e1 - e0, width)[y0 - e0:y1 - e0]
    return out


def _band(pa, pb, c: bands.Common, n: int, rows: int, width: int) -> np.ndarray:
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
