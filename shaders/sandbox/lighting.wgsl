// The core's lighting pass: one full-screen triangle painting the view from the G-buffer
// alone, composing the documented terms (src/sandbox/lighting/mod.rs; terms.rs has the CPU
// reference of the composition, src/deferred/npr.rs of the chapter 7 styles):
//   colour = direct × visibility + (ambient × irradiance(n) + specular × reflection(r)) × occlusion
// in Phong; toon and Gooch take the terms as described beside each. Modes: Phong, toon (the
// lights' diffuse terms summed, then quantised into N bands at their means, a constant
// highlight), Gooch (k_cool = blue + alpha colour, k_warm = yellow + beta colour,
// I = k_warm (1 + l.n)/2 + k_cool (1 - l.n)/2), views of each G-buffer component and of the
// screen-space terms, and edges only. Edges in every mode (section 7.2): the absolute
// Laplacian of the eye-space depth and of the normals (per component, then the length)
// against two thresholds.
#import bevy_core_pipeline::fullscreen_vertex_shader::FullscreenVertexOutput
#import sandbox::gbuffer::{read_gbuffer, load_clamped}
#import sandbox::phong::phong_terms

struct Lighting {
    clip_from_view: mat4x4<f32>,
    world_from_view: mat4x4<f32>,
    // Direction towards each directional light in eye space; w: its strength.
    directional: array<vec4<f32>, 4>,
    // Eye-space position of each point light; w: its strength.
    points: array<vec4<f32>, 4>,
    warm: vec4<f32>,
    cool: vec4<f32>,
    mode: u32,
    bands: u32,
    directional_count: u32,
    point_count: u32,
    depth_edges: u32,
    normal_edges: u32,
    edge_width: u32,
    _pad0: u32,
    ambient: f32,
    shininess: f32,
    highlight_threshold: f32,
    highlight: f32,
    alpha: f32,
    beta: f32,
    depth_threshold: f32,
    normal_threshold: f32,
    edge_darkness: f32,
    depth_range: f32,
    // The providers' scales of the two cube terms.
    irradiance_scale: f32,
    reflection_scale: f32,
}

@group(0) @binding(0) var position_texture: texture_2d<f32>;
@group(0) @binding(1) var normal_texture: texture_2d<f32>;
@group(0) @binding(2) var material_texture: texture_2d<f32>;
@group(0) @binding(3) var<uniform> s: Lighting;
// The term slots (neutral 1x1 textures when nothing is registered).
@group(0) @binding(4) var visibility_texture: texture_2d<f32>;
@group(0) @binding(5) var occlusion_texture: texture_2d<f32>;
@group(0) @binding(6) var irradiance_texture: texture_cube<f32>;
@group(0) @binding(7) var reflection_texture: texture_cube<f32>;
@group(0) @binding(8) var cube_sampler: sampler;

const PHONG: u32 = 1u;
const TOON: u32 = 2u;
const GOOCH: u32 = 3u;
const VIEW_DEPTH: u32 = 4u;
const VIEW_NORMAL: u32 = 5u;
const VIEW_DIFFUSE: u32 = 6u;
const VIEW_SPECULAR: u32 = 7u;
const EDGES_ONLY: u32 = 8u;
const VIEW_VISIBILITY: u32 = 9u;
const VIEW_OCCLUSION: u32 = 10u;

// A screen-space term at this pixel: the texel at the same relative position (so a term of
// another size, half resolution say, still lines up), red channel.
fn screen_term(t: texture_2d<f32>, px: vec2<i32>) -> f32 {
    let view = vec2<f32>(textureDimensions(position_texture));
    let size = vec2<f32>(textureDimensions(t));
    let p = vec2<i32>((vec2<f32>(px) + 0.5) * size / view);
    return load_clamped(t, p).r;
}

// Directions towards the lights and their strengths, for an eye-space point.
fn light(i: u32, p: vec3<f32>) -> vec4<f32> {
    if i < s.directional_count {
        return s.directional[i];
    }
    let q = s.points[i - s.directional_count];
    let d = q.xyz - p;
    let r2 = dot(d, d);
    return vec4(d / sqrt(max(r2, 1e-8)), q.w / (1.0 + r2));
}

