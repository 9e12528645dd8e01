"""The extremes, asserted: behavior at the edges of the renderer, Vulkan against the reference and theory.

Every test renders with the session renderer (validation on) through renderer/accuracy/extremes_scenes.py's
scenes and extremes.py's measurements; docs/extremes.md is the same cases as a measured report. Assertions
are on behavior (coverage, levels, errors raised), never on timings. Where lavapipe and the reference part
ways, the test names the cause and pins the measured bound.
"""

from __future__ import annotations

import math
import os
import re
import secrets

import numpy as np
import pytest

from renderer.accuracy import extremes as ex
from renderer.accuracy import extremes_scenes as sc
from renderer.accuracy.groundtruth import error_levels, ground_truth
from renderer.errors import InputError
from renderer.scene import parse_scene
from tests.conftest import ROOT

pytestmark = pytest.mark.parity  # the test tier (tests/conftest.py: every test has one)

# ------------------------------------------------------------------ depth precision

@pytest.mark.parametrize("ratio", [1e2, 1e5, 1e7])
def test_depth_separation_follows_the_float32_one_over_z_theory(vulkan, ratio):
    near, far = 1.0, ratio
    z0 = math.sqrt(near * far)
    lo, hi = ex.min_separation(vulkan, near, far, z0, step=1.25)
    theory = ex.theory_separation(near, far, z0)
    # Measured 0.8x..2.7x of the one-ulp bound on this machine (float32 transform and interpolation
    # add their own rounding to the buffer's); an order of magnitude either way would be a change.
    assert theory / 4 < hi < 4 * theory
    assert not ex.near_wins(vulkan.render(sc.depth_scene(near, far, z0, lo)).image)


def test_depth_theory_formula_and_reversed_z_gain():
    near, far = 1.0, 1e7
    z = far / 2
    # dz ~ 2^-24 z^2 / n for d in [0.5, 1); reversed-Z ~ 2^-23 z: a gain of about z / (2 n).
    assert ex.theory_separation(near, far, z, tilt=0) == pytest.approx(2 ** -24 * z * z / near, rel=0.01)
    assert ex.theory_separation(near, far, z, reversed_z=True, tilt=0) <= 2 ** -23 * z
    gain = ex.theory_separation(near, far, z, tilt=0) / ex.theory_separation(near, far, z, reversed_z=True, tilt=0)
    assert gain > z / (4 * near)


@pytest.mark.analytic
@pytest.mark.parametrize("far,where", [(1e3, "mid"), (1e7, "far/2"), (1e5, "far/2")])
def test_depth_theory_is_the_far_end_of_the_tilted_planes(far, where):
    """dz grows with z (ulp(d) does not shrink, 1 / d'(z) grows as z^2): the largest over the depths the
    tilted planes span, z0 (1 +- 2 tilt), is the one at z0 (1 + 2 tilt)."""
    near, tilt = 1.0, 0.05
    z0 = math.sqrt(near * far) if where == "mid" else far / 2
    z = z0 * (1 + 2 * tilt)
    d = np.float32(ex.depth01(np.array([z]), near, far)[0])
    expected = float(np.spacing(d)) / (far * near / ((far - near) * z * z))
    assert ex.theory_separation(near, far, z0, tilt=tilt) == pytest.approx(expected, rel=1e-9)


@pytest.mark.unit
def test_floor_interior_is_the_floor_away_from_its_silhouette_and_the_images_border():
    probe = np.zeros((6, 7, 4), np.float32)
    probe[..., 0] = 1.0  # the floor everywhere ...
    probe[2, 3, :3] = 0.0  # ... but one pixel
    inner = ex.floor_interior(probe)
    want = np.ones((6, 7), bool)
    want[[0, -1]] = want[:, [0, -1]] = False  # a neighbour outside the image: not known to be floor
    want[2, 3] = want[1, 3] = want[3, 3] = want[2, 2] = want[2, 4] = False  # the hole and its four neighbours
    assert np.array_equal(inner, want)


