"""`renderer diff`'s documented contract where the other imagediff tests do not look: a directory given as an
image, fully transparent images, the heatmap's background and its NaN/inf white, the legend's counts, the HTML
report's motion row, the net change's allowances at every pixel (docs/diff.md's sums, fresh seeds), a tile
reached by an ignored pixel, a pixel equal in both images under --shift, --fail-above at a fraction, an infinity
against huge finite values, FLIP over black and white, a float golden's .npy bytes, frames of different layouts,
the JSON's fields against docs/diff.md's table, the statistics of images that cannot be compared, the heatmap's
ramp, NaN and inf in one image under every metric.
Expected values are worked out here from the documentation, not read from the code.
"""

from __future__ import annotations

import io
import json
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from PIL import Image as PILImage
from runseed import fresh_seeds
from test_imagediff import run_diff

from renderer.imagediff.io import _mode_array, _widen, image_from_array, npy_bytes, to_uint8

pytestmark = pytest.mark.unit


def save(path, arr):
    PILImage.fromarray(arr).save(path)
    return path


def test_a_directory_given_as_an_image_is_refused_naming_it(tmp_path, capsys):
    image = save(tmp_path / "a.png", np.zeros((4, 4, 3), np.uint8))
    for argv in ((tmp_path, image), (image, tmp_path)):
        rc, out, err = run_diff(capsys, *argv)
        assert rc == 2 and out == ""
        assert err.strip().endswith("is a directory, not an image") and str(tmp_path) in err


def test_fully_transparent_images_are_equal_whatever_colour_they_store(tmp_path, capsys):
    rng = np.random.default_rng(7)
    a, b = (np.dstack([rng.integers(0, 256, (9, 11, 3), dtype=np.uint8), np.zeros((9, 11), np.uint8)])
            for _ in range(2))
    assert (a[..., :3] != b[..., :3]).any()
    rc, out, err = run_diff(capsys, save(tmp_path / "a.png", a), save(tmp_path / "b.png", b))
    assert rc == 0, out + err
    rc, out, err = run_diff(capsys, tmp_path / "a.png", tmp_path / "b.png", "--alpha", "straight")
    assert rc == 1, out + err  # the stored colour counts only when asked for


def test_the_heatmap_background_is_a_as_dim_grey(tmp_path, capsys):
    """Where A and B agree, the heatmap is 25 + 0.35 x A's Rec. 709 luma (R 0.2126, G 0.7152, B 0.0722) in
    each channel; the one changed pixel is not background."""
    rng = np.random.default_rng(11)
    a = rng.integers(0, 256, (14, 18, 3), dtype=np.uint8)
    b = a.copy()
    b[5, 7] ^= 0x40
    heat_path = tmp_path / "heat.png"
    rc, _, err = run_diff(capsys, save(tmp_path / "a.png", a), save(tmp_path / "b.png", b), "--heatmap", heat_path)
    assert rc == 1, err
    heat = np.asarray(PILImage.open(heat_path).convert("RGB")).astype(np.int64)
    luma = a[..., 0] * 0.2126 + a[..., 1] * 0.7152 + a[..., 2] * 0.0722
    expected = np.rint(25.0 + 0.35 * luma).astype(np.int64)
    same = np.ones(a.shape[:2], bool)
    same[5, 7] = False
    for c in range(3):  # within one level: the code works in float32
        assert np.abs(heat[..., c][same] - expected[same]).max() <= 1
    assert np.abs(heat[5, 7] - expected[5, 7]).max() > 1


def test_the_html_report_names_the_motion_tolerance_and_what_it_excused(tmp_path, capsys):
    yy, xx = np.mgrid[0:24, 0:32].astype(np.float64)
    a = np.clip(np.dstack([xx * 7, yy * 9, xx * 3 + yy * 4]), 0, 255).astype(np.uint8)
    b = np.clip(np.dstack([(xx + 0.4) * 7, yy * 9, (xx + 0.4) * 3 + yy * 4]), 0, 255).astype(np.uint8)
    html, js = tmp_path / "r.html", tmp_path / "r.json"
    rc, _, err = run_diff(capsys, save(tmp_path / "a.png", a), save(tmp_path / "b.png", b), "--shift", "1",
                          "--html", html, "--json", js)
    data = json.loads(js.read_text())
    assert rc in (0, 1) and data["unshifted_bad_pixels"] > 0, err
    page = html.read_text()
    assert f'<td>motion</td><td>--shift 1 ({data["unshifted_bad_pixels"]} bad pixels without it)</td>' in page
    rc, _, err = run_diff(capsys, tmp_path / "a.png", tmp_path / "b.png", "--offset-match", "1", "--html", html,
                          "--json", js)
    assert rc in (0, 1), err
    data = json.loads(js.read_text())
    assert f'<td>motion</td><td>--offset-match 1 ({data["unshifted_bad_pixels"]} bad pixels without it)</td>' \
        in html.read_text()


@pytest.mark.parametrize("shape", [(2, 2), (3, 5), (7, 4), (6, 9)])
@pytest.mark.parametrize("fn", [np.minimum, np.maximum])
def test_the_net_change_neighbour_range_is_over_the_eight_neighbours_inside_the_plane(shape, fn):
    """docs/diff.md: a pixel's aliasing allowance is how far it lies outside its eight neighbours' range; the
    neighbours are those inside the plane (brute force here, every pixel, the border ones included)."""
    from renderer.imagediff.netchange import _ring

    p = np.random.default_rng(sum(shape)).integers(0, 256, shape, dtype=np.uint8)
    got = _ring(p, fn)
    h, w = shape
    for y in range(h):
        for x in range(w):
            ring = [p[j, i] for j in range(max(0, y - 1), min(h, y + 2)) for i in range(max(0, x - 1), min(w, x + 2))
                    if (j, i) != (y, x)]
            assert got[y, x] == fn.reduce(ring), (y, x)


def test_net_change_sums_of_a_tall_16_bit_plane_do_not_overflow():
    """Tile sums are exact integers: a strip of rows whose column sums pass 2^31 (16-bit samples, more than
    32,768 rows between the wanted rows) is summed in 64 bits."""
    from renderer.imagediff.netchange import _sparse_table

    height = 40_000
    p = np.full((height, 3), 65535, np.uint16)
    for table in (_sparse_table(p, np.array([0, height]), np.array([0, 1, 3]), floats=False),
                  _sparse_table.from_bands([(0, height, 0, 3, p)], np.array([0, height]), np.array([0, 1, 3]),
                                           height, 3)):
        assert table.at(height, 3) == 65535 * height * 3
        assert table.at(height, 1) == 65535 * height


