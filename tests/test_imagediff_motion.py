"""`renderer diff --shift`: sub-pixel motion passes, a shading change of a few levels does not.

Synthetic pictures sampled at moved positions (unit), the net-change test on its own (unit), and
random smooth scenes rendered on lavapipe at two sub-pixel camera positions, and their first sphere
alone with its material changed by a few levels (fuzz, fresh seeds each run: the seed is in the failure
message): the move is never a net change, the material change always fails where the image's border does
not cut what it changed.
"""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from renderer.imagediff import bands, netchange
from renderer.imagediff.compare import DiffOptions, compare
from renderer.imagediff.io import image_from_array


def picture(fn, h=96, w=128, dx=0.0, dy=0.0) -> np.ndarray:
    """fn(x, y) -> levels, sampled at the pixel centres moved by (dx, dy), rounded to RGB8."""
    y, x = np.mgrid[0:h, 0:w].astype(np.float64) + 0.5
    v = np.clip(np.rint(fn(x + dx, y + dy)), 0, 255).astype(np.uint8)
    return np.dstack([v, v // 2 + 20, 255 - v])


def gaussian(sigma, cx=64.0, cy=48.0, peak=210.0, floor=40.0):
    return lambda x, y: floor + peak * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * sigma * sigma))


def verdict(a: np.ndarray, b: np.ndarray, shift=1, threshold=2.0):
    return compare(image_from_array(a), image_from_array(b), DiffOptions(threshold=threshold, shift=shift))


@pytest.mark.unit
@pytest.mark.parametrize("dx,dy", [(0.3, 0.0), (0.0, -0.3), (0.21, 0.21), (-0.45, 0.3)])
def test_a_smooth_gradient_and_a_highlight_moved_by_a_fraction_of_a_pixel_pass(dx, dy):
    def gradient(x, y):
        return 30 + 1.4 * x + 0.9 * y + 12 * np.sin(x / 9.0) * np.cos(y / 7.0)

    for fn in (gradient, gaussian(6.0)):
        a, b = picture(fn), picture(fn, dx=dx, dy=dy)
        assert (a != b).any()
        result = verdict(a, b)
        assert result.equal, (fn, dx, dy, result.bad_pixels)


@pytest.mark.unit
def test_a_highlight_made_5_percent_narrower_fails_though_each_pixel_lies_in_its_window_range():
    a, b = picture(gaussian(6.0)), picture(gaussian(6.0 * 0.95))
    result = verdict(a, b)
    assert not result.equal and result.bad_pixels > 0
    # The window range test alone passes it: what catches it is the net change (every flank pixel darker).
    c = bands.common(image_from_array(a), image_from_array(b))
    moved_off = netchange.unexplained(image_from_array(a), image_from_array(b), c, 1, 2.0)
    direct = np.abs(a.astype(int) - b.astype(int)).max(axis=2)
    assert result.bad_pixels == int((moved_off & (direct > 2)).sum())


@pytest.mark.unit
def test_a_vanished_dot_or_line_fails():
    a = picture(lambda x, y: 60 + 0.5 * x + 0 * y)
    for what in ("dot", "line"):
        b = a.copy()
        if what == "dot":
            b[40, 50] = (230, 230, 230)
        else:
            b[20:70, 90] = (230, 230, 230)
        for x, y in ((a, b), (b, a)):
            result = verdict(x, y)
            assert not result.equal and result.bad_pixels >= (1 if what == "dot" else 50), what


@pytest.mark.unit
def test_a_change_of_a_few_levels_over_a_moved_region_fails():
    fn = gaussian(10.0, peak=120.0)
    a = picture(fn)
    b = picture(fn, dx=0.3).astype(int)
    assert verdict(a, b.astype(np.uint8)).equal
    b[30:66, 40:88] += 5
    result = verdict(a, np.clip(b, 0, 255).astype(np.uint8))
    assert not result.equal and result.bad_pixels > 100


def shaded_disc(lx: float, radius=30.0, cx=64.0, cy=48.0, background=40.0):
    """A sphere seen from far away, lit from the eye's side (and from x by lx): its shading 20 + 200 (0.8 n_z
    + lx n_x) falls off as the square root of the distance to the limb, to 20, darker than the background."""
    def fn(x, y):
        r2 = ((x - cx) ** 2 + (y - cy) ** 2) / (radius * radius)
        nz = np.sqrt(np.clip(1 - r2, 0, 1))
        shade = 20 + 200 * np.clip(0.8 * nz + lx * (x - cx) / radius, 0, 1)
        return np.where(r2 < 1, shade, background)
    return fn


