"""Render outputs beyond color (renderer/outputs.py): depth, linear depth, normals, object ids, the camera.

Analytic: a plane at a known depth (window and linear depth worked out below, exact in binary), a cube's
faces as six objects (their ids where each face's center projects). Parity: on shipped and generated
scenes (tests/scenegen.py, fixed and fresh seeds) the Vulkan outputs equal the reference's bit for bit
wherever `renderer compare` finds the stage they come from exact. Unit: only what is asked for is
allocated; the CLI's and batch's files; bad names and extensions. The docs/api.md example runs as written
and its depth and ids equal the reference's.
"""

from __future__ import annotations

import random
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import VALIDATION
from PIL import Image
from scenegen import generate
from test_robust import one_error_line, run_cli

import renderer
from renderer.equivalence import check_comparable, compare_scene
from renderer.errors import InputError
from renderer.scene import parse_scene

ROOT = Path(__file__).resolve().parent.parent
ALL = ("color", "depth", "normal", "object_id")


def _bits(a: np.ndarray) -> np.ndarray:
    return a.view(np.uint32) if a.dtype == np.float32 else a


def _mismatch(label: str, key: str, vk: np.ndarray, ref: np.ndarray) -> str:
    """Where two outputs differ: the count and the first pixels with both values (a rare failure must say
    enough to be understood from its log alone)."""
    if vk.shape != ref.shape:
        return f"{label}: {key}: shapes {vk.shape} and {ref.shape}"
    differ = _bits(vk) != _bits(ref)
    pixels = np.argwhere(differ.reshape(differ.shape[0], differ.shape[1], -1).any(axis=2))
    shown = "; ".join(f"(y {y}, x {x}) vulkan {vk[y, x].tolist()} reference {ref[y, x].tolist()}"
                      for y, x in pixels[:6])
    return f"{label}: {key}: {len(pixels)} pixel(s) differ: {shown}"


def _plane(projection: str, reversed_z: bool = False, samples: int = 1) -> renderer.SceneBuilder:
    """A plane z = -2 filling a camera at the origin looking down -z, its normal +z."""
    scene = renderer.SceneBuilder()
    scene.output(width=16, height=12, samples=samples)
    if projection == "perspective":
        scene.camera(projection="perspective", eye=[0, 0, 0], target=[0, 0, -1], fov_y=60, near=1, far=3)
    else:
        scene.camera(projection="orthographic", eye=[0, 0, 0], target=[0, 0, -1], left=-1, right=1, bottom=-1,
                     top=1, near=1, far=5)
    scene.settings(reversed_z=reversed_z)
    scene.light(type="directional", direction=[0, 0, -1])
    scene.object(name="wall", vertices=[[-9, -9, -2], [9, -9, -2], [9, 9, -2], [-9, 9, -2]],
                 normals=[[0, 0, 1]] * 4, indices=[0, 1, 2, 0, 2, 3], shading="phong")
    return scene


# Worked out on paper. Perspective, near 1, far 3: clip z = -far/(far-near) z - far near/(far-near) =
# -1.5 z - 1.5, w = -z; at z = -2: 1.5 / 2 = 0.75. Orthographic, near 1, far 5: depth = (-z - near) /
# (far - near) = 1/4. Reversed Z: 1 - depth. Every step is exact in float32; linear depth is 2 either way.
PLANE_DEPTHS = [("perspective", False, 0.75), ("perspective", True, 0.25), ("orthographic", False, 0.25),
                ("orthographic", True, 0.75)]


