"""The prepared scene: everything both executors derive from a `Scene` before drawing, made once.

Takes a `Scene`; hands on a `PreparedScene`: per object the `DrawGeometry` (geometry.prepare), its
`PipelineKey` (with the cull mode visibility.decide chose), its packed object uniform block and whether it is
drawn at all, plus the packed frame block and the `FrameKey`. The
Vulkan executor (renderer/vulkan), the reference (reference/), `renderer compare`, the edge masks, batch and the
API all take it, so one `renderer compare` prepares each object's geometry exactly once, and both sides
read the very same arrays and uniform bytes. The refusals of geometry the GPU cannot draw right
(geometry.check_clip_range) run here, once.

The keys of a capture frame (renderer compare) differ from a plain frame's only in `ProgramKey.capture`:
`with_capture` gives the other set without preparing the geometry again. `with_scene` is another frame of
the same geometry (a sequence, renderer watch): the uniform blocks and keys are made again, the geometry
is kept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import layouts
from . import geometry as _geometry
from . import visibility
from .geometry import DrawGeometry
from .model import Scene, SceneObject
from .variant import FrameKey, PipelineKey, frame_key, pipeline_key


@dataclass(eq=False)
class PreparedObject:
    """One object of the scene as a backend draws it."""

    index: int
    source: SceneObject
    geometry: DrawGeometry
    key: PipelineKey
    block: np.ndarray  # layouts.OBJECT_BLOCK, 1-element structured array (the bytes the GPU reads)
    skipped: str | None = None  # why neither executor draws it (visibility.py), or None


@dataclass(eq=False)
class PreparedScene:
    """A scene ready to draw: its objects prepared, the frame block filled, the frame key."""

    scene: Scene
    objects: tuple[PreparedObject, ...]
    frame_block: np.ndarray  # layouts.FRAME_BLOCK, 1-element structured array
    key: FrameKey
    capture: bool = False

    @property
    def geometries(self) -> list[DrawGeometry]:
        return [o.geometry for o in self.objects]

    @property
    def keys(self) -> list[PipelineKey]:
        return [o.key for o in self.objects]

    def with_capture(self, capture: bool) -> PreparedScene:
        """The same geometry and uniform blocks (shared, not copied) with the keys of a capture (or a plain)
        frame."""
        if capture == self.capture:
            return self
        return _build(self.scene, self.geometries, capture, self.frame_block, [o.block for o in self.objects],
                      checked=True)

    def with_scene(self, scene: Scene) -> PreparedScene:
        """Another frame of this geometry: `scene` must have objects of the same meshes and shading."""
        return prepare_scene(scene, self.capture, self.geometries)


def prepare_scene(scene: Scene, capture: bool = False,
                  geometries: list[DrawGeometry] | None = None) -> PreparedScene:
    """Prepare `scene` (refusing geometry beyond float32's or the clipper's range); `geometries`: the
    scene's prepared geometry when the caller already has it (another frame of the same meshes)."""
    if geometries is None:
        geometries = [_geometry.prepare(obj) for obj in scene.objects]
    return _build(scene, geometries, capture)


def _build(scene: Scene, geometries, capture: bool, frame_block=None, object_blocks=None,
           checked: bool = False) -> PreparedScene:
    if not checked:
        _geometry.check_clip_range(scene, geometries)
    if frame_block is None:
        frame_block = layouts.pack_frame(scene)
        object_blocks = [layouts.pack_object(scene, obj) for obj in scene.objects]
    draws = visibility.decide_all(scene, geometries, capture)
    objects = tuple(PreparedObject(i, obj, g, pipeline_key(scene, obj, g, capture, d.cull), block, d.skipped)
                    for i, (obj, g, block, d) in enumerate(zip(scene.objects, geometries, object_blocks, draws,
                                                               strict=True)))
    drawn = [o.key for o in objects if not o.skipped]  # a skipped object needs no pipeline
    return PreparedScene(scene, objects, frame_block, frame_key(scene, drawn, capture, draws), capture)


def as_prepared(scene: Scene | PreparedScene, capture: bool = False) -> PreparedScene:
    """`scene` prepared (a `PreparedScene` is taken as it is, with the keys of `capture`)."""
    if isinstance(scene, PreparedScene):
        return scene.with_capture(capture)
    return prepare_scene(scene, capture)
