"""renderer compare: stage-by-stage equivalence, exact by default (tier: parity).

Every demo scene must come out bit-identical in all five stages (the reference reproduces lavapipe);
a fault injected into the reference must be caught as unknown; thousands of random triangles,
piglit-style, must rasterize with zero coverage mismatches; clipping cases must be exact too.
The mutation catalog is tests/test_compare_mutations.py, the twin injections tests/test_compare_twins.py.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from renderer.equivalence import CAUSE_COLORS, CAUSES, STAGES, compare_scene
from renderer.scene import load_scene, parse_scene
from renderer.scene.builder import SceneBuilder
from tests.conftest import image_size

pytestmark = pytest.mark.parity  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
SCENES = sorted((ROOT / "scenes").glob("*.toml"))


_RESULTS: dict = {}  # scene stem -> Comparison, shared with the figures test at the end of this file


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_every_demo_scene_is_equivalent(vulkan, path):
    result = _RESULTS[path.stem] = compare_scene(load_scene(path), vulkan)
    assert result.equivalent, result.table()
    for name, stage in result.stages.items():
        # Bit-exact: not one differing element in any stage, the final color included.
        assert stage.mismatches == 0, (name, result.table())
        assert stage.elements > 0 or name in ("depth",), (name, stage)
        assert set(stage.causes) <= set(CAUSES)


def test_report_shape(vulkan):
    report = compare_scene(load_scene(ROOT / "scenes" / "shading_models.toml"), vulkan).report()
    assert report["equivalent"] is True
    assert set(report["stages"]) == set(STAGES)
    for stage in report["stages"].values():
        assert set(stage) >= {"max_abs", "max_ulp", "mismatches", "elements", "causes"}
        assert stage["elements"] > 0
    assert report["legend"] == {c: list(CAUSE_COLORS[c]) for c in CAUSES}
    assert report["worst"] == []
    json.dumps(report)  # serializable as is
    env = report["environment"]
    assert env["mesa_version"][0].isdigit() and env["llvm_version"][0].isdigit()
    assert "llvmpipe" in env["device"] and env["binding_version"] and env["cpu_flags"]


def _documented_legend() -> dict:
    """compare.md's table of the diff image's colors: {cause: ((r, g, b), meaning)}."""
    import re

    text = (ROOT / "docs" / "compare.md").read_text()
    rows = re.findall(r"^\| [a-z]+ \((\d+), (\d+), (\d+)\) \| `([a-z -]+)` \| (.+?) \|$", text, re.M)
    return {cause: ((int(r), int(g), int(b)), meaning) for r, g, b, cause, meaning in rows}


def test_the_legend_is_the_documented_one():
    from renderer.equivalence import CAUSE_MEANING

    documented = _documented_legend()
    assert set(documented) == set(CAUSES)
    assert {c: CAUSE_COLORS[c] for c in CAUSES} == {c: documented[c][0] for c in CAUSES}
    assert {c: CAUSE_MEANING[c] for c in CAUSES} == {c: documented[c][1] for c in CAUSES}


def test_a_wrong_reference_shader_is_caught_as_unknown(vulkan, monkeypatch):
    import reference.shaders as twins

    original = twins.mesh_frag

    def off_by_a_little(*args, **kwargs):
        return original(*args, **kwargs) * np.float32(0.98)

    monkeypatch.setattr(twins, "mesh_frag", off_by_a_little)
    result = compare_scene(load_scene(ROOT / "scenes" / "shading_models.toml"), vulkan)
    assert not result.equivalent
    unknown = result.stages["color"].causes["unknown"]
    assert unknown.elements > 1000 and unknown.budget == 0 and unknown.max_diff >= 2
    report = result.report()
    assert report["stages"]["color"]["causes"]["unknown"]["elements"] == unknown.elements
    worst = report["worst"]
    # compare.md: up to 16, the largest first; over a thousand differ, so exactly 16.
    assert len(worst) == 16 and all(set(w) == {"x", "y", "stage", "cause", "diff", "budget"} for w in worst)
    assert worst[0]["cause"] == "unknown" and worst[0]["diff"] == unknown.max_diff
    assert [w["diff"] for w in worst] == sorted((w["diff"] for w in worst), reverse=True)
    diff = result.diff_image()
    w = worst[0]
    assert tuple(diff[w["y"], w["x"], :3]) == CAUSE_COLORS["unknown"]


def test_a_moved_vertex_is_caught_as_unknown(vulkan, monkeypatch):
    import reference.pipeline as pipeline

    original = pipeline.shaders.mesh_vert

    def nudged(*args, **kwargs):
        out = original(*args, **kwargs)
        out["gl_Position"] = out["gl_Position"] * np.float32(1.001)
        return out

    monkeypatch.setattr(pipeline.shaders, "mesh_vert", nudged)
    result = compare_scene(load_scene(ROOT / "scenes" / "cubes_perspective.toml"), vulkan)
    assert not result.equivalent and result.stages["vertex"].count("unknown") > 0
    assert (result.cause_map == CAUSES.index("unknown") + 1).any()  # the moved vertices show red
    # Later stages are re-run from lavapipe's own vertices: what they reproduce there is "upstream".
    for name in ("coverage", "depth", "varyings", "color"):
        stage = result.stages[name]
        assert stage.count("unknown") == 0, (name, result.table())
        assert stage.count("upstream difference") == stage.mismatches or name == "color"


def random_triangles(seed: int, count: int, topology: str, samples: int, cull: str, snapped: bool):
    """A Scene of screen-space triangles of 1 to 256 pixels, on the 1/256 sub-pixel grid or off it."""
    rng = np.random.default_rng(seed)
    size = 256
    builder = (SceneBuilder().output(width=size, height=size, samples=samples).camera(projection="screen")
               .settings(cull=cull, depth_test=bool(seed % 2)))
    per_object = 30
    for start in range(0, count, per_object):
        n = min(per_object, count - start)
        k = {"triangle_list": 3 * n, "triangle_strip": n + 2, "triangle_fan": n + 2}[topology]
        scale = np.exp(rng.uniform(np.log(1.0), np.log(256.0)))
        center = rng.uniform(0, size, 2)
        xy = center + rng.uniform(-0.5, 0.5, (k, 2)) * scale
        if topology == "triangle_fan":
            xy[0] = center
        if snapped:
            xy = np.round(xy * 256) / 256
        z = rng.uniform(0.05, 0.95, (k, 1))
        vertices = np.concatenate([xy, z], axis=1)
        colors = rng.uniform(0, 1, (k, 3))
        builder.object(topology=topology, vertices=vertices, colors=colors)
    return builder.build()


@pytest.mark.parametrize("topology", ["triangle_list", "triangle_strip", "triangle_fan"])
@pytest.mark.parametrize("cull, samples", [("none", 1), ("back", 1), ("front", 4), ("none", 4)])
def test_random_triangles_have_zero_coverage_mismatches(vulkan, topology, cull, samples):
    for seed, snapped in ((1, True), (2, False)):
        scene = random_triangles(seed, 300, topology, samples, cull, snapped)
        result = compare_scene(scene, vulkan)
        assert result.stages["coverage"].mismatches == 0, result.table()
        assert result.equivalent, result.table()


PERSPECTIVE = """
[output]
width = 96
height = 64
[camera]
projection = "perspective"
eye = [0, 0.5, 0]
target = [0, 0.5, -1]
fov_y = 60
near = 0.5
far = 50
[[lights]]
type = "directional"
direction = [0, -1, -0.3]
[[materials]]
name = "m"
diffuse = [0.7, 0.6, 0.5]
specular = [0.3, 0.3, 0.3]
"""


def test_ground_plane_through_the_near_plane_and_behind_the_eye(vulkan):
    # A plane under the camera extends behind the eye: its triangles cross w = 0 and the near plane.
    scene = parse_scene(PERSPECTIVE + "[[objects]]\nmesh = 'plane'\nsize = 40\nsubdivisions = 4\nmaterial = 'm'\n")
    result = compare_scene(scene, vulkan)
    assert result.equivalent, result.table()
    assert result.stages["depth"].elements > 0
    assert all(s.mismatches == 0 for s in result.stages.values()), result.table()


def test_vertices_exactly_on_the_clip_planes(vulkan):
    # Orthographic box [-1, 1]: vertices at x = +-1 and y = +-1 land exactly on x = +-w, y = +-w,
    # which lavapipe's strict outside test does not clip.
    text = """
