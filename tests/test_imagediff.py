"""Tests for `renderer diff` (renderer.imagediff) and renderer.atomic.

Images are made in each test with known differences; counts are checked
against independent computations (plain numpy on the integer data, Pillow's
ImageChops.difference for 8-bit), and the CLI is driven through
renderer.imagediff.cli's add_parser/run as the main CLI will.
"""

from __future__ import annotations

import argparse
import json
import struct
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image as PILImage
from PIL import ImageChops

from renderer.atomic import atomic_path, write_bytes_atomic
from renderer.imagediff import cli
from renderer.imagediff.io import png_bytes, read_image

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

# ---- helpers ---------------------------------------------------------------


def run_diff(capsys, *argv) -> tuple[int, str, str]:
    parser = argparse.ArgumentParser(prog="renderer")
    sub = parser.add_subparsers(dest="command", required=True)
    cli.add_parser(sub)
    args = parser.parse_args(["diff", *[str(a) for a in argv]])
    rc = args.func(args)
    out, err = capsys.readouterr()
    return rc, out, err


def save_png(path: Path, arr: np.ndarray) -> Path:
    PILImage.fromarray(arr).save(path)
    return path


def base_image(h=24, w=32, seed=0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    a = rng.integers(0, 256, size=(h, w, 3), dtype=np.uint8)
    return a


def perturbed(a: np.ndarray, seed=1, count=40, max_delta=60) -> np.ndarray:
    """Copy of a with `count` random pixels changed by up to max_delta in random channels."""
    rng = np.random.default_rng(seed)
    b = a.astype(np.int32).copy()
    ys = rng.integers(0, a.shape[0], count)
    xs = rng.integers(0, a.shape[1], count)
    cs = rng.integers(0, a.shape[2], count)
    deltas = rng.integers(1, max_delta + 1, count) * rng.choice([-1, 1], count)
    b[ys, xs, cs] += deltas
    return np.clip(b, 0, 255).astype(np.uint8)


def read_json(path: Path) -> dict:
    return json.loads(path.read_text())


def png16_by_hand(arr: np.ndarray) -> bytes:
    """A 16-bit RGB/RGBA PNG encoded with zlib directly (filter 0), independent of pypng."""
    h, w, c = arr.shape
    colour_type = {3: 2, 4: 6}[c]
    raw = b"".join(b"\x00" + arr[y].astype(">u2").tobytes() for y in range(h))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", w, h, 16, colour_type, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw))
            + chunk(b"IEND", b""))


# ---- equality and counts ---------------------------------------------------


def test_identical_images_are_equal(tmp_path, capsys):
    a = save_png(tmp_path / "a.png", base_image())
    out_json = tmp_path / "r.json"
    rc, out, err = run_diff(capsys, a, a, "--json", out_json)
    assert rc == 0, out + err
    assert out.startswith("equal")
    data = read_json(out_json)
    assert data["equal"] is True
    assert data["bad_pixels"] == 0
    assert data["max_abs"] == 0
    assert data["rmse"] == 0
    assert data["psnr"] is None  # infinite PSNR is written as null
    assert data["pixels"] == 24 * 32


@pytest.mark.parametrize("threshold", [0, 1, 7, 30, 59])
def test_bad_pixel_count_matches_independent_computations(tmp_path, capsys, threshold):
    a_arr = base_image()
    b_arr = perturbed(a_arr)
    a = save_png(tmp_path / "a.png", a_arr)
    b = save_png(tmp_path / "b.png", b_arr)
    out_json = tmp_path / "r.json"
    rc, out, err = run_diff(capsys, a, b, "--threshold", threshold, "--json", out_json)
    data = read_json(out_json)

    numpy_count = int((np.abs(a_arr.astype(int) - b_arr.astype(int)).max(axis=2) > threshold).sum())
    chops = np.asarray(ImageChops.difference(PILImage.open(a).convert("RGB"), PILImage.open(b).convert("RGB")))
    pillow_count = int((chops.max(axis=2) > threshold).sum())
    assert numpy_count == pillow_count  # the two references agree with each other
    assert numpy_count > 0 or threshold >= 59  # the test image really has differences
    assert data["bad_pixels"] == numpy_count
    assert rc == (0 if numpy_count == 0 else 1)
    assert data["equal"] is (numpy_count == 0)
    assert data["thresholds"]["threshold"] == threshold


def test_statistics_match_numpy(tmp_path, capsys):
    a_arr = base_image()
    b_arr = perturbed(a_arr, count=100)
    a = save_png(tmp_path / "a.png", a_arr)
    b = save_png(tmp_path / "b.png", b_arr)
    out_json = tmp_path / "r.json"
    run_diff(capsys, a, b, "--json", out_json)
    data = read_json(out_json)
    d = a_arr.astype(float) - b_arr.astype(float)
    rmse = float(np.sqrt(np.mean(d ** 2)))
    assert data["max_abs"] == float(np.abs(d).max())
    assert data["rmse"] == pytest.approx(rmse, rel=1e-12)
    assert data["mean_abs"] == pytest.approx(float(np.abs(d).mean()), rel=1e-12)
    assert data["psnr"] == pytest.approx(20 * np.log10(255 / rmse), rel=1e-12)
    assert data["size"] == {"a": [32, 24], "b": [32, 24]}
    assert data["files"] == {"a": str(a), "b": str(b), "mask": None}


