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
    rc, _, _ = run_diff(capsys, a, b, "--json", j)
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


def test_channel_mismatch_is_a_plain_difference(tmp_path, capsys):
    rgb = base_image(5, 5)
    rgba = np.dstack([rgb, np.full((5, 5), 255, np.uint8)])
    a = save_png(tmp_path / "a.png", rgb)
    b = save_png(tmp_path / "b.png", rgba)
    rc, out, err = run_diff(capsys, a, b)
    assert rc == 1
    assert "channel count differs" in out and "RGBA" in out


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


def test_flip_metric_or_clear_error(tmp_path, capsys):
    a_arr = base_image(32, 32)
    b_arr = a_arr.copy()
    b_arr[10:14, 10:14] = 255 - b_arr[10:14, 10:14]
    a, b = save_png(tmp_path / "a.png", a_arr), save_png(tmp_path / "b.png", b_arr)
    try:
        import flip_evaluator  # noqa: F401
    except ImportError:
        rc, _, err = run_diff(capsys, a, b, "--metric", "flip")
        assert rc == 2 and "install renderer[flip]" in err
        return
    j = tmp_path / "r.json"
    assert run_diff(capsys, a, a, "--metric", "flip")[0] == 0
    rc, _, _ = run_diff(capsys, a, b, "--metric", "flip", "--threshold", "25", "--json", j)
    data = read_json(j)
    assert rc == 1 and data["flip_mean"] > 0 and data["bad_pixels"] > 0
    assert data["metric"] == "flip"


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
