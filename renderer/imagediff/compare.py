"""Image difference statistics and the pass/fail gate, in plain numpy.

Takes two `Image`s (see io.py), `DiffOptions` (threshold, max-bad, fail-above,
shift, metric, alpha mode, ignore rectangles, mask tolerance) and an optional boolean mask.
Hands on a `DiffResult`: whether the images are equal within tolerance, the
counts and statistics that decided it, and the per-pixel maps (difference,
bad, ignored, masked) the report draws from.

All differences are in 8-bit levels: |a-b|*255 on values normalised to [0,1],
so a threshold of 1 means "one 8-bit step" whether the inputs are 8-bit PNGs,
16-bit PNGs or float arrays. Channel layouts are compared by value (grey is RGB
with equal channels, no alpha is opaque; bands.py); by default colour is
weighted by alpha (premultiplied), so the colour of a fully transparent pixel
never counts. A pixel's difference is its largest channel difference (alpha
included); the statistics leave alpha out when both images are opaque. The
frames of animated PNGs are compared one by one. A size or frame-count mismatch
is not an error but a difference. Every unequal result names its `kind`, what a
CI script branches on: `pixels`, `size`, `layout` (only the alpha channel that
one image does not store differs) or `frames`.
"""

from __future__ import annotations

import math
import re
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace

import numpy as np

from renderer.errors import InputError
from renderer.imagediff import bands, forked, netchange, shift
from renderer.imagediff.bands import ALPHA_MODES
from renderer.imagediff.io import Image
from renderer.imagediff.shift import MAX_SHIFT, SHIFT_MODES

METRICS = ("abs", "rmse", "flip")
REASONS = ("pixels", "size", "layout", "frames")
# FLIP sees colour only: translucent images are composited over each of these, and the larger error counts.
FLIP_BACKGROUNDS = ((0.0, "black"), (1.0, "white"))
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
    fail_above: float | None = None  # levels; any pixel beyond fails, whatever max_bad allows
    shift: int = 0  # motion tolerance in pixels (see shift.py)
    shift_mode: str = "range"  # "range" (--shift) or "offset" (--offset-match)
    alpha: str = "premultiplied"  # bands.ALPHA_MODES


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
    reason: str  # the verdict in words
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
    compared_channels: tuple[str, ...] = ()
    fail_above_pixels: int = 0
    unshifted_bad_pixels: int | None = None
    pixel_map: np.ndarray | None = field(default=None, repr=False)
    levels_per_unit: float = 1.0
    bad: np.ndarray | None = field(default=None, repr=False)
    ignored: np.ndarray | None = field(default=None, repr=False)
    masked: np.ndarray | None = field(default=None, repr=False)
    kind: str | None = None  # REASONS: what made it unequal; None when equal
    frames: int = 1  # frames compared (animated PNGs)
    frame: int = 0  # the frame these statistics are of (the first unequal one, else the one with most bad)
    frame_bad_pixels: tuple[int, ...] = ()  # bad pixels per frame, when there are several
    _diff: np.ndarray | None = field(default=None, repr=False)

    @property
    def diff(self) -> np.ndarray | None:
        """The judged per-pixel difference in levels, float64 (H,W); built on first use."""
        if self._diff is None and self.pixel_map is not None:
            self._diff = self.pixel_map.astype(np.float64) * self.levels_per_unit
        return self._diff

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
            motion = ""
            if o.shift:
                motion = f", {'shift' if o.shift_mode == 'range' else 'offset-match'} {o.shift}"
            gate = (f"{self.bad_pixels} bad pixels of {self.compared_pixels} "
                    f"(allowed {self.allowed_bad}, threshold {o.threshold:g} levels{motion})")
        if self.kind == "layout":
            gate = f"{self.reason}: {gate}"
        if self.frames > 1:
            gate = f"frame {self.frame + 1} of {self.frames}: {gate}"
        if o.fail_above is not None:
            gate += f", {self.fail_above_pixels} above fail-above {o.fail_above:g}"
        extra = f", flip mean {self.flip_mean:.4f}" if self.flip_mean is not None else ""
        return (f"{gate}; max {_fmt(self.max_abs)} levels, rmse {_fmt(self.rmse)}, "
                f"psnr {_fmt(self.psnr, 'inf' if self.rmse == 0 else 'n/a')} dB{extra}")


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


