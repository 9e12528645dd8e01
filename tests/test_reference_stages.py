"""Analytic tests of the reference stages: each worked out on paper, no GPU needed."""

from __future__ import annotations

import numpy as np
import pytest

from reference import (
    clip,
    depth,
    interpolate,
    output,
    rasterize,
    render,
    render_stages,
    resolve,
    shaders,
    viewport,
)
from renderer.errors import InputError
from renderer.scene import parse_scene

pytestmark = pytest.mark.analytic  # the test tier (tests/conftest.py: every test has one)

W = H = 16


def _tri(*v):
    return np.asarray([v], np.float32)


def test_clip_straddles_each_plane():
    # One vertex outside each plane in turn: the triangle becomes a quad (4 vertices -> 2 fan triangles).
    inside = np.array([[0.0, 0.0, 0.5, 1.0], [0.5, 0.0, 0.5, 1.0], [0.0, 0.5, 0.5, 1.0]], np.float32)
    for plane, (axis, value) in enumerate([(0, 2.0), (0, -2.0), (1, 2.0), (1, -2.0), (2, -0.5), (2, 2.0)]):
        tri = inside.copy()
        tri[0, axis] = value
        out = clip.triangles(tri[None], np.zeros((1, 3, 0), np.float32))
        assert len(out.clip) == 2, plane
        assert np.all(out.piece == [0, 1]) and np.all(out.source == 0)
        c = out.clip.reshape(-1, 4)
        d = clip.plane_distance(c, plane)
        assert np.all(d >= -1e-6), plane  # every output vertex inside the plane
        assert np.any(np.abs(d) < 1e-6), plane  # new vertices lie on it


def test_clip_new_vertex_position_and_varyings():
    # x runs from 0 to 2 along edge v0 -> v1 with w = 1: the x = w plane cuts it at t = 1/2.
    tri = np.array([[[0, 0, 0.5, 1], [2, 0, 0.5, 1], [0, 0.5, 0.5, 1]]], np.float32)
    var = np.array([[[0.0], [1.0], [0.0]]], np.float32)
    out = clip.triangles(tri, var)
    verts = {tuple(v[:2]): a[0] for v, a in zip(out.clip.reshape(-1, 4), out.varyings.reshape(-1, 1), strict=True)}
    assert verts[(1.0, 0.0)] == pytest.approx(0.5)
    assert (1.0, 0.25) in verts  # the cut of edge v1 -> v2 (x = 2 - 4y hits x = 1 at y = 1/4)


def test_vertex_on_plane_is_not_clipped():
    tri = np.array([[[1, 0, 0.5, 1], [0, 1, 0, 1], [-1, -1, 1, 1]]], np.float32)  # x = w, z = 0, z = w
    out = clip.triangles(tri, np.zeros((1, 3, 0), np.float32))
    assert out.stats["clipped"] == 0 and len(out.clip) == 1
    assert np.array_equal(out.clip[0], tri[0])


def test_triangle_behind_the_eye_is_dropped_and_nan_discards():
    behind = np.array([[[0, 0, -1, -1], [1, 0, -1, -1], [0, 1, -1, -1]]], np.float32)
    assert len(clip.triangles(behind, np.zeros((1, 3, 0), np.float32)).clip) == 0
    nan = np.array([[[np.nan, 0, 0.5, 1], [3, 0, 0.5, 1], [0, 1, 0.5, 1]]], np.float32)
    assert len(clip.triangles(nan, np.zeros((1, 3, 0), np.float32)).clip) == 0


def test_triangle_partly_behind_the_eye_is_clipped_at_near():
    tri = np.array([[[0, 0, 0.5, 1], [0.5, 0, 0.5, 1], [0, 0.5, -2, -1]]], np.float32)
    out = clip.triangles(tri, np.zeros((1, 3, 0), np.float32))
    assert len(out.clip) == 2
    assert np.all(out.clip[..., 2] >= 0) and np.all(out.clip[..., 3] > 0)


