// The fragment stage of the moderngl peer (GLSL 330): shaders/lighting.glsl and mesh.frag, line for line;
// the specialization constants become #defines, which renderer/bench/peer_moderngl.py prepends with
// #version 330 and the uniform blocks of renderer/layouts.py.
in vec3 world_position;
in vec3 world_normal;
out vec4 out_color;
float specular_power(float cos_angle, float shininess) {
    if (shininess == 0.0) {
        return 1.0;
    }
    return pow(max(cos_angle, 0.0), shininess);
}
vec3 shade(vec3 world_position, vec3 n) {
    vec3 v = normalize(frame.camera_position.xyz - world_position);
    vec3 sum = vec3(0.0);
    for (int i = 0; i < LIGHT_COUNT; ++i) {
        vec4 light = frame.light_vector[i];
        vec4 radiance = frame.light_radiance[i];
        vec3 l = light.xyz;
        float att = 1.0;
        if (light.w != 0.0) {
            vec3 to_light = light.xyz - world_position;
            float distance_squared = dot(to_light, to_light);
            l = to_light * inversesqrt(distance_squared);
            if (radiance.w != 0.0) {
                att = 1.0 / distance_squared;
            }
        }
        float n_dot_l = dot(n, l);
        float s = 0.0;
        if (HAS_SPECULAR && n_dot_l > 0.0) {
#ifdef SHADING_BLINN
            vec3 h = normalize(l + v);
            s = specular_power(dot(n, h), object.specular.w);
#else
            vec3 r = reflect(-l, n);
            s = specular_power(dot(r, v), object.specular.w);
#endif
        }
        sum += (object.diffuse.rgb * max(n_dot_l, 0.0) + object.specular.rgb * s) * radiance.rgb * att;
    }
    return clamp(object.ambient.rgb + sum, 0.0, 1.0);
}
void main() {
    out_color = vec4(shade(world_position, normalize(world_normal)), 1.0);
}
