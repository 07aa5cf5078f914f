// Chapter 3: the Phong illumination model (eq. 2.14), per vertex (Gouraud) or per fragment,
// and the single-pass wireframe of Baerentzen et al. with window-space edge distances.
// Mirrors src/intro/phong.rs (shading) and src/intro/wire.rs (edge distances).
#import bevy_pbr::mesh_functions::{get_world_from_local, mesh_position_local_to_world, mesh_normal_local_to_world}
#import bevy_pbr::view_transformations::position_world_to_clip
#import bevy_pbr::mesh_view_bindings::view
#import sandbox::phong::{PhongTerms, phong_terms, blinn_terms, phong_shade}

struct Phong {
    ambient: vec4<f32>,
    diffuse: vec4<f32>,
    specular: vec4<f32>,
    light_position: vec4<f32>,
    wire_color: vec4<f32>,
    shininess: f32,
    per_fragment: u32,
    wireframe: u32,
    line_width: f32,
    blinn: u32,
    white_fill: u32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> phong: Phong;

struct Vertex {
    @builtin(instance_index) instance_index: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    // The other two corners of this vertex's triangle, and which corner it is (0, 1, 2):
    // what the book's geometry shader would see.
    @location(2) next: vec3<f32>,
    @location(3) prev: vec3<f32>,
    @location(4) corner: f32,
}

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) world_normal: vec3<f32>,
    @location(2) gouraud: vec3<f32>,
    // Window-space distances to the three edges; interpolated linearly in screen space.
    @location(3) @interpolate(linear) edge: vec3<f32>,
}

// Eq. 2.14 (sandbox::phong): L = k_a I_a + k_d (n.l) I_d + k_s (r.v)^p I_s, or (h.n)^p with
// Blinn's h.
fn shade(p: vec3<f32>, n_in: vec3<f32>) -> vec3<f32> {
    let v = normalize(view.world_position - p);
    // Light both sides: use the normal facing the viewer.
    var n = normalize(n_in);
    if dot(n, v) < 0.0 {
        n = -n;
    }
    let l = normalize(phong.light_position.xyz - p);
    var t: PhongTerms;
    if phong.blinn != 0u {
        t = blinn_terms(n, l, v, phong.shininess);
    } else {
        t = phong_terms(n, l, v, phong.shininess);
    }
    return phong_shade(phong.ambient.rgb, phong.diffuse.rgb, phong.specular.rgb, t);
}

fn to_window(clip: vec4<f32>) -> vec2<f32> {
    let ndc = clip.xy / clip.w;
    return (ndc * vec2<f32>(0.5, -0.5) + 0.5) * view.viewport.zw;
}

@vertex
fn vertex(vertex: Vertex) -> VertexOutput {
    var out: VertexOutput;
    let world_from_local = get_world_from_local(vertex.instance_index);
    let world = mesh_position_local_to_world(world_from_local, vec4<f32>(vertex.position, 1.0));
    out.world_position = world.xyz;
    out.clip_position = position_world_to_clip(world.xyz);
    out.world_normal = mesh_normal_local_to_world(vertex.normal, vertex.instance_index);
    if phong.per_fragment == 0u {
        out.gouraud = shade(out.world_position, out.world_normal);
    }

    // Distance from this corner to the opposite edge, in pixels.
    let next_clip = position_world_to_clip(mesh_position_local_to_world(world_from_local, vec4<f32>(vertex.next, 1.0)).xyz);
    let prev_clip = position_world_to_clip(mesh_position_local_to_world(world_from_local, vec4<f32>(vertex.prev, 1.0)).xyz);
    var d = 1e4;
    if out.clip_position.w > 0.0 && next_clip.w > 0.0 && prev_clip.w > 0.0 {
        let a = to_window(out.clip_position);
        let b = to_window(next_clip);
        let c = to_window(prev_clip);
        let bc = c - b;
        let ab = a - b;
        d = abs(ab.x * bc.y - ab.y * bc.x) / max(length(bc), 1e-6);
    }
    let k = u32(vertex.corner + 0.5);
    out.edge = vec3<f32>(select(0.0, d, k == 0u), select(0.0, d, k == 1u), select(0.0, d, k == 2u));
    return out;
}

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    var color = in.gouraud;
    if phong.per_fragment != 0u {
        color = shade(in.world_position, in.world_normal);
    }
    if phong.wireframe != 0u {
        if phong.white_fill != 0u {
            color = vec3<f32>(1.0);
        }
        let d = min(in.edge.x, min(in.edge.y, in.edge.z));
        // Anti-aliased profile: full inside half the width, a one-pixel ramp at the border.
        let coverage = clamp(0.5 * phong.line_width + 0.5 - d, 0.0, 1.0);
        color = mix(color, phong.wire_color.rgb, coverage);
    }
    return vec4<f32>(color, 1.0);
}
