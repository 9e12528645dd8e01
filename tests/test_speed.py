"""Speed-related behavior that must hold, checked without timing anything (tier: unit).

Speed itself is shown by benchmarks (renderer bench, benchmarks/); these tests pin what the speed work
relies on: re-submitting a recorded frame costs no memory, sequences give the same images as single
renders, images handed back stay valid.
"""

from __future__ import annotations

import re
import sys

import numpy as np
import pytest

from renderer.bench.cases import SMALL_SCENE
from renderer.scene import parse_scene
from tests.conftest import ROOT, stderr_on_a_terminal
from tests.test_cli import run

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

# The benchmarks' small specular sphere at 64x64, with the shading model left open.
SPECULAR_SCENE = (SMALL_SCENE.replace("= 128", "= 64").replace("subdivisions = 16", "subdivisions = 8")
                  .replace('shading = "phong"', 'shading = "{shading}"'))


def _rss_kib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 1024


def test_resubmitting_a_specular_frame_does_not_grow_memory(vulkan):
    """lavapipe 22.3 leaked ~0.5 MiB per re-submit when a fragment shader read a vector at byte 0 of the
    frame block (camera_position, for every specular term): 40 re-submits grew RSS by ~22 MiB."""
    for shading in ("phong", "blinn"):
        frame = vulkan.prepare(parse_scene(SPECULAR_SCENE.format(shading=shading), "<test>"))
        try:
            out = frame.submit().image
            for _ in range(10):
                frame.submit(out=out)
            before = _rss_kib()
            for _ in range(40):
                frame.submit(out=out)
            grown = _rss_kib() - before
        finally:
            frame.destroy()
        assert grown < 4096, f"{shading}: RSS grew {grown:.0f} KiB over 40 re-submits"


def test_no_shader_reads_the_guard_member():
    """Byte 0 of the frame block stays unread (see renderer/layouts.py); a shader reading it brings the leak back."""
    from renderer import layouts

    assert layouts.FRAME_BLOCK.members[0][0] == "lavapipe_guard"
    sources = [p for p in (ROOT / "shaders").glob("*.glsl") if p.name != "uniforms.glsl"]
    sources += list((ROOT / "shaders").glob("mesh.*"))
    # The shipped custom shaders by their stage suffixes: the folder also holds twins (and whatever else a
    # checkout may leave there, a __pycache__ among them).
    sources += [p for p in (ROOT / "scenes" / "shaders").iterdir() if p.suffix in {".vert", ".frag", ".glsl"}]
    assert sources
    for path in sources:
        code = re.sub(r"//[^\n]*|/\*.*?\*/", "", path.read_text(), flags=re.S)  # comments may name it
        assert not re.search(r"\blavapipe_guard\b", code), path


def test_a_sequence_gives_the_images_of_single_renders(vulkan):
    """Prepared once, uniforms rewritten, two frames in flight: every frame bit-identical to a fresh render,
    every image its own array (kept by the caller while later frames render), a changed scene re-prepared."""
    scene = parse_scene(SPECULAR_SCENE.format(shading="blinn"), "<test>")
    other = parse_scene(SPECULAR_SCENE.format(shading="phong").replace("width = 64", "width = 48"), "<test>")
    scenes = [scene.at_frame(i, 5, 120.0) for i in range(5)] + [other, other.at_frame(1, 4, 90.0)]
    images = [r.image for r in vulkan.sequence(iter(scenes))]
    assert len(images) == len(scenes)
    for i, (s, image) in enumerate(zip(scenes, images, strict=True)):
        expected = vulkan.render(s).image
        assert image.shape == expected.shape
        assert np.array_equal(image, expected), f"frame {i}"
    assert not np.array_equal(images[0], images[2])  # the camera did turn
    assert len({id(image) for image in images}) == len(images)
    assert all(image.base is None or image.base is not images[0].base for image in images[1:])


def test_frame_update_refuses_what_uniforms_cannot_change(vulkan):
    scene = parse_scene(SPECULAR_SCENE.format(shading="phong"), "<test>")
    frame = vulkan.prepare(scene)
    try:
        assert frame.update(scene.at_frame(2, 4, 90.0))
        assert not frame.update(parse_scene(SPECULAR_SCENE.format(shading="gouraud"), "<test>"))
        bigger = parse_scene(SPECULAR_SCENE.format(shading="phong").replace("height = 64", "height = 32"), "<t>")
        assert not frame.update(bigger)
        frame.start()
        with pytest.raises(RuntimeError):
            frame.update(scene)
        first = frame.finish().image
        assert np.array_equal(first, vulkan.render(scene.at_frame(2, 4, 90.0)).image)
    finally:
        frame.destroy()


