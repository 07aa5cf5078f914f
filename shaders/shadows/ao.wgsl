// Screen-space ambient occlusion after Alchemy AO, the book's eq. 8.2, at the AO target's
// resolution (half the view's by default) from the G-buffer, then a depth-aware blur. The CPU
// reference is src/shadows/ao.rs:
//   A(p) = 1 + beta - sigma / N sum_i max(0, 1 - (|v_i| / R)^2) max(0, v_i / |v_i| . n),
// v_i = q_i - p for the G-buffer points q_i at the offsets of a Vogel disc turned per pixel,
// the window radius R projected at p's depth; raised to the contrast k, kept in [0, 1 + beta].
#import bevy_core_pipeline::fullscreen_vertex_shader::FullscreenVertexOutput
#import sandbox::gbuffer::load_clamped

struct Ao {
    // clip_from_view's (1, 1), the G-buffer's size in pixels.
    clip_y: f32,
    width: f32,
    height: f32,
    samples: u32,
    radius: f32,
    window_scale: f32,
    bias: f32,
    intensity: f32,
    contrast: f32,
    // The blur's depth tolerance, relative to the depth.
    depth_tolerance: f32,
    // 1: the blur passes the raw AO through.
    blur_off: u32,
    _pad: u32,
}

@group(0) @binding(0) var position_texture: texture_2d<f32>;
@group(0) @binding(1) var normal_texture: texture_2d<f32>;
@group(0) @binding(2) var<uniform> ao: Ao;
@group(0) @binding(3) var raw: texture_2d<f32>;

const GOLDEN_ANGLE: f32 = 2.3999631;
const TAU: f32 = 6.283185307179586;

fn pixel_turn(px: vec2<i32>) -> f32 {
    var h = (u32(px.x) * 73856093u) ^ (u32(px.y) * 19349663u);
    h ^= h >> 13u;
    h *= 0x5bd1e995u;
    h ^= h >> 15u;
    return f32(h >> 8u) / 16777216.0 * TAU;
}

fn disc_point(i: u32, n: u32, turn: f32) -> vec2<f32> {
    let r = sqrt((f32(i) + 0.5) / f32(max(n, 1u)));
    let a = f32(i) * GOLDEN_ANGLE + turn;
    return vec2(cos(a), sin(a)) * r;
}

fn occlusion_term(v: vec3<f32>, n: vec3<f32>) -> f32 {
    let d = length(v);
    if d < 1e-6 {
        return 0.0;
    }
    let fall = max(1.0 - (d / max(ao.radius, 1e-6)) * (d / max(ao.radius, 1e-6)), 0.0);
    return fall * max(dot(v / d, n), 0.0);
}

// The G-buffer pixel under an AO texel: the same relative position.
fn gbuffer_pixel(texel: vec2<f32>) -> vec2<i32> {
    let size = vec2<f32>(textureDimensions(raw));
    return vec2<i32>(floor(texel * vec2(ao.width, ao.height) / size));
}

@fragment
fn occlusion(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
    let ao_size = vec2<f32>(textureDimensions(raw));
    let px = vec2<i32>(floor(in.position.xy * vec2(ao.width, ao.height) / ao_size));
    let size = vec2<i32>(i32(ao.width), i32(ao.height));
    let p4 = load_clamped(position_texture, px);
    if p4.w == 0.0 {
        return vec4(1.0);
    }
    let p = p4.xyz;
    let n = load_clamped(normal_texture, px).xyz;
    let win = ao.window_scale * ao.radius * ao.clip_y * ao.height * 0.5 / max(-p.z, 1e-3);
    let turn = pixel_turn(px);
    let count = max(ao.samples, 1u);
    var sum = 0.0;
    for (var i = 0u; i < count; i++) {
        let o = disc_point(i, count, turn) * win;
        let q = clamp(vec2<i32>(round(vec2<f32>(px) + o)), vec2(0), size - 1);
        if all(q == px) {
            continue;
        }
        let q4 = load_clamped(position_texture, q);
        if q4.w != 0.0 {
            sum += occlusion_term(q4.xyz - p, n);
        }
    }
    let a = clamp(1.0 + ao.bias - ao.intensity * sum / f32(count), 0.0, 1.0 + ao.bias);
    return vec4(pow(a, ao.contrast), 0.0, 0.0, 1.0);
}

// A 5x5 blur of the raw AO that leaves out texels whose depth differs by more than the
// tolerance (relative): edges between near and far stay sharp.
@fragment
fn blur(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
    let t = vec2<i32>(in.position.xy);
    let centre = textureLoad(raw, t, 0).r;
    if ao.blur_off == 1u {
        return vec4(centre, 0.0, 0.0, 1.0);
    }
    let z = load_clamped(position_texture, gbuffer_pixel(in.position.xy)).z;
    let last = vec2<i32>(textureDimensions(raw)) - 1;
    var sum = 0.0;
    var weight = 0.0;
    for (var dy = -2; dy <= 2; dy++) {
        for (var dx = -2; dx <= 2; dx++) {
            let q = clamp(t + vec2(dx, dy), vec2(0), last);
            let qz = load_clamped(position_texture, gbuffer_pixel(vec2<f32>(q) + 0.5)).z;
            if abs(qz - z) <= ao.depth_tolerance * abs(z) {
                sum += textureLoad(raw, q, 0).r;
                weight += 1.0;
            }
        }
    }
    return vec4(sum / max(weight, 1.0), 0.0, 0.0, 1.0);
}