@pytest.mark.parametrize("seed", fresh_seeds("imagediff-tables", 3, 0, 2**31))
def test_a_summed_area_table_made_band_by_band_is_the_one_made_from_the_plane(seed, monkeypatch):
    """The net change's tables of integer planes are made from bands (the allowances are never whole planes
    in memory): the same exact sums as from the whole plane, over generated planes of every integer type the
    net change sums, wanted rows and columns anywhere, and bands of any rows, some with columns left out
    (0 there)."""
    from renderer.imagediff import bands, netchange

    rng = np.random.default_rng(seed)
    print(f"seed {seed}")
    for _ in range(40):
        height, width = int(rng.integers(1, 60)), int(rng.integers(1, 60))
        dtype = rng.choice([np.uint8, np.uint16, np.int16, np.int32])
        top = min(int(np.iinfo(dtype).max), 2**30)
        plane = rng.integers(0, top + 1, (height, width)).astype(dtype)
        if rng.random() < 0.3:
            plane[:] = top
        rows = np.unique(rng.integers(0, height + 1, int(rng.integers(1, 8))))
        cols = np.unique(rng.integers(0, width + 1, int(rng.integers(1, 8))))
        monkeypatch.setattr(bands, "BAND_SAMPLES", int(rng.choice([1 << 20, rng.integers(1, 4 * width)])))
        s0 = int(rng.integers(0, width))
        s1 = int(rng.integers(s0 + 1, width + 1))

        def span(y0, y1, s0=s0, s1=s1):
            return None if rng.random() < 0.2 else (s0, s1)
        parts = list(netchange._banded(plane, plane, span, lambda p, q, top, bottom: p))
        seen = np.zeros_like(plane)
        for y0, y1, c0, c1, values in parts:
            seen[y0:y1, c0:c1] = values
        for made in (netchange._sparse_table.from_bands(parts, rows, cols, height, width),
                     netchange._sparse_table.from_bands(netchange._whole_bands(seen), rows, cols, height, width)):
            wanted = netchange._sparse_table(seen, rows, cols, floats=False)
            assert np.array_equal(made.values, wanted.values), seed
            assert np.array_equal(made.row_at, wanted.row_at) and np.array_equal(made.col_at, wanted.col_at)


def test_a_masked_pixel_is_judged_at_255_levels_unless_told(tmp_path, capsys):
    """docs/diff.md: `--mask-threshold` defaults to 255, so a masked pixel of [0, 1] images never counts as
    bad, even one 255 levels off; at 254 it does."""
    a = np.zeros((6, 6, 3), np.uint8)
    b = a.copy()
    b[2, 3] = 255
    mask = np.zeros((6, 6), np.uint8)
    mask[2, 3] = 255
    paths = save(tmp_path / "a.png", a), save(tmp_path / "b.png", b), save(tmp_path / "m.png", mask)
    rc, out, err = run_diff(capsys, paths[0], paths[1], "--mask", paths[2])
    assert rc == 0, out + err
    rc, out, err = run_diff(capsys, paths[0], paths[1], "--mask", paths[2], "--mask-threshold", "254")
    assert rc == 1, out + err


def test_shift_takes_0_to_16_pixels(tmp_path, capsys):
    """docs/diff.md: `--shift N`, 0..16; outside, a usage error (exit 2) naming the range."""
    a = save(tmp_path / "a.png", np.full((40, 40, 3), 90, np.uint8))
    for n in ("0", "16"):
        rc, out, err = run_diff(capsys, a, a, "--shift", n)
        assert rc == 0, out + err
    for n in ("17", "-1"):
        with pytest.raises(SystemExit) as exc:
            run_diff(capsys, a, a, "--shift", n)
        assert exc.value.code == 2, n
        assert "from 0 to 16" in capsys.readouterr().err


def legend(page: str) -> dict[str, int]:
    """The HTML report's legend: pixels per heatmap colour."""
    shown = re.search(r'<p class="legend">heatmap:(.*?)</p>', page).group(1)
    counts = {}
    for label, key in (("differs within tolerance", "within"), ("log scale)", "bad"),
                       ("NaN/inf mismatch", "nonfinite")):
        found = re.search(re.escape(label) + r" \(([0-9,]+) px\)", shown)
        counts[key] = int(found.group(1).replace(",", "")) if found else None
    return counts


