"""Variant keys: the frozen part of a scene that decides what is compiled, allocated and computed.

`frame_key(scene)` holds the render-target choices (format, samples, depth) and one
`PipelineKey` per distinct kind of draw. A `ProgramKey` (the part that changes the
shader interface: shading model, vertex attributes) selects the SPIR-V, compiled
with #defines; light count and specular on/off are specialization constants of the
pipeline. Both backends derive their work from these keys, and `explain` says in
words what a scene left out.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, is_dataclass, replace

import numpy as np

from .. import interfaces
from .geometry import DrawGeometry
from .model import Scene, SceneObject
from .visibility import Visibility


@dataclass(frozen=True, order=True)
class ProgramKey:
    """What changes the GLSL interface, hence the SPIR-V."""

    shading: str  # a built-in model, or "custom" when the user's fragment shader replaces mesh.frag
    vertex_normals: bool
    vertex_colors: bool
    vertex_shader: str | None = None  # the user's GLSL files, absolute paths
    fragment_shader: str | None = None
    user_defines: tuple[tuple[str, str], ...] = ()
    include_dirs: tuple[str, ...] = ()
    capture: bool = False  # renderer compare: also write every stage's values out (capture_*.glsl)
    precision: str = "fp32"  # the built-in shaders' arithmetic type (precision.glsl)
    outputs: tuple[str, ...] = ()  # render outputs written beside the color (outputs_frag.glsl), in order
    diffuse_map: bool = False  # a built-in model samples a texture (texcoord attribute, uv varying, sampler)
    opacity: bool = False  # a built-in model writes the material's opacity as alpha (a transparent material)
    specular_map: bool = False  # Phong or Blinn multiplies the specular color by a texture (per fragment)
    samplers: tuple[str, ...] = ()  # a custom fragment shader's `uniform sampler2D NAME;` names, in order
    texcoords: bool = False  # the texcoord attribute and the uv varying (a map, or samplers over texcoords)
    # With multisampling, a program with smooth varyings reads them at the fragment's centroid, divided by
    # a constant 1.0 read there too (renderer/interfaces.py CENTROID_ONE): a partly covered pixel's shading
    # then comes from a point of its primitive, not from the plane extended to the pixel centre.
    centroid: bool = False

    def defines(self) -> dict[str, str]:
        d = {"SHADING_" + self.shading.upper(): "1"}
        d.update({a.define: "1" for a in interfaces.attributes_of(self.vertex_normals, self.vertex_colors,
                                                                  self.texcoords) if a.define})
        if self.diffuse_map:
            d["HAS_DIFFUSE_MAP"] = "1"
        if self.specular_map:
            d["HAS_SPECULAR_MAP"] = "1"
        if self.opacity:
            d["HAS_OPACITY"] = "1"
        # Varyings the fragment stage does not read become plain variables in interface_*.glsl (an
        # unconsumed output is a validation warning); flat ones get the qualifier on both sides.
        d.update(interfaces.varying_defines(*self.varyings()))
        if self.centroid:
            d["CENTROID_VARYINGS"] = "1"
        if self.capture:
            d["CAPTURE"] = "1"
        d.update({"OUTPUT_" + name.upper(): str(location) for location, name in enumerate(self.outputs, 1)})
        if self.precision != "fp32":
            d["PRECISION_" + self.precision.upper()] = "1"
        d.update(self.user_defines)
        return d

    def varyings(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """(smooth, flat) varyings the fragment stage reads (renderer/interfaces.py)."""
        return interfaces.model_varyings(self.shading, self.vertex_colors, self.fragment_shader is not None,
                                         self.texcoords)

    @property
    def custom(self) -> bool:
        return self.vertex_shader is not None or self.fragment_shader is not None

    @property
    def sampled(self) -> tuple[str, ...]:
        """The GLSL names of the textures the program samples; the k-th is bound at set 1, binding k."""
        if self.samplers:
            return self.samplers
        return (("diffuse_map",) if self.diffuse_map else ()) + (("specular_map",) if self.specular_map else ())


@dataclass(frozen=True, order=True)
class PipelineKey:
    """What changes the pipeline: the program, topology and specialization constants."""

    program: ProgramKey
    topology: str
    light_count: int  # specialization constant 0
    has_specular: bool  # specialization constant 1 (HAS_SPECULAR in lighting.glsl)
    indexed: bool
    cull: str = "none"  # the rasterizer's cull mode: [render] cull, "auto" resolved (visibility.py)
    blend: str = ""  # a transparent material's blending ("alpha", "add"; docs/transparency.md), depth writes
    # off; "" for an opaque object: no blend state


@dataclass(frozen=True)
class FrameKey:
    """What changes the frame's targets and passes, with the pipelines it draws with."""

    color_format: str
    samples: int
    depth_test: bool
    cull: str
    precision: str
    pipelines: tuple[PipelineKey, ...]
    capture: bool = False
    reversed_z: bool = False
    outputs: tuple[str, ...] = ()  # the render outputs the pipelines write beside the color (ProgramKey.outputs)
    draws: tuple[Visibility, ...] = ()  # per object: its cull mode, or why it is not drawn
    order: tuple[int, ...] = ()  # the objects' indices in drawing order when some are transparent (the
    # opaque ones in scene order, then the transparent ones back to front: draw_order); () = scene order
    # A depth attachment the frame does not test against, for a plain rgba8 1x frame without depth test:
    # alone with its color attachment such a frame qualifies for llvmpipe's linear path (reference/rules.py
    # linear_rgba8), where lavapipe rounds some colours otherwise and clips triangles otherwise than on the
    # path of compare's capture variant, which could then not judge the image the user gets.
    guard_depth: bool = False


