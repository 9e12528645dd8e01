"""docs/diff.md's claims about `renderer diff` and its diff page, each pinned exactly where no other test does.

Every test quotes the sentence it checks and works its expected values out from the documentation (the
numbers are the doc's, not the code's constants), with inputs chosen so that the claim decides the outcome:
both sides of a boundary, ties that make every ordering key matter, several frames or spots so that "first",
"worst" and "last" are different ones, ignored and masked pixels where a count could wrongly include them.
Claims about a space of inputs are checked on fresh seeds (tests/runseed.py).
"""

from __future__ import annotations

import base64
import io
import json
import math
import re
import struct
import zlib
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from PIL import Image as PILImage
from runseed import fresh_seeds
from test_imagediff import run_diff

pytestmark = pytest.mark.unit


# ---- helpers ----------------------------------------------------------------------------------------------


def save(path: Path, arr: np.ndarray, **params) -> Path:
    PILImage.fromarray(arr).save(path, **params)
    return path


def save_npy(path: Path, arr: np.ndarray) -> Path:
    np.save(path, arr)
    return path


def save_apng(path: Path, frames: list[np.ndarray]) -> Path:
    images = [PILImage.fromarray(f) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=100)
    return path


def diff(capsys, tmp_path: Path, a, b, *argv) -> tuple[int, str, str, dict]:
    """`renderer diff A B ARGV --json`: (exit code, stdout, stderr, the JSON)."""
    js = tmp_path / "r.json"
    js.unlink(missing_ok=True)
    rc, out, err = run_diff(capsys, a, b, *argv, "--json", js)
    assert rc in (0, 1), err
    return rc, out, err, json.loads(js.read_text())


def chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def grey_png(width: int, height: int, rows: np.ndarray, extra: list[bytes] = ()) -> bytes:
    """An 8-bit grey PNG by hand: IHDR, then `extra` chunks, then one IDAT and IEND."""
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    raw = b"".join(b"\x00" + rows[y].astype(np.uint8).tobytes() for y in range(height))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + b"".join(extra) + chunk(b"IDAT", zlib.compress(raw))
            + chunk(b"IEND", b""))


def table_rows(page: str) -> dict[str, str]:
    return dict(re.findall(r"<tr><td>([^<]*)</td><td>([^<]*)</td></tr>", page))


def decode_uri(b64: str) -> np.ndarray:
    return np.asarray(PILImage.open(io.BytesIO(base64.b64decode(b64))).convert("RGB")).astype(np.int64)


# ---- usage: options and their defaults ----------------------------------------------------------------------


def test_without_options_every_documented_default_holds(tmp_path, capsys):
    """docs/diff.md, Usage: `--threshold` default `0` (any difference is bad); `--max-bad` `0`; `--fail-above`
    none; `--shift`/`--offset-match` `0`; `--alpha` `premultiplied`; `--mask-threshold` `255`; `--metric`
    `abs`. JSON fields: `fail_above` (null if none), `shift` (0 if neither), `shift_mode` (null),
    `unshifted_bad_pixels` null otherwise, `flip_mean` metric `flip` only, else null; `frames.bad_pixels` null
    for single images."""
    from renderer.imagediff import compare_images, image_from_array

    a_arr = np.zeros((10, 12, 3), np.uint8)
    b_arr = a_arr.copy()
    b_arr[3, 4, 2] = 1  # one level: bad at threshold 0
    a, b = save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr)
    rc, out, _, data = diff(capsys, tmp_path, a, b)
    assert rc == 1 and data["bad_pixels"] == 1 and data["equal"] is False
    assert (data["metric"], data["alpha"]) == ("abs", "premultiplied")
    assert data["thresholds"] == {"threshold": 0, "mask_threshold": 255, "max_bad": "0", "allowed_bad": 0,
                                  "ignore": [], "fail_above": None, "shift": 0, "shift_mode": None}
    assert (data["unshifted_bad_pixels"], data["flip_mean"], data["fail_above_pixels"]) == (None, None, 0)
    assert data["frames"] == {"a": 1, "b": 1, "compared": 1, "reported": 0, "bad_pixels": None}
    assert data["gate"] == {"value": 1, "limit": 0}
    # The library's own defaults (what the golden plugin starts from) are the same.
    one = compare_images(image_from_array(a_arr), image_from_array(b_arr))
    assert (one.equal, one.bad_pixels, one.allowed_bad) == (False, 1, 0)
    far = np.zeros((10, 12, 3), np.uint8)
    far[5, 5] = 255  # 255 levels off, under the mask: never bad at the default mask threshold
    mask = np.zeros((10, 12), bool)
    mask[5, 5] = True
    masked = compare_images(image_from_array(a_arr), image_from_array(far), mask=mask)
    assert (masked.equal, masked.bad_pixels, masked.masked_pixels) == (True, 0, 1)


