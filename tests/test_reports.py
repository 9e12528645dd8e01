"""The report pages in a real browser: the diff page, the golden summary, the compare page (tier: unit + browser).

Each page is opened in headless Chromium (Debian's chromium + chromium-driver, driven by selenium; the
viewport 1200x900) and a screenshot taken. Checked on every page: every image loaded (naturalWidth > 0),
the verdict is on the first screen, the crops of the worst pixels are present and show them; the flip
and the filter work; the golden summary still works when its folder is copied elsewhere.
"""

from __future__ import annotations

import inspect
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image as PILImage

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

pytest_plugins = ["pytester"]

ROOT = Path(__file__).resolve().parent.parent
WIDTH, HEIGHT = 1200, 900
CHROMIUM, CHROMEDRIVER = Path("/usr/bin/chromium"), Path("/usr/bin/chromedriver")

# Every <img> on the page, and in each same-document frame, that did not load.
BROKEN_IMAGES = """
return Array.from(document.images).filter(i => !i.complete || i.naturalWidth === 0).map(i => i.alt || i.src)
"""


@pytest.fixture(scope="module")
def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    assert CHROMIUM.exists() and CHROMEDRIVER.exists(), "scripts/setup.sh installs chromium and chromium-driver"
    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--hide-scrollbars", "--force-device-scale-factor=1"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride",
                           {"width": WIDTH, "height": HEIGHT, "deviceScaleFactor": 1, "mobile": False})
    yield driver
    driver.quit()


def open_page(browser, path: Path, shot: Path) -> np.ndarray:
    """Load `path`, wait for it, check no image is broken, and return the 1200x900 screenshot as RGB."""
    browser.get(path.resolve().as_uri())
    browser.execute_script("return document.readyState")
    assert browser.execute_script("return [innerWidth, innerHeight]") == [WIDTH, HEIGHT]
    assert browser.execute_script(BROKEN_IMAGES) == []
    assert browser.save_screenshot(str(shot))
    return np.asarray(PILImage.open(shot).convert("RGB"))


def rect(browser, element) -> dict:
    return browser.execute_script("const r = arguments[0].getBoundingClientRect();"
                                  "return {x: r.x, y: r.y, w: r.width, h: r.height};", element)


def on_first_screen(browser, element) -> bool:
    r = rect(browser, element)
    return r["w"] > 0 and r["h"] > 0 and r["y"] >= 0 and r["y"] + r["h"] <= HEIGHT and r["x"] + r["w"] <= WIDTH


def shows_color(screenshot: np.ndarray, r: dict, rgb, tolerance: int = 40) -> bool:
    """Whether the screenshot shows `rgb` somewhere inside the element's rectangle."""
    x0, y0 = max(int(r["x"]), 0), max(int(r["y"]), 0)
    region = screenshot[y0:int(r["y"] + r["h"]), x0:int(r["x"] + r["w"])].astype(int)
    return bool((np.abs(region - np.array(rgb)).max(axis=-1) <= tolerance).any())


def disc(shift: float = 0.0, size=(160, 200)) -> np.ndarray:
    """An orange disc on black, its center moved by `shift` pixels: a nudge that changes one-pixel edges only."""
    h, w = size
    yy, xx = np.mgrid[:h, :w]
    a = np.zeros((h, w, 4), np.uint8)
    a[..., 3] = 255
    inside = (xx + 0.5 - w / 2 - shift) ** 2 + (yy + 0.5 - h / 2) ** 2 < 50 ** 2
    a[inside, 0], a[inside, 1] = 220, 120
    return a


# ---- the diff page --------------------------------------------------------


