"""Renders, on Vulkan and on the reference (the `backend` fixture), against results worked out on paper
(tier: analytic).

Each scene here is small and chosen so the expected pixel values follow from the
lighting formula or the rasterization rules alone.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from renderer.scene.builder import SceneBuilder

pytestmark = pytest.mark.analytic  # the test tier (tests/conftest.py: every test has one)

def screen(objects: list[dict], w=32, h=32, samples=1, fmt="rgba8", depth=True, cull="none"):
    """A screen-space scene (camera "screen": vertices in pixels) of `objects` on black."""
    builder = (SceneBuilder().output(width=w, height=h, background=[0, 0, 0, 1], samples=samples, format=fmt)
               .camera(projection="screen").settings(depth_test=depth, cull=cull))
    for obj in objects:
        builder.object(**obj)
    return builder.build()


def tri(vertices, color=(1, 1, 1), **extra) -> list[dict]:
    """One object of raw vertices in one color, as a list so that objects add up with +."""
    return [{"vertices": [list(v) for v in vertices], "colors": [list(color)] * len(vertices), **extra}]


def test_device_is_lavapipe(vulkan):
    assert "llvmpipe" in vulkan.ctx.properties.deviceName


def test_flat_quad_pixels_equal_the_expected_color(backend):
    quad = [(4, 4, 0.5), (28, 4, 0.5), (28, 20, 0.5), (4, 4, 0.5), (28, 20, 0.5), (4, 20, 0.5)]
    img = backend(screen(tri(quad, (0.2, 0.4, 0.6))))
    inside = img[4:20, 4:28]
    # UNORM8 conversion rounds x * 255 to nearest: 51, 102, 153 exactly.
    assert (inside == [51, 102, 153, 255]).all()
    outside = np.ones(img.shape[:2], bool)
    outside[4:20, 4:28] = False
    assert (img[outside] == [0, 0, 0, 255]).all()


def test_float_formats_keep_the_shader_values(backend):
    quad = [(0, 0, 0.5), (16, 0, 0.5), (0, 16, 0.5)]
    img32 = backend(screen(tri(quad, (0.3, 1.7, -0.25)), w=16, h=16, fmt="rgba32f"))
    assert img32.dtype == np.float32
    assert (img32[2, 2] == np.float32([0.3, 1.7, -0.25, 1.0])).all()  # unlit colors are not clamped
    img16 = backend(screen(tri(quad, (0.3, 1.7, -0.25)), w=16, h=16, fmt="rgba16f"))
    # Measured: lavapipe converts float32 to a float16 attachment rounding toward zero (the spec
    # allows it), so 0.3 becomes 0.2998 where numpy's round-to-nearest gives 0.3.
    expected = f16_toward_zero(np.float32([0.3, 1.7, -0.25, 1.0]))
    assert img16.dtype == np.float16 and (img16[2, 2] == expected).all()
    assert (expected != np.float16([0.3, 1.7, -0.25, 1.0])).any()


def f16_toward_zero(x: np.ndarray) -> np.ndarray:
    nearest = x.astype(np.float16)
    overshoot = np.abs(nearest.astype(np.float32)) > np.abs(x)
    return np.where(overshoot, np.nextafter(nearest, np.float16(0)), nearest)


def test_y_points_down_in_screen_space_and_up_in_world(backend):
    img = backend(screen(tri([(0, 0, 0.5), (32, 0, 0.5), (0, 8, 0.5)])))
    assert img[1, 1, 0] == 255 and img[30, 1, 0] == 0
    (obj,) = tri([(-1, 0.5, 0), (1, 0.5, 0), (-1, 1, 0)], shading="unlit")
    world = (SceneBuilder().output(width=32, height=32)
             .camera(projection="orthographic", eye=[0, 0, 5], target=[0, 0, 0], left=-1.0, right=1.0,
                     bottom=-1.0, top=1.0, near=1, far=10).object(**obj).build())
    img = backend(world)
    assert img[1, 1, 0] == 255 and img[30, 1, 0] == 0  # world +y is the top of the image


def lit_plane(lights: list[dict], material: dict, w=16, h=16, samples=1):
    """Orthographic camera looking straight down at a 2x2 plane (normal +y) filling the frame."""
    builder = (SceneBuilder().output(width=w, height=h, samples=samples)
               .camera(projection="orthographic", eye=[0, 5, 0], target=[0, 0, 0], up=[0, 0, -1],
                       left=-1.0, right=1.0, bottom=-1.0, top=1.0, near=1, far=10))
    for light in lights:
        builder.light(**light)
    return (builder.material(name="m", **material)
            .object(mesh="plane", size=2.0, material="m", shading="phong").build())


@pytest.mark.parametrize("theta", [0, 30, 45, 60, 80, 90, 120])
def test_diffuse_brightness_is_proportional_to_cos_theta(backend, theta):
    t = math.radians(theta)
    light = {"type": "directional", "direction": [-math.sin(t), -math.cos(t), 0.0]}
    img = backend(lit_plane([light], {"ambient": [0, 0, 0], "diffuse": [1, 1, 1], "specular": [0, 0, 0]}))
    expected = max(math.cos(t), 0.0) * 255
    assert np.abs(img[..., :3].astype(float) - expected).max() <= 0.5 + 1e-6


def test_inverse_square_falloff(backend):
    values = {}
    for height in (1.0, 2.0, 4.0):
        light = {"type": "point", "position": [0.0, height, 0.0], "intensity": 0.9, "attenuation": "inverse_square"}
        img = backend(lit_plane([light], {"ambient": [0, 0, 0], "diffuse": [1, 1, 1]}, w=64, h=64))
        # The four pixels around the image center see the light almost straight above.
        values[height] = img[31:33, 31:33, 0].astype(float).mean()
    for height, value in values.items():
        r2 = height**2 + 2 * (1 / 64) ** 2  # pixel centers sit half a pixel off the axis
        n_dot_l = height / math.sqrt(r2)
        assert value == pytest.approx(0.9 * n_dot_l / r2 * 255, abs=0.51)
    assert values[1.0] / values[2.0] == pytest.approx(4.0, rel=0.01)


def test_no_attenuation_is_distance_independent(backend):
    img = backend(lit_plane([{"type": "point", "position": [0.0, 100.0, 0.0], "intensity": 0.5}],
                            {"ambient": [0, 0, 0], "diffuse": [1, 1, 1]}))
    assert np.abs(img[..., 0].astype(int) - 128).max() <= 1  # 0.5 * 255 = 127.5, n.l ~ 1


def test_ambient_is_added_once_and_the_sum_clamps(backend):
    light = {"type": "directional", "direction": [0, -1, 0]}
    img = backend(lit_plane([light] * 2, {"ambient": [0.1, 0.1, 0.1], "diffuse": [0.3, 0.6, 0.0]}))
    # 0.1 + 2 * 0.3 = 0.7; 0.1 + 2 * 0.6 = 1.3 -> clamps to 1; 0.1 + 0 = 0.1.
    assert np.abs(img[8, 8, :3].astype(int) - [round(0.7 * 255), 255, round(0.1 * 255)]).max() <= 1


def test_phong_specular_peak_matches_the_formula(backend):
    # Light and eye both straight above: r = v at the center, so s = 1 there; elsewhere below.
    light = {"type": "directional", "direction": [0, -1, 0]}
    img = backend(lit_plane([light], {"ambient": [0, 0, 0], "diffuse": [0, 0, 0], "specular": [0.5, 0.5, 0.5],
                                      "shininess": 10}))
    # Orthographic: v is the direction to the eye (0,5,0) from each point; near the center ~ straight up.
    p = np.array([1 / 16, 0, 1 / 16])  # center-most pixel center offset
    v = (np.array([0, 5, 0]) - p) / np.linalg.norm(np.array([0, 5, 0]) - p)
    expected = 0.5 * v[1] ** 10 * 255
    assert abs(int(img[8, 8, 0]) - expected) <= 1
    assert img[0, 0, 0] < img[8, 8, 0]


def test_depth_test_keeps_the_nearer_triangle_in_either_order(backend):
    near = tri([(0, 0, 0.2), (32, 0, 0.2), (0, 32, 0.2)], (1, 0, 0))
    far = tri([(0, 0, 0.8), (32, 0, 0.8), (0, 32, 0.8)], (0, 1, 0))
    for objects in (near + far, far + near):
        assert tuple(backend(screen(objects))[4, 4, :3]) == (255, 0, 0)
    # Without the depth test the last one drawn wins.
    assert tuple(backend(screen(near + far, depth=False))[4, 4, :3]) == (0, 255, 0)


@pytest.mark.parametrize("cull, ccw_drawn, cw_drawn", [("none", True, True), ("back", True, False),
                                                        ("front", False, True)])
def test_culling_by_winding_as_seen_on_screen(backend, cull, ccw_drawn, cw_drawn):
    # On the screen (y down) (0,0) -> (0,16) -> (16,0) turns counter-clockwise: a front face.
    ccw = tri([(0, 0, 0.5), (0, 16, 0.5), (16, 0, 0.5)])
    cw = tri([(32, 32, 0.5), (16, 32, 0.5), (32, 16, 0.5)])
    img = backend(screen(ccw + cw, cull=cull))
    assert (img[2, 2, 0] == 255) == ccw_drawn
    assert (img[29, 29, 0] == 255) == cw_drawn


def test_pixel_centers_and_top_left_rule(backend):
    # A 4x4 square whose edges run exactly through pixel centers (x = 2.5 .. 6.5): the left and
    # top edges are included, the right and bottom ones not, so exactly pixels 2..5 are covered.
    square = [(2.5, 2.5, 0.5), (2.5, 6.5, 0.5), (6.5, 6.5, 0.5), (2.5, 2.5, 0.5), (6.5, 6.5, 0.5),
              (6.5, 2.5, 0.5)]
    img = backend(screen(tri(square), w=10, h=10))
    covered = img[..., 0] == 255
    expected = np.zeros((10, 10), bool)
    expected[2:6, 2:6] = True
    assert (covered == expected).all()


def test_msaa_resolves_partial_coverage_at_edges(backend):
    diagonal = tri([(0, 0, 0.5), (32, 0, 0.5), (0, 32, 0.5)])
    one = backend(screen(diagonal, samples=1))[..., 0]
    four = backend(screen(diagonal, samples=4))[..., 0]
    assert set(np.unique(one)) == {0, 255}
    partial = set(np.unique(four)) - {0, 255}
    assert partial and partial <= {64, 128, 191}  # 1, 2 or 3 of 4 samples: k/4 * 255 rounded
    assert (four[2, 2] == 255) and (four[30, 30] == 0)


def test_points_and_lines_cover_the_expected_pixels(backend):
    objs = [{"topology": "point_list", "vertices": [[3.5, 4.5, 0]]},
            {"topology": "line_list", "vertices": [[8, 10.5, 0], [20, 10.5, 0]]}]
    img = backend(screen(objs, depth=False))[..., 0] > 0
    assert img[4, 3] and img[:, :6].sum() == 1  # a 1-pixel point at its pixel
    row = np.nonzero(img[10])[0]
    assert img[:, 6:].sum() == len(row) == 12 and row[0] == 8  # a horizontal line: pixels 8..19


def test_gouraud_and_phong_differ_on_a_coarse_sphere(backend):
    base = """