def bowl_and_dot(tmp_path):
    """A smooth bowl (second differences 1 along each axis: an interpolation allowance of 2/8 level) and the
    same bowl with its centre raised 9 levels: one bad pixel under --shift 1, every other pixel equal."""
    yy, xx = np.mgrid[0:20, 0:20]
    bowl = (60 + ((xx - 10) ** 2 + (yy - 10) ** 2) // 2).astype(np.uint8)
    dot = bowl.copy()
    dot[10, 10] += 9
    return save(tmp_path / "a.png", bowl), save(tmp_path / "b.png", dot)


def test_under_shift_a_pixel_equal_in_both_images_has_no_difference(tmp_path, capsys):
    """docs/diff.md, Motion: a pixel's difference is how far it lies outside the other image's widened window
    range; a pixel equal in A and B lies inside it (its own value is in the window), so around a bad dot the
    heatmap shows no "differs within tolerance", whatever the allowance the dot's neighbourhood has."""
    a, b = bowl_and_dot(tmp_path)
    heat, html, js = tmp_path / "h.png", tmp_path / "r.html", tmp_path / "r.json"
    rc, _, err = run_diff(capsys, a, b, "--shift", "1", "--threshold", "1", "--heatmap", heat, "--html", html,
                          "--json", js)
    data = json.loads(js.read_text())
    assert rc == 1 and data["bad_pixels"] == 1 and data["spots"][0]["worst"] == [10, 10], err
    assert legend(html.read_text()) == {"within": 0, "bad": 1, "nonfinite": 0}
    shown = np.asarray(PILImage.open(heat).convert("RGB")).astype(np.int64)
    grey = np.rint(25.0 + 0.35 * np.asarray(PILImage.open(a).convert("L"), np.float64))
    equal = np.ones((20, 20), bool)
    equal[10, 10] = False
    assert np.abs(shown[equal] - grey[equal][:, None]).max() <= 1  # dim grey A: nothing differs there


def test_fail_above_caps_the_difference_the_shift_reports_to_the_fraction(tmp_path, capsys):
    """--fail-above LEVELS: a pixel more than LEVELS off fails, one at LEVELS does not; under --shift a
    pixel's difference holds fractions of a level (the allowance is in eighths), and the cap is not rounded."""
    a, b = bowl_and_dot(tmp_path)
    js = tmp_path / "r.json"
    run_diff(capsys, a, b, "--shift", "1", "--json", js)
    worst = json.loads(js.read_text())["spots"][0]["max_abs"]
    assert worst % 1 != 0  # the construction gives a fraction
    for cap, fatal in ((worst, 0), (worst - 0.125, 1), (math.floor(worst) + 0.01, 1)):
        rc, _, err = run_diff(capsys, a, b, "--shift", "1", "--max-bad", "1", "--fail-above", cap, "--json", js)
        data = json.loads(js.read_text())
        assert (data["fail_above_pixels"], rc) == (fatal, fatal), (cap, err)


def test_a_tile_holding_an_ignored_pixel_is_not_tested_for_its_net_change(tmp_path, capsys):
    """docs/diff.md, Motion: two tents whose flanks are darkened by 3 levels keep every pixel within its
    neighbours' range, but each tile's sum moves by far more than a move explains, so every changed pixel of
    a tested tile counts with its plain difference. 66x34 at --shift 1 has three tiles (32 square, a 1 pixel
    margin, at columns 1, 17 and 33); a pixel ignored in the reach of the first leaves that one untested,
    so its 16 columns no other tile covers are judged by the window range alone, while the others fail."""
    x = np.arange(66)
    a = np.repeat(np.where(x < 33, 255 - 6 * np.abs(x - 17), 255 - 6 * np.abs(x - 49))[None, :], 34, axis=0)
    b = a - 3 * ((x != 17) & (x != 49))
    pa, pb = save(tmp_path / "a.png", a.astype(np.uint8)), save(tmp_path / "b.png", b.astype(np.uint8))
    js, heat = tmp_path / "r.json", tmp_path / "h.png"

    def bad_columns(*ignore):
        run_diff(capsys, pa, pb, "--shift", "1", "--threshold", "1", "--heatmap", heat, "--json", js, *ignore)
        shown = np.asarray(PILImage.open(heat).convert("RGB")).astype(np.int64)
        ramp = (shown[..., 0] > 200) & (shown[..., 2] < 100)  # yellow to red: bad
        return json.loads(js.read_text())["bad_pixels"], ramp[1:33].sum(axis=0)

    tested, columns = bad_columns()
    assert (columns[1:65] >= 32 * (x[1:65] % 32 != 17)).all()  # every changed pixel of the tiles is bad
    untested, columns = bad_columns("--ignore", "0,0,1,1")
    assert (columns[17:65] >= 32 * (x[17:65] % 32 != 17)).all()  # the other two tiles still fail
    assert columns[1:17].sum() < 32 and untested < tested - 16 * 32 + 32


def test_a_nan_mismatch_is_white_on_the_heatmap_and_counted_apart_in_the_legend(tmp_path, capsys):
    """docs/diff.md, Heatmap: white is a NaN/inf mismatch; the legend gives the pixels of each colour, so a
    NaN where A is finite is one white pixel, not one of the bad ramp's."""
    a = np.full((6, 7, 3), 0.5, np.float32)
    b = a.copy()
    b[2, 3] = np.nan
    b[4, 1] = 0.9
    np.save(tmp_path / "a.npy", a)
    np.save(tmp_path / "b.npy", b)
    heat, html = tmp_path / "h.png", tmp_path / "r.html"
    rc, _, err = run_diff(capsys, tmp_path / "a.npy", tmp_path / "b.npy", "--heatmap", heat, "--html", html)
    assert rc == 1, err
    shown = np.asarray(PILImage.open(heat).convert("RGB"))
    assert shown[2, 3].tolist() == [255, 255, 255] and shown[4, 1].tolist() != [255, 255, 255]
    assert legend(html.read_text()) == {"within": 0, "bad": 1, "nonfinite": 1}


def test_translucent_images_are_judged_by_flip_over_black_and_over_white(tmp_path, capsys):
    """docs/diff.md, Metrics: FLIP sees colour only, so images with alpha are composited over black and over
    white and the larger error of the two counts. Worked out here with flip_evaluator on the composites."""
    import flip_evaluator

    rng = np.random.default_rng(5)
    a = rng.integers(0, 256, (16, 16, 4), dtype=np.uint8)
    b = a.copy()
    b[4:10, 4:10, :3] = 255 - b[4:10, 4:10, :3]
    b[8:14, 2:6, 3] //= 3
    worst = None
    for background in (0.0, 1.0):
        ra, rb = (np.float32(x[..., :3] / 255 * (x[..., 3:] / 255) + background * (1 - x[..., 3:] / 255))
                  for x in (a, b))
        error, _, _ = flip_evaluator.evaluate(ra, rb, "LDR", applyMagma=False)
        error = np.asarray(error, np.float64).reshape(16, 16)
        worst = error if worst is None else np.maximum(worst, error)
    js = tmp_path / "r.json"
    rc, _, err = run_diff(capsys, save(tmp_path / "a.png", a), save(tmp_path / "b.png", b), "--metric", "flip",
                          "--threshold", "20", "--json", js)
    data = json.loads(js.read_text())
    assert rc == 1, err
    assert data["flip_mean"] == pytest.approx(worst.mean(), rel=1e-6)
    assert data["bad_pixels"] == int(np.count_nonzero(worst * 255 > 20))


@pytest.mark.parametrize("seed", fresh_seeds("imagediff-allowances", 3, 0, 2**31))
def test_the_net_change_allowances_are_the_documented_sums_at_every_pixel(seed, monkeypatch):
    """docs/diff.md, Motion: per pixel, aliasing is how far it lies outside its eight neighbours' range (in A
    and in B) and steps is how much more it changed than N x its slope (½|v(x+1) − v(x−1)| + ½|v(y+1) − v(y−1)|,
    one-sided on the image's border) for A's slopes and for B's; the planes the tiles sum (twice these, in
    integers for integer images) are worked out here over the whole image, border rows and columns
    included, and the bands the differ works in (made a few rows high) change nothing."""
    from renderer.imagediff import bands, netchange

    rng = np.random.default_rng(seed)

    def ring(v, reduce):
        h, w = v.shape
        padded = np.pad(v, 1, constant_values=np.nan)
        return reduce(np.stack([padded[1 + dy:1 + dy + h, 1 + dx:1 + dx + w] for dy in (-1, 0, 1)
                                for dx in (-1, 0, 1) if (dy, dx) != (0, 0)]), axis=0)

    def slope(v):
        s = np.zeros_like(v)
        for axis in (0, 1):
            u = np.moveaxis(v, axis, 0)
            t = np.moveaxis(s, axis, 0)
            t[1:-1] += np.abs(u[2:] - u[:-2]) / 2
            t[0] += np.abs(u[1] - u[0])
            t[-1] += np.abs(u[-1] - u[-2])
        return s

    for dtype, top in ((np.uint8, 255), (np.uint16, 65535), (np.float32, 1.0)):
        h, w = (int(k) for k in rng.integers(2, 40, 2))
        n = int(rng.integers(1, 4))
        if dtype == np.float32:
            p, q = rng.random((h, w), np.float32), rng.random((h, w), np.float32)
        else:
            p = rng.integers(0, top + 1, (h, w)).astype(dtype)
            q = np.where(rng.random((h, w)) < 0.3, rng.integers(0, top + 1, (h, w)), p).astype(dtype)
        pf, qf = p.astype(np.float64), q.astype(np.float64)
        aliasing = sum(np.maximum(0, np.maximum(ring(v, np.nanmin) - v, v - ring(v, np.nanmax))) for v in (pf, qf))
        steps = sum(np.maximum(0, np.abs(qf - pf) - n * slope(v)) for v in (pf, qf))
        tolerance = 1e-5 if dtype == np.float32 else 0  # float32 differences, summed in float64
        for band_samples in (bands.BAND_SAMPLES, 3 * w):
            monkeypatch.setattr(bands, "BAND_SAMPLES", band_samples)
            assert np.abs(netchange._allowance2(p, q, n) - 2 * (aliasing + steps)).max() <= tolerance
            if dtype != np.float32:
                assert np.array_equal(netchange._steps2(p, q, n), 2 * steps)


def test_npy_bytes_are_the_array_as_numpy_saves_it():
    """A float golden is kept as .npy (docs/diff.md, golden-image tests): its bytes load back bit for bit."""
    array = np.random.default_rng(3).random((5, 4, 4)).astype(np.float32)
    array[1, 2] = [np.nan, np.inf, -np.inf, -0.0]
    loaded = np.load(io.BytesIO(npy_bytes(array)), allow_pickle=False)
    assert loaded.dtype == array.dtype and loaded.tobytes() == array.tobytes()


def test_animation_frames_of_different_layouts_are_widened_by_value():
    """An animation's frames compared in the widest layout (docs/diff.md, Inputs): grey spread to RGB, no alpha
    made opaque, an alpha kept as stored; and a palette with alpha read as RGBA by value."""
    grey = np.arange(12, dtype=np.uint8).reshape(3, 4, 1)
    grey_alpha = np.concatenate([grey + 100, grey + 7], axis=2)
    rgb = np.stack([grey[..., 0], grey[..., 0] + 1, grey[..., 0] + 2], axis=2)
    frame, first, frames = _widen(grey_alpha, rgb, [grey])
    opaque = np.full((3, 4, 1), 255, np.uint8)
    assert np.array_equal(first, np.concatenate([rgb, opaque], axis=2))
    assert np.array_equal(frames[0], np.concatenate([grey.repeat(3, axis=2), opaque], axis=2))
    assert np.array_equal(frame, np.concatenate([(grey + 100).repeat(3, axis=2), grey + 7], axis=2))
    palette = PILImage.new("PA", (2, 1))
    palette.putpalette([10, 20, 30, 200, 100, 50])
    palette.putdata([(0, 255), (1, 40)])
    assert _mode_array(palette, "p.png").tolist() == [[[10, 20, 30, 255], [200, 100, 50, 40]]]


@pytest.mark.parametrize("scale", [1.0, 1e300, 1e305, 3e305])
def test_an_infinity_in_one_image_is_bad_under_shift_whatever_the_magnitudes(tmp_path, capsys, scale):
    """docs/diff.md, Levels: NaN or inf in only one image is an infinite difference, always bad. Near the top
    of float64 (levels still finite, their second differences not) the window's interpolation allowance
    overflows to infinity; an infinite pixel stays infinitely far from a finite window all the same."""
    yy, xx = np.mgrid[0:12, 0:12]
    a = scale * ((xx % 2) + 0.5 * (yy % 3))[..., None]
    np.save(tmp_path / "a.npy", a)
    for value in (-np.inf, np.inf, np.nan):
        b = a.copy()
        b[5, 5] = value
        np.save(tmp_path / "b.npy", b)
        for motion in ((), ("--shift", "1"), ("--shift", "2"), ("--offset-match", "1")):
            rc, _, err = run_diff(capsys, tmp_path / "a.npy", tmp_path / "b.npy", *motion, "--json",
                                  tmp_path / "r.json")
            data = json.loads((tmp_path / "r.json").read_text())
            worst = data["spots"][0]["worst"] if data["spots"] else None
            assert (rc, data["bad_pixels"], worst) == (1, 1, [5, 5]), (value, motion, err)


def test_the_display_of_a_float_image_clips_its_levels_and_shows_nan_as_0():
    """The reports show A and B as 8-bit pictures: levels rounded and clipped to 0..255, NaN as 0."""
    values = np.array([[[0.5, np.nan, np.inf], [-np.inf, -0.2, 2.0]]], np.float32)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        shown = to_uint8(image_from_array(values))
    assert shown.tolist() == [[[128, 0, 255], [0, 0, 255]]]


def test_a_one_level_change_of_a_tiles_flanks_is_beyond_the_rounding_noise(tmp_path, capsys):
    """docs/diff.md, Motion: the rounding and noise allowance is 6·√(|T|·((s_A² + s_B²)/12 + t²/3)), 78 levels
    for a 32x32 tile of two 8-bit images at threshold 0; a tent's flanks darkened by one level move the tile's
    sum by about 990, so every changed pixel of the one tile of a 34x34 pair at --shift 1 counts."""
    x = np.arange(34)
    a = np.repeat((255 - 6 * np.abs(x - 17))[None, :], 34, axis=0)
    b = a - (x != 17)
    js = tmp_path / "r.json"
    run_diff(capsys, save(tmp_path / "a.png", a.astype(np.uint8)), save(tmp_path / "b.png", b.astype(np.uint8)),
             "--shift", "1", "--json", js)
    assert json.loads(js.read_text())["bad_pixels"] >= 32 * 31


@pytest.mark.parametrize("motion, shift, mode", [((), 0, None), (("--shift", "2"), 2, "range"),
                                                 (("--offset-match", "3"), 3, "offset")])
def test_the_jsons_motion_thresholds_say_which_test_ran(tmp_path, capsys, motion, shift, mode):
    """docs/diff.md, JSON fields: `shift` (N of --shift or --offset-match, 0 if neither), `shift_mode` (range,
    offset, or null)."""
    image = save(tmp_path / "a.png", np.full((40, 40, 3), 90, np.uint8))
    js = tmp_path / "r.json"
    run_diff(capsys, image, image, *motion, "--json", js)
    thresholds = json.loads(js.read_text())["thresholds"]
    assert (thresholds["shift"], thresholds["shift_mode"]) == (shift, mode)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_net_change_passes_under_the_rounding_noise_and_fails_over_it(tmp_path, capsys, seed):
    """docs/diff.md, Motion: 6·√(|T|·((s_A² + s_B²)/12 + t²/3) + L_T) levels, for the one 32x32 tile of a
    34x34 8-bit pair at --shift 1 and threshold 0 with k pixels changed by one level about 6·√(170.7 + k): one
    move along the wave's slopes (±6 levels a pixel, as many pixels each way) takes out of the k changes' Σ c²
    = k only (k_up − k_down)²/1024, a fraction of a level for the k here. Under
    a triangle wave of period 32 along x every moved sum of the tile is the same, and off its apexes no pixel
    has an allowance of its own (its slope is 6 levels a pixel), so k of those pixels darkened by one level put
    the tile k outside its moved range: k at three quarters of its allowance (k = 69) passes, at five quarters
    (k = 131) every one of them counts."""
    def noise(k):
        return 6 * math.sqrt(32 * 32 * (1 + 1) / 12 + k)

    under = max(k for k in range(1, 400) if k <= 0.75 * noise(k))  # the most k at three quarters of noise(k)
    over = min(k for k in range(1, 400) if k > 1.25 * noise(k))  # the fewest beyond five quarters of it
    assert (under, over) == (69, 131)
    x = np.arange(34)
    a = np.repeat((100 + 6 * np.minimum(x % 32, 32 - x % 32))[None, :], 34, axis=0)
    places = [(y, i) for y in range(1, 33) for i in range(1, 33) if i % 16]  # the tile, less the apexes
    rng = np.random.default_rng(seed)
    for k, bad in ((under, 0), (over, None)):
        b = a.copy()
        for index in rng.choice(len(places), k, replace=False):
            b[places[index]] -= 1
        js = tmp_path / "r.json"
        run_diff(capsys, save(tmp_path / "a.png", a.astype(np.uint8)), save(tmp_path / "b.png", b.astype(np.uint8)),
                 "--shift", "1", "--json", js)
        assert json.loads(js.read_text())["bad_pixels"] == (k if bad is None else bad), k


@pytest.mark.parametrize("size", [30, 33, 34])
@pytest.mark.parametrize("transposed", [False, True])
def test_an_image_narrower_than_a_tile_and_its_margins_has_no_net_change_test(tmp_path, capsys, size, transposed):
    """docs/diff.md, Motion: tiles are 32 pixels square and larger, within the image less N on each side, so a
    pair under 32 + 2N pixels wide, or as many tall, is judged by the window range alone: the flanks' change
    that a tile would fail passes; at 32 + 2N a tile fits, and fails it."""
    x = np.arange(size)
    a = np.repeat((255 - 6 * np.abs(x - 15))[None, :], 80, axis=0)
    b = a - 3 * (x != 15)
    a, b = (a.T, b.T) if transposed else (a, b)
    js = tmp_path / "r.json"
    run_diff(capsys, save(tmp_path / "a.png", a.astype(np.uint8)), save(tmp_path / "b.png", b.astype(np.uint8)),
             "--shift", "1", "--threshold", "1", "--json", js)
    data = json.loads(js.read_text())
    assert data["unshifted_bad_pixels"] == 80 * (size - 1)
    if size < 32 + 2:
        assert data["bad_pixels"] <= 80 * 2  # the peak's neighbours
    else:
        assert data["bad_pixels"] > 80 * 2


@pytest.mark.parametrize("motion", [(), ("--shift", "1"), ("--offset-match", "1")])
def test_an_opaque_image_against_one_with_a_translucent_pixel_differs_there(tmp_path, capsys, motion):
    """docs/diff.md: a pixel's difference is its largest channel difference, alpha included, with motion
    tolerance too; an image without alpha is opaque."""
    rgb = np.full((10, 10, 3), 120, np.uint8)
    rgba = np.dstack([rgb, np.full((10, 10), 255, np.uint8)])
    rgba[4, 6, 3] = 200
    js = tmp_path / "r.json"
    for a, b in ((rgb, rgba), (rgba, rgb)):
        rc, _, err = run_diff(capsys, save(tmp_path / "a.png", a), save(tmp_path / "b.png", b), *motion, "--json", js)
        data = json.loads(js.read_text())
        assert (rc, data["bad_pixels"], [s["worst"] for s in data["spots"]]) == (1, 1, [[6, 4]]), err


@pytest.mark.parametrize("given, shown, allowed", [(None, "0", 0), ("5", "5", 5), ("0.1%", "0.1%", 0),
                                                   ("12%", "12%", 12)])
def test_the_json_gives_max_bad_as_given_and_the_count_it_came_to(tmp_path, capsys, given, shown, allowed):
    """docs/diff.md, JSON fields: thresholds.max_bad as given, allowed_bad the count (100 pixels compared)."""
    a = save(tmp_path / "a.png", np.zeros((10, 10, 3), np.uint8))
    js = tmp_path / "r.json"
    run_diff(capsys, a, a, *(("--max-bad", given) if given else ()), "--json", js)
    thresholds = json.loads(js.read_text())["thresholds"]
    assert (thresholds["max_bad"], thresholds["allowed_bad"]) == (shown, allowed)


def _json_field_table() -> dict[str, str]:
    """docs/diff.md's JSON fields table: each field named in a row's first cell -> that row's meaning."""
    text = (Path(__file__).resolve().parent.parent / "docs" / "diff.md").read_text()
    section = text.split("### JSON fields", 1)[1].split("\n#", 1)[0]
    fields = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 2 and cells[0].startswith("`"):
            for name in re.findall(r"`([a-z_]+)`", cells[0]):
                fields[name] = cells[1]
    return fields


def test_the_json_has_every_documented_field_and_no_other(tmp_path, capsys):
    """docs/diff.md, JSON fields: the report's fields are the table's, each object's keys named in its row, the
    version 1 and the spot size 24 as the table says."""
    table = _json_field_table()
    a_arr = np.zeros((30, 40, 4), np.uint8)
    a_arr[..., 3] = 255
    b_arr = a_arr.copy()
    b_arr[5, 7, 0] = 90
    a, b = save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr)
    js = tmp_path / "r.json"
    rc = run_diff(capsys, a, b, "--json", js, "--shift", "1", "--fail-above", "200", "--ignore", "0,0,2,2")[0]
    data = json.loads(js.read_text())
    assert rc == 1 and sorted(data) == sorted(table)
    assert (data["version"], data["spot_size"]) == (1, 24)
    assert table["version"].endswith(", 1") and table["spot_size"].startswith("24")
    assert data["spots"], "a difference makes a spot, whose keys are checked below"
    for name, value in data.items():
        objects = value if isinstance(value, list) and value and isinstance(value[0], dict) else [value]
        for obj in objects:
            if isinstance(obj, dict):
                undocumented = [k for k in obj if f"`{k}`" not in table[name]]
                assert not undocumented, f"{name}: {undocumented} not in docs/diff.md's row: {table[name]}"