def test_reference_fights_and_resolves_where_lavapipe_does(vulkan):
    near, far, z0 = 1.0, 1e4, 100.0
    lo, hi = ex.min_separation(vulkan, near, far, z0)
    resolved = ex.compare(sc.depth_scene(near, far, z0, hi), vulkan)
    fighting = ex.compare(sc.depth_scene(near, far, z0, lo), vulkan)
    assert ex.near_wins(resolved["reference_image"]) and resolved["max_level_difference"] == 0
    assert not ex.near_wins(fighting["reference_image"])


# ------------------------------------------------------------------ far from the origin

@pytest.mark.parametrize("offset", [1e3, 1e5, 1e7])
def test_host_float64_composition_removes_vertex_jitter(offset):
    j = ex.vertex_jitter(sc.far_scene(offset))
    assert j["host max px"] < 1e-4  # float32 rounding of one matrix-vector product, whatever the offset
    # GPU-style float32 composition: measured 0.0019 / 0.29 / 36 px at 1e3 / 1e5 / 1e7.
    assert j["gpu-style max px"] > {1e3: 1e-3, 1e5: 0.1, 1e7: 10}[offset]


def test_far_geometry_is_unchanged_on_lavapipe_but_gpu_style_is_not(vulkan):
    from renderer.parity import coverage_probe

    origin, far = sc.far_scene(0.0), sc.far_scene(1e7)
    base = vulkan.render(coverage_probe(origin)).image
    host = vulkan.render(coverage_probe(far)).image
    gpu = vulkan.render(coverage_probe(ex.gpu_style_scene(far))).image
    assert np.array_equal(host, base)
    assert np.count_nonzero(np.any(gpu != base, axis=-1)) > 500  # measured 1306 of 4096


def test_far_lighting_loses_precision_in_world_space_float32(vulkan):
    """A known gap, not a geometry bug: world_position and camera_position are float32 world coordinates
    (ulp 1 at 1e7), so v = normalize(eye - p) is garbage there and the highlight breaks up; a directional
    light's diffuse term does not read p and stays exact."""
    base = vulkan.render(sc.far_scene(0.0)).image.astype(int)
    far = vulkan.render(sc.far_scene(1e7)).image.astype(int)
    assert np.abs(far - base).max() > 50  # measured 104 levels
    base_d = vulkan.render(sc.far_scene(0.0, specular=0.0)).image
    far_d = vulkan.render(sc.far_scene(1e7, specular=0.0)).image
    assert np.array_equal(base_d, far_d)
    # The reference twins do the same float32 arithmetic in lavapipe's order, so they reproduce even the
    # broken highlight (before the reference matched llvmpipe's arithmetic they differed by 135 levels).
    r = ex.compare(sc.far_scene(1e7), vulkan)
    assert r["coverage_mismatches"] == 0
    assert r["max_level_difference"] <= 1


def test_camera_relative_shading_restores_the_far_highlight(vulkan):
    """The fix for the gap above: [render] camera_relative shades in eye-relative coordinates composed in
    float64 on the host; at 1e7 the image then matches the one at the origin, and the reference agrees."""
    from dataclasses import replace

    def relative(scene):
        return replace(scene, render=replace(scene.render, camera_relative=True))

    base = vulkan.render(sc.far_scene(0.0)).image.astype(int)
    far = vulkan.render(relative(sc.far_scene(1e7))).image.astype(int)
    assert np.abs(far - base).max() <= 1
    r = ex.compare(relative(sc.far_scene(1e7)), vulkan)
    assert r["coverage_mismatches"] == 0 and r["max_level_difference"] <= 1


# ------------------------------------------------------------------ shading singularities

@pytest.mark.parametrize("shading", ["phong", "blinn"])
@pytest.mark.parametrize("shininess", [0.0, 1.0, 1e3, 1e5])
def test_shininess_extremes_agree_with_the_reference(vulkan, shading, shininess):
    r = ex.compare(sc.sphere_scene(shading, shininess, subdivisions=64, size=32), vulkan)
    assert r["coverage_mismatches"] == 0
    assert r["max_level_difference"] <= 1


def test_zero_to_the_zero_is_one(vulkan):
    case = ex.case_pow_zero_zero(vulkan)
    assert case.measured["vulkan"] == case.measured["reference"] == case.measured["expected"]


