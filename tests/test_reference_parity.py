"""Parity: the reference against lavapipe on small inline scenes. Needs Vulkan (skipped without it).

Coverage (the probe images of reference.parity) must be identical; colors within one output level.
Known gaps, marked xfail: lines (a few pixels per scene at 1x, more at 4x).
"""

from __future__ import annotations

import numpy as np
import pytest

from reference.parity import compare_backends
from renderer.scene import parse_scene

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


@pytest.fixture(scope="module")
def vulkan():
    try:
        from renderer.vulkan import VulkanRenderer
        r = VulkanRenderer(validation=True)
    except Exception as exc:  # no loader, no lavapipe: these tests need the GPU side
        pytest.skip(f"Vulkan unavailable: {exc}")
    yield r
    assert r.validation_messages == []
    r.close()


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


def _screen(topology, samples, n, seed, depth="false", size=32):
    rng = np.random.default_rng(seed)
    k = {"triangle_list": 3, "triangle_strip": 5, "triangle_fan": 5, "line_list": 2, "line_strip": 4,
         "point_list": 1}[topology]
    objs = []
    for _ in range(n):
        v = rng.uniform(-4, size + 4, (k, 3))
        v[:, 2] = rng.uniform(0, 1, k)
        if rng.random() < 0.5:
            v[:, :2] = np.round(v[:, :2] * 2) / 2  # on pixel centers and pixel edges
        if rng.random() < 0.3:
            v[:, :2] += rng.choice([-1, 1]) / 256
        objs.append(f"[[objects]]\ntopology = \"{topology}\"\nvertices = {v.tolist()}\n"
                    f"colors = {rng.uniform(0, 1, (k, 4)).tolist()}\n")
    return parse_scene(f"[output]\nwidth = {size}\nheight = {size}\nsamples = {samples}\n"
                       f"[camera]\nprojection = \"screen\"\n[render]\ndepth_test = {depth}\n" + "\n".join(objs))


# Strict: the day the line rasterizer matches, these fail and the marks must go.
_LINES_DIFFER = pytest.mark.xfail(strict=True, reason="lines: a few pixels per scene differ (1x: 1 of 3 seeds "
                                  "exact; 4x: multisample line rasterization not modelled yet)")
TOPOLOGIES = ["triangle_list", "triangle_strip", "triangle_fan", pytest.param("line_list", marks=_LINES_DIFFER),
              pytest.param("line_strip", marks=_LINES_DIFFER), "point_list"]


@pytest.mark.parametrize("samples", [1, 4])
@pytest.mark.parametrize("topology", TOPOLOGIES)
def test_screen_topologies(vulkan, topology, samples):
    lines = topology.startswith("line")
    for seed in range(3):
        depth = "true" if seed and not lines else "false"
        r = compare_backends(_screen(topology, samples, 20, seed, depth=depth), vulkan)
        assert r["coverage_mismatches"] == 0, (seed, r["coverage_mismatch_pixels"])
        assert r["max_level_difference"] <= 1.0


@pytest.mark.xfail(strict=True, reason="lines with the depth test: a few pixels differ (line depth plane or "
                                        "tie order); "
                          "not yet explained")
def test_lines_with_depth(vulkan):
    r = compare_backends(_screen("line_list", 1, 20, 2, depth="true"), vulkan)
    assert r["coverage_mismatches"] == 0
