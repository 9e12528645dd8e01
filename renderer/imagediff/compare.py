"""Image difference statistics and the pass/fail gate, in plain numpy.

Takes two `Image`s (in levels, see io.py), `DiffOptions` (threshold, max-bad,
metric, ignore rectangles, mask tolerance) and an optional boolean mask.
Hands on a `DiffResult`: whether the images are equal within tolerance, the
counts and statistics that decided it, and the per-pixel maps (difference,
bad, ignored, masked) the report draws from.

All differences are in 8-bit levels: |a-b|*255 on values normalised to [0,1],
so a threshold of 1 means "one 8-bit step" whether the inputs are 8-bit PNGs,
16-bit PNGs or float arrays. A pixel's difference is its largest channel
difference (alpha included). A size or channel-count mismatch is not an error
but a difference: the result is unequal with a plain `reason`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from renderer.errors import InputError
from renderer.imagediff.io import Image

METRICS = ("abs", "rmse", "flip")
PEAK_LEVELS = 255.0
# A difference this close above the threshold counts as within it. It absorbs
# float rounding: a float32 image holding k/255 exactly as well as float32 can
# is ~1.5e-5 levels off the 8-bit k, while one 16-bit step is 1/257 ~ 0.0039.
EPSILON = 1e-4


@dataclass(frozen=True)
class Rect:
    x: int
    y: int
    w: int
    h: int

    def __str__(self) -> str:
        return f"{self.x},{self.y},{self.w},{self.h}"


@dataclass(frozen=True)
class MaxBad:
    """How many bad pixels are allowed: a count, or a percentage of the compared pixels."""

    count: int | None = None
    percent: float | None = None

    def allowed(self, compared_pixels: int) -> int:
        if self.percent is not None:
            # The tiny slack keeps e.g. 0.1% of 1000 pixels at 1, not 0, despite float rounding.
            return int(math.floor(self.percent / 100.0 * compared_pixels + 1e-9))
        return int(self.count or 0)

    def __str__(self) -> str:
        if self.percent is not None:
            return f"{self.percent:g}%"
        return str(self.count or 0)


@dataclass(frozen=True)
class DiffOptions:
    threshold: float = 0.0
    max_bad: MaxBad = field(default_factory=MaxBad)
    mask_threshold: float = 255.0
    metric: str = "abs"
    ignore: tuple[Rect, ...] = ()


def parse_max_bad(text: str | int | float) -> MaxBad:
    """'N' (a pixel count) or 'P%' (a percentage of compared pixels); ValueError if neither."""
    if isinstance(text, bool):
        raise ValueError("max-bad must be a count N or a percentage P%")
    if isinstance(text, int):
        if text < 0:
            raise ValueError("max-bad must not be negative")
        return MaxBad(count=text)
    if isinstance(text, float):
        raise ValueError("max-bad as a number must be a whole count; write a percentage as 'P%'")
    s = str(text).strip()
    m = re.fullmatch(r"(\d+(?:\.\d*)?|\.\d+)\s*%", s)
    if m:
        pct = float(m.group(1))
        if not 0.0 <= pct <= 100.0:
            raise ValueError(f"max-bad percentage must be between 0% and 100%, not {s}")
        return MaxBad(percent=pct)
    if re.fullmatch(r"\d+", s):
        return MaxBad(count=int(s))
    raise ValueError(f"max-bad must be a count N or a percentage P%, not {s!r}")


def parse_rect(text: str) -> Rect:
    """'X,Y,W,H' in pixels, X,Y >= 0 and W,H > 0; ValueError otherwise."""
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != 4 or not all(re.fullmatch(r"-?\d+", p) for p in parts):
        raise ValueError(f"a rectangle is X,Y,W,H in whole pixels, not {text!r}")
    x, y, w, h = (int(p) for p in parts)
    if x < 0 or y < 0:
        raise ValueError(f"rectangle {text!r}: X and Y must not be negative")
    if w <= 0 or h <= 0:
        raise ValueError(f"rectangle {text!r}: W and H must be positive")
    return Rect(x, y, w, h)


def parse_levels(text: str | float, what: str = "threshold") -> float:
    """A non-negative finite number of levels; ValueError otherwise."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a number of levels, not {text!r}") from None
    if not math.isfinite(value) or value < 0:
        raise ValueError(f"{what} must be a finite number >= 0, not {text!r}")
    return value