def test_diff_page_crops_the_worst_pixel_and_flips(browser, tmp_path):
    from selenium.webdriver.common.by import By

    from renderer.cli import main

    a, b = disc(), disc(0.3)
    edge = (np.abs(a.astype(int) - b.astype(int)).max(axis=-1) > 0)
    assert 0 < edge.sum() < 200  # one-pixel lines: invisible at 1x
    b[20, 30, :3] = (255, 255, 255)  # the single largest difference, far from the disc's edge
    b[140, 170, :3] = (255, 255, 255)  # as large, but masked: within tolerance, so it ranks after every bad pixel
    mask = np.zeros(a.shape[:2], np.uint8)
    mask[135:145, 165:175] = 255
    PILImage.fromarray(a).save(tmp_path / "a.png")
    PILImage.fromarray(b).save(tmp_path / "b.png")
    PILImage.fromarray(mask).save(tmp_path / "mask.png")
    page = tmp_path / "diff.html"
    assert main(["diff", str(tmp_path / "a.png"), str(tmp_path / "b.png"), "--mask", str(tmp_path / "mask.png"),
                 "--html", str(page)]) == 1

    shot = open_page(browser, page, tmp_path / "diff_page.png")
    verdict = browser.find_element(By.CSS_SELECTOR, "h1 .verdict")
    assert verdict.text == "DIFFERENT" and on_first_screen(browser, verdict)
    crops = browser.find_elements(By.CSS_SELECTOR, ".crop")
    # One crop per 24x24 tile holding bad pixels, the largest first: the white pixel, then the disc's edge.
    spots = [(int(c.get_attribute("data-x")), int(c.get_attribute("data-y"))) for c in crops]
    assert spots[0] == (30, 20)
    assert all(edge[y, x] for x, y in spots[1:])
    tiles = {(y // 24, x // 24) for y, x in zip(*np.nonzero(edge & (mask == 0)), strict=True)} | {(0, 1)}
    assert len(crops) == len(tiles)
    assert sum(int(c.get_attribute("data-bad")) for c in crops) == int((edge & (mask == 0)).sum()) + 1
    heat = crops[0].find_element(By.CSS_SELECTOR, "img.crop-heat")
    assert browser.execute_script("return arguments[0].naturalWidth", heat) == 24 * 8
    assert on_first_screen(browser, heat)
    # At 8x a one-pixel difference is an 8x8 block: the heatmap's magenta end of the ramp shows in the crop.
    assert shows_color(shot, rect(browser, heat), (255, 0, 255))

    def showing(flip):
        return [browser.execute_script("return getComputedStyle(arguments[0]).display", i) != "none"
                for i in flip.find_elements(By.TAG_NAME, "img")]

    flip = crops[0].find_element(By.CSS_SELECTOR, ".flip")
    assert showing(flip) == [True, False]  # A
    browser.find_element(By.CSS_SELECTOR, ".flip-button").click()
    assert showing(flip) == [False, True]  # B, and every other flip on the page with it
    whole = browser.find_element(By.CSS_SELECTOR, ".flipwhole .flip")
    assert showing(whole) == [False, True]
    flip.click()
    assert showing(flip) == [True, False]
    browser.find_element(By.TAG_NAME, "body").send_keys("f")
    assert showing(flip) == [False, True]


def test_diff_page_of_equal_images_says_so_without_crops(browser, tmp_path):
    from selenium.webdriver.common.by import By

    from renderer.cli import main

    PILImage.fromarray(disc()).save(tmp_path / "a.png")
    page = tmp_path / "same.html"
    assert main(["diff", str(tmp_path / "a.png"), str(tmp_path / "a.png"), "--html", str(page)]) == 0
    open_page(browser, page, tmp_path / "same.png")
    verdict = browser.find_element(By.CSS_SELECTOR, "h1 .verdict")
    assert verdict.text == "EQUAL" and on_first_screen(browser, verdict)
    assert browser.find_elements(By.CSS_SELECTOR, ".crop") == []
    assert "no pixel differs" in browser.find_element(By.TAG_NAME, "body").text


# ---- the golden summary -----------------------------------------------------

PROJECT_TEST = """
import os
import numpy as np
import pytest
from test_reports_disc import disc

CHANGED = os.path.exists(os.path.join(os.path.dirname(__file__), "changed"))

@pytest.mark.parametrize("i", range(3))
def test_disc(golden_image, i):
    golden_image.check(disc(0.4 if CHANGED and i == 1 else 0.0), name=f"disc{i}")

def test_new(golden_image):
    if CHANGED:
        golden_image.check(disc(-10.0), name="sub/brand_new")
"""


def _plugin_args() -> list[str]:
    from importlib import metadata

    active = any(ep.name == "renderer_goldens" for ep in metadata.entry_points(group="pytest11"))
    return ([] if active else ["-p", "renderer.pytest_plugin"]) + ["-p", "no:cacheprovider"]


def test_golden_summary_failures_first_filter_embedded_page_and_copied_folder(browser, pytester, tmp_path):
    from selenium.webdriver.common.by import By

    pytester.makeini("[pytest]\n")
    (pytester.path / "test_reports_disc.py").write_text("import numpy as np\n" + inspect.getsource(disc))
    pytester.makepyfile(test_project=PROJECT_TEST)
    sys.modules.pop("test_reports_disc", None)
    pytester.runpytest(*_plugin_args(), "--update-goldens").assert_outcomes(passed=4)
    (pytester.path / "changed").write_text("")
    pytester.runpytest(*_plugin_args()).assert_outcomes(passed=2, failed=2)
    results = pytester.path / "tests" / "results"

    # Copied as a CI artifact would be: the goldens are not beside it, and every link must still work.
    artifact = tmp_path / "artifact"
    shutil.copytree(results, artifact)
    for image in pytester.path.rglob("*.png"):  # the goldens, wherever the plugin keeps them
        if results not in image.parents:
            image.unlink()
    shot = open_page(browser, artifact / "index.html", tmp_path / "summary.png")
    verdict = browser.find_element(By.CSS_SELECTOR, "h1 .verdict")
    assert verdict.text == "FAILED" and on_first_screen(browser, verdict)
    assert "1 failed, 1 missing, 2 passed" in browser.find_element(By.TAG_NAME, "h1").text

    checks = browser.find_elements(By.CSS_SELECTOR, ".check")
    classes = [c.get_attribute("class").split()[1] for c in checks]
    assert classes == ["failed", "missing", "passed", "passed"]  # failures first
    failed = checks[0]
    assert "disc1" in failed.text and "bad pixels" in failed.text
    thumbs = failed.find_elements(By.CSS_SELECTOR, ".thumbs a")
    assert [t.get_attribute("href").rsplit("/", 1)[-1] for t in thumbs] == [
        "disc1.expected.png", "disc1.actual.png", "disc1.diff.png"]  # click for full size
    assert all(on_first_screen(browser, t.find_element(By.TAG_NAME, "img")) for t in thumbs)
    assert shows_color(shot, rect(browser, thumbs[1].find_element(By.TAG_NAME, "img")), (220, 120, 0))
    for element in browser.find_elements(By.CSS_SELECTOR, "[href], [src]"):
        target = element.get_attribute("href") or element.get_attribute("src")
        if not target.startswith(("data:", "javascript:")) and "#" not in target:
            assert target.startswith(artifact.as_uri() + "/"), target
    assert "driver: golden" in failed.text and "this run" in failed.text
    env = browser.find_element(By.XPATH, "//h2[starts-with(., 'Environment')]/following-sibling::table[1]")
    assert "this run" in env.text and "goldens (3)" in env.text and "llvmpipe" in env.text
    # Passed checks are collapsed.
    assert [c.get_attribute("open") for c in checks[2:]] == [None, None]

    def visible():
        return [c.is_displayed() for c in checks]

    browser.find_element(By.CSS_SELECTOR, "input[value=failed]").click()
    assert visible() == [True, True, False, False]
    browser.find_element(By.CSS_SELECTOR, "input[value=passed]").click()
    assert visible() == [False, False, True, True]
    browser.find_element(By.CSS_SELECTOR, "input[value=all]").click()
    assert visible() == [True, True, True, True]

    # The failure's own diff page, embedded: it opens at its crops, and the crops loaded.
    frame = failed.find_element(By.TAG_NAME, "iframe")
    assert rect(browser, frame)["y"] < HEIGHT  # it starts on the first screen
    browser.switch_to.frame(frame)
    try:
        assert browser.execute_script(BROKEN_IMAGES) == []
        crops = browser.find_elements(By.CSS_SELECTOR, ".crop")
        assert crops and browser.execute_script("return document.scrollingElement.scrollTop") > 0
        heat = crops[0].find_element(By.CSS_SELECTOR, "img.crop-heat")
        assert browser.execute_script("return arguments[0].naturalWidth", heat) == 192
    finally:
        browser.switch_to.default_content()
    assert browser.execute_script("return document.scrollingElement.scrollTop") == 0  # the summary stayed put


def test_golden_summary_tolerates_records_without_optional_fields(tmp_path):
    from renderer.reports.golden_summary import summary_html

    records = [{"nodeid": "t.py::a[<script>x</script>]", "name": "a", "status": "passed", "summary": "equal"},
               {"nodeid": "t.py::b", "name": "b", "status": "failed", "summary": "different",
                "artifacts": {"actual": "../outside.png", "heatmap": "/etc/x.png", "html": "b.html"}}]
    page = summary_html(records, tmp_path, None, None)
    assert page.index("t.py::b") < page.index("t.py::a")
    assert "<script>x" not in page and "&lt;script&gt;x" in page
    assert "outside.png" not in page and "/etc/x.png" not in page  # never a link out of the folder
    assert 'src="b.html"' in page and "not recorded" in page


# ---- the compare page -------------------------------------------------------


def test_compare_page_of_a_wrong_reference(browser, tmp_path, monkeypatch):
    from selenium.webdriver.common.by import By

    import reference.shaders as twins
    from renderer.cli import main
    from renderer.equivalence import CAUSE_COLORS, CAUSES, STAGES

    original = twins.mesh_frag
    monkeypatch.setattr(twins, "mesh_frag", lambda *a, **k: original(*a, **k) * np.float32(0.98))
    page = tmp_path / "compare.html"
    args = ["compare", str(ROOT / "scenes" / "shading_models.toml"), "--html", str(page), "--validation"]
    assert main(args) == 1
    shot = open_page(browser, page, tmp_path / "compare_page.png")
    verdict = browser.find_element(By.CSS_SELECTOR, "h1 .verdict")
    assert verdict.text == "NOT EQUIVALENT" and on_first_screen(browser, verdict)
    image = browser.find_element(By.CSS_SELECTOR, "img.diffimg")
    assert on_first_screen(browser, image)
    assert shows_color(shot, rect(browser, image), CAUSE_COLORS["unknown"], tolerance=10)
    legend = browser.find_element(By.CSS_SELECTOR, ".legend-table").text
    assert all(cause in legend for cause in CAUSES)
    stages = browser.find_element(By.XPATH, "//h2[.='Stages']/following-sibling::table[1]").text
    assert all(stage in stages for stage in STAGES)
    causes = browser.find_element(By.XPATH, "//h2[starts-with(., 'Causes')]/following-sibling::table[1]").text
    assert "unknown" in causes and "budget" in causes
    crops = browser.find_elements(By.CSS_SELECTOR, ".crop")
    unknown = [c for c in crops if "unknown" in c.text.split("\n")[0]]  # the report's "worst" list may lead
    assert unknown                                                        # with another cause; one is unknown
    crop = unknown[0].find_element(By.TAG_NAME, "img")
    browser.execute_script("arguments[0].scrollIntoView()", crop)
    assert browser.save_screenshot(str(tmp_path / "compare_crop.png"))
    shot = np.asarray(PILImage.open(tmp_path / "compare_crop.png").convert("RGB"))
    assert shows_color(shot, rect(browser, crop), CAUSE_COLORS["unknown"], tolerance=10)


def test_compare_page_reads_the_per_cause_report_form(tmp_path):
    from renderer.equivalence import CAUSES
    from renderer.reports.compare_page import compare_html

    cause_map = np.zeros((40, 50), np.int8)
    cause_map[30, 40] = CAUSES.index("unknown") + 1
    report = {"equivalent": False, "scene": "s.toml",
              "stages": {"color": {"elements": 2000, "mismatches": 1, "max_abs": 3.0, "max_ulp": 0,
                                   "causes": {"unknown": {"elements": 1, "max_diff": 3.5, "budget": 0.25}}}},
              "legend": {"unknown": [1, 2, 3]},
              "worst": [{"x": 40, "y": 30, "stage": "color", "cause": "unknown", "diff": 3.5, "budget": 0.25}]}
    page = compare_html(report, np.zeros((40, 50, 4), np.uint8), cause_map)
    assert "NOT EQUIVALENT" in page and "rgb(1, 2, 3)" in page
    assert "3.5" in page and "0.25" in page and 'data-x="40" data-y="30"' in page
    assert "stage color" in page


def test_compare_pages_legend_counts_the_pixels_of_each_cause():
    """reports.md: the cause-colored image with its legend (pixels per cause): each cause's row counts the
    pixels the cause map gives it, whatever the counts and the order the legend lists the causes in."""
    import re

    from renderer.equivalence import CAUSE_COLORS, CAUSES
    from renderer.reports.compare_page import compare_html

    rng = np.random.default_rng(7)
    cause_map = rng.integers(0, len(CAUSES) + 1, (40, 50)).astype(np.int8)
    for legend_order in (CAUSES, CAUSES[::-1]):
        report = {"equivalent": False, "scene": "s.toml", "stages": {}, "worst": [],
                  "legend": {c: list(CAUSE_COLORS[c]) for c in legend_order}}
        page = compare_html(report, np.zeros((40, 50, 4), np.uint8), cause_map)
        rows = dict(re.findall(r'</span>([a-z -]+)</td><td class="num">(\d+)</td>', page))
        assert rows == {c: str(int((cause_map == CAUSES.index(c) + 1).sum())) for c in CAUSES}


def test_golden_summary_sets_the_golden_driver_beside_the_run(tmp_path):
    from renderer.reports.golden_summary import summary_html

    golden_env = {"python": "3.11.7", "renderer": {"driver_info": "Mesa 25.0.7 (LLVM 19.1.7)", "device": "llvmpipe"}}
    run_env = {"python": "3.11.7", "renderer": {"driver_info": "Mesa 22.3.6 (LLVM 15.0.6)", "device": "llvmpipe",
                                                "mesa_version": "22.3.6"}}
    records = [{"nodeid": "t.py::a", "name": "a", "status": "failed", "summary": "different",
                "golden_environment": golden_env, "tolerance": {"threshold": 1.0, "max_bad": "0", "shift": None}}]
    page = summary_html(records, tmp_path, None, run_env)
    assert '<tr><td class="differs">driver</td>' in page  # recorded on both sides, and not the same
    assert "<tr><td>device</td>" in page and "<tr><td>python</td>" in page
    assert "<tr><td>Mesa</td>" in page  # the golden did not record it: unknown, not a difference
    assert "Mesa 25.0.7 (LLVM 19.1.7) on llvmpipe" in page and '<b class="bad">differs</b>' in page
    assert "<p>tolerance: threshold 1.0, max bad 0</p>" in page


def test_compare_html_to_a_missing_directory_is_one_line_and_nothing_rendered(tmp_path, capsys):
    from renderer.cli import main

    out = tmp_path / "no" / "such" / "page.html"
    assert main(["compare", str(ROOT / "scenes" / "shading_models.toml"), "--html", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "--html" in err and "does not exist" in err
    assert not out.parent.exists()


@pytest.mark.unit
@pytest.mark.parametrize("shape", [(64, 64), (40, 100), (100, 40), (24, 24), (10, 64), (64, 7), (1, 1)])
def test_every_crop_is_a_whole_window_inside_the_image_holding_its_pixel(shape):
    """A crop is CROP_SIZE square (the image's side where the image is smaller), inside the image, holding its
    pixel, centered on it where the image allows: at every pixel, the corners and edges included."""
    from renderer.reports.page import CROP_SIZE, crop_box

    h, w = shape
    sw, sh = min(CROP_SIZE, w), min(CROP_SIZE, h)
    for y in range(h):
        for x in range(w):
            x0, y0, x1, y1 = crop_box(shape, x, y)
            assert (x1 - x0, y1 - y0) == (sw, sh), (x, y)
            assert 0 <= x0 <= x < x1 <= w and 0 <= y0 <= y < y1 <= h, (x, y)
            centered = (x - sw // 2, y - sh // 2)
            assert x0 == min(max(centered[0], 0), w - sw) and y0 == min(max(centered[1], 0), h - sh)
            if sw // 2 <= x <= w - sw + sw // 2:
                assert x0 == x - sw // 2  # away from the edges: centered


@pytest.mark.unit
def test_the_compare_page_crops_the_largest_differences_of_the_worst_list():
    """docs/reports.md: compare --html shows crops of the worst pixels. The report's `worst` is the largest
    first (docs/compare.md): the page takes its first MAX_CROPS spots in that order, leaving out one within
    a crop of a spot already taken and one outside the image, whatever the list's length."""
    from renderer.reports.compare_page import MAX_CROPS, worst_pixels

    cause_map = np.zeros((64, 96), np.uint8)
    places = [(5, 5), (40, 5), (80, 5), (7, 9), (5, 40), (40, 40), (200, 3), (80, 40), (20, 60), (60, 60),
              (90, 60), (45, 25)]
    worst = [{"x": x, "y": y, "stage": "color", "cause": "unknown", "diff": float(100 - i), "budget": 0.0}
             for i, (x, y) in enumerate(places)]
    chosen = worst_pixels({"worst": worst}, cause_map)
    expected = [p for p in places if p not in ((7, 9), (200, 3))][:MAX_CROPS]
    assert [(c["x"], c["y"]) for c in chosen] == expected
    assert [c["diff"] for c in chosen] == sorted((c["diff"] for c in chosen), reverse=True)


@pytest.mark.unit
def test_without_a_worst_list_the_compare_page_crops_the_unknown_pixels_first_and_most():
    """No `worst` in the report: one spot per cause present, the unknown pixels (those that fail the
    comparison) first, then the rest of the crops to more unknown spots."""
    from renderer.equivalence import CAUSES
    from renderer.reports.compare_page import MAX_CROPS, worst_pixels

    unknown, explained = CAUSES.index("unknown") + 1, CAUSES.index("built-in precision") + 1
    cause_map = np.zeros((64, 96), np.uint8)
    for k in range(8):  # separate spots of each, far enough apart to be cropped alone
        cause_map[4 + 28 * (k // 4), 4 + 24 * (k % 4)] = unknown
        cause_map[16 + 28 * (k // 4), 16 + 24 * (k % 4)] = explained
    chosen = worst_pixels({}, cause_map)
    kinds = [int(cause_map[c["y"], c["x"]]) for c in chosen]
    assert len(chosen) == MAX_CROPS and kinds[0] == unknown
    assert kinds.count(explained) == 1 and kinds.count(unknown) == MAX_CROPS - 1


@pytest.mark.unit
@pytest.mark.parametrize("with_bad", [False, True])
def test_the_diff_pages_crops_never_show_ignored_pixels(with_bad):
    """docs/diff.md: when no pixel is bad, the report crops the largest differences within tolerance instead;
    ignored pixels (--ignore, a mask) are judged by nothing, so no crop is taken for them, however large their
    differences, with bad pixels and without."""
    import types

    from renderer.reports.diff_page import crop_spots

    rng = np.random.default_rng(5)
    diff = rng.uniform(0, 2, (80, 120))
    ignored = np.zeros(diff.shape, bool)
    ignored[10:30, 60:110] = True  # a timestamp overlay
    diff[ignored] = 200.0
    bad = np.zeros(diff.shape, bool)
    if with_bad:
        bad[70, 5] = bad[40, 40] = True
        diff[70, 5], diff[40, 40] = 50.0, 60.0
    spots = crop_spots(types.SimpleNamespace(diff=diff, bad=bad, ignored=ignored))
    assert spots and not any(ignored[y, x] for x, y, _ in spots)
    assert [(x, y) for x, y, is_bad in spots if is_bad] == ([(40, 40), (5, 70)] if with_bad else [])
