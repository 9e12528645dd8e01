"""`renderer diff`'s documented contract where the other imagediff tests do not look: a directory given as an
image, fully transparent images, the heatmap's background (docs/diff.md: A as dim grey), the HTML report's
motion row. Expected values are worked out here from the documentation, not read from the code.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image as PILImage
from test_imagediff import run_diff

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
    table = _sparse_table(p, np.array([0, height]), np.array([0, 1, 3]), floats=False)
    assert table.at(height, 3) == 65535 * height * 3
    assert table.at(height, 1) == 65535 * height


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
