// Chapter 4, Fig. 4.7: wood from a saw-tooth of the distance to the axis (y), the lookup point
// warped by noise, turbulence added, mapped between two browns. Mirrors wood() in
// src/procedural/wood.rs; the noise is the book's sum of random waves (WaveNoise).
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

struct WoodSettings {
    waves: array<vec4<f32>, 16>,
    light: vec4<f32>,
    dark: vec4<f32>,
    // The trunk's axis runs along y through this point (the object's origin when it was made).
    center: vec4<f32>,
    rings: f32,
    warp: f32,
    turbulence: f32,
    _pad: f32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(100) var<uniform> wood: WoodSettings;

fn noise3(p: vec3<f32>) -> f32 {
    var h = 0.0;
    for (var i = 0u; i < 16u; i++) {
        h += sin(dot(wood.waves[i].xyz, p) + wood.waves[i].w);
    }
    return h / 16.0;
}

fn turbulence(p: vec3<f32>) -> f32 {
    var sum = 0.0;
    var scale = 1.0;
    for (var i = 0; i < 4; i++) {
        scale *= 2.0;
        sum += abs(noise3(p * scale)) / scale;
    }
    return sum;
}

@fragment
fn fragment(in: VertexOutput, @builtin(front_facing) is_front: bool) -> FragmentOutput {
    var pbr_input = pbr_input_from_standard_material(in, is_front);
    let local = in.world_position.xyz - wood.center.xyz;
    let warped = local + vec3<f32>(noise3(local * 8.0), 0.0, noise3(local * 8.0 + 17.0)) * wood.warp;
    let saw = fract(length(warped.xz) * wood.rings);
    let v = clamp(saw + wood.turbulence * turbulence(local * 4.0), 0.0, 1.0);
    pbr_input.material.base_color = vec4<f32>(mix(wood.light.rgb, wood.dark.rgb, v * v), 1.0);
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
