"""Tests for the golden-image pytest plugin (renderer.pytest_plugin).

Each test builds a small project with pytester and runs pytest inside it: the
missing-golden, update, pass and fail paths, the options, the artifacts and
the index.html summary, and (when pytest-xdist is installed) a -n 2 run.
"""

from __future__ import annotations

import json
import os
import sys
import types
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest
from PIL import Image as PILImage

pytest_plugins = ["pytester"]


def _entry_point_active() -> bool:
    return any(ep.name == "renderer_goldens" for ep in metadata.entry_points(group="pytest11"))


# Loading the plugin twice (entry point and -p) is an error, so name it only when not installed.
PLUGIN_ARGS = [] if _entry_point_active() else ["-p", "renderer.pytest_plugin"]
REPO = Path(__file__).resolve().parents[1]

TEST_FILE = """
import json
import pathlib
import numpy as np

def image():
    a = np.zeros((16, 20, 4), np.uint8)
    a[..., 3] = 255
    a[4:10, 5:15, 0] = 200
    spec = json.loads((pathlib.Path(__file__).parent / "delta.json").read_text())
    for x, y, v in spec["pixels"]:
        a[y, x, 1] = v
    return a

def test_sphere(golden_image):
    golden_image.check(image(), name="sphere", threshold=THRESHOLD, max_bad=MAXBAD)
"""


def make_project(pytester: pytest.Pytester, threshold=0, max_bad="0", ini: str = "") -> None:
    pytester.makeini("[pytest]\n" + ini)
    pytester.makepyfile(test_golden=TEST_FILE.replace("THRESHOLD", repr(threshold))
                        .replace("MAXBAD", repr(max_bad)))
    set_pixels(pytester, [])


def set_pixels(pytester: pytest.Pytester, pixels) -> None:
    (pytester.path / "delta.json").write_text(json.dumps({"pixels": pixels}))


def run(pytester: pytest.Pytester, *args) -> pytest.RunResult:
    return pytester.runpytest(*PLUGIN_ARGS, "-p", "no:cacheprovider", *args)


def test_missing_golden_fails_and_says_how_to_create_it(pytester):
    make_project(pytester)
    result = run(pytester)
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*golden image 'sphere' is missing*--update-goldens*"])
    results = pytester.path / "tests" / "results"
    assert (results / "sphere.actual.png").is_file()
    assert "missing" in (results / "index.html").read_text()
    assert not (pytester.path / "tests" / "goldens").exists()


def test_update_then_pass_then_fail(pytester):
    make_project(pytester)
    result = run(pytester, "--update-goldens")
    result.assert_outcomes(passed=1)
    golden = pytester.path / "tests" / "goldens" / "sphere.png"
    arr = np.asarray(PILImage.open(golden))
    assert arr.shape == (16, 20, 4) and arr[5, 6, 0] == 200
    meta = json.loads((golden.parent / "sphere.json").read_text())
    assert meta["file"] == "sphere.png" and meta["environment"]["python"] == sys.version.split()[0]
    assert meta["test"] == "test_golden.py::test_sphere"

    result = run(pytester)
    result.assert_outcomes(passed=1)
    index = (pytester.path / "tests" / "results" / "index.html").read_text()
    assert "passed" in index and "failed</td>" not in index

    set_pixels(pytester, [[1, 2, 9]])
    result = run(pytester)
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*golden image 'sphere' differs*1 bad pixels of 320*"])
    results = pytester.path / "tests" / "results"
    for suffix in ("actual.png", "expected.png", "diff.png", "json", "html"):
        assert (results / f"sphere.{suffix}").is_file(), suffix
    data = json.loads((results / "sphere.json").read_text())
    assert data["bad_pixels"] == 1 and data["max_abs"] == 9 and data["equal"] is False
    assert data["test"] == "test_golden.py::test_sphere"
    actual = np.asarray(PILImage.open(results / "sphere.actual.png"))
    assert actual[2, 1, 1] == 9
    index = (results / "index.html").read_text()
    assert "failed" in index and 'href="sphere.html"' in index
    # The golden itself is untouched by a failing run.
    assert np.asarray(PILImage.open(golden))[2, 1, 1] == 0

    # Fixing the image passes again and clears the previous run's artifacts.
    set_pixels(pytester, [])
    run(pytester).assert_outcomes(passed=1)
    assert not (results / "sphere.actual.png").exists()
    assert not (results / "sphere.diff.png").exists()


def test_update_overwrites_only_what_is_out_of_tolerance(pytester):
    make_project(pytester, threshold=5)
    run(pytester, "--update-goldens").assert_outcomes(passed=1)
    golden = pytester.path / "tests" / "goldens" / "sphere.png"
    set_pixels(pytester, [[0, 0, 4]])  # within tolerance: golden kept as it was
    run(pytester, "--update-goldens").assert_outcomes(passed=1)
    assert np.asarray(PILImage.open(golden))[0, 0, 1] == 0
    set_pixels(pytester, [[0, 0, 40]])
    run(pytester).assert_outcomes(failed=1)
    run(pytester, "--update-goldens").assert_outcomes(passed=1)
    assert np.asarray(PILImage.open(golden))[0, 0, 1] == 40
    run(pytester).assert_outcomes(passed=1)