def test_max_bad_count_and_percent_boundaries(tmp_path, capsys):
    a_arr = np.zeros((10, 20, 3), np.uint8)  # 200 pixels
    b_arr = a_arr.copy()
    b_arr[0, :5, 0] = 9  # exactly 5 bad pixels
    a = save_png(tmp_path / "a.png", a_arr)
    b = save_png(tmp_path / "b.png", b_arr)
    assert run_diff(capsys, a, b, "--max-bad", "5")[0] == 0
    assert run_diff(capsys, a, b, "--max-bad", "4")[0] == 1
    assert run_diff(capsys, a, b, "--max-bad", "2.5%")[0] == 0  # 2.5% of 200 = 5
    assert run_diff(capsys, a, b, "--max-bad", "2.4%")[0] == 1  # floor(4.8) = 4
    assert run_diff(capsys, a, b, "--threshold", "9")[0] == 0  # not above the threshold
    assert run_diff(capsys, a, b, "--threshold", "8.5")[0] == 1


def test_a_percent_of_bad_pixels_is_not_lost_to_float_rounding(tmp_path, capsys):
    from renderer.imagediff import MaxBad

    # 0.7 / 100 * 1000 is 6.999999999999999 in floats: the share allows 7 pixels, as written.
    assert MaxBad(percent=0.7).allowed(1000) == 7 and MaxBad(percent=0.35).allowed(10000) == 35
    a_arr = np.zeros((25, 40, 3), np.uint8)  # 1000 pixels
    b_arr = a_arr.copy()
    b_arr[0, :7, 1] = 50
    a, b = save_png(tmp_path / "a.png", a_arr), save_png(tmp_path / "b.png", b_arr)
    assert run_diff(capsys, a, b, "--max-bad", "0.7%")[0] == 0
    b_arr[0, 7, 1] = 50
    assert run_diff(capsys, a, save_png(tmp_path / "c.png", b_arr), "--max-bad", "0.7%")[0] == 1


def test_a_16_bit_array_at_full_scale_equals_the_8_bit_one():
    from renderer.imagediff import compare_images, image_from_array

    levels = np.arange(256, dtype=np.uint8).reshape(16, 16)
    eight = np.stack([levels, levels[::-1], levels.T, np.full_like(levels, 255)], axis=-1)
    sixteen = eight.astype(np.uint16) * 257  # 255 -> 65535: the same values
    result = compare_images(image_from_array(eight), image_from_array(sixteen))
    assert result.equal and result.max_abs == 0
    nudged = sixteen.copy()
    nudged[3, 4, 0] -= 257  # one 8-bit level lower at one pixel
    result = compare_images(image_from_array(eight), image_from_array(nudged))
    assert not result.equal and result.bad_pixels == 1 and result.max_abs == pytest.approx(1.0)


def test_bad_max_bad_and_rectangle_are_usage_errors(tmp_path, capsys):
    a = save_png(tmp_path / "a.png", base_image())
    for argv in (["--max-bad", "5x"], ["--max-bad", "101%"], ["--ignore", "1,2,3"],
                 ["--ignore", "0,0,0,4"], ["--threshold", "-1"], ["--metric", "ssim"]):
        with pytest.raises(SystemExit) as exc:
            run_diff(capsys, a, a, *argv)
        assert exc.value.code == 2, argv


# ---- masks and ignore regions ----------------------------------------------


def test_mask_relaxes_tolerance(tmp_path, capsys):
    a_arr = np.full((16, 16, 3), 100, np.uint8)
    b_arr = a_arr.copy()
    b_arr[4:6, 4:8] = 150  # 8 pixels, 50 levels off, all inside the mask
    b_arr[12, 12] = 103  # 3 levels off, outside the mask
    mask = np.zeros((16, 16), np.uint8)
    mask[3:7, 3:9] = 255
    a = save_png(tmp_path / "a.png", a_arr)
    b = save_png(tmp_path / "b.png", b_arr)
    m = save_png(tmp_path / "m.png", mask)
    j = tmp_path / "r.json"

    rc, _, _ = run_diff(capsys, a, b, "--json", j)
    assert rc == 1 and read_json(j)["bad_pixels"] == 9
    rc, _, _ = run_diff(capsys, a, b, "--mask", m, "--threshold", "3", "--json", j)
    data = read_json(j)
    assert rc == 0 and data["bad_pixels"] == 0 and data["masked_pixels"] == 24
    assert data["files"]["mask"] == str(m)
    rc, _, _ = run_diff(capsys, a, b, "--mask", m, "--threshold", "3", "--mask-threshold", "49", "--json", j)
    assert rc == 1 and read_json(j)["bad_pixels"] == 8
    rc, _, _ = run_diff(capsys, a, b, "--mask", m, "--threshold", "2", "--json", j)
    assert rc == 1 and read_json(j)["bad_pixels"] == 1


def test_rgba_mask_uses_alpha(tmp_path, capsys):
    a_arr = np.full((8, 8, 3), 10, np.uint8)
    b_arr = a_arr.copy()
    b_arr[2, 2] = 200
    mask = np.zeros((8, 8, 4), np.uint8)
    mask[2, 2] = (255, 255, 255, 0)  # white but transparent: not masked
    a, b = save_png(tmp_path / "a.png", a_arr), save_png(tmp_path / "b.png", b_arr)
    assert run_diff(capsys, a, b, "--mask", save_png(tmp_path / "m1.png", mask))[0] == 1
    mask[2, 2, 3] = 255
    assert run_diff(capsys, a, b, "--mask", save_png(tmp_path / "m2.png", mask))[0] == 0