@pytest.mark.parametrize("seed", fresh_seeds("doc-claims-max-bad-percent", 3, 0, 2**31))
def test_max_bad_percent_is_of_the_compared_pixels_rounded_down(tmp_path, capsys, seed):
    """docs/diff.md, Usage: `--max-bad P%`: "a percentage of the compared (not ignored) pixels, rounded down".
    JSON: `compared_pixels` pixels not in an ignore rectangle (masked ones are compared), `masked_pixels`
    compared pixels under the mask, `bad_fraction` bad pixels over `compared_pixels`. The ignored and the
    masked areas are big enough that counting either wrongly moves the allowance by at least one pixel, and
    the share's fraction is at least one half, so rounding it to nearest would too."""
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(30, 60)), int(rng.integers(30, 60))
    iw, ih = w // 2, int(rng.integers(h // 3, h // 2))
    ix, iy = int(rng.integers(0, w - iw + 1)), int(rng.integers(max(0, h // 2 - ih + 1), h // 2))
    ignored = np.zeros((h, w), bool)
    ignored[iy:iy + ih, ix:ix + iw] = True
    mask = np.zeros((h, w), np.uint8)
    mask[:h // 2, :] = 255  # overlaps the ignored rectangle: the overlap is ignored, not masked
    compared = h * w - int(ignored.sum())
    while True:
        percent = Fraction(int(rng.integers(300, 1500)), 100)
        share = percent * compared / 100
        if share - math.floor(share) >= Fraction(1, 2):
            break
    allowed = math.floor(share)
    # Bad pixels only where neither ignored nor masked; and large differences inside both, which must not count.
    free = np.argwhere(~ignored & (mask == 0))
    picks = free[rng.choice(len(free), allowed + 1, replace=False)]
    a_arr = np.zeros((h, w, 3), np.uint8)
    b_arr = a_arr.copy()
    b_arr[ignored] = 200
    b_arr[(mask > 0) & ~ignored] = 255
    ys, xs = picks[:allowed, 0], picks[:allowed, 1]
    b_arr[ys, xs, 1] = 7
    a = save(tmp_path / "a.png", a_arr)
    m = save(tmp_path / "m.png", mask)
    ignore = ("--ignore", f"{ix},{iy},{iw},{ih}")
    max_bad = ("--max-bad", f"{float(percent):g}%")
    rc, _, err, data = diff(capsys, tmp_path, a, save(tmp_path / "b.png", b_arr), *ignore, *max_bad, "--mask", m)
    masked = int(((mask > 0) & ~ignored).sum())
    assert (data["compared_pixels"], data["ignored_pixels"], data["masked_pixels"]) == (
        compared, h * w - compared, masked)
    assert (rc, data["thresholds"]["allowed_bad"], data["bad_pixels"]) == (0, allowed, allowed), err
    assert data["bad_fraction"] == pytest.approx(allowed / compared, rel=1e-12)
    assert data["gate"] == {"value": allowed, "limit": allowed}  # "bad pixels vs allowed"
    b_arr[picks[allowed][0], picks[allowed][1], 0] = 9  # one more than allowed
    rc, _, err, data = diff(capsys, tmp_path, a, save(tmp_path / "b.png", b_arr), *ignore, *max_bad, "--mask", m)
    assert (rc, data["bad_pixels"], data["reason"]) == (1, allowed + 1, "pixels"), err


def test_shift_is_for_metric_abs_only(tmp_path, capsys):
    """docs/diff.md, Usage: `--shift N` ... "metric `abs` only": with `--metric flip` (as with rmse) it is a bad
    option, exit 2 with one `error: ...` line and no report written."""
    a = save(tmp_path / "a.png", np.zeros((8, 8, 3), np.uint8))
    js = tmp_path / "r.json"
    for metric in ("flip", "rmse"):
        rc, out, err = run_diff(capsys, a, a, "--shift", "1", "--metric", metric, "--json", js)
        assert (rc, out) == (2, "") and err.startswith("error: shift: ") and len(err.splitlines()) == 1, metric
        assert not js.exists()
    assert run_diff(capsys, a, a, "--shift", "1", "--metric", "abs")[0] == 0
    # The library refuses what the parser would (the golden plugin passes its options through): 0..16.
    from renderer.errors import InputError
    from renderer.imagediff import DiffOptions, compare_images, image_from_array

    image = image_from_array(np.zeros((8, 8, 3), np.uint8))
    assert compare_images(image, image, DiffOptions(shift=16)).equal
    for options in (DiffOptions(shift=17), DiffOptions(shift=-1), DiffOptions(shift=1, metric="flip")):
        with pytest.raises(InputError):
            compare_images(image, image, options)


def test_the_mask_never_excuses_a_nan_or_inf_mismatch_or_a_value_beyond_255_levels(tmp_path, capsys):
    """docs/diff.md, Usage: `--mask-threshold` default `255` "(masked pixels of normal [0,1] images never count
    as bad; NaN/inf mismatches still do)"; Levels: "NaN or inf in only one is an infinite difference, always
    bad". A float pixel 1.5 off is 382.5 levels, above the 255 a masked pixel is allowed."""
    a_arr = np.zeros((6, 8, 3), np.float64)
    b_arr = a_arr.copy()
    b_arr[1, 1] = 1.0  # 255 levels off: within the mask tolerance
    b_arr[2, 3, 0] = np.nan
    b_arr[3, 5, 1] = np.inf
    b_arr[4, 6, 2] = 1.5  # 382.5 levels
    b_arr[0, 7] = 0.5  # outside the mask: bad
    mask = np.zeros((6, 8), np.uint8)
    mask[1:5, :7] = 255
    a, b = save_npy(tmp_path / "a.npy", a_arr), save_npy(tmp_path / "b.npy", b_arr)
    rc, _, err, data = diff(capsys, tmp_path, a, b, "--mask", save(tmp_path / "m.png", mask))
    assert (rc, data["bad_pixels"], data["masked_pixels"]) == (1, 4, 28), err
    assert [s["worst"] for s in data["spots"]] == [[3, 2]]  # one tile: its worst is the first non-finite one...
    assert data["spots"][0]["bad_pixels"] == 4 and data["spots"][0]["max_abs"] is None
    rc, _, err, data = diff(capsys, tmp_path, a, b, "--mask", tmp_path / "m.png", "--ignore", "2,2,5,3")
    assert (rc, data["bad_pixels"]) == (1, 1), err  # ... and without the three: only the unmasked one


def test_ignored_pixels_are_in_no_statistic(tmp_path, capsys):
    """docs/diff.md, Usage: `--ignore X,Y,W,H` "leave a rectangle out entirely: not judged, not in any
    statistic; repeatable; clipped to the image". The rectangles overlap (their union counts once) and hold
    the largest differences, so `max_abs`, `mean_abs`, `rmse`, `psnr` and the spots show whether they were
    left out."""
    rng = np.random.default_rng(4)
    a_arr = rng.integers(0, 200, (30, 40, 3), dtype=np.uint8)
    b_arr = a_arr + rng.integers(0, 6, (30, 40, 3), dtype=np.uint8)
    b_arr[2:12, 5:20] = 255 - a_arr[2:12, 5:20]  # inside the rectangles: far off
    b_arr[20:30, 30:40] = 255
    judged = np.ones((30, 40), bool)
    judged[2:12, 5:15] = judged[2:12, 10:20] = judged[20:30, 30:40] = False
    a, b = save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr)
    rc, _, err, data = diff(capsys, tmp_path, a, b, "--threshold", "4", "--ignore", "5,2,10,10",
                            "--ignore", "10,2,10,10", "--ignore", "30,20,99,99")
    d = np.abs(a_arr.astype(np.float64) - b_arr)[judged]
    rmse = math.sqrt(float(np.mean(d ** 2)))
    assert (data["compared_pixels"], data["ignored_pixels"]) == (int(judged.sum()), int((~judged).sum()))
    assert data["thresholds"]["ignore"] == ["5,2,10,10", "10,2,10,10", "30,20,99,99"]
    assert data["max_abs"] == float(d.max()) == 5
    assert data["mean_abs"] == pytest.approx(float(d.mean()), rel=1e-12)
    assert data["rmse"] == pytest.approx(rmse, rel=1e-12)
    assert data["psnr"] == pytest.approx(20 * math.log10(255 / rmse), rel=1e-12)
    bad = (d.max(axis=1) > 4).sum()
    assert (rc, data["bad_pixels"]) == (1, int(bad)), err
    assert all(judged[y, x] for x, y in (s["worst"] for s in data["spots"]))


def test_the_statistics_leave_alpha_out_when_every_compared_pixel_is_opaque(tmp_path, capsys):
    """docs/diff.md, Alpha: "When both images are opaque (on every compared pixel; no alpha counts as opaque)
    alpha is left out ... Otherwise RGBA (or grey+alpha)"; `compared_channels` `["R","G","B"]`,
    `["R","G","B","A"]`, `["grey"]` or `["grey","A"]`. A translucent pixel inside an ignored rectangle is not
    a compared pixel."""
    rng = np.random.default_rng(8)
    rgb = rng.integers(0, 256, (12, 14, 3), dtype=np.uint8)
    other = rgb.copy()
    other[6, 9] ^= 0x21
    b = save(tmp_path / "b.png", other)
    cases = {}
    for kind in ("rgb", "grey"):
        colour = rgb if kind == "rgb" else rgb[..., :1]
        with_alpha = np.concatenate([colour, np.full((12, 14, 1), 255, np.uint8)], axis=2)
        with_alpha[1, 2, -1] = 100  # translucent at (2, 1)
        cases[kind] = save(tmp_path / f"{kind}a.png", with_alpha)
    grey = save(tmp_path / "g.png", other[..., 0])
    for kind, base, names in (("rgb", b, ["R", "G", "B"]), ("grey", grey, ["grey"])):
        _, _, err, data = diff(capsys, tmp_path, cases[kind], base, "--ignore", "2,1,1,1")
        assert data["compared_channels"] == names, (kind, err)
        d = np.abs(np.asarray(PILImage.open(cases[kind])).astype(np.float64)[..., :len(names)]
                   - np.asarray(PILImage.open(base)).astype(np.float64).reshape(12, 14, -1)[..., :len(names)])
        keep = np.ones((12, 14), bool)
        keep[1, 2] = False
        assert data["rmse"] == pytest.approx(math.sqrt(float(np.mean(d[keep] ** 2))), rel=1e-12), kind
        _, _, err, data = diff(capsys, tmp_path, cases[kind], base, "--ignore", "3,1,1,1")
        assert data["compared_channels"] == names + ["A"], (kind, err)


@pytest.mark.parametrize("seed", fresh_seeds("doc-claims-premultiplied-statistics", 2, 0, 2**31))
def test_the_statistics_are_of_the_premultiplied_colour_or_of_the_stored_colour_alone(tmp_path, capsys, seed):
    """docs/diff.md, Alpha: "`max_abs`, `mean_abs`, `rmse` and `psnr` average over the compared channels
    (premultiplied colour, under the default)" - c·a per colour channel, and a, in levels; `--alpha ignore`
    compares "colour only, alpha dropped", so the statistics are of the stored colour over R, G, B; `straight`
    of the stored colour and alpha."""
    rng = np.random.default_rng(seed)
    a_arr, b_arr = (rng.integers(0, 256, (9, 13, 4), dtype=np.uint8) for _ in range(2))
    a_arr[0, 0, 3] = 0  # translucent somewhere, whatever the draw
    a, b = save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr)

    def premultiplied(x):
        f = x.astype(np.float64)
        return np.concatenate([f[..., :3] * f[..., 3:] / 255, f[..., 3:]], axis=2)

    expected = {"premultiplied": (np.abs(premultiplied(a_arr) - premultiplied(b_arr)), ["R", "G", "B", "A"]),
                "straight": (np.abs(a_arr.astype(np.float64) - b_arr), ["R", "G", "B", "A"]),
                "ignore": (np.abs(a_arr[..., :3].astype(np.float64) - b_arr[..., :3]), ["R", "G", "B"])}
    for mode, (d, names) in expected.items():
        _, _, err, data = diff(capsys, tmp_path, a, b, "--alpha", mode)
        rmse = math.sqrt(float(np.mean(d ** 2)))
        assert data["compared_channels"] == names, (mode, err)
        assert data["max_abs"] == pytest.approx(float(d.max()), abs=1e-9), mode
        assert data["mean_abs"] == pytest.approx(float(d.mean()), rel=1e-9), mode
        assert data["rmse"] == pytest.approx(rmse, rel=1e-9), mode
        assert data["psnr"] == pytest.approx(20 * math.log10(255 / rmse), rel=1e-9), mode
        assert data["bad_pixels"] == int((d.max(axis=2) > 1e-9).sum()), mode


def test_the_threshold_has_a_1e_4_level_allowance_and_no_more(tmp_path, capsys):
    """docs/diff.md, Levels: "Differences up to 1e-4 levels above the threshold count as within it"; so does a
    mask's tolerance. Float64 images put pixels 0.5e-4, 0.9e-4, 1.2e-4 and 2e-4 levels above it."""
    over = [0.5e-4, 0.9e-4, 1.2e-4, 2e-4]
    for threshold, mask_threshold in ((0, 30), (3, 7.5)):
        a_arr = np.zeros((4, 6), np.float64)
        b_arr = a_arr.copy()
        for i, e in enumerate(over):
            b_arr[0, i] = (threshold + e) / 255
            b_arr[2, i] = (mask_threshold + e) / 255  # under the mask
        mask = np.zeros((4, 6), np.uint8)
        mask[2:, :] = 1
        a, b = save_npy(tmp_path / "a.npy", a_arr), save_npy(tmp_path / "b.npy", b_arr)
        rc, _, err, data = diff(capsys, tmp_path, a, b, "--threshold", threshold, "--mask",
                                save(tmp_path / "m.png", mask), "--mask-threshold", mask_threshold)
        assert (rc, data["bad_pixels"]) == (1, 4), (threshold, err)
        worst = sorted(tuple(s["worst"]) for s in data["spots"])
        assert worst == [(3, 2)] and data["spots"][0]["bad_pixels"] == 4
        b_arr[:, 2:] = 0
        rc, _, err, data = diff(capsys, tmp_path, a, save_npy(tmp_path / "b.npy", b_arr), "--threshold", threshold,
                                "--mask", tmp_path / "m.png", "--mask-threshold", mask_threshold)
        assert (rc, data["bad_pixels"]) == (0, 0), (threshold, err)


# ---- stdout, exit codes and reasons ----------------------------------------------------------------------------


def test_identical_images_print_the_documented_equal_line(tmp_path, capsys):
    """docs/diff.md, Usage: stdout gets one line, `equal: ...`, with "`inf` for an infinite PSNR"; JSON
    `summary` is "the stdout line without the file names"."""
    a = save(tmp_path / "a.png", np.full((5, 6, 3), 40, np.uint8))
    b = save(tmp_path / "b.png", np.full((5, 6, 3), 40, np.uint8))
    rc, out, _, data = diff(capsys, tmp_path, a, b)
    assert rc == 0
    line = "equal: 0 bad pixels of 30 (allowed 0, threshold 0 levels); max 0 levels, rmse 0, psnr inf dB"
    assert out == f"{line}  [{a} vs {b}]\n"
    assert (data["summary"], data["detail"], data["reason"]) == (line, "within tolerance", None)
    rc, out, err = run_diff(capsys, a, b, "-q")
    assert (rc, out) == (0, "")


def test_a_size_mismatch_says_so_in_the_documented_words(tmp_path, capsys):
    """docs/diff.md, Exit codes: 1, "stdout says it in words (`different: size differs: A is 64x64, B is
    32x32`)"; reason `size`; "When the images cannot be compared ... no heatmap is written (said on stderr);
    the JSON and HTML are still written" - for a frame-count mismatch as for a size one."""
    a = save(tmp_path / "a.png", np.zeros((64, 64, 3), np.uint8))
    b = save(tmp_path / "b.png", np.zeros((32, 32, 3), np.uint8))
    heat, html = tmp_path / "h.png", tmp_path / "r.html"
    rc, out, err, data = diff(capsys, tmp_path, a, b, "--heatmap", heat, "--html", html)
    assert out == f"different: size differs: A is 64x64, B is 32x32  [{a} vs {b}]\n"
    assert (rc, data["reason"], data["summary"]) == (1, "size", "different: size differs: A is 64x64, B is 32x32")
    assert not heat.exists() and str(heat) in err and html.exists()
    still = np.zeros((8, 8, 4), np.uint8)
    anim = save_apng(tmp_path / "anim.png", [still, 255 - still])
    one = save(tmp_path / "one.png", still)
    rc, out, err, data = diff(capsys, tmp_path, one, anim, "--heatmap", heat, "--html", html)
    assert (rc, data["reason"], data["comparable"]) == (1, "frames", False)
    assert out.startswith("different: ") and not heat.exists() and str(heat) in err and html.exists()
    assert data["frames"] == {"a": 1, "b": 2, "compared": 0, "reported": 0, "bad_pixels": None}


def test_unreadable_input_writes_no_output_file(tmp_path, capsys):
    """docs/diff.md, Exit codes: 2 "unreadable, damaged or unsupported input ...: one line `error: FILE:
    message` on stderr, no traceback, no output file written"."""
    good = save(tmp_path / "a.png", np.zeros((6, 6, 3), np.uint8))
    damaged = bytearray(good.read_bytes())
    damaged[-1] ^= 1  # IEND's CRC
    bad = tmp_path / "bad.png"
    bad.write_bytes(bytes(damaged))
    outputs = [tmp_path / "o.json", tmp_path / "o.png", tmp_path / "o.html"]
    for pair in ((good, bad), (bad, good)):
        rc, out, err = run_diff(capsys, *pair, "--json", outputs[0], "--heatmap", outputs[1], "--html", outputs[2])
        assert (rc, out) == (2, "") and err.startswith(f"error: {bad}: ") and len(err.splitlines()) == 1
        assert "Traceback" not in err and not any(p.exists() for p in outputs)


def test_the_fail_above_verdict_names_the_cap_in_the_documented_words(tmp_path, capsys):
    """docs/diff.md, --fail-above: "any compared pixel whose difference is above LEVELS fails the comparison,
    whatever `--max-bad` allows"; "the verdict names the cap (`3 pixels more than 64 levels off
    (fail-above)`)"; stdout adds `, C above fail-above L` after the parentheses. A pixel exactly 64 off is not
    above it; ignored pixels are not compared. "Inside a `--mask` the mask tolerance still covers its pixels when
    it is the higher of the two": a mask tolerance of 10 does not lower the cap, one of 80 raises it to 80."""
    a_arr = np.full((100, 100, 3), 50, np.uint8)  # 9,999 compared pixels (one ignored): 0.1% allows 9
    b_arr = a_arr.copy()
    b_arr[10, 10:13, 0] = 50 + 65  # three pixels 65 levels off
    b_arr[40, 40, 1] = 50 + 64  # at the cap
    b_arr[60, 60, 2] = 50 + 60  # under the mask (tolerance 10): bad, but not above the cap
    b_arr[90, 90] = 255  # ignored
    mask = np.zeros((100, 100), np.uint8)
    mask[55:65, 55:65] = 1
    a, b = save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr)
    argv = ("--threshold", "2", "--max-bad", "0.1%", "--fail-above", "64", "--ignore", "90,90,1,1",
            "--mask", save(tmp_path / "m.png", mask), "--mask-threshold", "10")
    rc, out, err, data = diff(capsys, tmp_path, a, b, *argv)
    assert (rc, data["bad_pixels"], data["fail_above_pixels"], data["reason"]) == (1, 5, 3, "pixels"), err
    assert data["detail"] == "3 pixels more than 64 levels off (fail-above)"
    assert out.startswith("different: 5 bad pixels of 9999 (allowed 9, threshold 2 levels), 3 above fail-above "
                          "64; max 65 levels, ")
    assert data["thresholds"]["fail_above"] == 64
    b_arr[10, 10:13, 0] = 50 + 64
    rc, out, err, data = diff(capsys, tmp_path, a, save(tmp_path / "b.png", b_arr), *argv)
    assert (rc, data["fail_above_pixels"], data["bad_pixels"]) == (0, 0, 5), err
    assert out.startswith("equal: 5 bad pixels of 9999 (allowed 9, threshold 2 levels), 0 above fail-above 64;")
    # A mask tolerance higher than the cap covers its pixels up to that tolerance, and no further.
    higher = (*argv[:-1], "80")
    for off, fatal, bad in ((75, 0, 4), (81, 1, 5)):
        b_arr[60, 60, 2] = 50 + off
        rc, _, err, data = diff(capsys, tmp_path, a, save(tmp_path / "b.png", b_arr), *higher)
        assert (rc, data["fail_above_pixels"], data["bad_pixels"]) == (fatal, fatal, bad), (off, err)


def test_an_animations_line_names_its_reported_frame_first(tmp_path, capsys):
    """docs/diff.md, Animations: "The statistics, heatmap and report are those of the first unequal frame (or,
    when all are equal, of the frame with the most bad pixels); the JSON gives the bad pixels of every frame and
    stdout names the frame (`different: frame 2 of 3: 16 bad pixels ...`)". Frames with 0, 2, 5 and 1 bad
    pixels: the first unequal, the worst and the last frame are three different ones."""
    rng = np.random.default_rng(12)
    frames = [np.dstack([rng.integers(0, 256, (20, 30, 3), dtype=np.uint8), np.full((20, 30), 255, np.uint8)])
              for _ in range(4)]
    other = [f.copy() for f in frames]
    places = {1: [(3, 4), (15, 25)], 2: [(1, 1), (2, 2), (5, 20), (18, 3), (10, 10)], 3: [(7, 7)]}
    for k, spots in places.items():
        for y, x in spots:
            other[k][y, x, 0] ^= 0x80
    a, b = save_apng(tmp_path / "a.png", frames), save_apng(tmp_path / "b.png", other)
    heat = tmp_path / "h.png"
    rc, out, err, data = diff(capsys, tmp_path, a, b, "--heatmap", heat)
    assert rc == 1, err
    assert out.startswith("different: frame 2 of 4: 2 bad pixels of 600 (allowed 0, threshold 0 levels); max ")
    assert out == f'{data["summary"]}  [{a} vs {b}]\n'
    assert data["frames"] == {"a": 4, "b": 4, "compared": 4, "reported": 1, "bad_pixels": [0, 2, 5, 1]}
    assert sorted(tuple(s["worst"]) for s in data["spots"]) == sorted((x, y) for y, x in places[1])
    shown = np.asarray(PILImage.open(heat).convert("RGB")).astype(np.int64)
    on_ramp = {(int(y), int(x)) for y, x in np.argwhere(shown[..., 0] >= 200)}  # dim grey A is at most 114
    assert on_ramp == set(places[1])
    rc, out, err, data = diff(capsys, tmp_path, a, b, "--max-bad", "5")
    assert rc == 0 and out.startswith("equal: frame 3 of 4: 5 bad pixels of 600 (allowed 5, "), err
    assert (data["frames"]["reported"], data["bad_pixels"]) == (2, 5)


def test_layout_is_the_reason_only_when_one_image_lacks_alpha_and_the_colour_alone_is_within_tolerance(
        tmp_path, capsys):
    """docs/diff.md, Exit codes and reasons: `layout`: "one image stores an alpha channel and the other none
    (so it counts as opaque), and the colour alone is within tolerance: only that alpha differs. Computed by
    comparing again with `--alpha ignore`"; else `pixels`. Under the default alpha mode, in both directions,
    with the colour 2 levels off: within threshold 2, not within 1."""
    rgb = np.full((8, 8, 3), 100, np.uint8)
    rgba = np.dstack([rgb, np.full((8, 8), 255, np.uint8)])
    rgba[2, 5, 3] = 128
    nudged = rgb.copy()
    nudged[6, 1, 2] += 2
    p_rgba, p_nudged = save(tmp_path / "rgba.png", rgba), save(tmp_path / "nudged.png", nudged)
    for pair in ((p_rgba, p_nudged), (p_nudged, p_rgba)):
        rc, _, err, data = diff(capsys, tmp_path, *pair, "--threshold", "2")
        assert (rc, data["reason"], data["equal"]) == (1, "layout", False), err
        rc, _, err, data = diff(capsys, tmp_path, *pair, "--threshold", "1")
        assert (rc, data["reason"]) == (1, "pixels"), err
        rc, _, err, data = diff(capsys, tmp_path, *pair, "--threshold", "2", "--alpha", "ignore")
        assert (rc, data["reason"]) == (0, None), err
    # Both store alpha: an alpha difference alone is `pixels`.
    opaque = np.dstack([rgb, np.full((8, 8), 255, np.uint8)])
    rc, _, err, data = diff(capsys, tmp_path, p_rgba, save(tmp_path / "opaque.png", opaque))
    assert (rc, data["reason"], data["bad_pixels"]) == (1, "pixels", 1), err


# ---- inputs ----------------------------------------------------------------------------------------------------


def test_a_damaged_png_is_refused_naming_the_chunk_and_its_byte_offset(tmp_path, capsys):
    """docs/diff.md, Inputs: exits 2 "naming the chunk and byte offset when: a chunk's CRC is wrong (`damaged
    PNG: CRC mismatch in chunk IDAT at byte 33`), in pixel data or in any other chunk; ... bytes follow IEND
    (`damaged PNG: 9 bytes of trailing data after IEND`)". Metadata chunks "are checked but otherwise ignored:
    the samples are compared as stored"."""
    rows = np.arange(20, dtype=np.uint8).reshape(4, 5) * 12
    plain = grey_png(5, 4, rows)
    gama = chunk(b"gAMA", struct.pack(">I", 100000))
    text = chunk(b"tEXt", b"Comment\x00made by hand")
    srgb = chunk(b"sRGB", b"\x00")
    tagged = grey_png(5, 4, rows, [gama, text, srgb])
    good, with_meta = tmp_path / "plain.png", tmp_path / "meta.png"
    good.write_bytes(plain)
    with_meta.write_bytes(tagged)
    rc, _, err, data = diff(capsys, tmp_path, good, with_meta)
    assert (rc, data["max_abs"]) == (0, 0), err

    def flipped(blob: bytes, at: int) -> bytes:
        out = bytearray(blob)
        out[at] ^= 0x01
        return bytes(out)

    text_at = 33 + len(gama)
    idat_crc = len(plain) - 12 - 4  # the last byte before IEND
    cases = [(flipped(plain, idat_crc), "damaged PNG: CRC mismatch in chunk IDAT at byte 33"),
             (flipped(plain, 20), "damaged PNG: CRC mismatch in chunk IHDR at byte 8"),
             (flipped(tagged, text_at + 12), f"damaged PNG: CRC mismatch in chunk tEXt at byte {text_at}"),
             (plain + b"123456789", "damaged PNG: 9 bytes of trailing data after IEND"),
             (plain[:-12], "truncated PNG: no IEND chunk")]
    for blob, message in cases:
        bad = tmp_path / "bad.png"
        bad.write_bytes(blob)
        rc, out, err = run_diff(capsys, good, bad)
        assert rc == 2 and out == "" and err.startswith(f"error: {bad}: {message}"), (message, err)
        assert len(err.splitlines()) == 1


def test_the_file_type_is_decided_by_content_and_a_16_bit_animation_is_refused(tmp_path, capsys):
    """docs/diff.md, Inputs: "The file type is decided by content, not by name"; float `.npy` "values nominally
    0..1; not clipped"; "16-bit APNGs exit 2"."""
    rgb = np.zeros((4, 5, 3), np.uint8)
    rgb[1, 2] = (255, 10, 0)
    png_named_npy = save(tmp_path / "png.npy", rgb, format="PNG")
    floats = rgb.astype(np.float64) / 255
    floats[1, 2, 0] = 2.0  # 510 levels: 255 levels above the PNG's 255, not clipped to it
    npy_named_png = tmp_path / "npy.png"
    with open(npy_named_png, "wb") as fh:
        np.save(fh, floats)
    rc, _, err, data = diff(capsys, tmp_path, png_named_npy, npy_named_png)
    assert data["formats"] == {"a": "5x4 RGB 8-bit", "b": "5x4 RGB float"}, err
    assert (rc, data["max_abs"], data["bad_pixels"]) == (1, pytest.approx(255.0), 1)

    ihdr = struct.pack(">IIBBBBB", 3, 2, 16, 0, 0, 0, 0)
    raw = b"".join(b"\x00" + np.full(3, 1000 * (y + 1), ">u2").tobytes() for y in range(2))
    animated = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"acTL", struct.pack(">II", 1, 0))
                + chunk(b"fcTL", struct.pack(">IIIIIHHBB", 0, 3, 2, 0, 0, 1, 10, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
    path = tmp_path / "anim16.png"
    path.write_bytes(animated)
    still = tmp_path / "still16.png"
    still.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw))
                      + chunk(b"IEND", b""))
    assert run_diff(capsys, still, still)[0] == 0  # the same samples without acTL are fine
    rc, out, err = run_diff(capsys, still, path)
    assert (rc, out) == (2, "") and err.startswith(f"error: {path}: ") and len(err.splitlines()) == 1


