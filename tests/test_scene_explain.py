"""`renderer render --explain`'s frame line (renderer/scene/variant.py): the frame key as `key=value` words,
with `reversed_z` only when the scene reverses depth; a light beyond float32 refused when the scene is
prepared, naming it (tier: unit)."""

from __future__ import annotations

import pytest

from renderer.scene import parse_scene
from renderer.scene.prepared import prepare_scene
from renderer.scene.variant import explain

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

TEXT = ("[output]\nwidth = 4\nheight = 4\nsamples = 4\n[camera]\nprojection = 'perspective'\neye = [0, 0, 3]\n"
        "target = [0, 0, 0]\nfov_y = 40\nnear = 0.1\nfar = 10\n[render]\nreversed_z = {reversed_z}\n"
        "[[objects]]\nmesh = 'cube'\nshading = 'unlit'\n")


@pytest.mark.parametrize("reversed_z", [False, True])
def test_the_frame_line_names_the_key(reversed_z):
    scene = parse_scene(TEXT.format(reversed_z=str(reversed_z).lower()), "scene.toml")
    first = explain(prepare_scene(scene).key)[0]
    assert first == ("frame: format=rgba8 samples=4 depth_test=True cull=auto precision=fp32"
                     + (" reversed_z" if reversed_z else ""))


def test_a_light_beyond_float32_is_refused_when_prepared_naming_it():
    from renderer.errors import InputError

    text = TEXT.format(reversed_z="false") + "[[lights]]\ntype = 'point'\nposition = [1, 1, 1]\nintensity = 1e39\n"
    with pytest.raises(InputError) as info:
        prepare_scene(parse_scene(text, "scene.toml"))
    assert str(info.value) == ("scene.toml:17: lights[0]: position, color or color * intensity is not finite in "
                               "float32 (beyond +-3.4e38)")
