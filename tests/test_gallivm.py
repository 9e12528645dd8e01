"""reference/gallivm.py: lavapipe's pow/exp2/log2 and the exact float32 fma (tier: unit + parity).

The parity test probes lavapipe itself: a custom vertex shader evaluates the built-ins on 3,000 random
arguments and `renderer compare` demands the twin's values bit for bit (vertex stage, no bound).
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from reference import gallivm
from renderer.equivalence import compare_scene

pytestmark = [pytest.mark.unit, pytest.mark.parity]  # the test tier (tests/conftest.py: every test has one)

SHADERS = Path(__file__).resolve().parent / "shaders"


def _round_to_float32(exact: Fraction) -> np.float32:
    """The float32 nearest `exact`, ties to even (from the candidates around the float64 rounding)."""
    guess = np.float32(float(exact))
    candidates = [np.nextafter(guess, np.float32(-np.inf)), guess, np.nextafter(guess, np.float32(np.inf))]
    best = min(candidates, key=lambda c: (abs(Fraction(float(c)) - exact), int(np.array(c).view(np.uint32)) & 1))
    return np.float32(best)


def test_fma32_rounds_once_even_where_float64_rounds_twice():
    rng = np.random.default_rng(7)
    a = rng.uniform(-4, 4, 400).astype(np.float32)
    b = rng.uniform(-4, 4, 400).astype(np.float32)
    c = rng.uniform(-4, 4, 400).astype(np.float32)
    # Double-rounding traps: (1 + 2^-12)^2 = 1 + 2^-11 + 2^-24 is exactly halfway between two float32;
    # a tiny c moves the exact sum off the midpoint, but the float64 sum drops c and lands on it.
    one = np.float32(1 + 2**-12)
    tiny = np.float32([2**-80, -(2**-80), 2**-100, -(2**-100), 0.0])
    a, b = np.concatenate([a, np.full(5, one)]), np.concatenate([b, np.full(5, one)])
    c = np.concatenate([c, tiny])
    got = gallivm.fma32(a, b, c)
    want = [_round_to_float32(Fraction(float(x)) * Fraction(float(y)) + Fraction(float(z)))
            for x, y, z in zip(a, b, c, strict=True)]
    assert np.array_equal(got, np.array(want, np.float32))
    naive = (a.astype(np.float64) * b + c).astype(np.float32)
    assert (naive != got).sum() >= 1  # the traps are real: one float64 rounding more gets them wrong


def test_pow_special_values_and_accuracy():
    x = np.float32([0.0, 1.0, 1.0, 0.5, 0.25])
    y = np.float32([40.0, 7.0, 0.5, 1.0, 0.5])
    got = gallivm.pow(x, y)
    assert got[0] == 0 and got[1] == 1 and got[2] == 1  # exp2's polynomial has constant term exactly 1
    rng = np.random.default_rng(3)
    base = rng.uniform(0.01, 1, 2000).astype(np.float32)
    exponent = rng.uniform(0.5, 200, 2000).astype(np.float32)
    exact = np.power(base.astype(np.float64), exponent.astype(np.float64))
    normal = exact > 1e-30  # away from float32's underflow
    rel = np.abs(gallivm.pow(base, exponent)[normal] - exact[normal]) / exact[normal]
    assert rel.max() < 2e-5 and np.median(rel) > 1e-9  # an approximation, not numpy's pow
    assert gallivm.rules_for("22.3.6") == "mesa-22.3" and gallivm.rules_for("99.1") == gallivm.DEFAULT_RULES


def test_builtins_are_lavapipes_bit_for_bit(vulkan):
    from renderer.calibration.search import math_probe_scene

    count = 3000
    result = compare_scene(math_probe_scene(count, 11, SHADERS, "builtins"), vulkan)
    vertex = result.stages["vertex"]
    assert vertex.elements == count * 14 and vertex.mismatches == 0, result.table()
