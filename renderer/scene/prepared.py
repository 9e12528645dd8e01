"""The prepared scene: everything both executors derive from a `Scene` before drawing, made once.

Takes a `Scene`; hands on a `PreparedScene`: per object the `DrawGeometry` (geometry.prepare), its
`PipelineKey` (with the cull mode visibility.decide chose), its packed object uniform block and whether it is
drawn at all, plus the packed frame block and the `FrameKey`. The
Vulkan executor (renderer/vulkan), the reference (reference/), `renderer compare`, the edge masks, batch and the
API all take it, so one `renderer compare` prepares each object's geometry exactly once, and both sides
read the very same arrays and uniform bytes. The refusals of geometry the GPU cannot draw right
(geometry.check_clip_range) run here, once.

The keys of a capture frame (renderer compare) differ from a plain frame's only in `ProgramKey.capture`:
`with_capture` gives the other set without preparing the geometry again; so do those of a frame writing
render outputs beside the color (`ProgramKey.outputs`, `with_outputs`). `with_scene` is another frame of
the same geometry (a sequence, renderer watch): the uniform blocks and keys are made again, the geometry
is kept; `update` does the same in place from a camera and object poses (the per-frame API).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import layouts
from . import geometry as _geometry
from . import visibility
from .geometry import DrawGeometry
from .model import Scene, SceneObject
from .variant import FrameKey, PipelineKey, draw_order, frame_key, pipeline_key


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
    outputs: tuple[str, ...] = ()  # render outputs beside the color (renderer/outputs.py): object_id, normal

    @property
    def geometries(self) -> list[DrawGeometry]:
        return [o.geometry for o in self.objects]

    @property
    def keys(self) -> list[PipelineKey]:
        return [o.key for o in self.objects]

    def with_capture(self, capture: bool) -> PreparedScene:
        """The same geometry and uniform blocks (shared, not copied) with the keys of a capture (or a plain)
        frame."""
        if capture == self.capture and not (capture and self.outputs):
            return self
        return _build(self.scene, self.geometries, capture, self.frame_block, [o.block for o in self.objects],
                      checked=True, outputs=() if capture else self.outputs)

    def with_outputs(self, outputs: tuple[str, ...]) -> PreparedScene:
        """The same geometry and uniform blocks with the keys of a plain frame that also writes `outputs`."""
        if outputs == self.outputs and not self.capture:
            return self
        return _build(self.scene, self.geometries, False, self.frame_block, [o.block for o in self.objects],
                      checked=True, outputs=outputs)

    def update(self, camera=None, poses=None, frame=None, time=None, **misspelt) -> PreparedScene:
        """Make this the next frame: another camera (a dict of eye/target/up, or a (4, 4) view_from_world),
        other poses ({object name or index: (4, 4) world_from_object}), the frame number and time the
        shaders see. Only the uniform blocks are made again (renderer/scene/updates.py checks the
        arguments; the scene is not validated again, the geometry not prepared again); a Session that
        rendered this prepared scene rewrites only its uniforms. Changes this object; returns it."""
        from .updates import ARGUMENTS, updated_scene

        if misspelt:  # Python's TypeError, as an InputError at the caller's line with the likeliest keyword
            from ..errors import refuse_unexpected_keywords

            refuse_unexpected_keywords("update", misspelt, ARGUMENTS, "arguments")
        scene = updated_scene(self.scene, camera, poses, frame, time)
        if scene is not self.scene:
            new = self.with_scene(scene)
            self.scene, self.objects, self.frame_block, self.key = new.scene, new.objects, new.frame_block, new.key
        return self

    def with_scene(self, scene: Scene) -> PreparedScene:
        """Another frame of this geometry: `scene` must have objects of the same meshes and shading. What
        `scene` shares with this frame (the same objects, lights and view) is taken over, not made again."""
        return _build(scene, self.geometries, self.capture, previous=self, outputs=self.outputs)


def prepare_scene(scene: Scene, capture: bool = False, geometries: list[DrawGeometry] | None = None,
                  outputs: tuple[str, ...] = ()) -> PreparedScene:
    """Prepare `scene` (refusing geometry beyond float32's or the clipper's range); `geometries`: the
    scene's prepared geometry when the caller already has it (another frame of the same meshes)."""
    if geometries is None:
        geometries = [_geometry.prepare(obj) for obj in scene.objects]
    return _build(scene, geometries, capture, outputs=outputs)


