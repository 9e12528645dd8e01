"""Shader interfaces: the vertex attributes, the varyings and the capture records, defined once.

Beside `layouts` (the uniform blocks). Each table here is the one source of a name, location, type and
width; from it come the GLSL headers the shaders include (`python -m renderer.layouts` writes them:
shaders/interface_vert.glsl, interface_frag.glsl, capture_vert.glsl, capture_frag.glsl), the Vulkan
pipeline's vertex-input and capture-attachment tables, which varyings each built-in model passes (the
CONSUMES_* / FLAT_* defines), the widths the twins' outputs are checked against, and the readers that
turn the captured bytes back into named arrays. Imports nothing of the renderer: both executors use it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Attribute:
    """A vertex attribute: name, location, float32 width, the define it exists under, its geometry array."""

    name: str
    location: int
    width: int  # float32 components, tightly packed, one vertex buffer per attribute
    define: str | None  # the #define under which it exists (None: always)
    geometry: str  # its array in renderer.scene.geometry.DrawGeometry

    @property
    def glsl(self) -> str:
        return f"vec{self.width}"

    @property
    def vk_format(self) -> str:  # VK_FORMAT_<this>
        return "".join(f"{c}32" for c in "RGBA"[:self.width]) + "_SFLOAT"

    @property
    def stride(self) -> int:
        return 4 * self.width


@dataclass(frozen=True)
class Varying:
    """A vertex-to-fragment varying: name, location, float32 width."""

    name: str
    location: int
    width: int

    @property
    def glsl(self) -> str:
        return f"vec{self.width}"


ATTRIBUTES = (
    Attribute("position", 0, 3, None, "positions"),
    Attribute("normal", 1, 3, "HAS_NORMALS", "normals"),
    Attribute("color", 2, 4, "HAS_COLORS", "colors"),
    Attribute("texcoord", 3, 2, "HAS_TEXCOORDS", "texcoords"),
)
VARYINGS = (
    Varying("world_position", 0, 3),
    Varying("world_normal", 1, 3),
    Varying("vertex_color", 2, 4),
)
# The texture coordinates (the texcoord attribute, copied by mesh.vert): passed only by programs that sample a
# texture over them (CONSUMES_UV: a material's map, or a custom fragment shader's samplers), not captured.
UV = Varying("uv", 3, 2)
# With multisampling the smooth VARYINGS are read at the fragment's centroid (CENTROID_VARYINGS, set by
# renderer/scene/variant.py when samples > 1): each is declared `centroid` under the name NAME_centroid,
# beside the constant 1.0 of every vertex, also `centroid`, and the fragment stage divides one by the
# other into NAME. The quotient is the perspective-correct value at the centroid on the three measured
# lavapipes (reference/rules.py centroid_w_at_center): Mesa 22.3 and 25.0 multiply a centroid-read
# numerator by 1 / (1/w) read at the pixel centre, which the division cancels (reference/interpolate.py
# at_centroids); 26.1 reads that w at the centroid. `uv` stays at the centre: its derivatives choose
# mipmap levels.
CENTROID_ONE = Varying("centroid_one", 4, 1)
ATTRIBUTE = {a.name: a for a in ATTRIBUTES}
VARYING = {v.name: v for v in VARYINGS}
# What every vertex stage hands on: the clip-space position, then the varyings.
OUTPUT_WIDTH = {"gl_Position": 4, **{v.name: v.width for v in VARYINGS}}


def attributes_of(vertex_normals: bool, vertex_colors: bool, texcoords: bool = False) -> tuple[Attribute, ...]:
    """The attributes a program reads, in binding order."""
    present = {None: True, "HAS_NORMALS": vertex_normals, "HAS_COLORS": vertex_colors, "HAS_TEXCOORDS": texcoords}
    return tuple(a for a in ATTRIBUTES if present[a.define])


def model_varyings(shading: str, vertex_colors: bool, custom_fragment: bool,
                   texcoords: bool = False) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(smooth, flat) varyings the fragment stage reads: a custom one reads them all; for the built-in
    models, Phong and Blinn light per fragment, Gouraud and flat pass the lit vertex color (flat: the
    provoking vertex's), unlit passes the vertex colors when the object has them; a built-in model that
    samples a texture over texture coordinates reads `uv` too, smooth."""
    if custom_fragment:
        return tuple(v.name for v in VARYINGS) + ((UV.name,) if texcoords else ()), ()
    if texcoords:
        smooth, flat = model_varyings(shading, vertex_colors, False)
        return smooth + (UV.name,), flat
    if shading in ("phong", "blinn"):
        return ("world_position", "world_normal"), ()
    if shading == "gouraud" or (shading == "unlit" and vertex_colors):
        return ("vertex_color",), ()
    if shading == "flat":
        return (), ("vertex_color",)
    return (), ()


