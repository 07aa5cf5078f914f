// The `sandbox::lighting` module: what the core's lighting pass binds, and what every shading
// shares (src/sandbox/lighting/style.rs is the Rust side of `Lighting`). A shading is a
// fragment shader over the full-screen triangle that imports this module; the core's own is
// Phong (shaders/sandbox/lighting.wgsl), a chapter registers others
// (`LightingShadings::register`) and reads its own constants from `lighting.params`:
//
//   #import sandbox::lighting::{lit_pixel, phong}
//   @fragment
//   fn fragment(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
//       let p = lit_pixel(vec2<i32>(in.position.xy));
//       if !p.g.geometry { discard; }   // the background keeps the clear colour
//       return vec4(phong(p), 1.0);
//   }
//
// The composition (terms.rs has its CPU reference, `compose`):
//   colour = direct × visibility + (ambient × irradiance(n) + specular × reflection(r)) × occlusion
#define_import_path sandbox::lighting

#import sandbox::gbuffer::{GBufferSample, read_gbuffer, load_clamped}
#import sandbox::phong::phong_terms

struct Lighting {
    clip_from_view: mat4x4<f32>,
    world_from_view: mat4x4<f32>,
    // Direction towards each directional light in eye space; w: its strength.
    directional: array<vec4<f32>, 4>,
    // Eye-space position of each point light; w: its strength.
    points: array<vec4<f32>, 4>,
    // The shading's own constants (the core's Phong reads none).
    params: array<vec4<f32>, 6>,
    directional_count: u32,
    point_count: u32,
    ambient: f32,
    shininess: f32,
    // The providers' scales of the two cube terms.
    irradiance_scale: f32,
    reflection_scale: f32,
}

@group(0) @binding(0) var position_texture: texture_2d<f32>;
@group(0) @binding(1) var normal_texture: texture_2d<f32>;
@group(0) @binding(2) var material_texture: texture_2d<f32>;
@group(0) @binding(3) var<uniform> lighting: Lighting;
// The term slots (neutral 1x1 textures when nothing is registered).
@group(0) @binding(4) var visibility_texture: texture_2d<f32>;
@group(0) @binding(5) var occlusion_texture: texture_2d<f32>;
@group(0) @binding(6) var irradiance_texture: texture_cube<f32>;
@group(0) @binding(7) var reflection_texture: texture_cube<f32>;
@group(0) @binding(8) var cube_sampler: sampler;

// One pixel as every shading sees it: the G-buffer there, the view vector, and the terms.
struct LitPixel {
    px: vec2<i32>,
    g: GBufferSample,
    // Towards the eye (eye space, unit).
    v: vec3<f32>,
    irradiance: vec3<f32>,
    reflection: vec3<f32>,
    visibility: f32,
    occlusion: f32,
}

// A screen-space term at this pixel: the texel at the same relative position (so a term of
// another size, half resolution say, still lines up), red channel.
fn screen_term(t: texture_2d<f32>, px: vec2<i32>) -> f32 {
    let view = vec2<f32>(textureDimensions(position_texture));
    let size = vec2<f32>(textureDimensions(t));
    let p = vec2<i32>((vec2<f32>(px) + 0.5) * size / view);
    return load_clamped(t, p).r;
}

// How many lights the scene gives: the directional ones, then the point lights.
fn light_count() -> u32 {
    return lighting.directional_count + lighting.point_count;
}

// Light `i` seen from an eye-space point: the direction towards it and its strength there.
fn light(i: u32, p: vec3<f32>) -> vec4<f32> {
    if i < lighting.directional_count {
        return lighting.directional[i];
    }
    let q = lighting.points[i - lighting.directional_count];
    let d = q.xyz - p;
    let r2 = dot(d, d);
    return vec4(d / sqrt(max(r2, 1e-8)), q.w / (1.0 + r2));
}

// The pixel's inputs. It samples the cube terms (with derivatives), so call it first, in
// uniform control flow, before any discard.
fn lit_pixel(px: vec2<i32>) -> LitPixel {
    var p: LitPixel;
    p.px = px;
    p.g = read_gbuffer(position_texture, normal_texture, material_texture, px);
    let n = p.g.normal;
    p.v = normalize(-p.g.position);
    let world_n = (lighting.world_from_view * vec4(n, 0.0)).xyz;
    let world_r = (lighting.world_from_view * vec4(reflect(-p.v, n), 0.0)).xyz;
    p.irradiance = textureSample(irradiance_texture, cube_sampler, world_n).rgb * lighting.irradiance_scale;
    p.reflection = textureSample(reflection_texture, cube_sampler, world_r).rgb * lighting.reflection_scale;
    p.visibility = screen_term(visibility_texture, px);
    p.occlusion = screen_term(occlusion_texture, px);
    return p;
}

// Phong (section 2.4) with every term: the lights' diffuse and white highlight (scaled by the
// stored specular coefficient) times visibility, ambient times irradiance plus the reflection,
// times occlusion.
fn phong(p: LitPixel) -> vec3<f32> {
    let n = p.g.normal;
    var direct = vec3(0.0);
    for (var i = 0u; i < light_count(); i++) {
        let l = light(i, p.g.position);
        let t = phong_terms(n, l.xyz, p.v, lighting.shininess);
        direct += (p.g.color * t.diffuse + vec3(p.g.specular * t.specular)) * l.w;
    }
    return direct * p.visibility
        + (p.g.color * lighting.ambient * p.irradiance + p.g.specular * p.reflection) * p.occlusion;
}
