"""The golden-image plugin's documented contract (docs/diff.md, "Golden-image tests"), pinned (tier: unit):
check()'s signature and render_options' keys read from the docs, shift's documented range at its ends, the
tolerance recorded beside a golden, the failure messages alone (no traceback) with the artifacts they name, the
diff JSON's `golden`, results.json listing failures first, an image path found beside the test file, one name
twice in a test, the error lines of bad arrays and masks, the environment's failure recorded instead of raised;
and the options and ini keys with their help (tests/data/pytest_plugin_options.json) so that what
`pytest --help` shows changes on purpose.

Regenerate the options file after a deliberate change: .venv/bin/python tests/test_pytest_plugin_contract.py
"""

from __future__ import annotations

import inspect
import json
import re
from pathlib import Path

import numpy as np
import pytest

from renderer import pytest_plugin
from renderer.imagediff.shift import MAX_SHIFT

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

pytest_plugins = ["pytester"]

ROOT = Path(__file__).resolve().parent.parent
DOC = (ROOT / "docs" / "diff.md").read_text()
OPTIONS = ROOT / "tests" / "data" / "pytest_plugin_options.json"
PLUGIN = ["-p", "no:cacheprovider"]  # the plugin is installed (entry point renderer_goldens)

IMAGE = """
import numpy as np

def image(value=0):
    a = np.zeros((8, 10, 4), np.uint8)
    a[..., 3] = 255
    a[2:6, 3:7, 0] = 200
    a[0, 0, 1] = value
    return a
"""


def options_shown() -> dict:
    """Every option and ini key the plugin adds, with what `pytest --help` shows of it."""
    seen = {"options": [], "ini": []}

    class Group:
        def addoption(self, *names, **kwargs):
            seen["options"].append({"names": list(names), **{k: repr(v) for k, v in sorted(kwargs.items())}})

    class Parser:
        def getgroup(self, name, description=""):
            seen["group"] = [name, description]
            return Group()

        def addini(self, name, help, default=None):
            seen["ini"].append({"name": name, "help": help, "default": repr(default)})

    pytest_plugin.pytest_addoption(Parser())
    return seen


def failures(pytester, *args) -> dict[str, str]:
    """nodeid -> the failure as pytest reports it."""
    reprec = pytester.inline_run(*PLUGIN, *args)
    return {rep.nodeid: str(rep.longrepr) for rep in reprec.getfailures()}


def test_the_options_and_ini_keys_are_the_recorded_ones():
    assert options_shown() == json.loads(OPTIONS.read_text()), (
        f"the plugin's options differ from {OPTIONS.name}; if the change is meant, regenerate it with "
        f".venv/bin/python tests/test_pytest_plugin_contract.py (and say it in docs/diff.md)")


def test_check_has_the_documented_signature():
    documented = re.search(r"`check\((image, name=None, \*,.*?)\)`:", DOC, re.S).group(1)
    assert str(inspect.signature(pytest_plugin.GoldenImage.check)).startswith("(self, ")
    shown = []
    for p in list(inspect.signature(pytest_plugin.GoldenImage.check).parameters.values())[1:]:
        if p.kind is p.KEYWORD_ONLY and "*" not in shown:
            shown.append("*")
        shown.append(p.name if p.default is p.empty else f"{p.name}={p.default!r}".replace("'", '"'))
    assert ", ".join(shown).replace("mask_threshold=255.0", "mask_threshold=255") == " ".join(documented.split())


def test_render_options_are_the_documented_keys():
    section = DOC.split("### `render_options`", 1)[1].split("###", 1)[0]
    keys = [k for row in re.findall(r"^\| (`.*?) \|", section, re.M) for k in re.findall(r"`(\w+)`", row)]
    assert sorted(keys) == sorted(pytest_plugin.RENDER_OPTIONS)


def test_shift_takes_the_documented_range_and_nothing_else():
    assert int(re.search(r"`--shift N` \|.*? 0\.\.(\d+), metric `abs` only", DOC).group(1)) == MAX_SHIFT
    for good in (0, 1, MAX_SHIFT):
        assert pytest_plugin._shift(good) == good
    for bad in (-1, MAX_SHIFT + 1, True, 1.0, "2"):
        with pytest.raises(ValueError, match=f"shift must be a whole number of pixels from 0 to {MAX_SHIFT}"):
            pytest_plugin._shift(bad)


