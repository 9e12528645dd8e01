"""The peer harness: the same scenes rendered by this project, by moderngl and by wgpu-py, timed in one run.

Takes parsed `Scene`s (built here as `Case`s) and a list of peers; every peer draws the scene's
exact float32 geometry (renderer.scene.geometry.prepare) with the exact uniform bytes
(renderer.layouts.pack_frame / pack_object) through an equivalent shader (GLSL 330 for moderngl,
WGSL for wgpu, below). Before any timing is believed, each peer's image is compared with ours and
must agree within `tolerance` 8-bit levels; a peer that disagrees is reported without a timing.
Then repetitions alternate the peers (the order rotates every repetition), each repetition times a
few frames per peer, and the per-repetition medians are paired: ours/theirs per repetition, whose
median is the figure printed, because ratios taken seconds apart hold on a noisy shared machine
where absolute times drift. Every peer's frame includes its readback into a numpy array, as ours
(Frame.submit: submit, wait, copy to a host buffer, numpy copy) does.

Hands on a JSON-ready dict (`run_benchmark`) that cli.py prints, saves and plots.
The peers are imported lazily; a missing one is reported as unavailable, never an error.
"""

from __future__ import annotations

import math
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import layouts
from ..scene.geometry import prepare

ROOT = Path(__file__).resolve().parent.parent.parent
PEER_SCRIPTS = ROOT / "benchmarks" / "peers"
LAVAPIPE_ICD = Path("/usr/share/vulkan/icd.d/lvp_icd.x86_64.json")
TOLERANCE = 2  # 8-bit levels: "within a level or two"
PEER_NAMES = ("moderngl", "wgpu")


class Unsupported(Exception):
    """The peer cannot draw this scene (a feature the peer shaders here do not implement)."""


class Unavailable(Exception):
    """The peer's package or driver is missing on this machine."""


def prepare_environment() -> None:
    """Point every Vulkan user of this process at lavapipe and give llvmpipe and lavapipe the same threads.

    Set before any driver loads: our Vulkan side, wgpu's Vulkan backend and moderngl's llvmpipe all
    read these at device creation, so all peers run on the same CPU rasterizer with the same threads.
    """
    from ..drivers import select

    select(None)  # RENDERER_DRIVER / --driver, else the loader's variables, else the system's lavapipe
    os.environ.setdefault("LP_NUM_THREADS", str(os.cpu_count() or 1))
    # wgpu enables the Wayland surface extension, whose loader complains on stderr without this
    # directory; an empty private one silences it (no compositor is ever contacted).
    if "XDG_RUNTIME_DIR" not in os.environ:
        os.environ["XDG_RUNTIME_DIR"] = tempfile.mkdtemp(prefix="renderer-bench-xdg-")


def _check_supported(scene) -> None:
    out = scene.output
    if out.format != "rgba8" or out.samples != 1:
        raise Unsupported("peers draw rgba8 at 1 sample only")
    if scene.render.cull != "none":
        raise Unsupported("peers draw with cull = none only")
    if scene.camera.projection == "screen":
        raise Unsupported("peers draw perspective and orthographic cameras only")
    for obj in scene.objects:
        if getattr(obj, "shader", None) is not None:
            raise Unsupported("peers draw the built-in programs only, not custom shaders")
        if obj.shading not in ("phong", "blinn"):
            raise Unsupported(f"peers implement phong and blinn only, not {obj.shading}")
        if obj.mesh.topology != "triangle_list":
            raise Unsupported(f"peers draw triangle lists only, not {obj.mesh.topology}")


@dataclass
class _Object:
    """One object as every peer uploads it: geometry, uniform bytes and the shader's constants."""
    positions: np.ndarray
    normals: np.ndarray
    indices: np.ndarray | None
    block: bytes
    light_count: int
    specular: bool
    blinn: bool

    @property
    def vertex_count(self) -> int:
        return len(self.indices) if self.indices is not None else len(self.positions)


def _objects(scene) -> tuple[bytes, list[_Object]]:
    _check_supported(scene)
    frame_block = layouts.pack_frame(scene).tobytes()
    objects = []
    for obj in scene.objects:
        g = prepare(obj)
        objects.append(_Object(g.positions, g.normals, g.indices, layouts.pack_object(scene, obj).tobytes(),
                               len(scene.lights), obj.material.has_specular and bool(scene.lights),
                               obj.shading == "blinn"))
    return frame_block, objects


# ------------------------------------------------------------------ ours


class OursPeer:
    """This project: VulkanRenderer on lavapipe, one recorded frame resubmitted."""
    name = "ours"

    def open(self) -> dict:
        from ..vulkan import VulkanRenderer

        self.renderer = VulkanRenderer()
        info = self.renderer.ctx.device_info()
        return {"device": info["device"], "driver_info": info["driver_info"], "api": info["api_version"],
                "binding": info["binding_version"], "setup_ms": self.renderer.setup_ms, "driver": info["driver"],
                "driver_icd": info["driver_icd"]}

    def prepare(self, scene):
        return _OursFrame(self.renderer.prepare(scene, timestamps=True))

    def close(self):
        self.renderer.close()


class _OursFrame:
    def __init__(self, frame):
        self.frame = frame
        self.device_ms = None
        self._out = None  # one image array reused by every frame: no per-frame allocation

    def render(self) -> np.ndarray:
        result = self.frame.submit(out=self._out)
        self._out = result.image
        self.device_ms = result.stats.get("device_ms")
        return result.image  # overwritten by the next frame: callers that keep an image copy it

    def close(self):
        self.frame.destroy()


# ------------------------------------------------------------------ moderngl

def glsl_blocks() -> str:
    """The uniform blocks of renderer/layouts.py in GLSL 330 (no set/binding qualifiers: bound from the host)."""
    text = []
    for block in layouts.BLOCKS:
        members = "".join(f"    {kind} {name}{f'[{count}]' if count else ''};\n" for name, kind, count in block.members)
        text.append(f"layout(std140) uniform {block.name} {{\n{members}}} {block.instance};\n")
    return "".join(text)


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


_GLSL_HEADER = """#version 330
#define LIGHT_COUNT {light_count}
#define HAS_SPECULAR {specular}
{blinn}
"""