@pytest.mark.unit
@pytest.mark.parametrize("lx", [0.0, 0.5, -0.5])
@pytest.mark.parametrize("dx,dy", [(0.3, 0.0), (0.0, -0.3), (0.21, 0.21), (-0.45, 0.3)])
def test_a_sphere_whose_limb_is_darker_than_the_background_moved_by_a_fraction_of_a_pixel_passes(
        monkeypatch, lx, dx, dy):
    """The moved image samples the surface nearer its limb than any pixel of the other image, where the shading
    falls fastest: the pixel's own picture continued towards its neighbour holds it (docs/diff.md)."""
    from renderer.imagediff import shift

    a, b = picture(shaded_disc(lx)), picture(shaded_disc(lx), dx=dx, dy=dy)
    assert verdict(a, b).equal and verdict(b, a).equal
    if lx == 0.0:  # all round the limb: without the pixel's own continuation the limb pixels fail
        monkeypatch.setattr(shift, "_own_continued", lambda v, w_lo, w_hi, full: (v, v))
        assert not verdict(a, b).equal


@pytest.mark.unit
def test_a_dot_or_line_vanished_on_the_images_border_still_fails():
    a = picture(lambda x, y: 60 + 0.5 * x + 0.3 * y)
    h, w, _ = a.shape
    for what, where in (("dot", (h - 1, 50)), ("dot", (0, 0)), ("dot", (h - 2, w - 1)), ("line", None)):
        b = a.copy()
        if where is None:
            b[-1, 20:70] = (230, 230, 230)
        else:
            b[where] = (230, 230, 230)
        for x, y in ((a, b), (b, a)):
            result = verdict(x, y)
            assert not result.equal and result.bad_pixels >= (1 if what == "dot" else 50), (what, where)


@pytest.mark.unit
@pytest.mark.parametrize("n", [1, 2])
def test_an_image_that_holds_exactly_one_tile_gets_the_net_change_test(n):
    """A highlight 5% narrower, centred in an image of TILE + 2N pixels a side (one whole tile inside the
    margin): its tile is flagged; one pixel smaller, no tile fits and none is."""
    for size, flagged in ((netchange.TILE + 2 * n, netchange.TILE ** 2), (netchange.TILE + 2 * n - 1, 0)):
        a, b = (image_from_array(picture(gaussian(s, cx=size / 2, cy=size / 2), size, size)) for s in (6.0, 5.7))
        assert int(netchange.unexplained(a, b, bands.common(a, b), n, 2.0).sum()) == flagged, size


@pytest.mark.unit
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 3))
def test_the_range_map_in_bands_of_rows_is_the_map_of_the_whole_image(seed, n):
    """Bands carry enough rows of halo (the window's n and the second differences' one more) that the map
    is the whole image's at every pixel, band borders included."""
    from renderer.imagediff import shift

    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(20, 60)), int(rng.integers(8, 30))
    a = np.clip(rng.normal(0, 1, (h, w, 3)).cumsum(axis=0).cumsum(axis=1) * 3 + 128, 0, 255).astype(np.uint8)
    b = a.copy()
    moved = rng.random((h, w)) < 0.3
    b[moved] = np.clip(b[moved].astype(int) + rng.integers(-40, 41, (int(moved.sum()), 3)), 0, 255)
    pa, pb = image_from_array(a), image_from_array(b)
    c = bands.common(pa, pb)
    whole = shift.shifted_map(pa, pb, c, n)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(bands, "BAND_SAMPLES", 1)  # the fewest rows a band may have: 4 halos + 1
        assert len(shift.band_starts(pa, c, n, "range")) > 1
        assert np.array_equal(shift.shifted_map(pa, pb, c, n), whole)