def test_a_golden_records_the_tolerance_it_was_written_with(pytester):
    pytester.makepyfile(test_t=IMAGE + """
def test_t(golden_image):
    golden_image.check(image(), name="t", threshold=3, max_bad="2", mask_threshold=100, ignore=["0,0,1,1"],
                       fail_above=50, shift=1)
""")
    assert failures(pytester, "--update-goldens") == {}
    meta = json.loads((pytester.path / "goldens" / "t.json").read_text())
    assert meta["tolerance"] == {"metric": "abs", "threshold": 3.0, "max_bad": "2", "mask_threshold": 100.0,
                                 "ignore": ["0,0,1,1"], "fail_above": 50.0, "shift": 1, "shift_mode": "range",
                                 "alpha": "premultiplied"}
    assert meta["test"] == "test_t.py::test_t" and meta["file"] == "t.png"
    assert "python" in meta["environment"]


def test_failures_are_their_message_alone_naming_the_artifacts(pytester, monkeypatch):
    pytester.makepyfile(test_f=IMAGE + """
import os

def test_f(golden_image):
    golden_image.check(image(int(os.environ.get("VALUE", "0"))), name="f")
""")
    assert failures(pytester, "--update-goldens") == {}
    monkeypatch.setenv("VALUE", "9")
    (message,) = failures(pytester).values()
    lines = message.splitlines()
    assert re.fullmatch(r"golden image 'f' differs from goldens/f\.png: .*1 bad pixels of 80.*", lines[0]), lines
    assert lines[1:] == ["artifacts: tests/results/f.html (and actual, expected, heatmap, json); run with "
                         "--update-goldens to accept the new image"]
    report = json.loads((pytester.path / "tests" / "results" / "f.json").read_text())
    assert report["golden"] == str(pytester.path / "goldens" / "f.png") and report["test"] == "test_f.py::test_f"
    (pytester.path / "hashes.json").write_text("{}")
    (message,) = failures(pytester, "--golden-hash-library", "hashes.json").values()
    assert message.splitlines() == [
        "golden image 'f': hashes.json has no hash for 'f'; against goldens/f.png: "
        + message.splitlines()[0].split("against goldens/f.png: ", 1)[1],
        "artifacts: tests/results/f.html; if the new image is right, regenerate the library with "
        "--golden-generate-hash-library"]
    (pytester.path / "goldens" / "f.png").unlink()
    (message,) = failures(pytester, "--golden-hash-library", "hashes.json").values()
    assert message.splitlines() == [
        "golden image 'f': hashes.json has no hash for 'f'",
        "artifacts: tests/results/f.actual.png; if the new image is right, regenerate the library with "
        "--golden-generate-hash-library"]


def test_results_list_the_failures_first(pytester):
    pytester.makepyfile(test_r=IMAGE + """
def test_a_passes(golden_image):
    golden_image.check(image(), name="a")

def test_b_missing(golden_image):
    golden_image.check(image(), name="b")

def test_c_error(golden_image):
    golden_image.check(image(), name="c", metric="nope")
""")
    failures(pytester, "--update-goldens", "-k", "a_passes")
    assert set(failures(pytester)) == {"test_r.py::test_b_missing", "test_r.py::test_c_error"}
    checks = json.loads((pytester.path / "tests" / "results" / "results.json").read_text())["checks"]
    assert [(c["name"], c["status"]) for c in checks] == [("b", "missing"), ("c", "error"), ("a", "passed")]


def test_a_relative_image_path_is_found_beside_the_test_file(pytester):
    sub = pytester.mkdir("sub")
    np.save(sub / "img.npy", np.full((4, 5), 0.5, np.float32))
    (sub / "test_beside.py").write_text("""
def test_beside(golden_image):
    golden_image.check("img.npy", name="beside")
""")
    assert failures(pytester, "--update-goldens", "sub") == {}
    assert np.array_equal(np.load(sub / "goldens" / "beside.npy"), np.full((4, 5), 0.5, np.float32))


def test_one_name_twice_in_a_test_is_an_error(pytester):
    pytester.makepyfile(test_twice=IMAGE + """
def test_twice(golden_image):
    golden_image.check(image(), name="one")
    golden_image.check(image(), name="one")
""")
    (message,) = failures(pytester, "--update-goldens").values()
    assert message == ("error: golden name 'one' is used twice (test_twice.py::test_twice and "
                       "test_twice.py::test_twice): both would be goldens/one; give one of them another name")


def test_bad_arrays_and_masks_are_one_error_line(pytester):
    pytester.makepyfile(test_bad=IMAGE + """
def test_array(golden_image):
    golden_image.check(np.zeros((2, 2, 7)), name="array")

def test_mask(golden_image):
    golden_image.check(image(), name="mask", mask=np.zeros((2, 2, 7)))
""")
    assert failures(pytester) == {
        "test_bad.py::test_array": "error: <array>: image array must have shape (H,W) or (H,W,1..4), not (2, 2, 7)",
        "test_bad.py::test_mask": "error: <mask>: image array must have shape (H,W) or (H,W,1..4), not (2, 2, 7)"}


