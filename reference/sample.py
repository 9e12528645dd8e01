"""Texture sampling, part of the fragment stage: GLSL texture(sampler, uv) as lavapipe computes it.

Takes a `Texture` (its RGBA8 texels, filter, wrap, srgb), or a mipmapped one as `AtQuads` (with the
texture coordinates at each fragment's 2x2 quad, which the pipeline evaluates), and the fragments'
interpolated texture coordinates (N, 2) float32; hands the fragment twin (reference/shaders.py) the sampled
RGBA (N, 4) float32. Only what the scene format offers is modelled: filter nearest or linear, mip mode
the same or none, the implicit LOD only (no bias, no LOD clamp), wrap repeat / clamp (CLAMP_TO_EDGE) /
mirror (MIRRORED_REPEAT), UNORM and sRGB RGBA8. The mipmap rules: docs/textures.md, "The level of detail".

What lavapipe does, read in Mesa (src/gallium/auxiliary/gallivm: lp_bld_sample_soa.c
lp_build_sample_wrap_nearest, lp_bld_sample_aos.c lp_build_sample_wrap_nearest_int, lp_bld_arit.c,
lp_bld_format_srgb.c; the same in 22.3 and 25.x) and measured here (tests/test_textures.py) - each
step in float32, rounded as the GPU rounds it:
- u = s * W (one float32 multiply; W the width as a float), then per wrap mode:
  repeat, W a power of two: floor(u) & (W - 1); repeat, other W: trunc(min(fract(s), 1 - 2^-24) * W)
  with fract(s) = s - floor(s) (its clamp keeps a tiny negative s off texel W);
  clamp: clamp(trunc(u), 0, W - 1); mirror: m = |2 (s/2 - rne(s/2))| (NaN -> 0), min(trunc(m W), W - 1).
  t likewise with the height. Float to int is x86's cvttps2dq: out of int32 range gives -2^31.
- The texel's 8-bit channels to float: UNORM c * float32(1/255) (a multiply, not a divide); sRGB
  (r, g, b) by gallivm's polynomial (`SRGB_TO_LINEAR`), alpha as UNORM.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from renderer.scene.model import Texture

from . import rules

F32 = np.float32
_INT_MIN = -(2 ** 31)
_BELOW_ONE = F32(1.0 - 2.0 ** -24)  # clamp_fract: the largest float32 below 1
UNORM8_SCALE = F32(1.0) / F32(255.0)  # lp_build_unsigned_norm_to_float: float32(c) * (1/255)


def _fptosi(x: np.ndarray) -> np.ndarray:
    """float32 -> int32 rounding toward zero, as cvttps2dq: NaN and values outside int32 give -2^31."""
    x = np.asarray(x, np.float32)
    with np.errstate(invalid="ignore"):
        inside = np.isfinite(x) & (np.abs(x.astype(np.float64)) < 2.0 ** 31)
        return np.where(inside, np.trunc(np.where(inside, x, 0)), _INT_MIN).astype(np.int64)


def _power_of_two(size: int, pot: bool | None) -> bool:
    """Whether repeat takes the power-of-two formulas: lavapipe decides by the base level's size (`pot`), so a
    mip level keeps its texture's choice; without `pot`, by `size`."""
    return size & (size - 1) == 0 if pot is None else pot


def wrap_nearest(s: np.ndarray, size: int, wrap: str, pot: bool | None = None) -> np.ndarray:
    """The texel index along one axis of `size` texels that NEAREST filtering reads at coordinate s."""
    s = np.asarray(s, np.float32)
    length = F32(size)
    if wrap == "repeat":
        if _power_of_two(size, pot):
            return _fptosi(np.floor(s * length)) & (size - 1)
        fract = np.minimum(s - np.floor(s), _BELOW_ONE)
        return _fptosi(fract * length)
    if wrap == "clamp":
        return np.clip(_fptosi(s * length), 0, size - 1)
    if wrap == "mirror":
        half = s * F32(0.5)
        fract = half - np.rint(half)  # rint: round half to even, like roundps
        m = np.abs(fract + fract)
        m = np.where(np.isnan(m), F32(0.0), m)
        return np.minimum(_fptosi(m * length), size - 1)
    raise ValueError(f"unknown wrap mode {wrap!r}")


