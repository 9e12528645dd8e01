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
#ifdef HAS_DIFFUSE_MAP
// The material's diffuse_map (docs/textures.md): Phong and Blinn take diffuse * map as the diffuse
// coefficient (lighting.glsl SURFACE_DIFFUSE); Gouraud, flat and unlit multiply their color's rgb by it.
layout(set = 1, binding = 0) uniform sampler2D diffuse_map;
#endif
#ifdef HAS_SPECULAR_MAP
// The material's specular_map: Phong and Blinn take specular * map as the specular coefficient
// (lighting.glsl SURFACE_SPECULAR). Bound after the diffuse_map, if any: bindings are in ProgramKey.sampled order.
#ifdef HAS_DIFFUSE_MAP
layout(set = 1, binding = 1) uniform sampler2D specular_map;
#else
layout(set = 1, binding = 0) uniform sampler2D specular_map;
#endif
#endif

void main() {
#ifdef CENTROID_VARYINGS
    centroid_varyings();
#endif
#ifdef HAS_DIFFUSE_MAP
    vec3 map = texture(diffuse_map, uv).rgb;
#endif
#if defined(SHADING_PHONG) || defined(SHADING_BLINN)
#ifdef HAS_DIFFUSE_MAP
    surface_diffuse = object.diffuse.rgb * map;
#endif
#ifdef HAS_SPECULAR_MAP
    surface_specular = object.specular.rgb * texture(specular_map, uv).rgb;
#endif
    out_color = vec4(shade(world_position, normalize(world_normal)), 1.0);
#elif defined(SHADING_GOURAUD) || defined(SHADING_FLAT) || defined(HAS_COLORS)
    out_color = vertex_color;
#ifdef HAS_DIFFUSE_MAP
    out_color.rgb = out_color.rgb * map;
#endif
#elif defined(HAS_DIFFUSE_MAP)
    out_color = vec4(object.diffuse.rgb * map, 1.0);
#else
    out_color = vec4(object.diffuse.rgb, 1.0);
#endif
#ifdef HAS_OPACITY
    // A transparent material (docs/transparency.md): its opacity is the alpha, times the map's alpha.
#ifdef HAS_DIFFUSE_MAP
    out_color.a = object.diffuse.a * texture(diffuse_map, uv).a;
#else
    out_color.a = object.diffuse.a;
#endif
#endif
#ifdef CAPTURE
    capture_fragment();
#endif
#if defined(OUTPUT_OBJECT_ID) || defined(OUTPUT_NORMAL)
    write_outputs();
#endif
}