def test_mask_of_wrong_size_is_input_error(tmp_path, capsys):
    a = save_png(tmp_path / "a.png", base_image())
    m = save_png(tmp_path / "m.png", np.zeros((5, 5), np.uint8))
    rc, out, err = run_diff(capsys, a, a, "--mask", m)
    assert rc == 2
    assert err.startswith(f"error: {m}: mask is 5x5")


def test_ignore_rectangles(tmp_path, capsys):
    a_arr = np.zeros((20, 30, 3), np.uint8)
    b_arr = a_arr.copy()
    b_arr[2:4, 3:6] = 255  # a 3x2 block
    b_arr[18, 28] = 40  # one pixel near the corner
    a, b = save_png(tmp_path / "a.png", a_arr), save_png(tmp_path / "b.png", b_arr)
    j = tmp_path / "r.json"
    rc, _, _ = run_diff(capsys, a, b, "--ignore", "3,2,3,2", "--json", j)
    data = read_json(j)
    assert rc == 1 and data["bad_pixels"] == 1 and data["ignored_pixels"] == 6
    # A rectangle running off the image is clipped to it (2x2 inside).
    rc, _, _ = run_diff(capsys, a, b, "--ignore", "3,2,3,2", "--ignore", "28,18,50,50", "--json", j)
    data = read_json(j)
    assert rc == 0 and data["ignored_pixels"] == 6 + 4
    assert data["compared_pixels"] == 600 - 10
    assert data["thresholds"]["ignore"] == ["3,2,3,2", "28,18,50,50"]
    # Ignoring the wrong place changes nothing.
    assert run_diff(capsys, a, b, "--ignore", "0,0,3,2")[0] == 1


# ---- formats -----------------------------------------------------------------


def test_16bit_png_is_read_at_full_precision(tmp_path, capsys):
    rng = np.random.default_rng(5)
    arr = rng.integers(0, 65536, size=(9, 11, 4), dtype=np.uint16)
    a = tmp_path / "a16.png"
    a.write_bytes(png16_by_hand(arr))
    img = read_image(a)
    assert img.depth == "16" and img.channels == 4
    np.testing.assert_array_equal(np.rint(img.levels * 257).astype(np.uint16), arr)

    # Differ only in the low byte: 8-bit truncation would call these equal.
    b_arr = arr.copy()
    b_arr[3, 4, 1] ^= 1
    b = tmp_path / "b16.png"
    b.write_bytes(png_bytes(b_arr))  # round trip through the project's own 16-bit writer
    np.testing.assert_array_equal(np.rint(read_image(b).levels * 257).astype(np.uint16), b_arr)
    j = tmp_path / "r.json"
    rc, _, _ = run_diff(capsys, a, b, "--json", j, "--alpha", "straight")  # random alpha: stored values
    data = read_json(j)
    assert rc == 1 and data["bad_pixels"] == 1
    assert data["max_abs"] == pytest.approx(1 / 257)
    assert run_diff(capsys, a, b, "--threshold", "0.004")[0] == 0


def test_16bit_rgb_and_grey_and_8bit_agree_on_levels(tmp_path, capsys):
    a8 = base_image(8, 8)
    a16 = a8.astype(np.uint16) * 257  # the same image at 16 bits
    p8 = save_png(tmp_path / "a8.png", a8)
    p16 = tmp_path / "a16.png"
    p16.write_bytes(png16_by_hand(a16))
    assert run_diff(capsys, p8, p16)[0] == 0
    a16[0, 0, 0] += 2 * 257
    p16.write_bytes(png16_by_hand(a16))
    j = tmp_path / "r.json"
    run_diff(capsys, p8, p16, "--json", j)
    assert read_json(j)["max_abs"] == pytest.approx(2.0)
    grey16 = tmp_path / "g16.png"
    grey16.write_bytes(png_bytes(np.full((4, 4), 65535, np.uint16)))
    grey8 = save_png(tmp_path / "g8.png", np.full((4, 4), 255, np.uint8))
    assert run_diff(capsys, grey8, grey16)[0] == 0


def test_float_npy_compares_in_levels(tmp_path, capsys):
    a8 = base_image(6, 7)
    p8 = save_png(tmp_path / "a.png", a8)
    f = a8.astype(np.float32) / 255.0
    pf = tmp_path / "a.npy"
    np.save(pf, f)
    assert run_diff(capsys, p8, pf)[0] == 0
    f2 = f.copy()
    f2[1, 2, 0] += 2.5 / 255.0
    np.save(pf, f2)
    j = tmp_path / "r.json"
    rc, _, _ = run_diff(capsys, p8, pf, "--threshold", "2", "--json", j)
    assert rc == 1 and read_json(j)["max_abs"] == pytest.approx(2.5, abs=1e-4)
    assert run_diff(capsys, p8, pf, "--threshold", "2.6")[0] == 0
    # 2-D float arrays are greyscale images.
    np.save(tmp_path / "g.npy", np.full((3, 3), 0.5))
    np.save(tmp_path / "h.npy", np.full((3, 3), 0.5))
    assert run_diff(capsys, tmp_path / "g.npy", tmp_path / "h.npy")[0] == 0


