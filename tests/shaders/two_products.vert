// Test shader (tests/test_exactness_rules.py): sums of products plus a term, as GLSL writes them; the
// twin, two_products_twin.py, computes what lavapipe computes (docs/exactness.md, "Two products plus a term").
void main() {
    vec4 p = vec4(position, 1.0);
    gl_Position = object.clip_from_object * p;
    vec3 a = position;
    vec3 b = normal;
    float g = object.ambient.x;
    world_position = vec3(dot(a.xy, b.xy) + g, a.x * b.x + a.y * b.y + 0.37, dot(a, b) + g);
    world_normal = vec3(g + a.x * b.x + a.y * b.y, a.x * b.x + a.y * b.y - g, a.x * b.x + a.y * b.y + g * b.z);
    vertex_color = vec4(a.x * b.y + g, a.z * b.z + object.diffuse.y * b.x + object.diffuse.x, 0.0, 1.0);
}