def test_a_16_bit_png_with_an_sbit_of_12_is_read_at_that_full_scale(tmp_path, capsys):
    """docs/diff.md, Inputs: "a 16-bit PNG with an sBIT chunk (say 12 significant bits) is read at that full
    scale (4095 is full)": against float values v/4095 it is equal at threshold 0, and 4095 is 255 levels."""
    import png

    values = (np.arange(48, dtype=np.int64).reshape(6, 8) * 4095 // 47).astype(np.uint16)
    values[0, 0], values[5, 7] = 0, 4095
    path = tmp_path / "twelve.png"
    with open(path, "wb") as fh:
        png.Writer(8, 6, greyscale=True, bitdepth=12).write(fh, values.tolist())
    assert png.Reader(bytes=path.read_bytes()).read()[3]["bitdepth"] == 16  # stored at 16 bits, sBIT 12
    floats = save_npy(tmp_path / "f.npy", values.astype(np.float64) / 4095)
    rc, _, err, data = diff(capsys, tmp_path, path, floats)
    assert (rc, data["bad_pixels"]) == (0, 0) and data["max_abs"] < 1e-9, err
    white = np.zeros((6, 8), np.uint8)
    white[5, 7] = 254  # one level under full scale, where the 12-bit image is at 4095
    rc, _, err, data = diff(capsys, tmp_path, path, save_npy(tmp_path / "w.npy", white), "--ignore", "0,0,7,6",
                            "--ignore", "7,0,1,5")
    assert (rc, data["max_abs"]) == (1, pytest.approx(1.0, abs=1e-9)), err


def test_bool_arrays_are_0_or_255_levels_and_an_rgb_colour_key_is_alpha(tmp_path, capsys):
    """docs/diff.md, Levels: `bool` becomes "0 or 255"; Channel layouts: "a grey or RGB PNG with a `tRNS`
    colour key is grey+alpha or RGBA, that colour transparent"."""
    flags = np.zeros((4, 5), bool)
    flags[1, 2] = flags[3, 4] = True
    as_levels = flags.astype(np.uint8) * 255
    boolean = save_npy(tmp_path / "b.npy", flags)
    rc, _, err, data = diff(capsys, tmp_path, boolean, save(tmp_path / "u.png", as_levels))
    assert (rc, data["max_abs"]) == (0, 0), err
    as_levels[3, 4] = 254
    rc, _, err, data = diff(capsys, tmp_path, boolean, save(tmp_path / "u.png", as_levels))
    assert (rc, data["max_abs"], data["bad_pixels"]) == (1, 1, 1), err

    rgb = np.full((4, 5, 3), (10, 20, 30), np.uint8)
    rgb[0, 0] = (1, 2, 3)
    keyed = save(tmp_path / "keyed.png", rgb, transparency=(1, 2, 3))
    rgba = np.dstack([rgb, np.full((4, 5), 255, np.uint8)])
    rgba[0, 0] = (200, 100, 50, 0)  # transparent: its colour never counts
    rc, _, err, data = diff(capsys, tmp_path, keyed, save(tmp_path / "rgba.png", rgba))
    assert (rc, data["channels"]["a"], data["compared_channels"]) == (0, 4, ["R", "G", "B", "A"]), err
    rc, _, err, data = diff(capsys, tmp_path, keyed, save(tmp_path / "rgb.png", rgb))
    assert (rc, data["reason"], data["spots"][0]["worst"]) == (1, "layout", [0, 0]), err


def test_an_adam7_interlaced_png_compares_as_its_pixels(tmp_path, capsys):
    """docs/diff.md, Channel layouts: "an opaque RGBA golden equals its RGB, ..., Adam7-interlaced ... rewrites
    (exit 0)"; a changed pixel of the interlaced file is found where it is."""
    import png

    rng = np.random.default_rng(6)
    rgba = np.dstack([rng.integers(0, 256, (9, 11, 3), dtype=np.uint8), np.full((9, 11), 255, np.uint8)])
    golden = save(tmp_path / "golden.png", rgba)

    def interlaced(arr, name):
        path = tmp_path / name
        with open(path, "wb") as fh:
            png.Writer(11, 9, greyscale=False, alpha=False, interlace=True).write(fh, arr.reshape(9, -1).tolist())
        return path

    assert run_diff(capsys, golden, interlaced(rgba[..., :3], "i.png"))[0] == 0
    changed = rgba[..., :3].copy()
    changed[5, 7, 1] ^= 0x04
    rc, _, err, data = diff(capsys, tmp_path, golden, interlaced(changed, "j.png"))
    assert (rc, data["bad_pixels"], data["spots"][0]["worst"], data["max_abs"]) == (1, 1, [7, 5], 4), err


def test_the_json_names_each_files_size_layout_depth_and_frames(tmp_path, capsys):
    """docs/diff.md, JSON fields: `channels`, `formats`: "channel counts as stored, and e.g. `"64x64 RGBA
    16-bit"` (`, 3 frames` for animations)"."""
    from renderer.imagediff.io import png_bytes

    sixteen = tmp_path / "s.png"
    sixteen.write_bytes(png_bytes(np.full((64, 64, 4), 65535, np.uint16)))
    eight = save(tmp_path / "e.png", np.full((64, 64, 3), 255, np.uint8))
    _, _, err, data = diff(capsys, tmp_path, sixteen, eight)
    assert data["formats"] == {"a": "64x64 RGBA 16-bit", "b": "64x64 RGB 8-bit"}, err
    assert data["channels"] == {"a": 4, "b": 3}
    frames = [np.full((5, 7, 4), k * 50, np.uint8) for k in range(3)]
    anim = save_apng(tmp_path / "anim.png", frames)
    _, _, err, data = diff(capsys, tmp_path, anim, save_apng(tmp_path / "same.png", frames))
    assert data["formats"] == {"a": "7x5 RGBA 8-bit, 3 frames", "b": "7x5 RGBA 8-bit, 3 frames"}, err
    grey = save(tmp_path / "g.png", np.zeros((5, 7), np.uint8))
    _, _, err, data = diff(capsys, tmp_path, grey, save_npy(tmp_path / "f.npy", np.zeros((5, 7, 2), np.float32)))
    assert (data["formats"], data["channels"]) == ({"a": "7x5 grey 8-bit", "b": "7x5 grey+alpha float"},
                                                   {"a": 1, "b": 2}), err


# ---- metrics --------------------------------------------------------------------------------------------------


def test_the_rmse_gate_leaves_masked_pixels_out_and_ignores_max_bad(tmp_path, capsys):
    """docs/diff.md, Metrics: `rmse`: "equal when the RMSE over the compared pixels is at most `--threshold`
    levels. Masked pixels are left out of this RMSE (that is how the mask relaxes it); `--max-bad` is not used;
    `bad_pixels` is still counted per pixel against the thresholds". JSON `gate`: "gate RMSE vs threshold"; the
    `rmse` statistic stays over every compared pixel; stdout's `rmse R levels (limit T)` gives the number that
    decided. Left out, not counted as 0: the divisor is the 95 unmasked compared pixels, which makes the gate
    exactly 2 levels here (1140 / (95 x 3) = 4), so a threshold of 2 passes and 1.999 does not."""
    a_arr = np.zeros((10, 10, 3), np.uint8)
    b_arr = a_arr.copy()
    b_arr[0, 0] = 18  # 3 x 324 = 972
    b_arr[1, 1, 0], b_arr[2, 2, 1], b_arr[3, 3, 2], b_arr[4, 4, 0] = 12, 4, 2, 2  # 144 + 16 + 4 + 4 = 168
    b_arr[8, 8] = 200  # masked
    b_arr[9, 0] = 255  # ignored
    mask = np.zeros((10, 10), np.uint8)
    mask[7:9, 7:9] = 255
    a, b = save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr)
    m = save(tmp_path / "m.png", mask)
    rmse = math.sqrt((1140 + 3 * 200 ** 2) / (99 * 3))
    argv = ("--metric", "rmse", "--mask", m, "--ignore", "0,9,1,1")
    rc, out, err, data = diff(capsys, tmp_path, a, b, *argv, "--threshold", "2")
    assert rc == 0 and data["gate"] == {"value": 2.0, "limit": 2.0}, err
    assert data["rmse"] == pytest.approx(rmse, rel=1e-12)
    assert out.startswith(f"equal: rmse 2 levels (limit 2); max 200 levels, rmse {rmse:.4g}, psnr ")
    assert data["bad_pixels"] == 3  # 18, 12 and 4 levels off are above 2 levels; 2 is not, 200 is masked
    rc, _, err, data = diff(capsys, tmp_path, a, b, *argv, "--threshold", "1.999", "--max-bad", "100%")
    assert (rc, data["reason"], data["gate"]["limit"]) == (1, "pixels", 1.999), err
    rc, _, err, data = diff(capsys, tmp_path, a, b, *argv, "--threshold", "4")
    assert (rc, data["bad_pixels"]) == (0, 2), err  # 18 and 12 are above 4 levels, yet the RMSE is under 4


