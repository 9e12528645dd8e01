"""What a Python user of trimesh and numpy hands the builder and the API: meshes from trimesh, geometry as
numpy arrays of any dtype (checked whole, at the call that passed them), colors 0-255 or 0-1, and errors
that are Python's own kinds (TypeError / ValueError) as well as InputError, at the caller's line
(tier: unit, a few small renders; one fuzz test over hostile builder values)."""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
from fuzzing import dumps
from hypothesis import given, settings
from hypothesis import strategies as st
from test_fuzz import BOUNDED, fresh_seed
from test_robust import run_cli

import renderer
from renderer.batching.spec import SPEC_KEYS, load_spec
from renderer.errors import InputError, InputTypeError, InputValueError
from renderer.scene.builder import SceneBuilder
from renderer.scene.load import KNOWN_KEYS
from renderer.scene.load import parse_scene as _parse_scene
from renderer.scene.model import Scene
from tests.conftest import image_size

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

HERE = Path(__file__).name
GREY = (102, 102, 102, 255)  # as trimesh stores a color: uint8


def base(width: int = 32, height: int = 32) -> SceneBuilder:
    b = SceneBuilder()
    b.output(width=width, height=height, background=[0, 0, 0, 1])
    b.camera(projection="perspective", eye=[0, 0, 4], target=[0, 0, 0], fov_y=40, near=0.1, far=10)
    b.light(type="point", position=[2, 3, 4])
    return b


def line_below() -> int:
    """Two lines below the caller's: the call under test, inside the `with pytest.raises` that follows."""
    return sys._getframe(1).f_lineno + 2


def where(err: InputError) -> tuple:
    return Path(err.file).name, err.line, err.key


# ---------------------------------------------------------------- meshes from trimesh and numpy


def test_a_trimesh_is_its_vertices_faces_and_uint8_vertex_colors_not_white():
    box = trimesh.creation.box()
    box.visual.vertex_colors = GREY
    b = base().object(mesh=box, shading="unlit")
    mesh = b.build().objects[0].mesh
    np.testing.assert_array_equal(mesh.positions, box.vertices)
    np.testing.assert_array_equal(mesh.indices, box.faces.reshape(-1))
    np.testing.assert_allclose(mesh.colors, np.tile(np.array(GREY) / 255, (len(box.vertices), 1)))
    image = renderer.render(b)
    assert tuple(image[16, 16]) == GREY  # 0-255 integers rendered as themselves (were white)
    reference = renderer.render(b, backend="reference")
    assert np.array_equal(reference, image)


def test_a_trimesh_with_face_colors_splits_each_faces_vertices():
    box = trimesh.creation.box()
    box.visual.face_colors = np.array([[255, 0, 0, 255]] * 6 + [[0, 0, 255, 255]] * 6, dtype=np.uint8)
    mesh = base().object(mesh=box, shading="unlit").build().objects[0].mesh
    assert len(mesh.positions) == 3 * len(box.faces)
    np.testing.assert_array_equal(mesh.positions, box.vertices[box.faces.reshape(-1)])
    np.testing.assert_array_equal(mesh.colors[:18, :3], np.tile([1.0, 0, 0], (18, 1)))
    np.testing.assert_array_equal(mesh.colors[18:, :3], np.tile([0, 0, 1.0], (18, 1)))


def test_a_trimesh_gives_its_normals_only_when_it_has_them():
    box = trimesh.creation.box()
    # Without normals of its own, the renderer computes them as for the same arrays given directly.
    as_arrays = base().object(vertices=box.vertices, indices=box.faces).build().objects[0].mesh
    assert base().object(mesh=box).build().objects[0].mesh.normals is as_arrays.normals is None
    given_normals = np.tile([0.0, 0.0, 1.0], (len(box.vertices), 1))
    with_normals = trimesh.Trimesh(box.vertices, box.faces, vertex_normals=given_normals, process=False)
    normals = base().object(mesh=with_normals).build().objects[0].mesh.normals
    np.testing.assert_allclose(normals, given_normals)


