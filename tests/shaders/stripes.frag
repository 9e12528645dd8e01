// Test shader (tests/test_compare_twins.py): stripes from a GLSL sin, whose precision Vulkan bounds.
void main() {
    out_color = vec4(0.5 + 0.5 * sin(world_position.x * 23.0), object.diffuse.gb, 1.0);
}