def test_flip_treats_values_above_1_as_hdr_and_spreads_grey_to_rgb(tmp_path, capsys):
    """docs/diff.md, Metrics: `flip`: "grey is spread to RGB"; "Values within [0,1] are treated as sRGB LDR,
    anything brighter as linear HDR"; "The mean FLIP over the compared pixels is reported as `flip_mean`" (half
    the changed block is in an ignored rectangle). Worked out with flip_evaluator directly."""
    import flip_evaluator

    rng = np.random.default_rng(9)
    base = rng.random((24, 24)).astype(np.float32)
    other = base.copy()
    other[8:14, 8:14] = 1 - other[8:14, 8:14]
    for scale, mode in ((1.0, "LDR"), (3.0, "HDR")):
        ga, gb = base * scale, other * scale
        a, b = save_npy(tmp_path / "a.npy", ga), save_npy(tmp_path / "b.npy", gb)
        rc, _, err, data = diff(capsys, tmp_path, a, b, "--metric", "flip", "--threshold", "30",
                                "--ignore", "8,8,3,6")
        ref, test = (np.ascontiguousarray(np.repeat(g[..., None], 3, axis=2)) for g in (ga, gb))
        error, _, _ = flip_evaluator.evaluate(ref, test, mode, applyMagma=False)
        error = np.asarray(error, np.float64).reshape(24, 24)
        judged = np.ones((24, 24), bool)
        judged[8:14, 8:11] = False
        assert rc == 1 and data["flip_mean"] == pytest.approx(error[judged].mean(), rel=1e-6), (mode, err)
        assert data["bad_pixels"] == int(np.count_nonzero(error[judged] * 255 > 30)) > 0