[output]
width = 64
height = 64
[camera]
projection = "orthographic"
eye = [0, 0, 5]
target = [0, 0, 0]
left = -1.0
right = 1.0
bottom = -1.0
top = 1.0
near = 1
far = 9
[[objects]]
shading = "unlit"
vertices = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, -1, 4], [1, 1, -4], [-1, 1, 0]]
colors = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [0, 1, 1], [1, 0, 1]]
"""
    result = compare_scene(parse_scene(text), vulkan)
    assert result.equivalent, result.table()
    assert result.stages["coverage"].mismatches == 0


def test_cli_compare_exit_codes_report_and_diff(tmp_path):
    report, diff = tmp_path / "r.json", tmp_path / "d.png"
    proc = subprocess.run([sys.executable, "-m", "renderer", "compare", ROOT / "scenes" / "cubes_perspective.toml",
                           "--report", report, "--diff", diff, "--validation"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "coverage" in proc.stdout and proc.stdout.strip().endswith("equivalent")
    data = json.loads(report.read_text())
    assert data["equivalent"] is True and data["figures"]["coverage_mismatches"] == 0

    assert image_size(diff) == (320, 240)
    proc = subprocess.run([sys.executable, "-m", "renderer", "compare", tmp_path / "missing.toml"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr.startswith("error: ")
    proc = subprocess.run([sys.executable, "-m", "renderer", "compare", ROOT / "scenes" / "teapot.toml",
                           "--report", tmp_path / "r.txt"], capture_output=True, text=True)
    assert proc.returncode == 2 and ".json" in proc.stderr


def test_figures_over_every_demo_scene(vulkan):
    """The figures the README reports, written to tests/results/equivalence.json by every test run."""
    per_scene = {}
    mismatches = dict.fromkeys(STAGES, 0)
    elements = dict.fromkeys(STAGES, 0)
    for path in SCENES:
        result = _RESULTS.get(path.stem) or compare_scene(load_scene(path), vulkan)
        per_scene[path.stem] = result.report()["figures"]
        for name, stage in result.stages.items():
            mismatches[name] += stage.mismatches
            elements[name] += stage.elements
    figures = {
        "scenes": len(per_scene),
        "equivalent": sum(f["unknown"] == 0 for f in per_scene.values()),
        "elements": elements,
        "mismatches": mismatches,
        "color_max_level_difference": max(f["color_max_level_difference"] for f in per_scene.values()),
        "color_fraction_exact_worst_scene": min(f["color_fraction_exact"] for f in per_scene.values()),
        "per_scene": per_scene,
    }
    out = ROOT / "tests" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "equivalence.json").write_text(json.dumps(figures, indent=2) + "\n")
    # One copy per lavapipe generation: scripts/test.sh runs the suite on each (docs/drivers.md).
    from reference import rules

    (out / f"equivalence-{rules.for_renderer(vulkan).name}.json").write_text(json.dumps(figures, indent=2) + "\n")
    assert figures["equivalent"] == len(SCENES)
    assert mismatches == dict.fromkeys(STAGES, 0)  # the goal: 100% exact, color included


def test_reversed_z_scenes_are_equivalent(vulkan):
    for name in ("teapot", "near_plane", "cubes_perspective"):
        scene = load_scene(ROOT / "scenes" / f"{name}.toml", {"render.reversed_z": True})
        result = compare_scene(scene, vulkan)
        assert result.equivalent, (name, result.table())
        assert result.stages["coverage"].mismatches == 0


def test_capture_with_a_smaller_later_object_stays_in_bounds(vulkan):
    # One storage-buffer range serves every object's dynamic offset: the buffer must leave room for it
    # after the last (smaller) object, or validation reports VUID-vkCmdBindDescriptorSets-01979.
    text = PERSPECTIVE + ("[[objects]]\nmesh = 'sphere'\nsubdivisions = 16\nmaterial = 'm'\n"
                          "transform = [{translate = [0, 0.5, -4]}]\n"
                          "[[objects]]\nmesh = 'cube'\nmaterial = 'm'\ntransform = [{translate = [1.5, 0.5, -5]}]\n")
    result = compare_scene(parse_scene(text), vulkan)
    assert result.equivalent, result.table()
