"""The documented contract of textures, transparency and culling, claim by claim (docs/textures.md,
docs/transparency.md, docs/culling.md): defaults, the checker's cells, the rounding of texels and of the
mip chain's means, texture coordinate conventions, which maps apply to what, the blend formulas over a
translucent background, depth writes, the back-to-front order of several objects (ties, bounding-box
centres, the screen projection's z), what cull = "auto" culls on both sides of each condition, and which
objects are skipped. Expected values are worked out from the documents' own rules, never read from the
code's constants; renders are checked on both executors (the `backend` fixture).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest
from test_textures import CHECKER_FROM_ABOVE  # the checker seen from above, worked out on paper there

from renderer.errors import InputError
from renderer.scene import meshes, parse_scene
from renderer.scene.builder import SceneBuilder
from renderer.scene.prepared import prepare_scene
from renderer.scene.textures import mip_chain, mip_level
from renderer.scene.variant import explain

ROOT = Path(__file__).resolve().parent.parent
TOON = ROOT / "scenes" / "shaders" / "toon.frag"

# docs/transparency.md: the 12 pairs (and each swapped) where Mesa 22.3's and 25.0's M(a, b) is one below
# round(a * b / 255). Every product below avoids them, so its value is the same on every generation.
ONE_BELOW = {(152, 229), (169, 212), (173, 241), (188, 196), (191, 253), (194, 232), (197, 244), (208, 236),
             (214, 227), (223, 251), (226, 233), (239, 247)}


def _m(a: int, b: int) -> int:
    """M(a, b) = round(a * b / 255) (docs/transparency.md), for a pair outside ONE_BELOW."""
    assert (a, b) not in ONE_BELOW and (b, a) not in ONE_BELOW
    return (2 * a * b + 255) // 510


def _unorm(c: float) -> int:
    """Step 1 of the blend stage: round_half_even(clamp(c, 0, 1) * 255) in float32."""
    return int(np.rint(np.float32(min(max(c, 0.0), 1.0)) * np.float32(255)))


def _over(src, dst):
    """docs/transparency.md "alpha": color = M(s, a) + M(d, 255 - a), alpha = a + M(da, 255 - a), saturating."""
    a = src[3]
    rgb = [min(255, _m(s, a) + _m(d, 255 - a)) for s, d in zip(src[:3], dst[:3], strict=True)]
    return rgb + [min(255, a + _m(dst[3], 255 - a))]


def _quad(x0, y0, x1, y1, z0, z1=None) -> list:
    """Two triangles from (x0, y0) to (x1, y1) in screen pixels, depth z0 on the left and z1 on the right."""
    z1 = z0 if z1 is None else z1
    return [[x0, y0, z0], [x1, y0, z1], [x1, y1, z1], [x0, y0, z0], [x1, y1, z1], [x0, y1, z0]]


def _screen(w=16, h=12, background=(0, 0, 0, 1), **settings) -> SceneBuilder:
    return (SceneBuilder().output(width=w, height=h, background=list(background)).camera(projection="screen")
            .settings(**settings))


# ------------------------------------------------------------------ unit: texels


@pytest.mark.unit
def test_texture_defaults_and_the_default_checker():
    """scene-format.md / textures.md: filter "nearest", wrap "repeat", srgb false, mipmaps false; a checker of
    `size` [64, 64] with 8 squares of white and black, "the first color at the top-left cell"."""
    scene = parse_scene(textwrap.dedent("""\
        [output]
        width = 4
        height = 4
        [camera]
        projection = "screen"
        [[textures]]
        name = "t"
        procedural = "checker"
        [[materials]]
        name = "m"
        diffuse_map = "t"
        [[objects]]
        vertices = [[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]]
        texcoords = [[0, 0], [1, 0], [0, 1]]
        material = "m"
        """), "scene.toml")
    tex = scene.materials[0].diffuse_map
    assert (tex.filter, tex.wrap, tex.srgb, tex.mipmaps) == ("nearest", "repeat", False, False)
    assert tex.texels.shape == (64, 64, 4)
    assert tex.texels[0, 0].tolist() == [255, 255, 255, 255] and tex.texels[0, 7].tolist() == [255, 255, 255, 255]
    assert tex.texels[0, 8].tolist() == [0, 0, 0, 255] and tex.texels[8, 8].tolist() == [255, 255, 255, 255]


@pytest.mark.unit
def test_checker_cells_follow_the_floor_rule_on_a_non_square_texture():
    """textures.md: "cell column k covers texels x with floor(x * squares / width) = k (rows likewise), the
    first color at the top-left cell. Colors 0-1 become bytes as round(c * 255).\""""
    builder = (_screen(4, 4).texture(name="t", procedural="checker", size=[7, 5], squares=3,
                                     colors=[[0.85, 0.25, 0.6], [0.75, 0.2, 0.95]])
               .material(name="m", diffuse_map="t")
               .object(vertices=[[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]], texcoords=[[0, 0], [1, 0], [0, 1]],
                       material="m"))
    texels = builder.build().materials[0].diffuse_map.texels
    assert texels.shape == (5, 7, 4)
    first, second = [217, 64, 153, 255], [191, 51, 242, 255]  # 216.75, 63.75, 153; 191.25, 51, 242.25
    for y in range(5):
        for x in range(7):
            k, j = x * 3 // 7, y * 3 // 5  # columns 0 0 0 1 1 2 2, rows 0 0 1 1 2
            assert texels[y, x].tolist() == (first if (k + j) % 2 == 0 else second), (x, y)


@pytest.mark.unit
def test_builder_float_texels_are_rounded_and_integers_kept():
    """textures.md: "`SceneBuilder.texture(name=..., texels=array)` takes an (H, W, 3 or 4) array: integers
    0-255 as they are, floats 0-1 rounded the same way" (round(c * 255)); "a missing alpha is 255"."""
    floats = np.array([[[0.85, 0.25, 0.002], [1.0, 0.0, 0.4]]])  # 1 x 2 x 3
    ints = np.array([[[7, 200, 13, 99]], [[255, 0, 128, 1]]], np.uint8)  # 2 x 1 x 4
    scene = (_screen(4, 4).texture(name="f", texels=floats).texture(name="i", texels=ints)
             .material(name="a", diffuse_map="f").material(name="b", diffuse_map="i")
             .object(vertices=[[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]], texcoords=[[0, 0], [1, 0], [0, 1]],
                     material="a")
             .object(vertices=[[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]], texcoords=[[0, 0], [1, 0], [0, 1]],
                     material="b").build())
    by_name = {m.name: m.diffuse_map.texels for m in scene.materials}
    assert by_name["a"].tolist() == [[[217, 64, 1, 255], [255, 0, 102, 255]]]
    assert np.array_equal(by_name["b"], ints)


