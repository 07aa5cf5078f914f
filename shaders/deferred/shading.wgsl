// Chapter 7's shading for the core's lighting pass (registered by src/deferred/shading.rs,
// which packs `lighting.params`; src/deferred/npr.rs is the CPU reference of the styles):
// deferred Phong (the core's), toon (the lights' diffuse terms summed, then quantised into N
// bands at their means, a constant highlight), Gooch (k_cool = blue + alpha colour,
// k_warm = yellow + beta colour, I = k_warm (1 + l.n)/2 + k_cool (1 - l.n)/2), views of each
// G-buffer component and of the screen-space terms, and edges only. Strokes in every mode
// (section 7.2): the absolute Laplacian of the eye-space depth and of the normals (per
// component, then the length) against two thresholds.
#import bevy_core_pipeline::fullscreen_vertex_shader::FullscreenVertexOutput
#import sandbox::gbuffer::load_clamped
#import sandbox::lighting::{LitPixel, lit_pixel, phong, light, light_count, lighting, position_texture, normal_texture}
#import sandbox::phong::phong_terms

// The modes, as `deferred::Mode` numbers them.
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

// `lighting.params`, as src/deferred/shading.rs packs them.
struct Npr {
    warm: vec3<f32>,
    alpha: f32,
    cool: vec3<f32>,
    beta: f32,
    mode: u32,
    bands: u32,
    edge_width: i32,
    depth_edges: bool,
    normal_edges: bool,
    highlight_threshold: f32,
    highlight: f32,
    depth_threshold: f32,
    normal_threshold: f32,
    edge_darkness: f32,
    depth_range: f32,
}

fn npr() -> Npr {
    let k = lighting.params;
    var s: Npr;
    s.warm = k[0].rgb;
    s.alpha = k[0].w;
    s.cool = k[1].rgb;
    s.beta = k[1].w;
    s.mode = u32(k[2].x);
    s.bands = max(u32(k[2].y), 1u);
    s.edge_width = max(i32(k[2].z), 1);
    let edges = u32(k[2].w);
    s.depth_edges = (edges & 1u) != 0u;
    s.normal_edges = (edges & 2u) != 0u;
    s.highlight_threshold = k[3].x;
    s.highlight = k[3].y;
    s.depth_threshold = k[3].z;
    s.normal_threshold = k[3].w;
    s.edge_darkness = k[4].x;
    s.depth_range = k[4].y;
    return s;
}

// Toon: shadowed light is left out of the sum before banding; the ambient band takes
// irradiance and occlusion.
fn toon(p: LitPixel, s: Npr) -> vec3<f32> {
    var diffuse = 0.0;
    var sp = 0.0;
    for (var i = 0u; i < light_count(); i++) {
        let l = light(i, p.g.position);
        let t = phong_terms(p.g.normal, l.xyz, p.v, lighting.shininess);
        diffuse += l.w * t.diffuse * p.visibility;
        sp = max(sp, t.specular * p.visibility);
    }
    let bands = f32(s.bands);
    let k = min(floor(clamp(diffuse, 0.0, 1.0) * bands), bands - 1.0);
    let q = (k + 0.5) / bands;
    var out = p.g.color * (lighting.ambient * p.irradiance * p.occlusion + (1.0 - lighting.ambient) * q);
    if sp > s.highlight_threshold {
        out += vec3(s.highlight);
    }
    return out;
}

// Gooch: in shadow the pixel turns to the cool side; occlusion darkens the result.
fn gooch(p: LitPixel, s: Npr) -> vec3<f32> {
    var l = vec3(0.0, 1.0, 0.0);
    if light_count() > 0u {
        l = light(0u, p.g.position).xyz;
    }
    let t = (1.0 + dot(p.g.normal, l)) / 2.0 * p.visibility;
    let k_cool = s.cool + p.g.color * s.alpha;
    let k_warm = s.warm + p.g.color * s.beta;
    return (k_warm * t + k_cool * (1.0 - t)) * p.occlusion;
}

// Is there a stroke at this pixel: the Laplacian of depth or of the normals, `edge_width`
// pixels apart, past its threshold?
fn stroke(p: LitPixel, s: Npr) -> bool {
    let px = p.px;
    let w = s.edge_width;
    var edge = false;
    if s.depth_edges {
        let lz = load_clamped(position_texture, px + vec2(w, 0)).z + load_clamped(position_texture, px - vec2(w, 0)).z
            + load_clamped(position_texture, px + vec2(0, w)).z + load_clamped(position_texture, px - vec2(0, w)).z
            - 4.0 * p.g.position.z;
        edge = edge || abs(lz) > s.depth_threshold;
    }
    if s.normal_edges {
        let ln = load_clamped(normal_texture, px + vec2(w, 0)).xyz + load_clamped(normal_texture, px - vec2(w, 0)).xyz
            + load_clamped(normal_texture, px + vec2(0, w)).xyz + load_clamped(normal_texture, px - vec2(0, w)).xyz
            - 4.0 * p.g.normal;
        edge = edge || length(ln) > s.normal_threshold;
    }
    return edge;
}

@fragment
fn fragment(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
    let p = lit_pixel(vec2<i32>(in.position.xy));
    if !p.g.geometry {
        // The background: the clear colour stays, for the forward pass (the sky) to draw on.
        discard;
    }
    let s = npr();
    var out = vec3(1.0);
    switch s.mode {
        case PHONG: {
            out = phong(p);
        }
        case TOON: {
            out = toon(p, s);
        }
        case GOOCH: {
            out = gooch(p, s);
        }
        case VIEW_DEPTH: {
            out = vec3(clamp(-p.g.position.z / s.depth_range, 0.0, 1.0));
        }
        case VIEW_NORMAL: {
            out = p.g.normal * 0.5 + 0.5;
        }
        case VIEW_DIFFUSE: {
            out = p.g.color;
        }
        case VIEW_SPECULAR: {
            out = vec3(p.g.specular);
        }
        case VIEW_VISIBILITY: {
            out = vec3(p.visibility);
        }
        case VIEW_OCCLUSION: {
            out = vec3(p.occlusion);
        }
        default: {
            // EDGES_ONLY: white paper.
            out = vec3(1.0);
        }
    }
    if stroke(p, s) {
        out = mix(out, vec3(0.0), s.edge_darkness);
    }
    return vec4(out, 1.0);
}