GLSL_VERTEX = """
in vec3 position;
in vec3 normal;
out vec3 world_position;
out vec3 world_normal;
void main() {
    vec4 p = vec4(position, 1.0);
    vec4 clip = object.clip_from_object * p;
    // The matrices give Vulkan's depth range z in [0, w]; GL clips z to [-w, w] and maps it back to
    // [0, 1], so remap: the same near/far clipping, the same depth values. The y flip for Vulkan stays:
    // GL's window origin is bottom-left and glReadPixels returns the bottom row first, so the rows come
    // back top row first, as Vulkan's.
    clip.z = 2.0 * clip.z - clip.w;
    gl_Position = clip;
    world_position = (object.world_from_object * p).xyz;
    world_normal = mat3(object.normal_from_object) * normal;
}
"""

# shaders/lighting.glsl and mesh.frag, line for line; the specialization constants become #defines.
GLSL_FRAGMENT = """
in vec3 world_position;
in vec3 world_normal;
out vec4 out_color;
float specular_power(float cos_angle, float shininess) {
    if (shininess == 0.0) {
        return 1.0;
    }
    return pow(max(cos_angle, 0.0), shininess);
}
vec3 shade(vec3 world_position, vec3 n) {
    vec3 v = normalize(frame.camera_position.xyz - world_position);
    vec3 sum = vec3(0.0);
    for (int i = 0; i < LIGHT_COUNT; ++i) {
        vec4 light = frame.light_vector[i];
        vec4 radiance = frame.light_radiance[i];
        vec3 l = light.xyz;
        float att = 1.0;
        if (light.w != 0.0) {
            vec3 to_light = light.xyz - world_position;
            float distance_squared = dot(to_light, to_light);
            l = to_light * inversesqrt(distance_squared);
            if (radiance.w != 0.0) {
                att = 1.0 / distance_squared;
            }
        }
        float n_dot_l = dot(n, l);
        float s = 0.0;
        if (HAS_SPECULAR && n_dot_l > 0.0) {
#ifdef SHADING_BLINN
            vec3 h = normalize(l + v);
            s = specular_power(dot(n, h), object.specular.w);
#else
            vec3 r = reflect(-l, n);
            s = specular_power(dot(r, v), object.specular.w);
#endif
        }
        sum += (object.diffuse.rgb * max(n_dot_l, 0.0) + object.specular.rgb * s) * radiance.rgb * att;
    }
    return clamp(object.ambient.rgb + sum, 0.0, 1.0);
}
void main() {
    out_color = vec4(shade(world_position, normalize(world_normal)), 1.0);
}
"""


def glsl_sources(light_count: int, specular: bool, blinn: bool) -> tuple[str, str]:
    header = _GLSL_HEADER.format(light_count=light_count, specular="true" if specular else "false",
                                 blinn="#define SHADING_BLINN" if blinn else "") + glsl_blocks()
    return header + GLSL_VERTEX, header + GLSL_FRAGMENT


class ModernglPeer:
    """moderngl: OpenGL 4.5 on llvmpipe through a standalone EGL context."""
    name = "moderngl"

    def open(self) -> dict:
        try:
            import moderngl
        except ImportError as exc:
            raise Unavailable(f"moderngl is not installed ({exc}); pip install .[bench]") from None
        self.mgl = moderngl
        t0 = time.perf_counter()
        try:
            self.ctx = moderngl.create_standalone_context(backend="egl")
        except Exception as exc:  # glcontext raises plain Exceptions when EGL or Mesa's DRI is missing
            raise Unavailable(f"no EGL context ({exc}); apt-get install libegl1 libegl-mesa0 "
                              "libgl1-mesa-dri") from None
        self.programs = {}
        info = self.ctx.info
        return {"version": moderngl.__version__, "device": info["GL_RENDERER"], "api": info["GL_VERSION"],
                "setup_ms": (time.perf_counter() - t0) * 1e3}

    def program(self, light_count: int, specular: bool, blinn: bool):
        key = (light_count, specular, blinn)
        if key not in self.programs:
            vertex, fragment = glsl_sources(*key)
            prog = self.ctx.program(vertex_shader=vertex, fragment_shader=fragment)
            prog["FrameUniforms"].binding = 0
            prog["ObjectUniforms"].binding = 1
            self.programs[key] = prog
        return self.programs[key]

    def prepare(self, scene):
        return _ModernglFrame(self, scene)

    def close(self):
        for prog in self.programs.values():
            prog.release()
        self.ctx.release()


class _ModernglFrame:
    device_ms = None

    def __init__(self, peer: ModernglPeer, scene):
        frame_block, objects = _objects(scene)
        ctx = self.ctx = peer.ctx
        self.mgl = peer.mgl
        # Make the context current for this frame's life: wgpu's adapter search, in the same process,
        # probes EGL too and leaves another context current.
        ctx.__enter__()
        out = scene.output
        self.size = (out.width, out.height)
        self.background = tuple(out.background)
        self.depth_test = scene.render.depth_test
        self.resources = []
        self.fbo = ctx.framebuffer(
            color_attachments=[self._keep(ctx.renderbuffer(self.size, 4))],
            depth_attachment=self._keep(ctx.depth_renderbuffer(self.size)) if self.depth_test else None)
        self.frame_ubo = self._keep(ctx.buffer(frame_block))
        self.draws = []
        for obj in objects:
            prog = peer.program(obj.light_count, obj.specular, obj.blinn)
            content = [(self._keep(ctx.buffer(obj.positions.tobytes())), "3f", "position"),
                       (self._keep(ctx.buffer(obj.normals.tobytes())), "3f", "normal")]
            index = self._keep(ctx.buffer(obj.indices.tobytes())) if obj.indices is not None else None
            vao = self._keep(ctx.vertex_array(prog, content, index_buffer=index, index_element_size=4))
            self.draws.append((self._keep(ctx.buffer(obj.block)), vao, obj.vertex_count))

    def _keep(self, resource):
        self.resources.append(resource)
        return resource

    def update(self, scene):
        """Another frame of the same scene (a turntable's): rewrite the uniform buffers only."""
        self.frame_ubo.write(layouts.pack_frame(scene).tobytes())
        for (ubo, _, _), obj in zip(self.draws, scene.objects, strict=True):
            ubo.write(layouts.pack_object(scene, obj).tobytes())

    def render(self) -> np.ndarray:
        ctx, mgl = self.ctx, self.mgl
        ctx.enable_only(mgl.DEPTH_TEST if self.depth_test else mgl.NOTHING)
        self.fbo.use()
        self.fbo.clear(*self.background, depth=1.0)
        self.frame_ubo.bind_to_uniform_block(0)
        for ubo, vao, count in self.draws:
            ubo.bind_to_uniform_block(1)
            vao.render(mgl.TRIANGLES, vertices=count)
        # glReadPixels waits for the draw and copies into a new bytes object: one copy, as ours.
        data = self.fbo.read(components=4, alignment=1)
        w, h = self.size
        return np.frombuffer(data, np.uint8).reshape(h, w, 4)

    def close(self):
        self.fbo.release()
        for resource in reversed(self.resources):
            resource.release()
        self.ctx.__exit__(None, None, None)


