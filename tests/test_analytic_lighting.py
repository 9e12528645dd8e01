"""Both executors against the lighting formulas worked out on paper, per pixel (tier: analytic).

`renderer compare` cannot see a bug made the same way on both sides (GLSL and its numpy twin): these
tests can. Each renders a small scene whose every pixel follows from the README's lighting formula in
float64 - Blinn's half vector, Gouraud's interpolated vertex colors, point lights with 1/d^2, the normal
matrix under a non-uniform scale - and demands the image within one 8-bit level of it; each also checks
that the usual wrong variant (Phong's reflection for Blinn, per-fragment lighting for Gouraud, 1/d,
the model matrix for normals) is far off, so the test can tell them apart.
"""

from __future__ import annotations

import numpy as np
import pytest

from renderer.scene.builder import SceneBuilder

pytestmark = pytest.mark.analytic  # the test tier (tests/conftest.py: every test has one)

EYE = np.array([0.0, 5.0, 0.0])


def top_view(size: int, light: dict, material: dict, obj: dict):
    """Orthographic camera straight down at y = 0: pixel (i, j) sees x = -1 + (i + .5) 2 / size, z likewise.
    One light, one material "m" and one object, each given by its scene-format keys."""
    return (SceneBuilder().output(width=size, height=size)
            .camera(projection="orthographic", eye=[0, 5, 0], target=[0, 0, 0], up=[0, 0, -1],
                    left=-1.0, right=1.0, bottom=-1.0, top=1.0, near=1, far=10)
            .light(**light).material(name="m", **material).object(**obj).build())


def plane(shading: str) -> dict:
    return {"mesh": "plane", "size": 2.0, "material": "m", "shading": shading}


def pixel_points(size: int) -> np.ndarray:
    """(size, size, 3) world points on y = 0 seen by each pixel center (row j -> z, column i -> x)."""
    c = -1 + (np.arange(size) + 0.5) * 2 / size
    x, z = np.meshgrid(c, c)
    return np.stack([x, np.zeros_like(x), z], axis=-1)


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def levels(img) -> np.ndarray:
    return img[..., :3].astype(np.float64)


def test_blinn_half_vector_per_pixel(backend):
    size = 32
    light_dir = np.array([-1.0, -1.0, 0.3])  # the way the light travels
    shininess = 8
    light = {"type": "directional", "direction": light_dir}
    material = {"ambient": [0, 0, 0], "diffuse": [0, 0, 0], "specular": [1, 1, 1], "shininess": shininess}
    img = levels(backend(top_view(size, light, material, plane("blinn"))))
    p = pixel_points(size)
    n = np.array([0.0, 1.0, 0.0])
    l = unit(-light_dir)
    v = unit(EYE - p)
    blinn = np.maximum(unit(l + v) @ n, 0) ** shininess * 255
    assert np.abs(img - blinn[..., None]).max() <= 1.0
    r = 2 * (n @ l) * n - l  # Phong's reflect(-l, n)
    phong = np.maximum(np.sum(r * v, axis=-1), 0) ** shininess * 255
    assert np.abs(img[..., 0] - phong).max() > 40  # Phong's model would fail this test


def test_point_light_inverse_square_per_pixel(backend):
    size = 32
    light = np.array([0.3, 1.2, -0.2])
    lights = {"type": "point", "position": light, "intensity": 1.2, "attenuation": "inverse_square"}
    material = {"ambient": [0, 0, 0], "diffuse": [0.8, 0.8, 0.8], "specular": [0, 0, 0]}
    img = levels(backend(top_view(size, lights, material, plane("phong"))))
    to_light = light - pixel_points(size)
    d2 = np.sum(to_light**2, axis=-1)
    n_dot_l = to_light[..., 1] / np.sqrt(d2)
    expected = np.minimum(0.8 * n_dot_l * 1.2 / d2, 1) * 255
    assert np.abs(img - expected[..., None]).max() <= 1.0
    inverse = np.minimum(0.8 * n_dot_l * 1.2 / np.sqrt(d2), 1) * 255
    assert np.abs(img[..., 0] - inverse).max() > 20  # 1/d would fail


def test_gouraud_interpolates_the_vertex_colors(backend):
    size = 48
    vertices = np.array([[-0.9, 0.0, -0.9], [0.9, 0.0, -0.8], [0.1, 0.0, 0.9]])
    normals = unit(np.array([[-0.6, 1.0, 0.0], [0.7, 1.0, -0.2], [0.0, 1.0, 0.8]]))
    light = np.array([-0.5, 1.0, 0.4])
    kd = 0.9
    obj = {"vertices": vertices, "normals": normals, "material": "m", "shading": "gouraud"}
    material = {"ambient": [0.05, 0.05, 0.05], "diffuse": [kd, kd, kd], "specular": [0, 0, 0]}
    img = levels(backend(top_view(size, {"type": "point", "position": light}, material, obj)))

    def lit(points, n):
        return 0.05 + kd * np.maximum(np.sum(n * unit(light - points), axis=-1), 0)

    # Screen-space barycentrics of every pixel center (orthographic: screen-linear = world-linear in x, z).
    p = pixel_points(size)[..., [0, 2]]
    a, b, c = vertices[:, [0, 2]]
    m = np.array([b - a, c - a]).T
    w12 = np.einsum("ij,hwj->hwi", np.linalg.inv(m), p - a)
    bary = np.concatenate([1 - w12.sum(-1, keepdims=True), w12], axis=-1)
    inside = (bary > 0.02).all(axis=-1)
    assert inside.sum() > 300
    expected = (bary @ lit(vertices, normals)) * 255
    assert np.abs(img[inside] - expected[inside][:, None]).max() <= 1.0
    # Lighting each fragment with the interpolated normal instead would be visibly different.
    per_fragment = lit(pixel_points(size), unit(bary @ normals)) * 255
    assert np.abs(img[inside][:, 0] - per_fragment[inside]).max() > 5


@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
def test_non_uniform_scale_uses_the_normal_matrix(backend, shading):
    # A plane (normal +y) rotated 45 degrees about z, then stretched 2x along x: its true normal is
    # (-1, 2, 0) / sqrt(5) (the inverse transpose), so under light straight down n.l = 2 / sqrt(5);
    # the model matrix would give (-2, 1, 0) / sqrt(5), n.l = 1 / sqrt(5).
    obj = {**plane(shading), "size": 0.6,
           "transform": [{"rotate": {"axis": [0, 0, 1], "degrees": 45}}, {"scale": [2, 1, 1]}]}
    light = {"type": "directional", "direction": [0, -1, 0]}
    material = {"ambient": [0, 0, 0], "diffuse": [1, 1, 1], "specular": [0, 0, 0]}
    img = levels(backend(top_view(32, light, material, obj)))
    covered = img[..., 0] > 0
    assert covered.sum() > 100
    assert np.abs(img[covered] - 2 / np.sqrt(5) * 255).max() <= 1.0
    assert abs(1 / np.sqrt(5) * 255 - 2 / np.sqrt(5) * 255) > 100