def _cut(levels: float, c: bands.Common, exact: bool = False):
    """The largest value in the common unit that is still within `levels` (+ EPSILON); `exact` for a
    map that holds fractions of an integer unit."""
    limit = (levels + EPSILON) / c.levels_per_unit
    if c.dtype.kind == "f" or exact:
        return limit
    return min(math.floor(limit), int(np.iinfo(c.dtype).max))


def _range_cut(o: DiffOptions, c: bands.Common, masked: np.ndarray):
    """The range test's shortcut (shift.py): the smallest tolerance any pixel is judged at, in the unit."""
    smallest = min([o.threshold] + ([o.mask_threshold] if masked.any() else [])
                   + ([o.fail_above] if o.fail_above is not None else []))
    return _cut(smallest, c) if c.dtype.kind == "u" else None


def compare(a: Image, b: Image, options: DiffOptions | None = None,
            mask: np.ndarray | None = None, mask_source: str | None = None, processes: bool = False) -> DiffResult:
    """Compare A (the reference) with B under `options`; `mask` is boolean (H,W) or None. With `processes`
    (the CLI's choice, a process of its own) the net change of `--shift` on a big image runs in a forked
    child (forked.py), otherwise on a thread: the same result.

    Works band by band in the images' own integer unit when it can (see bands.py);
    floats only for float inputs and for the final statistics. Animated images are
    compared frame by frame; the result holds the first unequal frame's statistics.
    """
    o = options or DiffOptions()
    if o.metric not in METRICS:
        raise InputError(f"unknown metric {o.metric!r} (choose from {', '.join(METRICS)})", key="metric")
    if o.alpha not in ALPHA_MODES:
        raise InputError(f"unknown alpha mode {o.alpha!r} (choose from {', '.join(ALPHA_MODES)})", key="alpha")
    if o.shift_mode not in SHIFT_MODES:
        raise InputError(f"unknown shift mode {o.shift_mode!r} (choose from {', '.join(SHIFT_MODES)})",
                         key="shift")
    if o.shift and o.metric != "abs":
        raise InputError(f"works only with metric abs, not {o.metric}", key="shift")
    if not 0 <= o.shift <= MAX_SHIFT:
        raise InputError(f"must be between 0 and {MAX_SHIFT} pixels, not {o.shift}", key="shift")
    base = dict(options=o, size_a=(a.width, a.height), size_b=(b.width, b.height),
                channels_a=a.channels, channels_b=b.channels)
    if (a.width, a.height) != (b.width, b.height):
        return DiffResult(equal=False, comparable=False, kind="size",
                          reason=f"size differs: A is {a.width}x{a.height}, B is {b.width}x{b.height}",
                          **base)
    if a.frame_count != b.frame_count:
        def frames(img):
            return f"{img.frame_count} frame{'s' if img.frame_count > 1 else ''}"
        return DiffResult(equal=False, comparable=False, kind="frames", frames=min(a.frame_count, b.frame_count),
                          reason=f"frame count differs: A has {frames(a)}, B has {frames(b)}", **base)
    if a.frame_count > 1:
        results = [_compare_one(a.frame(i), b.frame(i), o, mask, mask_source, processes)
                   for i in range(a.frame_count)]
        unequal = [i for i, r in enumerate(results) if not r.equal]
        pick = unequal[0] if unequal else max(range(len(results)), key=lambda i: results[i].bad_pixels)
        chosen = results[pick]
        chosen.frames, chosen.frame = len(results), pick
        chosen.frame_bad_pixels = tuple(r.bad_pixels for r in results)
        return chosen
    return _compare_one(a, b, o, mask, mask_source, processes)