@pytest.mark.unit
def test_png_grey_alpha_rgba_and_16_bit_channels(tmp_path):
    """textures.md: "grey (as g, g, g), grey + alpha, RGB, RGBA ... A 16-bit PNG (grey, grey + alpha, RGB, RGBA)
    is read with pypng, each channel v becoming round(v * 255 / 65535), half up"."""
    import png
    from PIL import Image

    la = np.array([[[10, 200], [90, 0], [255, 17]]], np.uint8)  # 1 x 3
    Image.fromarray(la, "LA").save(tmp_path / "la.png")
    rgba = np.array([[[1, 2, 3, 4]], [[250, 251, 252, 253]]], np.uint8)  # 2 x 1
    Image.fromarray(rgba, "RGBA").save(tmp_path / "rgba.png")
    # 128 -> 0.498 -> 0, 129 -> 0.502 -> 1, 32767 -> 127.498 -> 127, 32768 -> 127.502 -> 128 (truncation: 0, 127)
    deep = [128, 129, 32767, 32768, 65535, 0]
    with open(tmp_path / "rgb16.png", "wb") as f:
        png.Writer(2, 1, greyscale=False, bitdepth=16).write(f, [deep])
    with open(tmp_path / "la16.png", "wb") as f:
        png.Writer(2, 1, greyscale=True, alpha=True, bitdepth=16).write(f, [[129, 32768, 32767, 128]])
    want = {"la": [[[10, 10, 10, 200], [90, 90, 90, 0], [255, 255, 255, 17]]],
            "rgba": rgba.tolist(),
            "rgb16": [[[0, 1, 127, 255], [128, 255, 0, 255]]],
            "la16": [[[1, 1, 1, 128], [127, 127, 127, 0]]]}
    for name, expected in want.items():
        text = (f'[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = "screen"\n[[textures]]\nname = "t"\n'
                f'file = "{name}.png"\n[[materials]]\nname = "m"\ndiffuse_map = "t"\n[[objects]]\n'
                'vertices = [[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]]\ntexcoords = [[0, 0], [1, 0], [0, 1]]\n'
                'material = "m"\n')
        scene = parse_scene(text, str(tmp_path / "scene.toml"), base_dir=tmp_path)
        assert scene.materials[0].diffuse_map.texels.tolist() == expected, name


