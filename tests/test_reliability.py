"""Every input path guarded, every budget bounded, every cache record checked (tier: unit).

Each case: the exit code, the ONE `error:` line at the user's file and line, nothing written or
overwritten. The CLI runs in-process (renderer.cli.main); claims over a space (job names, built-in
mesh sizes) are tested with generators and fresh seeds.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np
import pytest
from fuzzing import dumps
from hypothesis import given, settings
from hypothesis import strategies as st
from test_robust import one_error_line, run_cli

from renderer.batching.spec import MAX_ID_BYTES, load_spec
from renderer.errors import InputError
from renderer.scene import load_scene, parse_scene
from renderer.scene import meshes as scene_meshes
from renderer.vulkan import spirvcache

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

LIT = """\
[output]
width = 16
height = 16
[camera]
projection = "perspective"
eye = [0, 0, 4]
target = [0, 0, 0]
fov_y = 40
near = 0.1
far = 10
[[lights]]
type = "directional"
direction = [0, 0, -1]
"""
WHITE = "void main() { out_color = vec4(1.0); }\n"
FRESH = settings(max_examples=100, deadline=None, database=None)  # hypothesis draws a fresh seed each run


def shader_scene(folder: Path, shaders: dict, extra: str = "") -> Path:
    """A scene in `folder` drawing a sphere with the custom fragment shader m.frag; `shaders` maps
    relative paths to their text."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in shaders.items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_text(text)
    scene = folder / "scene.toml"
    scene.write_text(LIT + extra + '[[objects]]\nmesh = "sphere"\nsubdivisions = 6\nfragment = "m.frag"\n')
    return scene


# ---------------------------------------------------------------- batch: SPECs and what they name


def spec(tmp_path: Path, body: str) -> Path:
    (tmp_path / "good.toml").write_text(LIT)
    path = tmp_path / "spec.toml"
    path.write_text(body)
    return path


@pytest.mark.parametrize("kind", ["device", "fifo", "directory"])
def test_a_spec_naming_a_scene_that_is_not_a_regular_file_is_refused_at_its_line(tmp_path, kind):
    target = {"device": "/dev/zero", "fifo": str(tmp_path / "fifo.toml"), "directory": str(tmp_path)}[kind]
    if kind == "fifo":
        os.mkfifo(target)
    path = spec(tmp_path, f'[[jobs]]\nscene = "good.toml"\n[[jobs]]\nscene = "{target}"\n')
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=r"spec\.toml:4: jobs\[1\]\.scene: .*not a regular file") as info:
        load_spec(path)
    assert time.perf_counter() - t0 < 5  # neither read nor blocked on
    assert str(info.value).count("\n") == 0


def test_batch_exits_2_in_one_line_for_a_device_scene(tmp_path, capsys):
    path = spec(tmp_path, '[[jobs]]\nscene = "/dev/zero"\n')
    code, _, err = run_cli(capsys, "batch", path, "-o", tmp_path / "out")
    assert code == 2 and "/dev/zero: a device, not a regular file" in one_error_line(err)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("job", "count", "key"), [
    ("frames = 100000000", "100,000,000", "frames"),
    ("sweep = { 'output.width' = [1,2,3,4,5,6,7,8,9,10], 'output.height' = [1,2,3,4,5,6,7,8,9,10], "
     "'camera.fov_y' = [1,2,3,4,5,6,7,8,9,10], 'camera.near' = [1,2,3,4,5,6,7,8,9,10], "
     "'camera.far' = [1,2,3,4,5,6,7,8,9,10], 'lights.0.intensity' = [1,2,3,4,5,6,7,8,9,10] }", "1,000,000", "sweep"),
])
def test_a_spec_expanding_past_the_job_limit_is_refused_before_it_expands(tmp_path, job, count, key):
    path = spec(tmp_path, f'[[jobs]]\nscene = "good.toml"\n{job}\n')
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=rf"spec\.toml:3: jobs\[0\]\.{key}: the SPEC expands to {count} jobs, "
                       r"over the limit of 100,000 \(raise it with \[limits\] jobs = N\)"):
        load_spec(path)
    assert time.perf_counter() - t0 < 2