def _compare_one(a: Image, b: Image, o: DiffOptions, mask, mask_source, processes: bool = False) -> DiffResult:
    """One frame of A against the same frame of B (same size)."""
    base = dict(options=o, size_a=(a.width, a.height), size_b=(b.width, b.height),
                channels_a=a.channels, channels_b=b.channels)
    height, width = a.height, a.width
    shape = (height, width)
    if mask is not None:
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != shape:
            raise InputError(f"mask is {mask.shape[1]}x{mask.shape[0]} but the images are "
                             f"{a.width}x{a.height}", file=mask_source, key=None if mask_source else "mask")
    c = bands.common(a, b, o.alpha)
    ignored = ignore_map(shape, o.ignore)
    judged = ~ignored
    masked = (mask & judged) if mask is not None else np.zeros(shape, dtype=bool)
    n_judged = int(np.count_nonzero(judged))
    shifted = bool(o.shift) and o.metric == "abs"
    # Two threads, one a core, so that neither waits for a core the other holds: B's planes are made
    # beside A's (their fresh memory, not their arithmetic, is most of that time), and under --shift the
    # tests read the images independently (numpy releases the GIL): on the second thread the net change
    # starts at once, beside the plain differences, and then takes the window range test's bands that
    # this thread has not reached (shift.py).
    pool = ThreadPoolExecutor(1) if shifted or height * width >= bands.BAND_SAMPLES else None
    net = None
    try:
        # What the passes read: in integer units each image's planes whole, converted once (bands.Planar).
        making_b = pool.submit(bands.planar, b, c) if pool is not None else None
        src_a = bands.planar(a, c)
        src_b = making_b.result() if making_b is not None else bands.planar(b, c)
        range_pool = pool
        if shifted and o.shift_mode == "range":
            net_args = (src_a, src_b, c, o.shift, o.threshold / c.levels_per_unit, ignored)
            if processes and forked.available(height * width):
                # The net change, then range bands, in a child process (forked.py: no interpreter lock between
                # the two tests); this process's one thread takes range bands beside it.
                net = forked.Forked(net_args, _range_cut(o, c, masked))
                range_pool = None
            else:
                net = pool.submit(netchange.unexplained, *net_args)
        return _judge(a, b, o, c, base, shape, ignored, judged, masked, n_judged, mask, mask_source, range_pool,
                      net, src_a, src_b)
    finally:
        if isinstance(net, forked.Forked):
            net.cancel()
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)