# ------------------------------------------------------------------ unit: the mip chain


@pytest.mark.unit
@pytest.mark.parametrize("srgb", [False, True])
def test_mip_means_round_half_up_in_boxes_of_six_and_nine(srgb):
    """textures.md: "after an odd side the last texel takes three ... UNORM channels and every alpha: the
    integer mean rounded half up, (sum + floor(n / 2)) // n" (with srgb, alpha still "averaged as UNORM")."""
    texels = np.zeros((3, 5, 4), np.uint8)
    # Level 1 is 1 x 2: box 0 = columns 0-1 x rows 0-2 (6 texels), box 1 = columns 2-4 x rows 0-2 (9 texels).
    # Each box holds its sum in its first texel; channel c: (sum of box 0, sum of box 1).
    sums = {0: (21, 31), 1: (14, 23), 2: (27, 40), 3: (603, 1804)}  # means 3.5 3.44 | 2.33 2.56 | 4.5 4.44 | ...
    for c, (s0, s1) in sums.items():
        for box, total, cells in ((0, s0, [(y, x) for y in range(3) for x in range(2)]),
                                  (1, s1, [(y, x) for y in range(3) for x in range(2, 5)])):
            left = total
            for y, x in cells:
                texels[y, x, c] = min(left, 255)
                left -= int(texels[y, x, c])
            assert left == 0, (c, box)
    levels = mip_chain(texels, srgb=srgb)
    assert [lv.shape[:2] for lv in levels] == [(3, 5), (1, 2), (1, 1)]
    # (sum + n // 2) // n: 24 // 6 = 4, 35 // 9 = 3 | 17 // 6 = 2, 27 // 9 = 3 | 30 // 6 = 5, 44 // 9 = 4 |
    # 606 // 6 = 101, 1808 // 9 = 200
    want = np.array([[4, 3], [2, 3], [5, 4], [101, 200]])
    channels = [3] if srgb else [0, 1, 2, 3]
    for c in channels:
        assert levels[1][0, :, c].tolist() == want[c].tolist(), c
    # 1 x 2 -> 1 x 1 (a 2 x 1 box along a side of 1): (4 + 3 + 1) // 2 = 4, (2 + 3 + 1) // 2 = 3 (half up, not
    # half to even), (5 + 4 + 1) // 2 = 5, (101 + 200 + 1) // 2 = 151
    final = [4, 3, 5, 151]
    for c in channels:
        assert levels[2][0, 0, c] == final[c], c


def _exact_decode(byte):
    c = byte / 255.0
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def _exact_encode(light):
    v = light * 12.92 if light <= 0.0031308 else 1.055 * light ** (1 / 2.4) - 0.055
    return int(np.floor(v * 255 + 0.5))


@pytest.mark.unit
def test_srgb_mip_means_are_of_light_along_a_side_of_one():
    """textures.md: "With `srgb = true` the r, g, b means are of light: each byte is decoded by the exact sRGB
    curve, the box averaged in float64 and encoded again by the exact curve"; "a side of 1 stays 1": a 5 x 1
    texture -> 2 x 1 (boxes of 2 and of 3 texels) -> 1 x 1."""
    row = [[0, 255, 40], [255, 255, 90], [0, 30, 200], [255, 60, 10], [0, 120, 255]]
    texels = np.array([[r + [255] for r in row]], np.uint8)  # H = 1, W = 5
    levels = mip_chain(texels, srgb=True)
    assert [lv.shape[:2] for lv in levels] == [(1, 5), (1, 2), (1, 1)]
    light = np.array([[_exact_decode(b) for b in r] for r in row])  # (5, 3)
    boxes = [light[0:2].mean(axis=0), light[2:5].mean(axis=0)]
    want1 = [[_exact_encode(v) for v in box] for box in boxes]
    assert levels[1][0, :, :3].tolist() == want1
    want2 = [_exact_encode((_exact_decode(a) + _exact_decode(b)) / 2) for a, b in zip(*want1, strict=True)]
    assert levels[2][0, 0, :3].tolist() == want2
    # The first box's red is a black-white pair: byte 188 (linear 0.5), not 128 (the mean of the bytes).
    assert levels[1][0, 0, 0] == 188
    assert mip_level(texels, srgb=False)[0, 0, 0] == 128


# ------------------------------------------------------------------ unit: built-in texture coordinates


