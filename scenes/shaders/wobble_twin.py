"""Numpy twin of wobble.vert: the same push along the normal, in the twins' dtype.

GLSL's sin is only bounded to 2^-11 absolute by Vulkan's precision table, so the twin calls
reference.shaders.sin: `renderer compare` then knows that bound at each vertex's argument (on lavapipe
22.3 the result is in fact numpy's, bit for bit).
"""

import numpy as np

from reference.shaders import mat_vec, sin


def vertex(u, attributes, *, key, defines):
    dt = u.clip_from_object.dtype.type
    amplitude = dt(float(defines["AMPLITUDE"]))
    position, normal = attributes["position"], attributes["normal"]
    push = amplitude * sin(position[:, 1] * dt(8.0) + u.frame_info[1] * dt(6.2831853))
    p = np.concatenate([position + normal * push[:, None], np.ones((len(position), 1), dt)], axis=1)
    return {
        "gl_Position": mat_vec(u.clip_from_object, p),
        "world_position": mat_vec(u.world_from_object, p)[:, :3],
        "world_normal": mat_vec(u.normal_from_object[:3, :3], normal),
        # Read by the built-in fragment stage of Gouraud, flat and unlit objects: the shader's plain color.
        "vertex_color": np.concatenate([np.broadcast_to(u.diffuse[None, :3], (len(p), 3)),
                                        np.ones((len(p), 1), u.diffuse.dtype)], axis=1),
    }
