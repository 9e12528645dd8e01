"""llvmpipe's shader math, bit for bit: the built-ins whose float32 results are not correctly rounded.

Takes float32 arrays (the shader twins' values); hands on what lavapipe's JIT-compiled shader computes
for pow, exp2 and log2, plus an exactly rounded float32 fused multiply-add that those polynomials use.
Everything else a shader twin needs (add, multiply, divide, sqrt, 1/sqrt) is correctly rounded on
lavapipe and numpy's float32 arithmetic reproduces it as is.

What lavapipe does (Mesa 22.3 src/gallium/auxiliary/gallivm/lp_bld_arit.c, read; every choice below
confirmed by probing lavapipe with a custom vertex shader over 2,000 random arguments, 100% identical):
- pow(x, y) = exp2(log2(x) * y) (lp_build_pow), and 0 where x == 0 (measured);
- log2(x): exponent e and mantissa m in [1, 2) from the bits; y = (m - 1) / (m + 1) (a true division),
  log2 = y * P(y^2) + e, the last step one llvm.fmuladd; P a degree-4 minimax polynomial;
- exp2(x): x clamped to [-126.99999, 128], ipart = floor(x), fpart = x - ipart, result
  2^ipart * Q(fpart), Q a degree-5 minimax polynomial whose constant term is exactly 1;
- polynomials (lp_build_polynomial) split into even and odd terms in x^2, each a chain of
  llvm.fmuladd, joined by one more: odd * x + even. On a CPU with FMA3 every llvm.fmuladd is ONE fused
  multiply-add (measured: the fused evaluation matches lavapipe on every probe, the unfused one on
  70-85%); `fused` in RULES says so, for a host without FMA.
Coefficients are the double constants of lp_bld_arit.c rounded to float32 (lp_build_const_vec).

Driver generations: RULES maps a rule-set name to the constants; `rules_for(driver_version)` picks one
and `use_rules(name)` selects it (for a driver-version switch). Measured: Mesa 22.3.6, 25.0.7 and 26.1.6 agree.
"""

from __future__ import annotations

import threading

import numpy as np

# Per Mesa generation: the polynomial coefficients (constant term first) and whether the JIT fuses
# llvm.fmuladd. A new generation that computes pow differently gets its own row.
RULES = {
    "mesa-22.3": {
        "exp2": (1.0, 0.693153073200168932794, 0.240153617044375388211, 0.0558263180532956664775,
                 0.00898934009049466391101, 0.00187757667519147912699),
        "log2": (2.88539009343309178325, 0.961791550404184197881, 0.577440339438736392009,
                 0.403343858251329912514, 0.406718052498846252698),
        "fused": True,
    },
}
RULES["mesa-25.0"] = RULES["mesa-22.3"]  # measured: 25.0.7 computes pow, exp2, log2 bit-identically
RULES["mesa-26.1"] = RULES["mesa-22.3"]  # measured: 26.1.6 too (tests/test_gallivm.py on that driver)
DEFAULT_RULES = "mesa-22.3"
_active = RULES[DEFAULT_RULES]


def rules_for(driver_version: str | None) -> str:
    """The rule-set name for a Mesa version string such as "22.3.6" (unknown versions: the default)."""
    if driver_version:
        major_minor = "mesa-" + ".".join(str(driver_version).split(".")[:2])
        if major_minor in RULES:
            return major_minor
    return DEFAULT_RULES


def use_rules(name: str) -> None:
    """Select the rule set the twins compute with (process-wide, like the driver they imitate)."""
    global _active
    _active = RULES[name]


def fma32(a, b, c) -> np.ndarray:
    """float32 a * b + c rounded once, exactly (not the float64 approximation of a double rounding).

    The product of two float32 is exact in float64; the float64 sum may round, and rounding that sum to
    float32 again can be wrong only where the sum lands exactly halfway between two float32 values. For a
    float32-normal result that is visible in the bits: the 29 mantissa bits float32 drops read 1000...0.
    Only those elements (and the float32-subnormal or overflow range, where the dropped bits are others)
    go through the exact tie-break of `_fma32_ties`; the rest is the plain rounding, a few passes cheaper.
    """
    a, b, c = (np.asarray(v, np.float32) for v in (a, b, c))
    a, b, c = np.broadcast_arrays(a, b, c)
    with np.errstate(invalid="ignore", over="ignore"):
        total = a.astype(np.float64) * b
        total += c
        rounded = total.astype(np.float32)
    bits = total.view(np.uint64)
    suspect = (bits & np.uint64(0x1FFFFFFF)) == np.uint64(0x10000000)
    # |total| in [2^-126, 2^127) (exponent field 897..1149) has a float32-normal, finite rounding; zero is exact.
    exponent = (bits >> np.uint64(52)) & np.uint64(0x7FF)
    suspect |= (exponent - np.uint64(897)) >= np.uint64(1150 - 897)
    suspect &= bits != 0
    suspect &= bits != np.uint64(0x8000000000000000)
    where = np.flatnonzero(suspect)
    if not len(where):
        return rounded
    rounded = np.array(rounded, copy=True)
    flat = rounded.reshape(-1)
    flat[where] = _fma32_ties(a.reshape(-1)[where], b.reshape(-1)[where], c.reshape(-1)[where])
    return rounded


