"""Textures: texel addressing and wrap (unit), the scene format's textures and their refusals (unit), a
checker on a screen-aligned quad whose texel centers land on known pixels (analytic, both executors),
lavapipe's sRGB decode and generated textured scenes judged equivalent by compare (parity).
"""

from __future__ import annotations

import sys
import textwrap
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from reference import sample
from renderer.equivalence import compare_scene
from renderer.errors import InputError
from renderer.scene import parse_scene
from renderer.scene.builder import SceneBuilder
from renderer.scene.geometry import prepare
from renderer.scene.meshes import load_mesh_file
from renderer.scene.model import Texture
from renderer.scene.prepared import as_prepared
from renderer.scene.variant import explain

sys.path.insert(0, str(Path(__file__).resolve().parent))
from runseed import fresh_seeds  # noqa: E402
from scenegen import generate_textured  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SPOT = ROOT / "tests" / "data" / "meshes" / "spot.obj"

TEXTURED = """\
[output]
width = 16
height = 16

[camera]
projection = "screen"

[[textures]]
name = "checker"
procedural = "checker"
size = [4, 4]
squares = 4

[[materials]]
name = "m"
diffuse = [1, 1, 1]
diffuse_map = "checker"

[[objects]]
vertices = [[0, 0, 0.5], [16, 0, 0.5], [16, 16, 0.5], [0, 0, 0.5], [16, 16, 0.5], [0, 16, 0.5]]
texcoords = [[0, 0], [1, 0], [1, 1], [0, 0], [1, 1], [0, 1]]
material = "m"
"""


def _texture(texels, wrap="repeat", srgb=False) -> Texture:
    return Texture("t", np.ascontiguousarray(texels, np.uint8), wrap=wrap, srgb=srgb)


# ------------------------------------------------------------------ unit: addressing and wrap


@pytest.mark.unit
@pytest.mark.parametrize("wrap, expected", [
    # s * 4 = -0.4, 0, 0.96, 1, 3.96, 4, 5.2, -4.4
    ("repeat", [3, 0, 0, 1, 3, 0, 1, 3]),
    ("clamp", [0, 0, 0, 1, 3, 3, 3, 0]),
    # mirror: m = |2 (s/2 - rne(s/2))|: 0.1, 0, 0.24, 0.25, 0.99, 1 (-> W - 1), 0.7, 0.9
    ("mirror", [0, 0, 0, 1, 3, 3, 2, 3]),
])
def test_nearest_texel_of_a_power_of_two_axis(wrap, expected):
    s = np.float32([-0.1, 0.0, 0.24, 0.25, 0.99, 1.0, 1.3, -1.1])
    assert sample.wrap_nearest(s, 4, wrap).tolist() == expected


@pytest.mark.unit
def test_repeat_of_other_sizes_takes_the_clamped_fraction():
    # fract(-1e-9) is 1.0 in float32; lavapipe clamps it below 1, so texel W - 1, never W. float32(1/3) * 3
    # rounds to 1.0: texel 1.
    s = np.float32([-1e-9, 0.0, 0.34, 1.0 / 3.0, 0.999, 2.5, -0.5])
    assert sample.wrap_nearest(s, 3, "repeat").tolist() == [2, 0, 1, 1, 2, 1, 1]


@pytest.mark.unit
def test_out_of_range_coordinates_wrap_as_the_int_conversion_does():
    s = np.float32([1e10, -1e10, np.nan])
    assert sample.wrap_nearest(s, 8, "repeat").tolist() == [0, 0, 0]  # -2^31 & 7
    assert sample.wrap_nearest(s, 8, "clamp").tolist() == [0, 0, 0]


