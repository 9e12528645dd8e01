"""Numpy twin of checker.frag: the world-space checkerboard over the project's Phong twin."""

import numpy as np

from reference.shaders import normalize, phong


def fragment(u, varyings, *, key, defines):
    dt = u.diffuse.dtype.type
    cell_size = dt(float(defines.get("CELL", 0.25)))
    world_position = varyings["world_position"]
    cell = np.floor(world_position / cell_size).astype(np.int64)
    odd = ((cell[:, 0] + cell[:, 1] + cell[:, 2]) & 1) != 0
    lit = phong(u, world_position, normalize(varyings["world_normal"]), key=key)
    rgb = np.where(odd[:, None], lit, lit * dt(0.35))
    return np.concatenate([rgb, np.ones((len(rgb), 1), dt)], axis=1)
