"""Host math against worked examples (tier: analytic)."""

import numpy as np
import pytest

from renderer.scene import transforms as T

pytestmark = pytest.mark.analytic  # the test tier (tests/conftest.py: every test has one)


def test_scale_then_translate_differs_from_translate_then_scale():
    p = np.array([[1.0, 0.0, 0.0]])
    s, t = T.scale(2.0), T.translate([3.0, 0.0, 0.0])
    # Scale first: 1 -> 2, then +3 -> 5. Translate first: 1 -> 4, then x2 -> 8.
    assert T.transform_points(T.compose(s, t), p)[0, :3] == pytest.approx([5, 0, 0])
    assert T.transform_points(T.compose(t, s), p)[0, :3] == pytest.approx([8, 0, 0])
    assert T.compose(s, t) == pytest.approx(t @ s)


@pytest.mark.parametrize("axis, fn", [((1, 0, 0), T.rotate_x), ((0, 1, 0), T.rotate_y), ((0, 0, 1), T.rotate_z)])
@pytest.mark.parametrize("degrees", [0, 30, 90, 137.5, -45, 270])
def test_rodrigues_matches_axis_rotations(axis, fn, degrees):
    assert T.rotate(axis, degrees) == pytest.approx(fn(degrees), abs=1e-12)


def test_rotation_is_right_handed():
    # +90 degrees about z takes x to y; about x takes y to z; about y takes z to x.
    assert T.transform_points(T.rotate_z(90), [[1, 0, 0]])[0, :3] == pytest.approx([0, 1, 0])
    assert T.transform_points(T.rotate_x(90), [[0, 1, 0]])[0, :3] == pytest.approx([0, 0, 1])
    assert T.transform_points(T.rotate_y(90), [[0, 0, 1]])[0, :3] == pytest.approx([1, 0, 0])


def test_arbitrary_axis_rotation_keeps_axis_and_length():
    axis = np.array([1.0, 2.0, -0.5])
    r = T.rotate(axis, 71)
    assert T.transform_directions(r, [axis])[0] == pytest.approx(axis)
    v = np.array([[0.3, -1.0, 2.0]])
    assert np.linalg.norm(T.transform_directions(r, v)) == pytest.approx(np.linalg.norm(v))
    assert np.linalg.det(r[:3, :3]) == pytest.approx(1.0)


def test_points_translate_directions_do_not():
    t = T.translate([1, 2, 3])
    assert T.transform_points(t, [[0, 0, 0]])[0] == pytest.approx([1, 2, 3, 1])
    assert T.transform_directions(t, [[1, 0, 0]])[0] == pytest.approx([1, 0, 0])


def test_look_at_is_a_change_of_orthonormal_basis():
    eye, target = np.array([3.0, 4.0, 5.0]), np.array([0.0, 1.0, 0.0])
    v = T.look_at(eye, target, [0, 1, 0])
    r = v[:3, :3]
    assert r @ r.T == pytest.approx(np.eye(3), abs=1e-12)
    assert T.transform_points(v, [eye])[0, :3] == pytest.approx([0, 0, 0], abs=1e-12)
    # The target lies straight ahead, on the camera's -z axis.
    ahead = T.transform_points(v, [target])[0, :3]
    assert ahead[:2] == pytest.approx([0, 0], abs=1e-12)
    assert ahead[2] == pytest.approx(-np.linalg.norm(target - eye))


def _ndc(m, points):
    clip = T.transform_points(m, points)
    return clip[:, :3] / clip[:, 3:]


def test_frustum_corners_land_on_clip_volume_corners():
    l, r, b, t, n, f = -2.0, 1.0, -0.5, 1.5, 0.5, 20.0
    m = T.frustum(l, r, b, t, n, f)
    k = f / n  # far-plane corners are the near ones scaled by f/n
    corners = [[l, b, -n], [r, t, -n], [l, t, -n], [r, b, -n],
               [l * k, b * k, -f], [r * k, t * k, -f]]
    expected = [[-1, 1, 0], [1, -1, 0], [-1, -1, 0], [1, 1, 0], [-1, 1, 1], [1, -1, 1]]
    # Vulkan: y points down, so view "top" is ndc y = -1; depth runs 0 (near) to 1 (far).
    assert _ndc(m, corners) == pytest.approx(np.array(expected, dtype=float), abs=1e-12)


def test_perspective_fov_form_equals_frustum_form():
    m = T.perspective(90.0, 2.0, 1.0, 10.0)
    assert m == pytest.approx(T.frustum(-2, 2, -1, 1, 1, 10), abs=1e-12)
    assert _ndc(m, [[0, 1, -1]])[0, 1] == pytest.approx(-1.0)  # 45 degrees up hits the top edge


def test_orthographic_box_corners():
    m = T.orthographic(-4, 2, -1, 3, 1, 11)
    got = _ndc(m, [[-4, -1, -1], [2, 3, -11]])
    assert got == pytest.approx(np.array([[-1, 1, 0], [1, -1, 1]], dtype=float), abs=1e-12)


def test_clip_from_screen_maps_pixels_to_ndc():
    m = T.clip_from_screen(200, 100)
    assert _ndc(m, [[0, 0, 0.25], [200, 100, 1.0], [100, 50, 0.0]]) == pytest.approx(
        np.array([[-1, -1, 0.25], [1, 1, 1.0], [0, 0, 0.0]]), abs=1e-12)


def test_normal_matrix_keeps_normals_perpendicular_under_nonuniform_scale():
    m = T.compose(T.scale([1.0, 4.0, 1.0]), T.rotate([1, 1, 0], 30))
    tangent, normal = np.array([1.0, -1.0, 0.0]), np.array([1.0, 1.0, 0.0])
    t2 = T.transform_directions(m, [tangent])[0]
    n2 = normal @ T.normal_matrix(m).T
    assert np.dot(t2, n2) == pytest.approx(0.0, abs=1e-12)
    # The plain matrix would not: that is why the inverse transpose exists.
    assert abs(np.dot(t2, T.transform_directions(m, [normal])[0])) > 1.0


def test_zero_rotation_axis_is_rejected():
    with pytest.raises(ValueError):
        T.rotate([0, 0, 0], 10)