def _spin_scene(tmp_path):
    (tmp_path / "spin.toml").write_text(SPECULAR_SCENE.format(shading="phong"))
    return tmp_path / "spin.toml"


def test_progress_bar_on_a_terminal_only_unless_asked(tmp_path):
    turntable = _spin_scene(tmp_path)
    args = ("render", turntable, "--frames", 3, "--orbit", 30, "-o", tmp_path / "f_%d.png")
    piped = run(*args)
    assert piped.returncode == 0 and piped.stderr == ""
    asked = run(*args, "--progress")
    assert asked.returncode == 0 and "3/3" in asked.stderr and "frame/s" in asked.stderr
    assert run(*args, "--no-progress").stderr == ""
    # A pseudo-terminal nobody sized (0x0, as CI runners and `script` make) still shows the bar.
    code, shown = stderr_on_a_terminal([sys.executable, "-m", "renderer", *args])
    assert code == 0 and "3/3" in shown and "frame/s" in shown
    # The bar itself, drawn as wide as a terminal that says nothing (80 columns): tqdm told 0 columns still
    # prints the counts, with no bar between them.
    last = shown.replace("\r\n", "").split("\r")[-1]
    assert "| 3/3" in last and last.count("\u2588") >= 10 and len(last) == 80, repr(last)


def test_png_level_changes_bytes_not_pixels(tmp_path):
    turntable = _spin_scene(tmp_path)
    from PIL import Image

    sizes = {}
    for level in (0, 9):
        out = tmp_path / f"level{level}.png"
        done = run("render", turntable, "-o", out, "--npy", tmp_path / f"level{level}.npy", "--png-level", level)
        assert done.returncode == 0, done.stderr
        sizes[level] = out.stat().st_size
        assert np.array_equal(np.asarray(Image.open(out)), np.load(tmp_path / f"level{level}.npy"))
    assert sizes[0] > 2 * sizes[9]
    bad = run("render", turntable, "-o", tmp_path / "x.png", "--png-level", 10)
    assert bad.returncode == 2 and not (tmp_path / "x.png").exists()


def test_turntable_frames_match_single_renders(tmp_path):
    """The CLI's sequence path (prepared once, two in flight, PNG on a thread) writes each frame's image."""
    turntable = _spin_scene(tmp_path)
    from PIL import Image

    import renderer
    from renderer.scene import load_scene

    done = run("render", turntable, "--frames", 4, "--orbit", 90, "-o", tmp_path / "f_%02d.png",
               "--npy", tmp_path / "f_%02d.npy")
    assert done.returncode == 0, done.stderr
    scene = load_scene(turntable)
    for i in range(4):
        expected = renderer.render(scene.at_frame(i, 4, 90.0))
        assert np.array_equal(np.load(tmp_path / f"f_{i:02d}.npy"), expected), i
        assert np.array_equal(np.asarray(Image.open(tmp_path / f"f_{i:02d}.png")), expected), i


def test_png_writer_round_trips_every_layout(tmp_path):
    """The project's PNG encoder ("Up"-filtered rows, zlib) against independent decoders: Pillow, pypng."""
    import png
    from PIL import Image

    from renderer.output import write_png

    rng = np.random.default_rng(7)
    for shape in ((7, 5, 4), (1, 9, 3), (6, 6, 1), (5, 3, 2), (33, 17, 4)):
        image = rng.integers(0, 256, shape, dtype=np.uint8)
        for level in (0, 1, 9):
            write_png(tmp_path / "a.png", image, level)
            assert np.array_equal(np.asarray(Image.open(tmp_path / "a.png")).reshape(shape), image), (shape, level)
    values = rng.random((9, 11, 4)).astype(np.float32) * 1.2 - 0.1
    write_png(tmp_path / "b.png", values)
    width, height, rows, info = png.Reader(bytes=(tmp_path / "b.png").read_bytes()).read()
    assert info["bitdepth"] == 16 and (width, height) == (11, 9)
    expected = np.rint(np.clip(values, 0, 1) * np.float32(65535)).astype(np.uint16)
    assert np.array_equal(np.array([np.asarray(r) for r in rows]).reshape(9, 11, 4), expected)