# ---- motion --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", fresh_seeds("doc-claims-motion-statistics", 2, 0, 2**31))
def test_motion_tolerance_leaves_the_statistics_those_of_the_unshifted_images(tmp_path, capsys, seed):
    """docs/diff.md, Motion: "`unshifted_bad_pixels` (what the verdict would have counted without motion
    tolerance); statistics (`max_abs`, `rmse`, ...) stay those of the unshifted images" - with a threshold, a
    mask of its own tolerance and an ignored rectangle, which the count without motion tolerance obeys too."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:40, 0:44]
    a_arr = np.clip(np.dstack([x * 5, y * 6, 100 + 40 * np.sin(x / 5.0)]), 0, 255).astype(np.uint8)
    b_arr = np.roll(a_arr, int(rng.integers(1, 3)), axis=int(rng.integers(0, 2))).astype(np.int64)
    picks = rng.integers(0, [40, 44], (30, 2))
    b_arr[picks[:, 0], picks[:, 1]] += rng.integers(-60, 60, (30, 3))
    b_arr = np.clip(b_arr, 0, 255).astype(np.uint8)
    mask = np.zeros((40, 44), np.uint8)
    mask[5:20, 10:30] = 255
    a, b = save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr)
    common = ("--threshold", "3", "--mask", save(tmp_path / "m.png", mask), "--mask-threshold", "20",
              "--ignore", "30,30,10,8")
    _, _, err, plain = diff(capsys, tmp_path, a, b, *common)
    assert plain["bad_pixels"] > 0, err
    keys = ("max_abs", "mean_abs", "rmse", "psnr", "compared_channels", "compared_pixels", "masked_pixels")
    for motion in (("--shift", "1"), ("--offset-match", "1"), ("--shift", "2")):
        _, _, err, moved = diff(capsys, tmp_path, a, b, *common, *motion)
        assert {k: moved[k] for k in keys} == {k: plain[k] for k in keys}, (motion, err)
        assert moved["unshifted_bad_pixels"] == plain["bad_pixels"], motion
        assert moved["bad_pixels"] <= plain["bad_pixels"]


@pytest.mark.parametrize("n", [2, 3])
def test_a_net_change_tile_needs_32_pixels_plus_n_on_each_side(tmp_path, capsys, n):
    """docs/diff.md, Motion: "Tiles are 32 pixels square and every doubling of that up to the image's smaller
    side (less N on each side)"; "A tile reaching past the image (by N) ... is not tested". A tent whose flanks
    are darkened by 3 levels passes the window range test; 31 + 2N pixels wide it has no tile and passes, 32 +
    2N wide one tile fits and fails every changed pixel it holds."""
    for size in (31 + 2 * n, 32 + 2 * n):
        x = np.arange(size)
        a = np.repeat((255 - 6 * np.abs(x - 15))[None, :], 80, axis=0)
        b = a - 3 * (x != 15)
        _, _, err, data = diff(capsys, tmp_path, save(tmp_path / "a.png", a.astype(np.uint8)),
                               save(tmp_path / "b.png", b.astype(np.uint8)), "--shift", n, "--threshold", "1")
        assert data["unshifted_bad_pixels"] == 80 * (size - 1), err
        if size < 32 + 2 * n:
            assert data["bad_pixels"] <= 80 * 2, (size, data["bad_pixels"])
        else:
            assert data["bad_pixels"] >= 32 * 31, (size, data["bad_pixels"])


# ---- masks ---------------------------------------------------------------------------------------------------


def test_a_mask_pixel_is_on_where_a_colour_channel_and_any_alpha_are_nonzero(tmp_path, capsys):
    """docs/diff.md, Masks: "A mask pixel is *on* where any colour channel is nonzero and, if the mask has
    alpha, alpha is nonzero too"; `--mask` "PNG or `.npy`". Every pixel of B is 255 levels off, so the bad
    pixels are exactly those the mask leaves off."""
    from renderer.imagediff.io import png_bytes

    a = save(tmp_path / "a.png", np.zeros((1, 6, 3), np.uint8))
    b = save(tmp_path / "b.png", np.full((1, 6, 3), 255, np.uint8))
    rgb = np.array([[[0, 0, 0], [0, 0, 1], [1, 0, 0], [0, 9, 0], [0, 0, 0], [255, 255, 255]]], np.uint8)
    rgba = np.array([[[0, 0, 0, 255], [0, 5, 0, 1], [9, 9, 9, 0], [0, 0, 1, 255], [0, 0, 0, 0], [1, 1, 1, 1]]],
                    np.uint8)
    grey_alpha = np.array([[[0, 255], [3, 0], [3, 3], [255, 255], [0, 0], [1, 200]]], np.uint8)
    sixteen = tmp_path / "m16.png"
    sixteen.write_bytes(png_bytes(np.array([[0, 1, 0, 65535, 0, 2]], np.uint16)))
    masks = {
        "rgb": (save(tmp_path / "rgb.png", rgb), [0, 1, 1, 1, 0, 1]),
        "rgba": (save(tmp_path / "rgba.png", rgba), [0, 1, 0, 1, 0, 1]),
        "grey+alpha": (save(tmp_path / "la.png", grey_alpha), [0, 0, 1, 1, 0, 1]),
        "16-bit": (sixteen, [0, 1, 0, 1, 0, 1]),
        "bool npy": (save_npy(tmp_path / "m.npy", np.array([[True, False, False, True, True, False]])),
                     [1, 0, 0, 1, 1, 0]),
        "float npy": (save_npy(tmp_path / "f.npy", np.array([[0.0, 1e-6, 0.0, -0.5, 0.0, 1.0]])),
                      [0, 1, 0, 1, 0, 1]),
    }
    for kind, (mask, on) in masks.items():
        rc, _, err, data = diff(capsys, tmp_path, a, b, "--mask", mask)
        assert (data["masked_pixels"], data["bad_pixels"]) == (sum(on), 6 - sum(on)), (kind, err)
        heat = tmp_path / "h.png"
        run_diff(capsys, a, b, "--mask", mask, "--heatmap", heat)
        bad = np.asarray(PILImage.open(heat).convert("RGB"))[0, :, 0] >= 200
        assert bad.tolist() == [not o for o in on], kind


# ---- the heatmap's legend, spots and the diff page -----------------------------------------------------------


def legend_counts(page: str) -> dict[str, int]:
    shown = re.search(r'<p class="legend">heatmap:(.*?)</p>', page).group(1)
    words = {"differs within tolerance": "within", "masked, within mask tolerance": "masked",
             "bad, threshold → 255 levels (log scale)": "bad", "NaN/inf mismatch": "nonfinite", "ignored": "ignored"}
    found = re.findall(r"</span>([^<(]*(?:\(log scale\))?) \(([0-9,]+) px\)", shown)
    return {words[label.strip()]: int(n.replace(",", "")) for label, n in found}


def test_the_legend_counts_the_pixels_of_each_heatmap_colour(tmp_path, capsys):
    """docs/diff.md, Heatmap: blue-green "differs, but within tolerance"; violet "masked and within the mask
    tolerance"; the ramp: bad; white: NaN/inf mismatch; navy stripes: ignored rectangles. "The HTML report's
    legend gives the number of pixels of each colour." Each class is present, and a masked pixel beyond the
    mask tolerance and an ignored pixel that differs are counted once, in their own class."""
    a_arr = np.zeros((20, 30), np.float32)
    b_arr = a_arr.copy()
    b_arr[0, 0:3] = 1 / 255  # within threshold 2
    b_arr[1, 0:4] = 9 / 255  # bad
    b_arr[10:16, 10:15] = 20 / 255  # masked, within 40
    b_arr[14, 10] = 100 / 255  # masked, beyond 40: bad
    b_arr[15, 10] = np.nan  # masked: a NaN mismatch is bad all the same
    b_arr[18:20, 25:30] = 1.0  # ignored
    mask = np.zeros((20, 30), np.uint8)
    mask[10:16, 10:15] = 255
    html = tmp_path / "r.html"
    a, b = save_npy(tmp_path / "a.npy", a_arr), save_npy(tmp_path / "b.npy", b_arr)
    rc, _, err, data = diff(capsys, tmp_path, a, b, "--threshold", "2", "--mask", save(tmp_path / "m.png", mask),
                            "--mask-threshold", "40", "--ignore", "25,18,5,2", "--html", html)
    assert (rc, data["bad_pixels"], data["masked_pixels"], data["ignored_pixels"]) == (1, 6, 30, 10), err
    assert legend_counts(html.read_text()) == {"within": 3, "masked": 28, "bad": 5, "nonfinite": 1, "ignored": 10}
    # The ramp starts at the pixel's own tolerance: "`T` (the threshold, or the mask threshold inside the mask)".
    heat = tmp_path / "h.png"
    run_diff(capsys, a, b, "--threshold", "2", "--mask", tmp_path / "m.png", "--mask-threshold", "40",
             "--ignore", "25,18,5,2", "--heatmap", heat)
    shown = np.asarray(PILImage.open(heat).convert("RGB")).astype(np.float64)
    stops = [0, 1 / 3, 2 / 3, 1]
    colours = [[255, 255, 230, 255], [255, 140, 0, 0], [0, 0, 0, 255]]
    for (y, x), d, tolerance in (((1, 0), 9, 2), ((14, 10), 100, 40)):
        t = (math.log1p(d) - math.log1p(tolerance)) / (math.log(256) - math.log1p(tolerance))
        expected = [np.interp(t, stops, c) for c in colours]
        assert np.abs(shown[y, x] - expected).max() <= 0.5 + 1e-9, ((y, x), shown[y, x], expected)
    assert shown[15, 10].tolist() == [255, 255, 255]  # white: the NaN mismatch


def test_spots_are_ordered_by_difference_then_count_then_row_then_column(tmp_path, capsys):
    """docs/diff.md, Spots: "Spots are ordered worst first (largest difference, then most bad pixels, then top
    to bottom and left to right)"; each spot's `worst` is "`[x, y]` of its largest bad difference" and
    `max_abs` "that difference". Every key decides at least one pair here, and a tile's worst pixel is mostly
    neither its first nor its last bad pixel."""
    a_arr = np.zeros((72, 72), np.uint8)
    b_arr = a_arr.copy()
    tiles = {  # (tile x, tile y): [(x, y, level), ...] inside the tile
        (0, 0): [(3, 3, 90), (5, 9, 200), (20, 20, 10)],
        (1, 1): [(2, 2, 20), (11, 4, 150), (23, 23, 40)],
        (2, 0): [(0, 0, 5), (1, 1, 6), (7, 9, 100), (8, 9, 7), (9, 9, 8)],
        (1, 0): [(0, 0, 30), (12, 12, 100), (23, 23, 60)],
        (0, 1): [(1, 0, 60), (13, 6, 100), (22, 22, 30)],
        (2, 2): [(4, 4, 49), (6, 6, 50)],
        (1, 2): [(0, 5, 50), (3, 7, 49)],
    }
    for (tx, ty), pixels in tiles.items():
        for x, y, level in pixels:
            b_arr[24 * ty + y, 24 * tx + x] = level
    _, _, err, data = diff(capsys, tmp_path, save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr))
    got = [((s["x"], s["y"]), s["bad_pixels"], tuple(s["worst"]), s["max_abs"]) for s in data["spots"]]
    assert got == [((0, 0), 3, (5, 9), 200), ((24, 24), 3, (35, 28), 150), ((48, 0), 5, (55, 9), 100),
                   ((24, 0), 3, (36, 12), 100), ((0, 24), 3, (13, 30), 100), ((24, 48), 2, (24, 53), 50),
                   ((48, 48), 2, (54, 54), 50)], err
    assert all((s["w"], s["h"]) == (24, 24) for s in data["spots"])


def test_a_blemish_across_tile_borders_is_the_spots_it_touches(tmp_path, capsys):
    """docs/diff.md, Spots: "each bad pixel lies in exactly one spot"; "A blemish that crosses a tile border is
    listed as the two to four spots it touches"; spots at the image's edge are clipped to it."""
    a_arr = np.zeros((50, 60, 3), np.uint8)
    b_arr = a_arr.copy()
    b_arr[22:25, 46:49] = 80  # 3x3 across the corner of four tiles: 4, 2, 2 and 1 pixels
    b_arr[48:50, 47:49] = 90  # 2x2 across a vertical border, in the last (clipped) row of tiles
    _, _, err, data = diff(capsys, tmp_path, save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr))
    got = sorted(((s["x"], s["y"], s["w"], s["h"]), s["bad_pixels"]) for s in data["spots"])
    assert got == [((24, 0, 24, 24), 4), ((24, 24, 24, 24), 2), ((24, 48, 24, 2), 2), ((48, 0, 12, 24), 2),
                   ((48, 24, 12, 24), 1), ((48, 48, 12, 2), 2)], err
    assert sum(s["bad_pixels"] for s in data["spots"]) == data["bad_pixels"] == 13