@pytest.mark.analytic
@pytest.mark.parametrize("backend", ["vulkan", "reference"])
@pytest.mark.parametrize("samples", [1, 4])
@pytest.mark.parametrize(("projection", "reversed_z", "window"), PLANE_DEPTHS)
def test_a_plane_at_a_known_depth(backend, samples, projection, reversed_z, window):
    out = renderer.render(_plane(projection, reversed_z, samples), backend=backend, validation=VALIDATION,
                          outputs=ALL)
    assert out["depth"].shape == (12, 16) and out["depth"].dtype == np.float32
    assert np.all(out["depth"] == np.float32(window))
    assert np.all(out["linear_depth"] == np.float32(2.0))
    assert np.all(out["object_id"] == 1) and out["object_names"] == {1: "wall"}
    assert out["normal"].shape == (12, 16, 3) and np.all(out["normal"] == np.float32([0, 0, 1]))
    assert out["color"].shape == (12, 16, 4)
    assert np.array_equal(out["viewport"], [0, 0, 16, 12, 0, 1])
    # The matrices are those the frame used: the plane's corner lands at the depth above.
    clip = out["clip_from_world"] @ [1.0, 1.0, -2.0, 1.0]
    assert clip[2] / clip[3] == pytest.approx(window, abs=1e-12)
    assert np.array_equal(out["clip_from_world"], out["clip_from_view"] @ out["view_from_world"])


FACES = {"+x": (0, 1), "-x": (0, -1), "+y": (1, 1), "-y": (1, -1), "+z": (2, 1), "-z": (2, -1)}


def _cube_of_faces(eye) -> renderer.SceneBuilder:
    """A unit cube whose six faces are six objects, named by their outward normal, counter-clockwise."""
    scene = renderer.SceneBuilder()
    scene.output(width=64, height=64)
    scene.camera(projection="perspective", eye=list(eye), target=[0, 0, 0], fov_y=50, near=0.5, far=20)
    for name, (axis, sign) in FACES.items():
        u, v = [a for a in range(3) if a != axis]
        corners = []
        for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            p = [0.0, 0.0, 0.0]
            p[axis], p[u], p[v] = sign, du, dv
            corners.append(p)
        if sign * np.linalg.det(np.eye(3)[[axis, u, v]]) < 0:
            corners.reverse()
        scene.object(name=name, vertices=corners, indices=[0, 1, 2, 0, 2, 3], shading="unlit")
    return scene


@pytest.mark.analytic
@pytest.mark.parametrize("backend", ["vulkan", "reference"])
def test_a_cubes_faces_ids_where_their_centers_project(backend):
    eye = np.array([3.0, 2.5, 4.0])
    out = renderer.render(_cube_of_faces(eye), backend=backend, validation=VALIDATION, outputs="object_id")
    ids, names = out["object_id"], out["object_names"]
    assert names == {i + 1: name for i, name in enumerate(FACES)}
    visible = {name for name, (axis, sign) in FACES.items() if sign * eye[axis] > 1}  # the eye is outside it
    assert visible == {"+x", "+y", "+z"}
    for i, (name, (axis, sign)) in enumerate(FACES.items()):
        if name not in visible:
            assert not np.any(ids == i + 1), name
            continue
        center = np.zeros(4)
        center[axis], center[3] = sign, 1.0
        clip = out["clip_from_world"] @ center
        x, y = (clip[:2] / clip[3] + 1) / 2 * 64  # Vulkan clip space: y down, so row = y
        assert ids[int(y), int(x)] == i + 1, name
    assert set(np.unique(ids)) == {0} | {i + 1 for i, name in enumerate(FACES) if name in visible}


def _outputs_both(scene, names=ALL):
    vk = renderer.render(scene, validation=VALIDATION, outputs=names)
    ref = renderer.render(scene, backend="reference", outputs=names)
    return vk, ref


def _assert_exact_where_compare_is(scene, vk: dict, ref: dict, label: str):
    """Each output equal bit for bit, unless compare finds a difference in its stage (then that stage's
    differences must all be explained: a computed budget, never a category)."""
    comparison = compare_scene(scene)
    stage_of = {"depth": "depth", "linear_depth": "depth", "object_id": "coverage", "normal": "varyings",
                "color": "color"}
    for key, stage in stage_of.items():
        if key not in vk:
            continue
        result = comparison.stages[stage]
        if result.mismatches == 0:
            assert np.array_equal(_bits(vk[key]), _bits(ref[key])), _mismatch(label, key, vk[key], ref[key])
        else:
            assert result.count("unknown") == 0, f"{label}: {stage}: {result.as_dict()}"
    assert vk["object_names"] == ref["object_names"]
    for key in ("clip_from_world", "view_from_world", "clip_from_view", "viewport"):
        assert np.array_equal(vk[key], ref[key]), f"{label}: {key}"