def _coverage(window, samples=1, cull="none"):
    e = rasterize.setup_triangles(np.asarray(window, np.float32), cull, samples)
    f = rasterize.cover(e, (0, 0, W, H), samples)
    return e, f


def _win(xy):
    xy = np.asarray(xy, np.float32)
    return np.concatenate([xy, np.full(xy.shape[:-1] + (2,), 0.5, np.float32)], axis=-1)


@pytest.mark.parametrize("shift", [0.0, 1 / 256, -1 / 256])
def test_fill_rule_shared_edges_cover_exactly_once(shift):
    # A 2x2 grid of squares, each split on a diagonal, corners at pixel centers (x.5) moved by `shift`:
    # edges run exactly through pixel centers; every center inside the union is covered exactly once.
    pts = np.array([2.5, 7.5, 12.5], np.float32) + np.float32(shift)
    tris = []
    for i in range(2):
        for j in range(2):
            a, b = (pts[i], pts[j]), (pts[i + 1], pts[j])
            c, d = (pts[i + 1], pts[j + 1]), (pts[i], pts[j + 1])
            tris += [[a, b, c], [a, c, d]] if (i + j) % 2 else [[a, b, d], [b, c, d]]
    _, f = _coverage(_win(tris))
    counts = np.zeros((H, W), int)
    np.add.at(counts, (f.y, f.x), 1)
    assert counts.max() == 1  # no pixel twice
    lo, hi = pts[0], pts[2]
    cx = np.arange(W) + 0.5
    inside = ((cx[None, :] > lo) | (cx[None, :] == lo)) & (cx[None, :] < hi)
    inside = inside & (((cx[:, None] > lo) | (cx[:, None] == lo)) & (cx[:, None] < hi))
    assert np.array_equal(counts == 1, inside)  # no hole; top/left boundary in, bottom/right out


def test_top_left_rule_single_square():
    # Square [2.5, 5.5]^2 in two triangles: centers on the left/top edges are in, right/bottom out.
    sq = [[(2.5, 2.5), (5.5, 2.5), (5.5, 5.5)], [(2.5, 2.5), (5.5, 5.5), (2.5, 5.5)]]
    _, f = _coverage(_win(sq))
    assert sorted(set(f.x.tolist())) == [2, 3, 4] and sorted(set(f.y.tolist())) == [2, 3, 4]
    assert len(f.x) == 9


def test_snapping_round_half_even():
    # x_f - 0.5 = k + 1/512: half a sub-pixel, rounds to even sub-pixel.
    v = np.array([0.5 + 1 / 512, 0.5 + 3 / 512], np.float32)
    assert rasterize.snap(v).tolist() == [0, 2]


def test_zero_area_and_culling():
    ccw = [(2.0, 2.0), (2.0, 10.0), (10.0, 2.0)]  # y down: (2,2) -> (2,10) -> (10,2) is counter-clockwise
    e, _ = _coverage(_win([ccw]), cull="back")
    assert len(e.a) == 1 and e.area2[0] > 0
    assert len(_coverage(_win([ccw]), cull="front")[0].a) == 0
    assert len(_coverage(_win([[(1, 1), (5, 5), (9, 9)]]))[0].a) == 0


def test_msaa_sample_counts():
    # Right half-plane x >= 8 (a big triangle): samples left of x = 8 are out; the column at x = 7.5 center...
    tri = _win([[(8.0, -40.0), (8.0, 40.0), (60.0, 0.0)]])
    _, f = _coverage(tri, samples=4)
    m = {int(x): bin(int(k)).count("1") for x, k in zip(f.x, f.mask, strict=True) if f.y[0] == f.y[0]}
    assert m[8] == 4 and 7 not in m


