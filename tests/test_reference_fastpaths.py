"""The reference's fast paths give the values of their plain definitions (tier: unit).

gallivm's polynomial multiply-adds check only for halfway ties, pow computes only where x != 0, and
interpolate.setup_triangles swaps v1/v2 of flipped triangles by a select: each against what it replaces.
"""

from __future__ import annotations

import numpy as np
import pytest

from reference import gallivm, interpolate

pytestmark = pytest.mark.unit


def _same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return (a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
            and np.array_equal(np.signbit(a), np.signbit(b)))


def test_normal_range_fma_settles_halfway_ties_exactly():
    # The last element's exact value, 1 + 2^-23 + 2^-24 - 2^-70, lies just below the halfway point between
    # 1 + 2^-23 and 1 + 2^-22; the float64 sum rounds onto that point, and rounding it again gives 1 + 2^-22.
    a = np.array([1, 1 + 2**-23, 1 + 2**-23, 0.75, 1 + 2**-23], np.float32)
    b = np.array([2**-24, 2**-24 * (1 - 2**-23), 2**-24 * (1 + 2**-23), 2**-25, 2**-24 * (1 - 2**-23)], np.float32)
    c = np.array([1, 1, 1, 1.5, 1 + 2**-23], np.float32)
    n = len(a)
    got = gallivm._fma32_normal(a.astype(np.float64), b.copy(), c, np.empty(n), np.empty(n, np.uint64),
                                np.empty(n, np.float32))
    assert _same(got, gallivm.fma32(a, b, c))
    assert got[-1] == np.float32(1 + 2**-23)
    assert (a[-1].astype(np.float64) * b[-1] + c[-1]).astype(np.float32) == np.float32(1 + 2**-22)


def test_pow_is_exp2_log2_where_x_is_not_zero_and_zero_elsewhere():
    rng = np.random.default_rng(7)
    x = rng.random(4000).astype(np.float32)
    x[::3] = 0
    x[1::7] = -0.0
    x[2::11] = np.nan
    x[5::13] = 1e-40  # subnormal
    x[6::17] = np.inf
    y = (rng.standard_normal(4000) * 40).astype(np.float32)
    with np.errstate(all="ignore"):
        for yy in (y, np.float32(32), np.float32(np.nan)):
            plain = np.where(x == 0, np.float32(0), gallivm.exp2(gallivm.log2(x) * yy)).astype(np.float32)
            assert _same(gallivm.pow(x, yy), plain)
        assert _same(gallivm.pow(np.float32(0.5), np.float32(2)), np.asarray(gallivm.exp2(gallivm.log2(
            np.float32(0.5)) * np.float32(2)), np.float32))
        assert _same(gallivm.pow(np.zeros((2, 3), np.float32), y[:3]), np.zeros((2, 3), np.float32))


def test_flipped_triangles_plane_as_with_their_vertices_swapped():
    rng = np.random.default_rng(8)
    window = np.concatenate([rng.random((300, 3, 2)) * 500, rng.random((300, 3, 2)) + 0.1], axis=2).astype(np.float32)
    varyings = rng.standard_normal((300, 3, 5)).astype(np.float32)
    flipped = rng.random(300) < 0.5
    swapped_w, swapped_v = window.copy(), varyings.copy()
    swapped_w[flipped] = window[flipped][:, [0, 2, 1]]
    swapped_v[flipped] = varyings[flipped][:, [0, 2, 1]]
    for samples in (1, 4):
        got = interpolate.setup_triangles(window, varyings, flipped, samples)
        want = interpolate.setup_triangles(swapped_w, swapped_v, np.zeros(300, bool), samples)
        for name in ("a0", "dadx", "dady"):
            assert _same(getattr(got, name), getattr(want, name))
        x, y = rng.integers(0, 500, 1000), rng.integers(0, 500, 1000)
        prim = rng.integers(0, 300, 1000)
        assert _same(interpolate.at_centers(got, prim, x, y), interpolate.at_centers(want, prim, x, y))
        assert _same(interpolate.at_samples(got, prim, x, y, samples),
                     interpolate.at_samples(want, prim, x, y, samples))
