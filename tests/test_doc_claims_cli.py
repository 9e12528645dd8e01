"""Claims of docs/cli.md, docs/compare.md, docs/shaders.md and docs/drivers.md (`--driver`, `renderer calibrate`)
that no other test pinned exactly, each checked as the doc states it: the exact error lines of the command line,
what `render` writes per format, `--set` by name and its misspelling hints, the sequence's frame uniform, the
`-D`/`-I` options, compile errors and sampler refusals through the command, `compare`'s report, worst list and diff
image through the command on both sides of the list's bound, the refusal of an unmeasured driver until it is
calibrated (and after `--forget`), the calibration's probes, search order, choice and record, the driver names and
the reference's rules without a device.

Each test's docstring quotes the sentence it pins; values are the doc's, not the code's constants. Commands run in
process through `renderer.cli.main` (tier markers per test: unit for no-render or tiny-render command tests, parity
for compare and calibrate)."""

from __future__ import annotations

import itertools
import json
import re
import textwrap
import types
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from renderer import cli

ROOT = Path(__file__).resolve().parent.parent

TRI = """\
[output]
width = 16
height = 12
{output}
[camera]
projection = "screen"
[[objects]]
vertices = [[0, 0, 0.5], [16, 0, 0.5], [0, 12, 0.5]]
{object}
"""
COLORS = "colors = [[0.25, 0.5, 1.0], [0.25, 0.5, 1.0], [0.25, 0.5, 1.0]]"


def tri(output: str = "", obj: str = COLORS) -> str:
    return TRI.format(output=output, object=obj)


@pytest.fixture(autouse=True)
def _plain_environment(monkeypatch):
    for name in ("RENDERER_DEBUG", "RENDERER_TIMEOUT", "RENDERER_RULES_UNMEASURED"):
        monkeypatch.delenv(name, raising=False)


def run(capsys, *argv):
    """`renderer ARGV...` in process: (exit code, stdout, stderr)."""
    try:
        code = cli.main([str(a) for a in argv])
    except SystemExit as exc:  # argparse's errors end the process with 2
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def files(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


# ---------------------------------------------------------------- the command line's error lines


@pytest.mark.unit
def test_a_misspelled_command_or_choice_names_the_closest(capsys, tmp_path):
    """cli.md: `error: command line: argument COMMAND: invalid choice: 'rendr' (choose from 'render', 'watch',
    ...) (did you mean 'render'?)`; "A misspelled command or choice (`--backend vulkn`) names the closest one"."""
    code, out, err = run(capsys, "rendr", tmp_path / "s.toml")
    line = err.strip()
    assert (code, out, err.count("\n")) == (2, "", 1)
    assert line.startswith("error: command line: argument COMMAND: invalid choice: 'rendr' (choose from 'render', "
                           "'watch', "), line
    assert line.endswith(") (did you mean 'render'?)"), line
    code, out, err = run(capsys, "render", tmp_path / "s.toml", "-o", tmp_path / "o.png", "--backend", "vulkn")
    assert (code, out) == (2, "")
    assert err.strip() == ("error: command line: render: argument --backend: invalid choice: 'vulkn' (choose from "
                           "'vulkan', 'reference') (did you mean 'vulkan'?)")
    assert files(tmp_path) == []


@pytest.mark.unit
@pytest.mark.parametrize("typed, meant", [("formatt", "format"),  # a letter added
                                          ("sample", "samples"),  # a letter dropped
                                          ("formet", "format"),  # a letter changed
                                          ("fromat", "format")])  # two swapped
def test_a_misspelled_set_key_is_refused_with_the_key_it_misspells(capsys, tmp_path, typed, meant):
    """cli.md: "Every key of every table (... in `--set` ...) is checked against the keys that table has: a key it
    does not have is refused first, with the known key it most likely misspells (the fewest edits: a letter added,
    dropped, changed, or two swapped)"."""
    scene = tmp_path / "s.toml"
    scene.write_text(tri())
    code, out, err = run(capsys, "render", scene, "-o", tmp_path / "o.png", "--set", f"output.{typed}=4")
    assert (code, out) == (2, "")
    assert err.strip() == f"error: command line: output.{typed}: unknown key (did you mean '{meant}'?)"
    assert files(tmp_path) == ["s.toml"]


@pytest.mark.unit
def test_samples_3_is_the_documented_line_on_every_command_that_renders(capsys, tmp_path):
    """cli.md: `error: command line: output.samples: 3 is not one of 1, 4`; "The size options `--width`, `--height`
    and `--samples` (override `output.width`, `output.height`, `output.samples`) are taken by every command that
    renders: `render`, `watch`, `compare`"; "Nothing is written on an error"."""
    scene = tmp_path / "s.toml"
    scene.write_text(tri())
    line = "error: command line: output.samples: 3 is not one of 1, 4"
    for argv in (["render", scene, "-o", tmp_path / "o.png", "--samples", "3"],
                 ["render", scene, "-o", tmp_path / "o.png", "--set", "output.samples=3"],
                 ["compare", scene, "--report", tmp_path / "r.json", "--samples", "3"]):
        code, out, err = run(capsys, *argv)
        assert (code, out, err.strip()) == (2, "", line), argv
    # watch prints the error and goes on watching ("an error ... is printed and watching goes on"): --count 1 ends
    # it after that one render, with nothing written.
    code, out, err = run(capsys, "watch", scene, "-o", tmp_path / "o.png", "--count", "1", "--samples", "3")
    assert (code, out, err.strip()) == (0, "", line)
    assert files(tmp_path) == ["s.toml"]
    # The two counts it names are taken.
    for samples in ("1", "4"):
        code, _, err = run(capsys, "render", scene, "--npy", tmp_path / f"s{samples}.npy", "--samples", samples)
        assert code == 0, err
        assert np.load(tmp_path / f"s{samples}.npy").shape == (12, 16, 4)


# ---------------------------------------------------------------- render: what it writes


OUT_OF_RANGE = "void main() { out_color = vec4(1.5, -0.25, 0.25, 1.0); }\n"


@pytest.mark.unit
def test_png_and_npy_per_format(capsys, tmp_path):
    """cli.md: "PNG output is 8-bit RGBA for `rgba8` scenes and 16-bit RGBA (clamp to [0, 1], x 65535) for the
    float formats; `--npy` keeps the exact (H, W, 4) values (uint8, float16 or float32)"."""
    import png

    (tmp_path / "c.frag").write_text(OUT_OF_RANGE)
    expected_npy = {"rgba8": np.uint8, "rgba16f": np.float16, "rgba32f": np.float32}
    for fmt, dtype in expected_npy.items():
        scene = tmp_path / f"{fmt}.toml"
        scene.write_text(tri(f'format = "{fmt}"', 'fragment = "c.frag"'))
        code, _, err = run(capsys, "render", scene, "-o", tmp_path / f"{fmt}.png", "--npy", tmp_path / f"{fmt}.npy")
        assert code == 0, err
        raw = np.load(tmp_path / f"{fmt}.npy")
        assert raw.shape == (12, 16, 4) and raw.dtype == dtype, (fmt, raw.dtype)
        width, height, rows, info = png.Reader(bytes=(tmp_path / f"{fmt}.png").read_bytes()).read()
        pixels = np.array([np.asarray(r) for r in rows]).reshape(height, width, -1)
        assert (width, height, pixels.shape[2], info["alpha"]) == (16, 12, 4, True), fmt
        inside = (1, 1)  # a pixel the triangle covers
        if fmt == "rgba8":
            assert info["bitdepth"] == 8
            assert np.array_equal(pixels, raw) and tuple(raw[inside]) == (255, 0, 64, 255)
        else:
            assert info["bitdepth"] == 16
            assert tuple(float(v) for v in raw[inside]) == (1.5, -0.25, 0.25, 1.0)  # exact, unclamped
            assert tuple(pixels[inside][[0, 1, 3]]) == (65535, 0, 65535)  # clamped to [0, 1]
            assert abs(int(pixels[inside][2]) - 0.25 * 65535) <= 0.5
            assert np.abs(pixels - np.clip(raw.astype(np.float64), 0, 1) * 65535).max() <= 0.5


NAMED = """\
[output]
width = 16
height = 12
[camera]
projection = "perspective"
eye = [0, 0, 3]
target = [0, 0, 0]
fov_y = 45
near = 0.1
far = 10
[[lights]]
name = "rim"
type = "directional"
direction = [0, -1, 0]
intensity = 0.2
[[lights]]
name = "key"
type = "directional"
direction = [-0.3, -0.4, -1]
[[objects]]
name = "box"
mesh = "cube"
transform = [{scale = 0.5}, {translate = [0.7, 0, 0]}]
[[objects]]
name = "ball"
mesh = "sphere"
subdivisions = 6
transform = [{translate = [-0.6, 0, 0]}]
"""


@pytest.mark.unit
def test_set_names_an_entry_by_the_name_it_was_given(capsys, tmp_path):
    """cli.md: "an entry of `lights`, `materials` or `objects` is named by its index or by the `name` it was given
    (`--set objects.ball.shading=flat`, `--set lights.key.intensity=2`), and an unknown name is an error with the
    names there are"."""
    scene = tmp_path / "s.toml"
    scene.write_text(NAMED)
    code, text, err = run(capsys, "render", scene, "--npy", tmp_path / "name.npy", "--explain",
                          "--set", "objects.ball.shading=flat", "--set", "lights.key.intensity=2")
    assert code == 0, err
    pipelines = [line for line in text.splitlines() if line.startswith("pipeline:")]
    assert sorted(p.split()[1] for p in pipelines) == ["shading=flat", "shading=phong"]
    assert "object 1 (ball): " in text
    code, _, err = run(capsys, "render", scene, "--npy", tmp_path / "index.npy",
                       "--set", "objects.1.shading=flat", "--set", "lights.1.intensity=2")  # the named ones
    assert code == 0, err
    code, _, err = run(capsys, "render", scene, "--npy", tmp_path / "plain.npy")
    assert code == 0, err
    by_name, by_index, plain = (np.load(tmp_path / f"{n}.npy") for n in ("name", "index", "plain"))
    assert np.array_equal(by_name, by_index) and not np.array_equal(by_name, plain)
    code, out, err = run(capsys, "render", scene, "-o", tmp_path / "o.png", "--set", "lights.fill.intensity=2")
    assert (code, out) == (2, "")
    assert err.strip() == ("error: command line: lights.fill.intensity: lights has no entry named 'fill' ('rim', "
                           "'key'; or an index 0-1)")
    assert not (tmp_path / "o.png").exists()


FRAME_INFO = "void main() { out_color = frame.frame_info; }\n"


@pytest.mark.unit
@pytest.mark.parametrize("fps", [None, "4"])
def test_each_frame_of_a_sequence_sees_its_frame_info(capsys, tmp_path, fps):
    """cli.md: "shaders see `frame.frame_info` = (frame, frame / fps, width, height), derived from the frame number
    alone" (`--fps F`, default 30: renderer render --help)."""
    (tmp_path / "f.frag").write_text(FRAME_INFO)
    scene = tmp_path / "s.toml"
    scene.write_text(tri('format = "rgba32f"', 'fragment = "f.frag"'))
    chosen = [] if fps is None else ["--fps", fps]
    code, _, err = run(capsys, "render", scene, "--frames", "3", *chosen, "--npy", tmp_path / "f_%d.npy")
    assert code == 0, err
    rate = 30.0 if fps is None else float(fps)
    for frame in range(3):
        info = np.load(tmp_path / f"f_{frame}.npy")[1, 1]
        assert info[0] == frame and info[2:].tolist() == [16.0, 12.0], (frame, info)
        assert info[1] == pytest.approx(frame / rate, rel=1e-6, abs=0), (frame, info)


@pytest.mark.unit
def test_d_and_i_on_the_command_line_add_to_the_scenes_shaders_table(capsys, tmp_path):
    """shaders.md: "A `[shaders]` table sets ... `defines = { BANDS = 4 }` and `include = ["dir"]`; `-D NAME=VALUE`
    on the command line adds to the defines and wins over one of the same name, and `-I DIR` adds a folder" (a
    bare `-D NAME` is 1, renderer/cliargs.py)."""
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "half.glsl").write_text("float half_of(float x) { return 0.5 * x; }\n")
    (tmp_path / "c.frag").write_text('#include "half.glsl"\n'
                                     "void main() { out_color = vec4(RED, GREEN, half_of(BLUE), 1.0); }\n")
    scene = tmp_path / "s.toml"
    scene.write_text(tri(obj='fragment = "c.frag"').replace(
        "[camera]", '[shaders]\ndefines = { RED = 1.0, GREEN = "0.0", BLUE = "0.0" }\n[camera]'))
    code, _, err = run(capsys, "render", scene, "--npy", tmp_path / "c.npy", "-D", "GREEN=0.6", "-D", "BLUE",
                       "-I", tmp_path / "lib")
    assert code == 0, err
    assert tuple(np.load(tmp_path / "c.npy")[1, 1]) == (255, 153, 128, 255)
    code, _, err = run(capsys, "render", scene, "--npy", tmp_path / "d.npy", "-D", "GREEN=0.6", "-D", "BLUE")
    assert code == 2 and err.startswith("error: ") and not (tmp_path / "d.npy").exists()  # half.glsl: only in -I


