"""docs/api.md's concrete claims, each pinned where no other test pinned it decisively (tier: unit, with tiny
renders marked parity or analytic): the documented defaults of the API's signatures; SceneBuilder's base_dir
(the working directory when the builder was made, not when it builds) and to_toml's relocation of every kind of
path; the keys of each builder call; the documented error lines word for word, at the caller's line, through
every entry point; colors 0-1 from lists and floats, 0-255 from integer arrays, on every format and at the
edges; PreparedScene.update returning itself, a partial camera keeping the rest, poses as nested lists;
`outputs=` for the background (depth 1 or 0 with reversed_z, linear depth `far`, id 0, normal 0), the screen
camera, each shading model's normal, unnamed objects' names, Vulkan clip space; images' dtype per format and
row 0 at the top; options through every entry point, for a path and a builder; one process, one driver;
Session.frames reading one update ahead and every image a new array; renderer.batch's job<index> names, job
table paths relative to the working directory, nothing left on disk without `outdir`, and its refusals at the
caller's line. Inputs are chosen so each claim is decisive: the working directory differs from base_dir and
sits at another depth, several objects and frames so that first != last, both sides of each edge."""

from __future__ import annotations

import inspect
import os
import shutil
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import renderer
from renderer.errors import InputError, InputTypeError, InputValueError
from renderer.scene.builder import SceneBuilder

HERE = Path(__file__).resolve()
VALIDATION = os.environ.get("RENDERER_VALIDATION", "1") != "0"


def _here(err: InputError) -> bool:
    """The error names this test file (shown relative to the working directory, or absolute)."""
    return err.file is not None and Path(err.file).resolve() == HERE


def _line() -> int:
    """Two lines below the caller's: the call under test, inside the `with pytest.raises` that follows."""
    return sys._getframe(1).f_lineno + 2


def _camera(b: SceneBuilder) -> SceneBuilder:
    return b.camera(projection="perspective", eye=[0, 0, 4], target=[0, 0, 0], fov_y=40, near=0.5, far=10)


def _small(width: int = 16, height: int = 12) -> SceneBuilder:
    b = SceneBuilder().output(width=width, height=height)
    _camera(b).light(type="point", position=[2, 3, 4])
    return b


# ---------------------------------------------------------------- signatures


@pytest.mark.unit
def test_the_signatures_have_the_documented_defaults():
    """api.md: `render(scene, *, backend="vulkan", validation=False, driver=None, outputs=None, **options)`,
    `Session(backend="vulkan", validation=False, driver=None)` (`keep_frame=False`), `Session.render(scene,
    outputs=None, **options)`, `PreparedScene.update(camera=None, poses=None, frame=None, time=None)`,
    `compare(scene, *, validation=False, driver=None, **options)`, `SceneBuilder(base_dir=None)`,
    `.to_toml(directory=None)`, `batch(spec_or_jobs, outdir=None, **options)`."""
    from renderer.scene.prepared import PreparedScene

    def params(function):
        return {name: (p.kind, p.default) for name, p in inspect.signature(function).parameters.items()}

    kw, pos = inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD
    var = inspect.Parameter.VAR_KEYWORD
    empty = inspect.Parameter.empty
    assert params(renderer.render) == {"scene": (pos, empty), "backend": (kw, "vulkan"), "validation": (kw, False),
                                       "driver": (kw, None), "outputs": (kw, None), "options": (var, empty)}
    assert params(renderer.compare) == {"scene": (pos, empty), "validation": (kw, False), "driver": (kw, None),
                                        "options": (var, empty)}
    session = params(renderer.Session)
    assert {k: session[k][1] for k in ("backend", "validation", "driver", "keep_frame")} == {
        "backend": "vulkan", "validation": False, "driver": None, "keep_frame": False}
    assert list(session)[:2] == ["backend", "validation"]  # Session(backend, validation, ...)
    assert params(renderer.Session.render)["outputs"] == (pos, None)
    assert {k: v[1] for k, v in params(PreparedScene.update).items() if k != "self" and v[0] != var} == {
        "camera": None, "poses": None, "frame": None, "time": None}  # (**misspelt: refused with a hint)
    assert params(SceneBuilder)["base_dir"][1] is None and params(SceneBuilder.to_toml)["directory"][1] is None
    assert params(renderer.batch)["outdir"] == (pos, None)
    with pytest.raises(TypeError):
        renderer.render(_small(), "reference")  # backend is keyword-only: nothing is rendered


@pytest.mark.unit
def test_the_summarys_signatures_are_the_code_s_in_order_kind_and_default():
    """api.md's opening summary, read from the document: each `renderer.NAME(...)` and `PreparedScene.update(...)`
    line lists the callable's parameters in the code's order, keyword-only after `*`, each default as the code
    has it (a third positional argument of Session is what the summary puts third)."""
    import ast
    import re

    from renderer.scene.prepared import PreparedScene

    summary = (Path(__file__).resolve().parent.parent / "docs" / "api.md").read_text().split("```")[1]
    callables = {"renderer.render": renderer.render, "renderer.Session": renderer.Session,
                 "PreparedScene.update": PreparedScene.update, "renderer.compare": renderer.compare,
                 "renderer.prepare": renderer.prepare, "renderer.SceneBuilder": SceneBuilder,
                 "renderer.batch": renderer.batch}
    seen = set()
    for line in summary.splitlines():
        match = re.match(r"([A-Za-z.]+)\((.*?)\)", line)
        if not match or match.group(1) not in callables:
            continue
        name, written = match.groups()
        seen.add(name)
        documented, keyword_only = [], False
        for item in (part.strip() for part in written.split(",")):
            if item == "*":
                keyword_only = True
            elif item.startswith("**"):
                documented.append((item[2:], inspect.Parameter.VAR_KEYWORD, inspect.Parameter.empty))
            else:
                param, _, default = item.partition("=")
                kind = inspect.Parameter.KEYWORD_ONLY if keyword_only else inspect.Parameter.POSITIONAL_OR_KEYWORD
                documented.append((param, kind, ast.literal_eval(default) if default else inspect.Parameter.empty))
        actual = [(p.name, p.kind, p.default) for p in inspect.signature(callables[name]).parameters.values()
                  if p.name != "self"]
        if name == "PreparedScene.update":  # its **misspelt only turns a misspelt keyword into a hint
            actual = [a for a in actual if a[1] != inspect.Parameter.VAR_KEYWORD]
        assert documented == actual, name
    assert seen == set(callables)