@dataclass
class DiffResult:
    """What compare() found. Statistics are None when the images could not be compared."""

    equal: bool
    comparable: bool
    reason: str
    options: DiffOptions
    size_a: tuple[int, int]
    size_b: tuple[int, int]
    channels_a: int
    channels_b: int
    pixels: int = 0
    compared_pixels: int = 0
    ignored_pixels: int = 0
    masked_pixels: int = 0
    bad_pixels: int = 0
    allowed_bad: int = 0
    max_abs: float | None = None
    mean_abs: float | None = None
    rmse: float | None = None
    psnr: float | None = None
    gate_value: float | None = None
    gate_limit: float | None = None
    flip_mean: float | None = None
    diff: np.ndarray | None = field(default=None, repr=False)
    bad: np.ndarray | None = field(default=None, repr=False)
    ignored: np.ndarray | None = field(default=None, repr=False)
    masked: np.ndarray | None = field(default=None, repr=False)

    @property
    def bad_fraction(self) -> float:
        return self.bad_pixels / self.compared_pixels if self.compared_pixels else 0.0

    def summary(self) -> str:
        """One line for humans: equal/different, and the numbers that decided it."""
        return ("equal: " if self.equal else "different: ") + self.details()

    def details(self) -> str:
        """The numbers that decided the verdict, without the verdict word."""
        if not self.comparable:
            return self.reason
        o = self.options
        if o.metric == "rmse":
            gate = f"rmse {_fmt(self.gate_value)} levels (limit {o.threshold:g})"
        else:
            gate = (f"{self.bad_pixels} bad pixels of {self.compared_pixels} "
                    f"(allowed {self.allowed_bad}, threshold {o.threshold:g} levels)")
        extra = f", flip mean {self.flip_mean:.4f}" if self.flip_mean is not None else ""
        return (f"{gate}; max {_fmt(self.max_abs)} levels, rmse {_fmt(self.rmse)}, "
                f"psnr {_fmt(self.psnr, 'inf')} dB{extra}")


def _fmt(value: float | None, none: str = "n/a") -> str:
    if value is None:
        return none
    return f"{value:.4g}"


def mask_from_image(mask: Image) -> np.ndarray:
    """Boolean (H,W): on where any colour channel is nonzero and, if present, alpha is nonzero.

    Alpha counts so that a painted RGBA mask with a transparent background works;
    an opaque black-and-white mask works the same as a grey one.
    """
    lv = mask.levels
    colour = lv[:, :, :-1] if mask.has_alpha else lv
    on = np.any(colour != 0, axis=2)
    if mask.has_alpha:
        on &= lv[:, :, -1] != 0
    return on


def ignore_map(shape: tuple[int, int], rects: tuple[Rect, ...] | list[Rect]) -> np.ndarray:
    """Boolean (H,W) true inside any rectangle; rectangles are clipped to the image."""
    ignored = np.zeros(shape, dtype=bool)
    for r in rects:
        ignored[r.y:r.y + r.h, r.x:r.x + r.w] = True
    return ignored


