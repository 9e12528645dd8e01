// Test shader (tests/test_compare_twins.py): exp2 in vertex_color only; gl_Position does not depend on it.
void main() {
    vec4 p = vec4(position, 1.0);
    gl_Position = object.clip_from_object * p;
    world_position = (object.world_from_object * p).xyz;
    world_normal = mat3(object.normal_from_object) * normal;
    vertex_color = vec4(exp2(position.x) * 0.25, object.diffuse.gb, 1.0);
}
