"""SceneBuilder's documented contract (docs/api.md), beyond what test_api.py checks (tier: unit): numpy arrays
are taken wherever the format takes an array, in every table, and build the same scene as the lists; reversed_z's
clip transform; a face-coloured mesh whose faces are not triangles refused with its shape; float and integer
texels; a diffuse_map on lines refused at the material."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from renderer.errors import InputError
from renderer.scene.builder import SceneBuilder

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)


def _scene(array):
    b = SceneBuilder()
    b.output(width=8, height=8, background=array([0.0, 0.0, 0.0, 1.0]))
    b.camera(projection="perspective", eye=array([0.0, 0.0, 4.0]), target=array([0.0, 0.0, 0.0]), fov_y=40,
             near=0.5, far=10)
    b.light(type="point", position=array([2.0, 3.0, 4.0]), color=array([1.0, 0.9, 0.8]))
    b.texture(name="c", procedural="checker", size=array([4, 4]), squares=np.int64(2),
              colors=array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]))
    b.material(name="m", diffuse=array([0.5, 0.5, 0.5]), diffuse_map="c")
    b.object(mesh="plane", material="m", transform=[{"translate": array([0.0, 0.5, 0.0])}])
    return b.build()


def test_numpy_arrays_build_the_scene_lists_build():
    listed, arrays = _scene(list), _scene(np.array)
    assert arrays.output == listed.output and arrays.lights == listed.lights
    assert np.array_equal(arrays.objects[0].world_from_object, listed.objects[0].world_from_object)
    a, b = arrays.objects[0].material, listed.objects[0].material
    assert (a.diffuse, a.diffuse_map.name, a.diffuse_map.size) == (b.diffuse, "c", (4, 4))
    assert np.array_equal(a.diffuse_map.texels, b.diffuse_map.texels)


def test_reversed_z_maps_each_depth_to_one_minus_it_and_leaves_x_y_w():
    # docs/scene-format.md: reversed_z = true writes depth 1 - z (near at 1); x, y and w are those of the
    # normal projection, for a perspective and an orthographic camera.
    for camera in ({"projection": "perspective", "fov_y": 50, "near": 0.5, "far": 20},
                   {"projection": "orthographic", "left": -2, "right": 3, "bottom": -1, "top": 2, "near": 0.5,
                    "far": 20}):
        def clip(reversed_z, camera=camera):
            b = SceneBuilder().output(width=16, height=12).settings(reversed_z=reversed_z)
            b.camera(eye=[1, 2, 5], target=[0, 0, 0], **camera).object(mesh="cube")
            return b.build().clip_from_world()

        normal, reversed_ = clip(False), clip(True)
        assert np.array_equal(reversed_[[0, 1, 3]], normal[[0, 1, 3]])
        np.testing.assert_allclose(reversed_[2], normal[3] - normal[2], rtol=1e-12, atol=1e-15)


def test_a_face_coloured_mesh_without_triangles_is_refused_with_its_shape():
    import types

    for faces in (np.zeros((2, 4), np.int64), np.zeros(6, np.int64)):
        mesh = types.SimpleNamespace(vertices=np.zeros((4, 3)), faces=faces,
                                     visual=types.SimpleNamespace(kind="face", face_colors=np.zeros((2, 4))))
        with pytest.raises(InputError, match=rf"objects\[0\]\.mesh: the trimesh's faces must be \(F, 3\), not of "
                                             rf"shape {re.escape(str(faces.shape))}$"):
            SceneBuilder().object(mesh=mesh)


def test_float_texels_are_the_nearest_bytes_and_integers_are_kept():
    # docs/api.md: texels are integers 0-255 or floats 0-1.
    values = np.array([0.0, 0.2, 0.6, 1 / 255, 0.999, 1.0])
    floats = np.stack([values, values, values], axis=-1)[None]  # (1, 6, 3)
    b = SceneBuilder().output(width=4, height=4).camera(projection="screen")
    b.texture(name="f", texels=floats).texture(name="i", texels=np.full((1, 2, 4), 7, np.int64))
    b.material(name="mf", diffuse_map="f").material(name="mi", diffuse_map="i")
    for name in ("mf", "mi"):
        b.object(vertices=[[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]], texcoords=[[0, 0], [1, 0], [0, 1]], material=name)
    f, i = (o.material.diffuse_map.texels for o in b.build().objects)
    assert f[0, :, 0].tolist() == [0, 51, 153, 1, 255, 255] and (f[..., 3] == 255).all()
    assert i.tolist() == [[[7, 7, 7, 7], [7, 7, 7, 7]]]


def test_a_diffuse_map_on_lines_is_refused_at_the_material():
    b = SceneBuilder().output(width=4, height=4).camera(projection="screen")
    b.texture(name="t", procedural="checker").material(name="m", diffuse_map="t")
    b.object(vertices=[[0, 0, 0.5], [4, 0, 0.5]], texcoords=[[0, 0], [1, 0]], topology="line_list", material="m")
    with pytest.raises(InputError, match=r"objects\[0\]\.material: a diffuse_map needs triangles, not line_list$"):
        b.build()


def test_every_transform_step_of_the_format_is_taken():
    # docs/scene-format.md's transform steps, applied in list order (the first acts first on the vertices).
    b = SceneBuilder().output(width=4, height=4)
    b.camera(projection="perspective", eye=[0, 0, 4], target=[0, 0, 0], fov_y=40, near=0.5, far=10)
    b.object(mesh="cube",
             transform=[{"scale": 2}, {"rotate": {"axis": [0, 0, 1], "degrees": 90}}, {"rotate": [[0, 0, 1], -90]},
                        {"scale": [1, 3, 1]}, {"translate": [1, 2, 3]},
                        {"matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}])
    expected = np.array([[2.0, 0, 0, 1], [0, 6, 0, 2], [0, 0, 2, 3], [0, 0, 0, 1]])
    assert np.array_equal(b.build().objects[0].world_from_object, expected)


def test_to_toml_writes_the_tables_then_the_arrays_of_tables_whatever_the_call_order():
    import re as _re

    from renderer.scene import parse_scene

    b = SceneBuilder().object(mesh="cube", material="m").material(name="m", diffuse=[0.5, 0.5, 0.5])
    b.texture(name="t", procedural="checker").light(type="point", position=[1.0, 2.0, 3.0])
    b.settings(cull="none").camera(projection="perspective", eye=[0, 0, 4], target=[0, 0, 0], fov_y=40, near=0.5,
                                   far=10).output(width=8, height=8)
    text = b.to_toml()
    headers = _re.findall(r"^(\[\[?)([a-z]+)\]", text, _re.M)
    tables = [name for bracket, name in headers if bracket == "["]
    arrays = [name for bracket, name in headers if bracket == "[["]
    assert tables == ["output", "camera", "render"] and set(arrays) == {"lights", "materials", "objects", "textures"}
    assert max(i for i, h in enumerate(headers) if h[0] == "[") < min(i for i, h in enumerate(headers) if h[0] == "[[")
    assert parse_scene(text, "built.toml").objects[0].material.diffuse == (0.5, 0.5, 0.5)


@pytest.mark.parametrize("saved_in", [None, "base", "sibling", "nested"])
def test_to_toml_writes_paths_relative_to_the_folder_it_is_saved_in(tmp_path, monkeypatch, saved_in):
    """docs/api.md: paths to meshes, shaders, twins and include folders are written relative to `directory`
    (default `base_dir`), so the text saved there loads the same files, from any working directory."""
    from renderer.scene import load_scene

    project = tmp_path / "project"
    (project / "meshes").mkdir(parents=True)
    (project / "glsl" / "lib").mkdir(parents=True)
    (project / "meshes" / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (project / "glsl" / "lib" / "tint.glsl").write_text("vec3 tint() { return vec3(0.5); }\n")
    (project / "glsl" / "tint.frag").write_text('#include "tint.glsl"\n'
                                                'void main() { out_color = vec4(tint(), 1.0); }\n')
    elsewhere = tmp_path / "x" / "y" / "z"  # at another depth than the project: no relative path fits both
    elsewhere.mkdir(parents=True)
    monkeypatch.chdir(elsewhere)  # neither the builder's base_dir nor the folder the file is saved in
    b = SceneBuilder(base_dir=project)
    b.output(width=8, height=8).camera(projection="perspective", eye=[0, 0, 4], target=[0, 0, 0], fov_y=40,
                                      near=0.5, far=10)
    b.shaders(include=["glsl/lib"])
    b.object(mesh="meshes/tri.obj", fragment="glsl/tint.frag")
    folder = {None: project, "base": project, "sibling": tmp_path / "out", "nested": project / "a" / "b"}[saved_in]
    folder.mkdir(parents=True, exist_ok=True)
    text = b.to_toml(None if saved_in is None else folder)
    (folder / "scene.toml").write_text(text)
    loaded = load_scene(folder / "scene.toml")
    built = b.build()
    assert loaded.objects[0].mesh.source.resolve() == (project / "meshes" / "tri.obj").resolve() == \
        built.objects[0].mesh.source.resolve()
    assert loaded.objects[0].shader.fragment.resolve() == (project / "glsl" / "tint.frag").resolve()
    assert [d.resolve() for d in loaded.include_dirs] == [(project / "glsl" / "lib").resolve()]


_NARROW = {"vertices": [[0, 0], [1, 1], [1, 0]], "normals": [[0, 0], [1, 1], [1, 0]],
           "colors": [[0, 0], [1, 1], [1, 0]], "indices": [[0, 1], [1, 2]], "texcoords": [[0, 0, 0]] * 3}


@pytest.mark.parametrize("key, form, where, message", [
    ("vertices", list, "[0]", "must be an array of 3 numbers"),
    ("normals", list, "[0]", "must be an array of 3 numbers"),
    ("colors", list, "[0]", "must be an array of 3 or 4 numbers"),
    ("indices", list, "[0]", "a row of triangle_list indices holds 3 integers, not 2"),
    ("texcoords", list, "[0]", "must be an array of 2 numbers"),
    ("vertices", np.array, "", "must be a non-empty (N, 3) array, not of shape (3, 2)"),
    ("normals", np.array, "", "must be a non-empty (N, 3) array, not of shape (3, 2)"),
    ("colors", np.array, "", "must be a non-empty (N, 3 or 4) array, not of shape (3, 2)"),
    ("indices", np.array, "", "must be a (K,) or (F, 3) array, not of shape (2, 2)"),
    ("texcoords", np.array, "[0]", "must be an array of 2 numbers"),
])
def test_a_raw_array_of_the_wrong_width_is_refused_at_its_key(key, form, where, message):
    """Lists are checked row by row (the row named), numpy arrays whole (their shape named)."""
    arrays = {"vertices": form([[0, 0, 0], [1, 0, 0], [0, 1, 0]]), key: form(_NARROW[key])}
    builder = SceneBuilder()
    builder.output(width=4, height=4)
    builder.camera(projection="screen")
    with pytest.raises(InputError) as refused:
        builder.object(**arrays)
        builder.build()
    assert (refused.value.key, refused.value.message) == (f"objects[0].{key}{where}", message)


def test_a_trimesh_scene_and_a_textured_trimesh_are_refused_saying_what_to_pass():
    """docs/api.md: a trimesh.Scene or a textured mesh is refused (to_color() makes vertex colors), at its key."""
    import trimesh
    from PIL import Image

    box = trimesh.creation.box()
    textured = trimesh.creation.box()
    textured.visual = trimesh.visual.TextureVisuals(uv=np.zeros((len(textured.vertices), 2)),
                                                    image=Image.new("RGB", (2, 2)))
    for mesh, message in [
            (trimesh.Scene([box]), "must be one trimesh.Trimesh (for a trimesh.Scene: scene.dump(concatenate=True))"),
            (textured, "the trimesh has texture visuals, which the renderer does not draw (mesh.visual = "
                       "mesh.visual.to_color() turns them into vertex colors)")]:
        with pytest.raises(InputError) as info:
            SceneBuilder().object(mesh=mesh)
        assert (info.value.key, info.value.message) == ("objects[0].mesh", message)


def test_a_call_with_no_python_caller_is_placed_at_code(monkeypatch):
    """A builder error names the file and line of the call; a call that has no Python frame outside the builder
    (a method run straight from C, here as the target of _thread) has none to name, and is placed at `<code>`
    with no line, as Python names code that has no file."""
    import _thread
    import sys
    import threading

    caught, done = [], threading.Event()
    monkeypatch.setattr(sys, "unraisablehook", lambda unraisable: (caught.append(unraisable.exc_value), done.set()))
    _thread.start_new_thread(SceneBuilder().output, (), {"wdith": 8})
    assert done.wait(30)
    assert isinstance(caught[0], InputError)
    assert (str(caught[0]), caught[0].line) == ("<code>: output.wdith: unknown key (did you mean 'width'?)", None)


def test_a_bad_value_in_a_table_is_refused_at_the_line_of_the_call_that_gave_it():
    """docs/api.md: an error names the line of the call that passed the key; a table (output, settings) may be
    given over several calls, and each key keeps its own call's line, not the table's first."""
    import inspect

    for call, bad, key in [("output", {"samples": 3}, "output.samples"),
                           ("output", {"format": "rgb9"}, "output.format"),
                           ("settings", {"precision": "fp8"}, "render.precision")]:
        b = SceneBuilder().output(width=8, height=8).settings(cull="none").camera(projection="screen")
        line = inspect.currentframe().f_lineno + 1
        getattr(b, call)(**bad)
        with pytest.raises(InputError) as info:
            b.build()
        assert info.value.file.endswith("test_scene_builder_contract.py"), str(info.value)
        assert (info.value.line, info.value.key) == (line, key), str(info.value)


def test_float_indices_are_taken_when_whole_and_refused_naming_the_first_that_is_not():
    """docs/api.md: indices are taken as numpy arrays of any integer or float dtype; floats must hold whole
    numbers: the first that does not (a fraction, NaN, an infinity) is refused at its place, flat or by row."""
    triangle = [[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5], [4, 4, 0.5]]

    def build(indices):
        b = SceneBuilder().output(width=8, height=8).camera(projection="screen")
        return b.object(vertices=triangle, indices=indices).build()

    for whole in (np.array([0.0, 1.0, 2.0, 2.0, 1.0, 3.0]), np.array([[0.0, 1.0, 2.0], [2.0, 1.0, 3.0]], np.float32)):
        assert build(whole).objects[0].mesh.indices.tolist() == [0, 1, 2, 2, 1, 3]
    for indices, where, shown in [(np.array([0, 1, 2.5, 2, 1, 3]), "[2]", "2.5"),
                                  (np.array([0, 1, 2, 2, np.nan, 3]), "[4]", "nan"),
                                  (np.array([[0, 1, 2], [2, 1, np.inf]]), "[1][2]", "inf")]:
        with pytest.raises(InputError) as info:
            build(indices)
        assert (info.value.key, info.value.message) == (f"objects[0].indices{where}",
                                                        f"must be an integer, got {shown}")


@settings(max_examples=300, deadline=None, database=None)
@given(st.floats(allow_nan=False)
       | st.sampled_from([1e-05, 1.2e-17, 1e16, 1e+22, -0.0, 5e-324, 1.7976931348623157e308]))
def test_to_toml_writes_every_float_so_that_it_reads_back_as_itself(value):
    """docs/api.md: to_toml's text loads back to the same scene; each float is written as the shortest text that
    reads back as the very same float, an exponent's (1e-05, 1e+16, a subnormal) as well as a point's, and
    whole numbers (1e16, -0.0) as floats, not integers."""
    import tomllib

    from renderer.scene.builder import _toml_value

    back = tomllib.loads(f"x = {_toml_value(value)}\n")["x"]
    assert isinstance(back, float) and back == value and math.copysign(1.0, back) == math.copysign(1.0, value)