@pytest.mark.unit
def test_sampling_reads_the_addressed_texel_and_decodes_it():
    texels = np.arange(2 * 3 * 4, dtype=np.uint8).reshape(2, 3, 4) * 10
    uv = np.float32([[0.1, 0.2], [0.9, 0.8], [0.5, 0.6]])
    got = sample.texture(_texture(texels), uv)
    want = texels[[0, 1, 1], [0, 2, 1]].astype(np.float32) * (np.float32(1) / np.float32(255))
    assert np.array_equal(got, want)
    srgb = sample.texture(_texture(texels, srgb=True), uv)
    assert np.array_equal(srgb[:, 3], want[:, 3])  # alpha stays linear
    assert np.array_equal(srgb[:, :3], sample.SRGB_TO_LINEAR[texels[[0, 1, 1], [0, 2, 1], :3]])


@pytest.mark.unit
def test_srgb_decode_is_close_to_the_srgb_curve_and_rising():
    x = np.arange(256) / 255.0
    exact = np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)
    # gallivm's polynomial is an approximation: Mesa's comment promises +-0.35 of an 8-bit step (0.305 here)
    assert np.abs(sample.SRGB_TO_LINEAR.astype(np.float64) - exact).max() * 255 < 0.35
    assert (np.diff(sample.SRGB_TO_LINEAR) > 0).all()
    assert sample.SRGB_TO_LINEAR[0] == 0


# ------------------------------------------------------------------ unit: the scene format


def _error(text: str, tmp_path=None) -> InputError:
    with pytest.raises(InputError) as info:
        parse_scene(textwrap.dedent(text), "scene.toml", base_dir=tmp_path)
    return info.value


@pytest.mark.unit
@pytest.mark.parametrize("old, new, key, words", [
    ('diffuse_map = "checker"', 'diffuse_map = "chekcer"', "materials[0].diffuse_map", "did you mean 'checker'"),
    ("squares = 4", "squares = 5", "textures[0].squares", "<= 4"),
    ('procedural = "checker"', 'procedural = "grid"', "textures[0].procedural", "not one of checker"),
    ("size = [4, 4]", "size = [4, 0]", "textures[0].size[1]", "from 1"),
    ('name = "checker"', 'name = "checker"\nwrap = "border"', "textures[0].wrap", "not one of"),
    ('procedural = "checker"', 'procedural = "checker"\nfile = "a.png"', "textures[0].file", "not both"),
    ("texcoords = [[0, 0], [1, 0], [1, 1], [0, 0], [1, 1], [0, 1]]", "texcoords = [[0, 0]]",
     "objects[0].texcoords", "1 texture coordinates for 6 vertices"),
    ("texcoords = [[0, 0], [1, 0], [1, 1], [0, 0], [1, 1], [0, 1]]", "", "objects[0].material",
     "no texture coordinates"),
])
def test_bad_textures_are_refused_with_their_key(old, new, key, words):
    assert old in TEXTURED
    error = _error(TEXTURED.replace(old, new))
    assert error.key == key and words in error.message, (error.key, error.message)
    assert error.file == "scene.toml" and error.line is not None


@pytest.mark.unit
def test_the_teapot_and_custom_shaders_take_no_map():
    teapot = TEXTURED.replace('vertices = [[0, 0, 0.5], [16, 0, 0.5], [16, 16, 0.5], [0, 0, 0.5], [16, 16, 0.5], '
                              '[0, 16, 0.5]]\ntexcoords = [[0, 0], [1, 0], [1, 1], [0, 0], [1, 1], [0, 1]]',
                              'mesh = "teapot"\nshading = "unlit"')
    error = _error(teapot)
    assert error.key == "objects[0].material" and "teapot has none" in error.message
    shader = teapot.replace('mesh = "teapot"\nshading = "unlit"',
                            f'mesh = "sphere"\nfragment = "{ROOT / "scenes/shaders/toon.frag"}"')
    error = _error(shader)
    assert error.key == "objects[0].material" and "a custom shader samples the textures it declares" in error.message


