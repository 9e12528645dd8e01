"""Mipmaps: the host's box-filtered chain worked out by hand (unit), a screen-aligned quad at uv scale 2^k
reading level k (analytic, both executors), lavapipe's implicit per-quad LOD and trilinear blend against the
reference over swept scales and a perspective plane, and generated mipmapped scenes judged equivalent by
compare (parity).
"""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

import numpy as np
import pytest

import reference
from reference import sample
from renderer.equivalence import compare_scene
from renderer.scene import parse_scene
from renderer.scene.builder import SceneBuilder
from renderer.scene.model import Texture
from renderer.scene.textures import mip_chain, mip_level

sys.path.insert(0, str(Path(__file__).resolve().parent))
from runseed import fresh_seeds  # noqa: E402
from scenegen import generate_mipmapped, generate_textured  # noqa: E402

# ------------------------------------------------------------------ unit: the chain


@pytest.mark.unit
def test_an_odd_level_folds_its_last_texel_into_a_box_of_three():
    texels = np.zeros((3, 5, 4), np.uint8)
    texels[..., 0] = [[0, 4, 8, 12, 16], [20, 24, 28, 32, 36], [40, 44, 48, 52, 56]]
    texels[..., 3] = 255
    levels = mip_chain(texels, srgb=False)
    assert [level.shape[:2] for level in levels] == [(3, 5), (1, 2), (1, 1)]
    # (0 + 4 + 20 + 24 + 40 + 44) / 6 = 22; the 3 x 3 box of columns 2-4: 288 / 9 = 32; then (22 + 32) / 2 = 27
    assert levels[1][..., 0].tolist() == [[22, 32]]
    assert levels[2][..., 0].tolist() == [[27]]
    assert (levels[1][..., 3] == 255).all() and levels[0] is texels


@pytest.mark.unit
def test_the_mean_rounds_half_up_and_srgb_averages_light():
    pair = np.array([[[0, 1, 255, 0], [255, 2, 0, 255]]], np.uint8)  # 1 x 2
    unorm = mip_level(pair, srgb=False)
    assert unorm.tolist() == [[[128, 2, 128, 128]]]  # 127.5 -> 128, 1.5 -> 2
    srgb = mip_level(pair, srgb=True)
    # decode 0 and 255 to light 0 and 1, mean 0.5, encode: 1.055 * 0.5^(1/2.4) - 0.055 = 0.73536 -> 187.5 -> 188;
    # alpha stays the UNORM mean
    assert srgb[0, 0, 0] == 188 and srgb[0, 0, 3] == 128
    grey = np.full((4, 4, 4), 77, np.uint8)
    assert all((level == 77).all() for level in mip_chain(grey, srgb=True))  # a flat texture stays flat


@pytest.mark.unit
@pytest.mark.parametrize("size, count", [((1, 1), 1), ((2, 1), 2), ((256, 4), 9), ((5, 7), 3), ((64, 64), 7)])
def test_the_chain_halves_each_side_down_to_one_texel(size, count):
    width, height = size
    levels = mip_chain(np.zeros((height, width, 4), np.uint8), srgb=False)
    assert len(levels) == count
    for k, level in enumerate(levels):
        assert level.shape[:2] == (max(1, height >> k), max(1, width >> k))


@pytest.mark.unit
def test_without_mipmaps_a_texture_has_one_level_and_is_sampled_without_quads():
    texels = np.zeros((4, 4, 4), np.uint8)
    plain = Texture("t", texels)
    assert plain.levels == (texels,)
    with pytest.raises(ValueError, match="mipmaps"):
        sample.texture(Texture("m", texels, mipmaps=True), np.zeros((1, 2), np.float32))


def _quads(texels_per_pixel: float, size: int) -> np.ndarray:
    """One quad whose u advances `texels_per_pixel` texels per pixel both ways (of `size` texels)."""
    d = np.float32(texels_per_pixel / size)
    return np.array([[[0, 0], [d, 0], [0, d]]], np.float32)