SHIPPED = ["teapot.toml", "cubes_perspective.toml", "cubes_orthographic.toml", "shading_models.toml",
           "custom_shaders.toml", "lines_points.toml", "near_plane.toml"]


@pytest.mark.parity
@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize("samples", [1, 4])
def test_outputs_of_the_shipped_scenes_equal_the_references(name, samples):
    from renderer.scene import load_scene

    loaded = load_scene(ROOT / "scenes" / name, {"output.width": 80, "output.height": 60, "output.samples": samples})
    names = ALL if loaded.render.depth_test else ("color", "normal", "object_id")
    vk, ref = _outputs_both(loaded, names)
    _assert_exact_where_compare_is(loaded, vk, ref, name)


FIXED = [3, 11, 27, 42, 64, 99]


def _generated(seed: int, directory: Path):
    text = generate(seed, directory)
    scene = parse_scene(text, str(directory / f"seed-{seed}.toml"), base_dir=directory)
    try:
        check_comparable(scene)
    except InputError:
        return None
    if scene.output.width * scene.output.height > 256 * 256:
        return None
    return scene


@pytest.mark.parity
def test_outputs_of_generated_scenes_equal_the_references(tmp_path):
    fresh = random.Random()
    seeds, judged = FIXED + [fresh.randrange(10**6, 10**9) for _ in range(3)], 0
    for seed in seeds:
        scene = _generated(seed, tmp_path)
        while scene is None:  # a scene compare cannot judge, or a large one: the next seed instead
            seed += 1
            scene = _generated(seed, tmp_path)
        names = ALL if scene.render.depth_test else ("color", "normal", "object_id")
        vk, ref = _outputs_both(scene, names)
        try:
            _assert_exact_where_compare_is(scene, vk, ref, f"seed {seed}")
        except AssertionError:  # keep the scene: the generator's text, to rerun it alone
            results = ROOT / "tests" / "results"
            results.mkdir(exist_ok=True)
            (results / f"outputs-seed-{seed}.toml").write_text(generate(seed, tmp_path))
            raise
        judged += 1
    assert judged == len(seeds)


def _ball_filling_the_frame() -> renderer.SceneBuilder:
    """rgba8 at 1x without the depth test, a sphere larger than the frame: the frame llvmpipe's linear path
    takes from 25.0 on (no x/y clipping), were it not for the outputs' attachments."""
    scene = renderer.SceneBuilder()
    scene.output(width=48, height=40, format="rgba8", samples=1)
    scene.camera(projection="perspective", eye=[0.3, 0.2, 1.6], target=[0, 0, 0], fov_y=50, near=0.1, far=10)
    scene.settings(depth_test=False)
    scene.light(type="point", position=[2, 3, 4])
    scene.object(name="ball", mesh="sphere", subdivisions=6, shading="phong")
    return scene


@pytest.mark.parity
def test_outputs_without_the_depth_test_are_clipped_as_the_vulkan_frame_is():
    """The ids' and normals' attachments keep llvmpipe off its linear path, and so does the plain frame's
    guard depth attachment: every frame's triangles are clipped in x/y, as the reference's are."""
    import reference
    from reference import rules
    from renderer.scene.prepared import prepare_scene

    scene = _ball_filling_the_frame()
    vk, ref = _outputs_both(scene, ("color", "normal", "object_id"))
    assert np.array_equal(_bits(vk["normal"]), _bits(ref["normal"])), _mismatch("ball", "normal", vk["normal"],
                                                                                ref["normal"])
    assert np.array_equal(vk["color"], ref["color"]) and np.array_equal(vk["object_id"], ref["object_id"])
    assert np.array_equal(renderer.render(scene, validation=VALIDATION), renderer.render(scene, backend="reference"))
    # The scene tells the two paths apart: under 25.0's rules, linear (no x/y clip) and clipped normals differ.
    normals = []
    for linear_path in (True, False):
        with rules.using(rules.MESA_25_0, linear_path=linear_path):
            stages = reference.render_stages(prepare_scene(scene.build()), "fp32", keep=True)
        normals.append(stages.varyings["world_normal"].view(np.uint32))
    assert np.count_nonzero((normals[0] != normals[1]).any(axis=-1)) > 100