# ---------------------------------------------------------------- SceneBuilder: base_dir, to_toml, keys, calls


def _project(root: Path) -> Path:
    """A folder of a mesh, two shaders with their twins and an include folder."""
    (root / "meshes").mkdir(parents=True)
    (root / "glsl" / "lib").mkdir(parents=True)
    (root / "meshes" / "tri.obj").write_text("v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n")
    (root / "glsl" / "a.vert").write_text("void main() {}\n")
    (root / "glsl" / "b.frag").write_text("void main() { out_color = vec4(1.0); }\n")
    (root / "glsl" / "a_twin.py").write_text("")
    (root / "glsl" / "b_twin.py").write_text("")
    return root


def _paths_builder(base_dir=None) -> SceneBuilder:
    b = SceneBuilder() if base_dir is None else SceneBuilder(base_dir)
    _camera(b.output(width=8, height=8))
    b.shaders(vertex="glsl/a.vert", twin="glsl/a_twin.py", include=["glsl/lib"])
    b.object(mesh="meshes/tri.obj")  # the [shaders] table's vertex shader and twin
    b.object(mesh="meshes/tri.obj", fragment="glsl/b.frag", twin="glsl/b_twin.py")  # its own fragment and twin
    return b


def _assert_paths_of(scene, project: Path):
    project = project.resolve()
    first, second = scene.objects
    assert [o.mesh.source.resolve() for o in scene.objects] == [project / "meshes" / "tri.obj"] * 2
    assert (first.shader.vertex.resolve(), first.shader.twin.resolve()) == (
        project / "glsl" / "a.vert", project / "glsl" / "a_twin.py")
    assert (second.shader.fragment.resolve(), second.shader.twin.resolve()) == (
        project / "glsl" / "b.frag", project / "glsl" / "b_twin.py")
    assert [d.resolve() for d in scene.include_dirs] == [project / "glsl" / "lib"]


@pytest.mark.unit
def test_the_default_base_dir_is_the_working_directory_when_the_builder_was_made(tmp_path, monkeypatch):
    """api.md: "relative paths (mesh files, shaders, twins, include directories) resolve against `base_dir`, by
    default the current directory when the builder was made"; to_toml's default `directory` is `base_dir`."""
    project = _project(tmp_path / "project")
    later = tmp_path / "a" / "b" / "c"  # where the builder builds: at another depth, holding none of the files
    later.mkdir(parents=True)
    monkeypatch.chdir(project)
    b = _paths_builder()
    monkeypatch.chdir(later)
    assert b.base_dir.resolve() == project.resolve()
    _assert_paths_of(b.build(), project)
    (project / "saved.toml").write_text(b.to_toml())  # written for base_dir, the folder it was made in
    _assert_paths_of(renderer.scene.load_scene(project / "saved.toml"), project)


@pytest.mark.unit
def test_to_toml_writes_shader_twin_and_include_paths_relative_to_its_directory(tmp_path, monkeypatch):
    """api.md: to_toml writes "paths to meshes, shaders, twins and include folders relative to `directory`, the
    folder the file is to be saved in" - the [shaders] table's vertex shader and twin and an object's own
    fragment shader and twin too."""
    project = _project(tmp_path / "project")
    cwd = tmp_path / "cwd" / "deep"
    cwd.mkdir(parents=True)
    monkeypatch.chdir(cwd)
    b = _paths_builder(project)
    for folder in (tmp_path / "elsewhere" / "x" / "y", project / "sub", tmp_path):
        folder.mkdir(parents=True, exist_ok=True)
        text = b.to_toml(folder)
        data = tomllib.loads(text)
        assert not os.path.isabs(data["shaders"]["vertex"]) and not os.path.isabs(data["objects"][1]["twin"])
        (folder / "scene.toml").write_text(text)
        _assert_paths_of(renderer.scene.load_scene(folder / "scene.toml"), project)


# The table of docs/api.md "A scene built in code": each call and the keys it takes (written here from the doc).
DOC_KEYS = {
    "output": ["width", "height", "background", "samples", "format"],
    "camera": ["projection", "eye", "target", "up", "fov_y", "near", "far", "left", "right", "bottom", "top"],
    "settings": ["precision", "cull", "depth_test", "reversed_z", "camera_relative"],
    "shaders": ["vertex", "fragment", "twin", "defines", "include"],
    "light": ["type", "position", "direction", "color", "intensity", "attenuation", "name"],
    "texture": ["name", "file", "procedural", "size", "squares", "colors", "texels", "filter", "wrap", "srgb",
                "mipmaps"],
    "material": ["name", "ambient", "diffuse", "specular", "shininess", "diffuse_map", "specular_map", "opacity",
                 "blend"],
    "object": ["mesh", "radius", "subdivisions", "size", "vertices", "colors", "normals", "texcoords", "indices",
               "topology", "name", "material", "shading", "transform", "vertex", "fragment", "twin"],
}


@pytest.mark.unit
@pytest.mark.parametrize("call", sorted(DOC_KEYS))
def test_each_call_takes_the_keys_of_its_table_and_returns_the_builder(call):
    """api.md: the table of calls and their keys ("name" for lights and objects: "Objects, lights and materials
    may carry a `name`"; the examples' mesh parameters radius, subdivisions, size); "Each call returns the
    builder, so calls may chain." A key is checked by name at the call, its value at build()."""
    b = SceneBuilder()
    for key in DOC_KEYS[call]:
        assert getattr(b, call)(**{key: 1}) is b, key
    assert getattr(b, call)(**dict.fromkeys(DOC_KEYS[call], 1)) is b


@pytest.mark.unit
def test_the_documented_builder_errors_word_for_word_at_the_line_of_the_call():
    """api.md: "A key the call's table does not have is refused at that call (`InputTypeError`), with the known
    key it most likely misspells; any other mistake is the TOML path's error, raised by `build()` (or the render
    that builds it), located at the line of the call that set the key:
    error: demo.py:12: objects[0].materal: unknown key (did you mean 'material'?)
    error: demo.py:14: objects[1].shading: 'phongg' is not one of phong, blinn, gouraud, flat, unlit (did you
    mean 'phong'?)"."""
    b = _small().material(name="m")
    line = _line()
    with pytest.raises(InputTypeError) as refused:
        b.object(mesh="sphere", materal="m")
    assert _here(refused.value) and str(refused.value) == (
        f"{refused.value.file}:{line}: objects[0].materal: unknown key (did you mean 'material'?)")
    b.object(mesh="sphere", material="m")  # objects[0]: the refused call recorded nothing (the next is objects[1])
    line = sys._getframe().f_lineno + 1
    b.object(mesh="cube", shading="phongg")
    b.object(mesh="cube")
    expected = "objects[1].shading: 'phongg' is not one of phong, blinn, gouraud, flat, unlit (did you mean 'phong'?)"
    for builds in (b.build, lambda: renderer.prepare(b), lambda: renderer.render(b, validation=VALIDATION)):
        with pytest.raises(InputValueError) as refused:
            builds()  # a line other than the one that set the key
        assert _here(refused.value) and str(refused.value) == f"{refused.value.file}:{line}: {expected}"


