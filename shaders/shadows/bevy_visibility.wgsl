// Bevy's cascaded shadow maps as the lighting pass's visibility term (`shadows.method=bevy`),
// for the A/B against ours in the same lighting: each G-buffer pixel's world position and
// normal through Bevy's own `fetch_directional_shadow` (its cascades, biases and filtering) for
// the first directional light that casts shadows. Group 0 is Bevy's mesh view bind group.
#import bevy_core_pipeline::fullscreen_vertex_shader::FullscreenVertexOutput
#import bevy_pbr::mesh_view_bindings::{view, lights}
#import bevy_pbr::shadows::fetch_directional_shadow

@group(1) @binding(0) var position_texture: texture_2d<f32>;
@group(1) @binding(1) var normal_texture: texture_2d<f32>;

const SHADOWS_ENABLED: u32 = 1u;

@fragment
fn visibility(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
    let px = vec2<i32>(in.position.xy);
    let p = textureLoad(position_texture, px, 0);
    if p.w == 0.0 {
        return vec4(1.0);
    }
    let n = textureLoad(normal_texture, px, 0).xyz;
    let world = view.world_from_view * vec4(p.xyz, 1.0);
    let world_n = normalize((view.world_from_view * vec4(n, 0.0)).xyz);
    for (var i = 0u; i < lights.n_directional_lights; i++) {
        if (lights.directional_lights[i].flags & SHADOWS_ENABLED) != 0u {
            let f = fetch_directional_shadow(i, world, world_n, p.z, in.position.xy);
            return vec4(f, 0.0, 0.0, 1.0);
        }
    }
    return vec4(1.0);
}
