"""Numpy twin of twist.vert: the same turn about y, in the twins' dtype.

GLSL's sin and cos are only bounded (2^-11 absolute) by Vulkan's precision table, so the twin calls
reference.shaders.sin and cos: `renderer compare` then knows those bounds at each vertex's argument.
"""

import numpy as np

from reference.shaders import cos, mat_vec, sin


def _turned(v, c, s):
    # c * x + s * z, y, c * z - s * x, each product and sum rounded on its own (llvmpipe fuses nothing)
    return np.stack([c * v[:, 0] + s * v[:, 2], v[:, 1], c * v[:, 2] - s * v[:, 0]], axis=1)


def vertex(u, attributes, *, key, defines):
    dt = u.clip_from_object.dtype.type
    position, normal = attributes["position"], attributes["normal"]
    angle = dt(float(defines["TWIST"])) * position[:, 1] + u.frame_info[1]
    c, s = cos(angle), sin(angle)
    p = np.concatenate([_turned(position, c, s), np.ones((len(position), 1), dt)], axis=1)
    return {
        "gl_Position": mat_vec(u.clip_from_object, p),
        "world_position": mat_vec(u.world_from_object, p)[:, :3],
        "world_normal": mat_vec(u.normal_from_object[:3, :3], _turned(normal, c, s)),
        "vertex_color": np.concatenate([np.broadcast_to(u.diffuse[None, :3], (len(p), 3)),
                                        np.ones((len(p), 1), u.diffuse.dtype)], axis=1),
    }
