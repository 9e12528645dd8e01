"""Host math against worked examples (tier: analytic)."""

import math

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


# Every exact angle: the multiples of 90 degrees, negative and beyond a turn, give matrices of 0 and +-1 only
# (no 6e-17 noise), the right-handed quarter turns worked out by hand: about z, x goes to y; about x, y to z;
# about y, z to x.
QUARTER_TURNS = {0: (1.0, 0.0), 1: (0.0, 1.0), 2: (-1.0, 0.0), 3: (0.0, -1.0)}  # k quarter turns: (cos, sin)
EXACT_ANGLES = [90 * k for k in range(-9, 10)] + [-0.0, 90.0 * 40, -1e3 * 90]


def _by_hand(axis: str, k: int) -> np.ndarray:
    c, s = QUARTER_TURNS[k % 4]
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]  # the plane turned, i towards j
    m = np.eye(4)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


@pytest.mark.parametrize("degrees", EXACT_ANGLES)
@pytest.mark.parametrize("axis, fn, vector", [("x", T.rotate_x, (1, 0, 0)), ("y", T.rotate_y, (0, 1, 0)),
                                              ("z", T.rotate_z, (0, 0, 1))])
def test_rotations_at_every_exact_angle_are_exact(axis, fn, vector, degrees):
    k = int(round(degrees / 90))
    expected = _by_hand(axis, k)
    assert np.array_equal(fn(degrees), expected)
    assert np.array_equal(T.rotate(vector, degrees), expected)
    assert np.array_equal(T.rotate([-v for v in vector], degrees), _by_hand(axis, -k))  # the other way round
    assert np.array_equal(T.rotate([5 * v for v in vector], degrees), expected)  # the axis' length is no matter


def test_quarter_turns_move_the_axes_the_right_handed_way():
    points = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1]], np.float64)
    for fn, frm, to in ((T.rotate_z, 0, 1), (T.rotate_x, 1, 2), (T.rotate_y, 2, 0)):
        assert np.array_equal(T.transform_points(fn(90), points[frm:frm + 1])[0, :3], points[to])
        assert np.array_equal(T.transform_points(fn(-90), points[to:to + 1])[0, :3], points[frm])
        assert np.array_equal(T.transform_points(fn(270), points[frm:frm + 1])[0, :3], -points[to])


def test_angles_between_the_exact_ones_use_the_circle_functions():
    rng = np.random.default_rng()
    for degrees in [45.0, -30.0, 89.999, 90.001, 269.5, *rng.uniform(-1000, 1000, 50)]:
        r = math.radians(degrees)
        expected = np.array([[math.cos(r), -math.sin(r)], [math.sin(r), math.cos(r)]])
        np.testing.assert_allclose(T.rotate_z(degrees)[:2, :2], expected, atol=1e-12)
        axis = rng.normal(size=3)
        m = T.rotate(axis, degrees)[:3, :3]
        np.testing.assert_allclose(m @ m.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(m @ (axis / np.linalg.norm(axis)), axis / np.linalg.norm(axis), atol=1e-12)
        assert np.linalg.det(m) == pytest.approx(1.0)


def test_a_scene_rotation_by_minus_ninety_is_exact():
    from renderer.scene import parse_scene

    text = ('[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = "perspective"\neye = [0, 0, 3]\n'
            'target = [0, 0, 0]\nfov_y = 45\nnear = 0.1\nfar = 10\n[[objects]]\nmesh = "cube"\n'
            "transform = [{rotate = {axis = [0, 0, 1], degrees = -90}}, {rotate = [[1, 0, 0], 270]}]\n")
    m = parse_scene(text, "s.toml").objects[0].world_from_object
    assert np.array_equal(m, _by_hand("x", 3) @ _by_hand("z", -1))


def test_look_at_keeps_the_world_up_up_and_the_frame_right_handed():
    # Worked by hand: from +x looking at the origin, the camera's right is world -z, its up world +y, and it
    # looks down its -z, which is world -x.
    v = T.look_at([5, 0, 0], [0, 0, 0], [0, 1, 0])
    assert np.array_equal(v[:3, :3], np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]], np.float64))
    assert np.array_equal(v[:3, 3], [0, 0, -5])
    rng = np.random.default_rng()
    for _ in range(50):
        eye, target, up = rng.normal(size=3) * 4, rng.normal(size=3), rng.normal(size=3)
        r = T.look_at(eye, target, up)[:3, :3]
        assert np.linalg.det(r) == pytest.approx(1.0)  # a rotation, not a mirror
        forward = (target - eye) / np.linalg.norm(target - eye)
        if abs(np.dot(forward, up)) < 0.99 * np.linalg.norm(up):
            assert (r @ up)[1] > 0 and abs((r @ up)[0]) < 1e-9 * np.linalg.norm(up) + 1e-12  # up stays up