def test_the_job_limit_counts_every_job_and_can_be_raised(tmp_path):
    body = '[[jobs]]\nscene = "good.toml"\nframes = 6\n[[jobs]]\nscene = "good.toml"\nname = "b"\nframes = 5\n'
    with pytest.raises(InputError, match=r"spec\.toml:9: jobs\[1\]\.frames: the SPEC expands to 11 jobs"):
        load_spec(spec(tmp_path, "[limits]\njobs = 10\n" + body))
    assert len(load_spec(spec(tmp_path, "[limits]\njobs = 11\n" + body))) == 11


@FRESH
@given(st.lists(st.text(st.characters(blacklist_characters="/\\\x00", blacklist_categories=("Cs",)),
                        min_size=1, max_size=400).filter(lambda s: not s.startswith(".")),
                min_size=1, max_size=4, unique=True))
def test_job_names_of_any_length_give_distinct_png_names_that_fit_a_file_system(tmp_path_factory, names):
    folder = tmp_path_factory.mktemp("names")
    body = dumps({"jobs": [{"scene": "good.toml", "name": n} for n in names]})
    try:
        jobs = load_spec(spec(folder, body))
    except InputError as exc:  # two names that shorten alike would be refused, never overwrite each other
        assert "would overwrite the output" in str(exc)
        return
    outputs = [job.output for job in jobs]
    assert len(set(outputs)) == len(names)
    assert all(len(o.encode()) <= MAX_ID_BYTES + len(".png") for o in outputs)
    for job, name in zip(jobs, names, strict=True):
        assert job.id == name or len(name.encode()) > MAX_ID_BYTES


def test_a_batch_json_that_is_a_fifo_is_refused_on_resume(tmp_path, capsys):
    path = spec(tmp_path, '[[jobs]]\nscene = "good.toml"\n')
    (tmp_path / "out").mkdir()
    os.mkfifo(tmp_path / "out" / "batch.json")
    code, _, err = run_cli(capsys, "batch", path, "-o", tmp_path / "out", "--resume")
    assert code == 2 and "batch.json: cannot read batch.json: a FIFO (named pipe), not a regular file" in err


# ---------------------------------------------------------------- mesh files


@pytest.mark.parametrize(("line", "wanted"), [("v 0 1", "a vertex (v) needs 3 coordinates"),
                                              ("v 0 1 x", "a vertex (v) needs 3 coordinates"),
                                              ("vn 0 1", "a normal (vn) needs 3 numbers")])
def test_an_obj_line_with_too_few_numbers_is_an_error_at_the_obj_line(tmp_path, capsys, line, wanted):
    (tmp_path / "m.obj").write_text(f"v 0 0 0\nv 1 0 0\n{line}\nv 0 1 0\nf 1 2 4\n")
    (tmp_path / "s.toml").write_text(LIT + '[[objects]]\nmesh = "m.obj"\n')
    code, _, err = run_cli(capsys, "render", tmp_path / "s.toml", "-o", tmp_path / "o.png")
    message = one_error_line(err)
    assert code == 2 and "s.toml:15: objects[0].mesh:" in message and f"m.obj:3: {wanted}" in message
    assert not (tmp_path / "o.png").exists()


def test_obj_vertices_with_w_or_colors_load(tmp_path):
    (tmp_path / "m.obj").write_text("v 0 0 0 1\nv 1 0 0 1 0 0\nv 0 1 0 0.5 0.5 0.5 1\nf 1 2 3\n")
    (tmp_path / "s.toml").write_text(LIT + '[[objects]]\nmesh = "m.obj"\n')
    assert load_scene(tmp_path / "s.toml").objects[0].mesh.triangle_count == 1


# ---------------------------------------------------------------- custom shaders: text, includes, links


@pytest.mark.parametrize("text", ["void main() {\n    float \u00e9 = 1.0;\n    out_color = vec4(1.0);\n}\n",
                                  "void main() {\n    out_color = vec4(1.0); \u2028\n}\n"])
def test_a_non_ascii_character_in_shader_code_is_an_error_at_its_line(tmp_path, capsys, text):
    scene = shader_scene(tmp_path, {"m.frag": text})
    code, _, err = run_cli(capsys, "render", scene, "-o", tmp_path / "o.png")
    assert code == 2 and "m.frag:2: a non-ASCII character" in one_error_line(err)


