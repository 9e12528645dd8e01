"""Tests for the golden-image pytest plugin (renderer.pytest_plugin).

Each test builds a small project with pytester and runs pytest inside it: the
missing-golden, update, pass and fail paths, the options, the artifacts and
the index.html summary, and -n 2 runs (pytest-xdist, of the test extra). The
downstream-project tests lay out two test folders, each with a `test_same`
rendering its own scene, as a project using the plugin would.
"""

from __future__ import annotations

import json
import os
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest
from PIL import Image as PILImage

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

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
    assert not (pytester.path / "goldens").exists()
    assert not (results / ".run").exists()  # the per-check records are merged and removed
    assert json.loads((results / "results.json").read_text())["checks"][0]["status"] == "missing"


def test_update_then_pass_then_fail(pytester):
    make_project(pytester)
    result = run(pytester, "--update-goldens")
    result.assert_outcomes(passed=1)
    golden = pytester.path / "goldens" / "sphere.png"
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
    golden = pytester.path / "goldens" / "sphere.png"
    before = {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in golden.parent.iterdir()}
    set_pixels(pytester, [[0, 0, 4]])  # within tolerance: golden and its record kept as they were
    run(pytester, "--update-goldens").assert_outcomes(passed=1)
    assert {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in golden.parent.iterdir()} == before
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
    assert not (pytester.path / "goldens").exists()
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
    goldens = pytester.path / "goldens"
    stored = np.load(goldens / "hdr" / "float.npy")
    assert stored.dtype == np.float32 and stored[3, 3, 2] == np.float32(1.0)
    (pytester.path / "delta.txt").write_text(str(1 / 65535))  # far below one 8-bit level
    result = run(pytester)
    result.assert_outcomes(failed=2)  # threshold 0: a 16-bit step is still a difference
    assert (pytester.path / "tests" / "results" / "hdr" / "float.actual.npy").is_file()


def test_environment_hook_is_recorded_beside_the_golden(pytester, monkeypatch):
    from renderer import environment

    monkeypatch.setattr(environment, "environment", lambda: {"device": "lavapipe (fake)", "vulkan": "1.3"})
    pytester.makeini("[pytest]\n")
    pytester.makepyfile(test_env="""
import numpy as np

def test_box(golden_image):
    golden_image.check(np.zeros((4, 4, 3), np.uint8), name="box")
""")
    run(pytester, "--update-goldens").assert_outcomes(passed=1)
    meta = json.loads((pytester.path / "goldens" / "box.json").read_text())
    assert meta["environment"]["renderer"] == {"device": "lavapipe (fake)", "vulkan": "1.3"}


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
    result.stdout.fnmatch_lines(["*error: golden name 'same' is used twice*"])


def test_under_xdist_the_controller_merges_worker_records(pytester, monkeypatch):
    import xdist  # noqa: F401 -- pytest-xdist is in the test extra: missing is a broken set-up, not a skip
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
    assert not (results / ".run").exists()


# ---- a downstream project: two test folders, each with a test_same ---------------------------

SCENE = """
[output]
width = 12
height = 10
background = [0.1, 0.1, 0.1, 1.0]
[camera]
projection = "screen"
[[objects]]
vertices = [[0, 0, 0.5], [12, 0, 0.5], [0, 10, 0.5]]
colors = [[{c}], [{c}], [{c}]]
"""

SAME = """
import pathlib

OPTIONS = {options}

def test_same(golden_image):
    golden_image.check(pathlib.Path(__file__).parent / "scene.toml", render_options=OPTIONS{extra})
"""


def downstream(pytester: pytest.Pytester, options="{'backend': 'reference'}", extra="", folders=None) -> Path:
    """proj/tests/{alpha,beta}/test_render.py (packages, same module name), each rendering its own scene."""
    tests = pytester.path / "proj" / "tests"
    for folder, colour in (folders or {"alpha": "1, 0, 0", "beta": "0, 0, 1"}).items():
        d = tests / folder
        d.mkdir(parents=True)
        (d / "__init__.py").write_text("")
        (d / "scene.toml").write_text(SCENE.format(c=colour))
        (d / "test_render.py").write_text(SAME.format(options=options, extra=extra))
    return tests