@pytest.mark.unit
def test_torus_coordinates_run_around_the_ring_and_the_tube():
    """textures.md: "`torus`: u around the ring, v around the tube, each 0-1"."""
    major, minor = 1.5, 0.4
    torus = meshes.torus(major, minor, 6)  # 12 segments around the ring, 6 around the tube
    p, uv = np.asarray(torus.positions, np.float64), np.asarray(torus.texcoords, np.float64)
    assert uv.min() == 0.0 and uv.max() == 1.0
    assert set(np.round(uv[:, 0] * 12, 9)) == set(range(13)) and set(np.round(uv[:, 1] * 6, 9)) == set(range(7))
    ring = np.arctan2(p[:, 0], p[:, 2])  # the angle around y
    tube = np.arctan2(p[:, 1], np.hypot(p[:, 0], p[:, 2]) - major)  # the angle around the tube's circle
    inner = (uv[:, 0] > 0) & (uv[:, 0] < 1)
    np.testing.assert_allclose(np.cos(ring[inner]), np.cos(2 * np.pi * uv[inner, 0]), atol=1e-9)
    np.testing.assert_allclose(np.cos(tube), np.cos(2 * np.pi * uv[:, 1]), atol=1e-9)
    np.testing.assert_allclose(np.sin(tube), np.sin(2 * np.pi * uv[:, 1]), atol=1e-9)


@pytest.mark.unit
@pytest.mark.parametrize(("size", "subdivisions"), [(2.0, 1), (0.5, 2), (3.7, 5)])
def test_each_cube_face_runs_u_along_the_next_axis_and_v_along_the_normal_cross_u(size, subdivisions):
    """textures.md: "each `cube` face of normal n along axis a: u from 0 to 1 along axis (a + 1) mod 3 (x to y,
    y to z, z to x), v along n x u": the six faces, each vertex's [u, v] from its position."""
    cube = meshes.cube(size, subdivisions)
    p, n, uv = (np.asarray(a, np.float64) for a in (cube.positions, cube.normals, cube.texcoords))
    faces = {tuple(normal) for normal in n}
    assert faces == {(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)}
    for face in faces:
        on = (n == face).all(axis=1)
        axis = int(np.flatnonzero(face)[0])
        u_dir = np.eye(3)[(axis + 1) % 3]  # x to y, y to z, z to x
        v_dir = np.cross(face, u_dir)
        np.testing.assert_allclose(uv[on, 0], p[on] @ u_dir / size + 0.5, atol=1e-6, err_msg=str(face))
        np.testing.assert_allclose(uv[on, 1], p[on] @ v_dir / size + 0.5, atol=1e-6, err_msg=str(face))
        assert uv[on].min() == 0.0 and uv[on].max() == 1.0, face
        assert len(set(np.round(uv[on, 0] * subdivisions, 6))) == subdivisions + 1, face


# ------------------------------------------------------------------ analytic: sampling on both executors