# ------------------------------------------------------------------ wgpu

WGSL = """
const LIGHT_COUNT: i32 = {light_count};
const HAS_SPECULAR: bool = {specular};
const BLINN: bool = {blinn};

{blocks}
struct Varyings {{
    @builtin(position) clip: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) world_normal: vec3<f32>,
}}

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> Varyings {{
    var out: Varyings;
    let p = vec4<f32>(position, 1.0);
    let c = object_u.clip_from_object * p;
    // The matrices flip y for Vulkan; wgpu's NDC is y up and it flips the viewport itself, so
    // flip back: the net transform is then exactly ours, rows top first. Depth is [0, w] in both.
    out.clip = vec4<f32>(c.x, -c.y, c.z, c.w);
    out.world_position = (object_u.world_from_object * p).xyz;
    let m = object_u.normal_from_object;
    out.world_normal = mat3x3<f32>(m[0].xyz, m[1].xyz, m[2].xyz) * normal;
    return out;
}}

fn specular_power(cos_angle: f32, shininess: f32) -> f32 {{
    if (shininess == 0.0) {{
        return 1.0;
    }}
    return pow(max(cos_angle, 0.0), shininess);
}}

fn shade(world_position: vec3<f32>, n: vec3<f32>) -> vec3<f32> {{
    let v = normalize(frame_u.camera_position.xyz - world_position);
    var sum = vec3<f32>(0.0);
    for (var i: i32 = 0; i < LIGHT_COUNT; i++) {{
        let light = frame_u.light_vector[i];
        let radiance = frame_u.light_radiance[i];
        var l = light.xyz;
        var att: f32 = 1.0;
        if (light.w != 0.0) {{
            let to_light = light.xyz - world_position;
            let distance_squared = dot(to_light, to_light);
            l = to_light * inverseSqrt(distance_squared);
            if (radiance.w != 0.0) {{
                att = 1.0 / distance_squared;
            }}
        }}
        let n_dot_l = dot(n, l);
        var s: f32 = 0.0;
        if (HAS_SPECULAR && n_dot_l > 0.0) {{
            if (BLINN) {{
                s = specular_power(dot(n, normalize(l + v)), object_u.specular.w);
            }} else {{
                s = specular_power(dot(reflect(-l, n), v), object_u.specular.w);
            }}
        }}
        sum += (object_u.diffuse.rgb * max(n_dot_l, 0.0) + object_u.specular.rgb * s) * radiance.rgb * att;
    }}
    return clamp(object_u.ambient.rgb + sum, vec3<f32>(0.0), vec3<f32>(1.0));
}}

@fragment
fn fs_main(v_in: Varyings) -> @location(0) vec4<f32> {{
    return vec4<f32>(shade(v_in.world_position, normalize(v_in.world_normal)), 1.0);
}}
"""


def wgsl_source(light_count: int, specular: bool, blinn: bool) -> str:
    return WGSL.format(light_count=light_count, specular="true" if specular else "false",
                       blinn="true" if blinn else "false", blocks=wgsl_blocks())


class WgpuPeer:
    """wgpu-py (wgpu-native) on its Vulkan backend, which the ICD setting pins to lavapipe."""
    name = "wgpu"

    def open(self) -> dict:
        try:
            import wgpu
        except ImportError as exc:
            raise Unavailable(f"wgpu is not installed ({exc}); pip install .[bench]") from None
        self.wgpu = wgpu
        t0 = time.perf_counter()
        adapter = wgpu.gpu.request_adapter_sync(power_preference="high-performance")
        if adapter is None:
            raise Unavailable("wgpu found no adapter")
        info = adapter.info
        if info["backend_type"] != "Vulkan" or "llvmpipe" not in info["device"]:
            # A timing on another driver would compare nothing with ours.
            raise Unavailable(f"wgpu picked {info['device']} on {info['backend_type']}, not lavapipe; "
                              f"set VK_ICD_FILENAMES={LAVAPIPE_ICD}")
        self.device = adapter.request_device_sync()
        self.pipelines = {}
        return {"version": wgpu.__version__, "device": info["device"], "api": info["backend_type"],
                "setup_ms": (time.perf_counter() - t0) * 1e3}

    def pipeline(self, obj: _Object, depth_test: bool):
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
    device_ms = None

    def __init__(self, peer: WgpuPeer, scene):
        frame_block, objects = _objects(scene)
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
        frame_ubo = device.create_buffer_with_data(data=frame_block, usage=buf.UNIFORM)
        self.draws = []
        for obj in objects:
            pipeline = peer.pipeline(obj, scene.render.depth_test)
            object_ubo = device.create_buffer_with_data(data=obj.block, usage=buf.UNIFORM)
            bind_group = device.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=[
                {"binding": 0, "resource": {"buffer": frame_ubo, "offset": 0, "size": len(frame_block)}},
                {"binding": 1, "resource": {"buffer": object_ubo, "offset": 0, "size": len(obj.block)}}])
            vertex = [device.create_buffer_with_data(data=obj.positions.tobytes(), usage=buf.VERTEX),
                      device.create_buffer_with_data(data=obj.normals.tobytes(), usage=buf.VERTEX)]
            index = None
            if obj.indices is not None:
                index = device.create_buffer_with_data(data=obj.indices.tobytes(), usage=buf.INDEX)
            self.draws.append((pipeline, bind_group, vertex, index, obj.vertex_count))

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


# ------------------------------------------------------------------ reference