@pytest.mark.unit
def test_the_lod_selector_as_lavapipe_computes_it():
    tex = Texture("t", np.zeros((256, 256, 4), np.uint8), filter="nearest", mipmaps=True)
    # nearest mip: (E + 1) >> 1 with E = floor(log2 rho^2): the level changes where rho^2 crosses 2^(2n+1)
    for scale, level in [(1.0, 0), (1.41, 0), (1.42, 1), (2.0, 1), (2.82, 1), (2.83, 2), (1000.0, 8), (0.01, 0)]:
        assert sample.mip_levels(tex, _quads(scale, 256))[0][0] == level, scale
    linear = Texture("t", tex.texels, filter="linear", mipmaps=True)
    # linear mip: lod = 0.5 (E + m - 1), exact at powers of two, piecewise linear between (rho^2 = 9 = 1.125 * 2^3:
    # lod = 0.5 (3 + 0.125) = 1.5625)
    for scale, (l0, l1, frac) in [(4.0, (2, 3, 0.0)), (np.sqrt(8.0), (1, 2, 0.5)), (3.0, (1, 2, 0.5625)),
                                  (0.5, (0, 0, 0.0)), (512.0, (8, 8, 0.0))]:
        got = sample.mip_levels(linear, _quads(scale, 256))
        assert (got[0][0], got[1][0]) == (l0, l1) and abs(got[2][0] - frac) < 1e-5, (scale, got)
    assert sample.mip_weight_8bit(np.float32([0.625, 0.999, 0.0])).tolist() == [160, 255, 0]


# ------------------------------------------------------------------ analytic: uv scale 2^k reads level k


def _quad_scene(texels, filt, scale, size=16, wrap="repeat", srgb=False):
    n = texels.shape[0]
    u1 = size * scale / n
    return (SceneBuilder().output(width=size, height=size, format="rgba32f").camera(projection="screen")
            .texture(name="t", texels=texels, filter=filt, wrap=wrap, srgb=srgb, mipmaps=True)
            .material(name="m", diffuse=[1, 1, 1], diffuse_map="t")
            .object(vertices=[[0, 0, 0.5], [size, 0, 0.5], [size, size, 0.5], [0, 0, 0.5], [size, size, 0.5],
                              [0, size, 0.5]],
                    texcoords=[[0, 0], [u1, 0], [u1, u1], [0, 0], [u1, u1], [0, u1]], material="m")
            .build())


@pytest.mark.analytic
@pytest.mark.parametrize("filt", ["nearest", "linear"])
@pytest.mark.parametrize("k", [0, 1, 2, 3, 5])
def test_a_quad_at_uv_scale_2_to_the_k_reads_level_k(backend, filt, k):
    """2^k texels per pixel: rho = 2^k, so level k exactly (fraction 0 for linear), and each pixel center
    falls on a texel center of level k: the image is that level's texels, pixel for pixel."""
    texels = np.random.default_rng(k).integers(0, 256, (64, 64, 4), dtype=np.uint8)
    scene = _quad_scene(texels, filt, 2.0 ** k)
    level = scene.materials[0].diffuse_map.levels[k]
    side = min(16, level.shape[0])
    image = backend(scene)
    want = level[:side, :side, :3].astype(np.float32) * sample.UNORM8_SCALE
    assert np.array_equal(image[:side, :side, :3], want)


# ------------------------------------------------------------------ parity: lavapipe's LOD


def _level_colors(tex: Texture) -> None:
    """Replace the chain by one constant color per level (probe 3 of lavapipe-sampling.md): which level(s)
    a pixel read, and in what blend, shows in its color."""
    levels = []
    for k, level in enumerate(tex.levels):
        flat = np.empty_like(level)
        flat[...] = (20 * k + 3, 250 - 25 * k, 7 * k + 1, 255)
        levels.append(flat)
    tex.__dict__["levels"] = tuple(levels)  # the cached property both executors read


def _strips_scene(filt, wrap, srgb):
    """200 strips of 16 x 2 pixels, each a screen-aligned quad at its own uv scale, 1/4 to 724 texels per
    pixel of a 256^2 texture: every level, and mip fractions all over [0, 1)."""
    size, strips, width = 256, 200, 16
    vertices, texcoords = [], []
    for j, k in enumerate(2.0 ** np.linspace(-2, 9.5, strips)):
        y0, y1, u1, v1 = 2 * j, 2 * j + 2, width * k / size, 2 * k / size
        vertices += [[0, y0, 0.5], [width, y0, 0.5], [width, y1, 0.5], [0, y0, 0.5], [width, y1, 0.5], [0, y1, 0.5]]
        texcoords += [[0, 0], [u1, 0], [u1, v1], [0, 0], [u1, v1], [0, v1]]
    scene = (SceneBuilder().output(width=width, height=2 * strips, format="rgba32f").camera(projection="screen")
             .texture(name="t", texels=np.zeros((size, size, 4), np.uint8), filter=filt, wrap=wrap, srgb=srgb,
                      mipmaps=True)
             .material(name="m", diffuse=[1, 1, 1], diffuse_map="t")
             .object(vertices=vertices, texcoords=texcoords, material="m")
             .build())
    _level_colors(scene.materials[0].diffuse_map)
    return scene