def _round_to_f32(value: Fraction) -> np.float32:
    """The float32 nearest to an exact rational (ties to even): what one fused multiply-add returns."""
    guess = np.float32(float(value))
    candidates = [np.nextafter(guess, F32(-np.inf)), guess, np.nextafter(guess, F32(np.inf))]
    best = min(candidates, key=lambda c: (abs(Fraction(float(c)) - value), int(np.float32(c).view(np.uint32)) & 1))
    return np.float32(best)


def _fma32(a, b, c) -> np.float32:
    return _round_to_f32(Fraction(float(a)) * Fraction(float(b)) + Fraction(float(c)))


def _srgb_table() -> np.ndarray:
    """lp_build_srgb_to_linear for every byte: x <= 15 -> x * (1 / (12.6 * 255)); else the cubic
    fma(fma(x^2, c3, c1), x, fma(x^2, c2, c0)) (lp_build_polynomial; fmuladd, fused on FMA hosts). The
    constants are C float expressions (0.0030f / 255.0f ...), so each is rounded to float32 as written."""
    c0 = F32(0.0023)
    c1 = F32(0.0030) / F32(255.0)
    c2 = F32(0.6935) / (F32(255.0) * F32(255.0))
    c3 = F32(0.3012) / (F32(255.0) * F32(255.0) * F32(255.0))
    linear_scale = F32(1.0) / (F32(12.6) * F32(255.0))
    table = np.empty(256, np.float32)
    for byte in range(256):
        x = F32(byte)
        if x <= F32(15.0):
            table[byte] = x * linear_scale
            continue
        x2 = x * x
        odd = _fma32(x2, c3, c1)
        even = _fma32(x2, c2, c0)
        table[byte] = _fma32(odd, x, even)
    return table


SRGB_TO_LINEAR = _srgb_table()
UNORM8_TO_FLOAT = np.arange(256, dtype=np.float32) * UNORM8_SCALE


def _decode(tex: Texture, texels: np.ndarray) -> np.ndarray:
    """RGBA8 bytes (..., 4) -> float32: UNORM, or sRGB for r, g, b."""
    rgba = UNORM8_TO_FLOAT[texels]
    if tex.srgb:
        rgba[..., :3] = SRGB_TO_LINEAR[texels[..., :3]]
    return rgba


def texture(tex, uv: np.ndarray) -> np.ndarray:
    """GLSL texture(sampler, uv) for rows of uv (N, 2): the RGBA (N, 4) float32 lavapipe returns. `tex` is a
    Texture, or for a mipmapped one `AtQuads` (the texture with the coordinates of each row's 2x2 quad, from
    which the implicit LOD comes)."""
    uv = np.asarray(uv, np.float32)
    if isinstance(tex, AtQuads):
        return _mipmapped(tex.texture, uv, tex.quads)
    if tex.mipmaps:
        raise ValueError(f"texture {tex.name!r} has mipmaps: it is sampled with its quads' coordinates (AtQuads)")
    eight_bit = eight_bit_path(tex)
    rgba = _level(tex, tex.texels, uv, eight_bit, tex.size)
    return UNORM8_TO_FLOAT[rgba] if eight_bit and tex.filter == "linear" else rgba