def run_in(pytester: pytest.Pytester, where: Path, *args) -> pytest.RunResult:
    os.chdir(where)
    return run(pytester, *args)


def test_downstream_goldens_are_qualified_and_found_beside_each_test(pytester):
    tests = downstream(pytester)
    run_in(pytester, tests.parent, "tests", "--update-goldens").assert_outcomes(passed=2)
    alpha = tests / "alpha" / "goldens" / "test_render.test_same.png"
    beta = tests / "beta" / "goldens" / "test_render.test_same.png"
    assert np.asarray(PILImage.open(alpha))[1, 1, 0] == 255 and np.asarray(PILImage.open(beta))[1, 1, 2] == 255
    meta = json.loads(alpha.with_suffix(".json").read_text())
    assert meta["test"] == "tests/alpha/test_render.py::test_same" and len(meta["pixel_sha256"]) == 64
    # From the parent folder, and from inside one test folder: the same goldens, found beside the tests.
    run_in(pytester, pytester.path, "proj/tests").assert_outcomes(passed=2)
    run_in(pytester, tests / "alpha", ".").assert_outcomes(passed=1)
    # One shared folder instead: default names carry the folder, so they still do not clash.
    run_in(pytester, tests.parent, "tests", "--golden-dir", "shared", "--update-goldens").assert_outcomes(passed=2)
    shared = tests.parent / "shared" / "tests"
    assert sorted(p.name for p in (shared / "alpha").iterdir()) == ["test_render.test_same.json",
                                                                    "test_render.test_same.png"]
    assert (shared / "beta" / "test_render.test_same.png").is_file()


def test_downstream_under_xdist_updates_are_stable_and_a_clash_is_an_error(pytester, monkeypatch):
    import xdist  # noqa: F401 -- pytest-xdist is in the test extra: missing is a broken set-up, not a skip
    tests = downstream(pytester)
    gamma = tests / "gamma"  # two modules of one folder giving the same explicit name
    gamma.mkdir()
    for module, value in (("test_one", 10), ("test_two", 200)):
        (gamma / f"{module}.py").write_text(
            "import numpy as np\n\ndef test_it(golden_image):\n"
            f"    golden_image.check(np.full((4, 4, 3), {value}, np.uint8), name='one')\n")
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")])))
    os.chdir(tests.parent)
    args = [*PLUGIN_ARGS, "-p", "no:cacheprovider", "-n", "2", "tests", "--update-goldens"]
    result = pytester.runpytest_subprocess(*args)
    result.assert_outcomes(passed=3, failed=1)
    result.stdout.fnmatch_lines(["*error: golden name 'one' is used twice*"])
    first = {p: p.read_bytes() for p in sorted(tests.glob("*/goldens/*"))}
    assert len(first) == 6  # alpha, beta and gamma's one golden, each with its record

    # Again: nothing churns, whichever of the clashing tests a worker runs first.
    result = pytester.runpytest_subprocess(*args)
    outcomes = result.parseoutcomes()
    assert outcomes.get("passed", 0) >= 2 and outcomes.get("failed", 0) >= 1
    assert outcomes.get("passed", 0) + outcomes.get("failed", 0) == 4
    result.stdout.fnmatch_lines(["*error: golden name 'one' is used twice*"])
    assert {p: p.read_bytes() for p in sorted(tests.glob("*/goldens/*"))} == first
    assert not (tests.parent / "tests" / "results" / ".run").exists()


