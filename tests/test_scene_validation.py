"""Scene loading: every kind of bad input is one InputError naming file, line and key (tier: unit)."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from renderer.errors import InputError
from renderer.scene import load_scene, parse_scene

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

BASE = """\
[output]
width = 64
height = 48

[camera]
projection = "perspective"
eye = [0, 0, 3]
target = [0, 0, 0]
fov_y = 45
near = 0.1
far = 10

[[lights]]
type = "point"
position = [1, 1, 1]

[[materials]]
name = "m"

[[objects]]
mesh = "sphere"
material = "m"
"""


def error_of(text: str, **kwargs) -> InputError:
    with pytest.raises(InputError) as info:
        parse_scene(textwrap.dedent(text), "scene.toml", **kwargs)
    return info.value


def test_base_scene_is_valid():
    scene = parse_scene(BASE, "scene.toml")
    assert scene.output.width == 64 and scene.objects[0].material.name == "m"


@pytest.mark.parametrize("old, new, line, key, words", [
    ("width = 64", "width = \"64\"", 2, "output.width", "must be an integer"),
    ("width = 64", "width = 0", 2, "output.width", ">= 1"),
    ("width = 64", "width = 20000", 2, "output.width", "<= 16384"),
    ("height = 48", "hieght = 48", 3, "output.hieght", "did you mean 'height'"),
    ("fov_y = 45", "fov_y = 180", 9, "camera.fov_y", "< 180"),
    ("fov_y = 45", "fov_y = nan", 9, "camera.fov_y", "finite"),
    ("near = 0.1", "near = -1", 10, "camera.near", "> 0"),
    ("far = 10", "far = 0.05", 11, "camera.far", "> 0.1"),
    ("eye = [0, 0, 3]", "eye = [0, 0]", 7, "camera.eye", "array of 3"),
    ("eye = [0, 0, 3]", "eye = [0, inf, 3]", 7, "camera.eye[1]", "finite"),
    ("eye = [0, 0, 3]", "eye = [0, 0, 0]", 8, "camera.target", "coincide"),
    ("position = [1, 1, 1]", "position = [1, nan, 1]", 15, "lights[0].position[1]", "finite"),
    ('type = "point"', 'type = "spot"', 14, "lights[0].type", "not one of"),
    ('name = "m"', 'name = "m"\nshininess = -1', 19, "materials[0].shininess", ">= 0"),
    ('mesh = "sphere"', 'mesh = "sphre"', 21, "objects[0].mesh", "did you mean 'sphere'"),
    ('mesh = "sphere"', 'mesh = "missing.obj"', 21, "objects[0].mesh", "not found"),
    ('mesh = "sphere"', 'mesh = "sphere"\nsubdivisions = 2', 22, "objects[0].subdivisions", ">= 3"),
    ('mesh = "sphere"', 'mesh = "sphere"\nsize = 2', 22, "objects[0].size",
     "not a parameter of the built-in sphere (its parameters: radius, subdivisions)"),
    ('material = "m"', 'material = "gold"', 22, "objects[0].material", "unknown material 'gold'"),
    ('material = "m"', 'material = "m"\nshading = "phong2"', 23, "objects[0].shading", "not one of"),
    ('material = "m"', 'material = "m"\ntransform = [{spin = 3}]', 23, "objects[0].transform[0].spin",
     "unknown transform step"),
    ('material = "m"', 'material = "m"\ntransform = [{scale = 0}]', 23, "objects[0].transform[0].scale",
     "zero scale"),
    ('material = "m"', 'material = "m"\ntransform = [\n  {translate = [1, 2, 3]},\n'
     '  {rotate = {axis = [0, 0, 0], degrees = 3}},\n]', 25, "objects[0].transform[1].rotate.axis", "non-zero"),
])
def test_errors_name_file_line_and_key(old, new, line, key, words):
    assert old in BASE
    err = error_of(BASE.replace(old, new, 1))
    assert (err.file, err.line, err.key) == ("scene.toml", line, key), str(err)
    assert words in err.message
    assert str(err).startswith(f"scene.toml:{line}: {key}: ")


def test_malformed_toml_reports_the_line():
    err = error_of(BASE.replace("height = 48", "height = = 48"))
    assert err.line == 3 and "malformed TOML" in err.message


def test_unknown_table_and_missing_required():
    assert error_of(BASE + "\n[render2]\ncull = 'back'\n").key == "render2"
    err = error_of(BASE.replace("width = 64\n", ""))
    assert err.key == "output.width" and "missing" in err.message
    # The unknown key is reported first, with the known key it misspells (the missing [output] would be next).
    misspelled = error_of(BASE.replace("[output]", "[outptu]"))
    assert misspelled.key == "outptu" and misspelled.message == "unknown key (did you mean 'output'?)"


def test_too_many_lights():
    lights = "".join("\n[[lights]]\ntype = 'directional'\ndirection = [0, -1, 0]\n" for _ in range(16))
    err = error_of(BASE + lights)
    assert "at most 16" in err.message and err.key == "lights[16]"


def test_raw_geometry_errors():
    screen = "[output]\nwidth = 8\nheight = 8\n[camera]\nprojection = 'screen'\n[[objects]]\n"
    err = error_of(screen + "vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\nindices = [0, 1, 3]\n")
    assert err.key == "objects[0].indices[2]" and "out of range" in err.message and err.line == 8
    err = error_of(screen + "vertices = [[0, 0, 0], [1, 0, 0]]\n")
    assert "multiple of 3" in err.message
    err = error_of(screen + "vertices = [[0, 0, 0], [1, 0, nan], [0, 1, 0]]\n")
    assert err.key == "objects[0].vertices[1][2]" and "finite" in err.message
    err = error_of(screen + "vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\ncolors = [[1, 0, 0]]\n")
    assert "1 colors for 3 vertices" in err.message
    err = error_of(screen + "vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\nshading = 'phong'\n")
    assert err.key == "objects[0].shading" and "unlit" in err.message
    err = error_of(screen + "vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\ntopology = 'quads'\n")
    assert err.key == "objects[0].topology"
    err = error_of(screen.replace("'screen'", "'screen'\neye = [0, 0, 1]") + "vertices = [[0, 0, 0]]\n")
    assert err.key == "camera.eye"


def test_lit_lines_need_normals():
    err = error_of(BASE.replace('mesh = "sphere"', 'vertices = [[0, 0, 0], [1, 0, 0]]\ntopology = "line_list"'))
    assert err.key == "objects[0].shading" and "normals" in err.message


def test_precision_choices():
    for precision in ("fp16", "fp32", "fp64"):
        assert parse_scene(BASE + f"\n[render]\nprecision = '{precision}'\n").render.precision == precision
    err = error_of(BASE + "\n[render]\nprecision = 'fp128'\n")
    assert err.key == "render.precision" and "fp16, fp32, fp64" in err.message


def test_impossible_image_size():
    err = error_of(BASE.replace("width = 64", "width = 16384").replace("height = 48", "height = 16384")
                   .replace("[output]", "[output]\nformat = 'rgba32f'\nsamples = 4"))
    assert err.key == "output.width" and "GiB" in err.message


def test_mesh_file_errors(tmp_path):
    (tmp_path / "empty.obj").write_text("# nothing\n")
    (tmp_path / "nan.obj").write_text("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "bad.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 99\n")
    for name, words in (("empty.obj", "no triangles"), ("nan.obj", "NaN"), ("bad.ply", "")):
        scene = tmp_path / "s.toml"
        scene.write_text(BASE.replace('mesh = "sphere"', f'mesh = "{name}"'))
        with pytest.raises(InputError) as info:
            load_scene(scene)
        err = info.value
        assert (err.line, err.key) == (21, "objects[0].mesh") and words in err.message, str(err)


def test_mesh_file_is_loaded_relative_to_the_scene(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    scene = tmp_path / "s.toml"
    scene.write_text(BASE.replace('mesh = "sphere"', 'mesh = "meshes/tri.obj"'))
    mesh = load_scene(scene).objects[0].mesh
    assert mesh.positions.shape == (3, 3) and list(mesh.indices) == [0, 1, 2]


def test_missing_scene_file(tmp_path):
    with pytest.raises(InputError) as info:
        load_scene(tmp_path / "nope.toml")
    assert "not found" in str(info.value)


def test_transform_list_order_first_entry_acts_first():
    scene = parse_scene(BASE.replace('material = "m"', 'material = "m"\n'
                        'transform = [{scale = 2}, {translate = [1, 0, 0]}]'), "s.toml")
    m = scene.objects[0].world_from_object
    assert m @ np.array([1.0, 0, 0, 1]) == pytest.approx([3.0, 0, 0, 1])


def test_overrides_are_validated_and_attributed_to_the_command_line():
    scene = parse_scene(BASE, "s.toml", overrides={"materials.0.shininess": 64.0, "camera.fov_y": 30})
    assert scene.materials[0].shininess == 64.0 and scene.camera.fov_y == 30
    with pytest.raises(InputError) as info:
        parse_scene(BASE, "s.toml", overrides={"camera.fov_y": "wide"})
    assert info.value.file == "command line" and info.value.key == "camera.fov_y"
    with pytest.raises(InputError):
        parse_scene(BASE, "s.toml", overrides={"materials.3.shininess": 1.0})


def test_mesh_formats_obj_ply_stl(tmp_path):
    import trimesh

    from renderer.scene.meshes import load_mesh_file

    box = trimesh.creation.box()
    box.export(tmp_path / "box.ply")
    box.export(tmp_path / "box.stl")
    for name in ("box.ply", "box.stl"):
        mesh = load_mesh_file(tmp_path / name)
        assert len(mesh.indices) == 36 and mesh.positions.shape[1] == 3
        p = mesh.positions[mesh.indices.reshape(-1, 3)]
        assert np.abs(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])).sum() > 0
    (tmp_path / "n.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0.6 0.8\nvn 0 0 1\nvn 0 0 1\n"
                                    "f 1//1 2//2 3//3\n")
    mesh = load_mesh_file(tmp_path / "n.obj")
    assert mesh.normals is not None and mesh.normals[0] == pytest.approx([0, 0.6, 0.8])


def test_reversed_z_rules():
    assert parse_scene(BASE + "\n[render]\nreversed_z = true\n").render.reversed_z
    err = error_of(BASE + "\n[render]\nreversed_z = true\ndepth_test = false\n")
    assert err.key == "render.reversed_z" and "depth_test" in err.message
    screen = "[output]\nwidth = 8\nheight = 8\n[camera]\nprojection = 'screen'\n[render]\nreversed_z = true\n"
    assert error_of(screen).key == "render.reversed_z"
    # The projection really flips: the near plane maps to depth 1, the far plane to 0.
    scene = parse_scene(BASE + "\n[render]\nreversed_z = true\n")
    near, far = scene.clip_from_world() @ [0, 0, 3 - 0.1, 1], scene.clip_from_world() @ [0, 0, 3 - 10, 1]
    assert near[2] / near[3] == pytest.approx(1.0) and far[2] / far[3] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("indices, key, said", [
    ("[0, 1, 1.5]", "objects[0].indices[2]", "must be an integer, not a number"),
    ("[0, 1, true]", "objects[0].indices[2]", "must be an integer, not a boolean"),
    ("[[0, 1, 2], [0, 1, 9]]", "objects[0].indices[1][2]", "index 9 is out of range for 3 vertices"),
    ("[[0, 1]]", "objects[0].indices[0]", "a row of triangle_list indices holds 3 integers, not 2"),
])
def test_a_bad_index_is_named_by_its_place(indices, key, said):
    text = ("[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = 'screen'\n[[objects]]\n"
            f"vertices = [[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]]\nindices = {indices}\n")
    with pytest.raises(InputError) as info:
        parse_scene(text, "scene.toml")
    assert str(info.value) == f"scene.toml:8: {key}: {said}"


@pytest.mark.parametrize("up, said", [("[0, 1]", "camera.up: must be an array of 3 numbers"),
                                      ("5", "camera.up: must be an array of 3 numbers"),
                                      ('[0, "a", 0]', "camera.up[1]: must be a number, not a string")])
def test_a_bad_up_vector_is_named(up, said):
    text = ("[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = 'perspective'\neye = [0, 0, 3]\n"
            f"target = [0, 0, 0]\nup = {up}\nfov_y = 40\nnear = 0.1\nfar = 10\n[[objects]]\nmesh = 'cube'\n")
    with pytest.raises(InputError) as info:
        parse_scene(text, "scene.toml")
    assert str(info.value) == f"scene.toml:8: {said}"


@pytest.mark.parametrize("length, shown", [(64, "k" * 64), (65, "k" * 40 + "...(65 characters)")])
def test_an_unknown_key_is_echoed_whole_up_to_64_characters(length, shown):
    text = ("[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = 'screen'\n[[objects]]\n"
            "vertices = [[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]]\n" + "k" * length + " = 1\n")
    with pytest.raises(InputError) as info:
        parse_scene(text, "scene.toml")
    assert str(info.value) == f"scene.toml:8: objects[0].{shown}: unknown key"


def test_an_include_folder_that_is_not_there_is_named():
    text = ("[shaders]\ninclude = ['nope']\n[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = 'screen'\n"
            "[[objects]]\nvertices = [[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]]\n")
    with pytest.raises(InputError) as info:
        parse_scene(text, "scene.toml")
    assert str(info.value) == "scene.toml:2: shaders.include[0]: not a directory: nope"


@pytest.mark.parametrize("step", ["translate", "rotate", "scale", "matrix"])
def test_a_misspelled_transform_step_names_the_step_it_misspells(step):
    typo = step[:-1]
    text = ("[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = 'perspective'\neye = [0, 0, 3]\n"
            f"target = [0, 0, 0]\nfov_y = 40\nnear = 0.1\nfar = 10\n[[objects]]\nmesh = 'cube'\n"
            f"transform = [{{ {typo} = 1 }}]\n")
    with pytest.raises(InputError) as info:
        parse_scene(text, "scene.toml")
    assert str(info.value) == (f"scene.toml:13: objects[0].transform[0].{typo}: unknown transform step '{typo}' "
                               f"(did you mean '{step}'?)")
