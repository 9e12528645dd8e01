"""The wgpu peer: wgpu-py (wgpu-native) on its Vulkan backend, which the ICD setting pins to lavapipe.

Takes a parsed `Scene` (phong or blinn objects, triangle lists, rgba8, one sample: base.peer_objects);
compiles the WGSL twin of shaders/ (renderer/bench/shaders/mesh.wgsl, behind the constants and the
uniform structs of renderer/layouts.py), encodes every frame (wgpu cannot resubmit) and hands on RGBA8
images copied back from a mapped buffer, top row first as ours.
"""

from __future__ import annotations

import time

import numpy as np

from .. import drivers, layouts
from .base import PeerObject, Unavailable, import_peer, peer_objects, shader_text

_WGSL_TYPES = {"vec4": "vec4<f32>", "mat4": "mat4x4<f32>"}


def wgsl_blocks() -> str:
    """The same blocks as WGSL uniform structs: for vec4 and mat4 members WGSL's uniform layout is std140's."""
    text = []
    for block in layouts.BLOCKS:
        members = "".join(
            f"    {name}: {f'array<{_WGSL_TYPES[kind]}, {count}>' if count else _WGSL_TYPES[kind]},\n"
            for name, kind, count in block.members)
        text.append(f"struct {block.name} {{\n{members}}}\n"
                    f"@group(0) @binding({block.binding}) var<uniform> {block.instance}_u: {block.name};\n")
    return "".join(text)


def wgsl_source(light_count: int, specular: bool, blinn: bool) -> str:
    """The WGSL module of one pipeline: the constants, the uniform structs, then the shader file."""
    return (f"\nconst LIGHT_COUNT: i32 = {light_count};\n"
            f"const HAS_SPECULAR: bool = {'true' if specular else 'false'};\n"
            f"const BLINN: bool = {'true' if blinn else 'false'};\n\n"
            + wgsl_blocks() + "\n" + shader_text("mesh.wgsl"))


class WgpuPeer:
    """wgpu-py (wgpu-native) on its Vulkan backend, which the ICD setting pins to lavapipe."""
    name = "wgpu"

    def open(self) -> dict:
        wgpu = import_peer("wgpu", "wgpu is not installed; pip install .[bench]")
        self.wgpu = wgpu
        t0 = time.perf_counter()
        adapter = wgpu.gpu.request_adapter_sync(power_preference="high-performance")
        if adapter is None:
            raise Unavailable("wgpu found no adapter")
        info = adapter.info
        if info["backend_type"] != "Vulkan" or "llvmpipe" not in info["device"]:
            # A timing on another driver would compare nothing with ours.
            raise Unavailable(f"wgpu picked {info['device']} on {info['backend_type']}, not lavapipe; "
                              f"set VK_ICD_FILENAMES={drivers.system_icd() or 'to a lavapipe ICD json'}")
        self.device = adapter.request_device_sync()
        self.pipelines = {}
        return {"version": wgpu.__version__, "device": info["device"], "api": info["backend_type"],
                "setup_ms": (time.perf_counter() - t0) * 1e3}

    def pipeline(self, obj: PeerObject, depth_test: bool):
        key = (obj.light_count, obj.specular, obj.blinn, depth_test)
        if key not in self.pipelines:
            module = self.device.create_shader_module(code=wgsl_source(obj.light_count, obj.specular, obj.blinn))
            buffers = [{"array_stride": 12, "step_mode": "vertex",
                        "attributes": [{"format": "float32x3", "offset": 0, "shader_location": loc}]}
                       for loc in (0, 1)]
            depth = None
            if depth_test:
                depth = {"format": "depth32float", "depth_write_enabled": True, "depth_compare": "less"}
            self.pipelines[key] = self.device.create_render_pipeline(
                layout="auto",
                vertex={"module": module, "entry_point": "vs_main", "buffers": buffers},
                primitive={"topology": "triangle-list", "cull_mode": "none", "front_face": "ccw"},
                depth_stencil=depth,
                multisample={"count": 1},
                fragment={"module": module, "entry_point": "fs_main", "targets": [{"format": "rgba8unorm"}]})
        return self.pipelines[key]

    def prepare(self, scene):
        return _WgpuFrame(self, scene)

    def close(self):
        self.pipelines.clear()
        self.device.destroy()


