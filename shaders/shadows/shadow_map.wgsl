// The shadow map's depth pass (section 8.1): every caster through P_l V_l, depth only (the
// light's orthographic box maps to depth 0 nearest the sun, 1 farthest). Skinned meshes are
// skinned as Bevy does; morph targets are not applied (as in the G-buffer).
#import bevy_pbr::mesh_functions
#ifdef SKINNED
#import bevy_pbr::skinning
#endif

@group(1) @binding(0) var<uniform> clip_from_world: mat4x4<f32>;

struct Vertex {
    @builtin(instance_index) instance_index: u32,
    @location(0) position: vec3<f32>,
#ifdef SKINNED
    @location(2) joint_indices: vec4<u32>,
    @location(3) joint_weights: vec4<f32>,
#endif
}

@vertex
fn vertex(v: Vertex) -> @builtin(position) vec4<f32> {
#ifdef SKINNED
    let world_from_local = skinning::skin_model(v.joint_indices, v.joint_weights, v.instance_index);
#else
    let world_from_local = mesh_functions::get_world_from_local(v.instance_index);
#endif
    let world = mesh_functions::mesh_position_local_to_world(world_from_local, vec4(v.position, 1.0));
    return clip_from_world * world;
}