def _judge(a: Image, b: Image, o: DiffOptions, c: bands.Common, base: dict, shape, ignored, judged, masked,
           n_judged: int, mask, mask_source, pool, net, src_a, src_b) -> DiffResult:
    """The plain differences and their statistics, the motion tests' map (`net`: the net change under
    way on `pool`), the gate."""
    height, width = shape

    # Per compared channel: sum, sum of squares, and the same over masked pixels (for the rmse gate).
    nch = len(c.names)
    sums = [0.0] * nch
    squares = [0.0] * nch
    m_sums = [0.0] * nch
    m_squares = [0.0] * nch
    translucent = 0  # judged pixels where either alpha is not full scale
    direct = np.empty(shape, dtype=c.dtype)
    for y0 in range(0, height, c.rows_per_band(width)):
        y1 = min(height, y0 + c.rows_per_band(width))
        pa, pb = bands.planes(src_a, c, y0, y1), bands.planes(src_b, c, y0, y1)
        pm, diffs = bands.pixel_max(pa, pb, c.dtype)
        direct[y0:y1] = pm
        jb = judged[y0:y1]
        if c.alpha:
            for p in (pa[-1], pb[-1]):
                if not np.isscalar(p):
                    translucent += int(np.count_nonzero((p != c.dtype.type(c.full)) & jb))
        # Only pixels that differ add to the sums: usually a small share of a golden.
        nz = (pm != 0) & jb
        if not nz.any():
            continue
        mz = nz & masked[y0:y1]
        for k, d in enumerate(diffs):
            g = d[nz].astype(np.float64 if c.dtype.kind == "f" else np.int64)
            sums[k] += float(g.sum())
            squares[k] += float(np.square(g).sum())
            if mz.any():
                gm = d[mz].astype(np.float64 if c.dtype.kind == "f" else np.int64)
                m_sums[k] += float(gm.sum())
                m_squares[k] += float(np.square(gm).sum())

    # Statistics over RGB (or grey) only when both alphas are opaque: a constant alpha
    # would only dilute RMSE and mean.
    stat_ch = nch if (c.alpha and translucent) else (nch - 1 if c.alpha else nch)
    compared_channels = c.names[:stat_ch]
    lpu = c.levels_per_unit
    with np.errstate(invalid="ignore", over="ignore"):
        if n_judged:
            count = n_judged * stat_ch
            max_abs = float(direct[judged].max()) * lpu
            mean_abs = sum(sums[:stat_ch]) / count * lpu
            rmse = math.sqrt(sum(squares[:stat_ch]) / count) * lpu
        else:
            max_abs = mean_abs = rmse = 0.0
    if math.isnan(rmse):
        rmse = math.inf
    # PSNR is infinite for identical images (and meaningless for non-finite RMSE): None then.
    psnr = float(20.0 * math.log10(PEAK_LEVELS / rmse)) if 0.0 < rmse < math.inf else None

    flip_mean = None
    unshifted_bad = None
    cut_t, cut_m = _cut(o.threshold, c), _cut(o.mask_threshold, c)
    if o.metric == "flip":
        pixel_map = flip_map(a, b, o.alpha)
        flip_mean = float(pixel_map[judged].mean() / PEAK_LEVELS) if n_judged else 0.0
        if direct.dtype.kind == "f":
            # FLIP is shown a non-finite value as black; NaN or inf in one image only is still an infinite
            # difference, bad under every metric.
            pixel_map = np.where(np.isinf(direct), np.inf, pixel_map)
        pixel_lpu = 1.0
        cut_t, cut_m = o.threshold + EPSILON, o.mask_threshold + EPSILON
    elif o.shift:
        unshifted_bad = int(np.count_nonzero(_over(direct, masked, judged, cut_t, cut_m)))
        if isinstance(net, forked.Forked):
            pixel_map = net.range_map()
        else:
            pixel_map = shift.shifted_map(src_a, src_b, c, o.shift, o.shift_mode, cut=_range_cut(o, c, masked),
                                          pool=pool)
        moved_off = net.result() if net is not None else None
        pixel_lpu = lpu
        if moved_off is not None:
            # A move conserves what it carries (netchange.py): where a tile's net change is more than
            # any move explains, a pixel's plain difference counts, not its distance from the window range.
            # Band by band: the temporaries stay small and are reused (whole-image ones are fresh memory,
            # whose first touch costs more than the arithmetic).
            step = c.rows_per_band(width)
            for y0 in range(0, height, step):
                off = moved_off[y0:y0 + step]
                if off.any():
                    part = pixel_map[y0:y0 + step]
                    np.maximum(part, np.where(off, direct[y0:y0 + step], 0).astype(part.dtype), out=part)
        if pixel_map.dtype.kind == "f" and c.dtype.kind == "u":
            # The range test's map holds fractions of a unit (its curvature allowance is in eighths).
            cut_t, cut_m = _cut(o.threshold, c, exact=True), _cut(o.mask_threshold, c, exact=True)
    else:
        pixel_map, pixel_lpu = direct, lpu
    bad = _over(pixel_map, masked, judged, cut_t, cut_m)
    n_bad = int(np.count_nonzero(bad))

    n_fatal = 0
    if o.fail_above is not None:
        # Above the cap a pixel fails whatever --max-bad allows; the mask tolerance, where
        # it is higher, still covers its pixels.
        cap = (o.fail_above + EPSILON if o.metric == "flip"
               else _cut(o.fail_above, c, exact=pixel_map.dtype.kind == "f"))
        n_fatal = int(np.count_nonzero(_over(pixel_map, masked, judged, cap, max(cap, cut_m))))

    allowed = o.max_bad.allowed(n_judged)
    if o.metric == "rmse":
        # The mask relaxes the RMSE gate by leaving masked pixels out of it.
        gate_n = (n_judged - int(np.count_nonzero(masked))) * stat_ch
        gate_sq = sum(squares[:stat_ch]) - sum(m_squares[:stat_ch])
        with np.errstate(invalid="ignore"):
            gate_value = math.sqrt(max(gate_sq, 0.0) / gate_n) * lpu if gate_n else 0.0
        if math.isnan(gate_value):
            gate_value = math.inf
        gate_limit = o.threshold
        equal = gate_value <= gate_limit + EPSILON
    else:
        gate_value, gate_limit = float(n_bad), float(allowed)
        equal = n_bad <= allowed
    if n_fatal:
        equal = False

    kind = None if equal else "pixels"
    if equal:
        reason = "within tolerance"
    elif a.has_alpha != b.has_alpha and o.alpha != "ignore" and _compare_one(
            a, b, replace(o, alpha="ignore"), mask, mask_source).equal:
        # Computed, not assumed: the colour alone is within tolerance, so what differs is the alpha
        # channel that one image does not store (it counts as opaque).
        kind = "layout"
        without, having = ("B", "A") if a.has_alpha else ("A", "B")
        reason = f"{without} has no alpha channel (opaque) and {having}'s alpha differs from it"
    elif n_fatal:
        reason = f"{n_fatal} pixels more than {o.fail_above:g} levels off (fail-above)"
    elif o.metric == "rmse":
        reason = f"rmse {gate_value:.4g} exceeds {gate_limit:g} levels"
    else:
        reason = f"{n_bad} bad pixels, {allowed} allowed"
    return DiffResult(
        equal=equal, comparable=True, reason=reason, kind=kind, **base,
        pixels=a.width * a.height, compared_pixels=n_judged, ignored_pixels=int(np.count_nonzero(ignored)),
        masked_pixels=int(np.count_nonzero(masked)), bad_pixels=n_bad, allowed_bad=allowed,
        max_abs=max_abs, mean_abs=mean_abs, rmse=rmse, psnr=psnr,
        gate_value=gate_value, gate_limit=gate_limit, flip_mean=flip_mean,
        compared_channels=compared_channels, fail_above_pixels=n_fatal, unshifted_bad_pixels=unshifted_bad,
        pixel_map=pixel_map, levels_per_unit=pixel_lpu, bad=bad, ignored=ignored, masked=masked,
    )