def test_perspective_correct_interpolation_closed_form():
    # A triangle with w = 1 and w = 3 at its ends: a linear in 1/w-space, known closed form.
    window = np.array([[[0.0, 0.0, 0.2, 1.0], [16.0, 0.0, 0.8, 1 / 3], [0.0, 16.0, 0.2, 1.0]]], np.float32)
    attr = np.array([[[0.0], [1.0], [0.0]]], np.float32)
    planes = interpolate.setup_triangles(window, attr, np.zeros(1, bool))
    x = np.arange(0, 8)
    v = interpolate.at_centers(planes, np.zeros(len(x), int), x, np.zeros(len(x), int))[:, 0]
    s = (x + 0.5) / 16  # screen-space fraction towards v1 along y = 0.5 (v2's weight is 1/32 there)
    b1, b0 = s, 1 - s - 0.5 / 16
    expected = (b1 * 1 / 3) / (b0 * 1 + b1 * 1 / 3 + (0.5 / 16) * 1)
    assert np.allclose(v, expected, rtol=1e-5)
    z = interpolate.at_samples(planes, np.zeros(len(x), int), x, np.zeros(len(x), int), 1)[:, 0]
    assert np.allclose(z, 0.2 + 0.6 * s, atol=1e-6)  # depth: linear in screen space


def test_depth_matches_inverse_z_theory():
    # Perspective depth z_f = f/(f-n) (1 - n/d) for view distance d: a plane at d = 2 everywhere.
    scene = parse_scene("""
[output]
width = 8
height = 8
[camera]
projection = "perspective"
eye = [0.0, 0.0, 0.0]
target = [0.0, 0.0, -1.0]
fov_y = 90.0
near = 1.0
far = 10.0
[[objects]]
vertices = [[-10.0, -10.0, -2.0], [10.0, -10.0, -2.0], [0.0, 10.0, -2.0]]
shading = "unlit"
""")
    st = render_stages(scene)
    n, f, d = 1.0, 10.0, 2.0
    assert np.allclose(st.depth[st.coverage >= 0], f / (f - n) * (1 - n / d), atol=1e-6)


def test_output_conversion_and_resolve():
    c = np.array([[0.5 / 255, 1.5 / 255, -1.0, 2.0]], np.float32)
    assert output.encode(c, "rgba8").tolist() == [[0, 2, 0, 255]]
    assert output.encode(np.array([[0.3, 0, 0, 1]], np.float32), "rgba16f").view(np.uint16)[0, 0] == 0x34CC
    s = np.array([[[0, 0, 0, 0], [255, 255, 255, 255], [0, 0, 0, 0], [255, 255, 255, 255]]], np.uint8)
    assert resolve.average(s, "rgba8").tolist() == [[128, 128, 128, 128]]


def test_depth_resolution_first_of_the_nearest_wins():
    sample = np.array([0, 0, 0, 1])
    z = np.array([0.5, 0.3, 0.3, 1.0], np.float32)
    order = np.array([0, 1, 2, 3])
    win = depth.winners(sample, z, order, np.ones(2, np.float32))
    assert win.tolist() == [1]  # equal depth later fails LESS; depth 1.0 fails against the clear
    assert depth.winners(sample, z, order, None).tolist() == [2, 3]


def test_shade_analytic():
    # Unit normal facing a directional light head on, kd = 0.5: L = ambient + 0.5.
    scene = parse_scene("""
[output]
width = 4
height = 4
[camera]
projection = "perspective"
eye = [0.0, 0.0, 3.0]
target = [0.0, 0.0, 0.0]
near = 0.1
far = 10.0
fov_y = 45.0
[[lights]]
type = "directional"
direction = [0.0, 0.0, -1.0]
[[materials]]
name = "m"
ambient = [0.1, 0.1, 0.1]
diffuse = [0.5, 0.5, 0.5]
[[objects]]
mesh = "plane"
material = "m"
""")
    u = shaders.Uniforms.of(scene, scene.objects[0])
    rgb = shaders.shade(u, np.zeros((1, 3), np.float32), np.array([[0, 0, 1]], np.float32), 1, False, False)
    assert np.allclose(rgb, 0.6)
    assert shaders.specular_power(np.array([0.0], np.float32), 0.0)[0] == 1.0  # pow(0, 0) guard


