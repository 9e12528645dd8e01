// Procedural pattern: a 3D checkerboard of CELL-sized cubes in world space, lit by the project's
// Phong model (#include "lighting.glsl"), with the cell colors taken from the material.
// Compiled after shaders/interface_frag.glsl. Twin: checker_twin.py.
#include "lighting.glsl"
#ifndef CELL
#define CELL 0.25
#endif

void main() {
    ivec3 cell = ivec3(floor(world_position / CELL));
    bool odd = ((cell.x + cell.y + cell.z) & 1) != 0;
    vec3 lit = phong(world_position, normalize(world_normal));
    out_color = vec4(odd ? lit : lit * 0.35, 1.0);
}
