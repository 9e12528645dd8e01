"""Numpy twin of normals.frag: the unit normal mapped from [-1, 1] to [0, 1]."""

import numpy as np

from reference.shaders import normalize


def fragment(u, varyings, *, key, defines):
    dt = u.diffuse.dtype.type
    n = normalize(varyings["world_normal"])
    rgb = n * dt(0.5) + dt(0.5)
    return np.concatenate([rgb, np.ones((len(rgb), 1), dt)], axis=1)