def test_a_scene_is_rendered_as_renderer_render_renders_it_by_default(pytester):
    # No render_options: the backend is render's default, Vulkan, and the image is the one `renderer render` writes.
    import renderer

    (pytester.path / "tri.toml").write_text("[output]\nwidth = 12\nheight = 8\n[camera]\nprojection = 'screen'\n"
                                            "[[objects]]\nvertices = [[0, 0, 0.5], [12, 0, 0.5], [0, 8, 0.5]]\n"
                                            "colors = [[1, 0.5, 0.25], [1, 0.5, 0.25], [1, 0.5, 0.25]]\n")
    pytester.makepyfile(test_scene="""
def test_scene(golden_image):
    golden_image.check("tri.toml", name="tri")
""")
    assert failures(pytester, "--update-goldens") == {}
    from renderer.imagediff.io import read_image

    expected = renderer.render(pytester.path / "tri.toml")
    assert np.array_equal(read_image(pytester.path / "goldens" / "tri.png").data, expected)


def test_the_default_names_are_the_documented_ones(pytester):
    """diff.md, Names: the module and the test (`test_render.test_same`), a class between them, parametrized
    ids sanitized (`test_img_1` for `test_img[1]`: what is not a letter, digit, `_`, `.` or `-` becomes one `_`,
    none at either end), a second and third unnamed check adding `_1`, `_2`."""
    pytester.makepyfile(test_render=IMAGE + """
import pytest

def test_same(golden_image):
    golden_image.check(image())

class TestA:
    def test_x(self, golden_image):
        golden_image.check(image())

@pytest.mark.parametrize("i", [1, "a b/c", "x-1.5", "[q]"])
def test_img(golden_image, i):
    golden_image.check(image())

def test_three(golden_image):
    for value in (1, 2, 3):
        golden_image.check(image(value))
""")
    assert failures(pytester, "--update-goldens") == {}
    assert sorted(p.stem for p in (pytester.path / "goldens").glob("*.png")) == sorted([
        "test_render.test_same", "test_render.TestA.test_x", "test_render.test_img_1", "test_render.test_img_a_b_c",
        "test_render.test_img_x-1.5", "test_render.test_img_q", "test_render.test_three",
        "test_render.test_three_1", "test_render.test_three_2"])


def test_a_goldens_record_holds_the_documented_fields(pytester):
    """diff.md, Records: NAME.json records the test, the tolerance, a sha256 of the file and pixel_sha256 of its
    pixels, the time (`recorded_at`) and the environment (and the name, file and format it describes)."""
    import hashlib

    pytester.makepyfile(test_t=IMAGE + """
def test_t(golden_image):
    golden_image.check(image(), name="t")
""")
    assert failures(pytester, "--update-goldens") == {}
    golden = pytester.path / "goldens" / "t.png"
    meta = json.loads(golden.with_suffix(".json").read_text())
    assert set(meta) == {"name", "file", "sha256", "pixel_sha256", "format", "test", "tolerance", "recorded_at",
                         "environment"}
    assert meta["sha256"] == hashlib.sha256(golden.read_bytes()).hexdigest()
    assert re.fullmatch(r"[0-9a-f]{64}", meta["pixel_sha256"]) and meta["pixel_sha256"] != meta["sha256"]


def test_ignore_takes_tuples_lists_and_strings_alike(pytester):
    """diff.md: `ignore` a list of `(x, y, w, h)` or `"x,y,w,h"`: each form ignores the same rectangle (the one
    changed pixel at 0,0 passes inside it, fails beside it) and is recorded the same."""
    pytester.makepyfile(test_t=IMAGE + """
import pathlib
import numpy as np
import pytest

INSIDE = [(0, 0, 1, 1), [0, 0, 2, 1], "0,0,1,1", (np.int64(0), np.int16(0), 1, 3)]
BESIDE = [(1, 0, 1, 1), [0, 1, 1, 1], "1,0,4,4"]

@pytest.mark.parametrize("n", range(len(INSIDE) + len(BESIDE)))
def test_rect(golden_image, n):
    value = int((pathlib.Path(__file__).parent / "value.txt").read_text())
    golden_image.check(image(value), name=f"g{n}", ignore=[(INSIDE + BESIDE)[n]])
""")
    (pytester.path / "value.txt").write_text("0")
    assert failures(pytester, "--update-goldens") == {}
    recorded = [json.loads((pytester.path / "goldens" / f"g{n}.json").read_text())["tolerance"]["ignore"]
                for n in range(7)]
    assert recorded == [["0,0,1,1"], ["0,0,2,1"], ["0,0,1,1"], ["0,0,1,3"], ["1,0,1,1"], ["0,1,1,1"], ["1,0,4,4"]]
    (pytester.path / "value.txt").write_text("9")
    failed = failures(pytester)
    assert sorted(failed) == [f"test_t.py::test_rect[{n}]" for n in (4, 5, 6)], failed