COMBINATIONS = [("nearest", "repeat", False), ("linear", "repeat", False), ("linear", "clamp", False),
                ("linear", "mirror", False), ("linear", "repeat", True), ("nearest", "mirror", True)]


@pytest.mark.parity
@pytest.mark.parametrize("filt, wrap, srgb", COMBINATIONS)
def test_swept_uv_scales_pick_the_levels_and_blends_lavapipe_does(render, filt, wrap, srgb):
    """Both paths (8-bit: UNORM repeat/clamp; float: mirror, sRGB), both mip modes: every pixel's color
    bit-identical to the reference's."""
    scene = _strips_scene(filt, wrap, srgb)
    gpu = render(scene)
    ref = reference.render(scene, "fp32")
    differ = np.flatnonzero((gpu[..., :3] != ref[..., :3]).any(axis=-1))
    assert len(differ) == 0, f"{len(differ)} pixels differ, first at {np.unravel_index(differ[:3], gpu.shape[:2])}"
    levels_seen = len(np.unique(gpu[::2, 0, 0]))
    assert levels_seen == 9 if filt == "nearest" else levels_seen > 100  # all 9 levels; many blends


def _perspective_plane(filt, samples=1):
    scene = (SceneBuilder().output(width=64, height=48, format="rgba32f", samples=samples)
             .camera(projection="perspective", eye=[0, 0.5, 2], target=[0.3, 0, -3], fov_y=60, near=0.1, far=50)
             .texture(name="t", texels=np.zeros((128, 128, 4), np.uint8), filter=filt, mipmaps=True)
             .material(name="m", diffuse=[1, 1, 1], diffuse_map="t")
             .object(vertices=[[-8, 0, 2], [8, 0, 2], [8, 0, -30], [-8, 0, -30]],
                     texcoords=[[0, 0], [8, 0], [8, 16], [0, 16]], indices=[[0, 1, 2], [0, 2, 3]],
                     material="m", shading="unlit")
             .build())
    _level_colors(scene.materials[0].diffuse_map)
    return scene


@pytest.mark.parity
def test_on_a_perspective_plane_the_level_is_one_per_aligned_quad(render):
    """Probe 4: with nearest mip the level (the color) is constant on each aligned 2x2 quad wholly on the
    plane, although rho varies from pixel to pixel; the reference, which takes each quad's TL pixel's
    differences, agrees at every pixel, and a per-pixel LOD would not."""
    scene = _perspective_plane("nearest")
    gpu = render(scene)
    assert np.array_equal(gpu, reference.render(scene, "fp32"))
    red = gpu[..., 0]
    quads = red.reshape(24, 2, 32, 2).transpose(0, 2, 1, 3).reshape(24, 32, 4)
    floor = (quads != 0).all(axis=-1) & (quads != red[0, 0]).all(axis=-1)  # below the horizon
    assert floor.sum() > 200
    assert (quads[floor] == quads[floor][:, :1]).all()
    assert len(np.unique(red)) >= 5


@pytest.mark.parity
@pytest.mark.parametrize("samples", [1, 4])
def test_trilinear_on_a_perspective_plane_matches_the_reference(render, samples):
    """At 4x the fragment shader runs once per pixel, at its center: the quads are of pixels as at 1x."""
    scene = _perspective_plane("linear", samples)
    assert np.array_equal(render(scene), reference.render(scene, "fp32"))


FIXED_SEEDS = (1, 4, 9, 16, 25, 2502546)


@pytest.mark.unit
def test_the_mipmapped_generator_keeps_the_textured_scenes_and_adds_mipmaps():
    import tomllib

    with_mips = 0
    for seed in range(40):
        textured = tomllib.loads(generate_textured(seed))
        mipmapped = tomllib.loads(generate_mipmapped(seed))
        for t in mipmapped.get("textures", []):
            with_mips += t.pop("mipmaps", False) is True
        assert mipmapped == textured, seed
    assert with_mips > 20


@pytest.mark.parity
@pytest.mark.parametrize("seed", list(FIXED_SEEDS) + fresh_seeds("mipmapped", 3, 10**6, 10**7))
def test_a_generated_mipmapped_scene_is_equivalent(vulkan, tmp_path, seed):
    """Fixed seeds and fresh ones (their number is in the test id: rerun one with -k)."""
    scene = parse_scene(generate_mipmapped(seed, tmp_path), str(tmp_path / f"mipmapped-{seed}.toml"),
                        base_dir=tmp_path)
    result = compare_scene(scene, vulkan)
    # Equivalent, as compare judges it: a differing element only where a bound worked out for it covers
    # it (a wobble.vert or twist.vert twin's sin and cos within their precision: Mesa 25.0's differ from
    # numpy's in the last bit; tests/data/exactness/mipmapped-*.toml keep two such scenes).
    assert result.equivalent, f"mipmapped seed {seed}:\n{result.table()}"
    assert set().union(*(s.causes for s in result.stages.values())) <= {"built-in precision", "upstream difference"}


