"""Texture sampling, part of the fragment stage: GLSL texture(sampler, uv) as lavapipe computes it.

Takes a `Texture` (its RGBA8 texels, filter, wrap, srgb) and the fragments' interpolated texture
coordinates (N, 2) float32; hands the fragment twin (reference/shaders.py) the sampled RGBA (N, 4)
float32. Only what the scene format offers is modelled: one mip level, filter = "nearest", wrap
repeat / clamp (CLAMP_TO_EDGE) / mirror (MIRRORED_REPEAT), UNORM and sRGB RGBA8.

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

from fractions import Fraction

import numpy as np

from renderer.scene.model import Texture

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


def wrap_nearest(s: np.ndarray, size: int, wrap: str) -> np.ndarray:
    """The texel index along one axis of `size` texels that NEAREST filtering reads at coordinate s."""
    s = np.asarray(s, np.float32)
    length = F32(size)
    if wrap == "repeat":
        if size & (size - 1) == 0:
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


def texture(tex: Texture, uv: np.ndarray) -> np.ndarray:
    """GLSL texture(sampler, uv) for rows of uv (N, 2): the RGBA (N, 4) float32 lavapipe returns."""
    uv = np.asarray(uv, np.float32)
    width, height = tex.size
    x = wrap_nearest(uv[:, 0], width, tex.wrap)
    y = wrap_nearest(uv[:, 1], height, tex.wrap)
    texels = tex.texels[y, x]  # (N, 4) uint8
    rgba = UNORM8_TO_FLOAT[texels]
    if tex.srgb:
        rgba[:, :3] = SRGB_TO_LINEAR[texels[:, :3]]
    return rgba