def varying_defines(smooth: tuple[str, ...], flat: tuple[str, ...]) -> dict[str, str]:
    """CONSUMES_<NAME> for each varying the fragment stage reads, FLAT_<NAME> for the flat ones."""
    d = {"CONSUMES_" + name.upper(): "1" for name in smooth + flat}
    d.update({"FLAT_" + name.upper(): "1" for name in flat})
    return d


# ------------------------------------------------------------------ capture records (renderer compare)


@dataclass(frozen=True)
class Capture:
    """A fragment capture attachment: location, channels, and how its bits read back."""

    name: str
    location: int
    channels: int
    dtype: type  # what the uint bits are read back as (varyings: float bits)

    @property
    def vk_format(self) -> str:
        return "".join(f"{c}32" for c in "RGBA"[:self.channels]) + "_UINT"


# After the color (location 0): the primitive (object index + 1, gl_PrimitiveID), then every varying raw.
CAPTURES = (Capture("primitive", 1, 2, np.uint32),) + tuple(
    Capture(v.name, 2 + i, 4, np.float32) for i, v in enumerate(VARYINGS))
# Per vertex: gl_Position, then each varying in a vec4, in a storage buffer.
VERTEX_RECORDS = ("gl_Position",) + tuple(v.name for v in VARYINGS)
VERTEX_CAPTURE_BINDING = 2  # the record buffer's binding in set 0, after the uniform blocks
VERTEX_RECORD_BYTES = 16 * len(VERTEX_RECORDS)


# The render outputs beyond color and depth (renderer/outputs.py; the API's outputs=), each written only by a
# frame that asks for it, at locations 1, 2, ... in this order: the object index + 1 alone, and the
# world_normal varying raw, as its capture record is.
OUTPUT_CAPTURES = {"object_id": Capture("object_id", 1, 1, np.uint32),
                   "normal": next(c for c in CAPTURES if c.name == "world_normal")}


def read_vertex_records(words: np.ndarray) -> dict[str, np.ndarray]:
    """One object's vertex records (float32, 4 per record) -> {output name: (N, width)}."""
    records = np.asarray(words, np.float32).reshape(-1, len(VERTEX_RECORDS), 4)
    return {name: records[:, slot, :OUTPUT_WIDTH[name]] for slot, name in enumerate(VERTEX_RECORDS)}


def read_attachment(capture: Capture, words: np.ndarray, height: int, width: int) -> np.ndarray:
    """A capture attachment's bytes -> (H, W, width): the varyings at their own width, as float32."""
    image = np.asarray(words).view(capture.dtype).reshape(height, width, capture.channels)
    return image[..., :VARYING[capture.name].width] if capture.name in VARYING else image


# ------------------------------------------------------------------ GLSL headers

_GENERATED = "// Generated by `python -m renderer.layouts` from renderer/interfaces.py: edit there, not here.\n"

_VERT_PROSE = """\
// The interface a custom vertex shader sees. Stable: names, types and locations here are public.
// A custom vertex shader file is a GLSL body without #version; the renderer compiles it after this
// header. It must write gl_Position (clip space, Vulkan conventions: y down, z in [0, w]) and the
// varyings: {varyings} (those its fragment stage does not read are
// dropped; with a built-in fragment stage the object's shading model decides which are read).
// mesh.vert, the built-in vertex stage, is compiled after it too.
//
// Uniforms (uniforms.glsl): frame.camera_position, frame.frame_info (x frame, y time in s, zw size),
// frame.light_vector[i], frame.light_radiance[i]; object.clip_from_object, object.world_from_object,
// object.normal_from_object (use mat3() of it), object.ambient, object.diffuse, object.specular (w: shininess).
// frame.lavapipe_guard is reserved: never read it (on Mesa 22.3 a fragment read there leaks per submit).
// Inputs: position always; normal when HAS_NORMALS is defined (triangle meshes always have normals);
// color when HAS_COLORS is defined (the object has vertex colors).
// #include "lighting.glsl" for phong(p, n) and blinn(p, n) over the scene's lights.
"""