# ------------------------------------------------------------------ the filtering trade's ground truth


@pytest.mark.analytic
def test_the_filtering_truth_is_the_nearest_render_where_squares_are_large(render):
    """One ray per pixel center reads the texel nearest filtering reads: on the near floor (squares many
    pixels tall) all but the pixels on a square's edge agree exactly, and mipmaps lower the far floor's
    error against the supersampled truth."""
    from renderer.accuracy import filtering

    scene = filtering.make_scene("nearest", False, 1, 160, 96)
    center, distance = filtering.ground_truth(scene, 1)
    image = render(scene)
    near = np.isfinite(distance) & (distance < 3.0)
    same = (image[..., :3] == center[..., :3]).all(axis=-1)
    assert near.sum() > 2000 and same[near].mean() > 0.99
    truth, _ = filtering.ground_truth(scene, 4)
    far = np.isfinite(distance) & (distance > 12.0)
    mipmapped = render(filtering.make_scene("linear", True, 1, 160, 96))
    from renderer.accuracy.groundtruth import error_levels

    assert error_levels(mipmapped, truth, far)["rmse"] < 0.5 * error_levels(image, truth, far)["rmse"]


@pytest.mark.parity
@pytest.mark.parametrize("size", [1, 8, 13])
@pytest.mark.parametrize("scale", [1e-6, 1e5, 3e7])
def test_tiny_and_huge_uv_scales_on_a_receding_plane(render, size, scale):
    """A 1x1, a power-of-two and an odd texture with uv spans of 1e-6 to 3e7 over a plane to the distance
    (rho^2 from far below 1, magnified, to far past the last level; coordinates up to 3e7, where float32
    keeps no fraction): every filter, wrap and encoding bit-identical to the reference."""
    texels = np.random.default_rng(size).integers(0, 256, (size, size, 4), dtype=np.uint8)
    for filt, wrap, srgb in itertools.product(["nearest", "linear"], ["repeat", "clamp", "mirror"], [False, True]):
        scene = (SceneBuilder().output(width=16, height=16, format="rgba32f")
                 .camera(projection="perspective", eye=[0, 1, 2], target=[0, 0, -3], near=0.1, far=50, fov_y=60)
                 .texture(name="t", texels=texels, filter=filt, wrap=wrap, srgb=srgb, mipmaps=True)
                 .material(name="m", diffuse=[1, 1, 1], diffuse_map="t")
                 .object(vertices=[[-5, 0, 1], [5, 0, 1], [5, 0, -20], [-5, 0, -20]],
                         texcoords=[[0, 0], [scale, 0], [scale, scale], [0, scale]], indices=[[0, 1, 2], [0, 2, 3]],
                         material="m", shading="unlit")
                 .build())
        gpu, ref = render(scene), reference.render(scene, "fp32")
        assert np.array_equal(gpu[..., :3], ref[..., :3]), (filt, wrap, srgb)


@pytest.mark.unit
@pytest.mark.parametrize("command", ["render", "compare"])
def test_a_custom_shaders_mipmapped_sampler_is_refused_by_the_reference_alone(command, tmp_path, capsys):
    """The Vulkan render of a custom shader sampling a mipmapped texture is drawn; the reference (and so
    compare) refuses it in one line naming the texture's file and line, and writes nothing."""
    from test_robust import one_error_line, run_cli

    scene = Path(__file__).resolve().parent.parent / "scenes" / "two_textures.toml"
    out = tmp_path / "out.png"
    code, _, err = run_cli(capsys, "render", scene, "--set", "textures.0.mipmaps=true", "-o", out)
    assert code == 0 and out.exists(), err
    out.unlink()
    args = ["--backend", "reference", "-o", out] if command == "render" else []
    code, _, err = run_cli(capsys, command, scene, "--set", "textures.0.mipmaps=true", *args)
    line = one_error_line(err)
    assert code == 2 and not out.exists(), line
    assert line.startswith(f"error: {scene}:30: mipmaps: "), line
    assert "texture 'checker'" in line and "mipmaps = false" in line, line