def save_npy(path, arr):
    np.save(path, arr)
    return path


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("metric", ["abs", "rmse", "flip"])
def test_nan_or_inf_in_one_image_only_is_bad_under_every_metric(tmp_path, capsys, value, metric):
    """docs/diff.md, Levels: NaN or inf in only one image is an infinite difference, always bad (whatever the
    metric), and the same value in both at the same place is equal. To FLIP a non-finite value is black
    (docs/diff.md, Metrics), so against a black pixel it gives its neighbours no FLIP error: that one pixel is
    bad, no other."""
    a_arr = np.zeros((16, 16, 3), np.float32)
    a_arr[8:, :, 1] = 0.5  # not all black: FLIP's filters have something to spread
    b_arr = a_arr.copy()
    b_arr[4, 5, 0] = value
    a, b = save_npy(tmp_path / "a.npy", a_arr), save_npy(tmp_path / "b.npy", b_arr)
    js = tmp_path / "r.json"
    rc, out, err = run_diff(capsys, a, b, "--metric", metric, "--threshold", "0", "--json", js)
    data = json.loads(js.read_text())
    assert (rc, data["equal"], data["bad_pixels"], data["max_abs"]) == (1, False, 1, None), out + err
    assert [s["worst"] for s in data["spots"]] == [[5, 4]] and data["spots"][0]["max_abs"] is None
    if metric == "flip":
        assert data["flip_mean"] == 0.0  # FLIP itself saw black against black
    both = save_npy(tmp_path / "both.npy", b_arr)
    assert run_diff(capsys, b, both, "--metric", metric, "--threshold", "0")[0] == 0