def _build(scene: Scene, geometries, capture: bool, frame_block=None, object_blocks=None,
           checked: bool = False, previous: PreparedScene | None = None,
           outputs: tuple[str, ...] = ()) -> PreparedScene:
    """`previous`: a frame of the same geometry. An object it has as it is (the same SceneObject, lights and
    settings) keeps its key; under the same view too, its block, and it is not checked again."""
    same_key = same_block = [False] * len(scene.objects)
    checked_before = False  # the geometry, lights and materials passed check_float32 in `previous`
    if previous is not None and previous.capture == capture and previous.outputs == outputs and len(
            previous.objects) == len(scene.objects):
        before = previous.scene
        if (scene.lights == before.lights and scene.render == before.render and scene.defines == before.defines
                and scene.include_dirs == before.include_dirs):
            same_key = [obj is old.source and g is old.geometry
                        for obj, g, old in zip(scene.objects, geometries, previous.objects, strict=True)]
            if scene.camera == before.camera and scene.output == before.output:
                same_block = same_key
            checked_before = scene.materials == before.materials and all(
                g is old.geometry for g, old in zip(geometries, previous.objects, strict=True))
    if previous is not None and frame_block is None and scene.objects and all(same_block) and checked_before:
        # The same objects, materials, lights and view (another frame number or time, say): every check,
        # decision, block and key is the previous frame's; only the frame block is packed again.
        return PreparedScene(scene, previous.objects, layouts.pack_frame(scene), previous.key, capture, outputs)
    if not checked:
        _geometry.check_clip_range(scene, geometries, {i for i, kept in enumerate(same_block) if not kept}
                                   if checked_before else None)
    if frame_block is None:
        frame_block = layouts.pack_frame(scene)
        object_blocks = [previous.objects[i].block if same_block[i] else layouts.pack_object(scene, obj)
                         for i, obj in enumerate(scene.objects)]
    # What each object's draw is (its cull mode, or skipped) depends on the view: a key is taken over only
    # when the decision is the one `previous` made.
    draws = visibility.decide_all(scene, geometries, capture)
    before = previous.key.draws if previous is not None else ()
    same_key = [kept and d == b for kept, d, b in zip(same_key, draws, before, strict=True)] if len(
        before) == len(draws) else [False] * len(draws)
    objects = tuple(PreparedObject(i, obj, g, previous.objects[i].key if same_key[i] else
                                   pipeline_key(scene, obj, g, capture, outputs, d.cull), block, d.skipped)
                    for i, (obj, g, block, d) in enumerate(zip(scene.objects, geometries, object_blocks, draws,
                                                               strict=True)))
    drawn = [o.key for o in objects if not o.skipped]  # a skipped object needs no pipeline
    order = draw_order(scene, geometries)  # transparent objects back to front: the view decides it too
    if previous is not None and scene.objects and scene.output == previous.scene.output and scene.render == (
            previous.scene.render) and tuple(draws) == before and order == previous.key.order and all(
                a.key == b.key for a, b in zip(objects, previous.objects, strict=True)):
        key = previous.key  # equal keys and decisions: the same frame key, without sorting them again
    else:
        key = frame_key(scene, drawn, capture, outputs, draws, order)
    return PreparedScene(scene, objects, frame_block, key, capture, outputs)


def as_prepared(scene: Scene | PreparedScene, capture: bool = False) -> PreparedScene:
    """`scene` prepared (a `PreparedScene` is taken as it is, with the keys of `capture`)."""
    if isinstance(scene, PreparedScene):
        return scene.with_capture(capture)
    return prepare_scene(scene, capture)
