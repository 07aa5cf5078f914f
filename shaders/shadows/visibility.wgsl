// The shadow factor of section 8.1 per pixel, the lighting pass's visibility term: the
// G-buffer's eye-space position p through the book's T S P_l V_l V_e^-1 to the map's texture
// coordinates and depth; outside the map (the domain test) the pixel is lit; inside, the depth
// less the bias (constant plus slope-scaled, world units over the box's depth) is compared with
// the map's through the PCF kernel. The CPU side (the matrices, the bias, the kernels) is
// src/shadows/shadow_map.rs. The `inset` entry draws the map in the view's bottom-left corner.
#import bevy_core_pipeline::fullscreen_vertex_shader::FullscreenVertexOutput

struct Visibility {
    texture_from_view: mat4x4<f32>,
    // Towards the sun, eye space.
    towards_sun: vec4<f32>,
    resolution: f32,
    depth_range: f32,
    // One texel's world size.
    texel: f32,
    bias: f32,
    slope_bias: f32,
    // 0 nearest, 1 hardware 2x2, 2 3x3, 3 5x5, 4 Poisson.
    kernel: u32,
    taps: u32,
    // How far the kernel's taps reach, in texels: the slope bias grows with it.
    reach: f32,
    // The camera's viewport in the target: x, y, width, height in pixels.
    viewport: vec4<f32>,
    // The Poisson taps in texels, two to a vector.
    offsets: array<vec4<f32>, 8>,
}

@group(0) @binding(0) var position_texture: texture_2d<f32>;
@group(0) @binding(1) var normal_texture: texture_2d<f32>;
@group(0) @binding(2) var<uniform> s: Visibility;
@group(0) @binding(3) var shadow_map: texture_depth_2d;
@group(0) @binding(4) var shadow_sampler: sampler_comparison;

// One hardware tap: the compare at the four nearest texels, filtered bilinearly (2x2 PCF).
fn tap(uv: vec2<f32>, reference: f32) -> f32 {
    return textureSampleCompareLevel(shadow_map, shadow_sampler, uv, reference);
}

fn poisson(i: u32) -> vec2<f32> {
    let o = s.offsets[i / 2u];
    return select(o.zw, o.xy, i % 2u == 0u);
}

@fragment
fn visibility(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
    let px = vec2<i32>(in.position.xy);
    let p = textureLoad(position_texture, px, 0);
    if p.w == 0.0 {
        return vec4(1.0);
    }
    let t = s.texture_from_view * vec4(p.xyz, 1.0);
    let uvz = t.xyz / t.w;
    // The domain test: outside the map is lit.
    if any(uvz.xy < vec2(0.0)) || any(uvz.xy > vec2(1.0)) || uvz.z < 0.0 || uvz.z > 1.0 {
        return vec4(1.0);
    }
    let n = normalize(textureLoad(normal_texture, px, 0).xyz);
    let c = clamp(dot(n, s.towards_sun.xyz), 1e-3, 1.0);
    let tan_theta = min(sqrt(1.0 - c * c) / c, 10.0);
    let bias = (s.bias + s.slope_bias * s.texel * tan_theta * (1.0 + s.reach)) / s.depth_range;
    let reference = uvz.z - bias;
    let texel = 1.0 / s.resolution;
    var lit = 0.0;
    var count = 0.0;
    switch s.kernel {
        case 0u: {
            let size = vec2<i32>(textureDimensions(shadow_map));
            let q = clamp(vec2<i32>(uvz.xy * s.resolution), vec2(0), size - 1);
            lit = select(0.0, 1.0, reference <= textureLoad(shadow_map, q, 0));
            count = 1.0;
        }
        case 1u: {
            lit = tap(uvz.xy, reference);
            count = 1.0;
        }
        case 2u, 3u: {
            let h = i32(s.kernel) - 1;
            for (var y = -h; y <= h; y++) {
                for (var x = -h; x <= h; x++) {
                    lit += tap(uvz.xy + vec2(f32(x), f32(y)) * texel, reference);
                    count += 1.0;
                }
            }
        }
        default: {
            for (var i = 0u; i < s.taps; i++) {
                lit += tap(uvz.xy + poisson(i) * texel, reference);
                count += 1.0;
            }
        }
    }
    return vec4(lit / max(count, 1.0), 0.0, 0.0, 1.0);
}

// The map in the bottom-left corner of the viewport, a third of its height: near the sun dark,
// far light, banded every world unit of depth so that the casters' shapes show.
@fragment
fn inset(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
    let side = floor(s.viewport.w / 3.0);
    let q = in.position.xy - vec2(s.viewport.x, s.viewport.y + s.viewport.w - side);
    if q.x >= side || q.y < 0.0 {
        discard;
    }
    let size = vec2<f32>(textureDimensions(shadow_map));
    let d = textureLoad(shadow_map, vec2<i32>(q / side * size), 0);
    let band = select(0.8, 1.0, fract(d * s.depth_range) < 0.5);
    return vec4(vec3(d * band), 1.0);
}
