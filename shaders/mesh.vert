#version 450
// Vertex stage: object space -> clip space, and the varyings each shading model needs.
// Takes position (+ normal for lit objects, + color for unlit objects that have colors);
// hands gl_Position and the varyings of interface_vert.glsl to the rasterizer. Gouraud and flat shading light
// here, once per vertex; Phong and Blinn pass world position and normal on to mesh.frag.
// Exactly one SHADING_* is defined by the host (renderer/scene/variant.py:ProgramKey).
// Numpy twin: reference/shaders.py:vertex.
#extension GL_GOOGLE_include_directive : require
// Attributes, varyings (those the fragment stage reads: CONSUMES_*, FLAT_*), uniforms: renderer/interfaces.py.
#include "interface_vert.glsl"
#include "lighting.glsl"
#ifdef CAPTURE
#include "capture_vert.glsl"
#endif

void main() {
    vec4 object_position = vec4(position, 1.0);
    gl_Position = vec4(real4x4(object.clip_from_object) * real4(object_position));
    gl_PointSize = 1.0;
#if defined(SHADING_CUSTOM)
    world_position = (object.world_from_object * object_position).xyz;
#ifdef HAS_NORMALS
    world_normal = mat3(object.normal_from_object) * normal;
#else
    world_normal = vec3(0.0);
#endif
#ifdef HAS_COLORS
    vertex_color = color;
#else
    vertex_color = vec4(object.diffuse.rgb, 1.0);
#endif
#elif defined(SHADING_PHONG) || defined(SHADING_BLINN)
    world_position = (object.world_from_object * object_position).xyz;
    world_normal = mat3(object.normal_from_object) * normal;
#elif defined(SHADING_GOURAUD) || defined(SHADING_FLAT)
    vec3 p = vec3((real4x4(object.world_from_object) * real4(object_position)).xyz);
    vec3 n = vec3(normalize(real3x3(mat3(object.normal_from_object)) * real3(normal)));
    vertex_color = vec4(shade(p, n), 1.0);
#elif defined(SHADING_UNLIT) && defined(HAS_COLORS)
    vertex_color = color;
#endif
#ifdef CONSUMES_UV
    uv = texcoord;
#endif
#ifdef CENTROID_VARYINGS
    centroid_vertex();
#endif
#ifdef CAPTURE
    capture_vertex();
#endif
}