def channel_differences(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a-b| per channel in levels; equal values (even infinite) give 0, a NaN mismatch gives inf."""
    with np.errstate(invalid="ignore", over="ignore"):
        d = np.abs(a - b)
    same = (a == b) | (np.isnan(a) & np.isnan(b))
    d[same] = 0.0
    d[np.isnan(d)] = np.inf
    return d


def compare(a: Image, b: Image, options: DiffOptions | None = None,
            mask: np.ndarray | None = None, mask_source: str | None = None) -> DiffResult:
    """Compare A (the reference) with B under `options`; `mask` is boolean (H,W) or None."""
    o = options or DiffOptions()
    if o.metric not in METRICS:
        raise InputError(f"unknown metric {o.metric!r} (choose from {', '.join(METRICS)})", key="metric")
    base = dict(options=o, size_a=(a.width, a.height), size_b=(b.width, b.height),
                channels_a=a.channels, channels_b=b.channels)
    if (a.width, a.height) != (b.width, b.height):
        return DiffResult(equal=False, comparable=False,
                          reason=f"size differs: A is {a.width}x{a.height}, B is {b.width}x{b.height}",
                          **base)
    if a.channels != b.channels:
        return DiffResult(equal=False, comparable=False,
                          reason=f"channel count differs: A is {a.describe()}, B is {b.describe()}",
                          **base)
    shape = (a.height, a.width)
    if mask is not None:
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != shape:
            raise InputError(f"mask is {mask.shape[1]}x{mask.shape[0]} but the images are "
                             f"{a.width}x{a.height}", file=mask_source, key=None if mask_source else "mask")
    ignored = ignore_map(shape, o.ignore)
    judged = ~ignored
    masked = (mask & judged) if mask is not None else np.zeros(shape, dtype=bool)

    per_channel = channel_differences(a.levels, b.levels)
    abs_map = per_channel.max(axis=2)
    n_judged = int(judged.sum())

    flip_mean = None
    if o.metric == "flip":
        pixel_map = flip_map(a, b)
        flip_mean = float(pixel_map[judged].mean() / PEAK_LEVELS) if n_judged else 0.0
    else:
        pixel_map = abs_map

    tolerance = np.where(masked, o.mask_threshold, o.threshold)
    bad = (pixel_map > tolerance + EPSILON) & judged
    n_bad = int(bad.sum())

    if n_judged:
        sel = per_channel[judged]
        max_abs = float(abs_map[judged].max())
        mean_abs = float(sel.mean())
        rmse = float(np.sqrt(np.mean(np.square(sel))))
    else:
        max_abs = mean_abs = rmse = 0.0
    # PSNR is infinite for identical images (and meaningless for non-finite RMSE): None then.
    psnr = float(20.0 * math.log10(PEAK_LEVELS / rmse)) if 0.0 < rmse < math.inf else None

    allowed = o.max_bad.allowed(n_judged)
    if o.metric == "rmse":
        # The mask relaxes the RMSE gate by leaving masked pixels out of it.
        gate_sel = judged & ~masked
        gate_value = float(np.sqrt(np.mean(np.square(per_channel[gate_sel])))) if gate_sel.any() else 0.0
        gate_limit = o.threshold
        equal = gate_value <= gate_limit + EPSILON
    else:
        gate_value, gate_limit = float(n_bad), float(allowed)
        equal = n_bad <= allowed

    reason = "within tolerance" if equal else (
        f"rmse {gate_value:.4g} exceeds {gate_limit:g} levels" if o.metric == "rmse"
        else f"{n_bad} bad pixels, {allowed} allowed")
    return DiffResult(
        equal=equal, comparable=True, reason=reason, **base,
        pixels=a.width * a.height, compared_pixels=n_judged, ignored_pixels=int(ignored.sum()),
        masked_pixels=int(masked.sum()), bad_pixels=n_bad, allowed_bad=allowed,
        max_abs=max_abs, mean_abs=mean_abs, rmse=rmse, psnr=psnr,
        gate_value=gate_value, gate_limit=gate_limit, flip_mean=flip_mean,
        diff=pixel_map, bad=bad, ignored=ignored, masked=masked,
    )


def flip_map(a: Image, b: Image) -> np.ndarray:
    """Per-pixel NVIDIA FLIP error scaled to levels (FLIP's 0..1 times 255), A as reference.

    FLIP judges colour only: grey is spread to RGB and alpha is dropped. Inputs
    within [0,1] are treated as sRGB LDR; anything brighter as linear HDR.
    """
    try:
        import flip_evaluator
    except ImportError:
        raise InputError("metric flip needs the flip-evaluator package: install renderer[flip] "
                         "(pip install flip-evaluator)", key="metric") from None

    def prepare(img: Image) -> np.ndarray:
        lv = img.levels[:, :, :-1] if img.has_alpha else img.levels
        if lv.shape[2] == 1:
            lv = np.repeat(lv, 3, axis=2)
        rgb = np.nan_to_num(lv / PEAK_LEVELS, nan=0.0, posinf=0.0, neginf=0.0)
        return np.ascontiguousarray(np.maximum(rgb, 0.0), dtype=np.float32)

    ref, test = prepare(a), prepare(b)
    hdr = bool(ref.max(initial=0.0) > 1.0 or test.max(initial=0.0) > 1.0)
    error_map, _mean, _params = flip_evaluator.evaluate(ref, test, "HDR" if hdr else "LDR",
                                                        applyMagma=False)
    return np.asarray(error_map, dtype=np.float64).reshape(a.height, a.width) * PEAK_LEVELS
