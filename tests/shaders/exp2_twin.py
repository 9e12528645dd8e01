"""Twin of exp2.vert: exp2 through reference.shaders (compare knows its bound) in vertex_color only.

Z_ULPS (set by tests/test_compare_twins.py) moves gl_Position.z up by that many float32 ulps: an output
that does not depend on the exp2 call, so no built-in budget may cover it.
"""

import numpy as np

from reference.shaders import exp2, mat_vec

Z_ULPS = 0
f32 = np.float32


def vertex(u, attributes, *, key, defines):
    dt = u.clip_from_object.dtype.type
    position = attributes["position"]
    p = np.concatenate([position, np.ones((len(position), 1), dt)], axis=1)
    clip = mat_vec(u.clip_from_object, p)
    for _ in range(Z_ULPS):
        clip[:, 2] = np.nextafter(clip[:, 2], dt(np.inf))
    gb = np.broadcast_to(u.diffuse[None, 1:3], (len(p), 2))
    color = np.concatenate([(exp2(position[:, 0]) * dt(0.25))[:, None], gb, np.ones((len(p), 1), dt)], axis=1)
    return {"gl_Position": clip, "world_position": mat_vec(u.world_from_object, p)[:, :3],
            "world_normal": mat_vec(u.normal_from_object[:3, :3], attributes["normal"]), "vertex_color": color}
