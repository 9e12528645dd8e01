"""Numpy twin of wobble.vert: the same push along the normal, in the twins' dtype.

GLSL's sin is only accurate to 2^-11 absolute on lavapipe (Vulkan's precision table), so a vertex may
land a hair away from where numpy puts it: edge pixels can differ, for a named reason.
"""

import numpy as np

from reference.shaders import mat_vec


def vertex(u, attributes, *, key, defines):
    dt = u.clip_from_object.dtype.type
    amplitude = dt(float(defines["AMPLITUDE"]))
    position, normal = attributes["position"], attributes["normal"]
    push = amplitude * np.sin(position[:, 1] * dt(8.0) + u.frame_info[1] * dt(6.2831853))
    p = np.concatenate([position + normal * push[:, None], np.ones((len(position), 1), dt)], axis=1)
    return {
        "gl_Position": mat_vec(u.clip_from_object, p),
        "world_position": mat_vec(u.world_from_object, p)[:, :3],
        "world_normal": mat_vec(u.normal_from_object[:3, :3], normal),
    }
