// Test shader (tests/test_compare_twins.py): Lambert under the first (directional) light.
void main() {
    vec3 n = normalize(world_normal);
    float d = max(dot(n, frame.light_vector[0].xyz), 0.0);
    out_color = vec4(object.ambient.rgb + object.diffuse.rgb * d, 1.0);
}
