"""Numpy twin of toon.frag: the same bands and rim, over arrays of fragments (GLSL names kept)."""

import numpy as np

from reference.shaders import dot, normalize


def fragment(u, varyings, *, key, defines):
    dt = u.diffuse.dtype.type
    bands = int(defines.get("BANDS", 3))
    world_position = varyings["world_position"]
    n = normalize(varyings["world_normal"])
    light = u.light_vector[0]
    if light[3] != 0:
        l = normalize(light[None, :3] - world_position)
    else:
        l = np.broadcast_to(light[None, :3], world_position.shape)
    n_dot_l = np.maximum(dot(n, l), dt(0))
    band = np.floor(n_dot_l * dt(bands)) / dt(bands - 1)
    v = normalize(u.camera_position[None, :3] - world_position)
    rim = np.where(dot(n, v) < dt(0.25), dt(0), dt(1))
    rgb = u.diffuse[None, :3] * (np.minimum(band, dt(1)) * rim)[:, None] + u.ambient[None, :3]
    return np.concatenate([rgb, np.ones((len(rgb), 1), dt)], axis=1)