@pytest.mark.unit
@pytest.mark.parametrize("samples", [1, 4])
def test_only_what_is_asked_for_is_allocated_and_compiled(vulkan, samples):
    scene = _plane("perspective", samples=samples).build()
    for kwargs, depth, attachments in (
            ({}, False, []), ({"keep_depth": True}, True, []), ({"outputs": ("object_id",)}, False, ["object_id"]),
            ({"outputs": ("normal",)}, False, ["world_normal"]),
            ({"keep_depth": True, "outputs": ("object_id", "normal")}, True, ["object_id", "world_normal"])):
        frame = vulkan.prepare(scene, **kwargs)
        try:
            assert hasattr(frame, "depth_readback") == depth, kwargs
            assert [c.name for c, *_ in frame.captures] == attachments and not frame.key.capture, kwargs
            defines = frame.key.pipelines[0].program.defines()
            wanted = {f"OUTPUT_{n.upper()}": str(i) for i, n in enumerate(kwargs.get("outputs", ()), 1)}
            assert {k: v for k, v in defines.items() if k.startswith("OUTPUT_")} == wanted, kwargs
            assert "CAPTURE" not in defines
            frame.submit()
            if depth:
                assert np.all(frame.read_depth() == np.float32(0.75))
            written = frame.read_attachments()
            if "object_id" in written:
                assert np.all(written["object_id"] == 1)
            if "world_normal" in written:
                assert np.all(written["world_normal"] == np.float32([0, 0, 1]))
        finally:
            frame.destroy()


@pytest.mark.unit
def test_outputs_agree_however_they_are_asked_for():
    """Depth alone (the lean frame) equals depth from the capture frame; color equals the plain render."""
    scene = _plane("perspective", samples=4)
    alone = renderer.render(scene, validation=VALIDATION, outputs="depth")
    together = renderer.render(scene, validation=VALIDATION, outputs=ALL)
    assert set(alone) == {"depth", "linear_depth", "clip_from_world", "view_from_world", "clip_from_view",
                          "viewport"}
    assert np.array_equal(alone["depth"], together["depth"])
    assert np.array_equal(together["color"], renderer.render(scene, validation=VALIDATION))
    with renderer.Session(validation=VALIDATION) as session:
        frames = list(session.frames("scenes/wobble.toml", 3, orbit=30, outputs=("color", "object_id"),
                                     width=40, height=30))
        plain = list(session.frames("scenes/wobble.toml", 3, orbit=30, width=40, height=30))
    assert all(np.array_equal(f["color"], p) for f, p in zip(frames, plain, strict=True))


@pytest.mark.unit
@pytest.mark.parametrize(("outputs", "message", "kind"), [
    (("color", "dpeth"), "outputs: 'dpeth' is not one of color, depth, normal, object_id (did you mean 'depth'?)",
     ValueError),
    ((), "outputs: names no output", ValueError),
    (3, "outputs: must be a tuple of output names", TypeError),
    ((1,), "outputs: an output name is a string", TypeError),
])
def test_bad_outputs_are_errors_at_the_callers_line(outputs, message, kind):
    with pytest.raises(kind) as caught:
        renderer.render(_plane("perspective"), outputs=outputs)
    assert isinstance(caught.value, InputError)
    assert Path(caught.value.file).resolve() == Path(__file__).resolve() and message in str(caught.value)


