"""The built-in meshes' geometry over their whole parameter space, and a loaded scene's frame (tier: unit):
every vertex of a torus on its tube, of a sphere on its surface, of a cube on its faces, with outward normals
where the mesh carries them; parameters drawn with a fresh seed each run (printed), as docs/scene-format.md
describes them: `torus` (major_radius, minor_radius, subdivisions), `sphere` (radius, subdivisions), `cube`
(size); a closed mesh wound the same way wherever it sits."""

from __future__ import annotations

import os

import numpy as np
import pytest

from renderer.scene import meshes, parse_scene

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

SEED = int.from_bytes(os.urandom(4), "big")
CASES = 25


def _draws():
    rng = np.random.default_rng(SEED)
    for _ in range(CASES):
        major = float(rng.uniform(0.2, 5.0))
        yield major, float(rng.uniform(0.01, 0.99) * major), int(rng.integers(3, 48))


def test_every_torus_vertex_lies_on_its_tube():
    print(f"seed {SEED}")
    for major, minor, subdivisions in _draws():
        torus = meshes.torus(major, minor, subdivisions)
        p = np.asarray(torus.positions, np.float64)
        ring = np.hypot(p[:, 0], p[:, 2])
        np.testing.assert_allclose((ring - major) ** 2 + p[:, 1] ** 2, minor ** 2, rtol=1e-4, atol=1e-7,
                                   err_msg=f"seed {SEED}: torus({major}, {minor}, {subdivisions})")
        if torus.normals is not None:
            n = np.asarray(torus.normals, np.float64)
            centre = np.stack([p[:, 0] * major / ring, np.zeros_like(ring), p[:, 2] * major / ring], axis=1)
            np.testing.assert_allclose(n, (p - centre) / minor, atol=1e-3, err_msg=f"seed {SEED}")


def test_every_sphere_and_cube_vertex_lies_on_its_surface():
    print(f"seed {SEED}")
    for size, _, subdivisions in _draws():
        sphere = np.asarray(meshes.sphere(size, subdivisions).positions, np.float64)
        np.testing.assert_allclose(np.linalg.norm(sphere, axis=1), size, rtol=1e-5, err_msg=f"seed {SEED}")
        cube = np.asarray(meshes.cube(size).positions, np.float64)
        np.testing.assert_allclose(np.abs(cube).max(axis=1), size / 2, rtol=1e-6, err_msg=f"seed {SEED}")


def test_a_loaded_scene_is_frame_zero_at_time_zero():
    scene = parse_scene("[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = 'screen'\n[[objects]]\n"
                        "vertices = [[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]]\n", "scene.toml")
    assert scene.frame == 0 and scene.time == 0.0
    later = scene.at_frame(3, 12, 90.0, 24.0)
    assert later.frame == 3 and later.time == 3 / 24.0


def test_a_closed_meshs_winding_does_not_depend_on_where_it_sits():
    # geometry.closed_winding: the sign of each part's volume, judged against its rounding. A closed mesh
    # moved far from the origin (by up to 10^5 sizes) is wound as it was, and reversed it is the other way.
    from dataclasses import replace

    from renderer.scene import geometry

    print(f"seed {SEED}")
    rng = np.random.default_rng(SEED)
    for size, _, subdivisions in _draws():
        for mesh in (meshes.cube(size), meshes.sphere(size / 2, subdivisions)):
            home = geometry.closed_winding(mesh)
            assert home != 0
            offset = rng.uniform(-1, 1, 3) * size * 10 ** rng.uniform(3, 5)
            moved = replace(mesh, positions=np.asarray(mesh.positions) + offset)
            assert geometry.closed_winding(moved) == home, f"seed {SEED}: offset {offset}"
            flipped = replace(moved, indices=np.asarray(mesh.indices).reshape(-1, 3)[:, ::-1].ravel().copy())
            assert geometry.closed_winding(flipped) == -home, f"seed {SEED}: offset {offset}"


def test_the_spheres_texture_coordinates_are_longitude_and_latitude_from_the_north_pole():
    """docs/textures.md: "`sphere`: u = longitude / 360° around +y, starting at +z, v = 0 at the north pole to 1 at
    the south pole (the seam's two columns of vertices hold u = 0 and u = 1)"."""
    print(f"seed {SEED}")
    rng = np.random.default_rng(SEED)
    for _ in range(CASES):
        radius, subdivisions = float(rng.uniform(0.1, 10.0)), int(rng.integers(3, 48))
        sphere = meshes.sphere(radius, subdivisions)
        p, uv = np.asarray(sphere.positions, np.float64) / radius, np.asarray(sphere.texcoords, np.float64)
        where = f"seed {SEED}: sphere({radius}, {subdivisions})"
        np.testing.assert_allclose(uv[:, 1], np.arccos(np.clip(p[:, 1], -1, 1)) / np.pi, atol=1e-6, err_msg=where)
        north, south = p[:, 1] > 1 - 1e-12, p[:, 1] < -1 + 1e-12
        assert north.any() and south.any() and (uv[north, 1] == 0).all() and (uv[south, 1] == 1).all(), where
        off_poles = ~north & ~south
        longitude = np.arctan2(p[off_poles, 0], p[off_poles, 2]) / (2 * np.pi) % 1.0  # from +z towards +x
        u = uv[off_poles, 0]
        seam = np.isclose(longitude, 0.0, atol=1e-9) | np.isclose(longitude, 1.0, atol=1e-9)
        np.testing.assert_allclose(u[~seam], longitude[~seam], atol=1e-6, err_msg=where)
        assert set(np.round(u[seam], 12)) == {0.0, 1.0}, where
