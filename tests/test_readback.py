"""The readback at odd and even sizes on every path (tier: analytic): every pixel of the image carries its own
x and y, so a row pitch, a row order or a channel order read wrong shows as a wrong value at a known place.

Paths: the linear image read in place (renderer/vulkan/resources.py Image.read) and the optimal image copied
to a buffer (the capture frame of renderer compare uses it), each at 1 and 4 samples (the resolve target),
on every output format, into a new array and into the caller's `out`.
"""

from __future__ import annotations

import numpy as np
import pytest

from renderer.scene import parse_scene

pytestmark = pytest.mark.analytic  # the test tier (tests/conftest.py: every test has one)

SIZES = [(1, 1), (3, 2), (2, 3), (5, 7), (8, 6), (17, 9), (64, 33), (33, 64)]
DTYPES = {"rgba8": np.uint8, "rgba16f": np.float16, "rgba32f": np.float32}


def pixel_ids(width: int, height: int, fmt: str) -> tuple[str, np.ndarray]:
    """A scene with one point at every pixel center, colored by its pixel, and the image it must give."""
    ys, xs = np.mgrid[0:height, 0:width]
    # Values each format holds exactly: 8-bit levels on rgba8, multiples of 1/256 (exact in float16) else.
    scale = 255.0 if fmt == "rgba8" else 256.0
    rgb = np.stack([xs, ys, (xs * 7 + ys * 3) % 200], axis=-1).reshape(-1, 3) / scale
    vertices = np.stack([xs.ravel() + 0.5, ys.ravel() + 0.5, np.full(xs.size, 0.5)], axis=-1)
    text = (f'[output]\nwidth = {width}\nheight = {height}\nformat = "{fmt}"\nbackground = [0, 0, 0, 0]\n'
            f'[camera]\nprojection = "screen"\n[[objects]]\ntopology = "point_list"\n'
            f"vertices = {vertices.tolist()}\ncolors = {rgb.tolist()}\n")
    expected = np.concatenate([rgb.reshape(height, width, 3), np.ones((height, width, 1))], axis=-1)
    expected = np.round(expected * 255).astype(np.uint8) if fmt == "rgba8" else expected.astype(DTYPES[fmt])
    return text, expected


@pytest.mark.parametrize("fmt", sorted(DTYPES))
@pytest.mark.parametrize("samples", [1, 4])
@pytest.mark.parametrize("width, height", SIZES, ids=[f"{w}x{h}" for w, h in SIZES])
def test_every_pixel_reads_back_where_it_was_drawn(vulkan, width, height, samples, fmt):
    text, expected = pixel_ids(width, height, fmt)
    scene = parse_scene(text.replace("[camera]", f"samples = {samples}\n[camera]"), "<readback>")
    seen = {}
    for capture in (False, True):
        frame = vulkan.prepare(scene, capture=capture)
        try:
            seen[capture] = frame.linear
            image = frame.submit().image
            assert image.shape == (height, width, 4) and image.dtype == DTYPES[fmt]
            np.testing.assert_array_equal(image, expected)
            out = np.full((height, width, 4), 7, DTYPES[fmt])
            got = frame.submit(out).image
            assert got is out or np.shares_memory(got, out)
            np.testing.assert_array_equal(out, expected)
        finally:
            frame.destroy()
    assert seen[True] is False  # the capture frame copies through the readback buffer
    assert seen[False] is True  # lavapipe renders the plain frame into a linear image read in place


def test_a_frame_refuses_an_out_array_of_the_wrong_shape_or_type(vulkan):
    text, _ = pixel_ids(5, 3, "rgba8")
    frame = vulkan.prepare(parse_scene(text, "<readback>"))
    try:
        for bad in (np.zeros((3, 5, 4), np.float32), np.zeros((5, 3, 4), np.uint8),
                    np.zeros((3, 10, 4), np.uint8)[:, ::2]):
            with pytest.raises(ValueError, match=r"out must be a contiguous \(3, 5, 4\) uint8 array"):
                frame.submit(bad)
    finally:
        frame.destroy()
