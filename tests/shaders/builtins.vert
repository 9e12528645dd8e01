// Test shader (tests/test_gallivm.py): lavapipe's built-ins on per-vertex arguments, captured by compare.
void main() {
    gl_Position = vec4(0.0, 0.0, 0.5, 1.0);
    gl_PointSize = 1.0;
    world_position = vec3(inversesqrt(position.x), pow(position.y, normal.x * 100.0), dot(position, normal));
    world_normal = normalize(position);
    vertex_color = vec4(exp2(position.z), log2(position.y), position.x * inversesqrt(position.y),
                        reflect(-position, normal).x);
}