@pytest.mark.unit
def test_an_include_is_found_in_the_scenes_folders_before_the_command_lines(capsys, tmp_path):
    """shaders.md: "`-I DIR` adds a folder searched after the scene's own (an `#include` is looked for ...
    in the scene's folders in order, the `-I` folders ...)": a header in both is the scene's, and of two scene
    folders the first's."""
    for folder, red in (("first", 0.2), ("second", 0.4), ("cli", 0.6)):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "tone.glsl").write_text(f"float tone() {{ return {red}; }}\n")
    (tmp_path / "c.frag").write_text('#include "tone.glsl"\nvoid main() { out_color = vec4(tone(), 0, 0, 1); }\n')
    scene = tmp_path / "s.toml"
    scene.write_text(tri(obj='fragment = "c.frag"').replace("[camera]",
                                                            '[shaders]\ninclude = ["first", "second"]\n[camera]'))
    code, _, err = run(capsys, "render", scene, "--npy", tmp_path / "c.npy", "-I", tmp_path / "cli")
    assert code == 0, err
    assert np.load(tmp_path / "c.npy")[1, 1, 0] == round(0.2 * 255)
    scene.write_text(tri(obj='fragment = "c.frag"'))
    code, _, err = run(capsys, "render", scene, "--npy", tmp_path / "d.npy", "-I", tmp_path / "cli")
    assert code == 0 and np.load(tmp_path / "d.npy")[1, 1, 0] == round(0.6 * 255), err


@pytest.mark.unit
def test_the_shader_file_itself_is_the_one_compiled_whatever_the_include_folders_hold(capsys, tmp_path):
    """shaders.md: the shader file is the object's (paths relative to the scene) and an `#include` is looked for
    "in the shader file's folder, the scene's folders in order, the `-I` folders": a file of the same name in an
    include folder, or the project's own `mesh.frag`, is never compiled in its place."""
    (tmp_path / "inc").mkdir()
    (tmp_path / "cli").mkdir()
    for folder, red in ((tmp_path, 0.2), (tmp_path / "inc", 0.4), (tmp_path / "cli", 0.6)):
        for name in ("t.frag", "mesh.frag"):
            (folder / name).write_text(f"void main() {{ out_color = vec4({red}, 0.0, 0.0, 1.0); }}\n")
    scene = tmp_path / "s.toml"
    for fragment in ("t.frag", "mesh.frag"):
        scene.write_text(tri(obj=f'fragment = "{fragment}"').replace(
            "[camera]", '[shaders]\ninclude = ["inc"]\n[camera]'))
        out = tmp_path / f"{fragment}.npy"
        code, _, err = run(capsys, "render", scene, "--npy", out, "-I", tmp_path / "cli")
        assert code == 0 and np.load(out)[1, 1, 0] == round(0.2 * 255), (fragment, err)