def test_non_ascii_text_in_comments_is_fine(vulkan, tmp_path):
    scene = shader_scene(tmp_path, {"m.frag": "// caf\u00e9\n/* \u00fc\n */\n" + WHITE})
    assert vulkan.render(load_scene(scene)).image.shape == (16, 16, 4)


def test_a_shader_that_is_not_utf8_is_an_error_at_its_line(tmp_path):
    shader_scene(tmp_path, {})
    (tmp_path / "m.frag").write_bytes(b"void main() {\n  out_color = vec4(1.0); // \xff\n}\n")
    with pytest.raises(InputError, match=r"m\.frag:2: cannot read shader: not UTF-8 text"):
        load_scene(tmp_path / "scene.toml")


@pytest.mark.parametrize(("text", "line", "wanted"), [
    ("float f(float x) { return x; }\nvoid mian() {\n    out_color = vec4(1.0);\n}\n", 2,
     "there is no main() (is 'mian' meant to be main?)"),
    ("float f(float x);\nvoid main() {\n    out_color = vec4(f(1.0));\n}\n", 1,
     "'f' is declared but never defined (no body)"),
])
def test_link_errors_are_errors_at_the_users_file_and_line(tmp_path, capsys, text, line, wanted):
    scene = shader_scene(tmp_path, {"m.frag": text})
    code, _, err = run_cli(capsys, "render", scene, "-o", tmp_path / "o.png")
    message = one_error_line(err)
    assert code == 2 and message == f"error: {tmp_path / 'm.frag'}:{line}: fragment shader does not link: {wanted}"


def test_a_declared_but_undefined_function_in_an_include_is_found_there(tmp_path, capsys):
    scene = shader_scene(tmp_path, {"m.frag": '#include "h.glsl"\nvoid main() { out_color = vec4(g()); }\n',
                                    "h.glsl": "// helpers\nfloat g();\n"})
    code, _, err = run_cli(capsys, "render", scene, "-o", tmp_path / "o.png")
    assert code == 2 and "h.glsl:2: fragment shader does not link: 'g' is declared" in one_error_line(err)


@pytest.mark.parametrize("graph", [
    {"m.frag": '#include "m.frag"\n' + WHITE},
    {"m.frag": '#include "a.glsl"\n' + WHITE, "a.glsl": '#include "b.glsl"\n', "b.glsl": '#include "a.glsl"\n'},
    {"m.frag": '#include "lib/a.glsl"\n' + WHITE, "lib/a.glsl": '#include "../m.frag"\n'},
])
def test_an_include_cycle_is_refused_before_glslang_runs(tmp_path, capsys, graph):
    scene = shader_scene(tmp_path, graph)
    t0 = time.perf_counter()
    code, _, err = run_cli(capsys, "render", scene, "-o", tmp_path / "o.png", "--timeout", "60")
    assert code == 2 and "an include cycle" in one_error_line(err) and "with no include guard" in err
    assert time.perf_counter() - t0 < 10  # glslang expanded a cycle until the timeout


def test_a_guarded_include_cycle_compiles(vulkan, tmp_path):
    scene = shader_scene(tmp_path, {
        "m.frag": '#include "a.glsl"\nvoid main() { out_color = vec4(a() + b()); }\n',
        "a.glsl": '#ifndef A_GLSL\n#define A_GLSL\n#include "b.glsl"\nfloat a() { return 0.25; }\n#endif\n',
        "b.glsl": '#ifndef B_GLSL\n#define B_GLSL\n#include "a.glsl"\nfloat b() { return 0.25; }\n#endif\n'})
    image = vulkan.render(load_scene(scene)).image
    assert np.isclose(image[8, 8, 0] / 255.0, 0.5, atol=1 / 255)


@pytest.mark.parametrize("include", ["../secret.txt", "shaders/../../secret.txt", "SECRET_ABS", "link/secret.txt"])
def test_an_include_outside_the_scene_folders_is_named_never_read(tmp_path, capsys, include):
    (tmp_path / "secret.txt").write_text("hunter2_SECRET_VALUE\n")
    include = include.replace("SECRET_ABS", str(tmp_path / "secret.txt"))
    folder = tmp_path / "scene"
    (folder / "shaders").mkdir(parents=True)
    os.symlink(tmp_path, folder / "link")  # a link inside the folder to outside it is still outside
    scene = shader_scene(folder, {"m.frag": f'#include "{include}"\n' + WHITE})
    code, _, err = run_cli(capsys, "render", scene, "-o", tmp_path / "o.png")
    message = one_error_line(err)
    assert code == 2 and "is outside the folders shaders may include from" in message
    assert "secret.txt" in message and "hunter2" not in message


