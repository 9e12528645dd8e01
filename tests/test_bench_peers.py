"""Behaviour of the peer benchmark harness (renderer/bench): no timings are asserted, only what it believes.

Fake peers check the arithmetic and the rules: a peer whose image disagrees with ours gets no timing,
the order alternates, ratios are ours/theirs per repetition, the results are JSON. The real peers
(moderngl on EGL, wgpu-py on lavapipe) are installed with the test set (scripts/setup.sh: the bench extra, and
the EGL and Mesa packages); a peer that cannot open a device here fails with the reason it gave (a broken
set-up, never a skip).
"""

from __future__ import annotations

import argparse
import importlib
import json
import re
import types
from pathlib import Path

import numpy as np
import pytest

from renderer.bench import base, cases, checks, cli, harness, peer_moderngl, peer_reference, peer_wgpu, peers, report
from renderer.scene.prepared import PreparedScene

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

SIZE = 8


class FakeFrame:
    def __init__(self, image_fn, device_ms=None):
        self.image_fn = image_fn
        self.calls = 0
        self.device_calls = 0
        self.closed = False
        if device_ms is not None:
            self.device_time = lambda: self._device(device_ms)

    def _device(self, ms):
        self.device_calls += 1
        return ms

    def render(self):
        self.calls += 1
        return self.image_fn(self.calls)

    def update(self, scene):
        self.scenes = getattr(self, "scenes", []) + [scene]

    def close(self):
        self.closed = True


class FakePeer:
    def __init__(self, image_fn, device_ms=None, log=None, name=""):
        self.image_fn, self.device_ms, self.log, self.name = image_fn, device_ms, log, name
        self.frames = []

    def prepare(self, scene):
        frame = FakeFrame(self._logged, self.device_ms)
        self.frames.append(frame)
        return frame

    def _logged(self, calls):
        if self.log is not None:
            self.log.append(self.name)
        return self.image_fn(calls)


def grey(level):
    return lambda calls: np.full((SIZE, SIZE, 4), level, np.uint8)


@pytest.fixture
def case():
    return cases.Case("triangle", "one triangle", cases.triangle_scene())


def test_check_images_within_and_beyond_tolerance():
    a = np.full((4, 4, 4), 100, np.uint8)
    b = a.copy()
    b[1, 2, 0] = 102
    assert checks.check_images(a, b, tolerance=2) == {"agrees": True, "max_diff": 2, "bad_pixels": 0}
    b[3, 3, 1] = 97
    result = checks.check_images(a, b, tolerance=2)
    assert not result["agrees"] and result["max_diff"] == 3 and result["bad_pixels"] == 1
    assert "1 pixel(s)" in result["reason"]
    # uint8 wrap-around must not hide a difference: 0 vs 255 is 255 levels, not 1.
    assert checks.check_images(np.zeros((1, 1, 4), np.uint8), np.full((1, 1, 4), 255, np.uint8))["max_diff"] == 255


def test_check_images_shape_mismatch_disagrees():
    result = checks.check_images(np.zeros((4, 4, 4), np.uint8), np.zeros((4, 5, 4), np.uint8))
    assert not result["agrees"] and "shape" in result["reason"]


def test_ratios_pair_by_pair():
    r = checks.ratios([2.0, 4.0, 6.0], [4.0, 4.0, 3.0])
    assert r["per_rep"] == [0.5, 1.0, 2.0]
    assert r["median"] == 1.0
    assert r["ratio_of_medians"] == 1.0
    # Drift between repetitions cancels in the pairwise ratios, not in the ratio of medians.
    r = checks.ratios([10.0, 20.0, 40.0], [20.0, 40.0, 80.0])
    assert r["median"] == 0.5 and r["ratio_of_medians"] == 0.5
    assert checks.ratios([], [])["median"] is None


def test_rotation_alternates_who_goes_first():
    names = ["ours", "moderngl", "wgpu"]
    firsts = [checks.rotation(names, rep)[0] for rep in range(6)]
    assert firsts == ["ours", "moderngl", "wgpu", "ours", "moderngl", "wgpu"]
    assert sorted(checks.rotation(names, 4)) == sorted(names)


def test_frames_for_fills_the_budget():
    assert checks.frames_for(50.0, 400.0) == 8
    assert checks.frames_for(1000.0, 400.0) == 1
    assert checks.frames_for(0.01, 400.0, limit=20) == 20