@pytest.mark.parametrize("threshold", [0, 3, 40])
def test_a_bad_pixels_heatmap_colour_is_the_documented_ramp_at_its_log_magnitude(tmp_path, capsys, threshold):
    """docs/diff.md, Heatmap: a bad pixel d levels off with tolerance T is at t = (ln(1+d) - ln(1+T)) /
    (ln 256 - ln(1+T)) on the ramp yellow (t 0) -> orange (1/3) -> red (2/3) -> magenta (1), linear between, to
    whole levels. Every difference 1..255 once, in grey, so the background does not enter."""
    d = np.arange(1, 256, dtype=np.uint8)
    a = np.zeros((1, 255), np.uint8)
    heat = tmp_path / "heat.png"
    rc, _, err = run_diff(capsys, save(tmp_path / "a.png", a), save(tmp_path / "b.png", d[None, :]),
                          "--threshold", str(threshold), "--heatmap", heat)
    assert rc == 1, err
    shown = np.asarray(PILImage.open(heat).convert("RGB")).astype(np.int64)[0]
    bad = d.astype(np.float64) > threshold
    t = np.clip((np.log1p(d[bad].astype(np.float64)) - math.log1p(threshold))
                / (math.log(256) - math.log1p(threshold)), 0, 1)
    stops = [0, 1 / 3, 2 / 3, 1]
    colours = {"R": [255, 255, 230, 255], "G": [255, 140, 0, 0], "B": [0, 0, 0, 255]}
    expected = np.stack([np.interp(t, stops, colours[c]) for c in "RGB"], axis=-1)
    off = np.abs(shown[bad] - expected)
    assert off.max() <= 0.5 + 1e-9, np.argwhere(off > 0.5 + 1e-9)[:5]  # rounded: a half either way
    assert tuple(shown[-1]) == (255, 0, 255)  # 255 levels off: magenta, whatever the tolerance