def _level(tex: Texture, texels: np.ndarray, uv: np.ndarray, eight_bit: bool, base_size) -> np.ndarray:
    """One mip level's filtered RGBA at rows of uv: bytes (int64) on the 8-bit path of linear filtering,
    else float32. Repeat takes the power-of-two formulas by the base level's size (`base_size`)."""
    height, width = texels.shape[:2]
    pot_x, pot_y = (v & (v - 1) == 0 for v in base_size)
    if tex.filter == "linear":
        return _bilinear(tex, texels, uv, eight_bit, pot_x, pot_y)
    x = wrap_nearest(uv[:, 0], width, tex.wrap, pot_x)
    y = wrap_nearest(uv[:, 1], height, tex.wrap, pot_y)
    return _decode(tex, texels[y, x])


# ------------------------------------------------------------------ linear filtering


def eight_bit_path(tex: Texture) -> bool:
    """Whether lavapipe filters in 8-bit fixed point (lp_bld_sample_aos.c): UNORM texels with repeat or
    clamp; sRGB and mirror take the float path (lp_bld_sample_soa.c)."""
    return not tex.srgb and tex.wrap in ("repeat", "clamp")


def _int32(v: np.ndarray) -> np.ndarray:
    """Wrap int64 values to int32 as the GPU's 32-bit integer arithmetic does."""
    return ((np.asarray(v, np.int64) + 2 ** 31) % 2 ** 32) - 2 ** 31


def _iround(x: np.ndarray) -> np.ndarray:
    """float32 -> int32 rounding to nearest even, as cvtps2dq: NaN and out of range give -2^31."""
    x = np.asarray(x, np.float32)
    with np.errstate(invalid="ignore"):
        inside = np.isfinite(x) & (np.abs(x.astype(np.float64)) < 2.0 ** 31)
        return np.where(inside, np.rint(np.where(inside, x, 0)), _INT_MIN).astype(np.int64)


def wrap_linear_8bit(s: np.ndarray, size: int, wrap: str, pot: bool | None = None):
    """(x0, x1, weight 0-255 meaning weight/256) of the 8-bit path along one axis of `size` texels.

    u = rint(s * float(256 W)) - 128 in 8.8 fixed point (a power-of-two W or clamp); x0 = u >> 8,
    weight = u & 255. Repeat of another W: u from fract(s) * W * 256 (lp_build_coord_repeat_npot_linear_int).
    Mesa 25.0 takes the fraction first for a power-of-two W too, as its float path does
    (repeat_takes_fraction_first): the same texels and weights while s * 256 W fits in int32, but past
    2^31 (|s| >= 2^23 / W) 22.3's product overflows to -2^31 and 25.0's stays in range (measured:
    renderer/accuracy/extremes.py case_textures, 1e6 and 1e7 repeats of a 64-texel checker)."""
    s = np.asarray(s, np.float32)
    last = size - 1
    pot_size = _power_of_two(size, pot)
    if wrap == "repeat" and (not pot_size or repeat_takes_fraction_first()):
        fract = s - np.floor(s)
        u = _int32(_iround((fract * F32(size)) * F32(256.0)) - 128)
    else:
        u = _int32(_iround(s * F32(size * 256)) - 128)
    weight = u & 255
    x0 = u >> 8
    if wrap == "repeat" and pot_size:
        # From the fraction x0 is in [-1, W - 1] (fract >= 0; a fraction rounded up to 1.0 still gives W - 1):
        # the mask sends -1 to W - 1 as the other sizes' clamp does, so one line serves both Mesa rules.
        x0 = x0 & last
        return x0, np.where(x0 != last, x0 + 1, 0), weight
    if wrap == "repeat":
        x0 = np.minimum(np.where(x0 < 0, last, x0), last)
        return x0, np.where(x0 != last, x0 + 1, 0), weight
    if wrap == "clamp":
        inside = (x0 >= 0) & (x0 < last)
        x0 = np.where(x0 >= 0, x0, 0)
        x0 = np.where(x0 < last, x0, last)
        return x0, np.where(inside, x0 + 1, x0), weight
    raise ValueError(f"the 8-bit path has no wrap mode {wrap!r}")


