"""Custom GLSL: expected pixels, compile errors mapped to the user's file and line, watch, sequences."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from renderer.errors import InputError
from renderer.scene import load_scene, parse_scene
from tests.conftest import thread_count

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent

PLANE = """
[output]
width = 16
height = 16
[camera]
projection = "orthographic"
eye = [0, 5, 0]
target = [0, 0, 0]
up = [0, 0, -1]
left = -1.0
right = 1.0
bottom = -1.0
top = 1.0
near = 1
far = 10
[[materials]]
name = "m"
diffuse = [0.2, 0.4, 0.6]
[[objects]]
mesh = "plane"
material = "m"
{object}
"""


def scene_in(tmp_path, shaders: dict, object_keys: str, text: str = PLANE, **kwargs):
    for name, source in shaders.items():
        (tmp_path / name).write_text(source)
    path = tmp_path / "scene.toml"
    path.write_text(text.replace("{object}", object_keys))
    return load_scene(path, **kwargs)


def test_custom_fragment_sees_the_documented_varyings(tmp_path, render):
    scene = scene_in(tmp_path, {"n.frag": "void main() { out_color = vec4(normalize(world_normal) * 0.5 + 0.5, "
                                           "vertex_color.g); }"}, 'fragment = "n.frag"')
    img = render(scene)
    # The plane's normal is +y: (0.5, 1, 0.5); vertex_color is the material diffuse: g = 0.4 -> 102.
    assert (img[2:14, 2:14] == [128, 255, 128, 102]).all()


def test_defines_from_the_scene_and_the_command_line(tmp_path, render):
    shader = {"c.frag": "void main() { out_color = vec4(RED, GREEN, 0.0, 1.0); }"}
    text = PLANE.replace("[[materials]]", "[shaders]\ndefines = { RED = 1.0, GREEN = \"0.0\" }\n[[materials]]")
    img = render(scene_in(tmp_path, shader, 'fragment = "c.frag"', text=text))
    assert tuple(img[8, 8]) == (255, 0, 0, 255)
    img = render(scene_in(tmp_path, shader, 'fragment = "c.frag"', text=text, defines={"GREEN": "0.6"}))
    assert tuple(img[8, 8]) == (255, 153, 0, 255)  # -D overrides the scene's define


def test_include_path_and_the_lighting_library(tmp_path, render):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "tint.glsl").write_text("vec3 tint(vec3 c) { return c * 0.5; }\n")
    shader = {"l.frag": '#include "lighting.glsl"\n#include "tint.glsl"\n'
                        "void main() { out_color = vec4(tint(phong(world_position, normalize(world_normal))), 1.0); }"}
    text = PLANE.replace("[[materials]]", "[[lights]]\ntype = 'directional'\ndirection = [0, -1, 0]\n[[materials]]")
    img = render(scene_in(tmp_path, shader, 'fragment = "l.frag"', text=text, include_dirs=[tmp_path / "lib"]))
    # phong = ambient 0 + diffuse * 1 -> (0.2, 0.4, 0.6), halved.
    assert np.abs(img[8, 8, :3].astype(int) - [26, 51, 77]).max() <= 1


def test_frame_uniform_comes_from_the_frame_number(tmp_path, render):
    scene = scene_in(tmp_path, {"f.frag": "void main() { out_color = vec4(frame.frame_info.x / 255.0, "
                                          "frame.frame_info.y, frame.frame_info.z / 255.0, 1.0); }"},
                     'fragment = "f.frag"')
    img = render(scene.at_frame(7, 30, fps=10))
    assert tuple(img[8, 8]) == (7, round(0.7 * 255), 16, 255)


def test_custom_vertex_shader_with_builtin_shading(tmp_path, render):
    vert = ("void main() { vec4 p = vec4(position * SCALE, 1.0); gl_Position = object.clip_from_object * p;\n"
            "world_position = (object.world_from_object * p).xyz; world_normal = vec3(0, 1, 0);\n"
            "vertex_color = vec4(1.0); }\n")
    text = PLANE.replace("[[materials]]", "[[lights]]\ntype = 'directional'\ndirection = [0, -1, 0]\n[[materials]]")
    for shading in ("unlit", "phong", "gouraud", "blinn"):
        scene = scene_in(tmp_path, {"v.vert": vert}, f'vertex = "v.vert"\nshading = "{shading}"', text=text,
                         defines={"SCALE": "0.5"})
        img = render(scene)
        # Scaled by half, the plane covers the middle 8x8 pixels; lit straight on or unlit it shows
        # the material diffuse (0.2, 0.4, 0.6) there. Gouraud lights in the vertex stage, which is now
        # the user's: its vertex_color (white) is what the fragment stage interpolates.
        drawn = img[..., :3].sum(-1) > 0
        assert drawn.sum() == 64 and drawn[4:12, 4:12].all(), shading
        expected = [255, 255, 255] if shading == "gouraud" else [51, 102, 153]
        assert np.abs(img[8, 8, :3].astype(int) - expected).max() <= 1, shading


def compile_error(tmp_path, vulkan, shaders, keys, **kwargs) -> InputError:
    scene = scene_in(tmp_path, shaders, keys, **kwargs)
    with pytest.raises(InputError) as info:
        vulkan.render(scene)
    return info.value


def test_error_in_the_users_file_names_its_line(tmp_path, vulkan):
    err = compile_error(tmp_path, vulkan, {"e.frag": "void main() {\n    out_color = vec4(1.0);\n    oops;\n}\n"},
                        'fragment = "e.frag"')
    assert Path(err.file).name == "e.frag" and err.line == 3 and "oops" in err.message
    assert str(err).startswith(f"{err.file}:3: fragment shader does not compile")


def test_error_in_an_include_names_the_include(tmp_path, vulkan):
    shaders = {"i.frag": '#include "helper.glsl"\nvoid main() { out_color = vec4(helper(), 1.0); }\n',
               "helper.glsl": "vec3 helper() {\n    return vec3(1.0)\n}\n"}
    err = compile_error(tmp_path, vulkan, shaders, 'fragment = "i.frag"')
    assert Path(err.file).name == "helper.glsl" and err.line == 3


def test_error_in_a_define_names_the_use_and_the_define(tmp_path, vulkan):
    shaders = {"d.frag": "void main() {\n    out_color = vec4(COLOR, 1.0);\n}\n"}
    err = compile_error(tmp_path, vulkan, shaders, 'fragment = "d.frag"', defines={"COLOR": "vec3(1, 0"})
    assert Path(err.file).name == "d.frag" and err.line == 2 and "-D COLOR=vec3(1, 0" in err.message


def test_cli_compile_error_exit_2_and_no_image(tmp_path):
    (tmp_path / "e.frag").write_text("void main() { out_color = vec4(nope); }\n")
    (tmp_path / "scene.toml").write_text(PLANE.format(object='fragment = "e.frag"'))
    out = tmp_path / "o.png"
    proc = subprocess.run([sys.executable, "-m", "renderer", "render", tmp_path / "scene.toml", "-o", out],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and not out.exists()
    line = proc.stderr.strip()
    assert line.count("\n") == 0 and line.startswith("error: ") and "e.frag:1: fragment shader" in line


def test_scene_errors_for_custom_shaders(tmp_path):
    base = PLANE
    cases = [('fragment = "missing.frag"', "objects[0].fragment", "not found"),
             ('fragment = "x.frag"\nshading = "phong"', "objects[0].shading", "replaces the shading"),
             ('twin = "t.py"', "objects[0].twin", "belongs to a custom"),
             ('vertex = "x.frag"\nshading = "flat"', "objects[0].shading", "built-in vertex")]
    (tmp_path / "x.frag").write_text("void main() {}\n")
    (tmp_path / "t.py").write_text("")
    for keys, key, words in cases:
        with pytest.raises(InputError) as info:
            parse_scene(base.replace("{object}", keys), "s.toml", base_dir=tmp_path)
        assert info.value.key == key and words in info.value.message, str(info.value)
    with pytest.raises(InputError) as info:
        parse_scene(base.replace("{object}", ""), "s.toml", defines={"9BAD": "1"})
    assert "macro name" in str(info.value)


def test_shader_edit_recompiles_through_the_cache(tmp_path, vulkan):
    shader = tmp_path / "c.frag"
    scene = scene_in(tmp_path, {"c.frag": "void main() { out_color = vec4(1.0, 0.0, 0.0, 1.0); }"},
                     'fragment = "c.frag"')
    assert tuple(vulkan.render(scene).image[8, 8]) == (255, 0, 0, 255)
    again = vulkan.render(scene)
    assert again.stats["spirv_compiled"] == 0
    shader.write_text("void main() { out_color = vec4(0.0, 0.0, 1.0, 1.0); }")
    edited = vulkan.render(scene)
    assert tuple(edited.image[8, 8]) == (0, 0, 255, 255) and edited.stats["spirv_compiled"] == 1


def test_sequence_is_bit_identical_when_rendered_twice(tmp_path):
    scene = ROOT / "scenes" / "wobble.toml"
    outputs = []
    for run in ("a", "b"):
        (tmp_path / run).mkdir()
        proc = subprocess.run([sys.executable, "-m", "renderer", "render", scene, "--frames", "4", "--orbit", "40",
                               "--width", "64", "--height", "64", "-o", tmp_path / run / "f_%02d.png"],
                              capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
        outputs.append([(tmp_path / run / f"f_{i:02d}.png").read_bytes() for i in range(4)])
    assert outputs[0] == outputs[1]
    assert len(set(outputs[0])) == 4  # the orbit and the frame uniform change every frame


def test_sequence_needs_a_frame_pattern(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "renderer", "render", ROOT / "scenes" / "wobble.toml",
                           "--frames", "3", "-o", tmp_path / "f.png"], capture_output=True, text=True)
    assert proc.returncode == 2 and "pattern" in proc.stderr and not list(tmp_path.iterdir())


def _wait_for(proc, stream_lines, predicate, timeout=300):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if any(predicate(line) for line in stream_lines):
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.05)
    return False


_SLOW_FRAG = """void main() {
    float a = world_position.x + world_position.z * 0.5;
    for (int i = 0; i < 30000; i++) { a = fract(a * 1.37 + sin(float(i) * 0.001 + a)); }
    out_color = vec4(vec3(a), 1.0);
}
"""




def test_watch_sees_an_edit_made_during_its_render(tmp_path):
    """The scene edited after watch has read it but before its render ends, so before the watcher is armed:
    the edit is rendered, not lost."""
    import threading

    (tmp_path / "slow.frag").write_text(_SLOW_FRAG)  # a frame of a second or more at 128x128
    scene = tmp_path / "scene.toml"
    scene.write_text(PLANE.format(object='fragment = "slow.frag"').replace("width = 16\nheight = 16",
                                                                          "width = 128\nheight = 128"))
    out = tmp_path / "o.png"
    proc = subprocess.Popen([sys.executable, "-m", "renderer", "watch", scene, "-o", out, "--count", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONUNBUFFERED="1"))
    lines: list[str] = []
    proc.readers = [threading.Thread(target=lambda s=stream: lines.extend(iter(s.readline, "")), daemon=True)
                    for stream in (proc.stdout, proc.stderr)]
    for reader in proc.readers:
        reader.start()
    try:
        # lavapipe's threads exist once the device is open, which the session does after loading the scene.
        give_up = time.monotonic() + 300
        while thread_count(proc.pid) < 3:
            assert proc.poll() is None and time.monotonic() < give_up, lines
            time.sleep(0.02)
        scene.write_text(scene.read_text().replace("diffuse = [0.2, 0.4, 0.6]", "diffuse = [0.2, 0.4, 0.7]"))
        assert not any(x.startswith("rendered") for x in lines), "the first frame ended before the edit"
        proc.wait(timeout=300)
        assert proc.returncode == 0, lines
        assert sum(x.startswith("rendered") for x in lines) == 2, lines
    finally:
        _reap(proc)


def test_watch_rerenders_on_change_and_survives_an_error(tmp_path):
    import threading

    shader = tmp_path / "w.frag"
    shader.write_text("void main() { out_color = vec4(1.0, 0.0, 0.0, 1.0); }\n")
    scene = tmp_path / "scene.toml"
    scene.write_text(PLANE.format(object='fragment = "w.frag"'))
    out = tmp_path / "o.png"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "renderer", "watch", scene, "-o", out, "--count", "4"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    lines: list[str] = []
    proc.readers = [threading.Thread(target=lambda s=stream: lines.extend(iter(s.readline, "")), daemon=True)
                    for stream in (proc.stdout, proc.stderr)]
    for reader in proc.readers:
        reader.start()
    from PIL import Image

    # Each edit follows the line of the render before it at once: an edit made before the watcher is armed
    # again is not lost (renderer watch compares the files' signatures with those it read).
    try:
        assert _wait_for(proc, lines, lambda s: s.startswith("rendered")), lines
        assert tuple(np.asarray(Image.open(out))[8, 8]) == (255, 0, 0, 255)
        shader.write_text("void main() { out_color = vec4(broken); }\n")  # a compile error: keeps watching
        assert _wait_for(proc, lines, lambda s: s.startswith("error:") and "w.frag:1" in s), lines
        shader.write_text("void main() { out_color = vec4(0.0, 1.0, 0.0, 1.0); }\n")
        assert _wait_for(proc, lines, lambda s: sum(x.startswith("rendered") for x in lines) >= 2), lines
        assert tuple(np.asarray(Image.open(out))[8, 8]) == (0, 255, 0, 255)
        scene.write_text(scene.read_text().replace("diffuse = [0.2, 0.4, 0.6]", "diffuse = [0.2, 0.4, 0.7]"))
        proc.wait(timeout=300)  # the scene edit is the fourth render
        assert proc.returncode == 0
        assert sum(x.startswith("rendered") for x in lines) == 3 and "custom w.frag" in lines[0]
    finally:
        _reap(proc)


def _reap(proc) -> None:
    """The watch process ended (killed if still running) and reaped, its readers done, its pipes closed: a
    Popen left running, or a pipe left open, warns (ResourceWarning) in a later test."""
    if proc.poll() is None:
        proc.kill()
    proc.wait()
    for reader in getattr(proc, "readers", ()):
        reader.join(timeout=30)
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            stream.close()


def _watch(tmp_path, scene, *extra):
    import threading

    proc = subprocess.Popen([sys.executable, "-m", "renderer", "watch", scene, "-o", tmp_path / "o.png", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONUNBUFFERED="1"))
    lines: list[str] = []
    proc.readers = [threading.Thread(target=lambda s=stream: lines.extend(iter(s.readline, "")), daemon=True)
                    for stream in (proc.stdout, proc.stderr)]
    for reader in proc.readers:
        reader.start()
    return proc, lines


def test_watch_recovers_when_the_fix_is_made_in_an_included_file(tmp_path):
    """The compile error is in an #include'd file and so is its fix: watch follows the includes it reads from
    the sources, even while the shader does not compile, and never needed the main shader touched."""
    from PIL import Image

    lib = tmp_path / "lib"
    lib.mkdir()
    header = lib / "color.glsl"
    header.write_text("vec4 tint() { return vec4(1.0, 0.0, 0.0, 1.0); }\n")
    (tmp_path / "w.frag").write_text('#include "lib/color.glsl"\nvoid main() { out_color = tint(); }\n')
    scene = tmp_path / "scene.toml"
    scene.write_text(PLANE.format(object='fragment = "w.frag"'))
    proc, lines = _watch(tmp_path, scene, "--count", "3")
    try:
        assert _wait_for(proc, lines, lambda s: s.startswith("rendered")), lines
        header.write_text("vec4 tint() { return vec4(broken); }\n")
        assert _wait_for(proc, lines, lambda s: s.startswith("error:") and "color.glsl:1" in s), lines
        header.write_text("vec4 tint() { return vec4(0.0, 1.0, 0.0, 1.0); }\n")
        proc.wait(timeout=300)  # the fix of the include is the third render
        assert proc.returncode == 0, lines
        assert sum(x.startswith("rendered") for x in lines) == 2, lines
        assert tuple(np.asarray(Image.open(tmp_path / "o.png"))[8, 8]) == (0, 255, 0, 255)
    finally:
        _reap(proc)


def test_watch_broken_from_its_first_render_follows_the_include_that_breaks_it(tmp_path):
    (tmp_path / "color.glsl").write_text("vec4 tint() { return vec4(broken); }\n")
    (tmp_path / "w.frag").write_text('#include "color.glsl"\nvoid main() { out_color = tint(); }\n')
    scene = tmp_path / "scene.toml"
    scene.write_text(PLANE.format(object='fragment = "w.frag"'))
    proc, lines = _watch(tmp_path, scene, "--count", "2")
    try:
        assert _wait_for(proc, lines, lambda s: s.startswith("error:") and "color.glsl:1" in s), lines
        (tmp_path / "color.glsl").write_text("vec4 tint() { return vec4(0.0, 0.0, 1.0, 1.0); }\n")
        proc.wait(timeout=300)
        assert proc.returncode == 0 and sum(x.startswith("rendered") for x in lines) == 1, lines
    finally:
        _reap(proc)


def test_ctrl_c_ends_watch_with_exit_130(tmp_path):
    import signal

    scene = tmp_path / "scene.toml"
    scene.write_text(PLANE.format(object=""))
    proc, lines = _watch(tmp_path, scene)
    try:
        assert _wait_for(proc, lines, lambda s: s.startswith("rendered")), lines
        proc.send_signal(signal.SIGINT)  # while it waits for a change
        assert proc.wait(timeout=60) == 130, lines
        assert not any("Traceback" in x for x in lines), lines
    finally:
        _reap(proc)


# ---------------------------------------------------------------- errors that point at the right thing


def test_a_define_is_blamed_only_for_what_its_expansion_brings(tmp_path, vulkan):
    # A plain typo on a line that also uses a define: the define is innocent.
    shaders = {"t.frag": "void main() {\n    float x = BANDS + undefined_thing;\n    out_color = vec4(x);\n}\n"}
    err = compile_error(tmp_path, vulkan, shaders, 'fragment = "t.frag"', defines={"BANDS": "4"})
    assert err.line == 2 and "'undefined_thing' : undeclared identifier" in err.message
    assert "expansion" not in err.message
    # The same identifier brought in by a define's expansion: that define is named.
    shaders = {"u.frag": "void main() {\n    float x = BANDS + OTHER;\n    out_color = vec4(x);\n}\n"}
    err = compile_error(tmp_path, vulkan, shaders, 'fragment = "u.frag"',
                        defines={"BANDS": "4", "OTHER": "undefined_thing"})
    assert err.line == 2 and err.message.endswith("(in the expansion of -D OTHER=undefined_thing)")
    # A syntax error names no token: blamed when it goes away with the define out of the way, not otherwise.
    shaders = {"s.frag": "void main() {\n    out_color = vec4(COLOR);\n}\n"}
    err = compile_error(tmp_path, vulkan, shaders, 'fragment = "s.frag"', defines={"COLOR": "1.0 +"})
    assert "syntax error" in err.message and err.message.endswith("(in the expansion of -D COLOR=1.0 +)")
    shaders = {"p.frag": "void main() {\n    out_color = vec4(BANDS) +;\n}\n"}
    err = compile_error(tmp_path, vulkan, shaders, 'fragment = "p.frag"', defines={"BANDS": "4"})
    assert "syntax error" in err.message and "expansion" not in err.message


def test_every_compile_error_is_shown_with_its_file_and_line(tmp_path, vulkan):
    (tmp_path / "lib").mkdir()
    shaders = {"m.frag": '#include "bad.glsl"\nvoid main() {\n    float x = a;\n    float y = b;\n'
                         "    out_color = vec4(x, y, 0.0, 1.0);\n}\n",
               "lib/bad.glsl": "float helper() {\n    return nope;\n}\n"}
    err = compile_error(tmp_path, vulkan, shaders, 'fragment = "m.frag"', include_dirs=[tmp_path / "lib"])
    assert Path(err.file).name == "bad.glsl" and err.line == 2 and "'nope'" in err.message
    assert "m.frag:3: 'a' : undeclared identifier" in err.message
    assert "m.frag:4: 'b' : undeclared identifier" in err.message
    assert "\n" not in str(err)
    # Capped: a shader with many errors lists the first ones and counts the rest.
    many = "void main() {\n" + "".join(f"    float v{i} = u{i};\n" for i in range(20)) + "    out_color = vec4(1);\n}\n"
    err = compile_error(tmp_path, vulkan, {"n.frag": many}, 'fragment = "n.frag"')
    assert err.line == 2 and "n.frag:9: 'u7'" in err.message and "'u8'" not in err.message
    assert err.message.endswith("(and 12 more error(s))")


def test_a_version_line_gets_the_rule_and_its_line(tmp_path, vulkan):
    shaders = {"v.frag": "// my shader\n#version 450\nvoid main() { out_color = vec4(1.0); }\n"}
    err = compile_error(tmp_path, vulkan, shaders, 'fragment = "v.frag"')
    assert Path(err.file).name == "v.frag" and err.line == 2
    assert "the renderer supplies #version and the interface header (shaders/interface_frag.glsl)" in err.message


def test_a_fragment_shader_that_never_writes_out_color_warns(tmp_path, vulkan):
    import warnings

    from renderer.errors import ShaderWarning

    (tmp_path / "w.frag").write_text("void main() {\n    float unused = 1.0;\n}\n")
    (tmp_path / "ok.frag").write_text("void main() {\n    out_color.r = 1.0;\n"
                                      "    out_color.gba = vec3(1.0);\n}\n")
    for name in ("w", "ok"):
        (tmp_path / f"{name}.toml").write_text(PLANE.replace("{object}", f'fragment = "{name}.frag"'))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        vulkan.render(load_scene(tmp_path / "ok.toml"))  # writes out_color through swizzles: no warning
        assert caught == []
        vulkan.render(load_scene(tmp_path / "w.toml"))
        vulkan.render(load_scene(tmp_path / "w.toml"))  # said once per module, not per frame
    assert [w.category for w in caught] == [ShaderWarning]
    assert "w.frag: the fragment shader never writes out_color" in str(caught[0].message)
    # On the command line: one warning line, exit 0, the image written.
    proc = subprocess.run([sys.executable, "-m", "renderer", "render", tmp_path / "w.toml", "-o", tmp_path / "w.png"],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0 and (tmp_path / "w.png").is_file()
    assert proc.stderr == "warning: w.frag: the fragment shader never writes out_color; its pixels come out " \
                          "transparent black\n"


def test_spirv_reflection_sees_stores_through_access_chains(vulkan):
    from renderer.scene.variant import ProgramKey
    from renderer.vulkan.reflect import writes_output

    frag = ProgramKey("phong", True, False)
    spirv = vulkan.compiler.program(frag)  # mesh.frag writes out_color
    assert writes_output(spirv["frag"], "out_color")
    assert writes_output(spirv["frag"], "no_such_output")  # absent: never a false alarm
    with pytest.raises(ValueError):
        writes_output(b"\x00" * 20)


_TWIN_VERT = "void main() {\n    gl_Position = object.clip_from_object * vec4(position, 1.0);\n" \
             "    world_position = position; world_normal = vec3(0, 1, 0); vertex_color = vec4(1.0);\n}\n"
_TWIN = """import numpy as np
from reference.shaders import mat_vec