[output]
width = 64
height = 64
[camera]
projection = "perspective"
eye = [0, 0, 3]
target = [0, 0, 0]
fov_y = 50
near = 0.1
far = 10
[[lights]]
type = "directional"
direction = [-0.3, -0.3, -1]
[[materials]]
name = "m"
specular = [1, 1, 1]
shininess = 30
[[objects]]
mesh = "sphere"
subdivisions = 6
material = "m"
"""
    phong = backend(base + "shading = 'phong'").astype(int)
    gouraud = backend(base + "shading = 'gouraud'").astype(int)
    blinn = backend(base + "shading = 'blinn'").astype(int)
    flat = backend(base + "shading = 'flat'").astype(int)
    for other in (gouraud, blinn, flat):
        assert np.abs(phong - other).max() > 20
    # Same silhouette: coverage is the same whatever the shading.
    assert ((phong[..., :3].sum(-1) > 0) == (gouraud[..., :3].sum(-1) > 0)).mean() > 0.995


def test_variant_key_leaves_out_what_the_scene_does_not_use(vulkan):
    unlit = screen(tri([(0, 0, 0.5), (8, 0, 0.5), (0, 8, 0.5)]), depth=False)
    frame = vulkan.prepare(unlit)
    try:
        # rgba8 at one sample: only the guard against llvmpipe's linear path, never cleared, read nor written.
        assert frame.key.guard_depth and frame.depth is not None and frame.resolve is None
        assert not frame.keep_depth and not hasattr(frame, "depth_readback")
        (draw,) = frame.draws
        assert len(draw.buffers) == 2  # position and color; no normal buffer
        assert draw.key.light_count == 0 and not draw.key.has_specular
    finally:
        frame.destroy()
    for fmt, samples in (("rgba32f", 1), ("rgba8", 4)):  # formats and sample counts the linear path never takes
        frame = vulkan.prepare(screen(tri([(0, 0, 0.5), (8, 0, 0.5), (0, 8, 0.5)]), fmt=fmt, samples=samples,
                                      depth=False))
        try:
            assert frame.depth is None and not frame.key.guard_depth, fmt
        finally:
            frame.destroy()
    lit = lit_plane([{"type": "directional", "direction": [0, -1, 0]}], {"diffuse": [1, 1, 1]}, samples=4)
    frame = vulkan.prepare(lit)
    try:
        assert frame.depth is not None and frame.resolve is not None
        (draw,) = frame.draws
        assert len(draw.buffers) == 2  # position and normal; no color buffer
        assert draw.key.light_count == 1 and not draw.key.has_specular  # specular is zero
    finally:
        frame.destroy()


def test_pipelines_are_cached_by_key():
    from renderer.vulkan import VulkanRenderer

    scene = screen(tri([(0, 0, 0.5), (8, 0, 0.5), (0, 8, 0.5)], (0.5, 0.5, 0.5)))
    with VulkanRenderer(validation=True) as fresh:
        assert fresh.render(scene).stats["pipelines_built"] == 1
        again = fresh.render(scene)
        assert again.stats["pipelines_built"] == 0 and again.stats["spirv_compiled"] == 0
        other = fresh.render(screen(tri([(0, 0, 0.5), (8, 0, 0.5), (0, 8, 0.5)], topology="triangle_fan")))
        assert other.stats["pipelines_built"] == 1 and other.stats["spirv_compiled"] == 0  # same program
        assert fresh.validation_messages == []


def test_device_limit_is_checked(vulkan, monkeypatch):
    from renderer.errors import InputError

    scene = screen(tri([(0, 0, 0.5), (8, 0, 0.5), (0, 8, 0.5)]), w=64, h=64)

    class Limits:
        maxImageDimension2D = 32

    monkeypatch.setattr(vulkan.ctx, "limits", Limits())
    with pytest.raises(InputError) as info:
        vulkan.prepare(scene)
    assert info.value.key == "output.width" and "maxImageDimension2D" in str(info.value)


def test_shader_precision_variants(vulkan):
    """fp64 arithmetic lands within a level of fp32 on a lit scene; fp16 compiles, runs, and costs accuracy."""
    from renderer.scene import load_scene

    path = Path(__file__).resolve().parent.parent / "scenes" / "shading_models.toml"
    images = {}
    for precision in ("fp16", "fp32", "fp64"):
        scene = load_scene(path, {"render.precision": precision, "output.samples": 1})
        result = vulkan.render(scene)
        assert result.key.precision == precision
        assert all(p.program.precision == precision for p in result.key.pipelines)
        images[precision] = result.image.astype(int)
    assert np.abs(images["fp64"] - images["fp32"]).max() <= 1
    # fp16 also transforms the vertices in half precision (~1/2048 relative): silhouettes move by a
    # fraction of a pixel, so compare shading where both cover, and coverage separately.
    background = np.array([13, 13, 20])
    both = (np.abs(images["fp16"][..., :3] - background).max(-1) > 0) & (
        np.abs(images["fp64"][..., :3] - background).max(-1) > 0)
    fp16_error = np.abs(images["fp16"] - images["fp64"]).max(-1)[both].max()
    assert 1 < fp16_error < 64  # half precision: visibly coarser, but still the same picture
    drawn16 = np.abs(images["fp16"][..., :3] - background).max(-1) > 0
    drawn64 = np.abs(images["fp64"][..., :3] - background).max(-1) > 0
    assert (drawn16 != drawn64).sum() < 0.001 * drawn64.size


def test_reversed_z_separates_planes_that_standard_depth_cannot(backend):
    """Two parallel quads 0.05 apart at distance 500 (near 0.01, far 1000), the farther drawn first.

    Standard depth: d = f/(f-n) (1 - n/z) puts both near 1, where float32 steps are 6e-8, while the
    planes differ by n dz / z^2 = 2e-9: they quantize to the same depth and the far one, drawn first,
    keeps the pixels. Reversed: d ~ n/z = 2e-5, where the steps are 1.8e-12: the near one wins.
    """
    def scene(reversed_z):
        s = 300.0
        builder = (SceneBuilder().output(width=32, height=32)
                   .camera(projection="perspective", eye=[0, 0, 0], target=[0, 0, -1], fov_y=30, near=0.01, far=1000)
                   .settings(reversed_z=reversed_z))
        for z, color in ((-500.05, (1, 0, 0)), (-500.0, (0, 1, 0))):
            (obj,) = tri([(-s, -s, z), (s, -s, z), (s, s, z), (-s, -s, z), (s, s, z), (-s, s, z)], color,
                         shading="unlit")
            builder.object(**obj)
        return builder.build()
    standard = backend(scene(False))
    reversed_ = backend(scene(True))
    assert (reversed_[..., 1] == 255).all() and (reversed_[..., 0] == 0).all()
    assert (standard[..., 0] == 255).mean() > 0.5  # the far plane shows through: z-fighting


def test_submit_into_a_reused_array(vulkan):
    scene = screen(tri([(0, 0, 0.5), (32, 0, 0.5), (0, 32, 0.5)], (0.2, 0.4, 0.6)))
    frame = vulkan.prepare(scene)
    try:
        first = frame.submit().image
        out = np.zeros_like(first)
        again = frame.submit(out=out)
        assert again.image is out and (out == first).all()
        with pytest.raises(ValueError):
            frame.submit(out=np.zeros((2, 2, 4), np.uint8))
    finally:
        frame.destroy()


@pytest.mark.analytic
@pytest.mark.parametrize("colors", [False, True])
def test_a_flat_shaded_triangle_is_one_color_under_a_near_point_light(backend, colors):
    """docs/scene-format.md: flat shading is lit once per triangle, with the face normal at the provoking
    (first) vertex. A point light just in front of a large triangle, with a highlight, would shade it with a
    strong gradient per pixel or per vertex (vertex colors too, when the mesh has them): flat, every covered
    pixel is one color, the one lit at the first vertex."""
    b = (SceneBuilder().output(width=48, height=48, background=[0, 0, 0, 0])
         .camera(projection="orthographic", eye=[0, 0, 3], target=[0, 0, 0], left=-1, right=1, bottom=-1, top=1,
                 near=0.1, far=10)
         .light(type="point", position=[0.6, 0.5, 0.4])
         .material(name="m", ambient=[0.05, 0.05, 0.05], diffuse=[0.7, 0.4, 0.3], specular=[0.5] * 3, shininess=8))
    vertex_colors = {"colors": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]} if colors else {}
    b.object(vertices=[[-0.9, -0.9, 0], [0.9, -0.9, 0], [0, 0.9, 0]], normals=[[0, 0, 1], [0.5, 0, 0.87],
                                                                               [0, 0.5, 0.87]],
             material="m", shading="flat", **vertex_colors)
    image = backend(b.build())
    covered = image[..., 3] > 0
    assert covered.sum() > 500
    assert len(np.unique(image[covered].reshape(-1, 4), axis=0)) == 1