@pytest.mark.parametrize("elevation", [1e-2, 1e-7, 0.0, -1e-4])
def test_grazing_light_matches_the_formula(vulkan, elevation):
    scene = sc.plane_scene(light_direction=(math.cos(elevation), -math.sin(elevation), 0.0), specular=0.5,
                           shininess=8, size=17)
    r = ex.compare(scene, vulkan)
    truth = ground_truth(scene, 1)
    assert r["max_level_difference"] <= 1
    assert error_levels(r["vulkan_image"], truth.image, truth.interior)["max"] <= 1


@pytest.mark.parametrize("height", [1e-3, 1e-6, 0.0])
def test_point_light_at_the_surface(vulkan, height):
    scene = sc.plane_scene(light_position=(0.0, height, 0.0), attenuation="inverse_square", size=33)
    r = ex.compare(scene, vulkan)
    assert r["max_level_difference"] <= 1
    center = r["vulkan_image"][16, 16, 0]
    if height > 0:
        assert center == 255  # 1/d^2 saturates under the light
    else:
        # The light lies in the plane: n.l = 0 everywhere, ambient (0.05 -> 13) only, no NaN pixel.
        assert np.all(r["vulkan_image"][..., 0] == 13)


def test_zero_length_normal_is_refused_at_load():
    with pytest.raises(InputError) as err:
        parse_scene(sc.normals_scene((0, 0, 0)), "n.toml")
    assert err.value.file == "n.toml" and err.value.line == 20 and err.value.key == "objects[0].normals[0]"


def test_non_unit_normals_are_renormalized(vulkan):
    unit = vulkan.render(parse_scene(sc.normals_scene((0, 0, 1)), "n.toml")).image
    long = vulkan.render(parse_scene(sc.normals_scene((0, 0, 5)), "n.toml")).image
    assert np.array_equal(unit, long)


def test_non_uniform_scale_uses_the_normal_matrix(vulkan):
    transform = [{"scale": [1.4, 0.6, 1.0]}, {"rotate": {"axis": [0, 0, 1], "degrees": 30}}]
    scene = sc.sphere_scene("phong", 32.0, subdivisions=128, size=48, transform=transform)
    r = ex.compare(scene, vulkan)
    assert r["coverage_mismatches"] == 0 and r["max_level_difference"] <= 1
    truth = ground_truth(scene, 2)
    err = error_levels(r["vulkan_image"], truth.image, truth.interior)
    naive = error_levels(ex._naive_normal_truth(scene), truth.image, truth.interior)
    assert err["rmse"] < 1.5 and naive["rmse"] > 10 * err["rmse"]


# ------------------------------------------------------------------ geometry

NONE = np.zeros((32, 32), bool)


@pytest.mark.parametrize("vertices", [
    [[2, 2, 0.5], [10, 10, 0.5], [20, 20, 0.5]],  # collinear
    [[2, 2, 0.5], [2, 2, 0.5], [20, 5, 0.5]],  # repeated vertex
    [[2.0, 10.5, 0.5], [30.0, 10.5, 0.5], [30.0, 10.501, 0.5]],  # under half a sub-pixel step: snaps flat
    [[2.0, 10.6, 0.5], [30.0, 10.6, 0.5], [30.0, 10.62, 0.5]],  # sliver between pixel centers
], ids=["collinear", "repeated", "sub-step sliver", "sliver between centers"])
def test_degenerate_and_sliver_triangles_cover_nothing(vulkan, vertices):
    r = ex.compare(sc.screen_scene(vertices), vulkan)
    assert r["coverage_mismatches"] == 0
    assert not ex.covered(r["vulkan_image"]).any()


def test_sliver_on_a_row_of_centers_covers_that_row(vulkan):
    r = ex.compare(sc.screen_scene([[2.0, 10.5, 0.5], [30.0, 10.5, 0.5], [30.0, 10.52, 0.5]]), vulkan)
    expected = NONE.copy()
    expected[10, 2:30] = True  # the top edge is the row of centers: top-left rule covers them
    assert r["coverage_mismatches"] == 0
    assert np.array_equal(ex.covered(r["vulkan_image"]), expected)


