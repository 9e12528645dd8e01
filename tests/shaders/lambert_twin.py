"""An independent plain-numpy twin of lambert.vert / lambert.frag (no reference.shaders helpers).

Written from what lavapipe computes: a matrix times a vector summed last column first, each product
and sum rounded in float32; dot products in the generation's order (first component first on Mesa 22.3 and
25.0, last first on 26.1: reference.rules says which); normalize(v) = v / sqrt(dot(v, v)).
MUTATION (set by tests/test_compare_twins.py) injects one of the issue's bugs; None is the exact twin.
"""

import numpy as np

from reference import rules

MUTATION = None
f32 = np.float32


def _mat_vec(m, v):
    n = v.shape[1]
    out = m[None, :, n - 1] * v[:, n - 1:n]
    for j in range(n - 2, -1, -1):
        out = m[None, :, j] * v[:, j:j + 1] + out
    return out


def vertex(u, attributes, *, key, defines):
    position, normal = attributes["position"], attributes["normal"]
    p = np.concatenate([position, np.ones((len(position), 1), f32)], axis=1)
    clip = _mat_vec(u.clip_from_object, p)
    if MUTATION == "depth":  # depth + 1e-7 w
        clip[:, 2] = clip[:, 2] + f32(1e-7) * clip[:, 3]
    if MUTATION == "x":  # x + 1/512 pixel
        clip[:, 0] = clip[:, 0] + clip[:, 3] * f32(2.0 / 512.0) / u.frame_info[2]
    colors = np.concatenate([np.broadcast_to(u.diffuse[None, :3], (len(p), 3)), np.ones((len(p), 1), f32)], axis=1)
    return {"gl_Position": clip, "world_position": _mat_vec(u.world_from_object, p)[:, :3],
            "world_normal": _mat_vec(u.normal_from_object[:3, :3], normal), "vertex_color": colors}


def _dot3(a0, a1, a2, b0, b1, b2):
    if rules.active().dot_last_first:
        return a0 * b0 + (a1 * b1 + a2 * b2)
    return (a0 * b0 + a1 * b1) + a2 * b2


def fragment(u, varyings, *, key, defines):
    m = varyings["world_normal"]
    length = np.sqrt(_dot3(m[:, 0], m[:, 1], m[:, 2], m[:, 0], m[:, 1], m[:, 2]))
    n = m / length[:, None]
    light = u.light_vector[0]
    d = np.maximum(_dot3(n[:, 0], n[:, 1], n[:, 2], light[0], light[1], light[2]), f32(0))
    diffuse = u.diffuse[:3] * f32(1.002) if MUTATION == "diffuse" else u.diffuse[:3]
    rgb = u.ambient[None, :3] + diffuse[None, :] * d[:, None]
    if MUTATION == "red":  # +1 level of red on every 10th fragment
        rgb[::10, 0] = rgb[::10, 0] + f32(1.0 / 255.0)
    if MUTATION == "nan":  # NaN in every 7th fragment's green
        rgb[::7, 1] = np.nan
    return np.concatenate([rgb, np.ones((len(rgb), 1), f32)], axis=1)