def _fma32_ties(a, b, c) -> np.ndarray:
    """fma32 for any float32 arguments: the float64 sum's rounding error (Knuth's two-sum) says on which
    side of a float32 halfway point the exact value lies, which settles the tie."""
    product = a.astype(np.float64) * b
    c64 = c.astype(np.float64)
    with np.errstate(invalid="ignore", over="ignore"):
        total = product + c64
        back = total - product
        error = (product - (total - back)) + (c64 - back)
        rounded = total.astype(np.float32)
        r64 = rounded.astype(np.float64)
        toward = np.where(total > r64, np.float32(np.inf), np.float32(-np.inf)).astype(np.float32)
        neighbour = np.nextafter(rounded, toward).astype(np.float64)
        tie = (total != r64) & (np.abs(total - r64) * 2 == np.abs(neighbour - r64)) & (error != 0)
    if not np.any(tie):
        return rounded
    # At a tie the float64 sum sits halfway; the exact value lies beyond it (towards the neighbour)
    # when the error has the sign of (total - rounded), else before it (rounded stays).
    beyond = tie & (np.sign(error) == np.sign(total - r64))
    return np.where(beyond, neighbour.astype(np.float32), rounded)


def _mad(a, b, c):
    if _active["fused"]:
        return fma32(a, b, c)
    return np.asarray(a, np.float32) * np.asarray(b, np.float32) + np.asarray(c, np.float32)


_LOW29, _HALF29 = np.uint64(0x1FFFFFFF), np.uint64(0x10000000)
_SCRATCH = threading.local()  # per thread: the reference may shade tiles on several threads
_SCRATCH_KEPT = 1 << 22  # float64 elements (32 MiB) a thread keeps between calls


def _scratch(shape, count: int) -> list[np.ndarray]:
    """`count` float64 scratch arrays of `shape`, reused from call to call (this thread's): temporaries this
    large would each be fresh pages from the OS, several times the cost of the arithmetic done in them."""
    n = int(np.prod(shape, dtype=np.int64))
    buffer = getattr(_SCRATCH, "buffer", None)
    if buffer is None or len(buffer) < count * n:
        buffer = np.empty(count * n, np.float64)
        if count * n <= _SCRATCH_KEPT:  # a tile's worth is kept; a huge one-off call's is not
            _SCRATCH.buffer = buffer
    return [buffer[i * n:(i + 1) * n].reshape(shape) for i in range(count)]


def _fma32_normal(a64: np.ndarray, b, c, total: np.ndarray, low: np.ndarray, out: np.ndarray) -> np.ndarray:
    """fma32(a, b, c) into `out` where the result is known to be float32-normal, zero or NaN (never subnormal,
    never overflowing): `a64` is the float32 `a` widened once by the caller. Then only the halfway ties of
    the float64 sum (the dropped 29 bits read 1000...0) can round wrongly, so that is the one check made;
    fma32 also checks the exponent range, which the polynomials below provably never leave (see there).
    `total` (float64) and `low` (uint64) are scratch of the result's shape (see _scratch); `out` may be
    `b` (in place)."""
    np.multiply(a64, b, out=total)  # exact: float32 x float32 fits float64's mantissa
    total += c
    np.bitwise_and(total.view(np.uint64), _LOW29, out=low)
    tie = low == _HALF29
    where = np.flatnonzero(tie) if tie.any() else None
    if where is not None:
        b, c = (np.broadcast_to(np.asarray(v, np.float32), total.shape).reshape(-1)[where] for v in (b, c))
    np.copyto(out, total, casting="same_kind")  # float64 -> float32 rounds to nearest, like astype
    if where is not None:
        out.reshape(-1)[where] = _fma32_ties(a64.reshape(-1)[where].astype(np.float32), b, c)
    return out


