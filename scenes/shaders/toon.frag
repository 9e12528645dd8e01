// Toon shading: the diffuse term of the first light quantized into BANDS steps, plus a rim.
// Compiled after shaders/interface_frag.glsl (varyings, uniforms). Twin: toon_twin.py.
#ifndef BANDS
#define BANDS 3
#endif

void main() {
    vec3 n = normalize(world_normal);
    vec4 light = frame.light_vector[0];
    vec3 l = light.w != 0.0 ? normalize(light.xyz - world_position) : light.xyz;
    float n_dot_l = max(dot(n, l), 0.0);
    float band = floor(n_dot_l * float(BANDS)) / float(BANDS - 1);
    vec3 v = normalize(frame.camera_position.xyz - world_position);
    float rim = dot(n, v) < 0.25 ? 0.0 : 1.0;
    out_color = vec4(object.diffuse.rgb * min(band, 1.0) * rim + object.ambient.rgb, 1.0);
}