def test_disagreeing_peer_gets_no_timing(case):
    fakes = {"ours": FakePeer(grey(100), device_ms=1.0), "good": FakePeer(grey(101)), "bad": FakePeer(grey(110))}
    result = harness.measure_case(case, fakes, reps=3, budget_ms=1.0, log=lambda _: None)
    bad = result["peers"]["bad"]
    assert bad["status"] == "disagrees" and bad["max_diff"] == 10
    assert "median_ms" not in bad and "bad" not in result["ratios"]
    assert fakes["bad"].frames[0].calls == 1  # rendered once for the check, never timed
    good = result["peers"]["good"]
    assert good["status"] == "ok" and good["max_diff"] == 1 and len(good["rep_medians_ms"]) == 3
    assert set(result["ratios"]["good"]) == {"per_rep", "median", "ratio_of_medians"}
    assert len(result["ratios"]["good"]["per_rep"]) == 3
    assert result["peers"]["ours"]["device_ms"] == 1.0
    assert fakes["ours"].frames[0].device_calls == 3  # once per repetition, outside the timed frames
    assert all(f.closed for p in fakes.values() for f in p.frames)


def test_peer_that_goes_wrong_while_timed_is_refused(case):
    # Agrees on its first frames, then draws something else: the final check catches it.
    drifting = FakePeer(lambda calls: np.full((SIZE, SIZE, 4), 100 if calls <= 2 else 200, np.uint8))
    result = harness.measure_case(case, {"ours": FakePeer(grey(100)), "drift": drifting}, reps=2, budget_ms=1.0,
                                log=lambda _: None)
    row = result["peers"]["drift"]
    assert row["status"] == "disagrees" and row["detail"].startswith("after timing")
    assert "drift" not in result["ratios"]


def test_repetitions_alternate_the_peers(case):
    log = []
    fakes = {name: FakePeer(grey(50), log=log, name=name) for name in ("ours", "a", "b")}
    harness.measure_case(case, fakes, reps=3, budget_ms=0.0, log=lambda _: None)
    # Skip the check and estimate frames (two per peer, in dict order); frames_for(…, 0 ms) gives 1 frame.
    timed = log[6:15]
    assert timed == ["ours", "a", "b", "a", "b", "ours", "b", "ours", "a"]


def test_unsupported_and_failing_peers_are_reported_not_raised(case):
    class Refuses(FakePeer):
        def prepare(self, scene):
            raise base.Unsupported("no such thing")

    class Breaks(FakePeer):
        def prepare(self, scene):
            raise RuntimeError("driver fell over")

    result = harness.measure_case(case, {"ours": FakePeer(grey(1)), "r": Refuses(grey(1)), "x": Breaks(grey(1))},
                                reps=1, budget_ms=1.0, log=lambda _: None)
    assert result["peers"]["r"] == {"status": "unsupported", "detail": "no such thing"}
    assert result["peers"]["x"]["status"] == "error" and "driver fell over" in result["peers"]["x"]["detail"]


def test_wall_over_device_is_the_frames_wall_time_over_lavapipes_own(case):
    """The ours row's wall/device: the frame's median wall time over its device time (a frame that takes at
    least 3 ms of wall time against a device time of 0.5 ms: at least 6)."""
    import time

    slow = FakePeer(lambda calls: (time.sleep(0.003), np.full((SIZE, SIZE, 4), 9, np.uint8))[1], device_ms=0.5)
    row = harness.measure_case(case, {"ours": slow}, reps=2, budget_ms=1.0, log=lambda _: None)["peers"]["ours"]
    assert row["device_ms"] == 0.5 and row["median_ms"] >= 3.0
    assert row["wall_over_device"] == pytest.approx(row["median_ms"] / 0.5) and row["wall_over_device"] >= 6


def test_results_are_json_with_the_documented_shape(case):
    result = harness.measure_case(case, {"ours": FakePeer(grey(9), device_ms=0.5), "p": FakePeer(grey(9))},
                                reps=2, budget_ms=1.0, log=lambda _: None)
    steady = harness.measure_steady(case.scene, {"ours": FakePeer(grey(9)), "p": FakePeer(grey(9))}, 30, chunk=10)
    results = {"machine": harness.machine_info(), "mode": "quick", "reps": 2, "tolerance_levels": 2,
               "peers": {"ours": {}, "p": {"unavailable": "not installed"}}, "cases": [result], "steady": steady,
               "starts": {"scene": "small", "reps": 1, "cold": {}, "warm": {}, "ratios": {}, "checks": {}}}
    results["targets"] = harness.evaluate_targets(results)
    back = json.loads(json.dumps(results))
    assert {"name", "title", "group", "width", "height", "triangles", "frames_per_rep", "peers", "ratios"} <= set(
        back["cases"][0])
    assert back["cases"][0]["triangles"] == 1
    assert back["steady"]["peers"]["p"]["status"] == "ok" and len(back["steady"]["ratios"]["p"]["per_rep"]) == 3
    assert [t["met"] for t in back["targets"]] == [None] * 9  # nothing of the targets was measured
    text = report.format_report(results)
    assert "NOT MEASURED" in text and "unavailable (not installed)" in text