@pytest.mark.unit
@pytest.mark.parametrize("cx,cy", [(30, 92), (92, 30)])
def test_a_narrower_highlight_by_the_far_end_of_the_image_is_flagged_by_the_tiles_flush_with_it(cx, cy):
    """A 100-pixel image: the 32 and 64 pixel grids end short of its bottom and right ends, so only the tiles
    flush with those ends hold a highlight 8 pixels from them whole; one of them flags it narrowed by 3%."""
    a, b = (image_from_array(picture(gaussian(s, cx=cx, cy=cy), 100, 100)) for s in (4.0, 3.88))
    flagged = netchange.unexplained(a, b, bands.common(a, b), 1, 2.0)
    assert flagged[cy, cx] and not flagged.all()


@pytest.mark.unit
@pytest.mark.parametrize("threshold", [0.0, 2.0, 5.0])
def test_the_net_changes_noise_is_a_uniform_rounding_per_stored_sample_and_a_uniform_threshold(
        monkeypatch, threshold):
    """docs/diff.md: the rounding term per pixel is (s_A^2 + s_B^2)/12 + t^2/3 (uniform within +-s/2 for
    each stored sample, +-t for the threshold), s one stored level in the common unit: 1 for 8-bit against
    8-bit, 257 and 1 for 8-bit against 16-bit, 0 for floats."""
    seen = []
    monkeypatch.setattr(netchange, "_channel", lambda xs, ys, n, per_pixel, blocked, out: seen.append(per_pixel))
    rng = np.random.default_rng(1)
    eight = rng.integers(0, 256, (40, 40, 3)).astype(np.uint8)
    pairs = {(1, 1): (eight, eight[::-1]), (257, 1): (eight, eight.astype(np.uint16) * 257 + 3),
             (0, 0): (eight / 255.0, eight[::-1] / 255.0)}
    for (s_a, s_b), (x, y) in pairs.items():
        a, b = image_from_array(x), image_from_array(y)
        seen.clear()
        netchange.unexplained(a, b, bands.common(a, b), 1, threshold)
        assert seen and all(v == pytest.approx((s_a ** 2 + s_b ** 2) / 12 + threshold ** 2 / 3) for v in seen)