def test_includes_from_the_include_folders_and_the_shaders_folder_are_allowed(vulkan, tmp_path):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "l.glsl").write_text("float l() { return 1.0; }\n")
    folder = tmp_path / "scene"
    scene = shader_scene(folder, {"m.frag": '#include "l.glsl"\nvoid main() { out_color = vec4(l()); }\n'})
    assert vulkan.render(load_scene(scene, include_dirs=[str(tmp_path / "lib")])).image[8, 8, 0] == 255


@pytest.mark.parametrize("name", ['we"ird', "back\\slash", "new\nline", "sp ace", "caf\u00e9", "#hash"])
def test_custom_shaders_in_a_folder_with_any_name_compile_and_report_its_path(vulkan, tmp_path, name):
    folder = tmp_path / name
    scene = shader_scene(folder, {"m.frag": '#include "h.glsl"\n' + WHITE, "h.glsl": "// helper\n"})
    assert vulkan.render(load_scene(scene)).image[8, 8, 0] == 255
    (folder / "h.glsl").write_text("// helper\nfloat x = y;\n")
    with pytest.raises(InputError) as info:
        vulkan.render(load_scene(scene))
    assert "h.glsl:2: fragment shader does not compile: 'y' : undeclared identifier" in str(info.value)
    assert "include-0" not in str(info.value)  # the symlink glslang was given stays out of sight


# ---------------------------------------------------------------- outputs never overwrite inputs


@pytest.mark.parametrize(("option", "victim"), [("-o", "toon.png"), ("--npy", "inc.npy"), ("--edges", "toon.png")])
def test_an_output_naming_a_file_the_scene_reads_is_refused(tmp_path, capsys, option, victim):
    scene = shader_scene(tmp_path, {"toon.png": '#include "inc.npy"\n' + WHITE, "inc.npy": "// helper\n"})
    scene.write_text(scene.read_text().replace('"m.frag"', '"toon.png"'))
    before = (tmp_path / victim).read_bytes()
    code, _, err = run_cli(capsys, "render", scene, option, tmp_path / victim)
    assert code == 2 and f"{victim}: is a file the scene reads" in one_error_line(err)
    assert (tmp_path / victim).read_bytes() == before


def test_a_sequence_frame_naming_a_file_the_scene_reads_is_refused(tmp_path, capsys):
    scene = shader_scene(tmp_path, {"f_3.png": WHITE})
    scene.write_text(scene.read_text().replace('"m.frag"', '"f_3.png"'))
    code, _, err = run_cli(capsys, "render", scene, "--frames", "5", "-o", tmp_path / "f_%d.png")
    assert code == 2 and "f_3.png: is a file the scene reads" in one_error_line(err)
    assert (tmp_path / "f_3.png").read_text() == WHITE and not (tmp_path / "f_0.png").exists()


EVERY_KIND = {  # a file of each kind a scene reads (reliability.md: meshes, shaders, what they include, twins)
    "tri.obj": "v 0 0 0.5\nv 16 0 0.5\nv 0 16 0.5\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n",
    "inc.glsl": "float half_of(float x) { return 0.5 * x; }\n",
    "m.frag": '#include "inc.glsl"\nuniform sampler2D ramp;\n'
              "void main() { out_color = vec4(texture(ramp, vec2(0.5)).rgb, half_of(2.0)); }\n",
    "w.vert": "void main() { gl_Position = object.clip_from_object * vec4(position, 1.0); "
              "world_position = position; world_normal = normal; vertex_color = vec4(1.0); }\n",
}
EVERY_KIND_SCENE = """\
[output]
width = 16
height = 16
[camera]
projection = "screen"
[[textures]]
name = "wood"
file = "wood.png"
[[textures]]
name = "ramp"
file = "ramp.png"
[[materials]]
name = "m"
diffuse_map = "wood"
[[objects]]
mesh = "tri.obj"
shading = "unlit"
material = "m"
[[objects]]
mesh = "tri.obj"
fragment = "m.frag"
twin = "m_twin.py"
[[objects]]
mesh = "tri.obj"
vertex = "w.vert"
"""


