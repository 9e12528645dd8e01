"""Draws recorded in pieces with lavapipe flushes between them (renderer/vulkan/backend.py, FLUSH_PRIMITIVES):
the plan of pieces, and images identical to the whole draws on every topology, with validation on."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from renderer.scene import load_scene
from renderer.scene.builder import SceneBuilder
from renderer.vulkan import backend
from renderer.vulkan.backend import draw_pieces

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent


def _flat(pieces):
    return [p for own in pieces for p in own]


def test_pieces_cover_each_draw_once_in_order_on_primitive_boundaries():
    draws = [(300, "triangle_list", True), (31, "triangle_list", True), (40, "line_list", True),
             (7, "point_list", True), (50, "triangle_strip", True), (90, "triangle_list", False)]
    pieces = draw_pieces(draws, 8)
    for (count, topology, _), own in zip(draws, pieces, strict=True):
        assert own[0][0] == 0 and sum(c for _, c, _ in own) == count
        assert all(a[0] + a[1] == b[0] for a, b in zip(own, own[1:], strict=False))  # contiguous
        per = {"triangle_list": 3, "line_list": 2, "point_list": 1}.get(topology)
        if per is None:
            assert len(own) == 1  # a strip is drawn whole
        # every piece but a draw's last starts and ends on a primitive boundary
        assert all(c % per == 0 for _, c, _ in own[:-1]) if per else True
    assert len(pieces[0]) == 13  # 100 triangles: 12 pieces of 8, then 4 (the next draw fills up that batch)
    assert len(pieces[5]) == 1  # not splittable (a custom shader's gl_PrimitiveID)
    assert _flat(pieces)[-1][2] is False  # the frame's end flushes by itself


def test_flushes_follow_every_batch_of_primitives_across_draws():
    pieces = draw_pieces([(30, "triangle_list", True), (31, "triangle_list", True)], 4)
    assert pieces == [[(0, 12, True), (12, 12, True), (24, 6, False)],
                      [(0, 6, True), (6, 12, True), (18, 13, False)]]  # 13: the one stray vertex goes last
    # Unsplittable draws are whole, with a flush after each that completes a batch.
    assert draw_pieces([(3000, "triangle_list", False)] * 3, 1000) == [
        [(0, 3000, True)], [(0, 3000, True)], [(0, 3000, False)]]
    assert draw_pieces([(3000, "triangle_list", True)], 0) == [[(0, 3000, False)]]  # off
    assert draw_pieces([], 100) == []


def test_pieces_grow_with_the_tiles_every_batch_passes_over(monkeypatch):
    monkeypatch.setattr(backend, "FLUSH_PRIMITIVES", 16384)
    monkeypatch.setattr(backend, "FLUSH_PRIMITIVES_PER_TILE", 128)
    assert backend.flush_primitives(512, 512) == 16384  # 64 tiles: the floor
    assert backend.flush_primitives(1024, 1024) == 128 * 256
    assert backend.flush_primitives(1000, 1030) == 128 * 16 * 17  # partial tiles count
    assert backend.flush_primitives(4096, 4096) == 128 * 4096
    monkeypatch.setattr(backend, "FLUSH_PRIMITIVES", 0)
    assert backend.flush_primitives(1024, 1024) == 0  # off


def _sphere_scene(samples=1):
    b = SceneBuilder().output(width=160, height=120, samples=samples)
    b.camera(projection="perspective", eye=[0, 0, 2.6], target=[0, 0, 0], fov_y=45, near=0.1, far=10)
    b.light(type="point", position=[2, 2, 3])
    b.material(name="m", diffuse=[0.8, 0.3, 0.2], specular=[0.5, 0.5, 0.5], shininess=32)
    b.object(mesh="sphere", subdivisions=24, material="m", shading="phong")  # 2,208 triangles
    b.object(mesh="sphere", subdivisions=10, material="m", shading="gouraud",
             transform=[{"translate": [0.3, 0.2, 0.5]}, {"scale": [0.4, 0.4, 0.4]}])
    return b.build()


@pytest.mark.parametrize("scene", [
    pytest.param(lambda: _sphere_scene(), id="spheres"),
    pytest.param(lambda: _sphere_scene(samples=4), id="spheres-4x"),
    pytest.param(lambda: load_scene(ROOT / "scenes" / "lines_points.toml"), id="lines-points"),
    pytest.param(lambda: load_scene(ROOT / "scenes" / "triangle_strip_fan.toml"), id="strips-fans"),
    pytest.param(lambda: load_scene(ROOT / "scenes" / "custom_shaders.toml"), id="custom-shaders"),
])
def test_pieces_render_the_image_of_whole_draws(vulkan, monkeypatch, scene):
    scene = scene()
    monkeypatch.setattr(backend, "FLUSH_PRIMITIVES", 0)
    whole = vulkan.prepare(scene)
    # 2: a flush after the strip-and-fan scene's draws of one to four triangles, each one draw-module
    # segment (so never cut, draw_segment_triangles)
    monkeypatch.setattr(backend, "FLUSH_PRIMITIVES", 2)
    monkeypatch.setattr(backend, "FLUSH_PRIMITIVES_PER_TILE", 0)
    pieces = vulkan.prepare(scene)
    try:
        assert whole.flushes == 0 and pieces.flushes > 0
        a = whole.submit().image.copy()
        for _ in range(2):  # resubmitted: the flush queries are reset in the command buffer each time
            b = pieces.submit().image
            assert np.array_equal(a, b)
    finally:
        whole.destroy()
        pieces.destroy()


def test_capture_frames_are_one_batch(vulkan, monkeypatch):
    monkeypatch.setattr(backend, "FLUSH_PRIMITIVES", 5)
    monkeypatch.setattr(backend, "FLUSH_PRIMITIVES_PER_TILE", 0)
    frame = vulkan.prepare(_sphere_scene(), capture=True)
    try:
        assert frame.flushes == 0 and all(len(own) == 1 for own in frame.pieces)
    finally:
        frame.destroy()
