// A custom vertex shader: each vertex and its normal turned about the object's y axis by an angle that
// grows with the height (TWIST radians per unit) and with the frame time (frame.frame_info.y), so a
// sequence animates deterministically. Compiled after shaders/interface_vert.glsl; the fragment stage is
// the object's built-in shading.
void main() {
    float angle = TWIST * position.y + frame.frame_info.y;
    float c = cos(angle);
    float s = sin(angle);
    vec3 p = vec3(c * position.x + s * position.z, position.y, c * position.z - s * position.x);
    vec3 n = vec3(c * normal.x + s * normal.z, normal.y, c * normal.z - s * normal.x);
    vec4 p4 = vec4(p, 1.0);
    gl_Position = object.clip_from_object * p4;
    world_position = (object.world_from_object * p4).xyz;
    world_normal = mat3(object.normal_from_object) * n;
    vertex_color = vec4(object.diffuse.rgb, 1.0);
}