def test_hash_mode_passes_on_the_recorded_hash_without_decoding_the_golden(pytester):
    make_project(pytester, threshold=2)
    run(pytester, "--update-goldens").assert_outcomes(passed=1)
    golden = pytester.path / "goldens" / "sphere.png"
    golden.write_bytes(b"\x89PNG\r\n\x1a\n not a png any more")  # decoding it now fails
    run(pytester, "--golden-pass-on-hash").assert_outcomes(passed=1)
    run(pytester).assert_outcomes(failed=1)
    run(pytester, "--update-goldens").assert_outcomes(passed=1)  # rewrites the unreadable golden
    set_pixels(pytester, [[0, 0, 2]])  # another hash: falls back to comparing, within tolerance
    result = run(pytester, "--golden-pass-on-hash")
    result.assert_outcomes(passed=1)
    records = json.loads((pytester.path / "tests" / "results" / "results.json").read_text())["checks"]
    assert records[0]["hash_matched"] is False and "0 bad pixels" in records[0]["summary"]
    set_pixels(pytester, [[0, 0, 3]])
    run(pytester, "--golden-pass-on-hash").assert_outcomes(failed=1)


def test_run_wide_default_tolerance_and_per_check_values_win(pytester):
    pytester.makeini("[pytest]\n")
    pytester.makepyfile(test_tol="""
import json, pathlib
import numpy as np

def image():
    a = np.full((10, 10, 3), 50, np.uint8)
    for x, y, v in json.loads((pathlib.Path(__file__).parent / "delta.json").read_text())["pixels"]:
        a[y, x, 0] = v
    return a

def test_default(golden_image):
    golden_image.check(image())

def test_own(golden_image):
    golden_image.check(image(), threshold=0, max_bad=0)
""")
    set_pixels(pytester, [])
    run(pytester, "--update-goldens").assert_outcomes(passed=2)
    assert (pytester.path / "goldens" / "test_tol.test_default.png").is_file()
    set_pixels(pytester, [[0, 0, 53], [1, 0, 53]])  # two pixels 3 levels off
    result = run(pytester, "--golden-threshold", "3")
    result.assert_outcomes(passed=1, failed=1)
    result.stdout.fnmatch_lines(["*test_own*"])
    run(pytester, "--golden-threshold", "2").assert_outcomes(failed=2)
    run(pytester, "--golden-threshold", "2", "--golden-max-bad", "2%").assert_outcomes(passed=1, failed=1)
    pytester.makeini("[pytest]\ngolden_threshold = 3\n")  # the ini gives the default, the option wins
    run(pytester).assert_outcomes(passed=1, failed=1)
    run(pytester, "--golden-threshold", "2").assert_outcomes(failed=2)
    result = run(pytester, "--golden-max-bad", "lots")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    result.stderr.fnmatch_lines(["*command line: --golden-max-bad: max-bad must be a count N or a percentage P%*"])


def test_default_names_keep_classes_apart(pytester):
    pytester.makeini("[pytest]\n")
    pytester.makepyfile(test_cls="""
import numpy as np

class TestA:
    def test_x(self, golden_image):
        golden_image.check(np.zeros((2, 2), np.uint8))

class TestB:
    def test_x(self, golden_image):
        golden_image.check(np.ones((2, 2), np.uint8))
""")
    run(pytester, "--update-goldens").assert_outcomes(passed=2)
    assert sorted(p.name for p in (pytester.path / "goldens").glob("*.png")) == [
        "test_cls.TestA.test_x.png", "test_cls.TestB.test_x.png"]


def test_a_broken_scene_fails_its_test_with_the_one_error_line(pytester):
    tests = downstream(pytester, folders={"alpha": "1, 0, 0"})
    scene = tests / "alpha" / "scene.toml"
    scene.write_text(scene.read_text().replace("projection = \"screen\"", "projection = \"screen\"\nfov = 3"))
    result = run_in(pytester, tests.parent, "tests", "--update-goldens")
    result.assert_outcomes(failed=1)
    text = result.stdout.str()
    assert f"error: {scene}:8: camera.fov: unknown key" in text
    assert "Traceback" not in text and "renderer/scene" not in text and "During handling" not in text
    assert json.loads((tests.parent / "tests" / "results" / "results.json").read_text())["checks"][0]["status"] \
        == "error"
    assert not (tests / "alpha" / "goldens").exists()


