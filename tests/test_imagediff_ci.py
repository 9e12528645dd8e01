"""Tests for what CI engineers diff: alpha modes, motion tolerance, damaged and animated PNGs, reasons.

Each claim about a space of inputs (every straight-alpha image, every smooth image moved by a
fraction of a pixel, every single-byte corruption) is checked with hypothesis on fresh seeds; the
expected counts are computed independently here, pixel by pixel in float64 or integers.
"""

from __future__ import annotations

import json
import math
import struct
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image as PILImage

pytestmark = pytest.mark.unit

from runseed import fresh_seeds  # noqa: E402
from test_imagediff import run_diff  # noqa: E402 - the one way these tests run `renderer diff`

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def diff_json(capsys, folder: Path, a, b, *argv) -> tuple[int, dict]:
    j = folder / "r.json"
    j.unlink(missing_ok=True)
    rc, out, err = run_diff(capsys, a, b, "--json", j, *argv)
    assert rc in (0, 1), err
    return rc, json.loads(j.read_text())


def save(path: Path, arr: np.ndarray) -> Path:
    PILImage.fromarray(arr).save(path)
    return path


def straight_rgba(rng, h, w) -> np.ndarray:
    """A straight-alpha image with fully transparent, translucent and opaque pixels."""
    arr = rng.integers(0, 256, (h, w, 4), dtype=np.uint8)
    kind = rng.integers(0, 3, (h, w))
    arr[..., 3] = np.where(kind == 0, 0, np.where(kind == 1, 255, arr[..., 3]))
    return arr


def premultiplied_levels(arr: np.ndarray) -> np.ndarray:
    """float64 (H,W,4): colour * alpha / 255 and alpha, in levels (the independent reference)."""
    f = arr.astype(np.float64)
    return np.concatenate([f[..., :3] * f[..., 3:] / 255.0, f[..., 3:]], axis=2)


# ---- alpha ------------------------------------------------------------------------------------


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), threshold=st.sampled_from([0, 1, 3, 20]))
def test_colour_under_zero_alpha_never_counts_and_every_visible_change_does(tmp_path, capsys, seed, threshold):
    rng = np.random.default_rng(seed)
    a_arr = straight_rgba(rng, 13, 17)
    # pngcrush -blacken and worse: any colour under alpha 0; plus visible changes elsewhere.
    b_arr = a_arr.copy()
    clear = a_arr[..., 3] == 0
    b_arr[clear, :3] = rng.integers(0, 256, (int(clear.sum()), 3), dtype=np.uint8)
    a, b = save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr)
    rc, data = diff_json(capsys, tmp_path, a, b)
    assert rc == 0 and data["bad_pixels"] == 0 and data["alpha"] == "premultiplied"
    rc, data = diff_json(capsys, tmp_path, a, b, "--alpha", "straight")
    hidden = int((np.abs(a_arr.astype(int) - b_arr).max(axis=2) > 0).sum())
    assert data["bad_pixels"] == hidden and rc == (1 if hidden else 0)

    c_arr = b_arr.copy()
    ys, xs = rng.integers(0, 13, 9), rng.integers(0, 17, 9)
    c_arr[ys, xs] = rng.integers(0, 256, (9, 4), dtype=np.uint8)
    c = save(tmp_path / "c.png", c_arr)
    rc, data = diff_json(capsys, tmp_path, a, c, "--threshold", threshold)
    expected = np.abs(premultiplied_levels(a_arr) - premultiplied_levels(c_arr)).max(axis=2)
    assert data["bad_pixels"] == int((expected > threshold + 1e-9).sum())
    assert data["max_abs"] == pytest.approx(float(expected.max()), abs=1e-9)


