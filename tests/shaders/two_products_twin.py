"""Twin of two_products.vert: two products plus a further term, x1*y1 + x2*y2 + g, compute as
(x1*y1 + g) + x2*y2 on lavapipe, and dot(a.xy, b.xy) + g the same way where dot sums first component first
(22.3, 25.0), as x1*y1 + (x2*y2 + g) where it sums last first (26.1); every other form as written
(docs/exactness.md, "Two products plus a term").
MUTATION = "as written" (set by tests/test_exactness_rules.py) computes the first form as written too.
"""

import numpy as np

from reference import rules
from reference.shaders import dot, mat_vec

MUTATION = None
f32 = np.float32


def _two_products_plus(p1, p2, g):
    if MUTATION == "as written":
        return (p1 + p2) + g
    return (p1 + g) + p2


def _dot2_plus(p1, p2, g):
    if MUTATION != "as written" and rules.active().dot_last_first:
        return p1 + (p2 + g)
    return _two_products_plus(p1, p2, g)


def vertex(u, attributes, *, key, defines):
    a, b = attributes["position"], attributes["normal"]
    one = np.ones((len(a), 1), f32)
    g = u.ambient[0]
    xx, yy, zz = a[:, 0] * b[:, 0], a[:, 1] * b[:, 1], a[:, 2] * b[:, 2]
    world_position = np.stack([_dot2_plus(xx, yy, g), _two_products_plus(xx, yy, f32(0.37)),
                               dot(a, b) + g], axis=1)  # the generation's dot order, then g
    world_normal = np.stack([(g + xx) + yy, (xx + yy) - g, (xx + yy) + g * b[:, 2]], axis=1)
    color = np.stack([a[:, 0] * b[:, 1] + g, _two_products_plus(zz, u.diffuse[1] * b[:, 0], u.diffuse[0]),
                      np.zeros(len(a), f32), np.ones(len(a), f32)], axis=1)
    return {"gl_Position": mat_vec(u.clip_from_object, np.concatenate([a, one], axis=1)),
            "world_position": world_position, "world_normal": world_normal, "vertex_color": color}
