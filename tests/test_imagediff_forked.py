"""`renderer diff --shift` in two processes (renderer/imagediff/forked.py): the same maps as on threads.

The CLI forks a child for the net change and a share of the window range test's bands; the Python API
keeps threads. Generated pairs (fresh seeds: the seed is in the failure message) of every layout, depth
and alpha mode, moved and changed, compared both ways: every map, count and statistic equal. Then what
the child may fail to do — raise, die in the middle of its bands, not be started at all — is done by
the parent, with the same result; an interrupted comparison leaves no child behind; the fork is made
without a warning reaching the caller (tier: unit).
"""

from __future__ import annotations

import os
import signal
import struct
import warnings

import numpy as np
import pytest
from runseed import fresh_seeds

from renderer.imagediff import bands, forked, netchange, shift
from renderer.imagediff import compare as cmp
from renderer.imagediff.io import image_from_array


def moved_pair(rng: np.random.Generator):
    """Two images of one random layout: smooth blobs, the second moved by up to a pixel, some changed."""
    height, width = int(rng.integers(40, 90)), int(rng.integers(40, 90))
    channels = int(rng.choice([1, 2, 3, 4]))
    sixteen = bool(rng.random() < 0.3)
    top = 65535 if sixteen else 255
    y, x = np.mgrid[0:height, 0:width].astype(np.float64)
    dx, dy = rng.uniform(-1, 1, 2)
    planes = [[], []]
    for _ in range(channels):
        cx, cy, sigma, peak = rng.uniform(0, width), rng.uniform(0, height), rng.uniform(3, 15), rng.uniform(0.5, 1)
        for side, (ox, oy) in enumerate([(0.0, 0.0), (dx, dy)]):
            v = np.exp(-((x + ox - cx) ** 2 + (y + oy - cy) ** 2) / (2 * sigma * sigma))
            planes[side].append(np.rint(v * top * peak))
    a, b = (np.clip(np.dstack(p), 0, top).astype(np.uint16 if sixteen else np.uint8) for p in planes)
    changed = rng.random((height, width)) < 0.01
    b[changed] = (b[changed].astype(np.int64) + rng.integers(1, 30)) % (top + 1)
    # A region a few levels brighter (a material change): what the net change finds and the range test lets by.
    y0, x0 = int(rng.integers(0, height // 2)), int(rng.integers(0, width // 2))
    region = b[y0:y0 + height // 2, x0:x0 + width // 2].astype(np.int64) + int(rng.integers(3, 7)) * (top // 255)
    b[y0:y0 + height // 2, x0:x0 + width // 2] = np.minimum(region, top)
    return a, b


def both_ways(a, b, options):
    ia, ib = image_from_array(a), image_from_array(b)
    return cmp.compare(ia, ib, options, processes=False), cmp.compare(ia, ib, options, processes=True)


def nets(a, b, threshold=0.0):
    """Whether the net change flags a tile of the pair at --shift 1: else a child that skips it is unseen."""
    ia, ib = image_from_array(a), image_from_array(b)
    return bool(netchange.unexplained(ia, ib, bands.common(ia, ib), 1, threshold).any())


def same(r1, r2):
    for name in ("bad_pixels", "unshifted_bad_pixels", "max_abs", "rmse", "mean_abs", "equal"):
        assert getattr(r1, name) == getattr(r2, name), name
    assert np.array_equal(r1.pixel_map, r2.pixel_map)


@pytest.fixture
def small_forks(monkeypatch):
    """Forks on images of any size (the CLI's threshold is a million pixels), bands of a few rows."""
    monkeypatch.setattr(forked, "MIN_PIXELS", 1)
    monkeypatch.setattr(bands, "BAND_SAMPLES", 4096)


@pytest.mark.unit
@pytest.mark.parametrize("seed", fresh_seeds("imagediff-forked", 3, 0, 2**31))
def test_two_processes_give_the_maps_two_threads_give(seed, small_forks):
    rng = np.random.default_rng(seed)
    print(f"seed {seed}")
    netted = 0
    for _ in range(6):
        a, b = moved_pair(rng)
        options = cmp.DiffOptions(shift=int(rng.integers(1, 3)), threshold=float(rng.choice([0, 1, 3])),
                                  alpha=str(rng.choice(["premultiplied", "straight", "ignore"])))
        threads, processes = both_ways(a, b, options)
        same(threads, processes)
        netted += threads.bad_pixels > 0
    assert netted  # some pair had bad pixels: the maps compared were not all empty


@pytest.mark.unit
def test_a_big_pair_forks_and_gives_the_threads_maps(monkeypatch):
    """At the CLI's size (a million pixels and more) with the real band size: one fork, the same maps."""
    rng = np.random.default_rng(5)
    a = rng.integers(0, 256, (1024, 1024, 4)).astype(np.uint8)
    a[..., 3] = np.where(rng.random((1024, 1024)) < 0.5, 255, rng.integers(0, 256, (1024, 1024)))
    b = np.roll(a, 1, axis=1)
    forks = []
    real = os.fork
    monkeypatch.setattr(os, "fork", lambda: forks.append(1) or real())
    same(*both_ways(a, b, cmp.DiffOptions(shift=1, threshold=2)))
    assert forks == [1]


def _child_only(action):
    """A replacement that runs `action` in the forked child and the real function in the parent."""
    parent = os.getpid()

    def wrap(real):
        def run(*args, **kwargs):
            if os.getpid() != parent:
                action()
            return real(*args, **kwargs)
        return run
    return wrap


@pytest.mark.unit
@pytest.mark.parametrize("where", ["net change", "range bands"])
@pytest.mark.parametrize("how", ["raises", "dies"])
def test_what_the_child_does_not_finish_the_parent_does(small_forks, monkeypatch, where, how):
    rng = np.random.default_rng(11)
    a, b = moved_pair(rng)
    assert nets(a, b)
    options = cmp.DiffOptions(shift=1)
    wanted = cmp.compare(image_from_array(a), image_from_array(b), options, processes=False)

    def fail():
        if how == "raises":
            raise MemoryError("in the child")
        os.kill(os.getpid(), signal.SIGKILL)
    wrap = _child_only(fail)
    if where == "net change":
        monkeypatch.setattr(netchange, "unexplained", wrap(netchange.unexplained))
    else:
        monkeypatch.setattr(shift, "_band", wrap(shift._band))
    got = cmp.compare(image_from_array(a), image_from_array(b), options, processes=True)
    same(wanted, got)


@pytest.mark.unit
@pytest.mark.parametrize("no_child", ["fork refused", "more bands than a pipe holds"])
def test_without_a_child_the_parent_does_everything(small_forks, monkeypatch, no_child):
    rng = np.random.default_rng(17)
    a, b = moved_pair(rng)
    assert nets(a, b, 1.0)
    options = cmp.DiffOptions(shift=1, threshold=1)
    wanted = cmp.compare(image_from_array(a), image_from_array(b), options, processes=False)
    if no_child == "fork refused":
        def refuse():
            raise OSError("Resource temporarily unavailable")
        monkeypatch.setattr(os, "fork", refuse)
    else:
        monkeypatch.setattr(forked, "_ROW", struct.Struct("=60001s"))  # no band's row fits: never forks

        def never():
            raise AssertionError("forked")
        monkeypatch.setattr(os, "fork", never)
    same(wanted, cmp.compare(image_from_array(a), image_from_array(b), options, processes=True))


@pytest.mark.unit
def test_an_interrupted_comparison_leaves_no_child(small_forks, monkeypatch):
    rng = np.random.default_rng(13)
    a, b = moved_pair(rng)
    parent = os.getpid()
    real = shift.fill_bands

    def interrupted(*args, **kwargs):
        if os.getpid() == parent:
            raise KeyboardInterrupt
        return real(*args, **kwargs)
    monkeypatch.setattr(shift, "fill_bands", interrupted)
    children = []
    real_fork = os.fork

    def fork():
        pid = real_fork()
        if pid:
            children.append(pid)
        return pid
    monkeypatch.setattr(os, "fork", fork)
    with pytest.raises(KeyboardInterrupt):
        cmp.compare(image_from_array(a), image_from_array(b), cmp.DiffOptions(shift=1), processes=True)
    assert len(children) == 1
    with pytest.raises(ChildProcessError):
        os.waitpid(children[0], os.WNOHANG)  # neither running nor left unreaped (the suite's other children aside)


@pytest.mark.unit
def test_the_fork_warns_nobody(small_forks):
    rng = np.random.default_rng(14)
    a, b = moved_pair(rng)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cmp.compare(image_from_array(a), image_from_array(b), cmp.DiffOptions(shift=1), processes=True)
