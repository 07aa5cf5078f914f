// A level of a discrete-LoD object (chapter 10.1), after Bevy's own mesh vertex shader:
// Lambert and a little Phong under the sun, masked by the ordered dither while it cross-fades
// with its neighbour level: coverage c keeps the pixels whose threshold is below c, the
// complementary mask the others, so the two levels of a fade cover every pixel once
// (src/detail/lod.rs is the CPU reference). With the levels view each level has its own colour.
#import bevy_pbr::forward_io::VertexOutput
#import bevy_pbr::mesh_view_bindings::view
#import sandbox::gbuffer::dither_threshold
#import sandbox::phong::{phong_terms, phong_shade}
#import sandbox::common::index_color

struct Lod {
    // Colour (rgb).
    color: vec4<f32>,
    // Coverage, 1 for the complementary mask, the level, 1 for the levels view.
    fade: vec4<f32>,
    // Towards the sun (xyz).
    light: vec4<f32>,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> lod: Lod;

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    let inside = lod.fade.x > dither_threshold(vec2<u32>(in.position.xy));
    if inside != (lod.fade.y < 0.5) {
        discard;
    }
    var c = lod.color.rgb;
    if lod.fade.w > 0.5 {
        c = index_color(u32(lod.fade.z));
    }
    let n = normalize(in.world_normal);
    let v = normalize(view.world_position - in.world_position.xyz);
    let t = phong_terms(n, normalize(lod.light.xyz), v, 24.0);
    return vec4(phong_shade(0.25 * c, 0.85 * c, vec3(0.15), t), 1.0);
}