def test_render_options_accept_what_the_cli_accepts(pytester):
    tests = downstream(pytester, options="{'width': 6, 'height': 4, 'set': ['output.background=[0, 1, 0, 1]'], "
                                         "'overrides': {'objects.0.colors': [[1, 1, 1]] * 3, "
                                         "'objects.0.vertices': [[0, 0, 0.5], [3, 0, 0.5], [0, 3, 0.5]]}, "
                                         "'backend': 'reference'}", folders={"alpha": "1, 0, 0"})
    d = tests / "alpha"
    (d / "inc").mkdir()
    (d / "inc" / "tint.glsl").write_text("#define TINT vec3(RED, 0.0, 0.5)\n")
    (d / "tint.frag").write_text('#include "tint.glsl"\nvoid main() { out_color = vec4(TINT, 1.0); }\n')
    (d / "test_shader.py").write_text(
        "import pathlib\n\nHERE = pathlib.Path(__file__).parent\n\n"
        "def test_tint(golden_image):\n"
        "    golden_image.check(HERE / 'scene.toml', render_options={'defines': {'RED': '1.0'}, "
        "'include_dirs': [HERE / 'inc'], 'set': ['objects.0.fragment=\"tint.frag\"'], 'backend': 'vulkan'})\n\n"
        "def test_driver(golden_image):\n"
        "    golden_image.check(HERE / 'scene.toml', render_options={'driver': 'no-such-driver'})\n\n"
        "def test_unknown(golden_image):\n"
        "    golden_image.check(HERE / 'scene.toml', render_options={'colour': 'red'})\n")
    result = run_in(pytester, tests.parent, "tests", "--update-goldens")
    result.assert_outcomes(passed=2, failed=2)
    same = np.asarray(PILImage.open(d / "goldens" / "test_render.test_same.png"))
    assert same.shape == (4, 6, 4) and tuple(same[0, 0]) == (255, 255, 255, 255)
    assert tuple(same[3, 5]) == (0, 255, 0, 255)  # outside the triangle: the --set background
    tint = np.asarray(PILImage.open(d / "goldens" / "test_shader.test_tint.png"))
    assert tuple(tint[1, 1]) == (255, 0, 128, 255)
    errors = [line for line in result.stdout.lines if line.startswith("error: ")]  # one line per failed test
    assert len(errors) == 2 and errors[1].startswith("error: render_options: unknown option 'colour'")
    assert "unknown option" not in errors[0]  # driver is accepted and handed to the session


def test_generating_a_hash_library_with_update_goldens_writes_the_goldens_too(pytester):
    """docs/diff.md: "With `--update-goldens` too, goldens are updated as usual and their hashes go into FILE":
    the golden is written (not only hashed), FILE holds its hash, and the golden's own record agrees."""
    make_project(pytester)
    library = pytester.path / "hashes.json"
    run(pytester, "--update-goldens", "--golden-generate-hash-library", library).assert_outcomes(passed=1)
    golden = pytester.path / "goldens" / "sphere.png"
    assert golden.is_file()
    hashes = json.loads(library.read_text())
    assert list(hashes) == ["sphere"] and len(hashes["sphere"]) == 64
    record = json.loads(golden.with_suffix(".json").read_text())
    assert hashes["sphere"] in json.dumps(record)  # the hash FILE holds is the written golden's
    run(pytester).assert_outcomes(passed=1)  # and the golden passes the tolerance mode afterwards


def test_hash_library_decides_and_needs_no_golden_images(pytester):
    make_project(pytester, threshold=2)
    library = pytester.path / "hashes.json"
    run(pytester, "--golden-generate-hash-library", library).assert_outcomes(passed=1)
    hashes = json.loads(library.read_text())
    assert list(hashes) == ["sphere"] and len(hashes["sphere"]) == 64
    assert not (pytester.path / "goldens").exists()  # hashes only
    run(pytester, "--golden-hash-library", library).assert_outcomes(passed=1)

    set_pixels(pytester, [[0, 0, 1]])  # one level: within the tolerance, but the hash decides
    result = run(pytester, "--golden-hash-library", library)
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*golden image 'sphere': pixel hash * is not * in hashes.json*"])
    results = pytester.path / "tests" / "results"
    assert sorted(p.name for p in results.iterdir() if p.suffix == ".png") == ["sphere.actual.png"]

    # Hybrid: with a golden image beside the library, a mismatch also gets the diff against it.
    set_pixels(pytester, [])
    run(pytester, "--update-goldens").assert_outcomes(passed=1)
    set_pixels(pytester, [[0, 0, 1]])
    result = run(pytester, "--golden-hash-library", library)
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*against goldens*sphere.png: 0 bad pixels*"])  # within tolerance, yet failed
    assert {"sphere.actual.png", "sphere.expected.png", "sphere.diff.png", "sphere.html"} <= {
        p.name for p in results.iterdir()}
    run(pytester, "--golden-pass-on-hash").assert_outcomes(passed=1)  # the tolerance still rules there

    library.write_text(json.dumps({"other": "0" * 64}))
    result = run(pytester, "--golden-hash-library", library)
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*hashes.json has no hash for 'sphere'*"])


