// Stage capture, vertex side (renderer compare only; compiled in with -DCAPTURE=1, never otherwise).
// Each vertex writes its clip-space position and its varyings to a storage buffer at its vertex index:
// record k of vertex i is records[4 i + k]: gl_Position, world_position, world_normal, vertex_color
// (zero where the program has no such varying). Indexed draws write a vertex once per use, always the
// same values, so the race is benign.
layout(std430, set = 0, binding = 2) writeonly buffer VertexCapture {
    vec4 records[];
} vertex_capture;

void capture_vertex(vec4 position, vec4 position_varying, vec4 normal_varying, vec4 color_varying) {
    uint base = uint(gl_VertexIndex) * 4u;
    vertex_capture.records[base] = position;
    vertex_capture.records[base + 1u] = position_varying;
    vertex_capture.records[base + 2u] = normal_varying;
    vertex_capture.records[base + 3u] = color_varying;
}