def every_kind_scene(folder: Path) -> Path:
    """A scene in `folder` reading a file of every kind: itself, a mesh, a material's texture, a custom shader's
    texture, a fragment and a vertex shader, a file a shader includes, a twin."""
    from PIL import Image

    for name, text in EVERY_KIND.items():
        (folder / name).write_text(text)
    shipped_twin = Path(__file__).parent.parent / "scenes" / "shaders" / "toon_twin.py"
    (folder / "m_twin.py").write_text(shipped_twin.read_text())
    Image.fromarray(np.full((2, 2, 3), 200, np.uint8)).save(folder / "wood.png")
    Image.fromarray(np.full((2, 2, 3), 90, np.uint8)).save(folder / "ramp.png")
    (folder / "s.toml").write_text(EVERY_KIND_SCENE)
    return folder / "s.toml"


EVERY_OUTPUT = [("render", "-o", ".png"), ("render", "--npy", ".npy"), ("render", "--edges", ".png"),
                ("compare", "--report", ".json"), ("compare", "--diff", ".png"), ("compare", "--html", ".html")]


@pytest.mark.parametrize("victim", ["s.toml", "tri.obj", "wood.png", "ramp.png", "m.frag", "w.vert", "inc.glsl",
                                    "m_twin.py"])
def test_no_output_may_name_any_file_the_scene_reads(tmp_path, capsys, victim):
    """reliability.md: "`-o`, `--npy`, `--edges` (every frame of a sequence), and `compare`'s `--report`,
    `--diff`, `--html` may not name the scene or any file it reads (meshes, shaders, what they include,
    twins)": every option against a file of every kind, named through a link of the option's suffix (a link
    is written through: the file it names would be the one replaced), and --html by the file's own name."""
    scene = every_kind_scene(tmp_path)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    for command, option, suffix in EVERY_OUTPUT:
        link = tmp_path / f"link{suffix}"
        link.symlink_to(tmp_path / victim)
        for named in ([link, tmp_path / victim] if option == "--html" else [link]):
            extra = ["-o", tmp_path / "ok.png"] if command == "render" and option != "-o" else []
            code, _, err = run_cli(capsys, command, scene, *extra, option, named)
            said = "is the scene file itself" if victim == "s.toml" else "is a file the scene reads"
            assert code == 2 and f"{named}: {said}; writing it would destroy the input" in one_error_line(err), (
                option, named, err)
        link.unlink()
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


# ---------------------------------------------------------------- the geometry budget


def test_two_planes_at_the_largest_subdivisions_are_refused_before_they_are_built(capsys, tmp_path):
    text = LIT + '[[objects]]\nmesh = "plane"\nsubdivisions = 4096\n' * 2
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=r"objects\[1\]\.mesh: the scene's geometry reaches 67,108,864 triangles "
                       r"here, over the limit of 33,554,432 \(raise it with \[limits\] triangles = N"):
        parse_scene(text.replace("4096", "4096", 1), "two.toml")
    assert time.perf_counter() - t0 < 60  # the first plane is built (it fits), the second never