@pytest.mark.unit
def test_any_choice_of_outputs_gives_exactly_its_keys():
    """Over random selections (any order, repeats, a lone name) and random misspellings, fresh each run."""
    from renderer.outputs import check_outputs

    rng = random.Random()
    seed = rng.randrange(10**9)
    rng = random.Random(seed)
    keys = {"color": {"color"}, "depth": {"depth", "linear_depth"}, "normal": {"normal"},
            "object_id": {"object_id", "object_names"}}
    camera = {"clip_from_world", "view_from_world", "clip_from_view", "viewport"}
    scene = _plane("orthographic").build()
    with renderer.Session(validation=VALIDATION) as session:
        for _ in range(6):
            chosen = [rng.choice(ALL) for _ in range(rng.randint(1, 6))]
            asked = chosen[0] if len(chosen) == 1 and rng.random() < 0.5 else tuple(chosen)
            out = session.render(scene, outputs=asked)
            assert set(out) == camera.union(*(keys[n] for n in chosen)), (seed, asked)
    for _ in range(200):
        name = rng.choice(ALL)
        i = rng.randrange(len(name))
        wrong = name[:i] + rng.choice("abcdefghijklmnopqrstuvwxyz_") + name[i + 1:]
        if wrong in ALL:
            continue
        with pytest.raises(InputError, match=f"outputs: '{wrong}' is not one of") as caught:
            check_outputs([name, wrong], (None, None))
        assert isinstance(caught.value, ValueError), (seed, wrong)


@pytest.mark.unit
def test_depth_without_the_depth_test_is_refused():
    scene = _plane("perspective").settings(depth_test=False)
    with pytest.raises(InputError, match="outputs: the depth output needs render.depth_test = true"):
        renderer.render(scene, outputs="depth")
    assert set(renderer.render(scene, validation=VALIDATION, outputs="object_id")) >= {"object_id"}


@pytest.mark.unit
def test_cli_writes_each_output_file(tmp_path, capsys):
    scene = ROOT / "scenes" / "cubes_perspective.toml"
    files = {"-o": "c.png", "--depth": "d.npy", "--linear-depth": "l.npy", "--normals": "n.npy", "--ids": "i.png"}
    args = [a for option, name in files.items() for a in (option, tmp_path / name)]
    code, _, err = run_cli(capsys, "render", scene, "--width", 48, "--height", 36, *args)
    assert code == 0, err
    expected = renderer.render(scene, backend="reference", outputs=ALL, width=48, height=36)
    assert np.array_equal(np.load(tmp_path / "d.npy").view(np.uint32), expected["depth"].view(np.uint32))
    assert np.array_equal(np.load(tmp_path / "l.npy"), expected["linear_depth"])
    assert np.array_equal(np.load(tmp_path / "n.npy"), expected["normal"])
    ids = Image.open(tmp_path / "i.png")
    assert ids.mode.startswith("I") and np.array_equal(np.array(ids), expected["object_id"])
    assert np.array_equal(np.array(Image.open(tmp_path / "c.png")), expected["color"])
    code, out, err = run_cli(capsys, "render", scene, "--width", 48, "--height", 36, "--ids", tmp_path / "i.npy",
                             "--explain")
    assert code == 0 and np.array_equal(np.load(tmp_path / "i.npy"), expected["object_id"])
    assert "outputs: object_id (an attachment each, beside the color)" in out.splitlines()