def test_a_trimesh_with_what_the_renderer_cannot_draw_is_refused_at_the_call():
    textured = trimesh.creation.box()
    textured.visual = trimesh.visual.TextureVisuals(uv=np.zeros((len(textured.vertices), 2)))
    b = base()
    line = line_below()
    with pytest.raises(InputTypeError) as info:
        b.object(mesh=textured)
    assert where(info.value) == (HERE, line, "objects[0].mesh") and "to_color()" in info.value.message
    with pytest.raises(InputTypeError, match="trimesh.Scene"):
        base().object(mesh=trimesh.Scene([trimesh.creation.box()]))
    with pytest.raises(InputValueError, match="either `mesh` or `vertices`"):
        base().object(mesh=trimesh.creation.box(), vertices=np.eye(3))


@pytest.mark.parametrize("vertex_dtype", [np.float16, np.float32, np.float64, np.longdouble, np.int8, np.int64,
                                          np.uint16])
@pytest.mark.parametrize("face_dtype", [np.int32, np.uint8, np.int64, np.uint64, np.float32])
def test_numpy_vertices_and_faces_of_any_integer_or_float_dtype(vertex_dtype, face_dtype):
    vertices = np.array([[0, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 0]], dtype=vertex_dtype)
    faces = np.array([[0, 1, 2], [0, 2, 3]], dtype=face_dtype)
    mesh = base().object(vertices=vertices, indices=faces).build().objects[0].mesh
    np.testing.assert_array_equal(mesh.positions, vertices.astype(np.float64))
    np.testing.assert_array_equal(mesh.indices, [0, 1, 2, 0, 2, 3])
    assert mesh.indices.dtype == np.uint32


def test_face_rows_as_lists_and_line_rows_are_taken_like_numpy_rows():
    square = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
    rows = base().object(vertices=square, indices=[[0, 1, 2], [0, 2, 3]]).build().objects[0].mesh.indices
    np.testing.assert_array_equal(rows, [0, 1, 2, 0, 2, 3])
    lines = base().object(vertices=square, topology="line_list", shading="unlit",
                          indices=np.array([[0, 1], [2, 3]])).build().objects[0].mesh.indices
    np.testing.assert_array_equal(lines, [0, 1, 2, 3])
    with pytest.raises(InputValueError, match=r"objects\[0\]\.indices: must be a \(K,\) array"):
        base().object(vertices=square, topology="triangle_strip", indices=np.array([[0, 1, 2]]))


def test_float_colors_are_0_to_1_on_rgba8_any_value_on_float_formats_and_integer_colors_are_0_to_255():
    tri = np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], dtype=np.float32)
    half = base().object(vertices=tri, colors=np.full((3, 3), 0.5, np.float32)).build().objects[0].mesh.colors
    assert np.allclose(half, [0.5, 0.5, 0.5, 1.0])
    b = base().object(vertices=tri, colors=np.full((3, 4), 1.7))
    bright = b.build(overrides={"output.format": "rgba16f"}).objects[0].mesh.colors
    assert np.array_equal(bright, np.full((3, 4), 1.7))  # a float format keeps it (docs/scene-format.md)
    line = sys._getframe().f_lineno + 1
    b = base().object(vertices=tri.tolist(), colors=[[0.5, 0.5, 0.5], [0.5, 102, 0.5], [0.5, 0.5, 0.5]])
    with pytest.raises(InputValueError, match=r"must be within 0 and 1 on rgba8 output, got 102 .*np\.uint8") as info:
        b.build()
    assert where(info.value) == (HERE, line, "objects[0].colors[1][1]")
    with pytest.raises(InputValueError, match=r"colors\[0\]\[3\]: must be within 0 and 1 on rgba8 output, got -0.5"):
        _parse_scene(dumps({"output": {"width": 4, "height": 4}, "camera": {"projection": "screen"},
                            "objects": [{"vertices": [[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]],
                                         "colors": [[1, 0, 0, -0.5]] * 3}]}), "s.toml")
    full = base().object(vertices=tri, colors=np.full((3, 4), 255, np.uint8)).build().objects[0].mesh.colors
    assert np.array_equal(full, np.ones((3, 4)))


