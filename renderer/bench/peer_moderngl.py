"""The moderngl peer: OpenGL 4.5 on llvmpipe through a standalone EGL context, drawing what ours draws.

Takes a parsed `Scene` (phong or blinn objects, triangle lists, rgba8, one sample: base.peer_objects);
compiles the GLSL 330 twin of shaders/ (renderer/bench/shaders/mesh_330.vert and .frag, behind a header
of #defines for the specialization constants and the uniform blocks of renderer/layouts.py) and hands
on RGBA8 images read back with glReadPixels, top row first as ours.
"""

from __future__ import annotations

import time

import numpy as np

from .. import layouts
from .base import Unavailable, import_peer, peer_objects, shader_text


def glsl_blocks() -> str:
    """The uniform blocks of renderer/layouts.py in GLSL 330 (no set/binding qualifiers: bound from the host)."""
    text = []
    for block in layouts.BLOCKS:
        members = "".join(f"    {kind} {name}{f'[{count}]' if count else ''};\n" for name, kind, count in block.members)
        text.append(f"layout(std140) uniform {block.name} {{\n{members}}} {block.instance};\n")
    return "".join(text)


_GLSL_HEADER = """#version 330
#define LIGHT_COUNT {light_count}
#define HAS_SPECULAR {specular}
{blinn}
"""


def glsl_sources(light_count: int, specular: bool, blinn: bool) -> tuple[str, str]:
    """(vertex, fragment) GLSL 330 for one program: the header, the blocks, then the shader file."""
    header = _GLSL_HEADER.format(light_count=light_count, specular="true" if specular else "false",
                                 blinn="#define SHADING_BLINN" if blinn else "") + glsl_blocks()
    return header + shader_text("mesh_330.vert"), header + shader_text("mesh_330.frag")


class ModernglPeer:
    """moderngl: OpenGL 4.5 on llvmpipe through a standalone EGL context."""
    name = "moderngl"

    def open(self) -> dict:
        moderngl = import_peer("moderngl", "moderngl is not installed; pip install .[bench]")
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

    def __init__(self, peer: ModernglPeer, scene):
        frame_block, objects = peer_objects(scene)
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