@pytest.mark.analytic
def test_default_sampling_is_nearest_repeat_with_u_across_and_v_down(backend):
    """textures.md: "(0, 0) is the top-left corner of texel (0, 0)", "u across and v down", "row 0 first"; the
    defaults `filter = "nearest"` and `wrap = "repeat"` (scene-format.md). A 3 x 2 texture over 24 x 8 px at
    u 0-2: pixel (x, y) shows texel ((x // 4) % 3, y // 4)."""
    texels = np.array([[[255, 0, 0], [0, 255, 0], [0, 0, 255]],
                       [[255, 255, 0], [0, 255, 255], [40, 80, 120]]], np.uint8)
    scene = (_screen(24, 8).texture(name="t", texels=texels).material(name="m", diffuse=[1, 1, 1], diffuse_map="t")
             .object(vertices=_quad(0, 0, 24, 8, 0.5), texcoords=[[0, 0], [2, 0], [2, 1], [0, 0], [2, 1], [0, 1]],
                     material="m", shading="unlit").build())
    img = backend(scene)
    xs, ys = np.meshgrid(np.arange(24), np.arange(8))
    want = texels[ys // 4, (xs // 4) % 3]
    assert np.array_equal(img[..., :3], want) and (img[..., 3] == 255).all()


@pytest.mark.analytic
def test_unlit_vertex_colors_times_the_map_ignore_the_diffuse(backend):
    """textures.md: "Unlit: the material's diffuse (or the vertex colors' RGB when the object has vertex
    colors)" is multiplied by the map's RGB, "one float32 multiply"."""
    texels = np.array([[[255, 102, 204], [51, 255, 153]]], np.uint8)
    color = [1.0, 0.4, 0.25]
    scene = (_screen(8, 4).texture(name="t", texels=texels).material(name="m", diffuse=[0.2, 0.2, 0.2],
                                                                    diffuse_map="t")
             .object(vertices=_quad(0, 0, 8, 4, 0.5), colors=[color] * 6, shading="unlit", material="m",
                     texcoords=[[0, 0], [1, 0], [1, 1], [0, 0], [1, 1], [0, 1]]).build())
    img = backend(scene)
    scale = np.float32(1) / np.float32(255)
    for texel, columns in ((0, slice(0, 4)), (1, slice(4, 8))):
        product = np.float32(color) * (texels[0, texel].astype(np.float32) * scale)
        want = np.rint(product * np.float32(255)).astype(np.uint8).tolist()  # 255 41 51 | 51 102 38
        assert (img[:, columns, :3].reshape(-1, 3) == want).all(), (texel, img[0, columns.start])


@pytest.mark.analytic
@pytest.mark.parametrize("shading", ["gouraud", "flat"])
def test_per_vertex_models_multiply_the_map_per_fragment(backend, shading):
    """textures.md: "Gouraud and flat: the lit color's RGB (lit per vertex as before, interpolated or flat),
    per fragment": a 4 x 4 checker (default colors white, black) on a two-triangle plane lands square by
    square, 2 x 2 pixels each, not interpolated from the plane's four corners."""
    text = CHECKER_FROM_ABOVE.replace("size = [2, 2]\nsquares = 2", "size = [4, 4]\nsquares = 4") + (
        '[[materials]]\nname = "m"\ndiffuse = [0.5, 0.5, 0.5]\ndiffuse_map = "c"\n'
        f'[[objects]]\nmesh = "plane"\nshading = "{shading}"\nmaterial = "m"\n')
    img = backend(text)
    xs, ys = np.meshgrid(np.arange(8), np.arange(8))
    want = np.where((xs // 2 + ys // 2) % 2 == 0, 128, 0)  # 0.5 * 255 = 127.5 -> 128; black squares black
    assert np.array_equal(img[..., 0], want) and np.array_equal(img[..., 1], want), img[..., 0]


# ------------------------------------------------------------------ analytic: transparency


def _map_alpha_scene(opacity, blend_mode, srgb=True, alpha_byte=128):
    texels = np.full((2, 3, 4), 255, np.uint8)
    texels[..., 3] = alpha_byte
    material = {"name": "m", "diffuse": [1, 1, 1], "diffuse_map": "t", "opacity": opacity}
    if blend_mode:
        material["blend"] = blend_mode
    return (_screen(8, 4, background=(0, 0, 0, 0.4)).texture(name="t", texels=texels, srgb=srgb)
            .material(**material)
            .object(vertices=_quad(0, 0, 8, 4, 0.5), texcoords=[[0, 0], [1, 0], [1, 1], [0, 0], [1, 1], [0, 1]],
                    material="m", shading="unlit").build())


@pytest.mark.analytic
def test_add_blends_opacity_times_the_linear_map_alpha_and_keeps_the_stored_alpha(backend):
    """transparency.md: "with a `diffuse_map`, opacity times the map's alpha: a float32 multiply"; "add":
    color = src * src_alpha + dst; alpha = dst_alpha (unchanged)"; textures.md: "alpha is linear either way"
    (an sRGB texture's alpha byte 128 is 128 / 255, not sRGB-decoded)."""
    img = backend(_map_alpha_scene(0.5, "add"))
    alpha = np.float32(128) * (np.float32(1) / np.float32(255)) * np.float32(0.5)
    a8 = _unorm(float(alpha))
    assert a8 == 64
    dst = [0, 0, 0, _unorm(0.4)]  # 102
    want = [min(255, _m(255, a8) + d) for d in dst[:3]] + [dst[3]]
    assert (img.reshape(-1, 4) == want).all(), img[0, 0]


@pytest.mark.analytic
def test_an_opaque_material_ignores_the_maps_alpha(backend):
    """transparency.md: "an opaque material ignores the map's alpha"; the built-in models write the material's
    opacity (1) as the fragment's alpha, which replaces the stored one."""
    img = backend(_map_alpha_scene(1.0, None, srgb=False, alpha_byte=0))
    assert (img.reshape(-1, 4) == [255, 255, 255, 255]).all(), img[0, 0]


@pytest.mark.analytic
def test_alpha_blending_over_a_translucent_background(backend):
    """transparency.md: ""alpha": color = src * src_alpha + dst * (1 - src_alpha); alpha = src_alpha + dst_alpha
    * (1 - src_alpha)", each product M(a, b) of UNORM8 values; blend is "alpha" by default."""
    background = (0.2, 0.4, 0.6, 0.4)
    scene = (_screen(8, 4, background=background).material(name="glass", diffuse=[1.0, 0.5, 0.2], opacity=0.5)
             .object(vertices=_quad(0, 0, 8, 4, 0.5), material="glass", shading="unlit").build())
    img = backend(scene)
    want = _over([_unorm(c) for c in (1.0, 0.5, 0.2, 0.5)], [_unorm(c) for c in background])
    assert want == [153, 115, 102, 179]
    assert (img.reshape(-1, 4) == want).all(), img[0, 0]


@pytest.mark.analytic
def test_a_transparent_object_is_depth_tested_but_writes_no_depth(backend):
    """transparency.md: "Depth: tested as for every object (with `depth_test = true`), never written: a
    transparent object hides nothing drawn after it." A tilted glass (centre z 0.5) is drawn before a small
    glass (z 0.3, nearer by centre) that lies behind it on the left; an opaque quad in front hides it."""
    scene = (_screen()
             .material(name="red", diffuse=[1, 0, 0], opacity=0.5)
             .material(name="green", diffuse=[0, 1, 0], opacity=0.5)
             .material(name="blue", diffuse=[0, 0, 1])
             .object(name="tilted", vertices=_quad(0, 0, 16, 12, 0.1, 0.9), material="red", shading="unlit")
             .object(name="small", vertices=_quad(0, 0, 4, 12, 0.3), material="green", shading="unlit")
             .object(name="wall", vertices=_quad(12, 0, 16, 12, 0.2), material="blue", shading="unlit").build())
    assert prepare_scene(scene).key.order == (2, 0, 1)
    img = backend(scene)
    red, green, black = [255, 0, 0, 128], [0, 255, 0, 128], [0, 0, 0, 255]
    # x = 1: the tilted glass is at z 0.175, in front of the small one, which still blends over it.
    assert img[6, 1].tolist() == _over(green, _over(red, black))
    assert img[6, 8].tolist() == _over(red, black)
    assert img[6, 13].tolist() == [0, 0, 255, 255]  # behind the opaque wall (z 0.2 < 0.79): not drawn


@pytest.mark.analytic
def test_three_transparent_quads_blend_far_to_near_by_screen_z(backend):
    """transparency.md: "the transparent ones from the farthest to the nearest ... -z in view space, or z for
    the `screen` projection": scene order z 0.5, 0.2, 0.8 draws 0.8, 0.5, 0.2."""
    scene = (_screen()
             .material(name="r", diffuse=[0.9, 0.1, 0.1], opacity=0.6)
             .material(name="g", diffuse=[0.1, 0.8, 0.2], opacity=0.45)
             .material(name="b", diffuse=[0.2, 0.3, 1.0], opacity=0.7)
             .object(name="mid", vertices=_quad(0, 0, 16, 12, 0.5), material="r", shading="unlit")
             .object(name="near", vertices=_quad(0, 0, 16, 12, 0.2), material="g", shading="unlit")
             .object(name="far", vertices=_quad(0, 0, 16, 12, 0.8), material="b", shading="unlit").build())
    assert prepare_scene(scene).key.order == (2, 0, 1)
    img = backend(scene)
    r, g, b = ([_unorm(c) for c in color] for color in ((0.9, 0.1, 0.1, 0.6), (0.1, 0.8, 0.2, 0.45),
                                                        (0.2, 0.3, 1.0, 0.7)))
    want = _over(g, _over(r, _over(b, [0, 0, 0, 255])))
    assert want != _over(b, _over(r, _over(g, [0, 0, 0, 255])))
    assert (img.reshape(-1, 4) == want).all(), img[0, 0]


@pytest.mark.analytic
@pytest.mark.parametrize("cull, layers", [("auto", 2), ("none", 2), ("back", 1), ("front", 1)])
def test_a_transparent_cubes_back_faces_show_unless_culled_as_written(backend, cull, layers):
    """transparency.md: "`cull = "auto"` does not cull a transparent object (its back faces show through its
    front faces); `cull = "back"` or `"front"` apply as written." A cube seen face-on: its centre pixel blends
    the back face and the front face (two layers), or one of them."""
    scene = (SceneBuilder().output(width=16, height=12, background=[0, 0, 0, 1])
             .camera(projection="orthographic", eye=[0, 0, 5], target=[0, 0, 0], left=-2, right=2, bottom=-1.5,
                     top=1.5, near=1, far=10)
             .settings(cull=cull)
             .material(name="glass", diffuse=[0.2, 0.6, 1.0], opacity=0.5)
             .object(mesh="cube", size=1.0, material="glass", shading="unlit").build())
    assert prepare_scene(scene).key.draws[0].cull == ("none" if cull == "auto" else cull)
    img = backend(scene)
    glass, pixel = [_unorm(c) for c in (0.2, 0.6, 1.0, 0.5)], [0, 0, 0, 255]
    for _ in range(layers):
        pixel = _over(glass, pixel)
    assert img[6, 8].tolist() == pixel, img[6, 8]


# ------------------------------------------------------------------ unit: draw order


@pytest.mark.unit
def test_draw_order_opaque_in_scene_order_then_far_to_near_by_box_centre_ties_in_scene_order():
    """transparency.md: "first the opaque objects in scene order, then the transparent ones from the farthest
    to the nearest. An object's distance is the view-space depth of its bounding sphere's centre (the centre
    of its vertices' bounding box, through its transform) ... Objects at the same depth keep their scene
    order." `--explain` prints it (`draw order: ...`)."""
    lopsided = [[0, 0, 4.5], [1, 0, 4.5], [0, 1, 4.5], [1, 1, 4.5], [2, 1, 4.5], [0, 0, -4.5]]  # box centre z 0
    scene = (SceneBuilder().output(width=16, height=12)
             .camera(projection="perspective", eye=[0, 0, 10], target=[0, 0, 0], fov_y=60, near=0.5, far=40)
             .material(name="glass", opacity=0.5).material(name="stone")
             .object(name="o0", mesh="cube", material="stone")
             .object(name="t1", mesh="sphere", material="glass", transform=[{"translate": [0, 0, -3]}])
             .object(name="o2", mesh="sphere", material="stone", transform=[{"translate": [0, 0, 2]}])
             .object(name="t3", mesh="cube", material="glass", transform=[{"translate": [0, 0, 3]}])
             .object(name="t4", mesh="cube", material="glass")
             .object(name="t5", vertices=lopsided, material="glass", shading="unlit")  # vertex mean z 3
             .object(name="t6", mesh="sphere", material="glass", transform=[{"translate": [3, 0, 0]}])
             .build())
    key = prepare_scene(scene).key
    assert key.order == (0, 2, 1, 4, 5, 6, 3)
    assert ("draw order: 0, 2, 1, 4, 5, 6, 3 (opaque objects in scene order, then the transparent ones back to "
            "front)") in explain(key)


# ------------------------------------------------------------------ unit: cull = "auto"


def _auto_scene(mesh="cube", eye_z=6.0, projection="perspective", near=0.5, material=None, **extra):
    settings = {k: extra.pop(k) for k in ("cull", "depth_test") if k in extra}
    camera = dict(projection=projection, eye=[0, 0, eye_z], target=[0, 0, 0], near=near, far=20)
    camera.update(fov_y=60) if projection == "perspective" else camera.update(left=-2, right=2, bottom=-2, top=2)
    builder = (SceneBuilder().output(width=16, height=12).camera(**camera).settings(**settings)
               .light(type="directional", direction=[0, 0, -1]))
    obj = {"mesh": mesh, **({"size": 1.0} if mesh == "cube" else {}), **extra}  # a cube of side 1: z from -0.5
    if material is not None:
        builder.material(name="m", **material)
        obj["material"] = "m"
    return builder.object(**obj).build()


@pytest.mark.unit
@pytest.mark.parametrize("case, scene, cull", [
    ("closed cube", dict(), "back"),
    ("sphere", dict(mesh="sphere"), "back"),
    ("torus", dict(mesh="torus"), "back"),
    ("plane: open", dict(mesh="plane"), "none"),
    ("teapot: open", dict(mesh="teapot"), "none"),
    ("depth_test = false", dict(depth_test=False), "none"),
    ("custom fragment shader alone", dict(fragment=str(TOON)), "none"),
    ("opacity below 1", dict(material={"opacity": 0.5}), "none"),
    ("add at opacity 1", dict(material={"opacity": 1.0, "blend": "add"}), "none"),
    ("opacity 1", dict(material={"opacity": 1.0}), "back"),
    ("box beyond the near plane", dict(eye_z=1.2), "back"),  # nearest face 0.7 away, near 0.5
    ("near plane cuts the box", dict(eye_z=0.9), "none"),  # nearest face 0.4 away
    ("orthographic, beyond near", dict(projection="orthographic", near=1.0), "back"),
    ("orthographic, near cuts", dict(projection="orthographic", near=6.0), "none"),  # faces 5.5 and 6.5 away
    ("cull = back as written", dict(cull="back", material={"opacity": 0.5}), "back"),
    ("cull = front as written", dict(cull="front", depth_test=False), "front"),
])
def test_auto_culls_back_faces_only_when_every_condition_holds(case, scene, cull):
    """culling.md: "Per object, back faces are culled when all of these hold, and nothing is culled otherwise":
    a triangle topology, no custom shader ("a custom fragment shader may `discard`"), `depth_test = true`,
    a closed and consistently wound mesh ("The built-in sphere, cube and torus are closed; the plane, the
    teapot and the bunny are not"), a bounding box entirely beyond the near plane; transparency.md: "A
    material with `blend = "add"` is transparent at any opacity", and "auto" does not cull it."""
    draws = prepare_scene(_auto_scene(**scene)).key.draws
    assert draws[0].cull == cull, (case, draws[0])


# ------------------------------------------------------------------ unit: objects outside the view volume


@pytest.mark.unit
@pytest.mark.parametrize("vertices, plane", [
    (_quad(16.5, 4, 17.9, 8, 0.5), None),  # within 2 pixels of the right edge: drawn
    (_quad(19, 4, 22, 8, 0.5), "right"),
    (_quad(-1.9, 4, -0.5, 8, 0.5), None),
    (_quad(-6, 4, -3, 8, 0.5), "left"),
    (_quad(2, 2, 10, 10, -0.5), "near"),  # z below 0
    (_quad(2, 2, 10, 10, 1.5), "far"),  # z beyond w
    (_quad(2, 2, 10, 10, 0.0, 1.0), None),  # from the near plane to the far one: inside
])
def test_an_object_is_skipped_only_beyond_one_plane_with_two_pixels_to_spare(vertices, plane):
    """culling.md: "An object is skipped when every corner of its bounding box is beyond the same clip plane: x
    or y beyond ±w (with 2 pixels to spare ...), z below 0 or beyond w"; --explain: "object 3 (object3): not
    drawn, outside the view volume: every corner of its bounding box is beyond the right plane"."""
    scene = _screen(cull="none").object(name="a", vertices=vertices, shading="unlit").build()
    key = prepare_scene(scene).key
    lines = explain(key)
    if plane is None:
        assert key.draws[0].skipped is None and not any("not drawn" in line for line in lines)
    else:
        assert ("object 0 (a): not drawn, outside the view volume: every corner of its bounding box is beyond "
                f"the {plane} plane") in lines


@pytest.mark.unit
def test_a_custom_fragment_shader_alone_does_not_keep_an_object_from_being_skipped():
    """culling.md: "Objects drawn by a custom vertex shader are never skipped: the shader may move vertices
    anywhere" — the exemption is the vertex shader's: a sphere far off to the right drawn by a custom
    fragment shader alone is skipped."""
    off = _auto_scene(mesh="sphere", fragment=str(TOON), transform=[{"translate": [40, 0, 0]}])
    assert "right plane" in (prepare_scene(off).key.draws[0].skipped or "")


@pytest.mark.unit
@pytest.mark.parametrize("topology", ["line_list", "point_list"])
def test_a_diffuse_map_on_lines_or_points_is_refused_with_the_objects_key(topology):
    """textures.md: "A diffuse_map or specular_map on lines or points ... is refused with the object's file,
    line and key."""
    text = ('[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = "screen"\n[[textures]]\nname = "t"\n'
            'procedural = "checker"\nsize = [2, 2]\nsquares = 2\n[[materials]]\nname = "m"\ndiffuse_map = "t"\n'
            f'[[objects]]\nvertices = [[0, 0, 0.5], [4, 0, 0.5]]\ntopology = "{topology}"\n'
            'texcoords = [[0, 0], [1, 0]]\nmaterial = "m"\n')
    with pytest.raises(InputError) as info:
        parse_scene(text, "scene.toml")
    assert info.value.file == "scene.toml" and info.value.line is not None
    assert info.value.key.startswith("objects[0]"), info.value