def test_sub_pixel_triangles(vulkan):
    r = ex.compare(sc.screen_scene(ex.sub_pixel_triangles()), vulkan)
    assert r["coverage_mismatches"] == 0
    assert 0 < ex.covered(r["vulkan_image"]).sum() < 100  # only those containing a pixel center


@pytest.mark.parametrize("extent", [1e5, 1e7, 1e8])
def test_huge_triangles_clip_exactly(vulkan, extent):
    v = ex.huge_triangle(extent)
    r = ex.compare(sc.screen_scene(v), vulkan)
    assert r["coverage_mismatches"] == 0
    assert np.array_equal(ex.covered(r["vulkan_image"]), ex.exact_coverage_below(v))


@pytest.mark.parametrize("extent", [3e8, 1e9])
def test_huge_triangles_beyond_float32_clipping_are_refused(vulkan, extent):
    """Cause: lavapipe clips in float32 with no guard band; at |x_clip| >= 2^24 (ulp 2) the intersection
    points of the clipped edge are off by whole clip units (measured before the check: lavapipe kept exactly
    the left half of the expected coverage, 256 of 512 px, the reference's clipper lost it all). Both
    backends now refuse such geometry with one clear error instead of drawing wrong pixels."""
    import reference
    from renderer.errors import InputError

    scene = sc.screen_scene(ex.huge_triangle(extent))
    for render in (vulkan.render, reference.render):
        with pytest.raises(InputError) as info:
            render(scene)
        assert info.value.key == "objects[0]" and "2^24" in info.value.message


@pytest.mark.parametrize("z, depth_test, expect", [
    (0.0, True, 300),  # on the near plane: kept (the clip test is strict)
    (1.0, True, 0),  # on the far plane: kept by the clipper, but 1.0 < 1.0 fails LESS against the clear
    (1.0, False, 300),
    (1.001, False, 0),  # beyond: clipped
])
def test_triangles_on_the_depth_clip_planes(vulkan, z, depth_test, expect):
    r = ex.compare(sc.screen_scene([[4, 4, z], [28, 4, z], [28, 28, z]], depth_test=depth_test), vulkan)
    assert r["coverage_mismatches"] == 0
    assert ex.covered(r["vulkan_image"]).sum() == expect


def test_triangle_on_the_right_clip_plane_and_through_w0(vulkan):
    on_plane = ex.compare(sc.screen_scene([[16, 4, 0.5], [32, 4, 0.5], [32, 28, 0.5]]), vulkan)
    assert on_plane["coverage_mismatches"] == 0 and ex.covered(on_plane["vulkan_image"]).sum() == 192
    w0 = ex.compare(sc.w_crossing_scene(), vulkan)
    assert w0["coverage_mismatches"] == 0 and w0["max_level_difference"] <= 1
    assert ex.covered(w0["vulkan_image"]).sum() > 200


# ------------------------------------------------------------------ limits

def test_one_by_one_image(vulkan):
    scene = sc.sphere_scene(size=1, subdivisions=32)
    r = ex.compare(scene, vulkan)
    assert r["coverage_mismatches"] == 0 and r["max_level_difference"] == 0
    # One sample at the pixel center: the sphere's center, exactly the analytic center ray.
    assert np.array_equal(r["vulkan_image"][0, 0, :3], ground_truth(scene, 1).image[0, 0, :3])


def test_maximum_width_renders(vulkan):
    from dataclasses import replace

    scene = sc.screen_scene([[0, 0, 0.5], [16384, 0, 0.5], [0, 1, 0.5]], size=1)
    scene = replace(scene, output=replace(scene.output, width=16384, height=1))
    r = ex.compare(scene, vulkan)
    assert r["coverage_mismatches"] == 0
    assert ex.covered(r["vulkan_image"]).sum() == 8192


@pytest.mark.parametrize("dimension", ["width", "height"])
def test_16385_is_refused_naming_the_key(dimension):
    with pytest.raises(InputError) as err:
        parse_scene(sc.limit_scene(dimension, 16385), "big.toml")
    assert err.value.key == f"output.{dimension}" and err.value.file == "big.toml"
    assert "16384" in str(err.value)


