// The full-screen pass of chapter 7: shading from the G-buffer alone. Modes: deferred Phong
// (project part 1), toon (part 2: the lights' diffuse terms summed, then quantised into N
// bands at their means, a constant highlight), Gooch (k_cool = blue + alpha colour,
// k_warm = yellow + beta colour, I = k_warm (1 + l.n)/2 + k_cool (1 - l.n)/2), views of each
// G-buffer component, and edges only. Edges (part 3) in every mode: the absolute Laplacian of
// the eye-space depth and of the normals (per component, then the length) against two
// thresholds. The CPU reference is src/deferred/npr.rs.
#import bevy_core_pipeline::fullscreen_vertex_shader::FullscreenVertexOutput

struct Shading {
    clip_from_view: mat4x4<f32>,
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
    _pad1: f32,
    _pad2: f32,
}

@group(0) @binding(0) var position_texture: texture_2d<f32>;
@group(0) @binding(1) var normal_texture: texture_2d<f32>;
@group(0) @binding(2) var material_texture: texture_2d<f32>;
@group(0) @binding(3) var<uniform> s: Shading;

const PHONG: u32 = 1u;
const TOON: u32 = 2u;
const GOOCH: u32 = 3u;
const VIEW_DEPTH: u32 = 4u;
const VIEW_NORMAL: u32 = 5u;
const VIEW_DIFFUSE: u32 = 6u;
const VIEW_SPECULAR: u32 = 7u;
const EDGES_ONLY: u32 = 8u;

fn load(t: texture_2d<f32>, p: vec2<i32>) -> vec4<f32> {
    let size = vec2<i32>(textureDimensions(t));
    return textureLoad(t, clamp(p, vec2(0), size - 1), 0);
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

struct Output {
    @location(0) color: vec4<f32>,
    // The G-buffer's depth, a hair nearer (its position is stored in 16 bits, and the forward
    // depth is multisampled), tested against the forward pass's: where a forward-only object
    // is in front, it stays.
    @builtin(frag_depth) depth: f32,
}

@fragment
fn fragment(in: FullscreenVertexOutput) -> Output {
    let px = vec2<i32>(in.position.xy);
    let pos = load(position_texture, px);
    // The depth to test (before any discard, so its derivatives are defined): the pixel's
    // depth, raised by its change across the pixel so that every multisample of a slanted
    // surface passes against the forward depth of the same surface.
    let clip = s.clip_from_view * vec4(pos.xyz, 1.0);
    let ndc_depth = clip.z / clip.w;
    let depth = clamp(ndc_depth + min(fwidth(ndc_depth), ndc_depth * 0.05) + ndc_depth * 0.002, 0.0, 1.0);
    if pos.w == 0.0 {
        // The background: what the forward pass drew stays.
        discard;
    }
    let n = normalize(load(normal_texture, px).xyz);
    let material = load(material_texture, px);
    let color = material.rgb;
    let v = normalize(-pos.xyz);
    let lights = s.directional_count + s.point_count;
    var out = vec3(0.0);
    switch s.mode {
        case PHONG: {
            out = color * s.ambient;
            for (var i = 0u; i < lights; i++) {
                let l = light(i, pos.xyz);
                let d = max(dot(n, l.xyz), 0.0);
                let r = normalize(2.0 * dot(n, l.xyz) * n - l.xyz);
                var sp = 0.0;
                if d > 0.0 {
                    sp = pow(max(dot(r, v), 0.0), s.shininess);
                }
                out += (color * d + vec3(material.a * sp)) * l.w;
            }
        }
        case TOON: {
            var diffuse = 0.0;
            var sp = 0.0;
            for (var i = 0u; i < lights; i++) {
                let l = light(i, pos.xyz);
                diffuse += l.w * max(dot(n, l.xyz), 0.0);
                if dot(n, l.xyz) > 0.0 {
                    let r = normalize(2.0 * dot(n, l.xyz) * n - l.xyz);
                    sp = max(sp, pow(max(dot(r, v), 0.0), s.shininess));
                }
            }
            let bands = f32(max(s.bands, 1u));
            let k = min(floor(clamp(diffuse, 0.0, 1.0) * bands), bands - 1.0);
            let q = (k + 0.5) / bands;
            out = color * (s.ambient + (1.0 - s.ambient) * q);
            if sp > s.highlight_threshold {
                out += vec3(s.highlight);
            }
        }
        case GOOCH: {
            var l = vec3(0.0, 1.0, 0.0);
            if lights > 0u {
                l = light(0u, pos.xyz).xyz;
            }
            let t = (1.0 + dot(n, l)) / 2.0;
            let k_cool = s.cool.rgb + color * s.alpha;
            let k_warm = s.warm.rgb + color * s.beta;
            out = k_warm * t + k_cool * (1.0 - t);
        }
        case VIEW_DEPTH: {
            out = vec3(clamp(-pos.z / s.depth_range, 0.0, 1.0));
        }
        case VIEW_NORMAL: {
            out = n * 0.5 + 0.5;
        }
        case VIEW_DIFFUSE: {
            out = color;
        }
        case VIEW_SPECULAR: {
            out = vec3(material.a);
        }
        default: {
            out = vec3(1.0);
        }
    }
    // Strokes: the Laplacian of depth and of the normals, `edge_width` pixels apart.
    let w = i32(max(s.edge_width, 1u));
    var edge = false;
    if s.depth_edges != 0u {
        let z = pos.z;
        let lz = load(position_texture, px + vec2(w, 0)).z + load(position_texture, px - vec2(w, 0)).z
            + load(position_texture, px + vec2(0, w)).z + load(position_texture, px - vec2(0, w)).z - 4.0 * z;
        edge = edge || abs(lz) > s.depth_threshold;
    }
    if s.normal_edges != 0u {
        let ln = load(normal_texture, px + vec2(w, 0)).xyz + load(normal_texture, px - vec2(w, 0)).xyz
            + load(normal_texture, px + vec2(0, w)).xyz + load(normal_texture, px - vec2(0, w)).xyz - 4.0 * n;
        edge = edge || length(ln) > s.normal_threshold;
    }
    if edge {
        out = mix(out, vec3(0.0), s.edge_darkness);
    }
    return Output(vec4(out, 1.0), depth);
}
