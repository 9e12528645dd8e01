"""The golden plugin as a run shows it (docs/diff.md, "Golden-image tests"): the header naming where goldens
and results are, the summary counting every status, a pixel-hash pass recorded as a pass, a golden name
claimed by another process of the run (an xdist worker) refused with both tests named, and a golden written
from a 16-bit PNG of fewer significant bits (sBIT) comparing equal to it afterwards (tier: unit).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_pytest_plugin_contract import IMAGE, PLUGIN

from renderer import pytest_plugin

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

pytest_plugins = ["pytester"]

FOUR_KINDS = IMAGE + """
import os

def test_a_passes(golden_image):
    golden_image.check(image(), name="a")

def test_b_missing(golden_image):
    golden_image.check(image(), name="b")

def test_c_error(golden_image):
    golden_image.check(image(), name="c", metric="nope")

def test_d_differs(golden_image):
    golden_image.check(image(int(os.environ.get("VALUE", "0"))), name="d")
"""


def _lines(result) -> list[str]:
    return [line.rstrip() for line in result.outlines]


def test_the_header_says_where_goldens_and_results_are_and_whether_they_are_updated(pytester):
    pytester.makepyfile(test_h=IMAGE + "\ndef test_h(golden_image):\n    golden_image.check(image(), name='h')\n")
    lines = _lines(pytester.runpytest(*PLUGIN, "--update-goldens"))
    assert "renderer goldens: goldens/ beside each test file (updating goldens), results: tests/results" in lines
    lines = _lines(pytester.runpytest(*PLUGIN, "--golden-dir", "elsewhere"))
    assert "renderer goldens: elsewhere, results: tests/results" in lines


def test_the_summary_counts_each_status_and_names_the_index(pytester, monkeypatch):
    pytester.makepyfile(test_k=FOUR_KINDS)
    pytester.runpytest(*PLUGIN, "--update-goldens", "-k", "a_passes or d_differs")
    monkeypatch.setenv("VALUE", "9")
    lines = _lines(pytester.runpytest(*PLUGIN))
    at = next(i for i, line in enumerate(lines) if "golden images" in line)
    assert lines[at].strip("- ") == "golden images"
    assert lines[at + 1] == "4 checked: 1 error, 1 failed, 1 missing, 1 passed; summary: tests/results/index.html"


def test_a_pixel_hash_match_is_recorded_as_a_pass(pytester):
    pytester.makepyfile(test_p=IMAGE + "\ndef test_p(golden_image):\n    golden_image.check(image(), name='p')\n")
    pytester.runpytest(*PLUGIN, "--update-goldens")
    result = pytester.runpytest(*PLUGIN, "--golden-pass-on-hash")
    result.assert_outcomes(passed=1)
    (check,) = json.loads((pytester.path / "tests" / "results" / "results.json").read_text())["checks"]
    assert (check["name"], check["status"], check["hash_matched"]) == ("p", "passed", True)
    assert "1 checked: 1 passed; summary: tests/results/index.html" in _lines(result)


def test_a_name_another_process_of_the_run_claimed_is_refused_naming_both_tests(pytester):
    """What an xdist worker meets when another worker's test claimed the golden first: the claim file the
    other worker left (written here by a fixture that runs before the check, as that worker would)."""
    claims = f"tests/results/{pytest_plugin.RUN_DIR}/{pytest_plugin.CLAIMS_DIR}"
    pytester.makeconftest(f"""
import hashlib
from pathlib import Path
import pytest

@pytest.fixture(autouse=True)
def claimed_by_another_worker(request):
    target = str((Path(str(request.config.rootpath)) / "goldens" / "shared").resolve())
    folder = Path(str(request.config.rootpath)) / "{claims}"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / hashlib.sha256(target.encode("utf-8")).hexdigest()[:32]).write_text("test_other.py::test_first")
""")
    pytester.makepyfile(test_w=IMAGE + "\ndef test_w(golden_image):\n    golden_image.check(image(), name='shared')\n")
    reprec = pytester.inline_run(*PLUGIN, "--update-goldens")
    (failure,) = reprec.getfailures()
    assert str(failure.longrepr) == (
        "error: golden name 'shared' is used twice (test_other.py::test_first and test_w.py::test_w): both would "
        "be goldens/shared; give one of them another name")
    assert not (pytester.path / "goldens" / "shared.png").exists()


def test_two_tests_giving_one_name_are_both_named(pytester):
    pytester.makepyfile(test_two=IMAGE + """
def test_first(golden_image):
    golden_image.check(image(), name="one")

def test_second(golden_image):
    golden_image.check(image(), name="one")
""")
    reprec = pytester.inline_run(*PLUGIN, "--update-goldens")
    (failure,) = reprec.getfailures()
    assert str(failure.longrepr) == (
        "error: golden name 'one' is used twice (test_two.py::test_first and test_two.py::test_second): both "
        "would be goldens/one; give one of them another name")


@pytest.mark.parametrize("bits", [12, 8, 4])
def test_a_golden_from_a_png_of_fewer_significant_bits_compares_equal_to_it(pytester, bits):
    """A 16-bit PNG whose sBIT chunk says `bits` (12 written by pypng, which scales the values to 16 bits; 8 and 4
    by hand): read at that full scale; its golden is written at 16 bits (value * 65535 / (2**bits - 1), the
    sBIT kept), and the same file compares equal to it at threshold 0."""
    import png

    top = 2**bits - 1
    values = (np.arange(40, dtype=np.int64).reshape(5, 8) * top // 39).astype(np.uint16)
    scaled = np.rint(values * (65535 / top)).astype(np.uint16)
    if bits == 12:
        with open(pytester.path / "few.png", "wb") as fh:
            png.Writer(8, 5, greyscale=True, bitdepth=12).write(fh, values.tolist())
    else:
        from renderer.output import encode_png

        (pytester.path / "few.png").write_bytes(encode_png(scaled[:, :, None], significant_bits=bits))
    assert png.Reader(bytes=(pytester.path / "few.png").read_bytes()).asDirect()[3]["bitdepth"] == bits
    pytester.makepyfile(test_s="def test_s(golden_image):\n    golden_image.check('few.png', name='s')\n")
    pytester.runpytest(*PLUGIN, "--update-goldens").assert_outcomes(passed=1)
    _, _, rows, info = png.Reader(bytes=(pytester.path / "goldens" / "s.png").read_bytes()).read()
    assert info["bitdepth"] == 16
    assert np.array_equal(np.vstack([np.asarray(r, np.uint16) for r in rows]).reshape(5, 8), scaled)
    pytester.runpytest(*PLUGIN, "--golden-threshold", "0").assert_outcomes(passed=1)
