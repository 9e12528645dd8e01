// Lighting: the Phong and Blinn-Phong reflection models, summed over the scene's lights.
// Custom shaders may #include "lighting.glsl" and call phong(p, n) or blinn(p, n).
// Takes a world-space point and unit normal, reads the frame and object uniform blocks, and
// returns the clamped color L = ambient + sum_i (kd max(n.l, 0) + ks s) * radiance_i * att_i.
// Included by mesh.vert (Gouraud, flat: evaluated per vertex) and mesh.frag (Phong, Blinn:
// per fragment). Its numpy twin is reference/shaders.py:shade.

// Specialization constants: the light loop and the specular code exist only if a scene needs them.
layout(constant_id = 0) const int LIGHT_COUNT = 0;
layout(constant_id = 1) const bool HAS_SPECULAR = false;

// s = max(x, 0)^shininess, with pow's undefined case (0^0) defined as 1 and x < 0 never reached.
float specular_power(float cos_angle, float shininess) {
    if (shininess == 0.0) {
        return 1.0;
    }
    return pow(max(cos_angle, 0.0), shininess);
}

// The lit color at world_position with unit normal n; blinn selects the half-vector model.
vec3 shade_model(vec3 world_position, vec3 n, bool blinn) {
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
            if (blinn) {
                vec3 h = normalize(l + v);
                s = specular_power(dot(n, h), object.specular.w);
            } else {
                vec3 r = reflect(-l, n);
                s = specular_power(dot(r, v), object.specular.w);
            }
        }
        sum += (object.diffuse.rgb * max(n_dot_l, 0.0) + object.specular.rgb * s) * radiance.rgb * att;
    }
    return clamp(object.ambient.rgb + sum, 0.0, 1.0);
}

vec3 phong(vec3 world_position, vec3 n) {
    return shade_model(world_position, n, false);
}

vec3 blinn(vec3 world_position, vec3 n) {
    return shade_model(world_position, n, true);
}

// The built-in programs' model: Blinn for SHADING_BLINN, Phong's reflection otherwise (Gouraud, flat).
vec3 shade(vec3 world_position, vec3 n) {
#ifdef SHADING_BLINN
    return blinn(world_position, n);
#else
    return phong(world_position, n);
#endif
}
