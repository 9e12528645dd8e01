// The interface a custom fragment shader sees. Stable: names, types and locations here are public.
// A custom fragment shader file is a GLSL body without #version; the renderer compiles it after this
// header. It must write out_color (linear RGBA; converted to the output format as is).
//
// Varyings, interpolated perspective-correctly: world_position, world_normal (not normalized; zero
// for objects without normals), vertex_color (the object's vertex colors, else its material diffuse
// with alpha 1). Uniforms and lighting functions: as for vertex shaders (see interface_vert.glsl).
#include "uniforms.glsl"
#include "precision.glsl"

layout(location = 0) in vec3 world_position;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec4 vertex_color;

layout(location = 0) out vec4 out_color;
