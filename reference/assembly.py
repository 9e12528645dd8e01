"""Primitive assembly: the vertex stream of a draw -> primitives, and the facing/culling rule.

Takes a `DrawGeometry`'s topology and index buffer (or vertex count); hands on `(kind, vertices)` where
kind is "triangle", "line" or "point" and `vertices` is a (P, k) array of positions in the shaded
vertex arrays, in API order, first column = provoking vertex (Vulkan's default provoking-vertex mode is
"first").

Vulkan spec (drawing.adoc, "Primitive Topologies") decides the order: strips alternate (i, i+1, i+2) /
(i, i+2, i+1), fans are (i+1, i+2, 0); `renderer.scene.geometry.triangle_vertex_indices` already
implements them and is reused, so both backends agree by construction. Line strips are (i, i+1).
Primitive restart is off (the backend sets primitiveRestartEnable = FALSE), so 0xFFFFFFFF is an
ordinary (and here out-of-range) index: it raises InputError rather than being guessed at.

Culling (primsrast.adoc, "Basic Polygon Rasterization"): a = -1/2 sum_i (x_i y_{i+1} - x_{i+1} y_i) in
framebuffer coordinates; a > 0 is counter-clockwise, which is front-facing for the backend's
frontFace = COUNTER_CLOCKWISE. lavapipe (llvmpipe lp_setup_tri.c) evaluates that sign on the *snapped*
fixed-point vertices (its `position.area` equals 2a), per post-clip triangle, and drops area == 0; so
`rasterize` calls `cull_mask` with the fixed-point area. lavapipe's draw module additionally culls
triangles that need clipping *before* clipping, from the float determinant of their unclipped window
coordinates (draw_pipe_cull.c); `precull_mask` is that rule.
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
        stream = indices[stream]
    return KINDS[topology], stream.astype(np.int64)


def signed_area_fixed(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """2a (Vulkan's a times two) for (P, 3) int64 snapped framebuffer coordinates: > 0 is counter-clockwise.

    Exact in int64: coordinates are below 2^31 sub-pixels, so each product is below 2^63.
    """
    x0, x1, x2 = x[:, 0], x[:, 1], x[:, 2]
    y0, y1, y2 = y[:, 0], y[:, 1], y[:, 2]
    # -(sum x_i y_{i+1} - x_{i+1} y_i) == (x0-x1)(y2-y0) - (x2-x0)(y0-y1)  (llvmpipe's form)
    return (x0 - x1) * (y2 - y0) - (x2 - x0) * (y0 - y1)


def cull_mask(area2: np.ndarray, cull: str) -> np.ndarray:
    """Which triangles survive: area == 0 never; front = counter-clockwise (a > 0)."""
    if cull == "none":
        return area2 != 0
    if cull == "back":
        return area2 > 0
    if cull == "front":
        return area2 < 0
    raise InputError(f"the reference does not model cull mode '{cull}'")


def precull_mask(window: np.ndarray, cull: str) -> np.ndarray:
    """lavapipe's draw-module cull (draw_pipe_cull.c) of triangles that go on to be clipped.

    `window` (T, 3, >=2) float32 window coordinates of the *unclipped* vertices (x/w scaled, even for
    w <= 0). det = (v0-v2) x (v1-v2) in float32; det == 0 (or NaN) is culled when culling is on; det < 0
    is counter-clockwise in its y-down convention, i.e. front. Only called with cull != "none" (the stage
    is not in the pipeline otherwise).
    """
    with np.errstate(invalid="ignore", over="ignore"):
        ex = window[:, 0, 0] - window[:, 2, 0]
        ey = window[:, 0, 1] - window[:, 2, 1]
        fx = window[:, 1, 0] - window[:, 2, 0]
        fy = window[:, 1, 1] - window[:, 2, 1]
        det = ex * fy - ey * fx
    front = det < 0
    keep = (det != 0) & ~np.isnan(det)
    if cull == "back":
        return keep & front
    if cull == "front":
        return keep & ~front
    return np.ones(len(window), bool)