def test_bad_input_raises():
    scene = parse_scene("[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = \"screen\"\n")
    with pytest.raises(InputError):
        render(scene, precision="fp16")
    assert render(scene).shape == (4, 4, 4)
    huge = np.array([[[1e30, 0, 0.5, 1]] * 3], np.float32)
    with pytest.raises(InputError):
        rasterize.setup_triangles(huge, "none", 1)


def _brute_cover(edges, region, samples):
    """Every pixel of the region, every sample, every edge: the definition `cover` must reproduce."""
    x0, y0, x1, y1 = region
    px, py = np.meshgrid(np.arange(x0, x1), np.arange(y0, y1))
    out = set()
    for p in range(len(edges.a)):
        mask = np.zeros(px.shape, np.int64)
        for s, (ox, oy) in enumerate(rasterize.sample_offsets(samples)):
            e = (edges.a[p][:, None, None] * (px * rasterize.ONE + ox) + edges.b[p][:, None, None]
                 * (py * rasterize.ONE + oy) + edges.c[p][:, None, None])
            mask |= np.all(e > 0, axis=0).astype(np.int64) << s
        out |= {(p, int(x), int(y), int(m)) for x, y, m in zip(px[mask > 0], py[mask > 0], mask[mask > 0],
                                                                strict=True)}
    return out


@pytest.mark.parametrize("samples", [1, 4])
def test_cover_trivial_accept_and_reject_match_brute_force(samples):
    # Large and small triangles, straddling the region and in several row-count classes: the per-row runs
    # must give exactly the per-sample result.
    rng = np.random.default_rng(3)
    v = rng.uniform(-20, 90, (12, 3, 2)).astype(np.float32)
    v[:4] = rng.uniform(10, 14, (4, 3, 2))  # small ones
    e = rasterize.setup_triangles(_win(v), "none", samples)
    region = (5, 3, 70, 61)
    f = rasterize.cover(e, region, samples)
    got = {(int(p), int(x), int(y), int(m)) for p, x, y, m in zip(f.prim, f.x, f.y, f.mask, strict=True)}
    assert len(got) == len(f.prim)  # no fragment twice
    assert got == _brute_cover(e, region, samples)


@pytest.mark.parametrize("samples", [1, 4])
def test_cover_runs_match_brute_force_on_huge_horizontal_lines_and_points(samples):
    # The run bounds in float64 (exact below 2^50) and in int64 (guard-band-sized primitives), horizontal
    # edges (a == 0, whole-row accept/reject), lines' quads and points' squares: all against the definition.
    rng = np.random.default_rng(5)
    huge = np.float32(3e6)  # |E| far beyond 2^50 sub-pixel units: the int64 path
    tris = [[(10.3, -huge), (12.7, huge), (-huge, 0.0)], [(25.3, -huge), (27.9, huge), (huge, 3.0)],
            [(-huge, 5.3), (huge, 30.7), (20.0, -huge)], [(-huge, 20.5), (huge, 20.5), (0.0, -huge)],
            [(2.0, 3.5), (20.0, 3.5), (9.0, 17.0)], [(4.5, 12.5), (30.0, 12.5), (8.0, 1.5)],
            [(1.0, 1.0), (1.0 + 1 / 256, 30.0), (1.5, 2.0)]]
    tris += rng.uniform(-5, 45, (6, 3, 2)).tolist()
    e = rasterize.setup_triangles(_win(tris), "none", samples)
    assert not e.runs.exact.all() and e.runs.exact.any()
    region = (0, 0, 40, 37)
    f = rasterize.cover(e, region, samples)
    got = {(int(p), int(x), int(y), int(m)) for p, x, y, m in zip(f.prim, f.x, f.y, f.mask, strict=True)}
    assert len(got) == len(f.prim)
    assert got == _brute_cover(e, region, samples)
    seg = rng.uniform(-3, 43, (12, 2, 2)).astype(np.float32)
    seg[0, :, 1] = 7.5  # horizontal and vertical lines
    seg[1, :, 0] = 9.5
    for edges in (rasterize.setup_lines(_win(seg), samples, framebuffer=(40, 37)),
                  rasterize.setup_points(_win(rng.uniform(-1, 41, (20, 1, 2))), samples)):
        f = rasterize.cover(edges, region, samples)
        got = {(int(p), int(x), int(y), int(m)) for p, x, y, m in zip(f.prim, f.x, f.y, f.mask, strict=True)}
        assert len(got) == len(f.prim) and got == _brute_cover(edges, region, samples)