def pipeline_key(scene: Scene, obj: SceneObject, geometry: DrawGeometry, capture: bool = False,
                 outputs: tuple[str, ...] = (), cull: str | None = None) -> PipelineKey:
    shader = obj.shader
    lit = obj.lit or shader is not None  # a custom shader may light: it gets every light
    program = ProgramKey(
        "custom" if shader is not None and shader.fragment is not None else obj.shading,
        geometry.normals is not None, geometry.colors is not None,
        None if shader is None or shader.vertex is None else str(shader.vertex),
        None if shader is None or shader.fragment is None else str(shader.fragment),
        tuple(sorted(scene.defines)), tuple(str(d) for d in scene.include_dirs), capture, scene.render.precision,
        outputs, obj.material.diffuse_map is not None and shader is None,
        obj.material.transparent and (shader is None or shader.fragment is None),
        obj.material.specular_map is not None and shader is None,
        () if shader is None else tuple(t.name for t in shader.textures),
        geometry.texcoords is not None)
    if (scene.output.samples > 1 and scene.render.interpolation == "centroid"
            and any(name in interfaces.VARYING for name in program.varyings()[0])):
        program = replace(program, centroid=True)
    return PipelineKey(
        program=program,
        topology=geometry.topology,
        light_count=len(scene.lights) if lit else 0,
        has_specular=lit and obj.material.has_specular and bool(scene.lights),
        indexed=geometry.indices is not None,
        cull=scene.render.cull if cull is None else cull,
        blend=obj.material.blend if obj.material.transparent else "",
    )


def sampled_textures(obj: SceneObject, program: ProgramKey) -> tuple:
    """The `Texture` behind each of `program.sampled`, in binding order: a custom shader's declared ones, or
    the material's diffuse_map and specular_map."""
    if program.samplers:
        return obj.shader.textures
    return tuple(getattr(obj.material, name) for name in program.sampled)


def linear_path_format(scene: Scene) -> bool:
    """Whether a frame of this scene drawn with its color attachment alone qualifies for llvmpipe's linear
    path on a generation that lists R8G8B8A8 (reference/rules.py linear_rgba8): rgba8, one sample, no
    depth test. The renderer's frames carry a guard against it (FrameKey.guard_depth)."""
    return scene.output.format == "rgba8" and scene.output.samples == 1 and not scene.render.depth_test


def frame_key(scene: Scene, pipelines, capture: bool = False, outputs: tuple[str, ...] = (),
              draws: tuple[Visibility, ...] = (), order: tuple[int, ...] = ()) -> FrameKey:
    """`order`: draw_order's, for a scene with transparent objects."""
    # Capture and outputs frames have extra attachments, which keep llvmpipe off the path already.
    guard = linear_path_format(scene) and not capture and not outputs
    return FrameKey(scene.output.format, scene.output.samples, scene.render.depth_test, scene.render.cull,
                    scene.render.precision, tuple(sorted(set(pipelines), key=_order)), capture,
                    scene.render.reversed_z, outputs, tuple(draws), tuple(order), guard)


