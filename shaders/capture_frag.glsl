// Stage capture, fragment side (renderer compare only; compiled in with -DCAPTURE=1, never otherwise).
// Beside the color, each fragment writes which primitive produced it (object index + 1, gl_PrimitiveID:
// the API primitive, kept by every triangle the clipper makes of it) and its interpolated varyings, raw,
// to extra attachments, as float bits in integer attachments: at 4x MSAA an integer attachment resolves
// with SAMPLE_ZERO (the values of sample 0's fragment, bit for bit) where a float one could only average.
layout(push_constant) uniform CapturePush {
    uint object_index;
} capture_push;

layout(location = 1) out uvec2 capture_primitive;
layout(location = 2) out uvec4 capture_world_position;
layout(location = 3) out uvec4 capture_world_normal;
layout(location = 4) out uvec4 capture_vertex_color;

void capture_fragment(vec4 position_varying, vec4 normal_varying, vec4 color_varying) {
    capture_primitive = uvec2(capture_push.object_index + 1u, uint(gl_PrimitiveID));
    capture_world_position = floatBitsToUint(position_varying);
    capture_world_normal = floatBitsToUint(normal_varying);
    capture_vertex_color = floatBitsToUint(color_varying);
}
