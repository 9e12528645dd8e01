// The wgpu peer's shaders (WGSL): shaders/mesh.vert, lighting.glsl and mesh.frag for WebGPU.
// renderer/bench/peer_wgpu.py prepends the constants LIGHT_COUNT, HAS_SPECULAR and BLINN and the
// uniform structs of renderer/layouts.py; the image check of the bench tests holds its images to ours.
struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) world_normal: vec3<f32>,
}

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> Varyings {
    var out: Varyings;
    let p = vec4<f32>(position, 1.0);
    let c = object_u.clip_from_object * p;
    // The matrices flip y for Vulkan; wgpu's NDC is y up and it flips the viewport itself, so
    // flip back: the net transform is then exactly ours, rows top first. Depth is [0, w] in both.
    out.clip = vec4<f32>(c.x, -c.y, c.z, c.w);
    out.world_position = (object_u.world_from_object * p).xyz;
    let m = object_u.normal_from_object;
    out.world_normal = mat3x3<f32>(m[0].xyz, m[1].xyz, m[2].xyz) * normal;
    return out;
}

fn specular_power(cos_angle: f32, shininess: f32) -> f32 {
    if (shininess == 0.0) {
        return 1.0;
    }
    return pow(max(cos_angle, 0.0), shininess);
}

fn shade(world_position: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    let v = normalize(frame_u.camera_position.xyz - world_position);
    var sum = vec3<f32>(0.0);
    for (var i: i32 = 0; i < LIGHT_COUNT; i++) {
        let light = frame_u.light_vector[i];
        let radiance = frame_u.light_radiance[i];
        var l = light.xyz;
        var att: f32 = 1.0;
        if (light.w != 0.0) {
            let to_light = light.xyz - world_position;
            let distance_squared = dot(to_light, to_light);
            l = to_light * inverseSqrt(distance_squared);
            if (radiance.w != 0.0) {
                att = 1.0 / distance_squared;
            }
        }
        let n_dot_l = dot(n, l);
        var s: f32 = 0.0;
        if (HAS_SPECULAR && n_dot_l > 0.0) {
            if (BLINN) {
                s = specular_power(dot(n, normalize(l + v)), object_u.specular.w);
            } else {
                s = specular_power(dot(reflect(-l, n), v), object_u.specular.w);
            }
        }
        sum += (object_u.diffuse.rgb * max(n_dot_l, 0.0) + object_u.specular.rgb * s) * radiance.rgb * att;
    }
    return clamp(object_u.ambient.rgb + sum, vec3<f32>(0.0), vec3<f32>(1.0));
}

@fragment
fn fs_main(v_in: Varyings) -> @location(0) vec4<f32> {
    return vec4<f32>(shade(v_in.world_position, normalize(v_in.world_normal)), 1.0);
}