def test_the_page_crops_the_first_24_spots_in_order_and_lists_the_rest(tmp_path, capsys):
    """docs/diff.md, Spots: "The HTML report shows the first 24 as crops - the tile at 8x, nearest neighbour,
    A and B as a flip ..., the heatmap with the spot's worst pixel outlined, and the spot's count of bad pixels
    - and then, under "and N more spots", a table of every further spot: its tile, bad pixels, worst pixel and
    its level". 30 tiles each with bad pixels, their worst levels shuffled so the spot order is not the tiles'."""
    rng = np.random.default_rng(21)
    a_arr = rng.integers(0, 90, (120, 144, 3), dtype=np.uint8)  # 6 x 5 tiles of 24
    b_arr = a_arr.copy()
    levels = rng.permutation(np.arange(10, 160, 5))
    for k, (ty, tx) in enumerate((ty, tx) for ty in range(5) for tx in range(6)):
        y, x = 24 * ty + int(rng.integers(0, 24)), 24 * tx + int(rng.integers(0, 24))
        b_arr[y, x, 0] = int(a_arr[y, x, 0]) + int(levels[k]) + k % 3  # the spot's worst
        for _ in range(k % 4):  # and a few lesser ones
            yy, xx = 24 * ty + int(rng.integers(0, 24)), 24 * tx + int(rng.integers(0, 24))
            if (yy, xx) != (y, x):
                b_arr[yy, xx, 1] = a_arr[yy, xx, 1] + 1
    html = tmp_path / "r.html"
    _, _, err, data = diff(capsys, tmp_path, save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr),
                           "--html", html)
    spots = data["spots"]
    assert len(spots) == 30, err
    page = html.read_text()
    crops = re.findall(r'<div class="crop" id="spot-(\d+)" data-x="(\d+)" data-y="(\d+)" data-bad="(\d+)">', page)
    assert [(int(x), int(y), int(n)) for _, x, y, n in crops] == [(*s["worst"], s["bad_pixels"]) for s in spots[:24]]
    assert "and 6 more spots" in page
    listed = re.findall(r'<tr><td class="num">(\d+)</td><td>x (\d+)\.\.(\d+), y (\d+)\.\.(\d+)</td>'
                        r'<td class="num">(\d+)</td><td>\((\d+), (\d+)\)</td><td class="num">([0-9.]+)</td></tr>', page)
    assert [(int(n), int(x0), int(x1), int(y0), int(y1), int(c), int(wx), int(wy), float(v))
            for n, x0, x1, y0, y1, c, wx, wy, v in listed] == [
        (25 + i, s["x"], s["x"] + 23, s["y"], s["y"] + 23, s["bad_pixels"], *s["worst"], s["max_abs"])
        for i, s in enumerate(spots[24:])]
    # The first crop: the tile of the worst spot at 8x (A and B as stored), its heatmap with the worst outlined.
    first = re.search(r'<div class="crop" id="spot-1".*?</div></div>', page, re.S).group(0)
    images = dict(re.findall(r'alt="([AB]|heatmap) crop 1 at \(\d+, \d+\)" src="data:image/png;base64,([^"]+)"',
                             first))
    x0, y0 = spots[0]["x"], spots[0]["y"]
    for side, arr in (("A", a_arr), ("B", b_arr)):
        shown = decode_uri(images[side])
        assert shown.shape == (192, 192, 3)
        assert np.array_equal(shown[::8, ::8], arr[y0:y0 + 24, x0:x0 + 24]), side
        assert np.array_equal(shown, np.repeat(np.repeat(shown[::8, ::8], 8, axis=0), 8, axis=1)), side
    heat = decode_uri(images["heatmap"])
    px, py = (spots[0]["worst"][0] - x0) * 8, (spots[0]["worst"][1] - y0) * 8
    assert heat[py, px:px + 8].tolist() == [[255, 255, 255]] * 8 and heat[py + 1, px + 1].tolist() == [0, 0, 0]
    assert heat[py + 4, px + 4, 0] >= 200  # the spot's own (bad) colour inside the outline
    ring = np.zeros((192, 192), bool)
    ring[py:py + 8, px:px + 8] = True
    assert not (heat[~ring] == 255).all(axis=1).any()  # the one outline