def test_nan_in_one_image_is_a_difference(tmp_path, capsys):
    a = np.zeros((4, 4, 3), np.float32)
    a[0, 0, 0] = np.nan
    b = a.copy()
    np.save(tmp_path / "a.npy", a)
    np.save(tmp_path / "b.npy", b)
    assert run_diff(capsys, tmp_path / "a.npy", tmp_path / "b.npy")[0] == 0  # NaN in both: same
    b[2, 2, 1] = np.nan
    np.save(tmp_path / "b.npy", b)
    j = tmp_path / "r.json"
    rc, _, _ = run_diff(capsys, tmp_path / "a.npy", tmp_path / "b.npy", "--mask-threshold", "255", "--json", j)
    data = read_json(j)
    assert rc == 1 and data["bad_pixels"] == 1 and data["max_abs"] is None  # inf is written as null


def test_nan_facing_a_number_is_a_difference_under_shift_too(tmp_path, capsys):
    """--shift on float images: a NaN matches only a NaN at the same pixel, wherever the window's numbers lie."""
    y, x = np.mgrid[0:9, 0:9]
    a = np.dstack([x / 9.0, y / 9.0, (x + y) / 18.0]).astype(np.float32)
    b = a.copy()
    b[4, 4, 1] = np.nan
    np.save(tmp_path / "a.npy", a)
    np.save(tmp_path / "b.npy", b)
    for first, second in (("a", "b"), ("b", "a")):
        j = tmp_path / "r.json"
        rc, _, _ = run_diff(capsys, tmp_path / f"{first}.npy", tmp_path / f"{second}.npy", "--shift", "1",
                            "--threshold", "1", "--json", j)
        assert rc == 1 and read_json(j)["bad_pixels"] == 1, (first, second)


# ---- mismatches and bad input --------------------------------------------------


def test_size_mismatch_is_a_plain_difference(tmp_path, capsys):
    a = save_png(tmp_path / "a.png", base_image(10, 12))
    b = save_png(tmp_path / "b.png", base_image(10, 13))
    j, h, html = tmp_path / "r.json", tmp_path / "h.png", tmp_path / "r.html"
    rc, out, err = run_diff(capsys, a, b, "--json", j, "--heatmap", h, "--html", html)
    assert rc == 1
    assert "size differs: A is 12x10, B is 13x10" in out
    assert "Traceback" not in out + err
    data = read_json(j)
    assert data["equal"] is False and data["comparable"] is False
    assert not h.exists()  # nothing to draw; said on stderr
    assert "not written" in err
    assert "size differs" in html.read_text()


# ---- channel layouts: compared by value ------------------------------------------


def opaque_rgba(h=12, w=16, seed=3) -> np.ndarray:
    rgba = np.dstack([base_image(h, w, seed), np.full((h, w), 255, np.uint8)])
    rgba[:, :4, :3] = 77  # a grey stripe
    return rgba


def test_what_png_tools_write_for_an_opaque_rgba_compares_equal(tmp_path, capsys):
    rgba = opaque_rgba()
    a = save_png(tmp_path / "rgba.png", rgba)
    few = rgba.copy()
    few[..., :3] //= 64  # at most 64 colours, so a palette holds them exactly
    pa = save_png(tmp_path / "few.png", few)
    colours, index = np.unique(few[..., :3].reshape(-1, 3), axis=0, return_inverse=True)
    palette = PILImage.fromarray(index.reshape(few.shape[:2]).astype(np.uint8), mode="P")
    palette.putpalette(colours.astype(np.uint8).ravel().tolist())
    palette.save(tmp_path / "palette.png")
    with PILImage.open(tmp_path / "palette.png") as palette:
        assert palette.mode == "P"
    rgb = save_png(tmp_path / "rgb.png", rgba[..., :3])
    rgb16 = tmp_path / "rgb16.png"
    rgb16.write_bytes(png16_by_hand(rgba[..., :3].astype(np.uint16) * 257))
    j = tmp_path / "r.json"
    for other in (rgb, rgb16):
        rc, out, err = run_diff(capsys, a, other, "--json", j)
        assert rc == 0, out + err
        data = read_json(j)
        assert data["compared_channels"] == ["R", "G", "B"] and data["channels"] == {"a": 4, "b": 3}
    assert run_diff(capsys, pa, tmp_path / "palette.png")[0] == 0

    grey = np.full((12, 16), 77, np.uint8)
    grey[3, 5] = 200
    g = save_png(tmp_path / "grey.png", grey)
    ga = save_png(tmp_path / "grey_alpha.png", np.dstack([grey, np.full_like(grey, 255)]))
    as_rgba = save_png(tmp_path / "grey_as_rgba.png", np.dstack([grey, grey, grey, np.full_like(grey, 255)]))
    for x, y in ((g, ga), (g, as_rgba), (ga, as_rgba), (as_rgba, g)):
        rc, out, err = run_diff(capsys, x, y)
        assert rc == 0, (x.name, y.name, out + err)
    run_diff(capsys, g, ga, "--json", j)
    assert read_json(j)["compared_channels"] == ["grey"]


