// A custom vertex shader: each vertex pushed along its normal by a sine of its height and of the
// frame time (frame.frame_info.y), so a sequence animates deterministically.
// Compiled after shaders/interface_vert.glsl; the fragment stage is the object's built-in shading.
void main() {
    float push = AMPLITUDE * sin(position.y * 8.0 + frame.frame_info.y * 6.2831853);
    vec4 p = vec4(position + normal * push, 1.0);
    gl_Position = object.clip_from_object * p;
    world_position = (object.world_from_object * p).xyz;
    world_normal = mat3(object.normal_from_object) * normal;
    vertex_color = vec4(object.diffuse.rgb, 1.0);
}
