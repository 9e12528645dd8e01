"""The Python API and the scene builder: same validation as TOML, errors at the caller's line, the
README's and docs/api.md's examples run as written (tier: unit + a few small renders)."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import renderer
from renderer.errors import InputError
from renderer.scene import parse_scene
from renderer.scene.builder import SceneBuilder

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
HERE = Path(__file__).name

TOML = """
[output]
width = 40
height = 30
background = [0.1, 0.1, 0.12, 1]
[camera]
projection = "perspective"
eye = [0, 1, 4]
target = [0, 0, 0]
fov_y = 40
near = 0.1
far = 10
[render]
cull = "back"
[[lights]]
type = "point"
position = [2, 3, 4]
[[materials]]
name = "red"
diffuse = [0.8, 0.1, 0.1]
specular = [0.5, 0.5, 0.5]
[[objects]]
mesh = "sphere"
subdivisions = 12
material = "red"
transform = [{rotate = {axis = [0, 1, 0], degrees = 30}}, {translate = [0.2, 0, 0]}]
[[objects]]
vertices = [[-2, -1, -1], [2, -1, -1], [0, 1, -1]]
colors = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
shading = "unlit"
"""


def builder_of(data: dict) -> SceneBuilder:
    """The builder calls that say what `data` (a parsed TOML scene) says."""
    b = SceneBuilder()
    calls = {"output": b.output, "camera": b.camera, "render": b.settings, "shaders": b.shaders}
    arrays = {"lights": b.light, "materials": b.material, "objects": b.object}
    for key, value in data.items():
        if key in calls:
            calls[key](**value)
        else:
            for entry in value:
                arrays[key](**entry)
    return b


def test_the_builder_and_the_toml_file_make_the_same_scene():
    from_toml = parse_scene(TOML, "s.toml")
    built = builder_of(tomllib.loads(TOML)).build()
    for a, b in ((from_toml, built),):
        assert (a.output, a.camera, a.render, a.lights, a.materials) == (b.output, b.camera, b.render, b.lights,
                                                                         b.materials)
        for oa, ob in zip(a.objects, b.objects, strict=True):
            assert (oa.name, oa.material, oa.shading) == (ob.name, ob.material, ob.shading)
            np.testing.assert_array_equal(oa.world_from_object, ob.world_from_object)
            np.testing.assert_array_equal(oa.mesh.positions, ob.mesh.positions)


def test_numpy_values_are_taken_as_the_format_takes_arrays():
    b = builder_of(tomllib.loads(TOML))
    b.object(vertices=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32), shading="unlit",
             colors=(np.ones((3, 3)) * 0.5), name="numpy")
    scene = b.build()
    assert scene.objects[2].name == "numpy" and scene.objects[2].mesh.positions.dtype == np.float64
    np.testing.assert_array_equal(scene.objects[2].mesh.colors[:, :3], 0.5)


@pytest.mark.parametrize("change, key, words", [
    (lambda b: b.object(mesh="sphere", shading="phongg"), "objects[2].shading", "did you mean 'phong'"),
    (lambda b: b.material(name="red"), "materials[1].name", "defined twice"),
    (lambda b: b.light(type="point", position=[0, 0, float("nan")]), "lights[1].position[2]", "finite"),
    (lambda b: b.object(mesh="sphere", material="blue"), "objects[2].material", "unknown material 'blue'"),
    (lambda b: b.object(vertices=np.zeros((4, 3)), indices=[0, 1, 9]), "objects[2].indices[2]", "out of range"),
])
def test_a_mistake_in_code_is_the_toml_error_at_the_callers_line(change, key, words):
    b = builder_of(tomllib.loads(TOML))
    change(b)  # the builder call is in the lambda, on its line of the parameter list
    line = change.__code__.co_firstlineno
    with pytest.raises(InputError) as info:
        b.build()
    err = info.value
    assert Path(err.file).resolve() == Path(__file__).resolve() and (err.line, err.key) == (line, key)
    assert words in err.message, str(err)
    assert str(err).startswith(f"{err.file}:{line}: {key}: ")


def test_the_same_mistake_gets_the_same_message_from_toml_and_from_code():
    bad_toml = TOML.replace('shading = "unlit"', 'shading = "unlitt"')
    with pytest.raises(InputError) as from_toml:
        parse_scene(bad_toml, "s.toml")
    with pytest.raises(InputError) as from_code:
        builder_of(tomllib.loads(bad_toml)).build()
    assert from_toml.value.message == from_code.value.message
    assert from_toml.value.key == from_code.value.key == "objects[1].shading"
    assert from_toml.value.line == bad_toml.splitlines().index('shading = "unlitt"') + 1
    assert Path(from_code.value.file).name == HERE


def test_overrides_defines_and_size_options_apply_like_the_command_line():
    b = builder_of(tomllib.loads(TOML))
    scene = renderer.prepare(b, overrides={"materials.0.shininess": 64}, width=20, samples=4).scene
    assert scene.output.width == 20 and scene.output.samples == 4 and scene.materials[0].shininess == 64
    line = sys._getframe().f_lineno + 2
    with pytest.raises(InputError) as info:
        renderer.prepare(b, overrides={"output.samples": 3})
    # The caller's line, not the command line's; a number shown as a number.
    assert (Path(info.value.file).name, info.value.line, info.value.key, info.value.message) == (
        HERE, line, "output.samples", "3 is not one of 1, 4")
    assert isinstance(info.value, ValueError)
    with pytest.raises(InputError, match="already validated"):
        renderer.render(b.build(), width=10)
    with pytest.raises(InputError, match="not int"):
        renderer.render(42)


def test_render_returns_the_image_of_either_backend(tmp_path):
    b = builder_of(tomllib.loads(TOML))
    image = renderer.render(b)
    assert image.shape == (30, 40, 4) and image.dtype == np.uint8
    (tmp_path / "s.toml").write_text(TOML)
    np.testing.assert_array_equal(image, renderer.render(tmp_path / "s.toml"))
    reference = renderer.render(str(tmp_path / "s.toml"), backend="reference")
    assert np.abs(reference.astype(int) - image).max() <= 1


def test_a_session_renders_a_turntable_like_the_cli(tmp_path):
    b = builder_of(tomllib.loads(TOML))
    with renderer.Session() as fresh:
        fresh.render(b, width=16, height=12)
        first_build = fresh.details["stats"]["pipelines_built"]  # what the scene needs, built from nothing
    with renderer.Session() as session:
        frames, built = [], []
        for frame in session.frames(b, 3, orbit=90, width=16, height=12):
            frames.append(frame)
            built.append(session.details["stats"]["pipelines_built"])
        again = session.render(b, width=16, height=12)
        # The first frame builds every pipeline; an orbit changes only the camera, so the rest reuse them.
        assert first_build >= 1 and built == [first_build, 0, 0] and session.details["stats"]["pipelines_built"] == 0
    assert len(frames) == 3 and not np.array_equal(frames[0], frames[1])
    np.testing.assert_array_equal(frames[0], again)  # frame 0 of an orbit is the scene itself
    (tmp_path / "s.toml").write_text(TOML.replace("width = 40", "width = 16").replace("height = 30", "height = 12"))
    out = tmp_path / "f_%d.png"
    proc = subprocess.run([sys.executable, "-m", "renderer", "render", tmp_path / "s.toml", "-o", str(out),
                           "--frames", "3", "--orbit", "90"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    from PIL import Image

    np.testing.assert_array_equal(np.asarray(Image.open(tmp_path / "f_2.png")), frames[2])
    with renderer.Session() as session:
        for frames, options, words in ((0, {}, "positive integer"), (2, {"fps": 0}, "fps must be a finite number > 0"),
                                       (2, {"orbit": "90"}, "orbit must be a finite number")):
            with pytest.raises(InputError, match=words):
                next(session.frames(b, frames, **options))


def test_compare_returns_the_report():
    b = builder_of(tomllib.loads(TOML))
    report = renderer.compare(b, width=16, height=12)
    assert report["equivalent"] is True and set(report["stages"]) >= {"vertex", "coverage", "color"}
    assert report["scene"].endswith(HERE)


def test_the_package_lists_its_api_and_compare_is_a_function():
    import importlib
    import pydoc
    import types

    from renderer import api

    assert isinstance(renderer.compare, types.FunctionType) and renderer.compare is api.compare
    assert not any(type(m) is not types.ModuleType for n, m in sys.modules.items() if n.startswith("renderer"))
    listed = set(dir(renderer))
    assert set(renderer.__all__) == {"render", "Session", "compare", "prepare", "batch", "SceneBuilder",
                                     "InputError", "InputTypeError", "InputValueError", "RenderError"} <= listed
    assert isinstance(renderer.batch, types.FunctionType)  # the function, also once its package is imported
    importlib.import_module("renderer.batching.run")
    assert isinstance(renderer.batch, types.FunctionType)
    assert "__version__" in listed and re.fullmatch(r"\d+\.\d+.*", renderer.__version__)
    text = pydoc.render_doc(renderer, renderer=pydoc.plaintext)
    for name in renderer.__all__:
        assert re.search(rf"^ {{4}}{name}\b", text, re.M) or re.search(rf"^ {{4}}class {name}\b", text, re.M), name
    with pytest.raises(AttributeError, match="no attribute 'Renderer'"):
        renderer.Renderer  # noqa: B018 -- the attribute lookup is the test


def test_import_renderer_stays_light():
    code = "import sys, renderer; print(sorted(m for m in ('numpy', 'vulkan', 'renderer.scene') if m in sys.modules))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.stdout.strip() == "[]", proc.stdout + proc.stderr


def _python_blocks(path: Path) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", path.read_text(), flags=re.S | re.M)


@pytest.mark.parametrize("doc", ["README.md", "docs/api.md"])
def test_the_documented_examples_run_as_written(doc, tmp_path):
    blocks = _python_blocks(ROOT / doc)
    assert blocks, f"{doc} has no python example"
    (tmp_path / "scenes").symlink_to(ROOT / "scenes")
    script = tmp_path / "example.py"
    script.write_text("\n\n".join(blocks))
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_the_readmes_scene_examples_are_valid_scenes():
    blocks = re.findall(r"^```toml\n(.*?)^```", (ROOT / "README.md").read_text(), flags=re.S | re.M)
    scenes = [b for b in blocks if "[output]" in b]
    assert scenes
    for text in scenes:
        scene = parse_scene(text, "README.md", base_dir=ROOT / "scenes")
        assert scene.output.width > 0 and scene.objects


def test_include_dirs_take_strings_and_paths_as_dash_i_does(tmp_path):
    """docs/api.md: `include_dirs` (as `-I`): folder paths, a string or a pathlib.Path each."""
    from test_scene_validation import BASE

    (tmp_path / "s.toml").write_text(BASE)
    (tmp_path / "inc").mkdir()
    prepared = renderer.prepare(tmp_path / "s.toml", include_dirs=[tmp_path / "inc", str(tmp_path)])
    assert prepared.scene.include_dirs == (tmp_path / "inc", tmp_path)
    with pytest.raises(InputError) as refused:
        renderer.prepare(tmp_path / "s.toml", include_dirs=[str(tmp_path), 3])
    assert refused.value.key == "include_dirs[1]" and "must be a path" in refused.value.message