def test_images_read_in_place_outlive_their_frame(vulkan):
    """The color target is linear and read by the host in place (no image-to-buffer copy); the array handed
    back is the caller's own: re-rendering the frame or destroying it does not change it."""
    for samples in (1, 4):
        scene = parse_scene(SPECULAR_SCENE.format(shading="phong").replace("[camera]", f"samples = {samples}\n"
                                                                                      "[camera]"), "<test>")
        frame = vulkan.prepare(scene)
        try:
            assert frame.linear and frame.readback is None
            image = frame.submit().image
            kept = image.copy()
            assert frame.update(scene.at_frame(1, 2, 180.0))
            moved = frame.submit().image
            assert not np.array_equal(moved, kept)
        finally:
            frame.destroy()
        vulkan.render(scene.at_frame(1, 3, 90.0))  # new frames may reuse the freed memory
        assert np.array_equal(image, kept)
        assert np.array_equal(kept, vulkan.render(scene).image)


def test_a_kept_frame_is_reused_only_when_uniforms_suffice(tmp_path):
    """renderer watch's session: a scene loaded again with another material value reuses the prepared frame;
    new geometry or an edited shader file prepares anew. Every image is that of a fresh render."""
    import renderer
    from renderer.scene import load_scene

    path = tmp_path / "w.toml"
    text = SPECULAR_SCENE.replace('shading = "{shading}"', 'fragment = "flat.frag"')
    shader = tmp_path / "flat.frag"
    shader.write_text("void main() { out_color = vec4(object.diffuse.rgb, 1.0); }\n")
    with renderer.Session(keep_frame=True) as session:
        steps = [("first", text, None, True),
                 ("material", text.replace("[0.8, 0.3, 0.2]", "[0.1, 0.7, 0.2]"), None, False),
                 ("geometry", text.replace("subdivisions = 8", "subdivisions = 9"), None, True),
                 ("shader", text.replace("subdivisions = 8", "subdivisions = 9"),
                  "void main() { out_color = vec4(1.0, object.diffuse.gb, 1.0); }\n", True)]
        previous = None
        for name, scene_text, shader_text, fresh in steps:
            path.write_text(scene_text)
            if shader_text:
                shader.write_text(shader_text)
            scene = load_scene(path)
            image = session.render(scene)
            assert (session._frames[-1] is not previous) == fresh, name
            previous = session._frames[-1]
            assert np.array_equal(image, renderer.render(scene)), name


def test_a_sequence_stops_at_bad_input_and_frees_its_frames(vulkan):
    from dataclasses import replace

    from renderer.errors import InputError

    scene = parse_scene(SPECULAR_SCENE.format(shading="phong"), "<test>")
    # The same meshes, scaled beyond float32's exact clip range: Frame.update must refuse it as prepare does.
    far = replace(scene, objects=tuple(replace(o, world_from_object=np.diag([1e9, 1e9, 1.0, 1.0]))
                                       for o in scene.objects))
    seen = []
    with pytest.raises(InputError, match="clip-space"):
        for result in vulkan.sequence(iter([scene, scene.at_frame(1, 4), far, scene])):
            seen.append(result.image)
    assert len(seen) == 1 and np.array_equal(seen[0], vulkan.render(scene).image)  # and the renderer goes on


def test_copy_path_where_linear_targets_are_not_supported(vulkan, monkeypatch):
    """A device (or size) without linear color attachments renders optimal-tiled and copies: same image."""
    import renderer.vulkan.backend as backend

    for samples in (1, 4):
        scene = parse_scene(SPECULAR_SCENE.format(shading="blinn").replace("[camera]", f"samples = {samples}\n"
                                                                                      "[camera]"), "<test>")
        linear = vulkan.render(scene).image
        with monkeypatch.context() as m:
            m.setattr(backend, "linear_target_supported", lambda *args: False)
            frame = vulkan.prepare(scene)
            try:
                assert not frame.linear and frame.readback is not None
                copied = frame.submit().image
            finally:
                frame.destroy()
        assert np.array_equal(copied, linear)