def test_targets_compare_measured_ratios():
    results = {"cases": [{"name": "phong100k", "peers": {"ours": {"status": "ok", "wall_over_device": 1.02}},
                          "ratios": {"moderngl": {"median": 0.85}, "wgpu": {"median": 0.75},
                                     "reference": {"median": 0.05}}}],
               "starts": {"warm": {"ours": {"median_ms": 300.0, "cpu_ms": 240.0}}},
               "objects": {"peers": {"ours": {"many_over_one": 1.2}}},
               "turntable": {"ratios": {"moderngl": {"wall": {"median": 0.7}, "cpu": {"median": 1.0}}}},
               "closed": {"ratios": {"moderngl": {"wall": {"median": 0.6}, "cpu": {"median": 0.72}}}}}
    met = {t["target"]: t["met"] for t in harness.evaluate_targets(results)}
    assert met == {"100k Phong frame, ours/moderngl": True, "100k Phong frame, ours/wgpu": False,
                   "100k Phong frame, ours/moderngl, within noise (issue 14)": True,
                   "100k Phong frame, ours wall/device": True,
                   "warm whole-process render, small scene (CPU ms)": True,
                   "64 objects / the same triangles as one object, ours (CPU)": False,
                   "40-frame turntable, whole process, ours/moderngl (wall)": True,
                   "closed meshes, cull = auto, ours/moderngl drawing every triangle (CPU)": False,  # 0.72 > 0.7
                   "100k Phong frame, reference/ours": False}  # 1 / 0.05 = 20x slower than lavapipe


@pytest.mark.parametrize("median, per_rep, met", [
    (0.99, [0.9, 1.0, 1.1, 0.95], True),  # the median at most 1
    (1.04, [0.94, 1.35, 0.99, 1.00, 0.81, 1.04, 1.08], True),  # 1 inside the quartiles: within the spread
    (1.09, [1.05, 1.09, 1.12, 1.07, 1.10], False),  # every repetition slower: not noise
    (1.02, [1.02, 1.03], False),  # too few repetitions for quartiles: the median decides
    # Seven repetitions: the 2nd and 6th order statistics (here 0.99 and 1.08), not quartiles interpolated
    # between them and their neighbours (1.02 and 1.075): 1 is inside the first and outside the second.
    (1.06, [1.20, 0.99, 1.06, 1.05, 1.07, 0.90, 1.08], True),
    (1.06, [1.20, 1.01, 1.06, 1.05, 1.07, 0.90, 1.08], False),  # the 2nd order statistic above 1
])
def test_single_draw_within_noise_is_computed_from_the_repetitions(median, per_rep, met):
    results = {"cases": [{"name": "phong100k", "peers": {"ours": {"status": "ok"}},
                          "ratios": {"moderngl": {"median": median, "per_rep": per_rep}}}]}
    target = next(t for t in harness.evaluate_targets(results) if "within noise" in t["target"])
    assert target["met"] is met and target["measured"] == median


def test_reference_peer_needs_render(monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "reference", types.ModuleType("reference"))
    with pytest.raises(base.Unavailable, match="no render"):
        peer_reference.ReferencePeer().open()
    fake = types.ModuleType("reference")
    seen = []
    fake.render = lambda scene: seen.append(scene) or np.zeros((2, 2, 4), np.uint8)
    monkeypatch.setitem(__import__("sys").modules, "reference", fake)
    peer = peer_reference.ReferencePeer()
    peer.open()
    frame = peer.prepare(cases.small_scene())
    assert frame.render().shape == (2, 2, 4) and frame.render().shape == (2, 2, 4)
    # prepared once, like our Vulkan frame: every frame renders the same PreparedScene
    assert isinstance(seen[0], PreparedScene) and seen[1] is seen[0]


def test_cli_adds_bench_and_routes_ladder(monkeypatch):
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command")
    cli.add_parser(sub)
    args = parser.parse_args(["bench", "--peers", "--quick", "--json", "x.json", "--plot", "x.png"])
    assert args.peers and args.quick and args.json == "x.json" and args.plot == "x.png" and args.func is cli.run
    import renderer.accuracy.cli as accuracy_cli

    seen = []
    monkeypatch.setattr(accuracy_cli, "run", lambda a: seen.append(a.ladder) or 7)
    assert cli.run(parser.parse_args(["bench", "--ladder", "--quick"])) == 7 and seen == [True]