def test_the_geometry_limits_are_set_in_the_scene_or_on_the_command_line(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(LIT + '[[objects]]\nmesh = "sphere"\n' * 3)  # 3,968 triangles each
    code, _, err = run_cli(capsys, "render", path, "-o", tmp_path / "o.png", "--set", "limits.triangles=8000")
    assert code == 2 and "objects[2].mesh: the scene's geometry reaches 11,904 triangles here" in err
    code, _, err = run_cli(capsys, "render", path, "-o", tmp_path / "o.png", "--set", "limits.geometry_bytes=1000")
    assert code == 2 and "over the limit of 1000 bytes (raise it with [limits] geometry_bytes = N" in err
    path.write_text(LIT + "[limits]\ntriangles = 11904\n" + '[[objects]]\nmesh = "sphere"\n' * 3)
    assert len(load_scene(path).objects) == 3


@FRESH
@given(st.sampled_from(["sphere", "cube", "plane", "torus", "teapot"]), st.integers(3, 40))
def test_the_predicted_size_of_a_builtin_is_its_size(name, subdivisions):
    params = {} if name == "teapot" else {"subdivisions": subdivisions}
    mesh = scene_meshes.builtin(name, params)
    triangles, vertices = scene_meshes.builtin_size(name, params)
    assert (triangles, vertices) == (mesh.triangle_count, len(mesh.positions))
    assert scene_meshes.predicted_bytes(triangles, vertices) >= scene_meshes.mesh_bytes(mesh)


# ---------------------------------------------------------------- the SPIR-V cache


@pytest.fixture
def entry(tmp_path, monkeypatch):
    """A fresh cache folder with one entry `k1` (and its twin `k2`), and the once-per-process state reset."""
    monkeypatch.setattr(spirvcache, "_warned", False)
    monkeypatch.setattr(spirvcache, "_unusable", {})
    directory = tmp_path / "spirv"
    dep = tmp_path / "dep.glsl"
    dep.write_text("x")
    import hashlib

    digest = hashlib.sha256(b"x").hexdigest()
    spirvcache.write(directory, "k1", b"\x03\x02\x23\x07one", [(str(dep), digest)])
    spirvcache.write(directory, "k2", b"\x03\x02\x23\x07two", [(str(dep), digest)])
    return directory


@pytest.mark.parametrize("deps", [[["path"]], [[1, 2]], [5], [["p", "not-a-digest"]], "x", [[None, None]]])
def test_a_record_with_a_valid_checksum_and_malformed_deps_is_a_miss_once(entry, capsys, deps):
    meta = json.loads((entry / "k1.json").read_text())
    (entry / "k1.json").write_text(json.dumps(meta | {"deps": deps}))
    assert spirvcache.read(entry, "k1") is None
    assert "corrupted (a malformed record)" in capsys.readouterr().err
    assert not (entry / "k1.json").exists()  # removed: the next run recompiles and stores a sound one
    assert spirvcache.read(entry, "k2")[0].endswith(b"two")


def test_swapped_entries_are_never_taken_for_each_other(entry, capsys):
    for suffix in (".spv", ".json"):
        a, b = entry / f"k1{suffix}", entry / f"k2{suffix}"
        data = a.read_bytes()
        a.write_bytes(b.read_bytes())
        b.write_bytes(data)
    assert spirvcache.read(entry, "k1") is None and spirvcache.read(entry, "k2") is None
    assert "a record of another entry" in capsys.readouterr().err


def test_a_fifo_in_place_of_an_entry_is_refused_at_once(entry, capsys):
    (entry / "k1.spv").unlink()
    os.mkfifo(entry / "k1.spv")
    t0 = time.perf_counter()
    assert spirvcache.read(entry, "k1") is None
    assert time.perf_counter() - t0 < 2 and "a FIFO (named pipe), not a regular file" in capsys.readouterr().err


@pytest.mark.parametrize("where", ["file", "devnull"])
def test_an_unusable_cache_folder_is_one_warning_not_a_corruption(tmp_path, capsys, monkeypatch, where):
    monkeypatch.setattr(spirvcache, "_unusable", {})
    base = tmp_path / "afile" if where == "file" else Path("/dev/null")
    if where == "file":
        base.write_text("")
    for _ in range(3):
        spirvcache.write(base / "spirv", "k", b"spv", [])
        assert spirvcache.read(base / "spirv", "k") is None
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot be used (Not a directory" in err and "corrupted" not in err


def test_records_without_a_key_are_stale_not_corrupted(entry, capsys):
    meta = json.loads((entry / "k1.json").read_text())
    del meta["key"]
    (entry / "k1.json").write_text(json.dumps(meta))
    assert spirvcache.read(entry, "k1") is None and capsys.readouterr().err == ""


# ---------------------------------------------------------------- non-finite output


NAN_FRAG = "void main() {\n    float z = 0.0;\n    out_color = vec4(z / z, 1.0 / z, 0.5, 1.0);\n}\n"


@pytest.mark.parametrize("fmt", ["rgba16f", "rgba32f"])
def test_non_finite_pixels_are_counted_and_warned_and_strict_exits_1(vulkan, tmp_path, capsys, fmt):
    scene = shader_scene(tmp_path, {"m.frag": NAN_FRAG}, extra="")
    scene.write_text(scene.read_text().replace("[output]\n", f'[output]\nformat = "{fmt}"\n'))
    code, _, err = run_cli(capsys, "render", scene, "-o", tmp_path / "o.png", "--npy", tmp_path / "o.npy")
    image = np.load(tmp_path / "o.npy")
    count = int((~np.isfinite(image)).any(axis=-1).sum())
    assert code == 0 and count > 0
    assert err == f"warning: {count:,} pixels are NaN or Inf (the PNG writes them as 0)\n"
    (tmp_path / "o.png").unlink()
    code, _, err = run_cli(capsys, "render", scene, "-o", tmp_path / "o.png", "--strict")
    assert code == 1
    assert one_error_line(err) == f"error: {count:,} pixels are NaN or Inf (--strict); nothing was written"
    assert not (tmp_path / "o.png").exists()


def test_finite_output_says_nothing(vulkan, tmp_path, capsys):
    scene = shader_scene(tmp_path, {"m.frag": WHITE})
    scene.write_text(scene.read_text().replace("[output]\n", '[output]\nformat = "rgba32f"\n'))
    code, _, err = run_cli(capsys, "render", scene, "-o", tmp_path / "o.png", "--strict")
    assert code == 0 and err == ""


def test_a_shader_that_discards_everything_is_warned_as_keeping_the_background(vulkan, tmp_path):
    import warnings

    from renderer.errors import ShaderWarning

    scene = shader_scene(tmp_path, {"m.frag": "void main() {\n    discard;\n}\n"})
    scene.write_text(scene.read_text().replace("[output]\n", "[output]\nbackground = [0.2, 0.4, 0.6, 1.0]\n"))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        image = vulkan.render(load_scene(scene)).image
    assert [w.category for w in caught] == [ShaderWarning]
    assert "the pixels it discards keep the background" in str(caught[0].message)
    assert (image[8, 8] == np.round(np.array([0.2, 0.4, 0.6, 1.0]) * 255)).all()  # the sphere's middle


def test_resume_does_not_read_a_fifo_in_place_of_a_finished_png(tmp_path):
    from renderer.batching.inputs import InputGatherer
    from renderer.batching.run import _reusable

    job = load_spec(spec(tmp_path, '[[jobs]]\nscene = "good.toml"\n'))[0]
    bundle = InputGatherer().bundle(job)
    (tmp_path / "out").mkdir()
    png = tmp_path / "out" / job.output
    png.write_bytes(b"png")
    import hashlib

    old = {"status": "ok", "output": job.output, "scene": job.scene, "set": job.overrides, "frame": job.frame,
           "inputs_sha256": bundle.digest, "sha256": hashlib.sha256(b"png").hexdigest()}
    assert _reusable(old, job, bundle, tmp_path / "out", compare=False)
    png.unlink()
    os.mkfifo(png)
    t0 = time.perf_counter()
    assert not _reusable(old, job, bundle, tmp_path / "out", compare=False)
    assert time.perf_counter() - t0 < 2


@pytest.mark.parametrize("name", ['q"x.frag', "b\\s.frag", "n\nl.frag"])
def test_a_shader_file_name_the_include_directive_cannot_spell_is_refused(tmp_path, name):
    scene = shader_scene(tmp_path, {name: WHITE})
    scene.write_text(scene.read_text().replace('"m.frag"', json.dumps(name)))
    with pytest.raises(InputError, match=r"objects\[0\]\.fragment: .*a shader's file name cannot hold"):
        load_scene(scene)


@pytest.mark.parametrize(("value", "wanted"), [("9" * 4301, "an integer has more than 4,300 digits"),
                                               ("[" * 2000 + "]" * 2000, "nested too deeply")])
def test_a_spec_with_values_python_cannot_convert_is_malformed_toml(tmp_path, value, wanted):
    with pytest.raises(InputError, match=rf"spec\.toml: malformed TOML: .*{wanted}"):
        load_spec(spec(tmp_path, f'[[jobs]]\nscene = "good.toml"\nset = {{ "output.width" = {value} }}\n'))


def test_validation_hears_every_warning_and_error_of_the_layer():
    """docs/cli.md: `--validation` runs with VK_LAYER_KHRONOS_validation and fails on any message. Messages of
    each severity and type are sent through the layer's own messenger (vkSubmitDebugUtilsMessageEXT): the
    warnings and errors of every type are recorded, in order; information and verbose chatter is not."""
    import vulkan as vk

    from renderer.vulkan.context import VulkanContext

    severities = {"warning": vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT,
                  "error": vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT,
                  "info": vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_INFO_BIT_EXT,
                  "verbose": vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_VERBOSE_BIT_EXT}
    kinds = {"general": vk.VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT,
             "validation": vk.VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT,
             "performance": vk.VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT}
    with VulkanContext(validation=True) as ctx:
        before = list(ctx.messages)
        submit = vk.vkGetInstanceProcAddr(ctx.instance, "vkSubmitDebugUtilsMessageEXT")
        for severity, bit in severities.items():
            for kind, type_bit in kinds.items():
                data = vk.VkDebugUtilsMessengerCallbackDataEXT(pMessageIdName="renderer-test", messageIdNumber=0,
                                                               pMessage=f"{severity} {kind}")
                submit(ctx.instance, bit, type_bit, data)
        heard = ctx.messages[len(before):]
    assert heard == [f"{s} {k}" for s in ("warning", "error") for k in kinds]


@pytest.mark.parametrize("named", ["tri.obj", "wood.png", "ramp.png", "m.frag", "w.vert", "m_twin.py"])
def test_a_nul_byte_in_any_path_a_scene_names_is_one_error_at_its_key(tmp_path, capsys, named):
    """A path TOML can spell with a NUL (`"tri\\u0000.obj"`) for every kind of file a scene reads: one error
    line naming the scene's file, line and key, exit 2, no internal failure; from Python, an InputError."""
    scene = every_kind_scene(tmp_path)
    text = scene.read_text()
    where = text.index(f'"{named}"')
    key = text[:where].rsplit("\n", 1)[1].split("=")[0].strip()
    scene.write_text(text[:where] + f'"{named[:2]}\\u0000{named[2:]}"' + text[where + len(named) + 2:])
    line = text[:where].count("\n") + 1
    code, _, err = run_cli(capsys, "render", scene, "-o", tmp_path / "out.png")
    error = one_error_line(err)
    assert code == 2 and error.startswith(f"error: {scene}:{line}: ") and "NUL" in error, err
    assert f".{key}: " in error and not (tmp_path / "out.png").exists(), err
    with pytest.raises(InputError, match="NUL"):
        load_scene(scene)


def test_a_nul_byte_in_the_scene_path_itself_is_an_input_error():
    with pytest.raises(InputError, match="NUL"):
        load_scene("scenes/sph\0ere.toml")


def test_the_frames_fence_is_waited_for_in_50_ms_slices_up_to_the_limit(monkeypatch):
    """docs/reliability.md: the frame's fence is waited for in 50 ms slices; at the limit the wait ends with
    the timeout (the context abandoned, never waited for again). The device is replaced by one whose fence
    never signals: every slice asks for 50 ms and the wait ends at the first slice past the limit."""
    import types

    from renderer import deadline
    from renderer.vulkan import waits

    clock = [0.0]
    asked = []

    def wait(device, count, fences, all_of, timeout_ns):
        asked.append(timeout_ns)
        clock[0] += timeout_ns / 1e9  # the slice sat out in full: the fence never signals
        return waits.vk.VK_TIMEOUT

    monkeypatch.setattr(waits, "vk", types.SimpleNamespace(lib=types.SimpleNamespace(vkWaitForFences=wait),
                                                           ffi=waits.vk.ffi, VK_TRUE=waits.vk.VK_TRUE,
                                                           VK_TIMEOUT=waits.vk.VK_TIMEOUT))
    monkeypatch.setattr(waits.time, "monotonic", lambda: clock[0])
    monkeypatch.setattr(waits, "_abandoned", [])
    monkeypatch.setattr(deadline, "_timeout", 0.3)
    ctx = types.SimpleNamespace(device=None, abandoned=False)
    with pytest.raises(deadline.DeadlineExceeded, match=r"still running after 0\.3 s \(limit 0\.3 s"):
        waits.wait_for_fence(ctx, None, fences=[None])
    assert asked == [50_000_000] * 6 and ctx.abandoned and waits.abandoned()