def test_premultiplied_colour_stored_as_straight_counts_only_what_shows(tmp_path, capsys):
    rng = np.random.default_rng(7)
    a_arr = straight_rgba(rng, 20, 20)
    b_arr = a_arr.copy()
    b_arr[..., :3] = np.rint(a_arr[..., :3] * (a_arr[..., 3:] / 255.0)).astype(np.uint8)  # the bug
    a, b = save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr)
    _, straight = diff_json(capsys, tmp_path, a, b, "--alpha", "straight", "--threshold", "2")
    rc, data = diff_json(capsys, tmp_path, a, b, "--threshold", "2")
    expected = np.abs(premultiplied_levels(a_arr) - premultiplied_levels(b_arr)).max(axis=2)
    assert rc == 1 and data["bad_pixels"] == int((expected > 2).sum()) > 0
    assert data["bad_pixels"] < straight["bad_pixels"]  # the invisible ones are gone
    translucent = (a_arr[..., 3] > 0) & (a_arr[..., 3] < 255)
    assert not (expected > 2)[~translucent].any()  # only translucent pixels can show the bug


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), kinds=st.sampled_from([("8", "16"), ("16", "16"), ("8", "float"),
                                                              ("float", "float"), ("16", "8")]))
def test_premultiplied_comparison_agrees_across_sample_formats(tmp_path, capsys, seed, kinds):
    rng = np.random.default_rng(seed)
    a8, b8 = straight_rgba(rng, 6, 7), straight_rgba(rng, 6, 7)

    def as_kind(arr, kind, name):
        if kind == "8":
            return save(tmp_path / f"{name}.png", arr)
        if kind == "16":
            from renderer.imagediff.io import png_bytes
            (tmp_path / f"{name}.png").write_bytes(png_bytes(arr.astype(np.uint16) * 257))
            return tmp_path / f"{name}.png"
        np.save(tmp_path / f"{name}.npy", arr.astype(np.float64) / 255.0)
        return tmp_path / f"{name}.npy"

    a, b = as_kind(a8, kinds[0], "a"), as_kind(b8, kinds[1], "b")
    _, data = diff_json(capsys, tmp_path, a, b, "--threshold", "5")
    expected = np.abs(premultiplied_levels(a8) - premultiplied_levels(b8)).max(axis=2)
    assert data["bad_pixels"] == int((expected > 5 + 1e-4).sum())
    assert data["max_abs"] == pytest.approx(float(expected.max()), abs=1e-6)


def test_alpha_ignore_compares_colour_only_and_layout_is_named(tmp_path, capsys):
    rng = np.random.default_rng(3)
    colour = rng.integers(0, 256, (8, 8, 3), dtype=np.uint8)
    with_alpha = np.dstack([colour, np.full((8, 8), 255, np.uint8)])
    with_alpha[2, 3, 3] = 100  # translucent where the other file, having no alpha, is opaque
    a, b = save(tmp_path / "a.png", with_alpha), save(tmp_path / "b.png", colour)
    rc, data = diff_json(capsys, tmp_path, a, b, "--alpha", "straight")
    assert rc == 1 and data["reason"] == "layout" and data["bad_pixels"] == 1
    assert run_diff(capsys, a, b, "--alpha", "ignore")[0] == 0
    colour2 = colour.copy()
    colour2[0, 0, 0] ^= 0x40
    rc, data = diff_json(capsys, tmp_path, a, save(tmp_path / "c.png", colour2), "--alpha", "straight")
    assert rc == 1 and data["reason"] == "pixels"  # the colour differs too: not only the layout


def test_flip_composites_alpha_so_an_invisible_change_scores_zero(tmp_path, capsys):
    import flip_evaluator  # noqa: F401 -- the flip extra, installed with the test set (scripts/setup.sh)

    rng = np.random.default_rng(11)
    a_arr = straight_rgba(rng, 40, 40)
    b_arr = a_arr.copy()
    b_arr[a_arr[..., 3] == 0, :3] = 0  # pngcrush -blacken
    a, b = save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr)
    rc, data = diff_json(capsys, tmp_path, a, b, "--metric", "flip")
    assert rc == 0 and data["flip_mean"] == 0.0
    c_arr = a_arr.copy()
    c_arr[10:20, 10:20] = (255, 0, 0, 255)
    rc, data = diff_json(capsys, tmp_path, a, save(tmp_path / "c.png", c_arr), "--metric", "flip",
                         "--threshold", "25")
    assert rc == 1 and data["flip_mean"] > 0


# ---- motion ------------------------------------------------------------------------------------


