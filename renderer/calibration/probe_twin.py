"""Twin of probe.vert (renderer calibrate's shader-math probe), through the reference's shader functions, so
that it follows the candidate rule set under test."""

import numpy as np

from reference import gallivm, shaders


def vertex(u, a, *, key, defines):
    p, n = a["position"], a["normal"]
    count = len(p)
    p4 = np.concatenate([p, n[:, :1]], axis=1)
    n4 = np.concatenate([n, p[:, 1:2]], axis=1)
    d = p - n
    math = (shaders.pow(p[:, 1], n[:, 0] * np.float32(100)) + gallivm.exp2(p[:, 2]) * shaders.inversesqrt(p[:, 0])
            + gallivm.log2(p[:, 1]))
    return {
        "gl_Position": np.tile(np.array([[0, 0, 0.5, 1]], np.float32), (count, 1)),
        "world_position": np.stack([shaders.dot(p[:, :2], n[:, :2]), shaders.dot(p4, n4), shaders.dot(p, n)], axis=1),
        "world_normal": shaders.normalize(p),
        "vertex_color": np.stack([np.sqrt(shaders.dot(p, p)), np.sqrt(shaders.dot(d, d)),
                                  shaders.reflect(-p, n)[:, 0], math], axis=1),
    }


def fragment(u, v, *, key, defines):
    return np.ones((len(v["world_position"]), 4), np.float32)
