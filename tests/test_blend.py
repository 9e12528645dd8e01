"""Transparency: the blend stage's 8-bit arithmetic (unit), a half-transparent quad worked out on paper
(analytic), the multiply sweep and the draw order on both executors, transparent scenes judged by compare,
and blend mutations it catches (parity)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from reference import blend, rules
from renderer.equivalence import compare_scene
from renderer.errors import InputError
from renderer.scene import load_scene, parse_scene
from renderer.scene.builder import SceneBuilder
from renderer.scene.prepared import as_prepared
from renderer.scene.variant import explain

sys.path.insert(0, str(Path(__file__).resolve().parent))
import blendsweep  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
MEASURED = json.loads((ROOT / "tests" / "data" / "blend_multiply.json").read_text())


def _quad(z: float, size: int = 8) -> list:
    return [[0, 0, z], [size, 0, z], [size, size, z], [0, 0, z], [size, size, z], [0, size, z]]


def _half_transparent(blend_mode: str = "alpha", opacity: float = 0.5):
    """An unlit quad of diffuse (1, 0.5, 0.2) at `opacity` over the background (0.2, 0.4, 0.6, 1)."""
    return (SceneBuilder().output(width=8, height=8, background=[0.2, 0.4, 0.6, 1.0])
            .camera(projection="screen")
            .material(name="glass", diffuse=[1.0, 0.5, 0.2], opacity=opacity, blend=blend_mode)
            .object(vertices=_quad(0.5), material="glass").build())


# ------------------------------------------------------------------ unit: the 8-bit arithmetic


@pytest.mark.unit
@pytest.mark.parametrize("generation", [g for g in rules.RULE_SETS if g.name in MEASURED],
                         ids=lambda g: g.name)
def test_the_multiply_is_the_measured_one_on_every_pair(generation):
    """M(value, alpha) over all 65536 pairs: one below round(value * alpha / 255) exactly at the pairs the
    sweep measured on that lavapipe, exact everywhere else."""
    value, alpha = np.meshgrid(np.arange(256), np.arange(256), indexing="ij")
    with rules.using(generation):
        product = blend.multiply(value.astype(np.uint8), alpha.astype(np.uint8)).astype(np.int64)
    exact = (2 * value * alpha + 255) // 510  # round(t / 255): t / 255 is never a half
    below = {tuple(p) for p in np.argwhere(product != exact).tolist()}
    assert (product - exact)[product != exact].tolist() == [-1] * len(below)
    assert below == {tuple(p) for p in MEASURED[generation.name]["one_below_exact"]}


@pytest.mark.unit
def test_one_and_zero_factors_and_the_saturating_add():
    source = np.array([[200, 100, 0, 255], [10, 20, 30, 0]], np.uint8)
    stored = np.array([[100, 200, 255, 255], [40, 50, 60, 70]], np.uint8)
    # alpha 255: the source replaces the sample (M(s, 255) = s, M(d, 0) = 0); alpha 0 leaves it.
    np.testing.assert_array_equal(blend.blend(source, stored, "alpha"), [[200, 100, 0, 255], [40, 50, 60, 70]])
    # add: rgb + M(s, a) saturating at 255, alpha kept (ZERO, ONE).
    np.testing.assert_array_equal(blend.blend(source, stored, "add"), [[255, 255, 255, 255], [40, 50, 60, 70]])


@pytest.mark.unit
def test_fragments_of_a_sample_blend_in_primitive_order():
    sample = np.array([3, 1, 3, 3, 1])
    order = np.array([7, 2, 1, 4, 9])
    rounds = blend.in_order(sample, order)
    assert [r.tolist() for r in rounds] == [[1, 2], [4, 3], [0]]


@pytest.mark.unit
def test_transparency_in_the_scene_format_and_the_variant():
    opaque = load_scene(ROOT / "scenes" / "shading_models.toml")
    key = as_prepared(opaque).key
    assert key.order == () and not any(p.blend or p.program.opacity for p in key.pipelines)
    assert "left out: blending and the back-to-front sort (no transparent material)" in explain(key)
    glass = as_prepared(_half_transparent()).key
    assert glass.order == (0,) and [p.blend for p in glass.pipelines] == ["alpha"]
    assert glass.pipelines[0].program.opacity and glass.pipelines[0].program.defines()["HAS_OPACITY"] == "1"
    add = _half_transparent("add", 1.0)
    assert add.materials[0].transparent and as_prepared(add).key.pipelines[0].blend == "add"
    assert not _half_transparent("alpha", 1.0).materials[0].transparent


@pytest.mark.unit
@pytest.mark.parametrize("changes, key, words", [
    ({"opacity": 1.5}, "materials[0].opacity", "must be <= 1"),
    ({"opacity": -0.1}, "materials[0].opacity", "must be >= 0"),
    ({"blend": "multiply"}, "materials[0].blend", "not one of alpha, add"),
    ({"opacity": 0.5, "format": "rgba16f"}, "materials[0].opacity", "needs output.format = \"rgba8\""),
    ({"blend": "add", "format": "rgba32f"}, "materials[0].blend", "needs output.format = \"rgba8\""),
])
def test_bad_transparency_is_refused_with_its_key(changes, key, words):
    changes = dict(changes)
    fmt = changes.pop("format", "rgba8")
    material = "".join(f"{k} = {json.dumps(v)}\n" for k, v in changes.items())
    text = (f'[output]\nwidth = 4\nheight = 4\nformat = "{fmt}"\n[camera]\nprojection = "screen"\n'
            f'[[materials]]\nname = "m"\n{material}[[objects]]\nvertices = [[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]]\n'
            'material = "m"\n')
    with pytest.raises(InputError) as info:
        parse_scene(text, "scene.toml")
    assert info.value.key == key and words in info.value.message, info.value


@pytest.mark.unit
def test_transparent_closed_meshes_keep_their_back_faces():
    scene = load_scene(ROOT / "scenes" / "glass_sphere.toml")
    draws = {d.name: d for d in as_prepared(scene).key.draws}
    assert draws["glass"].cull == "none" and "transparent" in draws["glass"].why
    assert draws["cube"].cull == "back"


# ------------------------------------------------------------------ analytic: worked out on paper


@pytest.mark.analytic
@pytest.mark.parametrize("mode, expected", [
    # UNORM8: source (255, 128, 51, 128) (0.5 * 255 = 127.5 rounds to even 128), stored (51, 102, 153, 255).
    # alpha: rgb M(s, 128) + M(d, 127): 128 + 25, 64 + 51, 26 + 76; alpha 128 + M(255, 127) = 255.
    ("alpha", [153, 115, 102, 255]),
    # add: rgb M(s, 128) + d: 128 + 51, 64 + 102, 26 + 153; alpha kept.
    ("add", [179, 166, 179, 255]),
])
def test_a_half_transparent_quad_over_a_known_background(backend, mode, expected):
    image = backend(_half_transparent(mode))
    assert (image.reshape(-1, 4) == expected).all(), image[0, 0]


# ------------------------------------------------------------------ parity: lavapipe's blend


@pytest.mark.parity
@pytest.mark.parametrize("mode", ["alpha", "add"])
@pytest.mark.parametrize("background", [(0, 0, 0, 1), (128 / 255, 64 / 255, 1, 1), (0.2, 0.9, 0.5, 0.3)])
def test_every_value_and_alpha_pair_blends_as_lavapipe_does(render, background, mode):
    """The 256 x 256 sweep on the driver under test: every stored channel is the reference blend's, and the
    other generations' multiply rounding would differ."""
    image = render(blendsweep.scene(background, mode))
    stored = blendsweep.levels(background)
    ours = blend.exact_multiply()
    np.testing.assert_array_equal(image, blendsweep.expected(stored, mode, ours))
    assert (image != blendsweep.expected(stored, mode, not ours)).any()