def draw_order(scene: Scene, geometries) -> tuple[int, ...]:
    """The painter's algorithm, per object: the opaque objects in scene order, then the transparent ones
    from the farthest to the nearest by the view-space depth of their bounding sphere's centre (the centre
    of their vertices' bounding box), ties in scene order; () when no object is transparent (scene order).
    Depth along the view: -z of view space (the camera looks down -z); the screen projection's z."""
    transparent = [i for i, obj in enumerate(scene.objects) if obj.material.transparent]
    if not transparent:
        return ()
    view_from_world = scene.view_from_world()
    depth = {}
    for i in transparent:
        bounds = geometries[i].bounds
        centre = np.zeros(3) if bounds is None else (np.asarray(bounds[0], np.float64)
                                                      + np.asarray(bounds[1], np.float64)) / 2
        view = view_from_world @ scene.objects[i].world_from_object @ np.append(centre, 1.0)
        depth[i] = float(view[2] / view[3]) if scene.camera.projection == "screen" else -float(view[2] / view[3])
    # Farthest first; Python's sort is stable, so equal depths keep scene order.
    far_first = sorted(transparent, key=lambda i: -depth[i] if np.isfinite(depth[i]) else 0.0)
    opaque = [i for i, obj in enumerate(scene.objects) if not obj.material.transparent]
    return tuple(opaque + far_first)


def _order(key):
    """A key's fields as a sortable tuple: a shader path may be None beside a path (a custom fragment shader
    with and without a custom vertex shader in one scene), which the dataclass order cannot compare."""
    if is_dataclass(key):
        return tuple(_order(getattr(key, f.name)) for f in fields(key))
    return (key is not None, "" if key is None else key)


def explain(key: FrameKey) -> list[str]:
    """The key, then each thing the scene does not need and so is not built."""
    lines = [f"frame: format={key.color_format} samples={key.samples} depth_test={key.depth_test} "
             f"cull={key.cull} precision={key.precision}" + (" reversed_z" if key.reversed_z else "")]
    if key.outputs:
        lines.append(f"outputs: {', '.join(key.outputs)} (an attachment each, beside the color)")
    for p in key.pipelines:
        prog = p.program
        custom = "".join(f" {stage}={path}" for stage, path in (("vertex", prog.vertex_shader),
                                                                 ("fragment", prog.fragment_shader)) if path)
        defines = "".join(f" -D{k}={v}" for k, v in prog.user_defines)
        lines.append(f"pipeline: shading={prog.shading} topology={p.topology} normals={prog.vertex_normals} "
                     f"colors={prog.vertex_colors} lights={p.light_count} specular={p.has_specular} "
                     f"indexed={p.indexed} cull={p.cull}{custom}{defines}"
                     + "".join(f" {name}" for name in prog.sampled)
                     + (f" blend={p.blend} depth_writes=off" if p.blend else "")
                     + (" varyings=centroid" if prog.centroid else ""))
    for i, d in enumerate(key.draws):
        if d.skipped:
            lines.append(f"object {i} ({d.name}): not drawn, {d.skipped}")
        elif key.cull == "auto":
            lines.append(f"object {i} ({d.name}): cull={d.cull} ({d.why})")
    if key.order:
        lines.append("draw order: " + ", ".join(str(i) for i in key.order)
                     + " (opaque objects in scene order, then the transparent ones back to front)")
    if key.guard_depth:
        lines.append("depth: an attachment not tested against (depth_test = false), which keeps llvmpipe off "
                     "its linear path: the frame is drawn as renderer compare judges it")
    left_out = []
    if not key.depth_test and not key.guard_depth:
        left_out.append("depth buffer (depth_test = false)")
    if key.samples == 1:
        left_out.append("multisample image and resolve (samples = 1)")
    if not any(p.program.vertex_normals for p in key.pipelines):
        left_out.append("normal attribute (no lit object)")
    elif any(not p.program.vertex_normals for p in key.pipelines):
        left_out.append("normal attribute of unlit objects")
    if not any(p.program.vertex_colors for p in key.pipelines):
        left_out.append("color attribute (no unlit object with vertex colors)")
    if not any(p.has_specular for p in key.pipelines):
        left_out.append("specular code (every specular term is zero, or no lights)")
    elif any(not p.has_specular and p.light_count for p in key.pipelines):
        left_out.append("specular code of objects whose specular is zero")
    if not any(p.program.sampled for p in key.pipelines):
        left_out.append("texture coordinates, samplers and texture images (no material has a diffuse_map, "
                        "none a specular_map, no shader a sampler)")
    if not key.order:
        left_out.append("blending and the back-to-front sort (no transparent material)")
    if all(p.light_count == 0 for p in key.pipelines):
        left_out.append("light loop (no lights or no lit objects)")
    lines += [f"left out: {item}" for item in left_out]
    return lines


def explain_meshes(scene) -> list[str]:
    """What loading did to each object's mesh file (welding), for --explain."""
    return [f"mesh: {obj.name}: {obj.mesh.welded}" for obj in scene.objects if obj.mesh.welded]
