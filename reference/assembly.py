"""Assembly stage: the vertex stream of a draw -> primitives.

Takes a `DrawGeometry`'s topology and index buffer (or vertex count); hands on `(kind, vertices)` where
kind is "triangle", "line" or "point" and `vertices` is a (P, k) array of positions in the shaded
vertex arrays, in API order, first column = provoking vertex (Vulkan's default provoking-vertex mode is
"first").

Vulkan spec (drawing.adoc, "Primitive Topologies") decides the order: strips alternate (i, i+1, i+2) /
(i, i+2, i+1), fans are (i+1, i+2, 0); `renderer.scene.geometry.triangle_vertex_indices` already
implements them and is reused, so both backends agree by construction. Line strips are (i, i+1).
Primitive restart is off (the backend sets primitiveRestartEnable = FALSE), so 0xFFFFFFFF is an
ordinary (and here out-of-range) index: it raises InputError rather than being guessed at.

Facing and culling are the rasterize stage's (rasterize.py): lavapipe decides them on the snapped
post-clip triangles.
"""

from __future__ import annotations

import numpy as np

from renderer.errors import InputError
from renderer.scene.geometry import DrawGeometry, triangle_vertex_indices

KINDS = {"triangle_list": "triangle", "triangle_strip": "triangle", "triangle_fan": "triangle",
         "line_list": "line", "line_strip": "line", "point_list": "point"}


def assemble(geometry: DrawGeometry) -> tuple[str, np.ndarray]:
    """(kind, (P, k) int64 vertex numbers) for every primitive of the draw, in API order."""
    topology = geometry.topology
    if topology not in KINDS:
        raise InputError(f"the reference does not model topology '{topology}'")
    count = geometry.vertex_count
    if topology.startswith("triangle"):
        stream = triangle_vertex_indices(topology, count)
    elif topology == "line_list":
        stream = np.arange(count - count % 2).reshape(-1, 2)
    elif topology == "line_strip":
        i = np.arange(max(count - 1, 0))
        stream = np.stack([i, i + 1], axis=-1)
    else:
        stream = np.arange(count).reshape(-1, 1)
    if geometry.indices is not None:
        indices = geometry.indices.astype(np.int64)
        if len(indices) and indices.max() >= len(geometry.positions):
            raise InputError(f"index {int(indices.max())} is out of range for {len(geometry.positions)} "
                             "vertices (primitive restart is disabled)")
        stream = indices.take(stream)  # take: several times faster than fancy indexing with a 2-D index
    return KINDS[topology], stream.astype(np.int64)