class _WgpuFrame:

    def __init__(self, peer: WgpuPeer, scene):
        frame_block, objects = peer_objects(scene)
        wgpu = self.wgpu = peer.wgpu
        device = self.device = peer.device
        out = scene.output
        self.width, self.height = w, h = out.width, out.height
        self.background = tuple(out.background)
        usage = wgpu.TextureUsage
        self.color = device.create_texture(size=(w, h, 1), format="rgba8unorm",
                                           usage=usage.RENDER_ATTACHMENT | usage.COPY_SRC)
        self.color_view = self.color.create_view()
        self.depth_view = None
        if scene.render.depth_test:
            self.depth = device.create_texture(size=(w, h, 1), format="depth32float",
                                               usage=usage.RENDER_ATTACHMENT)
            self.depth_view = self.depth.create_view()
        self.row_bytes = -(-w * 4 // 256) * 256  # copies need rows aligned to 256 bytes
        self.readback = device.create_buffer(size=self.row_bytes * h,
                                             usage=wgpu.BufferUsage.MAP_READ | wgpu.BufferUsage.COPY_DST)
        buf = wgpu.BufferUsage
        frame_ubo = self.frame_ubo = device.create_buffer_with_data(data=frame_block,
                                                                   usage=buf.UNIFORM | buf.COPY_DST)
        self.draws, self.object_ubos = [], []
        for obj in objects:
            pipeline = peer.pipeline(obj, scene.render.depth_test)
            object_ubo = device.create_buffer_with_data(data=obj.block, usage=buf.UNIFORM | buf.COPY_DST)
            self.object_ubos.append(object_ubo)
            bind_group = device.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=[
                {"binding": 0, "resource": {"buffer": frame_ubo, "offset": 0, "size": len(frame_block)}},
                {"binding": 1, "resource": {"buffer": object_ubo, "offset": 0, "size": len(obj.block)}}])
            vertex = [device.create_buffer_with_data(data=obj.positions.tobytes(), usage=buf.VERTEX),
                      device.create_buffer_with_data(data=obj.normals.tobytes(), usage=buf.VERTEX)]
            index = None
            if obj.indices is not None:
                index = device.create_buffer_with_data(data=obj.indices.tobytes(), usage=buf.INDEX)
            self.draws.append((pipeline, bind_group, vertex, index, obj.vertex_count))

    def update(self, scene):
        """Another frame of the same scene (a turntable's): rewrite the uniform buffers only."""
        queue = self.device.queue
        queue.write_buffer(self.frame_ubo, 0, layouts.pack_frame(scene).tobytes())
        for ubo, obj in zip(self.object_ubos, scene.objects, strict=True):
            queue.write_buffer(ubo, 0, layouts.pack_object(scene, obj).tobytes())

    def render(self) -> np.ndarray:
        # wgpu cannot resubmit a command buffer: encoding every frame is how wgpu is used, and its cost.
        encoder = self.device.create_command_encoder()
        depth = None
        if self.depth_view is not None:
            depth = {"view": self.depth_view, "depth_clear_value": 1.0, "depth_load_op": "clear",
                     "depth_store_op": "discard"}
        rpass = encoder.begin_render_pass(
            color_attachments=[{"view": self.color_view, "clear_value": self.background, "load_op": "clear",
                                "store_op": "store"}],
            depth_stencil_attachment=depth)
        for pipeline, bind_group, vertex, index, count in self.draws:
            rpass.set_pipeline(pipeline)
            rpass.set_bind_group(0, bind_group)
            rpass.set_vertex_buffer(0, vertex[0])
            rpass.set_vertex_buffer(1, vertex[1])
            if index is not None:
                rpass.set_index_buffer(index, "uint32")
                rpass.draw_indexed(count)
            else:
                rpass.draw(count)
        rpass.end()
        encoder.copy_texture_to_buffer(
            {"texture": self.color, "mip_level": 0, "origin": (0, 0, 0)},
            {"buffer": self.readback, "offset": 0, "bytes_per_row": self.row_bytes, "rows_per_image": self.height},
            (self.width, self.height, 1))
        self.device.queue.submit([encoder.finish()])
        self.readback.map_sync(self.wgpu.MapMode.READ)
        data = self.readback.read_mapped(copy=True)  # the one copy into host memory we own, as ours
        self.readback.unmap()
        rows = np.frombuffer(data, np.uint8).reshape(self.height, self.row_bytes // 4, 4)
        return rows[:, : self.width]

    def close(self):
        self.readback.destroy()
        self.color.destroy()
        self.draws.clear()