@pytest.mark.unit
def test_a_header_is_found_at_the_first_place_of_the_documented_order(capsys, tmp_path):
    """shaders.md: "an `#include` is looked for beside the file that includes it first, then in the shader file's
    folder, the scene's folders in order, the `-I` folders, and last the project's `shaders/`, where
    `lighting.glsl` is": a header at every place, taken away from the first place that has it one after the
    other; and a header of the project's own name in a user's folder is the user's."""
    places = [tmp_path / "shader", tmp_path / "inc1", tmp_path / "inc2", tmp_path / "cli1", tmp_path / "cli2"]
    for level, folder in enumerate(places, start=1):
        folder.mkdir()
        (folder / "tone.glsl").write_text(f"float tone() {{ return {level / 10 + 0.02}; }}\n")  # no half level
    (places[0] / "c.frag").write_text('#include "tone.glsl"\nvoid main() { out_color = vec4(tone(), 0, 0, 1); }\n')
    scene = tmp_path / "s.toml"
    scene.write_text(tri(obj='fragment = "shader/c.frag"').replace(
        "[camera]", '[shaders]\ninclude = ["inc1", "inc2"]\n[camera]'))
    for level, folder in enumerate(places, start=1):
        out = tmp_path / f"{level}.npy"
        code, _, err = run(capsys, "render", scene, "--npy", out, "-I", places[3], "-I", places[4])
        assert code == 0 and np.load(out)[1, 1, 0] == round((level / 10 + 0.02) * 255), (level, err)
        (folder / "tone.glsl").unlink()
    (places[1] / "lighting.glsl").write_text("float tone() { return 0.92; }\n")
    (places[0] / "c.frag").write_text('#include "lighting.glsl"\nvoid main() { out_color = vec4(tone(), 0, 0, 1); }\n')
    code, _, err = run(capsys, "render", scene, "--npy", tmp_path / "l.npy")
    assert code == 0 and np.load(tmp_path / "l.npy")[1, 1, 0] == round(0.92 * 255), err


@pytest.mark.unit
@pytest.mark.parametrize("typed, meant", [("widht", "width"), ("heigth", "height"), ("formatt", "format")])
def test_a_misspelled_set_key_beside_the_key_it_misspells_is_hinted_too(capsys, tmp_path, typed, meant):
    """cli.md: a key the table does not have is refused "with the known key it most likely misspells" - also
    when the scene sets that key already, as `--set` usually finds it."""
    scene = tmp_path / "s.toml"
    scene.write_text(tri(output='format = "rgba8"'))
    code, out, err = run(capsys, "render", scene, "-o", tmp_path / "o.png", "--set", f"output.{typed}=4")
    assert (code, out) == (2, "")
    assert err.strip() == f"error: command line: output.{typed}: unknown key (did you mean '{meant}'?)"


# ---------------------------------------------------------------- custom shaders through the command

MANY = "void main() {{\n{body}    out_color = vec4(1.0);\n}}\n"


def _undeclared(n: int) -> str:
    return MANY.format(body="".join(f"    float v{i} = u{i};\n" for i in range(n)))


def _listed(name: str, n: int) -> str:
    return "; ".join(f"{name}:{i + 2}: 'u{i}' : undeclared identifier" for i in range(n))


COMPILE_ERRORS = {
    # name: (files, object keys, extra options, the whole error line)
    "two errors": ({"m.frag": "void main() {\n    out_color = vec4(1.0);\n    float x = a;\n    float y = b;\n}\n"},
                   'fragment = "m.frag"', [],
                   "error: m.frag:3: fragment shader does not compile: 'a' : undeclared identifier; m.frag:4: 'b' : "
                   "undeclared identifier"),
    "eight errors": ({"e.frag": _undeclared(8)}, 'fragment = "e.frag"', [],
                     "error: e.frag:2: fragment shader does not compile: " + _listed("e.frag", 8)[len("e.frag:2: "):]),
    "nine errors": ({"e.frag": _undeclared(9)}, 'fragment = "e.frag"', [],
                    "error: e.frag:2: fragment shader does not compile: " + _listed("e.frag", 8)[len("e.frag:2: "):]
                    + "; (and 1 more error(s))"),
    "in an include": ({"i.frag": '#include "helper.glsl"\nvoid main() { out_color = vec4(helper(), 1.0); }\n',
                       "lib/helper.glsl": "vec3 helper() {\n    return vec3(1.0)\n}\n"},
                      'fragment = "i.frag"', ["-I", "lib"],
                      "error: lib/helper.glsl:3: fragment shader does not compile: '' :  syntax error, unexpected "
                      "RIGHT_BRACE, expecting COMMA or SEMICOLON"),  # glslang says what it expected, too
    "a define's expansion": ({"bad.frag": "void main() {\n    float k = 1.0;\n    out_color = vec4(COLOR);\n}\n"},
                             'fragment = "bad.frag"', ["-D", "COLOR=1.0 +"],
                             "error: bad.frag:3: fragment shader does not compile: '' :  syntax error, unexpected "
                             "RIGHT_PAREN (in the expansion of -D COLOR=1.0 +)"),
    "version in a fragment shader": ({"v.frag": "#version 450\nvoid main() { out_color = vec4(1.0); }\n"},
                                     'fragment = "v.frag"', [],
                                     "error: v.frag:1: fragment shader does not compile: '#version' : the renderer "
                                     "supplies #version and the interface header (shaders/interface_frag.glsl) before "
                                     "this file; remove this line"),
    "version in a vertex shader": ({"v.vert": "// mine\n#version 450\nvoid main() { gl_Position = vec4(position, "
                                              "1.0); }\n"},
                                   'vertex = "v.vert"', [],
                                   "error: v.vert:2: vertex shader does not compile: '#version' : the renderer "
                                   "supplies #version and the interface header (shaders/interface_vert.glsl) before "
                                   "this file; remove this line"),
}


@pytest.mark.unit
@pytest.mark.parametrize("case", sorted(COMPILE_ERRORS))
def test_a_compile_error_is_the_documented_line_exit_2_and_no_image(capsys, tmp_path, monkeypatch, case):
    """shaders.md: "Compile errors come back as one line against the user's own file and line — inside an include,
    the include's path; every error of the stage, each with its file and line (the first 8, then a count); a `-D`
    define is named only when the error comes from its expansion — with exit 2 and no image", as its examples
    (`error: m.frag:3: ...; m.frag:4: 'b' : undeclared identifier`, `error: lib/helper.glsl:3: ...`, `(in the
    expansion of -D COLOR=1.0 +)`, `error: v.frag:1: ... '#version' : ...; remove this line`)."""
    shaders, keys, options, line = COMPILE_ERRORS[case]
    monkeypatch.chdir(tmp_path)
    for name, text in shaders.items():
        (tmp_path / name).parent.mkdir(exist_ok=True)
        (tmp_path / name).write_text(text)
    Path("s.toml").write_text(tri(obj=keys))
    code, out, err = run(capsys, "render", "s.toml", "-o", "o.png", *options)
    assert (code, out) == (2, "")
    assert err == line + "\n"
    assert not Path("o.png").exists()


TEXTURED = """\
[output]
width = 16
height = 12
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
[[textures]]
name = "checker"
procedural = "checker"
size = [8, 8]
squares = 4
[[textures]]
name = "ramp"
procedural = "checker"
size = [2, 2]
squares = 2
{shaders}
[[objects]]
mesh = "plane"
{object}
"""
NOT_BINDABLE = ("the renderer binds a texture declared as `uniform sampler2D NAME;`, alone on its line and without a "
                "layout (NAME: a [[textures]] entry)")


