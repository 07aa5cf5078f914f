// The room's surfaces (chapter 10): a colour texture and a height map h in 0..1 (1 at the
// rendered surface), drawn by `mode`:
//   0 flat: the texture, the mesh's normal;
//   1 normal: N' = N - dh/du T - dh/dv B (eq. 10.2), dh by central differences (eq. 10.3);
//   2 parallax: uv + (h_max - h(uv)) / -d.z * d_ts.xy (eq. 10.4), then as 1 there;
//   3 steep: u^{i+1} = u^i + s d_ts until under the field (eq. 10.5), refined between the last
//     two points, then as 1 there;
//   4 steps: the number of steep steps as a grey level, steps / max_steps;
//   5 displacement: the vertices moved in by the height map here, in the vertex shader (only
//     the finely tessellated copies of the surfaces are drawn in this mode); shaded as 1.
// Heights are in texture units (`depth_scale * h`), tangent space is (T, B, N) = (dS/du, dS/dv,
// N). src/detail/mapping.rs is the CPU reference.
#import bevy_pbr::mesh_functions::{get_world_from_local, mesh_position_local_to_world, mesh_normal_local_to_world, mesh_tangent_local_to_world}
#import bevy_pbr::view_transformations::position_world_to_clip
#import bevy_pbr::mesh_view_bindings::view
#import sandbox::phong::{phong_terms, phong_shade}

struct Room {
    // The point light's world position and strength.
    light: vec4<f32>,
    // depth_scale, step_length in texels, texels a side, max_steps.
    march: vec4<f32>,
    // Mode, then unused.
    mode: vec4<f32>,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> room: Room;
@group(#{MATERIAL_BIND_GROUP}) @binding(1) var color_texture: texture_2d<f32>;
@group(#{MATERIAL_BIND_GROUP}) @binding(2) var maps_sampler: sampler;
@group(#{MATERIAL_BIND_GROUP}) @binding(3) var height_texture: texture_2d<f32>;

struct Vertex {
    @builtin(instance_index) instance_index: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(4) tangent: vec4<f32>,
}

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) world_normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) world_tangent: vec4<f32>,
}

fn height(uv: vec2<f32>) -> f32 {
    return textureSampleLevel(height_texture, maps_sampler, uv, 0.0).r;
}

@vertex
fn vertex(v: Vertex) -> VertexOutput {
    var out: VertexOutput;
    let world_from_local = get_world_from_local(v.instance_index);
    out.world_normal = normalize(mesh_normal_local_to_world(v.normal, v.instance_index));
    var world = mesh_position_local_to_world(world_from_local, vec4(v.position, 1.0)).xyz;
    if room.mode.x == 5.0 {
        // Displacement: down from the top (h = 1) by the missing height, in metres (a texture
        // unit is a metre here).
        world += out.world_normal * (height(v.uv) - 1.0) * room.march.x;
    }
    out.world_position = world;
    out.clip_position = position_world_to_clip(world);
    out.uv = v.uv;
    out.world_tangent = mesh_tangent_local_to_world(world_from_local, v.tangent, v.instance_index);
    return out;
}

// Eq. 10.2-10.3: the tangent-space normal of the relief depth_scale * h at uv.
fn tangent_normal(uv: vec2<f32>) -> vec3<f32> {
    let delta = 1.0 / room.march.z;
    let du = height(uv + vec2(delta, 0.0)) - height(uv - vec2(delta, 0.0));
    let dv = height(uv + vec2(0.0, delta)) - height(uv - vec2(0.0, delta));
    let g = vec2(du, dv) * room.march.x / (2.0 * delta);
    return normalize(vec3(-g.x, -g.y, 1.0));
}

struct March {
    uv: vec2<f32>,
    steps: f32,
}

// Eq. 10.5 with the refinement step (mapping::steep on the CPU).
fn steep(uv: vec2<f32>, d_ts: vec3<f32>) -> March {
    let scale = room.march.x;
    let step = d_ts * (max(room.march.y, 0.01) / room.march.z);
    let max_steps = i32(room.march.w);
    var p = vec3(uv, scale);
    var h = scale * height(p.xy);
    var steps = 0;
    while steps < max_steps && p.z >= h {
        p += step;
        steps += 1;
        h = scale * height(p.xy);
    }
    var out = March(p.xy, f32(steps));
    if p.z < h && steps > 0 {
        let before = p - step;
        let a = before.z - scale * height(before.xy);
        let b = p.z - h;
        let w = clamp(a / (a - b), 0.0, 1.0);
        out.uv = (before + step * w).xy;
    }
    return out;
}

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    let mode = i32(room.mode.x);
    // The texture's own derivatives, from the undisturbed coordinates.
    let ddx = dpdx(in.uv);
    let ddy = dpdy(in.uv);
    let n0 = normalize(in.world_normal);
    let t = normalize(in.world_tangent.xyz - n0 * dot(n0, in.world_tangent.xyz));
    // Bevy's bitangent, cross(N, T) w, runs against v; ours is dS/dv.
    let b = -cross(n0, t) * in.world_tangent.w;
    let d = normalize(in.world_position - view.world_position);
    let d_ts = vec3(dot(t, d), dot(b, d), dot(n0, d));
    var uv = in.uv;
    if mode == 2 {
        let missing = room.march.x * (1.0 - height(uv));
        uv += missing / max(-d_ts.z, 0.05) * d_ts.xy;
    } else if mode == 3 || mode == 4 {
        let m = steep(uv, d_ts);
        if mode == 4 {
            let g = clamp(m.steps / max(room.march.w, 1.0), 0.0, 1.0);
            return vec4(vec3(g), 1.0);
        }
        uv = m.uv;
    }
    var n = n0;
    if mode != 0 {
        let ts = tangent_normal(uv);
        n = normalize(t * ts.x + b * ts.y + n0 * ts.z);
    }
    let albedo = textureSampleGrad(color_texture, maps_sampler, uv, ddx, ddy).rgb;
    let to_light = room.light.xyz - in.world_position;
    let dist2 = dot(to_light, to_light);
    let l = to_light * inverseSqrt(dist2);
    let v = -d;
    let terms = phong_terms(n, l, v, 40.0);
    let falloff = room.light.w * 12.0 / (4.0 + dist2);
    let color = phong_shade(0.12 * albedo, 0.9 * falloff * albedo, vec3(0.25 * falloff), terms);
    return vec4(color, 1.0);
}
