"""The analytic ground truth against hand-worked values, the ladder's JSON shape, the Pareto front.

Ground truth (renderer/accuracy/groundtruth.py) is checked where the lighting formula can be evaluated on
paper: the center of a unit sphere seen head-on, a tilted light for Phong's r.v and Blinn's n.h, the
covered fraction of a supersampled pixel. The ladder runs a tiny configuration through the CLI's --quick
path and the JSON is checked for the documented shape (not for timings).
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest

from renderer.accuracy import cli, ladder
from renderer.accuracy.groundtruth import UnsupportedScene, error_levels, ground_truth, to_unorm8
from renderer.scene import parse_scene

pytestmark = pytest.mark.analytic  # the test tier (tests/conftest.py: every test has one)

SPHERE = """
[output]
width = {size}
height = {size}
background = [0, 0, 0, 1]
[camera]
projection = "orthographic"
eye = [0, 0, 5]
target = [0, 0, 0]
left = -{half}
right = {half}
bottom = -{half}
top = {half}
near = 0.1
far = 10
[render]
depth_test = {depth}
[[lights]]
type = "directional"
direction = [{lx}, 0, {lz}]
[[materials]]
name = "m"
ambient = [0.1, 0.1, 0.1]
diffuse = [0.5, 0.4, 0.3]
specular = [0.2, 0.2, 0.2]
shininess = 8
[[objects]]
mesh = "{mesh}"
subdivisions = 12
material = "m"
shading = "{shading}"
"""


def sphere(shading="phong", size=3, half=1.5, light=(0.0, -1.0), mesh="sphere", depth="true"):
    return parse_scene(SPHERE.format(size=size, half=half, lx=light[0], lz=light[1], mesh=mesh, shading=shading,
                                     depth=depth), "<test>")


def test_sphere_center_head_on_is_ambient_plus_diffuse_plus_specular():
    # Center pixel of 3 x 3 over [-1.5, 1.5]: the ray through (0, 0) hits (0, 0, 1), n = v = l = +z,
    # so n.l = 1, r.v = 1: color = ambient + diffuse + specular, exactly.
    truth = ground_truth(sphere(), supersample=1)
    expected = np.array([0.1 + 0.5 + 0.2, 0.1 + 0.4 + 0.2, 0.1 + 0.3 + 0.2])
    np.testing.assert_allclose(truth.linear[1, 1, :3], expected, rtol=0, atol=1e-12)
    assert truth.image[1, 1].tolist() == [204, 179, 153, 255]
    assert truth.image[0, 0].tolist() == [0, 0, 0, 255]  # corner ray misses: background


@pytest.mark.parametrize("shading", ["phong", "blinn", "gouraud"])
def test_tilted_light_phong_and_blinn_by_hand(shading):
    a = math.radians(40)
    truth = ground_truth(sphere(shading, light=(-math.sin(a), -math.cos(a))), supersample=1)
    # l = (sin a, 0, cos a), n = v = +z. Phong: r = (-sin a, 0, cos a), r.v = cos a.
    # Blinn: h = (sin a/2, 0, cos a/2), n.h = cos(a/2). Gouraud's truth is per-pixel Phong.
    s = math.cos(a / 2) ** 8 if shading == "blinn" else math.cos(a) ** 8
    expected = 0.1 + np.array([0.5, 0.4, 0.3]) * math.cos(a) + 0.2 * s
    np.testing.assert_allclose(truth.linear[1, 1, :3], expected, rtol=0, atol=1e-12)


def test_shininess_zero_gives_the_full_specular_wherever_the_light_reaches():
    """scene-format.md: shininess 0 makes the specular factor 1 (pow's 0^0 is defined): also where the
    reflection points away from the eye. Head-on light (l = v = +z): on the sphere's outer ring, n_z < 1/sqrt 2,
    r.v = 2 n_z^2 - 1 is negative while n.l = n_z is not, and every lit pixel is ambient + diffuse n_z + specular."""
    size = 15
    truth = ground_truth(parse_scene(SPHERE.format(size=size, half=1.5, lx=0.0, lz=-1.0, mesh="sphere",
                                                   shading="phong", depth="true").replace("shininess = 8",
                                                                                          "shininess = 0"),
                                     "<test>"), supersample=1)
    centre = -1.5 + (np.arange(size) + 0.5) * 3.0 / size
    x, y = np.meshgrid(centre, -centre)
    inside = x * x + y * y < 1.0 - 1e-9  # pixel centres on the limb itself (0.6, 0.8) left out
    nz = np.sqrt(np.where(inside, 1.0 - x * x - y * y, 0.0))
    ring = inside & (2 * nz * nz - 1 < 0)
    assert ring.sum() >= 20
    expected = 0.1 + np.array([0.5, 0.4, 0.3]) * nz[..., None] + 0.2
    np.testing.assert_allclose(truth.linear[..., :3][inside], expected[inside], rtol=0, atol=1e-9)


def test_supersampling_averages_coverage():
    # One pixel over [-1, 1]^2 and a unit disc: the covered fraction tends to pi / 4.
    truth = ground_truth(sphere(size=1, half=1.0), supersample=64)
    assert truth.coverage[0, 0] == pytest.approx(math.pi / 4, abs=5e-3)  # 64 x 64 grid: measured 0.7881
    assert not truth.interior[0, 0] and truth.object_id[0, 0] == -1


def test_unorm8_conversion_rounds_half_to_even():
    assert to_unorm8(np.array([0.5 / 255, 1.5 / 255, 2.5 / 255, -1.0, 2.0, np.nan])).tolist() == [0, 2, 2, 0, 255, 0]


@pytest.mark.parametrize("kwargs, message", [
    ({"mesh": "cube"}, "only the built-in sphere and plane"),
    ({"depth": "false"}, "depth_test"),
])
def test_unsupported_scenes_are_refused(kwargs, message):
    with pytest.raises(UnsupportedScene, match=message):
        ground_truth(sphere(**kwargs))


def test_raw_vertices_and_screen_camera_are_refused():
    text = """
[output]
width = 4
height = 4
[camera]
projection = "screen"
[[objects]]
vertices = [[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]]
"""
    with pytest.raises(UnsupportedScene, match="screen"):
        ground_truth(parse_scene(text, "<t>"))


def test_vulkan_phong_interior_matches_the_point_sampled_truth(vulkan):
    # One ray per pixel center is what a 1-sample render estimates: at 128 subdivisions lavapipe is within
    # one level of it on every fully covered pixel (measured max 1, RMSE 0.07). Against the box-filtered
    # truth the same image is up to 8 levels off inside the highlight: that is sampling, not shading error.
    scene = ladder.make_scene(shading="phong", subdivisions=128, width=48, height=48)
    image = vulkan.render(scene).image
    point, box = ground_truth(scene, 1), ground_truth(scene, 4)
    err = error_levels(image, point.image, box.interior)  # a center ray alone cannot tell an edge pixel
    assert err["max"] <= 1 and err["rmse"] < 0.2
    assert error_levels(image, box.image, box.interior)["max"] > err["max"]


def test_error_levels():
    a = np.zeros((2, 2, 4), np.uint8)
    b = a.copy()
    b[0, 0, 0] = 10
    e = error_levels(a, b)
    assert e["max"] == 10 and e["rmse"] == pytest.approx(math.sqrt(100 / 12))
    assert error_levels(a, b, mask=np.array([[False, True], [True, True]]))["max"] == 0


def test_pareto_front():
    points = [(1, 10), (2, 5), (3, 5), (4, 1), (2.5, 8), (5, 1), (4, 1)]
    # (3, 5) loses to (2, 5); (2.5, 8) to (2, 5); (5, 1) to (4, 1); the two (4, 1) tie and both stay.
    assert ladder.pareto_front(points) == [0, 1, 3, 6]
    assert ladder.pareto_front([]) == []
    assert ladder.pareto_front([(1, 1)]) == [0]


TINY = ladder.LadderConfig(shadings=("gouraud", "phong"), subdivisions=(8, 16), samples=(1, 4), width=24, height=24,
                           repeats=1, rounds=1, supersample=2, feature_subdivisions=8, light_counts=(1, 4))


def test_ladder_json_shape_in_quick_mode(tmp_path, monkeypatch):
    monkeypatch.setattr(ladder, "QUICK", TINY)
    parser = argparse.ArgumentParser()
    cli.add_arguments(parser)
    cli.add_arguments(parser)  # a second call (the bench subcommand's flags already there) adds nothing
    out = tmp_path / "ladder.json"
    assert cli.run(parser.parse_args(["--ladder", "--quick", "--json", str(out)])) == 0
    data = json.loads(out.read_text())
    assert set(data) >= {"ladder", "environment", "features", "pareto"}
    rows = data["ladder"]
    from renderer.scene.model import IMPLEMENTED_PRECISIONS

    assert len(rows) == 2 * len(IMPLEMENTED_PRECISIONS) * 2 * 2
    for row in rows:
        assert set(row) >= {"shading", "precision", "subdivisions", "samples", "frame_ms", "setup_ms", "error"}
        assert set(row["error"]) == set(row["error_point_interior"]) == {"max", "rmse", "p99"}
        assert row["frame_ms"] > 0 and row["error"]["max"] >= row["error"]["p99"] >= 0
    assert {r["precision"] for r in rows} == set(IMPLEMENTED_PRECISIONS)
    assert data["pareto"] == ladder.pareto_front([(r["frame_ms"], r["error"]["rmse"]) for r in rows])
    assert all(f["ok"] for f in data["features"])
    assert "driver_info" in data["environment"]


def test_feature_checks_see_unused_features_left_out(vulkan):
    rows = ladder.feature_costs(vulkan, TINY)
    by = {(f["feature"], f["setting"]): f for f in rows}
    assert by[("depth buffer", "off")]["checks"]["no depth buffer tested"] is True
    assert by[("MSAA", "1")]["checks"]["frame.resolve is None"] is True
    assert by[("MSAA", "4")]["checks"]["frame.resolve is None"] is False
    assert by[("specular", "off")]["checks"]["specular (specialization constant)"] is False
    assert by[("lights", "4")]["checks"]["light_count (specialization constant)"] == [4]
    assert all(f["ok"] for f in rows)


def test_plot_without_matplotlib_says_so(monkeypatch, tmp_path, capsys):
    import builtins

    real_import = builtins.__import__

    def fake(name, *args, **kwargs):
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake)
    parser = argparse.ArgumentParser()
    cli.add_arguments(parser)
    assert cli.run(parser.parse_args(["--ladder", "--plot", str(tmp_path / "p.png")])) == 2
    assert "matplotlib" in capsys.readouterr().err


def test_ground_truth_is_the_same_with_reversed_z():
    plain = ladder.make_scene(width=32, height=32)
    rev = ladder.make_scene(width=32, height=32, reversed_z=True)
    assert rev.render.reversed_z
    np.testing.assert_array_equal(ground_truth(plain, 2).image, ground_truth(rev, 2).image)


def test_the_error_levels_are_the_documented_statistics_worked_out_by_hand():
    """docs/accuracy.md: error in 8-bit levels over RGB: RMSE over every channel value, p99 and max of each
    pixel's worst channel. 100 pixels whose red is k levels off (k = 0..99), green and blue exact: the worst
    channels are 0..99, so p99 = 98.01 (numpy's linear percentile: 99% of the way from 0 to 99), not the 96.01
    of all 300 channel values; max 99; RMSE sqrt(sum k^2 / 300) = sqrt(1094.5). Masked to the first 50
    pixels: p99 48.51, max 49, RMSE sqrt(sum_{k<50} k^2 / 150)."""
    truth = np.zeros((10, 10, 4), np.float64)
    truth[..., 0] = np.arange(100).reshape(10, 10)
    image = np.zeros((10, 10, 4), np.uint8)
    got = error_levels(image, truth)
    assert got["p99"] == pytest.approx(98.01, abs=1e-9) and got["max"] == 99.0
    assert got["rmse"] == pytest.approx(math.sqrt(1094.5), abs=1e-12)
    mask = np.arange(100).reshape(10, 10) < 50
    got = error_levels(image, truth, mask)
    assert got["p99"] == pytest.approx(48.51, abs=1e-9) and got["max"] == 49.0
    assert got["rmse"] == pytest.approx(math.sqrt(sum(k * k for k in range(50)) / 150), abs=1e-12)


def _floor_distance_by_hand(width: int, height: int) -> np.ndarray:
    """Distance along -z from the eye to where each pixel center's ray meets the floor y = 0 (inf where it
    does not, or beyond the far plane), from the camera's own terms (eye, target, fov_y 50, far 200)."""
    from renderer.accuracy import filtering

    eye, target = np.array(filtering.EYE), np.array([0.0, 0.35, -10.0])
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    half = math.tan(math.radians(50) / 2)
    ys, xs = np.mgrid[0:height, 0:width] + 0.5
    nx, ny = 2 * xs / width - 1, 2 * ys / height - 1  # Vulkan's y runs down the image
    d = forward + (nx * half * width / height)[..., None] * right - (ny * half)[..., None] * up
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -eye[1] / d[..., 1]
    hit = eye + t[..., None] * d
    depth = (hit - eye) @ forward
    return np.where((t > 0) & (depth <= 200), eye[2] - hit[..., 2], np.inf)


def test_filtering_json_in_quick_mode_names_its_regions_by_their_distances(tmp_path, monkeypatch):
    """docs/accuracy.md: `--filtering` (`--quick` a smaller version) scores nearest, linear, mipmapped and
    mipmapped + 4x against a supersampled truth, on the whole image, the far floor (a pixel taller than a
    square: beyond far_from) and the near floor (before near_until)."""
    from dataclasses import asdict

    from renderer.accuracy import filtering

    tiny = filtering.FilteringConfig(width=48, height=30, repeats=1, supersample=2)
    monkeypatch.setattr(filtering, "QUICK", tiny)
    parser = argparse.ArgumentParser()
    cli.add_arguments(parser)
    out = tmp_path / "filtering.json"
    assert cli.run(parser.parse_args(["--filtering", "--quick", "--json", str(out)])) == 0
    data = json.loads(out.read_text())
    assert [(p["name"], p["filter"], p["mipmaps"], p["samples"]) for p in data["points"]] == [
        ("nearest", "nearest", False, 1), ("linear", "linear", False, 1), ("mipmapped", "linear", True, 1),
        ("mipmapped + 4x", "linear", True, 4)]
    distance = _floor_distance_by_hand(tiny.width, tiny.height)
    floor = np.isfinite(distance)
    far, near = int((floor & (distance >= tiny.far_from)).sum()), int((distance < tiny.near_until).sum())
    assert far > 0 and near > 0 and (tiny.near_until, tiny.far_from) == (3.0, 12.0)
    config = dict(data["config"])
    assert config.pop("truth_s") >= 0
    assert config == {**asdict(tiny), "far_pixels": far, "near_pixels": near}
    for p in data["points"]:
        assert set(p["error"]) == set(p["error_far"]) == set(p["error_near"]) == {"max", "rmse", "p99"}


@pytest.mark.unit
@pytest.mark.parametrize("repeats", [1, 4, 5])
def test_a_points_frame_time_leaves_out_the_first_submit(repeats):
    """docs/accuracy.md: frame ms is the median of lavapipe's timestamps over the resubmits of a recorded
    frame, the first submit (which JIT-compiles the shaders) discarded. A frame whose first submit takes
    1000 ms and whose resubmits take 1, 2, 3, ... ms (wall: ten times that)."""
    import types

    submits = []

    def submit():
        n = len(submits)
        submits.append(n)
        device = 1000.0 if n == 0 else float(n)
        return types.SimpleNamespace(stats={"device_ms": device, "submit_ms": 10 * device}, image=n)

    frame = types.SimpleNamespace(submit=submit, destroy=lambda: None, depth=None, resolve=None, pipeline_ms=7.0,
                                  key=types.SimpleNamespace(guard_depth=False))
    renderer = types.SimpleNamespace(prepare=lambda scene, timestamps: frame)
    timing = ladder.time_frame(renderer, None, repeats)
    resubmits = [float(n) for n in range(1, repeats + 1)]
    assert timing["device_samples"] == resubmits and len(submits) == repeats + 1
    assert timing["frame_ms"] == float(np.median(resubmits)) and timing["wall_ms"] == 10 * timing["frame_ms"]
    assert timing["first_frame_ms"] == 1000.0 and timing["image"] == repeats  # the last submit's image


@pytest.mark.unit
def test_the_filtering_table_puts_each_figure_in_its_column():
    """docs/accuracy.md's filtering table: frame ms, RMSE and max over the whole image, RMSE and p99 over the
    far floor, RMSE over the near floor; every figure of a point distinct, so each must be in its own cell."""
    from renderer.accuracy import filtering

    point = {"name": "linear", "frame_ms": 1.234, "error": {"rmse": 2.5, "max": 71.0, "p99": 33.0},
             "error_far": {"rmse": 6.25, "max": 90.0, "p99": 41.0},
             "error_near": {"rmse": 0.75, "max": 9.0, "p99": 3.0}}
    lines = filtering.format_table({"points": [point]}).splitlines()
    assert lines[0] == "| filtering | frame ms | RMSE | max | RMSE far | p99 far | RMSE near |"
    assert lines[2] == "| linear | 1.23 | 2.50 | 71 | 6.25 | 41 | 0.75 |"