def _two_quads(near_first: bool):
    """Two overlapping transparent quads under a perspective camera, in either scene order."""
    b = (SceneBuilder().output(width=16, height=16, background=[0.1, 0.1, 0.1, 1.0])
         .camera(projection="perspective", eye=[0, 0, 4], target=[0, 0, 0], fov_y=40, near=0.5, far=10)
         .material(name="red", diffuse=[0.9, 0.1, 0.1], opacity=0.6)
         .material(name="green", diffuse=[0.1, 0.8, 0.2], opacity=0.45, blend="alpha"))
    square = [[-2, -2, 0], [2, -2, 0], [2, 2, 0], [-2, -2, 0], [2, 2, 0], [-2, 2, 0]]
    near = dict(name="near", vertices=[[x, y, 1.0] for x, y, _ in square], material="green", shading="unlit")
    far = dict(name="far", vertices=[[x, y, -1.0] for x, y, _ in square], material="red", shading="unlit")
    for obj in ([near, far] if near_first else [far, near]):
        b.object(**obj)
    return b.build()


@pytest.mark.parity
def test_transparent_objects_are_drawn_back_to_front_in_either_scene_order(backend):
    from reference import output

    a, b = backend(_two_quads(True)), backend(_two_quads(False))
    np.testing.assert_array_equal(a, b)
    assert as_prepared(_two_quads(True)).key.order == (1, 0)  # far (index 1) first
    # The centre pixel: the far red quad over the background, then the near green one over that.
    colors = output.encode(np.array([[0.9, 0.1, 0.1, 0.6], [0.1, 0.8, 0.2, 0.45], [0.1, 0.1, 0.1, 1.0]],
                                    np.float32), "rgba8")
    red, green, background = colors[:1], colors[1:2], colors[2:]
    expected = blend.blend(green, blend.blend(red, background, "alpha"), "alpha")[0]
    wrong = blend.blend(red, blend.blend(green, background, "alpha"), "alpha")[0]
    assert a[8, 8].tolist() == expected.tolist() and expected.tolist() != wrong.tolist()