@pytest.mark.parametrize("keys, key, python, words", [
    ({"vertices": np.zeros((3, 2))}, "objects[0].vertices", ValueError, "(N, 3) array, not of shape (3, 2)"),
    ({"vertices": np.array([[0, 0, np.nan]] * 3)}, "objects[0].vertices[0][2]", ValueError, "finite, got nan"),
    ({"vertices": np.full((3, 3), np.finfo(np.longdouble).max)}, "objects[0].vertices[0][0]", ValueError,
     "must be finite"),
    ({"vertices": np.array([["a", "b", "c"]] * 3)}, "objects[0].vertices", TypeError, "not of <U1"),
    ({"vertices": np.eye(3, dtype=bool)}, "objects[0].vertices", TypeError, "not of bool"),
    ({"vertices": np.eye(3) * 1j}, "objects[0].vertices", TypeError, "not of complex128"),
    ({"vertices": np.eye(3), "indices": np.array([[0, 1, 3]])}, "objects[0].indices[0][2]", ValueError,
     "index 3 is out of range for 3 vertices"),
    ({"vertices": np.eye(3), "indices": np.array([0, -1, 2])}, "objects[0].indices[1]", ValueError,
     "index -1 is out of range"),
    ({"vertices": np.eye(3), "indices": np.array([0, 1, 1.5])}, "objects[0].indices[2]", ValueError,
     "must be an integer, got 1.5"),
    ({"vertices": np.eye(3), "indices": np.array([0, 1, np.inf])}, "objects[0].indices[2]", ValueError,
     "must be an integer, got inf"),
    ({"vertices": np.eye(3), "colors": np.full((3, 4), 256)}, "objects[0].colors[0][0]", ValueError,
     "within 0 and 255"),
    ({"vertices": np.eye(3), "colors": np.full((3, 4), -1, np.int8)}, "objects[0].colors[0][0]", ValueError,
     "within 0 and 255"),
    ({"vertices": np.eye(3), "normals": np.zeros((3, 5))}, "objects[0].normals", ValueError, "(N, 3) array"),
])
def test_bad_numpy_geometry_is_refused_at_the_call_that_passed_it(keys, key, python, words):
    b = base()
    line = line_below()
    with pytest.raises(InputError) as info:
        b.object(**keys)
    assert isinstance(info.value, python) and words in info.value.message, info.value
    assert where(info.value) == (HERE, line, key)


def test_the_callers_array_may_change_after_the_call():
    vertices = np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], dtype=np.float64)
    b = base().object(vertices=vertices)
    vertices[:] = np.nan
    assert np.isfinite(b.build().objects[0].mesh.positions).all()


# ---------------------------------------------------------------- Python errors


def test_a_misspelled_option_is_a_type_error_with_a_did_you_mean_at_the_callers_line():
    line = line_below()
    with pytest.raises(InputTypeError) as info:
        renderer.render(base(), wdith=100)
    assert where(info.value)[:2] == (HERE, line)
    assert "unexpected keyword argument 'wdith' (did you mean 'width'?)" in info.value.message
    with pytest.raises(TypeError, match="did you mean 'samples'"):
        renderer.prepare(base(), sampels=4)
    with pytest.raises(TypeError, match="did you mean 'include_dirs'"), renderer.Session() as session:
        session.render(base(), include_dir=["."])


def test_a_wrong_choice_shows_a_number_as_a_number():
    line = line_below()
    with pytest.raises(InputValueError) as info:
        renderer.prepare(base(), samples=2)
    assert where(info.value) == (HERE, line, "output.samples") and info.value.message == "2 is not one of 1, 4"
    with pytest.raises(InputValueError, match="'phongg' is not one of"):
        base().object(mesh="sphere", shading="phongg").build()


@pytest.mark.parametrize("options, key, python", [
    ({"overrides": [("camera.fov_y", 30)]}, "overrides", TypeError),
    ({"overrides": {5: 1}}, "overrides", TypeError),
    ({"overrides": {"camera.fov_y": (x for x in range(2))}}, "overrides['camera.fov_y']", TypeError),
    ({"overrides": {"objects.7.name": "x"}}, "objects.7.name", ValueError),
    ({"include_dirs": [5]}, "include_dirs[0]", TypeError),
    ({"include_dirs": "shaders"}, "include_dirs", TypeError),
    ({"defines": ["BANDS"]}, "defines", TypeError),
    ({"defines": {"BANDS": [4]}}, "defines['BANDS']", TypeError),
])
def test_options_of_the_wrong_kind_are_documented_errors_at_the_callers_line(options, key, python):
    line = line_below()
    with pytest.raises(InputError) as info:
        renderer.prepare(base(), **options)
    assert isinstance(info.value, python) and where(info.value) == (HERE, line, key), info.value
    assert "command line" not in str(info.value)