def range_by_brute_force(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """Per pixel and channel, how far each image's value lies outside the other's window range (extended
    by the picture continued one pixel past each neighbour q with its slope from q + u to q, q = p + u, and
    by the pixel's own continued towards each neighbour, 2 v(p) - v(p - u)) widened by the window's largest
    second differences (along x plus along y) / 8, pixel by pixel."""
    h, w, _ = a.shape
    a, b = a.astype(int), b.astype(int)

    def second(img, y, x):  # (|d2/dx2|, |d2/dy2|) per channel at a sample; 0 on the image's border
        dxx = abs(img[y, x + 1] - 2 * img[y, x] + img[y, x - 1]) if 0 < x < w - 1 else 0 * img[y, x]
        dyy = abs(img[y + 1, x] - 2 * img[y, x] + img[y - 1, x]) if 0 < y < h - 1 else 0 * img[y, x]
        return dxx, dyy

    out = np.zeros((h, w))
    for y in range(h):
        for x in range(w):
            near = [(j, i) for j in range(max(0, y - n), min(h, y + n + 1))
                    for i in range(max(0, x - n), min(w, x + n + 1))]
            for v, other in ((a[y, x], b), (b[y, x], a)):
                values = [other[j, i] for j, i in near]
                values += [2 * other[y + dy, x + dx] - other[y + 2 * dy, x + 2 * dx]
                           for dy in (-1, 0, 1) for dx in (-1, 0, 1)
                           if (dy or dx) and 0 <= y + 2 * dy < h and 0 <= x + 2 * dx < w]
                values += [2 * other[y, x] - other[y + dy, x + dx]  # the pixel's own picture continued
                           for dy in (-1, 0, 1) for dx in (-1, 0, 1)
                           if (dy or dx) and 0 <= y + dy < h and 0 <= x + dx < w]
                values = np.array(values)
                curv = [second(other, j, i) for j, i in near]
                slack = (np.max([c[0] for c in curv], axis=0) + np.max([c[1] for c in curv], axis=0)) / 8
                excess = np.maximum(np.maximum(values.min(axis=0) - v, v - values.max(axis=0)) - slack, 0)
                out[y, x] = max(out[y, x], float(excess.max()))
    return out


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 3), threshold=st.sampled_from([0, 5, 40]))
def test_shift_is_the_window_range_test_both_ways(tmp_path, capsys, monkeypatch, seed, n, threshold):
    from renderer.imagediff import bands

    monkeypatch.setattr(bands, "BAND_SAMPLES", 60)  # many bands: the halo must make no difference
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:15, 0:11]
    # Gradients with noisy pixels: some windows smooth (a small allowance), some rough (a large one).
    a_arr = np.dstack([x * rng.integers(0, 20), y * rng.integers(0, 15), x * y]).astype(np.uint8)
    noisy = rng.random((15, 11)) < 0.2
    a_arr[noisy] = rng.integers(0, 256, (int(noisy.sum()), 3))
    b_arr = np.roll(a_arr, int(rng.integers(-1, 2)), axis=int(rng.integers(0, 2)))
    dot = rng.integers(0, 15), rng.integers(0, 11)
    b_arr[dot] = (b_arr[dot].astype(int) + 128) % 256
    a, b = save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr)
    _, data = diff_json(capsys, tmp_path, a, b, "--shift", n, "--threshold", threshold)
    expected = range_by_brute_force(a_arr, b_arr, n)
    assert data["bad_pixels"] == int((expected > threshold + 1e-4).sum())
    assert data["thresholds"]["shift_mode"] == "range"


# The image's one-pixel frame: there a moved image shows what the other has no sample of (new content
# comes in at the border), so the claims below are about the pixels inside it.
FRAME = ("--ignore", "0,0,48,1", "--ignore", "0,39,48,1", "--ignore", "0,0,1,40", "--ignore", "47,0,1,40")