def test_backend_rechecks_the_device_limit(vulkan):
    from dataclasses import replace

    scene = sc.screen_scene([[0, 0, 0.5], [1, 0, 0.5], [0, 1, 0.5]], size=1)
    limit = vulkan.ctx.limits.maxImageDimension2D
    scene = replace(scene, output=replace(scene.output, width=limit + 1))
    with pytest.raises(InputError) as err:
        vulkan.prepare(scene)
    assert err.value.key == "output.width"


@pytest.mark.parametrize("key", list(sc.nan_inf_cases()))
def test_nan_and_inf_are_refused_at_load(key):
    text = sc.nan_inf_cases()[key]
    with pytest.raises(InputError) as err:
        parse_scene(text, "bad.toml")
    e = err.value
    assert e.file == "bad.toml" and e.key == key and "finite" in e.message
    line = text.splitlines()[e.line - 1]
    assert "nan" in line or "inf" in line


def test_reversed_z_gains_what_the_theory_says(vulkan):
    """The report's depth-precision row at near/far 1e7, z = far/2: the gain is the standard dz over the
    reversed-Z one (how many times closer reversed-Z tells two surfaces apart), measured and in theory."""
    near, far = 1.0, 1e7
    z0 = far / 2
    (row,) = ex.case_depth_precision(vulkan, ratios=(1e7,), positions=("far/2",), check_reference=False).table
    standard, reversed_dz = row["measured dz"], row["reversed-Z measured dz"]
    assert row["z0"] == z0 and (standard, reversed_dz) == (ex.min_separation(vulkan, near, far, z0)[1],
                                                           ex.min_separation(vulkan, near, far, z0, reversed_z=True)[1])
    theory = ex.theory_separation(near, far, z0, reversed_z=True)
    assert row["reversed-Z theory dz"] == theory
    assert theory / 4 < reversed_dz < 4 * theory  # measured 1.8x of the one-ulp bound
    assert row["reversed-Z measured gain"] == standard / reversed_dz > 1e5  # measured 4.2e6: the standard
    # mapping keeps 45% of z0 apart
    assert row["reversed-Z theory gain"] == row["theory dz"] / theory > 1e5


# ------------------------------------------------------------------ textures

TEXTURE_SEED = int(os.environ.get("RENDERER_FUZZ_SEED") or secrets.randbits(32))


def test_texture_case_agrees_bit_for_bit_on_every_row(vulkan):
    """Every row of the report's case but the 8192^2 one (test_the_largest_texture_side_agrees reduces it)."""
    case = ex.case_textures(vulkan, huge=None)
    assert len(case.table) == 63 and case.agree
    for row in case.table:
        assert row["coverage mismatches"] == 0, row
        assert row["max difference vk/ref"] == 0 and row["exact %"] == 100, row
        assert row["floor colors vk"] == row["floor colors ref"], row


def _floor(vulkan, *args, **keys):
    """compare() of one texture floor, with its interior pixels' distinct colors (Vulkan)."""
    r = ex.compare(sc.texture_floor_scene(*args, **keys), vulkan)
    inner = ex.floor_interior(r["vulkan_probe"])
    assert inner.sum() > 100
    return r, np.unique(r["vulkan_image"][inner][:, :3], axis=0)


@pytest.mark.parametrize("filt, mipmaps, wrap", [("nearest", False, "repeat"), ("linear", False, "repeat"),
                                                 ("linear", True, "repeat"), ("linear", False, "mirror"),
                                                 ("linear", True, "clamp")])
def test_a_one_by_one_texture_gives_its_one_color(vulkan, filt, mipmaps, wrap):
    from renderer.accuracy.filtering import COLORS
    from renderer.scene.textures import unorm8

    r, colors = _floor(vulkan, 30.0, 7.0, (1, 1), 1, filt, mipmaps, wrap=wrap)
    assert r["max_level_difference"] == 0
    assert colors.tolist() == [unorm8(COLORS[0])[:3].tolist()]  # every weight of one texel sums to it


