#version 450
// Fragment stage: the color of each covered sample.
// Phong and Blinn light here with the interpolated normal renormalized; Gouraud, flat and
// unlit-with-colors write the interpolated (or flat) vertex color; unlit without colors
// writes the material's diffuse color. Hands one color to the color attachment.
// Numpy twin: reference/shaders.py:fragment.
#extension GL_GOOGLE_include_directive : require
// Varyings (those this model reads: CONSUMES_*, FLAT_*), out_color, uniforms: renderer/interfaces.py.
#include "interface_frag.glsl"
#include "lighting.glsl"
#ifdef CAPTURE
#include "capture_frag.glsl"
#endif
#if defined(OUTPUT_OBJECT_ID) || defined(OUTPUT_NORMAL)
#include "outputs_frag.glsl"
#endif

void main() {
#if defined(SHADING_PHONG) || defined(SHADING_BLINN)
    out_color = vec4(shade(world_position, normalize(world_normal)), 1.0);
#elif defined(SHADING_GOURAUD) || defined(SHADING_FLAT) || defined(HAS_COLORS)
    out_color = vertex_color;
#else
    out_color = vec4(object.diffuse.rgb, 1.0);
#endif
#ifdef CAPTURE
    capture_fragment();
#endif
#if defined(OUTPUT_OBJECT_ID) || defined(OUTPUT_NORMAL)
    write_outputs();
#endif
}