def test_each_size_and_precision_option_renders_as_its_cli_option(pytester):
    """render_options' `width`, `height`, `samples` and `precision` are `--width` ... `--precision`: the image of a
    check with each is the one renderer.render gives with that option (precision fp16 changes a lit sphere's
    pixels, so its row can fail)."""
    import renderer
    from renderer.imagediff.io import read_image

    (pytester.path / "ball.toml").write_text(
        "[output]\nwidth = 16\nheight = 12\n[camera]\nprojection = 'perspective'\neye = [0, 0, 3]\n"
        "target = [0, 0, 0]\nfov_y = 40\nnear = 0.5\nfar = 10\n[[lights]]\ntype = 'directional'\n"
        "direction = [-0.3, -0.5, -1.0]\n[[materials]]\nname = 'm'\ndiffuse = [0.8, 0.4, 0.2]\n"
        "specular = [0.5, 0.5, 0.5]\nshininess = 16\n[[objects]]\nmesh = 'sphere'\nsubdivisions = 10\n"
        "material = 'm'\n")
    options = {"width": {"width": 10}, "height": {"height": 7}, "samples": {"samples": 4},
               "precision": {"precision": "fp16"}}
    pytester.makepyfile(test_opts="import pytest\n\nOPTIONS = " + repr(options) + """

@pytest.mark.parametrize("key", list(OPTIONS))
def test_option(golden_image, key):
    golden_image.check("ball.toml", name=key, render_options=OPTIONS[key])
""")
    assert failures(pytester, "--update-goldens") == {}
    plain = renderer.render(pytester.path / "ball.toml")
    for key, option in options.items():
        expected = renderer.render(pytester.path / "ball.toml", **option)
        assert np.array_equal(read_image(pytester.path / "goldens" / f"{key}.png").data, expected), key
        assert expected.shape != plain.shape or not np.array_equal(expected, plain), key


def test_a_refused_render_option_names_the_tests_line_and_the_argument(pytester):
    """render_options are the Python API's options: a define, an include folder or an override they refuse is
    named as renderer.render names it (the caller's file and line, `defines['GL_X']`, `include_dirs[0]`), the
    line being the test's call of check(), never the command line's -D or -I."""
    (pytester.path / "s.toml").write_text("[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = 'screen'\n"
                                           "[[objects]]\nvertices = [[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]]\n")
    pytester.makepyfile(test_bad="""
def test_define(golden_image):
    golden_image.check("s.toml", name="d", render_options={"defines": {"GL_X": 1}})


def test_folder(golden_image):
    golden_image.check("s.toml", name="i", render_options={"include_dirs": ["nowhere"]})


def test_override(golden_image):
    golden_image.check("s.toml", name="o", render_options={"overrides": {"output.width": 0}})
""")
    failed = failures(pytester, "--update-goldens")
    assert sorted(failed) == ["test_bad.py::test_define", "test_bad.py::test_folder", "test_bad.py::test_override"]
    # makepyfile drops the text's first newline: the three check() calls are lines 2, 6 and 10.
    expected = {"test_define": "error: test_bad.py:2: defines['GL_X']: 'GL_X' is not a usable macro name",
                "test_folder": "error: test_bad.py:6: include_dirs[0]: not a directory: nowhere",
                "test_override": "error: test_bad.py:10: output.width:"}
    for name, text in expected.items():
        assert text in failed[f"test_bad.py::{name}"], failed
    assert not any("command line" in text for text in failed.values()), failed
    assert not (pytester.path / "goldens").exists() or not any((pytester.path / "goldens").iterdir())


def test_an_environment_that_cannot_be_read_is_recorded_not_raised(monkeypatch):
    from renderer import environment

    def no_device():
        raise RuntimeError("no device")

    monkeypatch.setattr(environment, "environment", no_device)
    recorded = pytest_plugin._environment()
    assert recorded["renderer_error"] == "RuntimeError: no device" and "renderer" not in recorded


if __name__ == "__main__":
    OPTIONS.write_text(json.dumps(options_shown(), indent=1) + "\n")
    print(f"wrote {OPTIONS}")