def test_depth_resolution_matches_a_sort():
    # The sort-free winner (minimum of (depth bits, order) per sample) against lexsort, with ties,
    # -0.0 and NaN among the candidates.
    rng = np.random.default_rng(7)
    n = 5000
    sample = rng.integers(0, 300, n)
    order = rng.permutation(n)
    z = rng.choice(np.array([0.0, -0.0, 0.25, 0.5, 1.0, np.nan], np.float32), n)
    z[::7] = rng.uniform(0, 1, len(z[::7]))
    stored = rng.choice(np.array([1.0, 0.5, 0.3], np.float32), 300)
    got = depth.winners(sample, z, order, stored)
    passing = np.flatnonzero(z < stored[sample])
    o = passing[np.lexsort((order[passing], z[passing], sample[passing]))]
    first = np.ones(len(o), bool)
    first[1:] = sample[o][1:] != sample[o][:-1]
    assert sorted(got.tolist()) == sorted(o[first].tolist())
    o = np.lexsort((order, sample))
    last = np.ones(n, bool)
    last[:-1] = sample[o][1:] != sample[o][:-1]
    assert sorted(depth.winners(sample, z, order, None).tolist()) == sorted(o[last].tolist())


def test_line_and_point_snapping_rounds_half_away_from_zero():
    # util_iround: (int)(f + 0.5f) / (int)(f - 0.5f); triangles' cvtps rounds the same ties to even.
    v = np.array([0.5 + 1 / 512, 0.5 + 3 / 512, 0.5 - 1 / 512], np.float32)
    assert rasterize.subpixel_snap(v).tolist() == [1, 2, -1]
    assert rasterize.snap(v).tolist() == [0, 2, 0]
    assert rasterize.subpixel_snap(np.float32(0.25 + 1 / 512), 0.0) - rasterize.subpixel_snap(
        np.float32(0.25 + 1 / 512)) == 1  # from the corner: 64.5 -> 65, from the center: -63.5 -> -64


def test_lines_clip_to_the_frame_and_4x_bins():
    # A line leaving the frame ends at its edge; at 4x a vertical line whose samples all lie in the
    # last column is dropped (lavapipe's one-pixel-right bounding box misses the frame).
    line = np.array([[[0.0, 0.0, 0.5, 1.0], [3.0, 0.0, 0.5, 1.0]]], np.float32)
    out = viewport.transform(clip.lines(line, np.zeros((1, 2, 0), np.float32)), W, H)
    assert out.window[0, 1, 0] == W
    x = np.float32(W - 0.375)
    win = np.array([[[x, 2.0, 0.5, 1.0], [x, 12.0, 0.5, 1.0]]], np.float32)
    assert len(rasterize.setup_lines(win, 4, framebuffer=(W, H)).a) == 0
    assert len(rasterize.setup_lines(win, 1, framebuffer=(W, H)).a) == 1


def test_mat_vec_sums_the_last_column_first():
    # vtn's matrix_multiply builds c3 v.w, then ffma(c2, v.z, .), ..., ffma(c0, v.x, .), and llvmpipe lowers
    # each ffma to a separately rounded multiply and add: 2^-24 + 2^-24 + 1 = 1 + 2^-23, not 1.
    m = np.zeros((4, 4), np.float32)
    m[0, :] = [1.0, 0.0, 2.0**-24, 2.0**-24]
    v = np.array([[1.0, 0.0, 1.0, 1.0]], np.float32)
    assert shaders.mat_vec(m, v)[0, 0] == np.float32(1 + 2.0**-23)


