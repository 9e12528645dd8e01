// Two textures bound by name: the scene's [[textures]] "checker" and "ramp". The checker is repeated
// TILES times across the texture coordinates, the ramp (a 2 x 2 texture, bilinear: a smooth blend of its
// four corners) spans them once; their product is lit by the project's Phong model.
// Compiled after shaders/interface_frag.glsl (uv: the mesh's texture coordinates). Twin: two_textures_twin.py.
#include "lighting.glsl"
#ifndef TILES
#define TILES 6.0
#endif

uniform sampler2D checker;
uniform sampler2D ramp;

void main() {
    vec3 pattern = texture(checker, uv * TILES).rgb * texture(ramp, uv).rgb;
    vec3 lit = phong(world_position, normalize(world_normal));
    out_color = vec4(lit * pattern, 1.0);
}
