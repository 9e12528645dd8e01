"""Edge masks: pixels where correct rasterizers may differ, and `diff --mask` relaxing them (tier: unit)."""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest

from renderer.edges import edge_mask
from renderer.scene import parse_scene

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

SQUARE = """
[output]
width = 10
height = 10
[camera]
projection = "screen"
[[objects]]
vertices = [[{a}, {a}, 0.5], [{a}, {b}, 0.5], [{b}, {b}, 0.5], [{a}, {a}, 0.5], [{b}, {b}, 0.5], [{b}, {a}, 0.5]]
"""


def square(a: float, b: float, extra: str = ""):
    return parse_scene(SQUARE.format(a=a, b=b) + extra)


def test_edges_through_pixel_centers_are_marked_and_the_interior_is_not():
    mask = edge_mask(square(2.5, 6.5))
    for i in range(2, 7):
        assert mask[2, i] and mask[i, 2] and mask[i, 6]  # top, left and right edges through centers
    assert mask[6, 2:5].all()  # the bottom edge, where the diagonal's neighbor leaves it visible
    assert not mask[3, 4] and not mask[4, 3]  # interior, away from the diagonal
    assert not mask[0].any() and not mask[:, 9].any()


def test_within_three_sub_pixels_counts_and_beyond_does_not():
    assert edge_mask(square(2.5 + 2 / 256, 6.5))[4, 2]
    assert edge_mask(square(2.5 - 3 / 256, 6.5))[4, 2]
    assert not edge_mask(square(2.5 + 4 / 256, 6.5))[4, 2]
    # The step is 1/256 px: just beyond three of them is out (three of 1/255 would still reach it).
    assert edge_mask(square(2.5 - 3 / 256 + 1e-6, 6.5))[4, 2]
    assert not edge_mask(square(2.5 - 3 / 256 - 2e-5, 6.5))[4, 2]
    far = edge_mask(square(2.3, 6.7))  # axis edges 0.2 px from the centers; the diagonal still hits them
    assert not far[4, 2] and not far[2, 4] and not far[4, 6] and far[4, 4]


def test_an_edge_hidden_behind_a_nearer_surface_is_not_a_tie():
    cover = ("[[objects]]\nvertices = [[0, 0, 0.1], [10, 0, 0.1], [0, 10, 0.1], [10, 0, 0.1], [10, 10, 0.1], "
             "[0, 10, 0.1]]\n")
    hidden = edge_mask(square(2.5, 6.5, cover))
    assert not hidden[4, 2] and not hidden[2, 4] and not hidden[3, 3]  # the square's edges, covered
    assert hidden[5, 4]  # the cover's own diagonal x + y = 10 runs through (4.5, 5.5): a visible edge
    assert edge_mask(square(2.5, 6.5, cover.replace("0.1", "0.9")))[4, 2]  # behind the square: visible


def test_diff_with_the_edge_mask_accepts_a_sub_pixel_shift(tmp_path):
    # The same triangle fan rendered twice, the second shifted by 1/256 px: only pixels whose centers the
    # edges pass within a sub-pixel step of can change, and the mask holds exactly those.
    scene = tmp_path / "s.toml"
    base = ("[output]\nwidth = 64\nheight = 64\n[camera]\nprojection = 'screen'\n[[objects]]\n"
            "topology = 'triangle_fan'\nvertices = {v}\n"
            "colors = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [0, 1, 1]]\n")
    vertices = np.array([[32, 32, 0.5], [2.5, 2.5, 0.5], [61.5, 10.5, 0.5], [50.5, 61.5, 0.5], [4.5, 40.5, 0.5]])
    shifted = vertices + [1 / 256, 1 / 256, 0]
    scene.write_text(base.format(v=vertices.tolist()))
    (tmp_path / "t.toml").write_text(base.format(v=shifted.tolist()))

    def run(*args):
        return subprocess.run([sys.executable, "-m", "renderer", *map(str, args)], capture_output=True, text=True)

    assert run("render", scene, "-o", tmp_path / "a.png", "--edges", tmp_path / "edges.png").returncode == 0
    assert run("render", tmp_path / "t.toml", "-o", tmp_path / "b.png").returncode == 0
    plain = run("diff", tmp_path / "a.png", tmp_path / "b.png", "--threshold", "2")
    masked = run("diff", tmp_path / "a.png", tmp_path / "b.png", "--threshold", "2", "--mask", tmp_path / "edges.png")
    assert plain.returncode == 1, plain.stdout
    assert masked.returncode == 0, masked.stdout + masked.stderr


def _grown_by_one(covered: np.ndarray) -> np.ndarray:
    """The 3x3 neighbourhood of every covered pixel, worked out by shifting a padded copy nine ways."""
    padded = np.pad(covered, 1)
    height, width = covered.shape
    return np.any([padded[1 + dy:1 + dy + height, 1 + dx:1 + dx + width]
                   for dy in (-1, 0, 1) for dx in (-1, 0, 1)], axis=0)


LINES_AND_POINTS = """
[output]
width = 12
height = 9
[camera]
projection = "screen"
[[objects]]
topology = "{topology}"
vertices = {vertices}
"""


