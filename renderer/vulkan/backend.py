"""The Vulkan executor: a scene in, an (H, W, 4) image out, rendered by lavapipe.

`VulkanRenderer.prepare(scene)` builds a `Frame`: the targets its variant key asks
for (color; a 4x image and resolve only at 4 samples; D32 depth only with the depth
test, read back only when asked for; the render outputs' attachments only for the
outputs asked for), uniform and vertex buffers, one descriptor set, and a command buffer recorded
once. `Frame.submit()` runs it and reads the color target back into numpy;
resubmitting costs one queue submit. `Frame.update(scene)` rewrites only the uniforms
for another frame of the same scene (a turntable's camera, the frame number), and
`VulkanRenderer.sequence(scenes)` renders many such frames with two `Frame`s in
flight: the device renders one while the other is read back and handed on.

Stage by stage this mirrors the reference pipeline in reference/, in the vocabulary of
renderer/stages.py: vertex (mesh.vert), assembly, clip, viewport, rasterize (with
culling), interpolate, fragment (mesh.frag), depth (the per-sample operations), resolve,
output. `Frame._record` records them in phases named so, with a comment on each barrier.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field, replace

import numpy as np

from .. import interfaces, layouts
from ..errors import InputError, RenderError
from ..scene.geometry import DrawGeometry, draw_segment_triangles, triangle_vertex_indices
from ..scene.model import Scene
from ..scene.prepared import PreparedScene, as_prepared
from ..scene.variant import FrameKey, PipelineKey, sampled_textures
from .context import VulkanContext, raw_result, vk, vk_call
from .pipelines import CAPTURE_FORMATS, PipelineCache, attributes_of
from .resources import DEPTH_FORMAT, FORMATS, Resources, image_barrier, linear_target_supported
from .spirv import ShaderCompiler
from .textures import FrameTextures
from .waits import wait_for_fence


@dataclass
class RenderResult:
    image: np.ndarray  # (H, W, 4): uint8 for rgba8, float16 / float32 for the float formats
    key: FrameKey
    stats: dict = field(default_factory=dict)


# lavapipe bins every draw of a batch before its rasterizer threads start on the batch, and hands a batch
# over only at a flush. A timestamp write is the one command allowed inside a rendering that makes it flush
# without waiting, so the draws are recorded in pieces of at least FLUSH_PRIMITIVES primitives with a
# timestamp after each (never read): lavapipe bins the next piece while its threads rasterize the last. The
# same primitives in the same order, so the same image. But every batch costs its rasterizer threads a pass
# over all of llvmpipe's 64x64 tiles (measured ~2 us a tile: 7 batches at 4096x4096 were slower than 1), so
# a piece also has at least FLUSH_PRIMITIVES_PER_TILE primitives per tile. 0 records every draw whole.
FLUSH_PRIMITIVES = 16384
FLUSH_PRIMITIVES_PER_TILE = 128
LLVMPIPE_TILE = 64


def flush_primitives(width: int, height: int) -> int:
    """Primitives per piece for a width x height target (0: draws whole)."""
    if not FLUSH_PRIMITIVES:
        return 0
    tiles = -(-width // LLVMPIPE_TILE) * -(-height // LLVMPIPE_TILE)
    return max(FLUSH_PRIMITIVES, FLUSH_PRIMITIVES_PER_TILE * tiles)


# A piece must start on a primitive: the vertices per primitive of the list topologies (strips and fans are
# drawn as lists, drawn_indices).
_LIST_VERTICES = {"triangle_list": 3, "line_list": 2, "point_list": 1}


def draw_pieces(draws: list[tuple], per_batch: int) -> list[list[tuple[int, int, bool]]]:
    """Per draw ((vertex count, topology, may be split[, segment])), its pieces (first vertex or index,
    count, flush after).

    A flush follows each ~`per_batch` primitives of the frame, counted across draws, never after the
    last piece. A draw that may not be split (a custom shader may read gl_PrimitiveID, which restarts at
    every draw) is drawn whole, and a flush may still follow it. `segment` (primitives, default 1): every
    piece but a draw's last is a whole number of them, so that lavapipe's draw module, which starts its
    segments anew at each vkCmdDraw, cuts the pieces where it cuts the whole draw
    (scene.geometry.draw_segment_triangles)."""
    pieces, since_flush = [], 0
    for count, topology, splittable, *rest in draws:
        segment = rest[0] if rest else 1
        per = _LIST_VERTICES.get(topology, 0)
        primitives = count // per if per else count
        if not per_batch or not splittable or not per:
            since_flush += primitives
            flush = bool(per_batch) and since_flush >= per_batch
            since_flush = 0 if flush else since_flush
            pieces.append([(0, count, flush)])
            continue
        own, first = [], 0
        while first < count:
            left = (count - first) // per
            take = min(per_batch - since_flush, left)
            take = min(max(take // segment, 1) * segment, left) * per
            take = count - first if take <= 0 or count - first - take < per else take
            since_flush += take // per
            flush = since_flush >= per_batch
            since_flush = 0 if flush else since_flush
            own.append((first, take, flush))
            first += take
        pieces.append(own)
    if pieces and pieces[-1]:
        first, count, _ = pieces[-1][-1]
        pieces[-1][-1] = (first, count, False)  # the frame's end flushes anyway
    return pieces


def drawn_indices(geometry: DrawGeometry) -> np.ndarray | None:
    """The index buffer a draw is recorded with (uint32), or None for a plain vkCmdDraw.

    Strips and fans are drawn as the triangle lists of their spec order ((i, i+1, i+2) / (i, i+2, i+1),
    (i+1, i+2, 0)) through an index buffer. lavapipe 26.1 draws a four-vertex fan as (0, i+1, i+2) unless a
    geometry shader runs (measured: 1-ulp depth and varyings differences from the capture frame, which
    draws the spec's order), and the vertex order of a triangle is its interpolation planes' rounding; and
    the draw module cuts a strip into segments of its own (scene.geometry.draw_segment_triangles). A list
    leaves lavapipe no order to choose and one segment rule, on every frame and every generation: the
    reference's triangles (reference/assembly.py) are these, in this order."""
    if geometry.topology not in ("triangle_fan", "triangle_strip"):
        return geometry.indices
    order = triangle_vertex_indices(geometry.topology, geometry.vertex_count).ravel()
    return (order if geometry.indices is None else geometry.indices.take(order)).astype(np.uint32)


@dataclass
class _Draw:
    key: PipelineKey
    geometry: DrawGeometry
    buffers: list
    index_buffer: object
    object_offset: int
    skipped: str | None = None
    count: int = 0  # the vertices or indices the draw records

    @property
    def drawn_topology(self) -> str:
        return "triangle_list" if self.key.topology.startswith("triangle") else self.key.topology

    @property
    def segment(self) -> int:
        """Primitives per draw-module segment (1 where segments do not matter: lines and points)."""
        if self.drawn_topology != "triangle_list":
            return 1
        # A draw of one segment is not split at all: two pieces would be two segments.
        return draw_segment_triangles(self.index_buffer is not None, self.count) or max(self.count // 3, 1)


class VulkanRenderer:
    """A device, a shader compiler and a pipeline cache, reused across frames."""

    def __init__(self, validation: bool = False):
        t0 = time.perf_counter()
        self.ctx = VulkanContext(validation=validation)
        self.compiler = ShaderCompiler()
        with vk_call("creating the pipeline layout"):
            self.pipelines = PipelineCache(self.ctx, self.compiler)
        self.setup_ms = (time.perf_counter() - t0) * 1e3

    @property
    def validation_messages(self) -> list[str]:
        return self.ctx.messages

    def prepare(self, scene: Scene | PreparedScene, timestamps: bool = False, capture: bool = False,
                keep_depth: bool = False, outputs: tuple[str, ...] = (), linear_path: bool = False) -> Frame:
        """A recorded frame of a scene or a prepared scene (renderer/scene/prepared.py; its geometry is not
        prepared again); `capture` also writes every stage out (renderer compare; costs a lot more);
        `keep_depth` stores the depth attachment and reads it back, `outputs` ("object_id", "normal") are
        written to attachments of their own and read back (the API's outputs). `linear_path`: no guard
        depth attachment (FrameKey.guard_depth), so that llvmpipe may draw the frame on its linear path:
        for measuring lavapipe's own rules (renderer calibrate, the rule tests), never a user's frame."""
        if self.ctx.abandoned:
            raise RenderError("this renderer gave up a frame that was still running (timeout or Ctrl-C) and "
                              "cannot render again; open a new one")
        return Frame(self, scene, timestamps, capture, keep_depth=keep_depth, outputs=outputs,
                     linear_path=linear_path)

    def sequence(self, scenes: Iterable[Scene | PreparedScene], in_flight: int = 2,
                 pool: list[Frame] | None = None) -> Iterator[RenderResult]:
        """Render every scene (or prepared scene) of `scenes`, in order, yielding one result each.

        Scenes that differ from the previous one only in what the uniforms hold (camera, lights'
        positions and colors, materials' values, transforms, frame number and time) reuse its prepared
        frames: geometry, normals, buffers, pipelines and the recorded commands are made once, and a
        frame rewrites only its uniforms. Up to `in_flight` frames are submitted at once, so the device
        renders frame i + 1 while frame i is read back and the caller (a PNG encoder, say) works on it.
        Each yielded image is a new array, valid for as long as the caller keeps it. `pool`: frames kept
        from earlier renders (renderer.Session's), tried first; the sequence leaves up to `in_flight` of
        its frames there for the next one, finished, instead of destroying them.
        """
        free: list[Frame] = pool if pool is not None else []
        pending: deque[Frame] = deque()
        previous = None  # the last new frame's PreparedScene: its geometry serves scenes of the same objects
        try:
            for scene in scenes:
                frame = None
                while free and frame is None:
                    if free[-1].update(scene):
                        frame = free.pop()
                    else:  # another scene (new objects, another variant): its frames are of no more use
                        free.pop().destroy()
                if frame is None:
                    objects = scene.scene.objects if isinstance(scene, PreparedScene) else scene.objects
                    reusable = previous is not None and previous.scene.objects is objects
                    frame = Frame(self, scene, False, prepared=previous if reusable else None)
                    previous = frame.prepared
                pending.append(frame)  # before start(): whatever fails from here on, `finally` frees it
                frame.start()
                if len(pending) >= in_flight:
                    done = pending.popleft()
                    result = done.finish()
                    free.append(done)
                    yield result
            while pending:
                done = pending.popleft()
                result = done.finish()
                free.append(done)
                yield result
        finally:
            for frame in pending:  # still running only when the caller stopped early or something failed
                frame.destroy()
            while len(free) > (0 if pool is None else in_flight):
                free.pop(0).destroy()

    def render(self, scene: Scene, timestamps: bool = False, linear_path: bool = False) -> RenderResult:
        frame = self.prepare(scene, timestamps, linear_path=linear_path)
        try:
            return frame.submit()
        finally:
            frame.destroy()

    def close(self):
        if self.ctx.device is not None and not self.ctx.abandoned:
            with vk_call("destroying the device"):
                self.pipelines.destroy()
                self.ctx.destroy()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _same_mesh(a, b, by_content: bool) -> bool:
    if a is b:
        return True
    if not by_content or a.topology != b.topology:
        return False
    return all((x is None and y is None) or (x is not None and y is not None and np.array_equal(x, y))
               for x, y in ((a.positions, b.positions), (a.normals, b.normals), (a.colors, b.colors),
                            (a.indices, b.indices), (a.texcoords, b.texcoords)))


class Frame:
    def __init__(self, renderer: VulkanRenderer, scene: Scene | PreparedScene, timestamps: bool,
                 capture: bool = False, prepared: PreparedScene | None = None, keep_depth: bool = False,
                 outputs: tuple[str, ...] = (), linear_path: bool = False):
        """`prepared`: a PreparedScene of the same objects' geometry (another frame of a sequence), made
        again for `scene` without preparing the geometry again. `keep_depth`: the depth attachment is
        stored and read back (a capture frame always does). `outputs`: the render outputs written beside
        the color (interfaces.OUTPUT_CAPTURES), in that order."""
        if isinstance(scene, PreparedScene):
            prepared, scene = scene, scene.scene
        self.renderer = renderer
        self.ctx = ctx = renderer.ctx
        self.scene = scene
        self._submitted = False
        self.resources = Resources(ctx)
        self.query_pool = None
        self.flush_pool = None  # the timestamps that only make lavapipe flush (FLUSH_PRIMITIVES)
        self.fence = None
        self.descriptor_pool = None
        self.textures = None  # FrameTextures, only when some program samples a texture
        self.command_buffer = None
        t0 = time.perf_counter()
        out = scene.output
        limit = ctx.limits.maxImageDimension2D
        for name, size in (("width", out.width), ("height", out.height)):
            if size > limit:
                raise InputError(f"{size} exceeds the device's maxImageDimension2D ({limit})",
                                 file=scene.path, key=f"output.{name}")
        if scene.render.precision not in ctx.precisions:
            raise InputError(f"this device has no {scene.render.precision} shader arithmetic "
                             f"(it has {', '.join(ctx.precisions)})", file=scene.path, key="render.precision")
        if capture and not ctx.can_capture:
            raise RenderError("this device cannot capture stages (needs geometryShader and "
                              "vertexPipelineStoresAndAtomics)")
        self.capture = capture
        self.keep_depth = (capture or keep_depth) and scene.render.depth_test
        if prepared is None:
            prepared = as_prepared(scene, capture)
        elif prepared.scene is not scene:
            prepared = prepared.with_scene(scene)
        self.prepared = prepared = prepared.with_capture(True) if capture else prepared.with_outputs(tuple(outputs))
        self.key = replace(prepared.key, guard_depth=False) if linear_path else prepared.key
        self.outputs = prepared.outputs
        try:
            with vk_call("building the frame"):
                pipeline_ms0 = time.perf_counter()
                built0, compiled0 = renderer.pipelines.built, renderer.compiler.compiled
                self.pipeline_handles = {}
                self.shader_dependencies: set = set()  # every GLSL file compiled in, for renderer watch
                for k in self.key.pipelines:
                    self.pipeline_handles[k] = renderer.pipelines.get(k, self.key)
                    self.shader_dependencies |= renderer.compiler.last_dependencies
                self.pipeline_ms = (time.perf_counter() - pipeline_ms0) * 1e3
                self.pipelines_built = renderer.pipelines.built - built0
                self.spirv_compiled = renderer.compiler.compiled - compiled0
                self._create_targets()
                self._create_uniforms()
                self._record(timestamps)
        except BaseException:
            self.destroy()
            raise
        self.prepare_ms = (time.perf_counter() - t0) * 1e3

    # ------------------------------------------------------------ building

    def _create_targets(self):
        """The images of the last stages: the color attachment the per-sample operations write (multisampled
        at 4x), the resolve target, the D32 depth attachment of the depth test, the output's readback buffer;
        with capture, the stage images and their readback buffers."""
        out, res = self.scene.output, self.resources
        fmt, self.dtype = FORMATS[out.format]
        w, h = out.width, out.height
        color_usage = vk.VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT
        # The image the host reads is rendered (or resolved) in linear tiling and read in place: no
        # image-to-buffer copy on the device (llvmpipe keeps render targets linear anyway). Capture
        # frames and frames writing render outputs keep the copies: their attachments are read the same way.
        self.linear = not self.capture and not self.outputs and linear_target_supported(
            self.ctx, fmt, w, h, 4 * np.dtype(self.dtype).itemsize)
        final_usage = color_usage | (0 if self.linear else vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT)
        if out.samples > 1:
            self.color = res.image(w, h, fmt, color_usage, samples=out.samples)
            self.resolve = res.image(w, h, fmt, final_usage, linear=self.linear)
        else:
            self.color = res.image(w, h, fmt, final_usage, linear=self.linear)
            self.resolve = None
        self.depth = self.depth_resolve = None
        depth_usage = vk.VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT
        if self.scene.render.depth_test or self.key.guard_depth:
            self.depth = res.image(w, h, DEPTH_FORMAT, depth_usage | (
                vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT if self.keep_depth and out.samples == 1 else 0),
                samples=out.samples, aspect=vk.VK_IMAGE_ASPECT_DEPTH_BIT)
        self.pixel_bytes = 4 * np.dtype(self.dtype).itemsize
        self.readback = None if self.linear else res.buffer(w * h * self.pixel_bytes,
                                                            vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT)
        # Capture targets (renderer compare): images, their SAMPLE_ZERO resolves at 4x, readback buffers.
        # The render outputs are captures too: the same attachments, fewer of them.
        self.captures = []  # (interfaces.Capture, attachment image, image read back, buffer)
        kept = list(zip(interfaces.CAPTURES, CAPTURE_FORMATS, strict=True)) if self.capture else [
            (c, getattr(vk, "VK_FORMAT_" + c.vk_format)) for c in map(interfaces.OUTPUT_CAPTURES.get, self.outputs)]
        if kept:
            transfer = vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT
            for capture, fmt_c in kept:
                channels = capture.channels
                if out.samples > 1:
                    image = res.image(w, h, fmt_c, color_usage, samples=out.samples)
                    final = res.image(w, h, fmt_c, color_usage | transfer)
                else:
                    image = final = res.image(w, h, fmt_c, color_usage | transfer)
                buffer = res.buffer(w * h * channels * 4, vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT)
                self.captures.append((capture, image, final, buffer))
        if self.keep_depth:
            if out.samples > 1:
                self.depth_resolve = res.image(w, h, DEPTH_FORMAT, depth_usage | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                                               aspect=vk.VK_IMAGE_ASPECT_DEPTH_BIT)
            self.depth_readback = res.buffer(w * h * 4, vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT)

    def _create_uniforms(self):
        """What the vertex and fragment stages read: the frame and per-object uniform blocks, the vertex
        stage's attribute buffers and the assembly's index buffers, one descriptor set."""
        ctx, res, scene, prepared = self.ctx, self.resources, self.scene, self.prepared
        geometries = prepared.geometries
        self.frame_ubo = res.array_buffer(prepared.frame_block, vk.VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT)
        object_size = layouts.OBJECT_BLOCK.dtype().itemsize
        align = max(int(ctx.limits.minUniformBufferOffsetAlignment), 16)
        stride = self.object_stride = -(-object_size // align) * align
        self.object_ubo = res.buffer(stride * max(len(scene.objects), 1), vk.VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT)
        self.draws: list[_Draw] = []
        # Capture: the vertex records (renderer/interfaces.py) of each object, one after the other.
        record = interfaces.VERTEX_RECORD_BYTES
        self.record_offsets = np.cumsum([0] + [len(g.positions) * record for g in geometries]).tolist()
        if self.capture:
            # One descriptor range (the largest object's) serves every dynamic offset, so the buffer has
            # that much tail room: offset + range must stay inside it for every object.
            self.record_range = int(max(np.diff(self.record_offsets).max(initial=0), record))
            self.vertex_records = res.buffer(self.record_offsets[-1] + self.record_range,
                                             vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT)
        for i, prepared_object in enumerate(prepared.objects):
            geometry, key = prepared_object.geometry, prepared_object.key
            self.object_ubo.write(prepared_object.block, offset=i * stride)
            buffers = [res.array_buffer(getattr(geometry, a.geometry), vk.VK_BUFFER_USAGE_VERTEX_BUFFER_BIT)
                       for a in attributes_of(key)] if not prepared_object.skipped else []
            index_buffer, indices = None, drawn_indices(geometry)
            if indices is not None and not prepared_object.skipped:
                index_buffer = res.array_buffer(indices, vk.VK_BUFFER_USAGE_INDEX_BUFFER_BIT)
            count = len(indices) if indices is not None else geometry.vertex_count
            self.draws.append(_Draw(key, geometry, buffers, index_buffer, i * stride, prepared_object.skipped,
                                    count))

        device = ctx.device
        sizes = [vk.VkDescriptorPoolSize(type=vk.VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, descriptorCount=1),
                 vk.VkDescriptorPoolSize(type=vk.VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER_DYNAMIC, descriptorCount=1)]
        if self.capture:
            sizes.append(vk.VkDescriptorPoolSize(type=vk.VK_DESCRIPTOR_TYPE_STORAGE_BUFFER_DYNAMIC,
                                                 descriptorCount=1))
        self.descriptor_pool = vk.vkCreateDescriptorPool(
            device, vk.VkDescriptorPoolCreateInfo(maxSets=1, pPoolSizes=sizes), None)
        pipelines = self.renderer.pipelines
        self.layout = pipelines.layout_of(prepared.objects[0].key) if prepared.objects else pipelines.layout
        set_layouts = [pipelines.capture_layouts()[0] if self.capture else pipelines.set_layout]
        self.descriptor_set = vk.vkAllocateDescriptorSets(device, vk.VkDescriptorSetAllocateInfo(
            descriptorPool=self.descriptor_pool, pSetLayouts=set_layouts))[0]
        frame_info = [vk.VkDescriptorBufferInfo(buffer=self.frame_ubo.handle, offset=0,
                                                range=prepared.frame_block.nbytes)]
        object_info = [vk.VkDescriptorBufferInfo(buffer=self.object_ubo.handle, offset=0, range=object_size)]
        writes = [
            vk.VkWriteDescriptorSet(dstSet=self.descriptor_set, dstBinding=0, descriptorCount=1,
                                    descriptorType=vk.VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, pBufferInfo=frame_info),
            vk.VkWriteDescriptorSet(dstSet=self.descriptor_set, dstBinding=1, descriptorCount=1,
                                    descriptorType=vk.VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER_DYNAMIC,
                                    pBufferInfo=object_info),
        ]
        if self.capture:
            record_info = [vk.VkDescriptorBufferInfo(buffer=self.vertex_records.handle, offset=0,
                                                     range=self.record_range)]
            writes.append(vk.VkWriteDescriptorSet(
                dstSet=self.descriptor_set, dstBinding=interfaces.VERTEX_CAPTURE_BINDING, descriptorCount=1,
                descriptorType=vk.VK_DESCRIPTOR_TYPE_STORAGE_BUFFER_DYNAMIC, pBufferInfo=record_info))
        vk.vkUpdateDescriptorSets(device, len(writes), writes, 0, None)
        if any(d.key.program.sampled for d in self.draws):
            programs = [d.key.program for d in self.draws]
            self.textures = FrameTextures(
                ctx, res, [pipelines.texture_layouts(len(p.sampled))[0] if p.sampled else None for p in programs],
                [sampled_textures(obj, p) for obj, p in zip(scene.objects, programs, strict=True)])

    def _barrier(self, cb, image, old, new, src_stage, dst_stage, src_access, dst_access):
        image_barrier(cb, image, old, new, src_stage, dst_stage, src_access, dst_access)

    def _record(self, timestamps: bool):
        """Record the frame's command buffer once, in phases named after the stages (renderer/stages.py):
        the attachments made ready for the per-sample operations and the resolve; the draws, in which
        lavapipe runs vertex, assembly, clip, viewport, rasterize, interpolate, fragment, the depth test,
        the blend (transparent objects) and the resolve; the output made readable by the host."""
        ctx, device = self.ctx, self.ctx.device
        self.command_buffer = vk.vkAllocateCommandBuffers(device, vk.VkCommandBufferAllocateInfo(
            commandPool=ctx.command_pool, level=vk.VK_COMMAND_BUFFER_LEVEL_PRIMARY, commandBufferCount=1))[0]
        self.fence = vk.vkCreateFence(device, vk.VkFenceCreateInfo(), None)
        self._fence_array = vk.ffi.new("VkFence[1]", [self.fence])
        if timestamps:
            self.query_pool = vk.vkCreateQueryPool(device, vk.VkQueryPoolCreateInfo(
                queryType=vk.VK_QUERY_TYPE_TIMESTAMP, queryCount=2), None)
        # Capture frames stay one batch: they are read stage by stage, not timed.
        # An object outside the view volume (PreparedObject.skipped) has no pieces: it is not recorded.
        self.pieces = draw_pieces([(0 if d.skipped else d.count, d.drawn_topology,
                                    d.key.program.vertex_shader is None and d.key.program.fragment_shader is None,
                                    d.segment)
                                   for d in self.draws],
                                  0 if self.capture else flush_primitives(self.scene.output.width,
                                                                          self.scene.output.height))
        self.flushes = sum(flush for own in self.pieces for _, _, flush in own)
        if self.flushes:
            self.flush_pool = vk.vkCreateQueryPool(device, vk.VkQueryPoolCreateInfo(
                queryType=vk.VK_QUERY_TYPE_TIMESTAMP, queryCount=self.flushes), None)
        cb = self.command_buffer
        vk.vkBeginCommandBuffer(cb, vk.VkCommandBufferBeginInfo())
        if self.flush_pool is not None:
            vk.vkCmdResetQueryPool(cb, self.flush_pool, 0, self.flushes)
        if self.query_pool is not None:
            vk.vkCmdResetQueryPool(cb, self.query_pool, 0, 2)
            vk.vkCmdWriteTimestamp(cb, vk.VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, self.query_pool, 0)
        self._record_attachment_layouts(cb)
        self._record_draws(cb)
        self._record_output(cb)
        self._end_record(cb)

    def _record_attachment_layouts(self, cb):
        """Per-sample operations and resolve: every attachment from UNDEFINED (its old contents are
        cleared anyway) to the layout the rendering writes it in."""
        color_stage = vk.VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT
        attachment_layout = vk.VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL
        capture_images = []
        for _, image, final, *_ in self.captures:
            capture_images += [image] if final is image else [image, final]
        # Image memory barrier: color, resolve and capture images UNDEFINED -> COLOR_ATTACHMENT_OPTIMAL.
        # Nothing earlier to wait for (TOP_OF_PIPE, no source access); the clears, color writes and the
        # resolve in the color-attachment-output stage wait for the transition.
        for image in [self.color, self.resolve] + capture_images:
            if image is not None:
                self._barrier(cb, image, vk.VK_IMAGE_LAYOUT_UNDEFINED, attachment_layout,
                              vk.VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, color_stage, 0,
                              vk.VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT)
        # Image memory barrier: the depth image (and its SAMPLE_ZERO resolve when capturing at 4x)
        # UNDEFINED -> DEPTH_ATTACHMENT_OPTIMAL, before the depth test reads and writes it in the early and
        # late fragment-test stages (and a depth resolve writes it in color-attachment output).
        depth_stages = vk.VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT | vk.VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT
        for image in (self.depth, self.depth_resolve):
            if image is not None:
                self._barrier(cb, image, vk.VK_IMAGE_LAYOUT_UNDEFINED,
                              vk.VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL, vk.VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT,
                              depth_stages | color_stage, 0, vk.VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT
                              | vk.VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT)

    def _rendering_info(self):
        """The dynamic rendering's attachments: what the per-sample operations start from (the clears:
        background color, far depth) and where the resolve stage writes (AVERAGE for color, SAMPLE_ZERO for
        the capture images and the captured depth)."""
        out = self.scene.output
        attachment_layout = vk.VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL
        clear = vk.VkClearValue(color=vk.VkClearColorValue(float32=list(out.background)))
        resolve_kwargs = {}
        if self.resolve is not None:
            resolve_kwargs = {"resolveMode": vk.VK_RESOLVE_MODE_AVERAGE_BIT, "resolveImageView": self.resolve.view,
                              "resolveImageLayout": attachment_layout}
        color_attachment = vk.VkRenderingAttachmentInfo(
            imageView=self.color.view, imageLayout=attachment_layout, loadOp=vk.VK_ATTACHMENT_LOAD_OP_CLEAR,
            storeOp=vk.VK_ATTACHMENT_STORE_OP_STORE, clearValue=clear, **resolve_kwargs)
        color_attachments = [color_attachment]
        for _name, image, final, *_ in self.captures:
            zero = vk.VkClearValue(color=vk.VkClearColorValue(uint32=[0, 0, 0, 0]))
            extra = {}
            if final is not image:
                extra = {"resolveMode": vk.VK_RESOLVE_MODE_SAMPLE_ZERO_BIT, "resolveImageView": final.view,
                         "resolveImageLayout": attachment_layout}
            color_attachments.append(vk.VkRenderingAttachmentInfo(
                imageView=image.view, imageLayout=attachment_layout, loadOp=vk.VK_ATTACHMENT_LOAD_OP_CLEAR,
                storeOp=vk.VK_ATTACHMENT_STORE_OP_STORE, clearValue=zero, **extra))
        depth_attachment = None
        if self.depth is not None:
            far = 0.0 if self.scene.render.reversed_z else 1.0
            depth_clear = vk.VkClearValue(depthStencil=vk.VkClearDepthStencilValue(depth=far, stencil=0))
            extra = {}
            if self.depth_resolve is not None:
                extra = {"resolveMode": vk.VK_RESOLVE_MODE_SAMPLE_ZERO_BIT,
                         "resolveImageView": self.depth_resolve.view,
                         "resolveImageLayout": vk.VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL}
            # The depth values are needed after the frame only when they are read back; a guard attachment
            # (FrameKey.guard_depth: no depth test) is never read nor written, so not even cleared.
            depth_attachment = vk.VkRenderingAttachmentInfo(
                imageView=self.depth.view, imageLayout=vk.VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL,
                loadOp=vk.VK_ATTACHMENT_LOAD_OP_DONT_CARE if self.key.guard_depth else vk.VK_ATTACHMENT_LOAD_OP_CLEAR,
                storeOp=vk.VK_ATTACHMENT_STORE_OP_STORE
                if self.keep_depth else vk.VK_ATTACHMENT_STORE_OP_DONT_CARE, clearValue=depth_clear, **extra)
        area = vk.VkRect2D(offset=vk.VkOffset2D(0, 0), extent=vk.VkExtent2D(out.width, out.height))
        rendering = vk.VkRenderingInfo(renderArea=area, layerCount=1, pColorAttachments=color_attachments,
                                       pDepthAttachment=depth_attachment)
        return rendering, area

    def _record_draws(self, cb):
        """Vertex through resolve: one dynamic rendering, one draw per object in scene order."""
        out = self.scene.output
        rendering, area = self._rendering_info()
        vk.vkCmdBeginRendering(cb, rendering)
        # Viewport stage: (0, 0, W, H), depth [0, 1] (reference/viewport.py's transform).
        viewports = [vk.VkViewport(x=0.0, y=0.0, width=float(out.width), height=float(out.height),
                                   minDepth=0.0, maxDepth=1.0)]
        vk.vkCmdSetViewport(cb, 0, 1, viewports)
        # Rasterize stage: the scissor is the whole framebuffer.
        scissors = [area]
        vk.vkCmdSetScissor(cb, 0, 1, scissors)
        bound = None
        flush_query = 0
        # Scene order, or with transparent objects the opaque ones first, then the rest back to front.
        for index in self.key.order or range(len(self.draws)):
            draw, pieces = self.draws[index], self.pieces[index]
            if draw.skipped:
                continue
            # The pipeline holds the fixed-function state of every stage: topology (assembly), cull mode
            # (rasterize), the depth test, the sample count; the shaders are the vertex and fragment stages.
            pipeline = self.pipeline_handles[draw.key]
            if pipeline is not bound:
                vk.vkCmdBindPipeline(cb, vk.VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline)
                bound = pipeline
            # Uniforms: the frame block, this object's block (a dynamic offset), its capture records.
            sets = [self.descriptor_set]
            offsets = [draw.object_offset] + ([self.record_offsets[index]] if self.capture else [])
            layout = self.renderer.pipelines.layout_of(draw.key)  # as the pipeline was made with
            if draw.key.program.sampled:  # + set 1: the object's textures and their samplers
                sets.append(self.textures.sets[index])
            vk.vkCmdBindDescriptorSets(cb, vk.VK_PIPELINE_BIND_POINT_GRAPHICS, layout, 0, len(sets), sets,
                                       len(offsets), offsets)
            if self.capture or "object_id" in self.outputs:
                object_index = np.array([index], np.uint32)
                vk.vkCmdPushConstants(cb, layout, vk.VK_SHADER_STAGE_FRAGMENT_BIT, 0, 4,
                                      vk.ffi.from_buffer(object_index))
            # Vertex stage input: one buffer per attribute the pipeline reads; assembly reads the indices.
            handles = [b.handle for b in draw.buffers]
            vk.vkCmdBindVertexBuffers(cb, 0, len(handles), handles, [0] * len(handles))
            if draw.index_buffer is not None:
                vk.vkCmdBindIndexBuffer(cb, draw.index_buffer.handle, 0, vk.VK_INDEX_TYPE_UINT32)
            for first, count, flush in pieces:
                if draw.index_buffer is not None:
                    vk.vkCmdDrawIndexed(cb, count, 1, first, 0, 0)
                else:
                    vk.vkCmdDraw(cb, count, 1, first, 0)
                if flush:
                    vk.vkCmdWriteTimestamp(cb, vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, self.flush_pool, flush_query)
                    flush_query += 1
        vk.vkCmdEndRendering(cb)

    def _record_output(self, cb):
        """Output: the final image (the resolve target at 4x) made readable by the host, in place when it is
        linear, else copied to the readback buffer; with capture, every stage image and buffer too."""
        color_stage = vk.VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT
        color_write = vk.VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT
        attachment_layout = vk.VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL
        final = self.resolve or self.color
        if self.linear:
            # Image memory barrier: COLOR_ATTACHMENT_OPTIMAL -> GENERAL, the layout host reads need; the
            # host read waits for the color writes and the resolve of the color-attachment-output stage.
            # The next frame starts from UNDEFINED again.
            self._barrier(cb, final, attachment_layout, vk.VK_IMAGE_LAYOUT_GENERAL, color_stage,
                          vk.VK_PIPELINE_STAGE_HOST_BIT, color_write, vk.VK_ACCESS_HOST_READ_BIT)
            if self.keep_depth:
                buffer_barriers = []
                self._record_depth_copy(cb, buffer_barriers)
                # Buffer memory barrier: the depth copy's transfer writes made visible to the host's reads.
                vk.vkCmdPipelineBarrier(cb, vk.VK_PIPELINE_STAGE_TRANSFER_BIT, vk.VK_PIPELINE_STAGE_HOST_BIT, 0, 0,
                                        None, len(buffer_barriers), buffer_barriers, 0, None)
            return
        # Image memory barrier: COLOR_ATTACHMENT_OPTIMAL -> TRANSFER_SRC_OPTIMAL; the copy (transfer stage)
        # waits for the color writes and the resolve.
        self._barrier(cb, final, attachment_layout, vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, color_stage,
                      vk.VK_PIPELINE_STAGE_TRANSFER_BIT, color_write, vk.VK_ACCESS_TRANSFER_READ_BIT)
        region = self._whole_image(vk.VK_IMAGE_ASPECT_COLOR_BIT)
        regions = [region]
        vk.vkCmdCopyImageToBuffer(cb, final.handle, vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                                  self.readback.handle, 1, regions)
        # Buffer memory barrier: the copy's transfer writes made visible to the host's reads (after the fence).
        buffer_barriers = [self._host_read_barrier(self.readback, vk.VK_ACCESS_TRANSFER_WRITE_BIT)]
        if self.captures:
            self._record_capture_copies(cb, region, buffer_barriers)
        elif self.keep_depth:
            self._record_depth_copy(cb, buffer_barriers)
        # One barrier for every buffer the host reads: transfer writes, and the vertex stage's storage
        # writes of the capture records.
        vk.vkCmdPipelineBarrier(cb, vk.VK_PIPELINE_STAGE_TRANSFER_BIT | vk.VK_PIPELINE_STAGE_VERTEX_SHADER_BIT,
                                vk.VK_PIPELINE_STAGE_HOST_BIT, 0, 0, None, len(buffer_barriers), buffer_barriers,
                                0, None)

    def _end_record(self, cb):
        if self.query_pool is not None:
            vk.vkCmdWriteTimestamp(cb, vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, self.query_pool, 1)
        vk.vkEndCommandBuffer(cb)
        self._command_buffers = [cb]
        self._submit_info = vk.VkSubmitInfo(pCommandBuffers=self._command_buffers)
        # A copy of the struct for the raw vkQueueSubmit; what it points to stays alive with _submit_info.
        self._submit_array = vk.ffi.new("VkSubmitInfo[1]", [self._submit_info])

    def _record_capture_copies(self, cb, color_region, buffer_barriers):
        attachment_layout = vk.VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL
        src = vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL
        for _, _, final, buffer, *_ in self.captures:
            # Image memory barrier: a capture image COLOR_ATTACHMENT_OPTIMAL -> TRANSFER_SRC_OPTIMAL; its copy
            # waits for the fragment stage's writes (and the SAMPLE_ZERO resolve).
            self._barrier(cb, final, attachment_layout, src, vk.VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT,
                          vk.VK_PIPELINE_STAGE_TRANSFER_BIT, vk.VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT,
                          vk.VK_ACCESS_TRANSFER_READ_BIT)
            regions = [color_region]
            vk.vkCmdCopyImageToBuffer(cb, final.handle, src, buffer.handle, 1, regions)
            buffer_barriers.append(self._host_read_barrier(buffer, vk.VK_ACCESS_TRANSFER_WRITE_BIT))
        self._record_depth_copy(cb, buffer_barriers)
        if self.capture:
            buffer_barriers.append(self._host_read_barrier(self.vertex_records, vk.VK_ACCESS_SHADER_WRITE_BIT))

    def _record_depth_copy(self, cb, buffer_barriers):
        """The stored depth (its SAMPLE_ZERO resolve at 4x) copied to its readback buffer."""
        src = vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL
        depth = self.depth_resolve or self.depth
        if self.keep_depth:
            # Image memory barrier: the depth image DEPTH_ATTACHMENT_OPTIMAL -> TRANSFER_SRC_OPTIMAL. A resolve
            # writes in the color-output stage; the depth tests write in the late-test stage.
            self._barrier(cb, depth, vk.VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL, src,
                          vk.VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT
                          | vk.VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT,
                          vk.VK_PIPELINE_STAGE_TRANSFER_BIT,
                          vk.VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT | vk.VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT,
                          vk.VK_ACCESS_TRANSFER_READ_BIT)
            regions = [self._whole_image(vk.VK_IMAGE_ASPECT_DEPTH_BIT)]
            vk.vkCmdCopyImageToBuffer(cb, depth.handle, src, self.depth_readback.handle, 1, regions)
            buffer_barriers.append(self._host_read_barrier(self.depth_readback, vk.VK_ACCESS_TRANSFER_WRITE_BIT))

    def _whole_image(self, aspect):
        """The copy region of a whole framebuffer-sized image into a tightly packed buffer."""
        out = self.scene.output
        return vk.VkBufferImageCopy(
            bufferOffset=0, bufferRowLength=0, bufferImageHeight=0,
            imageSubresource=vk.VkImageSubresourceLayers(aspectMask=aspect, mipLevel=0, baseArrayLayer=0,
                                                         layerCount=1),
            imageOffset=vk.VkOffset3D(0, 0, 0), imageExtent=vk.VkExtent3D(out.width, out.height, 1))

    @staticmethod
    def _host_read_barrier(buffer, src_access):
        return vk.VkBufferMemoryBarrier(
            srcAccessMask=src_access, dstAccessMask=vk.VK_ACCESS_HOST_READ_BIT,
            srcQueueFamilyIndex=vk.VK_QUEUE_FAMILY_IGNORED, dstQueueFamilyIndex=vk.VK_QUEUE_FAMILY_IGNORED,
            buffer=buffer.handle, offset=0, size=buffer.size)

    def read_captures(self) -> dict:
        """After submit(): every stage's values as numpy arrays, named as in renderer/interfaces.py: per
        attachment (H, W, width); "depth" (H, W); "vertex" per object {output name: (N, width)}."""
        stages = self.read_attachments()
        if self.depth is not None:
            stages["depth"] = self.read_depth()
        words = self.vertex_records.read(np.float32, self.record_offsets[-1] // 4)
        stages["vertex"] = [interfaces.read_vertex_records(words[a // 4:b // 4])
                            for a, b in zip(self.record_offsets[:-1], self.record_offsets[1:], strict=True)]
        return stages

    def read_attachments(self) -> dict:
        """After submit(): each capture (or render output) attachment, (H, W, width), by its name."""
        out = self.scene.output
        h, w = out.height, out.width
        stages = {}
        for capture, _, _, buffer in self.captures:
            words = buffer.read(np.uint32, h * w * capture.channels)
            stages[capture.name] = interfaces.read_attachment(capture, words, h, w)
        return stages

    @property
    def target_bytes(self) -> int:
        """The bytes of its color targets (the multisampled image and the resolve at 4x)."""
        out = self.scene.output
        return out.width * out.height * self.pixel_bytes * (out.samples + (1 if out.samples > 1 else 0))

    def read_depth(self) -> np.ndarray:
        """After submit() of a frame that keeps its depth: the (H, W) float32 depth attachment (sample 0)."""
        out = self.scene.output
        return self.depth_readback.read(np.float32, out.height * out.width).reshape(out.height, out.width)

    # ------------------------------------------------------------ running

    def update(self, scene: Scene | PreparedScene, reloaded: bool = False) -> bool:
        """Make this frame render `scene` by rewriting its uniforms only; False (nothing changed) when
        `scene` needs more than that: other objects or geometry, another variant, another output.
        A PreparedScene of this frame's geometry (PreparedScene.update) hands its uniform blocks over as
        they are. `reloaded`: `scene` was loaded again from its files (renderer watch): meshes are
        compared by content, and the shaders are looked up again, so that an edited shader file is rebuilt.
        Only between frames: never while a submit of this frame is running."""
        if self._submitted:
            raise RuntimeError("Frame.update while the frame is in flight: finish() it first")
        t0 = time.perf_counter()
        prepared = None
        if isinstance(scene, PreparedScene):
            prepared, scene = scene, scene.scene
        # From here on the stats are this render's: no pipeline built, the update's time as the preparation.
        self.pipelines_built = self.spirv_compiled = 0
        self.pipeline_ms = 0.0
        if scene is self.scene and not reloaded:
            self.prepare_ms = 0.0
            return True
        if self.capture or scene.objects is not self.scene.objects and (
                len(scene.objects) != len(self.scene.objects)
                or any(not _same_mesh(a.mesh, b.mesh, reloaded) or a.shading != b.shading or a.shader != b.shader
                       for a, b in zip(scene.objects, self.scene.objects, strict=True))):
            return False
        if self.textures is not None and any(  # the images were uploaded from the textures' texels
                a.material.diffuse_map is not b.material.diffuse_map
                or a.material.specular_map is not b.material.specular_map
                for a, b in zip(scene.objects, self.scene.objects, strict=True)):
            return False
        if prepared is None or prepared.capture or any(
                a is not b for a, b in zip(prepared.geometries, self.prepared.geometries, strict=True)):
            prepared = self.prepared.with_scene(scene)  # refuses geometry out of range as a new frame would
        if (prepared.key != self.key or scene.output != self.scene.output
                or scene.render != self.scene.render):
            return False
        if reloaded:
            with vk_call("building the frame"):
                handles = {k: self.renderer.pipelines.get(k, self.key) for k in self.key.pipelines}
            if any(handles[k] is not self.pipeline_handles[k] for k in handles):
                return False
        self.frame_ubo.write(prepared.frame_block)
        for i, prepared_object in enumerate(prepared.objects):
            self.object_ubo.write(prepared_object.block, offset=i * self.object_stride)
        self.scene, self.prepared = scene, prepared
        self.prepare_ms = (time.perf_counter() - t0) * 1e3
        return True

    def start(self):
        """Submit the recorded frame and return at once; finish() waits for it and reads the image."""
        device = self.ctx.device
        self._t0 = time.perf_counter()
        with vk_call("rendering"):
            raw_result(vk.lib.vkResetFences(device, 1, self._fence_array))
            raw_result(vk.lib.vkQueueSubmit(self.ctx.queue, 1, self._submit_array, self.fence))
        self._submitted = True

    def submit(self, out: np.ndarray | None = None) -> RenderResult:
        """Run the recorded frame; the image is a new array, or `out` (H, W, 4) of the format's dtype,
        overwritten, for loops that must not allocate per frame."""
        self._check_out(out)
        self.start()
        return self.finish(out)

    def _check_out(self, out):
        shape = (self.scene.output.height, self.scene.output.width, 4)
        if out is not None and (out.shape != shape or out.dtype != self.dtype or not out.flags.c_contiguous):
            raise ValueError(f"out must be a contiguous {shape} {np.dtype(self.dtype)} array")

    def finish(self, out: np.ndarray | None = None) -> RenderResult:
        """Wait for the frame start() submitted; the image as in submit()."""
        if not self._submitted:
            raise RuntimeError("Frame.finish without start()")
        self._check_out(out)
        shape = (self.scene.output.height, self.scene.output.width, 4)
        t0 = self._t0
        with vk_call("rendering"):
            self._submitted = False
            wait_for_fence(self.ctx, self.fence, fences=self._fence_array)  # in slices: --timeout, Ctrl-C end it
        t1 = time.perf_counter()
        if self.linear:
            image = (self.resolve or self.color).read(self.dtype, shape[1], out)
        else:
            image = self.readback.read(self.dtype, shape[0] * shape[1] * 4, out)
            image = out if out is not None else image.reshape(shape)
        stats = {
            "prepare_ms": self.prepare_ms,
            "pipeline_ms": self.pipeline_ms,
            "submit_ms": (t1 - t0) * 1e3,
            "readback_ms": (time.perf_counter() - t1) * 1e3,
            "pipelines_built": self.pipelines_built,
            "spirv_compiled": self.spirv_compiled,
            "triangles": sum(obj.mesh.triangle_count for obj in self.scene.objects),
        }
        if self.query_pool is not None:
            stats["device_ms"] = self._device_ms()
        return RenderResult(image, self.key, stats)

    def _device_ms(self) -> float:
        data = vk.ffi.new("uint64_t[2]")
        with vk_call("reading timestamps"):
            vk.vkGetQueryPoolResults(self.ctx.device, self.query_pool, 0, 2, 16, data, 8,
                                     vk.VK_QUERY_RESULT_64_BIT | vk.VK_QUERY_RESULT_WAIT_BIT)
        return (data[1] - data[0]) * self.ctx.limits.timestampPeriod / 1e6

    def destroy(self):
        device = self.ctx.device
        if device is None or self.ctx.abandoned:  # abandoned: still running a shader; the process ends
            return
        try:
            vk.vkDeviceWaitIdle(device)
            # Only now may the bounded pipeline cache destroy what this frame's commands used.
            self.renderer.pipelines.release(getattr(self, "pipeline_handles", {}).values())
            self.pipeline_handles = {}
            if self.command_buffer is not None:
                vk.vkFreeCommandBuffers(device, self.ctx.command_pool, 1, [self.command_buffer])
                self.command_buffer = None
            if self.fence is not None:
                vk.vkDestroyFence(device, self.fence, None)
                self.fence = None
            if self.query_pool is not None:
                vk.vkDestroyQueryPool(device, self.query_pool, None)
                self.query_pool = None
            if self.flush_pool is not None:
                vk.vkDestroyQueryPool(device, self.flush_pool, None)
                self.flush_pool = None
            if self.descriptor_pool is not None:
                vk.vkDestroyDescriptorPool(device, self.descriptor_pool, None)
                self.descriptor_pool = None
            if self.textures is not None:
                self.textures.destroy()
                self.textures = None
            self.resources.destroy()
        except (vk.VkException, vk.VkError) as exc:
            raise RenderError(f"Vulkan failed while freeing a frame: {exc}") from None