def smooth_pair(rng, h=40, w=48):
    """A smooth image sampled at the pixel grid and at the grid moved by a random sub-pixel offset, and
    the bound on its second derivatives (levels per pixel^2) along x and y."""
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    dx, dy = rng.uniform(-1, 1, 2)
    fa, fb = np.full((h, w, 3), 128.0), np.full((h, w, 3), 128.0)
    bound = 0.0
    for _ in range(4):
        amp = rng.uniform(5, 30)
        kx, ky = rng.uniform(-0.06, 0.06, 2)  # cycles per pixel: wide highlights and gradients
        phase = rng.uniform(0, 2 * math.pi)
        ch = rng.integers(0, 3)
        fa[..., ch] += amp * np.sin(2 * math.pi * (kx * x + ky * y) + phase)
        fb[..., ch] += amp * np.sin(2 * math.pi * (kx * (x + dx) + ky * (y + dy)) + phase)
        bound += amp * (2 * math.pi) ** 2 * max(kx * kx, ky * ky)
    quant = lambda f: np.clip(np.rint(f), 0, 255).astype(np.uint8)  # noqa: E731
    return quant(fa), quant(fb), bound


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1))
def test_a_sub_pixel_move_of_smooth_shading_passes_and_a_dot_does_not(tmp_path, capsys, seed):
    # Within a moved grid cell the smooth value differs from the bilinear blend of the four corners by
    # at most (fxx + fyy)/8, and the blend lies within the corners' range; rounding adds 1 level.
    rng = np.random.default_rng(seed)
    a_arr, b_arr, bound = smooth_pair(rng)
    tolerance = bound / 4 + 1
    a, b = save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr)
    rc, data = diff_json(capsys, tmp_path, a, b, "--shift", "1", "--threshold", tolerance, *FRAME)
    assert rc == 0, (data["bad_pixels"], tolerance)
    # A dot that is not in A: brighter than all of A's window by more than the tolerance plus the window's
    # own curvature allowance (at most bound/4, and 0.5 more from rounding: under 2 * tolerance).
    y, x = int(rng.integers(1, 39)), int(rng.integers(1, 47))
    window = a_arr[y - 1:y + 2, x - 1:x + 2].astype(int)
    dot = b_arr.copy()
    dot[y, x] = np.clip(window.max(axis=(0, 1)) + math.ceil(2 * tolerance) + 1, 0, 255)
    if (dot[y, x].astype(int) - window.max(axis=(0, 1)) > 2 * tolerance).any():
        rc, data = diff_json(capsys, tmp_path, a, save(tmp_path / "d.png", dot), "--shift", "1",
                             "--threshold", tolerance, *FRAME)
        assert rc == 1 and data["bad_pixels"] >= 1  # (its neighbours may lose the value it replaced)
        # ... and so does a vanished one (the same pair the other way round).
        rc, _ = diff_json(capsys, tmp_path, save(tmp_path / "d.png", dot), a, "--shift", "1",
                          "--threshold", tolerance, *FRAME)
        assert rc == 1


def test_a_sub_pixel_move_fails_the_strict_offset_match(tmp_path, capsys):
    rng = np.random.default_rng(5)
    a_arr, b_arr, bound = smooth_pair(rng)
    a, b = save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr)
    assert run_diff(capsys, a, b, "--shift", "1", "--threshold", bound / 4 + 1, *FRAME)[0] == 0
    rc, data = diff_json(capsys, tmp_path, a, b, "--offset-match", "1", "--threshold", "0")
    assert rc == 1 and data["thresholds"]["shift_mode"] == "offset"


def test_shift_and_offset_match_exclude_each_other(tmp_path, capsys):
    a = save(tmp_path / "a.png", np.zeros((4, 4, 3), np.uint8))
    with pytest.raises(SystemExit) as exc:
        run_diff(capsys, a, a, "--shift", "1", "--offset-match", "1")
    assert exc.value.code == 2


# ---- damaged and animated PNGs --------------------------------------------------------------------


def chunks(data: bytes) -> list[tuple[int, bytes, int]]:
    """(offset, type, end) of each chunk."""
    pos, out = 8, []
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        out.append((pos, data[pos + 4:pos + 8], pos + 12 + length))
        pos += 12 + length
    return out


def good_png(tmp_path: Path) -> bytes:
    arr = np.random.default_rng(0).integers(0, 256, (9, 10, 4), dtype=np.uint8)
    return save(tmp_path / "good.png", arr).read_bytes()


