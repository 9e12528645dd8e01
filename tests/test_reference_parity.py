"""Parity: the reference against lavapipe on small inline scenes, through the shared `vulkan` fixture
(tests/conftest.py: validation on, zero messages).

Coverage (the probe images of renderer.parity) must be identical; colors within one output level.
"""

from __future__ import annotations

import numpy as np
import pytest

from renderer.parity import compare_backends
from renderer.scene import parse_scene
from renderer.scene.builder import SceneBuilder

pytestmark = [pytest.mark.parity, pytest.mark.filterwarnings("ignore::DeprecationWarning")]


LIT = """
[output]
width = 48
height = 32
background = [0.1, 0.2, 0.3, 1.0]
samples = {samples}
format = "{format}"
[camera]
projection = "perspective"
eye = [0.0, 0.5, 3.0]
target = [0.0, 0.0, 0.0]
fov_y = 45.0
near = 0.1
far = 20.0
[render]
cull = "{cull}"
depth_test = {depth}
[[lights]]
type = "point"
position = [2.0, 3.0, 4.0]
attenuation = "inverse_square"
intensity = 20.0
[[lights]]
type = "directional"
direction = [-1.0, -0.5, -0.3]
color = [0.5, 0.6, 1.0]
[[materials]]
name = "shiny"
ambient = [0.05, 0.05, 0.05]
diffuse = [0.7, 0.3, 0.2]
specular = [0.5, 0.5, 0.5]
shininess = 24.0
[[objects]]
mesh = "sphere"
subdivisions = 10
shading = "{shading}"
material = "shiny"
[[objects]]
mesh = "cube"
shading = "{shading}"
material = "shiny"
transform = [{{ rotate = {{ axis = [1.0, 1.0, 0.0], degrees = 30.0 }} }},
             {{ translate = [0.8, -0.2, -0.5] }}, {{ scale = 0.6 }}]
[[objects]]
mesh = "plane"
size = 40.0
shading = "{shading}"
transform = [{{ translate = [0.0, -1.0, 0.0] }}]
"""

CASES = [
    ("unlit", "none", "true", 1, "rgba8"),
    ("phong", "none", "true", 1, "rgba8"),
    ("blinn", "back", "true", 1, "rgba8"),
    ("gouraud", "back", "true", 1, "rgba8"),
    ("flat", "front", "true", 1, "rgba8"),
    ("phong", "none", "false", 1, "rgba8"),
    ("phong", "back", "true", 4, "rgba8"),
    ("gouraud", "none", "false", 4, "rgba8"),
    ("phong", "none", "true", 1, "rgba16f"),
    ("unlit", "none", "true", 4, "rgba32f"),
]


@pytest.mark.parametrize("shading,cull,depth,samples,fmt", CASES)
def test_lit_scene(vulkan, shading, cull, depth, samples, fmt):
    scene = parse_scene(LIT.format(shading=shading, cull=cull, depth=depth, samples=samples, format=fmt))
    r = compare_backends(scene, vulkan)
    assert r["coverage_mismatches"] == 0, r["coverage_mismatch_pixels"]
    assert r["max_level_difference"] <= 1.0


def _screen(topology, samples, n, seed, depth=False, size=32):
    rng = np.random.default_rng(seed)
    k = {"triangle_list": 3, "triangle_strip": 5, "triangle_fan": 5, "line_list": 2, "line_strip": 4,
         "point_list": 1}[topology]
    builder = (SceneBuilder().output(width=size, height=size, samples=samples).camera(projection="screen")
               .settings(depth_test=depth))
    for _ in range(n):
        v = rng.uniform(-4, size + 4, (k, 3))
        v[:, 2] = rng.uniform(0, 1, k)
        if rng.random() < 0.5:
            v[:, :2] = np.round(v[:, :2] * 2) / 2  # on pixel centers and pixel edges
        if rng.random() < 0.3:
            v[:, :2] += rng.choice([-1, 1]) / 256
        builder.object(topology=topology, vertices=v, colors=rng.uniform(0, 1, (k, 4)))
    return builder.build()


TOPOLOGIES = ["triangle_list", "triangle_strip", "triangle_fan", "line_list", "line_strip", "point_list"]


