"""Two lavapipe generations: choosing the driver, recording it, and the reference's rules per generation.

Runs on whichever driver the suite runs on (scripts/test.sh runs it on every lavapipe it can select):
the rule-set tests check that the device's own rules reproduce it exactly where the other generation's
rules do not, so each rule is shown to be needed and right on both drivers.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from reference import rules
from renderer import drivers
from renderer.errors import InputError
from renderer.parity import compare_backends
from renderer.scene import parse_scene

pytestmark = [pytest.mark.unit, pytest.mark.parity]  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
# The release's second generation (scripts/drivers.sh: mesa-25.0 on Debian 12, mesa-26.1 on Debian 13).
PROJECT = next(iter(drivers.installed().items()), None)
needs_project = pytest.mark.skipif(PROJECT is None, reason="scripts/drivers.sh has installed no second lavapipe")


def _cli(*args, env=None):
    full = dict(os.environ, **(env or {}))
    for name in ("RENDERER_DRIVER", "VK_DRIVER_FILES"):
        if env is None or name not in env:
            full.pop(name, None)
    return subprocess.run([sys.executable, "-m", "renderer", *args], capture_output=True, text=True, env=full,
                          cwd=ROOT, timeout=60)


def test_resolve_names_paths_and_folders(tmp_path):
    system = drivers.system_icd()
    assert drivers.resolve("system") == system
    assert drivers.resolve(str(system)) == system.resolve()
    folder = tmp_path / "custom"
    folder.mkdir()
    (folder / "lvp_icd.x86_64.json").write_text("{}")
    assert drivers.resolve(str(folder)) == (folder / "lvp_icd.x86_64.json").resolve()
    with pytest.raises(InputError, match="'nope' is neither a driver name"):
        drivers.resolve("nope")


def test_the_option_wins_over_the_environment_and_the_environment_over_the_loaders_variables(tmp_path,
                                                                                             monkeypatch):
    """cli.md: `--driver` or `RENDERER_DRIVER` chooses the driver; the loader's own variables stand only when
    neither is given. An explicit choice (the option, the API's driver=) is the one taken, whatever the
    environment holds: a RENDERER_DRIVER naming no driver does not matter then."""
    other = tmp_path / "other"
    other.mkdir()
    (other / "lvp_icd.x86_64.json").write_text("{}")
    chosen = str((other / "lvp_icd.x86_64.json").resolve())
    system = str(drivers.system_icd())

    def selected(spec, environment, loader=None):
        for name in (*drivers.LOADER_VARIABLES, "RENDERER_DRIVER"):
            monkeypatch.setenv(name, "")  # recorded, so that what select() sets is undone after the test
            monkeypatch.delenv(name)
        if environment is not None:
            monkeypatch.setenv("RENDERER_DRIVER", environment)
        if loader is not None:
            monkeypatch.setenv("VK_ICD_FILENAMES", loader)
        drivers.select(spec)
        return {name: os.environ.get(name) for name in (*drivers.LOADER_VARIABLES, "RENDERER_DRIVER")}

    both = dict.fromkeys(drivers.LOADER_VARIABLES, chosen)
    for environment in (None, "nope", "system"):
        assert selected(str(other), environment) == {**both, "RENDERER_DRIVER": chosen}
        assert selected(str(other), environment, loader="/elsewhere.json") == {**both, "RENDERER_DRIVER": chosen}
    assert selected(None, str(other), loader="/elsewhere.json") == {**both, "RENDERER_DRIVER": chosen}
    assert selected(None, None, loader="/elsewhere.json") == {"VK_DRIVER_FILES": None,
                                                              "VK_ICD_FILENAMES": "/elsewhere.json",
                                                              "RENDERER_DRIVER": None}
    assert selected(None, None) == {**dict.fromkeys(drivers.LOADER_VARIABLES, system), "RENDERER_DRIVER": None}
    with pytest.raises(InputError, match="RENDERER_DRIVER: 'nope' is neither a driver name"):
        selected(None, "nope")


@pytest.mark.parametrize("names, found", [
    (["lvp_icd.x86_64.json"], "lvp_icd.x86_64.json"),  # Debian 12's package
    (["lvp_icd.json"], "lvp_icd.json"),  # Debian 13's package
    (["lvp_icd.i686.json", "lvp_icd.json"], "lvp_icd.json"),  # another architecture's is last
    (["lvp_icd.i686.json", "lvp_icd.json", "lvp_icd.x86_64.json"], "lvp_icd.x86_64.json"),
    (["radeon_icd.json"], None),
])
def test_the_system_icd_is_found_by_any_lavapipe_name(tmp_path, monkeypatch, names, found):
    if os.uname().machine != "x86_64" and found == "lvp_icd.x86_64.json":
        found = "lvp_icd.json"
    for name in names:
        (tmp_path / name).write_text("{}")
    monkeypatch.setattr(drivers, "SYSTEM_ICD_DIR", tmp_path)
    assert drivers.system_icd() == (tmp_path / found if found else None)
    monkeypatch.setenv("RENDERER_DRIVERS_DIR", str(tmp_path / "none"))
    assert drivers.suite_icds() == ([tmp_path / found] if found else [])
    if found:
        assert drivers.resolve("system") == tmp_path / found


def test_the_suite_runs_on_the_system_driver_then_each_project_driver(tmp_path, monkeypatch):
    for name in ("mesa-26.1", "mesa-25.0"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "lvp_icd.json").write_text("{}")
        (tmp_path / name / ".complete").touch()
    monkeypatch.setenv("RENDERER_DRIVERS_DIR", str(tmp_path))
    proc = subprocess.run([sys.executable, "-m", "renderer.drivers", "--suite-icds"], capture_output=True,
                          text=True, env=dict(os.environ), timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == [str(p) for p in (drivers.system_icd(), tmp_path / "mesa-25.0" / "lvp_icd.json",
                                                         tmp_path / "mesa-26.1" / "lvp_icd.json") if p is not None]


def test_a_partial_unpack_is_no_driver(tmp_path, monkeypatch):
    (tmp_path / "mesa-9.9").mkdir()
    (tmp_path / "mesa-9.9" / "lvp_icd.x86_64.json").write_text("{}")
    monkeypatch.setenv("RENDERER_DRIVERS_DIR", str(tmp_path))
    assert drivers.installed() == {}
    (tmp_path / "mesa-9.9" / ".complete").touch()
    assert list(drivers.installed()) == ["mesa-9.9"]


@pytest.mark.parametrize("args, env, where", [(["info", "--driver", "nope"], None, "--driver"),
                                              (["info"], {"RENDERER_DRIVER": "nope"}, "RENDERER_DRIVER")])
def test_an_unknown_driver_is_one_line_and_exit_2(args, env, where):
    proc = _cli(*args, env=env)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: command line: {where}: 'nope'"), proc.stderr
    assert proc.stdout == ""


def test_info_names_the_driver_and_lists_project_drivers():
    proc = _cli("info", "--json", "--driver", "system")
    assert proc.returncode == 0, proc.stderr
    info = json.loads(proc.stdout)
    assert info["driver"] == "system" and info["driver_icd"] == str(drivers.system_icd())
    assert info["project_drivers"] == {name: str(icd) for name, icd in drivers.installed().items()}



@pytest.mark.parametrize("given", [None, "3"])
def test_lp_num_threads_defaults_to_the_core_count_and_a_users_value_stands(given):
    # docs/cli.md, "Drivers and threads": LP_NUM_THREADS defaults to the core count.
    env = {key: value for key, value in os.environ.items() if key not in ("LP_NUM_THREADS", "RENDERER_DRIVER")}
    if given is not None:
        env["LP_NUM_THREADS"] = given
    proc = subprocess.run([sys.executable, "-m", "renderer", "info", "--json"], capture_output=True, text=True,
                          env=env, cwd=ROOT, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["lp_num_threads"] == (given or str(os.cpu_count()))

@needs_project
@pytest.mark.parametrize("how", ["--driver", "RENDERER_DRIVER", "VK_ICD_FILENAMES"])
def test_the_project_driver_is_selected_three_ways(how):
    name, icd = PROJECT
    env = {"VK_ICD_FILENAMES": str(drivers.system_icd())}
    args = ["info", "--json"]
    if how == "--driver":
        args += ["--driver", name]
    elif how == "RENDERER_DRIVER":
        env["RENDERER_DRIVER"] = name
    else:
        env["VK_ICD_FILENAMES"] = str(icd)
    proc = _cli(*args, env=env)
    assert proc.returncode == 0, proc.stderr
    info = json.loads(proc.stdout)
    assert info["driver"] == name and info["mesa_version"].startswith(name.removeprefix("mesa-") + "."), info
    assert rules.for_device(info).name == name


def test_rule_sets_are_chosen_by_version_and_unknown_ones_refused():
    assert rules.for_version("22.3.6") is rules.MESA_22_3
    assert rules.for_version("Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)") is rules.MESA_25_0
    for unmeasured in ("24.2.8", "25.1.0", "Mesa 23.0.4", "", "llvmpipe"):
        with pytest.raises(rules.UnknownGeneration, match="no rasterization rules for lavapipe"):
            rules.for_version(unmeasured)


def test_reports_record_the_driver_and_the_rule_set(vulkan):
    from renderer.bench.peer_ours import OursPeer
    from renderer.environment import environment
    from renderer.equivalence import compare_scene

    env = environment(vulkan.ctx.device_info())
    # The one name of the ICD this process renders with: the system's, a project driver's, else custom.
    icd = drivers.in_use()
    known = {"system": drivers.system_icd(), **drivers.installed()}
    names = [name for name, path in known.items() if path is not None and path.resolve() == icd.resolve()]
    assert env["driver_icd"] == str(icd) and env["driver"] == (names[-1] if names else "custom")
    scene = parse_scene(LINE.format(samples=1, p0=(3.0, 4.0), p1=(20.0, 9.0)), "line.toml")
    result = compare_scene(scene, vulkan)
    own = rules.for_renderer(vulkan)
    assert result.report()["environment"]["reference_rules"] == own.name
    assert result.table().splitlines()[0].startswith(f"reference rules: {own.name} ")
    peer = OursPeer()
    try:
        assert peer.open()["driver"] == env["driver"]
    finally:
        peer.close()


LINE = """
[output]
width = 32
height = 32
samples = {samples}
[camera]
projection = "screen"
[[objects]]
topology = "line_list"
vertices = [[{p0[0]}, {p0[1]}, 0.5], [{p1[0]}, {p1[1]}, 0.5]]
colors = [[1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0]]
"""

# The unclipped fan edge passes exactly through pixel (9, 29)'s center: clipped at y = 32 (22.3, and any
# render with a depth buffer or several attachments) the snapped edge misses it; in 25.0's linear mode
# the triangle is not clipped in x/y and the tie is covered by the top-left rule.
FAN = """
[output]
width = 32
height = 32
[camera]
projection = "screen"
[render]
depth_test = false
[[objects]]
topology = "triangle_fan"
vertices = [[4.0, 23.5, 0.87], [-1.0, 11.0, 0.44], [19.0, 22.0, 0.88], [15.0, 35.5, 0.58], [11.0, 9.5, 0.42]]
colors = [[1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1], [1, 1, 0, 1], [0, 1, 1, 1]]
"""

CASES = {
    # rule: scene whose coverage depends on it
    "linear_rgba8": FAN,
    "line_clip_xy": LINE.format(samples=4, p0=(-3.2, 5.0), p1=(12.0, -6.0)),
    "iround_half_even": LINE.format(samples=4, p0=(7.078125, 7.259765625), p1=(17.85546875, 18.455078125)),
    # A color ramp along a 4x line: read half a pixel along it, or not (its coverage is the same).
    "msaa_line_plane_slip": LINE.format(samples=4, p0=(3.0, 4.0), p1=(20.0, 9.0)),
    # Vertex colors of triangles in perspective at 4x, read at partly covered pixels' centroids (rgba32f keeps
    # the last bit): times a w read at the pixel centre, or at the centroid (renderer calibrate's own probe).
    "centroid_w_at_center": None,
}


def test_no_frame_the_renderer_draws_takes_the_linear_path(vulkan):
    """The fan's frame alone (rgba8, one sample, no depth test) is drawn on llvmpipe's linear path where
    this generation has one; the renderer's own frame carries the guard depth attachment and is drawn as
    the reference draws by default, clipped as compare's capture variant is."""
    own = rules.for_renderer(vulkan)
    scene = parse_scene(FAN, "fan.toml")
    guarded = compare_backends(scene, vulkan, generation=own)
    assert guarded["coverage_mismatches"] == 0 and guarded["max_level_difference"] == 0
    alone = vulkan.render(scene, linear_path=True).image
    assert (alone != guarded["images"]["vulkan"]).any() == own.linear_rgba8
    for linear_path in (False, True):
        frame = vulkan.prepare(scene, linear_path=linear_path)
        try:
            assert frame.key.guard_depth is not linear_path
        finally:
            frame.destroy()


@pytest.mark.parametrize("rule", sorted(CASES))
def test_each_rule_is_needed_and_right_on_this_driver(vulkan, rule):
    from dataclasses import replace

    from renderer.calibration import search

    own = rules.for_renderer(vulkan)
    scene = search.centroid_probe_scene() if CASES[rule] is None else parse_scene(CASES[rule], f"{rule}.toml")
    # Drawn as lavapipe draws a frame alone (no guard against its linear path): the rules describe lavapipe.
    exact = compare_backends(scene, vulkan, generation=own, linear_path=True)
    assert exact["coverage_mismatches"] == 0 and exact["max_level_difference"] == 0, exact["coverage_mismatch_pixels"]
    flipped = replace(own, **{rule: not getattr(own, rule)})
    wrong = compare_backends(scene, vulkan, generation=flipped, linear_path=True)
    assert wrong["coverage_mismatches"] > 0 or wrong["max_level_difference"] > 0, \
        f"{rule} flipped still reproduces {own.name} here"


@pytest.mark.parametrize("driver_info, mesa, llvm", [
    ("Mesa 22.3.6 (LLVM 15.0.6)", "22.3.6", "15.0.6"),
    ("Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)", "25.0.7", "15.0.6"),
    ("Mesa 26.1.6-1~bpo13+1 (LLVM 19.1.7)", "26.1.6", "19.1.7"),
    ("Mesa 26.2.0-devel (git-1a2b3c4d) (LLVM 20.1.0)", "26.2.0-devel", "20.1.0"),
    ("Mesa 26.1.0-rc2 (LLVM 19.1.7)", "26.1.0-rc2", "19.1.7"),
    ("Mesa 25.0 (LLVM 15)", "25.0", "15"),
])
def test_the_versions_are_read_whole_from_every_form_of_driver_info(driver_info, mesa, llvm):
    """docs/drivers.md: `renderer info` prints the device's `driver_info` and `mesa_version` (the upstream
    version, without the Debian revision; a development or release-candidate build keeps its suffix)."""
    from renderer.environment import environment

    env = environment({"driver_info": driver_info, "device": "llvmpipe (LLVM x, 256 bits)"})
    assert (env["mesa_version"], env["llvm_version"]) == (mesa, llvm)


def test_the_recorded_api_version_is_major_minor_patch(vulkan):
    """device_info's api_version (goldens, reports, bench JSON): VK_API_VERSION_MAJOR.MINOR.PATCH of the
    device, the minor from its 10 bits: lavapipe reports Vulkan 1.3 or 1.4."""
    major, minor, patch = (int(part) for part in vulkan.ctx.device_info()["api_version"].split("."))
    assert major == 1 and minor in (3, 4) and 0 < patch < 4096