class ReferencePeer:
    """The numpy reference pipeline, `reference.render(scene)`, if it exists yet."""
    name = "reference"

    def open(self) -> dict:
        try:
            import reference
        except ImportError as exc:
            raise Unavailable(f"import reference failed ({exc})") from None
        if not callable(getattr(reference, "render", None)):
            raise Unavailable("reference has no render(scene) yet")
        self.module = reference
        return {"version": getattr(reference, "__version__", "checkout"), "device": "numpy " + np.__version__}

    def prepare(self, scene):
        return _ReferenceFrame(self.module, scene)

    def close(self):
        pass


class _ReferenceFrame:
    device_ms = None

    def __init__(self, module, scene):
        self.module, self.scene = module, scene

    def render(self) -> np.ndarray:
        return np.asarray(self.module.render(self.scene))

    def close(self):
        pass


PEERS = {"ours": OursPeer, "moderngl": ModernglPeer, "wgpu": WgpuPeer, "reference": ReferencePeer}


# ------------------------------------------------------------------ cases


def sphere_scene(subdivisions: int = 158, size: int = 1024, lights: int = 1) -> str:
    """The Phong sphere of the benchmarks; subdivisions 158 is 99,224 triangles (4 s^2 - 4 s)."""
    light_text = ""
    for i in range(lights):
        if lights == 1:
            position, color, intensity = (2.0, 2.0, 3.0), (1.0, 1.0, 1.0), 1.0
        else:
            # Spread around the front of the sphere, dim enough that the sum does not clip everywhere.
            angle = 2 * math.pi * i / lights
            position = (round(3 * math.cos(angle), 4), round(3 * math.sin(angle), 4), 3.0)
            color = (0.5 + 0.5 * math.cos(angle), 0.5 + 0.5 * math.sin(angle), 0.6)
            intensity = 0.15
        light_text += (f"[[lights]]\ntype = \"point\"\nposition = {list(position)}\n"
                       f"color = {[round(c, 4) for c in color]}\nintensity = {intensity}\n")
    return f"""
[output]
width = {size}
height = {size}
[camera]
projection = "perspective"
eye = [0, 0, 2.6]
target = [0, 0, 0]
fov_y = 45
near = 0.1
far = 10
{light_text}
[[materials]]
name = "m"
diffuse = [0.8, 0.3, 0.2]
specular = [0.5, 0.5, 0.5]
shininess = 32
[[objects]]
mesh = "sphere"
subdivisions = {subdivisions}
material = "m"
shading = "phong"
"""


TRIANGLE_SCENE = """
[output]
width = 1024
height = 1024
[camera]
projection = "perspective"
eye = [0, 0, 3]
target = [0, 0, 0]
fov_y = 45
near = 0.1
far = 10
[[lights]]
type = "point"
position = [2, 2, 3]
[[materials]]
name = "m"
diffuse = [0.8, 0.3, 0.2]
specular = [0.5, 0.5, 0.5]
[[objects]]
vertices = [[-0.5, -0.4, 0], [0.5, -0.4, 0], [0, 0.5, 0]]
normals = [[0, 0, 1], [0, 0, 1], [0, 0, 1]]
material = "m"
shading = "phong"
"""

# The small scene of the whole-process start figures (the same one benchmarks/bench_renderer.py uses).
SMALL_SCENE = """
[output]
width = 128
height = 128
[camera]
projection = "perspective"
eye = [0, 0, 3]
target = [0, 0, 0]
fov_y = 45
near = 0.1
far = 10
[[lights]]
type = "point"
position = [2, 2, 3]
[[materials]]
name = "m"
diffuse = [0.8, 0.3, 0.2]
specular = [0.5, 0.5, 0.5]
[[objects]]
mesh = "sphere"
subdivisions = 16
material = "m"
shading = "phong"
"""


@dataclass
class Case:
    name: str
    title: str
    scene: object  # a Scene
    group: str = "main"  # "main", "triangles" (ladder), "pixels" (ladder)
    reference: bool = False  # the numpy reference is slow: only on the main cases
    x: float = 0.0  # the ladder's axis value (triangles or pixels)


def build_cases(quick: bool) -> list[Case]:
    from ..scene import load_scene, parse_scene

    def sphere(name, title, group="main", x=0.0, reference=False, **kw):
        return Case(name, title, parse_scene(sphere_scene(**kw), f"{name}.toml"), group, reference, x)

    cases = [
        sphere("phong100k", "100k-triangle Phong sphere, 1 light, 1024x1024", reference=True),
        sphere("phong100k_16", "100k-triangle Phong sphere, 16 lights, 1024x1024", lights=16, reference=True),
        Case("triangle", "one triangle, 1024x1024 (fixed per-frame cost)",
             parse_scene(TRIANGLE_SCENE, "triangle.toml"), reference=True),
    ]
    bunny = ROOT / "scenes" / "bunny.toml"
    if bunny.exists():
        cases.append(Case("bunny", "Stanford bunny (69k triangles, 2 lights), 400x400", load_scene(bunny),
                          reference=True))
    for s in ((16, 50, 500) if not quick else (16, 50)):
        tris = 4 * s * s - 4 * s
        cases.append(sphere(f"tris_{tris}", f"sphere, {tris:,} triangles, 1024x1024", "triangles", tris,
                            subdivisions=s))
    for size in ((256, 512, 2048, 4096) if not quick else (256, 512)):
        cases.append(sphere(f"pixels_{size}", f"100k sphere at {size}x{size}", "pixels", size * size, size=size))
    return cases


# ------------------------------------------------------------------ checks and arithmetic


def compare_images(ours: np.ndarray, theirs: np.ndarray, tolerance: int = TOLERANCE) -> dict:
    """Max 8-bit level difference over all channels; `agrees` only within `tolerance` everywhere."""
    ours, theirs = np.asarray(ours), np.asarray(theirs)
    if ours.shape != theirs.shape:
        return {"agrees": False, "max_diff": None, "bad_pixels": None,
                "reason": f"shape {theirs.shape} != ours {ours.shape}"}
    diff = np.abs(ours.astype(np.int16) - theirs.astype(np.int16)).max(axis=-1)
    max_diff = int(diff.max()) if diff.size else 0
    bad = int((diff > tolerance).sum())
    result = {"agrees": max_diff <= tolerance, "max_diff": max_diff, "bad_pixels": bad}
    if bad:
        result["reason"] = f"{bad} pixel(s) differ by more than {tolerance} levels (max {max_diff})"
    return result


