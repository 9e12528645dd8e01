// Normal visualizer: the world-space unit normal mapped from [-1, 1] to [0, 1] per channel.
// Compiled after shaders/interface_frag.glsl. Twin: normals_twin.py.
void main() {
    vec3 n = normalize(world_normal);
    out_color = vec4(n * 0.5 + 0.5, 1.0);
}