def _polynomial(x: np.ndarray, coefficients) -> np.ndarray:
    """lp_build_polynomial: even and odd terms in x^2, each from the highest coefficient down.

    Fused, every multiply-add goes through `_fma32_normal`, whose precondition holds for any x the two
    callers pass: x in [0, 1) (exp2's fraction, log2's y^2) or NaN, and every coefficient is positive, so
    each chain's value is a sum of non-negative terms at least its smallest coefficient (> 2^-10), and
    below 6: normal. (x^2 itself may be subnormal or zero; only the results matter.)"""
    x2 = x * x
    shape = x.shape
    if _active["fused"]:
        total, low, x2_wide, x_wide = _scratch(shape, 4)
        low = low.view(np.uint64)
        np.copyto(x2_wide, x2)  # exact widenings
        np.copyto(x_wide, x)
        x2, x = x2_wide, x_wide

        def mad(a, acc, c):
            return _fma32_normal(a, acc, c, total, low, _into(acc, shape))
    else:
        mad = _mad
    even = odd = None
    for i in range(len(coefficients) - 1, -1, -1):
        c = np.float32(coefficients[i])
        if i % 2 == 0:
            even = c if even is None else mad(x2, even, c)
        else:
            odd = c if odd is None else mad(x2, odd, c)
    if odd is None:
        return np.broadcast_to(even, shape).astype(np.float32)
    return mad(x, odd, even)  # x * odd: the same product as lp_build_polynomial's odd * x


def _into(value, shape) -> np.ndarray:
    """Where a multiply-add may write its result: over its own float32 input array, else a new one."""
    return value if isinstance(value, np.ndarray) and value.shape == shape else np.empty(shape, np.float32)


def log2(x) -> np.ndarray:
    """lp_build_log2_approx for positive finite x (pow guards the rest)."""
    x = np.asarray(x, np.float32)
    bits = x.view(np.int32)
    exponent = (((bits & 0x7F800000) >> 23) - 127).astype(np.float32)
    mantissa = ((bits & 0x007FFFFF) | 0x3F800000).view(np.float32)
    one = np.float32(1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        y = (mantissa - one) / (mantissa + one)
    if not _active["fused"]:
        return _mad(y, _polynomial(y * y, _active["log2"]), exponent)
    # y * P + e is float32-normal or exactly 0 for every x (x's bits always give m in [1, 2), so y in
    # [0, 1/3], P in [2.8, 3.3] and e an integer in [-127, 128]): y is 0 or above 2^-25, so the exact
    # sum is a multiple of 2^-70 (ulp(y) ulp(P) at least), hence 0 or at least that, and below 2^8.
    p = _polynomial(y * y, _active["log2"])
    total, low, y_wide = _scratch(y.shape, 3)
    np.copyto(y_wide, y)
    return _fma32_normal(y_wide, p, exponent, total, low.view(np.uint64), p)


def exp2(x) -> np.ndarray:
    """lp_build_exp2: 2^floor(x) from the bits times the polynomial of the fraction."""
    x = np.asarray(x, np.float32)
    x = np.maximum(np.minimum(x, np.float32(128.0)), np.float32(-126.99999))  # NaN stays NaN (min/max order)
    whole = np.floor(x)
    fraction = x - whole
    with np.errstate(invalid="ignore"):
        scale = ((np.nan_to_num(whole).astype(np.int32) + 127) << 23).view(np.float32)
        return scale * _polynomial(fraction, _active["exp2"])


def pow(x, y) -> np.ndarray:  # noqa: A001 - the GLSL name
    """GLSL pow on lavapipe: exp2(log2(x) * y), and 0 where x == 0 (lp_build_pow's select).

    Elementwise, so the polynomials run over the x != 0 elements only (gathered, then scattered into
    zeros): a specular power's base is 0 wherever the light or the highlight faces away."""
    x = np.asarray(x, np.float32)
    y = np.asarray(y, np.float32)
    shape = np.broadcast_shapes(x.shape, y.shape)
    flat_x = np.broadcast_to(x, shape).reshape(-1)
    where = np.flatnonzero(flat_x)
    result = np.zeros(shape, np.float32)
    if len(where):
        flat_y = y.reshape(()) if y.size == 1 else np.broadcast_to(y, shape).reshape(-1)[where]
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            result.reshape(-1)[where] = exp2(log2(flat_x[where]) * flat_y)
    return result