def test_plane_evaluation_is_two_fused_multiply_adds():
    # a = fma(dady, Y, fma(dadx, X, a0)): with dadx = 1 + 2^-23 at X = 1 + 2^-23 the unfused product
    # would round 1 + 2^-22 + 2^-46 to 1 + 2^-22 and the sum with a0 = -(1 + 2^-22) to 0.
    e = np.float32(2.0**-23)
    planes = interpolate.Planes(np.array([[-(1 + 2 * e)]], np.float32), np.array([[1 + e]], np.float32),
                                np.zeros((1, 1), np.float32))
    got = interpolate._evaluate(planes.a0[:, 0], planes.dadx[:, 0], planes.dady[:, 0],
                                np.array([1 + 2.0**-23]), np.zeros(1))
    assert got[0] == np.float32(2.0**-46)


# The plane comes first: the capture variant's vertex buffer binding takes one range for every object,
# and validation reports a later object with fewer vertices than an earlier one (a renderer issue).
_BIT_EXACT_SCENE = """
[output]
width = 48
height = 40
samples = {samples}
[camera]
projection = "perspective"
eye = [0.3, 0.4, 2.2]
target = [0.0, 0.0, 0.0]
fov_y = 50.0
near = 0.5
far = 20.0
[[lights]]
type = "point"
position = [2.0, 3.0, 4.0]
[[objects]]
mesh = "plane"
size = 6
shading = "blinn"
transform = [{{rotate = {{axis = [1, 0, 0], degrees = 70}}}}, {{translate = [0.0, -0.5, 0.0]}}]
[[objects]]
mesh = "sphere"
subdivisions = 10
shading = "phong"
transform = [{{translate = [0.2, 0.0, -0.5]}}]
"""


@pytest.mark.parametrize("samples", [1, 4])
def test_depth_varyings_and_positions_bit_identical_to_lavapipe(vulkan, samples):
    # llvmpipe's setup order (edges scaled by 1/area first, a0 at the pixel-(0, 0) center at 1x, the
    # framebuffer corner at 4x), two fused multiply-adds per fragment, the matrix product last column
    # first and the clipper interpolating from the nearer vertex (the plane crosses the near plane):
    # every value both sides produce for the same pixel and primitive has the same bits.
    scene = parse_scene(_BIT_EXACT_SCENE.format(samples=samples))
    frame = vulkan.prepare(scene, capture=True)
    try:
        frame.submit()
        cap = frame.read_captures()
    finally:
        frame.destroy()
    st = render_stages(scene)
    assert st.vertex[0]["window"].shape[0] > 2  # the plane was clipped into more triangles
    for i, records in enumerate(cap["vertex"]):
        used = np.unique(st.vertex[i]["primitives"])
        assert np.array_equal(records["gl_Position"][used], np.asarray(st.vertex[i]["gl_Position"], np.float32)[used])
    obj = cap["primitive"][..., 0].astype(int) - 1
    same = (obj >= 0) & (obj == st.object[..., 0]) & (cap["primitive"][..., 1] == st.coverage[..., 0])
    assert same.sum() > 0.5 * same.size
    assert np.array_equal(cap["depth"][same].view(np.uint32), st.depth[..., 0][same].view(np.uint32))
    for name in ("world_position", "world_normal"):
        assert np.array_equal(cap[name][..., :3][same].view(np.uint32),
                              st.varyings[name][..., 0, :3][same].view(np.uint32)), name


def test_stage_vocabulary_names_the_reference_modules_and_the_compared_stages():
    # renderer/stages.py is the one list of stage names: each names a reference module (or twin) that
    # exists, and every stage `renderer compare` reports judges one of them, in the pipeline's order.
    import importlib

    from renderer import equivalence, stages
    for _name, _chapter, where in stages.PIPELINE:
        module, _, attribute = where.partition(".")
        implementation = importlib.import_module(f"reference.{module}")
        assert not attribute or callable(getattr(implementation, attribute)), where
    assert len(set(stages.STAGES)) == len(stages.STAGES) == 11
    judged = [stages.STAGES.index(equivalence.STAGE_OF[name]) for name in equivalence.STAGES]
    assert sorted(set(judged)) == sorted(judged)  # no pipeline stage judged twice
