// The sandbox ground: StandardMaterial lighting with anti-aliased grid lines on top.
// Line widths are in pixels (from fwidth), so the grid stays crisp at any distance, and it
// fades out where lines would be closer together than a few pixels.
#import bevy_pbr::{
    pbr_fragment::pbr_input_from_standard_material,
    pbr_functions::alpha_discard,
}
#ifdef PREPASS_PIPELINE
#import bevy_pbr::{
    prepass_io::{VertexOutput, FragmentOutput},
    pbr_deferred_functions::deferred_output,
}
#else
#import bevy_pbr::{
    forward_io::{VertexOutput, FragmentOutput},
    pbr_functions::{apply_pbr_lighting, main_pass_post_lighting_processing},
}
#endif

struct GridSettings {
    line_color: vec4<f32>,
    spacing: f32,
    major_every: f32,
    width_px: f32,
    enabled: f32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(100) var<uniform> grid: GridSettings;

// Coverage of grid lines with period `period` at world position p (xz), lines `width_px` wide.
fn line_coverage(p: vec2<f32>, period: f32, width_px: f32) -> f32 {
    let q = p / period;
    let fw = max(fwidth(q), vec2<f32>(1e-6));
    // Distance to the nearest line in pixels, per axis.
    let d = abs(fract(q - 0.5) - 0.5) / fw;
    let c = 1.0 - clamp(min(d.x, d.y) - 0.5 * width_px + 0.5, 0.0, 1.0);
    // Fade lines out where cells get smaller than ~6 pixels.
    let density = max(fw.x, fw.y);
    return c * (1.0 - smoothstep(0.08, 0.2, density));
}

@fragment
fn fragment(in: VertexOutput, @builtin(front_facing) is_front: bool) -> FragmentOutput {
    var pbr_input = pbr_input_from_standard_material(in, is_front);
    let p = in.world_position.xz;
    let minor = line_coverage(p, grid.spacing, grid.width_px);
    let major = line_coverage(p, grid.spacing * grid.major_every, grid.width_px * 1.8);
    let cover = max(minor * 0.45, major * 0.8) * grid.enabled;
    let base = pbr_input.material.base_color;
    pbr_input.material.base_color = vec4<f32>(mix(base.rgb, grid.line_color.rgb, cover), base.a);
    pbr_input.material.base_color = alpha_discard(pbr_input.material, pbr_input.material.base_color);
#ifdef PREPASS_PIPELINE
    let out = deferred_output(in, pbr_input);
#else
    var out: FragmentOutput;
    out.color = apply_pbr_lighting(pbr_input);
    out.color = main_pass_post_lighting_processing(pbr_input, out.color);
#endif
    return out;
}