def test_with_no_bad_pixel_the_page_crops_the_largest_differences_within_tolerance(tmp_path, capsys):
    """docs/diff.md, Spots: "When no pixel is bad, the report crops the largest differences within tolerance
    instead" - the largest first."""
    a_arr = np.zeros((100, 100, 3), np.uint8)
    b_arr = a_arr.copy()
    b_arr[10, 80, 2] = 3
    b_arr[5, 5, 0] = 7
    b_arr[60, 50, 1] = 9
    html = tmp_path / "r.html"
    rc, _, err, data = diff(capsys, tmp_path, save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr),
                            "--threshold", "10", "--html", html)
    assert (rc, data["spots"]) == (0, []), err
    shown = re.findall(r"<b>\d+\. pixel \((\d+), (\d+)\)</b>: ([0-9.]+) levels \(([a-z ]+)\)", html.read_text())
    assert shown == [("50", "60", "9", "within tolerance"), ("5", "5", "7", "within tolerance"),
                     ("80", "10", "3", "within tolerance")]


def test_the_html_report_says_which_alpha_mode_was_used(tmp_path, capsys):
    """docs/diff.md, Alpha: "The JSON says which mode was used (`alpha`), and so does the HTML report"."""
    rgba = np.full((6, 6, 4), 200, np.uint8)
    rgba[0, 0, 3] = 0
    a = save(tmp_path / "a.png", rgba)
    html = tmp_path / "r.html"
    for mode in ("premultiplied", "straight", "ignore"):
        _, _, err, data = diff(capsys, tmp_path, a, a, "--alpha", mode, "--html", html)
        assert data["alpha"] == mode, err
        row = table_rows(html.read_text())["alpha"]
        others = {"premultiplied", "straight", "ignore"} - {mode}
        assert mode in row and not any(o in row for o in others), (mode, row)