@pytest.mark.unit
def test_the_non_finite_count_is_of_pixels_with_any_non_finite_channel(capsys):
    """reliability.md: a float image's NaN or Inf pixels are counted and warned about (`--strict`: an error,
    exit 1); a pixel counts once whichever and however many of its channels are not finite. Over generated
    images with NaN, +Inf and -Inf put in random channels of random pixels."""
    from renderer.errors import RenderError
    from renderer.output import check_finite

    seed = random.getrandbits(32)
    rng = np.random.default_rng(seed)
    for _ in range(40):
        h, w = (int(n) for n in rng.integers(1, 9, 2))
        image = rng.random((h, w, 4)).astype(rng.choice([np.float16, np.float32]))
        hits = rng.random((h, w, 4)) < rng.choice([0.0, 0.05, 0.3])
        image[hits] = rng.choice([np.nan, np.inf, -np.inf], int(hits.sum()))
        count = int(hits.any(axis=-1).sum())
        frame = None if rng.random() < 0.5 else int(rng.integers(0, 100))
        assert check_finite(image, frame=frame) == count, seed
        where = "" if frame is None else f"frame {frame}: "
        said = f"{where}{count:,} {'pixel is' if count == 1 else 'pixels are'} NaN or Inf"
        assert capsys.readouterr().err == (f"warning: {said} (the PNG writes them as 0)\n" if count else ""), seed
        if count:
            with pytest.raises(RenderError) as raised:
                check_finite(image, strict=True, frame=frame)
            written = ("nothing was written" if not frame else "frame 0 was written, none after it" if frame == 1
                       else f"frames 0-{frame - 1} were written, none after them")  # a sequence's earlier frames
            assert str(raised.value) == f"{said} (--strict); {written}" and raised.value.exit_code == 1
        else:
            assert check_finite(image, strict=True, frame=frame) == 0
    assert check_finite(np.zeros((2, 2, 4), np.uint8), strict=True) == 0 and capsys.readouterr().err == ""


@pytest.mark.analytic
def test_every_png_the_cli_writes_is_encoded_at_the_png_level(tmp_path, capsys):
    """cli.md: `--png-level N`, zlib level 0-9 of the PNGs, default 1: the image of one frame, each frame of a
    sequence, the ids' PNG and the edge mask are the bytes the encoder gives at that level (levels 0 and 9 both
    differ from the default's bytes)."""
    from renderer.output import DEFAULT_PNG_LEVEL, encode_png

    scene = ROOT / "scenes" / "cubes_perspective.toml"
    size = ["--width", 20, "--height", 15]
    for level in (None, 0, 9):
        folder = tmp_path / f"level{level}"
        folder.mkdir()
        chosen = [] if level is None else ["--png-level", level]
        expected_level = DEFAULT_PNG_LEVEL if level is None else level
        code, _, err = run_cli(capsys, "render", scene, *size, *chosen, "-o", folder / "c.png", "--npy",
                               folder / "c.npy", "--ids", folder / "i.png", "--edges", folder / "e.png")
        assert code == 0, err
        code, _, err = run_cli(capsys, "render", scene, *size, *chosen, "--frames", 3, "--orbit", 90, "-o",
                               folder / "f_%d.png", "--npy", folder / "f_%d.npy")
        assert code == 0, err
        written = {"c": np.load(folder / "c.npy"), **{f"f_{i}": np.load(folder / f"f_{i}.npy") for i in range(3)},
                   "i": np.array(Image.open(folder / "i.png")).astype(np.uint16)[..., None],
                   "e": np.array(Image.open(folder / "e.png"))}
        for name, levels in written.items():
            assert (folder / f"{name}.png").read_bytes() == encode_png(levels, expected_level), (level, name)
            if expected_level != DEFAULT_PNG_LEVEL:
                assert (folder / f"{name}.png").read_bytes() != encode_png(levels, DEFAULT_PNG_LEVEL), (level, name)


