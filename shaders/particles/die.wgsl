// The die, Phong-shaded (eq. 2.14) per fragment: the pip texture is the diffuse colour,
// L = k_a C + k_d (n.l) C + k_s (r.v)^p, with the sun's direction as the light.
#import bevy_pbr::mesh_functions::{get_world_from_local, mesh_position_local_to_world, mesh_normal_local_to_world}
#import bevy_pbr::view_transformations::position_world_to_clip
#import bevy_pbr::mesh_view_bindings::view
#import sandbox::phong::{phong_terms, phong_shade}

struct Phong {
    // towards the light (xyz)
    light: vec4<f32>,
    ambient: f32,
    diffuse: f32,
    specular: f32,
    shininess: f32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> phong: Phong;
@group(#{MATERIAL_BIND_GROUP}) @binding(1) var pips: texture_2d<f32>;
@group(#{MATERIAL_BIND_GROUP}) @binding(2) var pips_sampler: sampler;

struct Vertex {
    @builtin(instance_index) instance_index: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
}

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) world_normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
}

@vertex
fn vertex(v: Vertex) -> VertexOutput {
    var out: VertexOutput;
    let world = mesh_position_local_to_world(get_world_from_local(v.instance_index), vec4(v.position, 1.0));
    out.world_position = world.xyz;
    out.clip_position = position_world_to_clip(world.xyz);
    out.world_normal = mesh_normal_local_to_world(v.normal, v.instance_index);
    out.uv = v.uv;
    return out;
}

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    let c = textureSample(pips, pips_sampler, in.uv).rgb;
    let n = normalize(in.world_normal);
    let l = normalize(phong.light.xyz);
    let v = normalize(view.world_position - in.world_position);
    let t = phong_terms(n, l, v, phong.shininess);
    let color = phong_shade(phong.ambient * c, phong.diffuse * c, vec3(phong.specular), t);
    return vec4(color, 1.0);
}