# ---- claims the code did not keep until they were pinned here -----------------------------------------------


def test_the_mask_threshold_replaces_the_threshold_even_when_lower(tmp_path, capsys):
    """diff.md: "where it is on, pixels get `--mask-threshold` instead of `--threshold`": a masked pixel 5
    levels off is bad under a mask tolerance of 2, though the threshold outside the mask is 10."""
    a = np.full((6, 8, 3), 100, np.uint8)
    b = a.copy()
    b[1, 1, 0] = b[4, 6, 2] = 105  # (1, 1) masked, (4, 6) not
    mask = np.zeros((6, 8), np.uint8)
    mask[1, 1] = 255
    rc, _, _, data = diff(capsys, tmp_path, save(tmp_path / "a.png", a), save(tmp_path / "b.png", b),
                          "--threshold", "10", "--mask", save(tmp_path / "m.png", mask), "--mask-threshold", "2")
    assert (rc, data["bad_pixels"], [s["worst"] for s in data["spots"]]) == (1, 1, [[1, 1]])


@pytest.mark.parametrize("outputs", [("--heatmap", "h.png", "--json", "nodir/r.json"),
                                     ("--json", "ok.json", "--html", "nodir/r.html"),
                                     ("--html", "r.html", "--heatmap", "nodir/h.png", "--json", "j.json")])
def test_an_output_that_cannot_be_written_leaves_every_output_as_it_was(tmp_path, capsys, monkeypatch, outputs):
    """diff.md: exit 2 means "no output file written": one output's folder missing, the others are not
    written either, and a file that was there before is left as it was."""
    monkeypatch.chdir(tmp_path)
    a = save(tmp_path / "a.png", np.zeros((6, 8, 3), np.uint8))
    b = save(tmp_path / "b.png", np.full((6, 8, 3), 9, np.uint8))
    written = [Path(p) for p in outputs[1::2] if not p.startswith("nodir")]
    written[0].write_bytes(b"before")
    rc, _, err = run_diff(capsys, a, b, *outputs)
    assert rc == 2 and err.startswith("error: nodir/") and err.strip().count("\n") == 0
    assert written[0].read_bytes() == b"before" and not any(p.exists() for p in written[1:])
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["a.png", "b.png", written[0].name])


def test_an_animations_heatmap_and_crops_are_of_its_reported_frame(tmp_path, capsys):
    """diff.md, Animations: "The statistics, heatmap and report are those of the first unequal frame": the
    heatmap and the page's crops are those of that frame's pair diffed alone."""
    rng = np.random.default_rng(11)
    frames = [np.dstack([rng.integers(0, 256, (30, 40, 3), dtype=np.uint8), np.full((30, 40), 255, np.uint8)])
              for _ in range(3)]
    other = [f.copy() for f in frames]
    other[1][5, 6, 0] ^= 0x80
    other[2][20, 30, 1] ^= 0x40
    anim_a, anim_b = save_apng(tmp_path / "a.png", frames), save_apng(tmp_path / "b.png", other)
    one_a, one_b = save(tmp_path / "a1.png", frames[1]), save(tmp_path / "b1.png", other[1])
    run_diff(capsys, anim_a, anim_b, "--heatmap", tmp_path / "h.png", "--html", tmp_path / "r.html")
    run_diff(capsys, one_a, one_b, "--heatmap", tmp_path / "h1.png", "--html", tmp_path / "r1.html")
    assert np.array_equal(np.asarray(PILImage.open(tmp_path / "h.png")), np.asarray(PILImage.open(tmp_path / "h1.png")))
    images = set(re.findall(r"data:image/png;base64,([A-Za-z0-9+/=]+)", (tmp_path / "r.html").read_text()))
    alone = set(re.findall(r"data:image/png;base64,([A-Za-z0-9+/=]+)", (tmp_path / "r1.html").read_text()))
    assert alone <= images


def test_a_nan_mismatch_prints_psnr_n_a_and_identical_images_inf(tmp_path, capsys):
    """diff.md: the line's figures "(`inf` for an infinite PSNR, `n/a` for a figure that is not a number)": a
    NaN against a number is an infinite difference, so an infinite RMSE and no PSNR; identical images have an
    infinite PSNR."""
    a = np.full((4, 5, 3), 0.25, np.float32)
    b = a.copy()
    b[2, 3, 1] = np.nan
    pa, pb = save_npy(tmp_path / "a.npy", a), save_npy(tmp_path / "b.npy", b)
    rc, out, _ = run_diff(capsys, pa, pb)
    assert rc == 1 and out.split(";")[1].split("[")[0].strip() == "max inf levels, rmse inf, psnr n/a dB"
    rc, out, _ = run_diff(capsys, pa, pa)
    assert rc == 0 and "rmse 0, psnr inf dB" in out


@pytest.mark.parametrize("motion, said", [(("--shift", "2"), "shift 2"), (("--offset-match", "3"), "offset-match 3")])
def test_the_lines_gate_names_the_motion_test_as_its_option(tmp_path, capsys, motion, said):
    """diff.md: "`--shift N` and `--offset-match N` add `, shift N` or `, offset-match N` inside the
    parentheses"."""
    a = np.full((40, 40, 3), 90, np.uint8)
    pa = save(tmp_path / "a.png", a)
    rc, out, _ = run_diff(capsys, pa, pa, *motion)
    assert rc == 0 and out.startswith(f"equal: 0 bad pixels of 1600 (allowed 0, threshold 0 levels, {said}); ")
