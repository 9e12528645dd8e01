"""Parity: the exactness rules of docs/exactness.md, each on scenes generated over the space it covers.

Every test renders generated scenes on lavapipe and with the reference and demands `renderer compare`'s
verdict equivalent with 0 mismatches in every stage. The scenes write rgba32f where a rule is about the
last bit of a shader result (an 8-bit image would hide most one-ulp differences). Removing a rule from the
reference makes its test fail (measured for each).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from renderer.equivalence import compare_scene
from renderer.scene import parse_scene

pytestmark = pytest.mark.parity  # the test tier (tests/conftest.py: every test has one)

MODELS = ("gouraud", "phong", "blinn", "flat")


def _vector(rng, low=-1.0, high=1.0):
    return "[" + ", ".join(f"{v:.6g}" for v in rng.uniform(low, high, 3)) + "]"


def _lights(rng, count: int) -> str:
    out = []
    for _ in range(count):
        color = _vector(rng, 0.2, 1.0)
        intensity = f"{rng.uniform(0.2, 1.5):.5g}"
        if rng.random() < 0.5:
            direction = _vector(rng)
            out.append(f'[[lights]]\ntype = "directional"\ndirection = {direction}\ncolor = {color}\n'
                       f"intensity = {intensity}\n")
        else:
            position = _vector(rng, -3.0, 3.0)
            attenuation = "inverse_square" if rng.random() < 0.5 else "none"
            out.append(f'[[lights]]\ntype = "point"\nposition = {position}\ncolor = {color}\n'
                       f'intensity = {intensity}\nattenuation = "{attenuation}"\n')
    return "\n".join(out)


def scene_text(rng, *, lights: int, models, width=160, height=120, fmt="rgba32f", samples=1,
               shininess=None, specular=None, mesh="sphere", spacing=1.3) -> str:
    """A scene of `models` side by side, one object each, lit by `lights` random lights; each object a
    little nearer the eye than the one before, so with `spacing` below 1.2 each later one hides part of
    the earlier."""
    ambient = _vector(rng, 0.0, 0.2)
    specular = _vector(rng, 0.0, 0.8) if specular is None else specular
    shininess = f"{rng.uniform(1, 80):.4g}" if shininess is None else shininess
    text = [f'[output]\nwidth = {width}\nheight = {height}\nformat = "{fmt}"\nsamples = {samples}\n',
            '[camera]\nprojection = "perspective"\neye = [0, 1, 4]\ntarget = [0, 0, 0]\nfov_y = 45\n'
            'near = 0.5\nfar = 20\n', _lights(rng, lights),
            f'[[materials]]\nname = "m"\nambient = {ambient}\ndiffuse = {_vector(rng, 0.1, 0.9)}\n'
            f"specular = {specular}\nshininess = {shininess}\n"]
    for k, model in enumerate(models):
        x = spacing * (k - (len(models) - 1) / 2)
        text.append(f'[[objects]]\nmesh = "{mesh}"\nsubdivisions = 16\nmaterial = "m"\nshading = "{model}"\n'
                    f"transform = [{{scale = 0.6}}, {{translate = [{x:.3f}, 0, {0.2 * k:.3f}]}}]\n")
    return "\n".join(text)


def assert_exact(result):
    stages = {name: (stage.mismatches, stage.max_ulp) for name, stage in result.stages.items() if stage.mismatches}
    assert result.equivalent and not stages, stages


@pytest.mark.parametrize("lights", [1, 2, 3, 4, 6, 16])
@pytest.mark.parametrize("model", MODELS)
def test_light_sum_order(vulkan, model, lights):
    """docs/exactness.md "Light sum order": with two lights the ambient joins the first light's term."""
    rng = np.random.default_rng([lights, MODELS.index(model)])
    assert_exact(compare_scene(parse_scene(scene_text(rng, lights=lights, models=(model,))), vulkan))


@pytest.mark.parametrize("samples", [1, 4])
@pytest.mark.parametrize("seed", range(4))
def test_mixed_models_in_one_scene(vulkan, seed, samples):
    """docs/exactness.md "Varyings of mixed programs": every model, unlit too, overlapping in random order."""
    rng = np.random.default_rng([seed, samples, 7])
    models = tuple(rng.permutation(MODELS + ("unlit",)))
    text = scene_text(rng, lights=int(rng.integers(1, 4)), models=models, spacing=0.7, samples=samples)
    assert_exact(compare_scene(parse_scene(text), vulkan))