def test_an_override_error_from_python_names_the_python_line_not_the_command_line():
    line = line_below()
    with pytest.raises(InputValueError) as info:
        renderer.prepare(base().object(mesh="sphere"), overrides={"objects.0.shading": "phongg"})
    assert where(info.value) == (HERE, line, "objects[0].shading")


def test_numpy_scalars_of_every_kind_and_longdouble_are_numbers():
    b = base(width=np.int16(24), height=np.uint64(20))
    b.camera(fov_y=np.longdouble(35), near=np.float16(0.5))
    b.object(mesh="sphere", transform=[{"scale": np.longdouble(0.5)}, {"translate": np.array([0, 0, 0.1])}])
    scene = b.build(overrides={"camera.far": np.longdouble(20)})
    assert (scene.output.width, scene.output.height, scene.camera.fov_y, scene.camera.far) == (24, 20, 35, 20)


@pytest.mark.parametrize("value, words", [
    ((x for x in range(3)), "not generator; pass a list"),
    ({1, 2, 3}, "not set; pass a list"),
    (object(), "not object"),
    (np.complex128(1j), "must be a number, not complex128"),
    (np.array(["a"], dtype=object), "not of object"),
])
def test_a_value_no_scene_can_hold_is_refused_at_its_call(value, words):
    b = base()
    line = line_below()
    with pytest.raises(InputTypeError) as info:
        b.camera(eye=[0, 0, value])
    assert words in info.value.message and where(info.value) == (HERE, line, "camera.eye[2]")


def test_rotate_as_an_axis_and_an_angle_list_when_that_is_the_only_reading():
    table = base().object(mesh="sphere", transform=[{"rotate": {"axis": [0, 1, 0], "degrees": 30}}]).build()
    for form in ([[0, 1, 0], 30], (30, (0, 1, 0)), [np.array([0, 1, 0]), np.float32(30)]):
        listed = base().object(mesh="sphere", transform=[{"rotate": form}]).build()
        np.testing.assert_allclose(listed.objects[0].world_from_object, table.objects[0].world_from_object)
    for ambiguous in ([0, 1, 0, 30], [[0, 1, 0]], [[0, 1, 0], [30]], [30, 40]):
        with pytest.raises(InputTypeError, match=r"transform\[0\]\.rotate: must be a table .* or an array"):
            base().object(mesh="sphere", transform=[{"rotate": ambiguous}]).build()


def test_the_driver_argument_chooses_the_driver_and_a_wrong_one_is_refused_at_the_call():
    line = line_below()
    with pytest.raises(InputValueError) as info:
        renderer.render(base().object(mesh="sphere"), driver="no-such-driver")
    assert where(info.value) == (HERE, line, "driver") and "neither a driver name" in info.value.message
    with pytest.raises(InputTypeError, match="not int"):
        renderer.Session(driver=5)
    image = renderer.render(base().object(mesh="sphere"), driver="system" if not _other_driver() else
                            _other_driver())
    assert image.shape == (32, 32, 4)


def _other_driver():
    from renderer import drivers

    # The suite's driver, however it was chosen (scripts/test.sh sets VK_ICD_FILENAMES alone): the process
    # already renders with it, and one process renders with one driver.
    icd = drivers.in_use()
    return str(icd) if icd is not None else None


def test_version_and_the_listed_names():
    from importlib.metadata import version

    assert renderer.__version__ == version("renderer")
    assert {"__version__", "render", "SceneBuilder", "InputTypeError"} <= set(dir(renderer))
    assert "annotations" not in dir(renderer)
    assert issubclass(renderer.InputTypeError, TypeError) and issubclass(renderer.InputValueError, ValueError)


# ---------------------------------------------------------------- hostile builder values, generated