def test_float32_uv_has_no_fraction_left_at_1e7_repeats(vulkan):
    """u up to 1e7: from 2^22 to 2^23 its float32 fraction is 0 or 0.5, above 2^23 0. Nearest reads texel 0 or
    32 of each axis (two cells' colors, alternating as the cells do). Linear's sample lands on a cell edge for
    either fraction and mixes the two cells' colors; where u is smaller (quarter steps below 2^22) it reads
    pure cells again on Mesa 25.0, while 22.3's fixed-point s * 256 W has overflowed int32 there (from
    2^17) and mixes everywhere. Both backends agree on every pixel on either."""
    from renderer.accuracy.filtering import COLORS
    from renderer.scene.textures import unorm8

    assert np.spacing(np.float32(1e7)) == 1.0 and np.spacing(np.float32(2.0 ** 22)) == 0.5
    r, nearest = _floor(vulkan, 45.0, 1e7, filt="nearest", mipmaps=False)
    assert r["max_level_difference"] == 0
    assert sorted(nearest.tolist()) == sorted(unorm8(c)[:3].tolist() for c in COLORS)
    r, linear = _floor(vulkan, 45.0, 1e7, filt="linear", mipmaps=False)
    assert r["max_level_difference"] == 0
    mean = (unorm8(COLORS[0])[:3].astype(int) + unorm8(COLORS[1])[:3]) / 2
    mixed = [c for c in linear.tolist() if np.all(np.abs(np.array(c) - mean) <= 0.5)]
    pure = [c for c in linear.tolist() if c not in mixed]
    assert len(mixed) == 1 and all(c in [unorm8(k)[:3].tolist() for k in COLORS] for c in pure)


def test_tiny_uv_reads_one_texel_nearest_and_the_wrapped_corner_linear(vulkan):
    """1e-6 repeats: the floor lies inside texel (0, 0). Nearest reads it; linear at u, v ~ 0 samples the
    texel corner, a quarter each from (0, 0), (W-1, 0), (0, H-1), (W-1, H-1) with wrap repeat."""
    from renderer.accuracy.filtering import COLORS
    from renderer.scene.textures import unorm8

    r, nearest = _floor(vulkan, 45.0, 1e-6, filt="nearest", mipmaps=False)
    assert r["max_level_difference"] == 0 and nearest.tolist() == [unorm8(COLORS[0])[:3].tolist()]
    r, linear = _floor(vulkan, 45.0, 1e-6, filt="linear", mipmaps=False)
    assert r["max_level_difference"] == 0 and len(linear) == 1
    mean = (unorm8(COLORS[0])[:3].astype(int) + unorm8(COLORS[1])[:3]) / 2  # two cells of each color
    assert np.all(np.abs(linear[0] - mean) <= 0.5)


def test_mipmaps_cut_the_grazing_floor_s_aliasing(vulkan):
    rows = {(r["filter"], r["mipmaps"]): r for r in
            (ex.texture_row(vulkan, "grazing", 1.0, 100.0, filt=f, mipmaps=m, distance=100.0, half=100.0)
             for f, m in ex.FILTERS)}
    for r in rows.values():
        assert r["max difference vk/ref"] == 0 and r["coverage mismatches"] == 0
    # Measured RMSE 70 / 69 / 22 levels against the 8 x 8-ray truth on 22.3 and 25.0.
    assert rows[("linear", True)]["vk vs truth rmse"] < rows[("nearest", False)]["vk vs truth rmse"] / 2
    assert rows[("linear", True)]["vk vs truth rmse"] < rows[("linear", False)]["vk vs truth rmse"] / 2


def test_the_largest_texture_side_agrees(vulkan):
    """8192 texels a side (the scene format's limit), reduced to 8192 x 4 so that its 14-level chain is
    cheap: the 8192^2 row runs in the report only (about 20 s and 1.2 GB)."""
    row = ex.texture_row(vulkan, "texture size", 45.0, 1.0, (8192, 4, 4), "linear", True, size=24, supersample=0)
    assert row["coverage mismatches"] == 0 and row["max difference vk/ref"] == 0 and row["exact %"] == 100


