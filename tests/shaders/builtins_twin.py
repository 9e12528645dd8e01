"""Twin of builtins.vert / builtins.frag (tests/test_gallivm.py): the same built-ins through reference."""

import numpy as np

from reference import gallivm, shaders


def vertex(u, a, *, key, defines):
    p, n = a["position"], a["normal"]
    count = len(p)
    return {
        "gl_Position": np.tile(np.array([[0, 0, 0.5, 1]], np.float32), (count, 1)),
        "world_position": np.stack([shaders.inversesqrt(p[:, 0]), shaders.pow(p[:, 1], n[:, 0] * np.float32(100)),
                                    shaders.dot(p, n)], axis=1),
        "world_normal": shaders.normalize(p),
        "vertex_color": np.stack([gallivm.exp2(p[:, 2]), gallivm.log2(p[:, 1]),
                                  p[:, 0] * shaders.inversesqrt(p[:, 1]), shaders.reflect(-p, n)[:, 0]], axis=1),
    }


def fragment(u, v, *, key, defines):
    return np.ones((len(v["world_position"]), 4), np.float32)
