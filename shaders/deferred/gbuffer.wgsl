// The G-buffer pass of chapter 7 (the layout is documented in src/deferred/mod.rs): for every
// mesh with positions and normals (skinned ones skinned as Bevy does), through three render
// targets at once,
//   0: eye-space position (rgba16f; w = 1, the background cleared to (0, 0, -1000, 0)),
//   1: eye-space normal (rgba16f; w = 1),
//   2: material (rgba8: diffuse colour in rgb, the specular coefficient in a).
// The material comes from a table indexed by the mesh's tag (src/deferred/gbuffer.rs fills it
// from each entity's base colour).
#import bevy_pbr::mesh_functions
#ifdef SKINNED
#import bevy_pbr::skinning
#endif
#import bevy_pbr::view_transformations::{position_world_to_clip, position_world_to_view, direction_world_to_view}

@group(1) @binding(0) var<storage, read> materials: array<vec4<f32>>;

struct Vertex {
    @builtin(instance_index) instance_index: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
#ifdef SKINNED
    @location(2) joint_indices: vec4<u32>,
    @location(3) joint_weights: vec4<f32>,
#endif
}

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) view_position: vec3<f32>,
    @location(1) view_normal: vec3<f32>,
    @location(2) @interpolate(flat) tag: u32,
}

@vertex
fn vertex(v: Vertex) -> VertexOutput {
#ifdef SKINNED
    let world_from_local = skinning::skin_model(v.joint_indices, v.joint_weights, v.instance_index);
    let normal = skinning::skin_normals(world_from_local, v.normal);
#else
    let world_from_local = mesh_functions::get_world_from_local(v.instance_index);
    let normal = mesh_functions::mesh_normal_local_to_world(v.normal, v.instance_index);
#endif
    let world = mesh_functions::mesh_position_local_to_world(world_from_local, vec4(v.position, 1.0));
    var out: VertexOutput;
    out.clip_position = position_world_to_clip(world.xyz);
    out.view_position = position_world_to_view(world.xyz);
    out.view_normal = direction_world_to_view(normal);
    out.tag = mesh_functions::get_tag(v.instance_index);
    return out;
}

struct GBuffer {
    @location(0) position: vec4<f32>,
    @location(1) normal: vec4<f32>,
    @location(2) material: vec4<f32>,
}

@fragment
fn fragment(in: VertexOutput, @builtin(front_facing) front: bool) -> GBuffer {
    var n = normalize(in.view_normal);
    if !front {
        n = -n;
    }
    let count = arrayLength(&materials);
    var m = materials[0];
    if in.tag < count {
        m = materials[in.tag];
    }
    var out: GBuffer;
    out.position = vec4(in.view_position, 1.0);
    out.normal = vec4(n, 1.0);
    out.material = m;
    return out;
}