def lerp_8bit(weight: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """gallivm's 8-bit lerp with a weight w in 0-255 meaning w/256 (lp_build_lerp_simple, prescaled weights),
    rounded as the active generation rounds it: lerp_8bit_pmulhrsw on Mesa 22.3 and 25.x, lerp_8bit_half_even
    from 26.1 (measured: the coordinate sweep of tests/test_textures.py on 26.1.6)."""
    if eight_bit_lerp_rounds_half_even():
        return lerp_8bit_half_even(weight, a, b)
    return lerp_8bit_pmulhrsw(weight, a, b)


def lerp_8bit_pmulhrsw(weight: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a + floor((w (b - a) + 128) / 256): pmulhrsw's rounding (SSSE3/AVX2)."""
    a = a.astype(np.int64)
    return a + ((weight * (b.astype(np.int64) - a) + 128) >> 8)


def lerp_8bit_half_even(weight: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a + round_half_even(w (b - a) / 256)."""
    a = a.astype(np.int64)
    return a + np.rint(weight * (b.astype(np.int64) - a) / 256).astype(np.int64)


def eight_bit_lerp_rounds_half_even() -> bool:
    """Mesa 26.1 rounds the 8-bit lerp half to even (so does 26.2, read from its source); 22.3 and 25.x
    round as pmulhrsw. Read from the active rule set's Mesa series (reference/rules.py)."""
    return rules.active().series >= (26, 1)


def wrap_linear_float(s: np.ndarray, size: int, wrap: str, pot: bool | None = None):
    """(x0, x1, weight float32) of the float path along one axis (lp_build_sample_wrap_linear): u per wrap
    mode, then x0 = floor(u), weight = u - floor(u), each a float32 operation."""
    s = np.asarray(s, np.float32)
    length = F32(size)
    half = F32(0.5)
    last = size - 1
    if wrap == "repeat" and _power_of_two(size, pot) and not repeat_takes_fraction_first():
        u = s * length - half
        floor = np.floor(u)
        x0 = _fptosi(floor)
        return x0 & last, (x0 + 1) & last, u - floor
    if wrap == "repeat":
        u = (s - np.floor(s)) * length - half
        floor = np.floor(u)
        with np.errstate(invalid="ignore"):
            x0 = np.where(u < 0, last, _fptosi(floor))
        return x0, np.where(x0 != last, x0 + 1, 0), u - floor
    if wrap == "clamp":
        u = np.where(np.isnan(s), length, np.minimum(s * length, length)) - half
        u = np.maximum(u, F32(0.0))
        floor = np.floor(u)
        x0 = _fptosi(floor)
        return x0, np.minimum(x0 + 1, last), u - floor
    if wrap == "mirror":
        half_s = s * half
        fract = half_s - np.rint(half_s)
        m = np.abs(fract + fract)
        m = np.where(np.isnan(m), F32(0.0), m)
        u = m * length - half
        floor = np.floor(u)
        x0 = _fptosi(floor)
        return np.maximum(x0, 0), np.minimum(x0 + 1, last), u - floor
    raise ValueError(f"unknown wrap mode {wrap!r}")


def repeat_takes_fraction_first() -> bool:
    """The float path's repeat of a power-of-two size: Mesa 22.3 computes s * W - 0.5 and masks the texel
    indices; 25.0 wraps first as for other sizes, fract(s) * W - 0.5 (measured: tests/test_textures.py's
    sweep, sRGB repeat 4x4, differs in the weight's last bits otherwise); 26.1 masks as 22.3 does (measured:
    the same sweep on 26.1.6). Read from the active rule set's Mesa series (reference/rules.py)."""
    return (25, 0) <= rules.active().series < (26, 1)


def fma32(a, b, c) -> np.ndarray:
    """float32 a * b + c rounded once (a fused multiply-add), elementwise. a * b is exact in float64; the
    float64 sum's one rounding can only mislead the float32 rounding at an exact float32 midpoint, where the
    sum's exact remainder (two-sum) decides the side."""
    a64, b64, c64 = (np.asarray(v, np.float32).astype(np.float64) for v in (a, b, c))
    p = a64 * b64
    r = p + c64
    bp = r - c64
    err = (p - bp) + (c64 - (r - bp))  # r + err == p + c exactly
    f = r.astype(np.float32)
    fd = f.astype(np.float64)
    with np.errstate(invalid="ignore"):
        other = np.nextafter(f, np.where(r > fd, F32(np.inf), F32(-np.inf)).astype(np.float32))
        tie = (r != fd) & (r == (fd + other.astype(np.float64)) / 2) & (err != 0)
        toward_other = tie & ((err > 0) == (other.astype(np.float64) > fd))
        # a tie that rounded away from `other` with err pointing away stays; pointing at `other`, moves there
        result = np.where(toward_other, other, f)
        # r not a tie but exactly a float32 with err != 0 cannot mislead: rounding err alone stays within
        # half an ulp of r.
    return result.astype(np.float32)


def lerp_float(weight, a, b):
    """lp_build_lerp_simple on floats: fmuladd(weight, b - a, a), fused on FMA hosts."""
    return fma32(weight, np.asarray(b, np.float32) - np.asarray(a, np.float32), a)


def _bilinear(tex: Texture, texels: np.ndarray, uv: np.ndarray, eight_bit: bool, pot_x: bool,
              pot_y: bool) -> np.ndarray:
    """Four texels blended along u, then v: r0 = L(wu, T[x0, y0], T[x1, y0]), r1 = L(wu, T[x0, y1],
    T[x1, y1]), L(wv, r0, r1); on the 8-bit path the bytes blend (and stay bytes: the caller decodes them,
    after the mip blend if any), on the float path the decoded texels blend."""
    height, width = texels.shape[:2]
    wrap = wrap_linear_8bit if eight_bit else wrap_linear_float
    lerp = lerp_8bit if eight_bit else lerp_float
    x0, x1, wx = wrap(uv[:, 0], width, tex.wrap, pot_x)
    y0, y1, wy = wrap(uv[:, 1], height, tex.wrap, pot_y)
    t = texels

    def fetch(y, x):
        return t[y, x] if eight_bit else _decode(tex, t[y, x])
    wx, wy = wx[:, None], wy[:, None]
    top = lerp(wx, fetch(y0, x0), fetch(y0, x1))
    bottom = lerp(wx, fetch(y1, x0), fetch(y1, x1))
    return lerp(wy, top, bottom)


# ------------------------------------------------------------------ mipmaps: the implicit LOD per quad


@dataclass(frozen=True)
class AtQuads:
    """A mipmapped texture bound for rows of fragments, with `quads` (N, 3, 2) float32: the texture
    coordinates at the top-left, top-right and bottom-left pixels of each row's aligned 2x2 framebuffer
    quad (helper pixels included, from the plane equations): lavapipe's implicit LOD comes from them."""

    texture: Texture
    quads: np.ndarray


def _exponent(x: np.ndarray) -> np.ndarray:
    """lp_build_extract_exponent(x, 0): the float32's biased exponent bits - 127, for any bits (0, denormals
    and NaN included: no special cases)."""
    return ((np.asarray(x, np.float32).view(np.uint32) >> 23) & 0xFF).astype(np.int64) - 127


def _mantissa(x: np.ndarray) -> np.ndarray:
    """lp_build_extract_mantissa: the mantissa bits under exponent 0, a float32 in [1, 2)."""
    bits = (np.asarray(x, np.float32).view(np.uint32) & np.uint32(0x007FFFFF)) | np.uint32(0x3F800000)
    return bits.view(np.float32)


def rho_squared(size, quads: np.ndarray) -> np.ndarray:
    """lp_build_rho, per quad, for the base level's (W, H): the TL pixel's differences dsdx = s_TR - s_TL,
    dsdy = s_BL - s_TL (t likewise) times the size, squared, rho^2 = max(dsdx^2 + dtdx^2, dsdy^2 + dtdy^2),
    each a float32 operation; the max is maxps's (the second operand unless the first is greater)."""
    quads = np.asarray(quads, np.float32)
    scale = np.float32(size)  # (W, H)
    with np.errstate(invalid="ignore", over="ignore"):
        along_x = (quads[:, 1] - quads[:, 0]) * scale
        along_y = (quads[:, 2] - quads[:, 0]) * scale
        along_x *= along_x
        along_y *= along_y
        rho_x = along_x[:, 0] + along_x[:, 1]
        rho_y = along_y[:, 0] + along_y[:, 1]
        return np.where(rho_x > rho_y, rho_x, rho_y)


def mip_levels(tex: Texture, quads: np.ndarray):
    """(level0, level1, fraction) per row: lp_build_lod_selector and the mip level selection for our
    sampler (no bias, minLod 0, maxLod VK_LOD_CLAMP_NONE, per-quad LOD, brilinear off).

    Nearest mip (the fast path, no float LOD): level = (E + 1) >> 1 with E the exponent of rho^2
    (lp_build_ilog2_sqrt), clamped to [0, last]; fraction 0. Linear mip: lod = (float(E - 1) + m) * 0.5
    (lp_build_fast_log2 of rho^2, m its mantissa in [1, 2); one float32 add, an exact halving), level0 =
    floor(lod), fraction = lod - floor(lod); level0 < 0: both levels 0 and fraction 0; level0 >= last:
    both the last and fraction 0; else level1 = level0 + 1."""
    last = len(tex.levels) - 1
    rho2 = rho_squared(tex.size, quads)
    exponent = _exponent(rho2)
    if tex.filter == "nearest":
        level = np.clip((exponent + 1) >> 1, 0, last)
        return level, level, np.zeros(len(level), np.float32)
    lod = (np.float32(exponent - 1) + _mantissa(rho2)) * np.float32(0.5)
    floor = np.floor(lod)
    level0 = floor.astype(np.int64)
    fraction = (lod - floor).astype(np.float32)
    below, above = level0 < 0, level0 >= last
    level0 = np.clip(level0, 0, last)
    fraction[below | above] = 0
    level1 = np.where(below | above, level0, level0 + 1)
    return level0, level1, fraction


def mip_weight_8bit(fraction: np.ndarray) -> np.ndarray:
    """The 8-bit path's mip blend weight w (meaning w / 256): trunc(fraction * 256)."""
    return np.trunc(np.asarray(fraction, np.float32) * np.float32(256.0)).astype(np.int64)


def _mipmapped(tex: Texture, uv: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """texture() of a mipmapped texture: each row's level(s) from its quad, filtered with that level's
    size, then the two levels blended by the fraction: L(trunc(fraction * 256), a, b) on the 8-bit path
    (then decoded), fma(fraction, b - a, a) on the float path."""
    eight_bit = eight_bit_path(tex)
    level0, level1, fraction = mip_levels(tex, quads)
    bytes_out = eight_bit and tex.filter == "linear"
    result = np.empty((len(uv), 4), np.int64 if bytes_out else np.float32)

    def filtered(rows, levels):
        """The rows' samples, each from its level."""
        out = np.empty((len(rows), 4), result.dtype)
        for level in np.unique(levels):
            at = np.flatnonzero(levels == level)
            out[at] = _level(tex, tex.levels[level], uv[rows[at]], eight_bit, tex.size)
        return out
    result[:] = filtered(np.arange(len(uv)), level0)
    blended = np.flatnonzero(level1 != level0)
    if len(blended):
        second = filtered(blended, level1[blended])
        if bytes_out:
            weight = mip_weight_8bit(fraction[blended])[:, None]
            result[blended] = lerp_8bit(weight, result[blended], second)
        else:
            result[blended] = lerp_float(fraction[blended][:, None], result[blended], second)
    return UNORM8_TO_FLOAT[result] if bytes_out else result
