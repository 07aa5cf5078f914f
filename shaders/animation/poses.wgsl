// Mesh interpolation (section 12.1): the vertex shader blends two poses of the same mesh by
// eq. 12.1, p = (1 - w) p_i + w p_{i+1} with w = (t - t_i) / (t_{i+1} - t_i), the normals the
// same way, renormalised. Then the procedural head turn of section 12.1.1: vertices above the
// neck turn about the vertical axis by angle * smoothstep(y0, y1, y). The CPU reference is
// src/animation/poses.rs.
#import bevy_pbr::mesh_functions
#import bevy_pbr::view_transformations::position_world_to_clip

struct Blend {
    color: vec4<f32>,
    light: vec4<f32>,
    pose_a: u32,
    pose_b: u32,
    weight: f32,
    vertex_count: u32,
    head_angle: f32,
    neck_low: f32,
    neck_high: f32,
    _pad: f32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> blend: Blend;
// Per pose, per vertex: position, then normal.
@group(#{MATERIAL_BIND_GROUP}) @binding(1) var<storage, read> poses: array<vec4<f32>>;

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) normal: vec3<f32>,
}

fn turn(v: vec3<f32>, a: f32) -> vec3<f32> {
    let c = cos(a);
    let s = sin(a);
    return vec3(c * v.x + s * v.z, v.y, -s * v.x + c * v.z);
}

@vertex
fn vertex(@builtin(instance_index) instance_index: u32, @location(0) position: vec3<f32>) -> VertexOutput {
    let v = u32(position.x);
    let a = (blend.pose_a * blend.vertex_count + v) * 2u;
    let b = (blend.pose_b * blend.vertex_count + v) * 2u;
    let w = blend.weight;
    var p = poses[a].xyz * (1.0 - w) + poses[b].xyz * w;
    var n = normalize(poses[a + 1u].xyz * (1.0 - w) + poses[b + 1u].xyz * w);
    let e = clamp((p.y - blend.neck_low) / (blend.neck_high - blend.neck_low), 0.0, 1.0);
    let angle = blend.head_angle * e * e * (3.0 - 2.0 * e);
    p = turn(p, angle);
    n = turn(n, angle);
    let world_from_local = mesh_functions::get_world_from_local(instance_index);
    let world = mesh_functions::mesh_position_local_to_world(world_from_local, vec4(p, 1.0));
    var out: VertexOutput;
    out.clip_position = position_world_to_clip(world.xyz);
    out.normal = normalize((world_from_local * vec4(n, 0.0)).xyz);
    return out;
}

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let l = normalize(blend.light.xyz);
    let diffuse = max(dot(n, l), 0.0);
    let sky = 0.5 + 0.5 * n.y;
    return vec4(blend.color.rgb * (0.25 * sky + 0.8 * diffuse), 1.0);
}
