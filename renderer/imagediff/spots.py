"""Spots of a diff: where its bad pixels are, tile by tile, for the JSON, the HTML page and the console.

Takes a DiffResult (renderer/imagediff/compare.py); hands on every SPOT_SIZE x SPOT_SIZE tile holding bad
pixels with its box, count and worst pixel. Below both report.py (JSON) and reports/diff_page.py (HTML).
"""

from __future__ import annotations

import numpy as np

from renderer.imagediff.compare import DiffResult

# Spots: the image is cut into SPOT_SIZE x SPOT_SIZE tiles (a crop's window), and every tile holding bad
# pixels is one spot, so each bad pixel lies in exactly one spot and every spot can be listed and cropped.
SPOT_SIZE = 24


def find_spots(result: DiffResult, size: int = SPOT_SIZE) -> list[dict]:
    """Every tile with bad pixels: its box, bad-pixel count and worst pixel, the worst tiles first.

    Works on the (H, W) maps in tile rows, so a 4096x4096 map with millions of bad pixels takes well
    under a second and no float copy of the map."""
    if not result.comparable or result.bad is None or not result.bad_pixels:
        return []
    bad, pm = result.bad, result.pixel_map
    height, width = bad.shape
    tiles_x = -(-width // size)
    padded = tiles_x * size
    spots = []
    for y0 in range(0, height, size):
        y1 = min(height, y0 + size)
        rows = y1 - y0
        band = np.zeros((rows, padded), bool)
        band[:, :width] = bad[y0:y1]
        counts = band.reshape(rows, tiles_x, size).sum(axis=(0, 2))
        hit = np.nonzero(counts)[0]
        if not hit.size:
            continue
        values = np.zeros((rows, padded), np.float64)
        values[:, :width] = np.where(bad[y0:y1], pm[y0:y1], 0)
        values[np.isnan(values)] = np.inf  # a NaN/inf mismatch is the worst
        # (tile, pixel in tile) for the tiles hit: row-major inside each tile.
        per_tile = values.reshape(rows, tiles_x, size).transpose(1, 0, 2)[hit].reshape(hit.size, rows * size)
        worst = np.argmax(per_tile, axis=1)
        top = per_tile[np.arange(hit.size), worst]
        for tx, k, count, value in zip(hit.tolist(), worst.tolist(), counts[hit].tolist(), top.tolist(),
                                       strict=True):
            wy, wx = divmod(k, size)
            x0 = tx * size
            spots.append({"x": x0, "y": y0, "w": min(width, x0 + size) - x0, "h": rows, "bad_pixels": count,
                          "worst": [x0 + wx, y0 + wy],
                          "max_abs": value * result.levels_per_unit})
    spots.sort(key=lambda s: (-s["max_abs"], -s["bad_pixels"], s["y"], s["x"]))
    return spots
