// renderer calibrate's shader-math probe: the built-ins a scene's lighting uses, on per-vertex arguments,
// captured per vertex and compared bit for bit with probe_twin.py under each candidate rule set.
void main() {
    gl_Position = vec4(0.0, 0.0, 0.5, 1.0);
    gl_PointSize = 1.0;
    world_position = vec3(dot(position.xy, normal.xy), dot(vec4(position, normal.x), vec4(normal, position.y)),
                          dot(position, normal));
    world_normal = normalize(position);
    vertex_color = vec4(length(position), distance(position, normal), reflect(-position, normal).x,
                        pow(position.y, normal.x * 100.0) + exp2(position.z) * inversesqrt(position.x)
                        + log2(position.y));
}