def test_damaged_pngs_exit_2_naming_the_damage(tmp_path, capsys):
    data = good_png(tmp_path)
    good = tmp_path / "good.png"
    idat = next(c for c in chunks(data) if c[1] == b"IDAT")
    iend = next(c for c in chunks(data) if c[1] == b"IEND")
    crc = bytearray(data)
    crc[idat[2] - 1] ^= 0xFF  # the IDAT CRC itself: the pixels still decode
    cases = {"crc": (bytes(crc), "CRC mismatch in chunk IDAT"),
             "noiend": (data[:iend[0]], "no IEND chunk"),
             "trailing": (data + b"garbage", "7 bytes of trailing data after IEND"),
             "truncated": (data[:idat[2] - 20], "truncated PNG: chunk IDAT")}
    for name, (blob, message) in cases.items():
        bad = tmp_path / f"{name}.png"
        bad.write_bytes(blob)
        for pair in ((good, bad), (bad, good)):
            rc, out, err = run_diff(capsys, *pair)
            assert rc == 2 and err.startswith(f"error: {bad}: ") and message in err, (name, err)
            assert len(err.splitlines()) == 1 and out == ""


@SETTINGS
@given(position=st.integers(0, 10**6), flip=st.integers(1, 255))
def test_any_changed_byte_of_a_png_is_refused(tmp_path, capsys, position, flip):
    data = bytearray(good_png(tmp_path))
    position %= len(data)
    data[position] ^= flip
    bad = tmp_path / "bad.png"
    bad.write_bytes(bytes(data))
    rc, _, err = run_diff(capsys, tmp_path / "good.png", bad)
    assert rc == 2 and err.startswith(f"error: {bad}: "), (position, err)


def save_apng(path: Path, frames: list[np.ndarray]) -> Path:
    ims = [PILImage.fromarray(f) for f in frames]
    ims[0].save(path, save_all=True, append_images=ims[1:], duration=100)
    return path


def test_animated_pngs_are_compared_frame_by_frame(tmp_path, capsys):
    rng = np.random.default_rng(2)
    frames = [rng.integers(0, 256, (10, 12, 4), dtype=np.uint8) for _ in range(3)]
    frames = [np.dstack([f[..., :3], np.full((10, 12), 255, np.uint8)]) for f in frames]
    anim = save_apng(tmp_path / "anim.png", frames)
    first = save(tmp_path / "first.png", frames[0])
    assert run_diff(capsys, anim, save_apng(tmp_path / "same.png", frames))[0] == 0
    rc, data = diff_json(capsys, tmp_path, anim, first)
    assert rc == 1 and data["reason"] == "frames" and data["frames"] == {
        "a": 3, "b": 1, "compared": 0, "reported": 0, "bad_pixels": None}
    other = [f.copy() for f in frames]
    other[1][4, 5, 0] ^= 0x80
    other[1][6, 6, 2] ^= 0x10
    rc, data = diff_json(capsys, tmp_path, anim, save_apng(tmp_path / "other.png", other))
    assert rc == 1 and data["reason"] == "pixels" and data["bad_pixels"] == 2
    assert data["frames"]["reported"] == 1 and data["frames"]["bad_pixels"] == [0, 2, 0]
    rc, out, _ = run_diff(capsys, anim, tmp_path / "other.png")
    assert "frame 2 of 3" in out