def test_layouts_that_differ_by_value_are_counted_per_pixel(tmp_path, capsys):
    rgba = opaque_rgba()
    rgba[2:4, 6:9, 3] = 128  # six translucent pixels
    a = save_png(tmp_path / "rgba.png", rgba)
    b = save_png(tmp_path / "rgb.png", rgba[..., :3])  # alpha dropped: opaque by value
    j = tmp_path / "r.json"
    rc, _, _ = run_diff(capsys, a, b, "--json", j)
    data = read_json(j)
    assert rc == 1 and data["bad_pixels"] == 6 and data["max_abs"] == 127
    assert data["compared_channels"] == ["R", "G", "B", "A"]

    # Grey against RGB: bad wherever the RGB pixel is not the grey value in all three channels.
    grey = np.full((12, 16), 77, np.uint8)
    g = save_png(tmp_path / "g.png", grey)
    rc, _, _ = run_diff(capsys, g, b, "--json", j)
    expect = int((np.abs(rgba[..., :3].astype(int) - 77).max(axis=2) > 0).sum())
    assert rc == 1 and read_json(j)["bad_pixels"] == expect and expect < 12 * 16


def test_a_grey_png_with_a_transparent_colour_key_has_alpha(tmp_path, capsys):
    grey = np.full((6, 6), 90, np.uint8)
    grey[0, 0] = 0
    key = tmp_path / "key.png"
    PILImage.fromarray(grey).save(key, transparency=0)  # tRNS: value 0 is transparent
    opaque = save_png(tmp_path / "opaque.png", np.dstack([grey, np.full_like(grey, 255)]))
    clear = np.dstack([grey, np.full_like(grey, 255)])
    clear[0, 0, 1] = 0
    transparent = save_png(tmp_path / "transparent.png", clear)
    assert read_image(key).channels == 2
    assert run_diff(capsys, key, transparent)[0] == 0
    assert run_diff(capsys, key, opaque)[0] == 1


def test_statistics_leave_out_alpha_only_when_both_are_opaque(tmp_path, capsys):
    a_arr = opaque_rgba(20, 20)
    b_arr = perturbed(a_arr[..., :3], count=60)
    a = save_png(tmp_path / "a.png", a_arr)
    b = save_png(tmp_path / "b.png", np.dstack([b_arr, a_arr[..., 3]]))
    j = tmp_path / "r.json"
    run_diff(capsys, a, b, "--json", j)
    data = read_json(j)
    d = a_arr[..., :3].astype(float) - b_arr
    rmse = float(np.sqrt(np.mean(d ** 2)))
    assert data["compared_channels"] == ["R", "G", "B"]
    assert data["rmse"] == pytest.approx(rmse, rel=1e-12)
    assert data["mean_abs"] == pytest.approx(float(np.abs(d).mean()), rel=1e-12)
    assert data["psnr"] == pytest.approx(20 * np.log10(255 / rmse), rel=1e-12)

    translucent = a_arr.copy()
    translucent[0, 0, 3] = 254
    a2 = save_png(tmp_path / "a2.png", translucent)
    run_diff(capsys, a2, b, "--json", j, "--alpha", "straight")  # the stored values, alpha as a channel
    data = read_json(j)
    d4 = translucent.astype(float) - np.dstack([b_arr, a_arr[..., 3]])
    assert data["compared_channels"] == ["R", "G", "B", "A"]
    assert data["rmse"] == pytest.approx(float(np.sqrt(np.mean(d4 ** 2))), rel=1e-12)


def test_banded_work_gives_the_same_answer_as_one_band(tmp_path, capsys, monkeypatch):
    from renderer.imagediff import bands

    y, x = np.mgrid[0:37, 0:23]
    # Smooth colour (so that --shift leaves the perturbations bad), opaque but for a translucent block.
    a_arr = np.dstack([x * 9, y * 5, x * 3 + y * 4, np.full((37, 23), 255)]).astype(np.uint8)
    a_arr[10:20, 10:20, 3] = 128
    b_arr = perturbed(a_arr, count=150)
    b16 = tmp_path / "b16.png"
    b16.write_bytes(png16_by_hand(b_arr.astype(np.uint16) * 257))
    mask = np.zeros((37, 23), np.uint8)
    mask[5:20, 3:9] = 255
    a, m = save_png(tmp_path / "a.png", a_arr), save_png(tmp_path / "m.png", mask)
    argv = ["--threshold", "7", "--mask", m, "--mask-threshold", "30", "--ignore", "0,30,23,4", "--shift", "1"]
    results = []
    for samples in (1 << 20, 23, 50):  # one band; one row per band; two rows per band
        monkeypatch.setattr(bands, "BAND_SAMPLES", samples)
        for b in (save_png(tmp_path / "b.png", b_arr), b16, None):
            j = tmp_path / "r.json"
            if b is None:  # float .npy against the 8-bit PNG
                b = tmp_path / "b.npy"
                np.save(b, b_arr.astype(np.float32) / 255)
            run_diff(capsys, a, b, *argv, "--json", j)
            data = read_json(j)
            results.append({k: data[k] for k in ("bad_pixels", "unshifted_bad_pixels", "masked_pixels")}
                           | {k: round(data[k], 4) for k in ("rmse", "mean_abs", "max_abs")})
    assert all(r == results[0] for r in results), results
    assert results[0]["bad_pixels"] > 0