_hostile_leaf = st.one_of(
    st.none(), st.booleans(), st.integers(), st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=4),
    st.complex_numbers(), st.binary(max_size=4),
    st.sampled_from([np.longdouble(1.5), np.float16(2), np.uint64(7), np.int8(-3), np.bool_(True),
                     np.complex64(1), np.nan, np.inf, 10 ** 400]),
    st.builds(lambda n: (x for x in range(n)), st.integers(0, 3)),
    st.builds(set, st.lists(st.integers(), max_size=3)),
    st.builds(lambda shape, kind: np.zeros(shape, dtype=kind), st.sampled_from([(3,), (3, 3), (4, 4), (2, 3, 3), ()]),
              st.sampled_from([np.float64, np.longdouble, np.uint8, np.int64, bool, np.complex128, object])),
)
_hostile = st.recursive(_hostile_leaf, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.tuples(inner, inner),
    st.dictionaries(st.sampled_from(["axis", "degrees", "translate", "scale", "rotate", "matrix", 1]), inner,
                    max_size=2)), max_leaves=8)
_CALLS = {
    "output": ["width", "height", "background", "samples", "format"],
    "camera": ["projection", "eye", "target", "up", "fov_y", "near", "far"],
    "settings": ["precision", "cull", "depth_test", "reversed_z"],
    "light": ["type", "position", "direction", "color", "intensity"],
    "material": ["name", "diffuse", "shininess"],
    "object": ["mesh", "vertices", "colors", "normals", "indices", "topology", "transform", "shading", "name"],
}


# Values a key takes, in numpy's forms too: most cases mix them with hostile ones, some are all good.
_GOOD = {"width": np.int32(24), "height": 20, "background": np.array([0, 0, 0, 1.0]), "samples": 4,
         "format": "rgba16f", "projection": "perspective", "eye": (0, np.float32(1), 4), "target": [0, 0, 0],
         "up": np.array([0, 1, 0]), "fov_y": np.longdouble(40), "near": 0.1, "far": np.float16(20),
         "precision": "fp32", "cull": "back", "depth_test": np.bool_(True), "reversed_z": False, "type": "point",
         "position": [1, 2, 3], "direction": (0, -1, 0), "color": np.ones(3), "intensity": np.uint8(2),
         "name": "m", "diffuse": [0.5, 0.5, 0.5], "shininess": np.int64(8), "mesh": trimesh.creation.box(),
         "vertices": np.eye(3, dtype=np.float32), "colors": np.full((3, 4), 200, np.uint8),
         "normals": np.eye(3), "indices": np.array([[0, 1, 2]], np.uint16), "topology": "triangle_list",
         "transform": [{"rotate": [np.array([0, 1, 0]), 30]}, {"scale": np.float32(0.5)}], "shading": "unlit"}


@st.composite
def hostile_calls(draw):
    calls = []
    good = draw(st.floats(0, 1))
    for _ in range(draw(st.integers(1, 4))):
        call = draw(st.sampled_from(sorted(_CALLS)))
        keys = draw(st.lists(st.sampled_from(_CALLS[call]), min_size=1, max_size=3, unique=True))
        calls.append((call, {k: _GOOD[k] if draw(st.floats(0, 1)) < good else draw(_hostile) for k in keys}))
    options = draw(st.fixed_dictionaries({}, optional={
        "overrides": st.one_of(_hostile, st.dictionaries(st.sampled_from(["camera.fov_y", "objects.0.mesh", "x"]),
                                                          _hostile, max_size=2)),
        "include_dirs": _hostile, "defines": _hostile, "width": _hostile, "samples": _hostile}))
    return calls, options


@pytest.mark.fuzz
@fresh_seed
@BOUNDED
@given(hostile_calls())
def test_any_builder_values_give_a_scene_or_one_documented_error(case):
    calls, options = case
    try:
        b = base()
        b.object(mesh="sphere", subdivisions=4)
        for call, keys in calls:
            getattr(b, call)(**keys)
        scene = renderer.prepare(b, **options).scene
    except InputError as exc:
        assert isinstance(exc, TypeError | ValueError), type(exc)
        text = str(exc)
        assert text.isprintable() and "command line" not in text and exc.file is not None
        return
    assert isinstance(scene, Scene)
    assert all(math.isfinite(v) for v in scene.camera.eye)


# ---------------------------------------------------------------- the command line


