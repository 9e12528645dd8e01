"""Turning a DiffResult into things people and CI read: heatmap PNG, JSON, HTML.

Takes the two compared `Image`s and their `DiffResult`. Hands on a heatmap
(RGB uint8 array or PNG bytes), a JSON-ready dict of the statistics, and a
self-contained HTML page (every image embedded as a base64 data URI). The
`write_*` helpers write each file atomically, so a failure leaves no
half-written report behind.

Heatmap colours: the reference A as dim grey; pixels that differ but within
tolerance in blue-green; masked pixels within tolerance tinted violet; bad
pixels on a yellow -> orange -> red -> magenta ramp by log-magnitude (from
the pixel's tolerance up to 255 levels); NaN/inf mismatches white; ignored rectangles striped navy.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from renderer.atomic import write_bytes_atomic, write_text_atomic
from renderer.imagediff.compare import PEAK_LEVELS, DiffResult
from renderer.imagediff.io import Image, png_bytes
from renderer.imagediff.spots import SPOT_SIZE, find_spots

JSON_VERSION = 1
LEVELS_NOTE = "8-bit levels: |a-b|*255 on values normalised to [0,1]"

_RAMP_STOPS = np.array([0.0, 1 / 3, 2 / 3, 1.0])
_RAMP_RGB = np.array([[255, 255, 0], [255, 140, 0], [230, 0, 0], [255, 0, 255]], dtype=np.float64)
WITHIN_RGB = (40, 150, 160)
MASKED_RGB = (130, 80, 180)
NONFINITE_RGB = (255, 255, 255)


def ramp(t: np.ndarray) -> np.ndarray:
    """Colour ramp for t in [0,1] -> (..., 3) float RGB 0..255."""
    t = np.clip(t, 0.0, 1.0)
    return np.stack([np.interp(t, _RAMP_STOPS, _RAMP_RGB[:, c]) for c in range(3)], axis=-1)


def _grey(image: Image, y0: int = 0, y1: int | None = None) -> np.ndarray:
    """Rows y0:y1 of the image as float32 grey levels in [0, 255] (the heatmap's background)."""
    band = image.data[y0:y1]
    lv = band.astype(np.float32) * np.float32(image.levels_per_unit)
    lv = np.clip(np.nan_to_num(lv, nan=0.0, posinf=PEAK_LEVELS, neginf=0.0), 0.0, PEAK_LEVELS)
    if image.channels >= 3:
        # Rec. 709 luma: the heatmap background only needs to be recognisable.
        return lv[:, :, 0] * 0.2126 + lv[:, :, 1] * 0.7152 + lv[:, :, 2] * 0.0722
    return lv[:, :, 0]


def heatmap(a: Image, result: DiffResult) -> np.ndarray | None:
    """RGB uint8 (H,W,3) heatmap over A, or None when the images could not be compared.

    Drawn in bands of rows, in float32, so a 4096x4096 map stays well under a GB.
    """
    if not result.comparable or result.pixel_map is None:
        return None
    height, width = result.pixel_map.shape
    out = np.empty((height, width, 3), np.uint8)
    rows = max(1, (1 << 20) // width)
    for y0 in range(0, height, rows):
        y1 = min(height, y0 + rows)
        out[y0:y1] = _heat_band(a, result, y0, y1)
    return out


def _heat_band(a: Image, result: DiffResult, y0: int, y1: int) -> np.ndarray:
    base = 25.0 + 0.35 * _grey(a, y0, y1)
    out = np.repeat(base[:, :, None], 3, axis=2)
    diff = result.pixel_map[y0:y1].astype(np.float64) * result.levels_per_unit
    bad, ignored, masked = result.bad[y0:y1], result.ignored[y0:y1], result.masked[y0:y1]

    within = (diff > 0) & ~bad & ~ignored
    out[within] = 0.45 * out[within] + 0.55 * np.array(WITHIN_RGB)
    masked_ok = masked & ~bad
    out[masked_ok] = 0.6 * out[masked_ok] + 0.4 * np.array(MASKED_RGB)

    finite_bad = bad & np.isfinite(diff)
    # Log scale from the pixel's own tolerance up to full scale: a slip just past
    # the threshold and a 255-level hole must both be visible and distinct.
    o = result.options
    tol = np.where(masked, o.mask_threshold, o.threshold)[finite_bad]
    lo = np.log1p(np.minimum(tol, PEAK_LEVELS - 1.0))
    t = (np.log1p(diff[finite_bad]) - lo) / np.maximum(math.log1p(PEAK_LEVELS) - lo, 1e-9)
    out[finite_bad] = ramp(t)
    out[bad & ~np.isfinite(diff)] = NONFINITE_RGB

    if ignored.any():
        yy, xx = np.indices(ignored.shape)
        yy += y0
        stripes = ((xx + yy) // 4) % 2 == 0
        out[ignored] = 0.3 * out[ignored]
        out[ignored & stripes] = (20, 20, 70)
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


def legend_counts(result: DiffResult) -> dict[str, int]:
    """Pixels of each heatmap colour (the legend's counts): the classes the heatmap draws, in pixels."""
    if not result.comparable or result.pixel_map is None:
        return {}
    bad, ignored, masked = result.bad, result.ignored, result.masked
    differs = result.pixel_map != 0
    nonfinite = 0
    if result.pixel_map.dtype.kind == "f":
        nonfinite = int(np.count_nonzero(bad & ~np.isfinite(result.pixel_map)))
    return {"within": int(np.count_nonzero(differs & ~bad & ~ignored & ~masked)),
            "masked": int(np.count_nonzero(masked & ~bad)),
            "bad": int(result.bad_pixels) - nonfinite, "nonfinite": nonfinite,
            "ignored": int(result.ignored_pixels)}


def _num(value: float | None) -> float | None:
    # JSON has no inf/NaN: they become null (see docs/diff.md for what null means per field).
    if value is None or not math.isfinite(value):
        return None
    return float(value)


def result_dict(result: DiffResult, a: Image, b: Image, mask_file: str | None = None) -> dict:
    """The JSON report: every field documented in docs/diff.md."""
    o = result.options
    return {
        "version": JSON_VERSION,
        "equal": bool(result.equal),
        "comparable": bool(result.comparable),
        "reason": result.kind,
        "detail": result.reason,
        "summary": result.summary(),
        "files": {"a": a.source, "b": b.source, "mask": mask_file},
        "size": {"a": list(result.size_a), "b": list(result.size_b)},
        "channels": {"a": result.channels_a, "b": result.channels_b},
        "formats": {"a": a.describe(), "b": b.describe()},
        "units": LEVELS_NOTE,
        "metric": o.metric,
        "alpha": o.alpha,
        "thresholds": {
            "threshold": o.threshold,
            "mask_threshold": o.mask_threshold,
            "max_bad": str(o.max_bad),
            "allowed_bad": result.allowed_bad,
            "ignore": [str(r) for r in o.ignore],
            "fail_above": o.fail_above,
            "shift": o.shift,
            "shift_mode": o.shift_mode if o.shift else None,
        },
        "frames": {"a": a.frame_count, "b": b.frame_count, "compared": result.frames if result.comparable else 0,
                   "reported": result.frame, "bad_pixels": list(result.frame_bad_pixels) or None},
        "compared_channels": list(result.compared_channels),
        "pixels": result.pixels,
        "compared_pixels": result.compared_pixels,
        "ignored_pixels": result.ignored_pixels,
        "masked_pixels": result.masked_pixels,
        "bad_pixels": result.bad_pixels,
        "bad_fraction": result.bad_fraction,
        "fail_above_pixels": result.fail_above_pixels,
        "unshifted_bad_pixels": result.unshifted_bad_pixels,
        "max_abs": _num(result.max_abs),
        "mean_abs": _num(result.mean_abs),
        "rmse": _num(result.rmse),
        "psnr": _num(result.psnr),
        "flip_mean": _num(result.flip_mean),
        "gate": {"value": _num(result.gate_value), "limit": _num(result.gate_limit)},
        "spot_size": SPOT_SIZE,
        "spots": [dict(s, max_abs=_num(s["max_abs"])) for s in find_spots(result)],
    }


def json_text(data: dict) -> str:
    return json.dumps(data, indent=2, allow_nan=False) + "\n"


def _stat_rows(data: dict) -> list[tuple[str, str]]:
    def f(v, unit=""):
        if v is None:
            return "—"
        if isinstance(v, float):
            return f"{v:.6g}{unit}"
        return f"{v}{unit}"

    th = data["thresholds"]
    rows = [
        ("result", "EQUAL" if data["equal"] else "DIFFERENT"),
        ("reason", data["detail"] if data["reason"] is None else f'{data["reason"]}: {data["detail"]}'),
        ("A", f'{data["files"]["a"]} ({data["formats"]["a"]})'),
        ("B", f'{data["files"]["b"]} ({data["formats"]["b"]})'),
        ("metric", data["metric"]),
        ("alpha", {"premultiplied": "premultiplied: colour weighted by alpha, plus alpha",
                   "straight": "straight: stored colour and alpha as they are",
                   "ignore": "ignored: colour only"}[data["alpha"]]),
        ("threshold", f'{th["threshold"]:g} levels'),
    ]
    if data["files"]["mask"]:
        rows.append(("mask", f'{data["files"]["mask"]} (tolerance {th["mask_threshold"]:g} levels)'))
    if th["ignore"]:
        rows.append(("ignored rectangles", " ".join(th["ignore"])))
    if th["shift"]:
        rows.append(("motion", f'{"--shift" if th["shift_mode"] == "range" else "--offset-match"} {th["shift"]}'
                               f' ({data["unshifted_bad_pixels"]} bad pixels without it)'))
    fr = data["frames"]
    if max(fr["a"], fr["b"]) > 1:
        rows.append(("frames", f'A {fr["a"]}, B {fr["b"]}; figures of frame {fr["reported"] + 1}'
                               + (f'; bad pixels per frame {fr["bad_pixels"]}' if fr["bad_pixels"] else "")))
    if data["comparable"]:
        rows += [
            ("max bad", f'{th["max_bad"]} (= {th["allowed_bad"]} pixels)'),
            ("bad pixels", f'{data["bad_pixels"]} of {data["compared_pixels"]} compared '
                           f'({100 * data["bad_fraction"]:.4g}%)'),
            ("ignored / masked pixels", f'{data["ignored_pixels"]} / {data["masked_pixels"]}'),
            ("max abs", f(data["max_abs"], " levels")),
            ("mean abs", f(data["mean_abs"], " levels")),
            ("RMSE", f(data["rmse"], " levels")),
            ("PSNR", "∞ (identical)" if data["psnr"] is None and data["rmse"] == 0 else f(data["psnr"], " dB")),
        ]
        if data["flip_mean"] is not None:
            rows.append(("mean FLIP", f(data["flip_mean"])))
    return rows


def legend_html(counts: dict[str, int] | None = None) -> str:
    """The heatmap's colours explained, each with its count of pixels, as one HTML paragraph."""
    from renderer.reports.page import swatch as _swatch

    counts = counts or {}

    def n(key: str) -> str:
        return f" ({counts[key]:,} px)" if key in counts else ""

    ramp_css = ",".join(f"rgb{tuple(int(c) for c in rgb)}" for rgb in _RAMP_RGB)
    return (
        '<p class="legend">heatmap:'
        f'{_swatch(WITHIN_RGB)}differs within tolerance{n("within")}'
        f'{_swatch(MASKED_RGB)}masked, within mask tolerance{n("masked")}'
        f'<span class="swatch" style="width:6em;background:linear-gradient(90deg,{ramp_css})"></span>'
        f'bad, threshold → 255 levels (log scale){n("bad")}'
        f'{_swatch(NONFINITE_RGB)}NaN/inf mismatch{n("nonfinite")}'
        f'{_swatch((20, 20, 70))}ignored{n("ignored")}</p>')


def html_page(data: dict, a: Image, b: Image, heat: np.ndarray | None, title: str | None = None,
              result: DiffResult | None = None) -> str:
    """Self-contained HTML (renderer/reports/diff_page.py): verdict, A, B, heatmap, crops, flip, statistics.

    The crops need `result` (which pixels are bad, by how much); without it the page says there are none.
    """
    from renderer.reports.diff_page import page

    legend = legend_html(legend_counts(result) if result is not None else None) if heat is not None else ""
    return page(data, a, b, heat, result, rows=_stat_rows(data), legend=legend, title=title)


def write_heatmap(path: str | Path, heat: np.ndarray) -> None:
    write_bytes_atomic(path, png_bytes(heat))


def write_json(path: str | Path, data: dict) -> None:
    write_text_atomic(path, json_text(data))


def write_html(path: str | Path, text: str) -> None:
    write_text_atomic(path, text)