@pytest.mark.parametrize("mismatch", ["size", "frames"])
def test_images_that_cannot_be_compared_have_every_statistic_0_or_null(tmp_path, capsys, mismatch):
    """docs/diff.md, JSON fields: `comparable` is false for a size or frame-count mismatch, and then the
    statistics are 0/null, whatever the options asked for (an ignore rectangle, --fail-above, --shift)."""
    still = np.full((10, 12, 4), 255, np.uint8)
    a = save(tmp_path / "a.png", still)
    if mismatch == "size":
        b = save(tmp_path / "b.png", np.full((11, 12, 4), 255, np.uint8))
    else:
        frames = [PILImage.fromarray(still), PILImage.fromarray(255 - still)]
        b = tmp_path / "b.png"
        frames[0].save(b, save_all=True, append_images=frames[1:], duration=100)
    js = tmp_path / "r.json"
    rc, out, err = run_diff(capsys, a, b, "--json", js, "--ignore", "0,0,3,3", "--fail-above", "9", "--shift", "1",
                            "--max-bad", "10%")
    data = json.loads(js.read_text())
    assert (rc, data["comparable"], data["reason"], data["frames"]["compared"]) == (1, False, mismatch, 0), err
    counts = {k: data[k] for k in ("pixels", "compared_pixels", "ignored_pixels", "masked_pixels", "bad_pixels",
                                   "bad_fraction", "fail_above_pixels")}
    assert counts == dict.fromkeys(counts, 0) and data["thresholds"]["allowed_bad"] == 0
    measures = {k: data[k] for k in ("unshifted_bad_pixels", "max_abs", "mean_abs", "rmse", "psnr", "flip_mean")}
    assert measures == dict.fromkeys(measures) and data["gate"] == {"value": None, "limit": None}
    assert (data["spots"], data["compared_channels"], data["frames"]["bad_pixels"]) == ([], [], None)