@pytest.mark.parametrize("topology, vertices, footprint", [
    # A horizontal line through the centers of row 2, columns 2..8 (the end pixel's center not reached).
    ("line_list", [[2.5, 2.5, 0.5], [8.5, 2.5, 0.5]], [(2, x) for x in range(2, 8)]),
    ("line_strip", [[2.5, 2.5, 0.5], [8.5, 2.5, 0.5], [8.5, 6.5, 0.5]],
     [(2, x) for x in range(2, 8)] + [(y, 8) for y in range(2, 6)]),
    ("point_list", [[1.5, 1.5, 0.5], [6.5, 4.5, 0.5], [11.5, 8.5, 0.5]], [(1, 1), (4, 6), (8, 11)]),
])
def test_lines_and_points_mark_their_footprint_grown_by_one_pixel(topology, vertices, footprint):
    import reference

    scene = parse_scene(LINES_AND_POINTS.format(topology=topology, vertices=vertices))
    stages = reference.render_stages(scene, scene.render.precision)
    covered = (stages.object == 0).any(axis=-1)
    assert sorted(zip(*np.nonzero(covered), strict=True)) == sorted(footprint)
    mask = edge_mask(scene, stages=stages)
    assert mask.shape == (9, 12)
    assert (mask == _grown_by_one(covered)).all()
    # The growth at the frame's borders: a point in a corner marks its 2x2 corner, nothing wraps around.
    if topology == "point_list":
        assert mask[7:, 10:].all() and not mask[0, 11] and not mask[8, 0]


def _brute_force_mask(scene, stages, subpixels=3.0):
    """The edge mask by its definition, pixel center by pixel center: a center within `subpixels`/256 px of an
    edge of a triangle piece (clamped to the segment) whose plane there is not behind the stored depth (a
    piece of no area has no plane: in front); lines and points: their covered pixels grown by one."""
    height, width = scene.output.height, scene.output.width
    tolerance = subpixels / 256.0
    ys, xs = np.mgrid[0:height, 0:width]
    centers = np.stack([xs.ravel() + 0.5, ys.ravel() + 0.5], axis=-1)
    depth = stages.depth.min(axis=-1) if scene.render.reversed_z else stages.depth.max(axis=-1)
    mask = np.zeros((height, width), bool)
    for index, vertex in enumerate(stages.vertex):
        if vertex["kind"] != "triangle":
            mask |= _grown_by_one((stages.object == index).any(axis=-1))
            continue
        for piece in np.asarray(vertex["window"], np.float64):
            near = np.zeros(len(centers), bool)
            for k in range(3):
                a, b = piece[k, :2], piece[(k + 1) % 3, :2]
                d = b - a
                t = np.clip(((centers - a) @ d) / (d @ d), 0, 1) if d @ d > 0 else np.zeros(len(centers))
                near |= np.hypot(*(centers - a - t[:, None] * d).T) <= tolerance
            e1, e2 = piece[1, :2] - piece[0, :2], piece[2, :2] - piece[0, :2]
            if scene.render.depth_test and e1[0] * e2[1] - e1[1] * e2[0] != 0:  # a piece of no area: in front
                # The piece's plane z = p + q x + r y through its three corners, at each center.
                solve = np.linalg.solve(np.c_[np.ones(3), piece[:, :2]], piece[:, 2])
                z = solve[0] + centers @ solve[1:]
                stored = depth.ravel()
                near &= (z >= stored - 1e-5) if scene.render.reversed_z else (z <= stored + 1e-5)
            mask |= near.reshape(height, width)
    return mask


def _random_scene(rng, width=24, height=18):
    objects = []
    for _ in range(rng.integers(1, 5)):
        kind = rng.choice(["triangle_list", "triangle_list", "triangle_strip", "line_list", "point_list"])
        n = {"triangle_list": 3 * rng.integers(1, 3), "triangle_strip": 4, "line_list": 2, "point_list": 3}[kind]
        xy = rng.uniform([-3, -3], [width + 3, height + 3], size=(n, 2))
        if rng.random() < 0.3:
            xy = np.round(xy) + 0.5  # edges through pixel centers: the ties the mask is for
        z = rng.uniform(-0.9, 0.9, size=(n, 1))  # sloped planes: the depth test's plane matters
        # An orthographic box of one unit a pixel (y up in the world, down in the window).
        vertices = np.round(np.c_[xy[:, 0], height - xy[:, 1], z], 4).tolist()
        objects.append(f"[[objects]]\ntopology = '{kind}'\nshading = 'unlit'\nvertices = {vertices}\n")
    depth_test = bool(rng.random() < 0.85)
    reversed_z = depth_test and bool(rng.random() < 0.4)
    samples = rng.choice([1, 4])  # at 4x the stored depth is the farthest of the samples: max, or min reversed
    return parse_scene(f"[output]\nwidth = {width}\nheight = {height}\nsamples = {samples}\n"
                       f"[camera]\nprojection = 'orthographic'\n"
                       f"eye = [0, 0, 1]\ntarget = [0, 0, 0]\nnear = 0.05\nfar = 2\nleft = 0\nright = {width}\n"
                       f"bottom = 0\ntop = {height}\n[render]\ndepth_test = {str(depth_test).lower()}\n"
                       f"reversed_z = {str(reversed_z).lower()}\n" + "".join(objects))


