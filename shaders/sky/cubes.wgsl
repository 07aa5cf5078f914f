// The sky's two cube maps (sections 9.3-9.4), the compute passes of src/sky/gpu.rs's job, in
// this order in a frame:
// - `sky_cube` evaluates the sky model at every texel direction of eq. 9.1, one invocation a
//   texel, the six faces as layers; when the sky changed. CPU reference: src/sky/cubemap.rs.
// - `integrate` draws `samples` cosine-weighted directions per irradiance texel with the
//   texel's own LCG (eq. 9.5-9.7), looks the radiance up in the sky cube and averages the new
//   estimate of eq. 9.8 into the `before` samples so far, read from the other texture:
//   E_(m+n) = (n E_new + m E_m) / (m + n), stored as E / pi.
// - `carry` copies the result back, so the next pass reads what this one wrote (the book's
//   ping-pong, with the lighting pass always reading one texture).
//   CPU reference: src/sky/irradiance.rs.
// The three share one bind group layout; each pass binds small stand-ins where it uses none.
#import sky::model::{CubePass, sky_radiance, texel_direction, rnd, lcg_for_texel, cosine_sample}

@group(0) @binding(0) var<uniform> u: CubePass;
@group(0) @binding(1) var sky_out: texture_storage_2d_array<rgba16float, write>;
@group(0) @binding(2) var sky: texture_cube<f32>;
@group(0) @binding(3) var sky_sampler: sampler;
@group(0) @binding(4) var previous: texture_2d_array<f32>;
@group(0) @binding(5) var next: texture_storage_2d_array<rgba16float, write>;

@compute @workgroup_size(8, 8, 1)
fn sky_cube(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= u.sky_res || id.y >= u.sky_res || id.z >= 6u {
        return;
    }
    let d = texel_direction(id.z, id.x, id.y, u.sky_res);
    textureStore(sky_out, vec2<i32>(id.xy), i32(id.z), vec4(sky_radiance(u.model, d), 1.0));
}

@compute @workgroup_size(8, 8, 1)
fn integrate(@builtin(global_invocation_id) id: vec3<u32>) {
    let res = u.irradiance_res;
    if id.x >= res || id.y >= res || id.z >= 6u {
        return;
    }
    let n = texel_direction(id.z, id.x, id.y, res);
    var state = lcg_for_texel((id.z * res + id.y) * res + id.x, u.before);
    var sum = vec3(0.0);
    for (var k = 0u; k < u.samples; k++) {
        let a = rnd(&state);
        let b = rnd(&state);
        sum += textureSampleLevel(sky, sky_sampler, cosine_sample(n, a, b), 0.0).rgb;
    }
    // pi / N times the sum, stored divided by pi: the mean radiance.
    let fresh = sum / f32(max(u.samples, 1u));
    let m = f32(u.before);
    let k = f32(u.samples);
    var old = vec3(0.0);
    if u.before > 0u {
        old = textureLoad(previous, vec2<i32>(id.xy), i32(id.z), 0).rgb;
    }
    textureStore(next, vec2<i32>(id.xy), i32(id.z), vec4((k * fresh + m * old) / (m + k), 1.0));
}

@compute @workgroup_size(8, 8, 1)
fn carry(@builtin(global_invocation_id) id: vec3<u32>) {
    let res = u.irradiance_res;
    if id.x >= res || id.y >= res || id.z >= 6u {
        return;
    }
    textureStore(next, vec2<i32>(id.xy), i32(id.z), textureLoad(previous, vec2<i32>(id.xy), i32(id.z), 0));
}