def test_a_bad_hash_library_is_a_usage_error(pytester):
    make_project(pytester)
    where = f"--golden-hash-library {pytester.path / 'lib.json'}"
    messages = {"no such file": f"{where}: no such file (write one with --golden-generate-hash-library)",
                "not a JSON hash library": f"{where}: not a JSON hash library: Expecting property name enclosed in "
                                           "double quotes: line 1 column 2 (char 1)",
                "64-digit sha256": f"{where}: must be one JSON object of golden key -> 64-digit sha256 hex"}
    for content, said in ((None, "no such file"), ("{not json", "not a JSON hash library"),
                          ('{"sphere": "abc"}', "64-digit sha256")):
        library = pytester.path / "lib.json"
        library.unlink(missing_ok=True)
        if content is not None:
            library.write_text(content)
        result = run(pytester, "--golden-hash-library", library)
        assert result.ret == pytest.ExitCode.USAGE_ERROR
        result.stderr.fnmatch_lines([f"*--golden-hash-library *lib.json: *{said}*"])
        assert [line for line in result.stderr.lines if line.strip()] == [f"ERROR: {messages[said]}"]


def test_options_resolve_from_another_folder(pytester, monkeypatch):
    # The ini's folders are relative to the rootdir (where the ini is), the command line's to where pytest runs.
    pytester.makeini("[pytest]\ngolden_dir = refs/images\n")
    sub = pytester.path / "sub"
    sub.mkdir()
    (sub / "test_golden.py").write_text(TEST_FILE.replace("THRESHOLD", "0").replace("MAXBAD", "'0'"))
    (sub / "delta.json").write_text(json.dumps({"pixels": []}))
    monkeypatch.chdir(sub)
    run(pytester, "--update-goldens").assert_outcomes(passed=1)
    assert (pytester.path / "refs" / "images" / "sphere.png").is_file()
    assert not (sub / "refs").exists() and not (sub / "goldens").exists()
    (sub / "delta.json").write_text(json.dumps({"pixels": [[3, 3, 1]]}))
    run(pytester).assert_outcomes(failed=1)
    assert (pytester.path / "tests" / "results" / "sphere.diff.png").is_file()  # ini golden_results' default
    assert not (sub / "tests").exists()
    run(pytester, "--golden-results", "here").assert_outcomes(failed=1)
    assert (sub / "here" / "sphere.diff.png").is_file()
    run(pytester, "--golden-dir", "mine", "--update-goldens").assert_outcomes(passed=1)
    assert (sub / "mine" / "sphere.png").is_file()
    run(pytester, "--golden-generate-hash-library", "lib.json").assert_outcomes(passed=1)
    assert (sub / "lib.json").is_file() and not (pytester.path / "lib.json").exists()
    run(pytester, "--golden-hash-library", "lib.json").assert_outcomes(passed=1)  # read from here too
    tried = {"--golden-dir", "--golden-results", "--golden-generate-hash-library", "--golden-hash-library"}
    recorded = json.loads((REPO / "tests" / "data" / "pytest_plugin_options.json").read_text())["options"]
    assert tried == {o["names"][0] for o in recorded if o.get("metavar") in ("'DIR'", "'FILE'")}  # every path option