def ratios(ours: list[float], theirs: list[float]) -> dict:
    """ours/theirs pairwise per repetition (same moment, same machine load), and their median.

    Below 1 we are faster. `ratio_of_medians` is given too; the two differ when the load drifted.
    """
    per_rep = [a / b for a, b in zip(ours, theirs, strict=False) if b > 0]
    if not per_rep:
        return {"per_rep": [], "median": None, "ratio_of_medians": None}
    return {"per_rep": [round(r, 4) for r in per_rep], "median": statistics.median(per_rep),
            "ratio_of_medians": statistics.median(ours) / statistics.median(theirs)}


def frames_for(estimate_ms: float, budget_ms: float, limit: int = 20) -> int:
    """Frames per repetition per peer: enough to fill `budget_ms`, at least 1."""
    if estimate_ms <= 0:
        return limit
    return max(1, min(limit, int(budget_ms / estimate_ms)))


def rotation(names: list[str], rep: int) -> list[str]:
    """The order of repetition `rep`: rotated by one each time, so nobody always runs first (or last)."""
    if not names:
        return []
    k = rep % len(names)
    return names[k:] + names[:k]


@dataclass
class _Entry:
    peer: object
    frame: object = None
    status: str = "ok"
    detail: str = ""
    first_ms: float | None = None
    check: dict = field(default_factory=dict)
    reps: list = field(default_factory=list)  # per repetition: list of frame times (ms)
    device: list = field(default_factory=list)  # ours only: device ms per frame


def measure_case(case: Case, peers: dict, reps: int, budget_ms: float, tolerance: int = TOLERANCE,
                 log=print) -> dict:
    """One case: prepare every peer, check images against ours, then alternate timed repetitions."""
    entries = {name: _Entry(peer) for name, peer in peers.items()}
    if "ours" not in entries:
        raise ValueError("the harness needs 'ours' to compare with")
    try:
        for name, e in entries.items():
            if name == "reference" and not case.reference:
                e.status, e.detail = "skipped", "the reference runs on the main cases only"
                continue
            try:
                e.frame = e.peer.prepare(case.scene)
                t0 = time.perf_counter()
                e.image = np.array(e.frame.render())  # first draw: LLVM compiles the shaders here, for every peer
                e.first_ms = (time.perf_counter() - t0) * 1e3
            except Unsupported as exc:
                e.status, e.detail = "unsupported", str(exc)
            except Exception as exc:
                if name == "ours":
                    raise
                e.status, e.detail = "error", f"{type(exc).__name__}: {exc}"
            if e.status != "ok" and e.frame is not None:
                e.frame.close()
                e.frame = None
        ours_image = entries["ours"].image
        for name, e in entries.items():
            if name != "ours" and e.status == "ok":
                e.check = compare_images(ours_image, e.image, tolerance)
                if not e.check["agrees"]:
                    # No timing for a peer that drew something else: it would compare different work.
                    e.status, e.detail = "disagrees", e.check["reason"]
            e.image = None
        active = [n for n, e in entries.items() if e.status == "ok"]
        # A second, untimed frame estimates steady cost, to size the repetitions.
        estimate = {}
        for name in (n for n in active if n != "reference"):
            t0 = time.perf_counter()
            entries[name].frame.render()
            estimate[name] = (time.perf_counter() - t0) * 1e3
        timed = [n for n in active if n != "reference"]
        frames = frames_for(max((estimate[n] for n in timed), default=0.0), budget_ms)
        for rep in range(reps):
            for name in rotation(active, rep):
                e = entries[name]
                if name == "reference" and rep >= min(reps, 3):
                    continue  # seconds per frame: three single frames are enough for a 10x question
                count = 1 if name == "reference" else frames
                times = []
                for _ in range(count):
                    t0 = time.perf_counter()
                    e.frame.render()
                    times.append((time.perf_counter() - t0) * 1e3)
                    if e.frame.device_ms is not None:
                        e.device.append(e.frame.device_ms)
                e.reps.append(times)
        # The last frame of each peer is checked again: a timing of frames that went wrong is no timing.
        ours_last = np.array(entries["ours"].frame.render())
        for name in active:
            if name == "ours":
                continue
            e = entries[name]
            check = compare_images(ours_last, e.frame.render(), tolerance)
            if not check["agrees"]:
                e.status, e.detail = "disagrees", "after timing: " + check["reason"]
                e.check = check
    finally:
        for e in entries.values():
            if e.frame is not None:
                e.frame.close()
                e.frame = None
    return _case_result(case, entries, frames if "frames" in locals() else 0)


def _case_result(case: Case, entries: dict, frames: int) -> dict:
    scene = case.scene
    result = {"name": case.name, "title": case.title, "group": case.group, "x": case.x,
              "width": scene.output.width, "height": scene.output.height,
              "triangles": int(sum(o.mesh.triangle_count for o in scene.objects)),
              "frames_per_rep": frames, "peers": {}, "ratios": {}}
    rep_medians = {}
    for name, e in entries.items():
        row = {"status": e.status}
        if e.detail:
            row["detail"] = e.detail
        if e.check:
            row["max_diff"] = e.check.get("max_diff")
            row["bad_pixels"] = e.check.get("bad_pixels")
        if e.first_ms is not None:
            row["first_ms"] = round(e.first_ms, 3)
        if e.status == "ok" and e.reps:
            medians = [statistics.median(t) for t in e.reps]
            rep_medians[name] = medians
            row["median_ms"] = statistics.median([x for t in e.reps for x in t])
            row["rep_medians_ms"] = [round(m, 3) for m in medians]
            if e.device:
                row["device_ms"] = statistics.median(e.device)
                row["wall_over_device"] = row["median_ms"] / row["device_ms"]
        result["peers"][name] = row
    if "ours" in rep_medians:
        for name, medians in rep_medians.items():
            if name != "ours":
                result["ratios"][name] = ratios(rep_medians["ours"], medians)
    return result


# ------------------------------------------------------------------ steady state


