// The water surface of section 11.2: the height map displaces the grid; per pixel, the
// derivatives of h give the perturbed normal and warp the lookups into the refraction texture
// (the scene without the water, from this camera) and the reflection texture (the scene
// mirrored in the water plane); the full Fresnel equations (11.4-11.8, total internal
// reflection handled) weight the two, and the water colour is blended into the transmitted part.
// That colour is the sunlight scattered in the water, so the sun's shadow map darkens it where
// something stands between the sun and the surface (the floor seen through the water is
// shadowed in the refraction image already; the reflection is not lit by the sun here).
#import bevy_pbr::mesh_functions::{get_world_from_local, mesh_position_local_to_world}
#import bevy_pbr::view_transformations::position_world_to_clip
#import bevy_pbr::mesh_view_bindings::{view, lights}
#import bevy_pbr::mesh_view_types::DIRECTIONAL_LIGHT_FLAGS_SHADOWS_ENABLED_BIT
#import bevy_pbr::shadows::fetch_directional_shadow

// How much of the water's scattered light stays in the shadow (the sky's share).
const SHADOW_AMBIENT: f32 = 0.45;

struct Water {
    tint: vec4<f32>,
    ior: f32,
    warp: f32,
    bumpiness: f32,
    tint_amount: f32,
    // cells per side, world size of the pool, and whether the textures hold anything
    n: u32,
    size: f32,
    reflections: u32,
    // the reflection and refraction images' size over the view's
    target_scale: f32,
    // the part of the two images their cameras last drew (min x, min y, max x, max y, 0..1)
    drawn: vec4<f32>,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> water: Water;
@group(#{MATERIAL_BIND_GROUP}) @binding(1) var state: texture_2d<f32>;
@group(#{MATERIAL_BIND_GROUP}) @binding(2) var refraction: texture_2d<f32>;
@group(#{MATERIAL_BIND_GROUP}) @binding(3) var refraction_sampler: sampler;
@group(#{MATERIAL_BIND_GROUP}) @binding(4) var reflection: texture_2d<f32>;
@group(#{MATERIAL_BIND_GROUP}) @binding(5) var reflection_sampler: sampler;

struct Vertex {
    @builtin(instance_index) instance_index: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
}

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) uv: vec2<f32>,
}

fn h_at(c: vec2<i32>) -> f32 {
    let last = i32(water.n) - 1;
    return textureLoad(state, clamp(c, vec2(0), vec2(last)), 0).x;
}

fn cell_of(uv: vec2<f32>) -> vec2<i32> {
    return vec2<i32>(floor(uv * f32(water.n)));
}

@vertex
fn vertex(v: Vertex) -> VertexOutput {
    var p = v.position;
    p.y += h_at(cell_of(v.uv));
    let world = mesh_position_local_to_world(get_world_from_local(v.instance_index), vec4(p, 1.0));
    var out: VertexOutput;
    out.world_position = world.xyz;
    out.clip_position = position_world_to_clip(world.xyz);
    out.uv = v.uv;
    return out;
}

// Eq. 11.4-11.8: unpolarized reflectance from air (n_i = 1) into water (n_t).
fn fresnel(cos_i: f32, n_i: f32, n_t: f32) -> f32 {
    let eta = n_i / n_t;
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = sqrt(1.0 - sin2_t);
    let rs = (n_i * cos_i - n_t * cos_t) / (n_i * cos_i + n_t * cos_t);
    let rp = (n_i * cos_t - n_t * cos_i) / (n_i * cos_t + n_t * cos_i);
    return 0.5 * (rs * rs + rp * rp);
}

// The sun's light at the surface: 1 in the open, down to 0 in the shadow of every directional
// light that casts shadows (Bevy's cascades and filtering).
fn sunlit(world_position: vec3<f32>, n: vec3<f32>, frag: vec2<f32>) -> f32 {
    let p = vec4(world_position, 1.0);
    let view_z = dot(vec4(
        view.view_from_world[0].z,
        view.view_from_world[1].z,
        view.view_from_world[2].z,
        view.view_from_world[3].z,
    ), p);
    var lit = 1.0;
    for (var i = 0u; i < lights.n_directional_lights; i = i + 1u) {
        if (lights.directional_lights[i].flags & DIRECTIONAL_LIGHT_FLAGS_SHADOWS_ENABLED_BIT) != 0u {
            lit = min(lit, fetch_directional_shadow(i, p, n, view_z, frag));
        }
    }
    return lit;
}

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    let c = cell_of(in.uv);
    let cell = water.size / f32(water.n);
    // Partial derivatives of h (world units per world unit).
    let dhdx = (h_at(c + vec2(1, 0)) - h_at(c - vec2(1, 0))) / (2.0 * cell);
    let dhdz = (h_at(c + vec2(0, 1)) - h_at(c - vec2(0, 1))) / (2.0 * cell);
    let slope = vec2(dhdx, dhdz) * water.bumpiness;
    let n = normalize(vec3(-slope.x, 1.0, -slope.y));
    let v = normalize(view.world_position - in.world_position);
    var cos_i = dot(n, v);
    var n_i = 1.0;
    var n_t = water.ior;
    if cos_i < 0.0 {
        // Seen from below: the ray goes from water into air.
        cos_i = -cos_i;
        n_i = water.ior;
        n_t = 1.0;
    }
    let r = fresnel(cos_i, n_i, n_t);
    let size = vec2<f32>(textureDimensions(refraction));
    // This fragment's place in the images, which are the view scaled by target_scale.
    let uv = in.clip_position.xy * water.target_scale / size;
    let offset = slope * water.warp;
    // The warped lookup stays inside what was drawn (half a texel in, for the filter).
    let half_texel = 0.5 / size;
    let at = clamp(uv + offset, water.drawn.xy + half_texel, water.drawn.zw - half_texel);
    var below = water.tint.rgb;
    var above = water.tint.rgb * 0.6 + vec3(0.25);
    if water.reflections != 0u {
        below = textureSample(refraction, refraction_sampler, at).rgb;
        above = textureSample(reflection, reflection_sampler, at).rgb;
    }
    let scattered = water.tint.rgb * mix(SHADOW_AMBIENT, 1.0, sunlit(in.world_position, n, in.clip_position.xy));
    let transmitted = mix(below, scattered, water.tint_amount);
    return vec4(r * above + (1.0 - r) * transmitted, 1.0);
}