_FRAG_PROSE = """\
// The interface a custom fragment shader sees. Stable: names, types and locations here are public.
// A custom fragment shader file is a GLSL body without #version; the renderer compiles it after this
// header. It must write out_color (linear RGBA; converted to the output format as is).
// mesh.frag, the built-in fragment stage, is compiled after it too.
//
// Varyings, interpolated perspective-correctly: world_position, world_normal (not normalized; zero
// for objects without normals), vertex_color (the object's vertex colors, else its material diffuse
// with alpha 1); uv (the mesh's texture coordinates) when the file declares a texture and the object
// has them and the built-in vertex stage. With multisampling the first three are read at the centroid
// (the first covered sample where a pixel is partly covered) and are plain variables set before main()
// runs; uv is read at the pixel centre. Uniforms and lighting functions: as for vertex shaders (see
// interface_vert.glsl). Textures: `uniform sampler2D NAME;` on a line of its own in the shader file
// samples the [[textures]] entry NAME; the renderer binds it (docs/shaders.md).
"""


def _varying_declarations(direction: str) -> list[str]:
    """Each varying the fragment stage reads (CONSUMES_*) is a located `in`/`out`, flat under FLAT_*;
    the others are plain zero-initialized variables, so writing or capturing them costs nothing. Under
    CENTROID_VARYINGS a smooth one is read as NAME_centroid, into a plain NAME (centroid_varyings())."""
    lines = []
    for v in VARYINGS:
        upper = v.name.upper()
        lines += [f"#if defined(CONSUMES_{upper}) && defined(FLAT_{upper})",
                  f"layout(location = {v.location}) flat {direction} {v.glsl} {v.name};"]
        if direction == "in":
            lines += [f"#elif defined(CONSUMES_{upper}) && defined(CENTROID_VARYINGS)",
                      f"layout(location = {v.location}) centroid in {v.glsl} {v.name}_centroid;",
                      f"{v.glsl} {v.name};",
                      f"#define CENTROID_{upper} 1"]
        lines += [f"#elif defined(CONSUMES_{upper})",
                  f"layout(location = {v.location}) {direction} {v.glsl} {v.name};",
                  "#else",
                  f"{v.glsl} {v.name} = {v.glsl}(0.0);",
                  "#endif"]
    return lines


def _centroid_declarations(direction: str) -> list[str]:
    """The constant 1.0 read at the centroid, and the function that reads it (CENTROID_VARYINGS: with
    multisampling, for a program with smooth varyings): the vertex stage's centroid_vertex() writes it,
    the fragment stage's centroid_varyings() divides each NAME_centroid by it, before the shader's main."""
    one = CENTROID_ONE
    qualifier = "centroid in" if direction == "in" else "out"
    lines = ["#ifdef CENTROID_VARYINGS",
             f"layout(location = {one.location}) {qualifier} float {one.name};"]
    if direction == "out":
        lines += [f"void centroid_vertex() {{ {one.name} = 1.0; }}"]
    else:
        lines += ["void centroid_varyings() {"]
        for v in VARYINGS:
            lines += [f"#ifdef CENTROID_{v.name.upper()}", f"    {v.name} = {v.name}_centroid / {one.name};",
                      "#endif"]
        lines += ["}"]
    return lines + ["#endif"]


def interface_vert() -> str:
    lines = [_VERT_PROSE.format(varyings=", ".join(v.name for v in VARYINGS)).rstrip("\n"),
             '#include "uniforms.glsl"', '#include "precision.glsl"', ""]
    for a in ATTRIBUTES:
        declaration = f"layout(location = {a.location}) in {a.glsl} {a.name};"
        lines += [declaration] if a.define is None else [f"#ifdef {a.define}", declaration, "#endif"]
    lines += ["", "// Varyings the fragment stage does not read are plain variables: writing them costs nothing."]
    return _GENERATED + "\n".join(lines + _varying_declarations("out") + _uv_declaration("out")
                                   + _centroid_declarations("out")) + "\n"


def _uv_declaration(direction: str) -> list[str]:
    """The texture coordinates, declared only where a program samples a texture over them."""
    return [f"#ifdef CONSUMES_{UV.name.upper()}", f"layout(location = {UV.location}) {direction} {UV.glsl} {UV.name};",
            "#endif"]


def interface_frag() -> str:
    lines = [_FRAG_PROSE.rstrip("\n"), '#include "uniforms.glsl"', '#include "precision.glsl"', ""]
    lines += ["// A custom fragment shader reads every varying; mesh.frag those of its model (CONSUMES_*, flat under",
              "// FLAT_*), the others being plain zero variables."]
    lines += _varying_declarations("in") + _uv_declaration("in") + _centroid_declarations("in")
    lines += ["", "layout(location = 0) out vec4 out_color;"]
    return _GENERATED + "\n".join(lines) + "\n"