def measure_steady(scene, peers: dict, total_frames: int, chunk: int = 100, log=print) -> dict:
    """`total_frames` frames per peer in a loop, in chunks of `chunk`, the peers alternating by chunk."""
    frames = {}
    times = {name: [] for name in peers}
    statuses = {}
    try:
        for name, peer in peers.items():
            if name == "reference":
                continue
            try:
                frames[name] = peer.prepare(scene)
                frames[name].render()
            except Exception as exc:
                if name == "ours":
                    raise
                statuses[name] = f"error: {type(exc).__name__}: {exc}"
                frames.pop(name, None)
        names = list(frames)
        chunks = -(-total_frames // chunk)
        for c in range(chunks):
            for name in rotation(names, c):
                f = frames[name]
                for _ in range(min(chunk, total_frames - c * chunk)):
                    t0 = time.perf_counter()
                    f.render()
                    times[name].append((time.perf_counter() - t0) * 1e3)
    finally:
        for f in frames.values():
            f.close()
    out = {"frames": total_frames, "chunk": chunk, "peers": {}, "ratios": {}}
    for name in names:
        t = np.asarray(times[name])
        out["peers"][name] = {"status": "ok", "median_ms": float(np.median(t)), "mean_ms": float(t.mean()),
                              "p99_ms": float(np.percentile(t, 99)), "max_ms": float(t.max()),
                              "total_s": float(t.sum() / 1e3),
                              "first_chunk_median_ms": float(np.median(t[:chunk])),
                              "last_chunk_median_ms": float(np.median(t[-chunk:]))}
    for name, status in statuses.items():
        out["peers"][name] = {"status": "error", "detail": status}
    if "ours" in times and times["ours"]:
        ours_chunks = [statistics.median(times["ours"][i:i + chunk]) for i in range(0, total_frames, chunk)]
        for name in names:
            if name != "ours":
                theirs = [statistics.median(times[name][i:i + chunk]) for i in range(0, total_frames, chunk)]
                out["ratios"][name] = ratios(ours_chunks, theirs)
    return out


# ------------------------------------------------------------------ whole-process starts


def start_commands(scene_path: Path, out_dir: Path, names) -> dict:
    """The command lines a user would run: `renderer render`, and the peers' equivalent scripts."""
    python = sys.executable
    console = Path(python).parent / "renderer"
    ours = [str(console)] if console.exists() else [python, "-m", "renderer"]
    commands = {"ours": ours + ["render", str(scene_path), "-o", str(out_dir / "ours.png")]}
    for name in names:
        script = PEER_SCRIPTS / f"{name}_render.py"
        if script.exists():
            commands[name] = [python, str(script), str(scene_path), "-o", str(out_dir / f"{name}.png")]
    return commands


def _cache_env(cache_dir: Path) -> dict:
    """Every shader cache of every peer in `cache_dir`: ours (SPIR-V) and Mesa's (GL and Vulkan)."""
    env = dict(os.environ)
    env["RENDERER_CACHE_DIR"] = str(cache_dir / "renderer")
    env["MESA_SHADER_CACHE_DIR"] = str(cache_dir / "mesa")
    env["XDG_CACHE_HOME"] = str(cache_dir / "xdg")
    return env


def measure_starts(names, reps: int, timeout: float = 120.0, log=print) -> dict:
    """Whole-process render of the small scene, cold (every shader cache empty) and warm (caches primed).

    "Cold" does not drop the OS page cache (that would disturb the machine's other users), so it is
    cold for the compilers, warm for the files. Images of each peer are compared with ours too.
    """
    from PIL import Image

    out = {"scene": "small (128x128 sphere, 16 subdivisions)", "reps": reps, "cold": {}, "warm": {}, "ratios": {},
           "checks": {}}
    with tempfile.TemporaryDirectory(prefix="renderer-bench-") as tmp:
        tmp = Path(tmp)
        scene_path = tmp / "small.toml"
        scene_path.write_text(SMALL_SCENE)
        commands = start_commands(scene_path, tmp, names)
        failed = {}

        cpu = {n: [] for n in commands}  # CPU ms of the child, all its threads (getrusage), per warm run

        def run(name, env):
            import resource

            c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            proc = subprocess.run(commands[name], env=env, capture_output=True, text=True, timeout=timeout)
            elapsed = (time.perf_counter() - t0) * 1e3
            c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            if env is warm_env:
                cpu[name].append((c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime) * 1e3)
            if proc.returncode != 0:
                failed[name] = (proc.stderr.strip().splitlines() or [f"exit {proc.returncode}"])[-1]
                return None
            return elapsed

        warm_dir = tmp / "warm"
        warm_env = _cache_env(warm_dir)
        for name in commands:
            run(name, warm_env)  # primes the warm caches (and checks the command works)
        live = [n for n in commands if n not in failed]
        for mode in ("cold", "warm"):
            samples = {n: [] for n in live}
            for rep in range(reps):
                for name in rotation(live, rep):
                    if mode == "cold":
                        cold_dir = tmp / f"cold-{rep}-{name}"
                        elapsed = run(name, _cache_env(cold_dir))
                        shutil.rmtree(cold_dir, ignore_errors=True)
                    else:
                        elapsed = run(name, warm_env)
                    if elapsed is not None:
                        samples[name].append(elapsed)
            for name in live:
                s = samples[name]
                out[mode][name] = {"median_ms": statistics.median(s) if s else None, "samples_ms": s}
                if mode == "warm" and len(cpu[name]) > 1:
                    out[mode][name]["cpu_ms"] = statistics.median(cpu[name][1:])  # [0]: the priming run
            if samples.get("ours"):
                for name in live:
                    if name != "ours" and samples[name]:
                        out["ratios"].setdefault(name, {})[mode] = ratios(samples["ours"], samples[name])
        for name, why in failed.items():
            out["cold"].setdefault(name, {})["error"] = why
        ours_png = tmp / "ours.png"
        if ours_png.exists():
            ours = np.asarray(Image.open(ours_png).convert("RGBA"))
            for name in live:
                if name != "ours" and (tmp / f"{name}.png").exists():
                    out["checks"][name] = compare_images(ours, np.asarray(Image.open(tmp / f"{name}.png")
                                                                          .convert("RGBA")))
        out["commands"] = {n: " ".join(Path(c).name if i == 0 else c for i, c in enumerate(cmd))
                           for n, cmd in commands.items()}
    return out


# ------------------------------------------------------------------ the run


def open_peers(names, log=print) -> tuple[dict, dict]:
    """Open each named peer; those that cannot open are listed with the reason, not raised."""
    peers, info = {}, {}
    for name in names:
        peer = PEERS[name]()
        try:
            info[name] = peer.open()
            peers[name] = peer
        except Unavailable as exc:
            info[name] = {"unavailable": str(exc)}
            log(f"{name}: unavailable: {exc}")
    return peers, info


def machine_info() -> dict:
    import re

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"date": time.strftime("%Y-%m-%d %H:%M"), "cpu": cpu, "cores": os.cpu_count(),
            "python": platform.python_version(), "numpy": np.__version__,
            "lp_num_threads": os.environ.get("LP_NUM_THREADS"), "os": platform.platform(),
            "kernel": re.sub(r"\s+", " ", platform.release())}