@pytest.mark.unit
@pytest.mark.parametrize("value", [1j, complex(2, 0), range(3), b"xyz", frozenset({1}), {1, 2}, object()],
                         ids=["complex", "complex-whole", "range", "bytes", "frozenset", "set", "object"])
def test_a_value_toml_cannot_hold_is_refused_at_the_call_that_passed_it(value):
    """api.md: "Values are taken as TOML would hold them ... Anything else (a generator, a set, a complex number,
    an object) is refused at the call that passed it (`InputTypeError`)" - Python's own complex too."""
    b = _small()
    line = _line()
    with pytest.raises(InputTypeError) as refused:
        b.light(type="point", position=[1, 2, value])
    assert _here(refused.value) and refused.value.line == line and refused.value.key == "lights[1].position[2]"


# ---------------------------------------------------------------- colors


TRIANGLE = [[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]]


def _colors(colors, fmt: str):
    b = SceneBuilder().output(width=4, height=4, format=fmt).camera(projection="screen")
    return b.object(vertices=TRIANGLE, colors=colors, shading="unlit").build().objects[0].mesh.colors


@pytest.mark.unit
def test_colors_from_lists_and_float_arrays_are_0_to_1_and_from_integer_arrays_0_to_255():
    """api.md: "Colors from an integer array (`uint8`, as trimesh stores them) are 0-255, scaled to 0-1, and a
    value outside 0-255 is refused; colors from a float array or a list are 0-1 on `rgba8` (a value outside is
    refused, naming the key ...) and taken as they are by the float formats, which keep values beyond 0-1."
    Integers in a list are 0-1 (a list is not an integer array); an integer array is 0-255 on every format."""
    full = np.array([[1.0, 0.0, 0.0, 1.0]] * 3)
    for fmt in ("rgba8", "rgba16f", "rgba32f"):
        assert np.array_equal(_colors([[1, 0, 0]] * 3, fmt), full), fmt  # a list's 1 is full, not 1/255
        for dtype in (np.uint8, np.int64, np.uint16):
            assert np.array_equal(_colors(np.array([[255, 0, 0]] * 3, dtype), fmt), full), (fmt, dtype)
        assert np.array_equal(_colors(np.array([[0, 0, 0, 0]] * 3, np.uint8), fmt), np.zeros((3, 4)))
        for bad in (256, -1):
            with pytest.raises(InputValueError) as refused:
                _colors(np.array([[0, bad, 0]] * 3, np.int64), fmt)
            assert refused.value.key == "objects[0].colors[0][1]" and "0 and 255" in refused.value.message
    # rgba8: 0 and 1 themselves are in, the nearest floats beyond them are out, from a float array and a list.
    assert np.array_equal(_colors(np.array([[1.0, 0.0, 1.0]] * 3), "rgba8"), [[1.0, 0.0, 1.0, 1.0]] * 3)
    for bad in (np.nextafter(1.0, 2.0), np.nextafter(0.0, -1.0), 2):
        for form in (np.array, lambda rows: np.array(rows).tolist()):
            with pytest.raises(InputValueError) as refused:
                _colors(form([[0.5, 0.5, 0.5], [0.5, 0.5, bad], [0.5, 0.5, 0.5]]), "rgba8")
            assert refused.value.key == "objects[0].colors[1][2]", str(refused.value)
    for fmt in ("rgba16f", "rgba32f"):
        beyond = [[-0.5, 1.7, 2.0, 1.0]] * 3
        assert np.array_equal(_colors(np.array(beyond), fmt), beyond) and np.array_equal(_colors(beyond, fmt), beyond)


# ---------------------------------------------------------------- errors from Python calls


@pytest.mark.unit
def test_the_documented_option_errors_word_for_word_at_the_callers_line():
    """api.md's four lines: "error: demo.py:9: render() got an unexpected keyword argument 'wdith' (did you mean
    'width'?)", "output.samples: 2 is not one of 1, 4", "overrides: must be a dict of key path to value
    ({'camera.fov_y': 30}), not list", "include_dirs[0]: must be a path (a string or a pathlib.Path), not int",
    each an InputTypeError or InputValueError as its kind says. None renders: each is refused before a device."""
    b = _small().object(mesh="sphere")
    cases = [(lambda: renderer.render(b, wdith=16), InputTypeError,
              "render() got an unexpected keyword argument 'wdith' (did you mean 'width'?)"),
             (lambda: renderer.render(b, samples=2), InputValueError, "output.samples: 2 is not one of 1, 4"),
             (lambda: renderer.render(b, overrides=[("camera.fov_y", 30)]), InputTypeError,
              "overrides: must be a dict of key path to value ({'camera.fov_y': 30}), not list"),
             (lambda: renderer.render(b, include_dirs=[3]), InputTypeError,
              "include_dirs[0]: must be a path (a string or a pathlib.Path), not int")]
    for call, kind, text in cases:
        with pytest.raises(kind) as refused:
            call()
        assert _here(refused.value), str(refused.value)
        assert str(refused.value) == f"{refused.value.file}:{call.__code__.co_firstlineno}: {text}"