def capture_vert() -> str:
    names = ", ".join(VERTEX_RECORDS[1:])
    n = len(VERTEX_RECORDS)
    lines = [
        "// Stage capture, vertex side (renderer compare only; compiled in with -DCAPTURE=1, never otherwise).",
        "// Included after interface_vert.glsl. Each vertex writes its clip-space position and its varyings to",
        f"// a storage buffer at its vertex index: record k of vertex i is records[{n} i + k]:",
        f"// gl_Position, {names} (zero where the program has no such varying).",
        "// Indexed draws write a vertex once per use, always the same values, so the race is benign.",
        f"layout(std430, set = 0, binding = {VERTEX_CAPTURE_BINDING}) writeonly buffer VertexCapture {{",
        "    vec4 records[];",
        "} vertex_capture;",
        "",
        "void capture_vertex() {",
        f"    uint base = uint(gl_VertexIndex) * {n}u;",
        "    vertex_capture.records[base] = gl_Position;",
    ]
    for k, v in enumerate(VARYINGS, start=1):
        lines.append(f"    vertex_capture.records[base + {k}u] = {_as_vec4(v)};")
    return _GENERATED + "\n".join(lines + ["}"]) + "\n"


def capture_frag() -> str:
    primitive, *varyings = CAPTURES
    lines = [
        "// Stage capture, fragment side (renderer compare only; compiled in with -DCAPTURE=1, never otherwise).",
        "// Included after interface_frag.glsl. Beside the color, each fragment writes which primitive produced",
        "// it (object index + 1, gl_PrimitiveID: the API primitive, kept by every triangle the clipper makes of",
        "// it) and its interpolated varyings, raw, to extra attachments, as float bits in integer attachments:",
        "// at 4x MSAA an integer attachment resolves with SAMPLE_ZERO (the values of sample 0's fragment, bit",
        "// for bit) where a float one could only average.",
        "layout(push_constant) uniform CapturePush {",
        "    uint object_index;",
        "} capture_push;",
        "",
        f"layout(location = {primitive.location}) out uvec{primitive.channels} capture_{primitive.name};",
    ]
    lines += [f"layout(location = {c.location}) out uvec{c.channels} capture_{c.name};" for c in varyings]
    lines += ["", "void capture_fragment() {",
              f"    capture_{primitive.name} = uvec2(capture_push.object_index + 1u, uint(gl_PrimitiveID));"]
    lines += [f"    capture_{c.name} = floatBitsToUint({_as_vec4(VARYING[c.name])});" for c in varyings]
    return _GENERATED + "\n".join(lines + ["}"]) + "\n"


def outputs_frag() -> str:
    lines = [
        "// Render outputs, fragment side (the API's outputs=; compiled in only for a frame that asks for them).",
        "// Included after interface_frag.glsl. OUTPUT_<NAME> is defined to the output's attachment location",
        "// (1, 2, ... in the order object_id, normal) for the outputs asked for: the object index + 1, and",
        "// the raw interpolated world_normal as float bits (as capture_frag.glsl writes it), both in integer",
        "// attachments, so that 4x MSAA resolves them with SAMPLE_ZERO.",
    ]
    for name, c in OUTPUT_CAPTURES.items():
        upper = name.upper()
        kind = "uint" if c.channels == 1 else f"uvec{c.channels}"
        lines += [f"#ifdef OUTPUT_{upper}", f"layout(location = OUTPUT_{upper}) out {kind} output_{name};"]
        if name == "object_id":
            lines += ["layout(push_constant) uniform OutputPush {", "    uint object_index;", "} output_push;"]
        lines.append("#endif")
    lines += ["", "void write_outputs() {"]
    for name, c in OUTPUT_CAPTURES.items():
        value = ("output_push.object_index + 1u" if name == "object_id"
                 else f"floatBitsToUint({_as_vec4(VARYING[c.name])})")
        lines += [f"#ifdef OUTPUT_{name.upper()}", f"    output_{name} = {value};", "#endif"]
    return _GENERATED + "\n".join(lines + ["}"]) + "\n"


def _as_vec4(v: Varying) -> str:
    return v.name if v.width == 4 else f"vec4({v.name}{', 0.0' * (4 - v.width)})"


HEADERS = {"interface_vert.glsl": interface_vert, "interface_frag.glsl": interface_frag,
           "capture_vert.glsl": capture_vert, "capture_frag.glsl": capture_frag, "outputs_frag.glsl": outputs_frag}