# ---- --fail-above ------------------------------------------------------------------


def test_fail_above_caps_what_max_bad_allows(tmp_path, capsys):
    a_arr = np.full((100, 100, 3), 60, np.uint8)  # 10,000 pixels: 0.1% allows 10
    b_arr = a_arr.copy()
    b_arr[7, 7] = 255 - 60  # one pixel far off
    b_arr[20, 20:25, 1] = 100  # five pixels 40 levels off
    a, b = save_png(tmp_path / "a.png", a_arr), save_png(tmp_path / "b.png", b_arr)
    j = tmp_path / "r.json"
    assert run_diff(capsys, a, b, "--threshold", "2", "--max-bad", "0.1%")[0] == 0
    rc, out, _ = run_diff(capsys, a, b, "--threshold", "2", "--max-bad", "0.1%", "--fail-above", "100",
                          "--json", j)
    data = read_json(j)
    assert rc == 1 and data["fail_above_pixels"] == 1 and data["thresholds"]["fail_above"] == 100
    assert "fail-above" in data["detail"] and data["reason"] == "pixels" and out.startswith("different")
    assert run_diff(capsys, a, b, "--threshold", "2", "--max-bad", "0.1%", "--fail-above", "135")[0] == 0
    rc, _, _ = run_diff(capsys, a, b, "--threshold", "2", "--max-bad", "0.1%", "--fail-above", "39",
                        "--json", j)
    assert rc == 1 and read_json(j)["fail_above_pixels"] == 6
    # A mask tolerance that covers a pixel still covers it.
    mask = np.zeros((100, 100), np.uint8)
    mask[7, 7] = 1
    m = save_png(tmp_path / "m.png", mask)
    assert run_diff(capsys, a, b, "--threshold", "2", "--max-bad", "0.1%", "--fail-above", "100",
                    "--mask", m)[0] == 0
    assert run_diff(capsys, a, b, "--threshold", "2", "--max-bad", "0.1%", "--fail-above", "100",
                    "--mask", m, "--mask-threshold", "120")[0] == 1
    # Under --metric rmse too.
    assert run_diff(capsys, a, b, "--metric", "rmse", "--threshold", "10", "--fail-above", "100")[0] == 1
    with pytest.raises(SystemExit):
        run_diff(capsys, a, b, "--fail-above", "-3")


# ---- --shift -------------------------------------------------------------------------