@pytest.mark.unit
def test_a_refused_define_or_include_folder_names_the_argument_not_the_command_lines_option(tmp_path, capsys):
    """api.md: the options are the command line's "by their Python names" and "Errors from Python calls name the
    caller's file and line, the key": a folder that is not one is `include_dirs[i]`, an unusable macro
    `defines['NAME']` (not `-I DIR` / `-D NAME`), from a path and from a SceneBuilder alike; the command line
    keeps its own spelling."""
    from renderer import cli

    scene = tmp_path / "s.toml"
    scene.write_text('[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = "screen"\n[[objects]]\n'
                     f'vertices = {TRIANGLE}\n')
    missing = tmp_path / "nowhere"
    for source in (scene, _small().object(mesh="sphere")):
        for call, text in [
                (lambda source=source: renderer.render(source, include_dirs=[tmp_path, missing]),
                 f"include_dirs[1]: not a directory: {missing}"),
                (lambda source=source: renderer.render(source, defines={"OK": 1, "GL_X": 1}),
                 "defines['GL_X']: 'GL_X' is not a usable macro name (letters, digits, _; not SHADING_*, HAS_*, "
                 "GL_*)")]:
            with pytest.raises(InputValueError) as refused:
                call()
            assert _here(refused.value), str(refused.value)
            assert str(refused.value) == f"{refused.value.file}:{call.__code__.co_firstlineno}: {text}"
    capsys.readouterr()
    code = cli.main(["render", str(scene), "-o", str(tmp_path / "o.png"), "-I", str(missing)])
    assert (code, capsys.readouterr().err) == (2, f"error: command line: -I {missing}: not a directory\n")
    assert not (tmp_path / "o.png").exists()


@pytest.mark.unit
def test_an_unknown_keyword_is_refused_at_the_callers_line_by_every_entry_point(tmp_path):
    """api.md: "Every `InputError` raised is also Python's own kind: `InputTypeError` (a `TypeError`: ... an
    unknown key or keyword argument)"; "Errors from Python calls name the caller's file and line, the key, and
    for an unknown option or key the closest known one" - for render, prepare, compare, Session.render,
    Session.frames and batch alike."""
    b = _small().object(mesh="sphere")
    spec = tmp_path / "spec.toml"
    spec.write_text('[[jobs]]\nscene = "s.toml"\n')
    with renderer.Session() as session:
        calls = [lambda: renderer.render(b, heigth=4), lambda: renderer.prepare(b, heigth=4),
                 lambda: renderer.compare(b, heigth=4), lambda: session.render(b, heigth=4),
                 lambda: next(session.frames(b, 2, heigth=4)), lambda: renderer.batch(str(spec), heigth=4)]
        for call in calls:
            with pytest.raises(InputTypeError) as refused:
                call()
            assert _here(refused.value) and refused.value.line == call.__code__.co_firstlineno, str(refused.value)
            assert refused.value.message.endswith("got an unexpected keyword argument 'heigth' (did you mean "
                                                  "'height'?)"), str(refused.value)
    assert not (tmp_path / "out").exists()


# ---------------------------------------------------------------- updates


def _three() -> SceneBuilder:
    """Three objects, the middle one named: first != last, and names by index around a given one."""
    b = _small()
    b.object(mesh="cube", transform=[{"scale": 0.3}, {"translate": [-1, 0, 0]}])
    b.object(name="mid", mesh="sphere", subdivisions=6, radius=0.4)
    b.object(mesh="cube", transform=[{"scale": 0.3}, {"translate": [1, 0, 0]}])
    return b