def evaluate_targets(results: dict) -> list[dict]:
    """The issue's targets, each as a ratio measured in this run: met, not met, or not measured."""
    cases = {c["name"]: c for c in results["cases"]}
    main = cases.get("phong100k", {})
    targets = []

    def target(name, goal, measured, met, note=""):
        targets.append({"target": name, "goal": goal, "measured": measured, "met": met, "note": note})

    for peer, limit in (("moderngl", 0.9), ("wgpu", 0.7)):
        r = main.get("ratios", {}).get(peer, {}).get("median")
        status = main.get("peers", {}).get(peer, {}).get("status", "not run")
        target(f"100k Phong frame, ours/{peer}", f"<= {limit}", r, None if r is None else r <= limit,
               "" if r is not None else f"{peer}: {status}")
    wd = main.get("peers", {}).get("ours", {}).get("wall_over_device")
    target("100k Phong frame, ours wall/device", "<= 1.05", wd, None if wd is None else wd <= 1.05)
    warm = results.get("starts", {}).get("warm", {}).get("ours", {}).get("cpu_ms")
    target("warm whole-process render, small scene (CPU ms)", "< 250", warm, None if warm is None else warm < 250)
    many = results.get("objects", {}).get("peers", {}).get("ours", {}).get("many_over_one")
    target("64 objects / the same triangles as one object, ours (CPU)", "<= 1.15", many,
           None if many is None else many <= 1.15)
    # The turntable figure is frames per second (wall): overlap shortens the wall, not the CPU.
    spin_ratios = results.get("turntable", {}).get("ratios", {}).get("moderngl", {})
    spin, spin_cpu = (spin_ratios.get(k, {}).get("median") for k in ("wall", "cpu"))
    spin_status = results.get("turntable", {}).get("peers", {}).get("moderngl", {})
    target("40-frame turntable, whole process, ours/moderngl (wall)", "<= 0.75", spin,
           None if spin is None else spin <= 0.75,
           f"CPU ratio {spin_cpu:.3f}" + _same_png_note(results) if spin_cpu is not None
           else f"moderngl: {spin_status.get('detail', spin_status.get('status', 'not run'))}")
    ref = main.get("ratios", {}).get("reference", {}).get("median")
    ref_status = main.get("peers", {}).get("reference", {})
    target("100k Phong frame, reference/ours", "<= 10", None if ref is None else 1 / ref,
           None if ref is None else 1 / ref <= 10,
           "" if ref is not None else f"reference: {ref_status.get('detail', ref_status.get('status', 'not run'))}")
    return targets


def _same_png_note(results: dict) -> str:
    same = results.get("turntable", {}).get("ratios", {}).get("moderngl_same_png", {})
    wall, cpu = (same.get(k, {}).get("median") for k in ("wall", "cpu"))
    if wall is None:
        return ""
    return f"; against moderngl with our PNG writer: wall {wall:.3f}, CPU {cpu:.3f}"


def run_benchmark(names=("ours", *PEER_NAMES, "reference"), quick: bool = False, log=print) -> dict:
    prepare_environment()
    reps = 3 if quick else 7
    budget_ms = 150.0 if quick else 400.0
    results = {"machine": machine_info(), "mode": "quick" if quick else "full", "reps": reps,
               "tolerance_levels": TOLERANCE, "cases": []}
    t_start = time.perf_counter()
    peers, info = open_peers(names, log)
    results["peers"] = info
    if "ours" not in peers:
        raise RuntimeError("our own renderer could not open")
    try:
        for case in build_cases(quick):
            ladder_reps = reps if case.group == "main" else max(3, reps - 2)
            log(f"... {case.title}")
            result = measure_case(case, peers, ladder_reps, budget_ms, log=log)
            results["cases"].append(result)
            log(format_case(result))
        from ..scene import parse_scene
        from .sequences import measure_objects

        log("... 64 objects against the same triangles as one object")
        results["objects"] = measure_objects(peers, reps, log=log)
        steady_frames = 200 if quick else 1000
        log(f"... steady state: {steady_frames} frames of the small scene")
        results["steady"] = measure_steady(parse_scene(SMALL_SCENE, "small.toml"), peers, steady_frames)
        results["steady"]["scene"] = "small (128x128 sphere, 1,920 triangles)"
    finally:
        for peer in peers.values():
            peer.close()
    log("... whole-process starts")
    results["starts"] = measure_starts([n for n in peers if n in PEER_NAMES], 2 if quick else 5, log=log)
    from .sequences import measure_turntable

    log("... turntable, whole process")
    results["turntable"] = measure_turntable([n for n in peers if n in PEER_NAMES], 2 if quick else 4, log=log)
    results["targets"] = evaluate_targets(results)
    results["elapsed_s"] = time.perf_counter() - t_start
    return results


# ------------------------------------------------------------------ printing


def _fmt(value, digits=1, suffix=""):
    return "-" if value is None else f"{value:.{digits}f}{suffix}"


def format_case(case: dict) -> str:
    lines = [f"{case['title']}: {case['triangles']:,} triangles, {case['width']}x{case['height']}, "
             f"{case['frames_per_rep']} frame(s) x {len(next(iter(case['peers'].values())).get('rep_medians_ms', []))}"
             " rep(s)"]
    lines.append(f"  {'peer':<10}{'median ms':>10}{'first ms':>10}{'max diff':>9}  ours/peer  (per repetition)")
    for name, row in case["peers"].items():
        if row["status"] != "ok":
            lines.append(f"  {name:<10}{row['status']}: {row.get('detail', '')}")
            continue
        diff = "-" if name == "ours" else str(row.get("max_diff"))
        extra = ""
        if name == "ours" and "device_ms" in row:
            extra = f"  device {row['device_ms']:.2f} ms, wall/device {row['wall_over_device']:.3f}"
        r = case["ratios"].get(name)
        if r and r["median"] is not None:
            extra = f"  {r['median']:.3f}      ({' '.join(f'{x:.2f}' for x in r['per_rep'])})"
        lines.append(f"  {name:<10}{_fmt(row.get('median_ms'), 2):>10}{_fmt(row.get('first_ms')):>10}{diff:>9}"
                     + extra)
    return "\n".join(lines)


