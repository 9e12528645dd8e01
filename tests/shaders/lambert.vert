// Test shader (tests/test_compare_twins.py): a plain transform, twin in lambert_twin.py.
void main() {
    vec4 p = vec4(position, 1.0);
    gl_Position = object.clip_from_object * p;
    world_position = (object.world_from_object * p).xyz;
    world_normal = mat3(object.normal_from_object) * normal;
    vertex_color = vec4(object.diffuse.rgb, 1.0);
}