@pytest.mark.unit
def test_png_files_of_every_kind_become_rgba8(tmp_path):
    rgb = np.random.default_rng(1).integers(0, 256, (3, 5, 3), dtype=np.uint8)
    Image.fromarray(rgb, "RGB").save(tmp_path / "rgb.png")
    Image.fromarray(rgb[..., 0], "L").save(tmp_path / "grey.png")
    Image.fromarray(rgb[..., 0], "L").convert("P").save(tmp_path / "palette.png")
    (tmp_path / "broken.png").write_bytes(b"not a png")
    Image.new("I;16", (5, 3), 65535).save(tmp_path / "deep.png")  # 16-bit grey: read at 8 bits, rounded
    deep = bytearray((tmp_path / "deep.png").read_bytes())
    deep[-20] ^= 0xFF  # inside the IDAT chunk: its CRC no longer holds
    (tmp_path / "damaged16.png").write_bytes(bytes(deep))
    for name, want in (("rgb", rgb), ("grey", np.repeat(rgb[..., :1], 3, axis=2)),
                       ("palette", np.repeat(rgb[..., :1], 3, axis=2))):
        scene = parse_scene(TEXTURED.replace('procedural = "checker"\nsize = [4, 4]\nsquares = 4',
                                             f'file = "{name}.png"'), "scene.toml", base_dir=tmp_path)
        texels = scene.materials[0].diffuse_map.texels
        assert texels.shape == (3, 5, 4) and np.array_equal(texels[..., :3], want) and (texels[..., 3] == 255).all()
    scene = parse_scene(TEXTURED.replace('procedural = "checker"\nsize = [4, 4]\nsquares = 4', 'file = "deep.png"'),
                        "scene.toml", base_dir=tmp_path)
    assert (scene.materials[0].diffuse_map.texels == 255).all()
    for name, words in (("broken", "cannot read texture"), ("damaged16", "cannot read texture"),
                        ("missing", "not found")):
        error = _error(TEXTURED.replace('procedural = "checker"\nsize = [4, 4]\nsquares = 4',
                                        f'file = "{name}.png"'), tmp_path)
        assert error.key == "textures[0].file" and words in error.message, error.message


@pytest.mark.unit
def test_builder_texels_from_numpy():
    texels = np.random.default_rng(2).integers(0, 256, (2, 3, 3), dtype=np.uint8)
    scene = (SceneBuilder().output(width=4, height=4).camera(projection="screen")
             .texture(name="t", texels=texels, wrap="clamp").material(name="m", diffuse_map="t")
             .object(vertices=[[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]], texcoords=[[0, 0], [1, 0], [0, 1]],
                     material="m").build())
    tex = scene.objects[0].material.diffuse_map
    assert tex.wrap == "clamp" and np.array_equal(tex.texels[..., :3], texels) and (tex.texels[..., 3] == 255).all()
    floats = SceneBuilder().output(width=4, height=4).camera(projection="screen").texture(
        name="t", texels=np.full((1, 1, 4), 0.5)).build().materials
    assert floats == ()  # a texture no material names is loaded and unused
    with pytest.raises(InputError) as info:
        SceneBuilder().output(width=4, height=4).camera(projection="screen").texture(
            name="t", texels=np.full((1, 1, 4), 1.5)).build()
    assert info.value.key == "textures[0].texels" and "0 to 1" in info.value.message


@pytest.mark.unit
def test_a_scene_without_maps_has_no_texture_coordinates_in_its_variant():
    base = TEXTURED.replace('diffuse_map = "checker"', "")
    prepared = as_prepared(parse_scene(base, "scene.toml"))
    assert prepared.geometries[0].texcoords is None
    assert not any(p.program.diffuse_map for p in prepared.key.pipelines)
    assert "HAS_TEXCOORDS" not in prepared.key.pipelines[0].program.defines()
    assert any("texture coordinates, samplers" in line for line in explain(prepared.key))
    textured = as_prepared(parse_scene(TEXTURED, "scene.toml"))
    program = textured.key.pipelines[0].program
    assert program.diffuse_map and {"HAS_TEXCOORDS", "HAS_DIFFUSE_MAP", "CONSUMES_UV"} <= set(program.defines())
    assert textured.geometries[0].texcoords.dtype == np.float32


