"""Visibility: per object, what of it the scene can show, decided once for both executors.

Takes a `Scene`, one of its objects and its `DrawGeometry`; hands on a `Visibility`: the cull mode the
rasterize stage applies to the object (`[render] cull`, with "auto" resolved here) and, for an object
entirely outside the view volume, why it is not drawn at all. `renderer.scene.prepared` puts it in each
object's `PipelineKey` (the cull mode) and in the `FrameKey` (every object's decision, for --explain);
the Vulkan executor leaves skipped objects out of the command buffer and the reference leaves them out
of its tiles, so both draw the same thing.

Both tests are conservative, on the corners of the object's bounding box (its float32 vertices'),
transformed in float64 with a margin far beyond float32's (and fp16's) rounding of gl_Position:

- skipped: every corner outside the same clip plane (x or y beyond +-w with 2 pixels to spare, z below
  0 or beyond w). The clip volume is convex and the box's image is the hull of its corners, so no vertex,
  hence no primitive, point or line, reaches a sample.
- cull = "auto": back faces are culled when the mesh is closed and consistently wound
  (`geometry.closed_winding`), the depth test is on, the box lies entirely beyond the near plane (so the
  eye, or for an orthographic camera every ray's start on the near plane, is outside the mesh) and the
  object's own program draws it (no custom shader: a vertex shader may move vertices anywhere, a fragment
  shader may discard) and its material is not transparent (blended, its back faces show). Then every
  sample a back face covers is covered by a nearer front face too, and only a depth rounding could have
  let the back face win. "Back" follows the orientation of
  clip_from_object (a mirroring transform flips the winding) and the mesh's own winding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import CORNERS, DrawGeometry, closed_winding
from .model import Scene, SceneObject

# The margin of both tests, relative to the size of the terms of each clip coordinate: fp16 built-in
# shaders round gl_Position to 2^-11, float32 to 2^-24; 1% is far beyond either.
RELATIVE_MARGIN = 1e-2
PIXEL_MARGIN = 2.0  # a point or line reaches half a pixel past its vertex; twice that and more


@dataclass(frozen=True)
class Visibility:
    """One object's decision: the cull mode it is rasterized with, and why it is not drawn (or None)."""

    name: str
    cull: str  # "none" | "back" | "front"
    why: str  # how the cull mode was chosen
    skipped: str | None = None


def decide_all(scene: Scene, geometries, capture: bool = False) -> list[Visibility]:
    """Every object's decision in `scene` (its geometries in order). A capture frame (renderer compare) draws
    every object: each stage of each object is compared, and the reference's own skip is then checked
    against what the GPU drew."""
    out = scene.output
    clip_from_world = scene.clip_from_world()
    # The near plane without reversed_z's flip: z >= 0 is its far side whichever way depth runs.
    unreversed = scene.camera.clip_from_view(out.width, out.height) @ scene.view_from_world()
    return [decide(scene, obj, g, capture, clip_from_world, unreversed)
            for obj, g in zip(scene.objects, geometries, strict=True)]


def decide(scene: Scene, obj: SceneObject, geometry: DrawGeometry, capture: bool, clip_from_world: np.ndarray,
           unreversed: np.ndarray) -> Visibility:
    """`obj`'s decision; `unreversed`: clip_from_world without reversed_z's flip."""
    setting = scene.render.cull
    custom_vertex = obj.shader is not None and obj.shader.vertex is not None
    corners = _corners(geometry)
    skipped = None
    if not capture and not custom_vertex and corners is not None:
        skipped = _outside(clip_from_world @ obj.world_from_object, corners, scene.output)
    if setting != "auto":
        return Visibility(obj.name, setting, "as [render] cull says", skipped)
    cull, why = _auto(scene, obj, geometry, corners, unreversed @ obj.world_from_object)
    return Visibility(obj.name, cull, why, skipped)


def _corners(geometry: DrawGeometry) -> np.ndarray | None:
    """(8, 4) homogeneous corners of the bounding box of the vertices the GPU reads; None without any."""
    if geometry.bounds is None:
        return None
    lo, hi = geometry.bounds
    return np.concatenate([np.where(CORNERS, hi, lo), np.ones((8, 1))], axis=1)


def _clip(clip_from_object: np.ndarray, corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The corners in clip space, and per coordinate a bound on the GPU's rounding of it."""
    clip = corners @ clip_from_object.T
    return clip, RELATIVE_MARGIN * (np.abs(corners) @ np.abs(clip_from_object).T)


PLANES = ("left", "right", "bottom", "top", "near", "far")


def _outside(clip_from_object: np.ndarray, corners: np.ndarray, output) -> str | None:
    """The clip plane every corner is beyond (with the margins), or None."""
    if not np.isfinite(clip_from_object).all():
        return None
    clip, err = _clip(clip_from_object, corners)
    x, y, z, w = clip.T
    ex, ey, ez, ew = err.T
    mx, my = 1 + 2 * PIXEL_MARGIN / output.width, 1 + 2 * PIXEL_MARGIN / output.height
    # Each plane's value is >= 0 inside; an object is skipped when all eight are below minus their error.
    values = (x + mx * w, mx * w - x, y + my * w, my * w - y, z, w - z)
    errors = (ex + mx * ew, ex + mx * ew, ey + my * ew, ey + my * ew, ez, ez + ew)
    for plane, value, error in zip(PLANES, values, errors, strict=True):
        if (value < -error).all():
            return f"outside the view volume: every corner of its bounding box is beyond the {plane} plane"
    return None


def _auto(scene: Scene, obj: SceneObject, geometry: DrawGeometry, corners, clip_from_object) -> tuple[str, str]:
    """cull = "auto": the mode and the reason, "none" unless back faces provably never show."""
    if corners is None:
        return "none", "auto: no vertices"
    if not geometry.topology.startswith("triangle"):
        return "none", "auto: not triangles"
    if obj.shader is not None:
        return "none", "auto: a custom shader draws it (it may move vertices or discard fragments)"
    if obj.material.transparent:
        return "none", "auto: transparent (its back faces show through its front faces)"
    if not scene.render.depth_test:
        return "none", "auto: depth_test = false (a back face drawn later would be seen)"
    winding = closed_winding(obj.mesh)
    if winding == 0:
        return "none", "auto: the mesh is not closed and consistently wound"
    clip, err = _clip(clip_from_object, corners)
    if not ((clip[:, 2] > err[:, 2]) & (clip[:, 3] > err[:, 3])).all():
        return "none", "auto: the near plane may cut its bounding box"
    # The map to window space keeps or flips orientation with the sign of the determinant (perspective:
    # the Jacobian of the divide by w is det / w^4); with a positive one, counter-clockwise outside is front.
    determinant = np.linalg.det(clip_from_object)
    if not np.isfinite(determinant) or determinant == 0:
        return "none", "auto: its transform is degenerate"
    if (determinant > 0) == (winding > 0):
        return "back", "auto: closed, seen from outside"
    return "front", "auto: closed, seen from outside, wound clockwise or mirrored"