@pytest.mark.parametrize("options, quick, with_peers", [([], False, False), (["--peers"], False, True),
                                                     (["--quick"], True, False), (["--peers", "--quick"], True, True)])
def test_the_peers_are_timed_only_when_asked(monkeypatch, options, quick, with_peers):
    """docs/performance.md: `renderer bench --peers` renders with moderngl and wgpu-py beside ours; without
    --peers, ours and the reference alone, and --quick passed through either way."""
    parser = argparse.ArgumentParser()
    cli.add_parser(parser.add_subparsers(dest="command"))
    seen = []
    monkeypatch.setattr(harness, "run_benchmark", lambda names, quick, log: seen.append((names, quick)) or {})
    monkeypatch.setattr(report, "format_report", lambda results: "")
    assert cli.run(parser.parse_args(["bench", *options])) == 0
    assert seen == [(["ours", *(peers.PEER_NAMES if with_peers else ()), "reference"], quick)]
    assert peers.PEER_NAMES == ("moderngl", "wgpu")


@pytest.mark.parametrize("quick", [False, True])
def test_a_run_times_each_part_as_often_as_documented_and_heads_its_report_with_both_loads(monkeypatch, quick):
    """docs/performance.md: medians of 7 repetitions for the main cases, 5 for ladders (--quick: fewer); the
    harness prints the load average at its start and at its end. The measuring is replaced: what is checked
    is what the run asks of each part and what its report heads the run with."""
    from renderer.bench import sequences

    loads = iter([0.61, 1.72])
    monkeypatch.setattr(harness.os, "getloadavg", lambda: (next(loads), 0.0, 0.0))
    monkeypatch.setattr(harness, "prepare_environment", lambda: None)
    opened = {n: types.SimpleNamespace(close=lambda: None) for n in ("ours", "moderngl", "reference")}
    monkeypatch.setattr(harness, "open_peers", lambda names, log: ({n: opened[n] for n in names}, {
        n: {"device": "d", "api": "a", "version": "v"} for n in names}))
    ladder = [cases.Case(f"{group}{i}", f"{group} {i}", None, group=group)
              for group in ("main", "triangles", "pixels") for i in range(2)]
    monkeypatch.setattr(harness, "build_cases", lambda q: ladder if q == quick else [])
    asked = {}
    monkeypatch.setattr(harness, "measure_case", lambda case, peers, reps, budget, log: asked.setdefault(
        "cases", []).append((case.group, reps)))
    monkeypatch.setattr(report, "format_case", lambda result: "")
    monkeypatch.setattr(report, "format_closed", lambda closed: [])
    for module, name in ((sequences, "measure_per_frame"), (sequences, "measure_objects"),
                         (sequences, "measure_closed")):
        monkeypatch.setattr(module, name, lambda peers, n, log, name=name: asked.setdefault(name, n) and {})
    monkeypatch.setattr(harness, "measure_steady", lambda scene, peers, frames: asked.setdefault("steady", frames)
                        and {})
    monkeypatch.setattr(harness, "measure_starts", lambda names, n, log: asked.setdefault("starts", (names, n)))
    monkeypatch.setattr(sequences, "measure_turntable", lambda names, n, log: asked.setdefault("turntable", n))
    monkeypatch.setattr(harness, "evaluate_targets", lambda results: [])
    results = harness.run_benchmark(("ours", "moderngl", "reference"), quick=quick, log=lambda line: None)
    main, ladders = (3, 3) if quick else (7, 5)
    assert asked["cases"] == [("main", main)] * 2 + [("triangles", ladders)] * 2 + [("pixels", ladders)] * 2
    assert (asked["measure_per_frame"], asked["measure_objects"], asked["measure_closed"], asked["steady"],
            asked["starts"], asked["turntable"]) == ((5, 3, 3, 200, (["moderngl"], 2), 2) if quick else
                                                     (15, 7, 5, 1000, (["moderngl"], 5), 4))
    assert (results["reps"], results["mode"]) == (main, "quick" if quick else "full")
    assert (results["machine"]["load_start"], results["machine"]["load_end"]) == (0.61, 1.72)
    head = report.format_report({key: results[key] for key in ("machine", "mode", "peers", "cases")}).splitlines()[0]
    assert head.endswith(f"{results['mode']} run, load average 0.61 at the start, 1.72 at the end"), head