def test_bare_renderer_prints_the_help_and_exits_2(capsys):
    code, out, err = run_cli(capsys)
    assert code == 2 and err == ""
    assert out.startswith("usage: renderer") and all(c in out for c in ("render", "watch", "compare", "batch"))


@pytest.mark.parametrize("typed, meant", [("rendr", "render"), ("compre", "compare"), ("wach", "watch"),
                                          ("btach", "batch")])
def test_a_misspelled_command_gets_a_did_you_mean(capsys, typed, meant):
    code, _, err = run_cli(capsys, typed, "x.toml")
    assert code == 2 and err.count("\n") == 1 and err.rstrip().endswith(f"(did you mean '{meant}'?)"), err


def test_every_command_that_renders_takes_the_size_options(capsys, tmp_path):

    scene = Path(__file__).resolve().parent.parent / "scenes" / "teapot.toml"
    size = ["--width", "24", "--height", "18", "--samples", "4"]
    code, _, err = run_cli(capsys, "render", scene, "-o", tmp_path / "r.png", *size)
    assert code == 0, err
    assert image_size(tmp_path / "r.png") == (24, 18)
    code, _, err = run_cli(capsys, "watch", scene, "-o", tmp_path / "w.png", "--count", "1", *size)
    assert code == 0, err
    assert image_size(tmp_path / "w.png") == (24, 18)
    code, _, err = run_cli(capsys, "compare", scene, "--report", tmp_path / "c.json", *size)
    assert code == 0, err
    import json

    report = json.loads((tmp_path / "c.json").read_text())
    assert report["stages"]["color"]["elements"] == 24 * 18 * 4  # rgba per pixel
    (tmp_path / "spec.toml").write_text(f'[[jobs]]\nscene = "{scene}"\nname = "t"\nset = {{"output.width" = 64}}\n')
    code, _, err = run_cli(capsys, "batch", tmp_path / "spec.toml", "-o", tmp_path / "out", "--workers", "1", *size)
    assert code == 0, err
    assert image_size(tmp_path / "out" / "t.png") == (24, 18)  # the command line wins over the SPEC's set
    for command in (["render", "-o", tmp_path / "x.png"], ["watch", "--count", "1", "-o", tmp_path / "x.png"],
                    ["compare"]):  # --samples reaches the scene's validation on each
        code, _, err = run_cli(capsys, command[0], scene, *command[1:], "--samples", "2")
        assert "output.samples: 2 is not one of 1, 4" in err, (command, err)  # watch reports it and goes on


# ---------------------------------------------------------------- a hint for every misspelled key, generated

_LETTERS = "abcdefghijklmnopqrstuvwxyz_"


def _one_edit(word: str) -> set:
    """Every string one insert, delete, substitution or swap of neighbours away from `word`."""
    out = set()
    for i in range(len(word) + 1):
        out |= {word[:i] + c + word[i:] for c in _LETTERS}
        if i < len(word):
            out.add(word[:i] + word[i + 1:])
            out |= {word[:i] + c + word[i + 1:] for c in _LETTERS}
        if i + 1 < len(word):
            out.add(word[:i] + word[i + 1] + word[i] + word[i + 2:])
    return out - {word}


@st.composite
def misspellings(draw, key: str, taken: tuple) -> str:
    """One edit of `key` that is no key of its table (and starts with a letter: a TOML bare key as written)."""
    choices = sorted(m for m in _one_edit(key) if m and m[0].isalpha() and m not in taken)
    return draw(st.sampled_from(choices))


def _scene_doc() -> dict:
    return {"output": {"width": 8, "height": 8},
            "camera": {"projection": "perspective", "eye": [0, 0, 4], "target": [0, 0, 0], "fov_y": 40,
                       "near": 0.1, "far": 10},
            "lights": [{"type": "point", "position": [1, 2, 3]}],
            "textures": [{"name": "t", "procedural": "checker"}], "materials": [{"name": "m"}],
            "objects": [{"mesh": "cube", "material": "m",
                         "transform": [{"rotate": {"axis": [0, 1, 0], "degrees": 30}}]}]}