@pytest.mark.unit
@pytest.mark.parametrize("declaration, said", [
    ("uniform sampler2D chekcer;",
     "`uniform sampler2D chekcer;` names no texture (textures: checker, ramp) (did you mean 'checker'?)"),
    ("layout(binding = 0) uniform sampler2D checker;", NOT_BINDABLE),
    ("uniform sampler2D checker[2];", NOT_BINDABLE),
    ("uniform isampler2D checker;", NOT_BINDABLE),
    ("uniform sampler2D checker; uniform sampler2D ramp;", NOT_BINDABLE),
    # "lines under an #if do" count: this one names a texture the scene does not define.
    ("#if 0\nuniform sampler2D grid;\n#endif", "`uniform sampler2D grid;` names no texture (textures: checker, ramp)"),
])
@pytest.mark.parametrize("where", ["object", "shaders table"])
def test_a_sampler_refusal_is_the_documented_line(capsys, tmp_path, monkeypatch, declaration, said, where):
    """shaders.md: "Refused, with the shader file, the line and the object's key (`objects[i].fragment`, or
    `shaders.fragment` for the `[shaders]` table's file), exit 2:" `error: shaders/mix.frag:3: objects[0].fragment:
    `uniform sampler2D chekcer;` names no texture (textures: checker, ramp) (did you mean 'checker'?)` and `error:
    shaders/mix.frag:3: objects[0].fragment: the renderer binds a texture declared as ...`; "The second is any other
    sampler uniform: with a `layout(...)`, an array, another sampler type, two on a line"; "every line ... that is
    `uniform sampler2D NAME;` (... lines under an `#if` do) names the texture NAME, which the scene must define"."""
    monkeypatch.chdir(tmp_path)
    Path("shaders").mkdir()
    Path("shaders/mix.frag").write_text(f'#include "lighting.glsl"\n// two textures\n{declaration}\n'
                                        "void main() { out_color = vec4(uv, 0.0, 1.0); }\n")
    keys = 'fragment = "shaders/mix.frag"'
    text = TEXTURED.format(shaders="", object=keys) if where == "object" else \
        TEXTURED.format(shaders=f"[shaders]\n{keys}", object="")
    Path("s.toml").write_text(text)
    code, out, err = run(capsys, "render", "s.toml", "-o", "o.png")
    line = 4 if declaration.startswith("#if") else 3
    key = "objects[0].fragment" if where == "object" else "shaders.fragment"
    assert (code, out) == (2, "")
    assert err == f"error: shaders/mix.frag:{line}: {key}: {said}\n"
    assert files(tmp_path) == ["s.toml", "shaders"]


@pytest.mark.unit
def test_a_vertex_shaders_sampler_is_refused(capsys, tmp_path, monkeypatch):
    """shaders.md: "Textures are bound in fragment shaders only (a vertex shader's declaration is refused)"."""
    monkeypatch.chdir(tmp_path)
    Path("t.vert").write_text("uniform sampler2D checker;\nvoid main() { gl_Position = object.clip_from_object * "
                              "vec4(position, 1.0); world_position = position; world_normal = vec3(0.0, 1.0, 0.0); "
                              "vertex_color = vec4(1.0); }\n")
    Path("s.toml").write_text(TEXTURED.format(shaders="", object='vertex = "t.vert"'))
    code, out, err = run(capsys, "render", "s.toml", "-o", "o.png")
    assert (code, out, err.count("\n")) == (2, "", 1)
    assert err.startswith("error: t.vert:1: objects[0].vertex: `uniform sampler2D checker;` in a vertex shader")
    assert not Path("o.png").exists()


TWIN_VERT = """\
void main() {
    gl_Position = object.clip_from_object * vec4(position, 1.0);
    world_position = position; world_normal = vec3(0, 0, 1); vertex_color = vec4(1.0);
}
"""
TWIN_MISSING_NORMAL = """\
import numpy as np
from reference.shaders import mat_vec


def vertex(u, attributes, *, key, defines):
    p = np.concatenate([attributes["position"], np.ones((len(attributes["position"]), 1), np.float32)], axis=1)
    return {"gl_Position": mat_vec(u.clip_from_object, p), "world_position": p[:, :3]}
"""
LIT = ("normals = [[0, 0, 1], [0, 0, 1], [0, 0, 1]]\nshading = \"phong\"\n"
       "[[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\n")


@pytest.mark.parity
def test_a_twins_error_and_a_missing_twin_stop_compare_with_exit_2(capsys, tmp_path, monkeypatch):
    """shaders.md: "A missing or misshapen entry is an error naming the twin's file, the function and the key
    (`error: shaders/wave_twin.py:7: vertex(): returned no 'world_normal'; ...`, exit 2)"; "With a twin the reference
    (and the comparison) can render the object; without one it says so and stops"."""
    monkeypatch.chdir(tmp_path)
    Path("v.vert").write_text(TWIN_VERT)
    Path("v_twin.py").write_text(TWIN_MISSING_NORMAL)
    Path("s.toml").write_text(tri(obj='vertex = "v.vert"\ntwin = "v_twin.py"\n' + LIT))
    for argv in (["compare", "s.toml", "--report", "r.json", "--diff", "d.png"],
                 ["render", "s.toml", "--backend", "reference", "-o", "o.png"]):
        code, out, err = run(capsys, *argv)
        assert code == 2 and err.count("\n") == 1, (argv, err)
        assert err.startswith("error: v_twin.py:5: vertex(): returned no 'world_normal'; "), err
    Path("f.frag").write_text("void main() { out_color = vec4(1.0); }\n")
    Path("n.toml").write_text(tri(obj='fragment = "f.frag"'))
    code, out, err = run(capsys, "compare", "n.toml", "--report", "r.json")
    assert code == 2 and err.count("\n") == 1 and err.startswith("error: n.toml:7: objects[0].twin: "), err
    assert "no numpy twin" in err and "the reference cannot render it" in err
    assert files(tmp_path) == ["f.frag", "n.toml", "s.toml", "v.vert", "v_twin.py"]


# ---------------------------------------------------------------- compare: the report, the worst list, the diff image

DOC_COLORS = {"unknown": (255, 0, 0), "upstream difference": (0, 200, 255), "built-in precision": (200, 80, 255)}
DOC_STAGES = ["vertex", "coverage", "depth", "varyings", "color"]


