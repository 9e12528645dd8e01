// The vertex stage of the moderngl peer (GLSL 330): shaders/mesh.vert's transforms, for OpenGL.
// renderer/bench/peer_moderngl.py prepends #version 330, the #defines of the specialization
// constants and the uniform blocks of renderer/layouts.py; the image check of the bench tests
// (tests/test_bench_peers.py) holds its images to ours.
in vec3 position;
in vec3 normal;
out vec3 world_position;
out vec3 world_normal;
void main() {
    vec4 p = vec4(position, 1.0);
    vec4 clip = object.clip_from_object * p;
    // The matrices give Vulkan's depth range z in [0, w]; GL clips z to [-w, w] and maps it back to
    // [0, 1], so remap: the same near/far clipping, the same depth values. The y flip for Vulkan stays:
    // GL's window origin is bottom-left and glReadPixels returns the bottom row first, so the rows come
    // back top row first, as Vulkan's.
    clip.z = 2.0 * clip.z - clip.w;
    gl_Position = clip;
    world_position = (object.world_from_object * p).xyz;
    world_normal = mat3(object.normal_from_object) * normal;
}