def test_peer_shaders_declare_the_project_uniform_blocks():
    from renderer import layouts

    vertex, fragment = peer_moderngl.glsl_sources(16, True, False)
    wgsl = peer_wgpu.wgsl_source(16, True, False)
    for block in layouts.BLOCKS:
        for name, _, _ in block.members:
            assert f" {name}" in vertex and f"{name}:" in wgsl
    assert "#define LIGHT_COUNT 16" in fragment and "const LIGHT_COUNT: i32 = 16;" in wgsl


SMALL = cases.sphere_scene(subdivisions=12, size=48, lights=2)


@pytest.mark.parametrize("name,module", [("moderngl", "moderngl"), ("wgpu", "wgpu")])
def test_real_peer_agrees_with_ours(render, name, module):
    importlib.import_module(module)  # installed with the test set: missing is a broken set-up, not a skip
    base.prepare_environment()
    peer = peers.PEERS[name]()
    try:
        peer.open()
    except base.Unavailable as exc:  # scripts/setup.sh installs what each peer needs: a broken set-up
        pytest.fail(f"{name} cannot open a device: {exc}", pytrace=False)
    turned = SMALL.at_frame(3, 8, 360.0)  # a turntable's view: the peer rewrites its uniforms only
    try:
        frame = peer.prepare(SMALL)
        theirs = np.array(frame.render())
        frame.update(turned)
        theirs_turned = np.array(frame.render())
        frame.close()
    finally:
        peer.close()
    ours, ours_turned = render(SMALL), render(turned)
    for mine, peer_image in ((ours, theirs), (ours_turned, theirs_turned)):
        check = checks.check_images(mine, peer_image)
        assert check["agrees"], check
    assert (ours[..., :3] > 0).any()  # the sphere is there, not just two empty frames agreeing
    assert not np.array_equal(ours, ours_turned)  # the lights stay: the turned view looks different


def test_objects_figure_times_only_peers_that_agree():
    from renderer.bench import sequences

    fakes = {"ours": FakePeer(grey(9)), "p": FakePeer(grey(10)), "q": FakePeer(grey(50))}
    result = sequences.measure_objects(fakes, reps=3, frames=2)
    assert result["objects"] == 64 and result["peers"]["q"]["status"] == "disagrees"
    assert all(f.calls == 1 for f in fakes["q"].frames)  # the image check only: no timed frame
    for name in ("ours", "p"):
        row = result["peers"][name]
        assert row["status"] == "ok" and len(row["per_rep"]) == 3 and row["many_over_one"] > 0
    assert all(f.closed for peer in fakes.values() for f in peer.frames)
    text = "\n".join(report.format_objects(result))
    assert "many/one" in text and "disagrees" in text


def test_merged_scene_draws_the_same_world_triangles():
    from renderer.bench import sequences
    from renderer.scene import transforms
    from renderer.scene.geometry import prepare

    grid = sequences.grid_scene(count=4, subdivisions=4, size=16)
    one = sequences.merged_scene(grid)
    assert len(one.objects) == 1
    assert one.objects[0].mesh.triangle_count == sum(o.mesh.triangle_count for o in grid.objects)
    merged = prepare(one.objects[0])
    last = grid.objects[-1]
    g = prepare(last)
    world = transforms.transform_points(last.world_from_object, g.positions)[:, :3]
    n = len(g.positions)
    assert np.array_equal(merged.positions[-n:], world.astype(np.float32))
    assert np.array_equal(merged.positions[merged.indices[-len(g.indices):]], world.astype(np.float32)[g.indices])


def test_the_closed_mesh_turntable_times_every_view_and_refuses_a_disagreeing_peer():
    from renderer.bench import sequences

    peers = {"ours": FakePeer(grey(9)), "same": FakePeer(grey(9)), "other": FakePeer(grey(60))}
    result = sequences.measure_closed(peers, reps=2, frames=3)
    assert result["peers"]["other"]["status"] == "disagrees"
    assert {result["peers"][n]["status"] for n in ("ours", "ours_none", "same")} == {"ok"}
    assert len(result["ratios"]["same"]["cpu"]["per_rep"]) == 2 and set(result["ratios"]) == {"ours_none", "same"}
    ours_auto, ours_none = peers["ours"].frames  # one frame per run of ours: cull "auto", then "none"
    assert {s.render.cull for s in ours_auto.scenes} == {"auto"} and {s.render.cull for s in ours_none.scenes} == {
        "none"}
    assert len(ours_auto.scenes) == 2 + 2 * 3  # the two checked views, then every view of each repetition
    assert all(f.closed for p in peers.values() for f in p.frames)