def net_change_by_brute_force(a: np.ndarray, b: np.ndarray, n: int, t: float) -> np.ndarray:
    """docs/diff.md's net-change rule, tile by tile and pixel by pixel with plain slicing and loops."""
    h, w, _ = a.shape
    a, b = a.astype(np.int64), b.astype(np.int64)
    sizes, size = [], 32
    while size < min(h, w) - 2 * n:
        sizes.append(size)
        size *= 2
    sizes.append(min(h, w) - 2 * n)

    def isolated(img, y, x):
        near = [img[j, i] for j in range(y - 1, y + 2) for i in range(x - 1, x + 2)
                if (j, i) != (y, x) and 0 <= j < h and 0 <= i < w]
        return max(min(near) - img[y, x], img[y, x] - max(near), 0)

    def slope(img, y, x):
        total = 0.0
        for dy, dx, size_ in ((1, 0, h), (0, 1, w)):
            k = y if dy else x
            ahead = img[y + dy, x + dx] if k + 1 < size_ else img[y, x]
            behind = img[y - dy, x - dx] if k > 0 else img[y, x]
            total += abs(ahead - behind) / (2.0 if 0 < k < size_ - 1 else 1.0)
        return total

    def curvature(moved, m):
        # An eighth of the largest second difference along each axis of the m x m moved sums (dy slower).
        grid = [[float(moved[j * m + i]) for i in range(m)] for j in range(m)]
        along_x = max(abs(row[i + 2] - 2 * row[i + 1] + row[i]) for row in grid for i in range(m - 2))
        along_y = max(abs(grid[j + 2][i] - 2 * grid[j + 1][i] + grid[j][i]) for i in range(m) for j in range(m - 2))
        return (along_x + along_y) / 8.0

    out = np.zeros((h, w), bool)
    for ch in range(3):
        p, q = a[..., ch], b[..., ch]
        allowance = np.zeros((h, w))
        for y in range(h):
            for x in range(w):
                allowance[y, x] = (isolated(p, y, x) + isolated(q, y, x)
                                   + max(abs(q[y, x] - p[y, x]) - n * slope(p, y, x), 0)
                                   + max(abs(q[y, x] - p[y, x]) - n * slope(q, y, x), 0))
        change = (q - p).astype(np.float64)

        def gradient(img):  # twice the central differences, 2 (v1 - v0) on the border
            gy, gx = np.zeros((h, w)), np.zeros((h, w))
            for y in range(h):
                for x in range(w):
                    gx[y, x] = (img[y, min(x + 1, w - 1)] - img[y, max(x - 1, 0)]) * (1 if 0 < x < w - 1 else 2)
                    gy[y, x] = (img[min(y + 1, h - 1), x] - img[max(y - 1, 0), x]) * (1 if 0 < y < h - 1 else 2)
            return gx, gy
        (gxp, gyp), (gxq, gyq) = gradient(p), gradient(q)
        gx, gy = gxp + gxq, gyp + gyq
        tiles = set()  # (top, left, height, width)
        for size in sizes:
            # Grids at offsets 0 and size/2 along each axis, and the tiles flush with the far ends.
            rows = [ty for y0 in {n, n + size // 2} for ty in range(y0, h - n - size + 1, size)]
            cols = [tx for x0 in {n, n + size // 2} for tx in range(x0, w - n - size + 1, size)]
            tiles |= {(ty, tx, size, size) for y0 in {n, n + size // 2} for x0 in {n, n + size // 2}
                      for ty in range(y0, h - n - size + 1, size) for tx in range(x0, w - n - size + 1, size)}
            tiles |= {(ty, w - n - size, size, size) for ty in rows} | {(h - n - size, tx, size, size) for tx in cols}
            tiles.add((h - n - size, w - n - size, size, size))
        tiles.add((n, n, h - 2 * n, w - 2 * n))  # the whole image less the margin
        for ty, tx, th, tw in sorted(tiles):
            def total(img, dy=0, dx=0, ty=ty, tx=tx, th=th, tw=tw):
                return img[ty + dy:ty + dy + th, tx + dx:tx + dx + tw].sum()

            moved_p = [total(p, dy, dx) for dy in range(-n, n + 1) for dx in range(-n, n + 1)]
            moved_q = [total(q, dy, dx) for dy in range(-n, n + 1) for dx in range(-n, n + 1)]
            bend_p, bend_q = curvature(moved_p, 2 * n + 1), curvature(moved_q, 2 * n + 1)
            outside = max(min(moved_p) - bend_p - total(q), total(q) - max(moved_p) - bend_p,
                          min(moved_q) - bend_q - total(p), total(p) - max(moved_q) - bend_q, 0)
            # The lattice term: what the best single first-order move leaves of the changes, by lstsq.
            box = np.s_[ty:ty + th, tx:tx + tw]
            g = np.stack([gx[box].ravel(), gy[box].ravel()], axis=1)
            d = np.linalg.lstsq(g, change[box].ravel(), rcond=None)[0]
            left = float(((change[box].ravel() - g @ d) ** 2).sum())
            noise = 6 * math.sqrt(th * tw * (1 / 6 + t * t / 3) + left)
            if outside > noise + allowance[ty:ty + th, tx:tx + tw].sum():
                out[ty:ty + th, tx:tx + tw] = True
    return out


@pytest.mark.unit
@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 2), threshold=st.sampled_from([0.0, 2.0, 5.0]),
       band_samples=st.sampled_from([1 << 20, 100, 250]), sixteen=st.booleans())
def test_net_change_is_the_documented_tile_rule(seed, n, threshold, band_samples, sixteen):
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(36, 72)), int(rng.integers(36, 72))
    cx, cy, sigma = rng.uniform(10, w - 10), rng.uniform(10, h - 10), rng.uniform(3, 9)
    a = picture(gaussian(sigma, cx, cy), h, w)
    b = picture(gaussian(sigma * rng.uniform(0.85, 1.0), cx, cy), h, w, *rng.uniform(-0.5, 0.5, 2))
    b = b.astype(int)
    b[int(rng.integers(0, h // 2)):, :int(rng.integers(w // 2, w))] += int(rng.integers(-6, 7))  # a shade
    noisy = rng.random((h, w)) < 0.003  # and a few dots
    b[noisy] = rng.integers(0, 256, (int(noisy.sum()), 3))
    b = np.clip(b, 0, 255).astype(np.uint8)
    if sixteen:  # 16-bit samples (the int32 allowances), with low bits of their own
        a, b = (v.astype(np.uint16) * np.uint16(257) + rng.integers(0, 100, v.shape).astype(np.uint16)
                for v in (a, b))
    ia, ib = image_from_array(a), image_from_array(b)
    old, bands.BAND_SAMPLES = bands.BAND_SAMPLES, band_samples  # one band, or one to four rows a band
    try:
        got = netchange.unexplained(ia, ib, bands.common(ia, ib), n, threshold)
    finally:
        bands.BAND_SAMPLES = old
    assert (got == net_change_by_brute_force(a, b, n, threshold)).all()


# ---- rendered: random smooth scenes --------------------------------------------------------------

def smooth_scene(rng: random.Random) -> tuple[str, dict]:
    """TOML of a few smooth-shaded spheres under one directional light, and the camera it uses."""
    eye = [rng.uniform(-1.5, 1.5), rng.uniform(-1.0, 1.5), rng.uniform(5.5, 7.5)]
    camera = {"eye": eye, "target": [0.0, 0.0, 0.0], "fov_y": rng.uniform(28, 40)}
    lines = ["[output]", "width = 160", "height = 120", f"samples = {rng.choice((1, 4))}",
             "background = [0.05, 0.05, 0.08, 1.0]", "[camera]", 'projection = "perspective"',
             f"eye = {eye}", "target = [0.0, 0.0, 0.0]", f"fov_y = {camera['fov_y']}", "near = 0.5", "far = 30",
             "[[lights]]", 'type = "directional"',
             f"direction = {[rng.uniform(-0.8, 0.8), rng.uniform(-0.8, 0.2), -1.0]}"]
    for k in range(rng.randint(1, 3)):
        lines += ["[[materials]]", f'name = "m{k}"',
                  f"diffuse = {[round(rng.uniform(0.3, 0.9), 3) for _ in range(3)]}",
                  f"specular = {[round(rng.uniform(0.2, 0.8), 3)] * 3}", f"shininess = {rng.choice((16, 32, 64))}",
                  "[[objects]]", 'mesh = "sphere"', f"radius = {rng.uniform(0.6, 1.1):.3f}", "subdivisions = 48",
                  f'material = "m{k}"', f'shading = "{rng.choice(("phong", "blinn"))}"',
                  f"transform = [{{translate = [{-1.6 + 1.6 * k + rng.uniform(-0.2, 0.2):.3f}, "
                  f"{rng.uniform(-0.4, 0.4):.3f}, {rng.uniform(-0.5, 0.5):.3f}]}}]"]
    return "\n".join(lines) + "\n", camera


def moved_camera(camera: dict, pixels: float, angle: float, height: int) -> dict:
    """Eye and target moved together by `pixels` at the target's depth, in direction `angle` of the view."""
    eye, target = np.array(camera["eye"]), np.array(camera["target"])
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    view = 2 * np.linalg.norm(target - eye) * math.tan(math.radians(camera["fov_y"]) / 2)
    offset = (math.cos(angle) * right + math.sin(angle) * up) * pixels * view / height
    return {"camera.eye": (eye + offset).tolist(), "camera.target": (target + offset).tolist()}


def cut_by_border(a, b) -> bool:
    """Whether what differs between a and b comes within N + 1 = 2 pixels of the image's border."""
    touched = np.not_equal(a.data, b.data).any(axis=2)
    return bool(touched[:2].any() or touched[-2:].any() or touched[:, :2].any() or touched[:, -2:].any())


def _rounds(vulkan, tmp_path, seed):
    """(moved pair, material-changed pair, the move) for two random smooth scenes of `seed`: the material is
    changed on the scene's first sphere alone."""
    from renderer.scene import load_scene

    rng = random.Random(seed)
    for round_ in range(2):
        text, camera = smooth_scene(rng)
        path, alone = tmp_path / f"scene{round_}.toml", tmp_path / f"alone{round_}.toml"
        path.write_text(text)
        # The first sphere by itself (the scene up to the second material): the material change's scene.
        alone.write_text("[[materials]]".join(text.split("[[materials]]")[:2]))

        def render(overrides, path=path):
            return image_from_array(np.asarray(vulkan.render(load_scene(path, overrides)).image))

        base = render({})
        pixels, angle = rng.uniform(0.15, 0.45), rng.uniform(0, 2 * math.pi)
        moved = render(moved_camera(camera, pixels, angle, 120))
        # A few levels: the sphere's diffuse 4% darker (about 4 to 9 levels on its lit side).
        diffuse = [float(v) for v in text.split("diffuse = [", 1)[1].split("]", 1)[0].split(",")]
        changed = render({"materials.0.diffuse": [round(v * 0.96, 4) for v in diffuse]}, alone)
        yield ((base, moved), (render({}, alone), changed),
               f"seed {seed}, round {round_}, {pixels:.2f} px at {angle:.2f} rad")


@pytest.mark.fuzz
@pytest.mark.parametrize("seed", [1959386986, 2072509704, 2115306064, 2262019622, None],
                         ids=["a-tile-sum-peaking-between-whole-pixels", "a-sphere-whole-in-a-tile",
                              "a-sphere-whole-in-a-large-tile", "a-sphere-cut-by-the-border", "fresh"])
def test_random_smooth_scenes_a_sub_pixel_move_is_never_a_net_change_and_a_material_change_fails(
        tmp_path, vulkan, seed):
    """Fresh seeds, and ones that found the rule wrong: a tile whose sum peaks between whole-pixel moves (a lit
    sphere's tile, every whole-pixel move of it darker, the 0.28 px move brighter by 329 levels); spheres
    whole in a 64 and a 118 pixel tile, every whole-pixel move giving the same sum and the sub-pixel move
    not (the lattice term). The material change is made to the first sphere alone in view and judged where
    what it changed stays clear of the image's border (docs/diff.md: a change to an object the border cuts,
    or that other objects crowd in every tile holding it, can pass: a move carries as much across the
    tiles' borders); seed 2262019622's first round is a sphere cut by the left border, its highlight on it."""
    seed = random.SystemRandom().randrange(2**32) if seed is None else seed
    for (a, b), (a2, changed), what in _rounds(vulkan, tmp_path, seed):
        c = bands.common(a, b)
        assert compare(a, b, DiffOptions(threshold=2)).bad_pixels > 0, f"{what}: the move changed nothing"
        assert not netchange.unexplained(a, b, c, 1, 2.0).any(), what
        if cut_by_border(a2, changed):
            continue  # a move may carry the change across the border
        result = compare(a2, changed, DiffOptions(threshold=2, shift=1))
        assert not result.equal, f"{what}: the material change passed"


@pytest.mark.unit
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), sixteen=st.booleans())
def test_the_continued_slope_by_slices_equals_the_gathered_one_at_every_pixel(seed, sixteen):
    from renderer.imagediff import shift

    rng = np.random.default_rng(seed)
    h, w = (int(k) for k in rng.integers(1, 24, 2))
    full = 65025 if sixteen else 255
    p = rng.integers(0, full + 1, (h, w)).astype(np.uint16 if sixteen else np.uint8)
    ry, rx = np.nonzero(np.ones((h, w), bool))
    lo, hi = shift._extrapolated(p, ry, rx, full)
    dense_lo, dense_hi = shift._extrapolated_dense(p, full)
    assert np.array_equal(lo, dense_lo[ry, rx]) and np.array_equal(hi, dense_hi[ry, rx]), (h, w)


@pytest.mark.unit
@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 3), cut=st.sampled_from([0, 2, 5]))
def test_the_range_map_on_the_changed_columns_is_the_map_on_whole_bands(seed, n, cut):
    from renderer.imagediff import shift

    rng = np.random.default_rng(seed)
    h, w = (int(k) for k in rng.integers(8, 48, 2))
    a = rng.integers(0, 256, (h, w, 3)).astype(np.uint8)
    b = a.copy()
    for _ in range(int(rng.integers(0, 4))):  # a few changed rectangles, anywhere, of any size
        y0, x0 = int(rng.integers(0, h)), int(rng.integers(0, w))
        y1, x1 = y0 + int(rng.integers(1, 8)), x0 + int(rng.integers(1, 8))
        b[y0:y1, x0:x1] = rng.integers(0, 256, b[y0:y1, x0:x1].shape)
    ia, ib = image_from_array(a), image_from_array(b)
    c = bands.common(ia, ib)
    old = bands.BAND_SAMPLES
    try:
        bands.BAND_SAMPLES = int(rng.choice([1 << 20, 8 * w * 3, 8 * w * 9]))  # one band or several
        got = shift.shifted_map(ia, ib, c, n, "range", cut)
        whole = shift._changed_columns
        shift._changed_columns = lambda pa, pb, width, margin: (0, width)
        try:
            want = shift.shifted_map(ia, ib, c, n, "range", cut)
        finally:
            shift._changed_columns = whole
    finally:
        bands.BAND_SAMPLES = old
    assert np.array_equal(got, want), seed


@pytest.mark.unit
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 3), sixteen=st.booleans())
def test_the_curvature_allowance_is_the_largest_second_differences_in_the_window(seed, n, sixteen):
    from renderer.imagediff import shift

    rng = np.random.default_rng(seed)
    h, w = (int(k) for k in rng.integers(1, 20, 2))
    full = 65025 if sixteen else 255
    p = rng.integers(0, full + 1, (h, w)).astype(np.uint16 if sixteen else np.uint8)
    q = p.astype(np.int64)
    d2x, d2y = np.zeros((h, w), np.int64), np.zeros((h, w), np.int64)  # 0 on the plane's border
    for y in range(h):
        for x in range(w):
            if 0 < x < w - 1:
                d2x[y, x] = abs(q[y, x - 1] - 2 * q[y, x] + q[y, x + 1])
            if 0 < y < h - 1:
                d2y[y, x] = abs(q[y - 1, x] - 2 * q[y, x] + q[y + 1, x])
    want = np.array([[d2x[max(0, y - n):y + n + 1, max(0, x - n):x + n + 1].max()
                      + d2y[max(0, y - n):y + n + 1, max(0, x - n):x + n + 1].max() for x in range(w)]
                     for y in range(h)])
    got = shift._curvature8(p, n, np.dtype(np.uint32 if sixteen else np.uint16))
    assert np.array_equal(got, want), (h, w)