@pytest.mark.unit
@pytest.mark.parametrize(("args", "message"), [
    (["--depth", "D.png"], "error: --depth {dir}/D.png: the file name must end in .npy"),
    (["--normals", "N.txt"], "error: --normals {dir}/N.txt: the file name must end in .npy"),
    (["--ids", "I.jpg"], "error: --ids {dir}/I.jpg: the file name must end in .png (16-bit grey) or .npy"),
    (["--ids", "I%d.png", "--frames", "2", "-o", "f%d.png"],
     "error: command line: --ids applies to a single frame, not a sequence"),
    (["--depth", "D.npy", "--set", "render.depth_test=false", "-o", "c.png"],
     "error: {scene}: --depth: the depth output needs render.depth_test = true"),
])
def test_cli_output_errors_are_one_line_exit_2_and_nothing_written(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    scene = ROOT / "scenes" / "cubes_perspective.toml"
    args = [str(tmp_path / a) if re.search(r"\.(png|npy|txt|jpg)$", a) else a for a in args]
    code, _, err = run_cli(capsys, "render", scene, "--width", 32, "--height", 24, *args)
    assert code == 2
    assert one_error_line(err).startswith(message.format(dir=tmp_path, scene=scene))
    assert list(tmp_path.iterdir()) == []


@pytest.mark.unit
def test_batch_jobs_keep_their_outputs(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(f'[[jobs]]\nscene = "{ROOT / "scenes" / "cubes_perspective.toml"}"\nname = "cubes"\n'
                    'set = { "output.width" = 40, "output.height" = 30 }\noutputs = ["object_id", "depth"]\n')
    code, _, err = run_cli(capsys, "batch", spec, "-o", tmp_path / "out", "--workers", 1)
    assert code == 0, err
    out = tmp_path / "out"
    expected = renderer.render(ROOT / "scenes" / "cubes_perspective.toml", backend="reference",
                               outputs=("depth", "object_id"), width=40, height=30)
    assert np.array_equal(np.load(out / "cubes.depth.npy"), expected["depth"])
    assert np.array_equal(np.load(out / "cubes.linear_depth.npy"), expected["linear_depth"])
    assert np.array_equal(np.array(Image.open(out / "cubes.object_id.png")), expected["object_id"])
    import json

    record = json.loads((out / "batch.json").read_text())["jobs"][0]
    assert sorted(record["outputs"]) == ["depth", "linear_depth", "object_id"]
    spec.write_text(spec.read_text().replace('"depth"]', '"dpeth"]'))
    code, _, err = run_cli(capsys, "batch", spec, "-o", tmp_path / "out2")
    assert code == 2
    assert one_error_line(err) == (f"error: {spec}:5: jobs[0].outputs[1]: 'dpeth' is not one of depth, normal, "
                                   "object_id (did you mean 'depth'?)")
    assert not (tmp_path / "out2").exists()


def _example() -> str:
    """The pyrender-style example of docs/api.md, as written there."""
    text = (ROOT / "docs" / "api.md").read_text()
    section = text.split("## Depth, normals and object ids", 1)[1]
    return section.split("```python\n", 1)[1].split("```", 1)[0]


@pytest.mark.parity
def test_the_api_docs_example_runs_as_written_and_matches_the_reference(monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    namespace: dict = {"__name__": "docs_example"}
    exec(compile(_example(), "docs/api.md", "exec"), namespace)  # noqa: S102 -- the documented code, as is
    printed = capsys.readouterr().out.splitlines()
    assert printed == ["(72, 96, 4) float32 uint16", "{1: 'ball', 2: 'floor'}", "3.33"]
    frames, scene, eye = namespace["frames"], namespace["scene"], namespace["eye"]
    assert len(frames) == 30
    for frame, out in enumerate(frames):
        ref = renderer.render(scene, backend="reference", outputs=("depth", "object_id"),
                              overrides={"camera.eye": eye(frame)})
        assert np.array_equal(out["depth"].view(np.uint32), ref["depth"].view(np.uint32)), frame
        assert np.array_equal(out["object_id"], ref["object_id"]), frame
    assert len({out["object_id"].tobytes() for out in frames}) > 1  # the camera moved


def _fans(rng: np.random.Generator) -> renderer.SceneBuilder:
    """Triangle fans of 4 to 7 vertices (most of 4) around the origin, drawn plain and through an index buffer, some
    mirrored (clockwise on screen): the shape seed 550866236 met."""
    scene = renderer.SceneBuilder()
    scene.output(width=64, height=56)
    scene.camera(projection="perspective", eye=[2.4, 0.3, 3.0], target=[0, 0, 0], fov_y=59, near=0.8, far=32)
    scene.light(type="directional", direction=[-0.1, -0.1, -0.95])
    for count in (4, 4, 4, 5, 6, 7):  # four vertices: the count 26.1 reorders
        for indexed in (False, True):
            angles = np.sort(rng.uniform(0.0, 2.6, count - 1)) + rng.uniform(0, 6.3)
            rim = np.stack([np.cos(angles), np.sin(angles), rng.uniform(-0.4, 0.4, count - 1)], axis=-1)
            vertices = np.vstack([rng.uniform(-0.2, 0.2, 3), rim * rng.uniform(0.8, 1.6)])
            keys = {"vertices": vertices.round(4).tolist(), "topology": "triangle_fan", "shading": "unlit",
                    "normals": rng.uniform(-1, 1, (count, 3)).round(4).tolist(),
                    "transform": [{"translate": rng.uniform(-0.8, 0.8, 3).round(3).tolist()},
                                  {"scale": [1.0, 1.0, float(rng.choice([-1.0, 1.0]))]}]}
            if indexed:  # the same fan through indices (reversed storage, so the indices are not 0..n-1)
                keys["vertices"], keys["normals"] = keys["vertices"][::-1], keys["normals"][::-1]
                keys["indices"] = list(range(count - 1, -1, -1))
            scene.object(**keys)
    return scene


@pytest.mark.parity
def test_triangle_fans_are_drawn_in_the_specs_triangle_order():
    """lavapipe 26.1 draws a four-vertex fan as (0, i+1, i+2) when no geometry shader runs (the capture
    frame has one and draws the spec's (i+1, i+2, 0)): 1-ulp depths and varyings the reference and compare
    never saw. The backend draws every fan as the list of its spec-order triangles, so each frame - plain,
    with outputs, captured - rasterizes what the reference does, on every driver. Fresh fans each run."""
    first = random.randrange(2**32)
    for seed in (first, first + 1):  # two frames of fans: the old order showed in 5 of 6 single frames
        scene = _fans(np.random.default_rng(seed)).build()
        vk, ref = _outputs_both(scene, ("color", "depth", "normal", "object_id"))
        assert np.count_nonzero(vk["object_id"]) > 300, f"seed {seed}: the fans are in view"
        _assert_exact_where_compare_is(scene, vk, ref, f"fans, seed {seed}")
        for key in ("depth", "normal"):
            assert np.array_equal(_bits(vk[key]), _bits(ref[key])), _mismatch(f"seed {seed}", key, vk[key],
                                                                               ref[key])
        plain = renderer.render(scene, validation=VALIDATION)
        assert np.array_equal(plain, vk["color"]), f"seed {seed}: plain frame"


@pytest.mark.unit
def test_fans_and_strips_are_recorded_as_their_spec_order_lists():
    from renderer.scene.geometry import DrawGeometry
    from renderer.vulkan.backend import drawn_indices

    positions = np.zeros((5, 3), np.float32)
    plain = DrawGeometry(positions, None, None, None, "triangle_fan")
    assert drawn_indices(plain).tolist() == [1, 2, 0, 2, 3, 0, 3, 4, 0]
    assert drawn_indices(plain).dtype == np.uint32
    indexed = DrawGeometry(positions, None, None, np.array([4, 3, 2, 1], np.uint32), "triangle_fan")
    assert drawn_indices(indexed).tolist() == [3, 2, 4, 2, 1, 4]
    strip = DrawGeometry(positions, None, None, np.array([4, 0, 1, 2], np.uint32), "triangle_strip")
    assert drawn_indices(strip).tolist() == [4, 0, 1, 0, 2, 1]  # (i, i+1, i+2), then (i, i+2, i+1)
    assert drawn_indices(DrawGeometry(positions, None, None, None, "triangle_strip")).tolist() == [
        0, 1, 2, 1, 3, 2, 2, 3, 4]
    lines = DrawGeometry(positions, None, None, np.array([0, 1, 2, 3], np.uint32), "line_strip")
    assert drawn_indices(lines) is lines.indices
    assert drawn_indices(DrawGeometry(positions, None, None, None, "triangle_list")) is None