def format_report(results: dict) -> str:
    m = results["machine"]
    lines = [f"# renderer bench --peers, {m['date']}, {m['cpu']}, {m['cores']} cores, "
             f"LP_NUM_THREADS={m['lp_num_threads']}, {results['mode']} run"]
    for name, info in results["peers"].items():
        if "unavailable" in info:
            lines.append(f"  {name}: unavailable ({info['unavailable']})")
        else:
            version = info.get("version") or info.get("binding", "")
            lines.append(f"  {name}: {info.get('device', '')} / {info.get('api', '')} / {version}"
                         + (f" / setup {info['setup_ms']:.0f} ms" if "setup_ms" in info else ""))
    lines.append("")
    for case in results["cases"]:
        lines.append(format_case(case))
    steady = results.get("steady")
    if steady:
        lines.append(f"steady state: {steady['frames']} frames of the {steady.get('scene', 'scene')}, "
                     f"chunks of {steady['chunk']}")
        for name, row in steady["peers"].items():
            if row["status"] != "ok":
                lines.append(f"  {name:<10}{row.get('detail', row['status'])}")
                continue
            r = steady["ratios"].get(name)
            ratio = f"  ours/peer {r['median']:.3f}" if r and r["median"] else ""
            lines.append(f"  {name:<10}median {row['median_ms']:.3f} ms, p99 {row['p99_ms']:.3f}, "
                         f"max {row['max_ms']:.2f}, total {row['total_s']:.2f} s; first/last chunk "
                         f"{row['first_chunk_median_ms']:.3f}/{row['last_chunk_median_ms']:.3f} ms{ratio}")
    from .sequences import format_objects, format_turntable

    if results.get("objects"):
        lines += format_objects(results["objects"])
    if results.get("turntable"):
        lines += format_turntable(results["turntable"])
    starts = results.get("starts")
    if starts:
        lines.append(f"whole-process render of the {starts['scene']}, {starts['reps']} runs each:")
        for name in starts["warm"]:
            cold, warm = starts["cold"].get(name, {}), starts["warm"].get(name, {})
            r = starts["ratios"].get(name, {})
            ratio = ""
            if r:
                ratio = (f"  ours/peer cold {_fmt(r.get('cold', {}).get('median'), 3)}, "
                         f"warm {_fmt(r.get('warm', {}).get('median'), 3)}")
            check = starts["checks"].get(name)
            diff = f", image max diff {check['max_diff']}" if check else ""
            lines.append(f"  {name:<10}cold {_fmt(cold.get('median_ms'), 0)} ms, warm "
                         f"{_fmt(warm.get('median_ms'), 0)} ms (CPU {_fmt(warm.get('cpu_ms'), 0)} ms){diff}{ratio}")
        for name, row in starts["cold"].items():
            if "error" in row:
                lines.append(f"  {name:<10}failed: {row['error']}")
    lines.append("targets:")
    for t in results.get("targets", []):
        verdict = {True: "MET", False: "NOT MET", None: "NOT MEASURED"}[t["met"]]
        lines.append(f"  {t['target']}: goal {t['goal']}, measured {_fmt(t['measured'], 3)} -> {verdict}"
                     + (f" ({t['note']})" if t["note"] else ""))
    if "elapsed_s" in results:
        lines.append(f"run took {results['elapsed_s']:.0f} s")
    return "\n".join(lines)


def plot(results: dict, path: str) -> None:
    """Ladders (ms per frame against triangles and pixels) and the main cases' ratios, one PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    main = {c["name"]: c for c in results["cases"]}.get("phong100k")
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    for ax, group, label in ((axes[0], "triangles", "triangles (1024x1024)"),
                             (axes[1], "pixels", "pixels (100k triangles)")):
        cases = [c for c in results["cases"] if c["group"] == group]
        if main is not None:
            x = main["triangles"] if group == "triangles" else main["width"] * main["height"]
            cases.append({**main, "x": x})
        cases.sort(key=lambda c: c["x"])
        for name in ("ours", *PEER_NAMES):
            pts = [(c["x"], c["peers"][name]["median_ms"]) for c in cases
                   if c["peers"].get(name, {}).get("median_ms") is not None]
            if pts:
                ax.plot(*zip(*pts, strict=True), marker="o", label=name)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("ms per frame (incl. readback)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    ax = axes[2]
    mains = [c for c in results["cases"] if c["group"] == "main"]
    width = 0.35
    for k, name in enumerate(PEER_NAMES):
        values = [c["ratios"].get(name, {}).get("median") or 0 for c in mains]
        ax.bar(np.arange(len(mains)) + (k - 0.5) * width, values, width, label=f"ours/{name}")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xticks(np.arange(len(mains)), [c["name"] for c in mains], rotation=20)
    ax.set_ylabel("ours / peer (below 1: ours faster)")
    ax.legend()
    fig.suptitle(f"renderer bench --peers, {results['machine']['date']}, {results['machine']['cores']} cores")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def render_scene_file(peer_name: str, argv=None) -> int:
    """`renderer render SCENE -o OUT.png` done by a peer, for the whole-process start figures
    (benchmarks/peers/*_render.py). Exit 0 done, 2 unsupported scene or missing peer."""
    import argparse

    from ..output import write_png
    from ..scene import load_scene

    parser = argparse.ArgumentParser(description=f"{peer_name}'s equivalent of renderer render")
    parser.add_argument("scene")
    parser.add_argument("-o", "--output", required=True)
    args = parser.parse_args(argv)

    def draw(peer):
        frame = peer.prepare(load_scene(args.scene))
        write_png(args.output, frame.render())
        frame.close()

    return run_peer_script(peer_name, draw)


def run_peer_script(peer_name: str, body) -> int:
    """Open the peer, run body(peer), close it: the frame of benchmarks/peers/*.py. Exit 0, or 2 (one line)
    when the peer is missing or cannot draw the scene."""
    prepare_environment()
    peer = {"moderngl": ModernglPeer, "wgpu": WgpuPeer}[peer_name]()
    try:
        peer.open()
        body(peer)
    except (Unsupported, Unavailable) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    finally:
        if hasattr(peer, "ctx"):
            peer.close()
    return 0
