// The `sandbox::gbuffer` module: how to read the core's G-buffer (the layout is documented in
// src/sandbox/lighting/mod.rs), and the dither matrix the G-buffer pass masks meshes with
// (src/sandbox/lighting/dither.rs is its CPU twin). Bind the three targets as
// texture_2d<f32> (unfilterable float) and read them with `read_gbuffer`:
//
//   #import sandbox::gbuffer::{read_gbuffer, GBufferSample}
//   let g = read_gbuffer(position_texture, normal_texture, material_texture, pixel);
//   if g.geometry { ... g.position, g.normal, g.color, g.specular ... }
#define_import_path sandbox::gbuffer

// The position target's background: eye-space (0, 0, -1000) and w = 0, as in the book.
const BACKGROUND_Z: f32 = -1000.0;

struct GBufferSample {
    // Eye-space position and unit normal (facing the eye).
    position: vec3<f32>,
    normal: vec3<f32>,
    // Diffuse colour and the specular coefficient.
    color: vec3<f32>,
    specular: f32,
    // False on the background.
    geometry: bool,
}

// A texel, clamped to the texture.
fn load_clamped(t: texture_2d<f32>, p: vec2<i32>) -> vec4<f32> {
    let size = vec2<i32>(textureDimensions(t));
    return textureLoad(t, clamp(p, vec2(0), size - 1), 0);
}

// Is there geometry at this position texel (w = 1, the background has w = 0)?
fn is_geometry(position: vec4<f32>) -> bool {
    return position.w != 0.0;
}

fn read_gbuffer(position_t: texture_2d<f32>, normal_t: texture_2d<f32>, material_t: texture_2d<f32>, p: vec2<i32>) -> GBufferSample {
    let pos = load_clamped(position_t, p);
    let m = load_clamped(material_t, p);
    var out: GBufferSample;
    out.position = pos.xyz;
    out.geometry = is_geometry(pos);
    out.normal = vec3(0.0);
    if out.geometry {
        out.normal = normalize(load_clamped(normal_t, p).xyz);
    }
    out.color = m.rgb;
    out.specular = m.a;
    return out;
}

// The ordered-dither threshold of a pixel, (B[y mod 4][x mod 4] + 1/2) / 16: a mesh with
// coverage c keeps the pixels where c > threshold, about c of them.
fn dither_threshold(p: vec2<u32>) -> f32 {
    var bayer = array<u32, 16>(0u, 8u, 2u, 10u, 12u, 4u, 14u, 6u, 3u, 11u, 1u, 9u, 15u, 7u, 13u, 5u);
    let i = (p.y % 4u) * 4u + (p.x % 4u);
    return (f32(bayer[i]) + 0.5) / 16.0;
}