@pytest.mark.parity
@pytest.mark.parametrize("count", [5, 16, 17])
def test_compare_through_the_command_reports_every_difference_up_to_16_largest_first(capsys, tmp_path, monkeypatch,
                                                                                      count):
    """compare.md: "It prints a per-stage table and exits 0 when equivalent, 1 when not"; the report's `worst`, "up
    to 16 differences `{"x", "y", "stage", "cause", "diff", "budget"}`, the largest first (pixel coordinates ...;
    color in 8-bit levels)"; per cause the largest budget, "0 for `upstream difference` and `unknown`"; the diff
    image: "the Vulkan render dimmed to grey, each differing pixel colored by its cause": unknown red (255, 0, 0);
    drivers.md: compare "prints it on its first line, `reference rules: mesa-26.1 (lavapipe Mesa 26.1.6, driver
    mesa-26.1)`"; "Comparison reports record the driver they ran on". `count` pixels of the reference's image are
    made 1, 2, ..., count levels off in red: on both sides of 16."""
    import reference
    from renderer import drivers

    rng = np.random.default_rng(count)
    flat = rng.choice(16 * 12, count, replace=False)
    where = [(int(i % 16), int(i // 16)) for i in flat]  # (x, y), the k-th one k + 1 levels off
    real = reference.render_stages

    def off_by_levels(*args, **kwargs):
        stages = real(*args, **kwargs)
        for k, (x, y) in enumerate(where):
            stages.image[y, x, 0] = np.uint8(int(stages.image[y, x, 0]) + k + 1)
        return stages

    monkeypatch.setattr(reference, "render_stages", off_by_levels)
    scene = tmp_path / "s.toml"
    scene.write_text(tri())
    report_path, diff_path = tmp_path / "r.json", tmp_path / "d.png"
    code, out, err = run(capsys, "compare", scene, "--report", report_path, "--diff", diff_path)
    assert code == 1, out + err
    report = json.loads(report_path.read_text())
    env = report["environment"]
    lines = out.splitlines()
    assert lines[0] == (f"reference rules: {env['reference_rules']} (lavapipe Mesa {env['mesa_version']}, driver "
                        f"{env['driver']})")
    assert [row.split()[0] for row in lines[2:7]] == DOC_STAGES
    assert {k: env[k] for k in ("driver", "driver_icd")} == drivers.describe()  # the driver it ran on
    assert report["equivalent"] is False and list(report["stages"]) == DOC_STAGES
    color = report["stages"]["color"]
    assert (color["elements"], color["mismatches"]) == (16 * 12 * 4, count)
    assert color["causes"] == {"unknown": {"elements": count, "max_diff": float(count), "budget": 0.0}}
    assert all(report["stages"][s]["mismatches"] == 0 for s in DOC_STAGES[:-1])
    worst = report["worst"]
    shown = min(count, 16)
    assert len(worst) == shown
    assert all(set(w) == {"x", "y", "stage", "cause", "diff", "budget"} for w in worst)
    assert [(w["x"], w["y"], w["diff"]) for w in worst] == \
        [(x, y, float(k + 1)) for k, (x, y) in reversed(list(enumerate(where)))][:shown]
    assert {(w["stage"], w["cause"], w["budget"]) for w in worst} == {("color", "unknown", 0.0)}
    assert report["legend"] == {c: list(rgb) for c, rgb in DOC_COLORS.items()}
    diff = np.asarray(Image.open(diff_path).convert("RGBA"))
    assert diff.shape == (12, 16, 4) and (diff[..., 3] == 255).all()
    red = {(int(x), int(y)) for y, x in zip(*np.nonzero((diff[..., :3] == DOC_COLORS["unknown"]).all(-1)),
                                              strict=True)}
    assert red == set(where)
    rest = np.ones((12, 16), bool)
    for x, y in where:
        rest[y, x] = False
    grey = diff[rest][:, :3]
    assert (grey == grey[:, :1]).all()  # r = g = b where nothing differs


@pytest.mark.unit
def test_the_diff_image_is_the_render_dimmed_to_grey_and_unknown_wins_over_the_explained_causes():
    """compare.md: "The diff image (`--diff`): the Vulkan render dimmed to grey, each differing pixel colored by its
    cause (a pixel with an unknown difference in any stage is red)", the table's colors red (255, 0, 0), cyan (0, 200,
    255), violet (200, 80, 255); `renderer.equivalence.compare_scene(scene)` returns a `Comparison` (alias
    `CompareResult`)."""
    from renderer import equivalence

    assert equivalence.CompareResult is equivalence.Comparison
    # Unknown wins in whichever order the stages mark a pixel; an explained cause never covers unknown.
    cause_map = np.zeros((2, 4), np.int8)
    judge = types.SimpleNamespace(cause_map=cause_map)
    mark = equivalence._Judge._mark
    ys, xs = np.array([0]), np.array([1])
    mark(judge, ys, xs, "upstream difference")
    mark(judge, ys, xs, "unknown")
    mark(judge, np.array([0]), np.array([2]), "unknown")
    mark(judge, np.array([0]), np.array([2]), "upstream difference")
    mark(judge, np.array([0]), np.array([2]), "built-in precision")
    mark(judge, np.array([1]), np.array([1]), "built-in precision")
    mark(judge, np.array([1]), np.array([2]), "upstream difference")
    image = np.zeros((2, 4, 4), np.uint8)
    image[...] = (250, 200, 150, 255)
    result = equivalence.Comparison({}, cause_map, image, image, {})
    diff = result.diff_image()
    assert diff.dtype == np.uint8 and diff.shape == (2, 4, 4) and (diff[..., 3] == 255).all()
    assert tuple(diff[0, 1, :3]) == tuple(diff[0, 2, :3]) == DOC_COLORS["unknown"]
    assert tuple(diff[1, 1, :3]) == DOC_COLORS["built-in precision"]
    assert tuple(diff[1, 2, :3]) == DOC_COLORS["upstream difference"]
    for y, x in ((0, 0), (0, 3), (1, 0), (1, 3)):  # equal: grey, darker than the pixel it dims
        r, g, b = (int(v) for v in diff[y, x, :3])
        assert r == g == b < (250 + 200 + 150) / 3


@pytest.mark.unit
@pytest.mark.parametrize("calls", [1, 2, 3, 4, 5, 6])
def test_the_interval_runs_are_every_corner_up_to_four_calls_then_all_low_and_all_high(calls):
    """compare.md: "each call of an invocation on its own (every corner of the box the results may lie in: 2^n runs
    for n calls, up to four; with more, all at -bound and all at +bound)"."""
    from renderer import equivalence

    runs = equivalence._Judge._corners(types.SimpleNamespace(calls={"vertex": calls}), "vertex")
    if 2 <= calls <= 4:
        assert sorted(runs) == sorted(itertools.product((-1, 1), repeat=calls))
    else:  # one direction for every call: one run low, one run high
        assert len(runs) == 2 and sorted({d for d in run} for run in runs) == [{-1}, {1}]


# ---------------------------------------------------------------- an unmeasured driver, calibrated, forgotten


REFUSED = re.compile(r"error: command line: the reference has no rasterization rules for lavapipe Mesa "
                     r"(?P<version>\S+) \(it has .+\): run `renderer calibrate` on this driver, or measure that "
                     r"generation, before trusting a comparison\n")


@pytest.fixture
def unmeasured(vulkan, tmp_path, monkeypatch):
    """This driver with its measured rules hidden, a cache of its own; (own rule set, environment, record path)."""
    from reference import rules
    from renderer.calibration import search
    from renderer.environment import environment

    own = rules.for_renderer(vulkan)
    monkeypatch.setenv("RENDERER_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("RENDERER_RULES_UNMEASURED", own.name)
    info = environment(vulkan.ctx.device_info())
    return own, info, tmp_path / "cache" / "calibrations" / f"{search.identity_key(info)}.json"


@pytest.mark.parity
def test_compare_refuses_an_unmeasured_driver_until_calibrated_and_again_after_forget(capsys, tmp_path, unmeasured):
    """drivers.md: "A generation that was neither measured nor calibrated is **refused**, one line and exit 2:
    `error: command line: the reference has no rasterization rules for lavapipe Mesa 24.2.8 (it has ...): run
    `renderer calibrate` on this driver, or measure that generation, before trusting a comparison`"; a record "in the
    cache (`~/.cache/renderer/calibrations/KEY.json`, `RENDERER_CACHE_DIR` moves it)": "`renderer compare` then accepts
    that driver, and its first line and report say so: `reference rules: calibrated-mesa-26.1 (lavapipe Mesa 26.1.6,
    driver mesa-26.1; calibrated on this driver from 112 rasterization probes and 1 shader-math probe)`. A record that
    does not parse, or was written for another identity or another set of switches, is not used";
    `renderer calibrate --forget` removes it."""
    from renderer.calibration import search

    own, info, record = unmeasured
    scene = tmp_path / "s.toml"
    scene.write_text(tri())
    report = tmp_path / "r.json"

    def refused():
        code, out, err = run(capsys, "compare", scene, "--report", report)
        match = REFUSED.fullmatch(err)
        assert code == 2 and match, err
        assert match["version"] == info["mesa_version"] and not report.exists()

    refused()
    good = {"schema": 1, "key": search.identity_key(info), "rules": {n: getattr(own, n) for n in search.switches()},
            "probes": {"rasterization": 112, "shader_math": 1}}
    record.parent.mkdir(parents=True)
    for damaged in ("{not json", json.dumps({**good, "key": "0" * 24}),
                    json.dumps({**good, "rules": {**good["rules"], "no_such_switch": True}})):
        record.write_text(damaged)
        refused()
    record.write_text(json.dumps(good))
    code, out, err = run(capsys, "compare", scene, "--report", report)
    assert code == 0, out + err
    series = f"{own.series[0]}.{own.series[1]}"
    assert out.splitlines()[0] == (f"reference rules: calibrated-mesa-{series} (lavapipe Mesa {info['mesa_version']}, "
                                   f"driver {info['driver']}; calibrated on this driver from 112 rasterization probes "
                                   "and 1 shader-math probe)")
    assert json.loads(report.read_text())["environment"]["reference_rules"] == f"calibrated-mesa-{series}"
    report.unlink()
    code, out, err = run(capsys, "calibrate", "--forget")
    assert code == 0 and not record.exists(), out + err
    refused()


# ---------------------------------------------------------------- renderer calibrate: probes, search, record

DOC_SWITCHES = {"line_clip_xy", "iround_half_even", "linear_rgba8", "dot_last_first", "msaa_line_plane_slip",
                "centroid_w_at_center"}


@pytest.mark.unit
def test_the_probes_are_56_cases_seeds_each_as_written_and_as_coverage_probe_plus_scenes_and_the_math_probe(tmp_path,
                                                                                                        monkeypatch):
    """drivers.md: "the generation sweep's random screen-space scenes (triangle lists, strips, fans, axis-aligned
    quads, line lists and strips, points; 1x and 4x; depth test on and off; clipped and inside ...; `--seeds` scenes
    per case, 56 cases), each as written and as a coverage probe; a centroid probe ...; any `--scene` files the same
    way; and a shader-math probe"; "Measured figures (2 seeds, 114 probes)", "from 113 rasterization probes and 1
    shader-math probe" (the default --seeds)."""
    from renderer.calibration import search

    cases = list(search.sweep_cases())
    assert len(cases) == 56 == len({c[1:] for c in cases})
    assert {c[1] for c in cases} == {"triangle_list", "triangle_strip", "triangle_fan", "quad", "line_list",
                                     "line_strip", "point_list"}
    assert {c[2:] for c in cases} == set(itertools.product((1, 4), (False, True), (True, False)))
    assert cli.build_parser(["calibrate"]).parse_args(["calibrate"]).seeds == 2

    drawn = []

    class Device:
        def render(self, scene, linear_path=False):
            drawn.append((scene, linear_path))
            return types.SimpleNamespace(image=np.zeros((1, 1, 4), np.uint8))

    monkeypatch.setattr(search, "math_probe", lambda renderer: search.Probe("shader math", "vertex", None))
    probes = search.render_probes(Device(), seeds=2)
    assert len(probes) == 114 and [p.stage for p in probes].count("rasterization") == 113
    assert [p.stage for p in probes][-1] == "vertex" and len({p.label for p in probes}) == 114
    assert len(drawn) == 226 and all(linear for _, linear in drawn)
    centroid = next(p.scene for p in probes if p.label.startswith("centroid"))
    assert centroid.output.samples == 4 and centroid.output.format == "rgba32f"
    assert centroid.camera.projection == "perspective" and {o.shading for o in centroid.objects} == {"unlit"}
    for (written, _), (probe, _) in zip(drawn[0::2], drawn[1::2], strict=True):  # as written, then its probe
        # The coverage probe (renderer.parity.coverage_probe): the same geometry, unlit, each object its own color.
        assert all(o.mesh.colors is not None for o in written.objects)
        assert [o.shading for o in probe.objects] == ["unlit"] * len(written.objects)
        assert all(o.mesh.colors is None for o in probe.objects)
        assert [o.material.diffuse[0] for o in probe.objects] == [(i + 1) / 255 for i in range(len(probe.objects))]
        assert [np.array_equal(a.mesh.positions, b.mesh.positions) for a, b in
                zip(written.objects, probe.objects, strict=True)] == [True] * len(written.objects)
    scene = tmp_path / "extra.toml"
    scene.write_text(tri())
    drawn.clear()
    probes = search.render_probes(Device(), seeds=1, scenes=[str(scene)])
    assert [p.stage for p in probes].count("rasterization") == 58 and len(drawn) == 116
    assert drawn[-2][0].path == str(scene)


class FakeProbe:
    """A probe whose mismatches under a candidate are given: 0 where `exact(candidate)` holds."""

    def __init__(self, label, stage, exact):
        self.label, self.stage, self.exact, self.runs = label, stage, exact, []

    def mismatches(self, candidate):
        self.runs.append(candidate.name)
        return 0 if self.exact(candidate) else 7


def _switches_of(rule_set) -> tuple:
    from reference.rules import switches

    return tuple(getattr(rule_set, n) for n in switches())


def _flipped(rule_set, names) -> tuple:
    from reference.rules import switches

    return tuple(getattr(rule_set, n) != (n in names) for n in switches())


@pytest.mark.unit
@pytest.mark.parametrize("mesa, preferred", [("25.1.2", "mesa-25.0"), ("24.2.8", "mesa-22.3"),
                                             ("26.1.6", "mesa-26.1"), ("27.0.1", "mesa-26.1")])
def test_the_search_starts_at_the_nearest_older_generation_and_records_the_nearest_exact(monkeypatch, mesa,
                                                                                         preferred):
    """drivers.md: "It runs the reference on every probe under every combination of the rule switches above (64),
    and keeps the combinations that reproduce every probe exactly ... A combination is out at its first differing
    probe, and the one nearest the newest measured generation not newer than the driver is tried first"; "If one or
    more reproduce everything, the one nearest that generation is recorded"."""
    import renderer.environment
    from reference import rules
    from renderer.calibration import search

    assert set(rules.switches()) == DOC_SWITCHES and len(search.candidates((25, 1))) == 64
    assert len({_switches_of(c) for c in search.candidates((25, 1))}) == 64
    nearest = rules.by_name(preferred)
    near = _flipped(nearest, {"msaa_line_plane_slip"})  # one switch from the preferred generation
    far = _flipped(nearest, {"line_clip_xy", "iround_half_even", "dot_last_first"})  # three
    probes = [FakeProbe("r1", "rasterization", lambda c: _switches_of(c) in (near, far)),
              FakeProbe("r2", "rasterization", lambda c: True),
              FakeProbe("shader math", "vertex", lambda c: True)]
    monkeypatch.setattr(search, "render_probes", lambda renderer, seeds, scenes: probes)
    device = {"driver_name": "llvmpipe", "driver_info": f"Mesa {mesa} (LLVM 19.1.7)", "device": "llvmpipe",
              "mesa_version": mesa}
    monkeypatch.setattr(renderer.environment, "environment", lambda info=None, **kw: dict(device))
    tried = []
    result = search.calibrate(types.SimpleNamespace(ctx=types.SimpleNamespace(device_info=dict)), seeds=1,
                              progress=lambda candidate, row: tried.append((_switches_of(candidate), dict(row))))
    assert len(tried) == 64 and len({t for t, _ in tried}) == 64
    assert tried[0][0] == _switches_of(nearest)  # the preferred generation's own switches first
    assert result.record()["preferred"] == preferred
    assert sorted(_switches_of(c) for c in result.exact) == sorted([near, far])
    assert result.chosen is not None and _switches_of(result.chosen) == near
    assert result.chosen.name == f"calibrated-mesa-{'.'.join(mesa.split('.')[:2])}"
    for switches, row in tried:  # the math probe first; out at r1 unless exact there
        if switches in (near, far):
            assert row == {"shader math": 0, "r1": 0, "r2": 0}
        else:
            assert row == {"shader math": 0, "r1": 7}
    assert len(probes[1].runs) == 2  # r2 ran for the two that passed r1 only


@pytest.mark.unit
def test_the_record_is_in_the_cache_keyed_by_the_drivers_identity(tmp_path, monkeypatch):
    """drivers.md: "recorded in the cache (`~/.cache/renderer/calibrations/KEY.json`, `RENDERER_CACHE_DIR` moves
    it), keyed by the driver's identity: its driver name, `driverInfo` (Mesa and LLVM build), device name (LLVM and
    vector width), and the CPU's flags"."""
    from reference import rules
    from renderer.calibration import search

    for name in ("RENDERER_CACHE_DIR", "XDG_CACHE_HOME"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert search.calibrations_dir() == tmp_path / "home" / ".cache" / "renderer" / "calibrations"
    monkeypatch.setenv("RENDERER_CACHE_DIR", str(tmp_path / "moved"))
    assert search.calibrations_dir() == tmp_path / "moved" / "calibrations"
    info = {"driver_name": "llvmpipe", "driver_info": "Mesa 24.2.8 (LLVM 17.0.6)", "device": "llvmpipe (LLVM 17.0.6, "
            "256 bits)", "cpu": "x86_64", "cpu_flags": ["avx", "avx2"], "mesa_version": "24.2.8", "lp_num_threads": "2",
            "timestamp_period_ns": 1.0}
    key = search.identity_key(info)
    for field, other in (("driver_name", "softpipe"), ("driver_info", "Mesa 24.2.8 (LLVM 18.1.8)"),
                         ("device", "llvmpipe (LLVM 17.0.6, 128 bits)"), ("cpu_flags", ["avx"])):
        assert search.identity_key({**info, field: other}) != key, field
    for field, other in (("lp_num_threads", "8"), ("timestamp_period_ns", 2.0)):
        assert search.identity_key({**info, field: other}) == key, field
    chosen = rules.RuleSet("calibrated-mesa-24.2", (24, 2), "calibrated", **dict.fromkeys(rules.switches(), False))
    calibration = search.Calibration(info, [], {}, chosen, [chosen], 1.0)
    path = search.save(calibration)
    assert path == tmp_path / "moved" / "calibrations" / f"{key}.json"
    assert rules.for_device(info).name == "calibrated-mesa-24.2"
    with pytest.raises(rules.UnknownGeneration):
        rules.for_device({**info, "cpu_flags": ["avx"]})  # another identity: that record is not its


@pytest.mark.parity
def test_the_calibrate_command_records_the_rules_and_writes_the_whole_search(capsys, tmp_path, monkeypatch,
                                                                           unmeasured):
    """drivers.md: "If one or more reproduce everything, the one nearest that generation is recorded in the cache
    ... Exit 0. `renderer compare` then accepts that driver"; `renderer calibrate ... [--json OUT.json]` ("write the
    whole search: every candidate's probe counts", renderer calibrate --help), among the 64 combinations."""
    from reference import rules
    from renderer.calibration import search

    own, info, record = unmeasured
    target = _switches_of(own)
    probes = [FakeProbe("sweep a", "rasterization", lambda c: _switches_of(c) == target),
              FakeProbe("sweep b", "rasterization", lambda c: True),
              FakeProbe("shader math", "vertex", lambda c: True)]
    monkeypatch.setattr(search, "render_probes", lambda renderer, seeds, scenes: probes)
    out_json = tmp_path / "search.json"
    code, out, err = run(capsys, "calibrate", "--json", out_json)
    assert code == 0, out + err
    written = json.loads(out_json.read_text())
    assert len(written["candidates"]) == 64
    assert sum(1 for row in written["candidates"].values() if len(row) == 3 and not any(row.values())) == 1
    assert written["record"] == json.loads(record.read_text())
    assert written["record"]["probes"] == {"rasterization": 2, "shader_math": 1}
    assert written["record"]["rules"] == dict(zip(rules.switches(), target, strict=True))
    assert re.search(r": 1 of 64 combinations reproduce all 3 probes exactly \(\d+ s\); the one nearest \S+ is "
                     rf"recorded in {re.escape(str(record))}$", out, re.M), out
    assert rules.for_device(info).name.startswith("calibrated-mesa-")


@pytest.mark.parity
def test_when_no_combination_reproduces_the_driver_the_closest_ones_differing_probes_are_all_printed(
        capsys, monkeypatch, unmeasured):
    """drivers.md: "If none reproduces the driver, it prints, for the combination that came closest, every probe that
    differs, with its stage (`rasterization` or `vertex`) and the number of differing elements; removes any record
    for the driver; exits 1; and `renderer compare` keeps refusing the driver". The closest passes three of five
    probes and differs in the last two: both are named, though the search stops a combination at its first."""
    from reference import rules
    from renderer.calibration import search

    own, info, record = unmeasured
    closest = _flipped(own, {"linear_rgba8"})
    probes = [FakeProbe("sweep one", "rasterization", lambda c: _switches_of(c) == closest),
              FakeProbe("sweep two", "rasterization", lambda c: _switches_of(c) == closest),
              FakeProbe("sweep three", "rasterization", lambda c: False),
              FakeProbe("sweep four", "rasterization", lambda c: False),
              FakeProbe("shader math", "vertex", lambda c: True)]
    monkeypatch.setattr(search, "render_probes", lambda renderer, seeds, scenes: probes)
    record.parent.mkdir(parents=True)
    record.write_text(json.dumps({"schema": 1, "key": search.identity_key(info), "probes": {},
                                  "rules": {n: getattr(own, n) for n in search.switches()}}))
    assert rules.for_device(info).calibrated  # an earlier calibration, which no longer holds
    code, out, err = run(capsys, "calibrate")
    assert code == 1, out + err
    lines = out.splitlines()
    at = next(i for i, line in enumerate(lines) if "reproduces this driver" in line)
    name = next(c.name for c in search.candidates(own.series) if _switches_of(c) == closest)
    assert lines[at].startswith("calibrate: no combination of the reference's 6 switches reproduces this driver "
                                "(5 probes, ") and lines[at].endswith(f"the closest, {name}, differs in:"), lines[at]
    assert lines[at + 1:] == ["  rasterization: sweep three: 7 elements", "  rasterization: sweep four: 7 elements",
                              "renderer compare keeps refusing this driver"]
    assert not record.exists()
    with pytest.raises(rules.UnknownGeneration):
        rules.for_device(info)


# ---------------------------------------------------------------- drivers


def _driver_folder(tmp_path: Path) -> Path:
    drivers_dir = tmp_path / "drivers"
    for name, complete in (("mesa-25.0", True), ("mesa-26.1", False)):
        (drivers_dir / name).mkdir(parents=True)
        (drivers_dir / name / "lvp_icd.json").write_text("{}")
        if complete:
            (drivers_dir / name / ".complete").touch()
    return drivers_dir


@pytest.mark.unit
def test_an_unknown_driver_name_lists_the_installed_drivers(capsys, tmp_path, monkeypatch):
    """drivers.md: "NAME is `system` (the installed package's lavapipe) or a folder of `.drivers/`
    (`RENDERER_DRIVERS_DIR` points elsewhere)"; "An unknown name is one line and exit 2: `error: command line:
    --driver: 'mesa-24' is neither a driver name (system, mesa-25.0) nor an ICD json or driver folder`" (a folder
    without `.complete` is no driver)."""
    from renderer import drivers

    drivers_dir = _driver_folder(tmp_path)
    monkeypatch.setenv("RENDERER_DRIVERS_DIR", str(drivers_dir))
    code, out, err = run(capsys, "info", "--driver", "mesa-24")
    assert (code, out) == (2, "")
    assert err == ("error: command line: --driver: 'mesa-24' is neither a driver name (system, mesa-25.0) nor an ICD "
                   "json or driver folder\n")
    assert drivers.resolve("mesa-25.0") == drivers_dir / "mesa-25.0" / "lvp_icd.json"
    monkeypatch.delenv("RENDERER_DRIVERS_DIR")
    assert drivers.drivers_dir() == ROOT / ".drivers"  # cli.md: `.drivers/` of the checkout


@pytest.mark.unit
def test_the_driver_is_named_system_a_project_drivers_name_or_custom(tmp_path, monkeypatch):
    """drivers.md: "`renderer info` prints `driver` (`system`, a project driver's name or `custom`), `driver_icd`"."""
    from renderer import drivers

    drivers_dir = _driver_folder(tmp_path)
    monkeypatch.setenv("RENDERER_DRIVERS_DIR", str(drivers_dir))
    other = tmp_path / "mine" / "lvp_icd.json"
    other.parent.mkdir()
    other.write_text("{}")
    system = drivers.system_icd()
    for icd, name in ((drivers_dir / "mesa-25.0" / "lvp_icd.json", "mesa-25.0"), (other, "custom"),
                      (drivers_dir / "mesa-26.1" / "lvp_icd.json", "custom"), (system, "system")):
        for variable in drivers.LOADER_VARIABLES:
            monkeypatch.setenv(variable, str(icd))
        assert drivers.describe() == {"driver": name, "driver_icd": str(icd)}, icd


LINE_OFF_THE_EDGE = """\
[output]
width = 32
height = 32
samples = 4
[camera]
projection = "screen"
[[objects]]
topology = "line_list"
vertices = [[-3.2, 5.0, 0.5], [12.0, -6.0, 0.5]]
colors = [[1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0]]
"""


@pytest.mark.unit
def test_a_reference_render_alone_follows_renderer_reference_rules_else_mesa_22_3(capsys, tmp_path, monkeypatch):
    """drivers.md: "A reference render alone (`renderer render --backend reference`, `reference.render`) has no
    device: it follows `RENDERER_REFERENCE_RULES` (a rule set's name) or else `mesa-22.3`"."""
    import reference
    from reference import rules
    from renderer.scene import load_scene

    scene = tmp_path / "line.toml"
    scene.write_text(LINE_OFF_THE_EDGE)
    expected = {}
    for rule_set in rules.RULE_SETS:
        with rules.using(rule_set):
            expected[rule_set.name] = reference.render(load_scene(scene), "fp32")
    assert not np.array_equal(expected["mesa-22.3"], expected["mesa-25.0"])  # the rules matter here
    assert not np.array_equal(expected["mesa-22.3"], expected["mesa-26.1"])
    for chosen in (None, "mesa-26.1", "mesa-25.0"):
        if chosen is None:
            monkeypatch.delenv("RENDERER_REFERENCE_RULES", raising=False)
        else:
            monkeypatch.setenv("RENDERER_REFERENCE_RULES", chosen)
        out = tmp_path / f"{chosen}.npy"
        code, _, err = run(capsys, "render", scene, "--backend", "reference", "--npy", out)
        assert code == 0, err
        assert np.array_equal(np.load(out), expected[chosen or "mesa-22.3"]), chosen


@pytest.mark.unit
@pytest.mark.parametrize("option", ["-o", "--npy"])
@pytest.mark.parametrize("victim", [0, 2, 3])
def test_every_frame_of_a_sequence_is_checked_against_the_scenes_inputs(capsys, tmp_path, option, victim):
    """reliability.md: "`-o` and `--npy` (every frame of a sequence) ... may not name the scene or any file it
    reads": the first frame's name, one between, and the last's (a shader named like frame N of 4)."""
    suffix = ".png" if option == "-o" else ".npy"
    shader = tmp_path / f"f_{victim}{suffix}"  # a shader may have any name
    shader.write_text(FRAME_INFO)
    scene = tmp_path / "s.toml"
    scene.write_text(tri('format = "rgba32f"', f'fragment = "{shader.name}"'))
    before = shader.read_bytes()
    code, _, err = run(capsys, "render", scene, "--frames", "4", option, tmp_path / f"f_%d{suffix}")
    assert code == 2, err
    assert err == f"error: command line: {shader}: is a file the scene reads; writing it would destroy the input\n"
    assert shader.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([shader.name, "s.toml"])
    if victim == 3:  # 3 frames (0..2) do not reach it: the sequence is written
        code, _, err = run(capsys, "render", scene, "--frames", "3", option, tmp_path / f"f_%d{suffix}")
        assert code == 0, err
        assert shader.read_bytes() == before and (tmp_path / f"f_2{suffix}").exists()


@pytest.mark.unit
def test_an_orbit_of_a_camera_given_as_view_from_world_is_refused_at_its_line(capsys, tmp_path):
    """scene-format.md: "`view_from_world` | ... in place of `eye`/`target`/`up` ...; no `--orbit` with it":
    exit 2, one line naming the file, the key's line and the key, no frame written; without --orbit the same
    scene renders its sequence."""
    scene = tmp_path / "s.toml"
    scene.write_text(textwrap.dedent("""\
        [output]
        width = 8
        height = 8

        [camera]
        projection = "perspective"
        fov_y = 40
        near = 0.1
        far = 10
        view_from_world = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, -3], [0, 0, 0, 1]]

        [[objects]]
        mesh = "sphere"
        """))
    code, _, err = run(capsys, "render", scene, "--frames", "3", "--orbit", "90", "-o", tmp_path / "f_%d.png")
    assert code == 2
    assert err == (f"error: {scene}:10: camera.view_from_world: an orbit turns the eye about the target: a camera "
                   "given as view_from_world has neither (give eye, target and up to orbit)\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]
    code, _, err = run(capsys, "render", scene, "--frames", "3", "-o", tmp_path / "f_%d.png")
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f_0.png", "f_1.png", "f_2.png", "s.toml"]


def _options_named(text: str) -> set[str]:
    return set(re.findall(r"(?<![\w-])(--?[A-Za-z][\w-]*)", text.split("#")[0]))


def _spellings(command: str) -> list[set[str]]:
    """Each option of the command's parser as the set of its spellings (-o and --output), without -h."""
    parser = cli.build_parser(None)._subparsers._group_actions[0].choices[command]
    return [s for s in (set(a.option_strings) - {"-h", "--help"} for a in parser._actions) if s]


def _assert_every_option_and_no_other(command: str, text: str) -> None:
    named, spellings = _options_named(text), _spellings(command)
    assert all(s & named for s in spellings), (command, sorted(min(s) for s in spellings if not s & named))
    assert named <= set().union(*spellings), (command, sorted(named - set().union(*spellings)))


def _synopses(text: str) -> dict[str, str]:
    """`renderer COMMAND ...` lines of a code block, each with its indented continuation lines."""
    written: dict[str, str] = {}
    command = None
    for line in text.splitlines():
        match = re.match(r"renderer (\w+)", line)
        if match:
            command = match.group(1)
            written[command] = line
        elif line.startswith(" ") and command:
            written[command] += " " + line
        else:
            command = None
    return written


@pytest.mark.unit
def test_the_synopsis_lists_every_option_of_every_command_and_no_other():
    """cli.md's opening synopsis, read from the document: each command's lines name every option its parser
    takes (one of an option's spellings, -o or --output) and none it does not, and every command is there."""
    written = _synopses((ROOT / "docs" / "cli.md").read_text().split("```")[1])
    assert set(written) == set(cli.build_parser(None)._subparsers._group_actions[0].choices)
    for name, text in written.items():
        _assert_every_option_and_no_other(name, text)


@pytest.mark.unit
@pytest.mark.parametrize(("doc", "command"), [("batch.md", "batch"), ("compare.md", "compare"), ("diff.md", "diff"),
                                              ("drivers.md", "calibrate")])
def test_each_commands_own_page_opens_with_its_whole_synopsis(doc, command):
    """The usage a command's own page shows (its first `renderer COMMAND` block) names every option and no
    other, as cli.md's does."""
    text = (ROOT / "docs" / doc).read_text()
    blocks = [_synopses(block) for block in text.split("```")[1::2]]
    first = next(b[command] for b in blocks if command in b)
    _assert_every_option_and_no_other(command, first)


@pytest.mark.unit
def test_every_command_line_in_the_documents_uses_options_its_command_has():
    """Every `renderer COMMAND ...` example in README.md and docs/ (with its continuation lines) names only
    options COMMAND takes: an example a user copies runs."""
    commands = cli.build_parser(None)._subparsers._group_actions[0].choices
    checked = 0
    for path in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for block in path.read_text().split("```")[1::2]:
            lines = block.splitlines()
            for i, line in enumerate(lines):
                match = re.match(r"\s*renderer (\w+)(.*)", line)
                if not match or match.group(1) not in commands:
                    continue
                text, j = match.group(2), i
                while text.rstrip().endswith("\\") and j + 1 < len(lines):
                    j += 1
                    text = text.rstrip()[:-1] + " " + lines[j]
                named = _options_named(text)
                known = set().union(*_spellings(match.group(1)))
                assert named <= known, (path.name, line, sorted(named - known))
                checked += 1
    assert checked > 20
