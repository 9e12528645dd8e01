"""Faults, hostile input and long runs (issue #18) and the checked options of #17 (tier: unit + cli).

Every case of the issue is here: the exit code, the ONE `error:` line, nothing written. Most run the CLI
in-process (`renderer.cli.main`, fast); what needs a real process (timeouts, Ctrl-C, a FIFO, a
corrupted cache across runs) runs one.
"""

from __future__ import annotations

import errno
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from renderer import cli, files, tempfiles
from renderer.errors import InputError
from renderer.scene import load_scene, parse_scene
from tests.conftest import waiting_on_the_device

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent

TRIANGLE = """\
[output]
width = 16
height = 16
[camera]
projection = "screen"
[[objects]]
vertices = [[0, 0, 0.5], [16, 0, 0.5], [0, 16, 0.5]]
colors = [[1, 0, 0], [1, 0, 0], [1, 0, 0]]
"""

# A runaway fragment shader: nested loops, each under lavapipe's 65,535-iteration cap.
HEAVY_FRAG = """\
void main() {
    float acc = 0.0;
    for (int i = 0; i < 60000; i++) {
        for (int j = 0; j < 60000; j++) {
            acc += sin(float(i * j) + acc);
        }
    }
    out_color = vec4(fract(acc), 0.0, 0.0, 1.0);
}
"""
HEAVY_SCENE = """\
[output]
width = 512
height = 512
[camera]
projection = "screen"
[[objects]]
vertices = [[0, 0, 0.5], [512, 0, 0.5], [0, 512, 0.5]]
fragment = "heavy.frag"
"""


def run_cli(capsys, *args) -> tuple[int, str, str]:
    """renderer.cli.main in-process: (exit code, stdout, stderr)."""
    capsys.readouterr()
    try:
        code = cli.main([str(a) for a in args])
    except SystemExit as exc:  # argparse
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def run_process(*args, env=None, timeout=120, cwd=None):
    full = dict(os.environ)
    full.pop("RENDERER_DEBUG", None)
    full.update(env or {})
    return subprocess.run([sys.executable, "-m", "renderer", *map(str, args)], capture_output=True, text=True,
                          env=full, timeout=timeout, cwd=cwd)


def one_error_line(err: str) -> str:
    lines = err.strip("\n").split("\n")
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err and "\x1b" not in err and "\x07" not in err
    return lines[0]


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "tri.toml"
    path.write_text(TRIANGLE)
    return path


def written(tmp_path, *keep) -> list[str]:
    return sorted(p.name for p in tmp_path.iterdir() if p.name not in keep)


# ---------------------------------------------------------------- options (#17) and argparse


@pytest.mark.parametrize("args, words", [
    (["render", "{scene}", "-o", "{out}", "--frames", "2", "--fps", "0"], "--fps: must be a positive"),
    (["render", "{scene}", "-o", "{out}", "--frames", "2", "--fps", "nan"], "--fps: must be a positive"),
    (["render", "{scene}", "-o", "{out}", "--frames", "0"], "--frames: must be >= 1, got 0"),
    (["render", "{scene}", "-o", "{out}", "--frames", "-1"], "--frames: must be >= 1, got -1"),
    (["render", "{scene}", "-o", "{dir}/y_%d.png", "--orbit", "90"], "--orbit turns the camera over a sequence"),
    (["render", "{scene}", "-o", "{out}", "--set", "foo"], "render: argument --set: 'foo' is not KEY=VALUE"),
    (["render", "{scene}", "-o", "{out}", "--frames", "x"], "render: argument --frames: 'x' is not an integer"),
    (["render", "{scene}", "-o", "{out}", "--backend", "opengl"], "render: argument --backend: invalid choice"),
    (["render", "{scene}", "-o", "{out}", "--timeout", "0"], "argument --timeout: must be a positive number"),
    (["render", "{scene}", "-o", "{out}", "--bogus"], "unrecognized arguments: --bogus"),
    (["render"], "render: the following arguments are required: scene"),
    (["paint"], "argument COMMAND: invalid choice: 'paint'"),
    (["diff", "a.png", "b.png", "--threshold", "x"], "diff: argument --threshold"),
    (["diff", "a.png", "b.png", "--max-bad", "lots"], "diff: argument --max-bad"),
    (["diff", "a.png", "b.png", "--metric", "psnr"], "diff: argument --metric: invalid choice"),
    (["compare", "{scene}", "--timeout", "-1"], "compare: argument --timeout"),
])
def test_every_option_error_is_one_line_exit_2_nothing_written(capsys, tmp_path, scene, args, words):
    args = [a.format(scene=scene, out=tmp_path / "o.png", dir=tmp_path) for a in args]
    code, out, err = run_cli(capsys, *args)
    assert code == 2
    line = one_error_line(err)
    assert line.startswith("error: command line: ") and words in line, line
    assert "usage:" not in err and written(tmp_path) == ["tri.toml"]