@pytest.mark.parity
@pytest.mark.parametrize("samples", [1, 4])
def test_the_glass_sphere_is_equivalent_at_1x_and_4x(vulkan, samples):
    """4x blends each sample, then resolves; the sphere's edge pixels mix blended and unblended samples."""
    scene = load_scene(ROOT / "scenes" / "glass_sphere.toml",
                       overrides={"output.samples": samples, "output.width": 160, "output.height": 120})
    result = compare_scene(scene, vulkan)
    assert result.equivalent and all(s.mismatches == 0 for s in result.stages.values()), result.table()


def _gradient_under_glass(alpha8: int):
    """A screen-space gradient of vertex colors (every level 0-255 in red, green and blue) under a quad of
    opacity alpha8 / 255: the products M(value, alpha8) meet the pairs where the roundings differ."""
    w, h = 256, 8
    ramp = [[0, 0, 0.6], [w, 0, 0.6], [w, h, 0.6], [0, 0, 0.6], [w, h, 0.6], [0, h, 0.6]]
    glass = [[x, y, 0.5] for x, y, _ in ramp]
    colors = [[0, 1, 0.5, 1], [1, 0, 0.5, 1], [1, 0, 0.5, 1], [0, 1, 0.5, 1], [1, 0, 0.5, 1], [0, 1, 0.5, 1]]
    return (SceneBuilder().output(width=w, height=h, background=[0.0, 0.0, 0.0, 1.0])
            .camera(projection="screen")
            .material(name="glass", diffuse=[0.6, 0.9, 0.3], opacity=alpha8 / 255)
            .object(name="ramp", vertices=ramp, colors=colors, shading="unlit")
            .object(name="glass", vertices=glass, colors=colors, shading="unlit", material="glass")
            .build())


@pytest.mark.parity
def test_compare_catches_the_multiply_rounded_the_other_way(vulkan, monkeypatch):
    scene = _gradient_under_glass(229)  # M(152, 229) is 136 on 22.3 / 25.0, exact 137
    assert compare_scene(scene, vulkan).equivalent
    ours = blend.exact_multiply()
    monkeypatch.setattr(blend, "exact_multiply", lambda: not ours)
    result = compare_scene(scene, vulkan)
    assert not result.equivalent and result.stages["color"].count("unknown") > 0, result.table()


@pytest.mark.parity
def test_compare_catches_the_draw_order_reversed(vulkan, monkeypatch):
    from reference import pipeline

    scene = _two_quads(True)
    assert compare_scene(scene, vulkan).equivalent
    back_to_front = pipeline.drawing_order
    monkeypatch.setattr(pipeline, "drawing_order", lambda prepared, draws: back_to_front(prepared, draws)[::-1])
    result = compare_scene(scene, vulkan)
    assert not result.equivalent and result.stages["color"].count("unknown") > 0, result.table()


@pytest.mark.parity
def test_a_moved_camera_sorts_the_transparent_objects_again(vulkan):
    """A per-frame update that turns the view around reverses the order, and the session's recorded frame
    is recorded again in the new order (its image is a fresh render's)."""
    from renderer import api

    prepared = as_prepared(_two_quads(True))
    with api.Session() as session:
        before = session.render(prepared)
        prepared.update(camera={"eye": [0, 0, -4], "target": [0, 0, 0], "up": [0, 1, 0]})
        assert prepared.key.order == (0, 1)  # the near quad of the scene file is now the far one
        moved = session.render(prepared)
    np.testing.assert_array_equal(moved, vulkan.render(prepared.scene).image)
    assert not np.array_equal(moved, before)


@pytest.mark.unit
def test_opacity_and_blend_by_override_and_through_the_builders_toml(tmp_path):
    scene = load_scene(ROOT / "scenes" / "glass_sphere.toml",
                       overrides={"materials.glass.opacity": 0.8, "materials.red.blend": "add"})
    by_name = {m.name: m for m in scene.materials}
    assert by_name["glass"].opacity == 0.8 and by_name["red"].blend == "add" and by_name["red"].transparent
    builder = (SceneBuilder().output(width=4, height=4).camera(projection="screen")
               .material(name="m", opacity=0.25, blend="add").object(vertices=_quad(0.5, 4), material="m"))
    again = parse_scene(builder.to_toml(tmp_path), str(tmp_path / "scene.toml"), base_dir=tmp_path)
    assert (again.materials[0].opacity, again.materials[0].blend) == (0.25, "add")


@pytest.mark.parity
def test_render_outputs_under_a_transparent_object():
    """object_id is the last blended fragment's (the quad in front), depth the opaque one's depth buffer."""
    scene = (SceneBuilder().output(width=8, height=8).camera(projection="screen")
             .material(name="glass", opacity=0.5)
             .object(name="floor", vertices=_quad(0.7), shading="unlit")
             .object(name="glass", vertices=_quad(0.3), material="glass").build())
    from renderer import api

    images = api.render(scene, outputs=("color", "depth", "object_id"), validation=True)
    assert (images["object_id"] == 2).all()
    np.testing.assert_array_equal(images["depth"], np.float32(0.7))