def test_the_mask_is_its_definition_on_random_scenes():
    """Fresh seeds each run (printed on failure): several objects of every kind, sloped depths, both depth
    conventions, edges through pixel centers."""
    import reference

    seed = int(np.random.SeedSequence().entropy % (1 << 32))
    rng = np.random.default_rng(seed)
    for case in range(40):
        scene = _random_scene(rng)
        stages = reference.render_stages(scene, scene.render.precision)
        got = edge_mask(scene, stages=stages)
        expected = _brute_force_mask(scene, stages)
        assert (got == expected).all(), (f"seed {seed} case {case}: {int((got != expected).sum())} pixels differ",
                                         np.argwhere(got != expected)[:5].tolist())
    wide = _random_scene(np.random.default_rng(seed), width=31, height=7)  # odd sizes, wider than tall
    stages = reference.render_stages(wide, wide.render.precision)
    assert (edge_mask(wide, stages=stages) == _brute_force_mask(wide, stages)).all(), seed
    assert (edge_mask(wide, 1.0, stages=stages) == _brute_force_mask(wide, stages, 1.0)).all(), seed


def test_an_edge_shorter_than_a_pixel_is_measured_as_a_segment():
    # A sliver whose bottom edge, half a pixel long, has the center (4.5, 4.5) at its middle.
    sliver = parse_scene("[output]\nwidth = 10\nheight = 10\n[camera]\nprojection = 'screen'\n[[objects]]\n"
                         "vertices = [[4.25, 4.5, 0.5], [4.75, 4.5, 0.5], [4.5, 4.0, 0.5]]\n")
    mask = edge_mask(sliver)
    assert mask[4, 4] and mask.sum() == 1


def test_a_center_beyond_an_edges_end_is_measured_to_the_end_not_to_the_line():
    # The edge from (5.49, 5.49) to V runs along the diagonal through the center (10.5, 10.5): beyond V the
    # center is on the edge's line, but its distance to the edge is its distance to V.
    def triangle(v: float):
        return parse_scene("[output]\nwidth = 16\nheight = 16\n[camera]\nprojection = 'screen'\n[[objects]]\n"
                           f"vertices = [[5.49, 5.49, 0.5], [{v}, {v}, 0.5], [{v}, 5.49, 0.5]]\n")

    assert not edge_mask(triangle(10.49))[10, 10]  # 0.01 * sqrt(2) = 0.0141 px from V, beyond 3/256 = 0.0117
    assert edge_mask(triangle(10.495))[10, 10]  # 0.0071 px from V


def test_edges_through_centers_just_outside_the_frame_mark_nothing_and_do_not_fail():
    # Edges along the centers of the column and the row just past each side of the frame (x = 10.5 or -0.5,
    # y = 8.5 or -0.5), in both directions: no pixel of the frame is near them, and the walk along each edge
    # must not step outside the frame.
    outside = parse_scene("[output]\nwidth = 10\nheight = 8\n[camera]\nprojection = 'screen'\n[[objects]]\n"
                          "vertices = [[10.5, 2.5, 0.5], [13.5, 2.5, 0.5], [12, 5, 0.5], "
                          "[10.5, 1.5, 0.5], [10.5, 6.5, 0.5], [13.5, 6.5, 0.5], "
                          "[2.5, 8.5, 0.5], [2.5, 11.5, 0.5], [5, 10, 0.5], "
                          "[1.5, 8.5, 0.5], [7.5, 8.5, 0.5], [4.5, 11.5, 0.5], "
                          "[-0.5, 1.5, 0.5], [-0.5, 5.5, 0.5], [-3.5, 3.5, 0.5], "
                          "[1.5, -0.5, 0.5], [6.5, -0.5, 0.5], [4.5, -3.5, 0.5]]\n")
    assert not edge_mask(outside).any()
    # An edge through the centers of row 2 running out of the frame on the right: marked up to the last column.
    across = parse_scene("[output]\nwidth = 10\nheight = 8\n[camera]\nprojection = 'screen'\n[[objects]]\n"
                         "vertices = [[5.5, 2.5, 0.5], [13.5, 2.5, 0.5], [5.5, 0.2, 0.5]]\n")
    mask = edge_mask(across)
    assert mask[2, 5:].all() and not mask[3:].any()


@pytest.mark.parametrize("reversed_z, nearest", [(False, -np.inf), (True, np.inf)])
def test_a_degenerate_piece_counts_as_in_front_without_a_numpy_warning(reversed_z, nearest):
    # Collinear corners: the plane's weights are infinite and the depth inf - inf. The mask's user sees one
    # image, not numpy's "invalid value encountered" on stderr.
    from renderer.edges import _plane_depth

    collinear = np.array([[[0, 0, 0.5, 1], [1, 1, 0.6, 1], [2, 2, 0.7, 1]]], float)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert _plane_depth(collinear, np.array([0.5]), np.array([0.2]), reversed_z).tolist() == [nearest]