def test_random_texture_floors_agree_bit_for_bit(vulkan):
    """The space of the case: elevation 0.01 to 80 degrees, 1e-6 to 1e7 repeats, any texture side 1 to 9 or
    a power of two to 64, every filter, mip mode, wrap and sRGB; a fresh seed each run."""
    rng = np.random.default_rng(TEXTURE_SEED)
    for i in range(16):
        sides = [int(rng.choice([rng.integers(1, 10), 2 ** rng.integers(0, 7)])) for _ in range(2)]
        keys = dict(elevation_deg=float(10 ** rng.uniform(-2, math.log10(80))),
                    repeats=float(10 ** rng.uniform(-6, 7)), texture_size=tuple(sides),
                    squares=int(rng.integers(1, min(sides) + 1)), filt=str(rng.choice(["nearest", "linear"])),
                    mipmaps=bool(rng.integers(2)), wrap=str(rng.choice(["repeat", "clamp", "mirror"])),
                    srgb=bool(rng.integers(2)), size=24)
        if keys["elevation_deg"] < 5:
            keys.update(distance=100.0, half=100.0)
        r = ex.compare(sc.texture_floor_scene(**keys), vulkan)
        assert r["coverage_mismatches"] == 0 and r["max_level_difference"] == 0, \
            f"draw {i} {keys}: replay with RENDERER_FUZZ_SEED={TEXTURE_SEED}"


# ------------------------------------------------------------------ the report

def _figures(exact=1.0):
    return {"coverage_mismatches": 0, "max_level_difference": 0.0, "fraction_exact": exact}


def _texture_figures():
    def row(repeats, colors, rmse=0.0, mean=0.5, ulp=64.0):
        return {"repeats": repeats, "floor colors vk": colors, "vk vs truth rmse": rmse,
                "vk floor mean - texel mean": mean, "uv ulp (texels)": ulp}

    filters = ("nearest", "linear", "mipmapped")
    return {"rows": 46, "worst vk/ref": 0.0, "coverage mismatches": 0, "all exact": True,
            "grazing": [{"elevation": 0.01, "nearest": 5.0, "linear": 38.0, "mipmapped": 42.0}],
            "1x1 colors": 1, "1x1 truth max": 0.0,
            "tiny": dict(zip(filters, (row(1e-6, 1), row(1e-6, 1, 95.9), row(1e-6, 1, 95.9)), strict=True)),
            "huge": dict(zip(filters, (row(1e7, 2), row(1e7, 1), row(1e7, 1)), strict=True)),
            "overflow repeats": 131072.0, "huge texture": None}


def test_report_template_places_every_case_s_figures_and_keeps_the_loop_cap():
    from renderer.accuracy.extremes_report import report

    Case = ex.Case
    cases = [
        Case("depth_precision", "Depth", False, {"worst measured/theory": 2.5, "reference agrees": False},
             [{"near/far": "1e2", "measured dz": 0.5}]),
        Case("far_coordinates", "Far", True, {"offset": 1e7, "host max px": 3e-6, "gpu-style max px": 36.2,
                                              "host: coverage px changed": 0, "gpu-style: coverage px changed": 1306,
                                              "camera_relative: max level change": 0, "parity": _figures(0.5),
                                              "parity camera_relative": _figures()}),
        Case("shininess", "Shininess", True, {"worst vk/ref": 1.0}),
        Case("pow_zero_zero", "Pow", True, {"vulkan": 140, "reference": 140, "expected": 140,
                                            "expected value": 0.55, "parity": _figures()}),
        Case("grazing", "Grazing", True, {"worst vk/ref": 0.0}),
        Case("point_light_on_surface", "Point", True, {"worst vk/ref": 0.0},
             [{"height": 0.0, "vulkan center": 13, "reference center": 13}]),
        Case("normals", "Normals", True, {"error": "n.toml:19: no", "identical": False, "parity": _figures()}),
        Case("nonuniform_scale", "Scale", True, {"vk vs truth interior": {"max": 3.0, "rmse": 0.5},
                                                 "naive normal vs truth": {"max": 60.0, "rmse": 20.0},
                                                 "parity": _figures()}),
        Case("geometry", "Geometry", True, {"refused": ["huge: vertices 1e+08 px off-screen"],
                                            "huge exact up to": 1e7, "disagreeing": []}),
        Case("limits", "Limits", None, {"parity 1x1": _figures(), "parity 16384x1": _figures()}),
        Case("textures", "Textures", True, _texture_figures()),
    ]
    text = report(cases, {"date": "today", "driver_info": "Mesa 1.2.3", "device": "llvmpipe"})
    for c in cases:
        assert f"\n## {c.name}\n" in text and f"| {c.name} |" in text
    assert "| Depth | **no** |" in text and "| Limits | n/a |" in text and "not compared" in text
    assert "2.50x of the one-ulp theory" in text.replace("\n", " ")
    assert "Disagrees on the threshold" in text and "| 1e2 | 0.5 |" in text
    assert "50.00% exact" in text and "1306 px" in text and "DIFFERENTLY from" in text
    assert "exact up to 1e+07 px off-screen;" in text.replace("\n", " ")
    assert "naming the object: huge: vertices 1e+08 px off-screen." in text
    assert "| 0.01 | 5.0 | 38.0 | 42.0 |" in text and "nearest shows 2 colors" in text.replace("\n", " ")
    assert "An 8192 x 8192" not in text and "leaves int32 from 131072 repeats" in text.replace("\n", " ")
    assert "## Loops: Mesa 22.3's lavapipe stops every loop at 65,535 iterations" in text
    assert "\n\n\n" not in text and text.endswith("limit.\n")
    with open(ROOT / "docs" / "extremes.md") as f:
        assert "65,535 iterations" in f.read()  # the generated report carries it