def test_help_still_prints_usage(capsys):
    code, out, _ = run_cli(capsys, "render", "--help")
    assert code == 0 and "usage: renderer render" in out and "--timeout SECONDS" in out


def test_version(capsys):
    from importlib.metadata import version

    code, out, err = run_cli(capsys, "--version")
    assert code == 0 and out.strip() == f"renderer {version('renderer')}" and err == ""
    code, out, _ = run_cli(capsys, "--version", "-v")
    lines = out.strip().splitlines()
    assert code == 0 and lines[0] == f"renderer {version('renderer')}"
    assert "llvmpipe" in out and "Mesa" in out and f"vulkan binding: {version('vulkan')}" in out


def test_bad_renderer_timeout_environment_is_refused(capsys, scene, tmp_path, monkeypatch):
    monkeypatch.setenv("RENDERER_TIMEOUT", "soon")
    code, _, err = run_cli(capsys, "render", scene, "-o", tmp_path / "o.png")
    assert code == 2 and "RENDERER_TIMEOUT: must be a positive number of seconds" in one_error_line(err)


# ---------------------------------------------------------------- hostile scene text


@pytest.mark.parametrize("text", [
    'x = "' + "a" * 100_000 + '"\n',  # 12-21 s for 40,000 letters before (the inner-key regex)
    "x = {" + ", ".join(f"k{i} = 1" for i in range(60_000)) + "}\n",
    'x = "' + "a=" * 300_000 + '"\n',
    "a" * 300_000 + " = 1\n",
])
def test_loading_is_linear_in_the_scene_size(text):
    # A regression to the quadratic scan takes minutes here; linear takes ~0.1 s. Not a speed target
    # (benchmarks/fuzz.py prints the load times), a hang detector with a 20x margin.
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="unknown key"):
        parse_scene(TRIANGLE.replace("[[objects]]", text + "[[objects]]"), "big.toml")
    assert time.perf_counter() - t0 < 5.0


LIT = """\
[output]
width = 8
height = 8
[camera]
projection = "perspective"
eye = [0, 0, 5]
target = [0, 0, 0]
fov_y = 40
near = 0.1
far = 10
"""


def test_a_mesh_named_by_many_objects_is_built_once(monkeypatch):
    # 34,000 teapots in a 1 MB scene read the OBJ 34,000 times: 289 s. Now once: the reads are counted.
    from renderer.scene import meshes

    reads = []
    real = meshes.load_mesh_file
    monkeypatch.setattr(meshes, "load_mesh_file", lambda path, *a, **k: reads.append(path) or real(path, *a, **k))
    # 126 million triangles: over the default geometry budget, which this test is not about
    scene = parse_scene(LIT + "[limits]\ntriangles = 200_000_000\n" + '[[objects]]\nmesh = "teapot"\n' * 20_000,
                        "many.toml")
    assert len(reads) == 1 and reads[0].name == "teapot.obj" and len(scene.objects) == 20_000
    first, last = scene.objects[0].mesh, scene.objects[-1].mesh
    assert first is not last and first.positions is last.positions  # shared arrays, own Mesh objects
    with pytest.raises(ValueError, match="read-only"):
        first.positions[0, 0] = 1.0  # no object can change another's geometry


def test_a_transform_that_overflows_is_refused():
    with pytest.raises(InputError, match=r"objects\[0\]\.transform: the composed transform is not finite"):
        parse_scene(LIT + '[[objects]]\nmesh = "plane"\ntransform = [{scale = 1e300}, {scale = 1e300}]\n')


def test_long_keys_are_echoed_shortened():
    with pytest.raises(InputError) as info:
        parse_scene(TRIANGLE + "b" * 5000 + " = 1\n", "k.toml")
    assert len(str(info.value)) < 200 and "(5000 characters)" in str(info.value)


@pytest.mark.parametrize("value, words", [
    ("[" * 1000 + "]" * 1000, "nested too deeply"),
    ("9" * 4301, "more than 4,300 digits"),
    ("9" * 400, "integer of 400 digits (too large for a number)"),
])
def test_deep_nesting_and_huge_integers_are_input_errors(capsys, tmp_path, value, words):
    path = tmp_path / "s.toml"
    path.write_text(TRIANGLE.replace("colors = [[1, 0, 0]", f"colors = [[{value}, 0, 0]"))
    code, _, err = run_cli(capsys, "render", path, "-o", tmp_path / "o.png")
    assert code == 2 and words in one_error_line(err)
    assert written(tmp_path) == ["s.toml"]


def test_deep_set_value_is_one_line(capsys, scene, tmp_path):
    code, _, err = run_cli(capsys, "render", scene, "-o", tmp_path / "o.png", "--set",
                           "x=" + "[" * 3000 + "]" * 3000)
    assert code == 2 and "nested too deeply" in one_error_line(err)


