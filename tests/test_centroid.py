"""Centroid varyings with multisampling: where a partly covered pixel reads its shading inputs (tier: unit +
analytic, on both executors).

shaders.md: with `samples = 4` the varyings are read at the fragment's centroid, "at its first covered
sample rather than at the pixel centre, so a silhouette pixel shades a point of its own surface, never one
of the plane extended past the edge"; reference.md: "the pixel centre where every sample passed the early
depth test, else the first sample that did"."""

from __future__ import annotations

import numpy as np
import pytest

from reference import depth, interpolate
from reference.rasterize import SAMPLE_LOCATIONS
from renderer.scene.load import parse_scene

# One triangle receding steeply (its far corner ~40 times as far as its near edge), vertex colors in
# [0.2, 0.8], alpha 1, over a transparent black background, in rgba32f: a pixel's alpha is the share of
# its samples the triangle covers, and rgb / alpha the color its fragment shaded.
STEEP = """
[output]
width = 48
height = 48
samples = {samples}
format = "rgba32f"
background = [0, 0, 0, 0]
[camera]
projection = "perspective"
eye = [0, 0, 1]
target = [0, 0, 0]
fov_y = 60
near = 0.05
far = 100
[[objects]]
topology = "triangle_list"
shading = "unlit"
vertices = [[-0.55, -0.5, 0.4], [0.6, -0.45, 0.35], [0.05, 0.5, -40.0]]
colors = [[0.2, 0.8, 0.5, 1], [0.8, 0.2, 0.3, 1], [0.5, 0.5, 0.8, 1]]
"""


def _shaded_at_partial_pixels(image):
    image = np.asarray(image, np.float64)
    alpha = image[..., 3]
    partial = (alpha > 0) & (alpha < 1)
    return image[partial][:, :3] / alpha[partial][:, None]


@pytest.mark.analytic
def test_a_partly_covered_pixel_shades_a_point_of_its_own_triangle(backend):
    image = np.asarray(backend(STEEP.format(samples=4)), np.float64)
    alpha = image[..., 3]
    partial = (alpha > 0) & (alpha < 1)
    assert partial.sum() > 40  # the triangle's three edges cross many pixels
    assert set(np.round(alpha[partial] * 4).tolist()) <= {1.0, 2.0, 3.0}
    shaded = image[partial][:, :3] / alpha[partial][:, None]
    low, high = np.array([0.2, 0.2, 0.3]), np.array([0.8, 0.8, 0.8])
    # Within the vertices' range up to float32 rounding (a point of the triangle is a convex combination).
    assert (shaded >= low - 1e-5).all() and (shaded <= high + 1e-5).all(), (shaded.min(0), shaded.max(0))


@pytest.mark.analytic
def test_read_at_the_centre_a_partly_covered_pixel_extends_the_triangles_plane_past_its_edge(backend):
    """scene-format.md: `interpolation = "center"`, the pixel centre (GLSL's default): the same triangle's
    edge pixels shade colors the triangle does not have (its plane extended to centres outside it)."""
    shaded = _shaded_at_partial_pixels(backend(STEEP.format(samples=4) + '[render]\ninterpolation = "center"\n'))
    low, high = np.array([0.2, 0.2, 0.3]), np.array([0.8, 0.8, 0.8])
    outside = (shaded < low - 1e-3) | (shaded > high + 1e-3)
    assert outside.any(axis=1).sum() >= 3, (shaded.min(0), shaded.max(0))


@pytest.mark.unit
@pytest.mark.parametrize("samples, shading, colors, centroid", [
    (4, "unlit", True, True), (4, "phong", False, True), (4, "gouraud", False, True), (1, "unlit", True, False),
    (1, "phong", False, False), (4, "flat", False, False), (4, "unlit", False, False),
    (4, "phong", "center", False), (4, "unlit", "center", False)])
def test_only_a_multisampled_program_with_smooth_varyings_reads_them_at_the_centroid(samples, shading, colors,
                                                                                      centroid):
    """The variant key: CENTROID_VARYINGS (and its constant varying) only where a scene has 4x samples, reads at
    the centroid (the default) and has smooth varyings to read; flat shading and unlit without colors read
    none, 1x and `interpolation = "center"` read at the centre."""
    from renderer.scene.geometry import prepare
    from renderer.scene.variant import pipeline_key

    text = STEEP.format(samples=samples).replace('shading = "unlit"', f'shading = "{shading}"')
    if colors == "center":
        text += '[render]\ninterpolation = "center"\n'
        colors = shading == "unlit"
    if not colors:
        text = text.replace("colors = [[0.2, 0.8, 0.5, 1], [0.8, 0.2, 0.3, 1], [0.5, 0.5, 0.8, 1]]", "")
    scene = parse_scene(text, "steep.toml")
    program = pipeline_key(scene, scene.objects[0], prepare(scene.objects[0])).program
    assert program.centroid is centroid
    assert ("CENTROID_VARYINGS" in program.defines()) is centroid


@pytest.mark.unit
def test_the_centroid_is_the_centre_of_a_whole_pixel_else_its_lowest_numbered_passing_sample():
    masks = np.array([0b1111, 0b0001, 0b0010, 0b0110, 0b1100, 0b1000, 0b1011])
    got = interpolate.centroid_offsets(masks, 4)
    lowest = [None, 0, 1, 1, 2, 3, 0]
    assert got[0].tolist() == [0.5, 0.5]
    for row, s in zip(got[1:], lowest[1:], strict=True):
        assert row.tolist() == SAMPLE_LOCATIONS[4][s].tolist()


@pytest.mark.unit
@pytest.mark.parametrize("greater", [False, True])
def test_the_samples_a_fragment_passed_are_those_of_the_depth_test_in_primitive_order(greater):
    """depth.passed_in_order against the test done one fragment after the other, each written as it passes
    (NaN never passing), over random candidates at a few samples with ties and earlier-stored depths."""
    rng = np.random.default_rng(2)
    for _ in range(200):
        n, samples = int(rng.integers(1, 50)), int(rng.integers(1, 6))
        sample = rng.integers(0, samples, n)
        order = rng.permutation(n)
        z = rng.choice(np.linspace(0, 1, 6, dtype=np.float32), n)
        z[rng.random(n) < 0.08] = np.nan
        stored = rng.choice(np.linspace(0, 1, 4, dtype=np.float32), samples)
        buffer, want = stored.copy(), np.zeros(n, bool)
        for i in np.argsort(order):
            if z[i] > buffer[sample[i]] if greater else z[i] < buffer[sample[i]]:
                buffer[sample[i]], want[i] = z[i], True
        assert depth.passed_in_order(sample, z, order, stored, greater).tolist() == want.tolist()
    assert depth.passed_in_order(np.array([0, 0]), np.array([0.5, 0.2], np.float32), np.array([0, 1]),
                                 None).tolist() == [True, True]  # no depth test: every candidate