def _misspell_in(doc: dict, table: str, key: str, wrong: str) -> tuple[str, dict]:
    """`key` of a `table` entry of `doc` written as `wrong` (its value kept, 1 for a key it lacked); returns
    the key path the error must name and the table that holds `wrong`."""
    if table == "scene":
        holder, path = doc, wrong
    elif table in ("lights", "textures", "materials", "objects"):
        holder, path = doc[table][0], f"{table}[0].{wrong}"
    elif table == "transform":
        holder, path = {}, f"objects[0].transform[0].{wrong}"
        doc["objects"][0]["transform"] = [holder]
    elif table == "rotate":
        holder, path = doc["objects"][0]["transform"][0]["rotate"], f"objects[0].transform[0].rotate.{wrong}"
    else:
        holder, path = doc.setdefault(table, {}), f"{table}.{wrong}"
    holder[wrong] = holder.pop(key, {} if table == "scene" else [1, 2, 3] if table == "transform" else 1)
    return path, holder


def _check_hint(message: str, key: str, wrong: str, present: set, known: tuple):
    """The hint names `key`, or, when another absent key of the table is one edit from `wrong` too, one of
    those: nothing else tells them apart."""
    near = {k for k in known if k not in present and wrong in _one_edit(k)}
    assert key in near
    hinted = message.rsplit("(did you mean '", 1)[-1].removesuffix("'?)") if "did you mean" in message else None
    assert hinted in near, message
    if near == {key}:
        assert hinted == key, message


_SCENE_KEYS = [(table, key) for table, keys in KNOWN_KEYS.items() for key in keys]


@pytest.mark.parametrize("table, key", _SCENE_KEYS)
@fresh_seed
@settings(BOUNDED, max_examples=6)
@given(st.data())
def test_every_key_of_every_scene_table_misspelled_in_toml_gets_its_hint(table, key, data):
    wrong = data.draw(misspellings(key, KNOWN_KEYS[table]))
    doc = _scene_doc()
    path, holder = _misspell_in(doc, table, key, wrong)
    with pytest.raises(InputTypeError) as info:
        _parse_scene(dumps(doc), "s.toml")
    assert info.value.key == path, str(info.value)
    _check_hint(info.value.message, key, wrong, set(holder) - {wrong}, KNOWN_KEYS[table])


_BUILDER_CALLS = {"output": "output", "camera": "camera", "render": "settings", "shaders": "shaders",
                  "lights": "light", "textures": "texture", "materials": "material", "objects": "object"}


@pytest.mark.parametrize("table, key", [(t, k) for t, k in _SCENE_KEYS if t in _BUILDER_CALLS])
@fresh_seed
@settings(BOUNDED, max_examples=6)
@given(st.data())
def test_every_key_misspelled_in_a_builder_call_is_refused_at_that_call_with_its_hint(table, key, data):
    wrong = data.draw(misspellings(key, KNOWN_KEYS[table]))
    others = data.draw(st.lists(st.sampled_from([k for k in KNOWN_KEYS[table] if k != key]), max_size=2,
                                unique=True))
    keys = dict.fromkeys(others, 1) | {wrong: 1}
    call = getattr(SceneBuilder(), _BUILDER_CALLS[table])
    line = line_below()
    with pytest.raises(InputTypeError) as info:
        call(**keys)
    entry = f"{table}[0]" if table in ("lights", "textures", "materials", "objects") else table
    assert where(info.value) == (HERE, line, f"{entry}.{wrong}"), str(info.value)
    _check_hint(info.value.message, key, wrong, set(others), KNOWN_KEYS[table])


@pytest.mark.parametrize("table, key", [(t, k) for t, keys in SPEC_KEYS.items() for k in keys])
@fresh_seed
@settings(BOUNDED, max_examples=6)
@given(st.data())
def test_every_key_of_a_spec_misspelled_gets_its_hint(tmp_path, table, key, data):
    wrong = data.draw(misspellings(key, SPEC_KEYS[table]))
    doc = {"limits": {"jobs": 10}, "jobs": [{"scene": "a.toml"}]}
    if table == "spec":
        doc[wrong] = doc.pop(key, {})
        holder, path = doc, wrong
    elif table == "jobs":
        holder = doc["jobs"][0]
        holder[wrong] = holder.pop(key, 1)
        path = f"jobs[0].{wrong}"
    else:
        holder = doc["limits"]
        holder[wrong] = holder.pop(key, 1)
        path = f"limits.{wrong}"
    spec = tmp_path / "spec.toml"
    spec.write_text(dumps(doc))
    with pytest.raises(InputTypeError) as info:
        load_spec(spec)
    assert info.value.key == path, str(info.value)
    _check_hint(info.value.message, key, wrong, set(holder) - {wrong}, SPEC_KEYS[table])


