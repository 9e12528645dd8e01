"""How the reference splits a frame (reference/pipeline.py): tiles and objects drawn on several threads
(`_parallel`) give the serial result bit for bit, raise the serial loop's error and see the caller's
context; primitives are binned to the tiles their boxes overlap (`_bin`) exactly as a per-tile test would."""

from __future__ import annotations

import contextvars

import numpy as np
import pytest

from reference import pipeline, render_stages, shaders
from renderer.errors import InputError
from renderer.scene.builder import SceneBuilder

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)


def _scene(samples=1):
    b = SceneBuilder().output(width=96, height=80, samples=samples)
    b.camera(projection="perspective", eye=[0.0, 0.5, 3.0], target=[0.0, 0.0, 0.0], fov_y=50.0, near=0.1, far=10.0)
    b.light(type="point", position=[2.0, 2.0, 3.0])
    b.material(name="m", diffuse=[0.7, 0.4, 0.3], specular=[0.5, 0.5, 0.5], shininess=20.0)
    b.object(mesh="sphere", subdivisions=12, shading="phong", material="m", transform=[{"translate": [-0.5, 0.0, 0.0]}])
    b.object(mesh="sphere", subdivisions=8, shading="gouraud", material="m",
             transform=[{"translate": [0.6, 0.2, -0.5]}])
    b.object(mesh="cube", shading="flat", material="m",
             transform=[{"translate": [0.0, -0.6, 0.5]}, {"scale": 0.4}])
    return b.build()


def _equal(a, b):
    return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")


@pytest.mark.parametrize("samples", [1, 4])
def test_threads_give_the_serial_stages(monkeypatch, samples):
    scene = _scene(samples)
    monkeypatch.setenv("RENDERER_REFERENCE_THREADS", "1")
    serial = render_stages(scene, tile=16)  # 30 tiles, 3 objects
    monkeypatch.setenv("RENDERER_REFERENCE_THREADS", "3")
    threaded = render_stages(scene, tile=16)
    for name in ("coverage", "object", "color", "depth", "samples", "image"):
        assert _equal(getattr(serial, name), getattr(threaded, name)), name
    assert serial.varyings.keys() == threaded.varyings.keys()
    for name in serial.varyings:
        assert _equal(serial.varyings[name], threaded.varyings[name]), name
    assert serial.stats == threaded.stats
    assert serial.stats["tiles"] == 30 and serial.stats["shaded"] > 0


def test_the_first_failing_item_is_raised(monkeypatch):
    monkeypatch.setenv("RENDERER_REFERENCE_THREADS", "2")

    def job(i):
        if i in (3, 5):
            raise InputError(f"item {i}")
        return i * i

    for _ in range(20):  # whichever thread fails first, the serial loop's error comes out
        with pytest.raises(InputError, match="item 3"):
            pipeline._parallel(job, range(8))
    assert pipeline._parallel(lambda i: i * i, range(8)) == [i * i for i in range(8)]


def test_jobs_run_in_the_callers_context(monkeypatch):
    monkeypatch.setenv("RENDERER_REFERENCE_THREADS", "2")
    flag = contextvars.ContextVar("flag", default="unset")
    flag.set("caller")
    with shaders.perturbed(+1):
        seen = pipeline._parallel(lambda i: (flag.get(), shaders._PERTURBATION.get()), range(6))
    assert seen == [("caller", (1,))] * 6


@pytest.mark.parametrize("value", ["two", "0", "-1"])
def test_a_bad_thread_count_is_one_input_error(monkeypatch, value):
    monkeypatch.setenv("RENDERER_REFERENCE_THREADS", value)
    with pytest.raises(InputError, match="RENDERER_REFERENCE_THREADS"):
        render_stages(_scene())


@pytest.mark.parametrize("cpus,expected", [(1, 1), (2, 2), (7, 7), (8, 8), (9, 8), (64, 8)])
def test_the_default_thread_count_is_the_cpus_this_process_may_use_at_most_8(monkeypatch, cpus, expected):
    """docs/reference.md: RENDERER_REFERENCE_THREADS, default the CPUs this process may use, at most 8."""
    monkeypatch.delenv("RENDERER_REFERENCE_THREADS", raising=False)
    monkeypatch.setattr(pipeline.os, "sched_getaffinity", lambda pid: set(range(cpus)))
    monkeypatch.setattr(pipeline.os, "cpu_count", lambda: 1000)  # the affinity counts, not the machine's CPUs
    assert pipeline.threads() == expected
    monkeypatch.setenv("RENDERER_REFERENCE_THREADS", "12")
    assert pipeline.threads() == 12  # a count given is taken as it is


@pytest.mark.parametrize("width,height,tile", [(100, 70, 16), (512, 512, 256), (37, 300, 64)])
def test_bins_are_the_per_tile_box_test(width, height, tile):
    rng = np.random.default_rng(width)
    x0 = rng.integers(-2 * width, 2 * width, 3000)
    y0 = rng.integers(-2 * height, 2 * height, 3000)
    # mostly small boxes, some huge, some empty or inverted
    box = np.stack([x0, y0, x0 + rng.integers(-3, 40, 3000) * rng.integers(1, 5, 3000),
                    y0 + rng.integers(-3, 40, 3000)], axis=1)
    box[:50, 2:] = box[:50, :2] + 10 * max(width, height)
    bins = pipeline._bin(box, width, height, tile)
    expected = {}
    for ty0 in range(0, height, tile):
        for tx0 in range(0, width, tile):
            tx1, ty1 = min(tx0 + tile, width), min(ty0 + tile, height)
            rows = np.flatnonzero((box[:, 0] < tx1) & (box[:, 2] > tx0) & (box[:, 1] < ty1) & (box[:, 3] > ty0)
                                  & (box[:, 2] > box[:, 0]) & (box[:, 3] > box[:, 1]))
            if len(rows):
                expected[(ty0 // tile, tx0 // tile)] = rows
    assert bins.keys() == expected.keys()
    for key, rows in expected.items():
        assert np.array_equal(bins[key], rows), key
    assert pipeline._bin(box[:0], width, height, tile) == {}


def test_tile_size_gives_every_thread_two_tiles(monkeypatch):
    monkeypatch.setenv("RENDERER_REFERENCE_THREADS", "2")
    assert pipeline._tile_size(1024, 1024) == 512  # 4 tiles
    assert pipeline._tile_size(512, 512) == 256  # 512 would be one tile
    assert pipeline._tile_size(64, 64) == 256