@pytest.mark.parametrize("seed", fresh_seeds("animation-report", 4, 0, 2**32))
def test_an_animations_report_is_its_first_unequal_frame_or_its_worst(tmp_path, capsys, seed):
    """docs/diff.md, Animations: the statistics and report are the first unequal frame's, or when every frame
    is equal, the frame with the most bad pixels; the JSON gives every frame's bad pixels."""
    rng = np.random.default_rng(seed)
    count = int(rng.integers(3, 7))
    frames = [np.dstack([rng.integers(0, 256, (12, 14, 3), dtype=np.uint8), np.full((12, 14), 255, np.uint8)])
              for _ in range(count)]
    other = [f.copy() for f in frames]
    changed = [int(rng.integers(0, 2)) * int(rng.integers(1, 30)) for _ in range(count)]
    changed[int(rng.integers(1, count))] = int(rng.integers(1, 30))  # at least one unequal, not always the first
    for frame, n in zip(other, changed, strict=True):
        ys, xs = np.unravel_index(rng.choice(12 * 14, n, replace=False), (12, 14))
        frame[ys, xs, 0] ^= 0x80
    a, b = save_apng(tmp_path / "a.png", frames), save_apng(tmp_path / "b.png", other)
    rc, data = diff_json(capsys, tmp_path, a, b)
    first = next(i for i, n in enumerate(changed) if n)
    assert (rc, data["frames"]["bad_pixels"], data["frames"]["reported"]) == (1, changed, first)
    assert data["bad_pixels"] == changed[first]
    rc, data = diff_json(capsys, tmp_path, a, b, "--max-bad", "30")  # every frame equal: the worst is reported
    worst = changed.index(max(changed))
    assert (rc, data["frames"]["reported"], data["bad_pixels"]) == (0, worst, changed[worst])


def test_reason_says_size(tmp_path, capsys):
    a = save(tmp_path / "a.png", np.zeros((4, 5, 3), np.uint8))
    b = save(tmp_path / "b.png", np.zeros((5, 4, 3), np.uint8))
    rc, data = diff_json(capsys, tmp_path, a, b)
    assert rc == 1 and data["reason"] == "size" and not data["comparable"]
    rc, data = diff_json(capsys, tmp_path, a, a)
    assert rc == 0 and data["reason"] is None


# ---- reports: every spot findable ------------------------------------------------------------------


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(1, 60))
def test_every_bad_pixel_lies_in_exactly_one_listed_spot(tmp_path, capsys, seed, count):
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(30, 130)), int(rng.integers(30, 130))
    a_arr = np.full((h, w, 3), 90, np.uint8)
    b_arr = a_arr.copy()
    ys, xs = rng.integers(0, h, count), rng.integers(0, w, count)
    # Half the draws give two levels only, so spots of the same largest difference are ordered by their counts.
    levels = rng.choice([110, 130], count) if seed % 2 else rng.integers(100, 256, count)
    b_arr[ys, xs, rng.integers(0, 3, count)] = levels
    a, b = save(tmp_path / "a.png", a_arr), save(tmp_path / "b.png", b_arr)
    html = tmp_path / "r.html"
    _, data = diff_json(capsys, tmp_path, a, b, "--html", html)
    bad = np.abs(a_arr.astype(int) - b_arr).max(axis=2) > 0
    covered = np.zeros_like(bad, dtype=int)
    for s in data["spots"]:
        tile = bad[s["y"]:s["y"] + s["h"], s["x"]:s["x"] + s["w"]]
        assert s["bad_pixels"] == int(tile.sum()) > 0
        assert s["x"] % 24 == 0 and s["y"] % 24 == 0 and bad[s["worst"][1], s["worst"][0]]
        assert s["max_abs"] == float(np.abs(a_arr.astype(int) - b_arr)[tile.nonzero()[0] + s["y"],
                                                                         tile.nonzero()[1] + s["x"]].max())
        covered[s["y"]:s["y"] + s["h"], s["x"]:s["x"] + s["w"]] += 1
    assert (covered[bad] == 1).all() and sum(s["bad_pixels"] for s in data["spots"]) == data["bad_pixels"]
    # diff.md: worst first (largest difference, then most bad pixels, then top to bottom, left to right).
    order = [(-s["max_abs"], -s["bad_pixels"], s["y"], s["x"]) for s in data["spots"]]
    assert order == sorted(order)
    page = html.read_text()
    shown = min(len(data["spots"]), 24)
    assert page.count('class="crop"') == shown
    more = len(data["spots"]) - shown
    assert (f"and {more:,} more spots" in page) == (more > 0)
    for s in data["spots"][shown:]:  # each listed with its tile and count
        assert f'x {s["x"]}..{s["x"] + s["w"] - 1}, y {s["y"]}..{s["y"] + s["h"] - 1}</td><td class="num">' \
               f'{s["bad_pixels"]:,}' in page
    assert f'bad, threshold → 255 levels (log scale) ({data["bad_pixels"]:,} px)' in page