def line_scene_text(rng, *, topology: str, reversed_z: bool, samples: int) -> str:
    """Random lines around a camera whose near plane cuts through them, many with an end outside the frame:
    lines clipped in z whose other end lies outside x/y only."""
    count = 40
    vertices = rng.uniform(-3.0, 3.0, (count, 3)) * np.array([1.0, 1.0, 1.3])
    normals = rng.uniform(-1.0, 1.0, (count, 3))
    rows = ", ".join("[" + ", ".join(f"{v:.4f}" for v in row) + "]" for row in vertices)
    normal_rows = ", ".join("[" + ", ".join(f"{v:.4f}" for v in row) + "]" for row in normals)
    if rng.random() < 0.5:
        camera = 'projection = "perspective"\nfov_y = 50\n'
    else:
        camera = 'projection = "orthographic"\nleft = -1.5\nright = 1.5\nbottom = -1.2\ntop = 1.2\n'
    return (f'[output]\nwidth = {int(rng.integers(8, 96))}\nheight = {int(rng.integers(8, 96))}\n'
            f'format = "rgba32f"\nsamples = {samples}\n'
            f'[camera]\n{camera}eye = {_vector(rng, -0.5, 0.5)}\ntarget = [0, 0, -3]\nnear = 1.0\nfar = 6.0\n'
            f"[render]\nreversed_z = {'true' if reversed_z else 'false'}\n"
            f"{_lights(rng, 1)}\n"
            f'[[objects]]\nvertices = [{rows}]\nnormals = [{normal_rows}]\ntopology = "{topology}"\n'
            f'shading = "{rng.choice(["phong", "gouraud"])}"\n')


@pytest.mark.parametrize("reversed_z", [False, True])
@pytest.mark.parametrize("topology", ["line_list", "line_strip"])
@pytest.mark.parametrize("seed", range(6))
def test_line_ends_the_clipper_rewrites(vulkan, seed, topology, reversed_z):
    """docs/exactness.md "Line ends the clipper rewrites": lines clipped in z, an end outside x/y only."""
    rng = np.random.default_rng([seed, reversed_z, len(topology), 11])
    text = line_scene_text(rng, topology=topology, reversed_z=reversed_z, samples=int(rng.choice([1, 4])))
    assert_exact(compare_scene(parse_scene(text), vulkan))


@pytest.mark.parametrize("seed", range(3))
def test_two_products_plus_a_term(vulkan, seed, monkeypatch):
    """docs/exactness.md "Two products plus a term": a twin that follows the rule is exact; one that
    computes x1*y1 + x2*y2 + g as written is not."""
    from reference import shaders

    rng = np.random.default_rng([seed, 13])
    shader_dir = Path(__file__).resolve().parent / "shaders"
    text = scene_text(rng, lights=1, models=("gouraud",))
    text = text.replace('shading = "gouraud"\n', f'shading = "gouraud"\nvertex = "{shader_dir / "two_products.vert"}"\n'
                        f'twin = "{shader_dir / "two_products_twin.py"}"\n')
    text = text.replace("subdivisions = 16", f"subdivisions = {int(rng.integers(12, 40))}")
    assert_exact(compare_scene(parse_scene(text), vulkan))
    twin = shaders.twin_module(shader_dir / "two_products_twin.py")
    monkeypatch.setattr(twin, "MUTATION", "as written")
    result = compare_scene(parse_scene(text), vulkan)
    assert not result.equivalent and result.stages["vertex"].causes["unknown"].elements > 0


@pytest.mark.parametrize("shininess", [0, 0.25, 1, 3.7, 16, 17.3, 64, 100.25, 1000, 1e5])
def test_specular_power_at_any_shininess(vulkan, shininess):
    """reference/gallivm.py's pow (lavapipe's exp2/log2 polynomials) at shininess 0, below 1, non-integer,
    powers of two and large, with 1 to 3 lights, every lit model in one scene."""
    rng = np.random.default_rng([int(shininess * 100), 17])
    text = scene_text(rng, lights=int(rng.integers(1, 4)), models=MODELS, spacing=0.7, shininess=shininess,
                      specular="[0.8, 0.7, 0.6]")
    assert_exact(compare_scene(parse_scene(text), vulkan))


@pytest.mark.parametrize("model", ["phong", "blinn", "gouraud", "unlit"])  # flat needs the built-in vertex stage
def test_wobble_twin_under_every_builtin_fragment_stage(vulkan, model):
    """The shipped wobble twin hands on every varying wobble.vert writes, vertex_color too (read by the
    Gouraud and unlit fragment stages)."""
    from renderer.scene import load_scene

    scene = load_scene(Path(__file__).resolve().parent.parent / "scenes" / "wobble.toml",
                       {"output.width": 96, "output.height": 64, "objects.0.shading": model})
    assert_exact(compare_scene(scene, vulkan))
