"""lavapipe's draw module culls in segments (renderer/scene/geometry.py draw_segment_triangles): a segment with
a vertex outside a clip plane goes through the draw pipeline, whose cull stage also judges the float
determinant; the others are culled by the fixed-point area alone. Slivers on which the two tests disagree
show which segments went which way.

Parity: lists of such slivers with one clipped triangle at a fresh position, plain and indexed, equal the
reference bit for bit, in the plain frame, in pieces (flushes between them) and in compare's capture frame;
the image shows slivers of both kinds, so a per-draw rule fails it. Unit: the pieces of a draw are whole
segments.
"""

from __future__ import annotations

import random

import numpy as np
import pytest
from conftest import VALIDATION

import renderer
from reference import rasterize
from renderer.equivalence import compare_scene
from renderer.scene.geometry import draw_segment_triangles
from renderer.scene.prepared import prepare_scene
from renderer.vulkan import backend

WIDTH, HEIGHT = 256, 64
# A sliver a generated teapot met (window x, y), relative to the pixel whose center it covers: its snapped
# area is negative (kept by cull = "front"), its float determinant says front-facing (dropped).
SLIVER = np.array([[5.2734070, 0.4933240], [0.6107788, 0.4999088], [-2.1381836, 0.5053434]])
CLIPPED = np.array([[-20.0, 60.0], [30.0, 58.0], [30.0, 63.0]])  # crosses the left edge of the frame


def _scene(triangles, indexed: bool) -> renderer.SceneBuilder:
    """The triangles in window coordinates, drawn by an orthographic camera that maps x, y to pixels."""
    scene = renderer.SceneBuilder()
    scene.output(width=WIDTH, height=HEIGHT, background=[0, 0, 0, 1])
    scene.camera(projection="orthographic", eye=[0, 0, 1], target=[0, 0, 0], left=0, right=WIDTH,
                 bottom=-HEIGHT, top=0, near=0.5, far=2)
    scene.settings(cull="front", depth_test=False)
    scene.material(name="white", diffuse=[1, 1, 1])
    vertices = [[float(x), float(-y), 0.0] for triangle in triangles for x, y in triangle]
    keys = {"vertices": vertices, "shading": "unlit", "material": "white"}
    if indexed:
        keys["indices"] = list(range(len(vertices)))
    return scene.object(**keys)


def _slivers(count: int) -> tuple[list, list]:
    """`count` copies of SLIVER, one per pixel, that the two cull tests disagree on where they land (their
    window coordinates worked out by the reference's own vertex and viewport stages), and their pixels."""
    places = [(x, y) for y in range(56) for x in range(4, WIDTH - 8, 2)]
    scene = _scene([SLIVER + place for place in places], indexed=False).build()
    from reference import pipeline

    window = pipeline.prepare_draw(prepare_scene(scene), 0, np.float32).clipped.window
    area2 = rasterize.signed_area_fixed(rasterize.snap(window[:, :, 0]), rasterize.snap(window[:, :, 1]))
    disagree = rasterize.cull_mask(area2, "front") & ~rasterize.float_determinant_cull(window, "front")
    chosen = [i for i in np.flatnonzero(disagree)][:count]
    assert len(chosen) == count
    return [SLIVER + places[i] for i in chosen], [places[i] for i in chosen]


@pytest.mark.parity
@pytest.mark.parametrize("indexed", [False, True])
def test_slivers_are_culled_segment_by_segment_as_lavapipe_does(indexed, monkeypatch):
    slivers, pixels = _slivers(3000)
    at = random.randrange(len(slivers) + 1)  # the clipped triangle's place in the list: fresh each run
    scene = _scene(slivers[:at] + [CLIPPED] + slivers[at:], indexed).build()
    reference_image = renderer.render(scene, backend="reference")
    image = renderer.render(scene, validation=VALIDATION)
    shown = np.array([image[y, x, 0] > 0 for x, y in pixels])
    segment = draw_segment_triangles(indexed, 3 * (len(slivers) + 1))
    # The clipped triangle's segment lost its slivers, every other kept them.
    culled = np.flatnonzero(~shown)
    own = at // segment
    members = [i for i in range(len(slivers)) if (i + (i >= at)) // segment == own]
    assert culled.tolist() == members, f"clipped triangle at {at}"
    assert np.array_equal(image, reference_image), f"clipped triangle at {at}"
    comparison = compare_scene(scene)
    assert comparison.stages["coverage"].mismatches == 0 and comparison.equivalent, f"clipped triangle at {at}"
    # In pieces, with a flush between them: each piece is whole segments, cut where the whole draw is.
    monkeypatch.setattr(backend, "FLUSH_PRIMITIVES", 500)
    monkeypatch.setattr(backend, "FLUSH_PRIMITIVES_PER_TILE", 0)
    assert np.array_equal(renderer.render(scene, validation=VALIDATION), reference_image), f"pieces, at {at}"


@pytest.mark.unit
def test_pieces_are_whole_segments():
    for segment in (341, 1365):
        count = 3 * 40_000 + 3 * 17
        pieces = backend.draw_pieces([(99, "triangle_list", True, 33), (count, "triangle_list", True, segment)], 5000)
        own = pieces[1]
        assert sum(c for _, c, _ in own) == count and own[0][0] == 0
        assert all(first % (3 * segment) == 0 for first, _, _ in own)
        assert all(c == 3 * segment * (c // (3 * segment)) for _, c, _ in own[:-1])
        assert len(own) > 10
    # A draw of one segment is never cut: two pieces would be two segments.
    drawn = backend._Draw(None, None, [], object(), 0, None, 900)
    drawn.key = type("Key", (), {"topology": "triangle_strip"})()
    assert drawn.segment == 300 and draw_segment_triangles(True, 900) == 0
    assert draw_segment_triangles(True, 1025) == 341 and draw_segment_triangles(False, 4097) == 1365
    assert draw_segment_triangles(False, 4096) == 0