@fragment
fn fragment(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
    let px = vec2<i32>(in.position.xy);
    let g = read_gbuffer(position_texture, normal_texture, material_texture, px);
    // The cube terms, sampled before any discard (their derivatives too): by the world-space
    // normal and reflected view ray.
    let n = g.normal;
    let v = normalize(-g.position);
    let world_n = (s.world_from_view * vec4(n, 0.0)).xyz;
    let world_r = (s.world_from_view * vec4(reflect(-v, n), 0.0)).xyz;
    let irradiance = textureSample(irradiance_texture, cube_sampler, world_n).rgb * s.irradiance_scale;
    let reflection = textureSample(reflection_texture, cube_sampler, world_r).rgb * s.reflection_scale;
    if !g.geometry {
        // The background: the clear colour stays, for the forward pass (the sky) to draw on.
        discard;
    }
    let visibility = screen_term(visibility_texture, px);
    let occlusion = screen_term(occlusion_texture, px);
    let color = g.color;
    let lights = s.directional_count + s.point_count;
    var out = vec3(0.0);
    switch s.mode {
        case PHONG: {
            var direct = vec3(0.0);
            for (var i = 0u; i < lights; i++) {
                let l = light(i, g.position);
                let t = phong_terms(n, l.xyz, v, s.shininess);
                direct += (color * t.diffuse + vec3(g.specular * t.specular)) * l.w;
            }
            out = direct * visibility + (color * s.ambient * irradiance + g.specular * reflection) * occlusion;
        }
        case TOON: {
            // Shadowed light is left out of the sum before banding; the ambient band takes
            // irradiance and occlusion.
            var diffuse = 0.0;
            var sp = 0.0;
            for (var i = 0u; i < lights; i++) {
                let l = light(i, g.position);
                let t = phong_terms(n, l.xyz, v, s.shininess);
                diffuse += l.w * t.diffuse * visibility;
                sp = max(sp, t.specular * visibility);
            }
            let bands = f32(max(s.bands, 1u));
            let k = min(floor(clamp(diffuse, 0.0, 1.0) * bands), bands - 1.0);
            let q = (k + 0.5) / bands;
            out = color * (s.ambient * irradiance * occlusion + (1.0 - s.ambient) * q);
            if sp > s.highlight_threshold {
                out += vec3(s.highlight);
            }
        }
        case GOOCH: {
            // In shadow the pixel turns to the cool side; occlusion darkens the result.
            var l = vec3(0.0, 1.0, 0.0);
            if lights > 0u {
                l = light(0u, g.position).xyz;
            }
            let t = (1.0 + dot(n, l)) / 2.0 * visibility;
            let k_cool = s.cool.rgb + color * s.alpha;
            let k_warm = s.warm.rgb + color * s.beta;
            out = (k_warm * t + k_cool * (1.0 - t)) * occlusion;
        }
        case VIEW_DEPTH: {
            out = vec3(clamp(-g.position.z / s.depth_range, 0.0, 1.0));
        }
        case VIEW_NORMAL: {
            out = n * 0.5 + 0.5;
        }
        case VIEW_DIFFUSE: {
            out = color;
        }
        case VIEW_SPECULAR: {
            out = vec3(g.specular);
        }
        case VIEW_VISIBILITY: {
            out = vec3(visibility);
        }
        case VIEW_OCCLUSION: {
            out = vec3(occlusion);
        }
        default: {
            out = vec3(1.0);
        }
    }
    // Strokes: the Laplacian of depth and of the normals, `edge_width` pixels apart.
    let w = i32(max(s.edge_width, 1u));
    var edge = false;
    if s.depth_edges != 0u {
        let z = g.position.z;
        let lz = load_clamped(position_texture, px + vec2(w, 0)).z + load_clamped(position_texture, px - vec2(w, 0)).z
            + load_clamped(position_texture, px + vec2(0, w)).z + load_clamped(position_texture, px - vec2(0, w)).z - 4.0 * z;
        edge = edge || abs(lz) > s.depth_threshold;
    }
    if s.normal_edges != 0u {
        let ln = load_clamped(normal_texture, px + vec2(w, 0)).xyz + load_clamped(normal_texture, px - vec2(w, 0)).xyz
            + load_clamped(normal_texture, px + vec2(0, w)).xyz + load_clamped(normal_texture, px - vec2(0, w)).xyz - 4.0 * n;
        edge = edge || length(ln) > s.normal_threshold;
    }
    if edge {
        out = mix(out, vec3(0.0), s.edge_darkness);
    }
    return vec4(out, 1.0);
}