@pytest.mark.unit
def test_spot_keeps_its_seams_for_textures_and_its_smooth_normals():
    mesh = load_mesh_file(SPOT)
    textured = mesh.textured
    assert mesh.texcoords is None and textured is not None
    assert len(textured.positions) > len(mesh.positions)  # the atlas' seams stay split
    # Split vertices at one position share one smooth normal: no crease along a seam.
    _, group = np.unique(textured.positions, axis=0, return_inverse=True)
    group = np.ravel(group)
    for g in np.flatnonzero(np.bincount(group) > 1)[:50]:
        normals = textured.normals[group == g]
        assert np.array_equal(normals, np.repeat(normals[:1], len(normals), axis=0))
    # v is flipped: the OBJ's v = 1 is the texture's first row.
    import trimesh

    raw = trimesh.load(SPOT, process=False, skip_materials=True).visual.uv
    flipped = {(u, 1.0 - v) for u, v in np.asarray(raw, np.float64)}
    assert {tuple(row) for row in textured.texcoords} == flipped


@pytest.mark.unit
def test_flat_shading_expands_the_texture_coordinates_with_the_triangles():
    scene = parse_scene(TEXTURED.replace('material = "m"', 'material = "m"\nshading = "flat"\nnormals = '
                                         '[[0, 0, -1], [0, 0, -1], [0, 0, -1], [0, 0, -1], [0, 0, -1], [0, 0, -1]]')
                        .replace('projection = "screen"', 'projection = "orthographic"\neye = [8, 8, -5]\n'
                                 'target = [8, 8, 0]\nup = [0, -1, 0]\nnear = 1\nfar = 10\nleft = -8\nright = 8\n'
                                 'bottom = -8\ntop = 8'), "scene.toml")
    geometry = prepare(scene.objects[0])
    assert geometry.texcoords.shape == (6, 2) and geometry.indices is None


# ------------------------------------------------------------------ analytic: texel centers on pixels


@pytest.mark.analytic
@pytest.mark.parametrize("wrap", ["repeat", "clamp", "mirror"])
def test_a_checker_lands_texel_by_texel_on_a_screen_aligned_quad(backend, wrap):
    # 16 px over u in [0, 1]: pixel x's center is at u = (x + 0.5) / 16, texel floor(4 u) = x // 4. With
    # u in [0, 2) over 32 px: repeat starts again, clamp stays on the last texel, mirror runs back.
    colors = [[1.0, 0.5, 0.25], [0.0, 0.2, 0.4]]
    text = (TEXTURED.replace("width = 16", "width = 32").replace('name = "checker"\n',
                                                              f'name = "checker"\nwrap = "{wrap}"\n')
            .replace("squares = 4", f"squares = 4\ncolors = {colors}")
            .replace("[16, 0, 0.5], [16, 16, 0.5], [0, 0, 0.5], [16, 16, 0.5]",
                     "[32, 0, 0.5], [32, 16, 0.5], [0, 0, 0.5], [32, 16, 0.5]")
            .replace("[[0, 0], [1, 0], [1, 1], [0, 0], [1, 1], [0, 1]]",
                     "[[0, 0], [2, 0], [2, 1], [0, 0], [2, 1], [0, 1]]"))
    img = backend(text)
    column = np.arange(32) // 4
    texel_x = {"repeat": column % 4, "clamp": np.minimum(column, 3),
               "mirror": np.where(column < 4, column, 7 - column)}[wrap]
    texel_y = np.arange(16) // 4
    odd = (texel_y[:, None] + texel_x[None, :]) % 2 == 1
    a, b = (np.rint(np.array(c) * 255).astype(np.uint8) for c in colors)
    want = np.where(odd[..., None], b, a)
    assert np.array_equal(img[..., :3], want) and (img[..., 3] == 255).all()