def _peer_scene(render=None, output=None, camera=None, obj=None):
    from renderer.scene.builder import SceneBuilder

    b = SceneBuilder().output(width=16, height=16, **(output or {}))
    b.camera(**(camera or {"projection": "perspective", "eye": [0, 0, 3], "target": [0, 0, 0], "fov_y": 40,
                           "near": 0.1, "far": 10}))
    if render:
        b.settings(**render)
    b.light(type="point", position=[2, 2, 3]).material(name="m", diffuse=[0.8, 0.3, 0.2])
    b.object(**{"mesh": "sphere", "material": "m", "shading": "phong", **(obj or {})})
    return b.build()


@pytest.mark.parametrize("edit, refusal", [
    ({}, None),
    ({"render": {"cull": "auto"}}, None),  # "auto" culls only faces that never show: the peers draw them all
    ({"render": {"cull": "none"}}, None),
    ({"obj": {"shading": "blinn"}}, None),
    ({"camera": {"projection": "orthographic", "eye": [0, 0, 3], "target": [0, 0, 0], "near": 0.1, "far": 10,
                 "left": -1, "right": 1, "bottom": -1, "top": 1}}, None),
    ({"camera": {"projection": "screen"}, "obj": {"shading": "unlit"}},
     "peers draw perspective and orthographic cameras only"),
    ({"render": {"cull": "back"}}, "peers draw with cull = none (or auto) only"),
    ({"render": {"cull": "front"}}, "peers draw with cull = none (or auto) only"),
    ({"output": {"samples": 4}}, "peers draw rgba8 at 1 sample only"),
    ({"output": {"format": "rgba16f"}}, "peers draw rgba8 at 1 sample only"),
    ({"obj": {"shading": "gouraud"}}, "peers implement phong and blinn only, not gouraud"),
    ({"obj": {"shading": "unlit"}}, "peers implement phong and blinn only, not unlit"),
])
def test_what_the_peers_draw_and_what_they_refuse(edit, refusal):
    """Every render, output and shading choice the peer shaders can or cannot reproduce, at both values of
    each switch (docs/performance.md: the closed-mesh case runs ours at the default cull = "auto" against
    the peers drawing every triangle)."""
    scene = _peer_scene(**edit)
    if refusal is None:
        frame_block, objects = base.peer_objects(scene)
        assert len(objects) == 1 and objects[0].blinn == (scene.objects[0].shading == "blinn")
    else:
        with pytest.raises(base.Unsupported) as exc:
            base.peer_objects(scene)
        assert str(exc.value) == refusal


def test_a_whole_run_at_small_sizes_times_every_part_with_the_real_peers(monkeypatch):
    """`renderer bench --peers --quick` end to end with moderngl, wgpu-py and the reference, its scenes made
    small (the whole-process starts and turntable, which spawn processes of the full-size scenes, left out):
    every peer opens, agrees with ours within the tolerance on every case, the closed meshes drawn by every
    peer at the default cull = "auto", and the report and targets are made from what was measured."""
    import functools

    from renderer.bench import sequences

    small = cases.small_scene()
    monkeypatch.setattr(harness, "build_cases", lambda quick: [
        cases.Case("phong100k", "a small lit sphere", small, reference=True),
        cases.Case("tris_small", "the sphere on the triangle ladder", small, group="triangles", x=1920)])
    monkeypatch.setattr(sequences, "per_frame_scenes", lambda: {"lit sphere": small})
    monkeypatch.setattr(sequences, "grid_scene", functools.partial(sequences.grid_scene, count=4, subdivisions=4,
                                                                   size=64))
    monkeypatch.setattr(sequences, "closed_scene", functools.partial(sequences.closed_scene, size=64))
    recorded = json.loads((Path(__file__).parent / "data" / "bench_quick.json").read_text())  # in their place
    monkeypatch.setattr(harness, "measure_starts", lambda names, reps, log: recorded["starts"])
    monkeypatch.setattr(sequences, "measure_turntable", lambda names, reps, log: recorded["turntable"])
    lines = []
    results = harness.run_benchmark(("ours", *peers.PEER_NAMES, "reference"), quick=True, log=lines.append)
    assert set(results["peers"]) == {"ours", "moderngl", "wgpu", "reference"}
    assert not any("unavailable" in info for info in results["peers"].values()), results["peers"]
    for case in results["cases"]:
        for name, peer in case["peers"].items():
            if name == "reference" and not case["name"].startswith("phong"):
                assert peer["status"] == "skipped"  # the reference on the main cases only
                continue
            assert peer["status"] == "ok", (case["name"], name, peer)
            assert name == "ours" or peer["max_diff"] <= harness.TOLERANCE
            assert len(peer["rep_medians_ms"]) == 3 and min(peer["rep_medians_ms"]) > 0
    closed = results["closed"]
    assert {run: closed["peers"][run]["status"] for run in ("ours", "ours_none", "moderngl", "wgpu")} == dict.fromkeys(
        ("ours", "ours_none", "moderngl", "wgpu"), "ok"), closed["peers"]
    assert set(results["per_frame"]["scenes"]) == {"lit sphere"} and results["steady"]["scene"]
    text = report.format_report(results)
    assert text.startswith("# renderer bench --peers") and "a small lit sphere" in text
    measured = {t["target"]: t for t in results["targets"]}["100k Phong frame, ours/moderngl"]
    ours, moderngl = (results["cases"][0]["peers"][n]["rep_medians_ms"] for n in ("ours", "moderngl"))
    assert measured["measured"] == pytest.approx(float(np.median([a / b for a, b in zip(ours, moderngl,
                                                                                           strict=True)])), rel=2e-3)