def vertex(u, attributes, *, key, defines):
    p = np.concatenate([attributes["position"], np.ones((len(attributes["position"]), 1), np.float32)], axis=1)
    return {RETURNED}
"""


@pytest.mark.parametrize("returned, words", [
    ('{"gl_Position": mat_vec(u.clip_from_object, p), "world_position": p[:, :3]}',
     "returned no 'world_normal'; a vertex twin returns a dict of gl_Position, world_position, world_normal"),
    ('{"world_position": p[:, :3], "world_normal": p[:, :3]}', "returned no 'gl_Position'"),
    ('[p]', "returned list, not a dict"),
    ('{"gl_Position": p[:, :3], "world_position": p[:, :3], "world_normal": p[:, :3]}',
     "'gl_Position' has shape"),
])
def test_a_vertex_twin_missing_a_varying_names_file_function_and_key(tmp_path, returned, words):
    import renderer

    (tmp_path / "v.vert").write_text(_TWIN_VERT)
    (tmp_path / "v_twin.py").write_text(_TWIN.replace("{RETURNED}", returned))
    text = PLANE.replace("[[materials]]", "[[lights]]\ntype = 'directional'\ndirection = [0, -1, 0]\n[[materials]]")
    scene = scene_in(tmp_path, {}, 'vertex = "v.vert"\ntwin = "v_twin.py"\nshading = "phong"', text=text)
    with pytest.raises(InputError) as info:
        renderer.render(scene, backend="reference")
    err = info.value
    assert Path(err.file).name == "v_twin.py" and err.line == 5 and err.key == "vertex()"
    assert words in err.message, err.message
    assert err.exit_code == 2


def test_compare_explains_its_define_and_include_options():
    proc = subprocess.run([sys.executable, "-m", "renderer", "compare", "--help"], capture_output=True, text=True)
    assert proc.returncode == 0
    text = " ".join(proc.stdout.split())
    assert "-D NAME[=VALUE] a #define for custom shaders" in text
    assert "-I DIR an include directory for custom shaders" in text


def test_the_documented_minimal_vertex_twin_matches_its_shader(tmp_path, vulkan):
    import re

    import reference

    shaders_doc = (ROOT / "docs" / "shaders.md").read_text()
    twin = re.search(r"A minimal vertex\s+twin.*?```python\n(.*?)```", shaders_doc, flags=re.S).group(1)
    (tmp_path / "lift_twin.py").write_text(twin)
    vert = ("void main() {\n    vec4 p = vec4(position + vec3(0.0, LIFT, 0.0), 1.0);\n"
            "    gl_Position = object.clip_from_object * p;\n    world_position = (object.world_from_object * p).xyz;\n"
            "    world_normal = mat3(object.normal_from_object) * normal;\n}\n")
    text = PLANE.replace("[[materials]]", "[[lights]]\ntype = 'directional'\ndirection = [0, -1, 0]\n[[materials]]")
    text = text.replace('mesh = "plane"', 'mesh = "sphere"\nsubdivisions = 8')
    scene = scene_in(tmp_path, {"lift.vert": vert}, 'vertex = "lift.vert"\ntwin = "lift_twin.py"',
                     text=text.replace("eye = [0, 5, 0]", "eye = [0, 5, 0.001]"), defines={"LIFT": "0.5"})
    gpu = vulkan.render(scene).image
    ref = reference.render(scene, "fp32")
    assert (gpu[..., :3].sum(-1) > 0).sum() > 50
    assert np.abs(gpu.astype(int) - ref).max() <= 1


def test_custom_fragment_shaders_with_and_without_a_custom_vertex_shader_in_one_scene(tmp_path, render):
    """Two programs whose keys differ first in a shader path that one of them has not: the frame key sorts them
    (this scene was an internal failure)."""
    frag = "void main() { out_color = vec4(object.diffuse.rgb, 1.0); }\n"
    vert = ("void main() { vec4 p = vec4(position, 1.0); gl_Position = object.clip_from_object * p;\n"
            "world_position = vec3(0.0); world_normal = vec3(0.0); vertex_color = vec4(0.0); }\n")
    (tmp_path / "f.frag").write_text(frag)
    (tmp_path / "v.vert").write_text(vert)
    text = PLANE.replace("{object}", 'fragment = "f.frag"\ntransform = [{scale = 0.5}]') + (
        '[[objects]]\nmesh = "plane"\nmaterial = "m"\nvertex = "v.vert"\nfragment = "f.frag"\n'
        'transform = [{translate = [0, 1, 0]}]\n')
    path = tmp_path / "scene.toml"
    path.write_text(text)
    img = render(load_scene(path))
    assert (img[..., :3] == [51, 102, 153]).all(axis=-1).sum() == 16 * 16  # the second plane covers the view