# A 2x2 checker on the plane seen straight from above with a light straight above it (orthographic, 8x8):
# the start of the scenes whose every pixel is worked out on paper; each adds its material and object.
CHECKER_FROM_ABOVE = """[output]
width = 8
height = 8
[camera]
projection = "orthographic"
eye = [0, 5, 0]
target = [0, 0, 0]
up = [0, 0, -1]
left = -1
right = 1
bottom = -1
top = 1
near = 1
far = 10
[[lights]]
type = "directional"
direction = [0, -1, 0]
[[textures]]
name = "c"
procedural = "checker"
size = [2, 2]
squares = 2
"""


@pytest.mark.analytic
def test_a_lit_material_takes_the_map_as_its_diffuse(backend):
    # Looking down at the plane (normal +y) with a light straight above: color = kd * map exactly where
    # the product rounds to the same 8 bits; 0.5 * 1 and 0.5 * 0 are exact.
    text = CHECKER_FROM_ABOVE + textwrap.dedent("""
    [[materials]]
    name = "m"
    diffuse = [0.5, 0.5, 0.5]
    diffuse_map = "c"
    [[objects]]
    mesh = "plane"
    material = "m"
    """)
    img = backend(text)
    values = set(np.unique(img[..., 0]).tolist())
    assert values == {0, 128}, values  # 0.5 -> 127.5 -> 128 (half to even); black squares stay black


# ------------------------------------------------------------------ parity: lavapipe itself


@pytest.mark.parity
def test_srgb_decode_matches_lavapipe_for_every_byte(render):
    texels = np.zeros((1, 256, 4), np.uint8)
    texels[0, :, 0] = np.arange(256)
    texels[0, :, 1] = np.arange(256)[::-1]
    texels[0, :, 2] = np.arange(256)
    texels[0, :, 3] = np.arange(256)
    builder = (SceneBuilder().output(width=256, height=1, format="rgba32f").camera(projection="screen")
               .texture(name="ramp", texels=texels, srgb=True, wrap="clamp").material(name="m", diffuse=[1, 1, 1],
                                                                                      diffuse_map="ramp")
               .object(vertices=[[0, -1, 0.5], [512, -1, 0.5], [0, 3, 0.5]],
                       texcoords=[[0, 0], [2, 0], [0, 1]], material="m"))
    img = render(builder.build())
    assert np.array_equal(img[0, :, 0], sample.SRGB_TO_LINEAR)
    assert np.array_equal(img[0, :, 1], sample.SRGB_TO_LINEAR[::-1])
    # The built-in models write alpha 1; the blue channel checks the third component's decode.
    assert np.array_equal(img[0, :, 2], sample.SRGB_TO_LINEAR)


FIXED_TEXTURED_SEEDS = (0, 3, 7, 12, 21, 33)


@pytest.mark.parity
@pytest.mark.parametrize("seed", list(FIXED_TEXTURED_SEEDS) + fresh_seeds("textured", 3, 10**6, 10**7))
def test_a_generated_textured_scene_is_equivalent(vulkan, tmp_path, seed):
    """Fixed seeds and fresh ones (their number is in the test id: rerun one with -k)."""
    scene = parse_scene(generate_textured(seed, tmp_path), str(tmp_path / f"textured-{seed}.toml"),
                        base_dir=tmp_path)
    result = compare_scene(scene, vulkan)
    assert result.equivalent, f"textured seed {seed}:\n{result.table()}"