def test_a_key_read_but_missing_from_its_table_of_known_keys_is_a_bug_caught_at_once():
    from renderer.scene.load import _Context, _Table

    table = _Table(_Context("s.toml", lambda path: ("s.toml", None), Path(".")), {"width": 1}, ("output",),
                   KNOWN_KEYS["output"])
    with pytest.raises(AssertionError, match="'depth' is read but not in its table of known keys"):
        table.has("depth")


# ---------------------------------------------------------------- SceneBuilder.to_toml, round trips generated


def _same(a, b, where="scene") -> None:
    """`a` and `b` are the same scene model: every compared field equal, arrays by dtype and value; the file
    a scene was read from and the lines of its entries aside."""
    if dataclasses.is_dataclass(a):
        assert type(a) is type(b), where
        for f in dataclasses.fields(a):
            if f.compare and f.name not in ("path", "origin"):
                _same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b), where
    elif isinstance(a, tuple | list):
        assert type(a) is type(b) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{where}[{i}]")
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def _builder_of(data: dict, base_dir: Path) -> SceneBuilder:
    b = SceneBuilder(base_dir)
    calls = {"output": b.output, "camera": b.camera, "render": b.settings, "shaders": b.shaders, "limits": None}
    for key, value in data.items():
        if key == "limits":
            b._table("limits", value)  # no builder call of its own: the key path, as an override would set it
        elif key in calls:
            calls[key](**value)
        else:
            for entry in value:
                {"lights": b.light, "materials": b.material, "objects": b.object}[key](**entry)
    return b


@pytest.mark.parametrize("elsewhere", [False, True])
@fresh_seed
@settings(BOUNDED, max_examples=25)
@given(seed=st.integers(0, 2**32 - 1))
def test_to_toml_loads_back_to_the_same_scene_over_generated_scenes(tmp_path, elsewhere, seed):
    import tomllib

    from scenegen import generate

    scene_dir = tmp_path / "scenes"
    scene_dir.mkdir(exist_ok=True)
    text = generate(seed, scene_dir)
    original = _parse_scene(text, "gen.toml", base_dir=scene_dir)
    b = _builder_of(tomllib.loads(text), scene_dir)
    folder = tmp_path / "elsewhere" / "deeper" if elsewhere else scene_dir  # paths rewritten relative to it
    folder.mkdir(parents=True, exist_ok=True)
    saved = folder / "round.toml"
    saved.write_text(b.to_toml(folder))
    _same(original, renderer.scene.load_scene(saved))


def test_to_toml_writes_numpy_and_trimesh_geometry_exactly():
    import renderer.scene

    box = trimesh.creation.box()
    box.visual.vertex_colors = np.tile(np.array([GREY], np.uint8), (len(box.vertices), 1))
    b = base().object(mesh=box, name='a "box"\x7f\U0001f600', shading="unlit")
    b.object(vertices=np.random.default_rng(7).normal(size=(6, 3)).astype(np.float32), indices=np.array([[0, 1, 2],
             [3, 4, 5]], np.uint8), colors=np.linspace(0, 1, 18).reshape(6, 3), shading="unlit")
    b.shaders(defines={"BANDS": 4, "MODE": "a\\b"})
    text = b.to_toml()
    _same(b.build(), renderer.scene.parse_scene(text, "round.toml"))
    assert "102" not in text.split("[[objects]]")[1].split("colors")[1][:40]  # 0-255 written as the 0-1 it means


def test_to_toml_refuses_what_build_refuses_at_the_line_that_set_it():
    line = sys._getframe().f_lineno + 1
    b = base().object(mesh="sphere", shading="phongg")
    with pytest.raises(InputValueError, match="did you mean 'phong'") as info:
        b.to_toml()
    assert where(info.value) == (HERE, line, "objects[0].shading")