@pytest.mark.analytic
@pytest.mark.parametrize("value, beyond", [(8.5, 0.0), (8.0, 0.0), (7.0, 1.0), (11.0, 0.0), (19.5, 0.0),
                                           (20.0, 0.0), (21.0, 1.0)])
def test_the_curvature_widens_both_ends_of_a_tiles_interval(value, beyond):
    """diff.md: the interval [min, max] of a tile's sums at whole-pixel moves "is widened by allowances worked
    out for the tile: *curvature*, at each end an eighth of the largest second difference of those sums along
    x plus that along y". Sums 10 + 8 dx² over the 3 x 3 moves: min 10, max 18, second difference 16 along x
    and 0 along y, so the tile's interval is [10 - 2, 18 + 2]; a value is beyond it by its distance outside."""
    moves = np.array([[10.0 + 8 * dx * dx] for dy in (-1, 0, 1) for dx in (-1, 0, 1)])  # (9 moves, 1 tile)
    got = netchange._beyond(np.array([value]), moves, 3)
    assert got.tolist() == [beyond]


@pytest.mark.parity
def test_the_random_motion_benchmark_counts_every_scene_it_judges(monkeypatch, capsys):
    """benchmarks/diff_motion.py (docs/diff.md's random-scene figures) on the smallest budget: one seed, its two
    scenes, each move and each material change counted once, the passes and bad pixels among them."""
    import importlib.util
    import json
    import sys

    from tests.conftest import ROOT

    spec = importlib.util.spec_from_file_location("diff_motion", ROOT / "benchmarks" / "diff_motion.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    monkeypatch.setattr(sys, "argv", ["diff_motion.py", "0.001"])
    assert bench.main() == 0
    counts = json.loads(capsys.readouterr().out)
    moves = {s: counts.get(f"{s} moves", 0) for s in ("1x", "4x")}
    assert sum(moves.values()) == 2
    for s, judged in moves.items():
        assert counts.get(f"{s} moves passed", 0) <= judged
        assert counts.get(f"{s} moves flagged by the net change", 0) <= judged
        failed = judged - counts.get(f"{s} moves passed", 0)
        bad = sum(counts.get(f"{s} bad pixels {k}", 0) for k in ("on the border", "on silhouettes", "inside"))
        assert bad == 0 or failed > 0  # bad pixels are counted in failed moves (one may fail on the net change alone)
    for kind in ("crowded", "alone"):
        judged = sum(counts.get(f"material change, {kind}, {w}", 0) for w in ("clear of the border",
                                                                                 "cut by the border"))
        assert judged == 2
        assert all(counts.get(f"material change, {kind}, {w}, passed", 0) <= counts.get(
            f"material change, {kind}, {w}", 0) for w in ("clear of the border", "cut by the border"))
