#version 450
// Fragment stage: the color of each covered sample.
// Phong and Blinn light here with the interpolated normal renormalized; Gouraud, flat and
// unlit-with-colors write the interpolated (or flat) vertex color; unlit without colors
// writes the material's diffuse color. Hands one color to the color attachment.
// Numpy twin: reference/shaders.py:mesh_frag.
#extension GL_GOOGLE_include_directive : require
#include "uniforms.glsl"
#include "precision.glsl"
#include "lighting.glsl"
#ifdef CAPTURE
#include "capture_frag.glsl"
#endif

#if defined(SHADING_PHONG) || defined(SHADING_BLINN)
layout(location = 0) in vec3 world_position;
layout(location = 1) in vec3 world_normal;
#elif defined(SHADING_GOURAUD) || (defined(SHADING_UNLIT) && defined(HAS_COLORS))
layout(location = 2) in vec4 vertex_color;
#elif defined(SHADING_FLAT)
layout(location = 2) flat in vec4 vertex_color;
#endif

layout(location = 0) out vec4 out_color;

void main() {
#if defined(SHADING_PHONG) || defined(SHADING_BLINN)
    out_color = vec4(shade(world_position, normalize(world_normal)), 1.0);
#elif defined(SHADING_GOURAUD) || defined(SHADING_FLAT) || defined(HAS_COLORS)
    out_color = vertex_color;
#else
    out_color = vec4(object.diffuse.rgb, 1.0);
#endif
#ifdef CAPTURE
#if defined(SHADING_PHONG) || defined(SHADING_BLINN)
    capture_fragment(vec4(world_position, 0.0), vec4(world_normal, 0.0), vec4(0.0));
#elif defined(SHADING_GOURAUD) || defined(SHADING_FLAT) || defined(HAS_COLORS)
    capture_fragment(vec4(0.0), vec4(0.0), vertex_color);
#else
    capture_fragment(vec4(0.0), vec4(0.0), vec4(0.0));
#endif
#endif
}