@pytest.mark.parametrize("samples", [1, 4])
@pytest.mark.parametrize("topology", TOPOLOGIES)
def test_screen_topologies(vulkan, topology, samples):
    for seed in range(3):
        r = compare_backends(_screen(topology, samples, 20, seed, depth=bool(seed)), vulkan)
        assert r["coverage_mismatches"] == 0, (seed, r["coverage_mismatch_pixels"])
        assert r["max_level_difference"] <= 1.0


@pytest.mark.parametrize("samples", [1, 4])
def test_lines_with_depth(vulkan, samples):
    r = compare_backends(_screen("line_list", samples, 20, 2, depth=True), vulkan)
    assert r["coverage_mismatches"] == 0
    assert r["max_level_difference"] <= 1.0


def _line(p0, p1, samples, width=32, height=32):
    return (SceneBuilder().output(width=width, height=height, samples=samples, format="rgba32f")
            .camera(projection="screen")
            .object(topology="line_list", vertices=[[p0[0], p0[1], 0.5], [p1[0], p1[1], 0.5]],
                    colors=[[1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0]]).build())


# Each case isolates one of lavapipe's line rules (see reference/rasterize.py): clipping at the frame edge,
# the multisampled bounding box (a line wholly in the last column / row or in the last column of a 64-px
# tile draws nothing at 4x), half-away rounding at sub-pixel ties, the half-pixel plane slip at 4x.
LINE_CASES = [
    ((20.0, 10.0), (40.0, 12.0)), ((31.5357, 21.2558), (35.3295, 29.4780)), ((-3.2, 5.0), (12.0, -6.0)),
    ((31.625, 2.0), (31.625, 30.0)), ((2.0, 31.625), (30.0, 31.625)), ((31.6, 10.0), (33.9, 12.0)),
    ((25.061243, 31.376953125), (-3.968969, 20.501762)), ((7.078125, 7.259765625), (17.85546875, 18.455078125)),
    ((2.3, 4.1), (29.7, 4.6)),
]


@pytest.mark.parametrize("samples", [1, 4])
@pytest.mark.parametrize("p0,p1", LINE_CASES)
def test_line_rules(vulkan, p0, p1, samples):
    scene = _line(p0, p1, samples)
    vk = vulkan.render(scene).image
    from reference import render
    ref = render(scene)
    assert np.array_equal(ref[..., 3], vk[..., 3])  # coverage: alpha is k/S
    assert np.max(np.abs(ref - vk)) <= 1.0 / 255


def test_line_in_the_last_column_of_a_tile(vulkan):
    # lavapipe bins a 4x line by its (one pixel too far right) box: all its samples in column 63 -> none.
    for x, samples in ((63.625, 4), (63.625, 1), (63.5, 4)):
        scene = _line((x, 2.0), (x, 30.0), samples, width=128)
        from reference import render
        assert np.array_equal(render(scene)[..., 3], vulkan.render(scene).image[..., 3]), (x, samples)


@pytest.mark.unit
@pytest.mark.parametrize("channel", [0, 1, 2, 3])
def test_a_probe_pixel_differing_in_any_one_channel_is_a_coverage_mismatch(channel):
    """The probe's red and green say which object won, its alpha how many samples it covered: a pixel
    differing in any one of them is a coverage mismatch (a fake device hands back the reference's own color
    image and its probe with one channel of one pixel changed)."""
    import types

    from reference import render, rules
    from renderer.parity import coverage_probe

    scene = parse_scene(LIT.format(shading="phong", cull="none", depth="true", samples=1, format="rgba8"))
    generation = rules.measured_rule_sets()[0]
    with rules.using(generation):
        color, probe = render(scene, "fp32"), render(coverage_probe(scene), "fp32")
    changed = probe.copy()
    changed[5, 7, channel] ^= 1

    class Device:
        def __init__(self):
            self.images = [color, changed]

        def render(self, what, linear_path=False):
            return types.SimpleNamespace(image=self.images.pop(0))

    result = compare_backends(scene, Device(), generation=generation)
    assert result["coverage_mismatches"] == 1 and result["coverage_mismatch_pixels"] == [[5, 7]]
    assert result["max_level_difference"] == 0
