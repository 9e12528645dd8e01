// The interface a custom vertex shader sees. Stable: names, types and locations here are public.
// A custom vertex shader file is a GLSL body without #version; the renderer compiles it after this
// header. It must write gl_Position (clip space, Vulkan conventions: y down, z in [0, w]) and the
// varyings: world_position, world_normal, vertex_color (those its fragment stage does not read are
// dropped; with a built-in fragment stage the object's shading model decides which are read).
//
// Uniforms (uniforms.glsl): frame.camera_position, frame.frame_info (x frame, y time in s, zw size),
// frame.light_vector[i], frame.light_radiance[i]; object.clip_from_object, object.world_from_object,
// object.normal_from_object (use mat3() of it), object.ambient, object.diffuse, object.specular (w: shininess).
// frame.lavapipe_guard is reserved: never read it (on Mesa 22.3 a fragment read there leaks per submit).
// Inputs: position always; normal when HAS_NORMALS is defined (triangle meshes always have normals);
// color when HAS_COLORS is defined (the object has vertex colors).
// #include "lighting.glsl" for phong(p, n) and blinn(p, n) over the scene's lights.
#include "uniforms.glsl"
#include "precision.glsl"

layout(location = 0) in vec3 position;
#ifdef HAS_NORMALS
layout(location = 1) in vec3 normal;
#endif
#ifdef HAS_COLORS
layout(location = 2) in vec4 color;
#endif

// Varyings the fragment stage does not read are plain variables: writing them costs nothing.
#ifdef CONSUMES_WORLD_POSITION
layout(location = 0) out vec3 world_position;
#else
vec3 world_position;
#endif
#ifdef CONSUMES_WORLD_NORMAL
layout(location = 1) out vec3 world_normal;
#else
vec3 world_normal;
#endif
#ifdef CONSUMES_VERTEX_COLOR
layout(location = 2) out vec4 vertex_color;
#else
vec4 vertex_color;
#endif
