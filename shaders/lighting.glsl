// Lighting: the Phong and Blinn-Phong reflection models, summed over the scene's lights.
// Custom shaders may #include "lighting.glsl" and call phong(p, n) or blinn(p, n).
// Takes a world-space point and unit normal, reads the frame and object uniform blocks, and
// returns the clamped color L = ambient + sum_i (kd max(n.l, 0) + ks s) * radiance_i * att_i.
// Included by mesh.vert (Gouraud, flat: evaluated per vertex) and mesh.frag (Phong, Blinn:
// per fragment). Its numpy twins are reference/shaders.py:shade, phong and blinn.

// Specialization constants: the light loop and the specular code exist only if a scene needs them.
layout(constant_id = 0) const int LIGHT_COUNT = 0;
layout(constant_id = 1) const bool HAS_SPECULAR = false;

// With a diffuse_map (mesh.frag, Phong and Blinn) the diffuse coefficient is the material's times the map at
// this fragment, which mesh.frag stores here before it calls shade().
#if defined(HAS_DIFFUSE_MAP) && (defined(SHADING_PHONG) || defined(SHADING_BLINN))
#define SURFACE_DIFFUSE 1
vec3 surface_diffuse = vec3(0.0);
#endif
// With a specular_map (Phong and Blinn only: docs/textures.md) the specular coefficient likewise.
#if defined(HAS_SPECULAR_MAP) && (defined(SHADING_PHONG) || defined(SHADING_BLINN))
#define SURFACE_SPECULAR 1
vec3 surface_specular = vec3(0.0);
#endif

// The coefficients shade_model() reads with a map: the per-fragment products above, else the material's.
#if defined(SURFACE_DIFFUSE) || defined(SURFACE_SPECULAR)
#ifdef SURFACE_DIFFUSE
#define SURFACE_KD real3(surface_diffuse)
#else
#define SURFACE_KD real3(object.diffuse.rgb)
#endif
#ifdef SURFACE_SPECULAR
#define SURFACE_KS real3(surface_specular)
#else
#define SURFACE_KS real3(object.specular.rgb)
#endif
#endif

// s = max(x, 0)^shininess, with pow's undefined case (0^0) defined as 1 and x < 0 never reached.
real specular_power(real cos_angle, real shininess) {
    if (shininess == real(0.0)) {
        return real(1.0);
    }
    return REAL_POW(max(cos_angle, real(0.0)), shininess);
}

// The lit color at world_position with unit normal n; blinn selects the half-vector model.
// Computed in `real` (precision.glsl); float in and out.
vec3 shade_model(vec3 world_position_in, vec3 n_in, bool blinn) {
    real3 world_position = real3(world_position_in);
    real3 n = real3(n_in);
    real3 v = normalize(real3(frame.camera_position.xyz) - world_position);
    real3 sum = real3(0.0);
    for (int i = 0; i < LIGHT_COUNT; ++i) {
        real4 light = real4(frame.light_vector[i]);
        real3 radiance = real3(frame.light_radiance[i].rgb);
        real3 l = light.xyz;
        real att = real(1.0);
        if (light.w != real(0.0)) {
            real3 to_light = light.xyz - world_position;
            real distance_squared = dot(to_light, to_light);
            l = to_light * inversesqrt(distance_squared);
            if (frame.light_radiance[i].w != 0.0) {
                att = real(1.0) / distance_squared;
            }
        }
        real n_dot_l = dot(n, l);
        real s = real(0.0);
        if (HAS_SPECULAR && n_dot_l > real(0.0)) {
            if (blinn) {
                real3 h = normalize(l + v);
                s = specular_power(dot(n, h), real(object.specular.w));
            } else {
                real3 r = reflect(-l, n);
                s = specular_power(dot(r, v), real(object.specular.w));
            }
        }
#if defined(SURFACE_DIFFUSE) || defined(SURFACE_SPECULAR)
        sum += (SURFACE_KD * max(n_dot_l, real(0.0)) + SURFACE_KS * s) * radiance * att;
#else
        sum += (real3(object.diffuse.rgb) * max(n_dot_l, real(0.0)) + real3(object.specular.rgb) * s) * radiance * att;
#endif
    }
    return vec3(clamp(real3(object.ambient.rgb) + sum, real(0.0), real(1.0)));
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