def test_threshold_and_max_bad_percent(pytester):
    make_project(pytester, threshold=3, max_bad="1%")  # 1% of 320 pixels = 3
    run(pytester, "--update-goldens").assert_outcomes(passed=1)
    set_pixels(pytester, [[0, 0, 50], [1, 0, 50], [2, 0, 50], [3, 0, 3]])
    run(pytester).assert_outcomes(passed=1)
    set_pixels(pytester, [[0, 0, 50], [1, 0, 50], [2, 0, 50], [3, 0, 4]])
    result = run(pytester)
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*4 bad pixels of 320 (allowed 3, threshold 3 levels)*"])


def test_golden_dir_ini_and_results_option(pytester):
    make_project(pytester, ini="golden_dir = refs/images\n")
    run(pytester, "--update-goldens").assert_outcomes(passed=1)
    assert (pytester.path / "refs" / "images" / "sphere.png").is_file()
    assert not (pytester.path / "tests" / "goldens").exists()
    set_pixels(pytester, [[3, 3, 1]])
    run(pytester, "--golden-results", "out/res").assert_outcomes(failed=1)
    assert (pytester.path / "out" / "res" / "sphere.diff.png").is_file()
    assert (pytester.path / "out" / "res" / "index.html").is_file()
    assert not (pytester.path / "tests" / "results" / "sphere.diff.png").exists()


def test_float_and_16bit_goldens_keep_their_precision(pytester):
    pytester.makeini("[pytest]\n")
    pytester.makepyfile(test_formats="""
import os
import numpy as np

DELTA = float(open(os.path.join(os.path.dirname(__file__), "delta.txt")).read())

def test_float(golden_image):
    a = np.linspace(0, 1, 48, dtype=np.float32).reshape(4, 4, 3)
    a[0, 0, 0] += DELTA
    golden_image.check(a, name="hdr/float")

def test_u16(golden_image):
    a = (np.arange(48, dtype=np.uint16).reshape(4, 4, 3) * 1000)
    a[1, 1, 1] += int(DELTA * 65535)
    golden_image.check(a, name="u16")
""")
    (pytester.path / "delta.txt").write_text("0")
    run(pytester, "--update-goldens").assert_outcomes(passed=2)
    goldens = pytester.path / "tests" / "goldens"
    stored = np.load(goldens / "hdr" / "float.npy")
    assert stored.dtype == np.float32 and stored[3, 3, 2] == np.float32(1.0)
    (pytester.path / "delta.txt").write_text(str(1 / 65535))  # far below one 8-bit level
    result = run(pytester)
    result.assert_outcomes(failed=2)  # threshold 0: a 16-bit step is still a difference
    assert (pytester.path / "tests" / "results" / "hdr" / "float.actual.npy").is_file()


def test_scene_path_uses_render_file_and_environment_hook(pytester, monkeypatch):
    fake = types.ModuleType("renderer.api")
    calls = []

    def render_file(path):
        calls.append(Path(path).name)
        a = np.zeros((8, 8, 4), np.uint8)
        a[2:6, 2:6] = 255
        return a

    fake.render_file = render_file
    fake.environment = lambda: {"device": "lavapipe (fake)", "vulkan": "1.3"}
    monkeypatch.setitem(sys.modules, "renderer.api", fake)
    pytester.makeini("[pytest]\n")
    (pytester.path / "box.toml").write_text("# a scene\n")
    pytester.makepyfile(test_scene="""
import pathlib

def test_box(golden_image):
    golden_image.check(pathlib.Path(__file__).parent / "box.toml", name="box")
""")
    run(pytester, "--update-goldens").assert_outcomes(passed=1)
    meta = json.loads((pytester.path / "tests" / "goldens" / "box.json").read_text())
    assert meta["environment"]["renderer"] == {"device": "lavapipe (fake)", "vulkan": "1.3"}
    run(pytester).assert_outcomes(passed=1)
    assert calls == ["box.toml", "box.toml"]


def test_duplicate_golden_names_are_rejected(pytester):
    pytester.makeini("[pytest]\n")
    pytester.makepyfile(test_dup="""
import numpy as np

def test_a(golden_image):
    golden_image.check(np.zeros((2, 2), np.uint8), name="same")

def test_b(golden_image):
    golden_image.check(np.zeros((2, 2), np.uint8), name="same")
""")
    result = run(pytester, "--update-goldens")
    result.assert_outcomes(passed=1, failed=1)
    result.stdout.fnmatch_lines(["*golden name 'same' is used twice*"])


def test_under_xdist_the_controller_merges_worker_records(pytester, monkeypatch):
    pytest.importorskip("xdist")
    pytester.makeini("[pytest]\n")
    pytester.makepyfile(test_many="""
import os
import numpy as np
import pytest

CHANGED = os.path.exists(os.path.join(os.path.dirname(__file__), "changed"))

@pytest.mark.parametrize("i", range(4))
def test_img(golden_image, i):
    a = np.full((6, 6, 3), 10 * i, np.uint8)
    if CHANGED and i % 2:
        a[0, 0] = 255
    golden_image.check(a, name=f"img{i}")
""")
    env_path = os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")]))
    monkeypatch.setenv("PYTHONPATH", env_path)
    args = [*PLUGIN_ARGS, "-p", "no:cacheprovider", "-n", "2"]
    pytester.runpytest_subprocess(*args, "--update-goldens").assert_outcomes(passed=4)
    (pytester.path / "changed").write_text("")
    result = pytester.runpytest_subprocess(*args)
    result.assert_outcomes(passed=2, failed=2)
    results = pytester.path / "tests" / "results"
    index = (results / "index.html").read_text()
    assert index.count("<tr class=") == 4
    assert "2 failed, 2 passed" in index
    assert (results / "img1.diff.png").is_file() and (results / "img3.diff.png").is_file()
    assert not (results / "img0.diff.png").exists()