def _sweep_scene(filt, wrap, srgb, size):
    seed = zlib.crc32(repr((wrap, srgb, size)).encode())  # str hashes change per process; this does not
    texels = np.random.default_rng(seed).integers(0, 256, size[::-1] + (4,), dtype=np.uint8)
    w, h = 512, 64
    u0, v0, u1, v1 = -1.3, -0.7, 2.1, 1.9
    return (SceneBuilder().output(width=w, height=h, format="rgba32f").camera(projection="screen")
            .texture(name="t", texels=texels, filter=filt, wrap=wrap, srgb=srgb)
            .material(name="m", diffuse=[1, 1, 1], diffuse_map="t")
            .object(vertices=[[0, 0, 0.5], [w, 0, 0.5], [w, h, 0.5], [0, 0, 0.5], [w, h, 0.5], [0, h, 0.5]],
                    texcoords=[[u0, v0], [u1, v0], [u1, v1], [u0, v0], [u1, v1], [u0, v1]], material="m")
            .build())


@pytest.mark.parity
@pytest.mark.parametrize("path, mutation", [
    ("8-bit", lambda w, a, b: a.astype(np.int64) + ((w * (b.astype(np.int64) - a)) >> 8)),  # no rounding
    ("8-bit", lambda w, a, b: (sample.lerp_8bit_pmulhrsw if sample.eight_bit_lerp_rounds_half_even()
                               else sample.lerp_8bit_half_even)(w, a, b)),  # the other generations' rounding
    ("float", lambda w, a, b: (np.float32(a) + np.float32(w) * (np.float32(b) - np.float32(a))).astype(np.float32)),
])
def test_the_sweep_tells_other_filter_arithmetic_apart(render, monkeypatch, path, mutation):
    """The sweep's scenes catch a lerp rounded otherwise: truncated 8-bit weights, the other generations'
    rounding (half-even from Mesa 26.1, pmulhrsw's before), an unfused float lerp."""
    import reference

    scene = _sweep_scene("linear", "repeat", path == "float", (4, 4))
    gpu = render(scene)
    assert np.array_equal(gpu, reference.render(scene, "fp32"))
    monkeypatch.setattr(sample, "lerp_8bit" if path == "8-bit" else "lerp_float", mutation)
    assert not np.array_equal(gpu, reference.render(scene, "fp32"))


@pytest.mark.parity
@pytest.mark.parametrize("filt", ["nearest", "linear"])
@pytest.mark.parametrize("wrap", ["repeat", "clamp", "mirror"])
@pytest.mark.parametrize("srgb", [False, True])
@pytest.mark.parametrize("size", [(4, 4), (3, 5)])
def test_a_sweep_of_coordinates_samples_as_lavapipe_does(render, filt, wrap, srgb, size):
    """uv from (-1.3, -0.7) to (2.1, 1.9) over a 512x64 rgba32f image: every pixel a different coordinate, all
    weights of the 8-bit and the float paths, both sides of every wrap; the reference's floats equal
    lavapipe's, bit for bit."""
    import reference

    scene = _sweep_scene(filt, wrap, srgb, size)
    h, w = scene.output.height, scene.output.width
    gpu = render(scene)
    ref = reference.render(scene, "fp32")
    differ = np.flatnonzero((gpu[..., :3] != ref[..., :3]).any(axis=-1))
    assert len(differ) == 0, f"{len(differ)} pixels differ, first at {np.unravel_index(differ[:3], (h, w))}"


@pytest.mark.unit
def test_texture_files_are_inputs_watched_refused_as_outputs_and_shipped(tmp_path):
    from renderer.batching.inputs import _references
    from renderer.cliargs import scene_files

    Image.fromarray(np.zeros((2, 2, 3), np.uint8), "RGB").save(tmp_path / "wood.png")
    text = TEXTURED.replace('procedural = "checker"\nsize = [4, 4]\nsquares = 4', 'file = "wood.png"')
    scene = parse_scene(text, str(tmp_path / "scene.toml"), base_dir=tmp_path)
    assert (tmp_path / "wood.png").resolve() in scene_files(scene)
    assert ("textures.0.file", "wood.png", "texture") in list(_references(text, {}))