@pytest.mark.parametrize("quick", [False, True])
def test_the_cases_are_the_documented_ones_and_their_titles_say_what_they_draw(quick):
    """docs/performance.md: the main cases (the 100k Phong sphere with 1 and 16 lights, one triangle, the bunny
    at 400x400), the triangle ladder and the resolution ladder (2048² and 4096² in a full run; --quick the
    smaller points); every title's triangle count and size are the scene's own."""
    built = cases.build_cases(quick)
    groups = {g: [c.name for c in built if c.group == g] for g in ("main", "triangles", "pixels")}
    assert groups["main"] == ["phong100k", "phong100k_16", "triangle", "bunny"]
    assert groups["pixels"] == [f"pixels_{s}" for s in ((256, 512) if quick else (256, 512, 2048, 4096))]
    assert len(groups["triangles"]) == (2 if quick else 3)
    for case in built:
        out = case.scene.output
        triangles = sum(o.mesh.triangle_count for o in case.scene.objects)
        size = re.search(r"(\d+)x(\d+)", case.title)
        assert size and (int(size.group(1)), int(size.group(2))) == (out.width, out.height), case.title
        if case.group == "triangles":
            assert case.title == f"sphere, {triangles:,} triangles, 1024x1024" and case.x == triangles
        if case.group == "pixels":
            assert case.x == out.width * out.height and 99_000 < triangles < 100_000
    assert [sum(o.mesh.triangle_count for o in c.scene.objects) for c in built[:3]] == [99_224, 99_224, 1]
    assert len(built[1].scene.lights) == 16 and len(built[0].scene.lights) == 1


def test_the_closed_mesh_case_is_the_documented_sphere_and_torus():
    """docs/performance.md: a sphere (199,808 triangles) and a torus (65,536) at 1024², ours at cull = "auto"
    and "none"."""
    from renderer.bench import sequences

    for cull in ("auto", "none"):
        scene = sequences.closed_scene(cull)
        assert [o.mesh.triangle_count for o in scene.objects] == [199_808, 65_536]
        assert (scene.output.width, scene.output.height, scene.render.cull) == (1024, 1024, cull)


def test_the_reference_is_timed_in_five_single_frames_beside_the_repetitions(case):
    """harness.measure_case: the numpy reference renders one frame in each of the first five repetitions only
    (a quarter second a frame), between its image checks; the other peers every repetition."""
    from dataclasses import replace

    fakes = {"ours": FakePeer(grey(9)), "reference": FakePeer(grey(9))}
    result = harness.measure_case(replace(case, reference=True), fakes, reps=8, budget_ms=1.0,
                                  log=lambda line: None)
    (reference,) = fakes["reference"].frames
    assert reference.calls == 1 + 5 + 1  # the image check, one frame in each of repetitions 0-4, the last check
    assert len(result["peers"]["reference"]["rep_medians_ms"]) == 5
    assert len(result["peers"]["ours"]["rep_medians_ms"]) == 8 and len(result["ratios"]["reference"]["per_rep"]) == 5


