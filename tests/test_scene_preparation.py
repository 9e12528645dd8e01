"""A scene prepared for drawing (renderer/scene/variant.py, geometry.py, updates.py): `--explain`'s frame line
with `reversed_z` only when the scene reverses depth; a light beyond float32 refused when the scene is
prepared, naming it; flat shading's geometry; a camera update of a screen scene refused (tier: unit)."""

from __future__ import annotations

import numpy as np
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


def test_flat_shading_draws_a_triangle_list_with_each_faces_normal():
    text = TEXT.format(reversed_z="false").replace("shading = 'unlit'", "shading = 'flat'")
    geometry = prepare_scene(parse_scene(text, "scene.toml")).objects[0].geometry
    assert geometry.topology == "triangle_list"
    normals = np.asarray(geometry.normals).reshape(-1, 3, 3)
    assert (normals == normals[:, :1]).all()  # one normal per triangle, at each of its corners


def test_a_camera_update_of_a_screen_scene_is_refused_naming_the_camera():
    from renderer.errors import InputError
    from renderer.scene.updates import updated_scene

    screen = parse_scene("[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = 'screen'\n[[objects]]\n"
                         "vertices = [[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]]\n", "scene.toml")
    with pytest.raises(InputError) as info:
        updated_scene(screen, camera={"eye": [0, 0, 1]})
    assert str(info.value).endswith("camera: the screen projection applies no camera transform")


@pytest.mark.parametrize("outputs", [("depth",), ("depth", "normal", "object_id")])
def test_the_outputs_line_names_each_attachment_beside_the_color(outputs):
    """`--explain` (docs/cli.md): the variant key; with --depth, --normals or --ids, the attachments they add."""
    scene = parse_scene(TEXT.format(reversed_z="false"), "scene.toml")
    lines = explain(prepare_scene(scene, outputs=outputs).key)
    assert lines[1] == f"outputs: {', '.join(outputs)} (an attachment each, beside the color)"
    assert not any(line.startswith("outputs:") for line in explain(prepare_scene(scene).key))


VIEW = ("[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = 'perspective'\nfov_y = 40\nnear = 0.1\nfar = 10\n"
        "view_from_world = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, -3], [0, 0, 0, 1]]\n"
        "[[objects]]\nname = 'box'\nmesh = 'cube'\nshading = 'unlit'\n")
MATRIX = "must be a 4x4 matrix of numbers (a numpy array or 4 rows of 4), not "


@pytest.mark.parametrize("update, key, message", [
    ({"camera": np.eye(3)}, "camera", MATRIX + "a float64 array of shape (3, 3)"),
    ({"camera": "eye"}, "camera", MATRIX + "a <U3 array of shape ()"),
    ({"camera": [[1, 0], [0, 1, 0]]}, "camera", MATRIX + "list"),
    ({"camera": {"eye": [0, 0, 5]}}, "camera", "this camera was given as view_from_world: give both eye and target"),
    ({"camera": {"target": [0, 0, 1]}}, "camera",
     "this camera was given as view_from_world: give both eye and target"),
    ({"poses": {"box": np.eye(3)}}, "poses['box']", MATRIX + "a float64 array of shape (3, 3)"),
    ({"poses": {0: np.full((4, 4), True)}}, "poses[0]", MATRIX + "a bool array of shape (4, 4)"),
])
def test_a_refused_update_names_its_argument_and_says_what_it_takes(update, key, message):
    """docs/api.md: update()'s arguments are checked, with errors at the caller's line naming the argument: a
    camera or pose that is no 4x4 matrix of numbers, and a camera given as view_from_world moved by eye or
    target alone (eye/target/up would be made up), each refused whole."""
    from renderer.errors import InputError
    from renderer.scene.updates import updated_scene

    with pytest.raises(InputError) as info:
        updated_scene(parse_scene(VIEW, "scene.toml"), **update)
    assert (info.value.key, info.value.message) == (key, message)
    assert info.value.file.endswith("test_scene_preparation.py")
