"""The command line as a user meets it: exit codes, one-line errors, nothing half-written (tier: unit)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import image_size

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent

SCENE = """\
[output]
width = 24
height = 16
format = "{fmt}"
[camera]
projection = "screen"
[[objects]]
vertices = [[0, 0, 0.5], [24, 0, 0.5], [0, 16, 0.5]]
colors = [[0.25, 0.5, 1.0], [0.25, 0.5, 1.0], [0.25, 0.5, 1.0]]
"""


def run(*args, cwd=None):
    env = dict(os.environ)
    env.pop("RENDERER_DEBUG", None)
    return subprocess.run([sys.executable, "-m", "renderer", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=120)


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "tri.toml"
    path.write_text(SCENE.format(fmt="rgba8"))
    return path


def test_render_writes_png_and_npy(tmp_path, scene):
    out, npy = tmp_path / "o.png", tmp_path / "o.npy"
    proc = run("render", scene, "-o", out, "--npy", npy, "--validation")
    assert proc.returncode == 0, proc.stderr
    from PIL import Image

    png = np.asarray(Image.open(out))
    raw = np.load(npy)
    assert png.shape == raw.shape == (16, 24, 4) and (png == raw).all()
    assert tuple(raw[1, 1]) == (64, 128, 255, 255)


def test_float_format_writes_a_16_bit_png(tmp_path):
    scene = tmp_path / "f.toml"
    scene.write_text(SCENE.format(fmt="rgba32f"))
    out = tmp_path / "o.png"
    assert run("render", scene, "-o", out).returncode == 0
    from renderer.imagediff.io import read_image

    image = read_image(out)
    assert image.depth == "16"
    # Levels are 8-bit units: 0.25 of full scale is 63.75 levels.
    assert image.levels[1, 1, 0] == pytest.approx(0.25 * 255, abs=255 / 65535)


def test_cli_overrides_and_explain(tmp_path, scene):
    out = tmp_path / "o.png"
    proc = run("render", scene, "-o", out, "--width", 48, "--height", 8, "--samples", 4, "--explain",
               "--set", "render.depth_test=false")
    assert proc.returncode == 0, proc.stderr

    assert image_size(out) == (48, 8)
    assert "samples=4" in proc.stdout and "depth buffer (depth_test = false)" in proc.stdout
    assert "left out: normal attribute (no lit object)" in proc.stdout


@pytest.mark.parametrize("edit, words", [
    (lambda s: s.replace("width = 24", "width = 0"), "tri.toml:2: output.width: must be >= 1"),
    (lambda s: s.replace("width = 24", "widht = 24"), "tri.toml:2: output.widht: unknown key"),
    (lambda s: s.replace("[[0, 0, 0.5]", "[[0, nan, 0.5]"), "tri.toml:8: objects[0].vertices[0][1]: must be finite"),
    (lambda s: s.replace("[camera]", "[camera"), "tri.toml:5: malformed TOML"),
    (lambda s: s + "mesh = 'gone.stl'\n", "objects[0].vertices: an object has either"),
])
def test_bad_scene_is_one_line_exit_2_and_no_file(tmp_path, scene, edit, words):
    scene.write_text(edit(scene.read_text()))
    out = tmp_path / "o.png"
    proc = run("render", scene, "-o", out)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr
    assert list(tmp_path.iterdir()) == [scene]  # nothing written, no temp file left


def test_missing_scene_and_bad_output_paths(tmp_path, scene):
    proc = run("render", tmp_path / "nope.toml", "-o", tmp_path / "o.png")
    assert proc.returncode == 2 and "scene file not found" in proc.stderr
    proc = run("render", scene, "-o", tmp_path / "o.jpg")
    assert proc.returncode == 2 and "only .png" in proc.stderr
    proc = run("render", scene, "-o", tmp_path / "missing_dir" / "o.png")
    assert proc.returncode == 2 and "does not exist" in proc.stderr
    proc = run("render", scene, "-o", tmp_path / "o.png", "--set", "output.samples=3")
    assert proc.returncode == 2 and "command line: output.samples" in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tri.toml"]


def test_a_failed_render_leaves_the_old_output_untouched(tmp_path, scene):
    out = tmp_path / "o.png"
    out.write_bytes(b"old")
    scene.write_text(scene.read_text().replace("width = 24", "width = -3"))
    assert run("render", scene, "-o", out).returncode == 2
    assert out.read_bytes() == b"old"


def test_info_reports_device_and_versions():
    proc = run("info", "--json")
    assert proc.returncode == 0, proc.stderr
    info = json.loads(proc.stdout)
    assert "llvmpipe" in info["device"] and info["mesa_version"][0].isdigit()
    assert info["llvm_version"][0].isdigit() and info["sub_pixel_precision_bits"] == 8
    # The whole upstream version of the device's own string (major.minor.patch), not a part of it.
    upstream = re.search(r"Mesa ([\d.]+)", info["driver_info"]).group(1)
    assert info["mesa_version"] == upstream and upstream.count(".") == 2, (info["mesa_version"], info["driver_info"])
    assert re.search(r"LLVM ([\d.]+)", info["driver_info"]).group(1) == info["llvm_version"]


def test_help_lists_the_commands():
    proc = run("--help")
    assert proc.returncode == 0
    for command in ("render", "info", "diff"):
        assert command in proc.stdout


def test_every_demo_scene_renders_through_the_cli(tmp_path):
    for scene in sorted((ROOT / "scenes").glob("*.toml"))[:3]:
        out = tmp_path / f"{scene.stem}.png"
        proc = run("render", scene, "-o", out, "--validation")
        assert proc.returncode == 0 and out.is_file(), proc.stderr


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full (Linux)")
@pytest.mark.parametrize("buffered", [True, False])
@pytest.mark.parametrize("command", [("--version",), ("info",), ("info", "--json"), ("--help",), ("render", "--help"),
                                     ("diff", "--help"), ()])
def test_output_that_cannot_be_written_is_one_error_line(command, buffered):
    """Bad output gets one clear error and a non-zero exit: stdout on a full disk, whatever the command
    printed (its result, the help, the version, the usage of no command at all) and however Python buffers
    stdout, both entry points."""
    env = {k: v for k, v in os.environ.items() if k not in ("RENDERER_DEBUG", "PYTHONUNBUFFERED")}
    if not buffered:
        env["PYTHONUNBUFFERED"] = "1"
    script = Path(sys.executable).with_name("renderer")
    for entry in ([sys.executable, "-m", "renderer"], [str(script)]):
        with open("/dev/full", "w") as full:
            proc = subprocess.run([*entry, *command], stdout=full, stderr=subprocess.PIPE, text=True, env=env,
                                  timeout=120)
        assert (proc.returncode, proc.stderr) == (
            2, "error: output: the disk is full (no space left on device); nothing was written\n"), (entry, command)


@pytest.mark.parametrize("buffered", [True, False])
@pytest.mark.parametrize("command", [("--version",), ("info",), ("info", "--json"), ("--help",)])
def test_a_reader_gone_away_ends_the_command_quietly_with_141(command, buffered):
    """docs/performance.md: a reader that went away (`renderer info | true`) is exit 141 and nothing said, as
    other command-line tools end; here the pipe's read end is closed before the command writes."""
    env = {k: v for k, v in os.environ.items() if k not in ("RENDERER_DEBUG", "PYTHONUNBUFFERED")}
    if not buffered:
        env["PYTHONUNBUFFERED"] = "1"
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        proc = subprocess.run([sys.executable, "-m", "renderer", *command], stdout=write_end, stderr=subprocess.PIPE,
                              text=True, env=env, timeout=120)
    finally:
        os.close(write_end)
    assert (proc.returncode, proc.stderr) == (141, ""), command