@pytest.mark.unit
def test_an_update_returns_the_same_prepared_scene_and_a_partial_camera_keeps_the_rest():
    """api.md: "PreparedScene.update(camera=None, poses=None, frame=None, time=None) -> the same PreparedScene,
    the next frame"; "camera={"eye": ..., "target": ..., "up": ...} (any of the three; the rest stay)"."""
    prepared = renderer.prepare(_three())
    start = prepared.scene.camera
    assert (start.eye, start.target, start.up) == ((0.0, 0.0, 4.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    assert prepared.update(camera={"target": (0.5, 0.25, 0)}) is prepared
    assert (prepared.scene.camera.eye, prepared.scene.camera.target, prepared.scene.camera.up) == (
        (0.0, 0.0, 4.0), (0.5, 0.25, 0.0), (0.0, 1.0, 0.0))
    assert prepared.update(camera={"up": np.array([1, 1, 0])}) is prepared
    assert (prepared.scene.camera.eye, prepared.scene.camera.target, prepared.scene.camera.up) == (
        (0.0, 0.0, 4.0), (0.5, 0.25, 0.0), (1.0, 1.0, 0.0))
    assert prepared.update(camera={"eye": [1, 2, 5]}, frame=3, time=0.5) is prepared
    assert (prepared.scene.camera.eye, prepared.scene.camera.target, prepared.scene.camera.up) == (
        (1.0, 2.0, 5.0), (0.5, 0.25, 0.0), (1.0, 1.0, 0.0))
    assert prepared.update() is prepared and (prepared.scene.frame, prepared.scene.time) == (3, 0.5)
    assert prepared.update(frame=4).scene.time == 0.5  # time stays when only the frame is given


@pytest.mark.unit
def test_poses_by_name_or_index_as_numpy_or_nested_lists_and_unnamed_objects_keep_theirs():
    """api.md: "poses={"ball": M}: an object's world_from_object, a 4x4 matrix (numpy or nested lists), by name
    or index; the object is then as one written with transform = [{matrix = M}]. An object an update does not
    name keeps the pose it had." (objects without a name are object0, object1, ... by index)"""
    from renderer.scene import transforms

    b = _three()
    prepared = renderer.prepare(b)
    original = [o.world_from_object.copy() for o in prepared.scene.objects]
    m0 = transforms.compose(transforms.rotate((0, 1, 1), 25), transforms.translate((0.2, -0.1, 0.3)))
    m2 = transforms.translate((0.75, 0.5, -0.25)) @ transforms.scale((0.5, 0.25, 2.0))
    prepared.update(poses={0: m0.tolist()})  # by index, as nested lists
    prepared.update(poses={"object2": m2})  # by the name its index gives it, as numpy
    after = [o.world_from_object for o in prepared.scene.objects]
    written = renderer.prepare(b, overrides={"objects.0.transform": [{"matrix": m0.tolist()}],
                                             "objects.2.transform": [{"matrix": m2.tolist()}]}).scene
    assert np.array_equal(after[0], written.objects[0].world_from_object)  # kept through the second update
    assert np.array_equal(after[1], original[1])  # never named
    assert np.array_equal(after[2], written.objects[2].world_from_object)
    prepared.update(poses={"mid": np.asarray(m2, np.float32)})
    assert np.array_equal(prepared.scene.objects[1].world_from_object, np.asarray(m2, np.float32).astype(np.float64))
    assert np.array_equal(prepared.scene.objects[0].world_from_object, after[0])


@pytest.mark.unit
def test_a_bad_update_names_the_callers_line_and_changes_nothing():
    """api.md: "An update rewrites only the uniforms: the scene is not validated again (only the arguments are
    checked, with errors at the caller's line)". The poses of other objects in the same update are not applied."""
    prepared = renderer.prepare(_three())
    before = prepared.scene
    cases = [(lambda: prepared.update(poses={"mid": np.eye(4), "nope": np.eye(4)}), "poses['nope']"),
             (lambda: prepared.update(poses={"object0": np.eye(4), 3: np.eye(4)}), "poses[3]"),
             (lambda: prepared.update(camera={"eye": (0, 0, 1), "target": (0, 0, 1)}), "camera"),
             (lambda: prepared.update(camera=np.diag([1.0, 1.0, 1.0, 2.0])), "camera"),
             (lambda: prepared.update(frame=-1), "frame"),
             (lambda: prepared.update(time=float("inf")), "time")]
    for call, key in cases:
        with pytest.raises(InputError) as refused:
            call()
        err = refused.value
        assert _here(err) and (err.line, err.key) == (call.__code__.co_firstlineno, key), str(err)
        assert prepared.scene is before
    with pytest.raises(InputValueError):
        prepared.update(poses={3: np.eye(4)})  # 0-2: the edge refused, the last index taken
    prepared.update(poses={2: np.eye(4)})
    assert np.array_equal(prepared.scene.objects[2].world_from_object, np.eye(4))


# ---------------------------------------------------------------- outputs=


def _wall(projection: str = "perspective", reversed_z: bool = False, shading: str = "phong") -> SceneBuilder:
    """A quad z = -2 over the left half of the view of a camera at the origin looking down -z: the right half
    is background."""
    b = SceneBuilder().output(width=16, height=12)
    if projection == "perspective":
        b.camera(projection="perspective", eye=[0, 0, 0], target=[0, 0, -1], fov_y=60, near=1, far=3)
    else:
        b.camera(projection="orthographic", eye=[0, 0, 0], target=[0, 0, -1], left=-1, right=1, bottom=-1, top=1,
                 near=1, far=5)
    b.settings(reversed_z=reversed_z).light(type="directional", direction=[0, 0, -1])
    b.object(vertices=[[-9, -9, -2], [0, -9, -2], [0, 9, -2], [-9, 9, -2]], normals=[[0, 0, 1]] * 4,
             indices=[0, 1, 2, 0, 2, 3], shading=shading)
    return b


@pytest.mark.analytic
@pytest.mark.parametrize("backend", ["vulkan", "reference"])
@pytest.mark.parametrize("projection, far", [("perspective", 3.0), ("orthographic", 5.0)])
def test_the_background_keeps_the_clear_depth_gives_far_and_id_and_normal_0(backend, projection, far):
    """api.md: depth - "the background keeps the clear value, 1 (0 with `reversed_z`)"; linear_depth - "the
    background gives `far`" ("for an orthographic camera too"); object_id - "0 for the background"; normal - "0
    for the background". The object's own pixels beside them: its depth, linear depth 2, id 1, normal +z."""
    for reversed_z in (False, True):
        out = renderer.render(_wall(projection, reversed_z), backend=backend, validation=VALIDATION,
                              outputs=("depth", "normal", "object_id"))
        background, wall = (slice(None), slice(9, None)), (slice(None), slice(0, 7))
        assert np.all(out["depth"][background] == np.float32(0.0 if reversed_z else 1.0)), reversed_z
        assert np.all(out["linear_depth"][background] == np.float32(far)), (reversed_z, out["linear_depth"][0])
        assert np.all(out["object_id"][background] == 0) and np.all(out["normal"][background] == 0)
        assert np.all(out["object_id"][wall] == 1) and np.all(out["linear_depth"][wall] == np.float32(2.0))
        assert np.all(out["normal"][wall] == np.float32([0, 0, 1]))
        assert out["object_id"].dtype == np.uint16 and out["linear_depth"].dtype == np.float32
        assert out["linear_depth"].shape == out["depth"].shape == (12, 16)


@pytest.mark.analytic
def test_the_screen_cameras_linear_depth_is_its_depth():
    """api.md: "the `screen` camera has no view space, its linear depth is `depth`"."""
    b = SceneBuilder().output(width=16, height=12).camera(projection="screen")
    b.object(vertices=[[0, 0, 0.25], [16, 0, 0.5], [0, 12, 0.75]], shading="unlit")
    out = renderer.render(b, validation=VALIDATION, outputs="depth")
    assert out["linear_depth"].dtype == np.float32
    assert np.array_equal(out["linear_depth"], out["depth"])
    covered = out["depth"] < 1
    assert covered.any() and (~covered).any() and len(np.unique(out["depth"][covered])) > 3


@pytest.mark.analytic
def test_the_normal_output_is_the_interpolated_world_normal_of_phong_and_blinn_only():
    """api.md: normal - "the world-space normal the fragment stage interpolates (`world_normal` ...: not
    normalized); 0 for the background and for objects whose shading interpolates no normal (gouraud and flat
    light at the vertices, unlit has none)"."""
    for shading in ("phong", "blinn", "gouraud", "flat", "unlit"):
        out = renderer.render(_wall(shading=shading), validation=VALIDATION, outputs=("normal", "object_id"))
        assert out["normal"].shape == (12, 16, 3) and out["normal"].dtype == np.float32
        expected = [0, 0, 1] if shading in ("phong", "blinn") else [0, 0, 0]
        assert np.all(out["normal"][out["object_id"] == 1] == np.float32(expected)), shading
    ball = _small().object(mesh="sphere", subdivisions=3, shading="phong")
    lengths = np.linalg.norm(renderer.render(ball, validation=VALIDATION, outputs="normal")["normal"], axis=-1)
    assert lengths.max() > 0.9 and lengths[lengths > 0].min() < 0.95  # between the vertices' unit normals


@pytest.mark.analytic
def test_unnamed_objects_are_named_by_index_and_ids_are_scene_order_plus_one():
    """api.md: object_id - "the object index + 1 of the depth test's winner (scene order), 0 for the
    background"; object_names - "{id: the object's `name`} (unnamed objects are `object0`, `object1`, ...)".
    The first object is in front of the second where they overlap: the winner is not the last drawn."""
    b = SceneBuilder().output(width=16, height=12)
    b.camera(projection="orthographic", eye=[0, 0, 0], target=[0, 0, -1], left=-8, right=8, bottom=-6, top=6,
             near=0.5, far=10)

    def quad(x0, x1, z, **keys):
        b.object(vertices=[[x0, -6, z], [x1, -6, z], [x1, 6, z], [x0, 6, z]], indices=[0, 1, 2, 0, 2, 3],
                 shading="unlit", **keys)

    quad(-8, -2, -1)  # object0: in front, overlapping the next one over x in [-4, -2]
    quad(-4, 2, -3, name="b")
    quad(4, 8, -2)  # object2
    for backend in ("vulkan", "reference"):
        out = renderer.render(b, backend=backend, validation=VALIDATION, outputs="object_id")
        assert out["object_names"] == {1: "object0", 2: "b", 3: "object2"}, backend
        row = out["object_id"][6]
        assert row.tolist() == [1] * 6 + [2] * 4 + [0] * 2 + [3] * 4, (backend, row.tolist())


@pytest.mark.analytic
def test_the_camera_matrices_are_float64_in_vulkan_clip_space_reversed_z_included():
    """api.md: "`clip_from_world`, `view_from_world`, `clip_from_view` | always | (4, 4) float64, column vectors
    (clip = clip_from_world @ [x, y, z, 1]), reversed Z included; Vulkan clip space: y down, z in [0, w]";
    "`viewport` | always | (0, 0, W, H, 0, 1)"."""
    for reversed_z in (False, True):
        out = renderer.render(_wall(reversed_z=reversed_z), validation=VALIDATION, outputs="color")
        assert set(out) == {"color", "clip_from_world", "view_from_world", "clip_from_view", "viewport"}
        for key in ("clip_from_world", "view_from_world", "clip_from_view"):
            assert out[key].shape == (4, 4) and out[key].dtype == np.float64, key
        assert out["viewport"].tolist() == [0, 0, 16, 12, 0, 1]

        def clip(point, out=out):
            return out["clip_from_world"] @ np.array([*point, 1.0])

        up, right = clip([0, 0.5, -2]), clip([0.5, 0, -2])
        assert up[1] < 0 and abs(up[0]) < 1e-12 and right[0] > 0 and abs(right[1]) < 1e-12  # y down, x right
        near, far = clip([0, 0, -1]), clip([0, 0, -3])  # near = 1, far = 3
        assert near[2] == pytest.approx(near[3] if reversed_z else 0.0, abs=1e-12), reversed_z
        assert far[2] == pytest.approx(0.0 if reversed_z else far[3], abs=1e-12), reversed_z


# ---------------------------------------------------------------- images


@pytest.mark.parity
def test_images_are_height_width_4_of_the_formats_dtype_row_0_at_the_top():
    """api.md: "Images are (height, width, 4) numpy arrays: `uint8` for `rgba8` scenes, `float16` / `float32` for
    `rgba16f` / `rgba32f` ..., row 0 at the top" - a quad above the camera's axis covers the top rows."""
    b = SceneBuilder().output(width=16, height=12, background=[0, 0, 0, 1])
    b.camera(projection="perspective", eye=[0, 0, 0], target=[0, 0, -1], fov_y=60, near=1, far=3)
    b.object(vertices=[[-9, 0.2, -2], [9, 0.2, -2], [9, 9, -2], [-9, 9, -2]], indices=[0, 1, 2, 0, 2, 3],
             colors=[[1, 1, 1]] * 4, shading="unlit")
    for fmt, dtype, white in (("rgba8", np.uint8, 255), ("rgba16f", np.float16, 1.0), ("rgba32f", np.float32, 1.0)):
        for backend in ("vulkan", "reference"):
            image = renderer.render(b, backend=backend, validation=VALIDATION, overrides={"output.format": fmt})
            assert image.shape == (12, 16, 4) and image.dtype == dtype, (fmt, backend)
            assert np.all(image[:3, :, :3] == white) and np.all(image[-3:, :, :3] == 0), (fmt, backend)


@pytest.mark.parity
def test_the_options_apply_to_a_path_and_a_builder_through_every_entry_point(tmp_path, monkeypatch):
    """api.md: "`options` are the command line's, by their Python names: `overrides` ..., `defines` (as `-D`),
    `include_dirs` (as `-I`), `width`, `height`, `samples`, `precision`. They apply to paths and builders" - for
    render, Session.render, Session.frames (both forms), compare and prepare alike."""
    project = tmp_path / "project"
    (project / "inc").mkdir(parents=True)
    b = _small(40, 30).material(name="m", shininess=8).object(mesh="sphere", subdivisions=6, material="m")
    (project / "s.toml").write_text(b.to_toml(project))
    elsewhere = tmp_path / "run" / "here"
    elsewhere.mkdir(parents=True)
    monkeypatch.chdir(elsewhere)
    size = {"width": 16, "height": 12}
    for scene in (project / "s.toml", str(project / "s.toml"), b):
        assert renderer.render(scene, validation=VALIDATION, **size).shape == (12, 16, 4)
        with renderer.Session(validation=VALIDATION) as session:
            assert session.render(scene, samples=4, **size).shape == (12, 16, 4)
            assert session.details["key"].samples == 4
            assert session.render(scene, **size).shape == (12, 16, 4) and session.details["key"].samples == 1
            assert [i.shape for i in session.frames(scene, 2, orbit=30, **size)] == [(12, 16, 4)] * 2
            assert [i.shape for i in session.frames(scene, [{}, {"frame": 1}], **size)] == [(12, 16, 4)] * 2
        report = renderer.compare(scene, **size)
        assert report["stages"]["color"]["elements"] == 16 * 12 * 4
        prepared = renderer.prepare(scene, samples=4, precision="fp16", overrides={"materials.m.shininess": 48},
                                    defines={"STEPS": 3}, include_dirs=[project / "inc"], **size)
        built = prepared.scene
        assert (built.output.width, built.output.height, built.output.samples) == (16, 12, 4)
        assert built.render.precision == "fp16" and built.materials[0].shininess == 48
        assert ("STEPS", "3") in built.defines and built.include_dirs == (project / "inc",)


@pytest.mark.parity
def test_a_process_renders_with_one_driver_and_naming_another_later_is_refused(tmp_path, monkeypatch):
    """api.md: "`driver` is `--driver` ..., chosen before the process's first Vulkan instance; a process renders
    with one driver, and naming another one later is an error" - the same ICD copied elsewhere is another
    driver; the one in use, named again, is not."""
    from renderer import api, drivers

    for variable in (*drivers.LOADER_VARIABLES, "RENDERER_DRIVER"):  # restored after the test, whatever happens
        if variable in os.environ:
            monkeypatch.setenv(variable, os.environ[variable])
        else:
            monkeypatch.setenv(variable, "")  # recorded as unset, so that teardown removes it again
            monkeypatch.delenv(variable)
    b = _small().object(mesh="cube")
    with renderer.Session(validation=VALIDATION) as session:
        first = session.render(b)
    in_use = drivers.in_use()
    assert in_use is not None and Path(in_use).is_file()  # the renderer names the loader its driver's ICD
    other = tmp_path / "other" / Path(in_use).name
    other.parent.mkdir()
    shutil.copy(in_use, other)
    line = _line()
    with pytest.raises(InputValueError) as refused:
        renderer.render(b, driver=str(other))
    assert _here(refused.value) and (refused.value.line, refused.value.key) == (line, "driver")
    assert "one driver per process" in refused.value.message
    assert drivers.in_use() == in_use
    opened = api._driver_opened[0]  # the driver this process renders with, named again: taken
    if Path(opened).is_file():
        assert np.array_equal(renderer.render(b, driver=opened, validation=VALIDATION), first)


# ---------------------------------------------------------------- Session.frames over updates


@pytest.mark.parity
def test_frames_reads_one_update_ahead_and_every_image_is_a_new_array():
    """api.md: "`session.frames(prepared, updates)` ... yields one image per update, two frames in flight; it
    works on a copy, so `prepared` itself is left as it was, and it reads the iterable one frame ahead of the
    images it hands out. ... Each image is a new array the caller may keep." - and `session.render(prepared)`'s
    too."""
    prepared = renderer.prepare(_three())
    scene = prepared.scene
    read: list[int] = []

    def updates():
        for k in range(5):
            read.append(k)
            yield {"camera": {"eye": (0.4 * k - 0.8, 0.2 * k, 4)}, "poses": {"mid": np.eye(4) * [1, 1, 1, 1]}}

    with renderer.Session(validation=VALIDATION) as session:
        images, seen = [], []
        for image in session.frames(prepared, updates()):
            seen.append(len(read))
            images.append(image)
        assert seen == [2, 3, 4, 5, 5]
        assert prepared.scene is scene
        copies = [i.copy() for i in images]
        kept = session.render(prepared)
        kept_copy = kept.copy()
        again = session.render(prepared.update(camera={"eye": (1.5, 1, 4)}))
    assert len({i.tobytes() for i in copies}) == 5  # five different frames, first != last
    assert all(np.array_equal(i, c) for i, c in zip(images, copies, strict=True))
    assert np.array_equal(kept, kept_copy) and not np.array_equal(again, kept)


# ---------------------------------------------------------------- renderer.batch


@pytest.mark.unit
def test_batch_refuses_bad_input_at_the_callers_line_and_reads_job_paths_from_the_working_directory(
        tmp_path, monkeypatch):
    """api.md: "Paths in job tables are relative to the current directory"; "Bad input (the SPEC, a job table,
    an option) raises `InputError` at the caller's line". batch.md: "a folder that does not exist is an invalid
    SPEC". The folder `data` is beside this test file, not in the working directory: refused."""
    work = tmp_path / "w" / "deeper"
    work.mkdir(parents=True)
    (work / "s.toml").write_text("[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = \"screen\"\n")
    assert (HERE.parent / "data").is_dir()
    monkeypatch.chdir(work)
    cases = [(lambda: renderer.batch([{"scene": "s.toml", "include": ["data"]}]), "jobs[0].include[0]"),
             (lambda: renderer.batch([{"scene": "s.toml"}, {"scene": _small(), "swep": {}}]), "jobs[1].swep"),
             (lambda: renderer.batch([{"scene": "s.toml", "width": 0}]), "jobs[0].width"),
             (lambda: renderer.batch([{"scene": "s.toml"}], workers="2"), "workers"),
             (lambda: renderer.batch([{"scene": "s.toml"}], validation=1), "validation")]
    for call, key in cases:
        with pytest.raises(InputError) as refused:
            call()
        err = refused.value
        assert isinstance(err, TypeError | ValueError) and _here(err), str(err)
        assert (err.line, err.key) == (call.__code__.co_firstlineno, key), str(err)
    assert sorted(p.name for p in work.iterdir()) == ["s.toml"]


@pytest.mark.parity
def test_batch_over_job_tables_names_builders_by_index_and_leaves_nothing_on_disk(tmp_path, monkeypatch):
    """api.md: "`scene` may also be a `SceneBuilder` (written with `to_toml` to a temporary folder; its default
    name is `job<index>`). Paths in job tables are relative to the current directory." "It returns batch.json's
    records, in order ... without [outdir], each record has `image`, the PNG's pixels as a numpy array, and
    nothing is left on disk." batch.md: `include` is recorded as the job's include folders."""
    import tempfile

    project = tmp_path / "project" / "scenes"
    project.mkdir(parents=True)
    (project / "s.toml").write_text("[output]\nwidth = 8\nheight = 6\n[camera]\nprojection = \"screen\"\n"
                                    "[[objects]]\nvertices = [[0, 0, 0.5], [8, 0, 0.5], [0, 6, 0.5]]\n")
    work = tmp_path / "work" / "a" / "b"
    (work / "inc").mkdir(parents=True)
    monkeypatch.chdir(work)
    private_tmp = tmp_path / "tmp"
    private_tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(private_tmp))
    b = _small(12, 10).object(mesh="cube", transform=[{"rotate": [[1, 1, 0], 30]}])
    records = renderer.batch([{"scene": "../../../project/scenes/s.toml", "include": ["inc"]}, {"scene": b},
                              {"scene": b, "name": "named"}, {"scene": b, "set": {"camera.fov_y": 60}}],
                             workers=1, validation=VALIDATION)
    assert [r["id"] for r in records] == ["s", "job1", "named", "job3"]
    assert [r["status"] for r in records] == ["ok"] * 4, [r["error"] for r in records]
    assert records[0]["include"] == [str(work / "inc")] and records[0]["scene"] == "../../../project/scenes/s.toml"
    assert all("path" not in r for r in records)
    assert records[0]["image"].shape == (6, 8, 4) and records[0]["image"].dtype == np.uint8
    expected = renderer.render(b, validation=VALIDATION)
    assert np.array_equal(records[1]["image"], expected) and np.array_equal(records[2]["image"], expected)
    assert not np.array_equal(records[3]["image"], expected)
    assert sorted(p.name for p in work.iterdir()) == ["inc"] and list((work / "inc").iterdir()) == []
    assert [p.name for p in private_tmp.iterdir() if p.name.startswith("renderer-batch")] == []


@pytest.mark.unit
def test_the_version_is_the_installed_packages():
    """api.md: "`renderer.__version__` is the installed package's version"."""
    from importlib.metadata import version

    assert renderer.__version__ == version("renderer")


# ---------------------------------------------------------------- every InputError is Python's own kind


@pytest.mark.unit
def test_every_input_error_is_a_type_or_a_value_error(tmp_path, monkeypatch):
    """api.md: "Every `InputError` raised is also Python's own kind: `InputTypeError` (a `TypeError`: a value of
    the wrong type, an unknown key or keyword argument) or `InputValueError` (a `ValueError`: a value out of
    range or not one of the choices)" - also where a refusal is not a key's: a missing or malformed file, a
    define or an include folder of the options, geometry beyond float32, an orbit of a view_from_world camera."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.toml").write_text("[output\nwidth = 3\n")
    far = _small().object(vertices=[[0, 0, 0], [1e39, 0, 0], [0, 1, 0]])
    view = SceneBuilder().output(width=8, height=6).camera(
        projection="perspective", view_from_world=np.eye(4).tolist(), fov_y=40, near=0.5, far=10).object(mesh="cube")
    cases = [(lambda: renderer.prepare("missing.toml"), ValueError),
             (lambda: renderer.prepare("bad.toml"), ValueError),
             (lambda: renderer.prepare(_small().object(mesh="cube"), defines={"1X": 2}), ValueError),
             (lambda: renderer.prepare(_small().object(mesh="cube"), include_dirs=["nowhere"]), ValueError),
             (lambda: renderer.prepare(far), ValueError),
             (lambda: next(renderer.Session(backend="reference").frames(view, 3, orbit=90)), ValueError)]
    for call, kind in cases:
        with pytest.raises(InputError) as caught:
            call()
        assert isinstance(caught.value, kind) and isinstance(caught.value, InputValueError), caught.value


@pytest.mark.unit
@pytest.mark.parametrize("call, kind", [
    (lambda p: p.update(frame="3"), InputTypeError), (lambda p: p.update(frame=1.5), InputTypeError),
    (lambda p: p.update(frame=-1), InputValueError), (lambda p: p.update(time="x"), InputTypeError),
    (lambda p: p.update(time=float("nan")), InputValueError),
    (lambda p: p.update(camera={"eye": "abc"}), InputTypeError),
    (lambda p: p.update(camera={"eye": [1, [2, 3]]}), InputTypeError),
    (lambda p: p.update(camera={"eye": [1, 2]}), InputValueError),
    (lambda p: p.update(camera={"eyes": [0, 0, 4]}), InputTypeError),
    (lambda p: next(renderer.Session(backend="reference").frames(p, "x")), InputTypeError),
    (lambda p: next(renderer.Session(backend="reference").frames(p, 1.5)), InputTypeError),
    (lambda p: next(renderer.Session(backend="reference").frames(p, 0)), InputValueError),
    (lambda p: next(renderer.Session(backend="reference").frames(p, 3, orbit="90")), InputTypeError),
    (lambda p: next(renderer.Session(backend="reference").frames(p, 3, fps="30")), InputTypeError),
    (lambda p: next(renderer.Session(backend="reference").frames(p, 3, fps=0)), InputValueError)])
def test_a_wrong_type_is_a_type_error_and_a_wrong_value_a_value_error(call, kind):
    """api.md: `InputTypeError` for a value of the wrong type or an unknown key, `InputValueError` for a value
    out of range: the arguments of update() and Session.frames() too."""
    prepared = renderer.prepare(_small().object(mesh="cube"))
    with pytest.raises(kind):
        call(prepared)


@pytest.mark.unit
def test_a_misspelt_update_argument_names_the_callers_line_and_the_likeliest_one():
    """api.md: "Errors from Python calls name the caller's file and line, the key, and for an unknown option or
    key the closest known one"."""
    prepared = renderer.prepare(_small().object(mesh="cube"))
    line = _line()
    with pytest.raises(InputTypeError) as caught:
        prepared.update(camra={"eye": [0, 0, 5]})
    assert _here(caught.value) and caught.value.line == line
    assert caught.value.message == "update() got an unexpected keyword argument 'camra' (did you mean 'camera'?)"


@pytest.mark.unit
def test_overrides_address_unnamed_objects_and_lights_by_the_names_they_are_given():
    """api.md: "objects without one are `object0`, `object1`, ... by index, lights `light0`, ...); overrides
    address them by name as by index"; an entry given a name answers to that one only."""
    b = _small().light(type="directional", direction=[0, 0, -1], name="sun")
    b.object(mesh="cube").object(mesh="sphere", name="ball").object(mesh="cube")
    scene = renderer.prepare(b, overrides={"objects.object2.shading": "flat", "lights.light0.intensity": 0.25,
                                           "objects.ball.shading": "gouraud", "lights.sun.intensity": 0.5}).scene
    assert [o.shading for o in scene.objects] == ["phong", "gouraud", "flat"]
    assert [light.intensity for light in scene.lights] == [0.25, 0.5]
    with pytest.raises(InputValueError, match=r"objects has no entry named 'object1'"):
        renderer.prepare(_small().object(mesh="cube").object(mesh="cube", name="b"),
                         overrides={"objects.object1.shading": "flat"})  # index 1 is named 'b'


@pytest.mark.unit
def test_object_ids_allow_65534_objects_and_refuse_65535():
    """api.md: `object_id` is "(H, W) uint16: the object index + 1 of the depth test's winner (scene order), 0 for
    the background (so at most 65,534 objects)": the check at its edge (a stand-in scene: only its count
    matters, and a real one of 65,535 objects takes minutes to load)."""
    import types

    from renderer.outputs import check_scene

    def scene_of(n):
        return types.SimpleNamespace(objects=[None] * n, render=types.SimpleNamespace(depth_test=True))

    check_scene(scene_of(65_534), ("color", "object_id"))
    check_scene(scene_of(65_535), ("color", "depth"))  # only the ids have the limit
    with pytest.raises(InputValueError, match="at most 65534 objects, the scene has 65535"):
        check_scene(scene_of(65_535), ("color", "object_id"))
