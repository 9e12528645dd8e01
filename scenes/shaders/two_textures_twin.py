"""Numpy twin of two_textures.frag: the same two samples (lavapipe's sampling), product and lighting."""

import numpy as np

from reference.shaders import normalize, phong, texture


def fragment(u, varyings, *, key, defines, textures):
    f32 = np.float32
    uv = varyings["uv"]
    tiles = f32(float(defines.get("TILES", 6.0)))
    pattern = texture(textures["checker"], uv * tiles)[:, :3] * texture(textures["ramp"], uv)[:, :3]
    lit = phong(u, varyings["world_position"], normalize(varyings["world_normal"]), key=key)
    rgb = lit.astype(f32) * pattern
    return np.concatenate([rgb, np.ones((len(rgb), 1), f32)], axis=1)
