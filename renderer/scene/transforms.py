"""Host-side 4x4 homogeneous transforms, in float64.

Column vectors: a point p maps to M @ [x, y, z, 1], a direction to M @ [x, y, z, 0].
Composition reads right to left, so `clip_from_world = clip_from_view @ view_from_world`.
Projections target Vulkan's clip volume: x, y in [-w, w] with y pointing down in
framebuffer space, z in [0, w]. Everything here is float64; the backends convert once
to what the GPU (or the float32 reference) receives.
"""

from __future__ import annotations

import math

import numpy as np


def identity() -> np.ndarray:
    return np.eye(4)


def translate(t) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = t
    return m


def scale(s) -> np.ndarray:
    s = np.broadcast_to(np.asarray(s, dtype=np.float64), (3,))
    return np.diag([s[0], s[1], s[2], 1.0])


def rotate_x(degrees: float) -> np.ndarray:
    c, s = _cos_sin(degrees)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]], dtype=np.float64)


def rotate_y(degrees: float) -> np.ndarray:
    c, s = _cos_sin(degrees)
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]], dtype=np.float64)


def rotate_z(degrees: float) -> np.ndarray:
    c, s = _cos_sin(degrees)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=np.float64)


def unit(v) -> np.ndarray:
    """`v` / |v| in float64, exact in direction for any finite non-zero `v`: scaled by its largest component
    first, since |v|^2 underflows to 0 for [1e-300, 0, -1e-300] (NaN) and overflows for 1e200."""
    v = np.asarray(v, dtype=np.float64)
    with np.errstate(over="ignore", under="ignore"):
        length = np.linalg.norm(v)
    if 1e-150 < length < 1e150:  # |v|^2 is exact enough here: the plain quotient, as it always was
        return v / length
    scale = np.abs(v).max(initial=0.0)
    if not (scale > 0 and np.isfinite(scale)):
        raise ValueError("must be a finite non-zero vector")
    v = v / scale
    return v / np.sqrt(np.dot(v, v))


def rotate(axis, degrees: float) -> np.ndarray:
    """Right-handed rotation about an arbitrary axis (Rodrigues' formula)."""
    try:
        k = unit(axis)
    except ValueError:
        raise ValueError("rotation axis must be non-zero") from None
    c, s = _cos_sin(degrees)
    # K is the cross-product matrix: K @ v == cross(k, v).
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    r = np.eye(3) + s * kx + (1 - c) * (kx @ kx)
    m = np.eye(4)
    m[:3, :3] = r
    return m


def _cos_sin(degrees: float) -> tuple[float, float]:
    # Exact values at multiples of 90 degrees keep axis rotations free of 6e-17 noise.
    d = float(degrees) % 360.0
    exact = {0.0: (1.0, 0.0), 90.0: (0.0, 1.0), 180.0: (-1.0, 0.0), 270.0: (0.0, -1.0)}
    if d in exact:
        return exact[d]
    r = math.radians(d)
    return math.cos(r), math.sin(r)


def compose(*transforms: np.ndarray) -> np.ndarray:
    """Apply `transforms` in the order given: the first acts first on the vertices."""
    m = np.eye(4)
    for t in transforms:
        m = t @ m
    return m


def look_at(eye, target, up) -> np.ndarray:
    """view_from_world: a change of orthonormal basis to a right-handed camera frame.

    The camera looks down its -z axis, x to the right, y up (as in a graphics course);
    the projection flips y for Vulkan's y-down framebuffer.
    """
    eye = np.asarray(eye, dtype=np.float64)
    forward = np.asarray(target, dtype=np.float64) - eye
    f_len = np.linalg.norm(forward)
    if not f_len > 0:
        raise ValueError("eye and target coincide")
    forward /= f_len
    right = np.cross(forward, np.asarray(up, dtype=np.float64))
    r_len = np.linalg.norm(right)
    if not r_len > 1e-12:
        raise ValueError("up is parallel to the viewing direction")
    right /= r_len
    true_up = np.cross(right, forward)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = right, true_up, -forward
    m[:3, 3] = -(m[:3, :3] @ eye)
    return m


def frustum(left: float, right: float, bottom: float, top: float, near: float, far: float) -> np.ndarray:
    """clip_from_view for a perspective frustum, bounds given on the near plane (view y up).

    Maps view z = -near to depth 0 and z = -far to depth 1, and flips y so that view
    "up" is framebuffer row 0.
    """
    m = np.zeros((4, 4))
    m[0, 0] = 2 * near / (right - left)
    m[0, 2] = (right + left) / (right - left)
    m[1, 1] = -2 * near / (top - bottom)
    m[1, 2] = -(top + bottom) / (top - bottom)
    m[2, 2] = far / (near - far)
    m[2, 3] = near * far / (near - far)
    m[3, 2] = -1.0
    return m


def perspective(fov_y_degrees: float, aspect: float, near: float, far: float) -> np.ndarray:
    """clip_from_view for a symmetric frustum with vertical field of view `fov_y_degrees`."""
    top = near * math.tan(math.radians(fov_y_degrees) / 2)
    right = top * aspect
    return frustum(-right, right, -top, top, near, far)


def orthographic(left: float, right: float, bottom: float, top: float, near: float, far: float) -> np.ndarray:
    """clip_from_view for a box; view z = -near -> depth 0, z = -far -> depth 1, y flipped."""
    m = np.eye(4)
    m[0, 0] = 2 / (right - left)
    m[0, 3] = -(right + left) / (right - left)
    m[1, 1] = -2 / (top - bottom)
    m[1, 3] = (top + bottom) / (top - bottom)
    m[2, 2] = -1 / (far - near)
    m[2, 3] = -near / (far - near)
    return m


def clip_from_screen(width: int, height: int) -> np.ndarray:
    """For the "screen" camera: pixel x, y (origin top-left, y down) and depth z in [0, 1]."""
    m = np.eye(4)
    m[0, 0] = 2 / width
    m[0, 3] = -1.0
    m[1, 1] = 2 / height
    m[1, 3] = -1.0
    return m


def normal_matrix(world_from_object: np.ndarray) -> np.ndarray:
    """The inverse transpose of the upper 3x3: keeps normals perpendicular under non-uniform scale."""
    return np.linalg.inv(world_from_object[:3, :3]).T


def transform_points(m: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (N, 3), w = 1, to homogeneous (N, 4)."""
    p = np.asarray(points, dtype=np.float64)
    return p @ m[:, :3].T + m[:, 3]


def transform_directions(m: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Directions (N, 3), w = 0: translation does not apply."""
    return np.asarray(directions, dtype=np.float64) @ m[:3, :3].T
