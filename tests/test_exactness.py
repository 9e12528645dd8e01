"""Generated scenes judged by renderer compare: the reference exact on the scene space (tier: parity).

Three parts:
- the generator (tests/scenegen.py) gives valid scenes, the same text for the same seed, over fresh
  seeds too (a scene it makes that does not load is the generator's bug);
- a fixed set of generated scenes, seeds 0 .. FIXED_COUNT-1, each judged equivalent by compare on the
  driver under test; a seed whose scene is in the regression set is judged there instead. A failure
  writes the scene (and compare's report) under tests/results/exactness/, ready for tests/data/exactness/;
- the regression set tests/data/exactness/*.toml: every scene that ever failed (the generated ones as
  seed-N.toml, shrunk ones by `benchmarks/exactness.py --minimize` as CLASS.toml), each judged
  equivalent. A scene that fails now because of a known reference class is listed in FAILING_NOW with
  the generations it fails on and the class: it runs as xfail(strict), so it fails the suite the day it
  starts passing, and its entry is then removed.

Fresh seeds for equivalence are benchmarks/exactness.py's job (the failures it finds come here).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from runseed import fresh_seeds
from scenegen import generate, generate_textured, generate_transparent

from renderer.equivalence import compare_scene
from renderer.scene import load_scene, parse_scene
from renderer.scene.prepared import prepare_scene

pytestmark = pytest.mark.parity  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data" / "exactness"
RESULTS = ROOT / "tests" / "results" / "exactness"
FIXED_COUNT = 300
REGRESSIONS = sorted(DATA.glob("*.toml"))


def _name(seed: int) -> str:
    return f"seed-{seed:06d}.toml"


# Regression scenes that fail now because of a known class the reference does not reproduce yet, as
# {file name: {generation: class}} (e.g. {"seed-000032.toml": {"mesa-25.0": "depth of lines: ..."}}): they run
# as xfail(strict) on that generation, so each fails the suite when its class is fixed; then remove it here.
FAILING_NOW: dict[str, dict[str, str]] = {}


FIXED_SEEDS = [seed for seed in range(FIXED_COUNT) if not (DATA / _name(seed)).exists()]


@pytest.mark.unit
def test_the_generator_gives_valid_scenes_the_same_for_the_same_seed(tmp_path):
    fresh = fresh_seeds("generator", 20, 10**6, 10**9)
    for seed in list(range(0, 1000, 10)) + fresh:
        text = generate(seed, tmp_path)
        assert generate(seed, tmp_path) == text, seed
        parse_scene(text, str(tmp_path / _name(seed)), base_dir=tmp_path)  # an InputError names the seed's file


@pytest.mark.unit
def test_the_generator_covers_the_scene_format(tmp_path):
    """Over the fixed seeds every kind the format allows appears (so the fixed set judges all of it)."""
    seen: set = set()
    for seed in range(FIXED_COUNT):
        scene = parse_scene(generate(seed, tmp_path), "<gen>", base_dir=tmp_path)
        out, camera, render = scene.output, scene.camera, scene.render
        seen |= {("format", out.format), ("samples", out.samples), ("projection", camera.projection),
                 ("cull", render.cull), ("depth_test", render.depth_test), ("reversed_z", render.reversed_z),
                 ("camera_relative", render.camera_relative), ("lights", min(len(scene.lights), 4))}
        seen |= {("light", light.type, light.attenuation) for light in scene.lights}
        seen |= {("tiny", out.width * out.height == 1), ("large", max(out.width, out.height) > 1024)}
        for obj in scene.objects:
            seen |= {("shading", obj.shading), ("topology", obj.mesh.topology),
                     ("mirrored", bool(np.linalg.det(obj.world_from_object[:3, :3]) < 0)),
                     ("specular", obj.material.has_specular), ("shininess0", obj.material.shininess == 0),
                     ("custom", obj.shader is not None and obj.shader.vertex is not None,
                      obj.shader is not None and obj.shader.fragment is not None)}
        models = {obj.shading for obj in scene.objects}
        seen.add(("mixed models", len(models) >= 3))
        draws = prepare_scene(scene).key.draws
        seen |= {("auto culls", d.cull) for d in draws if render.cull == "auto"} | {("skipped", bool(d.skipped))
                                                                                   for d in draws}
    wanted = {("format", f) for f in ("rgba8", "rgba16f", "rgba32f")} | {("samples", 1), ("samples", 4)}
    wanted |= {("projection", p) for p in ("perspective", "orthographic", "screen")}
    wanted |= {("cull", c) for c in ("none", "back", "front", "auto")} | {("auto culls", c) for c in ("none", "back",
                                                                                                   "front")}
    wanted |= {("skipped", True), ("skipped", False)} | {("depth_test", False), ("reversed_z", True),
                                                                  ("camera_relative", True)}
    wanted |= {("lights", n) for n in range(5)} | {("light", "point", "inverse_square"), ("light", "point", "none"),
                                                   ("light", "directional", "none")}
    wanted |= {("tiny", True), ("large", True), ("mirrored", True), ("specular", True), ("specular", False),
               ("shininess0", True), ("mixed models", True)}
    wanted |= {("shading", s) for s in ("phong", "blinn", "gouraud", "flat", "unlit")}
    wanted |= {("topology", t) for t in ("triangle_list", "triangle_strip", "triangle_fan", "line_list",
                                         "line_strip", "point_list")}
    wanted |= {("custom", True, False), ("custom", False, True), ("custom", True, True)}
    assert wanted <= seen, sorted(wanted - seen)


def _judge(vulkan, scene, name: str, header: str, text: str):
    result = compare_scene(scene, vulkan)
    if not result.equivalent:
        RESULTS.mkdir(parents=True, exist_ok=True)
        (RESULTS / name).write_text(header + text, encoding="utf-8")
        report = json.dumps(result.report(), default=lambda v: v.tolist() if hasattr(v, "tolist") else str(v))
        (RESULTS / name).with_suffix(".json").write_text(report, encoding="utf-8")
    assert result.equivalent, f"{name} (kept in {RESULTS}):\n{result.table()}"


@pytest.mark.parametrize("seed", FIXED_SEEDS)
def test_a_generated_scene_is_equivalent(vulkan, seed):
    # Written for the regression folder, so that the kept file can be moved there as it is.
    text = generate(seed, DATA)
    scene = parse_scene(text, str(DATA / _name(seed)), base_dir=DATA)
    _judge(vulkan, scene, _name(seed), f"# tests/scenegen.py seed {seed}\n", text)


@pytest.mark.parametrize("path", REGRESSIONS, ids=[p.stem for p in REGRESSIONS])
def test_a_scene_that_once_failed_is_equivalent(vulkan, request, path):
    from reference import rules

    known = FAILING_NOW.get(path.name, {}).get(rules.for_renderer(vulkan).name)
    if known is not None:
        request.applymarker(pytest.mark.xfail(strict=True, reason=known))
    _judge(vulkan, load_scene(path), path.name, "", path.read_text(encoding="utf-8"))


@pytest.mark.unit
def test_the_transparent_generator_gives_valid_scenes_with_transparent_objects(tmp_path):
    """Fresh seeds too; most scenes have several transparent objects, alpha and add, at 1x and 4x."""
    fresh = fresh_seeds("transparent generator", 20, 10**6, 10**9)
    seen, with_transparent = set(), 0
    for seed in list(range(0, 200, 10)) + fresh:
        text = generate_transparent(seed, tmp_path)
        assert generate_transparent(seed, tmp_path) == text, seed
        scene = parse_scene(text, str(tmp_path / f"transparent-{seed}.toml"), base_dir=tmp_path)
        transparent = [o for o in scene.objects if o.material.transparent]
        with_transparent += bool(transparent)
        seen |= {("blend", o.material.blend) for o in transparent} | {("samples", scene.output.samples)}
        seen |= {("several", len(transparent) > 1), ("mapped", any(o.material.diffuse_map for o in transparent))}
    assert with_transparent >= 0.8 * (20 + len(fresh)), with_transparent
    assert {("blend", "alpha"), ("blend", "add"), ("samples", 1), ("samples", 4), ("several", True),
            ("mapped", True)} <= seen, seen


FIXED_TRANSPARENT_SEEDS = (0, 1, 3, 6, 10)


@pytest.mark.parametrize("seed", list(FIXED_TRANSPARENT_SEEDS) + fresh_seeds("transparent", 3, 10**6, 10**7))
def test_a_generated_transparent_scene_is_equivalent(vulkan, seed):
    """Fixed seeds and fresh ones (their number is in the test id: rerun one with -k)."""
    text = generate_transparent(seed, DATA)
    name = f"transparent-{seed:06d}.toml"
    _judge(vulkan, parse_scene(text, str(DATA / name), base_dir=DATA), name,
           f"# tests/scenegen.py generate_transparent seed {seed}\n", text)


@pytest.mark.parametrize("seed", [30105, 30489] + fresh_seeds("plain frame", 4, 10**6, 10**9))
def test_the_image_render_writes_is_the_one_compare_judges(vulkan, seed):
    """A generated transparent scene made rgba8, one sample and without depth test (the frames llvmpipe
    would draw on its linear path, where compare's capture variant never goes): the plain frame's image
    equals the capture variant's, bit for bit, so compare's verdict holds for what `renderer render` writes.
    Seeds 30105 and 30489 differ there when the frame is drawn on the linear path (Mesa 25.0: 2 and 3 pixels,
    one of them by 87 levels)."""
    text = generate_transparent(seed, DATA)
    scene = parse_scene(text, str(DATA / f"plain-{seed}.toml"), base_dir=DATA,
                        overrides={"output.format": "rgba8", "output.samples": 1, "render.depth_test": False,
                                   "render.reversed_z": False})
    _assert_plain_frame_is_the_captured_one(vulkan, scene, f"seed {seed}")


@pytest.mark.parametrize("kind, seed", [("plain", seed) for seed in fresh_seeds("plain frame, any", 3, 10**6, 10**9)]
                         + [("textured", seed) for seed in fresh_seeds("plain frame, textured", 3, 10**6, 10**9)])
def test_the_image_render_writes_is_the_one_compare_judges_on_any_generated_scene(vulkan, kind, seed):
    """Every kind of generated scene as it comes (formats, 4x, custom shaders, textures): the plain frame's
    image equals the capture variant's bit for bit (NaN for NaN in float formats)."""
    text = (generate if kind == "plain" else generate_textured)(seed, DATA)
    scene = parse_scene(text, str(DATA / f"{kind}-{seed}.toml"), base_dir=DATA)
    _assert_plain_frame_is_the_captured_one(vulkan, scene, f"{kind} seed {seed}")


def _assert_plain_frame_is_the_captured_one(vulkan, scene, label: str):
    """The image `renderer render` writes against compare's capture variant: bit for bit, NaN for NaN."""
    plain = vulkan.render(scene).image
    captured = compare_scene(scene, vulkan).vulkan_image
    same = np.array_equal(plain, captured, equal_nan=plain.dtype.kind == "f")
    assert same, f"{label}: {int((plain != captured).any(axis=-1).sum())} pixels differ"


def test_regression_entries_name_existing_scenes():
    assert set(FAILING_NOW) <= {p.name for p in REGRESSIONS}, set(FAILING_NOW) - {p.name for p in REGRESSIONS}