def test_the_objects_figure_is_the_64_objects_time_over_the_merged_objects_time(monkeypatch):
    """performance.md's "64 objects / one object" figure: many_over_one is the CPU time of the 64-object frame
    over that of the same triangles as one object, per repetition, and its median."""
    from renderer.bench import sequences

    clock = [0.0]
    monkeypatch.setattr(sequences.time, "process_time", lambda: clock[0])

    class Timed(FakePeer):
        def prepare(self, scene):  # each frame costs 1 ms of CPU per object drawn
            frame = super().prepare(scene)
            render, cost = frame.render, len(scene.objects) * 1e-3

            def timed():
                clock[0] += cost
                return render()
            frame.render = timed
            return frame

    result = sequences.measure_objects({"ours": Timed(grey(9))}, reps=3, frames=2)
    row = result["peers"]["ours"]
    assert row["many_cpu_ms"] == pytest.approx(64.0) and row["one_cpu_ms"] == pytest.approx(1.0)
    assert row["many_over_one"] == pytest.approx(64.0) and row["per_rep"] == [64.0] * 3


def _fake_process(written, cpu_s=None, log=None):
    """subprocess.run for the whole-process figures: writes the PNG(s) the command names after -o (every frame
    of a %04d pattern) and, with `cpu_s` (a list), spends the next CPU seconds of it as the child's."""
    from PIL import Image

    def run(cmd, **kwargs):
        out = cmd[cmd.index("-o") + 1]
        for i in range(written):
            path = Path(out % i if "%" in out else out)
            path.parent.mkdir(parents=True, exist_ok=True)
            Image.fromarray(np.full((4, 4, 4), 90, np.uint8)).save(path)
        if cpu_s is not None:
            spent[0] += cpu_s.pop(0)
        if log is not None:
            log.append(cmd)
        return types.SimpleNamespace(returncode=0, stdout="", stderr="")

    spent = [0.0]
    usage = lambda who: types.SimpleNamespace(ru_utime=spent[0], ru_stime=0.0)  # noqa: E731
    return run, usage


def test_turntable_times_every_run_but_the_priming_one_and_the_same_png_run_uses_our_writer(
        monkeypatch, tmp_path):
    from renderer.bench import sequences

    (tmp_path / "fake_turntable.py").write_text("")
    monkeypatch.setattr(sequences, "PEER_SCRIPTS", tmp_path)
    runs = []
    fake, _ = _fake_process(sequences.TURNTABLE_FRAMES, log=runs)
    monkeypatch.setattr(sequences.subprocess, "run", fake)
    result = sequences.measure_turntable(["fake"], reps=3, log=lambda _: None)
    assert set(result["peers"]) == {"ours", "fake", "fake_same_png"} and len(runs) == 4 * 3
    for name, row in result["peers"].items():
        assert row["status"] == "ok" and len(row["cpu_samples_ms"]) == 3, name  # run 0 primes the caches
    commands = sequences.turntable_commands(Path("s.toml"), tmp_path, ["fake"])
    assert "--writer project" in " ".join(commands["fake_same_png"]) and "--writer" not in commands["fake"]


def test_warm_start_cpu_is_the_median_of_the_warm_runs_without_the_priming_one(monkeypatch):
    import resource

    # The priming run 1 s, three cold runs 0.5 s, three warm runs 0.10, 0.12 and 0.14 s of CPU.
    fake, usage = _fake_process(1, cpu_s=[1.0, 0.5, 0.5, 0.5, 0.10, 0.12, 0.14])
    monkeypatch.setattr(harness.subprocess, "run", fake)
    monkeypatch.setattr(resource, "getrusage", usage)
    result = harness.measure_starts([], reps=3, log=lambda _: None)
    assert result["warm"]["ours"]["cpu_ms"] == pytest.approx(120.0)
    assert len(result["warm"]["ours"]["samples_ms"]) == len(result["cold"]["ours"]["samples_ms"]) == 3


@pytest.mark.parity
def test_the_ours_peer_recorded_again_after_a_view_keeps_its_device_time(vulkan, monkeypatch):
    """A turntable view the recorded frames cannot take (another cull decision, an object leaving the view)
    records both again: the timed one and the one with timestamps, whose device time stays lavapipe's."""
    from renderer.bench.peer_ours import OursPeer

    peer = OursPeer()
    peer.renderer = vulkan
    frame = peer.prepare(cases.small_scene())
    try:
        first = frame.device_time()
        old = frame.frame, frame.timestamped
        for recorded in old:
            monkeypatch.setattr(recorded, "update", lambda scene: False)
        frame.update(cases.small_scene().at_frame(1, 4, 90.0))
        assert frame.frame is not old[0] and frame.timestamped is not old[1]
        assert first > 0 and frame.device_time() > 0
        assert np.array_equal(frame.render(), np.asarray(vulkan.render(cases.small_scene().at_frame(1, 4, 90.0))
                                                         .image))
    finally:
        frame.close()