def test_the_html_report_states_the_figures_with_their_units_and_the_legend_in_words(tmp_path, capsys):
    """docs/diff.md: the HTML report's statistics are the JSON's figures, each with its unit (levels, dB, six
    significant digits), and its legend names each colour of the heatmap with its count of pixels."""
    a_arr = np.zeros((30, 30, 3), np.uint8)
    b_arr = a_arr.copy()
    b_arr[3, 4], b_arr[10, 10], b_arr[20, 20, 1] = 9, 200, 1  # two bad at threshold 2, one within
    html = tmp_path / "r.html"
    rc, _, err = run_diff(capsys, save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr),
                          "--threshold", "2", "--heatmap", tmp_path / "h.png", "--html", html)
    assert rc == 1, err
    page = html.read_text()
    rows = dict(re.findall(r"<tr><td>([^<]*)</td><td>([^<]*)</td></tr>", page))
    d = np.abs(b_arr.astype(np.float64) - a_arr)
    rmse = math.sqrt(float(np.mean(d ** 2)))
    assert {k: rows[k] for k in ("threshold", "max bad", "bad pixels", "ignored / masked pixels", "max abs",
                                 "mean abs", "RMSE", "PSNR")} == {
        "threshold": "2 levels", "max bad": "0 (= 0 pixels)", "bad pixels": "2 of 900 compared (0.2222%)",
        "ignored / masked pixels": "0 / 0", "max abs": "200 levels", "mean abs": f"{d.mean():.6g} levels",
        "RMSE": f"{rmse:.6g} levels", "PSNR": f"{20 * math.log10(255 / rmse):.6g} dB"}
    shown = re.sub(r"<[^>]*>", "|", re.search(r'<p class="legend">(.*?)</p>', page).group(1))
    assert [s for s in shown.split("|") if s] == [
        "heatmap:", "differs within tolerance (1 px)", "masked, within mask tolerance (0 px)",
        "bad, threshold → 255 levels (log scale) (2 px)", "NaN/inf mismatch (0 px)", "ignored (0 px)"]


@pytest.mark.parametrize("options", [(), ("--metric", "rmse"), ("--shift", "1"), ("--offset-match", "2"),
                                     ("--fail-above", "50"), ("--metric", "flip"), ("--threshold", "250")])
def test_the_stdout_line_is_the_documented_one_with_the_jsons_figures(tmp_path, capsys, options):
    """docs/diff.md, Usage: stdout's one line, `equal: ...` or `different: ...`, each part as documented for the
    options given, with the JSON's figures to four significant digits."""
    a_arr = np.zeros((30, 30, 3), np.uint8)
    b_arr = a_arr.copy()
    b_arr[3, 4], b_arr[10, 10], b_arr[20, 20, 1] = 9, 200, 1
    a, b = save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr)
    js = tmp_path / "r.json"
    rc, out, err = run_diff(capsys, a, b, "--threshold", "2", *options, "--json", js)
    d = json.loads(js.read_text())
    th = d["thresholds"]
    if d["metric"] == "rmse":
        gate = f"rmse {d['gate']['value']:.4g} levels (limit {th['threshold']:g})"
    else:
        motion = f", {'shift' if th['shift_mode'] == 'range' else 'offset-match'} {th['shift']}" if th["shift"] else ""
        gate = (f"{d['bad_pixels']} bad pixels of {d['compared_pixels']} (allowed {th['allowed_bad']}, threshold "
                f"{th['threshold']:g} levels{motion})")
    if th["fail_above"] is not None:
        gate += f", {d['fail_above_pixels']} above fail-above {th['fail_above']:g}"
    flip = f", flip mean {d['flip_mean']:.4f}" if d["metric"] == "flip" else ""
    verdict = "equal" if rc == 0 else "different"
    assert out == (f"{verdict}: {gate}; max {d['max_abs']:.4g} levels, rmse {d['rmse']:.4g}, psnr {d['psnr']:.4g} "
                   f"dB{flip}  [{a} vs {b}]\n"), err
    assert (rc, verdict) == ((0, "equal") if "250" in options else (1, "different"))


@pytest.mark.parametrize("kind", ["uint8", "uint16", "float32"])
def test_a_crops_difference_is_in_8_bit_levels_whatever_the_format(tmp_path, capsys, kind):
    """docs/diff.md, Levels: every difference is in 8-bit levels, whatever the formats: the HTML report's crop
    of a pixel 10 levels off says 10 levels for an 8-bit, a 16-bit (2570 steps) and a float (10/255) image."""
    full = {"uint8": 255, "uint16": 65535, "float32": 1.0}[kind]
    a_arr = np.zeros((30, 30), kind)
    b_arr = a_arr.copy()
    b_arr[5, 6] = np.asarray(10 * full / 255, kind)
    if kind == "float32":
        a, b = save_npy(tmp_path / "a.npy", a_arr), save_npy(tmp_path / "b.npy", b_arr)
    else:
        a, b = save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr)
    html = tmp_path / "r.html"
    rc, _, err = run_diff(capsys, a, b, "--html", html)
    assert rc == 1, err
    assert re.findall(r"<b>1\. pixel \((\d+), (\d+)\)</b>: ([^ ]+) levels \(bad\)", html.read_text()) == [
        ("6", "5", "10")]