def test_control_characters_are_escaped_in_errors(capsys, tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(TRIANGLE.replace("[camera]", '[camera]\n"\\u001b]0;PWNED\\u0007\\nerror: forged" = 1'))
    code, _, err = run_cli(capsys, "render", path, "-o", tmp_path / "o.png")
    line = one_error_line(err)  # no raw ESC or BEL, and no second (forged) line
    assert code == 2 and "\\x1b]0;PWNED\\x07\\nerror: forged: unknown key" in line


def test_non_ascii_define_values_are_refused(capsys, scene, tmp_path):
    code, _, err = run_cli(capsys, "render", scene, "-o", tmp_path / "o.png", "-D", "AMPLITUDE=é")
    assert code == 2 and "-D AMPLITUDE: the value 'é' is not printable ASCII" in one_error_line(err)
    path = tmp_path / "d.toml"
    path.write_text(TRIANGLE.replace("[[objects]]", '[shaders]\ndefines = { A = "\\u00e9" }\n[[objects]]'))
    code, _, err = run_cli(capsys, "render", path, "-o", tmp_path / "o.png")
    assert code == 2 and "shaders.defines.A: the value 'é' is not printable ASCII" in one_error_line(err)


def with_mesh(name: str) -> str:
    """TRIANGLE with its object drawing the mesh file `name` instead of raw vertices."""
    return TRIANGLE.replace("[[objects]]\nvertices", f'[[objects]]\nmesh = "{name}"\n# vertices').replace(
        "colors =", "# colors =")


@pytest.mark.parametrize("key", ["mesh", "fragment"])
def test_paths_over_255_characters_are_input_errors(capsys, tmp_path, key):
    path = tmp_path / "s.toml"
    if key == "mesh":
        path.write_text(with_mesh("m" * 300 + ".obj"))
    else:
        path.write_text(TRIANGLE.replace("vertices =", f'fragment = "{"m" * 300}.frag"\nvertices ='))
    code, _, err = run_cli(capsys, "render", path, "-o", tmp_path / "o.png")
    assert code == 2 and "path is too long" in one_error_line(err)
    code, _, err = run_cli(capsys, "render", tmp_path / ("s" * 300 + ".toml"), "-o", tmp_path / "o.png")
    assert code == 2 and "path is too long" in one_error_line(err)


# ---------------------------------------------------------------- outputs


def test_output_problems_are_found_before_rendering(capsys, tmp_path):
    # The scene's shader does not compile: an output error reported instead proves the check came first.
    (tmp_path / "bad.frag").write_text("void main() { out_color = nope; }\n")
    path = tmp_path / "s.toml"
    path.write_text(TRIANGLE.replace("vertices =", 'fragment = "bad.frag"\nvertices ='))
    (tmp_path / "d.png").mkdir()
    for out, words in [(tmp_path / "d.png", "is a directory"), ("/sys/o.png", "cannot write in /sys"),
                       (tmp_path / ("o" * 300 + ".png"), "path is too long")]:
        code, _, err = run_cli(capsys, "render", path, "-o", out)
        assert code == 2 and words in one_error_line(err), err
    code, _, err = run_cli(capsys, "render", path, "-o", tmp_path / "o.png")
    assert code == 2 and "does not compile" in one_error_line(err)  # the control: it does get that far


def test_a_full_disk_is_reported_as_such(capsys, scene, tmp_path, monkeypatch):
    real = os.statvfs

    def full(path):
        st = real(path)
        return os.statvfs_result((st.f_bsize, st.f_frsize, st.f_blocks, 0, 0, st.f_files, st.f_ffree,
                                  st.f_favail, st.f_flag, st.f_namemax))

    monkeypatch.setattr(os, "statvfs", full)
    code, _, err = run_cli(capsys, "render", scene, "-o", tmp_path / "o.png")
    assert code == 2 and "the disk is full" in one_error_line(err)
    assert written(tmp_path) == ["tri.toml"]


def test_a_disk_filling_up_while_writing_leaves_nothing(tmp_path, monkeypatch):
    from renderer import output

    def no_space(*_a, **_k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(output.Path, "write_bytes", no_space)  # the write into the temporary
    with pytest.raises(InputError, match="the disk is full"):
        output.write_png(tmp_path / "o.png", np.zeros((2, 2, 4), np.float32))
    assert written(tmp_path) == []


def test_the_scene_is_never_the_output(capsys, tmp_path):
    path = tmp_path / "same.png"
    path.write_text(TRIANGLE)
    code, _, err = run_cli(capsys, "render", path, "-o", path)
    assert code == 2 and "is the scene file itself" in one_error_line(err)
    code, _, err = run_cli(capsys, "render", path, "-o", tmp_path / "." / "same.png")
    assert code == 2 and path.read_text() == TRIANGLE


# ---------------------------------------------------------------- input files


def test_fifos_and_devices_are_refused_at_once(tmp_path):
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    (tmp_path / "inc.frag").write_text('#include "pipe.glsl"\nvoid main() { out_color = vec4(1.0); }\n')
    os.mkfifo(tmp_path / "pipe.glsl")
    (tmp_path / "zero.obj").symlink_to("/dev/zero")
    inc = tmp_path / "inc.toml"
    inc.write_text(TRIANGLE.replace("vertices =", 'fragment = "inc.frag"\nvertices ='))
    zero = tmp_path / "z.toml"
    zero.write_text(with_mesh("zero.obj"))
    for scene, words in [(fifo, "a FIFO (named pipe), not a regular file"), ("/dev/zero", "a device, not a"),
                         (inc, 'inc.frag:1: #include "pipe.glsl"'), (zero, "a device, not a regular file")]:
        proc = run_process("render", scene, "-o", tmp_path / "o.png", timeout=30)  # blocked forever before
        assert proc.returncode == 2 and words in one_error_line(proc.stderr), proc.stderr


def test_size_limits_are_named_and_overridable(capsys, tmp_path, monkeypatch):
    sparse = tmp_path / "huge.obj"
    with open(sparse, "wb") as fh:
        fh.truncate(2 << 30)  # 2 GiB, sparse: refused from its size, never read (it peaked at 4.2 GB)
    path = tmp_path / "s.toml"
    path.write_text(with_mesh("huge.obj"))
    code, _, err = run_cli(capsys, "render", path, "-o", tmp_path / "o.png")
    line = one_error_line(err)
    assert code == 2 and "2.0 GiB, over the mesh size limit of 512.0 MiB (raise it with RENDERER_MAX_MESH_BYTES)" \
        in line
    monkeypatch.setenv("RENDERER_MAX_SCENE_BYTES", "100")
    code, _, err = run_cli(capsys, "render", path, "-o", tmp_path / "o.png")
    assert code == 2 and "over the scene size limit of 100 bytes (raise it with RENDERER_MAX_SCENE_BYTES)" in err
    monkeypatch.delenv("RENDERER_MAX_SCENE_BYTES")
    small = tmp_path / "small.obj"
    small.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    path.write_text(path.read_text().replace("huge.obj", "small.obj"))
    monkeypatch.setenv("RENDERER_MAX_MESH_BYTES", "10")
    code, _, err = run_cli(capsys, "render", path, "-o", tmp_path / "o.png")
    assert code == 2 and f"{small.stat().st_size} bytes, over the mesh size limit of 10 bytes" in one_error_line(err)
    monkeypatch.setenv("RENDERER_MAX_MESH_BYTES", "100")  # raised: now it loads
    assert files.limit("mesh") == 100 and parse_scene(path.read_text(), str(path), base_dir=tmp_path)


def test_a_latin1_comment_in_an_obj_is_read(tmp_path):
    from renderer.scene.meshes import load_mesh_file

    path = tmp_path / "m.obj"
    path.write_bytes(b"# caf\xe9 au lait\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    mesh = load_mesh_file(path)
    assert mesh.positions.tolist() == [[0, 0, 0], [1, 0, 0], [0, 1, 0]] and mesh.indices.tolist() == [0, 1, 2]


# ---------------------------------------------------------------- silently wrong images


def test_a_tiny_light_direction_is_normalized_in_float64(render):
    scene = """
[output]
width = 32
height = 32
[camera]
projection = "orthographic"
eye = [0, 0, 2]
target = [0, 0, 0]
left = -1
right = 1
bottom = -1
top = 1
near = 0.1
far = 10
[[lights]]
type = "directional"
direction = DIRECTION
[[objects]]
mesh = "sphere"
subdivisions = 8
"""
    tiny = render(scene.replace("DIRECTION", "[1e-300, 0, -1e-300]"))
    plain = render(scene.replace("DIRECTION", "[1, 0, -1]"))
    assert np.array_equal(tiny, plain) and tiny[16, 8, 0] > 0  # was NaN on 2,216 of 4,096 pixels
    with pytest.raises(InputError, match="lights\\[0\\].direction: must be a non-zero vector"):
        parse_scene(scene.replace("DIRECTION", "[0, 0, 0]"))


@pytest.mark.parametrize("edit, words", [
    (("[16, 0, 0.5]", "[1e39, 0, 0.5]"), "objects[0] (object0): vertex 1: its position is not finite in float32"),
    # rgba32f: a float format takes colors beyond 0-1 (rgba8 refuses them at the key, test_python_user).
    (("colors = [[1, 0, 0]", "colors = [[1e39, 0, 0]"), "vertex 0: its color is not finite in float32"),
])
def test_values_beyond_float32_are_refused_naming_object_and_vertex(capsys, tmp_path, edit, words):
    path = tmp_path / "s.toml"
    path.write_text(TRIANGLE.replace(*edit).replace("height = 16", 'height = 16\nformat = "rgba32f"'))
    code, _, err = run_cli(capsys, "render", path, "-o", tmp_path / "o.png")
    assert code == 2 and words in one_error_line(err)  # and no numpy RuntimeWarning before it
    code, _, err = run_cli(capsys, "render", path, "-o", tmp_path / "o.png", "--backend", "reference")
    assert code == 2 and words in one_error_line(err)


def test_numpy_runtime_warnings_stay_off_stderr(tmp_path):
    # In a real process (pytest would catch the warning in-process): the float32 cast of 1e39 warns.
    path = tmp_path / "s.toml"
    path.write_text(TRIANGLE.replace("[16, 0, 0.5]", "[1e39, 0, 0.5]"))
    proc = run_process("render", path, "-o", tmp_path / "o.png")
    assert proc.returncode == 2 and "vertex 1: its position is not finite" in one_error_line(proc.stderr)
    assert "RuntimeWarning" not in proc.stderr


# ---------------------------------------------------------------- temporaries


def test_stale_temporaries_of_killed_writers_are_removed(tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()  # a pid that no longer runs
    host = tempfiles.HOST
    stale = tmp_path / f".o.png.renderer-{host}-{dead.pid}-0123abcd.tmp.png"
    live = tmp_path / f".o.png.renderer-{host}-{os.getppid()}-0123abcd.tmp.png"
    other = tmp_path / f".o.png.someone-{host}-{dead.pid}-0123abcd.tmp.png"
    elsewhere = tmp_path / f".o.png.renderer-{host}x-{dead.pid}-0123abcd.tmp.png"  # another machine's
    for p in (stale, live, other, elsewhere):
        p.write_bytes(b"partial")
    spv = Path(__import__("tempfile").gettempdir()) / f"renderer-spv-{host}-{dead.pid}-test"
    spv.mkdir(exist_ok=True)
    (spv / "vert.spv").write_bytes(b"x")
    from renderer.output import write_png

    tempfiles._swept.clear()
    write_png(tmp_path / "o.png", np.zeros((2, 2, 4), np.uint8))
    assert written(tmp_path) == sorted([live.name, other.name, elsewhere.name, "o.png"])
    assert tempfiles.sweep(spv.parent, tempfiles.COMPILE_DIR, force=True) >= 1 and not spv.exists()


def test_a_folder_holding_both_kinds_of_temporary_is_swept_for_each_kind(tmp_path, monkeypatch):
    """docs/reliability.md: the first write into a folder (and the first compile of a process) removes this
    machine's temporaries whose process no longer runs. One folder holding a dead compile folder and a dead
    output temporary (the temp folder, where a compile ran before an output is written there): each kind is
    swept once, the first sweep of one kind leaving the other's turn to come."""
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    host = tempfiles.HOST
    output = tmp_path / f".o.png.renderer-{host}-{dead.pid}-0123abcd.tmp.png"
    compiled = tmp_path / f"renderer-spv-{host}-{dead.pid}-abcd"
    output.write_bytes(b"partial")
    compiled.mkdir()
    monkeypatch.setattr(tempfiles, "_swept", set())
    for first, second, first_left, second_left in ((tempfiles.COMPILE_DIR, tempfiles.OUTPUT_TEMP, compiled, output),
                                                   (tempfiles.OUTPUT_TEMP, tempfiles.COMPILE_DIR, output, compiled)):
        if not output.exists():
            output.write_bytes(b"partial")
        if not compiled.exists():
            compiled.mkdir()
        tempfiles._swept.clear()
        assert tempfiles.sweep(tmp_path, first) == 1 and not first_left.exists() and second_left.exists()
        assert tempfiles.sweep(tmp_path, first) == 0  # once per process and kind
        assert tempfiles.sweep(tmp_path, second) == 1 and not second_left.exists()


def test_a_temporary_left_by_kill_9_is_removed_by_the_next_run(tmp_path):
    # A writer killed with SIGKILL in the middle of its write (it kills itself there: no timing games).
    killed = subprocess.run([sys.executable, "-c", f"""
import os, signal
from renderer.atomic import atomic_path
with atomic_path({str(tmp_path / "o.png")!r}) as tmp:
    open(tmp, "wb").write(b"half a PNG")
    os.kill(os.getpid(), signal.SIGKILL)
"""], capture_output=True)
    assert killed.returncode == -signal.SIGKILL
    assert len(list(tmp_path.glob(".o.png.renderer-*.tmp.png"))) == 1 and not (tmp_path / "o.png").exists()
    (tmp_path / "s.toml").write_text(TRIANGLE)
    assert run_process("render", tmp_path / "s.toml", "-o", tmp_path / "small.png").returncode == 0
    assert written(tmp_path, "s.toml") == ["small.png"]  # the killed writer's temporary is gone


# ---------------------------------------------------------------- GPU work that does not end


@pytest.fixture
def heavy(tmp_path):
    """The runaway scene, its SPIR-V already in the cache the CLI reads: a timed run then times the frame, not
    glslang (which, on a loaded machine, can take longer than a 1 s --timeout by itself)."""
    from renderer.scene.geometry import prepare
    from renderer.scene.variant import pipeline_key
    from renderer.vulkan.spirv import ShaderCompiler

    (tmp_path / "heavy.frag").write_text(HEAVY_FRAG)
    path = tmp_path / "heavy.toml"
    path.write_text(HEAVY_SCENE)
    scene = load_scene(path)
    for obj in scene.objects:
        ShaderCompiler().program(pipeline_key(scene, obj, prepare(obj)).program)
    return path


def test_timeout_ends_a_runaway_shader_within_a_second(tmp_path, heavy):
    t0 = time.monotonic()
    proc = run_process("render", heavy, "-o", tmp_path / "o.png", env={"RENDERER_TIMEOUT": "1"})
    elapsed = time.monotonic() - t0
    line = one_error_line(proc.stderr)
    assert proc.returncode == 2 and re.search(r"still running after 1\.\d s \(limit 1 s: --timeout or "
                                              r"RENDERER_TIMEOUT\)", line), line
    # 1 s of frame + the process's start (~0.5 s, several seconds on a loaded machine); without the limit the
    # frame would run on for minutes
    assert elapsed < 45.0 and written(tmp_path, "heavy.toml", "heavy.frag") == []
    # watch does not go on watching with a device that is still running the shader: it ends the same way
    proc = run_process("watch", heavy, "-o", tmp_path / "w.png", "--timeout", "1", "--count", "3")
    assert proc.returncode == 2 and "still running after 1." in one_error_line(proc.stderr)
    assert written(tmp_path, "heavy.toml", "heavy.frag") == []


def test_timeout_ends_a_compile_that_does_not_end(tmp_path):
    # A preprocessor bomb: 2^40 tokens; glslang ran forever, and --timeout did not apply to it.
    lines = ["#define X0 1.0"] + [f"#define X{i} (X{i - 1} + X{i - 1})" for i in range(1, 41)]
    (tmp_path / "bomb.frag").write_text("\n".join(lines) + "\nvoid main() { out_color = vec4(X40); }\n")
    path = tmp_path / "bomb.toml"
    path.write_text(TRIANGLE.replace("vertices =", 'fragment = "bomb.frag"\nvertices ='))
    # 5 s, not 1: the built-in vertex shader's own compile must fit in the limit on a loaded machine too.
    t0 = time.monotonic()
    proc = run_process("render", path, "-o", tmp_path / "o.png", "--timeout", "5")
    assert proc.returncode == 2 and "bomb.frag: glslang was still compiling after 5 s" in one_error_line(proc.stderr)
    assert time.monotonic() - t0 < 60.0 and written(tmp_path, "bomb.frag", "bomb.toml") == []




def test_ctrl_c_ends_a_runaway_shader_at_once(tmp_path, heavy):
    env = dict(os.environ, RENDERER_TIMEOUT="100")
    proc = subprocess.Popen([sys.executable, "-m", "renderer", "render", str(heavy), "-o", str(tmp_path / "o.png"),
                             "--timeout", "60"], stderr=subprocess.PIPE, text=True, env=env,
                            # A job started in the background by a non-interactive shell inherits SIGINT
                            # ignored (POSIX); the user's terminal never does: give the child the default.
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    # Into the frame: the main thread waits on the fence while lavapipe's threads run the shader, seen in a row
    # of samples (one could catch a thread between two pieces of other work).
    give_up, seen = time.monotonic() + 120, 0
    while seen < 5:
        assert proc.poll() is None and time.monotonic() < give_up, "the frame never started"
        seen = seen + 1 if waiting_on_the_device(proc.pid) else 0
        time.sleep(0.05)
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    # A hang detector, not a speed figure: an idle machine ends it in ~0.02 s (docs/reliability.md), one with
    # both cores busy took 3.4 s; without the 50 ms fence slices it sat out the 60 s fence wait.
    assert time.monotonic() - t0 < 20.0
    assert proc.returncode == 130 and one_error_line(err) == "error: interrupted"
    assert written(tmp_path, "heavy.toml", "heavy.frag") == []


def test_a_renderer_that_gave_up_a_frame_refuses_to_render_again(heavy):
    # In-process API users: after the timeout the device is still busy; the renderer says so.
    script = f"""
import os
from renderer import deadline
from renderer.errors import RenderError
from renderer.scene import load_scene
from renderer.vulkan import VulkanRenderer
renderer = VulkanRenderer()
scene = load_scene({str(heavy)!r})
renderer.prepare(scene).destroy()  # compile first: the 0.3 s below is for the frame, not for a cold glslang
deadline.set_timeout(0.3)
try:
    renderer.render(scene)
except deadline.DeadlineExceeded as exc:
    print("timed out:", exc)
try:
    renderer.prepare(scene)
except RenderError as exc:
    print("refused:", exc)
renderer.close()  # returns at once: nothing waits for the busy device
print("closed", flush=True)
os._exit(0)
"""
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].startswith("timed out: the frame was still running after 0.")
    assert lines[1].startswith("refused: this renderer gave up a frame") and lines[2] == "closed"


# ---------------------------------------------------------------- lavapipe's loop cap


COUNT_FRAG = """\
void main() {
    int n = 0;
    for (int i = 0; i < COUNT; i++) {
        n += 1;
    }
    out_color = vec4(float(n) / 100000.0, 0.0, 0.0, 1.0);
}
"""
COUNT_TWIN = '''\
import numpy as np


def fragment(u, varyings, *, key, defines):
    out = np.zeros((len(varyings["vertex_color"]), 4), np.float32)
    out[:, 0] = np.float32(int(defines["COUNT"])) / np.float32(100000.0)
    out[:, 3] = 1
    return out
'''


def test_the_65535_iteration_cap_of_mesa_22_is_not_equivalent_to_its_twin(tmp_path, vulkan):
    from renderer.equivalence import compare_scene

    (tmp_path / "count.frag").write_text(COUNT_FRAG)
    (tmp_path / "count_twin.py").write_text(COUNT_TWIN)
    text = TRIANGLE.replace("[output]", '[output]\nformat = "rgba32f"').replace(
        "vertices =", 'fragment = "count.frag"\ntwin = "count_twin.py"\nvertices =')
    results = {}
    for count in (1000, 100000):
        scene = parse_scene(text, str(tmp_path / "count.toml"), base_dir=tmp_path, defines={"COUNT": count})
        image = vulkan.render(scene).image
        results[count] = (round(float(image[1, 1, 0]) * 100000), compare_scene(scene, vulkan).equivalent)
    from renderer.environment import environment

    mesa = int(environment(vulkan.ctx.device_info())["mesa_version"].split(".")[0])
    if mesa < 23:
        # Mesa 22.3's lavapipe stops the loop at 65,535 iterations; the twin counts to COUNT: a real
        # difference, and compare must say so.
        assert results == {1000: (1000, True), 100000: (65535, False)}
    else:
        # Mesa 25.0 has no such cap: the loop runs as written, and the twin agrees.
        assert results == {1000: (1000, True), 100000: (100000, True)}


# ---------------------------------------------------------------- caches


def test_a_corrupted_spirv_cache_entry_is_recompiled_saying_so_once(tmp_path, capsys, monkeypatch):
    from renderer.scene.geometry import prepare
    from renderer.scene.variant import pipeline_key
    from renderer.vulkan import spirvcache
    from renderer.vulkan.spirv import ShaderCompiler

    monkeypatch.setenv("RENDERER_CACHE_DIR", str(tmp_path))
    scene = parse_scene(TRIANGLE, "t.toml")
    program = pipeline_key(scene, scene.objects[0], prepare(scene.objects[0])).program
    good = ShaderCompiler().program(program)
    entries = sorted((tmp_path / "spirv").glob("*.spv"))
    assert len(entries) == 2
    entries[0].write_bytes(entries[0].read_bytes()[:100])  # truncated: lavapipe segfaulted on it
    entries[1].write_bytes(os.urandom(len(entries[1].read_bytes())))  # random bytes: VkErrorUnknown
    monkeypatch.setattr(spirvcache, "_warned", False)
    capsys.readouterr()
    compiler = ShaderCompiler()
    assert compiler.program(program) == good and compiler.compiled == 2 and compiler.cache_hits == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is corrupted (checksum mismatch); recompiling it" in err[0]
    again = ShaderCompiler()
    assert again.program(program) == good and again.cache_hits == 2 and capsys.readouterr().err == ""


def test_a_corrupted_cache_does_not_break_later_runs(tmp_path):
    env = {"RENDERER_CACHE_DIR": str(tmp_path / "cache")}
    (tmp_path / "s.toml").write_text(TRIANGLE)
    assert run_process("render", tmp_path / "s.toml", "-o", tmp_path / "a.png", env=env).returncode == 0
    for spv in (tmp_path / "cache" / "spirv").glob("*.spv"):
        spv.write_bytes(spv.read_bytes()[: len(spv.read_bytes()) // 2])
    proc = run_process("render", tmp_path / "s.toml", "-o", tmp_path / "b.png", "--validation", env=env)
    assert proc.returncode == 0 and proc.stderr.count("warning: ") == 1 and "corrupted" in proc.stderr
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()


def test_the_disk_cache_evicts_least_recently_used_entries(tmp_path):
    from renderer.vulkan import spirvcache

    for i in range(10):
        spirvcache.write(tmp_path, f"k{i}", bytes(1000), [])
        os.utime(tmp_path / f"k{i}.json", (1000 + i, 1000 + i))
        os.utime(tmp_path / f"k{i}.spv", (1000 + i, 1000 + i))
    assert spirvcache.read(tmp_path, "k0") is not None  # used now: the most recent
    removed = spirvcache.evict(tmp_path, cap=6000)
    left = sorted(p.stem for p in tmp_path.glob("*.spv"))
    total = sum(p.stat().st_size for p in tmp_path.iterdir())
    assert removed == 6 and left == ["k0", "k7", "k8", "k9"] and total <= 6000 * 3 // 4


def test_the_pipeline_cache_evicts_the_least_recently_used(monkeypatch):
    """docs/reliability.md: the in-process pipeline cache is an LRU: a pipeline used again is kept over one
    built after it and not used since. A renderer of its own: the session's holds pipelines that other
    tests' frames still use, which the cache keeps beyond its bound."""
    from renderer.vulkan import VulkanRenderer, pipelines
    from tests.conftest import VALIDATION

    monkeypatch.setattr(pipelines, "MAX_PIPELINES", 2)
    lit = ('[output]\nwidth = 8\nheight = 8\n[camera]\nprojection = "orthographic"\neye = [4, 4, 5]\n'
           'target = [4, 4, 0]\nleft = -4\nright = 4\nbottom = -4\ntop = 4\nnear = 0.1\nfar = 10\n'
           '[[objects]]\nvertices = [[0, 0, 0], [8, 0, 0], [0, 8, 0]]\nshading = "gouraud"\n')
    light = '[[lights]]\ntype = "point"\nposition = [{x}, 4, 4]\nintensity = 0.1\n'
    # The light count is a specialization constant: one pipeline per count.
    a, b, c = (parse_scene(lit + "".join(light.format(x=2 * i) for i in range(n))) for n in (1, 2, 3))

    def builds(scene) -> int:
        before = vulkan.pipelines.built
        vulkan.render(scene)
        return vulkan.pipelines.built - before

    vulkan = VulkanRenderer(validation=VALIDATION)
    try:
        assert [builds(a), builds(b)] == [1, 1]  # the cache now holds a and b alone
        assert [builds(a), builds(c)] == [0, 1]  # c evicts one of the two
        assert [builds(a), builds(b)] == [0, 1]  # a was used after b: b went
        assert vulkan.validation_messages == []
    finally:
        vulkan.close()


def test_the_pipeline_cache_is_bounded_and_keeps_what_frames_hold(vulkan, monkeypatch):
    from renderer.vulkan import pipelines

    monkeypatch.setattr(pipelines, "MAX_PIPELINES", 3)
    lit = """
[output]
width = 16
height = 16
[camera]
projection = "orthographic"
eye = [8, 8, 5]
target = [8, 8, 0]
left = -8
right = 8
bottom = -8
top = 8
near = 0.1
far = 10
[[objects]]
vertices = [[0, 0, 0], [16, 0, 0], [0, 16, 0]]
shading = "gouraud"
"""
    light = '[[lights]]\ntype = "point"\nposition = [{x}, 8, 4]\nintensity = 0.1\n'
    # 8 light counts: 8 pipelines (the light count is a specialization constant)
    scenes = [parse_scene(lit + "".join(light.format(x=2 * i) for i in range(n))) for n in range(1, 9)]
    held = vulkan.prepare(scenes[0])  # a recorded frame keeps its pipeline through the churn
    try:
        expected = held.submit().image.copy()
        evicted0 = vulkan.pipelines.evicted
        images = [vulkan.render(s).image for s in scenes[1:]]
        assert len(vulkan.pipelines) <= 3 and vulkan.pipelines.evicted - evicted0 >= 4
        assert np.array_equal(held.submit().image, expected)  # its pipeline was not destroyed under it
        assert len({im.tobytes() for im in images}) == len(images)  # each light count its own image
    finally:
        held.destroy()
    assert len(vulkan.pipelines) <= 3


@pytest.mark.parametrize("suffix, text", [
    (".stl", "solid t\nfacet normal 0 0 1\nouter loop\nvertex inf 0 0\nvertex 0 1 0\nvertex 0 0 inf\n"
             "endloop\nendfacet\nendsolid t\n"),
    (".obj", "v inf 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n"),
])
def test_a_mesh_file_with_infinite_vertices_is_refused_without_a_warning(tmp_path, suffix, text):
    """The refusal names the non-finite positions (README: one clear error), and trimesh's arithmetic on them
    while reading (an STL's face normals) prints no numpy warning to an API user's stderr on the way."""
    import warnings

    from renderer.scene.meshes import MeshFileError, load_mesh_file

    path = tmp_path / f"inf{suffix}"
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(MeshFileError, match="has NaN or Inf vertex positions"):
            load_mesh_file(path)
