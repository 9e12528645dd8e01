"""renderer calibrate (renderer/calibration): the reference's rules found for a driver treated as unmeasured.

Runs on whichever driver the suite runs on: with its measured rule set hidden (RENDERER_RULES_UNMEASURED),
the search must find a combination of switches equal to the measured one on every probe, record it under
the driver's identity, and compare must then accept the driver and say so; a reference made to differ in a
way no switch covers must be refused, naming the probes that differ.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from reference import rules
from renderer.calibration import search as calibration
from renderer.environment import environment
from renderer.equivalence import compare_scene
from renderer.scene import parse_scene

pytestmark = [pytest.mark.parity]  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
TRIANGLE = """
[output]
width = 24
height = 20
[camera]
projection = "screen"
[[objects]]
topology = "triangle_list"
vertices = [[2.0, 3.0, 0.5], [21.5, 6.25, 0.5], [7.0, 18.0, 0.5]]
colors = [[1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1]]
"""


@pytest.fixture
def unmeasured(vulkan, tmp_path, monkeypatch):
    """This driver with its measured rules hidden, and a cache of its own."""
    own = rules.for_renderer(vulkan)
    monkeypatch.setenv("RENDERER_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("RENDERER_RULES_UNMEASURED", own.name)
    return own


def test_the_dot_order_is_the_generations_on_this_driver(vulkan):
    own = rules.for_renderer(vulkan)
    probe = calibration.math_probe(vulkan)
    assert probe.mismatches(own) == 0
    assert probe.mismatches(replace(own, dot_last_first=not own.dot_last_first)) > 0


def test_calibration_finds_the_measured_rules_and_compare_accepts_the_driver(vulkan, unmeasured, monkeypatch):
    # The sweep's cases that tell every switch apart (clipped 1x fans without depth: linear_rgba8; lines
    # leaving the frame: line_clip_xy; lines and points at ties: iround_half_even; 4x lines:
    # msaa_line_plane_slip; the math probe: dot_last_first), not all 56, to keep the suite quick.
    kept = [c for c in calibration.sweep_cases() if c[1] in ("triangle_fan", "line_list", "point_list")]
    monkeypatch.setattr(calibration, "sweep_cases", lambda: iter(kept))
    info = environment(vulkan.ctx.device_info())
    with pytest.raises(rules.UnknownGeneration, match="run `renderer calibrate`"):
        rules.for_device(info)
    result = calibration.calibrate(vulkan, seeds=1)
    assert result.chosen is not None
    switches = calibration.switches()
    assert {n: getattr(result.chosen, n) for n in switches} == {n: getattr(unmeasured, n) for n in switches}
    assert result.chosen in result.exact or any(
        all(getattr(c, n) == getattr(unmeasured, n) for n in switches) for c in result.exact)
    path = calibration.save(result)
    record = json.loads(path.read_text())
    assert record["key"] == calibration.identity_key(info) and record["probes"]["shader_math"] == 1
    found = rules.for_device(info)
    assert found.name == f"calibrated-mesa-{unmeasured.series[0]}.{unmeasured.series[1]}" and found.calibrated
    table = compare_scene(parse_scene(TRIANGLE, "tri.toml"), vulkan)
    assert table.equivalent
    first = table.table().splitlines()[0]
    assert first.startswith(f"reference rules: {found.name} ") and "calibrated on this driver from" in first


def test_a_record_for_another_driver_or_a_damaged_one_is_not_used(vulkan, unmeasured):
    info = environment(vulkan.ctx.device_info())
    folder = calibration.calibrations_dir()
    folder.mkdir(parents=True)
    good = {"schema": 1, "key": calibration.identity_key(info),
            "rules": {n: getattr(unmeasured, n) for n in calibration.switches()}, "probes": {}}
    path = folder / f"{calibration.identity_key(info)}.json"
    for damaged in ({**good, "key": "0" * 24}, {**good, "rules": {"line_clip_xy": True}},
                    {**good, "rules": dict.fromkeys(calibration.switches(), 1)}, {**good, "schema": 2}):
        path.write_text(json.dumps(damaged))
        assert rules.calibrated(info) is None
    path.write_text("{not json")
    assert rules.calibrated(info) is None
    path.write_text(json.dumps(good))
    assert rules.calibrated(info) is not None
    other = dict(info, driver_info=info["driver_info"] + " (another build)")
    assert rules.calibrated(other) is None  # keyed by identity: another build has its own record


def test_a_driver_no_switch_reproduces_is_refused_with_its_probes(vulkan, unmeasured, monkeypatch):
    # The reference made to differ from the driver where no switch reaches: pow through numpy's, not
    # lavapipe's polynomials. Only two sweep cases, to keep it quick: the refusal is about the math probe.
    from reference import shaders

    cases = list(calibration.sweep_cases())[:2]
    monkeypatch.setattr(calibration, "sweep_cases", lambda: iter(cases))
    # Every candidate is out at the math probe, so the closest is the preferred generation's switches: the
    # rasterization probes must be ones every generation draws alike (1x triangles; not the centroid probe,
    # which tells 26.1 from the 25.0 preferred when 26.1's rules are hidden).
    monkeypatch.setattr(calibration, "centroid_probe_scene", lambda: calibration.sweep_scene(*cases[0][1:], 1))
    def numpy_pow(x, y):
        with np.errstate(over="ignore"):
            return np.power(np.asarray(x, np.float32), np.asarray(y, np.float32))

    monkeypatch.setattr(shaders, "pow", numpy_pow)
    result = calibration.calibrate(vulkan, seeds=1)
    assert result.chosen is None and not result.exact
    name, row = result.closest()
    differing = [p for p in result.probes if row[p.label]]
    assert [p.stage for p in differing] == ["vertex"] and "shader math" in differing[0].label
    assert all(row[p.label] == 0 for p in result.probes if p.stage == "rasterization")


def test_the_command_line_refuses_bad_options_and_forgets(tmp_path):
    env = dict(os.environ, RENDERER_CACHE_DIR=str(tmp_path))
    proc = subprocess.run([sys.executable, "-m", "renderer", "calibrate", "--seeds", "0"], capture_output=True,
                          text=True, env=env, cwd=ROOT, timeout=120)
    assert proc.returncode == 2 and proc.stderr.strip() == "error: command line: --seeds: must be >= 1, got 0"
    proc = subprocess.run([sys.executable, "-m", "renderer", "calibrate", "--forget"], capture_output=True,
                          text=True, env=env, cwd=ROOT, timeout=120)
    assert proc.returncode == 0 and "no calibration recorded" in proc.stdout, proc.stderr


def _calibrate_command(capsys, *args) -> tuple[int, list[str]]:
    from renderer.cli import main

    code = main(["calibrate", "--seeds", "1", *args])
    return code, capsys.readouterr().out.splitlines()


def test_the_command_records_what_it_finds_and_forgets_what_no_longer_holds(vulkan, unmeasured, monkeypatch,
                                                                             capsys):
    # docs/drivers.md: found, the rule set is recorded and compare accepts the driver (exit 0); not found,
    # the differing probes are printed with their stage and count, any record for the driver is removed
    # (an earlier calibration no longer holds) and compare keeps refusing it (exit 1).
    from reference import shaders

    kept = [c for c in calibration.sweep_cases() if c[1] in ("triangle_fan", "line_list", "point_list")]
    monkeypatch.setattr(calibration, "sweep_cases", lambda: iter(kept))
    info = environment(vulkan.ctx.device_info())
    record = calibration.calibrations_dir() / f"{calibration.identity_key(info)}.json"
    code, lines = _calibrate_command(capsys)
    assert code == 0 and record.is_file()
    assert lines[-2].endswith(f"is recorded in {record}")
    assert lines[-1] == "renderer compare now accepts this driver and says its rules were calibrated"
    assert rules.for_device(info).calibrated

    def numpy_pow(x, y):
        with np.errstate(over="ignore"):
            return np.power(np.asarray(x, np.float32), np.asarray(y, np.float32))

    monkeypatch.setattr(shaders, "pow", numpy_pow)
    code, lines = _calibrate_command(capsys)
    assert code == 1 and not record.exists()
    at = next(i for i, line in enumerate(lines) if "reproduces this driver" in line)
    assert lines[at].startswith(f"calibrate: no combination of the reference's {len(calibration.switches())} "
                                "switches reproduces this driver")
    named = lines[at + 1:-1]
    assert named and all(re.fullmatch(r"  (rasterization|vertex): .+: [1-9][0-9]* elements", line) for line in named)
    assert any(line.startswith("  vertex: shader math") for line in named)
    assert lines[-1] == "renderer compare keeps refusing this driver"
    with pytest.raises(rules.UnknownGeneration):
        rules.for_device(info)


@pytest.mark.parametrize("series, preferred", [((22, 3), (22, 3)), ((25, 0), (25, 0)), ((26, 1), (26, 1)),
                                               ((24, 2), (22, 3)), ((25, 3), (25, 0)), ((27, 0), (26, 1)),
                                               ((21, 0), (22, 3)), ((22, 2), (22, 3))])
def test_among_equally_exact_rule_sets_the_nearest_not_newer_is_preferred(series, preferred):
    """docs/drivers.md: the calibration prefers the newest measured generation not newer than the device (its
    own when it is one), else the oldest: at, between, beyond and before the measured ones."""
    from renderer.calibration.search import _nearest_measured

    assert [r.series for r in rules.measured_rule_sets()] == [(22, 3), (25, 0), (26, 1)]
    assert _nearest_measured(series).series == preferred


@pytest.mark.parametrize("options, seeds", [([], 2), (["--seeds", "1"], 1), (["--seeds", "3"], 3)])
def test_calibrate_runs_two_seeds_per_case_unless_told(monkeypatch, capsys, options, seeds):
    """docs/drivers.md: the measured figures are 2 seeds, 114 probes: `renderer calibrate` without --seeds
    runs two scenes per case. The search itself is replaced: what is checked is what the command asks of it."""
    from renderer.calibration import search
    from renderer.cli import main

    asked = []

    def calibrate(renderer, seeds, scenes, progress):
        asked.append((seeds, scenes))
        raise RuntimeError("stopped here")

    monkeypatch.setattr(search, "calibrate", calibrate)
    monkeypatch.delenv("RENDERER_DEBUG", raising=False)
    assert main(["calibrate", *options]) == 1
    assert asked == [(seeds, [])]
    assert "stopped here" in capsys.readouterr().err


@pytest.mark.unit
@pytest.mark.parametrize("mesa", ["22.3.6", "25.0.7", "26.1.2", "25.3.0"])
def test_when_every_candidate_reproduces_the_probes_the_preferred_generations_switches_are_chosen(
        monkeypatch, mesa):
    """docs/drivers.md: among exact switch combinations the calibration records the preferred generation's
    (the nearest measured one not newer than the device): the candidates are tried nearest it first."""
    import types

    from renderer.calibration import search

    class Probe:
        label, stage = "every candidate alike", "rasterization"

        def mismatches(self, candidate):
            return 0

    monkeypatch.setattr(search, "render_probes", lambda renderer, seeds, scenes: [Probe()])
    monkeypatch.setattr("renderer.environment.environment", lambda info: info)
    device = types.SimpleNamespace(ctx=types.SimpleNamespace(device_info=lambda: {
        "mesa_version": mesa, "driver_info": f"Mesa {mesa}"}))
    result = search.calibrate(device, seeds=1)
    series = tuple(int(v) for v in mesa.split(".")[:2])
    preferred = search._nearest_measured(series)
    assert len(result.exact) == len(search.candidates(series)) > 1
    assert {n: getattr(result.chosen, n) for n in search.switches()} == {
        n: getattr(preferred, n) for n in search.switches()}