@pytest.mark.parametrize("option, value, key, message", [
    ("metric", "flop", "metric", "unknown metric 'flop' (choose from abs, rmse, flip)"),
    ("alpha", "opaque", "alpha", "unknown alpha mode 'opaque' (choose from premultiplied, straight, ignore)"),
    ("shift_mode", "sideways", "shift", "unknown shift mode 'sideways' (choose from range, offset)"),
])
def test_a_comparison_option_no_parser_gives_is_refused_naming_it(option, value, key, message):
    """Callers other than `diff`'s parser (the golden plugin passes its options through) meet the same refusal
    as a command line would: the option's key and the choices."""
    from renderer.errors import InputError
    from renderer.imagediff import compare as cmp

    image = image_from_array(np.zeros((4, 4, 3), np.uint8), "a")
    with pytest.raises(InputError) as info:
        cmp.compare(image, image, cmp.DiffOptions(**{option: value, "shift": 1 if option == "shift_mode" else 0}))
    assert (info.value.key, info.value.message) == (key, message)


@pytest.mark.parametrize("seed", fresh_seeds("imagediff-planar", 4, 0, 2**31))
def test_the_whole_planes_a_comparison_reads_are_the_band_by_band_ones(seed, monkeypatch):
    """bands.Planar (each image's compared planes made once, whole and contiguous) hands every pass the same
    planes as converting each band from the image: over generated pairs of every layout (grey, grey+alpha, RGB,
    RGBA), 8- and 16-bit and 8 against 16, opaque and translucent alpha, each alpha mode, and bands of any rows
    (Planar's own pieces too: premultiplied planes are written a few rows at a time)."""
    from renderer.imagediff import bands

    rng = np.random.default_rng(seed)
    print(f"seed {seed}")
    for _ in range(12):
        monkeypatch.setattr(bands, "BAND_SAMPLES", int(rng.choice([1 << 20, rng.integers(1, 2000)])))
        height, width = int(rng.integers(1, 40)), int(rng.integers(1, 40))
        images = []
        for _side in range(2):
            channels = int(rng.choice([1, 2, 3, 4]))
            top = int(rng.choice([255, 65535]))
            data = rng.integers(0, top + 1, (height, width, channels)).astype(np.uint8 if top == 255 else np.uint16)
            if channels in (2, 4) and rng.random() < 0.4:
                data[..., -1] = top  # an opaque alpha: handed on as the scalar full scale
            images.append(image_from_array(data))
        for alpha in bands.ALPHA_MODES:
            c = bands.common(*images, alpha)
            for img in images:
                source = bands.planar(img, c)
                if c.dtype.kind == "f":
                    assert source is img  # float units: band by band, never a whole float64 copy
                    continue
                y0 = int(rng.integers(0, height))
                y1 = int(rng.integers(y0 + 1, height + 1))
                whole, banded = bands.planes(source, c, y0, y1), bands.planes(img, c, y0, y1)
                assert len(whole) == len(banded), (seed, alpha)
                for p, q in zip(whole, banded, strict=True):
                    assert np.isscalar(p) == np.isscalar(q), (seed, alpha)
                    assert np.asarray(p).dtype == np.asarray(q).dtype and np.array_equal(p, q), (seed, alpha)
                    if not np.isscalar(p):
                        assert p.flags["C_CONTIGUOUS"] or p.shape[0] == 1, (seed, alpha)


@pytest.mark.parametrize("seed", fresh_seeds("imagediff-decode", 2, 0, 2**31))
def test_png_pixels_decoded_into_an_array_are_the_pixels_written(seed, tmp_path, monkeypatch):
    """docs/diff.md: layouts are compared by value: every PNG layout reads back as the values written (grey,
    grey+alpha, RGB, RGBA), palettes expanded to their RGB colours, or RGBA when the palette has transparency,
    and a colour key (tRNS) as alpha 0 on the key's pixels, 255 elsewhere. RGBA and grey (without a key) are
    decoded straight into the array the differ reads (io.py); the others the usual way."""
    from PIL import Image as PILImage

    from renderer.imagediff import io as diff_io

    taken = []
    real = diff_io._decoded_into_array

    def spy(im):
        array = real(im)
        taken.append((im.mode, "transparency" in im.info, array is not None))
        return array
    monkeypatch.setattr(diff_io, "_decoded_into_array", spy)
    rng = np.random.default_rng(seed)
    print(f"seed {seed}")
    for mode in ("L", "LA", "RGB", "RGBA", "P", "P+tRNS", "L+tRNS", "RGB+tRNS"):
        height, width = int(rng.integers(2, 300)), int(rng.integers(2, 300))
        base = mode.split("+")[0]
        channels = {"L": 1, "LA": 2, "RGB": 3, "RGBA": 4, "P": 3}[base]
        data = rng.integers(0, 256, (height, width, channels)).astype(np.uint8)
        extra = {}
        if base == "P":
            colours = rng.integers(0, 256, (16, 3)).astype(np.uint8)
            index = rng.integers(0, 16, (height, width)).astype(np.uint8)
            picture = PILImage.fromarray(index, "P")
            picture.putpalette(colours.ravel().tolist())
            expected = colours[index]
            if mode.endswith("tRNS"):
                alphas = rng.integers(0, 256, 16).astype(np.uint8)
                extra["transparency"] = bytes(alphas)
                expected = np.dstack([expected, alphas[index]])
        else:
            picture = PILImage.fromarray(data[..., 0] if channels == 1 else data, base)
            expected = data
            if mode.endswith("tRNS"):
                key = data[0, 0]
                extra["transparency"] = int(key[0]) if base == "L" else tuple(int(v) for v in key)
                alpha = np.where((data == key).all(axis=-1), 0, 255).astype(np.uint8)
                expected = np.dstack([data, alpha])
        path = tmp_path / f"{mode}.png"
        picture.save(path, **extra)
        got = diff_io.read_image(path).data
        assert got.dtype == np.uint8 and np.array_equal(got, expected), (seed, mode)
    # Straight into the array where Pillow stores the pixels as the array does (RGBA, grey without a key).
    assert [(mode, keyed) for mode, keyed, direct in taken if direct] == [("L", False), ("RGBA", False)], taken