def _over(pixel_map: np.ndarray, masked: np.ndarray, judged: np.ndarray, cut, mask_cut) -> np.ndarray:
    """Judged pixels above their tolerance: `cut` outside the mask, `mask_cut` inside it."""
    over = np.where(masked, pixel_map > mask_cut, pixel_map > cut) if masked.any() else pixel_map > cut
    over &= judged
    return over


def flip_map(a: Image, b: Image, alpha: str = "premultiplied") -> np.ndarray:
    """Per-pixel NVIDIA FLIP error scaled to levels (FLIP's 0..1 times 255), A as reference.

    FLIP judges colour only: grey is spread to RGB. Unless alpha is ignored, images
    with alpha are composited over black and over white (FLIP_BACKGROUNDS) and the
    larger error of the two counts, so a change is seen whatever it is shown over.
    With `alpha="ignore"`, the stored colour as it is. Inputs within [0,1] are
    treated as sRGB LDR; anything brighter as linear HDR.
    """
    try:
        import flip_evaluator
    except ImportError:
        raise InputError("metric flip needs the flip-evaluator package: install renderer[flip] "
                         "(pip install flip-evaluator)", key="metric") from None

    composite = alpha != "ignore" and (a.has_alpha or b.has_alpha)

    def prepare(img: Image, background: float) -> np.ndarray:
        lv = img.levels / PEAK_LEVELS
        rgb = lv[:, :, :-1] if img.has_alpha else lv
        if rgb.shape[2] == 1:
            rgb = np.repeat(rgb, 3, axis=2)
        if composite and img.has_alpha:
            weight = np.clip(lv[:, :, -1:], 0.0, 1.0)
            rgb = rgb * weight + background * (1.0 - weight)
        rgb = np.nan_to_num(rgb, nan=0.0, posinf=0.0, neginf=0.0)
        return np.ascontiguousarray(np.maximum(rgb, 0.0), dtype=np.float32)

    worst = None
    for background, _name in FLIP_BACKGROUNDS if composite else ((0.0, "none"),):
        ref, test = prepare(a, background), prepare(b, background)
        hdr = bool(ref.max(initial=0.0) > 1.0 or test.max(initial=0.0) > 1.0)
        error_map, _mean, _params = flip_evaluator.evaluate(ref, test, "HDR" if hdr else "LDR",
                                                            applyMagma=False)
        err = np.asarray(error_map, dtype=np.float64).reshape(a.height, a.width)
        worst = err if worst is None else np.maximum(worst, err)
    return worst * PEAK_LEVELS
