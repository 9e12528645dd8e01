"""Twin of stripes.frag (with lambert.vert's vertex twin): sin through reference.shaders, so that
renderer compare knows Vulkan's bound on it. ERROR (set by the tests) is added to every sin result, GREEN_ERROR
to green, which does not depend on the sin."""

from pathlib import Path

import numpy as np

from reference.shaders import load_twin, sin

ERROR = 0.0
GREEN_ERROR = 0.0
f32 = np.float32


def vertex(u, attributes, *, key, defines):
    lambert = load_twin(Path(__file__).with_name("lambert_twin.py"), "vertex")
    return lambert(u, attributes, key=key, defines=defines)


def fragment(u, varyings, *, key, defines):
    s = sin(varyings["world_position"][:, 0] * f32(23.0)) + f32(ERROR)
    r = f32(0.5) + f32(0.5) * s
    gb = np.broadcast_to(u.diffuse[None, 1:3] + np.array([GREEN_ERROR, 0], f32), (len(r), 2))
    return np.concatenate([r[:, None], gb, np.ones((len(r), 1), f32)], axis=1)