def offset_by_brute_force(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """The position-deviation map pixel by pixel: independent of shift.py's offset planes."""
    h, w = a.shape[:2]
    a, b = a.astype(int), b.astype(int)
    out = np.zeros((h, w), int)
    for y in range(h):
        for x in range(w):
            win_b = b[max(0, y - n):y + n + 1, max(0, x - n):x + n + 1]
            win_a = a[max(0, y - n):y + n + 1, max(0, x - n):x + n + 1]
            ab = np.abs(win_b - a[y, x]).max(axis=2).min()
            ba = np.abs(win_a - b[y, x]).max(axis=2).min()
            out[y, x] = max(ab, ba)
    return out


@pytest.mark.parametrize("n", [1, 2])
def test_offset_match_is_a_brute_force_position_deviation(tmp_path, capsys, monkeypatch, n):
    from renderer.imagediff import bands

    monkeypatch.setattr(bands, "BAND_SAMPLES", 40)  # many bands: the halo must make no difference
    rng = np.random.default_rng(n)
    a_arr = (rng.integers(0, 4, (19, 17, 3)) * 60).astype(np.uint8)
    b_arr = np.roll(a_arr, 1, axis=1)
    b_arr[5, 5] = 17
    a, b = save_png(tmp_path / "a.png", a_arr), save_png(tmp_path / "b.png", b_arr)
    ref = offset_by_brute_force(a_arr, b_arr, n)
    for threshold in (0, 16, 60):
        j = tmp_path / "r.json"
        run_diff(capsys, a, b, "--offset-match", n, "--threshold", threshold, "--json", j)
        data = read_json(j)
        assert data["bad_pixels"] == int((ref > threshold).sum()), threshold
        direct = np.abs(a_arr.astype(int) - b_arr).max(axis=2)
        assert data["unshifted_bad_pixels"] == int((direct > threshold).sum())
        assert data["thresholds"]["shift"] == n


def test_shift_is_checked_both_ways(tmp_path, capsys):
    a_arr = np.full((9, 9, 3), 200, np.uint8)
    b_arr = a_arr.copy()
    b_arr[4, 4] = 0  # a dot that B has and A has not
    a, b = save_png(tmp_path / "a.png", a_arr), save_png(tmp_path / "b.png", b_arr)
    j = tmp_path / "r.json"
    for x, y in ((a, b), (b, a)):  # A against B finds a vanished dot, B against A an appeared one
        rc, _, _ = run_diff(capsys, x, y, "--shift", "1", "--json", j)
        assert rc == 1 and read_json(j)["bad_pixels"] == 1
    moved = np.roll(b_arr, 1, axis=0)  # the dot one pixel lower: within the shift
    assert run_diff(capsys, b, save_png(tmp_path / "m.png", moved), "--shift", "1")[0] == 0
    assert run_diff(capsys, b, save_png(tmp_path / "m.png", np.roll(b_arr, 2, axis=0)), "--shift", "1")[0] == 1


def test_shift_refuses_other_metrics_and_bad_values(tmp_path, capsys):
    a = save_png(tmp_path / "a.png", base_image())
    rc, _, err = run_diff(capsys, a, a, "--shift", "1", "--metric", "rmse")
    assert rc == 2 and err.startswith("error: shift: ") and len(err.splitlines()) == 1
    for bad in ("-1", "1.5", "x", "999"):
        with pytest.raises(SystemExit) as exc:
            run_diff(capsys, a, a, "--shift", bad)
        assert exc.value.code == 2


def test_shift_passes_a_sub_pixel_camera_nudge_but_not_a_colour_change(tmp_path, capsys, vulkan):
    # The case: a 0.1 degree fov nudge moves every silhouette by a fraction of a pixel.
    from renderer.imagediff.io import png_bytes as encode
    from renderer.scene import load_scene

    scene = Path(__file__).resolve().parent.parent / "scenes" / "cubes_perspective.toml"
    paths = {}
    for label, overrides in (("base", {}), ("nudge", {"camera.fov_y": 40.1}),
                             ("colour", {"materials.0.diffuse": [0.8, 0.5, 0.34]})):
        paths[label] = tmp_path / f"{label}.png"
        paths[label].write_bytes(encode(vulkan.render(load_scene(scene, overrides)).image))
    j = tmp_path / "r.json"
    rc, _, _ = run_diff(capsys, paths["base"], paths["nudge"], "--threshold", "2", "--json", j)
    assert rc == 1 and read_json(j)["bad_pixels"] > 100
    rc, _, _ = run_diff(capsys, paths["base"], paths["nudge"], "--threshold", "2", "--shift", "1", "--json", j)
    assert rc == 0 and read_json(j)["unshifted_bad_pixels"] > 100
    rc, _, _ = run_diff(capsys, paths["base"], paths["colour"], "--threshold", "2", "--shift", "1", "--json", j)
    assert rc == 1 and read_json(j)["bad_pixels"] > 1000


@pytest.mark.parametrize("content", [b"", b"hello, not an image\n", b"\x89PNG\r\n\x1a\n\x00\x00",
                                     b"\xff\xd8\xff\xe0 a jpeg header"])
def test_unreadable_input_exits_2_with_one_line(tmp_path, capsys, content):
    good = save_png(tmp_path / "a.png", base_image())
    bad = tmp_path / "bad.png"
    bad.write_bytes(content)
    rc, out, err = run_diff(capsys, good, bad)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {bad}: ")
    assert "Traceback" not in err


def test_corrupt_png_body_exits_2(tmp_path, capsys):
    good = save_png(tmp_path / "a.png", base_image())
    data = bytearray(good.read_bytes())
    idat = data.index(b"IDAT")
    data[idat + 8:idat + 40] = b"\x00" * 32  # wreck the compressed stream
    bad = tmp_path / "corrupt.png"
    bad.write_bytes(bytes(data))
    rc, _, err = run_diff(capsys, bad, good)
    assert rc == 2 and err.startswith(f"error: {bad}: ")


def test_missing_file_and_bad_npy_exit_2(tmp_path, capsys):
    good = save_png(tmp_path / "a.png", base_image())
    rc, _, err = run_diff(capsys, good, tmp_path / "nope.png")
    assert rc == 2 and err == f"error: {tmp_path / 'nope.png'}: no such file\n"
    np.save(tmp_path / "five.npy", np.zeros((4, 4, 5)))
    rc, _, err = run_diff(capsys, good, tmp_path / "five.npy")
    assert rc == 2 and "shape" in err
    np.save(tmp_path / "obj.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    rc, _, err = run_diff(capsys, tmp_path / "obj.npy", good)
    assert rc == 2 and err.startswith(f"error: {tmp_path / 'obj.npy'}: ")
    np.save(tmp_path / "int.npy", np.zeros((4, 4), np.int64))
    rc, _, err = run_diff(capsys, tmp_path / "int.npy", good)
    assert rc == 2 and "dtype" in err


# ---- metrics -----------------------------------------------------------------


def test_rmse_metric_gates_on_rmse(tmp_path, capsys):
    a_arr = np.zeros((10, 10, 3), np.uint8)
    b_arr = a_arr.copy()
    b_arr[0, 0] = 30  # rmse = sqrt(3*900/300) = 3
    a, b = save_png(tmp_path / "a.png", a_arr), save_png(tmp_path / "b.png", b_arr)
    j = tmp_path / "r.json"
    rc, _, _ = run_diff(capsys, a, b, "--metric", "rmse", "--threshold", "3", "--json", j)
    data = read_json(j)
    assert rc == 0 and data["rmse"] == pytest.approx(3.0) and data["gate"]["value"] == pytest.approx(3.0)
    assert run_diff(capsys, a, b, "--metric", "rmse", "--threshold", "2.99")[0] == 1
    # The mask takes masked pixels out of the RMSE gate.
    mask = np.zeros((10, 10), np.uint8)
    mask[0, 0] = 1
    m = save_png(tmp_path / "m.png", mask)
    assert run_diff(capsys, a, b, "--metric", "rmse", "--threshold", "0", "--mask", m)[0] == 0


def test_flip_metric_gives_flip_evaluators_own_figures(tmp_path, capsys):
    # scripts/setup.sh installs the flip extra with the test set: this runs the real metric, never a fallback.
    import flip_evaluator

    a_arr = base_image(32, 32)
    b_arr = a_arr.copy()
    b_arr[10:14, 10:14] = 255 - b_arr[10:14, 10:14]
    a, b = save_png(tmp_path / "a.png", a_arr), save_png(tmp_path / "b.png", b_arr)
    j = tmp_path / "r.json"
    assert run_diff(capsys, a, a, "--metric", "flip")[0] == 0
    rc, out, _ = run_diff(capsys, a, b, "--metric", "flip", "--threshold", "25", "--json", j)
    data = read_json(j)
    # The same images through flip_evaluator directly (sRGB LDR, A the reference), scaled to levels.
    error_map, mean, _ = flip_evaluator.evaluate(np.float32(a_arr / 255), np.float32(b_arr / 255), "LDR",
                                                 applyMagma=False)
    error_map = np.asarray(error_map, np.float64).reshape(32, 32)
    expected_bad = int(np.count_nonzero(error_map * 255 > 25))
    assert 0 < expected_bad < 32 * 32 and 255 * error_map[:5, :5].max() < 1  # a real difference, near the square
    assert rc == 1 and data["metric"] == "flip" and out.startswith("different")
    assert data["flip_mean"] == pytest.approx(error_map.mean(), rel=1e-6) == pytest.approx(mean, rel=1e-4)
    assert data["bad_pixels"] == expected_bad
    loose = run_diff(capsys, a, b, "--metric", "flip", "--threshold", str(255 * error_map.max()))
    assert loose[0] == 0  # at the largest error itself every pixel is within the threshold


def test_flip_without_package_says_what_to_install(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "flip_evaluator", None)  # makes the import fail
    a = save_png(tmp_path / "a.png", base_image())
    rc, out, err = run_diff(capsys, a, a, "--metric", "flip")
    assert rc == 2
    assert err.strip() == ("error: metric: metric flip needs the flip-evaluator package: "
                           "install renderer[flip] (pip install flip-evaluator)")


# ---- reports -----------------------------------------------------------------


def test_heatmap_json_and_html_outputs(tmp_path, capsys):
    a_arr = np.full((12, 16, 3), 128, np.uint8)
    b_arr = a_arr.copy()
    b_arr[5, 7] = (128, 128, 250)
    b_arr[1, 1] = (129, 128, 128)  # within threshold 2
    a, b = save_png(tmp_path / "a.png", a_arr), save_png(tmp_path / "b.png", b_arr)
    h, j, html = tmp_path / "out" / "h.png", tmp_path / "out" / "r.json", tmp_path / "out" / "r.html"
    h.parent.mkdir()
    rc, _, _ = run_diff(capsys, a, b, "--threshold", "2", "--heatmap", h, "--json", j, "--html", html)
    assert rc == 1
    heat = np.asarray(PILImage.open(h))
    assert heat.shape == (12, 16, 3)
    r, g, bl = (int(v) for v in heat[5, 7])
    assert r > 200 and bl > 100 > g  # 122 levels off: far along the ramp, towards magenta
    assert heat[0, 0, 0] == heat[0, 0, 1] == heat[0, 0, 2]  # unchanged pixel stays grey
    assert not (heat[1, 1, 0] == heat[1, 1, 1] == heat[1, 1, 2])  # within tolerance but marked
    page = html.read_text()
    # A, B, heatmap; one crop (the image is smaller than a crop window): A/B flip + heatmap. The whole-image
    # flip borrows the data URIs of A and B.
    assert page.count("data:image/png;base64,") == 6
    assert "src=\"http" not in page and "href=" not in page  # self-contained
    assert "DIFFERENT" in page and "122 levels" in page
    data = read_json(j)
    for key in ("equal", "pixels", "bad_pixels", "max_abs", "rmse", "psnr", "thresholds", "size", "files"):
        assert key in data
    assert sorted(p.name for p in h.parent.iterdir()) == ["h.png", "r.html", "r.json"]  # no temp files


def test_unwritable_output_exits_2_and_leaves_no_temp(tmp_path, capsys):
    a = save_png(tmp_path / "a.png", base_image())
    rc, _, err = run_diff(capsys, a, a, "--json", tmp_path / "missing-dir" / "r.json")
    assert rc == 2 and err.startswith(f"error: {tmp_path / 'missing-dir' / 'r.json'}: cannot write")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png"]


def test_main_entry_point(tmp_path, capsys):
    a = save_png(tmp_path / "a.png", base_image())
    b = save_png(tmp_path / "b.png", perturbed(base_image()))
    assert cli.main(["diff", str(a), str(a), "-q"]) == 0
    assert cli.main([str(a), str(b)]) == 1
    assert capsys.readouterr().out.startswith("different")


# ---- atomic writes -------------------------------------------------------------


def test_atomic_path_replaces_on_success_and_cleans_on_failure(tmp_path):
    target = tmp_path / "out.png"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            assert tmp.parent == tmp_path and tmp.suffix == ".png"
            tmp.write_bytes(b"half")
            raise RuntimeError("renderer died")
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png"]
    with atomic_path(target) as tmp:
        tmp.write_bytes(b"new")
    assert target.read_bytes() == b"new"
    write_bytes_atomic(tmp_path / "b.bin", b"\x00\x01")
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.bin", "out.png"]