@pytest.mark.parametrize("shading", ["phong", "blinn", "gouraud", "flat"])
@pytest.mark.parametrize("light", [{"type": "directional", "direction": [-0.4, -0.7, -0.6]},
                                   {"type": "point", "position": [1.5, 2.0, 2.5]},
                                   {"type": "point", "position": [-1.0, 0.5, 2.0], "attenuation": "inverse_square"}])
def test_camera_relative_shading_is_the_same_picture_near_the_origin(vulkan, shading, light):
    """docs/scene-format.md: camera_relative shades in eye-relative coordinates: every light, every built-in
    shading model, the eye away from the origin on all three axes, two lights of each kind together too, the
    same image as world-space shading within a level (float32 rounding of the two ways of composing)."""
    from dataclasses import replace

    from renderer.scene.builder import SceneBuilder

    b = SceneBuilder().output(width=48, height=48)
    b.camera(projection="perspective", eye=[0.7, 0.9, 3.2], target=[0.1, -0.1, 0], fov_y=45, near=0.5, far=20)
    b.light(**light).light(type="point", position=[-2.0, 1.0, 1.0])
    b.material(name="m", ambient=[0.05, 0.05, 0.05], diffuse=[0.6, 0.3, 0.2], specular=[0.6] * 3, shininess=24)
    b.object(mesh="sphere", subdivisions=24, material="m", shading=shading)
    scene = b.build()
    world = vulkan.render(scene).image.astype(int)
    relative = vulkan.render(replace(scene, render=replace(scene.render, camera_relative=True))).image.astype(int)
    assert world[..., :3].std() > 10  # lit: the light's position and direction decide the picture
    assert np.abs(relative - world).max() <= 1


def test_the_limits_case_tries_both_sides_of_the_image_and_every_non_finite_value(vulkan):
    """docs/extremes.md: 1x1 renders the pixel-center sample; 16384 x 1 renders; 16385 is refused at load
    naming output.width / output.height; NaN and Inf are refused at load with file:line:key."""
    case = ex.case_limits(vulkan)
    errors = {row["case"]: row["error"] for row in case.table if "error" in row}
    for dim in ("width", "height"):
        assert re.match(rf"big\.toml:\d+: output\.{dim}: ", errors[f"{dim} 16385"]), errors
    assert set(errors) == {*ex.nan_inf_cases(), "width 16385", "height 16385"}
    assert all(re.match(r"bad\.toml:\d+: \S", errors[k]) for k in ex.nan_inf_cases())
    rows = {row["case"]: row for row in case.table}
    assert rows["16384 x 1"]["vulkan px covered"] > 0 and rows["16384 x 1"]["coverage mismatches"] == 0
    assert case.agree
